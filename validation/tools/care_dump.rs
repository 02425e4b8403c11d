//! Prints, as JSON on stdout, a set of LQR problems (A, B, Q, R) and fluxmap's CARE solution
//! P and gain K for each, for `validation/lqr_check.py` to compare with python-control.
//!
//! Run: `cargo run --release --example care_dump > systems.json`
//!
//! Systems: a scalar, the double integrator, a 4-mass spring chain (lightly damped, 8 states),
//! seeded random systems (6×2, 10×3; open-loop unstable), and the blimp-like 4-state
//! longitudinal model of SPEC §5 built by hand below.

use fluxmap::blimp::control::care::{eigenvalues, solve_care};
use fluxmap::blimp::control::lqr::{Lqr, bryson_weights};
use nalgebra::DMatrix;
use serde_json::{Value, json};

fn rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!(m.row(i).iter().collect::<Vec<_>>()))
            .collect(),
    )
}

/// splitmix64 mapped to [−1, 1), so the random systems are the same on every machine.
fn random_matrix(seed: &mut u64, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| {
        *seed = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *seed;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    })
}

/// Blimp longitudinal model, state [u, w, q, θ] (m/s, m/s, rad/s, rad), inputs
/// [T_s + T_p, T_v] (N), linearized about hover at φ = θ = 0 (thesis §5.4.1):
/// M ẋ = A_raw x + B_raw τ with
/// M = [[m + k1 m_f, 0, m z_G, 0], [0, m + k2 m_f, 0, 0], [m z_G, 0, I_y + k′ I_f, 0], [0, 0, 0, 1]],
/// A_raw = [[−D_u, 0, 0, −(f_G − f_B)], [0, −D_w, 0, 0], [0, 0, −D_q, −z_G f_G], [0, 0, 1, 0]],
/// B_raw = [[1, 0], [0, 1], [d_z, 0], [0, 0]].
/// SPEC §5 balloon 1: a = 0.4064 m, b = 0.150 m, ρ = 1.2 kg/m³, m = 0.058 kg, z_G = 0.1858 m,
/// I_y = 0.007 kg·m², f_B = 0.3532 N, f_G = m·9.81, D_u = D_w = 0.01 kg/s; Lamb's added mass
/// k1, k2, k′ of the prolate spheroid (SPEC formulas). Not in SPEC, assumed here: pitch damping
/// D_q = 1e-3 N·m·s/rad and thruster depth d_z = z_G (thrusters on the gondola).
fn blimp_longitudinal() -> (DMatrix<f64>, DMatrix<f64>) {
    let (a, b, rho) = (0.4064f64, 0.150f64, 1.2);
    let (m, z_g, i_y, f_b, g) = (0.058, 0.1858, 0.007, 0.3532, 9.81);
    let (d_u, d_w, d_q, d_z) = (0.01, 0.01, 1e-3, 0.1858);
    let m_f = rho * 4.0 / 3.0 * std::f64::consts::PI * a * b * b;
    let e = (1.0 - (b / a).powi(2)).sqrt();
    let l = ((1.0 + e) / (1.0 - e)).ln();
    let alpha0 = 2.0 * (1.0 - e * e) / e.powi(3) * (0.5 * l - e);
    let beta0 = 1.0 / (e * e) - (1.0 - e * e) / (2.0 * e.powi(3)) * l;
    let k1 = alpha0 / (2.0 - alpha0);
    let k2 = beta0 / (2.0 - beta0);
    let kp = e.powi(4) * (beta0 - alpha0)
        / ((2.0 - e * e) * (2.0 * e * e - (2.0 - e * e) * (beta0 - alpha0)));
    let i_f = m_f * (a * a + b * b) / 5.0;
    let f_g = m * g;
    let mass = DMatrix::from_row_slice(
        4,
        4,
        &[
            m + k1 * m_f,
            0.0,
            m * z_g,
            0.0, //
            0.0,
            m + k2 * m_f,
            0.0,
            0.0, //
            m * z_g,
            0.0,
            i_y + kp * i_f,
            0.0, //
            0.0,
            0.0,
            0.0,
            1.0,
        ],
    );
    let a_raw = DMatrix::from_row_slice(
        4,
        4,
        &[
            -d_u,
            0.0,
            0.0,
            -(f_g - f_b), //
            0.0,
            -d_w,
            0.0,
            0.0, //
            0.0,
            0.0,
            -d_q,
            -z_g * f_g, //
            0.0,
            0.0,
            1.0,
            0.0,
        ],
    );
    let b_raw = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 1.0, d_z, 0.0, 0.0, 0.0]);
    let inv = mass.try_inverse().expect("the mass matrix is SPD");
    (&inv * a_raw, inv * b_raw)
}

/// n masses (1 kg) in a chain of springs (1 N/m) and dampers (0.01 N·s/m), force on the last.
fn spring_chain(n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut k = DMatrix::zeros(n, n);
    for i in 0..n {
        k[(i, i)] = if i + 1 < n { 2.0 } else { 1.0 };
        if i + 1 < n {
            k[(i, i + 1)] = -1.0;
            k[(i + 1, i)] = -1.0;
        }
    }
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n))
        .copy_from(&DMatrix::identity(n, n));
    a.view_mut((n, 0), (n, n)).copy_from(&(-&k));
    a.view_mut((n, n), (n, n)).copy_from(&(-&k * 0.01));
    let mut b = DMatrix::zeros(2 * n, 1);
    b[(2 * n - 1, 0)] = 1.0;
    (a, b)
}

/// One LQR problem: name, A, B, Q, R.
type Problem = (
    &'static str,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut systems: Vec<Problem> = Vec::new();
    let one = |x: f64| DMatrix::from_element(1, 1, x);
    systems.push(("scalar", one(1.0), one(1.0), one(1.0), one(1.0)));
    systems.push((
        "double_integrator",
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        DMatrix::identity(2, 2),
        one(1.0),
    ));
    let (a, b) = spring_chain(4);
    systems.push(("spring_chain_4", a, b, DMatrix::identity(8, 8), one(0.1)));
    let mut seed = 20261215u64;
    for (name, n, m) in [("random_6x2", 6, 2), ("random_10x3", 10, 3)] {
        let a = random_matrix(&mut seed, n, n) * 1.5;
        let b = random_matrix(&mut seed, n, m);
        let c = random_matrix(&mut seed, n / 2, n);
        let l = random_matrix(&mut seed, m, m);
        let r = &l * l.transpose() + DMatrix::identity(m, m) * 0.1;
        systems.push((name, a, b, c.transpose() * c, r));
    }
    // Bryson: |u|, |w| ≤ 0.5 m/s, |q| ≤ 0.5 rad/s, |θ| ≤ 0.2 rad; |T_s + T_p|, |T_v| ≤ 0.1 N.
    let (a, b) = blimp_longitudinal();
    let (q, r) = bryson_weights(&[0.5, 0.5, 0.5, 0.2], &[0.1, 0.1])?;
    systems.push(("blimp_longitudinal", a, b, q, r));

    let mut out = Vec::new();
    for (name, a, b, q, r) in systems {
        let lqr = Lqr::new(&a, &b, &q, &r).map_err(|e| format!("{name}: {e}"))?;
        // The solver statistics (the gain's design repeats the same solve).
        let care = solve_care(&a, &b, &q, &r)?;
        let eig: Vec<[f64; 2]> = lqr
            .closed_loop_eigenvalues
            .iter()
            .map(|z| [z.re, z.im])
            .collect();
        let open: Vec<[f64; 2]> = eigenvalues(&a)?.iter().map(|z| [z.re, z.im]).collect();
        out.push(json!({
            "name": name,
            "A": rows(&a), "B": rows(&b), "Q": rows(&q), "R": rows(&r),
            "P": rows(&lqr.p), "K": rows(&lqr.k),
            "relative_residual": lqr.relative_residual,
            "sign_iterations": care.sign_iterations,
            "newton_steps": care.newton_steps,
            "open_loop_eigenvalues": open,
            "closed_loop_eigenvalues": eig,
        }));
    }
    println!("{}", serde_json::to_string_pretty(&Value::Array(out))?);
    Ok(())
}
