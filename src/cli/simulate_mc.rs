//! `fluxmap simulate SCENARIO --monte-carlo N`: N runs of the scenario with vehicles and
//! moments drawn per its `[monte_carlo]` table (src/io/files/monte_carlo_toml.rs), on the rayon
//! pool (`blimp::sim::monte_carlo`), reduced to percentile bands.
//!
//! The controller is built once per run from the *nominal* vehicle (the autopilot does not
//! know the drawn parameters); the plant is the drawn vehicle. Outputs:
//! - `--out BANDS.csv`: `t_s`, then one column per band and percentile
//!   (`position_error_m_p5`, …), one row per control instant;
//! - `--out BANDS.h5`: `/t` [n] and `/bands/<name>` [n_percentiles, n] with a `percentiles`
//!   attribute; root attributes `scenario_toml`, `seed`, `cases`, `failed`, `fluxmap_version`;
//! - `--plot DIR`: `monte_carlo_bands.svg` (the three bands against time);
//! - `--json`: the per-run summary distributions, every failure (case, time, message), the
//!   spreads, the wall time and the thread count.
//!
//! Failed runs (tumble, left the map) are counted and listed; the bands are over the others.
//! With no successful run nothing is written and the command fails.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::simulate::fly_into;
use super::simulate_output::{Format, OutputArgs, format_of, plot_files};
use super::simulate_plots::kept;
use crate::blimp::magnetic::MagneticLoad;
use crate::blimp::sim::monte_carlo::{MonteCarloReport, MonteCarloSpec, run_monte_carlo};
use crate::field::interp::FieldMap;
use crate::io::files::scenario_toml::Scenario;
use crate::io::formats::atomic::{AtomicFile, commit_all};
use crate::io::formats::h5write::{AttrValue, FLUXMAP_VERSION, H5Dtype, H5Plan, H5Writer};
use crate::io::formats::svg_plot::{Axis, Figure, Panel, Series, Style};

/// The file name of the bands figure in the `--plot` directory.
pub(super) const MONTE_CARLO_FIGURE: &str = "monte_carlo_bands.svg";

/// Column name of band `name` at percentile `p`.
fn column(name: &str, p: f64) -> String {
    format!("{name}_p{p}")
}

fn write_csv(w: &mut impl Write, r: &MonteCarloReport) -> Result<()> {
    let mut cols = vec!["t_s".to_string()];
    for b in &r.bands {
        cols.extend(r.percentiles.iter().map(|&p| column(b.name, p)));
    }
    writeln!(w, "{}", cols.join(","))?;
    for (k, t) in r.t.iter().enumerate() {
        let mut row = vec![format!("{t:e}")];
        for b in &r.bands {
            row.extend(b.values.iter().map(|v| format!("{:e}", v[k])));
        }
        writeln!(w, "{}", row.join(","))?;
    }
    Ok(())
}

fn write_h5(path: &Path, r: &MonteCarloReport, scenario_toml: String) -> Result<H5Writer> {
    let mut plan = H5Plan::new();
    let t = plan.add_dataset("/t", &[r.t.len()], H5Dtype::F64)?;
    plan.set_dataset_attr(t, "units", AttrValue::Str("s".into()))?;
    plan.add_group("/bands")?;
    let mut ids = Vec::new();
    for b in &r.bands {
        let id = plan.add_dataset(
            &format!("/bands/{}", b.name),
            &[r.percentiles.len(), r.t.len()],
            H5Dtype::F64,
        )?;
        plan.set_dataset_attr(
            id,
            "percentiles",
            AttrValue::F64Array(r.percentiles.clone()),
        )?;
        ids.push(id);
    }
    for (name, value) in [
        ("scenario_toml", AttrValue::Str(scenario_toml)),
        ("fluxmap_version", AttrValue::Str(FLUXMAP_VERSION.into())),
        ("seed", AttrValue::I64(r.seed as i64)),
        ("cases", AttrValue::I64(r.cases as i64)),
        ("failed", AttrValue::I64(r.failures.len() as i64)),
    ] {
        plan.set_attr("/", name, value)?;
    }
    let w = H5Writer::create(path, &plan)?;
    w.write_all(t, &r.t)?;
    for (b, id) in r.bands.iter().zip(ids) {
        let flat: Vec<f64> = b.values.iter().flatten().copied().collect();
        w.write_all(id, &flat)?;
    }
    Ok(w)
}

fn bands_figure(title: &str, r: &MonteCarloReport) -> Figure {
    let panels = r
        .bands
        .iter()
        .map(|b| Panel {
            title: b.name.to_string(),
            x: Axis::new("time t (s)"),
            y: Axis::new(b.name),
            series: r
                .percentiles
                .iter()
                .zip(&b.values)
                .map(|(p, v)| {
                    let points = kept(v.len(), |k| v[k])
                        .into_iter()
                        .map(|k| (r.t[k], v[k]))
                        .collect();
                    Series::new(format!("p{p}"), points, Style::Line)
                })
                .collect(),
        })
        .collect();
    Figure::new(
        format!(
            "{title}: {} of {} Monte-Carlo runs, percentile bands",
            r.runs.len(),
            r.cases
        ),
        panels,
        1,
    )
}

/// Runs the study and writes its outputs (checked before the runs by the caller).
pub(super) fn monte_carlo(
    scenario_path: &Path,
    sc: &Scenario,
    load: Option<&MagneticLoad>,
    map: Option<&FieldMap>,
    cases: usize,
    out: &OutputArgs,
) -> Result<()> {
    if out.csv.is_some() {
        bail!("--csv is for single runs; with --monte-carlo, --out is the bands file");
    }
    let settings = &sc.monte_carlo;
    let mut spec = MonteCarloSpec::new(settings.params, cases, settings.seed);
    spec.percentiles = settings.percentiles.clone();
    let nominal_moment = sc.body_moment_am2.unwrap_or_default();
    let start = Instant::now();
    let report = run_monte_carlo(&spec, &sc.vehicle, nominal_moment, true, |log, v, m| {
        let drawn = match load {
            Some(MagneticLoad::BodyMoment(_)) => Some(MagneticLoad::BodyMoment(m)),
            other => other.cloned(),
        };
        fly_into(sc, v, drawn.as_ref(), map, log)
    })?;
    let wall_s = start.elapsed().as_secs_f64();
    if report.runs.is_empty() {
        let first = report.failures.first().map_or("", |f| f.message.as_str());
        bail!("all {cases} Monte-Carlo runs failed (first: {first}); nothing written");
    }
    let mut staged = Vec::new();
    let ctx = || format!("writing {}", out.out.display());
    match format_of(&out.out)? {
        Format::Csv => {
            let mut f = AtomicFile::create(&out.out).with_context(ctx)?;
            write_csv(&mut f, &report).with_context(ctx)?;
            staged.push(f.stage().with_context(ctx)?);
        }
        Format::Hdf5 => {
            let text = std::fs::read_to_string(scenario_path)
                .with_context(|| format!("reading {}", scenario_path.display()))?;
            staged.push(
                write_h5(&out.out, &report, text)?
                    .stage()
                    .with_context(ctx)?,
            );
        }
    }
    let plot_path = match &out.plot {
        Some(dir) => {
            let fig = bands_figure(&scenario_path.display().to_string(), &report);
            plot_files(dir, &[(MONTE_CARLO_FIGURE, fig)], &mut staged)?.pop()
        }
        None => None,
    };
    commit_all(staged)?;
    if out.json {
        let j = json!({
            "scenario": scenario_path.display().to_string(),
            "controller": sc.controller,
            "cases": report.cases,
            "succeeded": report.runs.len(),
            "failed": report.failures.len(),
            "seed": report.seed,
            "spreads": settings.params,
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
