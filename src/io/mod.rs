//! File formats: TOML source models, HDF5 field maps, VTK, CSV, torque sweeps, motor
//! magnetic models and SVG plots.

pub mod atomic;
pub mod csv;
pub mod disturbance_map;
pub mod feasibility_map;
pub mod fem2d_output;
pub mod fem2d_toml;
pub mod fieldmap;
pub mod h5read;
pub mod h5write;
pub mod import_map;
pub mod monte_carlo_toml;
pub mod motor3d_toml;
pub mod motor_model;
pub mod run_csv;
pub mod run_h5;
pub mod scenario_toml;
pub mod source_toml;
pub mod svg_plot;
pub mod sweep_io;
pub mod table_import;
pub mod toml_diag;
pub mod vehicle_toml;
pub mod vtk;
