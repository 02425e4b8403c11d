//! Files: `formats` holds the encoders and decoders (HDF5, VTK, SVG, TOML diagnostics) and
//! the one atomic commit protocol every writer uses, with no domain imports; `files` holds
//! one module per on-disk kind (field source, scenario, vehicle, Monte-Carlo, 2-D and 3-D
//! models, motor model, imported tables, probe CSV, run, torque sweep, 2-D FEM result),
//! each owning its read and its write. Schemas: `docs/`.

pub mod files;
pub mod formats;
