//! Integration tests of the `field` area, one module per topic (one test binary: the
//! crate is linked once).

#[path = "../common/field.rs"]
mod field_common;

mod fields_shipped;
mod magnet_fit;
mod magnet_io;
mod map_interpolation;
mod permanent_magnets;
mod sources_consistency;
