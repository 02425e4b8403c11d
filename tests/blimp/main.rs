//! Integration tests of the `blimp` area, one module per topic (one test binary: the
//! crate is linked once).

mod control;
mod descent;
mod feasibility;
mod magnetic;
mod model;
mod monte_carlo;
mod sim;
mod trajectory;
