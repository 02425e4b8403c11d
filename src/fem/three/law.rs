//! Pointwise constitutive response `B(H)` and its tangent `∂B/∂H` for the scalar-potential
//! formulation, compiled from [`Material`].

use super::problem::Material;
use crate::fem::bh::BhCurve;
use crate::math::{MU0, Vec3};
use std::sync::Arc;

/// Compiled material law of one region.
#[derive(Clone, Debug)]
pub(crate) enum Law {
    /// `B = μ H + B_r` with constant μ (air, linear, magnets; `br = 0` unless a magnet).
    Linear { mu: f64, br: Vec3 },
    /// `|B| = B(|H|)`, `B ∥ H`.
    Nonlinear(Arc<BhCurve>),
}

/// Response at one point: `B` and the tangent, stored as `∂B/∂H = μ I + t ĥĥᵀ` with `ĥ` the
/// unit vector of `H` (`t = 0` for linear laws).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Response {
    pub b: Vec3,
    pub mu: f64,
    pub t: f64,
    pub hhat: Vec3,
}

impl Law {
    pub fn of(m: &Material) -> Law {
        match m {
            Material::Air => Law::Linear {
                mu: MU0,
                br: Vec3::zeros(),
            },
            Material::Linear { mu_r } => Law::Linear {
                mu: MU0 * mu_r,
                br: Vec3::zeros(),
            },
            Material::Magnet { mu_r, br } => Law::Linear {
                mu: MU0 * mu_r,
                br: *br,
            },
            Material::Nonlinear(c) => Law::Nonlinear(c.clone()),
        }
    }

    pub fn is_nonlinear(&self) -> bool {
        matches!(self, Law::Nonlinear(_))
    }

    /// Whether the law is plain air (μ0, no remanence): the stress tensor of air holds there.
    pub fn is_air(&self) -> bool {
        match self {
            Law::Linear { mu, br } => {
                (*mu - MU0).abs() <= 1e-12 * MU0 && br.iter().all(|&c| c == 0.0)
            }
            Law::Nonlinear(_) => false,
        }
    }

    #[inline]
    pub fn response(&self, h: Vec3) -> Response {
        match self {
            Law::Linear { mu, br } => Response {
                b: h * *mu + br,
                mu: *mu,
                t: 0.0,
                hhat: Vec3::zeros(),
            },
            Law::Nonlinear(curve) => {
                let hm = h.norm();
                if hm == 0.0 {
                    let mu = MU0 * curve.mu_r_initial();
                    return Response {
                        b: Vec3::zeros(),
                        mu,
                        t: 0.0,
                        hhat: Vec3::zeros(),
                    };
                }
                let bm = curve.b_of_h(hm);
                let (_, dhdb) = curve.h_and_dh(bm);
                let mu = bm / hm;
                let hhat = h / hm;
                Response {
                    b: h * mu,
                    mu,
                    t: 1.0 / dhdb - mu,
                    hhat,
                }
            }
        }
    }
}
