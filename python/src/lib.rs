//! Python bindings of fluxmap (`fluxmap._fluxmap`, re-exported by the `fluxmap` package).
//!
//! A thin layer over the library: every function converts its arguments, checks the arrays
//! it is handed (dtype float64, C-contiguous, shape, finite coordinates within
//! [`fluxmap::math::MAX_COORD_M`]), releases the GIL, calls one library entry point and
//! converts the result. Library errors arrive as `fluxmap.FluxmapError` carrying the
//! library's error chain ([`fluxmap::math::error_text::error_chain`]). Units are SI, frames
//! those of the library (field sources and maps in the FCC frame).
#![warn(missing_docs)]

use pyo3::create_exception;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

mod arrays;
mod blimp;
mod fem2d;
mod maps;
mod motor;
mod sources;

create_exception!(
    _fluxmap,
    FluxmapError,
    PyValueError,
    "An error reported by the fluxmap library; the message is the library's error chain \
     (the file, line and key of a bad input, the flag or the point concerned)."
);

/// A library error as a `FluxmapError` with the full error chain.
pub(crate) fn lib_err(e: &(dyn std::error::Error + 'static)) -> PyErr {
    FluxmapError::new_err(fluxmap::math::error_text::error_chain(e))
}

/// A `TypeError` with `msg`.
pub(crate) fn type_err(msg: impl Into<String>) -> PyErr {
    PyTypeError::new_err(msg.into())
}

/// A `ValueError` with `msg`.
pub(crate) fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// The extension module.
#[pymodule]
fn _fluxmap(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("FluxmapError", m.py().get_type::<FluxmapError>())?;
    m.add("MU0", fluxmap::math::MU0)?;
    m.add("MAX_COORD_M", fluxmap::math::MAX_COORD_M)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    sources::register(m)?;
    maps::register(m)?;
    motor::register(m)?;
    blimp::register(m)?;
    fem2d::register(m)?;
    Ok(())
}
