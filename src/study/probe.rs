//! `fluxmap probe` as one call: B and its Jacobian G of a source model at listed points,
//! written as the probe CSV (`io::files::probe_csv`) to a file or to a writer.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::field::batch::{evaluate_bytes, evaluate_parallel};
use crate::io::files::probe_csv::{CsvError, parse_points_csv, write_probe_csv};
use crate::io::files::source_toml::{SourceTomlError, load_source_model};
use crate::io::formats::atomic::{AtomicFile, CommitError, RunFiles};
use crate::io::formats::text_input::read_text_input;
use crate::math::budget::{BudgetError, MemoryBudget};
use crate::math::{FieldSample, Vec3};

/// Where the points come from.
#[derive(Debug, Clone, Copy)]
pub enum ProbePoints<'a> {
    /// A CSV file with header `x_m,y_m,z_m` (`--points`).
    File(&'a Path),
    /// Points given directly (m, FCC).
    List(&'a [Vec3]),
}

/// What to probe and where to write it.
#[derive(Debug, Clone, Copy)]
pub struct ProbeRequest<'a> {
    /// The source model (TOML).
    pub source: &'a Path,
    /// The points.
    pub points: ProbePoints<'a>,
    /// The CSV file (`None`: written to the caller's writer).
    pub out: Option<&'a Path>,
}

/// What a probe reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeRun {
    /// Points probed.
    pub points: usize,
    /// Points on a filament wire or a point dipole (flagged `on_source`).
    pub on_source_points: usize,
    /// Largest |B| over the points (T).
    pub max_bmag_t: f64,
}

/// Why a probe failed (nothing is written to a file).
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    /// An input is missing or the output cannot be written.
    #[error(transparent)]
    Files(#[from] CommitError),
    /// The source model is invalid.
    #[error(transparent)]
    Source(#[from] SourceTomlError),
    /// The points file cannot be read.
    #[error("cannot read points file {}: {source}", path.display())]
    ReadPoints {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The points file is malformed.
    #[error(transparent)]
    Points(#[from] CsvError),
    /// The points would not fit the memory budget.
    #[error(transparent)]
    Budget(#[from] BudgetError),
    /// Writing the CSV failed.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The output (`-` for the caller's writer).
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// Probes `r`: inputs and output checked and memory estimated before any evaluation; the
/// CSV goes to `r.out` (committed when complete) or, without one, to `stdout`.
pub fn run_probe(r: &ProbeRequest, stdout: &mut dyn Write) -> Result<ProbeRun, ProbeError> {
    let mut files = RunFiles::new();
    files.input("source", r.source)?;
    if let ProbePoints::File(p) = r.points {
        files.input("--points", p)?;
    }
    let (model, _) = load_source_model(r.source)?;
    let budget = MemoryBudget::global();
    let points = match r.points {
        ProbePoints::File(p) => {
            // The text and the points parsed from it are in memory at once.
            let bytes = std::fs::metadata(p).map_or(0, |m| m.len());
            budget.check(
                &format!("the points file {}", p.display()),
                bytes.saturating_mul(2),
                "the rows of `--points`",
            )?;
            let read_err = |source| ProbeError::ReadPoints {
                path: p.to_path_buf(),
                source,
            };
            let text = read_text_input(p, budget.limit_bytes()).map_err(read_err)?;
            parse_points_csv(&text, &p.display().to_string())?
        }
        ProbePoints::List(l) => l.to_vec(),
    };
    budget.check(
        &format!("{} probe points", points.len()),
        evaluate_bytes(points.len() as u64),
        "the N of `--line` (or the rows of `--points`)",
    )?;
    if let Some(out) = r.out {
        // A row: 15 numbers of up to 24 characters and the flag.
        files.output(
            "--out",
            out,
            (points.len() as u64).saturating_mul(15 * 24 + 3),
        )?;
        files.check()?;
    }
    let mut samples = vec![FieldSample::ZERO; points.len()];
    evaluate_parallel(&model, &points, &mut samples);
    match r.out {
        Some(out) => {
            let write_err = |source| ProbeError::Write {
                path: out.to_path_buf(),
                source,
            };
            let mut f = AtomicFile::create(out).map_err(write_err)?;
            write_probe_csv(&mut f, &points, &samples).map_err(write_err)?;
            f.commit().map_err(write_err)?;
        }
        None => {
            let write_err = |source| ProbeError::Write {
                path: "-".into(),
                source,
            };
            let mut w = std::io::BufWriter::new(stdout);
            write_probe_csv(&mut w, &points, &samples).map_err(write_err)?;
            w.flush().map_err(write_err)?;
        }
    }
    Ok(ProbeRun {
        points: points.len(),
        on_source_points: samples.iter().filter(|s| s.on_source).count(),
        max_bmag_t: samples.iter().map(|s| s.b.norm()).fold(0.0, f64::max),
    })
}
