//! The subcommands: read inputs, call the library, report.

use anyhow::{Context, Result};
use serde_json::json;

use super::progress::with_progress;
use super::{DisturbanceArgs, FieldmapArgs, ImportArgs, ProbeArgs, Units};
use crate::field::grid::{Axis, Grid3};
use crate::io::files::{
    disturbance_map as disturbance_map_file, field_map as field_map_file, source_toml,
};
use crate::io::formats::atomic::RunFiles;
use crate::study::field_map::plan_map_outputs;
use crate::study::probe::{ProbePoints, ProbeRequest, run_probe};
use crate::study::{disturbance_map, field_map as fieldmap, import_map};

/// Default cavern grid (m, 0.5 m spacing): covers the detector cavern (≈66 m long) and the
/// thesis routes (y ∈ [−10, 10] m, z ∈ [−40, 40] m) with margin.
const DEFAULT_X: (f64, f64, usize) = (-20.0, 20.0, 81);
const DEFAULT_Y: (f64, f64, usize) = (-16.0, 20.0, 73);
const DEFAULT_Z: (f64, f64, usize) = (-45.0, 45.0, 181);

fn axis(name: &str, r: (f64, f64, usize)) -> Result<Axis> {
    Axis::new(r.0, r.1, r.2).with_context(|| format!("--{name}"))
}

/// The outputs `--out` and `--vtk` of a map of `points` grid points, checked against the
/// inputs already in `files`.
fn print_json(value: serde_json::Value) -> Result<()> {
    println!("{}", serde_json::to_string_pretty(&value)?);
    Ok(())
}

pub(super) fn fieldmap(a: FieldmapArgs) -> Result<()> {
    let (model, text, origin) = match &a.source {
        Some(p) => {
            let (m, t) = source_toml::load_source_model(p)?;
            (m, t, p.display().to_string())
        }
        None => (
            source_toml::parse_source_model(
                source_toml::FCC_HH_TOML,
                "<built-in fields/fcc-hh.toml>",
            )?,
            source_toml::FCC_HH_TOML.to_string(),
            "built-in FCC-hh baseline".to_string(),
        ),
    };
    let grid = Grid3::new(
        axis("x", a.x.unwrap_or(DEFAULT_X))?,
        axis("y", a.y.unwrap_or(DEFAULT_Y))?,
        axis("z", a.z.unwrap_or(DEFAULT_Z))?,
    )?;
    let mut files = RunFiles::new();
    if let Some(src) = &a.source {
        files.input("source", src)?;
    }
    plan_map_outputs(
        &mut files,
        ["--out", "--vtk"],
        &a.out,
        a.vtk.as_deref(),
        grid.len() as u64,
        field_map_file::H5_BYTES_PER_NODE,
        field_map_file::VTI_BYTES_PER_POINT,
    )?;
    let total = grid.len() as u64;
    let summary = with_progress("fieldmap", |progress| {
        fieldmap::write_field_map(&model, &grid, &text, &a.out, a.vtk.as_deref(), &|d| {
            progress(d, total)
        })
    })
    .with_context(|| format!("writing {}", a.out.display()))?;
    if summary.on_source_points > 0 {
        eprintln!(
            "warning: {} grid points lie exactly on a filament wire or dipole; they are flagged in /on_source",
            summary.on_source_points
        );
    }
    if a.json {
        print_json(json!({
            "command": "fieldmap", "source": origin, "out": a.out, "vtk": a.vtk, "summary": summary,
        }))?;
    } else {
        eprintln!(
            "wrote {} ({}×{}×{} = {} points, max |B| = {:.4} T, {:.2} s, {:.3e} points/s)",
            a.out.display(),
            summary.shape[0],
            summary.shape[1],
            summary.shape[2],
            summary.points,
            summary.max_bmag_t,
            summary.seconds,
            summary.points_per_second
        );
    }
    Ok(())
}

pub(super) fn probe(a: ProbeArgs) -> Result<()> {
    let points = match (&a.points, &a.line) {
        (Some(p), None) => ProbePoints::File(p),
        (None, Some(l)) => ProbePoints::List(&l.0),
        _ => unreachable!("clap enforces exactly one of --points/--line"),
    };
    let request = ProbeRequest {
        source: &a.source,
        points,
        out: a.out.as_deref(),
    };
    let run = run_probe(&request, &mut std::io::stdout().lock())?;
    if run.on_source_points > 0 {
        eprintln!(
            "warning: {} points lie on a filament wire or dipole (on_source = 1)",
            run.on_source_points
        );
    }
    if a.json {
        print_json(json!({
            "command": "probe", "source": a.source, "out": a.out, "points": run.points,
            "on_source_points": run.on_source_points, "max_bmag_t": run.max_bmag_t,
        }))?;
    }
    Ok(())
}

pub(super) fn import(a: ImportArgs) -> Result<()> {
    use crate::io::files::table_import::LengthUnit;
    let length = a.units.map(|u| match u {
        Units::Mm => LengthUnit::Mm,
        Units::Cm => LengthUnit::Cm,
        Units::M => LengthUnit::M,
        Units::In => LengthUnit::In,
    });
    let mut files = RunFiles::new();
    files.input("table", &a.table)?;
    // The grid is known only after parsing: a row of text (six numbers, at least 12
    // bytes) becomes at most 105 bytes of map, so 9 bytes of map per byte of table.
    let table_bytes = std::fs::metadata(&a.table).map_or(0, |m| m.len());
    plan_map_outputs(
        &mut files,
        ["--out", "--vtk"],
        &a.out,
        a.vtk.as_deref(),
        table_bytes,
        9,
        9,
    )?;
    let text = std::fs::read_to_string(&a.table)
        .with_context(|| format!("cannot read table {}", a.table.display()))?;
    let summary = import_map::import_table(
        &text,
        &a.table.display().to_string(),
        length,
        &a.out,
        a.vtk.as_deref(),
    )?;
    for w in &summary.warnings {
        eprintln!("warning: {w}");
    }
    if a.json {
        print_json(
            json!({ "command": "import", "table": a.table, "out": a.out, "summary": summary }),
        )?;
    } else {
        eprintln!(
            "wrote {} ({}×{}×{} grid from {}; {})",
            a.out.display(),
            summary.shape[0],
            summary.shape[1],
            summary.shape[2],
            a.table.display(),
            summary.source_units.describe()
        );
    }
    Ok(())
}

pub(super) fn disturbance(a: DisturbanceArgs) -> Result<()> {
    let mut files = RunFiles::new();
    files.input("--map", &a.map)?;
    let points = crate::io::files::field_map::FieldMapReader::open(&a.map)
        .map(|m| m.grid().len() as u64)
        .unwrap_or(0);
    plan_map_outputs(
        &mut files,
        ["--out", "--vtk"],
        &a.out,
        a.vtk.as_deref(),
        points,
        disturbance_map_file::H5_BYTES_PER_NODE,
        disturbance_map_file::VTI_BYTES_PER_POINT,
    )?;
    crate::field::disturbance::moment_magnitude(&a.moment).context("--moment")?;
    let attitude_rad = a.attitude.map(|v| v.map(f64::to_radians));
    let summary = with_progress("disturbance", |progress| {
        disturbance_map::write_disturbance_map(
            &a.map,
            a.moment,
            attitude_rad,
            &a.out,
            a.vtk.as_deref(),
            progress,
        )
    })
    .with_context(|| format!("disturbance map from {}", a.map.display()))?;
    if a.json {
        print_json(
            json!({ "command": "disturbance", "map": a.map, "out": a.out, "summary": summary }),
        )?;
    } else {
        eprintln!(
            "wrote {} (max |F| = {:.4e} N, max |τ| = {:.4e} N·m for this moment; worst case over orientation {:.4e} N, {:.4e} N·m)",
            a.out.display(),
            summary.max_force_n,
            summary.max_torque_n_m,
            summary.max_force_worst_n,
            summary.max_torque_worst_n_m
        );
    }
    Ok(())
}
