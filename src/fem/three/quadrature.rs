//! Symmetric tetrahedron quadrature rules with positive weights and interior points, in
//! barycentric coordinates with weights normalised to sum 1 (multiply by the volume).
//!
//! Degree 1: centroid. Degree 2: the 4-point rule (Keast 1986, "Moderate-degree tetrahedral
//! quadrature formulas", CMAME 55). Degree 5: the 14-point rule (Walkington 2000,
//! "Quadrature on simplices of arbitrary dimension"; also Keast's rule 6). Degrees 3–5 get
//! the 14-point rule (the usual 5- and 11-point rules have negative weights).

/// A tetrahedron quadrature rule: barycentric points and weights summing to 1.
#[derive(Clone, Debug, PartialEq)]
pub struct TetRule {
    /// Polynomial degree integrated exactly.
    pub degree: u32,
    /// Barycentric coordinates of the points.
    pub points: Vec<[f64; 4]>,
    /// Weights (sum 1).
    pub weights: Vec<f64>,
}

fn orbit4(a: f64, w: f64, pts: &mut Vec<[f64; 4]>, wts: &mut Vec<f64>) {
    let b = 1.0 - 3.0 * a;
    for k in 0..4 {
        let mut p = [a; 4];
        p[k] = b;
        pts.push(p);
        wts.push(w);
    }
}

fn orbit6(a: f64, w: f64, pts: &mut Vec<[f64; 4]>, wts: &mut Vec<f64>) {
    let b = 0.5 - a;
    for [i, j] in [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]] {
        let mut p = [b; 4];
        p[i] = a;
        p[j] = a;
        pts.push(p);
        wts.push(w);
    }
}

impl TetRule {
    /// The smallest available rule exact for polynomials of degree `degree` (above 5: the
    /// degree-5 rule).
    pub fn of_degree(degree: u32) -> TetRule {
        let (mut points, mut weights) = (Vec::new(), Vec::new());
        let d = match degree {
            0 | 1 => {
                points.push([0.25; 4]);
                weights.push(1.0);
                1
            }
            2 => {
                orbit4(0.138_196_601_125_010_5, 0.25, &mut points, &mut weights);
                2
            }
            _ => {
                orbit4(
                    0.092_735_250_310_891_2,
                    0.073_493_043_116_361_9,
                    &mut points,
                    &mut weights,
                );
                orbit4(
                    0.310_885_919_263_300_6,
                    0.112_687_925_718_015_8,
                    &mut points,
                    &mut weights,
                );
                orbit6(
                    0.045_503_704_125_649_6,
                    0.042_546_020_777_081_4,
                    &mut points,
                    &mut weights,
                );
                5
            }
        };
        TetRule {
            degree: d,
            points,
            weights,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fact(n: u32) -> f64 {
        (1..=n).map(f64::from).product()
    }

    /// ∫ λ0^a λ1^b λ2^c λ3^d dV / V = a! b! c! d! 3! / (a+b+c+d+3)!.
    #[test]
    fn rules_integrate_monomials_exactly_up_to_their_degree() {
        for deg in [1, 2, 5] {
            let r = TetRule::of_degree(deg);
            assert_eq!(r.degree, deg);
            assert!(r.weights.iter().all(|&w| w > 0.0));
            assert!((r.weights.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            for a in 0..=deg {
                for b in 0..=deg - a {
                    for c in 0..=deg - a - b {
                        let d = deg - a - b - c;
                        let q: f64 = r
                            .points
                            .iter()
                            .zip(&r.weights)
                            .map(|(l, w)| {
                                w * l[0].powi(a as i32)
                                    * l[1].powi(b as i32)
                                    * l[2].powi(c as i32)
                                    * l[3].powi(d as i32)
                            })
                            .sum();
                        let exact =
                            fact(a) * fact(b) * fact(c) * fact(d) * 6.0 / fact(a + b + c + d + 3);
                        assert!(
                            (q - exact).abs() < 1e-13,
                            "degree {deg}: monomial ({a},{b},{c},{d}) {q} vs {exact}"
                        );
                    }
                }
            }
        }
    }
}
