//! The induced cover moment as a function of the field: m2(B) = m2_sat · tanh(B / B_s).
//!
//! A soft-iron cover's moment grows linearly with B (slope m2_sat / B_s) and saturates at
//! m2_sat; the law is fitted by least squares to the per-field m2 values of a sweep with
//! at least three field values (standard errors from σ²(JᵀJ)⁻¹, σ² from the residuals).

use nalgebra::{DMatrix, DVector};

use super::levmar::{FitError, LmSolution, levenberg_marquardt};
use super::lsq_fit::Estimate;

/// Fewest field values for which the law is fitted.
pub const MIN_FIELDS_FOR_LAW: usize = 3;

/// m2(B) = m2_sat · tanh(B / B_s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct M2Law {
    /// Saturation moment m2_sat, A·m².
    pub m2_sat_am2: f64,
    /// Saturation field B_s, T (> 0).
    pub b_sat_t: f64,
}

impl M2Law {
    /// The induced moment at field magnitude `field_t` (T), A·m².
    pub fn m2_at(&self, field_t: f64) -> f64 {
        self.m2_sat_am2 * (field_t / self.b_sat_t).tanh()
    }
}

/// A fitted [`M2Law`] with uncertainties.
#[derive(Debug, Clone, PartialEq)]
pub struct M2LawFit {
    /// The law at the least-squares optimum.
    pub law: M2Law,
    /// m2_sat with its standard error, A·m².
    pub m2_sat_am2: Estimate,
    /// B_s with its standard error, T.
    pub b_sat_t: Estimate,
    /// RMS of m2(B_k) − m2_k over the fields, A·m².
    pub residual_rms_am2: f64,
    /// Whether the search stopped on a convergence criterion (always true from
    /// [`fit_m2_law`]; [`fit_m2_law_best_iterate`] may return an unconverged one).
    pub converged: bool,
}

/// Fit the law to `(B_k, m2_k)` pairs (T, A·m²); `Ok(None)` with fewer than
/// [`MIN_FIELDS_FOR_LAW`] fields, an error when the search does not converge (m2 values
/// the law cannot follow, e.g. changing sign between fields, drive B_s towards 0 without
/// end).
pub fn fit_m2_law(points: &[(f64, f64)]) -> Result<Option<M2LawFit>, FitError> {
    let Some(s) = solve(points) else {
        return Ok(None);
    };
    let s = s.require_converged(|| {
        format!(
            "m2(B) = m2_sat tanh(B/B_s) over the {} fields' m2 values",
            points.len()
        )
    })?;
    Ok(Some(law_fit(points, &s)))
}

/// [`fit_m2_law`] returning the last iterate of a search that did not converge (with
/// `converged: false`) instead of an error, for callers that explicitly want it.
pub fn fit_m2_law_best_iterate(points: &[(f64, f64)]) -> Option<M2LawFit> {
    solve(points).map(|s| law_fit(points, &s))
}

fn solve(points: &[(f64, f64)]) -> Option<LmSolution> {
    if points.len() < MIN_FIELDS_FOR_LAW {
        return None;
    }
    let (b_max, m2_at_max) = points
        .iter()
        .copied()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .expect("at least three points");
    // Start: saturation 25 % above the moment at the largest field, B_s to match it.
    let m2_sat0 = 1.25 * m2_at_max;
    let b_s0 = b_max / 0.8f64.atanh();
    let eval = |p: &[f64], r: &mut DVector<f64>, j: &mut DMatrix<f64>| {
        for (i, &(b, m2)) in points.iter().enumerate() {
            let t = (b / p[1]).tanh();
            r[i] = p[0] * t - m2;
            j[(i, 0)] = t;
            j[(i, 1)] = -p[0] * (1.0 - t * t) * b / (p[1] * p[1]);
        }
    };
    Some(levenberg_marquardt(
        points.len(),
        &eval,
        &|p| p[1] > 0.0,
        &[m2_sat0, b_s0],
    ))
}

fn law_fit(points: &[(f64, f64)], s: &LmSolution) -> M2LawFit {
    let law = M2Law {
        m2_sat_am2: s.params[0],
        b_sat_t: s.params[1],
    };
    M2LawFit {
        law,
        m2_sat_am2: Estimate {
            value: law.m2_sat_am2,
            std_err: s.std_err(0),
        },
        b_sat_t: Estimate {
            value: law.b_sat_t,
            std_err: s.std_err(1),
        },
        residual_rms_am2: (s.ssr / points.len() as f64).sqrt(),
        converged: s.converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_exact_law() {
        let truth = M2Law {
            m2_sat_am2: 2.6,
            b_sat_t: 0.21,
        };
        let pts: Vec<(f64, f64)> = [0.05, 0.1, 0.2, 0.3, 0.4]
            .iter()
            .map(|&b| (b, truth.m2_at(b)))
            .collect();
        let f = fit_m2_law(&pts).unwrap().unwrap();
        assert!(f.converged);
        assert!((f.law.m2_sat_am2 - 2.6).abs() < 1e-9, "{f:?}");
        assert!((f.law.b_sat_t - 0.21).abs() < 1e-9, "{f:?}");
        assert_eq!(fit_m2_law(&pts[..2]), Ok(None));
    }
}
