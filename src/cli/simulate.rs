//! `fluxmap simulate SCENARIO.toml`: one closed-loop run of the blimp along an LSPB route,
//! optionally in the field of a map, or a Monte-Carlo study of it (the workflow is
//! `study::simulate`; `simulate_output` and `simulate_mc` write and print the results).
//!
//! Everything that can fail on the input is checked before the run and before any output;
//! so are the output names.

use std::path::PathBuf;

use anyhow::{Result, bail};

use super::simulate_mc::monte_carlo;
use super::simulate_output::{OutputArgs, write_outputs};
use crate::io::files::run_csv::RUN_ROW_BYTES;
use crate::io::formats::atomic::RunFiles;
use crate::study::simulate::{SimulateRequest, prepare};
use crate::study::simulate_plots::{MONTE_CARLO_FIGURE, RUN_FIGURE_NAMES};

/// Arguments of `fluxmap simulate`.
#[derive(clap::Args, Debug)]
pub(super) struct SimulateArgs {
    /// Scenario file (TOML, see scenarios/pid-400s-lifted.toml).
    scenario: PathBuf,
    /// Field map (HDF5), overriding the scenario's `disturbance.map`.
    #[arg(long)]
    map: Option<PathBuf>,
    /// Run N Monte-Carlo cases drawn per the scenario's `[monte_carlo]` table (in parallel)
    /// and write percentile bands instead of one time series.
    #[arg(long, value_name = "N")]
    monte_carlo: Option<usize>,
    /// Outputs: time series (or bands), figures, summary.
    #[command(flatten)]
    output: OutputArgs,
}

pub(super) fn simulate(a: SimulateArgs) -> Result<()> {
    let mut files = RunFiles::new();
    let request = SimulateRequest {
        scenario_path: &a.scenario,
        map_override: a.map.as_deref(),
        monte_carlo_cases: a.monte_carlo,
    };
    let prepared = prepare(&request, &mut files, &mut |w| eprintln!("{w}"))?;
    // Checked before the run so that an unwritable path fails in milliseconds.
    let figures: &[&str] = if a.monte_carlo.is_some() {
        &[MONTE_CARLO_FIGURE]
    } else {
        &RUN_FIGURE_NAMES
    };
    a.output.plan(
        &mut files,
        figures,
        prepared.samples().saturating_mul(RUN_ROW_BYTES),
    )?;
    if let Some(n) = a.monte_carlo {
        if n == 0 {
            bail!("--monte-carlo: the number of runs must be >= 1");
        }
        return monte_carlo(&prepared, n, &a.output);
    }
    let flight = prepared.fly()?;
    write_outputs(&prepared, &flight, &a.output)
}
