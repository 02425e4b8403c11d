//! Monte-Carlo measurement (validation/blimp.md#monte-carlo-runs): N runs of the lifted 400 s thesis route
//! (scenarios/pid-400s-lifted.toml: balloon 1, PID autopilot tuned on the nominal vehicle) in
//! the FCC-hh field map, each with a drawn vehicle and a body moment of fixed |m| and random
//! orientation, on the rayon pool; prints the wall time, the failures and the bands.
//!
//! Run: `RAYON_NUM_THREADS=1 cargo run --release --example monte_carlo_400s -- [N] [MAP.h5] [|m|]
//! [euler|quaternion]` (defaults 1000, cavern-field.h5, 1e-3 A·m², euler). Compare RAYON_NUM_THREADS=1 and 2 for
//! the speed-up; the reported numbers are identical for any thread count.

use std::time::Instant;

use fluxmap::blimp::magnetic::MagneticLoad;
use fluxmap::blimp::scenario::{MonteCarloSettings, Scenario, monte_carlo};
use fluxmap::blimp::sim::monte_carlo::{
    DISTURBANCE_TORQUE, MAX_COMMAND, MomentSpread, POSITION_ERROR, UncertainParams, draw_case,
};
use fluxmap::blimp::sim::runner::Attitude;
use fluxmap::math::Vec3;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cases: usize = args.first().map_or(1000, |s| s.parse().expect("N"));
    let map_path = args.get(1).cloned().unwrap_or("cavern-field.h5".into());
    let magnitude: f64 = args.get(2).map_or(1e-3, |s| s.parse().expect("|m|"));
    let attitude = match args.get(3).map(String::as_str) {
        None | Some("euler") => Attitude::Euler,
        Some("quaternion") => Attitude::Quaternion,
        Some(other) => panic!("attitude must be euler or quaternion, got {other}"),
    };
    let root = env!("CARGO_MANIFEST_DIR");
    let sc = fluxmap::io::files::scenario_toml::load_scenario(
        format!("{root}/scenarios/pid-400s-lifted.toml").as_ref(),
    )
    .expect("shipped scenario");
    let map = fluxmap::io::files::field_map::read_field_map(&map_path)
        .expect("field map")
        .into_field_map()
        .expect("valid map");
    let params = UncertainParams::typical(MomentSpread::UniformSphere {
        magnitude_am2: magnitude,
    });
    // The scenario with the attitude chosen and the study's draws: moments of |m| in any
    // direction about a zero nominal one.
    let sc = Scenario {
        attitude,
        body_moment_am2: Some(Vec3::zeros()),
        monte_carlo: MonteCarloSettings {
            seed: 2026,
            params,
            percentiles: vec![5.0, 50.0, 95.0],
        },
        ..sc
    };
    let nominal = &sc.vehicle;
    let route = &sc.route;
    let spec = sc.monte_carlo.spec(cases);
    println!(
        "{cases} cases × {} s, seed {}, rayon threads {}, |m| = {magnitude} A·m², {attitude:?} \
         attitude, map {map_path}",
        route.duration(),
        spec.seed,
        rayon::current_num_threads()
    );
    println!("spreads: {params:?}");
    let start = Instant::now();
    let load = MagneticLoad::BodyMoment(Vec3::zeros());
    let report = monte_carlo(&sc, Some(&load), Some(&map), cases).expect("study");
    let wall = start.elapsed().as_secs_f64();
    println!(
        "wall time {wall:.2} s ({:.2} ms per run); {} succeeded, {} failed",
        1e3 * wall / cases as f64,
        report.runs.len(),
        report.failures.len()
    );
    for f in report.failures.iter().take(5) {
        let c = draw_case(&spec, nominal, &Vec3::zeros(), f.index).expect("drawn before");
        println!(
            "  failed case {}: {}\n    factors {:?}, m = {:?} A·m²",
            f.index, f.message, c.factors, c.moment_am2
        );
    }
    // Which draws fail: mean net weight W − B and factors, failed vs succeeded cases.
    let net = |i: usize| {
        let c = draw_case(&spec, nominal, &Vec3::zeros(), i).expect("drawn before");
        let f = c.factors;
        (
            c.vehicle.weight_n() - c.vehicle.buoyancy_n(),
            [
                f.mass,
                f.buoyancy,
                f.damping,
                f.added_mass,
                f.cg_z,
                f.max_thrust,
            ],
        )
    };
    for (label, idx) in [
        (
            "failed",
            report.failures.iter().map(|f| f.index).collect::<Vec<_>>(),
        ),
        ("succeeded", report.runs.iter().map(|r| r.index).collect()),
    ] {
        if idx.is_empty() {
            continue;
        }
        let n = idx.len() as f64;
        let (mut w, mut f) = (0.0, [0.0; 6]);
        for &i in &idx {
            let (wi, fi) = net(i);
            w += wi / n;
            for k in 0..6 {
                f[k] += fi[k] / n;
            }
        }
        println!(
            "  {label} ({}): mean W − B {w:.4} N; mean factors mass {:.4}, buoyancy {:.4}, \
             damping {:.4}, added mass {:.4}, z_G {:.4}, T_max {:.4}",
            idx.len(),
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            f[5]
        );
    }
    println!("per-run summaries, percentiles {:?}:", report.percentiles);
    for d in &report.summary_distributions {
        println!("  {:28} {:?}", d.name, d.values);
    }
    for name in [POSITION_ERROR, MAX_COMMAND, DISTURBANCE_TORQUE] {
        let b = report.band(name).expect("band");
        println!("band {name} (p5 / p50 / p95):");
        for t in [0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 350.0, 400.0] {
            let k = (t / sc.dt_s).round() as usize;
            if k < report.t.len() {
                println!(
                    "  t = {:5.1} s: {:.4e} / {:.4e} / {:.4e}",
                    report.t[k], b.values[0][k], b.values[1][k], b.values[2][k]
                );
            }
        }
    }
}
