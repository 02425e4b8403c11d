//! `fluxmap simulate SCENARIO --monte-carlo N`: writes and prints a Monte-Carlo study of the
//! scenario (`study::simulate`; the draws per its `[monte_carlo]` table, on the rayon pool):
//! - `--out BANDS.csv` or `--out BANDS.h5`: the percentile bands (`io::files::bands`, written
//!   with the figure by `study::simulate_output::write_monte_carlo`);
//! - `--plot DIR`: `monte_carlo_bands.svg` (`study::simulate_plots::bands_figure`);
//! - `--json`: the per-run summary distributions, every failure (case, time, message), the
//!   spreads, the wall time and the thread count.
//!
//! Failed runs (tumble, left the map) are counted and listed; the bands are over the others.
//! With no successful run nothing is written and the command fails.

use anyhow::Result;
use serde_json::json;

use super::simulate_output::OutputArgs;
use crate::study::simulate::Prepared;
use crate::study::simulate_output::{SimulateOutputError, write_monte_carlo};

/// Runs the study and writes its outputs (checked before the runs by the caller).
pub(super) fn monte_carlo(p: &Prepared, cases: usize, out: &OutputArgs) -> Result<()> {
    if out.csv.is_some() {
        return Err(SimulateOutputError::CsvWithMonteCarlo.into());
    }
    let run = p.monte_carlo(cases)?;
    let (report, wall_s) = (&run.report, run.wall_s);
    let scenario_path = &p.scenario_path;
    let plot_path = write_monte_carlo(p, &run, &out.outputs())?.map(|p| p.display().to_string());
    let sc = &p.scenario;
    if out.json {
        let j = json!({
            "scenario": scenario_path.display().to_string(),
            "controller": sc.controller,
            "cases": report.cases,
            "succeeded": report.runs.len(),
            "failed": report.failures.len(),
            "seed": report.seed,
            "spreads": sc.monte_carlo.params,
            "attitude": format!("{:?}", sc.attitude),
            "percentiles": report.percentiles,
            "summary_distributions": report.summary_distributions,
            "failures": report.failures,
            "wall_time_s": wall_s,
            "threads": rayon::current_num_threads(),
            "out": out.out.display().to_string(),
            "plot": plot_path,
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "{} Monte-Carlo runs ({} failed) in {wall_s:.2} s on {} threads -> {}",
            report.cases,
            report.failures.len(),
            rayon::current_num_threads(),
            out.out.display()
        );
    }
    Ok(())
}
