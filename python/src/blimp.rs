//! The blimp: vehicle analysis and scenario flights.

use std::path::{Path, PathBuf};

use fluxmap::blimp::analysis::analyze;
use fluxmap::blimp::magnetic::position_fcc;
use fluxmap::io::files::vehicle_toml::load_vehicle;
use fluxmap::io::formats::atomic::RunFiles;
use fluxmap::study::simulate::{SimulateRequest, prepare};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{array, rows};
use crate::lib_err;

/// A JSON value as Python objects (through the `json` module: dicts, lists, floats, None).
pub(crate) fn json_to_py<'py>(
    py: Python<'py>,
    v: &serde_json::Value,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).expect("a JSON value serialises");
    py.import("json")?.call_method1("loads", (text,))
}

/// The SPEC §5 analysis of a vehicle file (`fluxmap blimp analyze`): hover trim,
/// longitudinal and lateral linear models with modes and controllability, transfer
/// functions; a dict with the library's field names (SI units).
#[pyfunction]
fn analyze_vehicle<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let a = py
        .detach(|| -> Result<_, Box<dyn std::error::Error + Send + Sync>> {
            let v = load_vehicle(&path)?;
            Ok(analyze(&v)?)
        })
        .map_err(|e| lib_err(&*e))?;
    json_to_py(py, &serde_json::to_value(&a).expect("serialisable"))
}

/// Fly a scenario once (`fluxmap simulate`, nominal vehicle); `map` overrides the scenario's
/// `disturbance.map`. Returns a dict of numpy time series at the control instants (the run
/// layout of `fluxmap simulate --out RUN.h5`) plus `thruster_names`, `warnings` (route
/// clearance) and `summary`.
#[pyfunction]
#[pyo3(signature = (scenario, map = None))]
fn fly_scenario<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    map: Option<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut warnings: Vec<String> = Vec::new();
    let r = py.detach(|| {
        let mut files = RunFiles::new();
        let prepared = prepare(
            &SimulateRequest {
                scenario_path: &scenario,
                map_override: map.as_deref().map(Path::new),
                monte_carlo_cases: None,
            },
            &mut files,
            &mut |w| warnings.push(w.to_string()),
        )?;
        let flight = prepared.fly()?;
        Ok::<_, fluxmap::study::simulate::SimulateError>((prepared, flight))
    });
    let (prepared, flight) = r.map_err(|e| lib_err(&e))?;
    let log = &flight.log;
    let n = log.len();
    let k = log.thrusters();
    let d = PyDict::new(py);
    let six =
        |v: &[fluxmap::blimp::Vec6]| rows::<6>(py, v.iter().map(|x| std::array::from_fn(|i| x[i])));
    d.set_item("t", array(py, &[n], &[], log.t.clone()))?;
    d.set_item("eta", six(&log.eta))?;
    d.set_item("nu", six(&log.nu))?;
    d.set_item("eta_des", six(&log.eta_des))?;
    d.set_item("error", six(&log.error))?;
    d.set_item("thrust", array(py, &[n], &[k], log.commands_n.clone()))?;
    d.set_item(
        "saturated",
        crate::arrays::bool_array(py, &[n, k], log.saturated.clone()),
    )?;
    d.set_item("magnetic_wrench_body", six(&log.disturbance))?;
    d.set_item(
        "B_cv_fcc",
        rows::<3>(py, flight.b_cv_fcc.iter().map(|b| [b.x, b.y, b.z])),
    )?;
    let pos = |v: &[fluxmap::blimp::Vec6]| {
        rows::<3>(
            py,
            v.iter().map(|e| {
                let p = position_fcc(e);
                [p.x, p.y, p.z]
            }),
        )
    };
    d.set_item("position_fcc", pos(&log.eta))?;
    d.set_item("position_des_fcc", pos(&log.eta_des))?;
    let names: Vec<String> = prepared
        .scenario
        .vehicle
        .thrusters()
        .iter()
        .map(|t| t.name.clone())
        .collect();
    d.set_item("thruster_names", names)?;
    d.set_item("control_period_s", log.control_period_s())?;
    d.set_item("warnings", warnings)?;
    d.set_item(
        "summary",
        json_to_py(
            py,
            &serde_json::to_value(log.summary()).expect("serialisable"),
        )?,
    )?;
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(analyze_vehicle, m)?)?;
    m.add_function(wrap_pyfunction!(fly_scenario, m)?)?;
    Ok(())
}
