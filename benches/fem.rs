//! FEM core benchmarks (criterion): DOF-map/pattern setup, Jacobian+residual assembly,
//! symbolic (AMD and nested dissection) and numeric sparse Cholesky, triangular solve, the
//! multigrid hierarchy (set-up, refresh for a new Jacobian, one CG solve to 1e-10), and a
//! complete nonlinear Newton solve, on a planar E-core (saturating steel, air gap) on a uniform
//! structured mesh; and the 3-D scalar-potential set-up and Jacobian+residual assembly (P1 and
//! P2) on a structured cube with a saturating steel core.
//!
//! Default: ≈10⁵ DOFs (P1 and P2). Set `FEM_BENCH_LARGE=1` to add ≈10⁶ DOFs.
//! `cargo bench --bench fem`

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, criterion_group, criterion_main};
use fluxmap::fem::amg::{Amg, AmgOptions};
use fluxmap::fem::sparse::Ordering;
use fluxmap::fem::three;
use fluxmap::fem::{
    BhCurve, Discretization, MagnetostaticSolver, NewtonSystem, Order, Problem, SolveOptions,
    SparseCholesky, testmesh,
};
use fluxmap::math::Vec3;
use fluxmap::mesh::Mesh2d;
use std::hint::black_box;
use std::sync::Arc;

fn steel() -> Arc<BhCurve> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/steel_bh.csv");
    let text = std::fs::read_to_string(p)
        .unwrap_or_else(|_| "0,0\n100,0.8\n300,1.2\n1000,1.5\n5000,1.75\n60000,2.1\n".into());
    Arc::new(BhCurve::from_csv_str(&text).expect("B-H table"))
}

fn ecore(h: f64) -> Mesh2d {
    testmesh::ecore(&[h; 7], &[h; 7])
}

fn problem(order: Order) -> Problem {
    testmesh::ecore_problem(order, 1000.0, steel())
}

fn bench_size(c: &mut Criterion, label: &str, order: Order, h: f64, full_newton: bool) {
    let mesh = ecore(h);
    let prob = problem(order);
    let disc = Discretization::new(&mesh, &prob).expect("discretization");
    let nf = disc.n_free();
    let pattern = disc.pattern().expect("pattern").clone();
    let mut g = c.benchmark_group(format!("fem_{label}_{order:?}_{nf}dofs"));
    g.sample_size(10);
    g.bench_function("setup", |b| {
        b.iter(|| black_box(Discretization::new(&mesh, &prob).expect("setup").n_free()))
    });
    // State: a fixed nonzero potential so that the iron is partly saturated.
    let free: Vec<f64> = disc
        .free_dofs()
        .iter()
        .map(|&d| {
            let p = disc.space().dof_coords()[d];
            0.1 * (1.0 - p[0] * p[0]) * (1.0 - p[1] * p[1]) * (3.0 * p[0]).sin()
        })
        .collect();
    let u = disc.expand(&free);
    let (r, vals) = bench_assembly(&mut g, &disc, &u);
    g.bench_function("cholesky_symbolic", |b| {
        b.iter(|| {
            black_box(
                SparseCholesky::analyze(&pattern, 0)
                    .expect("analyze")
                    .factor_nnz(),
            )
        })
    });
    g.bench_function("cholesky_symbolic_nested_dissection", |b| {
        b.iter(|| {
            black_box(
                SparseCholesky::analyze_with(&pattern, 0, Ordering::NestedDissection)
                    .expect("analyze")
                    .factor_nnz(),
            )
        })
    });
    let first = disc.coarse_prolongation().expect("prolongation");
    g.bench_function("multigrid_setup", |b| {
        b.iter(|| {
            let amg = Amg::new(
                &pattern,
                black_box(&vals),
                first.clone(),
                AmgOptions::default(),
            );
            black_box(amg.expect("multigrid").bytes())
        })
    });
    let mut amg =
        Amg::new(&pattern, &vals, first.clone(), AmgOptions::default()).expect("multigrid");
    g.bench_function("multigrid_refresh", |b| {
        b.iter(|| amg.refresh(black_box(&vals)).expect("refresh"))
    });
    let target = 1e-10 * r.iter().map(|x| x * x).sum::<f64>().sqrt();
    g.bench_function("multigrid_pcg_1e-10", |b| {
        b.iter(|| {
            let mut x = vec![0.0; nf];
            let o = amg.pcg(black_box(&r), &mut x, target, 500).expect("pcg");
            assert!(o.converged);
            black_box(o.iterations)
        })
    });
    let mut chol = SparseCholesky::analyze(&pattern, 0).expect("analyze");
    g.bench_function("cholesky_numeric", |b| {
        b.iter(|| chol.factorize(black_box(&vals)).expect("factorize"))
    });
    let mut rhs = r.clone();
    g.bench_function("triangular_solve", |b| {
        b.iter(|| {
            rhs.copy_from_slice(&r);
            chol.solve_in_place(black_box(&mut rhs)).expect("solve")
        })
    });
    if full_newton {
        g.bench_function("newton_solve_total", |b| {
            b.iter(|| {
                let mut s = MagnetostaticSolver::new(&mesh, &prob).expect("solver");
                black_box(
                    s.solve(&SolveOptions::default())
                        .expect("newton")
                        .newton
                        .iterations,
                )
            })
        });
    }
    g.finish();
}

/// Residual+Jacobian and residual-only assembly of `system` at `u`; returns the residual and
/// the Jacobian values.
fn bench_assembly(
    g: &mut BenchmarkGroup<'_, WallTime>,
    system: &impl NewtonSystem,
    u: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let mut r = vec![0.0; system.n_free()];
    let mut vals = vec![0.0; system.pattern().expect("pattern").nnz()];
    g.bench_function("assembly_residual_jacobian", |b| {
        b.iter(|| {
            system
                .evaluate(black_box(u), &mut r, Some(&mut vals))
                .expect("assembly")
        })
    });
    g.bench_function("assembly_residual_only", |b| {
        b.iter(|| {
            system
                .evaluate(black_box(u), &mut r, None)
                .expect("assembly")
        })
    });
    (r, vals)
}

/// 3-D set-up and assembly on the cube `[−1, 1]³` with `n` cells per side, steel in
/// `|x|∞ < 0.4`, at a state that saturates part of the steel.
fn bench_3d(c: &mut Criterion, order: Order, n: usize) {
    let mesh = fluxmap::fem::three::testmesh::box_mesh(n, 1.0, 0.4);
    let prob = three::Problem::new(order, "outer")
        .region("inner", three::Material::Nonlinear(steel()))
        .region("air", three::Material::Air)
        .applied_field(Vec3::new(0.0, 0.0, 1.0));
    let disc = three::Discretization::new(&mesh, &prob).expect("discretization");
    let nf = disc.n_free();
    let mut g = c.benchmark_group(format!("fem3d_{order:?}_{nf}dofs"));
    g.sample_size(10);
    g.bench_function("setup", |b| {
        b.iter(|| {
            black_box(
                three::Discretization::new(&mesh, &prob)
                    .expect("setup")
                    .n_free(),
            )
        })
    });
    let h = disc.applied_h();
    let x = disc.space().dof_coords();
    let free: Vec<f64> = disc
        .free_dofs()
        .map(|(d, _)| {
            let p = x[d];
            -h.dot(&p) * (1.0 + 0.1 * (3.0 * p[0]).sin())
        })
        .collect();
    bench_assembly(&mut g, &disc, &disc.expand(&free));
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_3d(c, Order::P1, 24);
    bench_3d(c, Order::P2, 16);
    bench_size(c, "1e5", Order::P1, 2.0 / 316.0, true);
    bench_size(c, "1e5", Order::P2, 2.0 / 158.0, true);
    if std::env::var_os("FEM_BENCH_LARGE").is_some() {
        bench_size(c, "1e6", Order::P1, 2.0 / 1000.0, false);
        bench_size(c, "1e6", Order::P2, 2.0 / 500.0, false);
    }
}

criterion_group!(fem_benches, benches);
criterion_main!(fem_benches);
