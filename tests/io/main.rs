//! Integration tests of the `io` area, one module per topic (one test binary: the
//! crate is linked once).

mod h5;
mod interp;
mod svg_heat_map;
mod svg_plot;
mod vtk;
