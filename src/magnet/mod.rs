//! Motor magnetic models from torque sweeps (SPEC §4.2–4.3, issue 4): a permanent rotor
//! moment m1 ⊥ the motor axis and an induced cover moment m2 along it, extracted from
//! τ(θ) in uniform fields by the thesis's procedure and by least squares.
//!
//! - [`sweep`]: validated sweep data ([`TorqueSweep`]);
//! - [`model`]: the torque model, its flip s(θ) and its stable equilibria;
//! - [`thesis_fit`](mod@thesis_fit): the thesis procedure (SPEC §4.3) and its component fits;
//! - [`lsq_fit`]: the least-squares fit with uncertainties, and component fits;
//! - [`m2_law`]: m2(B) = m2_sat tanh(B/B_s) over several fields;
//! - [`torque_sweep`]: the sweeps themselves, by 3-D FEM of the motor in a uniform field.

mod levmar;
pub mod lsq_fit;
pub mod m2_law;
pub mod model;
pub mod sweep;
pub mod thesis_fit;
pub mod torque_sweep;

pub use lsq_fit::{
    ComponentFit, Estimate, FieldFit, FitError, LmStop, LsqFit, LsqOptions, fit_components,
    fit_total,
};
pub use m2_law::{M2Law, M2LawFit, fit_m2_law, fit_m2_law_best_iterate};
pub use model::TorqueModel;
pub use sweep::{FieldSweep, RowUnit, SweepError, SweepOptions, SweepRow, TorqueSweep};
pub use thesis_fit::{ThesisComponents, ThesisFit, thesis_components, thesis_fit};
pub use torque_sweep::{
    CoverMaterial, MotorError, MotorGeometry, MotorMagnetics, MotorSweep, MotorSweepSolver,
    PointSolver, SweepPath, TorquePoint, sweep_geometry,
};
