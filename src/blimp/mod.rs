//! Blimp (Blimpduino 2) 6-DOF simulation of SPEC §5: vehicle model, kinematics, integrators,
//! trajectories, controllers and the magnetic disturbance from field maps.
//!
//! State conventions (SPEC §5): η = [x, y, z, φ, θ, ψ] in the NED frame (m, rad),
//! ν = [u, v, w, p, q, r] in the body frame (x forward, y starboard, z down; m/s, rad/s).
//! Generalized forces τ = [X, Y, Z, K, M, N] in body axes (N, N·m) about the centre of volume.
//!
//! Layering: this module uses `math`, `field` and the pure equivalent-dipole formulas of
//! `magnet::model`; it never uses `fem`, `io` or `cli`.

/// A 6-vector (η, ν, τ), SI units.
pub type Vec6 = nalgebra::SVector<f64, 6>;
/// A 6×6 matrix (mass, Coriolis, damping, kinematic Jacobian), SI units.
pub type Mat6 = nalgebra::SMatrix<f64, 6, 6>;

pub mod added_mass;
pub mod analysis;
pub mod collision;
pub mod control;
pub mod dynamics;
pub mod feasibility;
pub mod integrate;
pub mod kinematics;
pub mod linearize;
pub mod magnetic;
pub mod route;
pub mod scenario;
pub mod sim;
pub mod thrusters;
pub mod trajectory;
pub mod vehicle;
