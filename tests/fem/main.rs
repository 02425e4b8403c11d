//! Integration tests of the `fem` area, one module per topic (one test binary: the
//! crate is linked once).

#[path = "../common/fem.rs"]
mod fem_common;

mod axisym;
mod errors;
mod fem2d_models;
mod fem3d_basic;
mod fem3d_motor;
mod fem3d_motor_convergence;
mod fem3d_sphere;
mod fem3d_superposition;
mod links;
mod multigrid;
mod nonlinear;
mod perf;
mod planar;
mod post_locate;
mod post_perf;
mod post_stress;
mod post_stress_axisym;
