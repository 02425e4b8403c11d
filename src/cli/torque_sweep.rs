//! `fluxmap torque-sweep`: τ(θ) of the SPEC §4.2 motor by 3-D FEM over fields and
//! geometries (the work is in `magnet::torque_sweep`), written in the sweep format that
//! `fluxmap dipole-fit` reads (`io::sweep_io`).

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use serde_json::{Value, json};

use super::progress::points_bar;
use super::{SVG_ESTIMATE_BYTES, SolverChoice, TorqueSweepArgs};
use crate::fem::three::BasisSolve;
use crate::fem::{SolveOptions, Timings};
use crate::io::files::motor3d_toml::{MotorSweepSpec, SweepOverrides, load_motor3d};
use crate::io::formats::atomic::{AtomicFile, RunFiles, Staged, commit_all};
use crate::io::formats::h5write::{AttrValue, H5Dtype, H5Plan, H5Writer};
use crate::magnet::torque_sweep::sweep_result_bytes;
use crate::magnet::{MotorError, MotorSweepSolver, PointSolver, SweepPath, TorquePoint};
use crate::math::budget::MemoryBudget;
use crate::study::plots::{SweepSample, torque_sweep_figure};

/// Output columns, in order: the `sweep_io` FEM columns, then the M × B check and the
/// Newton iteration count (0 for a superposed point; accepted and ignored by the sweep
/// reader).
const COLUMNS: [&str; 9] = [
    "B_T",
    "r_m_mm",
    "l_m_mm",
    "theta_deg",
    "tau_magnet_Nm",
    "tau_cover_Nm",
    "tau_total_Nm",
    "tau_total_mxb_Nm",
    "newton_iterations",
];

/// One geometry's solves and bookkeeping.
struct GeometryRun {
    r_m_mm: f64,
    l_m_mm: f64,
    n_dofs: usize,
    n_tets: usize,
    wall_s: f64,
    timings: Timings,
    points: Vec<TorquePoint>,
    basis: Vec<BasisSolve>,
}

impl GeometryRun {
    /// The output row of point `p` (see [`COLUMNS`]).
    fn row(&self, p: &TorquePoint) -> [f64; 9] {
        [
            p.field_t,
            self.r_m_mm,
            self.l_m_mm,
            p.theta_deg,
            p.tau_magnet,
            p.tau_cover,
            p.tau_total,
            p.tau_total_mxb,
            p.newton_iterations as f64,
        ]
    }
}

fn check_rows(budget: &MemoryBudget, rows: u64) -> Result<()> {
    budget.check(
        &format!("{rows} sweep points"),
        sweep_result_bytes(rows),
        "`--angles` (or [sweep] angles, fields_T, r_m_mm, l_m_mm)",
    )?;
    Ok(())
}

/// Refuses a sweep whose result rows or concurrent FEM solves exceed the memory budget,
/// before meshing.
fn check_memory(spec: &MotorSweepSpec) -> Result<()> {
    let budget = MemoryBudget::global();
    let rows = [
        spec.geometries.len(),
        spec.fields_t.len(),
        spec.angles_deg.len(),
    ]
    .iter()
    .fold(1u64, |n, &k| n.saturating_mul(k as u64));
    check_rows(&budget, rows)?;
    let concurrent = spec.geometries.len().min(rayon::current_num_threads()) as u64;
    let mut per_geometry = 0u64;
    for g in &spec.geometries {
        per_geometry = per_geometry.max(g.estimate_bytes(spec.magnetics.order)?);
    }
    budget.check(
        &format!("{concurrent} concurrent 3-D FEM solves"),
        per_geometry.saturating_mul(concurrent),
        "`--mesh-size` (or [mesh] size_mm) and the number of geometries",
    )?;
    Ok(())
}

pub(super) fn torque_sweep(a: TorqueSweepArgs) -> Result<()> {
    if !(a.tolerance > 0.0 && a.tolerance < 0.1) {
        bail!(
            "--tolerance must be a relative residual in (0, 0.1), got {}",
            a.tolerance
        );
    }
    let mut files = RunFiles::new();
    files.input("motor", &a.motor)?;
    let overrides = SweepOverrides {
        fields_t: a.field.clone(),
        angles: a.angles.clone(),
        r_m_mm: a.r_m.clone(),
        l_m_mm: a.l_m.clone(),
        order: a.order,
        mesh_size_mm: a.mesh_size,
    };
    let spec = load_motor3d(&a.motor, &overrides)?;
    for (key, path) in &spec.referenced_files {
        files.input(&format!("`{key}` in {}", a.motor.display()), path)?;
    }
    let rows = (spec.geometries.len() * spec.fields_t.len() * spec.angles_deg.len()) as u64;
    files.output(
        "--out",
        &a.out,
        rows.saturating_mul(8 * COLUMNS.len() as u64) + (1 << 16),
    )?;
    if let Some(p) = &a.csv {
        files.output("--csv", p, rows.saturating_mul(24 * COLUMNS.len() as u64))?;
    }
    if let Some(p) = &a.plot {
        files.output("--plot", p, SVG_ESTIMATE_BYTES)?;
    }
    check_memory(&spec)?;
    // Checked before the solves, so that an unwritable output fails in seconds.
    files.check()?;
    let per_geometry = spec.fields_t.len() * spec.angles_deg.len();
    let bar = points_bar(
        (per_geometry * spec.geometries.len()) as u64,
        "torque-sweep",
    );
    let opts = SolveOptions {
        tolerance: a.tolerance,
        linear_solver: a.linear_solver.solver(),
        ..SolveOptions::default()
    };
    let path = match a.solver {
        SolverChoice::Auto => SweepPath::Auto,
        SolverChoice::PerAngle => SweepPath::PerAngle,
    };
    let runs = spec
        .geometries
        .par_iter()
        .zip(&spec.geometry_mm)
        .map(|(g, &(r_m_mm, l_m_mm))| {
            let start = Instant::now();
            let mut solver = MotorSweepSolver::new(g, &spec.magnetics)?;
            let sweep =
                solver.sweep(&spec.fields_t, &spec.angles_deg, &opts, path, || bar.inc(1))?;
            Ok(GeometryRun {
                r_m_mm,
                l_m_mm,
                n_dofs: solver.n_dofs(),
                n_tets: solver.n_tets(),
                wall_s: start.elapsed().as_secs_f64(),
                timings: solver.solver().timings(),
                points: sweep.points,
                basis: sweep.basis,
            })
        })
        .collect::<Result<Vec<GeometryRun>, MotorError>>();
    bar.finish_and_clear();
    let runs = runs.with_context(|| format!("solving {}", a.motor.display()))?;

    let rows: Vec<[f64; 9]> = runs
        .iter()
        .flat_map(|r| r.points.iter().map(|p| r.row(p)))
        .collect();
    let mut staged = vec![
        h5_writer(&a.out, &spec, &rows)?
            .stage()
            .with_context(|| format!("writing {}", a.out.display()))?,
    ];
    if let Some(p) = &a.csv {
        staged.push(csv_file(p, &rows).with_context(|| format!("writing {}", p.display()))?);
    }
    if let Some(p) = &a.plot {
        let title = format!("torque-sweep {}", a.motor.display());
        let svg = torque_sweep_figure(&title, &samples(&runs)).to_svg()?;
        let mut f = AtomicFile::create(p).with_context(|| format!("writing {}", p.display()))?;
        f.write_all(svg.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
        staged.push(
            f.stage()
                .with_context(|| format!("writing {}", p.display()))?,
        );
    }
    commit_all(staged)?;
    let summary = summary(&a, &spec, &runs);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        eprintln!(
            "torque-sweep: {} geometries × {} fields × {} angles = {} solves, max |τ_total − τ_M×B| = {:.3e} N·m → {}",
            runs.len(),
            spec.fields_t.len(),
            spec.angles_deg.len(),
            rows.len(),
            summary["max_abs_total_minus_mxb_Nm"]
                .as_f64()
                .unwrap_or(f64::NAN),
            a.out.display()
        );
    }
    Ok(())
}

/// Every solved point, for the plot.
fn samples(runs: &[GeometryRun]) -> Vec<SweepSample> {
    runs.iter()
        .flat_map(|r| {
            r.points.iter().map(|p| SweepSample {
                field_t: p.field_t,
                r_m_mm: r.r_m_mm,
                l_m_mm: r.l_m_mm,
                theta_deg: p.theta_deg,
                tau_magnet_n_m: p.tau_magnet,
                tau_cover_n_m: p.tau_cover,
                tau_total_n_m: p.tau_total,
            })
        })
        .collect()
}

/// The HDF5 sweep with every column written, ready to be committed by `finish`.
fn h5_writer(path: &std::path::Path, spec: &MotorSweepSpec, rows: &[[f64; 9]]) -> Result<H5Writer> {
    let ctx = || format!("writing {}", path.display());
    let mut plan = H5Plan::new();
    let ids = COLUMNS
        .iter()
        .map(|n| plan.add_dataset(&format!("/{n}"), &[rows.len()], H5Dtype::F64))
        .collect::<Result<Vec<_>, _>>()
        .with_context(ctx)?;
    plan.set_attr("/", "source_toml", AttrValue::Str(spec.source_toml.clone()))
        .with_context(ctx)?;
    let w = H5Writer::create(path, &plan).with_context(ctx)?;
    for (c, id) in ids.iter().enumerate() {
        let column: Vec<f64> = rows.iter().map(|r| r[c]).collect();
        w.write_all(*id, &column).with_context(ctx)?;
    }
    Ok(w)
}

/// The CSV sweep, written but not yet committed.
fn csv_file(path: &std::path::Path, rows: &[[f64; 9]]) -> std::io::Result<Staged> {
    let mut f = AtomicFile::create(path)?;
    writeln!(f, "{}", COLUMNS.join(","))?;
    for r in rows {
        let cells: Vec<String> = r.iter().map(|v| v.to_string()).collect();
        writeln!(f, "{}", cells.join(","))?;
    }
    f.stage()
}

/// The `--json` summary (also the source of the text line's M × B check).
fn summary(a: &TorqueSweepArgs, spec: &MotorSweepSpec, runs: &[GeometryRun]) -> Value {
    let max_mxb = runs
        .iter()
        .flat_map(|r| &r.points)
        .map(|p| (p.tau_total - p.tau_total_mxb).abs())
        .fold(0.0, f64::max);
    let geometries: Vec<Value> = runs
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
                "wall_s": r.wall_s, "solver": solver_path(&r.points),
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
        "n_solves": runs.iter().map(|r| r.points.len()).sum::<usize>(),
        "max_abs_total_minus_mxb_Nm": max_mxb,
        "geometries": geometries,
    })
}

/// The path that produced a geometry's points: `"superposition"`, `"newton"`, or
/// `"superposition+newton"` when some superposed points fell back to Newton.
fn solver_path(points: &[TorquePoint]) -> &'static str {
    let sup = points
        .iter()
        .filter(|p| p.solver == PointSolver::Superposition)
        .count();
    match sup {
        0 => PointSolver::Newton.name(),
        n if n == points.len() => PointSolver::Superposition.name(),
        _ => "superposition+newton",
    }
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
