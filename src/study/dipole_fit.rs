//! `fluxmap dipole-fit` as one call: the motor's dipoles m1 and m2 from a torque sweep by
//! the thesis procedure (SPEC §4.3) and by least squares ([`run_dipole_fit`] for a sweep
//! file, [`fit_dipoles`] for a sweep in memory), and the motor magnetic model they give
//! ([`DipoleFits::motor_model`]).

use std::path::PathBuf;

use crate::io::files::motor_model::{FitMethod, MotorModel, write_motor_model};
use crate::io::files::torque_sweep::{SweepIoError, load_sweep};
use crate::io::formats::atomic::{CommitError, RunFiles, commit_all};
use crate::io::formats::svg_plot::{PlotError, SVG_ESTIMATE_BYTES};
use crate::magnet::{
    ComponentFit, FitError, LsqFit, LsqOptions, M2LawFit, SweepOptions, ThesisComponents,
    ThesisFit, TorqueSweep, fit_components, fit_m2_law, fit_total, thesis_components, thesis_fit,
};
use crate::study::plots::{FitCurves, dipole_fit_figure};

/// Disk estimate of a motor model file (bytes).
const MODEL_ESTIMATE_BYTES: u64 = 1 << 16;

/// Which fits run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitChoice {
    /// The thesis procedure (SPEC §4.3).
    Thesis,
    /// The least-squares fit.
    LeastSquares,
    /// Both.
    Both,
}

impl FitChoice {
    fn thesis(self) -> bool {
        self != FitChoice::LeastSquares
    }

    fn lsq(self) -> bool {
        self != FitChoice::Thesis
    }
}

/// What to fit and where to write the results.
#[derive(Debug, Clone)]
pub struct DipoleFitRequest {
    /// The torque sweep, CSV or HDF5 (`docs/torque-sweep.md`).
    pub sweep: PathBuf,
    /// The field and geometry the file alone does not give.
    pub options: SweepOptions,
    /// Which fits run.
    pub choice: FitChoice,
    /// Fit the rotor offset δ (else it is held at 0).
    pub fit_offset: bool,
    /// The motor magnetic model (TOML, `--model-out`).
    pub model_out: Option<PathBuf>,
    /// The samples and fitted curves (SVG, `--plot`).
    pub plot: Option<PathBuf>,
}

/// Why a fit failed; nothing is written then.
#[derive(Debug, thiserror::Error)]
pub enum DipoleFitError {
    /// The sweep is missing, or an output cannot be written or collides with another file.
    #[error(transparent)]
    Files(#[from] CommitError),
    /// The sweep cannot be read or validated.
    #[error(transparent)]
    Sweep(#[from] SweepIoError),
    /// A least-squares search did not converge.
    #[error(transparent)]
    Fit(#[from] FitError),
    /// The figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The model file could not be written.
    #[error("writing {}: {source}", path.display())]
    Model {
        /// The output.
        path: PathBuf,
        /// I/O error.
        source: std::io::Error,
    },
}

/// The thesis procedure at every field and the saturation law through its m2 values.
#[derive(Debug, Clone)]
pub struct ThesisFits {
    /// One fit per field, ascending.
    pub per_field: Vec<ThesisFit>,
    /// m2(B) = m2_sat tanh(B/B_s), with three or more fields.
    pub m2_law: Option<M2LawFit>,
}

/// Everything one run computes.
#[derive(Debug, Clone)]
pub struct DipoleFits {
    /// The thesis procedure, when it ran.
    pub thesis: Option<ThesisFits>,
    /// The thesis's component peaks per field (empty when it did not run or the sweep has no
    /// magnet and cover torques).
    pub thesis_components: Vec<ThesisComponents>,
    /// The least-squares fit of the total torque, when it ran.
    pub lsq: Option<LsqFit>,
    /// The least-squares component fits, when they ran on a sweep with components.
    pub lsq_components: Option<ComponentFit>,
}

impl DipoleFits {
    /// The fitted curves of the figure.
    pub fn curves(&self) -> FitCurves<'_> {
        FitCurves {
            thesis: self.thesis.as_ref().map(|t| t.per_field.as_slice()),
            thesis_components: &self.thesis_components,
            lsq: self.lsq.as_ref(),
            lsq_components: self.lsq_components.as_ref(),
        }
    }

    /// The least-squares model when it was fitted, else the thesis one at the largest field;
    /// `sweep` is the fitted sweep (its origin is recorded).
    pub fn motor_model(&self, sweep: &TorqueSweep) -> MotorModel {
        let source = Some(sweep.origin.clone());
        let table = |pts: Vec<(f64, f64)>| if pts.len() > 1 { pts } else { Vec::new() };
        if let Some(l) = &self.lsq {
            let r = l.reference();
            return MotorModel {
                method: FitMethod::LeastSquares,
                source,
                m1_am2: l.m1_am2.value,
                m2_am2: r.m2_am2.value,
                offset_deg: l.offset_deg.value,
                field_t: r.field_t,
                flip_width: l.flip_width.value,
                m2_vs_field: table(
                    l.fields
                        .iter()
                        .map(|f| (f.field_t, f.m2_am2.value))
                        .collect(),
                ),
                m2_law: l.m2_law.as_ref().map(|f| f.law),
            };
        }
        let t = self.thesis.as_ref().expect("one of the methods ran");
        let r = t.per_field.last().expect("a sweep has a field");
        MotorModel {
            method: FitMethod::Thesis,
            source,
            m1_am2: r.m1_am2,
            m2_am2: r.m2_am2,
            offset_deg: 0.0,
            field_t: r.field_t,
            flip_width: 0.0,
            m2_vs_field: table(t.per_field.iter().map(|t| (t.field_t, t.m2_am2)).collect()),
            m2_law: t.m2_law.as_ref().map(|f| f.law),
        }
    }
}

/// Run the fits `choice` on a validated sweep; a least-squares search that does not converge
/// is an error.
pub fn fit_dipoles(
    sweep: &TorqueSweep,
    choice: FitChoice,
    lsq_options: &LsqOptions,
) -> Result<DipoleFits, FitError> {
    let thesis = if choice.thesis() {
        let per_field: Vec<ThesisFit> = sweep.fields.iter().map(thesis_fit).collect();
        let pts: Vec<(f64, f64)> = per_field.iter().map(|t| (t.field_t, t.m2_am2)).collect();
        let m2_law =
            fit_m2_law(&pts).map_err(|e| e.of(&format!("{} (thesis procedure)", sweep.origin)))?;
        Some(ThesisFits { per_field, m2_law })
    } else {
        None
    };
    Ok(DipoleFits {
        thesis,
        thesis_components: if choice.thesis() {
            sweep.fields.iter().filter_map(thesis_components).collect()
        } else {
            Vec::new()
        },
        lsq: choice
            .lsq()
            .then(|| fit_total(sweep, lsq_options))
            .transpose()?,
        lsq_components: if choice.lsq() {
            fit_components(sweep, lsq_options)?
        } else {
            None
        },
    })
}

/// A finished fit: the sweep as validated, the fits and the model.
#[derive(Debug, Clone)]
pub struct DipoleFitRun {
    /// The validated sweep.
    pub sweep: TorqueSweep,
    /// The fits.
    pub fits: DipoleFits,
    /// The motor magnetic model (written with `model_out`).
    pub model: MotorModel,
}

/// Check the sweep and the outputs, read and validate the sweep, fit it, and write the
/// figure and the model together.
pub fn run_dipole_fit(req: &DipoleFitRequest) -> Result<DipoleFitRun, DipoleFitError> {
    let mut files = RunFiles::new();
    files.input("sweep", &req.sweep)?;
    if let Some(p) = &req.model_out {
        files.output("--model-out", p, MODEL_ESTIMATE_BYTES)?;
    }
    if let Some(p) = &req.plot {
        files.output("--plot", p, SVG_ESTIMATE_BYTES)?;
    }
    files.check()?;
    let sweep = load_sweep(&req.sweep, &req.options)?;
    let lsq_options = LsqOptions {
        fit_offset: req.fit_offset,
        ..LsqOptions::default()
    };
    let fits = fit_dipoles(&sweep, req.choice, &lsq_options)?;
    let model = fits.motor_model(&sweep);
    let mut staged = Vec::new();
    if let Some(p) = &req.plot {
        staged.push(dipole_fit_figure(&sweep, &fits.curves()).stage(p)?);
    }
    if let Some(p) = &req.model_out {
        staged.push(
            write_motor_model(p, &model).map_err(|source| DipoleFitError::Model {
                path: p.clone(),
                source,
            })?,
        );
    }
    commit_all(staged)?;
    Ok(DipoleFitRun { sweep, fits, model })
}
