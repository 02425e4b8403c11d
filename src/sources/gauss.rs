//! Gauss–Legendre rules on [−1, 1], computed once (Newton on the Legendre recurrence) and
//! stored exactly mirror-symmetric (`x[n−1−i] = −x[i]`, equal weights).

use std::sync::LazyLock;

/// Largest rule kept in the table.
pub const MAX_NODES: usize = 32;

/// One Gauss–Legendre rule.
#[derive(Clone, Debug)]
pub struct GaussRule {
    /// Nodes in (−1, 1), ascending.
    pub x: Vec<f64>,
    /// Weights (sum 2).
    pub w: Vec<f64>,
}

/// `(P_n(z), P_n'(z))` for `n ≥ 1`, `|z| < 1`: the three-term recurrence and
/// `P_n' = n (z P_n − P_{n−1})/(z² − 1)`.
fn legendre(n: usize, z: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, z);
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let dp = if n > 1 {
        n as f64 * (z * p1 - p0) / (z * z - 1.0)
    } else {
        1.0
    };
    (p1, dp)
}

/// Gauss–Legendre rule with `n ≥ 1` nodes (Newton iteration on `P_n`).
pub fn gauss_legendre(n: usize) -> GaussRule {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        // i-th largest root
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (pn, dp) = legendre(n, z);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        // derivative at the converged root
        let (_, dp) = legendre(n, z);
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        if 2 * i + 1 == n {
            x[i] = 0.0;
            w[i] = wi;
        } else {
            x[n - 1 - i] = z.abs();
            x[i] = -z.abs();
            w[i] = wi;
            w[n - 1 - i] = wi;
        }
    }
    GaussRule { x, w }
}

static RULES: LazyLock<Vec<GaussRule>> = LazyLock::new(|| {
    (0..=MAX_NODES)
        .map(|n| {
            if n == 0 {
                GaussRule {
                    x: vec![],
                    w: vec![],
                }
            } else {
                gauss_legendre(n)
            }
        })
        .collect()
});

/// The stored rule with `n` nodes, `1 ≤ n ≤ MAX_NODES`.
#[inline]
pub fn rule(n: usize) -> &'static GaussRule {
    &RULES[n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_integrate_polynomials_exactly() {
        for n in 1..=MAX_NODES {
            let r = rule(n);
            assert!((r.w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
            for deg in 0..(2 * n) {
                let s: f64 =
                    r.x.iter()
                        .zip(&r.w)
                        .map(|(x, w)| w * x.powi(deg as i32))
                        .sum();
                let exact = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!((s - exact).abs() < 1e-14, "n={n} deg={deg}: {s} vs {exact}");
            }
            for i in 0..n {
                assert_eq!(r.x[i], -r.x[n - 1 - i]);
            }
        }
    }
}
