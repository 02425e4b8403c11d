//! Small structured mesh generators for tests, benchmarks and examples (independent of the
//! real mesher): tensor-product rectangles with piecewise-uniform or geometric grading, and
//! disks/annuli built from concentric node rings (hexagonal core with `6k` nodes on ring `k`,
//! optionally continued by polar rings of constant node count with geometrically growing
//! spacing). Interfaces at prescribed radii are node rings, so circular interfaces are
//! resolved by inscribed polygons.

use crate::math::Vec2;
use crate::mesh::{BoundaryEdge, Mesh2d};
use std::f64::consts::PI;

/// Coordinates from `breaks[0]` to `breaks[n]`, uniform in each interval
/// `[breaks[k], breaks[k+1]]` with spacing ≤ `sizes[k]` (every break is a node).
pub fn graded(breaks: &[f64], sizes: &[f64]) -> Vec<f64> {
    let mut out = vec![breaks[0]];
    for k in 0..breaks.len().saturating_sub(1) {
        let (a, b) = (breaks[k], breaks[k + 1]);
        let n = (((b - a) / sizes[k]) - 1e-9).ceil().max(1.0) as usize;
        for i in 1..=n {
            out.push(if i == n {
                b
            } else {
                a + (b - a) * i as f64 / n as f64
            });
        }
    }
    out
}

/// Coordinates from `a` growing towards `b`: first step `h0`, each next step × `ratio`
/// (the last one stretched/shrunk to end exactly at `b`). Works for `b < a` too.
pub fn geometric(a: f64, b: f64, h0: f64, ratio: f64) -> Vec<f64> {
    let len = (b - a).abs();
    let s = (b - a).signum();
    let mut steps = Vec::new();
    let (mut h, mut acc) = (h0, 0.0);
    while acc + h < len {
        steps.push(h);
        acc += h;
        h *= ratio;
    }
    // Merge the remainder into the last step if it is small.
    let rem = len - acc;
    if rem < 0.5 * h && !steps.is_empty() {
        let last = steps.len() - 1;
        steps[last] += rem;
    } else {
        steps.push(rem);
    }
    let mut out = vec![a];
    let mut x = a;
    for (i, st) in steps.iter().enumerate() {
        x += s * st;
        out.push(if i == steps.len() - 1 { b } else { x });
    }
    out
}

/// Tensor-product triangle mesh on the grid `xs × ys` (increasing); each cell is split by
/// a diagonal alternating with the cell parity. Region of a triangle =
/// `region_of(centroid)` (an index into `region_names`). Boundary tags: 0 "xmin"
/// (left), 1 "xmax", 2 "ymin", 3 "ymax".
pub fn rectangle(
    xs: &[f64],
    ys: &[f64],
    region_names: &[&str],
    region_of: impl Fn(Vec2) -> usize,
) -> Mesh2d {
    let (nx, ny) = (xs.len(), ys.len());
    let id = |i: usize, j: usize| j * nx + i;
    let mut m = Mesh2d {
        region_names: region_names.iter().map(|s| s.to_string()).collect(),
        boundary_names: ["xmin", "xmax", "ymin", "ymax"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
        ..Default::default()
    };
    for &y in ys {
        for &x in xs {
            m.nodes.push(Vec2::new(x, y));
        }
    }
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let tris = if (i + j) % 2 == 0 {
                [[a, b, c], [a, c, d]]
            } else {
                [[a, b, d], [b, c, d]]
            };
            for t in tris {
                let centroid = (m.nodes[t[0]] + m.nodes[t[1]] + m.nodes[t[2]]) / 3.0;
                m.triangles.push(t);
                m.triangle_region.push(region_of(centroid) as u32);
            }
        }
    }
    for j in 0..ny - 1 {
        m.boundary_edges.push(BoundaryEdge {
            nodes: [id(0, j + 1), id(0, j)],
            tag: 0,
        });
        m.boundary_edges.push(BoundaryEdge {
            nodes: [id(nx - 1, j), id(nx - 1, j + 1)],
            tag: 1,
        });
    }
    for i in 0..nx - 1 {
        m.boundary_edges.push(BoundaryEdge {
            nodes: [id(i, 0), id(i + 1, 0)],
            tag: 2,
        });
        m.boundary_edges.push(BoundaryEdge {
            nodes: [id(i + 1, ny - 1), id(i, ny - 1)],
            tag: 3,
        });
    }
    m
}

/// Disk mesh of radius `radii.last()` with circular interfaces at `radii` (increasing):
/// region `k` is the ring `radii[k-1] < r < radii[k]` (region 0 the inner disk), named by
/// `region_names`. Node rings are spaced ≤ `h` radially; ring `k` of the hexagonal core has
/// `6k` nodes (quasi-uniform triangles of size ≈ h). With `polar_from = Some(ρ)`, rings beyond
/// radius ρ keep the node count of the ring at ρ and grow geometrically (element size ∝ r,
/// aspect ratio ≈ 1), which grades the mesh towards a far outer boundary. Every interface
/// radius is a node ring. Boundary tag 0 "outer" on the outer circle.
pub fn disk(radii: &[f64], region_names: &[&str], h: f64, polar_from: Option<f64>) -> Mesh2d {
    // Ring radii: piecewise uniform with spacing ≤ h in each interface interval up to
    // `polar_from`; beyond, geometric growth matched to the angular spacing.
    let mut breaks = vec![0.0];
    breaks.extend_from_slice(radii);
    let r_out = *radii.last().unwrap_or(&1.0);
    let r_hex = polar_from.unwrap_or(r_out).min(r_out);
    let mut ring_r = vec![0.0];
    for k in 0..breaks.len() - 1 {
        let (a, b) = (breaks[k], breaks[k + 1].min(r_hex));
        if b <= a {
            break;
        }
        let n = ((b - a) / h - 1e-9).ceil().max(1.0) as usize;
        for i in 1..=n {
            ring_r.push(if i == n {
                b
            } else {
                a + (b - a) * i as f64 / n as f64
            });
        }
    }
    let n_hex = ring_r.len() - 1;
    let mut ring_n: Vec<usize> = (0..=n_hex)
        .map(|k| if k == 0 { 1 } else { 6 * k })
        .collect();
    if r_hex < r_out {
        let nth = 6 * n_hex.max(1);
        let growth = 1.0 + 2.0 * PI / nth as f64;
        // Geometric rings per interface interval, each ending exactly at the interface.
        for k in 0..breaks.len() - 1 {
            let (a, b) = (breaks[k].max(r_hex), breaks[k + 1]);
            if b <= a + 1e-12 * r_out {
                continue;
            }
            let nsteps = ((b / a).ln() / growth.ln()).ceil().max(1.0) as usize;
            let q = (b / a).powf(1.0 / nsteps as f64);
            for i in 1..=nsteps {
                ring_r.push(if i == nsteps { b } else { a * q.powi(i as i32) });
                ring_n.push(nth);
            }
        }
    }
    let mut m = Mesh2d {
        region_names: region_names.iter().map(|s| s.to_string()).collect(),
        boundary_names: vec!["outer".to_string()],
        ..Default::default()
    };
    let mut start = Vec::new();
    for (k, (&r, &n)) in ring_r.iter().zip(&ring_n).enumerate() {
        start.push(m.nodes.len());
        if k == 0 {
            m.nodes.push(Vec2::zeros());
            continue;
        }
        for j in 0..n {
            let t = 2.0 * PI * j as f64 / n as f64;
            m.nodes.push(Vec2::new(t.cos(), t.sin()) * r);
        }
    }
    let orient = |m: &Mesh2d, t: [usize; 3]| {
        let (a, b, c) = (m.nodes[t[0]], m.nodes[t[1]], m.nodes[t[2]]);
        (b - a).perp(&(c - a))
    };
    for k in 1..ring_r.len() {
        let (na, nb) = (ring_n[k - 1], ring_n[k]);
        let (sa, sb) = (start[k - 1], start[k]);
        let mut tris = Vec::with_capacity(na + nb);
        if na == 1 {
            for j in 0..nb {
                tris.push([sa, sb + j, sb + (j + 1) % nb]);
            }
        } else {
            let (mut i, mut j) = (0usize, 0usize);
            while i < na || j < nb {
                let ta = (i + 1) as f64 / na as f64;
                let tb = (j + 1) as f64 / nb as f64;
                if j >= nb || (i < na && ta <= tb) {
                    tris.push([sa + i % na, sa + (i + 1) % na, sb + j % nb]);
                    i += 1;
                } else {
                    tris.push([sa + i % na, sb + (j + 1) % nb, sb + j % nb]);
                    j += 1;
                }
            }
        }
        for mut t in tris {
            if orient(&m, t) < 0.0 {
                t.swap(1, 2);
            }
            let rc = ((m.nodes[t[0]] + m.nodes[t[1]] + m.nodes[t[2]]) / 3.0).norm();
            let reg = radii
                .iter()
                .position(|&r| rc < r)
                .unwrap_or(radii.len() - 1);
            m.triangles.push(t);
            m.triangle_region.push(reg as u32);
        }
    }
    let last = ring_r.len() - 1;
    let (s, n) = (start[last], ring_n[last]);
    for j in 0..n {
        m.boundary_edges.push(BoundaryEdge {
            nodes: [s + j, s + (j + 1) % n],
            tag: 0,
        });
    }
    m
}

/// E-core test magnet: iron frame 2 × 1.2 (x ∈ ±0.6, y ∈ ±0.5) with two coil windows
/// (`coil_l`, `coil_r`: 0.15 < |x| < 0.45, |y| < 0.35) and a central air gap (`gap`:
/// |x| < 0.15, |y| < 0.02), in air out to ±1. `x_sizes`/`y_sizes` are the element sizes of
/// the seven bands between the breaks −1, −0.6, −0.45, −0.15, 0.15, 0.45, 0.6, 1 (x) and
/// −1, −0.5, −0.35, −0.02, 0.02, 0.35, 0.5, 1 (y). Regions: air, iron, coil_l, coil_r, gap.
pub fn ecore(x_sizes: &[f64; 7], y_sizes: &[f64; 7]) -> Mesh2d {
    let xb = [-1.0, -0.6, -0.45, -0.15, 0.15, 0.45, 0.6, 1.0];
    let yb = [-1.0, -0.5, -0.35, -0.02, 0.02, 0.35, 0.5, 1.0];
    let xs = graded(&xb, x_sizes);
    let ys = graded(&yb, y_sizes);
    rectangle(&xs, &ys, &["air", "iron", "coil_l", "coil_r", "gap"], |p| {
        let (x, y) = (p.x, p.y);
        if x.abs() > 0.6 || y.abs() > 0.5 {
            0
        } else if (0.15..0.45).contains(&x.abs()) && y.abs() < 0.35 {
            if x < 0.0 { 2 } else { 3 }
        } else if x.abs() < 0.15 && y.abs() < 0.02 {
            4
        } else {
            1
        }
    })
}

/// The magnetostatic problem on [`ecore`]: planar (depth 0.1 m), `iron` in the frame, a
/// 100-turn coil `coil` carrying `current` (A) out of `coil_l` and into `coil_r`, A = 0 on
/// the outer rectangle.
pub fn ecore_problem(
    order: crate::fem::Order,
    current: f64,
    iron: std::sync::Arc<crate::fem::BhCurve>,
) -> crate::fem::Problem {
    use crate::fem::{BoundaryCondition, Circuit, Formulation, Problem, RegionSpec};
    let mut p = Problem::new(Formulation::Planar { depth: 0.1 }, order)
        .region("air", RegionSpec::air())
        .region("gap", RegionSpec::air())
        .region("coil_l", RegionSpec::air())
        .region("coil_r", RegionSpec::air())
        .region("iron", RegionSpec::nonlinear(iron))
        .circuit(Circuit::new(
            "coil",
            current,
            &[("coil_l", 100.0), ("coil_r", -100.0)],
        ));
    for b in ["xmin", "xmax", "ymin", "ymax"] {
        p = p.boundary(b, BoundaryCondition::Dirichlet(0.0));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(m: &Mesh2d) -> f64 {
        m.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (m.nodes[t[0]], m.nodes[t[1]], m.nodes[t[2]]);
                let d = 0.5 * (b - a).perp(&(c - a));
                assert!(d > 0.0, "clockwise or degenerate triangle");
                d
            })
            .sum()
    }

    #[test]
    fn disk_is_a_valid_polygon_triangulation() {
        for polar in [None, Some(1.0)] {
            let m = disk(&[1.0, 3.0], &["in", "out"], 0.1, polar);
            let n_out = m.boundary_edges.len() as f64;
            let poly = 0.5 * n_out * 9.0 * (2.0 * PI / n_out).sin();
            assert!(
                (area(&m) - poly).abs() < 1e-9 * poly,
                "{} vs {}",
                area(&m),
                poly
            );
            // Euler: V − E + F = 1 for a disk triangulation.
            let mut edges: Vec<(usize, usize)> = m
                .triangles
                .iter()
                .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
                .map(|(a, b)| (a.min(b), a.max(b)))
                .collect();
            edges.sort_unstable();
            edges.dedup();
            assert_eq!(
                m.nodes.len() as i64 - edges.len() as i64 + m.triangles.len() as i64,
                1
            );
        }
    }

    #[test]
    fn rectangle_area_and_grading() {
        let xs = graded(&[0.0, 1.0, 3.0], &[0.25, 0.5]);
        assert_eq!(xs, vec![0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0]);
        let ys = geometric(0.0, 10.0, 1.0, 1.5);
        assert!((ys[ys.len() - 1] - 10.0).abs() < 1e-15 && ys.windows(2).all(|w| w[1] > w[0]));
        let m = rectangle(&xs, &ys, &["a"], |_| 0);
        assert!((area(&m) - 30.0).abs() < 1e-12);
    }
}
