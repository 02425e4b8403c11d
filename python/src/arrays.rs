//! Arrays at the boundary: points in, fields out.

use fluxmap::math::{FieldSample, MAX_COORD_M, Vec3};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    IntoPyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::{type_err, value_err};

/// Points read from a Python argument, with the leading shape of the input (`[n]` for an
/// `(n, d)` array, `[]` for a single `(d,)` point) so results can take the same form.
pub(crate) struct Points<const D: usize> {
    /// The points.
    pub points: Vec<[f64; D]>,
    /// `[n]` or `[]`.
    pub lead: Vec<usize>,
}

impl Points<3> {
    /// As library vectors.
    pub fn vec3(&self) -> Vec<Vec3> {
        self.points
            .iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect()
    }
}

/// Read `obj` as points of dimension `D`: a float64, C-contiguous numpy array of shape
/// `(n, D)` or `(D,)`, or any sequence numpy converts to float64 (lists, tuples). Every
/// coordinate must be finite and within ±`MAX_COORD_M` m.
pub(crate) fn points<const D: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Points<D>> {
    let py = obj.py();
    let converted;
    let arr = match obj.cast::<PyUntypedArray>() {
        Ok(a) => a,
        Err(_) => {
            let np = py.import("numpy")?;
            converted = np
                .call_method1("asarray", (obj, np.getattr("float64")?))
                .map_err(|e| {
                    type_err(format!(
                        "{what} must be a float64 array of shape (n, {D}) or ({D},), or a \
                         sequence convertible to one ({e})"
                    ))
                })?;
            converted.cast::<PyUntypedArray>()?
        }
    };
    let dtype = arr.dtype();
    if !dtype.is_equiv_to(&numpy::dtype::<f64>(py)) {
        return Err(type_err(format!(
            "{what} must have dtype float64, got {} (convert with numpy.asarray({what}, \
             dtype=numpy.float64))",
            dtype.str()?
        )));
    }
    let shape = arr.shape().to_vec();
    let lead = match shape.as_slice() {
        [n, d] if *d == D => vec![*n],
        [d] if *d == D => vec![],
        _ => {
            return Err(value_err(format!(
                "{what} must have shape (n, {D}) or ({D},), got {}",
                py_shape(&shape)
            )));
        }
    };
    if !arr.is_c_contiguous() {
        return Err(value_err(format!(
            "{what} must be C-contiguous (pass numpy.ascontiguousarray({what}))"
        )));
    }
    let typed = arr.cast::<PyArrayDyn<f64>>()?;
    let ro = typed.readonly();
    let flat = ro
        .as_slice()
        .map_err(|e| value_err(format!("{what}: {e}")))?;
    let mut points = Vec::with_capacity(flat.len() / D);
    for (i, c) in flat.chunks_exact(D).enumerate() {
        let mut p = [0.0; D];
        p.copy_from_slice(c);
        if let Some(k) = p
            .iter()
            .position(|v| !v.is_finite() || v.abs() > MAX_COORD_M)
        {
            let why = if p[k].is_finite() {
                format!("is beyond ±{MAX_COORD_M:e} m (fluxmap.MAX_COORD_M)")
            } else {
                "is not finite".to_string()
            };
            return Err(value_err(format!(
                "{what}[{i}] = {p:?}: coordinate {k} ({}) {why}",
                p[k]
            )));
        }
        points.push(p);
    }
    Ok(Points { points, lead })
}

/// `shape` as Python prints a tuple: `(5,)`, `(2, 4)`.
fn py_shape(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A float64 array of shape `lead + tail` from row-major `data`.
pub(crate) fn array<'py>(
    py: Python<'py>,
    lead: &[usize],
    tail: &[usize],
    data: Vec<f64>,
) -> Bound<'py, PyArrayDyn<f64>> {
    let shape: Vec<usize> = lead.iter().chain(tail).copied().collect();
    ArrayD::from_shape_vec(IxDyn(&shape), data)
        .expect("data matches its shape")
        .into_pyarray(py)
}

/// A bool array of shape `lead`.
pub(crate) fn bool_array<'py>(
    py: Python<'py>,
    lead: &[usize],
    data: Vec<bool>,
) -> Bound<'py, PyArrayDyn<bool>> {
    ArrayD::from_shape_vec(IxDyn(lead), data)
        .expect("data matches its shape")
        .into_pyarray(py)
}

/// B as an array of shape `lead + (3,)` (T).
pub(crate) fn b_array<'py>(
    py: Python<'py>,
    lead: &[usize],
    s: &[FieldSample],
) -> Bound<'py, PyArrayDyn<f64>> {
    let data = s.iter().flat_map(|s| [s.b.x, s.b.y, s.b.z]).collect();
    array(py, lead, &[3], data)
}

/// The Jacobians as an array of shape `lead + (3, 3)`, `J[..., i, j] = ∂B_i/∂x_j` (T/m).
pub(crate) fn j_array<'py>(
    py: Python<'py>,
    lead: &[usize],
    s: &[FieldSample],
) -> Bound<'py, PyArrayDyn<f64>> {
    let mut data = Vec::with_capacity(9 * s.len());
    for s in s {
        for i in 0..3 {
            for j in 0..3 {
                data.push(s.g[(i, j)]);
            }
        }
    }
    array(py, lead, &[3, 3], data)
}

/// The on-source flags as a bool array of shape `lead`.
pub(crate) fn on_source_array<'py>(
    py: Python<'py>,
    lead: &[usize],
    s: &[FieldSample],
) -> Bound<'py, PyArrayDyn<bool>> {
    bool_array(py, lead, s.iter().map(|s| s.on_source).collect())
}

/// `(B, J)`, or `(B, J, on_source)` when `on_source`, as the `field_and_jacobian` results.
pub(crate) fn b_j_tuple(
    py: Python<'_>,
    lead: &[usize],
    s: &[FieldSample],
    on_source: bool,
) -> PyResult<Py<PyAny>> {
    let b = b_array(py, lead, s);
    let j = j_array(py, lead, s);
    Ok(if on_source {
        (b, j, on_source_array(py, lead, s))
            .into_pyobject(py)?
            .into_any()
            .unbind()
    } else {
        (b, j).into_pyobject(py)?.into_any().unbind()
    })
}

/// Rows of equal-length vectors as an `(n, k)` array.
pub(crate) fn rows<'py, const K: usize>(
    py: Python<'py>,
    rows: impl ExactSizeIterator<Item = [f64; K]>,
) -> Bound<'py, PyArrayDyn<f64>> {
    let n = rows.len();
    array(py, &[n], &[K], rows.flatten().collect())
}
