//! Monte-Carlo layer of the blimp simulator (`blimp::sim::monte_carlo`, validation/blimp.md#monte-carlo-runs):
//! generator reference values, reproducible case draws, exact percentiles, ordered bands,
//! uniform orientations, failures reported, serial = parallel bit for bit.

use fluxmap::blimp::Vec6;
use fluxmap::blimp::dynamics::EulerState;
use fluxmap::blimp::sim::log::SimLog;
use fluxmap::blimp::sim::monte_carlo::{
    DISTURBANCE_TORQUE, MAX_COMMAND, MomentSpread, MonteCarloReport, MonteCarloSpec,
    POSITION_ERROR, Spread, UncertainParams, case_rng, draw_case, percentile_sorted, percentiles,
    run_monte_carlo,
};
use fluxmap::blimp::sim::pid_autopilot::{PidAutopilot, PidAutopilotConfig};
use fluxmap::blimp::sim::rng::{SplitMix64, Xoshiro256StarStar};
use fluxmap::blimp::sim::runner::{Runner, SimConfig};
use fluxmap::blimp::sim::{DisturbanceError, HoldPose};
use fluxmap::blimp::vehicle::Vehicle;
use fluxmap::math::Vec3;

fn balloon1() -> Vehicle {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/balloon1.toml");
    fluxmap::io::files::vehicle_toml::load_vehicle(path.as_ref()).unwrap()
}

#[test]
fn generators_match_their_reference_outputs() {
    // SplitMix64 from seed 1234567: the first outputs of the reference C code
    // (prng.di.unimi.it/splitmix64.c).
    let mut sm = SplitMix64(1234567);
    let got: Vec<u64> = (0..3).map(|_| sm.next_u64()).collect();
    assert_eq!(
        got,
        vec![
            6457827717110365317,
            3203168211198807973,
            9817491932198370423
        ]
    );
    // xoshiro256** with state [1, 2, 3, 4]: first outputs of the reference C code
    // (prng.di.unimi.it/xoshiro256starstar.c), s[1] = 2 → rotl(10, 7)·9 = 11520.
    let mut x = Xoshiro256StarStar::from_state([1, 2, 3, 4]);
    let got: Vec<u64> = (0..4).map(|_| x.next_u64()).collect();
    assert_eq!(got, vec![11520, 0, 1509978240, 1215971899390074240]);
}

#[test]
fn same_seed_same_draws_different_seed_different_draws() {
    let v = balloon1();
    let params = UncertainParams::typical(MomentSpread::UniformSphere {
        magnitude_am2: 1e-3,
    });
    let nominal_m = Vec3::new(1e-3, 0.0, 1e-3);
    let a = MonteCarloSpec::new(params, 10, 42);
    let b = MonteCarloSpec::new(params, 10, 43);
    let key = |spec: &MonteCarloSpec, i| {
        let c = draw_case(spec, &v, &nominal_m, i).unwrap();
        (c.factors, c.moment_am2)
    };
    for i in 0..10 {
        assert_eq!(key(&a, i), key(&a, i), "case {i} not reproducible");
        assert_ne!(key(&a, i), key(&b, i), "case {i} ignores the seed");
        // A case does not depend on how many cases the study has.
        let big = MonteCarloSpec::new(params, 1000, 42);
        assert_eq!(key(&a, i), key(&big, i));
    }
    assert_ne!(key(&a, 0), key(&a, 1));
    // The drawn vehicle carries the factors.
    let c = draw_case(&a, &v, &nominal_m, 3).unwrap();
    let p = c.vehicle.params();
    assert!((p.mass_kg / v.params().mass_kg - c.factors.mass).abs() < 1e-15);
    assert!((p.cg_m.z / v.params().cg_m.z - c.factors.cg_z).abs() < 1e-15);
    assert!(
        (p.thrusters[2].max_thrust_n / v.params().thrusters[2].max_thrust_n - c.factors.max_thrust)
            .abs()
            < 1e-15
    );
    assert!((c.moment_am2.norm() - 1e-3).abs() < 1e-18);
    // Nominal spreads reproduce the nominal vehicle exactly.
    let nominal = MonteCarloSpec::new(UncertainParams::default(), 1, 7);
    let c = draw_case(&nominal, &v, &nominal_m, 0).unwrap();
    assert_eq!(c.vehicle.params(), v.params());
    assert_eq!(c.moment_am2, nominal_m);
}

#[test]
fn percentiles_are_exact_on_known_samples() {
    // 1..=101 shuffled: type-7 percentile p is 1 + p exactly.
    let mut rng = case_rng(5, 0);
    let mut values: Vec<f64> = (1..=101).map(f64::from).collect();
    for i in (1..values.len()).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        values.swap(i, j);
    }
    let got = percentiles(&mut values.clone(), &[0.0, 5.0, 50.0, 95.0, 100.0]);
    assert_eq!(got, vec![1.0, 6.0, 51.0, 96.0, 101.0]);
    // Against an independent sort-and-interpolate reference on random data (n = 37).
    let data: Vec<f64> = (0..37).map(|_| rng.normal()).collect();
    let mut sorted = data.clone();
    sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
    for p in [0.0f64, 2.5, 5.0, 33.3, 50.0, 90.0, 95.0, 100.0] {
        let pos = p / 100.0 * 36.0;
        let (i, frac) = (pos.floor() as usize, pos - pos.floor());
        let expected = if i + 1 < 37 {
            sorted[i] * (1.0 - frac) + sorted[i + 1] * frac
        } else {
            sorted[36]
        };
        let got = percentile_sorted(&sorted, p);
        assert!((got - expected).abs() < 1e-14, "p{p}: {got} vs {expected}");
    }
    // Four values: p50 is the midpoint of the middle two.
    assert_eq!(percentiles(&mut [4.0, 1.0, 3.0, 2.0], &[50.0]), vec![2.5]);
}

#[test]
fn orientation_draws_are_uniform_on_the_sphere_and_in_the_cone() {
    let n = 20_000;
    let mut rng = case_rng(11, 0);
    let units: Vec<Vec3> = (0..n).map(|_| rng.unit_vector()).collect();
    let mean = units.iter().fold(Vec3::zeros(), |a, u| a + u) / n as f64;
    // Each component of a uniform unit vector has variance 1/3.
    let sigma = (1.0 / 3.0 / n as f64).sqrt();
    println!("sphere: mean {mean:?}, 4σ = {:.2e}", 4.0 * sigma);
    assert!(mean.amax() < 4.0 * sigma, "{mean:?}");
    assert!(units.iter().all(|u| (u.norm() - 1.0).abs() < 1e-12));
    // Archimedes: z uniform in [−1, 1], so P(z > 0.5) = 1/4; also ⟨z²⟩ = 1/3.
    let frac = units.iter().filter(|u| u.z > 0.5).count() as f64 / n as f64;
    let s_frac = (0.25 * 0.75 / n as f64).sqrt();
    assert!((frac - 0.25).abs() < 4.0 * s_frac, "{frac}");
    let z2 = units.iter().map(|u| u.z * u.z).sum::<f64>() / n as f64;
    // Var(z²) = 1/5 − 1/9 for z uniform on [−1, 1].
    assert!((z2 - 1.0 / 3.0).abs() < 4.0 * ((0.2 - 1.0 / 9.0) / n as f64).sqrt());
    // Cone of 30° about a nominal moment: all within 30°, |m| kept, cos α uniform on
    // [cos 30°, 1] → mean cos α = (1 + cos 30°)/2.
    let v = balloon1();
    let m0 = Vec3::new(1.0, 0.0, 1.0);
    let half = 30f64.to_radians();
    let spec = MonteCarloSpec::new(
        UncertainParams {
            moment: MomentSpread::Cone {
                half_angle_rad: half,
            },
            ..Default::default()
        },
        2000,
        3,
    );
    let cos: Vec<f64> = (0..2000)
        .map(|i| {
            let m = draw_case(&spec, &v, &m0, i).unwrap().moment_am2;
            assert!((m.norm() - m0.norm()).abs() < 1e-12);
            m.dot(&m0) / (m.norm() * m0.norm())
        })
        .collect();
    assert!(cos.iter().all(|&c| c >= half.cos() - 1e-12));
    let mean_cos = cos.iter().sum::<f64>() / 2000.0;
    let width = 1.0 - half.cos();
    let s = width / 12f64.sqrt() / 2000f64.sqrt();
    assert!(
        (mean_cos - (1.0 + half.cos()) / 2.0).abs() < 4.0 * s,
        "{mean_cos}"
    );
}

/// A short PID hold with a constant body-frame torque m × B₀ (B₀ fixed in NED) standing in
/// for the magnetic load, so the batch exercises the moment draws without a map.
fn study(parallel: bool, cases: usize, b0_t: f64) -> MonteCarloReport {
    let v = balloon1();
    let params = UncertainParams {
        mass: Spread::Normal { rel_sigma: 0.01 },
        buoyancy: Spread::Normal { rel_sigma: 0.01 },
        damping: Spread::Uniform {
            rel_half_width: 0.3,
        },
        cg_z: Spread::Normal { rel_sigma: 0.05 },
        max_thrust: Spread::Uniform {
            rel_half_width: 0.1,
        },
        moment: MomentSpread::UniformSphere { magnitude_am2: 1.0 },
        ..Default::default()
    };
    let spec = MonteCarloSpec::new(params, cases, 2026);
    let nominal = v.clone();
    run_monte_carlo(&spec, &v, Vec3::zeros(), parallel, |log, vehicle, m| {
        let mut pid = PidAutopilot::new(&nominal, PidAutopilotConfig::thesis_for(&nominal)?)?;
        let dist = |_t: f64, eta: &Vec6, _nu: &Vec6| -> Result<Vec6, DisturbanceError> {
            let r = fluxmap::math::frames::body_to_ned(eta[3], eta[4], eta[5]);
            let b_body = r.transpose() * Vec3::new(b0_t, 0.0, 0.0);
            let tq = m.cross(&b_body);
            Ok(Vec6::new(0.0, 0.0, 0.0, tq.x, tq.y, tq.z))
        };
        let target = Vec6::new(1.0, 0.0, -0.5, 0.0, 0.0, 0.0);
        Runner::new(vehicle, SimConfig::ten_hz(20.0))?.run_into(
            &EulerState::zeros(),
            &HoldPose(target),
            &mut pid,
            &dist,
            log,
        )
    })
    .unwrap()
}

#[test]
fn serial_and_parallel_studies_agree_bit_for_bit_and_bands_are_ordered() {
    let serial = study(false, 24, 0.002);
    let parallel = study(true, 24, 0.002);
    assert!(serial == parallel, "serial and parallel reports differ");
    assert_eq!(serial.runs.len() + serial.failures.len(), 24);
    assert_eq!(serial.failures.len(), 0, "{:?}", serial.failures);
    assert_eq!(serial.t.len(), 201);
    for name in [POSITION_ERROR, MAX_COMMAND, DISTURBANCE_TORQUE] {
        let b = serial.band(name).unwrap();
        assert_eq!(b.values.len(), 3);
        for k in 0..serial.t.len() {
            let (p5, p50, p95) = (b.values[0][k], b.values[1][k], b.values[2][k]);
            assert!(p5 <= p50 && p50 <= p95, "{name} at {k}: {p5} {p50} {p95}");
        }
    }
    // The torque band is m × B₀ with |m| = 1, |B₀| = 0.002 T: at most 0.002 N·m, and spread.
    let tq = serial.band(DISTURBANCE_TORQUE).unwrap();
    assert!(tq.values[2].iter().all(|&x| x <= 0.002 + 1e-15));
    assert!(tq.values[2][0] - tq.values[0][0] > 1e-4);
    // The bands at t = 0 are exact percentiles of the runs' first samples (1 m off).
    let pe = serial.band(POSITION_ERROR).unwrap();
    assert!((pe.values[1][0] - 1.25f64.sqrt()).abs() < 1e-12);
    // The summary distribution is the percentile of the per-run values.
    let mut rms: Vec<f64> = serial
        .runs
        .iter()
        .map(|r| r.summary.rms_position_error_m)
        .collect();
    let d = &serial.summary_distributions[0];
    assert_eq!(d.name, "rms_position_error_m");
    assert_eq!(d.values, percentiles(&mut rms, &[5.0, 50.0, 95.0]));
    println!(
        "24-case study: RMS position error p5/p50/p95 = {:?} m, peak torque {:?} N·m",
        d.values, serial.summary_distributions[5].values
    );
}

#[test]
fn failed_runs_are_counted_not_dropped() {
    // |m| B₀ = 1 N·m on a vehicle with 0.1 N·m of pendulum restoring: most orientations tumble
    // (Euler singularity) within 20 s; some (m nearly along B₀) survive.
    let r = study(true, 16, 1.0);
    println!(
        "strong torque: {} of 16 failed, first: {:?}",
        r.failures.len(),
        r.failures.first()
    );
    assert_eq!(r.runs.len() + r.failures.len(), 16);
    assert!(!r.failures.is_empty());
    assert!(
        r.failures
            .iter()
            .all(|f| f.t_s.is_some() && !f.message.is_empty())
    );
    let mut idx: Vec<usize> = r
        .runs
        .iter()
        .map(|x| x.index)
        .chain(r.failures.iter().map(|f| f.index))
        .collect();
    idx.sort_unstable();
    assert_eq!(idx, (0..16).collect::<Vec<_>>());
}

#[test]
fn bad_specs_are_named() {
    let v = balloon1();
    let bad = |params: UncertainParams, cases: usize| {
        let spec = MonteCarloSpec::new(params, cases, 1);
        run_monte_carlo(
            &spec,
            &v,
            Vec3::zeros(),
            false,
            |_log: &mut SimLog, _, _| unreachable!(),
        )
        .unwrap_err()
        .to_string()
    };
    assert!(bad(UncertainParams::default(), 0).contains("`cases`"));
    let e = bad(
        UncertainParams {
            mass: Spread::Normal { rel_sigma: 0.3 },
            ..Default::default()
        },
        1,
    );
    assert!(e.contains("`mass`"), "{e}");
    let e = bad(
        UncertainParams {
            moment: MomentSpread::Cone {
                half_angle_rad: 0.1,
            },
            ..Default::default()
        },
        1,
    );
    assert!(e.contains("non-zero nominal moment"), "{e}");
}
