//! Starting points for sweeps: polynomial extrapolation of the solutions already found
//! along a sweep parameter (an angle, a current, a field magnitude).
//!
//! Warm-starting Newton from the previous point of a sweep leaves an error of first order
//! in the parameter step; the Lagrange polynomial through the last `order + 1` solutions,
//! evaluated at the next parameter, leaves one of order `order + 1` when the solution is
//! smooth in the parameter (classical predictor of continuation methods, e.g. E. L.
//! Allgower, K. Georg, *Introduction to Numerical Continuation Methods*, SIAM 2003, ch. 2).
//! Newton then starts closer to its quadratic region and needs fewer steps; the prediction
//! only moves the start, so the converged solution and its tolerance are unchanged.
//!
//! Extrapolating far beyond the sampled interval amplifies the data, so a prediction is
//! only made for a step no longer than [`MAX_STEP_RATIO`] times the last spacing, in the
//! same direction; otherwise there is none and the solver starts from the last solution.

use super::error::FemError;
use std::collections::VecDeque;

/// Highest polynomial order of [`SweepPredictor`] (higher orders amplify round-off and the
/// solver's tolerance-level noise in the stored solutions).
pub const MAX_ORDER: usize = 3;

/// Longest step, in units of the last step of the history, for which a prediction is made.
pub const MAX_STEP_RATIO: f64 = 2.0;

/// Polynomial extrapolation of sweep solutions (see the module docs).
#[derive(Clone, Debug)]
pub struct SweepPredictor {
    order: usize,
    /// `(parameter, solution)` of the last solves, oldest first, at most `order + 1`.
    history: VecDeque<(f64, Vec<f64>)>,
}

impl SweepPredictor {
    /// A predictor of polynomial order `order` (1 = linear extrapolation through the last
    /// two solutions, 2 = quadratic through three, … up to [`MAX_ORDER`]; 0 = no prediction).
    pub fn new(order: usize) -> Result<SweepPredictor, FemError> {
        if order > MAX_ORDER {
            return Err(FemError::InvalidOption(format!(
                "sweep predictor order {order} is above the maximum {MAX_ORDER}"
            )));
        }
        Ok(SweepPredictor {
            order,
            history: VecDeque::with_capacity(order + 1),
        })
    }

    /// Forget the history (a new sweep, or a jump in another parameter).
    pub fn reset(&mut self) {
        self.history.clear();
    }

    /// Record the solution at parameter `t`. A parameter equal to the last one replaces its
    /// solution; a non-finite parameter or a length unlike the history's resets it first.
    pub fn push(&mut self, t: f64, solution: &[f64]) {
        if self.order == 0 {
            return;
        }
        if !t.is_finite() {
            self.reset();
            return;
        }
        if self
            .history
            .back()
            .is_some_and(|(_, v)| v.len() != solution.len())
        {
            self.reset();
        }
        if self.history.back().is_some_and(|(tl, _)| *tl == t) {
            self.history.pop_back();
        }
        if self.history.len() > self.order {
            self.history.pop_front();
        }
        self.history.push_back((t, solution.to_vec()));
    }

    /// The extrapolated solution at `t`, or `None` without a usable history: fewer than two
    /// solutions, a step back or longer than [`MAX_STEP_RATIO`] times the last spacing. The
    /// polynomial uses as many stored solutions as are monotone in `t` towards it (at most
    /// `order + 1`).
    pub fn predict(&self, t: f64) -> Option<Vec<f64>> {
        let n = self.history.len();
        if n < 2 || !t.is_finite() {
            return None;
        }
        let (t_last, _) = self.history[n - 1];
        let (t_prev, _) = self.history[n - 2];
        let step = t - t_last;
        let spacing = t_last - t_prev;
        if spacing == 0.0 || step / spacing <= 0.0 || step.abs() > MAX_STEP_RATIO * spacing.abs() {
            return None;
        }
        // The longest tail of the history that runs monotonically towards t.
        let mut k = 2;
        while k < n && (self.history[n - k].0 - self.history[n - k - 1].0) * spacing > 0.0 {
            k += 1;
        }
        let pts: Vec<&(f64, Vec<f64>)> = self.history.iter().skip(n - k).collect();
        let mut out = vec![0.0; pts[0].1.len()];
        for (i, (ti, vi)) in pts.iter().enumerate() {
            let mut weight = 1.0;
            for (j, (tj, _)) in pts.iter().enumerate() {
                if i != j {
                    weight *= (t - tj) / (ti - tj);
                }
            }
            for (o, v) in out.iter_mut().zip(vi) {
                *o += weight * v;
            }
        }
        out.iter().all(|v| v.is_finite()).then_some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(t: f64) -> Vec<f64> {
        vec![1.0 + 2.0 * t - 0.5 * t * t, 3.0 * t * t, -t]
    }

    #[test]
    fn quadratic_extrapolation_is_exact_on_quadratics() {
        let mut p = SweepPredictor::new(2).unwrap();
        for t in [0.0, 0.5, 1.0] {
            p.push(t, &poly(t));
        }
        let got = p.predict(1.5).unwrap();
        for (g, e) in got.iter().zip(poly(1.5)) {
            assert!((g - e).abs() < 1e-12, "{got:?}");
        }
        // Linear extrapolation is not exact on the same data: the test can tell orders apart.
        let mut q = SweepPredictor::new(1).unwrap();
        for t in [0.0, 0.5, 1.0] {
            q.push(t, &poly(t));
        }
        let lin = q.predict(1.5).unwrap();
        assert!((lin[1] - poly(1.5)[1]).abs() > 0.1, "{lin:?}");
    }

    #[test]
    fn no_prediction_without_a_usable_history() {
        let mut p = SweepPredictor::new(2).unwrap();
        assert!(p.predict(1.0).is_none());
        p.push(0.0, &poly(0.0));
        assert!(p.predict(1.0).is_none(), "one point");
        p.push(1.0, &poly(1.0));
        assert!(p.predict(2.0).is_some());
        assert!(p.predict(0.5).is_none(), "backwards");
        assert!(p.predict(3.5).is_none(), "too far");
        assert!(p.predict(f64::NAN).is_none());
        p.reset();
        assert!(p.predict(2.0).is_none(), "after reset");
        assert!(SweepPredictor::new(0).unwrap().predict(1.0).is_none());
        assert!(SweepPredictor::new(MAX_ORDER + 1).is_err());
    }

    #[test]
    fn a_turn_in_the_sweep_uses_only_the_monotone_tail() {
        let mut p = SweepPredictor::new(3).unwrap();
        // Down to 0, then up again: the points 2 and 1 before the turn are not used.
        for t in [2.0, 1.0, 0.0, 1.0, 2.0] {
            p.push(t, &poly(t));
        }
        // Quadratic data through 0, 1, 2 (monotone tail of 3) is extrapolated exactly.
        let got = p.predict(3.0).unwrap();
        for (g, e) in got.iter().zip(poly(3.0)) {
            assert!((g - e).abs() < 1e-12, "{got:?}");
        }
    }

    #[test]
    fn repeated_parameter_replaces_and_length_change_resets() {
        let mut p = SweepPredictor::new(1).unwrap();
        p.push(0.0, &[0.0]);
        p.push(1.0, &[5.0]);
        p.push(1.0, &[1.0]);
        assert_eq!(p.predict(2.0).unwrap(), vec![2.0]);
        p.push(2.0, &[1.0, 2.0]);
        assert!(p.predict(3.0).is_none());
    }
}
