//! Trim and analytic linearization of the Euler-state model (SPEC §5, thesis §5.4).
//!
//! ẋ = f(x, u) with x = [η; ν] and u the thruster commands (N):
//! f = [J(η)ν; M⁻¹(B_T u − C(ν)ν − D(ν)ν − g(η))], B_T the 6×n thruster map. Exact Jacobians:
//! - ∂(Rv)/∂φ = R S(e_x) v, ∂(Rv)/∂θ = Rz Ry S(e_y) Rx v, ∂(Rv)/∂ψ = S(e_z) R v;
//!   ∂(Tω)/∂φ, ∂(Tω)/∂θ by differentiating T term by term; ∂η̇/∂ν = J(η).
//! - ∂(C(ν)ν)/∂ν = C(ν) + [[S(ω), 0], [S(v), S(ω)]] M (from C(ν)ν = [ω×a₁; v×a₁ + ω×a₂],
//!   a = Mν); ∂(D(ν)ν)/∂ν = diag(D_l + 2D_q|ν|).
//! - ∂g/∂φ, ∂g/∂θ through the body down vector k(φ, θ) = (−sθ, cθsφ, cθcφ).
//!
//! The hover trim (ν = 0, φ = θ = 0) solves B_T u = g(η): thrust balances the excess weight.
//! At that point the linear model splits exactly into the longitudinal [u, w, q, θ] (inputs
//! T_s + T_p, T_v) and lateral [v, p, r, φ] (input T_s − T_p) subsystems when r_G and the
//! thrusters are symmetric about the x–z plane; the split reports the neglected coupling.

use nalgebra::{DMatrix, SMatrix};

use super::dynamics::EulerState;
use super::kinematics::{KinematicsError, jacobian};
use super::vehicle::{Vehicle, skew};
use super::{Mat6, Vec6};
use crate::math::{Mat3, Vec3};

/// A failure to trim or linearize.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinearizeError {
    /// The Euler kinematics are singular at the point.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The thrusters cannot produce the wrench that holds the vehicle still.
    #[error(
        "cannot trim: the thrusters cannot balance the restoring wrench (residual {residual:e} N)"
    )]
    NotTrimmable {
        /// ‖B_T u − g‖ of the least-squares thrust.
        residual: f64,
    },
    /// A model quantity overflowed (e.g. buoyancy, gravity, air density or damping of
    /// 1e308): nothing derived from it is meaningful.
    #[error(
        "{what} is not finite; check the vehicle's mass, buoyancy, gravity, air density and damping"
    )]
    NonFinite {
        /// The quantity.
        what: &'static str,
    },
    /// An eigen- or singular-value iteration did not converge within its bound.
    #[error("{what} did not converge in {iterations} iterations")]
    NoConvergence {
        /// Which decomposition.
        what: &'static str,
        /// The bound.
        iterations: usize,
    },
    /// The vehicle has no thruster: nothing can trim or control it.
    #[error("the vehicle has no thrusters: add at least one [[thruster]] to trim or control it")]
    NoThrusters,
    /// The split into longitudinal/lateral needs named thrusters.
    #[error("the longitudinal/lateral split needs a thruster named {0:?}")]
    MissingThruster(&'static str),
}

/// An equilibrium: state and thruster commands with ẋ = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Trim {
    /// [η; ν] at trim.
    pub state: EulerState,
    /// Thruster commands (N), in the vehicle's thruster order.
    pub commands_n: Vec<f64>,
    /// Thrusters whose trim command exceeds their T_max (the equilibrium is then not
    /// reachable, but the linearization about it is still defined).
    pub saturated: Vec<String>,
}

/// The 6×n thruster map B_T (columns [d; r × d]).
pub fn thruster_matrix(vehicle: &Vehicle) -> DMatrix<f64> {
    let ts = vehicle.thrusters();
    DMatrix::from_fn(6, ts.len(), |i, j| ts[j].wrench_per_newton()[i])
}

/// Hover trim at rest with level attitude (position and yaw 0): least-squares thrust for
/// B_T u = g(0), checked for exactness; commands beyond T_max are listed, not clipped.
pub fn hover_trim(vehicle: &Vehicle) -> Result<Trim, LinearizeError> {
    // nalgebra's SVD asserts on a 6 × 0 matrix.
    if vehicle.thrusters().is_empty() {
        return Err(LinearizeError::NoThrusters);
    }
    let g = vehicle.restoring(0.0, 0.0);
    if !g.iter().all(|v| v.is_finite()) {
        return Err(LinearizeError::NonFinite {
            what: "the restoring wrench g(0) at trim",
        });
    }
    let bt = thruster_matrix(vehicle);
    let rhs = DMatrix::from_column_slice(6, 1, g.as_slice());
    let u = bt
        .clone()
        .svd(true, true)
        .solve(&rhs, 1e-12)
        .expect("SVD with both factors computed");
    let residual = (&bt * &u - &rhs).norm();
    // A NaN residual (overflowed thrust) is not a trim either.
    if residual.is_nan() || residual > 1e-9 * g.norm().max(1e-12) {
        return Err(LinearizeError::NotTrimmable { residual });
    }
    let saturated = vehicle
        .thrusters()
        .iter()
        .zip(u.iter())
        .filter(|(t, c)| c.abs() > t.max_thrust_n)
        .map(|(t, _)| t.name.clone())
        .collect();
    Ok(Trim {
        state: EulerState::zeros(),
        commands_n: u.iter().copied().collect(),
        saturated,
    })
}

/// Jacobians A = ∂f/∂x (12×12) and B = ∂f/∂u (12×n) of the Euler model at (x, any u inside
/// the saturation limits); the thrust enters linearly, so u itself is not needed.
#[derive(Debug, Clone, PartialEq)]
pub struct Jacobians {
    /// ∂f/∂x.
    pub a: SMatrix<f64, 12, 12>,
    /// ∂f/∂u.
    pub b: DMatrix<f64>,
}

/// Exact Jacobians of the Euler model at state `x` (see the module docs).
pub fn jacobians(vehicle: &Vehicle, x: &EulerState) -> Result<Jacobians, LinearizeError> {
    let eta: Vec6 = x.fixed_rows::<6>(0).into_owned();
    let nu: Vec6 = x.fixed_rows::<6>(6).into_owned();
    let (phi, theta, psi) = (eta[3], eta[4], eta[5]);
    let v = Vec3::new(nu[0], nu[1], nu[2]);
    let w = Vec3::new(nu[3], nu[4], nu[5]);
    let mut a = SMatrix::<f64, 12, 12>::zeros();

    // Kinematics.
    a.fixed_view_mut::<6, 6>(0, 6).copy_from(&jacobian(&eta)?);
    let rx = nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), phi).into_inner();
    let ry = nalgebra::Rotation3::from_axis_angle(&Vec3::y_axis(), theta).into_inner();
    let rz = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), psi).into_inner();
    let r = rz * ry * rx;
    let d_phi = r * skew(&Vec3::x()) * v;
    let d_theta = rz * ry * skew(&Vec3::y()) * rx * v;
    let d_psi = skew(&Vec3::z()) * r * v;
    for i in 0..3 {
        a[(i, 3)] = d_phi[i];
        a[(i, 4)] = d_theta[i];
        a[(i, 5)] = d_psi[i];
    }
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (tt, c2) = (st / ct, ct * ct);
    let dt_dphi = Mat3::new(
        0.0,
        cf * tt,
        -sf * tt,
        0.0,
        -sf,
        -cf,
        0.0,
        cf / ct,
        -sf / ct,
    );
    let dt_dtheta = Mat3::new(
        0.0,
        sf / c2,
        cf / c2,
        0.0,
        0.0,
        0.0,
        0.0,
        sf * st / c2,
        cf * st / c2,
    );
    let (e_phi, e_theta) = (dt_dphi * w, dt_dtheta * w);
    for i in 0..3 {
        a[(3 + i, 3)] = e_phi[i];
        a[(3 + i, 4)] = e_theta[i];
    }

    // Dynamics.
    let minv = vehicle.mass_inverse();
    let wgt = vehicle.weight_n();
    let excess = wgt - vehicle.buoyancy_n();
    let cg = vehicle.params().cg_m;
    let dg = |dk: Vec3| {
        let f = dk * excess;
        let m = cg.cross(&(dk * wgt));
        -Vec6::new(f.x, f.y, f.z, m.x, m.y, m.z)
    };
    let k_phi = Vec3::new(0.0, ct * cf, -ct * sf);
    let k_theta = Vec3::new(-ct, -st * sf, -st * cf);
    let col_phi = -(minv * dg(k_phi));
    let col_theta = -(minv * dg(k_theta));
    for i in 0..6 {
        a[(6 + i, 3)] = col_phi[i];
        a[(6 + i, 4)] = col_theta[i];
    }
    let mut sv = Mat6::zeros();
    sv.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&w));
    sv.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&v));
    sv.fixed_view_mut::<3, 3>(3, 3).copy_from(&skew(&w));
    let jc = vehicle.coriolis(&nu) + sv * vehicle.mass_matrix();
    let a_nu = -(minv * (jc + vehicle.damping_jacobian(&nu)));
    a.fixed_view_mut::<6, 6>(6, 6).copy_from(&a_nu);

    let bt = thruster_matrix(vehicle);
    let minv_d = DMatrix::from_column_slice(6, 6, minv.as_slice());
    let mut b = DMatrix::zeros(12, bt.ncols());
    b.view_mut((6, 0), (6, bt.ncols()))
        .copy_from(&(minv_d * bt));
    Ok(Jacobians { a, b })
}

/// A linear time-invariant subsystem ẋ = A x + B u with named states and inputs.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinearModel {
    /// Model name (`longitudinal`, `lateral`).
    pub name: String,
    /// State names (in the order of A's rows).
    pub states: Vec<String>,
    /// Input names (B's columns).
    pub inputs: Vec<String>,
    /// A (row-major rows).
    #[serde(serialize_with = "rows")]
    pub a: DMatrix<f64>,
    /// B (row-major rows).
    #[serde(serialize_with = "rows")]
    pub b: DMatrix<f64>,
    /// Largest |A| entry coupling these states to states outside the subsystem (0 when the
    /// split is exact).
    pub neglected_coupling: f64,
}

fn rows<S: serde::Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = s.serialize_seq(Some(m.nrows()))?;
    for i in 0..m.nrows() {
        let row: Vec<f64> = m.row(i).iter().copied().collect();
        seq.serialize_element(&row)?;
    }
    seq.end()
}

/// Full-state indices (x = [η; ν]) of the longitudinal and lateral states.
const LONGITUDINAL: [(usize, &str); 4] = [(6, "u"), (8, "w"), (10, "q"), (4, "theta")];
const LATERAL: [(usize, &str); 4] = [(7, "v"), (9, "p"), (11, "r"), (3, "phi")];

fn thruster_index(vehicle: &Vehicle, name: &'static str) -> Result<usize, LinearizeError> {
    vehicle
        .thrusters()
        .iter()
        .position(|t| t.name == name)
        .ok_or(LinearizeError::MissingThruster(name))
}

fn subsystem(
    name: &str,
    jac: &Jacobians,
    states: &[(usize, &str)],
    inputs: &[(&str, DMatrix<f64>)],
) -> LinearModel {
    let n = states.len();
    let a = DMatrix::from_fn(n, n, |i, j| jac.a[(states[i].0, states[j].0)]);
    let b = DMatrix::from_fn(n, inputs.len(), |i, k| {
        (jac.b.row(states[i].0) * &inputs[k].1)[(0, 0)]
    });
    let mut neglected_coupling: f64 = 0.0;
    for &(i, _) in states {
        for j in 0..12 {
            if !states.iter().any(|&(s, _)| s == j) {
                neglected_coupling = neglected_coupling.max(jac.a[(i, j)].abs());
            }
        }
    }
    LinearModel {
        name: name.into(),
        states: states.iter().map(|s| s.1.to_string()).collect(),
        inputs: inputs.iter().map(|s| s.0.to_string()).collect(),
        a,
        b,
        neglected_coupling,
    }
}

/// Split the Jacobians into the longitudinal ([u, w, q, θ]; T_s + T_p, T_v) and lateral
/// ([v, p, r, φ]; T_s − T_p) models, with T_s = (T_cm + T_diff)/2, T_p = (T_cm − T_diff)/2.
pub fn split(
    vehicle: &Vehicle,
    jac: &Jacobians,
) -> Result<(LinearModel, LinearModel), LinearizeError> {
    let n = vehicle.thrusters().len();
    let s = thruster_index(vehicle, "starboard")?;
    let p = thruster_index(vehicle, "port")?;
    let v = thruster_index(vehicle, "vertical")?;
    let combo = |c: &[(usize, f64)]| {
        let mut m = DMatrix::zeros(n, 1);
        for &(i, x) in c {
            m[(i, 0)] = x;
        }
        m
    };
    let long = subsystem(
        "longitudinal",
        jac,
        &LONGITUDINAL,
        &[
            ("T_s+T_p", combo(&[(s, 0.5), (p, 0.5)])),
            ("T_v", combo(&[(v, 1.0)])),
        ],
    );
    let lat = subsystem(
        "lateral",
        jac,
        &LATERAL,
        &[("T_s-T_p", combo(&[(s, 0.5), (p, -0.5)]))],
    );
    Ok((long, lat))
}
