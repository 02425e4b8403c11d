//! Computed-torque control with thrust allocation as a sampled [`Controller`] (SPEC §5.2;
//! thesis appendix C.4.2): [`computed_torque`] with the vehicle's own M, n = C(ν)ν + D(ν)ν +
//! g(η), J and J̇, optionally cancelling the disturbance wrench of the control instant, then
//! [`ThrustAllocator`] maps the demanded τ to box-limited thruster commands (exact when the
//! thrusters span τ and none saturates; the least-squares compromise otherwise — with the
//! three Blimpduino thrusters only X, Z, M and N are reachable).

use super::super::control::ControlError;
use super::super::control::allocation::ThrustAllocator;
use super::super::control::computed_torque::{ComputedTorqueGains, ModelTerms, computed_torque};
use super::super::kinematics::jacobian;
use super::super::linearize::thruster_matrix;
use super::super::vehicle::{Vehicle, skew};
use super::super::{Mat6, Vec6};
use super::{ControlInput, Controller};
use crate::math::frames::body_to_ned;

/// J̇(η, ν) = dJ/dt along the motion for ZYX Euler angles: Ṙ = R S(ω) and
/// Ṫ = ∂T/∂φ φ̇ + ∂T/∂θ θ̇ with (φ̇, θ̇) from η̇ = J ν (differentiating T of
/// [`super::super::kinematics`] term by term). Errors where J is singular.
pub fn jacobian_dot(eta: &Vec6, nu: &Vec6) -> Result<Mat6, ControlError> {
    let j = jacobian(eta).map_err(|_| ControlError::Singular {
        what: "J(η) (Euler-angle kinematics at θ = ±90°)",
    })?;
    let eta_dot = j * nu;
    let (phi_dot, theta_dot) = (eta_dot[3], eta_dot[4]);
    let (sf, cf) = eta[3].sin_cos();
    let (st, ct) = eta[4].sin_cos();
    let tt = st / ct;
    let r = body_to_ned(eta[3], eta[4], eta[5]);
    let omega = crate::math::Vec3::new(nu[3], nu[4], nu[5]);
    let r_dot = r * skew(&omega);
    let sec = 1.0 / ct;
    let sec2 = sec * sec;
    // ∂T/∂φ and ∂T/∂θ, row-major.
    let dt_dphi = [
        [0.0, cf * tt, -sf * tt],
        [0.0, -sf, -cf],
        [0.0, cf * sec, -sf * sec],
    ];
    let dt_dtheta = [
        [0.0, sf * sec2, cf * sec2],
        [0.0, 0.0, 0.0],
        [0.0, sf * tt * sec, cf * tt * sec],
    ];
    let mut jd = Mat6::zeros();
    for a in 0..3 {
        for b in 0..3 {
            jd[(a, b)] = r_dot[(a, b)];
            jd[(3 + a, 3 + b)] = dt_dphi[a][b] * phi_dot + dt_dtheta[a][b] * theta_dot;
        }
    }
    Ok(jd)
}

/// Computed torque on the vehicle's own model, allocated to its thrusters.
#[derive(Debug, Clone)]
pub struct ComputedTorqueAutopilot {
    vehicle: Vehicle,
    gains: ComputedTorqueGains,
    allocator: ThrustAllocator,
    feed_forward: bool,
}

impl ComputedTorqueAutopilot {
    /// `feed_forward`: cancel the disturbance wrench reported at each control instant.
    /// The allocator weighs all six τ components equally with no effort term, limits ±T_max;
    /// it errors if the thruster map has dependent columns.
    pub fn new(
        vehicle: &Vehicle,
        gains: ComputedTorqueGains,
        feed_forward: bool,
    ) -> Result<Self, ControlError> {
        Self::with_task_weights(vehicle, gains, feed_forward, Vec6::repeat(1.0))
    }

    /// [`Self::new`] with the allocator's weights on the six τ components (each ≥ 0). With
    /// the three Blimpduino thrusters, weights [1, 1, 1, 0, 0, 1] give up roll and pitch (left
    /// to the pendulum restoring moment) for an exact X, Z and N; the equal weights of
    /// [`Self::new`] trade the surge force against the pitch moment the same thrusters make.
    pub fn with_task_weights(
        vehicle: &Vehicle,
        gains: ComputedTorqueGains,
        feed_forward: bool,
        task_weights: Vec6,
    ) -> Result<Self, ControlError> {
        let lower: Vec<f64> = vehicle
            .thrusters()
            .iter()
            .map(|t| -t.max_thrust_n)
            .collect();
        let upper: Vec<f64> = lower.iter().map(|l| -l).collect();
        let allocator =
            ThrustAllocator::new(thruster_matrix(vehicle), &lower, &upper, task_weights, 0.0)?;
        Ok(Self {
            vehicle: vehicle.clone(),
            gains,
            allocator,
            feed_forward,
        })
    }
}

impl Controller for ComputedTorqueAutopilot {
    fn reset(&mut self) {}

    fn commands(
        &mut self,
        input: &ControlInput<'_>,
        commands_n: &mut [f64],
    ) -> Result<(), ControlError> {
        let (eta, nu) = (input.eta, input.nu);
        let v = &self.vehicle;
        let j = jacobian(eta).map_err(|_| ControlError::Singular {
            what: "J(η) (Euler-angle kinematics at θ = ±90°)",
        })?;
        let jd = jacobian_dot(eta, nu)?;
        let n_term = v.coriolis_force(nu) + v.damping_force(nu) + v.restoring(eta[3], eta[4]);
        let model = ModelTerms {
            mass: v.mass_matrix(),
            n_term: &n_term,
            jacobian: &j,
            jacobian_dot: &jd,
        };
        let dist = if self.feed_forward {
            *input.disturbance
        } else {
            Vec6::zeros()
        };
        let tau = computed_torque(&self.gains, &model, eta, nu, input.desired, &dist)?;
        let alloc = self.allocator.allocate(&tau);
        commands_n.copy_from_slice(alloc.commands.as_slice());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// J̇ against a central difference of J along η̇ = J ν.
    #[test]
    fn jacobian_dot_matches_central_difference() {
        let eta = Vec6::new(1.0, -2.0, 0.5, 0.3, -0.4, 1.1);
        let nu = Vec6::new(0.2, -0.1, 0.3, 0.5, -0.7, 0.4);
        let eta_dot = jacobian(&eta).unwrap() * nu;
        let h = 1e-6;
        let fd = (jacobian(&(eta + eta_dot * h)).unwrap()
            - jacobian(&(eta - eta_dot * h)).unwrap())
            / (2.0 * h);
        let jd = jacobian_dot(&eta, &nu).unwrap();
        let err = (jd - fd).abs().max();
        assert!(err < 1e-8, "max |J̇ − FD| = {err:e}");
        assert!(jd.abs().max() > 0.1, "J̇ is not trivially small");
    }
}
