//! Far-field multipole fit of a planar (2-D) field sampled on a circle, and the thesis's
//! 3-D dipole number for comparison.
//!
//! Outside all sources the planar vector potential is harmonic:
//! `A_z = c − (μ0 I / 2π) ln r + Σ_{n≥1} r⁻ⁿ (a_n cos nθ + b_n sin nθ)`, so on a circle of
//! radius `r` (θ from +x, counter-clockwise)
//! `B_r = (1/r) ∂A/∂θ = Σ n r^{−n−1} (−a_n sin nθ + b_n cos nθ)` and
//! `B_θ = −∂A/∂r = μ0 I/(2π r) + Σ n r^{−n−1} (a_n cos nθ + b_n sin nθ)`.
//! The `n = 1` term is the field of a line dipole `m′` (A·m, a moment per unit length),
//! `B = μ0/(2π r²) [2 (m′·r̂) r̂ − m′]`, with `m′ = (2π/μ0) (b_1, −a_1)`; the `n = 2` term is
//! the quadrupole. The fit is linear least squares over both components.
//!
//! The unknowns are scaled to the circle (`a_n r^{−n−1}`), so the design matrix is O(1) at
//! any radius; a radius whose `r^{n+1}` leaves the normal f64 range, and non-finite
//! samples, are errors naming the radius. The least-squares solve is an SVD with a bounded
//! number of sweeps: nalgebra's plain `svd` iterates until convergence and never returns
//! on a matrix holding inf or NaN (the unscaled design of a 1e-308 m circle did, and
//! `fluxmap fem2d --sample-circle 1e-308,36` hung).

use crate::math::MU0;
use thiserror::Error;

/// Most QR sweeps of the fit's SVD. A finite design of this size converges long before;
/// the bound only turns a pathological matrix into an error instead of a hang.
pub const MAX_SVD_ITERATIONS: usize = 10_000;

/// Why [`fit_planar_multipole`] has no result.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MultipoleFitError {
    /// Not enough samples for the requested order.
    #[error(
        "multipole fit to order {max_order} needs max_order ≥ 1 and at least \
         2·max_order + 2 samples on the circle (got {samples})"
    )]
    TooFewSamples {
        /// Requested highest harmonic.
        max_order: usize,
        /// Samples given.
        samples: usize,
    },
    /// The radius, a sample or a design-matrix entry is not a usable finite number.
    #[error("multipole fit on the circle of radius {radius:e} m: {what}")]
    NonFinite {
        /// Circle radius (m).
        radius: f64,
        /// Which quantity and what is wrong with it.
        what: String,
    },
    /// The SVD did not converge within [`MAX_SVD_ITERATIONS`].
    #[error(
        "multipole fit on the circle of radius {radius:e} m: the SVD did not converge \
         within {iterations} iterations"
    )]
    NoConvergence {
        /// Circle radius (m).
        radius: f64,
        /// The iteration bound.
        iterations: usize,
    },
}

/// One sample on the circle: polar angle θ (rad, from +x), B_r and B_θ (T).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CircleSample {
    /// Polar angle (rad).
    pub theta: f64,
    /// Radial component (T).
    pub b_r: f64,
    /// Tangential component (T).
    pub b_theta: f64,
}

/// Result of [`fit_planar_multipole`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PlanarMultipoleFit {
    /// Circle radius (m).
    pub radius_m: f64,
    /// Net line current enclosed (A), from the `ln r` term.
    pub net_current_a: f64,
    /// Line dipole `m′ = (m_x, m_y)` (A·m per unit length, i.e. A·m²/m).
    pub dipole_am: [f64; 2],
    /// |m′| (A·m).
    pub dipole_magnitude_am: f64,
    /// Direction of m′ from +x, counter-clockwise (deg).
    pub dipole_direction_deg: f64,
    /// Offset of m′ from +y towards +x (deg): the thesis's offset angle convention for a
    /// motor magnetised "north up".
    pub dipole_offset_from_y_deg: f64,
    /// Quadrupole coefficients `(2π/μ0)(a_2, b_2)` (A·m² per unit length).
    pub quadrupole: [f64; 2],
    /// Higher harmonics fitted (`max_order`).
    pub max_order: usize,
    /// RMS of the residual over both components relative to the RMS of the samples.
    pub relative_residual: f64,
}

/// Fit the multipole expansion up to `max_order` (≥ 1) to samples on a circle of radius
/// `radius`. Needs at least `2·max_order + 2` samples spread over the circle. Errors: too
/// few samples, a non-finite radius or sample, a radius so small (or large) that a
/// harmonic's `r^{n+1}` is not a normal f64, an SVD that does not converge (see the module
/// docs).
pub fn fit_planar_multipole(
    samples: &[CircleSample],
    radius: f64,
    max_order: usize,
) -> Result<PlanarMultipoleFit, MultipoleFitError> {
    if max_order < 1 || samples.len() < 2 * max_order + 2 {
        return Err(MultipoleFitError::TooFewSamples {
            max_order,
            samples: samples.len(),
        });
    }
    let non_finite = |what: String| MultipoleFitError::NonFinite { radius, what };
    if !(radius.is_finite() && radius > 0.0) {
        return Err(non_finite("the radius is not finite and > 0".into()));
    }
    if let Some(i) = samples
        .iter()
        .position(|s| !(s.theta.is_finite() && s.b_r.is_finite() && s.b_theta.is_finite()))
    {
        return Err(non_finite(format!(
            "sample {i} is not finite ({:?})",
            samples[i]
        )));
    }
    // Unknowns scaled to the circle: [I/r, a_1 r^-2, b_1 r^-2, ..., a_N r^-N-1, b_N r^-N-1]
    // (rows: B_r then B_θ of every sample), so every design entry is O(1) whatever the
    // radius. Unscaled, the harmonics' columns span a factor r^{1−N} and the SVD's relative
    // cut-off zeroed the dipole of a small circle (a 1e-9 m circle gave a wrong moment
    // without any error). `scale[c]` maps the scaled unknown back: r or r^{n+1}.
    let cols = 1 + 2 * max_order;
    let mut scale = vec![radius; cols];
    for n in 1..=max_order {
        let f = radius.powi(n as i32 + 1);
        if !(f.is_finite() && f >= f64::MIN_POSITIVE) {
            return Err(non_finite(format!(
                "r^{} of harmonic {n} is {f:e}, outside the normal f64 range",
                n + 1
            )));
        }
        scale[2 * n - 1] = f;
        scale[2 * n] = f;
    }
    let rows = 2 * samples.len();
    let mut m = nalgebra::DMatrix::<f64>::zeros(rows, cols);
    let mut y = nalgebra::DVector::<f64>::zeros(rows);
    for (s, smp) in samples.iter().enumerate() {
        let (rr, rt) = (2 * s, 2 * s + 1);
        y[rr] = smp.b_r;
        y[rt] = smp.b_theta;
        m[(rt, 0)] = MU0 / (2.0 * std::f64::consts::PI);
        for n in 1..=max_order {
            let nf = n as f64;
            let (sn, cn) = (nf * smp.theta).sin_cos();
            let (ca, cb) = (2 * n - 1, 2 * n);
            m[(rr, ca)] = -nf * sn;
            m[(rr, cb)] = nf * cn;
            m[(rt, ca)] = nf * cn;
            m[(rt, cb)] = nf * sn;
        }
    }
    let svd =
        nalgebra::linalg::SVD::try_new(m.clone(), true, true, f64::EPSILON, MAX_SVD_ITERATIONS)
            .ok_or(MultipoleFitError::NoConvergence {
                radius,
                iterations: MAX_SVD_ITERATIONS,
            })?;
    // Both factors were computed, so the solve cannot fail.
    let xs = svd.solve(&y, 1e-14).expect("SVD with U and V computed");
    let resid = (&m * &xs - &y).norm() / y.norm().max(f64::MIN_POSITIVE);
    let x: Vec<f64> = xs.iter().zip(&scale).map(|(v, f)| v * f).collect();
    let k = 2.0 * std::f64::consts::PI / MU0;
    let dipole = [k * x[2], -k * x[1]];
    let (quad_a, quad_b) = if max_order >= 2 {
        (k * x[3], k * x[4])
    } else {
        (0.0, 0.0)
    };
    Ok(PlanarMultipoleFit {
        radius_m: radius,
        net_current_a: x[0],
        dipole_am: dipole,
        dipole_magnitude_am: dipole[0].hypot(dipole[1]),
        dipole_direction_deg: dipole[1].atan2(dipole[0]).to_degrees(),
        dipole_offset_from_y_deg: dipole[0].atan2(dipole[1]).to_degrees(),
        quadrupole: [quad_a, quad_b],
        max_order,
        relative_residual: resid,
    })
}

/// The thesis's number (SPEC §4.1): the angle θ* where B_r peaks on the circle and
/// `m = 2π r³ B_r(θ*)/μ0`, the moment a *3-D* point dipole would need to give that peak
/// at distance `r`. For a planar model this is not a physical moment (the 2-D field falls
/// as 1/r², not 1/r³); it is reported only to compare with the thesis. Returns
/// (θ* in degrees from +x, m in A·m²); the peak is refined by a parabola through the
/// largest sample and its neighbours (samples must be equally spaced in θ and sorted).
pub fn thesis_3d_dipole_number(samples: &[CircleSample], radius: f64) -> (f64, f64) {
    let n = samples.len();
    let (i, _) = samples
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.b_r.total_cmp(&b.1.b_r))
        .expect("no samples");
    let (ym, y0, yp) = (
        samples[(i + n - 1) % n].b_r,
        samples[i].b_r,
        samples[(i + 1) % n].b_r,
    );
    let dt = 2.0 * std::f64::consts::PI / n as f64;
    let den = ym - 2.0 * y0 + yp;
    let shift = if den != 0.0 {
        0.5 * (ym - yp) / den
    } else {
        0.0
    };
    let peak = y0 - 0.25 * (ym - yp) * shift;
    let theta = samples[i].theta + shift * dt;
    (
        theta.to_degrees(),
        2.0 * std::f64::consts::PI * radius.powi(3) * peak / MU0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn synth(
        r: f64,
        n: usize,
        i: f64,
        m: [f64; 2],
        q: [f64; 2],
        h3: [f64; 2],
    ) -> Vec<CircleSample> {
        let k = MU0 / (2.0 * PI);
        (0..n)
            .map(|s| {
                let t = 2.0 * PI * s as f64 / n as f64;
                // a_1 = −k m_y, b_1 = k m_x; a_2, b_2 = k q; a_3, b_3 = k h3.
                let coef = [
                    (-k * m[1], k * m[0]),
                    (k * q[0], k * q[1]),
                    (k * h3[0], k * h3[1]),
                ];
                let (mut br, mut bt) = (0.0, k * i / r);
                for (idx, (a, b)) in coef.iter().enumerate() {
                    let nf = (idx + 1) as f64;
                    let f = nf * r.powf(-nf - 1.0);
                    br += f * (-a * (nf * t).sin() + b * (nf * t).cos());
                    bt += f * (a * (nf * t).cos() + b * (nf * t).sin());
                }
                CircleSample {
                    theta: t,
                    b_r: br,
                    b_theta: bt,
                }
            })
            .collect()
    }

    #[test]
    fn recovers_a_line_dipole_from_its_closed_form_field() {
        // Field of m′ from B = μ0/(2π r²)[2(m′·r̂)r̂ − m′], written independently.
        let m = [0.12, 0.43];
        let r = 1.0;
        let samples: Vec<CircleSample> = (0..72)
            .map(|s| {
                let t = 2.0 * PI * s as f64 / 72.0;
                let (rh, th) = ([t.cos(), t.sin()], [-t.sin(), t.cos()]);
                let mr = m[0] * rh[0] + m[1] * rh[1];
                let b = [
                    MU0 / (2.0 * PI * r * r) * (2.0 * mr * rh[0] - m[0]),
                    MU0 / (2.0 * PI * r * r) * (2.0 * mr * rh[1] - m[1]),
                ];
                CircleSample {
                    theta: t,
                    b_r: b[0] * rh[0] + b[1] * rh[1],
                    b_theta: b[0] * th[0] + b[1] * th[1],
                }
            })
            .collect();
        let f = fit_planar_multipole(&samples, r, 2).unwrap();
        assert!(
            (f.dipole_am[0] - m[0]).abs() < 1e-12 && (f.dipole_am[1] - m[1]).abs() < 1e-12,
            "{:?}",
            f.dipole_am
        );
        assert!((f.dipole_offset_from_y_deg - (m[0].atan2(m[1])).to_degrees()).abs() < 1e-9);
        assert!(f.relative_residual < 1e-12 && f.net_current_a.abs() < 1e-9);
    }

    #[test]
    fn separates_current_dipole_quadrupole_and_reports_unfitted_harmonics() {
        let s = synth(0.5, 90, 2.5, [-0.3, 0.1], [0.02, -0.05], [0.0, 0.0]);
        let f = fit_planar_multipole(&s, 0.5, 3).unwrap();
        assert!((f.net_current_a - 2.5).abs() < 1e-9);
        assert!((f.dipole_am[0] + 0.3).abs() < 1e-12 && (f.dipole_am[1] - 0.1).abs() < 1e-12);
        assert!((f.quadrupole[0] - 0.02).abs() < 1e-12 && (f.quadrupole[1] + 0.05).abs() < 1e-12);
        // An octupole left out of an order-2 fit shows up in the residual.
        let s = synth(0.5, 90, 0.0, [0.0, 1.0], [0.0, 0.0], [0.05, 0.0]);
        assert!(fit_planar_multipole(&s, 0.5, 2).unwrap().relative_residual > 1e-3);
        assert!(fit_planar_multipole(&s, 0.5, 3).unwrap().relative_residual < 1e-12);
    }

    #[test]
    fn tiny_radius_and_non_finite_samples_are_errors_not_a_hang() {
        // A 1e-308 m radius: unscaled, r^-2 overflowed, the design held inf and inf·0 = NaN,
        // on which an unbounded SVD never returns (`fem2d --sample-circle 1e-308,36` hung).
        let s = synth(1.0, 36, 0.0, [0.0, 1.0], [0.0, 0.0], [0.0, 0.0]);
        let e = fit_planar_multipole(&s, 1e-308, 4).unwrap_err();
        assert!(
            matches!(&e, MultipoleFitError::NonFinite { radius, what }
                if *radius == 1e-308 && what.contains("harmonic 1")),
            "{e}"
        );
        assert!(e.to_string().contains("1e-308"), "{e}");
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(
                    fit_planar_multipole(&s, r, 2),
                    Err(MultipoleFitError::NonFinite { .. })
                ),
                "radius {r}"
            );
        }
        let mut bad = s.clone();
        bad[7].b_theta = f64::NAN;
        let e = fit_planar_multipole(&bad, 1.0, 2).unwrap_err();
        assert!(e.to_string().contains("sample 7"), "{e}");
        assert_eq!(
            fit_planar_multipole(&s[..5], 1.0, 2),
            Err(MultipoleFitError::TooFewSamples {
                max_order: 2,
                samples: 5
            })
        );
        assert!(matches!(
            fit_planar_multipole(&s, 1.0, 0),
            Err(MultipoleFitError::TooFewSamples { .. })
        ));
        // The extreme radii the command line accepts (1e-9 m, 1e6 m) fit all harmonics
        // (unscaled, the SVD's relative cut-off dropped the dipole of the 1e-9 m circle).
        // Harmonics scaled by r^{n−1} so that each contributes alike on the circle.
        for r in [1e-9, 1e6] {
            let s = synth(
                r,
                36,
                0.5 / r,
                [0.0, 1.0],
                [0.2 * r, 0.0],
                [0.0, -0.1 * r * r],
            );
            let f = fit_planar_multipole(&s, r, 4).unwrap();
            assert!(
                f.dipole_am[0].abs() < 1e-9 && (f.dipole_am[1] - 1.0).abs() < 1e-9,
                "r = {r}: {:?}",
                f.dipole_am
            );
            let q = f.quadrupole[0] / r;
            assert!((q - 0.2).abs() < 1e-9, "r = {r}: {q}");
            let i = f.net_current_a * r;
            assert!((i - 0.5).abs() < 1e-9, "r = {r}: {i}");
        }
    }

    #[test]
    fn thesis_number_of_a_3d_dipole_field_is_its_moment() {
        // A 3-D dipole m at angle δ in the plane: B_r = μ0 m cos(θ−δ)/(2π r³) on the circle.
        let (m, delta, r) = (0.4465, 90f64.to_radians() - 11.6f64.to_radians(), 1.0);
        let s: Vec<CircleSample> = (0..360)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / 360.0;
                CircleSample {
                    theta: t,
                    b_r: MU0 * m * (t - delta).cos() / (2.0 * PI * r * r * r),
                    b_theta: 0.0,
                }
            })
            .collect();
        let (theta, mm) = thesis_3d_dipole_number(&s, r);
        assert!((theta - delta.to_degrees()).abs() < 1e-3, "{theta}");
        assert!((mm - m).abs() / m < 1e-5, "{mm}");
    }
}
