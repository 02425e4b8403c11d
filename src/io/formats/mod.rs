//! Encoders and decoders of file formats, free of domain types: the HDF5 writer and reader,
//! VTK image data, SVG plots, bounded reads of text inputs, TOML diagnostics (file, line and
//! key of a bad value) and the
//! atomic commit protocol (temporary names, all outputs of a run renamed together or none).

pub mod atomic;
pub mod h5read;
pub mod h5write;
pub mod svg_plot;
pub mod text_input;
pub mod toml_diag;
pub mod vtk;
