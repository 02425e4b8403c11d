//! Coaxial motor models and the sphere model: exact part volumes and surfaces, conforming
//! tagged interfaces (also between touching parts and around enclosed air), quality,
//! the default sector count, and every validation error.

use crate::mesh3d_common as common;

use common::*;
use fluxmap::mesh::{
    CoaxialModel, CoaxialPart, MeshError, MeshQuality3d, sphere_meridian, sphere_mesh,
};
use std::f64::consts::{PI, TAU};

/// n sin(2π/n): the n-gon's area over r² / 2 · 2 (the polygonal revolution factor).
fn ngon(n: usize) -> f64 {
    n as f64 * (TAU / n as f64).sin()
}

#[test]
fn spec_motor_mesh() {
    let model = spec_motor(2.0);
    let n = model.n_phi();
    assert_eq!(n, 32, "⌈2π·10 mm / 2 mm⌉ = 32");
    let mer = model.meridian().unwrap();
    let m = model.mesh().unwrap();
    check_topology(&m, "outer");
    assert_eq!(m.region_names, vec!["magnet", "cover", "air"]);
    assert_eq!(m.boundary_names, vec!["outer", "magnet|air", "cover|air"]);
    let vols = region_volumes(&m);
    let want = revolved_volumes(&mer, n);
    for r in 0..3 {
        assert!(rel(vols[r], want[r]) < 1e-12);
    }
    // Parts: exact n-gon cylinders.
    let magnet = ngon(n) * 0.5 * 5e-3f64.powi(2) * 20e-3;
    let cover = ngon(n) * 0.5 * (10e-3f64.powi(2) - 9e-3f64.powi(2)) * 30e-3;
    assert!(rel(vols[0], magnet) < 1e-12, "{} vs {magnet}", vols[0]);
    assert!(rel(vols[1], cover) < 1e-12);
    // The air sphere: below the ball (chords in r–z and in φ), close to it.
    let ball = 4.0 / 3.0 * PI * 0.3f64.powi(3);
    let total: f64 = vols.iter().sum();
    assert!(total < ball && total > 0.97 * ball, "{total} vs {ball}");
    // Interfaces enclose their part with outward normals (⅓∮x·n dA = V); areas exact.
    let (area, flux) = surface_stats(&m, "magnet|air");
    assert!(rel(flux, vols[0]) < 1e-12);
    let s = (PI / n as f64).sin();
    let lateral = |r: f64, l: f64| n as f64 * 2.0 * r * s * l;
    let disk = |r: f64| 0.5 * ngon(n) * r * r;
    assert!(rel(area, lateral(5e-3, 20e-3) + 2.0 * disk(5e-3)) < 1e-12);
    let (area, flux) = surface_stats(&m, "cover|air");
    assert!(rel(flux, vols[1]) < 1e-12);
    let ring = disk(10e-3) - disk(9e-3);
    assert!(
        rel(
            area,
            lateral(10e-3, 30e-3) + lateral(9e-3, 30e-3) + 2.0 * ring
        ) < 1e-12
    );
    let (_, flux) = surface_stats(&m, "outer");
    assert!(rel(flux, total) < 1e-12);
    let q = MeshQuality3d::of(&m);
    assert_eq!(q.inverted, 0);
    assert!(rel(q.total_volume, total) < 1e-12);
    println!("{q}");
}

#[test]
fn air_is_finer_near_the_motor_and_graded_outward() {
    let model = spec_motor(1.0);
    let mer = model.meridian().unwrap();
    let air = mer.region_names.iter().position(|n| n == "air").unwrap() as u32;
    // Largest air edge within the near layer, and at 0.2–0.3 m.
    let (mut near, mut far) = (0.0f64, 0.0f64);
    for (t, tri) in mer.triangles.iter().enumerate() {
        if mer.triangle_region[t] != air {
            continue;
        }
        let p = tri.map(|i| mer.nodes[i]);
        let c = [
            (p[0][0] + p[1][0] + p[2][0]) / 3.0,
            (p[0][1] + p[1][1] + p[2][1]) / 3.0,
        ];
        let e = (0..3)
            .map(|k| {
                let (a, b) = (p[k], p[(k + 1) % 3]);
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max);
        if c[0] < 12e-3 && c[1].abs() < 17e-3 {
            near = near.max(e);
        } else if c[0].hypot(c[1]) > 0.2 {
            far = far.max(e);
        }
    }
    println!("largest air edge: near layer {near:.3e} m, beyond 0.2 m {far:.3e} m");
    // Refinement keeps edges within ~1.5 h of the target (Ruppert area criterion).
    assert!(near < 1.6 * model.air_size_near, "{near}");
    assert!(
        far > 5.0 * model.air_size_near && far < 2.0 * model.air_size_far,
        "{far}"
    );
}

/// A capped cover: a tube with end disks touching it, enclosing an air pocket around the
/// magnet (two air faces in the meridian: the pocket must be found and labelled).
#[test]
fn touching_parts_and_enclosed_air() {
    let h = 1.5e-3;
    let parts = vec![
        CoaxialPart::new("magnet", 0.0, 5e-3, -10e-3, 10e-3, h),
        CoaxialPart::new("cover", 9e-3, 10e-3, -15e-3, 15e-3, h),
        CoaxialPart::new("cap_top", 0.0, 10e-3, 15e-3, 16e-3, h),
        CoaxialPart::new("cap_bottom", 0.0, 10e-3, -16e-3, -15e-3, h),
    ];
    let mut model = CoaxialModel::new(parts, 0.1);
    model.n_phi = Some(24);
    model.air_size_far = 20e-3;
    let mer = model.meridian().unwrap();
    let m = model.mesh().unwrap();
    check_topology(&m, "outer");
    for tag in [
        "cover|cap_top",
        "cover|cap_bottom",
        "magnet|air",
        "cover|air",
        "cap_top|air",
    ] {
        assert!(
            m.boundary_index(tag).is_some(),
            "{tag} missing: {:?}",
            m.boundary_names
        );
    }
    let vols = region_volumes(&m);
    let want = revolved_volumes(&mer, 24);
    let f = ngon(24) * 0.5;
    let exact = [
        f * 25e-6 * 20e-3,
        f * (100e-6 - 81e-6) * 30e-3,
        f * 100e-6 * 1e-3,
        f * 100e-6 * 1e-3,
    ];
    for r in 0..4 {
        assert!(rel(vols[r], want[r]) < 1e-12);
        assert!(
            rel(vols[r], exact[r]) < 1e-12,
            "{}: {} vs {}",
            m.region_names[r],
            vols[r],
            exact[r]
        );
    }
    // The cover's top annulus touches the cap: area of the n-gon ring 9–10 mm.
    let (area, _) = surface_stats(&m, "cover|cap_top");
    assert!(rel(area, f * (100e-6 - 81e-6)) < 1e-12, "{area}");
    // Air inside the capped cover: the pocket between magnet and cover is meshed as air.
    let air = m.region_index("air").unwrap() as u32;
    let pocket: f64 = (0..m.tets.len())
        .filter(|&t| m.tet_region[t] == air)
        .filter(|&t| {
            let c = m.tets[t].map(|i| m.nodes[i]);
            let z = (c[0][2] + c[1][2] + c[2][2] + c[3][2]) / 4.0;
            let r = c.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
            z.abs() < 15e-3 && r <= 9e-3 * (1.0 + 1e-12)
        })
        .map(|t| m.tet_volume(t))
        .sum();
    let pocket_exact = f * 81e-6 * 30e-3 - exact[0];
    assert!(
        rel(pocket, pocket_exact) < 1e-9,
        "{pocket} vs {pocket_exact}"
    );
}

#[test]
fn default_sector_count() {
    let mut model = spec_motor(1.0);
    assert_eq!(model.n_phi(), 64); // ⌈2π·10/1⌉ = 63 → 64
    model.parts[1].mesh_size = 0.5e-3;
    assert_eq!(model.n_phi(), 128); // 126 → 128
    model.parts.remove(1);
    model.parts[0].mesh_size = 5e-3;
    assert_eq!(model.n_phi(), 16); // 7 → 8 → at least 16
    model.n_phi = Some(9);
    assert_eq!(model.n_phi(), 9);
}

#[test]
fn sphere_model() {
    let (a, big_r, n) = (0.1, 0.5, 24);
    let mer = sphere_meridian(a, big_r, 0.02, 0.08).unwrap();
    let m = sphere_mesh(a, big_r, 0.02, 0.08, n).unwrap();
    check_topology(&m, "outer");
    assert_eq!(m.region_names, vec!["sphere", "air"]);
    assert_eq!(m.boundary_names, vec!["outer", "sphere|air"]);
    let vols = region_volumes(&m);
    let want = revolved_volumes(&mer, n);
    assert!(rel(vols[0], want[0]) < 1e-12 && rel(vols[1], want[1]) < 1e-12);
    let ball = 4.0 / 3.0 * PI * a.powi(3);
    assert!(
        vols[0] < ball && vols[0] > 0.97 * ball,
        "{} vs {ball}",
        vols[0]
    );
    let (_, flux) = surface_stats(&m, "sphere|air");
    assert!(rel(flux, vols[0]) < 1e-12);
    // Nodes of the sphere's surface lie on it.
    let tag = m.boundary_index("sphere|air").unwrap() as u32;
    for f in m.boundary_faces.iter().filter(|f| f.tag == tag) {
        for &i in &f.nodes {
            assert!((m.nodes[i].norm() - a).abs() < 1e-12 * a);
        }
    }
    assert!(matches!(
        sphere_meridian(0.1, 0.1, 0.01, 0.02),
        Err(MeshError::BadOption {
            name: "outer_radius",
            ..
        })
    ));
    assert!(matches!(
        sphere_meridian(0.1, 0.5, -0.01, 0.02),
        Err(MeshError::BadOption {
            name: "h_inner",
            ..
        })
    ));
}

fn err(model: &CoaxialModel) -> (MeshError, String) {
    let e = model.mesh().unwrap_err();
    let s = e.to_string();
    (e, s)
}

#[test]
fn bad_parts_name_the_part_and_key() {
    type Case = (&'static str, fn(&mut CoaxialPart), &'static str);
    let cases: [Case; 8] = [
        ("r_inner", |p| p.r_inner = -1e-3, "r_inner = -0.001"),
        ("r_outer", |p| p.r_outer = 0.0, "r_outer = 0"),
        ("r_outer", |p| p.r_outer = p.r_inner, "larger than r_inner"),
        ("z_max", |p| p.z_max = p.z_min, "larger than z_min"),
        ("z_min", |p| p.z_min = f64::NAN, "z_min = NaN"),
        ("z_max", |p| p.z_max = f64::INFINITY, "z_max = inf"),
        ("mesh_size", |p| p.mesh_size = 0.0, "mesh_size = 0"),
        ("mesh_size", |p| p.mesh_size = -1e-3, "positive"),
    ];
    for (key, change, text) in cases {
        let mut model = spec_motor(2.0);
        change(&mut model.parts[1]);
        let (e, s) = err(&model);
        assert!(
            matches!(&e, MeshError::BadPart { part, key: k, .. } if part == "cover" && *k == key),
            "{e:?}"
        );
        assert!(s.contains("'cover'") && s.contains(text), "{s}");
    }
}

#[test]
fn overlapping_parts_are_named() {
    let mut model = spec_motor(2.0);
    model.parts[0].r_outer = 9.5e-3;
    let (e, s) = err(&model);
    assert!(matches!(e, MeshError::PartsOverlap { .. }), "{e:?}");
    assert!(s.contains("'magnet'") && s.contains("'cover'"), "{s}");
    // A disk overlapping the tube's end.
    let mut model = spec_motor(2.0);
    model
        .parts
        .push(CoaxialPart::new("cap", 0.0, 10e-3, 14e-3, 16e-3, 2e-3));
    let (_, s) = err(&model);
    assert!(s.contains("'cover' and 'cap' overlap"), "{s}");
    // Touching is fine; nearly touching is refused.
    let mut model = spec_motor(2.0);
    model
        .parts
        .push(CoaxialPart::new("cap", 0.0, 10e-3, 15e-3, 16e-3, 2e-3));
    model.mesh().unwrap();
    model.parts[2].z_min = 15e-3 + 1e-13;
    let (e, s) = err(&model);
    assert!(matches!(e, MeshError::PartsNearlyTouch { .. }), "{e:?}");
    assert!(
        s.contains("'cover' (z_max") && s.contains("'cap' (z_min"),
        "{s}"
    );
}

#[test]
fn bad_model_keys() {
    let mut model = spec_motor(2.0);
    model.outer_radius = 0.03;
    let (e, s) = err(&model);
    assert!(
        matches!(&e, MeshError::OuterTooClose { part, .. } if part == "cover"),
        "{e:?}"
    );
    assert!(s.contains("outer_radius"), "{s}");
    model.outer_radius = -1.0;
    assert!(matches!(
        err(&model).0,
        MeshError::BadOption {
            name: "outer_radius",
            ..
        }
    ));
    let mut model = spec_motor(2.0);
    model.air_size_far = 1e-3;
    assert!(matches!(
        err(&model).0,
        MeshError::BadOption {
            name: "air_size_far",
            ..
        }
    ));
    let mut model = spec_motor(2.0);
    model.air_size_near = 0.2;
    model.air_size_far = 0.3;
    assert!(matches!(
        err(&model).0,
        MeshError::BadOption {
            name: "air_size_near",
            ..
        }
    ));
    let mut model = spec_motor(2.0);
    model.grading = 0.9;
    assert!(matches!(
        err(&model).0,
        MeshError::BadOption {
            name: "grading",
            ..
        }
    ));
    let mut model = spec_motor(2.0);
    model.n_phi = Some(2);
    assert!(matches!(
        err(&model).0,
        MeshError::BadOption { name: "n_phi", .. }
    ));
    let model = CoaxialModel::new(vec![], 1.0);
    assert!(matches!(
        err(&model).0,
        MeshError::BadOption { name: "parts", .. }
    ));
    for (name, reason) in [
        ("air", "air"),
        ("a|b", "'|'"),
        ("", "empty"),
        ("magnet", "same name"),
    ] {
        let mut model = spec_motor(2.0);
        model.parts[1].name = name.into();
        let (e, s) = err(&model);
        assert!(
            matches!(e, MeshError::BadPartName { index: 1, .. }),
            "{e:?}"
        );
        assert!(s.contains(reason), "{s}");
    }
    let mut model = spec_motor(2.0);
    model.parts.remove(0);
    model.parts[0].r_inner = 1e-12;
    let (_, s) = err(&model);
    assert!(s.contains("nearly on the axis"), "{s}");
}
