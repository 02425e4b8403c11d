//! The motor: 3-D torque sweeps and equivalent-dipole fits.

use std::path::PathBuf;

use fluxmap::fem::SolveOptions;
use fluxmap::io::files::motor3d_toml::SweepOverrides;
use fluxmap::magnet::{Estimate, LsqOptions, SweepOptions, SweepPath, ThesisFit};
use fluxmap::study::dipole_fit::{
    DipoleFitRequest, DipoleFits, FitChoice, fit_dipoles, run_dipole_fit,
};
use fluxmap::study::torque_sweep::{TorqueSweepRequest, TorqueSweepRun, run_torque_sweep};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{Value, json};

use crate::arrays::array;
use crate::blimp::json_to_py;
use crate::{lib_err, value_err};

/// A finished 3-D torque sweep (`torque_sweep`), kept in memory for `dipole_fit`.
#[pyclass(frozen, name = "TorqueSweepRun", module = "fluxmap._fluxmap")]
pub struct SweepRun {
    run: TorqueSweepRun,
    origin: String,
}

#[pymethods]
impl SweepRun {
    /// The sweep's rows as 1-D arrays (geometries outer, fields, then angles):
    /// `field_T`, `r_m_mm`, `l_m_mm`, `theta_deg`, `tau_magnet_Nm`, `tau_cover_Nm`,
    /// `tau_total_Nm`, `tau_total_mxb_Nm` (θ from the field direction +y towards +x; torques
    /// τ_z about the motor centre).
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let g = &self.run.geometries;
        let n = self.run.n_solves();
        let col = |f: &dyn Fn(f64, f64, &fluxmap::magnet::TorquePoint) -> f64| {
            let v: Vec<f64> = g
                .iter()
                .flat_map(|g| g.points.iter().map(move |p| f(g.r_m_mm, g.l_m_mm, p)))
                .collect();
            array(py, &[n], &[], v)
        };
        d.set_item("field_T", col(&|_, _, p| p.field_t))?;
        d.set_item("r_m_mm", col(&|r, _, _| r))?;
        d.set_item("l_m_mm", col(&|_, l, _| l))?;
        d.set_item("theta_deg", col(&|_, _, p| p.theta_deg))?;
        d.set_item("tau_magnet_Nm", col(&|_, _, p| p.tau_magnet))?;
        d.set_item("tau_cover_Nm", col(&|_, _, p| p.tau_cover))?;
        d.set_item("tau_total_Nm", col(&|_, _, p| p.tau_total))?;
        d.set_item("tau_total_mxb_Nm", col(&|_, _, p| p.tau_total_mxb))?;
        Ok(d)
    }

    /// Per geometry: unknowns, tetrahedra, wall time (s) and solver path.
    fn geometries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<Value> = self
            .run
            .geometries
            .iter()
            .map(|g| {
                json!({ "r_m_mm": g.r_m_mm, "l_m_mm": g.l_m_mm, "dofs": g.n_dofs,
                        "tets": g.n_tets, "wall_s": g.wall_s, "solver_path": g.solver_path() })
            })
            .collect();
        json_to_py(py, &Value::Array(v))
    }

    /// The motor file swept.
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }
}

/// Sweep the torque of a 3-D motor file (`fluxmap torque-sweep`): `fields` (T), `angles`
/// (`"a:b:n"`, degrees), `r_m_mm`/`l_m_mm` (magnet radius/length grids, mm), `order` (1|2),
/// `mesh_size_mm`, `tolerance` (relative Newton residual, default 1e-6 as the CLI),
/// `solver` (`"auto"` superposition for a linear cover | `"per-angle"` Newton everywhere).
/// Runs on all cores with the GIL released; nothing is written.
#[pyfunction]
#[pyo3(signature = (motor, fields = None, angles = None, r_m_mm = None, l_m_mm = None, order = None, mesh_size_mm = None, tolerance = 1e-6, solver = "auto"))]
#[allow(clippy::too_many_arguments)]
fn torque_sweep(
    py: Python<'_>,
    motor: PathBuf,
    fields: Option<Vec<f64>>,
    angles: Option<String>,
    r_m_mm: Option<Vec<f64>>,
    l_m_mm: Option<Vec<f64>>,
    order: Option<u8>,
    mesh_size_mm: Option<f64>,
    tolerance: f64,
    solver: &str,
) -> PyResult<SweepRun> {
    let path = match solver {
        "auto" => SweepPath::Auto,
        "per-angle" => SweepPath::PerAngle,
        _ => {
            return Err(value_err(format!(
                "solver must be \"auto\" or \"per-angle\", got {solver:?}"
            )));
        }
    };
    let req = TorqueSweepRequest {
        motor: motor.clone(),
        overrides: SweepOverrides {
            fields_t: fields,
            angles,
            r_m_mm,
            l_m_mm,
            order,
            mesh_size_mm,
        },
        solve: SolveOptions {
            tolerance,
            ..SolveOptions::default()
        },
        path,
        out: None,
        csv: None,
        plot: None,
    };
    let run = py
        .detach(|| run_torque_sweep(&req, &|_, _| {}))
        .map_err(|e| lib_err(&e))?;
    Ok(SweepRun {
        run,
        origin: motor.display().to_string(),
    })
}

fn est(e: &Estimate) -> (f64, Option<f64>) {
    (e.value, e.std_err)
}

fn thesis_json(t: &ThesisFit) -> Value {
    json!({
        "method": "thesis", "field_t": t.field_t, "m1": t.m1_am2, "m2": t.m2_am2,
        "offset_deg": 0.0, "m1_err": null, "m2_err": null, "offset_err_deg": null,
        "flip_width": null, "flip_width_err": null,
        "residual_rms_n_m": t.residual_rms_n_m, "equilibrium_deg": t.equilibrium_deg,
    })
}

/// The fits as the dict behind `fluxmap.DipoleFitResult`.
fn fits_json(origin: &str, fields: Vec<f64>, notes: &[String], fits: &DipoleFits) -> Value {
    let thesis = fits.thesis.as_ref().map(|t| {
        let mut v = thesis_json(t.per_field.last().expect("a sweep has a field"));
        v["per_field"] = t.per_field.iter().map(thesis_json).collect();
        v
    });
    let lsq = fits.lsq.as_ref().map(|l| {
        let r = l.reference();
        let (m1, m1_err) = est(&l.m1_am2);
        let (m2, m2_err) = est(&r.m2_am2);
        let (off, off_err) = est(&l.offset_deg);
        let (w, w_err) = est(&l.flip_width);
        json!({
            "method": "lsq", "field_t": r.field_t, "m1": m1, "m2": m2, "offset_deg": off,
            "m1_err": m1_err, "m2_err": m2_err, "offset_err_deg": off_err,
            "flip_width": w, "flip_width_err": w_err, "residual_rms_n_m": l.residual_rms_n_m,
            "equilibrium_deg": r.equilibrium_deg.map(|e| e.value),
            "per_field": l.fields.iter().map(|f| json!({
                "field_t": f.field_t, "m2": f.m2_am2.value, "m2_err": f.m2_am2.std_err,
                "residual_rms_n_m": f.residual_rms_n_m,
                "equilibrium_deg": f.equilibrium_deg.map(|e| e.value) })).collect::<Vec<_>>(),
        })
    });
    json!({ "sweep": origin, "fields_t": fields, "notes": notes, "lsq": lsq, "thesis": thesis })
}

/// Fit the two-dipole motor model to a torque sweep (`fluxmap dipole-fit`): `sweep` is a
/// sweep file (CSV or HDF5) or a `torque_sweep` result; `field` (T) selects one field or
/// gives it to a file without one; `r_m_mm`, `l_m_mm` select a geometry; `method` is
/// `"thesis"`, `"lsq"` or `"both"`; `fit_offset` fits the rotor offset δ. Returns the dict
/// behind `fluxmap.DipoleFitResult` (m1, m2 in A·m², offset in degrees, standard errors).
#[pyfunction]
#[pyo3(signature = (sweep, field = None, method = "both", fit_offset = true, r_m_mm = None, l_m_mm = None))]
fn dipole_fit<'py>(
    py: Python<'py>,
    sweep: &Bound<'py, PyAny>,
    field: Option<f64>,
    method: &str,
    fit_offset: bool,
    r_m_mm: Option<f64>,
    l_m_mm: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let choice = match method {
        "thesis" => FitChoice::Thesis,
        "lsq" => FitChoice::LeastSquares,
        "both" => FitChoice::Both,
        _ => {
            return Err(value_err(format!(
                "method must be \"thesis\", \"lsq\" or \"both\", got {method:?}"
            )));
        }
    };
    if r_m_mm.is_some() != l_m_mm.is_some() {
        return Err(value_err("give both r_m_mm and l_m_mm, or neither"));
    }
    let options = SweepOptions {
        field_t: field,
        geometry_mm: r_m_mm.zip(l_m_mm),
    };
    let v = if let Ok(run) = sweep.cast::<SweepRun>() {
        let run = run.get();
        py.detach(
            || -> Result<Value, Box<dyn std::error::Error + Send + Sync>> {
                let s = run.run.torque_sweep(&run.origin, &options)?;
                let lsq = LsqOptions {
                    fit_offset,
                    ..LsqOptions::default()
                };
                let fits = fit_dipoles(&s, choice, &lsq)?;
                let fields = s.fields.iter().map(|f| f.field_t).collect();
                Ok(fits_json(&s.origin, fields, &s.notes, &fits))
            },
        )
        .map_err(|e| lib_err(&*e))?
    } else {
        let path: PathBuf = sweep.extract().map_err(|_| {
            crate::type_err("sweep must be a path (str or os.PathLike) or a TorqueSweep")
        })?;
        let req = DipoleFitRequest {
            sweep: path,
            options,
            choice,
            fit_offset,
            model_out: None,
            plot: None,
        };
        let r = py
            .detach(|| run_dipole_fit(&req))
            .map_err(|e| lib_err(&e))?;
        let fields = r.sweep.fields.iter().map(|f| f.field_t).collect();
        fits_json(&r.sweep.origin, fields, &r.sweep.notes, &r.fits)
    };
    json_to_py(py, &v)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<SweepRun>()?;
    m.add_function(wrap_pyfunction!(torque_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(dipole_fit, m)?)?;
    Ok(())
}
