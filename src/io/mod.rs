//! File formats: TOML source models, HDF5 field maps, VTK, CSV.
