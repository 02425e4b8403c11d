//! Integration tests of the `robustness` area, one module per topic (one test binary: the
//! crate is linked once).

#[path = "../common/cli.rs"]
mod cli_common;

mod determinism;
mod mutation;
mod parsers;
