//! Magnetic force and torque on the blimp from a field (SPEC §3, §5.3), in body axes about
//! the centre of volume (CV), and the check that a field map covers a route.
//!
//! Frames: the pose η = [x, y, z, φ, θ, ψ] is NED (m, rad) with the NED origin at the
//! interaction point, so the CV is at `x_FCC = R_FCC · [x, y, z]` (SPEC §1); the field
//! lookup gives B (T) and G = ∂B/∂x (T/m) in FCC; `R = R_FCC · R(φ,θ,ψ)` takes body
//! components to FCC.
//!
//! Loads ([`MagneticLoad`]):
//! - **Body moment** (the thesis, §5.7): one total moment m_b fixed in body axes, all of it
//!   at the CV: m = R m_b, F = Gᵀ m and τ = m × B at the CV, returned as Rᵀ F, Rᵀ τ.
//! - **Motors**: one dipole per motor at its mounting point r_i (body, from the CV):
//!   F = Σ G_iᵀ m_i, τ = Σ (m_i × B_i + R r_i × G_iᵀ m_i), B_i and G_i at x_CV + R r_i.
//!   Each motor's moment is the model of `magnet::model` (SPEC §4.2): the permanent rotor
//!   moment m1 ⊥ the motor axis â, turning with the rotor angle α about â and tilted
//!   towards â by the offset δ, `m1 (cos δ · r̂(α) + sin δ · â)`; plus the induced cover moment
//!   `m2(|B_i|) · s · â` with the flip `s = magnet::model::flip(∠(â, B_i), w)` (the sign of
//!   â·B for w = 0, tanh(â·B̂ / w) otherwise).
//!
//! For rigid (field-independent) moments the force and torque are minus the gradient of
//! U = −Σ m_i·B(x_i) with respect to translation and body rotation; the induced moment is
//! treated as the thesis does (the dipole formulas with the moment at the local field), not
//! as the derivative of an induced-energy functional.

use super::Vec6;
use super::sim::{Disturbance, DisturbanceError};
use crate::field::disturbance::{body_to_fcc, dipole_force, dipole_torque};
use crate::field::interp::FieldMap;
use crate::magnet::M2Law;
use crate::magnet::model::flip;
use crate::math::{FieldSample, FieldSource, Vec3, frames};

/// Invalid magnetic model data, or a map that does not cover a route.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MagneticError {
    /// A model number is out of range (message names it).
    #[error("invalid motor magnetic model: {0}")]
    Model(String),
    /// A route point (with its margin) lies outside the field map.
    #[error(
        "the field map does not cover the route: at t = {time_s} s the point ({}, {}, {}) m \
         (FCC, margin {margin_m} m) is outside the grid [{}, {}] × [{}, {}] × [{}, {}] m",
        point_fcc.x, point_fcc.y, point_fcc.z,
        min.x, max.x, min.y, max.y, min.z, max.z
    )]
    MapDoesNotCover {
        /// Time of the first uncovered sample (s).
        time_s: f64,
        /// The sample's point (m, FCC).
        point_fcc: Vec3,
        /// Margin required around it (m).
        margin_m: f64,
        /// Lower grid corner (m).
        min: Vec3,
        /// Upper grid corner (m).
        max: Vec3,
    },
}

fn model_error(msg: String) -> MagneticError {
    MagneticError::Model(msg)
}

/// The induced cover moment m2 (A·m²) as a function of |B| (T).
#[derive(Debug, Clone, PartialEq)]
pub enum M2Curve {
    /// Piecewise linear through (0, 0) and the (B, m2) points (B positive and strictly
    /// increasing), held at the last value beyond the largest field (as the motor model
    /// file's table with its (field_T, m2_Am2) pair).
    Table(Vec<(f64, f64)>),
    /// The fitted law m2 = m2_sat tanh(B / B_s).
    Law(M2Law),
}

impl M2Curve {
    /// A validated table (see [`M2Curve::Table`]).
    pub fn table(points: Vec<(f64, f64)>) -> Result<M2Curve, MagneticError> {
        if points.is_empty() {
            return Err(model_error("the m2(B) table is empty".into()));
        }
        let mut previous = 0.0;
        for (i, &(b, m2)) in points.iter().enumerate() {
            if !(b.is_finite() && m2.is_finite()) || b <= previous {
                return Err(model_error(format!(
                    "m2(B) table entry {i} ({b} T, {m2} A·m²): fields must be finite, > 0 and \
                     strictly increasing"
                )));
            }
            previous = b;
        }
        Ok(M2Curve::Table(points))
    }

    /// A validated law (B_s > 0, both finite).
    pub fn law(law: M2Law) -> Result<M2Curve, MagneticError> {
        if !(law.b_sat_t > 0.0 && law.b_sat_t.is_finite() && law.m2_sat_am2.is_finite()) {
            return Err(model_error(format!(
                "m2 law needs finite m2_sat and B_s > 0, got {} A·m², {} T",
                law.m2_sat_am2, law.b_sat_t
            )));
        }
        Ok(M2Curve::Law(law))
    }

    /// m2 (A·m²) at field magnitude `field_t` (T).
    pub fn m2_at(&self, field_t: f64) -> f64 {
        match self {
            M2Curve::Law(law) => law.m2_at(field_t),
            M2Curve::Table(points) => {
                let b = field_t.abs();
                let i = points.partition_point(|&(x, _)| x < b);
                if i == points.len() {
                    return points[i - 1].1;
                }
                let (x0, y0) = if i == 0 { (0.0, 0.0) } else { points[i - 1] };
                let (x1, y1) = points[i];
                y0 + (y1 - y0) * (b - x0) / (x1 - x0)
            }
        }
    }
}

/// A motor's magnetic model: the numbers of a motor model file (m1, offset δ, flip width
/// w, m2(B)); see the [module docs](self).
#[derive(Debug, Clone, PartialEq)]
pub struct MotorMagnet {
    /// Rotor moment m1 (A·m²).
    pub m1_am2: f64,
    /// Offset δ of the rotor moment towards the motor axis (degrees).
    pub offset_deg: f64,
    /// Flip width w (0 = hard flip).
    pub flip_width: f64,
    /// Induced cover moment m2(|B|).
    pub m2: M2Curve,
}

impl MotorMagnet {
    /// Validated model: finite m1, |δ| ≤ 180°, w ≥ 0.
    pub fn new(
        m1_am2: f64,
        offset_deg: f64,
        flip_width: f64,
        m2: M2Curve,
    ) -> Result<MotorMagnet, MagneticError> {
        if !m1_am2.is_finite() {
            return Err(model_error(format!("m1 = {m1_am2} A·m² is not finite")));
        }
        if offset_deg.is_nan() || offset_deg.abs() > 180.0 {
            return Err(model_error(format!(
                "offset δ = {offset_deg}° must lie in [−180°, 180°]"
            )));
        }
        if !(flip_width >= 0.0 && flip_width.is_finite()) {
            return Err(model_error(format!(
                "flip width w = {flip_width} must be finite and ≥ 0"
            )));
        }
        Ok(MotorMagnet {
            m1_am2,
            offset_deg,
            flip_width,
            m2,
        })
    }

    /// The default when no motor model file is given: the thesis's CST fit at 0.3 T
    /// (SPEC §4.3: m1 = 1.7642 A·m², m2 = 2.1031 A·m² at B = 0.3 T), δ = 0, hard flip, m2
    /// linear in B up to 0.3 T and held above it (the thesis treats the moment as constant
    /// around the cavern's typical 0.3 T, §5.7).
    pub fn thesis_default() -> MotorMagnet {
        MotorMagnet {
            m1_am2: 1.7642,
            offset_deg: 0.0,
            flip_width: 0.0,
            m2: M2Curve::Table(vec![(0.3, 2.1031)]),
        }
    }

    /// The moment (A·m², frame of the arguments) for motor axis `axis` and rotor direction
    /// `rotor` (unit vectors, rotor ⊥ axis) in flux density `b` (T).
    pub fn moment(&self, axis: &Vec3, rotor: &Vec3, b: &Vec3) -> Vec3 {
        let (sd, cd) = self.offset_deg.to_radians().sin_cos();
        let permanent = (rotor * cd + axis * sd) * self.m1_am2;
        let field = b.norm();
        if field == 0.0 {
            return permanent;
        }
        let cos_angle = (axis.dot(b) / field).clamp(-1.0, 1.0);
        let s = flip(cos_angle.acos().to_degrees(), self.flip_width);
        permanent + axis * (s * self.m2.m2_at(field))
    }
}

/// One motor: mounting point, axis, rotor reference direction and magnetic model.
#[derive(Debug, Clone, PartialEq)]
pub struct Motor {
    position_body_m: Vec3,
    axis_body: Vec3,
    rotor_zero_body: Vec3,
    magnet: MotorMagnet,
}

impl Motor {
    /// Motor at `position_body_m` (m, body axes, from the CV) with axis `axis_body` and
    /// rotor moment direction at rotor angle 0 `rotor_zero_body` (any vector not parallel
    /// to the axis; its component ⊥ the axis is used). Both directions are normalised.
    pub fn new(
        position_body_m: Vec3,
        axis_body: Vec3,
        rotor_zero_body: Vec3,
        magnet: MotorMagnet,
    ) -> Result<Motor, MagneticError> {
        let finite = |v: &Vec3| v.iter().all(|c| c.is_finite());
        if !(finite(&position_body_m) && finite(&axis_body) && finite(&rotor_zero_body)) {
            return Err(model_error(
                "motor position and directions must be finite".into(),
            ));
        }
        let axis = axis_body
            .try_normalize(1e-12)
            .ok_or_else(|| model_error("motor axis is the zero vector".into()))?;
        let rotor = (rotor_zero_body - axis * axis.dot(&rotor_zero_body))
            .try_normalize(1e-9 * rotor_zero_body.norm().max(1e-300))
            .ok_or_else(|| {
                model_error("rotor reference direction is parallel to the axis".into())
            })?;
        Ok(Motor {
            position_body_m,
            axis_body: axis,
            rotor_zero_body: rotor,
            magnet,
        })
    }

    /// Mounting point (m, body, from the CV).
    pub fn position_body_m(&self) -> Vec3 {
        self.position_body_m
    }

    /// Unit motor axis (body).
    pub fn axis_body(&self) -> Vec3 {
        self.axis_body
    }

    /// Unit rotor moment direction at `angle_rad` (body): r̂0 turned by α about the axis.
    pub fn rotor_direction_body(&self, angle_rad: f64) -> Vec3 {
        let (s, c) = angle_rad.sin_cos();
        self.rotor_zero_body * c + self.axis_body.cross(&self.rotor_zero_body) * s
    }

    /// The magnetic model.
    pub fn magnet(&self) -> &MotorMagnet {
        &self.magnet
    }
}

/// What carries the blimp's magnetic moment.
#[derive(Debug, Clone, PartialEq)]
pub enum MagneticLoad {
    /// The thesis's single total moment fixed in body axes (A·m², body).
    BodyMoment(Vec3),
    /// One dipole per motor.
    Motors(Vec<Motor>),
}

impl MagneticLoad {
    /// The default per-motor load of the Blimpduino 2 when no motor model file is given:
    /// [`MotorMagnet::thesis_default`] on three motors. Mounting points are an
    /// *assumption* (the thesis gives no numbers): the two horizontal thrusters at
    /// y = ±0.10 m, the vertical one on the centre line, all 0.19 m below the CV (the
    /// gondola, CG at z_G = 0.186 m, SPEC §5); horizontal axes along body x, the vertical
    /// one along body z; rotor angle 0 points the rotor moment along body z (horizontal
    /// motors) or body x (vertical motor).
    pub fn default_motors() -> MagneticLoad {
        let m = MotorMagnet::thesis_default;
        let motor = |p: Vec3, axis: Vec3, rotor: Vec3| {
            Motor::new(p, axis, rotor, m()).expect("the default motors are valid")
        };
        MagneticLoad::Motors(vec![
            motor(Vec3::new(0.0, 0.10, 0.19), Vec3::x(), Vec3::z()),
            motor(Vec3::new(0.0, -0.10, 0.19), Vec3::x(), Vec3::z()),
            motor(Vec3::new(0.0, 0.0, 0.19), Vec3::z(), Vec3::x()),
        ])
    }

    /// Number of motors (0 for a body moment): the length `magnetic_wrench` wants for its
    /// rotor angles.
    pub fn motor_count(&self) -> usize {
        match self {
            MagneticLoad::BodyMoment(_) => 0,
            MagneticLoad::Motors(m) => m.len(),
        }
    }

    /// How far the load's dipoles sit from the CV (m): a map must cover a route this much
    /// beyond it on every axis ([`check_map_covers`]).
    pub fn reach_m(&self) -> f64 {
        match self {
            MagneticLoad::BodyMoment(_) => 0.0,
            MagneticLoad::Motors(motors) => motors
                .iter()
                .map(|m| m.position_body_m().norm())
                .fold(0.0, f64::max),
        }
    }
}

/// Magnetic force and torque on the blimp (body axes, about the CV).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagneticWrench {
    /// Force (N, body).
    pub force_body_n: Vec3,
    /// Torque about the CV (N·m, body).
    pub torque_body_n_m: Vec3,
}

impl MagneticWrench {
    /// As the generalized force τ = [X, Y, Z, K, M, N] of SPEC §5.
    pub fn to_vec6(&self) -> Vec6 {
        let (f, t) = (self.force_body_n, self.torque_body_n_m);
        Vec6::new(f.x, f.y, f.z, t.x, t.y, t.z)
    }
}

/// The magnetic wrench of a load flying through a field map, as the disturbance of a
/// simulation ([`Disturbance`]): [`magnetic_wrench`] at the vehicle's pose, with every motor
/// at the common rotor angle α(t) = α₀ + ω t ([`with_rotors`](Self::with_rotors); 0
/// otherwise). Unlike a [`FieldMap`] evaluated as a [`FieldSource`], which clamps points
/// outside its grid, it is an error for the centre of volume to leave the map, naming the
/// point.
#[derive(Debug, Clone, Copy)]
pub struct MapDisturbance<'a> {
    load: &'a MagneticLoad,
    map: &'a FieldMap,
    rotor_angle_rad: f64,
    rotor_rate_rad_s: f64,
}

impl<'a> MapDisturbance<'a> {
    /// `load` in `map` (FCC), rotors fixed at angle 0.
    pub fn new(load: &'a MagneticLoad, map: &'a FieldMap) -> MapDisturbance<'a> {
        MapDisturbance {
            load,
            map,
            rotor_angle_rad: 0.0,
            rotor_rate_rad_s: 0.0,
        }
    }

    /// Every motor's rotor at angle `angle_rad + rate_rad_s · t` (rad; t in s).
    pub fn with_rotors(self, angle_rad: f64, rate_rad_s: f64) -> MapDisturbance<'a> {
        MapDisturbance {
            rotor_angle_rad: angle_rad,
            rotor_rate_rad_s: rate_rad_s,
            ..self
        }
    }
}

impl Disturbance for MapDisturbance<'_> {
    fn wrench(&self, t: f64, eta: &Vec6, _nu: &Vec6) -> Result<Vec6, DisturbanceError> {
        let c = position_fcc(eta);
        if !self.map.contains(&c) {
            return Err(DisturbanceError::LeftMap { position_fcc_m: c });
        }
        // At most a few motors: a small vector per evaluation (none for a body moment).
        let angles =
            vec![self.rotor_angle_rad + self.rotor_rate_rad_s * t; self.load.motor_count()];
        Ok(magnetic_wrench(self.load, eta, &angles, self.map).to_vec6())
    }
}

/// The CV's position in FCC (m) for pose η (NED).
pub fn position_fcc(eta: &Vec6) -> Vec3 {
    frames::ned_to_fcc() * Vec3::new(eta[0], eta[1], eta[2])
}

/// Force and torque of `load` at pose `eta` (NED) in `field` (FCC); see the
/// [module docs](self). `rotor_angles_rad` holds one rotor angle per motor
/// ([`MagneticLoad::motor_count`]; empty for a body moment).
///
/// `field` is evaluated as given: a [`FieldMap`] clamps points outside its grid, so check
/// coverage first with [`check_map_covers`].
///
/// # Panics
/// If `rotor_angles_rad.len() != load.motor_count()` (a programming error).
pub fn magnetic_wrench(
    load: &MagneticLoad,
    eta: &Vec6,
    rotor_angles_rad: &[f64],
    field: &dyn FieldSource,
) -> MagneticWrench {
    assert_eq!(
        rotor_angles_rad.len(),
        load.motor_count(),
        "one rotor angle per motor"
    );
    let r = body_to_fcc(eta[3], eta[4], eta[5]);
    let centre = position_fcc(eta);
    let (force, torque) = match load {
        MagneticLoad::BodyMoment(m_body) => {
            // One point on the stack: this runs at every integrator stage.
            let mut s = [FieldSample::ZERO];
            field.accumulate_field(&[centre], &mut s);
            let s = &s[0];
            let m = r * m_body;
            (dipole_force(&s.g, &m), dipole_torque(&s.b, &m))
        }
        MagneticLoad::Motors(motors) => {
            let arms: Vec<Vec3> = motors.iter().map(|m| r * m.position_body_m).collect();
            let points: Vec<Vec3> = arms.iter().map(|a| centre + a).collect();
            let mut samples = vec![FieldSample::ZERO; points.len()];
            field.accumulate_field(&points, &mut samples);
            let mut force = Vec3::zeros();
            let mut torque = Vec3::zeros();
            for ((motor, s), (arm, &angle)) in motors
                .iter()
                .zip(&samples)
                .zip(arms.iter().zip(rotor_angles_rad))
            {
                let axis = r * motor.axis_body;
                let rotor = r * motor.rotor_direction_body(angle);
                let m = motor.magnet.moment(&axis, &rotor, &s.b);
                let f = dipole_force(&s.g, &m);
                force += f;
                torque += dipole_torque(&s.b, &m) + arm.cross(&f);
            }
            (force, torque)
        }
    };
    MagneticWrench {
        force_body_n: r.transpose() * force,
        torque_body_n_m: r.transpose() * torque,
    }
}

/// Check that `map` covers every `(time_s, point_fcc)` sample with `margin_m` (m, ≥ 0) to
/// spare along each axis (for per-motor loads, the largest |r_i|): every corner of the cube
/// point ± margin must lie inside the grid. The first sample that fails is the error.
pub fn check_map_covers(
    map: &FieldMap,
    samples: &[(f64, Vec3)],
    margin_m: f64,
) -> Result<(), MagneticError> {
    if !(margin_m >= 0.0 && margin_m.is_finite()) {
        return Err(model_error(format!(
            "coverage margin {margin_m} m must be finite and ≥ 0"
        )));
    }
    let covered = |p: &Vec3| {
        (0..8).all(|corner: usize| {
            let sign = |bit: usize| if corner >> bit & 1 == 1 { 1.0 } else { -1.0 };
            map.contains(&(p + Vec3::new(sign(0), sign(1), sign(2)) * margin_m))
        })
    };
    match samples.iter().find(|(_, p)| !covered(p)) {
        None => Ok(()),
        Some(&(time_s, point_fcc)) => Err(MagneticError::MapDoesNotCover {
            time_s,
            point_fcc,
            margin_m,
            min: map.grid().min_corner(),
            max: map.grid().max_corner(),
        }),
    }
}
