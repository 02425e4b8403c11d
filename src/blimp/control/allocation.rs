//! Thrust allocation: a desired generalized force τ (6, body axes, N and N·m) to thruster
//! commands u (n, N) through an allocation matrix B (6×n, column i = the wrench of unit
//! thrust i, r_i × d_i in the moment rows) with limits u_min ≤ u ≤ u_max.
//!
//! u minimizes the weighted least-squares cost
//!
//! ```text
//! f(u) = Σ_k w_k (B u − τ)_k² + λ ‖u‖²   subject to u_min ≤ u ≤ u_max,
//! ```
//!
//! (w_k ≥ 0 the importance of each τ component, λ ≥ 0 a small effort weight that picks the
//! least-thrust solution among redundant thrusters). It is a strictly convex box-constrained
//! QP, solved exactly by a primal active-set method (Nocedal & Wright, "Numerical
//! Optimization", §16.5): equality-constrained steps on the free thrusters, the blocking
//! bound added, the bound with the most negative multiplier released, until the KKT
//! conditions hold. Components of τ that the optimum does not reach (an under-actuated
//! direction, or a saturated thruster) are reported, not silently dropped.

use super::super::Vec6;
use super::{ControlError, check_param, check_shape};
use nalgebra::{DMatrix, DVector};

/// Relative shortfall |τ_k − (Bu)_k| / max(‖τ‖_∞, 1e-12) above which a component counts
/// as unachievable; well above the bias an effort weight λ ≪ ‖BᵀWB‖ introduces.
pub const UNACHIEVED_TOLERANCE: f64 = 1e-6;

/// Thrusters and limits; built once, then [`ThrustAllocator::allocate`] per control step.
#[derive(Debug, Clone)]
pub struct ThrustAllocator {
    b: DMatrix<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
    task_weights: Vec6,
    effort_weight: f64,
    hessian: DMatrix<f64>,
}

/// One allocation result.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    /// Thruster commands u (N), within the limits.
    pub commands: DVector<f64>,
    /// The generalized force B u actually produced.
    pub achieved: Vec6,
    /// τ − B u.
    pub shortfall: Vec6,
    /// Per thruster: at its lower or upper limit.
    pub saturated: Vec<bool>,
    /// Per τ component: not reached (see [`UNACHIEVED_TOLERANCE`]).
    pub unachievable: [bool; 6],
}

impl ThrustAllocator {
    /// `b`: 6×n allocation matrix; `lower`, `upper`: n limits each (lower < upper, may be
    /// infinite); `task_weights`: w_k ≥ 0; `effort_weight`: λ ≥ 0. Errors if the cost is not
    /// strictly convex (BᵀWB + λI singular: give λ > 0 for redundant thrusters).
    pub fn new(
        b: DMatrix<f64>,
        lower: &[f64],
        upper: &[f64],
        task_weights: Vec6,
        effort_weight: f64,
    ) -> Result<Self, ControlError> {
        let n = b.ncols();
        check_shape("allocation matrix B", &b, 6, n)?;
        if n == 0 {
            return Err(ControlError::NoThrusters);
        }
        if lower.len() != n || upper.len() != n {
            return Err(ControlError::Dimension {
                what: "thruster limits",
                rows: lower.len(),
                cols: upper.len(),
                expected_rows: n.max(1),
                expected_cols: n.max(1),
            });
        }
        for (&lo, &hi) in lower.iter().zip(upper) {
            if lo.is_nan()
                || hi.is_nan()
                || lo >= hi
                || lo == f64::INFINITY
                || hi == f64::NEG_INFINITY
            {
                return Err(ControlError::InvalidParameter {
                    name: "thrust limit",
                    value: lo,
                    requirement: "each lower limit must be below its upper limit",
                });
            }
        }
        for &w in task_weights.iter() {
            check_param("task weight", w, w >= 0.0, "must be finite and ≥ 0")?;
        }
        check_param(
            "effort_weight",
            effort_weight,
            effort_weight >= 0.0,
            "must be finite and ≥ 0",
        )?;
        let w = DMatrix::from_diagonal(&DVector::from_column_slice(task_weights.as_slice()));
        let hessian = b.transpose() * &w * &b + DMatrix::identity(n, n) * effort_weight;
        if hessian.clone().cholesky().is_none() {
            return Err(ControlError::Singular {
                what: "allocation cost BᵀWB + λI (redundant or unweighted thrusters: set effort_weight > 0)",
            });
        }
        Ok(Self {
            b,
            lower: DVector::from_column_slice(lower),
            upper: DVector::from_column_slice(upper),
            task_weights,
            effort_weight,
            hessian,
        })
    }

    /// Number of thrusters.
    pub fn thrusters(&self) -> usize {
        self.b.ncols()
    }

    /// The cost f(u) of the module docs for the demand `tau` (N², N²·m²).
    pub fn cost(&self, tau: &Vec6, u: &DVector<f64>) -> f64 {
        let r = &self.b * u - dvec(tau);
        r.component_mul(&r).dot(&dvec(&self.task_weights)) + self.effort_weight * u.norm_squared()
    }

    /// Allocates `tau` (finite). Always returns commands within the limits.
    pub fn allocate(&self, tau: &Vec6) -> Allocation {
        let u = self.solve_box_qp(tau);
        let achieved_d = &self.b * &u;
        let achieved = Vec6::from_column_slice(achieved_d.as_slice());
        let shortfall = tau - achieved;
        let scale = tau.amax().max(1e-12);
        let mut unachievable = [false; 6];
        for (k, flag) in unachievable.iter_mut().enumerate() {
            *flag = shortfall[k].abs() > UNACHIEVED_TOLERANCE * scale;
        }
        let saturated = (0..u.len())
            .map(|i| u[i] <= self.lower[i] || u[i] >= self.upper[i])
            .collect();
        Allocation {
            commands: u,
            achieved,
            shortfall,
            saturated,
            unachievable,
        }
    }

    /// Primal active set on ½uᵀHu − gᵀu, g = BᵀWτ, from the feasible point clamp(0).
    fn solve_box_qp(&self, tau: &Vec6) -> DVector<f64> {
        let n = self.thrusters();
        let h = &self.hessian;
        let g = self.b.transpose() * dvec(&self.task_weights).component_mul(&dvec(tau));
        let mut u = DVector::from_fn(n, |i, _| 0.0f64.clamp(self.lower[i], self.upper[i]));
        // Working set: None = free, Some(bound value) = held at that bound.
        let mut held: Vec<Option<f64>> = vec![None; n];
        // Each iteration adds or releases one bound and the cost strictly decreases between
        // releases, so 10n iterations is far beyond what a box QP of n variables needs.
        for _ in 0..10 * n + 10 {
            let free: Vec<usize> = (0..n).filter(|&i| held[i].is_none()).collect();
            let target = self.equality_step(&g, &u, &free);
            let d = &target - &u;
            if d.amax() <= 1e-14 * (1.0 + u.amax()) {
                // Stationary on the working set: check the multipliers of the held bounds.
                let grad = h * &u - &g;
                let worst = (0..n)
                    .filter_map(|i| {
                        held[i].map(|b| {
                            let mu = if b == self.lower[i] {
                                grad[i]
                            } else {
                                -grad[i]
                            };
                            (i, mu)
                        })
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                match worst {
                    Some((i, mu)) if mu < -1e-14 * (1.0 + g.amax()) => held[i] = None,
                    _ => return u,
                }
                continue;
            }
            let mut alpha = 1.0;
            let mut blocking = None;
            for &i in &free {
                let (bound, room) = if d[i] > 0.0 {
                    (self.upper[i], self.upper[i] - u[i])
                } else if d[i] < 0.0 {
                    (self.lower[i], self.lower[i] - u[i])
                } else {
                    continue;
                };
                let a = room / d[i];
                if a < alpha {
                    alpha = a;
                    blocking = Some((i, bound));
                }
            }
            u += d * alpha;
            if let Some((i, bound)) = blocking {
                u[i] = bound;
                held[i] = Some(bound);
            }
        }
        u
    }

    /// Minimizer of the cost over the free thrusters with the others fixed at `u`.
    fn equality_step(&self, g: &DVector<f64>, u: &DVector<f64>, free: &[usize]) -> DVector<f64> {
        let mut target = u.clone();
        if free.is_empty() {
            return target;
        }
        let h = &self.hessian;
        let k = free.len();
        let h_ff = DMatrix::from_fn(k, k, |a, b| h[(free[a], free[b])]);
        let mut fixed = u.clone();
        for &i in free {
            fixed[i] = 0.0;
        }
        let coupling = h * &fixed;
        let rhs = DVector::from_fn(k, |a, _| g[free[a]] - coupling[free[a]]);
        // A principal submatrix of an SPD matrix is SPD.
        if let Some(ch) = h_ff.cholesky() {
            let sol = ch.solve(&rhs);
            for (a, &i) in free.iter().enumerate() {
                target[i] = sol[a];
            }
        }
        target
    }
}

fn dvec(v: &Vec6) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}
