//! Integration tests of the `cli` area, one module per topic (one test binary: the
//! crate is linked once).

#[path = "../common/cli.rs"]
mod cli_common;

mod basics;
mod blimp;
mod data_safety;
mod dipole_fit;
mod feasibility;
mod fem2d_errors;
mod golden;
mod import_units;
mod input_checks;
mod magnets;
mod resource_guards;
mod simulate;
mod simulate_mc;
mod simulate_output;
mod torque_sweep;
