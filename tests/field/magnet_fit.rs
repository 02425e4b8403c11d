//! Dipole fitting from torque sweeps (SPEC §4.3): the thesis procedure and the least-squares
//! fit, on synthetic sweeps generated from the model with known parameters.

use fluxmap::magnet::{
    LsqOptions, RowUnit, SweepOptions, SweepRow, TorqueModel, TorqueSweep, fit_components,
    fit_total, model::flip, thesis_components, thesis_fit,
};

/// Thesis numbers at 0.3 T (SPEC §4.3).
const THESIS_M1: f64 = 1.7642;
const THESIS_M2: f64 = 2.1031;
const THESIS_B: f64 = 0.3;

/// SplitMix64 → standard normal by Box–Muller: seeded, reproducible noise.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

fn grid(start: f64, step: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| start + step * i as f64).collect()
}

/// Rows τ_total (and the components) from `model` at each (B, m2), plus N(0, σ²) noise on
/// the total.
fn rows(
    model: &TorqueModel,
    fields: &[(f64, f64)],
    angles: &[f64],
    noise: Option<(&mut Rng, f64)>,
) -> Vec<SweepRow> {
    let mut noise = noise;
    let mut out = Vec::new();
    for &(b, m2) in fields {
        for &t in angles {
            let eps = noise.as_mut().map_or(0.0, |(r, s)| *s * r.normal());
            out.push(SweepRow {
                line: out.len() + 2,
                theta_deg: t,
                tau_total_n_m: model.torque(t, b, m2) + eps,
                tau_magnet_n_m: Some(model.magnet_torque(t, b)),
                tau_cover_n_m: Some(model.cover_torque(t, b, m2)),
                field_t: Some(b),
                r_m_mm: None,
                l_m_mm: None,
            });
        }
    }
    out
}

fn sweep(rows: &[SweepRow]) -> TorqueSweep {
    TorqueSweep::from_rows("synthetic", RowUnit::Line, rows, &SweepOptions::default()).unwrap()
}

/// The thesis curve: the hard-flip thesis model at 0.3 T on `angles`, without noise.
fn thesis_sweep(angles: &[f64]) -> TorqueSweep {
    sweep(&rows(
        &hard(THESIS_M1),
        &[(THESIS_B, THESIS_M2)],
        angles,
        None,
    ))
}

fn hard(m1: f64) -> TorqueModel {
    TorqueModel {
        m1_am2: m1,
        offset_deg: 0.0,
        flip_width: 0.0,
    }
}

/// The lab-frame moment (x, y) of the motor at θ (SPEC §4.2): rotor along
/// (−cos(θ+δ), sin(θ+δ)), cover along the axis (sin θ, cos θ) times s(θ).
fn moment(model: &TorqueModel, m2: f64, theta_deg: f64) -> (f64, f64) {
    let (sd, cd) = (theta_deg + model.offset_deg).to_radians().sin_cos();
    let (s, c) = theta_deg.to_radians().sin_cos();
    let f = flip(theta_deg, model.flip_width);
    (
        -model.m1_am2 * cd + m2 * f * s,
        model.m1_am2 * sd + m2 * f * c,
    )
}

#[test]
fn thesis_procedure_reproduces_the_thesis_numbers_from_a_thesis_curve() {
    // The thesis model itself (hard flip) on a 0.5° grid.
    let sw = thesis_sweep(&grid(0.0, 0.5, 720));
    let t = thesis_fit(&sw.fields[0]);
    assert!((t.m1_am2 - THESIS_M1).abs() < 1e-12, "{t:?}");
    // max τ2 is at the last sample before the flip, 89.5°.
    assert_eq!(t.m2_peak_deg, 89.5);
    assert!((t.m2_am2 - THESIS_M2 * 89.5f64.to_radians().sin()).abs() < 1e-12);
    assert!((t.m2_am2 - THESIS_M2).abs() < 1e-4);
    assert!((t.m_tot_am2 - 2.7451).abs() < 1e-4, "{}", t.m_tot_am2);
    let theta_eq = (THESIS_M1 / THESIS_M2).atan().to_degrees();
    let eq = t.equilibrium_deg.unwrap();
    assert!((eq - theta_eq).abs() < 1e-5, "{eq} vs {theta_eq}");
    assert_eq!(eq.round(), 40.0);
    assert_eq!(t.stable_crossings_deg.len(), 2);
    assert!((t.stable_crossings_deg[1] - (180.0 - theta_eq)).abs() < 1e-5);
    let (p1, p2) = t.projected_am2.unwrap();
    assert!((p1 - THESIS_M1).abs() < 1e-4 && (p2 - THESIS_M2).abs() < 1e-4);
    assert!(t.notes.is_empty(), "{:?}", t.notes);
    // The thesis projects its m_tot on the rounded 40°: 1.7645 and 2.1029 A·m².
    let (s40, c40) = 40f64.to_radians().sin_cos();
    assert_eq!(
        format!("{:.4} {:.4}", 2.7451 * s40, 2.7451 * c40),
        "1.7645 2.1029"
    );
}

#[test]
fn thesis_procedure_on_a_smooth_flip_peaks_before_90_degrees() {
    let model = TorqueModel {
        m1_am2: THESIS_M1,
        offset_deg: 0.0,
        flip_width: 0.35,
    };
    let angles = grid(0.0, 1.0, 360);
    let sw = sweep(&rows(&model, &[(THESIS_B, 2.4)], &angles, None));
    let t = thesis_fit(&sw.fields[0]);
    // τ(0) = −B m1 whatever the flip: m1 exact.
    assert!((t.m1_am2 - THESIS_M1).abs() < 1e-12);
    // τ2 is exactly the cover torque, so m2 = 2.4 · max over the grid of s(θ) sin θ.
    let (peak_deg, peak) = angles
        .iter()
        .map(|&a| (a, flip(a, 0.35) * a.to_radians().sin()))
        .fold((0.0, f64::MIN), |b, x| if x.1 > b.1 { x } else { b });
    assert!((t.m2_am2 - 2.4 * peak).abs() < 1e-12, "{t:?}");
    assert_eq!(t.m2_peak_deg, peak_deg);
    assert!(peak_deg > 50.0 && peak_deg < 80.0, "{peak_deg}");
    // The interpolated zero crossing is the model's equilibrium to interpolation accuracy.
    let exact = model.stable_equilibria_deg(THESIS_B, 2.4);
    assert!(
        (t.equilibrium_deg.unwrap() - exact[0]).abs() < 2e-3,
        "{t:?} {exact:?}"
    );
    // Its residual is the cost of the hard-flip assumption: clearly nonzero.
    assert!(t.residual_rms_n_m > 1e-3);
}

#[test]
fn thesis_procedure_interpolates_tau0_when_zero_is_not_sampled() {
    let sw = thesis_sweep(&grid(2.5, 5.0, 72));
    let t = thesis_fit(&sw.fields[0]);
    // Halfway between 357.5° and 2.5°, where τ = −B m1 cos 2.5° on both sides.
    assert!((t.m1_am2 - THESIS_M1 * 2.5f64.to_radians().cos()).abs() < 1e-12);
    assert!(t.notes[0].contains("θ = 0° not sampled") && t.notes[0].contains("357.5"));
}

#[test]
fn equilibria_are_where_the_total_moment_points_along_the_field() {
    let model = TorqueModel {
        m1_am2: 1.2,
        offset_deg: 7.0,
        flip_width: 0.2,
    };
    for eq in model.stable_equilibria_deg(0.25, 2.0) {
        let (mx, my) = moment(&model, 2.0, eq);
        // τ_z = m_x B: zero; m along +B (not against it): the energy minimum.
        assert!(mx.abs() < 1e-12 * my.abs(), "{eq}: m = ({mx}, {my})");
        assert!(my > 0.0, "{eq}: m = ({mx}, {my})");
    }
    // Same for the fitted curve of the thesis sweep.
    let sw = thesis_sweep(&grid(0.0, 5.0, 72));
    let fit = fit_total(&sw, &LsqOptions::default()).unwrap();
    let eq = fit.reference().equilibrium_deg.unwrap().value;
    let (mx, my) = moment(&fit.model(), fit.reference().m2_am2.value, eq);
    assert!(mx.abs() < 1e-9 && my > 0.0);
    assert!((eq - (THESIS_M1 / THESIS_M2).atan().to_degrees()).abs() < 1e-8);
}

fn truth() -> TorqueModel {
    TorqueModel {
        m1_am2: THESIS_M1,
        offset_deg: 1.5,
        flip_width: 0.12,
    }
}

#[test]
fn least_squares_recovers_exact_parameters_without_noise() {
    let sw = sweep(&rows(
        &truth(),
        &[(THESIS_B, THESIS_M2)],
        &grid(0.0, 5.0, 72),
        None,
    ));
    let fit = fit_total(&sw, &LsqOptions::default()).unwrap();
    assert!(fit.converged);
    assert!((fit.m1_am2.value - THESIS_M1).abs() < 1e-8, "{fit:?}");
    assert!((fit.offset_deg.value - 1.5).abs() < 1e-8, "{fit:?}");
    assert!((fit.flip_width.value - 0.12).abs() < 1e-8, "{fit:?}");
    let r = fit.reference();
    assert!((r.m2_am2.value - THESIS_M2).abs() < 1e-8, "{fit:?}");
    assert!(fit.residual_rms_n_m < 1e-12);
    assert_eq!((fit.rows, fit.parameters), (72, 4));
    let exact = truth().stable_equilibria_deg(THESIS_B, THESIS_M2);
    assert!((r.equilibrium_deg.unwrap().value - exact[0]).abs() < 1e-8);
    assert!(fit.m2_law.is_none());
}

#[test]
fn least_squares_recovers_m2_per_field_and_the_saturation_law() {
    let law = |b: f64| 2.6 * (b / 0.21).tanh();
    let fields: Vec<(f64, f64)> = [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4]
        .iter()
        .map(|&b| (b, law(b)))
        .collect();
    let sw = sweep(&rows(&truth(), &fields, &grid(0.0, 10.0, 36), None));
    let fit = fit_total(&sw, &LsqOptions::default()).unwrap();
    assert!((fit.m1_am2.value - THESIS_M1).abs() < 1e-8);
    assert!((fit.flip_width.value - 0.12).abs() < 1e-8);
    for (f, &(b, m2)) in fit.fields.iter().zip(&fields) {
        assert_eq!(f.field_t, b);
        assert!((f.m2_am2.value - m2).abs() < 1e-8, "{f:?}");
    }
    let l = fit.m2_law.unwrap();
    assert!((l.law.m2_sat_am2 - 2.6).abs() < 1e-7 && (l.law.b_sat_t - 0.21).abs() < 1e-7);
    assert_eq!(fit.parameters, 3 + 8);
}

#[test]
fn least_squares_handles_the_hard_flip_and_the_linear_limit() {
    // Hard flip: w is driven to the data's resolution and has no standard error.
    let sw = thesis_sweep(&grid(0.0, 5.0, 72));
    let fit = fit_total(&sw, &LsqOptions::default()).unwrap();
    assert!((fit.m1_am2.value - THESIS_M1).abs() < 1e-8);
    assert!((fit.reference().m2_am2.value - THESIS_M2).abs() < 1e-8);
    assert!(
        fit.flip_width.value < 0.02 && fit.flip_width.std_err.is_none(),
        "{fit:?}"
    );
    // Wide flip: the induced moment is nearly linear in cos θ.
    let wide = TorqueModel {
        flip_width: 3.0,
        ..truth()
    };
    let sw = sweep(&rows(&wide, &[(0.2, 4.0)], &grid(0.0, 7.5, 48), None));
    let fit = fit_total(&sw, &LsqOptions::default()).unwrap();
    assert!((fit.flip_width.value - 3.0).abs() < 1e-6, "{fit:?}");
    assert!((fit.reference().m2_am2.value - 4.0).abs() < 1e-6, "{fit:?}");
}

#[test]
fn without_offset_the_offset_is_held_at_zero() {
    let model = TorqueModel {
        offset_deg: 0.0,
        ..truth()
    };
    let sw = sweep(&rows(
        &model,
        &[(THESIS_B, THESIS_M2)],
        &grid(0.0, 5.0, 72),
        None,
    ));
    let fit = fit_total(
        &sw,
        &LsqOptions {
            fit_offset: false,
            ..LsqOptions::default()
        },
    )
    .unwrap();
    assert_eq!(fit.offset_deg.value, 0.0);
    assert_eq!(fit.offset_deg.std_err, None);
    assert_eq!(fit.parameters, 3);
    assert!((fit.m1_am2.value - THESIS_M1).abs() < 1e-8);
}

#[test]
fn noisy_fit_is_within_three_standard_errors() {
    let mut rng = Rng(20240611);
    let sigma = 2e-3;
    let sw = sweep(&rows(
        &truth(),
        &[(THESIS_B, THESIS_M2)],
        &grid(0.0, 5.0, 72),
        Some((&mut rng, sigma)),
    ));
    let fit = fit_total(&sw, &LsqOptions::default()).unwrap();
    let r = fit.reference();
    for (name, est, want) in [
        ("m1", fit.m1_am2, THESIS_M1),
        ("offset", fit.offset_deg, 1.5),
        ("w", fit.flip_width, 0.12),
        ("m2", r.m2_am2, THESIS_M2),
    ] {
        let se = est.std_err.unwrap();
        assert!(
            se > 0.0 && (est.value - want).abs() < 3.0 * se,
            "{name}: {est:?}"
        );
        println!("{name}: {} ± {se:.2e} (true {want})", est.value);
    }
    assert!(
        (fit.residual_rms_n_m / sigma - 1.0).abs() < 0.25,
        "{}",
        fit.residual_rms_n_m
    );
}

/// Over many seeds the standard errors must describe the scatter: z = (p̂ − p)/σ̂ has
/// E[z²] ≈ 1 and P(|z| < 1) ≈ 68 % (Student t with 68 degrees of freedom: E[z²] = 1.03;
/// a 4000-seed run gave 1.00–1.07 for the five quantities).
#[test]
fn standard_errors_are_calibrated_over_seeds() {
    let n_seeds = 400;
    let sigma = 1e-3;
    let model = truth();
    let exact_eq = model.stable_equilibria_deg(THESIS_B, THESIS_M2)[0];
    let mut z2 = [0.0; 5];
    let mut inside = [0usize; 5];
    for seed in 0..n_seeds {
        let mut rng = Rng(1000 + seed);
        let sw = sweep(&rows(
            &model,
            &[(THESIS_B, THESIS_M2)],
            &grid(0.0, 5.0, 72),
            Some((&mut rng, sigma)),
        ));
        let fit = fit_total(&sw, &LsqOptions::default()).unwrap();
        let r = fit.reference();
        let eq = r.equilibrium_deg.unwrap();
        let params = [
            (fit.m1_am2, THESIS_M1),
            (fit.offset_deg, 1.5),
            (fit.flip_width, 0.12),
            (r.m2_am2, THESIS_M2),
            (eq, exact_eq),
        ];
        for (k, (est, want)) in params.iter().enumerate() {
            let z = (est.value - want) / est.std_err.unwrap();
            z2[k] += z * z;
            inside[k] += usize::from(z.abs() < 1.0);
        }
    }
    for k in 0..5 {
        let mean_z2 = z2[k] / n_seeds as f64;
        let frac = inside[k] as f64 / n_seeds as f64;
        println!("param {k}: mean z² = {mean_z2:.3}, P(|z|<1) = {frac:.3}");
        // 3σ sampling bands for 400 seeds: sd(mean z²) = √(2/400) = 0.071, sd(frac) = 0.023.
        assert!(
            (mean_z2 - 1.0).abs() < 0.25,
            "param {k}: mean z² = {mean_z2}"
        );
        assert!((frac - 0.683).abs() < 0.08, "param {k}: P(|z|<1) = {frac}");
    }
}

#[test]
fn component_fits_recover_magnet_and_cover_separately() {
    let fields = [(0.2, 1.8), (THESIS_B, THESIS_M2)];
    let sw = sweep(&rows(&truth(), &fields, &grid(0.0, 5.0, 72), None));
    let c = fit_components(&sw, &LsqOptions::default())
        .unwrap()
        .unwrap();
    assert!((c.m1_am2.value - THESIS_M1).abs() < 1e-8, "{c:?}");
    assert!((c.offset_deg.value - 1.5).abs() < 1e-8, "{c:?}");
    assert!((c.flip_width.value - 0.12).abs() < 1e-8, "{c:?}");
    for ((b, e), &(bt, m2)) in c.m2_am2.iter().zip(&fields) {
        assert_eq!(*b, bt);
        assert!((e.value - m2).abs() < 1e-8, "{c:?}");
    }
    assert!(c.magnet_rms_n_m < 1e-12 && c.cover_rms_n_m < 1e-12);
    // The thesis's component fits: the magnet torque peaks at 180° − δ, where it is B m1.
    let tc = thesis_components(&sw.fields[1]).unwrap();
    assert_eq!(tc.m1_peak_deg, 180.0);
    assert!((tc.m1_am2 - THESIS_M1 * 1.5f64.to_radians().cos()).abs() < 1e-12);
    let sw_total_only = sweep(
        &rows(&truth(), &fields, &grid(0.0, 5.0, 72), None)
            .into_iter()
            .map(|r| SweepRow {
                tau_magnet_n_m: None,
                tau_cover_n_m: None,
                ..r
            })
            .collect::<Vec<_>>(),
    );
    assert_eq!(
        fit_components(&sw_total_only, &LsqOptions::default()),
        Ok(None)
    );
    assert!(thesis_components(&sw_total_only.fields[0]).is_none());
}

/// τ = B · 0.5 · sin 2θ (a linear cover, no rotor moment) is the w → ∞ limit of the
/// model: the search never converges. By default that is an error naming the sweep and
/// the reason; `best_iterate` returns the last iterate marked unconverged.
#[test]
fn a_search_that_does_not_converge_is_an_error_unless_the_best_iterate_is_asked_for() {
    use fluxmap::magnet::{FitError, LmStop};
    let mut rs = Vec::new();
    for b in [0.1, 0.2, 0.3] {
        for t in grid(0.0, 10.0, 36) {
            rs.push(SweepRow {
                line: rs.len() + 2,
                theta_deg: t,
                tau_total_n_m: b * 0.5 * (2.0 * t.to_radians()).sin(),
                tau_magnet_n_m: Some(0.0),
                tau_cover_n_m: Some(b * 0.5 * (2.0 * t.to_radians()).sin()),
                field_t: Some(b),
                r_m_mm: None,
                l_m_mm: None,
            });
        }
    }
    let sw = sweep(&rs);
    match fit_total(&sw, &LsqOptions::default()) {
        Err(FitError::NotConverged {
            what,
            iterations,
            cost,
            gradient,
            step,
            reason: LmStop::IterationLimit,
        }) => {
            assert!(what.contains("total torque"), "{what}");
            assert!(iterations > 0 && cost.is_finite() && gradient.is_finite() && step > 0.0);
        }
        other => panic!("expected a non-convergence error, got {other:?}"),
    }
    // The cover-only component fit has the same unbounded width.
    assert!(matches!(
        fit_components(&sw, &LsqOptions::default()),
        Err(FitError::NotConverged { ref what, .. }) if what.contains("cover torque")
    ));
    let best = LsqOptions {
        best_iterate: true,
        ..LsqOptions::default()
    };
    let fit = fit_total(&sw, &best).expect("the best iterate");
    assert!(!fit.converged && fit.flip_width.value > 100.0, "{fit:?}");
    assert!(!fit_components(&sw, &best).unwrap().unwrap().converged);
}
