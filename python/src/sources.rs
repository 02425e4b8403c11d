//! Field sources: constructors, TOML loading, B and its Jacobian at points, maps.
//!
//! A model is always held with its source-file text: the constructors write the one-source
//! TOML table of their arguments (`[[solenoid]]`, `[[loop]]`, …) and the library's
//! source-file parser validates and builds it ([`parse_source_model`]), so a model built in
//! Python passes exactly the checks of a file, and its text is what a field map records as
//! `source_toml` (and what `fluxmap fieldmap` reads back).

use std::path::PathBuf;

use fluxmap::field::batch::evaluate_parallel;
use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::io::files::field_map as field_map_file;
use fluxmap::io::files::source_toml::{load_source_model, parse_source_model};
use fluxmap::io::formats::atomic::RunFiles;
use fluxmap::math::{FieldSample, FieldSource, Vec3};
use fluxmap::sources::SourceModel as LibModel;
use fluxmap::study::field_map::{plan_map_outputs, write_field_map};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use toml::Value;

use crate::arrays::{b_array, b_j_tuple};
use crate::{lib_err, value_err};

/// Batches up to this size are evaluated on the calling thread (a rayon dispatch costs
/// microseconds; the results are the same bit for bit, `field::batch`).
const SERIAL_MAX: usize = 512;

/// A superposition of field sources (thick solenoids, circular loops, polylines, point
/// dipoles, cuboid, cylinder and sphere magnets and a uniform background), in the FCC frame,
/// SI units.
///
/// Build one with `solenoid`, `loop`, `polyline`, `dipole`, `cuboid`, `cylinder`, `sphere`,
/// `uniform`, `load_sources` or
/// `SourceModel.from_toml`; combine with `+`. `toml` is its source-file text.
#[pyclass(frozen, module = "fluxmap._fluxmap")]
pub struct SourceModel {
    pub(crate) model: LibModel,
    text: String,
}

/// B and G of `model` at `pts`, with the GIL released; in parallel above [`SERIAL_MAX`].
pub(crate) fn evaluate(py: Python<'_>, model: &LibModel, pts: Vec<Vec3>) -> Vec<FieldSample> {
    py.detach(|| evaluate_batch(model, &pts))
}

/// B and G of `model` at `pts` on this thread, in parallel above [`SERIAL_MAX`].
fn evaluate_batch(model: &LibModel, pts: &[Vec3]) -> Vec<FieldSample> {
    let mut out = vec![FieldSample::ZERO; pts.len()];
    if pts.len() <= SERIAL_MAX {
        model.accumulate_field(pts, &mut out);
    } else {
        evaluate_parallel(model, pts, &mut out);
    }
    out
}

impl SourceModel {
    fn parse(text: String, origin: &str) -> PyResult<SourceModel> {
        let model = parse_source_model(&text, origin).map_err(|e| lib_err(&e))?;
        Ok(SourceModel { model, text })
    }
}

#[pymethods]
impl SourceModel {
    /// Parse source-file TOML text (`fields/*.toml` schema); `origin` names it in messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>"))]
    fn from_toml(text: String, origin: &str) -> PyResult<SourceModel> {
        SourceModel::parse(text, origin)
    }

    /// The source-file text of this model.
    #[getter]
    fn toml(&self) -> &str {
        &self.text
    }

    /// Numbers of solenoids, loops, polylines and dipoles, and the uniform field (T).
    #[getter]
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("solenoids", self.model.solenoids.len())?;
        d.set_item("loops", self.model.loops.len())?;
        d.set_item("polylines", self.model.polylines.len())?;
        d.set_item("dipoles", self.model.dipoles.len())?;
        d.set_item("cuboids", self.model.cuboids.len())?;
        d.set_item("cylinders", self.model.cylinders.len())?;
        d.set_item("spheres", self.model.spheres.len())?;
        let u = self.model.uniform;
        d.set_item("uniform_T", (u.x, u.y, u.z))?;
        Ok(d)
    }

    /// B (T) at `points` (m, FCC): float64 `(n, 3)` → `(n, 3)`, or one `(3,)` point → `(3,)`.
    fn field<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let p = crate::arrays::points::<3>(points, "points")?;
        let s = evaluate(py, &self.model, p.vec3());
        Ok(b_array(py, &p.lead, &s).into_any().unbind())
    }

    /// `(B, J)` at `points` (m, FCC): B `(n, 3)` in T and the Jacobian `(n, 3, 3)` in T/m,
    /// `J[k, i, j] = ∂B_i/∂x_j`; with `on_source=True` also a bool `(n,)`, true where a point
    /// lies on a filament wire, a point dipole or a magnet's edge (B and J there hold the other
    /// sources only).
    #[pyo3(signature = (points, on_source = false))]
    fn field_and_jacobian<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        on_source: bool,
    ) -> PyResult<Py<PyAny>> {
        let p = crate::arrays::points::<3>(points, "points")?;
        let s = evaluate(py, &self.model, p.vec3());
        b_j_tuple(py, &p.lead, &s, on_source)
    }

    /// H (A/m) at `points` (m, FCC), `(n, 3)` → `(n, 3)`: B/μ0 − M, where M = J/μ0 is the
    /// magnetization of the magnets containing a point (a magnet's surface counts as inside;
    /// outside every magnet H = B/μ0).
    fn h_field<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let p = crate::arrays::points::<3>(points, "points")?;
        let pts = p.vec3();
        let model = &self.model;
        let h = py.detach(|| {
            let mut s = evaluate_batch(model, &pts);
            for (x, s) in pts.iter().zip(s.iter_mut()) {
                s.b = model.h_a_per_m(x, &s.b);
            }
            s
        });
        Ok(b_array(py, &p.lead, &h).into_any().unbind())
    }

    /// The superposition of both models (their source-file texts concatenated and parsed
    /// again; two uniform fields must be given as one `uniform`).
    fn __add__(&self, other: &SourceModel) -> PyResult<SourceModel> {
        SourceModel::parse(
            format!("{}\n{}", self.text, other.text),
            "<SourceModel + SourceModel>",
        )
    }

    fn __repr__(&self) -> String {
        let m = &self.model;
        format!(
            "SourceModel(solenoids={}, loops={}, polylines={}, dipoles={}, cuboids={}, cylinders={}, spheres={}, uniform_T={:?})",
            m.solenoids.len(),
            m.loops.len(),
            m.polylines.len(),
            m.dipoles.len(),
            m.cuboids.len(),
            m.cylinders.len(),
            m.spheres.len(),
            [m.uniform.x, m.uniform.y, m.uniform.z]
        )
    }
}

/// Read a source file (`fields/*.toml`).
#[pyfunction]
fn load_sources(path: PathBuf) -> PyResult<SourceModel> {
    let (model, text) = load_source_model(&path).map_err(|e| lib_err(&e))?;
    Ok(SourceModel { model, text })
}

fn v3(v: [f64; 3]) -> Value {
    Value::Array(v.iter().map(|&x| Value::Float(x)).collect())
}

/// A model of one source: `table` as the single entry of `[[kind]]` (or `[kind]`), parsed.
fn one(kind: &str, table: toml::Table, array_of_tables: bool) -> PyResult<SourceModel> {
    let mut root = toml::Table::new();
    let entry = Value::Table(table);
    root.insert(
        kind.into(),
        if array_of_tables {
            Value::Array(vec![entry])
        } else {
            entry
        },
    );
    let text = toml::to_string(&root).map_err(|e| value_err(format!("{kind}: {e}")))?;
    SourceModel::parse(text, &format!("fluxmap.{kind}()"))
}

fn named(name: Option<String>) -> toml::Table {
    let mut t = toml::Table::new();
    if let Some(n) = name {
        t.insert("name".into(), Value::String(n));
    }
    t
}

/// A thick finite solenoid: the annulus `inner_radius ≤ ρ ≤ outer_radius` (m), `length` (m)
/// along `axis` (any direction, normalised) about `center` (m, FCC), with a uniform azimuthal
/// current density `current_density` (A/m², positive counter-clockwise seen from the tip of
/// `axis`) or the one giving `central_field` (T) at its centre; exactly one of the two.
#[pyfunction]
#[pyo3(signature = (center, axis, inner_radius, outer_radius, length, current_density = None, central_field = None, name = None))]
#[allow(clippy::too_many_arguments)]
fn solenoid(
    center: [f64; 3],
    axis: [f64; 3],
    inner_radius: f64,
    outer_radius: f64,
    length: f64,
    current_density: Option<f64>,
    central_field: Option<f64>,
    name: Option<String>,
) -> PyResult<SourceModel> {
    let mut t = named(name);
    t.insert("center".into(), v3(center));
    t.insert("axis".into(), v3(axis));
    t.insert("inner_radius".into(), Value::Float(inner_radius));
    t.insert("outer_radius".into(), Value::Float(outer_radius));
    t.insert("length".into(), Value::Float(length));
    if let Some(j) = current_density {
        t.insert("current_density".into(), Value::Float(j));
    }
    if let Some(b) = central_field {
        t.insert("central_field".into(), Value::Float(b));
    }
    one("solenoid", t, true)
}

/// A circular filament loop of `radius` (m) about `center` (m, FCC) normal to `axis`,
/// carrying `current` (A, positive counter-clockwise seen from the tip of `axis`).
#[pyfunction(name = "loop")]
#[pyo3(signature = (center, axis, radius, current, name = None))]
fn circular_loop(
    center: [f64; 3],
    axis: [f64; 3],
    radius: f64,
    current: f64,
    name: Option<String>,
) -> PyResult<SourceModel> {
    let mut t = named(name);
    t.insert("center".into(), v3(center));
    t.insert("axis".into(), v3(axis));
    t.insert("radius".into(), Value::Float(radius));
    t.insert("current".into(), Value::Float(current));
    one("loop", t, true)
}

/// A chain of straight filament segments through `points` (m, FCC; at least two) carrying
/// `current` (A) from the first point on; `closed` adds the segment back to the first.
#[pyfunction]
#[pyo3(signature = (points, current, closed = false, name = None))]
fn polyline(
    points: Vec<[f64; 3]>,
    current: f64,
    closed: bool,
    name: Option<String>,
) -> PyResult<SourceModel> {
    let mut t = named(name);
    t.insert(
        "points".into(),
        Value::Array(points.into_iter().map(v3).collect()),
    );
    t.insert("current".into(), Value::Float(current));
    t.insert("closed".into(), Value::Boolean(closed));
    one("polyline", t, true)
}

/// A point dipole of `moment` (A·m²) at `position` (m, FCC).
#[pyfunction]
#[pyo3(signature = (position, moment, name = None))]
fn dipole(position: [f64; 3], moment: [f64; 3], name: Option<String>) -> PyResult<SourceModel> {
    let mut t = named(name);
    t.insert("position".into(), v3(position));
    t.insert("moment".into(), v3(moment));
    one("dipole", t, true)
}

/// The orientation keys of a magnet table: `rotation` (the rows of R, local → FCC) or
/// `quaternion` (`[w, x, y, z]`), at most one; neither is the identity.
fn oriented(
    mut t: toml::Table,
    rotation: Option<[[f64; 3]; 3]>,
    quaternion: Option<[f64; 4]>,
) -> toml::Table {
    if let Some(r) = rotation {
        t.insert(
            "rotation".into(),
            Value::Array(r.into_iter().map(v3).collect()),
        );
    }
    if let Some(q) = quaternion {
        t.insert(
            "quaternion".into(),
            Value::Array(q.iter().map(|&x| Value::Float(x)).collect()),
        );
    }
    t
}

/// A uniformly polarized cuboid magnet centred on `position` (m, FCC) with full side lengths
/// `dimensions` (m) along its local x, y, z and polarization `polarization` J = μ0·M (T) in
/// its local frame; `rotation` (3×3, rows of R, local → FCC) or `quaternion` (`[w, x, y, z]`)
/// orients it (default: local = FCC axes) — magpylib's `Cuboid(dimension, polarization)`.
#[pyfunction]
#[pyo3(signature = (position, dimensions, polarization, rotation = None, quaternion = None, name = None))]
fn cuboid(
    position: [f64; 3],
    dimensions: [f64; 3],
    polarization: [f64; 3],
    rotation: Option<[[f64; 3]; 3]>,
    quaternion: Option<[f64; 4]>,
    name: Option<String>,
) -> PyResult<SourceModel> {
    let mut t = named(name);
    t.insert("position".into(), v3(position));
    t.insert("dimensions".into(), v3(dimensions));
    t.insert("polarization".into(), v3(polarization));
    one("cuboid", oriented(t, rotation, quaternion), true)
}

/// A uniformly polarized solid cylinder magnet centred on `position` (m, FCC), `diameter` and
/// `height` (m) with its axis along local z, polarization `polarization` (T, local frame: an
/// axial part along z and a diametral part in x, y); oriented as [`cuboid`] — magpylib's
/// `Cylinder(dimension=(d, h), polarization)`.
#[pyfunction]
#[pyo3(signature = (position, diameter, height, polarization, rotation = None, quaternion = None, name = None))]
fn cylinder(
    position: [f64; 3],
    diameter: f64,
    height: f64,
    polarization: [f64; 3],
    rotation: Option<[[f64; 3]; 3]>,
    quaternion: Option<[f64; 4]>,
    name: Option<String>,
) -> PyResult<SourceModel> {
    let mut t = named(name);
    t.insert("position".into(), v3(position));
    t.insert("diameter".into(), Value::Float(diameter));
    t.insert("height".into(), Value::Float(height));
    t.insert("polarization".into(), v3(polarization));
    one("cylinder", oriented(t, rotation, quaternion), true)
}

/// A uniformly polarized sphere magnet of `diameter` (m) centred on `position` (m, FCC),
/// polarization `polarization` (T, local frame); oriented as [`cuboid`] — magpylib's
/// `Sphere(diameter, polarization)`.
#[pyfunction]
#[pyo3(signature = (position, diameter, polarization, rotation = None, quaternion = None, name = None))]
fn sphere(
    position: [f64; 3],
    diameter: f64,
    polarization: [f64; 3],
    rotation: Option<[[f64; 3]; 3]>,
    quaternion: Option<[f64; 4]>,
    name: Option<String>,
) -> PyResult<SourceModel> {
    let mut t = named(name);
    t.insert("position".into(), v3(position));
    t.insert("diameter".into(), Value::Float(diameter));
    t.insert("polarization".into(), v3(polarization));
    one("sphere", oriented(t, rotation, quaternion), true)
}

/// A uniform background field `field` (T, FCC).
#[pyfunction]
fn uniform(field: [f64; 3]) -> PyResult<SourceModel> {
    let mut t = toml::Table::new();
    t.insert("field".into(), v3(field));
    one("uniform", t, false)
}

fn axis(name: &str, a: (f64, f64, usize)) -> PyResult<Axis> {
    Axis::new(a.0, a.1, a.2).map_err(|e| value_err(format!("{name} = {a:?}: {e}")))
}

/// Evaluate `sources` on the grid `x`, `y`, `z` (each `(start, stop, n)`, m, FCC) and write
/// the SPEC §6 field map to `out` (HDF5), and a `.vti` to `vtk`; the same checks and files
/// as `fluxmap fieldmap` (outputs in existing directories, distinct from each other, checked
/// against the free disk space before the work; written all or none).
/// Returns the summary of `fluxmap fieldmap --json` as a dict.
#[pyfunction]
#[pyo3(signature = (sources, out, x, y, z, vtk = None))]
fn write_map<'py>(
    py: Python<'py>,
    sources: &SourceModel,
    out: PathBuf,
    x: (f64, f64, usize),
    y: (f64, f64, usize),
    z: (f64, f64, usize),
    vtk: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let grid = Grid3::new(axis("x", x)?, axis("y", y)?, axis("z", z)?)
        .map_err(|e| value_err(e.to_string()))?;
    let n = grid.len() as u64;
    let summary = py.detach(|| -> Result<_, Box<dyn std::error::Error + Send + Sync>> {
        let mut files = RunFiles::new();
        plan_map_outputs(
            &mut files,
            ["out", "vtk"],
            &out,
            vtk.as_deref(),
            n,
            field_map_file::H5_BYTES_PER_NODE,
            field_map_file::VTI_BYTES_PER_POINT,
        )?;
        Ok(write_field_map(
            &sources.model,
            &grid,
            &sources.text,
            &out,
            vtk.as_deref(),
            &|_| {},
        )?)
    });
    let summary = summary.map_err(|e| lib_err(&*e))?;
    crate::blimp::json_to_py(py, &serde_json::to_value(&summary).expect("serialisable"))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<SourceModel>()?;
    m.add_function(wrap_pyfunction!(load_sources, m)?)?;
    m.add_function(wrap_pyfunction!(solenoid, m)?)?;
    m.add_function(wrap_pyfunction!(circular_loop, m)?)?;
    m.add_function(wrap_pyfunction!(polyline, m)?)?;
    m.add_function(wrap_pyfunction!(dipole, m)?)?;
    m.add_function(wrap_pyfunction!(uniform, m)?)?;
    m.add_function(wrap_pyfunction!(cuboid, m)?)?;
    m.add_function(wrap_pyfunction!(cylinder, m)?)?;
    m.add_function(wrap_pyfunction!(sphere, m)?)?;
    m.add_function(wrap_pyfunction!(write_map, m)?)?;
    Ok(())
}
