//! Criterion benchmarks of the closed-loop blimp runner (issue 5): 400 s runs at 10 Hz
//! control with 4 RK4 substeps, no field map. Real-time factor = 400 s / time per run
//! (validation/performance.md#simulation-runner). Also the feasibility model per point (validation/performance.md#feasibility-and-single-runs).
//!
//! The `monte_carlo` group times [`run_monte_carlo`] on a small study (16 drawn vehicles and
//! moment orientations, 40 s PID holds, a uniform 0.002 T field torque; no map) serially and
//! on the rayon pool (validation/performance.md#monte-carlo-studies).
//!
//! `cargo bench --bench blimp`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use fluxmap::blimp::Vec6;
use fluxmap::blimp::control::computed_torque::{ComputedTorqueGains, DesiredMotion};
use fluxmap::blimp::dynamics::EulerState;
use fluxmap::blimp::sim::ct_autopilot::ComputedTorqueAutopilot;
use fluxmap::blimp::sim::log::SimLog;
use fluxmap::blimp::sim::monte_carlo::{
    MomentSpread, MonteCarloSpec, Spread, UncertainParams, run_monte_carlo,
};
use fluxmap::blimp::sim::pid_autopilot::{PidAutopilot, PidAutopilotConfig};
use fluxmap::blimp::sim::runner::{Runner, SimConfig, run_batch};
use fluxmap::blimp::sim::{DisturbanceError, HoldPose, NoDisturbance};
use fluxmap::blimp::thrusters::ideal_six_axis;
use fluxmap::blimp::vehicle::Vehicle;
use fluxmap::math::Vec3;
use fluxmap::math::frames::body_to_ned;

fn balloon1() -> Vehicle {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/balloon1.toml");
    fluxmap::io::files::vehicle_toml::load_vehicle(path.as_ref()).expect("shipped vehicle")
}

/// Balloon 1 with six ideal thrusters spanning all of τ (as in tests/blimp/sim.rs).
fn fully_actuated() -> Vehicle {
    let mut p = balloon1().params().clone();
    p.thrusters = ideal_six_axis(10.0);
    Vehicle::new(p).expect("valid vehicle")
}

/// Rest-to-rest quintic from 0 to `delta` over 400 s.
fn route(t: f64) -> DesiredMotion {
    let delta = Vec6::new(20.0, 0.0, -10.0, 0.0, 0.0, 0.5);
    let d = 400.0;
    let tau = (t / d).clamp(0.0, 1.0);
    DesiredMotion {
        eta: delta * (tau.powi(3) * (10.0 - 15.0 * tau + 6.0 * tau * tau)),
        eta_dot: delta * (30.0 * tau * tau * (1.0 - tau).powi(2) / d),
        eta_ddot: delta * (60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (d * d)),
    }
}

fn bench_runs(c: &mut Criterion) {
    let v = balloon1();
    let full = fully_actuated();
    let config = SimConfig::ten_hz(400.0);
    let mut x0 = EulerState::zeros();
    x0[2] = 0.5; // start 0.5 m below the hover point so the loop has work to do
    let mut g = c.benchmark_group("blimp_400s_10Hz");
    g.sample_size(20);

    let mut runner = Runner::new(&v, config).unwrap();
    let mut pid = PidAutopilot::new(&v, PidAutopilotConfig::thesis_for(&v).unwrap()).unwrap();
    let mut log = SimLog::new();
    g.bench_function("pid_hover", |b| {
        b.iter(|| {
            runner
                .run_into(
                    black_box(&x0),
                    &HoldPose(Vec6::zeros()),
                    &mut pid,
                    &NoDisturbance,
                    &mut log,
                )
                .unwrap()
        })
    });
    g.bench_function("pid_quintic_route", |b| {
        b.iter(|| {
            runner
                .run_into(black_box(&x0), &route, &mut pid, &NoDisturbance, &mut log)
                .unwrap()
        })
    });
    let mut full_runner = Runner::new(&full, config).unwrap();
    let mut ct = ComputedTorqueAutopilot::new(&full, ComputedTorqueGains::thesis(), true).unwrap();
    g.bench_function("ct_quintic_route_6_thrusters", |b| {
        b.iter(|| {
            full_runner
                .run_into(black_box(&x0), &route, &mut ct, &NoDisturbance, &mut log)
                .unwrap()
        })
    });

    // Monte-Carlo style batches: 16 PID hover runs from different start depths.
    let cases: Vec<f64> = (0..16).map(|i| 0.1 * i as f64).collect();
    let one = |log: &mut SimLog, &dz: &f64| {
        let mut x = EulerState::zeros();
        x[2] = dz;
        let mut pid = PidAutopilot::new(&v, PidAutopilotConfig::thesis_for(&v)?)?;
        Runner::new(&v, config)?.run_into(
            &x,
            &HoldPose(Vec6::zeros()),
            &mut pid,
            &NoDisturbance,
            log,
        )
    };
    g.sample_size(10);
    for (name, parallel) in [("batch16_serial", false), ("batch16_parallel", true)] {
        g.bench_function(name, |b| {
            b.iter(|| run_batch(black_box(&cases), parallel, one))
        });
    }
    g.finish();
}

fn bench_monte_carlo(c: &mut Criterion) {
    let v = balloon1();
    let params = UncertainParams {
        mass: Spread::Normal { rel_sigma: 0.01 },
        buoyancy: Spread::Normal { rel_sigma: 0.01 },
        damping: Spread::Uniform {
            rel_half_width: 0.3,
        },
        cg_z: Spread::Normal { rel_sigma: 0.05 },
        moment: MomentSpread::UniformSphere { magnitude_am2: 1.0 },
        ..Default::default()
    };
    let spec = MonteCarloSpec::new(params, 16, 2026);
    let config = SimConfig::ten_hz(40.0);
    let pid_config = PidAutopilotConfig::thesis_for(&v).unwrap();
    let one = |log: &mut SimLog, vehicle: &Vehicle, m: Vec3| {
        let mut pid = PidAutopilot::new(&v, pid_config)?;
        let dist = |_t: f64, eta: &Vec6, _nu: &Vec6| -> Result<Vec6, DisturbanceError> {
            let b = body_to_ned(eta[3], eta[4], eta[5]).transpose() * Vec3::new(0.002, 0.0, 0.0);
            let t = m.cross(&b);
            Ok(Vec6::new(0.0, 0.0, 0.0, t.x, t.y, t.z))
        };
        let target = Vec6::new(1.0, 0.0, -0.5, 0.0, 0.0, 0.0);
        Runner::new(vehicle, config)?.run_into(
            &EulerState::zeros(),
            &HoldPose(target),
            &mut pid,
            &dist,
            log,
        )
    };
    let mut g = c.benchmark_group("monte_carlo");
    g.sample_size(10);
    for (name, parallel) in [("mc16_40s_serial", false), ("mc16_40s_parallel", true)] {
        g.bench_function(name, |b| {
            b.iter(|| run_monte_carlo(black_box(&spec), &v, Vec3::zeros(), parallel, one).unwrap())
        });
    }
    g.finish();
}

/// The feasibility model on 65 536 points of a synthetic field (single thread and the
/// rayon batch): the per-point cost behind `fluxmap feasibility`.
fn bench_feasibility(c: &mut Criterion) {
    use fluxmap::blimp::feasibility::{FeasibilityModel, FeasibilityParams};
    use fluxmap::math::{Mat3, Vec3};
    let model = FeasibilityModel::new(
        &balloon1(),
        FeasibilityParams {
            moment_max_am2: 1.414,
            fixed_moment_body_am2: Vec3::zeros(),
            tilt_max_rad: 10f64.to_radians(),
            drift_max_m_s: 0.1,
            yaw_rad: 0.0,
        },
    )
    .unwrap();
    let n = 65_536;
    let b: Vec<Vec3> = (0..n)
        .map(|i| Vec3::new(1e-3 * (i % 7) as f64, 0.02, -1e-3 * (i % 5) as f64))
        .collect();
    let g: Vec<Mat3> = (0..n)
        .map(|i| Mat3::from_fn(|r, k| 1e-4 * ((i + 3 * r + k) % 11) as f64))
        .collect();
    let mut group = c.benchmark_group("feasibility_65536_points");
    group.sample_size(20);
    group.bench_function("serial_ratios", |bench| {
        let mut out = [0.0; 6];
        bench.iter(|| {
            for (b, g) in b.iter().zip(&g) {
                model.ratios(black_box(b), black_box(g), &mut out);
            }
            out[0]
        })
    });
    group.bench_function("evaluate_batch", |bench| {
        bench.iter(|| model.evaluate_batch(black_box(&b), black_box(&g)))
    });
    group.finish();
}

/// The target case, as `fluxmap simulate` flies it ([`fly_into`]): the shipped
/// lifted 400 s thesis route (balloon 1, PID autopilot at 10 Hz, 4 RK4 substeps) in a
/// tricubic FCC-hh map on the default `fluxmap fieldmap` grid (81 × 73 × 181, built here
/// from fields/fcc-hh.toml), the body-moment wrench looked up at every integrator stage
/// (m = 1e-3 A·m², the run survives). Real-time factor = 400 s / time.
fn bench_route_in_map(c: &mut Criterion) {
    use fluxmap::blimp::scenario::fly_into;
    use fluxmap::field::grid::{Axis, Grid3};
    use fluxmap::field::interp::FieldMap;
    let root = env!("CARGO_MANIFEST_DIR");
    let sc = fluxmap::io::files::scenario_toml::load_scenario(
        format!("{root}/scenarios/pid-400s-lifted-m1e-3.toml").as_ref(),
    )
    .unwrap();
    let (source, _) = fluxmap::io::files::source_toml::load_source_model(
        format!("{root}/fields/fcc-hh.toml").as_ref(),
    )
    .unwrap();
    let grid = Grid3::new(
        Axis::new(-20.0, 20.0, 81).unwrap(),
        Axis::new(-16.0, 20.0, 73).unwrap(),
        Axis::new(-45.0, 45.0, 181).unwrap(),
    )
    .unwrap();
    let map = FieldMap::from_source(grid, &source);
    let load = sc.magnetic_load();
    let mut log = SimLog::new();
    let mut g = c.benchmark_group("blimp_400s_10Hz_map");
    g.sample_size(20);
    g.bench_function("pid_lifted_route_fcc_map", |b| {
        b.iter(|| {
            fly_into(
                black_box(&sc),
                &sc.vehicle,
                load.as_ref(),
                Some(&map),
                &mut log,
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(
    benches,
    bench_runs,
    bench_route_in_map,
    bench_monte_carlo,
    bench_feasibility
);
criterion_main!(benches);
