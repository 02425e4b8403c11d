//! # Example 4: a 3-D torque sweep of the motor and its equivalent-dipole fit
//!
//! The `fluxmap torque-sweep` + `fluxmap dipole-fit` workflow through the library: sweep the
//! shipped SPEC §4.2 motor `meshes/motor-cst.toml` (N42 rotor magnet in a nonlinear steel
//! cover tube), coarsened to P1 elements of 4 mm, over the motor angle θ (degrees, from the
//! field direction +y towards +x) in a uniform 0.3 T field with [`run_torque_sweep`] (3-D
//! total scalar potential FEM, Newton per angle for the nonlinear cover, torques τ_z in N·m
//! by the eggshell Maxwell stress), then fit the two-dipole model of
//! [`fluxmap::magnet::model`] to the total torque with [`fit_dipoles`].
//!
//! Physics: the rotor's permanent moment m1 ⊥ the motor axis gives
//! τ_magnet = −B m1 cos(θ + δ); the cover's induced moment m2 along the axis, flipping with
//! the sign of the axial field, gives τ_cover = B m2 s(θ) sin θ. At θ = 90° the mirror
//! plane through the motor centre normal to its axis maps the system onto itself with every
//! source reversed, so the total torque vanishes there up to discretisation error; more
//! generally the mirror plane normal to the field maps the motor at θ onto the motor at
//! 180° − θ, so τ(180° − θ) = −τ(θ) for the nonlinear cover too.
//!
//! Run: `cargo run --release --example ex04_torque_sweep_dipole_fit`
use fluxmap::fem::SolveOptions;
use fluxmap::io::files::motor3d_toml::SweepOverrides;
use fluxmap::magnet::{LsqFit, LsqOptions, SweepOptions, SweepPath, TorquePoint};
use fluxmap::study::dipole_fit::{FitChoice, fit_dipoles};
use fluxmap::study::torque_sweep::{TorqueSweepRequest, run_torque_sweep};
use std::path::Path;

/// The sweep points (one field, 8 angles 0°, 45°, …, 315°) and the fit of their totals.
pub struct Outcome {
    /// FEM torques per angle.
    pub points: Vec<TorquePoint>,
    /// Least-squares two-dipole fit of τ_total.
    pub fit: LsqFit,
}

/// Sweep the coarse motor and fit it.
pub fn run() -> Result<Outcome, Box<dyn std::error::Error>> {
    let request = TorqueSweepRequest {
        motor: Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/motor-cst.toml"),
        overrides: SweepOverrides {
            fields_t: Some(vec![0.3]),
            angles: Some("0:315:8".into()),
            order: Some(1),
            mesh_size_mm: Some(4.0),
            ..SweepOverrides::default()
        },
        solve: SolveOptions::default(),
        path: SweepPath::Auto,
        out: None,
        csv: None,
        plot: None,
    };
    let run = run_torque_sweep(&request, &|_, _| {})?;
    let sweep = run.torque_sweep("ex04", &SweepOptions::default())?;
    let fits = fit_dipoles(&sweep, FitChoice::LeastSquares, &LsqOptions::default())?;
    Ok(Outcome {
        points: run.geometries.into_iter().flat_map(|g| g.points).collect(),
        fit: fits.lsq.ok_or("the least-squares fit ran")?,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let o = run()?;
    println!("theta (deg)  tau_magnet (N m)  tau_cover (N m)  tau_total (N m)  fit (N m)");
    let (model, m2) = (o.fit.model(), o.fit.reference().m2_am2.value);
    for p in &o.points {
        let f = model.torque(p.theta_deg, p.field_t, m2);
        println!(
            "{:11.1}  {:+.5e}      {:+.5e}     {:+.5e}     {f:+.5e}",
            p.theta_deg, p.tau_magnet, p.tau_cover, p.tau_total
        );
    }
    println!(
        "m1 = {:.5e} A m^2, offset = {:.3} deg, flip width = {:.4}, m2 = {m2:.5e} A m^2",
        o.fit.m1_am2.value, o.fit.offset_deg.value, o.fit.flip_width.value
    );
    println!("residual RMS = {:.3e} N m", o.fit.residual_rms_n_m);
    Ok(())
}
