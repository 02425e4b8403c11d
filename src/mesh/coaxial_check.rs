//! Validation of a [`CoaxialModel`] and the air pockets its parts enclose.

use super::coaxial::{AIR, CoaxialModel, CoaxialPart, MAX_LAYERS, MIN_OUTER_RATIO};
use super::error::MeshError;
use crate::math::Vec2;

/// Coordinates closer than this fraction of `outer_radius` (but not equal) are refused as
/// "nearly touching": the 2-D mesher could not separate them.
const NEAR_TOUCH: f64 = 1e-9;

/// Largest distance of the near-layer box from the origin, as a fraction of
/// `outer_radius`.
const NEAR_LAYER_MAX: f64 = 0.9;

/// All checks of [`CoaxialModel::validate`].
pub(crate) fn check_model(m: &CoaxialModel) -> Result<(), MeshError> {
    if m.parts.is_empty() {
        return Err(MeshError::BadOption {
            name: "parts",
            value: 0.0,
            reason: "at least one part is needed",
        });
    }
    let positive = |name, value: f64| {
        if value > 0.0 && value.is_finite() {
            Ok(())
        } else {
            Err(MeshError::BadOption {
                name,
                value,
                reason: "must be positive and finite",
            })
        }
    };
    positive("outer_radius", m.outer_radius)?;
    positive("air_size_near", m.air_size_near)?;
    positive("air_size_far", m.air_size_far)?;
    for (i, p) in m.parts.iter().enumerate() {
        check_name(m, i)?;
        check_part(p, NEAR_TOUCH * m.outer_radius)?;
    }
    for (i, a) in m.parts.iter().enumerate() {
        for b in &m.parts[i + 1..] {
            check_pair(a, b, NEAR_TOUCH * m.outer_radius)?;
        }
    }
    let (part, extent) = m
        .parts
        .iter()
        .map(|p| (p, p.r_outer.hypot(p.z_min.abs().max(p.z_max.abs()))))
        .fold((&m.parts[0], 0.0), |a, b| if b.1 > a.1 { b } else { a });
    if m.outer_radius < MIN_OUTER_RATIO * extent {
        return Err(MeshError::OuterTooClose {
            part: part.name.clone(),
            extent,
            outer_radius: m.outer_radius,
            min_ratio: MIN_OUTER_RATIO,
        });
    }
    if m.air_size_far < m.air_size_near {
        return Err(MeshError::BadOption {
            name: "air_size_far",
            value: m.air_size_far,
            reason: "must be at least air_size_near",
        });
    }
    let (rb, zb, zt) = m.near_box();
    if rb.hypot(zb.abs().max(zt.abs())) > NEAR_LAYER_MAX * m.outer_radius {
        return Err(MeshError::BadOption {
            name: "air_size_near",
            value: m.air_size_near,
            reason: "the near layer (one air_size_near around the parts) must stay within \
                     0.9 outer_radius; lower air_size_near or raise outer_radius",
        });
    }
    if !(m.grading >= 1.0 && m.grading.is_finite()) {
        return Err(MeshError::BadOption {
            name: "grading",
            value: m.grading,
            reason: "must be finite and >= 1",
        });
    }
    if !(1..=MAX_LAYERS).contains(&m.min_layers) {
        return Err(MeshError::BadOption {
            name: "min_layers",
            value: m.min_layers as f64,
            reason: "must be 1 to 16",
        });
    }
    if let Some(n) = m.n_phi
        && n < 3
    {
        return Err(MeshError::BadOption {
            name: "n_phi",
            value: n as f64,
            reason: "must be at least 3 sectors",
        });
    }
    Ok(())
}

fn check_name(m: &CoaxialModel, i: usize) -> Result<(), MeshError> {
    let name = &m.parts[i].name;
    let reason = if name.trim().is_empty() {
        "names must not be empty"
    } else if name == AIR {
        "\"air\" is the name of the surrounding air region"
    } else if name.contains('|') {
        "'|' separates the two region names of an interface tag"
    } else if m.parts[..i].iter().any(|p| &p.name == name) {
        "another part has the same name"
    } else {
        return Ok(());
    };
    Err(MeshError::BadPartName {
        index: i,
        name: name.clone(),
        reason,
    })
}

fn check_part(p: &CoaxialPart, tol: f64) -> Result<(), MeshError> {
    let bad = |key, value, reason| {
        Err(MeshError::BadPart {
            part: p.name.clone(),
            key,
            value,
            reason,
        })
    };
    if !(p.r_inner >= 0.0 && p.r_inner.is_finite()) {
        return bad("r_inner", p.r_inner, "must be finite and >= 0");
    }
    if !(p.r_outer > 0.0 && p.r_outer.is_finite()) {
        return bad("r_outer", p.r_outer, "must be positive and finite");
    }
    if p.r_outer <= p.r_inner {
        return bad("r_outer", p.r_outer, "must be larger than r_inner");
    }
    if !p.z_min.is_finite() {
        return bad("z_min", p.z_min, "must be finite");
    }
    if !p.z_max.is_finite() {
        return bad("z_max", p.z_max, "must be finite");
    }
    if p.z_max <= p.z_min {
        return bad("z_max", p.z_max, "must be larger than z_min");
    }
    if !(p.mesh_size > 0.0 && p.mesh_size.is_finite()) {
        return bad("mesh_size", p.mesh_size, "must be positive and finite");
    }
    if p.r_inner > 0.0 && p.r_inner < tol {
        return bad(
            "r_inner",
            p.r_inner,
            "is nearly on the axis; use 0 for a solid part",
        );
    }
    Ok(())
}

/// Overlap, and coordinates of neighbouring features that nearly (but not exactly)
/// coincide.
fn check_pair(a: &CoaxialPart, b: &CoaxialPart, tol: f64) -> Result<(), MeshError> {
    let (r0, r1) = (a.r_inner.max(b.r_inner), a.r_outer.min(b.r_outer));
    let (z0, z1) = (a.z_min.max(b.z_min), a.z_max.min(b.z_max));
    if r0 < r1 && z0 < z1 {
        return Err(MeshError::PartsOverlap {
            first: a.name.clone(),
            second: b.name.clone(),
            r_min: r0,
            r_max: r1,
            z_min: z0,
            z_max: z1,
        });
    }
    let near = |u: f64, v: f64| u != v && (u - v).abs() < tol;
    let radii = |p: &CoaxialPart| [("r_inner", p.r_inner), ("r_outer", p.r_outer)];
    let ends = |p: &CoaxialPart| [("z_min", p.z_min), ("z_max", p.z_max)];
    let nearly = |ka: &'static str, va: f64, kb: &'static str, vb: f64| {
        Err(MeshError::PartsNearlyTouch {
            first: a.name.clone(),
            first_key: ka,
            first_value: va,
            second: b.name.clone(),
            second_key: kb,
            second_value: vb,
        })
    };
    // Features are neighbours when the other coordinate's ranges meet.
    if z0 <= z1 {
        for (ka, va) in radii(a) {
            for (kb, vb) in radii(b) {
                if near(va, vb) {
                    return nearly(ka, va, kb, vb);
                }
            }
        }
    }
    if r0 <= r1 {
        for (ka, va) in ends(a) {
            for (kb, vb) in ends(b) {
                if near(va, vb) {
                    return nearly(ka, va, kb, vb);
                }
            }
        }
    }
    Ok(())
}

/// A seed point in each air pocket enclosed by the parts (and the axis): the cells of the
/// grid of all part coordinates that lie in no part, grouped by 4-connectivity; groups
/// reaching the grid's top, bottom or outer side are the open air, the others pockets.
pub(crate) fn air_pockets(parts: &[CoaxialPart]) -> Vec<Vec2> {
    let sorted = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let rs = sorted(
        std::iter::once(0.0)
            .chain(parts.iter().flat_map(|p| [p.r_inner, p.r_outer]))
            .collect(),
    );
    let zs = sorted(parts.iter().flat_map(|p| [p.z_min, p.z_max]).collect());
    let (nr, nz) = (rs.len() - 1, zs.len() - 1);
    let centre =
        |i: usize, j: usize| Vec2::new(0.5 * (rs[i] + rs[i + 1]), 0.5 * (zs[j] + zs[j + 1]));
    let air: Vec<bool> = (0..nr * nz)
        .map(|c| {
            let p = centre(c % nr, c / nr);
            let (r, z) = (p.x, p.y);
            !parts
                .iter()
                .any(|q| r > q.r_inner && r < q.r_outer && z > q.z_min && z < q.z_max)
        })
        .collect();
    let mut seen = vec![false; nr * nz];
    let mut seeds = Vec::new();
    for start in 0..nr * nz {
        if !air[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        let (mut stack, mut open) = (vec![start], false);
        while let Some(c) = stack.pop() {
            let (i, j) = (c % nr, c / nr);
            open |= i + 1 == nr || j == 0 || j + 1 == nz;
            let mut next = |n: usize| {
                if air[n] && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            };
            if i > 0 {
                next(c - 1);
            }
            if i + 1 < nr {
                next(c + 1);
            }
            if j > 0 {
                next(c - nr);
            }
            if j + 1 < nz {
                next(c + nr);
            }
        }
        if !open {
            seeds.push(centre(start % nr, start / nr));
        }
    }
    seeds
}
