//! Throughput of B + Jacobian for a source file at points read from a raw little-endian
//! `f64` file (x, y, z per point), as used by `validation/bench_vs_magpylib.py`.
//!
//! `cargo run --release --example bench_points -- fields/fcc-hh.toml points.bin [REPEATS]`
//! prints one JSON line: points, best wall time over the repeats, points per second,
//! threads. Evaluation only; no I/O is timed.

use std::time::Instant;

use fluxmap::field::batch::evaluate_parallel;
use fluxmap::io::files::source_toml::load_source_model;
use fluxmap::math::{FieldSample, Vec3};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: bench_points SOURCE.toml POINTS.bin [REPEATS]");
        std::process::exit(2);
    }
    let (model, _) = load_source_model(args[1].as_ref()).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    });
    let raw = std::fs::read(&args[2]).expect("read points file");
    let v: Vec<f64> = raw
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let points: Vec<Vec3> = v
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    let repeats: usize = args.get(3).map_or(3, |s| s.parse().expect("REPEATS"));
    let mut out = vec![FieldSample::ZERO; points.len()];
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t = Instant::now();
        evaluate_parallel(&model, &points, &mut out);
        best = best.min(t.elapsed().as_secs_f64());
    }
    let checksum: f64 = out.iter().map(|s| s.b.z + s.g[(2, 2)]).sum();
    println!(
        "{{\"points\": {}, \"seconds\": {best}, \"points_per_second\": {}, \"threads\": {}, \"checksum\": {checksum}}}",
        points.len(),
        points.len() as f64 / best,
        rayon::current_num_threads()
    );
}
