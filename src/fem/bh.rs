//! Tabulated nonlinear B–H curves for soft iron.
//!
//! The table gives `H(B)` at strictly increasing points (B in T, H in A/m); between points
//! `H(B)` is the **monotone cubic Hermite** interpolant with Steffen's slopes (M. Steffen,
//! A&A 239 (1990) 443: slopes limited by `2·min(adjacent secants)`, so the interpolant is
//! monotone and never overshoots; C¹ everywhere inside the table). Above the last point the
//! curve is continued with slope μ0 (`B = B_last + μ0 (H − H_last)`, as the steel CSV header
//! prescribes). The last cubic piece ends with slope `dH/dB = 1/μ0` whenever that keeps it
//! monotone (Fritsch–Carlson condition), so the curve is C¹ across `B_last` too — a kink
//! there would cost Newton its quadratic convergence when saturated iron sits at `B_last`
//! (see [`BhCurve::is_c1_at_end`]). The curve is odd:
//! `H(−B) = −H(B)`.
//!
//! What the Newton solver needs is the reluctivity `ν(B²) = H(B)/B` and its derivative; the
//! consistent tangent of `H(B) = ν(|B|²) B` is
//! `∂H/∂B = ν I + 2 ν'(B²) B⊗B = ν I + (dH/dB − ν) b̂⊗b̂`, i.e. the differential reluctivity
//! `dH/dB` along B and the secant one ν across it; [`BhCurve::nu_and_dh`] returns both
//! (bounded for all B, unlike `ν'(B²)`, which grows like `1/B` at the origin when the curve
//! has curvature there).

use super::error::BhError;
use crate::math::MU0;

/// Most rows a B–H table may have (measured curves have tens to hundreds).
pub const MAX_BH_ROWS: usize = 100_000;
/// Largest H of a B–H table row (A/m); beyond it the curve is continued with slope μ0.
pub const MAX_BH_H_A_PER_M: f64 = 1e10;
/// Largest B of a B–H table row (T).
pub const MAX_BH_B_T: f64 = 100.0;

/// A validated monotone B–H curve (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct BhCurve {
    b: Vec<f64>,
    h: Vec<f64>,
    /// `dH/dB` at the knots (Steffen).
    d: Vec<f64>,
    /// `∫_0^{B_i} H dB` at the knots (J/m³).
    w: Vec<f64>,
    /// Whether `dH/dB` is continuous at the last knot (end slope `1/μ0`).
    c1_end: bool,
}

impl BhCurve {
    /// Curve from `(H, B)` rows (A/m, T) in table order. The origin is prepended if the
    /// first row has H > 0 and B > 0. `line_of_row[i]` (optional) is used in error messages
    /// instead of `i + 1`.
    pub fn from_points(rows: &[(f64, f64)]) -> Result<BhCurve, BhError> {
        let lines: Vec<usize> = (1..=rows.len()).collect();
        Self::from_points_lines(rows, &lines)
    }

    fn from_points_lines(rows: &[(f64, f64)], lines: &[usize]) -> Result<BhCurve, BhError> {
        if rows.len() > MAX_BH_ROWS {
            return Err(BhError::TooLong { points: rows.len() });
        }
        for (k, &(h, b)) in rows.iter().enumerate() {
            let in_range = (0.0..=MAX_BH_H_A_PER_M).contains(&h) && (0.0..=MAX_BH_B_T).contains(&b);
            if !in_range {
                return Err(BhError::InvalidValue {
                    line: lines[k],
                    h,
                    b,
                });
            }
        }
        let mut hs = Vec::with_capacity(rows.len() + 1);
        let mut bs = Vec::with_capacity(rows.len() + 1);
        let mut ls = Vec::with_capacity(rows.len() + 1);
        if let Some(&(h0, b0)) = rows.first() {
            if (h0 == 0.0) != (b0 == 0.0) {
                return Err(BhError::NotThroughOrigin {
                    line: lines[0],
                    h: h0,
                    b: b0,
                });
            }
            if h0 > 0.0 {
                hs.push(0.0);
                bs.push(0.0);
                ls.push(0);
            }
        }
        for (k, &(h, b)) in rows.iter().enumerate() {
            hs.push(h);
            bs.push(b);
            ls.push(lines[k]);
        }
        let n = hs.len();
        if n < 2 {
            return Err(BhError::TooShort { points: n });
        }
        for i in 1..n {
            if !(hs[i] > hs[i - 1] && bs[i] > bs[i - 1]) {
                let row = i - (n - rows.len());
                return Err(BhError::NotMonotone {
                    line: ls[i],
                    row,
                    h: hs[i],
                    b: bs[i],
                    h_prev: hs[i - 1],
                    b_prev: bs[i - 1],
                });
            }
        }
        // Steffen slopes dH/dB.
        let m = n - 1;
        let hb: Vec<f64> = (0..m).map(|i| bs[i + 1] - bs[i]).collect();
        let s: Vec<f64> = (0..m).map(|i| (hs[i + 1] - hs[i]) / hb[i]).collect();
        let mut d = vec![0.0; n];
        if m == 1 {
            d[0] = s[0];
            d[1] = s[0];
        } else {
            for i in 1..m {
                let p = (s[i - 1] * hb[i] + s[i] * hb[i - 1]) / (hb[i - 1] + hb[i]);
                d[i] = p.min(2.0 * s[i - 1]).min(2.0 * s[i]);
            }
            // One-sided parabolic end slopes, kept in (0, 2s] (a zero slope at B = 0 would
            // mean an infinite initial permeability).
            let p0 = s[0] * (1.0 + hb[0] / (hb[0] + hb[1])) - s[1] * hb[0] / (hb[0] + hb[1]);
            d[0] = p0.clamp(0.5 * s[0], 2.0 * s[0]);
            let (a, c) = (hb[m - 1], hb[m - 2]);
            let pn = s[m - 1] * (1.0 + a / (a + c)) - s[m - 2] * a / (a + c);
            d[m] = pn.clamp(0.5 * s[m - 1], 2.0 * s[m - 1]);
        }
        // Make the curve C¹ at the last point when the μ0-slope continuation allows it
        // without losing monotonicity of the last cubic (Fritsch–Carlson: α² + β² ≤ 9).
        let (alpha, beta) = (d[m - 1] / s[m - 1], 1.0 / (MU0 * s[m - 1]));
        let c1_end = m >= 2 && alpha * alpha + beta * beta <= 9.0;
        if c1_end {
            d[m] = 1.0 / MU0;
        }
        let mut w = vec![0.0; n];
        for i in 0..m {
            w[i + 1] =
                w[i] + hb[i] * (0.5 * (hs[i] + hs[i + 1]) + hb[i] * (d[i] - d[i + 1]) / 12.0);
        }
        Ok(BhCurve {
            b: bs,
            h: hs,
            d,
            w,
            c1_end,
        })
    }

    /// Parse a CSV table: lines starting with `#` and blank lines are skipped; an optional
    /// header line (non-numeric) may name the columns — a header whose first column starts
    /// with `B` means the order is `B, H`, otherwise `H, B` (as in `steel_bh.csv`).
    pub fn from_csv_str(text: &str) -> Result<BhCurve, BhError> {
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        let mut b_first = false;
        let mut seen_header = false;
        for (ln, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line
                .split([',', ';', '\t'])
                .map(|f| f.trim())
                .filter(|f| !f.is_empty())
                .collect();
            let parsed: Option<Vec<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
            match parsed {
                Some(_) if rows.len() == MAX_BH_ROWS => {
                    return Err(BhError::TooLong {
                        points: MAX_BH_ROWS + 1,
                    });
                }
                Some(v) if v.len() == 2 => {
                    let (h, b) = if b_first { (v[1], v[0]) } else { (v[0], v[1]) };
                    rows.push((h, b));
                    lines.push(ln + 1);
                }
                Some(v) => {
                    return Err(BhError::Parse {
                        line: ln + 1,
                        reason: format!("expected 2 columns (H, B), found {}", v.len()),
                    });
                }
                None if !seen_header && rows.is_empty() => {
                    seen_header = true;
                    b_first = fields
                        .first()
                        .is_some_and(|f| f.trim_start_matches('"').starts_with(['B', 'b']));
                }
                None => {
                    return Err(BhError::Parse {
                        line: ln + 1,
                        reason: format!("cannot parse '{line}' as two numbers"),
                    });
                }
            }
        }
        if rows.is_empty() {
            return Err(BhError::TooShort { points: 0 });
        }
        Self::from_points_lines(&rows, &lines)
    }

    /// Knots `(H, B)` including the origin.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.h.iter().copied().zip(self.b.iter().copied())
    }

    /// Whether `dH/dB` is continuous at the last tabulated point (the last cubic ends with
    /// slope `1/μ0`; false if that would break monotonicity, then only C⁰ there).
    pub fn is_c1_at_end(&self) -> bool {
        self.c1_end
    }

    /// Largest tabulated B (T); above it the curve has slope μ0.
    pub fn b_max(&self) -> f64 {
        self.b[self.b.len() - 1]
    }

    /// Initial relative permeability `1/(μ0 dH/dB(0))`.
    pub fn mu_r_initial(&self) -> f64 {
        1.0 / (MU0 * self.d[0])
    }

    #[inline]
    fn segment(&self, b: f64) -> usize {
        // Index i with b[i] ≤ b < b[i+1]; b < b_max guaranteed by the caller.
        let k = self.b.partition_point(|&x| x <= b);
        k.saturating_sub(1).min(self.b.len() - 2)
    }

    /// `(H, dH/dB)` at `|B|` (A/m, A/(m·T)); H has the sign of `b`.
    #[inline]
    pub fn h_and_dh(&self, b: f64) -> (f64, f64) {
        let x = b.abs();
        let n = self.b.len();
        let (h, dh) = if x >= self.b[n - 1] {
            (self.h[n - 1] + (x - self.b[n - 1]) / MU0, 1.0 / MU0)
        } else {
            let i = self.segment(x);
            let hb = self.b[i + 1] - self.b[i];
            let t = (x - self.b[i]) / hb;
            let t2 = t * t;
            let t3 = t2 * t;
            let (h0, h1) = (self.h[i], self.h[i + 1]);
            let (m0, m1) = (hb * self.d[i], hb * self.d[i + 1]);
            let h = (2.0 * t3 - 3.0 * t2 + 1.0) * h0
                + (t3 - 2.0 * t2 + t) * m0
                + (3.0 * t2 - 2.0 * t3) * h1
                + (t3 - t2) * m1;
            let dh = ((6.0 * t2 - 6.0 * t) * (h0 - h1)
                + (3.0 * t2 - 4.0 * t + 1.0) * m0
                + (3.0 * t2 - 2.0 * t) * m1)
                / hb;
            (h, dh)
        };
        (if b < 0.0 { -h } else { h }, dh)
    }

    /// H (A/m) at flux density `b` (T).
    pub fn h(&self, b: f64) -> f64 {
        self.h_and_dh(b).0
    }

    /// Secant reluctivity `ν = H/B` (m/H) and differential reluctivity `dH/dB` at `|B|` —
    /// the two eigenvalues of the consistent tangent (see the module docs).
    #[inline]
    pub fn nu_and_dh(&self, b_abs: f64) -> (f64, f64) {
        // Below 1e-9 of the first knot, H/B is the initial slope to ~1e-9 relative.
        if b_abs <= 1e-9 * self.b[1] {
            return (self.d[0], self.d[0]);
        }
        let (h, dh) = self.h_and_dh(b_abs);
        (h / b_abs, dh)
    }

    /// Reluctivity `ν(B²)` (m/H) as a function of `b2 = |B|²` (T²).
    pub fn nu(&self, b2: f64) -> f64 {
        self.nu_and_dh(b2.max(0.0).sqrt()).0
    }

    /// `dν/d(B²)` (m/(H·T²)) = `(dH/dB − ν)/(2B²)`; `0` at B = 0 (the one-sided limit may be
    /// unbounded there; solvers should use [`nu_and_dh`](Self::nu_and_dh)).
    pub fn dnu_db2(&self, b2: f64) -> f64 {
        let b = b2.max(0.0).sqrt();
        if b <= 1e-9 * self.b[1] {
            return 0.0;
        }
        let (nu, dh) = self.nu_and_dh(b);
        (dh - nu) / (2.0 * b2)
    }

    /// Stored energy density `w(B) = ∫_0^|B| H dB` (J/m³), exact for the cubic pieces.
    pub fn energy_density(&self, b: f64) -> f64 {
        let x = b.abs();
        let n = self.b.len();
        if x >= self.b[n - 1] {
            let db = x - self.b[n - 1];
            return self.w[n - 1] + self.h[n - 1] * db + 0.5 * db * db / MU0;
        }
        let i = self.segment(x);
        let hb = self.b[i + 1] - self.b[i];
        let t = (x - self.b[i]) / hb;
        let (t2, t3, t4) = (t * t, t * t * t, t * t * t * t);
        let (h0, h1) = (self.h[i], self.h[i + 1]);
        let (m0, m1) = (hb * self.d[i], hb * self.d[i + 1]);
        self.w[i]
            + hb * ((0.5 * t4 - t3 + t) * h0
                + (0.25 * t4 - 2.0 * t3 / 3.0 + 0.5 * t2) * m0
                + (t3 - 0.5 * t4) * h1
                + (0.25 * t4 - t3 / 3.0) * m1)
    }

    /// Co-energy density `w'(B) = ∫_0^H B dH = B·H − w(B)` (J/m³).
    pub fn coenergy_density(&self, b: f64) -> f64 {
        let x = b.abs();
        x * self.h(x) - self.energy_density(x)
    }

    /// Inverse `B(H)` (T) at `h` (A/m), by safeguarded Newton on the monotone curve.
    pub fn b_of_h(&self, h: f64) -> f64 {
        let y = h.abs();
        let n = self.b.len();
        let b = if y >= self.h[n - 1] {
            self.b[n - 1] + MU0 * (y - self.h[n - 1])
        } else {
            let k = self
                .h
                .partition_point(|&x| x <= y)
                .saturating_sub(1)
                .min(n - 2);
            let (mut lo, mut hi) = (self.b[k], self.b[k + 1]);
            let mut x = lo + (hi - lo) * (y - self.h[k]) / (self.h[k + 1] - self.h[k]);
            for _ in 0..100 {
                let (hx, dh) = self.h_and_dh(x);
                let f = hx - y;
                if f > 0.0 {
                    hi = x;
                } else {
                    lo = x;
                }
                let mut xn = x - f / dh;
                if !(xn > lo && xn < hi) {
                    xn = 0.5 * (lo + hi);
                }
                if (xn - x).abs() <= 1e-15 * xn.abs().max(1e-300) {
                    x = xn;
                    break;
                }
                x = xn;
            }
            x
        };
        if h < 0.0 { -b } else { b }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_two_point_table_is_exact() {
        let c = BhCurve::from_points(&[(0.0, 0.0), (1000.0, 1.0)]).unwrap();
        assert!((c.h(0.5) - 500.0).abs() < 1e-12);
        assert!((c.energy_density(1.0) - 500.0).abs() < 1e-9);
        let (nu, dh) = c.nu_and_dh(0.3);
        assert!((nu - 1000.0).abs() < 1e-9 && (dh - 1000.0).abs() < 1e-9);
        assert!((c.b_of_h(250.0) - 0.25).abs() < 1e-14);
    }
}
