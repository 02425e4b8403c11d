//! Workflows: one call per user task, shared by the CLI, tests, examples and benches
//! (issue 13's target layer above the domain modules and `io`). So far it holds the
//! figures of torque sweeps and dipole fits.

pub mod fem2d;
pub mod plots;
