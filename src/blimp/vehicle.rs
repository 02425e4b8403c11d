//! The vehicle of SPEC §5: rigid body + added mass, Coriolis, damping, restoring forces and
//! thrusters, validated once at construction.
//!
//! Body axes (x forward, y starboard, z down) about the centre of volume (CV = centre of
//! buoyancy). ν = [u, v, w, p, q, r] (m/s, rad/s); τ = [X, Y, Z, K, M, N] (N, N·m).
//! - M_RB = [[m I, −m S(r_G)], [m S(r_G), I_0]] with I_0 the inertia about the CV (thesis
//!   eq. 2.14 / A.32); M = M_RB + M_A (Lamb, [`super::added_mass`]).
//! - C(ν) by Sagatun–Fossen from M (thesis eq. 2.17): C(ν)ν = [ω × a₁; v × a₁ + ω × a₂] with
//!   [a₁; a₂] = M ν, so C is skew-symmetric and does no work.
//! - D(ν) = diag(D_l + D_q |ν|) (thesis eq. A.49).
//! - g(η) = −[(W − B) k; r_G × W k], k = Rᵀ e_down the body components of NED down, W = m g,
//!   B the buoyancy (thesis eq. A.51–A.52; SPEC's component form for ZYX Euler angles).

use super::added_mass::{LambFactors, added_mass_matrix, lamb_factors};
use super::thrusters::{Thruster, thrust_wrench};
use super::{Mat6, Vec6};
use crate::math::{Mat3, Vec3};

/// Everything that defines a vehicle (SI units); [`Vehicle::new`] checks it.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleParams {
    /// Display name.
    pub name: String,
    /// Total rigid-body mass m (kg, > 0).
    pub mass_kg: f64,
    /// Inertia tensor about the CV, body axes (kg·m², symmetric positive definite).
    pub inertia_kgm2: Mat3,
    /// Centre of gravity r_G relative to the CV, body axes (m).
    pub cg_m: Vec3,
    /// Buoyancy force B (N, ≥ 0), acting at the CV.
    pub buoyancy_n: f64,
    /// Gravitational acceleration g (m/s², ≥ 0).
    pub gravity_m_s2: f64,
    /// Hull semi-major axis a along body x (m, > b).
    pub hull_semi_major_m: f64,
    /// Hull semi-minor axes b = c (m, > 0).
    pub hull_semi_minor_m: f64,
    /// Density of the surrounding air (kg/m³, ≥ 0) for the added mass.
    pub air_density_kg_m3: f64,
    /// Whether M includes Lamb's added mass.
    pub added_mass: bool,
    /// Linear damping coefficients, [kg/s ×3, kg·m²/s ×3] (≥ 0).
    pub linear_damping: Vec6,
    /// Quadratic damping coefficients, [kg/m ×3, kg·m² ×3] (≥ 0).
    pub quadratic_damping: Vec6,
    /// The thrusters, in command order.
    pub thrusters: Vec<Thruster>,
}

/// A parameter that makes no physical sense; [`VehicleError::key`] names it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// A non-finite number.
    #[error("`{key}`: {value} is not a finite number")]
    NotFinite {
        /// Parameter name (TOML key).
        key: String,
        /// The value.
        value: f64,
    },
    /// A value that must be > 0.
    #[error("`{key}`: must be > 0 (got {value})")]
    NotPositive {
        /// Parameter name (TOML key).
        key: String,
        /// The value.
        value: f64,
    },
    /// A value that must be ≥ 0.
    #[error("`{key}`: must be >= 0 (got {value})")]
    Negative {
        /// Parameter name (TOML key).
        key: String,
        /// The value.
        value: f64,
    },
    /// The hull is not a prolate spheroid a > b.
    #[error("`hull.semi_minor_m`: the hull must be prolate, b < a (got a = {a} m, b = {b} m)")]
    NotProlate {
        /// Semi-major axis (m).
        a: f64,
        /// Semi-minor axis (m).
        b: f64,
    },
    /// The inertia tensor is not symmetric positive definite.
    #[error("`vehicle.inertia_kgm2`: {reason}")]
    Inertia {
        /// What is wrong.
        reason: String,
    },
    /// A thruster direction of zero length.
    #[error("`thruster[{index}].direction`: must be a non-zero vector")]
    ZeroDirection {
        /// Thruster index (0-based).
        index: usize,
    },
    /// A thruster name that is empty, longer than 64 bytes or has a character other than
    /// ASCII letters, digits, `_`, `-` and `.` (names become CSV columns and HDF5 paths).
    #[error(
        "`thruster[{index}].name`: {name:?} must be 1 to 64 of the characters A-Z a-z 0-9 _ - ."
    )]
    BadThrusterName {
        /// Thruster index (0-based).
        index: usize,
        /// The name.
        name: String,
    },
    /// Two thrusters share a name.
    #[error("`thruster[{index}].name`: duplicate thruster name {name:?}")]
    DuplicateThruster {
        /// Index of the second one.
        index: usize,
        /// The name.
        name: String,
    },
}

impl VehicleError {
    /// The parameter's TOML key (e.g. `vehicle.mass_kg`, `thruster[1].max_thrust_N`).
    pub fn key(&self) -> String {
        match self {
            VehicleError::NotFinite { key, .. }
            | VehicleError::NotPositive { key, .. }
            | VehicleError::Negative { key, .. } => key.clone(),
            VehicleError::NotProlate { .. } => "hull.semi_minor_m".into(),
            VehicleError::Inertia { .. } => "vehicle.inertia_kgm2".into(),
            VehicleError::ZeroDirection { index } => format!("thruster[{index}].direction"),
            VehicleError::DuplicateThruster { index, .. }
            | VehicleError::BadThrusterName { index, .. } => format!("thruster[{index}].name"),
        }
    }
}

fn finite(key: &str, v: f64) -> Result<f64, VehicleError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(VehicleError::NotFinite {
            key: key.into(),
            value: v,
        })
    }
}

fn positive(key: &str, v: f64) -> Result<f64, VehicleError> {
    if finite(key, v)? > 0.0 {
        Ok(v)
    } else {
        Err(VehicleError::NotPositive {
            key: key.into(),
            value: v,
        })
    }
}

fn non_negative(key: &str, v: f64) -> Result<f64, VehicleError> {
    if finite(key, v)? >= 0.0 {
        Ok(v)
    } else {
        Err(VehicleError::Negative {
            key: key.into(),
            value: v,
        })
    }
}

/// The skew matrix S(a) with S(a) b = a × b.
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// A validated vehicle with its mass matrices precomputed.
#[derive(Debug, Clone)]
pub struct Vehicle {
    params: VehicleParams,
    rigid_body_mass: Mat6,
    added_mass: Mat6,
    mass: Mat6,
    mass_inv: Mat6,
    lamb: LambFactors,
}

impl Vehicle {
    /// Check `params` and build M_RB, M_A, M and M⁻¹. Directions of thrusters are normalised.
    pub fn new(mut params: VehicleParams) -> Result<Self, VehicleError> {
        let p = &mut params;
        positive("vehicle.mass_kg", p.mass_kg)?;
        non_negative("vehicle.buoyancy_N", p.buoyancy_n)?;
        non_negative("vehicle.gravity_m_s2", p.gravity_m_s2)?;
        for i in 0..3 {
            finite(&format!("vehicle.cg_m[{i}]"), p.cg_m[i])?;
            for j in 0..3 {
                finite(
                    &format!("vehicle.inertia_kgm2[{i}][{j}]"),
                    p.inertia_kgm2[(i, j)],
                )?;
            }
        }
        let a = positive("hull.semi_major_m", p.hull_semi_major_m)?;
        let b = positive("hull.semi_minor_m", p.hull_semi_minor_m)?;
        if b >= a {
            return Err(VehicleError::NotProlate { a, b });
        }
        non_negative("hull.air_density_kg_m3", p.air_density_kg_m3)?;
        for i in 0..6 {
            non_negative(&format!("damping.linear[{i}]"), p.linear_damping[i])?;
            non_negative(&format!("damping.quadratic[{i}]"), p.quadratic_damping[i])?;
        }
        let inertia = p.inertia_kgm2;
        let asym = (inertia - inertia.transpose()).abs().max();
        if asym > 1e-12 * inertia.abs().max() {
            return Err(VehicleError::Inertia {
                reason: format!("must be symmetric (largest asymmetry {asym:e} kg m^2)"),
            });
        }
        if inertia.cholesky().is_none() {
            return Err(VehicleError::Inertia {
                reason: "must be positive definite".into(),
            });
        }
        for (index, t) in p.thrusters.iter_mut().enumerate() {
            for i in 0..3 {
                finite(
                    &format!("thruster[{index}].position_m[{i}]"),
                    t.position_m[i],
                )?;
                finite(&format!("thruster[{index}].direction[{i}]"), t.direction[i])?;
            }
            positive(&format!("thruster[{index}].max_thrust_N"), t.max_thrust_n)?;
            let n = t.direction.norm();
            if n == 0.0 {
                return Err(VehicleError::ZeroDirection { index });
            }
            t.direction /= n;
        }
        for (index, t) in p.thrusters.iter().enumerate() {
            let name_ok = (1..=64).contains(&t.name.len())
                && t.name
                    .bytes()
                    .all(|c| c.is_ascii_alphanumeric() || b"_-.".contains(&c));
            if !name_ok {
                return Err(VehicleError::BadThrusterName {
                    index,
                    name: t.name.clone(),
                });
            }
            if p.thrusters[..index].iter().any(|o| o.name == t.name) {
                return Err(VehicleError::DuplicateThruster {
                    index,
                    name: t.name.clone(),
                });
            }
        }
        let m = p.mass_kg;
        let ms = skew(&p.cg_m) * m;
        let mut rigid_body_mass = Mat6::zeros();
        rigid_body_mass
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Mat3::identity() * m));
        rigid_body_mass
            .fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-ms));
        rigid_body_mass.fixed_view_mut::<3, 3>(3, 0).copy_from(&ms);
        rigid_body_mass
            .fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&inertia);
        let lamb = lamb_factors(a, b);
        let added_mass = if p.added_mass {
            added_mass_matrix(a, b, p.air_density_kg_m3)
        } else {
            Mat6::zeros()
        };
        let mass = rigid_body_mass + added_mass;
        // M_RB is positive definite when I_0 − m S(r_G)ᵀ S(r_G) (the inertia about the CG) is;
        // check M itself rather than argue it.
        let Some(chol) = mass.cholesky() else {
            return Err(VehicleError::Inertia {
                reason: "the inertia about the CG (inertia_kgm2 minus the parallel-axis term \
                         of cg_m) must be positive definite"
                    .into(),
            });
        };
        Ok(Vehicle {
            mass_inv: chol.inverse(),
            params,
            rigid_body_mass,
            added_mass,
            mass,
            lamb,
        })
    }

    /// The parameters (thruster directions normalised).
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// The thrusters.
    pub fn thrusters(&self) -> &[Thruster] {
        &self.params.thrusters
    }

    /// Rigid-body mass matrix M_RB (kg, kg·m).
    pub fn rigid_body_mass(&self) -> &Mat6 {
        &self.rigid_body_mass
    }

    /// Added-mass matrix M_A (zero when disabled).
    pub fn added_mass(&self) -> &Mat6 {
        &self.added_mass
    }

    /// Lamb's factors of the hull (also when the added mass is disabled).
    pub fn lamb_factors(&self) -> LambFactors {
        self.lamb
    }

    /// M = M_RB + M_A.
    pub fn mass_matrix(&self) -> &Mat6 {
        &self.mass
    }

    /// M⁻¹.
    pub fn mass_inverse(&self) -> &Mat6 {
        &self.mass_inv
    }

    /// Weight W = m g (N).
    pub fn weight_n(&self) -> f64 {
        self.params.mass_kg * self.params.gravity_m_s2
    }

    /// Buoyancy B (N).
    pub fn buoyancy_n(&self) -> f64 {
        self.params.buoyancy_n
    }

    /// The Sagatun–Fossen Coriolis–centripetal matrix C(ν) (skew-symmetric).
    pub fn coriolis(&self, nu: &Vec6) -> Mat6 {
        let a = self.mass * nu;
        let s1 = skew(&Vec3::new(a[0], a[1], a[2]));
        let s2 = skew(&Vec3::new(a[3], a[4], a[5]));
        let mut c = Mat6::zeros();
        c.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s1));
        c.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-s1));
        c.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-s2));
        c
    }

    /// C(ν)ν without forming C: [ω × a₁; v × a₁ + ω × a₂], [a₁; a₂] = M ν.
    pub fn coriolis_force(&self, nu: &Vec6) -> Vec6 {
        let a = self.mass * nu;
        let (a1, a2) = (Vec3::new(a[0], a[1], a[2]), Vec3::new(a[3], a[4], a[5]));
        let (v, w) = (
            Vec3::new(nu[0], nu[1], nu[2]),
            Vec3::new(nu[3], nu[4], nu[5]),
        );
        let f = w.cross(&a1);
        let m = v.cross(&a1) + w.cross(&a2);
        Vec6::new(f.x, f.y, f.z, m.x, m.y, m.z)
    }

    /// D(ν)ν = (D_l + D_q |ν|) ∘ ν (N, N·m).
    pub fn damping_force(&self, nu: &Vec6) -> Vec6 {
        let p = &self.params;
        Vec6::from_fn(|i, _| (p.linear_damping[i] + p.quadratic_damping[i] * nu[i].abs()) * nu[i])
    }

    /// ∂(D(ν)ν)/∂ν = diag(D_l + 2 D_q |ν|).
    pub fn damping_jacobian(&self, nu: &Vec6) -> Mat6 {
        let p = &self.params;
        Mat6::from_diagonal(&Vec6::from_fn(|i, _| {
            p.linear_damping[i] + 2.0 * p.quadratic_damping[i] * nu[i].abs()
        }))
    }

    /// g from the body components `down` of the unit NED down vector (Rᵀ e_z).
    pub fn restoring_from_down(&self, down: &Vec3) -> Vec6 {
        let w = self.weight_n();
        let f = down * (w - self.params.buoyancy_n);
        let m = self.params.cg_m.cross(&(down * w));
        -Vec6::new(f.x, f.y, f.z, m.x, m.y, m.z)
    }

    /// g(η) for roll φ and pitch θ (rad): with r_G = (0, 0, z_G) SPEC's
    /// [(W−B)sθ, −(W−B)cθsφ, −(W−B)cθcφ, z_G W cθsφ, z_G W sθ, 0].
    pub fn restoring(&self, roll: f64, pitch: f64) -> Vec6 {
        self.restoring_from_down(&down_in_body(roll, pitch))
    }

    /// τ of thruster commands (N, saturated) and whether any was clipped.
    pub fn thrust_wrench(&self, commands_n: &[f64]) -> (Vec6, bool) {
        thrust_wrench(&self.params.thrusters, commands_n)
    }

    /// ν̇ = M⁻¹ (τ − C(ν)ν − D(ν)ν − g) for the restoring vector `g` and total force `tau`.
    pub fn acceleration(&self, nu: &Vec6, g: &Vec6, tau: &Vec6) -> Vec6 {
        self.mass_inv * (tau - self.coriolis_force(nu) - self.damping_force(nu) - g)
    }

    /// Kinetic energy ½ νᵀ M ν (J), added mass included.
    pub fn kinetic_energy(&self, nu: &Vec6) -> f64 {
        0.5 * nu.dot(&(self.mass * nu))
    }
}

/// Body components of the NED down unit vector for roll φ, pitch θ (ZYX): (−sθ, cθsφ, cθcφ).
pub fn down_in_body(roll: f64, pitch: f64) -> Vec3 {
    let (sf, cf) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    Vec3::new(-st, ct * sf, ct * cf)
}
