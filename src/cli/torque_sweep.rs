//! `fluxmap torque-sweep`: τ(θ) of the SPEC §4.2 motor by 3-D FEM over fields and
//! geometries (the workflow is `study::torque_sweep`), written in the sweep format that
//! `fluxmap dipole-fit` reads (`io::files::torque_sweep`).

use anyhow::Result;
use serde_json::{Value, json};

use super::progress::with_progress;
use super::{SolverChoice, TorqueSweepArgs};
use crate::fem::SolveOptions;
use crate::fem::three::BasisSolve;
use crate::io::files::motor3d_toml::SweepOverrides;
use crate::magnet::SweepPath;
use crate::study::torque_sweep::{TorqueSweepRequest, TorqueSweepRun, run_torque_sweep};

pub(super) fn torque_sweep(a: TorqueSweepArgs) -> Result<()> {
    let req = TorqueSweepRequest {
        motor: a.motor.clone(),
        overrides: SweepOverrides {
            fields_t: a.field.clone(),
            angles: a.angles.clone(),
            r_m_mm: a.r_m.clone(),
            l_m_mm: a.l_m.clone(),
            order: a.order,
            mesh_size_mm: a.mesh_size,
        },
        solve: SolveOptions {
            tolerance: a.tolerance,
            linear_solver: a.linear_solver.solver(),
            ..SolveOptions::default()
        },
        path: match a.solver {
            SolverChoice::Auto => SweepPath::Auto,
            SolverChoice::PerAngle => SweepPath::PerAngle,
        },
        out: Some(a.out.clone()),
        csv: a.csv.clone(),
        plot: a.plot.clone(),
    };
    let run = with_progress("torque-sweep", |progress| run_torque_sweep(&req, progress))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary(&a, &run))?);
    } else {
        eprintln!(
            "torque-sweep: {} geometries × {} fields × {} angles = {} solves, max |τ_total − τ_M×B| = {:.3e} N·m → {}",
            run.geometries.len(),
            run.spec.fields_t.len(),
            run.spec.angles_deg.len(),
            run.n_solves(),
            run.max_abs_total_minus_mxb_n_m(),
            a.out.display()
        );
    }
    Ok(())
}

/// The `--json` summary.
fn summary(a: &TorqueSweepArgs, run: &TorqueSweepRun) -> Value {
    let spec = &run.spec;
    let geometries: Vec<Value> = run
        .geometries
        .iter()
        .map(|r| {
            let t = &r.timings;
            let iterations: Vec<Vec<usize>> = r
                .points
                .chunks(spec.angles_deg.len())
                .map(|c| c.iter().map(|p| p.newton_iterations).collect())
                .collect();
            let residuals: Vec<Vec<f64>> = r
                .points
                .chunks(spec.angles_deg.len())
                .map(|c| c.iter().map(|p| p.residual).collect())
                .collect();
            json!({
                "r_m_mm": r.r_m_mm, "l_m_mm": r.l_m_mm, "n_dofs": r.n_dofs, "n_tets": r.n_tets,
                "wall_s": r.wall_s, "solver": r.solver_path(),
                "basis_solves": basis_json(&r.basis),
                "newton_iterations": iterations, "final_residuals": residuals,
                "max_final_residual": r.points.iter().map(|p| p.residual).fold(0.0, f64::max),
                "timings_s": { "setup": t.setup, "assembly": t.assembly, "symbolic": t.symbolic,
                    "numeric": t.numeric, "solve": t.solve, "n_assemblies": t.n_assemblies,
                    "n_factorizations": t.n_factorizations,
                    "n_pcg_iterations": t.n_pcg_iterations,
                    "preconditioner": t.preconditioner,
                    "n_preconditioner_setups": t.n_preconditioner_setups },
            })
        })
        .collect();
    json!({
        "motor": a.motor.display().to_string(),
        "solver_option": match a.solver {
            SolverChoice::Auto => "auto",
            SolverChoice::PerAngle => "per-angle",
        },
        "out": a.out.display().to_string(),
        "csv": a.csv.as_ref().map(|p| p.display().to_string()),
        "plot": a.plot.as_ref().map(|p| p.display().to_string()),
        "fields_T": spec.fields_t,
        "angles_deg": spec.angles_deg,
        "order": spec.magnetics.order.degree(),
        "mesh_size_mm": spec.geometries.first().map(|g| g.mesh_size * 1e3),
        "wall_layers": spec.geometries.first().map(|g| g.wall_layers),
        "n_solves": run.n_solves(),
        "max_abs_total_minus_mxb_Nm": run.max_abs_total_minus_mxb_n_m(),
        "geometries": geometries,
    })
}

/// The basis solves of superposition (empty for Newton per angle).
fn basis_json(basis: &[BasisSolve]) -> Value {
    basis
        .iter()
        .map(|s| {
            json!({
                "applied_B_T_mesh_frame": s.applied_b.as_slice(),
                "newton_iterations": s.newton.iterations,
                "factorizations": s.newton.factorizations,
                "linear_solver": s.newton.linear_solver.map(|l| l.name()),
                "pcg_iterations": s.newton.pcg_iterations,
                "linear_residuals": s.newton.linear_residuals,
                "final_residual": s.newton.residual_history.last().copied().unwrap_or(0.0),
            })
        })
        .collect()
}
