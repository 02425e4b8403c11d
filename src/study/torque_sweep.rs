//! `fluxmap torque-sweep` as one call: τ(θ) of the SPEC §4.2 motor by 3-D FEM over the
//! fields and geometries of a motor sweep file ([`run_torque_sweep`]). The inputs, outputs
//! and memory are checked before meshing; geometries run in parallel; the sweep is written
//! in the format `dipole-fit` reads (`io::files::torque_sweep`) and can be fitted in memory
//! ([`TorqueSweepRun::torque_sweep`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::fem::three::BasisSolve;
use crate::fem::{SolveOptions, Timings};
use crate::io::files::motor3d_toml::{Motor3dError, MotorSweepSpec, SweepOverrides, load_motor3d};
use crate::io::files::torque_sweep::{
    SweepWriteError, WrittenRow, sweep_csv_bytes, sweep_h5_bytes, write_sweep_csv, write_sweep_h5,
    written_row,
};
use crate::io::formats::atomic::{CommitError, RunFiles, commit_all};
use crate::io::formats::svg_plot::{Figure, PlotError, SVG_ESTIMATE_BYTES};
use crate::magnet::torque_sweep::sweep_result_bytes;
use crate::magnet::{
    MotorError, MotorSweepSolver, PointSolver, RowUnit, SweepError, SweepOptions, SweepPath,
    SweepRow, TorquePoint, TorqueSweep,
};
use crate::math::budget::{BudgetError, MemoryBudget};
use crate::study::plots::{SweepSample, torque_sweep_figure};

/// What to sweep and where to write it.
#[derive(Debug, Clone)]
pub struct TorqueSweepRequest {
    /// The motor sweep file (TOML, `docs/motor3d-toml.md`).
    pub motor: PathBuf,
    /// Replacements of the file's `[sweep]` and `[mesh]` values.
    pub overrides: SweepOverrides,
    /// Options of every solve; the tolerance must be a relative residual in (0, 0.1).
    pub solve: SolveOptions,
    /// Superposition for a linear cover, or Newton at every point.
    pub path: SweepPath,
    /// The HDF5 sweep (`--out`).
    pub out: Option<PathBuf>,
    /// The CSV sweep (`--csv`).
    pub csv: Option<PathBuf>,
    /// The SVG figure of τ_magnet, τ_cover and τ_total against θ (`--plot`).
    pub plot: Option<PathBuf>,
}

/// Why a sweep failed; nothing is written then.
#[derive(Debug, thiserror::Error)]
pub enum TorqueSweepError {
    /// The solver tolerance is outside (0, 0.1).
    #[error("--tolerance must be a relative residual in (0, 0.1), got {0}")]
    Tolerance(f64),
    /// An input is missing, or an output cannot be written or collides with another file.
    #[error(transparent)]
    Files(#[from] CommitError),
    /// The motor file or an override is invalid.
    #[error(transparent)]
    Motor(#[from] Motor3dError),
    /// The results or the concurrent solves would not fit the memory budget.
    #[error(transparent)]
    Budget(#[from] BudgetError),
    /// A geometry cannot be meshed (found while estimating its memory).
    #[error(transparent)]
    Geometry(MotorError),
    /// Meshing or a solve failed.
    #[error("solving {}: {source}", motor.display())]
    Solve {
        /// The motor file.
        motor: PathBuf,
        /// The library's reason.
        source: MotorError,
    },
    /// A sweep file could not be written.
    #[error(transparent)]
    Write(#[from] SweepWriteError),
    /// The figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// One geometry's solves and bookkeeping.
#[derive(Debug, Clone)]
pub struct GeometryRun {
    /// Magnet radius r_m (mm).
    pub r_m_mm: f64,
    /// Magnet length l_m (mm).
    pub l_m_mm: f64,
    /// Unknowns of the discretization.
    pub n_dofs: usize,
    /// Tetrahedra of the mesh.
    pub n_tets: usize,
    /// Wall time of meshing and solving this geometry (s).
    pub wall_s: f64,
    /// The solver's accumulated timings.
    pub timings: Timings,
    /// The points, fields outer, angles inner.
    pub points: Vec<TorquePoint>,
    /// The basis solves of superposition (empty for Newton per angle).
    pub basis: Vec<BasisSolve>,
}

impl GeometryRun {
    /// The path that produced the points: `"superposition"`, `"newton"`, or
    /// `"superposition+newton"` when some superposed points fell back to Newton.
    pub fn solver_path(&self) -> &'static str {
        let sup = self
            .points
            .iter()
            .filter(|p| p.solver == PointSolver::Superposition)
            .count();
        match sup {
            0 => PointSolver::Newton.name(),
            n if n == self.points.len() => PointSolver::Superposition.name(),
            _ => "superposition+newton",
        }
    }
}

/// A finished sweep: the validated motor file and every geometry's points.
#[derive(Debug, Clone)]
pub struct TorqueSweepRun {
    /// The motor sweep as loaded (fields, angles, geometries, materials).
    pub spec: MotorSweepSpec,
    /// One run per geometry, in the order of `spec.geometries`.
    pub geometries: Vec<GeometryRun>,
}

impl TorqueSweepRun {
    /// The output rows, geometries outer, then fields, then angles.
    pub fn rows(&self) -> Vec<WrittenRow> {
        self.geometries
            .iter()
            .flat_map(|g| g.points.iter().map(|p| written_row(g.r_m_mm, g.l_m_mm, p)))
            .collect()
    }

    /// Every solved point, for the figure.
    pub fn samples(&self) -> Vec<SweepSample> {
        self.geometries
            .iter()
            .flat_map(|g| {
                g.points.iter().map(|p| SweepSample {
                    field_t: p.field_t,
                    r_m_mm: g.r_m_mm,
                    l_m_mm: g.l_m_mm,
                    theta_deg: p.theta_deg,
                    tau_magnet_n_m: p.tau_magnet,
                    tau_cover_n_m: p.tau_cover,
                    tau_total_n_m: p.tau_total,
                })
            })
            .collect()
    }

    /// Number of solved points.
    pub fn n_solves(&self) -> usize {
        self.geometries.iter().map(|g| g.points.len()).sum()
    }

    /// Largest |τ_total − τ_M×B| over the points (N·m): the eggshell torque against the
    /// independent volume integral.
    pub fn max_abs_total_minus_mxb_n_m(&self) -> f64 {
        self.geometries
            .iter()
            .flat_map(|g| &g.points)
            .map(|p| (p.tau_total - p.tau_total_mxb).abs())
            .fold(0.0, f64::max)
    }

    /// The sweep validated as `dipole-fit` reads it from the HDF5 output (row `i` = the
    /// `i`-th point, `origin` names it in messages).
    pub fn torque_sweep(
        &self,
        origin: &str,
        options: &SweepOptions,
    ) -> Result<TorqueSweep, SweepError> {
        let rows: Vec<SweepRow> = self
            .geometries
            .iter()
            .flat_map(|g| g.points.iter().map(move |p| (g, p)))
            .enumerate()
            .map(|(line, (g, p))| SweepRow {
                line,
                theta_deg: p.theta_deg,
                tau_total_n_m: p.tau_total,
                tau_magnet_n_m: Some(p.tau_magnet),
                tau_cover_n_m: Some(p.tau_cover),
                field_t: Some(p.field_t),
                r_m_mm: Some(g.r_m_mm),
                l_m_mm: Some(g.l_m_mm),
            })
            .collect();
        TorqueSweep::from_rows(origin, RowUnit::Row, &rows, options)
    }
}

/// Refuses a sweep whose result rows or concurrent FEM solves exceed the memory budget,
/// before meshing.
fn check_memory(spec: &MotorSweepSpec) -> Result<(), TorqueSweepError> {
    let budget = MemoryBudget::global();
    let rows = [
        spec.geometries.len(),
        spec.fields_t.len(),
        spec.angles_deg.len(),
    ]
    .iter()
    .fold(1u64, |n, &k| n.saturating_mul(k as u64));
    budget.check(
        &format!("{rows} sweep points"),
        sweep_result_bytes(rows),
        "`--angles` (or [sweep] angles, fields_T, r_m_mm, l_m_mm)",
    )?;
    let concurrent = spec.geometries.len().min(rayon::current_num_threads()) as u64;
    let mut per_geometry = 0u64;
    for g in &spec.geometries {
        let bytes = g
            .estimate_bytes(spec.magnetics.order)
            .map_err(TorqueSweepError::Geometry)?;
        per_geometry = per_geometry.max(bytes);
    }
    budget.check(
        &format!("{concurrent} concurrent 3-D FEM solves"),
        per_geometry.saturating_mul(concurrent),
        "`--mesh-size` (or [mesh] size_mm) and the number of geometries",
    )?;
    Ok(())
}

/// Load the motor file, check every input, output and the memory, sweep every geometry
/// (in parallel; `progress(done, total)` counts points), write the requested files together
/// and return the sweep.
pub fn run_torque_sweep(
    req: &TorqueSweepRequest,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<TorqueSweepRun, TorqueSweepError> {
    let tolerance = req.solve.tolerance;
    if !(tolerance > 0.0 && tolerance < 0.1) {
        return Err(TorqueSweepError::Tolerance(tolerance));
    }
    let mut files = RunFiles::new();
    files.input("motor", &req.motor)?;
    let spec = load_motor3d(&req.motor, &req.overrides)?;
    for (key, path) in &spec.referenced_files {
        files.input(&format!("`{key}` in {}", req.motor.display()), path)?;
    }
    let rows = (spec.geometries.len() * spec.fields_t.len() * spec.angles_deg.len()) as u64;
    let outputs: [(&str, &Option<PathBuf>, u64); 3] = [
        ("--out", &req.out, sweep_h5_bytes(rows)),
        ("--csv", &req.csv, sweep_csv_bytes(rows)),
        ("--plot", &req.plot, SVG_ESTIMATE_BYTES),
    ];
    for (label, path, bytes) in outputs {
        if let Some(p) = path {
            files.output(label, p, bytes)?;
        }
    }
    check_memory(&spec)?;
    // Checked before the solves, so that an unwritable output fails in seconds.
    files.check()?;
    let geometries =
        solve_geometries(&spec, req, rows, progress).map_err(|source| TorqueSweepError::Solve {
            motor: req.motor.clone(),
            source,
        })?;
    let run = TorqueSweepRun { spec, geometries };
    write_outputs(&run, req)?;
    Ok(run)
}

/// Every geometry of `spec` swept, in parallel.
fn solve_geometries(
    spec: &MotorSweepSpec,
    req: &TorqueSweepRequest,
    total: u64,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Vec<GeometryRun>, MotorError> {
    let done = AtomicU64::new(0);
    spec.geometries
        .par_iter()
        .zip(&spec.geometry_mm)
        .map(|(g, &(r_m_mm, l_m_mm))| {
            let start = Instant::now();
            let mut solver = MotorSweepSolver::new(g, &spec.magnetics)?;
            let sweep = solver.sweep(
                &spec.fields_t,
                &spec.angles_deg,
                &req.solve,
                req.path,
                || progress(done.fetch_add(1, Ordering::Relaxed) + 1, total),
            )?;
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
        .collect()
}

/// The requested sweep files and figure, committed together.
fn write_outputs(run: &TorqueSweepRun, req: &TorqueSweepRequest) -> Result<(), TorqueSweepError> {
    let rows = run.rows();
    let mut staged = Vec::new();
    if let Some(p) = &req.out {
        staged.push(write_sweep_h5(p, &run.spec.source_toml, &rows)?);
    }
    if let Some(p) = &req.csv {
        staged.push(write_sweep_csv(p, &rows)?);
    }
    if let Some(p) = &req.plot {
        staged.push(figure(run, &req.motor).stage(p)?);
    }
    commit_all(staged)?;
    Ok(())
}

/// The `--plot` figure of a run of the motor file `motor`.
fn figure(run: &TorqueSweepRun, motor: &Path) -> Figure {
    torque_sweep_figure(&format!("torque-sweep {}", motor.display()), &run.samples())
}
