//! Symmetric triangle quadrature rules (Dunavant 1985, "High degree efficient symmetrical
//! Gaussian quadrature rules for the triangle", IJNME 21), in barycentric coordinates with
//! weights normalised to sum 1 (multiply by the triangle area).
//!
//! Available exact degrees: 1, 2, 4, 5, 8 (1, 3, 6, 7, 16 points); [`TriangleRule::of_degree`]
//! picks the smallest rule of at least the requested degree. All weights are positive and all
//! points interior, so the rules are safe for integrands that are singular on the boundary
//! (the axisymmetric `A/r` terms).

/// A triangle quadrature rule: barycentric points `(λ0, λ1, λ2)` and weights summing to 1.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleRule {
    /// Polynomial degree integrated exactly.
    pub degree: u32,
    /// Barycentric coordinates of the points.
    pub points: Vec<[f64; 3]>,
    /// Weights (sum 1).
    pub weights: Vec<f64>,
}

/// Orbit of size 1, 3 or 6 for a symmetric rule.
fn push_orbit(points: &mut Vec<[f64; 3]>, weights: &mut Vec<f64>, a: f64, b: f64, w: f64) {
    let c = 1.0 - a - b;
    let cand = [
        [a, b, c],
        [b, c, a],
        [c, a, b],
        [b, a, c],
        [a, c, b],
        [c, b, a],
    ];
    let mut kept: Vec<[f64; 3]> = Vec::new();
    for p in cand {
        if !kept
            .iter()
            .any(|q| q.iter().zip(p.iter()).all(|(x, y)| (x - y).abs() < 1e-14))
        {
            kept.push(p);
        }
    }
    for p in kept {
        points.push(p);
        weights.push(w);
    }
}

impl TriangleRule {
    /// The smallest available rule exact for polynomials of degree `degree` (degrees above 8
    /// get the degree-8 rule).
    pub fn of_degree(degree: u32) -> TriangleRule {
        let mut p = Vec::new();
        let mut w = Vec::new();
        let d = match degree {
            0 | 1 => {
                push_orbit(&mut p, &mut w, 1.0 / 3.0, 1.0 / 3.0, 1.0);
                1
            }
            2 => {
                push_orbit(&mut p, &mut w, 2.0 / 3.0, 1.0 / 6.0, 1.0 / 3.0);
                2
            }
            3 | 4 => {
                push_orbit(
                    &mut p,
                    &mut w,
                    0.108_103_018_168_070,
                    0.445_948_490_915_965,
                    0.223_381_589_678_011,
                );
                push_orbit(
                    &mut p,
                    &mut w,
                    0.816_847_572_980_459,
                    0.091_576_213_509_771,
                    0.109_951_743_655_322,
                );
                4
            }
            5 => {
                push_orbit(&mut p, &mut w, 1.0 / 3.0, 1.0 / 3.0, 0.225);
                push_orbit(
                    &mut p,
                    &mut w,
                    0.059_715_871_789_770,
                    0.470_142_064_105_115,
                    0.132_394_152_788_506,
                );
                push_orbit(
                    &mut p,
                    &mut w,
                    0.797_426_985_353_087,
                    0.101_286_507_323_456,
                    0.125_939_180_544_827,
                );
                5
            }
            _ => {
                push_orbit(&mut p, &mut w, 1.0 / 3.0, 1.0 / 3.0, 0.144_315_607_677_787);
                push_orbit(
                    &mut p,
                    &mut w,
                    0.081_414_823_414_554,
                    0.459_292_588_292_723,
                    0.095_091_634_267_285,
                );
                push_orbit(
                    &mut p,
                    &mut w,
                    0.658_861_384_496_480,
                    0.170_569_307_751_760,
                    0.103_217_370_534_718,
                );
                push_orbit(
                    &mut p,
                    &mut w,
                    0.898_905_543_365_938,
                    0.050_547_228_317_031,
                    0.032_458_497_623_198,
                );
                push_orbit(
                    &mut p,
                    &mut w,
                    0.008_394_777_409_958,
                    0.263_112_829_634_638,
                    0.027_230_314_174_435,
                );
                8
            }
        };
        // Normalise the (15-digit) tabulated weights to sum exactly 1.
        let s: f64 = w.iter().sum();
        for wi in &mut w {
            *wi /= s;
        }
        TriangleRule {
            degree: d,
            points: p,
            weights: w,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the rule has no points (never true for the built-in rules).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fact(n: u32) -> f64 {
        (1..=n).map(|k| k as f64).product()
    }

    #[test]
    fn rules_are_exact_to_their_degree() {
        for deg in [1, 2, 4, 5, 8] {
            let r = TriangleRule::of_degree(deg);
            assert_eq!(r.degree, deg);
            for a in 0..=deg {
                for b in 0..=(deg - a) {
                    let c = deg - a - b;
                    // ∫ λ0^a λ1^b λ2^c dA / area = 2 a! b! c! / (a+b+c+2)!
                    let exact = 2.0 * fact(a) * fact(b) * fact(c) / fact(a + b + c + 2);
                    let q: f64 = r
                        .points
                        .iter()
                        .zip(&r.weights)
                        .map(|(p, w)| {
                            w * p[0].powi(a as i32) * p[1].powi(b as i32) * p[2].powi(c as i32)
                        })
                        .sum();
                    assert!(
                        (q - exact).abs() <= 2e-14 * exact.max(1e-3),
                        "degree {deg} rule on λ^({a},{b},{c}): {q} vs {exact}"
                    );
                }
            }
            for p in &r.points {
                assert!(p.iter().all(|&l| l > 0.0) && (p.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            }
        }
        assert_eq!(TriangleRule::of_degree(8).len(), 16);
        assert_eq!(TriangleRule::of_degree(5).len(), 7);
    }
}
