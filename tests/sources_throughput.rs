//! Quick single-thread throughput measurement of `SourceModel` (B + G) for the three FCC-hh
//! solenoids at random cavern points outside the windings. Prints points/second; asserts
//! nothing about timing (only that the values are finite). Run:
//! `cargo test --release --test sources_throughput -- --nocapture`.

use fluxmap::math::{FieldSample, FieldSource, Vec3};
use fluxmap::sources::{SourceModel, ThickSolenoid};
use std::time::Instant;

fn coil(z: f64, r_in: f64, r_out: f64, length: f64) -> ThickSolenoid {
    ThickSolenoid {
        name: "c".into(),
        center: Vec3::new(0.0, 0.0, z),
        axis: Vec3::z(),
        inner_radius: r_in,
        outer_radius: r_out,
        length,
        current_density: ThickSolenoid::current_density_for_central_field(r_in, r_out, length, 4.0),
    }
}

fn fcc() -> SourceModel {
    SourceModel {
        solenoids: vec![
            coil(0.0, 5.45, 6.0, 19.0),
            coil(14.0, 2.80, 3.07, 3.4),
            coil(-14.0, 2.80, 3.07, 3.4),
        ],
        ..Default::default()
    }
}

/// Deterministic uniform points in |x|,|y| ≤ 15, |z| ≤ 33 outside every winding.
fn cavern_points(n: usize, model: &SourceModel) -> Vec<Vec3> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut pts = Vec::with_capacity(n);
    while pts.len() < n {
        let p = Vec3::new(
            30.0 * next() - 15.0,
            30.0 * next() - 15.0,
            66.0 * next() - 33.0,
        );
        let inside = model.solenoids.iter().any(|s| {
            let q = p - s.center;
            let rho = q.x.hypot(q.y);
            rho >= s.inner_radius && rho <= s.outer_radius && q.z.abs() <= 0.5 * s.length
        });
        if !inside {
            pts.push(p);
        }
    }
    pts
}

#[test]
fn fcc_hh_throughput_single_thread() {
    let model = fcc();
    let n = 200_000;
    let pts = cavern_points(n, &model);
    let mut out = vec![FieldSample::ZERO; n];
    // warm-up (GL tables, caches)
    model.accumulate_field(&pts[..1000], &mut out[..1000]);
    // best of 5 repetitions (the machine may be shared: the best is the least disturbed)
    let mut times = vec![];
    for _ in 0..5 {
        out.iter_mut().for_each(|o| *o = FieldSample::ZERO);
        let t = Instant::now();
        model.accumulate_field(&pts, &mut out);
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let dt = times[0];
    eprintln!("repetition times (s): {times:.3?}");
    assert!(
        out.iter()
            .all(|o| o.b.iter().chain(o.g.iter()).all(|v| v.is_finite()) && !o.on_source)
    );
    let bmax = out.iter().map(|o| o.b.norm()).fold(0.0, f64::max);
    eprintln!(
        "FCC-hh 3 coils, B+G, single thread, best of 5: {n} points in {dt:.3} s = {:.0} points/s ({:.2} µs/point), max |B| {bmax:.3} T",
        n as f64 / dt,
        1e6 * dt / n as f64
    );
}
