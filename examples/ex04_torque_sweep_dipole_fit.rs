//! # Example 4: a 3-D torque sweep of the motor and its equivalent-dipole fit
//!
//! The `fluxmap torque-sweep` + `fluxmap dipole-fit` workflow through the library: load the
//! shipped SPEC §4.2 motor `meshes/motor-cst.toml` (N42 rotor magnet in a nonlinear steel
//! cover tube) with [`load_motor3d`], coarsened to P1 elements of 4 mm, sweep the motor
//! angle θ (degrees, from the field direction +y towards +x) in a uniform 0.3 T field with
//! [`MotorSweepSolver::sweep`] (3-D total scalar potential FEM, Newton per angle for the
//! nonlinear cover, torques τ_z in N·m by the eggshell Maxwell stress), then fit the
//! two-dipole model of [`fluxmap::magnet::model`] to the total torque with [`fit_total`].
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
use fluxmap::io::files::motor3d_toml::{SweepOverrides, load_motor3d};
use fluxmap::magnet::{
    LsqFit, LsqOptions, MotorSweepSolver, RowUnit, SweepOptions, SweepPath, SweepRow, TorquePoint,
    TorqueSweep, fit_total,
};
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
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/motor-cst.toml");
    let overrides = SweepOverrides {
        fields_t: Some(vec![0.3]),
        angles: Some("0:315:8".into()),
        order: Some(1),
        mesh_size_mm: Some(4.0),
        ..SweepOverrides::default()
    };
    let spec = load_motor3d(&path, &overrides)?;
    let mut solver = MotorSweepSolver::new(&spec.geometries[0], &spec.magnetics)?;
    let opts = SolveOptions::default();
    let sweep = solver.sweep(
        &spec.fields_t,
        &spec.angles_deg,
        &opts,
        SweepPath::Auto,
        || {},
    )?;
    let rows: Vec<SweepRow> = sweep
        .points
        .iter()
        .enumerate()
        .map(|(line, p)| SweepRow {
            line,
            theta_deg: p.theta_deg,
            tau_total_n_m: p.tau_total,
            tau_magnet_n_m: Some(p.tau_magnet),
            tau_cover_n_m: Some(p.tau_cover),
            field_t: Some(p.field_t),
            r_m_mm: None,
            l_m_mm: None,
        })
        .collect();
    let data = TorqueSweep::from_rows("ex04", RowUnit::Row, &rows, &SweepOptions::default())?;
    let fit = fit_total(&data, &LsqOptions::default())?;
    Ok(Outcome {
        points: sweep.points,
        fit,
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
