//! Mesher throughput on the motor-like model at ≈10⁴, 10⁵ and 10⁶ triangles.
//!
//! `cargo bench --bench mesh` (one core; also prints triangles/s and quality).

#[path = "../tests/mesh_common.rs"]
mod common;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fluxmap::mesh::{MeshOptions, MeshQuality, mesh_geometry, mesh_geometry_report};
use std::hint::black_box;

/// Size scale factors giving ≈10⁴, 10⁵, 10⁶ triangles for the motor model.
const CASES: [(&str, f64); 3] = [("1e4", 2.4), ("1e5", 0.75), ("1e6", 0.24)];

fn bench(c: &mut Criterion) {
    let opts = MeshOptions::default();
    let mut group = c.benchmark_group("motor");
    for (name, s) in CASES {
        let g = common::motor(s, 1.0);
        let (m, t) = mesh_geometry_report(&g, &opts).unwrap();
        let q = MeshQuality::of(&m);
        println!(
            "motor {name}: {} triangles, {} nodes, min angle {:.2}°, {:.3} s ({:.2} M triangles/s; \
             prepare {:.3}, triangulate {:.3}, refine {:.3}, output {:.3})",
            m.triangles.len(),
            m.nodes.len(),
            q.min_angle_deg,
            t.total_s(),
            m.triangles.len() as f64 / t.total_s() / 1e6,
            t.prepare_s,
            t.triangulate_s,
            t.refine_s,
            t.output_s
        );
        group.throughput(Throughput::Elements(m.triangles.len() as u64));
        group.sample_size(10);
        group.bench_with_input(BenchmarkId::from_parameter(name), &g, |b, g| {
            b.iter(|| black_box(mesh_geometry(g, &opts).unwrap().triangles.len()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
