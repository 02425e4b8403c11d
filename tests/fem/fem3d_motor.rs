//! The SPEC §4.2 motor by 3-D FEM (coarse, linear cover for speed): the far-field condition
//! makes the torque independent of the outer radius, the parts add up to the total, and the
//! total equals ∫ M × B_a dV.

use fluxmap::fem::{Order, SolveOptions};
use fluxmap::magnet::{CoverMaterial, MotorGeometry, MotorMagnetics, MotorSweepSolver};

fn magnetics() -> MotorMagnetics {
    MotorMagnetics {
        magnet_mu_r: 1.05,
        magnet_hc: 994_529.0,
        cover: CoverMaterial::Linear(1000.0),
        order: Order::P1,
    }
}

#[test]
fn motor_torque_is_independent_of_the_outer_radius_and_consistent() {
    let mut res = Vec::new();
    for r_out in [0.05, 0.1] {
        let g = MotorGeometry {
            mesh_size: 2e-3,
            outer_radius: r_out,
            ..MotorGeometry::spec_default()
        };
        let mut s = MotorSweepSolver::new(&g, &magnetics()).unwrap();
        let t = s.torque_at(0.3, 40.0, &SolveOptions::default()).unwrap();
        eprintln!(
            "R = {r_out} m: {} DOFs, tau magnet {:.5e} cover {:.5e} total {:.5e} MxB {:.5e}",
            s.n_dofs(),
            t.tau_magnet,
            t.tau_cover,
            t.tau_total,
            t.tau_total_mxb
        );
        let scale = t.tau_magnet.abs().max(t.tau_cover.abs());
        assert!((t.tau_magnet + t.tau_cover - t.tau_total).abs() < 0.01 * scale);
        assert!((t.tau_total - t.tau_total_mxb).abs() < 0.03 * scale);
        res.push(t);
    }
    let scale = res[0].tau_magnet.abs().max(res[0].tau_cover.abs());
    assert!(
        (res[0].tau_total - res[1].tau_total).abs() < 0.01 * scale,
        "{res:?}"
    );
    assert!(
        (res[0].tau_magnet - res[1].tau_magnet).abs() < 0.01 * scale,
        "{res:?}"
    );
}

#[test]
fn magnet_inside_cover_is_enforced() {
    let g = MotorGeometry {
        magnet_radius: 9.5e-3,
        ..MotorGeometry::spec_default()
    };
    let e = MotorSweepSolver::new(&g, &magnetics())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("magnet radius") && e.contains("inside the cover"),
        "{e}"
    );
    let g = MotorGeometry {
        cover_length: -1.0,
        ..MotorGeometry::spec_default()
    };
    let e = MotorSweepSolver::new(&g, &magnetics())
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("cover length") && e.contains("positive"), "{e}");
}
