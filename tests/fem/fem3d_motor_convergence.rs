//! Mesh convergence of the SPEC §4.2 motor's magnet torque (P1, linear cover μr = 10 so
//! that three CI-cheap meshes are already asymptotic): the observed order from element
//! sizes 3, 2, 1.5 mm must be that of an energy-type functional of P1 (≈ 2), and the
//! Richardson-extrapolated torque is printed for the record (validation/fem3d.md#convergence-order-test-with-a-linear-cover).

use fluxmap::fem::{Order, SolveOptions};
use fluxmap::magnet::{CoverMaterial, MotorGeometry, MotorMagnetics, MotorSweepSolver};

/// Order p with `(h1^p − h2^p)/(h2^p − h3^p) = ratio` (increasing in p), by bisection.
fn observed_order(h: [f64; 3], ratio: f64) -> f64 {
    let g = |p: f64| (h[0].powf(p) - h[1].powf(p)) / (h[1].powf(p) - h[2].powf(p));
    let (mut lo, mut hi) = (0.05, 8.0);
    if !(ratio > g(lo) && ratio < g(hi)) {
        return f64::NAN;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn magnet_torque_converges_at_second_order_under_refinement() {
    let mag = MotorMagnetics {
        magnet_mu_r: 1.05,
        magnet_hc: 994_529.0,
        cover: CoverMaterial::Linear(10.0),
        order: Order::P1,
    };
    let sizes = [3e-3, 2e-3, 1.5e-3];
    let angles = [0.0, 40.0];
    let mut tau = vec![[0.0; 2]; 3];
    for (k, &h) in sizes.iter().enumerate() {
        let g = MotorGeometry {
            mesh_size: h,
            ..MotorGeometry::spec_default()
        };
        let mut s = MotorSweepSolver::new(&g, &mag).unwrap();
        for (j, &a) in angles.iter().enumerate() {
            let t = s.torque_at(0.3, a, &SolveOptions::default()).unwrap();
            tau[k][j] = t.tau_magnet;
            eprintln!(
                "h = {:.1} mm, {} DOFs, theta {a}: tau_magnet {:.6e} N m",
                h * 1e3,
                s.n_dofs(),
                t.tau_magnet
            );
        }
    }
    for (j, &a) in angles.iter().enumerate() {
        let (d1, d2) = (tau[0][j] - tau[1][j], tau[1][j] - tau[2][j]);
        let p = observed_order(sizes, d1 / d2);
        let h3p = sizes[2].powf(p);
        let extrapolated = tau[2][j] - d2 * h3p / (sizes[1].powf(p) - h3p);
        eprintln!("theta {a}: observed order {p:.2}, Richardson tau_magnet {extrapolated:.6e} N m");
        assert!(
            (1.6..=2.6).contains(&p),
            "theta {a}: order {p} from {tau:?}"
        );
        // The finest mesh is within 1 % of the extrapolated value.
        assert!(
            (tau[2][j] - extrapolated).abs() < 0.01 * extrapolated.abs(),
            "theta {a}: {tau:?} → {extrapolated}"
        );
    }
}
