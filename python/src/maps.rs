//! Field maps (SPEC §6 HDF5): open and sample.

use std::path::PathBuf;

use fluxmap::field::interp::{FieldMap as LibMap, Method};
use fluxmap::io::files::field_map::read_field_map;
use fluxmap::math::FieldSample;
use pyo3::prelude::*;

use crate::arrays::{array, b_array, b_j_tuple, points};
use crate::{lib_err, value_err};

/// Batches up to this size are sampled on the calling thread.
const SERIAL_MAX: usize = 512;

/// A field map read into memory (`open_map`): B and its Jacobian on a regular grid in the
/// FCC frame, interpolated tricubically (default) or trilinearly. Points outside the grid
/// box are an error, as in the library (`FieldMap::sample`).
#[pyclass(frozen, module = "fluxmap._fluxmap")]
pub struct FieldMap {
    pub(crate) map: LibMap,
    source_toml: String,
    units: String,
    version: String,
    path: PathBuf,
}

fn method(name: &str) -> PyResult<Method> {
    match name {
        "tricubic" => Ok(Method::Tricubic),
        "trilinear" => Ok(Method::Trilinear),
        _ => Err(value_err(format!(
            "method must be \"tricubic\" or \"trilinear\", got {name:?}"
        ))),
    }
}

impl FieldMap {
    fn samples(
        &self,
        py: Python<'_>,
        pts: Vec<fluxmap::math::Vec3>,
        m: Method,
    ) -> PyResult<Vec<FieldSample>> {
        let r = py.detach(|| {
            if pts.len() <= SERIAL_MAX {
                self.map.sample_many(&pts, m)
            } else {
                self.map.par_sample_many(&pts, m)
            }
        });
        r.map_err(|e| lib_err(&e))
    }
}

#[pymethods]
impl FieldMap {
    /// B (T) at `points` (m, FCC), `(n, 3)` → `(n, 3)`; a point outside the grid raises
    /// `FluxmapError` naming it and the grid box.
    #[pyo3(signature = (points, method = "tricubic"))]
    fn field<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        method: &str,
    ) -> PyResult<Py<PyAny>> {
        let m = self::method(method)?;
        let p = self::points::<3>(points, "points")?;
        let s = self.samples(py, p.vec3(), m)?;
        Ok(b_array(py, &p.lead, &s).into_any().unbind())
    }

    /// `(B, J)` at `points` (m, FCC): B `(n, 3)` T, J `(n, 3, 3)` T/m with
    /// `J[k, i, j] = ∂B_i/∂x_j`; `on_source=True` adds the bool `(n,)` flags of points whose
    /// stencil touches an on-source node. Off-grid points raise `FluxmapError`.
    #[pyo3(signature = (points, method = "tricubic", on_source = false))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        method: &str,
        on_source: bool,
    ) -> PyResult<Py<PyAny>> {
        let m = self::method(method)?;
        let p = self::points::<3>(points, "points")?;
        let s = self.samples(py, p.vec3(), m)?;
        b_j_tuple(py, &p.lead, &s, on_source)
    }

    /// Whether each point lies in the grid box, bool `(n,)`.
    fn contains<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let p = self::points::<3>(points, "points")?;
        let inside = p.vec3().iter().map(|q| self.map.contains(q)).collect();
        Ok(crate::arrays::bool_array(py, &p.lead, inside)
            .into_any()
            .unbind())
    }

    /// The grid coordinates `(x, y, z)` (m, FCC), three 1-D arrays.
    #[getter]
    fn axes<'py>(&self, py: Python<'py>) -> PyResult<Py<PyAny>> {
        let g = self.map.grid();
        let a = |ax: &fluxmap::field::grid::Axis| {
            let c = ax.coordinates();
            array(py, &[c.len()], &[], c)
        };
        Ok((a(&g.x), a(&g.y), a(&g.z))
            .into_pyobject(py)?
            .into_any()
            .unbind())
    }

    /// Grid shape `(nx, ny, nz)`.
    #[getter]
    fn shape(&self) -> (usize, usize, usize) {
        let [a, b, c] = self.map.grid().shape();
        (a, b, c)
    }

    /// B at the grid nodes, `(nx, ny, nz, 3)` (T).
    #[getter(B)]
    fn b_nodes<'py>(&self, py: Python<'py>) -> Py<PyAny> {
        let [a, b, c] = self.map.grid().shape();
        let data = self.map.b().iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        array(py, &[a, b, c], &[3], data).into_any().unbind()
    }

    /// The map's `source_toml` attribute (the source-file text it was computed from).
    #[getter]
    fn source_toml(&self) -> &str {
        &self.source_toml
    }

    /// The map's `units` attribute.
    #[getter]
    fn units(&self) -> &str {
        &self.units
    }

    /// The fluxmap version that wrote the map.
    #[getter]
    fn fluxmap_version(&self) -> &str {
        &self.version
    }

    fn __repr__(&self) -> String {
        let [a, b, c] = self.map.grid().shape();
        format!("FieldMap({:?}, shape=({a}, {b}, {c}))", self.path)
    }
}

/// Open a SPEC §6 field map (HDF5, as `fluxmap fieldmap` writes it) into memory.
#[pyfunction]
fn open_map(py: Python<'_>, path: PathBuf) -> PyResult<FieldMap> {
    let data = py
        .detach(|| read_field_map(&path))
        .map_err(|e| lib_err(&e))?;
    let (source_toml, units, version) = (
        data.source_toml.clone(),
        data.units.clone(),
        data.fluxmap_version.clone(),
    );
    let map = data.into_field_map().map_err(|e| lib_err(&e))?;
    Ok(FieldMap {
        map,
        source_toml,
        units,
        version,
        path,
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<FieldMap>()?;
    m.add_function(wrap_pyfunction!(open_map, m)?)?;
    Ok(())
}
