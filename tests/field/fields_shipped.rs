//! The shipped magnet models (`fields/*.toml`) parse and do what their comments claim.

use fluxmap::field::FieldSource;
use fluxmap::io::files::source_toml::parse_source_model;
use fluxmap::math::Vec3;
use fluxmap::sources::SourceModel;

fn load(name: &str) -> SourceModel {
    let path = format!("{}/fields/{name}", env!("CARGO_MANIFEST_DIR"));
    parse_source_model(&std::fs::read_to_string(&path).unwrap(), &path).unwrap()
}

fn b_at(m: &SourceModel, p: Vec3) -> Vec3 {
    m.field_and_jacobian(&[p])[0].b
}

#[test]
fn each_fcc_hh_solenoid_gives_4_tesla_at_its_centre_alone() {
    let full = load("fcc-hh.toml");
    for s in &full.solenoids {
        let alone = SourceModel {
            solenoids: vec![s.clone()],
            ..Default::default()
        };
        let b = b_at(&alone, s.center);
        assert!((b.z - 4.0).abs() < 2e-6, "{}: Bz = {} T", s.name, b.z);
        assert!(b.x.abs() < 1e-12 && b.y.abs() < 1e-12);
    }
}

#[test]
fn forward_dipoles_give_4_tesla_metres_along_the_beam() {
    let m = load("fcc-hh-forward-dipoles.toml");
    assert_eq!(m.solenoids.len(), 1);
    assert_eq!(m.polylines.len(), 4);
    let dipoles_only = SourceModel {
        polylines: m.polylines.clone(),
        ..Default::default()
    };
    // ∫ B_y dz on the beam axis over z > 0 (composite Gauss–Legendre, 4 points per 0.1 m to
    // 60 m, then a coarser tail to 2 km; the tail beyond falls off like z⁻³).
    let gl = [
        (-0.861136311594053, 0.347854845137454),
        (-0.339981043584856, 0.652145154862546),
        (0.339981043584856, 0.652145154862546),
        (0.861136311594053, 0.347854845137454),
    ];
    let mut integral = 0.0;
    let mut z0 = 0.0;
    while z0 < 2000.0 {
        let h = if z0 < 60.0 { 0.1 } else { 5.0 };
        for (x, w) in gl {
            let z = z0 + h * (x + 1.0) / 2.0;
            integral += w * h / 2.0 * b_at(&dipoles_only, Vec3::new(0.0, 0.0, z)).y;
        }
        z0 += h;
    }
    // The positive-z dipole gives +4 T·m by construction; the negative-z one (opposite
    // polarity, 28 m away) takes a little off on this half-axis.
    eprintln!("∫By dz over z > 0 = {integral:.4} T·m");
    assert!(
        (integral - 4.0).abs() < 0.1,
        "∫By dz over z > 0 = {integral} T·m"
    );
    let peak = b_at(&dipoles_only, Vec3::new(0.0, 0.0, 14.0)).y;
    assert!(
        peak > 0.5 && peak < 1.5,
        "By at the dipole centre = {peak} T"
    );
}
