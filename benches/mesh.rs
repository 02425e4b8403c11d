//! Mesher throughput: the 2-D motor-like model at ≈10⁴, 10⁵ and 10⁶ triangles, and the
//! 3-D coaxial mesh of the SPEC §4.2 default motor (meridian meshing + revolution) at
//! three sizes.
//!
//! `cargo bench --bench mesh` (one core; also prints triangles/s, tetrahedra/s and
//! quality).

#[path = "../tests/common/mesh.rs"]
mod common;
#[path = "../tests/common/mesh3d.rs"]
mod common3d;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fluxmap::mesh::{
    MeshOptions, MeshQuality, MeshQuality3d, mesh_geometry, mesh_geometry_report, revolve_meridian,
};
use std::hint::black_box;
use std::time::Instant;

/// Size scale factors of the 3-D motor (part sizes 1 mm × scale, near air 2 mm × scale).
const MOTOR3D: [(&str, f64); 3] = [("coarse", 2.0), ("medium", 1.0), ("fine", 0.7)];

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

fn bench_motor3d(c: &mut Criterion) {
    let mut group = c.benchmark_group("motor3d");
    for (name, s) in MOTOR3D {
        let model = common3d::spec_motor(s);
        let t0 = Instant::now();
        let mer = model.meridian().unwrap();
        let t1 = Instant::now();
        let m = revolve_meridian(&mer, model.n_phi()).unwrap();
        let t2 = Instant::now();
        let q = MeshQuality3d::of(&m);
        let total = (t2 - t0).as_secs_f64();
        println!(
            "motor3d {name}: n_phi {}, {} meridian triangles, {} tets, {} nodes, {:.3} s \
             ({:.2} M tets/s; meridian {:.3} s, revolve {:.3} s); dihedral {:.2}–{:.2}°, \
             radius ratio min {:.4} mean {:.4}",
            model.n_phi(),
            mer.triangles.len(),
            m.tets.len(),
            m.nodes.len(),
            total,
            m.tets.len() as f64 / total / 1e6,
            (t1 - t0).as_secs_f64(),
            (t2 - t1).as_secs_f64(),
            q.min_dihedral_deg,
            q.max_dihedral_deg,
            q.min_radius_ratio,
            q.mean_radius_ratio
        );
        group.throughput(Throughput::Elements(m.tets.len() as u64));
        group.sample_size(10);
        group.bench_with_input(BenchmarkId::from_parameter(name), &model, |b, model| {
            b.iter(|| black_box(model.mesh().unwrap().tets.len()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench, bench_motor3d);
criterion_main!(benches);
