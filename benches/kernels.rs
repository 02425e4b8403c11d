//! Criterion benchmarks of the field kernels and of the FCC-hh source model (B + Jacobian).
//!
//! `cargo bench --bench kernels`. The side-by-side comparison with magpylib is
//! `validation/bench_vs_magpylib.py` (same machine, same run).

#[path = "../tests/common/field.rs"]
mod field_common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

use field_common::cavern_points;
use fluxmap::field::batch::evaluate_parallel;
use fluxmap::io::files::source_toml::{FCC_HH_TOML, parse_source_model};
use fluxmap::math::{FieldSample, FieldSource, Vec3};
use fluxmap::sources::{
    CircularLoop, cuboid_field_and_jacobian, cylinder_field_and_jacobian,
    dipole_field_and_jacobian, loop_field_and_jacobian, segment_field_and_jacobian,
    sphere_field_and_jacobian, thick_solenoid_field_and_jacobian,
};

fn kernels(c: &mut Criterion) {
    let model = parse_source_model(FCC_HH_TOML, "fcc-hh.toml").unwrap();
    let main = &model.solenoids[0];
    let mut g = c.benchmark_group("kernel");
    for (label, p) in [
        ("solenoid_far_30m", Vec3::new(20.0, 10.0, 20.0)),
        ("solenoid_near_0.1m", Vec3::new(6.1, 0.0, 3.0)),
        ("solenoid_inside_winding", Vec3::new(5.7, 0.0, 3.0)),
        ("solenoid_bore", Vec3::new(2.0, 1.0, 3.0)),
    ] {
        g.bench_function(label, |b| {
            b.iter(|| thick_solenoid_field_and_jacobian(main, black_box(&p)))
        });
    }
    let lp = CircularLoop {
        name: "l".into(),
        center: Vec3::zeros(),
        axis: Vec3::z(),
        radius: 1.0,
        current: 1.0,
    };
    g.bench_function("loop", |b| {
        b.iter(|| loop_field_and_jacobian(&lp, black_box(&Vec3::new(0.7, 0.2, 0.4))))
    });
    let (a, e) = (Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 0.0, 1.0));
    g.bench_function("segment", |b| {
        b.iter(|| segment_field_and_jacobian(&a, &e, 1.0, black_box(&Vec3::new(0.3, 0.1, 0.2))))
    });
    let m = Vec3::new(0.0, 0.0, 1.0);
    g.bench_function("dipole", |b| {
        b.iter(|| {
            dipole_field_and_jacobian(&Vec3::zeros(), &m, black_box(&Vec3::new(0.3, 0.1, 0.2)))
        })
    });
    // permanent magnets (B + Jacobian per point; 20 mm magnets, J = 1.2 T)
    let dims = Vec3::new(0.02, 0.02, 0.01);
    let j = Vec3::new(0.3, -0.2, 1.2);
    for (label, p) in [
        ("near_5mm", Vec3::new(0.013, 0.004, 0.007)),
        ("inside", Vec3::new(0.003, -0.002, 0.001)),
        ("far_1m", Vec3::new(0.6, -0.5, 0.6)),
    ] {
        g.bench_function(format!("cuboid_{label}"), |b| {
            b.iter(|| cuboid_field_and_jacobian(&dims, &j, black_box(&p)))
        });
        g.bench_function(format!("cylinder_axial_{label}"), |b| {
            b.iter(|| cylinder_field_and_jacobian(0.02, 0.01, &Vec3::z(), black_box(&p)))
        });
        g.bench_function(format!("cylinder_tilted_{label}"), |b| {
            b.iter(|| cylinder_field_and_jacobian(0.02, 0.01, &j, black_box(&p)))
        });
        g.bench_function(format!("sphere_{label}"), |b| {
            b.iter(|| sphere_field_and_jacobian(0.02, &j, black_box(&p)))
        });
    }
    g.finish();

    let n = 20_000;
    let pts = cavern_points(n, &model, 0x9E37_79B9_7F4A_7C15);
    let mut out = vec![FieldSample::ZERO; n];
    let mut g = c.benchmark_group("fcc_hh_cavern_points");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_with_input(BenchmarkId::new("serial", n), &pts, |b, pts| {
        b.iter(|| {
            out.fill(FieldSample::ZERO);
            model.accumulate_field(pts, &mut out)
        })
    });
    g.bench_with_input(BenchmarkId::new("rayon", n), &pts, |b, pts| {
        b.iter(|| evaluate_parallel(&model, pts, &mut out))
    });
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
