//! `fluxmap probe` on a source file with one permanent magnet of each kind: the CSV equals
//! the kernels of `fluxmap::sources::magnet` evaluated here (orientation applied by hand).

use crate::cli_common as common;

use common::{fluxmap, read_csv, stderr};
use fluxmap::math::{Mat3, Vec3};
use fluxmap::sources::{
    cuboid_field_and_jacobian, cylinder_field_and_jacobian, sphere_field_and_jacobian,
};

const MAGNETS: &str = "\
[[cuboid]]
name = \"block\"
position = [0.05, 0.0, 0.0]
dimensions = [0.02, 0.01, 0.005]
polarization = [0.0, 0.0, 1.3]
[[cylinder]]
name = \"disc\"
position = [0.0, 0.05, 0.0]
diameter = 0.02
height = 0.01
polarization = [1.1, 0.0, 0.4]
quaternion = [0.7071067811865476, 0.0, 0.0, 0.7071067811865476]  # 90° about z
[[sphere]]
name = \"ball\"
position = [0.0, 0.0, -0.05]
diameter = 0.01
polarization = [0.0, 0.9, 0.0]
";

#[test]
fn probe_sees_every_magnet_kind() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.toml"), MAGNETS).unwrap();
    let points = [
        Vec3::new(0.01, 0.02, 0.03),
        Vec3::new(0.05, 0.0, 0.001),   // inside the cuboid
        Vec3::new(-0.003, 0.052, 0.0), // inside the cylinder
        Vec3::new(0.2, -0.1, 0.3),
    ];
    let mut csv = String::from("x_m,y_m,z_m\n");
    for p in &points {
        csv += &format!("{:.17e},{:.17e},{:.17e}\n", p.x, p.y, p.z);
    }
    std::fs::write(dir.path().join("p.csv"), csv).unwrap();
    let o = fluxmap(
        &["probe", "m.toml", "--points", "p.csv", "--out", "out.csv"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&dir.path().join("out.csv"));
    assert_eq!(header[3], "Bx_T");
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let q = 2.0 * s * s; // the quaternion's rotation, as parsed: [[1−q, −q, 0], [q, 1−q, 0], [0, 0, 1]]
    let rz = Mat3::new(1.0 - q, -q, 0.0, q, 1.0 - q, 0.0, 0.0, 0.0, 1.0);
    for (p, row) in points.iter().zip(&rows) {
        let (b1, g1) = cuboid_field_and_jacobian(
            &Vec3::new(0.02, 0.01, 0.005),
            &Vec3::new(0.0, 0.0, 1.3),
            &(p - Vec3::new(0.05, 0.0, 0.0)),
        )
        .unwrap();
        let (b2, g2) = cylinder_field_and_jacobian(
            0.02,
            0.01,
            &Vec3::new(1.1, 0.0, 0.4),
            &(rz.transpose() * (p - Vec3::new(0.0, 0.05, 0.0))),
        )
        .unwrap();
        let (b3, g3) = sphere_field_and_jacobian(
            0.01,
            &Vec3::new(0.0, 0.9, 0.0),
            &(p - Vec3::new(0.0, 0.0, -0.05)),
        );
        let b = b1 + rz * b2 + b3;
        let g = g1 + rz * g2 * rz.transpose() + g3;
        for c in 0..3 {
            assert!(
                (row[3 + c] - b[c]).abs() <= 1e-14 * b.norm(),
                "{p:?} B[{c}]: {} vs {}",
                row[3 + c],
                b[c]
            );
        }
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (row[6 + 3 * i + j] - g[(i, j)]).abs() <= 1e-14 * g.norm(),
                    "{p:?} G[{i}][{j}]"
                );
            }
        }
    }
    // inside the cuboid B is of the order of J
    assert!(rows[1][5] > 0.3 && rows[1][5] < 1.3, "{}", rows[1][5]);
}
