//! Feasibility map: where the actuators can still hold station against the worst-case
//! magnetic force and torque (issue 5).
//!
//! # Disturbance
//! A dipole of magnitude `m0` (A·m²) at the centre of volume (CV), of **any** orientation,
//! plus optionally a fixed moment `m_fix` in body axes at level attitude. From the map's flux
//! density `B` (T) and Jacobian `G[i][j] = ∂B_i/∂x_j` (T/m) rotated into body axes at
//! level attitude and heading ψ (`B_b = Rᵀ B`, `G_b = Rᵀ G R`, `R` = body → FCC), the body
//! wrench is linear in the moment: `τ_d = [G_bᵀ m; m × B_b] = W m` (N, N·m). The force's
//! moment about the CV is zero because the dipole sits at the CV (its lever arm, ≲ 0.3 m,
//! would add ≲ 0.3 N·m per N of force: ~1e-3 of the torque at the thesis's numbers).
//!
//! Per-axis worst cases over `|m| = m0`: force component i, `F_i = col_i(G)·m`, reaches
//! `m0 ‖col_i(G)‖` ([`worst_force_component`]; `col_i(G) = row_i(∇B)` with the
//! `(∇B)_{ij} = ∂B_j/∂x_i` convention, and rows equal columns in a curl-free field); torque
//! component i, `τ_i = e_i·(m × B) = m·(B × e_i)`, reaches `m0 ‖e_i × B‖ = m0 √(|B|² − B_i²)`
//! ([`worst_torque_component`]). More generally every quantity below is `q = a + c·m`
//! with `a` from the trim and `m_fix`; over `|m| = m0` its largest magnitude is exactly
//! `|a| + m0 ‖c‖`, reached at `m = ±m0 c/‖c‖`.
//!
//! # Steady state (station keeping at fixed heading)
//! Balance `B_T u + τ_d = g(φ, θ)` (SPEC §5; `g` the restoring term). Roll and pitch are not
//! actuated: the pendulum (CG `z_G` below the CV) tilts until its restoring moment
//! `z_G f_G sin(tilt)` balances the moment. With `cos φ ≈ cos θ ≈ 1` (≤ 1.5 % at 10°) the body
//! down vector is `(−sin θ, sin φ, 1)` and `g` is linear in the unknowns
//! `x = [u_1..u_n, sin φ, sin θ]`: `g ≈ g(e_z) + sin φ g(e_y) − sin θ g(e_x)` (`g` is linear in
//! the down vector, see [`Vehicle::restoring_from_down`]). The five rows X, Z, K, M, N are
//! balanced exactly: `A₅ x = g₅(e_z) − τ_d,5`, which needs `n + 2 = 5` unknowns, i.e. the
//! Blimpduino's three thrusters (surge pair and vertical). This couples the channels the
//! way the vehicle does: the surge pair also pitches (d_z below the CV), the vertical
//! thrust tilts with the hull and the surge pair must cancel its lean, so the pitch
//! stiffness seen by a disturbance is `z_G f_G − d_z (f_G − f_B)`, not `z_G f_G`.
//! Heave includes the hover trim (the vertical thruster carries the excess weight
//! `f_G − f_B` before any disturbance).
//!
//! # Sway
//! Y has no actuator. The residual `Y_r = Y_d + B_T,Y u − g_Y(x)` (the roll lean of the
//! excess weight included) is what is left unbalanced; against the linear sway damping
//! `D_v` the vehicle drifts sideways at `Y_r / D_v`. It is a channel with capacity
//! `D_v · v_drift,max` (a tolerance the caller sets). Yawing into the force and pushing with
//! the surge pair would turn the body-fixed moment with the hull, so the disturbance
//! changes with the heading; that minimax is not modelled here, the heading is an input.
//!
//! # Output
//! Channels: one per thruster (|u|/T_max), `roll_tilt` and `pitch_tilt`
//! (|sin|/sin tilt_max), `sway_drift` (|Y_r|/(D_v v_max)). A point is feasible when every
//! demand/capacity ratio is ≤ 1 (and finite); the limiting channel is the largest ratio.
//! All worst cases are exact over orientations for each channel on its own, so "feasible"
//! means feasible for every orientation of the moment. Since each demand is
//! `|a| + m0 ‖c‖`, the largest m0 that a point tolerates follows in closed form
//! ([`FeasibilityModel::moment_limit`]).

use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

use super::Vec6;
use super::vehicle::{Vehicle, skew};
use crate::field::disturbance::body_to_fcc;
use crate::math::{Mat3, Vec3};

/// The five balanced rows of τ = [X, Y, Z, K, M, N]: X, Z, K, M, N.
const BALANCED_ROWS: [usize; 5] = [0, 2, 3, 4, 5];
/// Row of the unactuated sway force Y in τ.
const SWAY_ROW: usize = 1;
/// Unknowns of the balance: three thrusts, sin φ, sin θ.
const UNKNOWNS: usize = 5;
/// Output quantities: the unknowns and the sway residual.
const QUANTITIES: usize = UNKNOWNS + 1;

/// Why a feasibility model cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeasibilityError {
    /// A parameter is out of range.
    #[error("{name} must be {requirement}, got {value}")]
    BadParameter {
        /// Parameter name (with units).
        name: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// The layout is not the three-thruster one the balance needs.
    #[error(
        "the feasibility model balances X, Z, K, M, N with the thrusters and the roll/pitch \
         tilt, so it needs exactly 3 thrusters; the vehicle has {thrusters}"
    )]
    UnsupportedLayout {
        /// Thrusters of the vehicle.
        thrusters: usize,
    },
    /// The thrusters and the tilt cannot balance X, Z, K, M, N independently.
    #[error(
        "the thrusters and the roll/pitch tilt cannot balance X, Z, K, M and N (singular \
         balance matrix, |det| = {det:e}); e.g. pitch stiffness z_G f_G − d_z (f_G − f_B) = 0"
    )]
    Singular {
        /// Determinant of the 5×5 balance matrix.
        det: f64,
    },
}

/// Inputs of the model besides the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibilityParams {
    /// Magnitude of the moment of arbitrary orientation, m0 (A·m², > 0).
    pub moment_max_am2: f64,
    /// Fixed moment in body axes at level attitude (A·m²), added to the free one.
    pub fixed_moment_body_am2: Vec3,
    /// Largest roll or pitch the pendulum may take (rad, in (0, π/2)).
    pub tilt_max_rad: f64,
    /// Largest tolerated sideways drift speed (m/s, > 0): sway capacity D_v · v_max.
    pub drift_max_m_s: f64,
    /// Heading ψ of the level vehicle (rad; 0 = nose along FCC +z, SPEC §1).
    pub yaw_rad: f64,
}

/// The vehicle's balance, inverted once; evaluate it at any number of points.
#[derive(Debug, Clone)]
pub struct FeasibilityModel {
    params: FeasibilityParams,
    /// Channel names, in output order.
    channels: Vec<String>,
    /// Capacity per channel (N for thrusts and sway, dimensionless for tilt sines).
    capacity: [f64; QUANTITIES],
    /// Quantities at zero disturbance (trim): thrusts (N), sin φ, sin θ, Y_r (N).
    trim: [f64; QUANTITIES],
    /// d(quantities)/d(τ_d): 6×6, rows as `trim`.
    sensitivity: SMatrix<f64, QUANTITIES, 6>,
    /// Body → FCC at level attitude and the heading.
    body_to_fcc: Mat3,
}

/// Per-point results of a batch, in input order.
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibilityBatch {
    /// Demand/capacity per channel, `ratio[p * k + c]` for point p, channel c (k channels).
    pub ratio: Vec<f64>,
    /// Every ratio finite and ≤ 1.
    pub feasible: Vec<bool>,
    /// Index of the largest ratio (the first non-finite one if any).
    pub limiting: Vec<u8>,
    /// [`FeasibilityModel::moment_limit`] per point (A·m²; NaN for non-finite fields).
    pub moment_limit_am2: Vec<f64>,
}

/// Largest `|F_i|` (N) over all orientations of a moment of magnitude `m0` (A·m²) in a field
/// of Jacobian `g` (T/m): `m0 ‖col_i(g)‖`, since `F = gᵀ m`.
pub fn worst_force_component(g: &Mat3, axis: usize, m0: f64) -> f64 {
    m0 * g.column(axis).norm()
}

/// Largest `|τ_i|` (N·m) over all orientations of a moment of magnitude `m0` (A·m²) in flux
/// density `b` (T): `m0 ‖e_i × b‖`, since `τ_i = m·(b × e_i)`.
pub fn worst_torque_component(b: &Vec3, axis: usize, m0: f64) -> f64 {
    let mut e = Vec3::zeros();
    e[axis] = 1.0;
    m0 * e.cross(b).norm()
}

fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), FeasibilityError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(FeasibilityError::BadParameter {
            name,
            requirement,
            value,
        })
    }
}

impl FeasibilityModel {
    /// Check the parameters, build and invert the 5×5 balance of `vehicle` (see the module
    /// docs) and its sway residual.
    pub fn new(
        vehicle: &Vehicle,
        params: FeasibilityParams,
    ) -> Result<FeasibilityModel, FeasibilityError> {
        let p = &params;
        check(
            "moment magnitude m0 (A·m²)",
            p.moment_max_am2,
            p.moment_max_am2 > 0.0,
            "positive and finite",
        )?;
        for i in 0..3 {
            check(
                "fixed body moment (A·m²)",
                p.fixed_moment_body_am2[i],
                true,
                "finite",
            )?;
        }
        check(
            "tilt limit (rad)",
            p.tilt_max_rad,
            p.tilt_max_rad > 0.0 && p.tilt_max_rad < std::f64::consts::FRAC_PI_2,
            "in (0, π/2)",
        )?;
        check(
            "drift speed limit (m/s)",
            p.drift_max_m_s,
            p.drift_max_m_s > 0.0,
            "positive and finite",
        )?;
        check("heading (rad)", p.yaw_rad, true, "finite")?;
        let thrusters = vehicle.thrusters();
        if thrusters.len() != 3 {
            return Err(FeasibilityError::UnsupportedLayout {
                thrusters: thrusters.len(),
            });
        }
        let sway_damping = vehicle.params().linear_damping[SWAY_ROW];
        check(
            "linear sway damping D_v (kg/s), the sway capacity's factor,",
            sway_damping,
            sway_damping > 0.0,
            "positive",
        )?;
        // Columns of the full 6-row balance: thrusters, then −∂g/∂sin φ, −∂g/∂sin θ.
        let mut a6 = SMatrix::<f64, 6, UNKNOWNS>::zeros();
        for (j, t) in thrusters.iter().enumerate() {
            a6.set_column(j, &t.wrench_per_newton());
        }
        a6.set_column(3, &-vehicle.restoring_from_down(&Vec3::y()));
        a6.set_column(4, &vehicle.restoring_from_down(&Vec3::x()));
        let g0: Vec6 = vehicle.restoring_from_down(&Vec3::z());
        let a5 = SMatrix::<f64, 5, UNKNOWNS>::from_fn(|r, c| a6[(BALANCED_ROWS[r], c)]);
        let det = a5.determinant();
        let scale: f64 = (0..UNKNOWNS).map(|c| a5.column(c).norm()).product();
        let inv = match a5.try_inverse() {
            Some(inv) if det.abs() > 1e-10 * scale => inv,
            _ => return Err(FeasibilityError::Singular { det }),
        };
        // Selection of the balanced rows: P₅ (5×6).
        let p5 = SMatrix::<f64, 5, 6>::from_fn(|r, c| f64::from(BALANCED_ROWS[r] == c));
        let g0_5 = p5 * g0;
        let x0 = inv * g0_5;
        let dx = -inv * p5; // ∂x/∂τ_d
        let a_y = a6.row(SWAY_ROW);
        // Y_r = A_Y x + τ_d,Y − g0_Y.
        let y0 = (a_y * x0)[0] - g0[SWAY_ROW];
        let mut dy = a_y * dx;
        dy[SWAY_ROW] += 1.0;
        let mut sensitivity = SMatrix::<f64, QUANTITIES, 6>::zeros();
        sensitivity
            .fixed_view_mut::<UNKNOWNS, 6>(0, 0)
            .copy_from(&dx);
        sensitivity.set_row(UNKNOWNS, &dy);
        let mut trim = [0.0; QUANTITIES];
        trim[..UNKNOWNS].copy_from_slice(x0.as_slice());
        trim[UNKNOWNS] = y0;
        let sin_tilt = p.tilt_max_rad.sin();
        let capacity = [
            thrusters[0].max_thrust_n,
            thrusters[1].max_thrust_n,
            thrusters[2].max_thrust_n,
            sin_tilt,
            sin_tilt,
            sway_damping * p.drift_max_m_s,
        ];
        // The demand/capacity of a channel is a + m0 c with c linear in (B, G): per tesla
        // (and tesla per metre) of field it is m0 ‖sensitivity row‖ / capacity. Where that
        // overflows, every ratio on a map would be written as inf.
        let per_tesla = (0..QUANTITIES)
            .map(|i| p.moment_max_am2 * sensitivity.row(i).norm() / capacity[i])
            .fold(0.0f64, f64::max);
        check(
            "moment magnitude m0 (A·m²)",
            p.moment_max_am2,
            per_tesla.is_finite(),
            "small enough that the worst-case demand per tesla of field, \
             m0 ‖∂demand/∂τ‖ / capacity, is finite",
        )?;
        let mut channels: Vec<String> = thrusters.iter().map(|t| t.name.clone()).collect();
        channels.extend(["roll_tilt", "pitch_tilt", "sway_drift"].map(String::from));
        Ok(FeasibilityModel {
            params,
            channels,
            capacity,
            trim,
            sensitivity,
            body_to_fcc: body_to_fcc(0.0, 0.0, p.yaw_rad),
        })
    }

    /// The parameters the model was built with.
    pub fn params(&self) -> &FeasibilityParams {
        &self.params
    }

    /// Channel names in output order: the thrusters, `roll_tilt`, `pitch_tilt`, `sway_drift`.
    pub fn channels(&self) -> &[String] {
        &self.channels
    }

    /// Capacity per channel: T_max (N) per thruster, sin(tilt_max) twice, D_v v_max (N).
    pub fn capacities(&self) -> &[f64] {
        &self.capacity
    }

    /// Hover trim without disturbance: thrusts (N), sin φ, sin θ, sway residual (N).
    pub fn trim(&self) -> &[f64] {
        &self.trim
    }

    /// Per quantity (thrusts N, sin φ, sin θ, Y_r N) at a point of flux density `b` (T) and
    /// Jacobian `g` (T/m), FCC frame: the offset `|a|` (trim and fixed moment) and the
    /// slope `‖c‖` per A·m² of the free moment; the worst case is `|a| + m0 ‖c‖`.
    fn offset_and_slope(&self, b: &Vec3, g: &Mat3) -> ([f64; QUANTITIES], [f64; QUANTITIES]) {
        let r = &self.body_to_fcc;
        let b_body = r.transpose() * b;
        let g_body = r.transpose() * g * r;
        // τ_d = W m: force rows G_bᵀ, torque rows m × B = −S(B) m.
        let mut w = SMatrix::<f64, 6, 3>::zeros();
        w.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&g_body.transpose());
        w.fixed_view_mut::<3, 3>(3, 0).copy_from(&-skew(&b_body));
        let c = self.sensitivity * w;
        let fixed: SVector<f64, QUANTITIES> = c * self.params.fixed_moment_body_am2;
        (
            std::array::from_fn(|i| (self.trim[i] + fixed[i]).abs()),
            std::array::from_fn(|i| c.row(i).norm()),
        )
    }

    /// Worst-case magnitude over orientations of every quantity (thrusts N, sin φ, sin θ,
    /// Y_r N) at a point of flux density `b` (T) and Jacobian `g` (T/m), FCC frame.
    pub fn worst_demands(&self, b: &Vec3, g: &Mat3) -> [f64; QUANTITIES] {
        let (a, c) = self.offset_and_slope(b, g);
        let m0 = self.params.moment_max_am2;
        std::array::from_fn(|i| a[i] + m0 * c[i])
    }

    /// The largest free-moment magnitude (A·m²) for which every channel stays within its
    /// capacity at the point: `min_i (cap_i − |a_i|)/‖c_i‖`, 0 where the trim and fixed
    /// moment alone exceed a capacity, +∞ where no channel feels the moment.
    pub fn moment_limit(&self, b: &Vec3, g: &Mat3) -> f64 {
        let (a, c) = self.offset_and_slope(b, g);
        self.limit_of(&a, &c)
    }

    fn limit_of(&self, a: &[f64; QUANTITIES], c: &[f64; QUANTITIES]) -> f64 {
        if a.iter().chain(c).any(|v| !v.is_finite()) {
            return f64::NAN;
        }
        (0..QUANTITIES)
            .map(|i| {
                let room = self.capacity[i] - a[i];
                if room <= 0.0 {
                    0.0
                } else if c[i] > 0.0 {
                    room / c[i]
                } else {
                    f64::INFINITY
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Ratios into `out` and the moment limit, from one evaluation of the point.
    fn evaluate_point(&self, b: &Vec3, g: &Mat3, out: &mut [f64]) -> f64 {
        let (a, c) = self.offset_and_slope(b, g);
        let m0 = self.params.moment_max_am2;
        for (i, o) in out.iter_mut().enumerate() {
            *o = (a[i] + m0 * c[i]) / self.capacity[i];
        }
        self.limit_of(&a, &c)
    }

    /// Demand/capacity per channel at one point (FCC `b` in T, `g` in T/m) into `out`
    /// (length [`channels`](Self::channels)`.len()`).
    pub fn ratios(&self, b: &Vec3, g: &Mat3, out: &mut [f64]) {
        let d = self.worst_demands(b, g);
        for ((o, d), c) in out.iter_mut().zip(d).zip(self.capacity) {
            *o = d / c;
        }
    }

    /// Evaluate many points in parallel (`b[p]`, `g[p]` in the FCC frame).
    pub fn evaluate_batch(&self, b: &[Vec3], g: &[Mat3]) -> FeasibilityBatch {
        assert_eq!(b.len(), g.len(), "one Jacobian per flux density");
        let k = QUANTITIES;
        let mut ratio = vec![0.0; b.len() * k];
        let mut moment_limit_am2 = vec![0.0; b.len()];
        ratio
            .par_chunks_mut(k)
            .zip(moment_limit_am2.par_iter_mut())
            .zip(b.par_iter().zip(g.par_iter()))
            .for_each(|((out, limit), (b, g))| *limit = self.evaluate_point(b, g, out));
        let (feasible, limiting) = ratio
            .chunks(k)
            .map(|r| {
                let bad = r.iter().position(|v| !v.is_finite());
                let worst = bad.unwrap_or_else(|| {
                    (0..k)
                        .max_by(|&i, &j| r[i].total_cmp(&r[j]))
                        .expect("channels are non-empty")
                });
                (bad.is_none() && r[worst] <= 1.0, worst as u8)
            })
            .unzip();
        FeasibilityBatch {
            ratio,
            feasible,
            limiting,
            moment_limit_am2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_axis_worst_cases_are_the_closed_forms() {
        let b = Vec3::new(0.3, -0.4, 1.2);
        assert!((worst_torque_component(&b, 2, 2.0) - 2.0 * 0.5).abs() < 1e-15);
        let g = Mat3::new(1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 2.0, 0.0, 0.0);
        assert!((worst_force_component(&g, 0, 1.0) - 3.0).abs() < 1e-15);
        assert_eq!(worst_force_component(&g, 1, 1.0), 0.0);
    }
}
