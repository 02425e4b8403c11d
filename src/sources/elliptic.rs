//! Complete elliptic integrals for the axisymmetric kernels.
//!
//! * [`cel`]: Bulirsch's generalized complete elliptic integral (R. Bulirsch, Numer. Math. 13
//!   (1969) 305; the form and algorithm used by Derby & Olbert, Am. J. Phys. 78 (2010) 229).
//! * [`cel_bdh`], [`cel_ke`]: the positive integrals `B = ∫cos²/Δ`, `D = ∫sin²/Δ`, `H₃`,
//!   hence `K = B + D`, `E = B + kc²D`, from a single shared Bulirsch/AGM iteration.
//! * `bulirsch`: the one implementation of the iteration behind all of them, run on `N`
//!   lanes side by side; the functions above are its one-lane case and the thick solenoid
//!   (`super::thick_solenoid`) runs all ends of a Gauss–Legendre interval through it at once.
//! * [`loop_integrals`]: the positive-integrand combinations
//!   `J_n = ∫ Δ^{-n}` and `H_n = ∫ sin²θ cos²θ Δ^{-n}` (`Δ² = 1 − m sin²θ`, θ ∈ [0, π/2])
//!   that the loop and sheet formulas are written in, all from one Bulirsch iteration in a
//!   cancellation-free form (the textbook `K`/`E` combinations lose ~`1/m²` at small m).
//!
//! All functions are dimensionless. `kc = √(1 − m)` is the complementary modulus; callers
//! pass `kc²` computed from geometry (never as `1 − m`), which keeps full relative accuracy
//! near `kc → 0` (close to a wire) and `m → 0` (far away, near the axis).
//!
//! Work bound. Every Bulirsch/AGM iteration stops after at most `MAX_AGM_STEPS` (40) steps. A
//! finite `kc > 0` converges in far fewer (the AGM doubles the number of correct digits per
//! step: `kc = 1e-300` needs about 12); an argument that cannot converge — `kc` NaN or
//! infinite (a field point or geometry so large that `kc² = d²/g²` overflowed), or `kc = 0`
//! (on the wire, divergent) — makes the function return NaN promptly instead of looping.

use std::f64::consts::FRAC_PI_2;

/// Relative AGM agreement after which one final Bulirsch step is taken (quadratic
/// convergence: the error after that step is below 1e-16).
const ERRTOL: f64 = 1e-8;

/// Most Bulirsch/AGM steps of one evaluation (see the module docs: about 12 suffice for any
/// representable `kc > 0`); reaching it means the argument was NaN, infinite or zero.
const MAX_AGM_STEPS: usize = 40;

/// Bulirsch's generalized complete elliptic integral
/// `cel(kc, p, a, b) = ∫₀^{π/2} (a cos²φ + b sin²φ) / ((cos²φ + p sin²φ) √(cos²φ + kc² sin²φ)) dφ`.
///
/// `K(k) = cel(kc, 1, 1, 1)`, `E(k) = cel(kc, 1, 1, kc²)`. Valid for `kc ≠ 0` and any real
/// `p ≠ 0` (Cauchy principal value for `p < 0`); `kc = 0` diverges (log) and returns ∞ or NaN.
/// The one-lane case of the crate's one Bulirsch iteration (`bulirsch`).
pub fn cel(kc: f64, p: f64, a: f64, b: f64) -> f64 {
    let start = if p > 0.0 {
        CelStart::sqrt_p(p.sqrt(), a, b)
    } else {
        // Bulirsch's transformation of p ≤ 0 to a positive parameter
        let f = kc * kc;
        let q = (1.0 - f) * (b - a * p);
        let g = 1.0 - p;
        let f = f - p;
        let pp = (f / g).sqrt();
        let cc = (a - b) / g;
        CelStart {
            pp,
            cc,
            ss: -q / (g * g * pp) + cc * pp,
        }
    };
    bulirsch(&[kc.abs()], Some(&[start])).map_or(f64::NAN, |o| o.general[0])
}

/// Bulirsch's state `(pp, cc, ss)` of one integral `cel(kc, p, a, b)` before the first step.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CelStart {
    pp: f64,
    cc: f64,
    ss: f64,
}

impl CelStart {
    /// Start of `cel(kc, p, a, b)` for `p > 0` given as `sqrt_p = √p`.
    #[inline(always)]
    pub(crate) fn sqrt_p(sqrt_p: f64, a: f64, b: f64) -> CelStart {
        CelStart {
            pp: sqrt_p,
            cc: a,
            ss: b / sqrt_p,
        }
    }
}

/// Results of [`bulirsch`], one entry per lane.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bulirsch<const N: usize> {
    /// `B = ∫cos²/Δ = cel(kc, 1, 1, 0)`.
    pub b: [f64; N],
    /// `D = ∫sin²/Δ = cel(kc, 1, 0, 1)`.
    pub d: [f64; N],
    /// `H₃ = ∫sin²cos²/Δ³ = cel(kc, 1, −1, 1)/m`.
    pub h3: [f64; N],
    /// `cel(kc, p, a, b)` of the lane's [`CelStart`] (0 without one).
    pub general: [f64; N],
}

/// The one Bulirsch iteration (see [`cel`]) of this crate, run on `N` lanes side by side.
///
/// Lane `i` has the complementary modulus `kc[i] ≥ 0` and evaluates the three `p = 1`
/// integrals `B`, `D`, `H₃` (sharing their `pp` and the AGM) and, if `general` is given,
/// `cel(kc[i], p, a, b)` from `general[i]`. `H₃` is run as the pair `(a, b) = (−1, 1)/m`
/// whose start value after the first step, `2(1−kc)/m = 2/(1+kc)`, is exact; after it every
/// update adds positive terms, so there is no cancellation for any m (the classic
/// `((2−m)K − 2E)/m²` loses ~`1/m²`). Outputs the caller does not read are optimised away
/// after inlining (the scalar [`cel`] runs no `B`, `D`, `H₃`).
///
/// Structure of arrays: the lanes are independent dependency chains that the CPU overlaps
/// and the compiler vectorises. All lanes step until every lane has converged (a lane that
/// converged early takes extra steps, which only tightens it). `None` if a lane has not
/// converged after [`MAX_AGM_STEPS`] (its `kc` NaN, infinite or 0: module docs).
#[inline(always)]
pub(crate) fn bulirsch<const N: usize>(
    kc: &[f64; N],
    general: Option<&[CelStart; N]>,
) -> Option<Bulirsch<N>> {
    let mut k = *kc;
    let mut kk = *kc;
    let mut g = [1.0; N];
    let mut em = [0.0; N];
    let mut pp1 = [0.0; N];
    // (cc, ss) of B, D, H₃ after the first step: (1, 2kc), (1, 2), (0, 2/(1+kc))
    let mut cc = [[1.0; N], [1.0; N], [0.0; N]];
    let mut ss = [[0.0; N]; 3];
    let (mut ppg, mut ccg, mut ssg) = ([1.0; N], [0.0; N], [0.0; N]);
    for i in 0..N {
        em[i] = 1.0 + k[i];
        pp1[i] = 1.0 + k[i];
        ss[0][i] = 2.0 * k[i];
        ss[1][i] = 2.0;
        ss[2][i] = 2.0 / (1.0 + k[i]);
        if let Some(st) = general {
            // Bulirsch's first step, with kk = kc
            let CelStart { pp, cc, ss } = st[i];
            let gi = k[i] / pp;
            ccg[i] = cc + ss / pp;
            ssg[i] = 2.0 * (ss + cc * gi);
            ppg[i] = pp + gi;
        }
    }
    for step in 0.. {
        if step == MAX_AGM_STEPS {
            return None; // no convergence (module docs)
        }
        // One more step after the AGM has met ERRTOL: the result's error is first order in
        // |g − k|, and the quadratic convergence makes that last step land below 1e-16.
        let mut done = true;
        for i in 0..N {
            done &= (g[i] - k[i]).abs() <= g[i] * ERRTOL;
        }
        for i in 0..N {
            let kn = 2.0 * kk[i].sqrt();
            let kkn = kn * em[i];
            let inv = 1.0 / pp1[i];
            let gg = kkn * inv;
            for q in 0..3 {
                let f = cc[q][i];
                cc[q][i] += ss[q][i] * inv;
                ss[q][i] = 2.0 * (ss[q][i] + f * gg);
            }
            pp1[i] += gg;
            if general.is_some() {
                let inv = 1.0 / ppg[i];
                let f = ccg[i];
                ccg[i] += ssg[i] * inv;
                let g2 = kkn * inv;
                ssg[i] = 2.0 * (ssg[i] + f * g2);
                ppg[i] += g2;
            }
            g[i] = em[i];
            em[i] += kn;
            k[i] = kn;
            kk[i] = kkn;
        }
        if done {
            break;
        }
    }
    let mut out = Bulirsch {
        b: [0.0; N],
        d: [0.0; N],
        h3: [0.0; N],
        general: [0.0; N],
    };
    for i in 0..N {
        let e = em[i];
        let d1 = FRAC_PI_2 / (e * (e + pp1[i]));
        out.b[i] = (ss[0][i] + cc[0][i] * e) * d1;
        out.d[i] = (ss[1][i] + cc[1][i] * e) * d1;
        out.h3[i] = (ss[2][i] + cc[2][i] * e) * d1;
        if general.is_some() {
            out.general[i] = FRAC_PI_2 * (ssg[i] + ccg[i] * e) / (e * (e + ppg[i]));
        }
    }
    Some(out)
}

/// `(B, D, H₃)` (see [`loop_integrals`]) for complementary modulus `kc > 0`, from one
/// shared Bulirsch iteration.
#[inline]
pub fn cel_bdh(kc: f64) -> (f64, f64, f64) {
    match bulirsch(&[kc], None) {
        Some(o) => (o.b[0], o.d[0], o.h3[0]),
        None => (f64::NAN, f64::NAN, f64::NAN),
    }
}

/// Complete elliptic integrals `(K(k), E(k))` from `kc = √(1−k²)` and `kc2 = kc²`:
/// `K = B + D`, `E = B + kc² D` (sums of positive terms).
#[inline]
pub fn cel_ke(kc: f64, kc2: f64) -> (f64, f64) {
    let (b, d, _) = cel_bdh(kc);
    (b + d, b + kc2 * d)
}

/// The positive-integrand elliptic combinations used by the loop and sheet kernels
/// (θ ∈ [0, π/2], `Δ² = 1 − m sin²θ`, `m = k²`, `kc² = 1 − m`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopIntegrals {
    /// `K(k) = ∫Δ⁻¹`.
    pub j1: f64,
    /// `E(k) = ∫Δ`.
    pub e: f64,
    /// `∫Δ⁻³ = E/kc²`.
    pub j3: f64,
    /// `∫Δ⁻⁵ = (2(2−m)E − kc²K)/(3kc⁴)`.
    pub j5: f64,
    /// `H₃ = ∫sin²θ cos²θ Δ⁻³`.
    pub h3: f64,
    /// `H₅ = ∫sin²θ cos²θ Δ⁻⁵ = (D − H₃)/(3kc²)`.
    pub h5: f64,
    /// `H₇ = ∫sin²θ cos²θ Δ⁻⁷ = (D(1 + 2kc²) + B − H₃)/(15 kc⁴)`.
    pub h7: f64,
    /// `D = ∫sin²θ Δ⁻¹ = ∫cos²θ Δ⁻³`.
    pub d: f64,
    /// `C₅ = ∫cos²θ Δ⁻⁵ = (E + kc²D)/(3kc²)`.
    pub c5: f64,
}

/// [`LoopIntegrals`] from `B = ∫cos²/Δ`, `D = ∫sin²/Δ`, `H₃` and `kc2`, `m`.
///
/// Derivation: `K = B + D`, `E = B + kc²D`; integration by parts of `d/dθ(sinθ cosθ Δ^{−n})`
/// gives `n m H_{n+2} = ∫(sin² − cos²)Δ^{−n}`; with `∫sin²/Δ³ = B/kc²`, `∫cos²/Δ³ = D`,
/// `∫sin²/Δ⁵ = (2E − kc²D)/(3kc⁴)`, `∫cos²/Δ⁵ = (E + kc²D)/(3kc²)` and `B − kc²D = m(D − H₃)`
/// the differences reduce to the cancellation-free forms above. Also
/// `J_n − n m H_{n+2} = 2 ∫cos²θ Δ^{−n}` (so `J₃ − 3mH₅ = 2D`, `J₅ − 5mH₇ = 2C₅`), which the
/// kernels use near a wire where `J_n` and `m H_{n+2}` are both `O(kc^{1−n})`.
#[inline]
pub fn loop_integrals(m: f64, kc2: f64, b: f64, d: f64, h3: f64) -> LoopIntegrals {
    let j1 = b + d;
    let e = b + kc2 * d;
    let ik2 = 1.0 / kc2;
    let j3 = e * ik2;
    let j5 = (2.0 * (2.0 - m) * e - kc2 * j1) * (ik2 * ik2 / 3.0);
    let h5 = (d - h3) * (ik2 / 3.0);
    let h7 = (d * (1.0 + 2.0 * kc2) + b - h3) * (ik2 * ik2 / 15.0);
    let c5 = (e + kc2 * d) * (ik2 / 3.0);
    LoopIntegrals {
        j1,
        e,
        j3,
        j5,
        h3,
        h5,
        h7,
        d,
        c5,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Composite Simpson rule with many panels (independent reference; the integrands
    /// below are smooth for kc ≥ 0.05).
    fn quad(f: impl Fn(f64) -> f64) -> f64 {
        let n = 40000;
        let h = FRAC_PI_2 / n as f64;
        // Kahan-compensated sum (plain summation loses terms below ulp of the running sum).
        let (mut s, mut comp) = (f(0.0) + f(FRAC_PI_2), 0.0);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            let y = w * f(i as f64 * h) - comp;
            let t = s + y;
            comp = (t - s) - y;
            s = t;
        }
        s * h / 3.0
    }

    /// Power series `H_n(m) = Σ c_j m^j`, `c_0 = π/16`,
    /// `c_{j+1}/c_j = (n/2 + j)(2j+3)/((j+1)(2j+6))` (binomial series of Δ^{−n} and Wallis).
    fn h_series(n: u32, m: f64) -> f64 {
        let (mut t, mut s) = (PI / 16.0, 0.0);
        for j in 0..400 {
            s += t;
            let jf = j as f64;
            t *= m * (n as f64 / 2.0 + jf) * (2.0 * jf + 3.0) / ((jf + 1.0) * (2.0 * jf + 6.0));
            if t < 1e-20 * s {
                break;
            }
        }
        s
    }

    #[test]
    fn cel_matches_quadrature() {
        for &(kc, p, a, b) in &[
            (0.3, 1.0, 1.0, 1.0),
            (0.3, 1.0, 1.0, 0.09),
            (0.9, 0.25, 1.0, 0.5),
            (0.5, 0.01, 1.0, -0.1),
            (0.99, 0.81, 1.0, 0.9),
            (0.2, 2.0, -1.0, 3.0),
        ] {
            let r = quad(|t: f64| {
                let (s, c) = t.sin_cos();
                (a * c * c + b * s * s) / ((c * c + p * s * s) * (c * c + kc * kc * s * s).sqrt())
            });
            let v = cel(kc, p, a, b);
            assert!(
                (v - r).abs() < 1e-12 * r.abs().max(1.0),
                "{kc} {p} {a} {b}: {v} vs {r}"
            );
            if p > 0.0 {
                let (k, e) = cel_ke(kc, kc * kc);
                assert!((k - cel(kc, 1.0, 1.0, 1.0)).abs() < 1e-15 * k);
                assert!((e - cel(kc, 1.0, 1.0, kc * kc)).abs() < 1e-15 * e);
            }
        }
    }

    #[test]
    fn arguments_that_cannot_converge_give_nan_promptly() {
        for kc in [f64::NAN, f64::INFINITY, 0.0] {
            assert!(cel(kc, 1.0, 1.0, 1.0).is_nan(), "{kc}");
            let (b, d, h3) = cel_bdh(kc);
            assert!(b.is_nan() && d.is_nan() && h3.is_nan(), "{kc}");
        }
        // the smallest normal kc still converges within the bound
        let (k, _) = cel_ke(f64::MIN_POSITIVE, 0.0);
        assert!(k.is_finite() && k > 700.0, "{k}");
    }

    #[test]
    fn known_values_of_k_and_e() {
        let kc = std::f64::consts::FRAC_1_SQRT_2;
        let (k, e) = cel_ke(kc, 0.5);
        let k_ref = 1.854_074_677_301_371_9; // Γ(1/4)²/(4√π)
        assert!((k - k_ref).abs() < 2e-16 * k_ref);
        // Legendre's relation at k = kc = 1/√2: 2EK − K² = π/2.
        assert!((2.0 * e * k - k * k - FRAC_PI_2).abs() < 1e-15);
        let (k0, e0) = cel_ke(1.0, 1.0);
        assert!((k0 - FRAC_PI_2).abs() < 1e-16 && (e0 - FRAC_PI_2).abs() < 1e-16);
    }

    #[test]
    fn h_and_j_integrals_match_series_and_quadrature() {
        let mut worst: f64 = 0.0;
        for &m in &[
            0.0, 1e-12, 1e-6, 0.01, 0.1, 0.2, 0.25, 0.3, 0.45, 0.6, 0.8, 0.9, 0.99,
        ] {
            let kc2: f64 = 1.0 - m;
            let kc = kc2.sqrt();
            let (b, d, h3) = cel_bdh(kc);
            let li = loop_integrals(m, kc2, b, d, h3);
            for (n, v) in [(3, li.h3), (5, li.h5), (7, li.h7)] {
                let r = if m < 0.5 {
                    h_series(n, m)
                } else {
                    quad(|t: f64| {
                        let (s, c) = t.sin_cos();
                        s * s * c * c * (1.0 - m * s * s).powf(-(n as f64) / 2.0)
                    })
                };
                worst = worst.max((v - r).abs() / r);
                assert!((v - r).abs() < 1e-14 * r, "m={m} H{n}: {v} vs {r}");
            }
            for (n, v) in [(1, li.j1), (3, li.j3), (5, li.j5), (-1, li.e)] {
                let r = quad(|t: f64| (1.0 - m * t.sin().powi(2)).powf(-(n as f64) / 2.0));
                assert!((v - r).abs() < 1e-13 * r, "m={m} J{n}: {v} vs {r}");
            }
        }
        eprintln!("max rel error of H_n: {worst:.2e}");
    }
}
