//! Workflows: one call per user task, shared by the CLI, tests, examples and benches — the
//! map pipelines (field map, disturbance map, feasibility map, table import; streamed to
//! their files in bounded memory), the 2-D FEM build-solve-sample, the 3-D torque sweep of
//! the motor and its dipole fit, the blimp scenario flight (`simulate`, with its figures and
//! JSON figures of merit), and their figures.

pub mod dipole_fit;
pub mod disturbance_map;
pub mod feasibility_map;
pub mod fem2d;
pub mod fem2d_run;
pub mod field_map;
pub mod import_map;
pub mod plots;
pub mod probe;
pub mod simulate;
pub mod simulate_output;
pub mod simulate_plots;
pub mod simulate_summary;
pub mod torque_sweep;
