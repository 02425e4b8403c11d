//! The HDF5 time series of a `fluxmap simulate` run (`--out RUN.h5`), written with our
//! streaming `H5Writer` (`io::formats::h5write`) (temporary file, renamed on finish).
//!
//! Layout (n samples at the control instants t_k = kΔt, both ends; k thrusters; row-major,
//! row = sample; every dataset carries `units` and `frame` string attributes):
//!
//! | dataset | shape | type | content |
//! | --- | --- | --- | --- |
//! | `/t` | \[n\] | f64 | time (s) |
//! | `/eta` | [n, 6] | f64 | pose η = [x, y, z, φ, θ, ψ] (NED m with origin at the IP, rad) |
//! | `/nu` | [n, 6] | f64 | body twist ν = [u, v, w, p, q, r] (m/s, rad/s) |
//! | `/eta_des` | [n, 6] | f64 | reference η_d (as `/eta`) |
//! | `/error` | [n, 6] | f64 | e = η_d − η, angles wrapped to (−π, π] |
//! | `/thrust` | [n, k] | f64 | thruster commands after saturation (N); attributes `thruster_names` (comma-separated, column order) and `max_thrust_n` (T_max per column) |
//! | `/saturated` | [n, k] | u8 | 1 where the command is at ±T_max |
//! | `/magnetic_wrench_body` | [n, 6] | f64 | magnetic [F; τ] in body axes about the CV (N, N·m) |
//! | `/B_cv_fcc` | [n, 3] | f64 | B at the CV (FCC, T; zeros without a map) |
//! | `/position_fcc` | [n, 3] | f64 | CV position in FCC (m) = R_FCC η[0..3] |
//! | `/position_des_fcc` | [n, 3] | f64 | reference position in FCC (m) |
//!
//! Root attributes: `scenario_toml`, `vehicle_toml` (the input texts), `controller`,
//! `units`, `frames`, `fluxmap_version`, `control_period_s`, and when set `map` (path) and
//! `body_moment_am2` (\[3\], body A·m²). The values are those of the CSV (`io::files::run_csv`),
//! bit for bit.

use std::path::Path;

use crate::blimp::Vec6;
use crate::blimp::sim::log::SimLog;
use crate::io::formats::h5write::{
    AttrValue, FLUXMAP_VERSION, H5Dtype, H5Plan, H5WriteError, H5Writer,
};
use crate::math::{Vec3, frames};

/// Unit summary stored in the root `units` attribute.
pub const RUN_UNITS: &str = "SI: t s; positions m; angles rad; velocities m/s, rad/s; \
                             thrust and force N; torque N·m; B T";

/// Frame notes stored in the root `frames` attribute.
pub const RUN_FRAMES: &str = "eta, eta_des, error: NED with origin at the interaction point \
     (north = FCC +z, east = FCC +x, down = FCC −y); nu, magnetic_wrench_body: body axes \
     (x forward, z down) about the centre of volume; B_cv_fcc, position_fcc, position_des_fcc: \
     FCC (origin at the IP, z along the beam, y up)";

/// The time series to store: the run's log, the thrusters' names and limits, B at the CV.
#[derive(Debug, Clone, Copy)]
pub struct RunSeries<'a> {
    /// The run.
    pub log: &'a SimLog,
    /// Thruster names, column order of `log.commands`.
    pub thruster_names: &'a [String],
    /// T_max per thruster (N), same order.
    pub max_thrust_n: &'a [f64],
    /// B at the CV per sample (FCC, T).
    pub b_cv_fcc: &'a [Vec3],
}

/// Descriptive root attributes of a run file.
#[derive(Debug, Clone, PartialEq)]
pub struct RunAttributes {
    /// The scenario file's text.
    pub scenario_toml: String,
    /// The vehicle file's text.
    pub vehicle_toml: String,
    /// Controller name (e.g. `pid`).
    pub controller: String,
    /// Field map path, if a map was used.
    pub map: Option<String>,
    /// Body-fixed total magnetic moment (A·m²), if any.
    pub body_moment_am2: Option<Vec3>,
}

/// A run file that cannot be planned or written.
#[derive(Debug, thiserror::Error)]
pub enum RunH5Error {
    /// The series have inconsistent lengths (a caller bug, named).
    #[error("run file: {what} has {got} entries, expected {expected}")]
    Length {
        /// Which series.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// The HDF5 writer failed.
    #[error(transparent)]
    Write(#[from] H5WriteError),
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), RunH5Error> {
    if got == expected {
        Ok(())
    } else {
        Err(RunH5Error::Length {
            what,
            got,
            expected,
        })
    }
}

fn flat6(rows: &[Vec6]) -> Vec<f64> {
    rows.iter().flat_map(|r| r.iter().copied()).collect()
}

fn fcc_positions(rows: &[Vec6]) -> Vec<f64> {
    let r = frames::ned_to_fcc();
    rows.iter()
        .flat_map(|e| {
            let p = r * Vec3::new(e[0], e[1], e[2]);
            [p.x, p.y, p.z]
        })
        .collect()
}

/// Writes the run to a temporary file beside `path` and returns the writer, every row
/// written: [`H5Writer::finish`] renames it onto `path` (drop it to discard the file).
pub fn write_run_h5(
    path: &Path,
    series: &RunSeries,
    attrs: &RunAttributes,
) -> Result<H5Writer, RunH5Error> {
    let log = series.log;
    let (n, k) = (log.len(), log.thrusters());
    check_len("thruster_names", series.thruster_names.len(), k)?;
    check_len("max_thrust_n", series.max_thrust_n.len(), k)?;
    check_len("b_cv_fcc", series.b_cv_fcc.len(), n)?;
    let mut plan = H5Plan::new();
    let mut add = |name: &str, cols: Option<usize>, dtype, units: &str, frame: &str| {
        let shape = match cols {
            Some(c) => vec![n, c],
            None => vec![n],
        };
        let id = plan.add_dataset(name, &shape, dtype)?;
        plan.set_dataset_attr(id, "units", AttrValue::Str(units.into()))?;
        plan.set_dataset_attr(id, "frame", AttrValue::Str(frame.into()))?;
        Ok::<_, H5WriteError>(id)
    };
    let pose_units = "m, m, m, rad, rad, rad";
    let t = add("/t", None, H5Dtype::F64, "s", "-")?;
    let eta = add("/eta", Some(6), H5Dtype::F64, pose_units, "NED")?;
    let nu = add(
        "/nu",
        Some(6),
        H5Dtype::F64,
        "m/s, m/s, m/s, rad/s, rad/s, rad/s",
        "body",
    )?;
    let eta_des = add("/eta_des", Some(6), H5Dtype::F64, pose_units, "NED")?;
    let error = add("/error", Some(6), H5Dtype::F64, pose_units, "NED")?;
    let thrust = add("/thrust", Some(k), H5Dtype::F64, "N", "thruster axes")?;
    let saturated = add("/saturated", Some(k), H5Dtype::U8, "1 = at ±T_max", "-")?;
    let wrench = add(
        "/magnetic_wrench_body",
        Some(6),
        H5Dtype::F64,
        "N, N, N, N·m, N·m, N·m",
        "body, about the CV",
    )?;
    let b_cv = add("/B_cv_fcc", Some(3), H5Dtype::F64, "T", "FCC")?;
    let pos = add("/position_fcc", Some(3), H5Dtype::F64, "m", "FCC")?;
    let pos_des = add("/position_des_fcc", Some(3), H5Dtype::F64, "m", "FCC")?;
    plan.set_dataset_attr(
        thrust,
        "thruster_names",
        AttrValue::Str(series.thruster_names.join(",")),
    )?;
    plan.set_dataset_attr(
        thrust,
        "max_thrust_n",
        AttrValue::F64Array(series.max_thrust_n.to_vec()),
    )?;
    let root = [
        ("scenario_toml", AttrValue::Str(attrs.scenario_toml.clone())),
        ("vehicle_toml", AttrValue::Str(attrs.vehicle_toml.clone())),
        ("controller", AttrValue::Str(attrs.controller.clone())),
        ("units", AttrValue::Str(RUN_UNITS.into())),
        ("frames", AttrValue::Str(RUN_FRAMES.into())),
        ("fluxmap_version", AttrValue::Str(FLUXMAP_VERSION.into())),
        ("control_period_s", AttrValue::F64(log.control_period_s())),
    ];
    for (name, value) in root {
        plan.set_attr("/", name, value)?;
    }
    if let Some(m) = &attrs.map {
        plan.set_attr("/", "map", AttrValue::Str(m.clone()))?;
    }
    if let Some(m) = attrs.body_moment_am2 {
        plan.set_attr(
            "/",
            "body_moment_am2",
            AttrValue::F64Array(vec![m.x, m.y, m.z]),
        )?;
    }
    let w = H5Writer::create(path, &plan)?;
    w.write_all(t, &log.t)?;
    w.write_all(eta, &flat6(&log.eta))?;
    w.write_all(nu, &flat6(&log.nu))?;
    w.write_all(eta_des, &flat6(&log.eta_des))?;
    w.write_all(error, &flat6(&log.error))?;
    w.write_all(thrust, &log.commands_n)?;
    let flags: Vec<u8> = log.saturated.iter().map(|&s| u8::from(s)).collect();
    w.write_all(saturated, &flags)?;
    w.write_all(wrench, &flat6(&log.disturbance))?;
    let b: Vec<f64> = series
        .b_cv_fcc
        .iter()
        .flat_map(|b| [b.x, b.y, b.z])
        .collect();
    w.write_all(b_cv, &b)?;
    w.write_all(pos, &fcc_positions(&log.eta))?;
    w.write_all(pos_des, &fcc_positions(&log.eta_des))?;
    Ok(w)
}
