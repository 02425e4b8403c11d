//! One module per on-disk kind, owning its read and its write (schemas in `docs/`).

pub mod bands;
pub mod bh_table;
pub mod disturbance_map;
pub mod feasibility_map;
pub mod fem2d_result;
pub mod fem2d_toml;
pub mod field_map;
pub mod monte_carlo_toml;
pub mod motor3d_toml;
pub mod motor_model;
pub mod probe_csv;
pub mod run_csv;
pub mod run_h5;
pub mod scenario_toml;
pub mod source_toml;
pub mod table_import;
pub mod torque_sweep;
pub mod vehicle_toml;
