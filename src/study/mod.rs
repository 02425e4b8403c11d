//! Workflows: one call per user task, shared by the CLI, tests, examples and benches — the
//! map pipelines (field map, disturbance map, feasibility map, table import; streamed to
//! their files in bounded memory), the 2-D FEM build-solve-sample, the blimp scenario
//! flight (`simulate`, with its figures and JSON figures of merit), and the figures of torque
//! sweeps and dipole fits.

pub mod disturbance_map;
pub mod feasibility_map;
pub mod fem2d;
pub mod field_map;
pub mod import_map;
pub mod plots;
pub mod simulate;
pub mod simulate_plots;
pub mod simulate_summary;
