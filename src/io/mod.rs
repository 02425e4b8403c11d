//! File formats: TOML source models, HDF5 field maps, VTK, CSV.

pub mod csv;
pub mod h5read;
pub mod h5write;
pub mod source_toml;
pub mod vtk;
