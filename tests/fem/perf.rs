//! Timing report (ignored by default; run with
//! `cargo test --release --test fem perf:: -- --ignored --nocapture --test-threads 1`):
//! a planar E-core with saturated steel on a uniform structured mesh at ≈10⁵ and ≈10⁶ DOFs,
//! P1 and P2, with the phases timed separately (mesh, setup, assembly, symbolic and numeric
//! Cholesky, triangular solves) and the peak resident memory.

use fluxmap::fem::{self, BhCurve, Order, SolveOptions, testmesh};
use std::sync::Arc;
use std::time::Instant;

fn steel() -> Arc<BhCurve> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/steel_bh.csv");
    let text = std::fs::read_to_string(p).unwrap_or_else(|_| {
        // Coarse stand-in if the shared table is not beside the repository.
        "0,0\n100,0.8\n300,1.2\n1000,1.5\n5000,1.75\n60000,2.1\n".into()
    });
    Arc::new(BhCurve::from_csv_str(&text).unwrap())
}

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn ecore(h: f64) -> fluxmap::mesh::Mesh2d {
    testmesh::ecore(&[h; 7], &[h; 7])
}

fn run(order: Order, h: f64) {
    let t = Instant::now();
    let mesh = ecore(h);
    let t_mesh = t.elapsed().as_secs_f64();
    let p = testmesh::ecore_problem(order, 1000.0, steel());
    let t = Instant::now();
    let mut solver = fem::MagnetostaticSolver::new(&mesh, &p).unwrap();
    let t_setup = t.elapsed().as_secs_f64();
    let nf = solver.discretization().n_free();
    let nnz = solver.discretization().pattern().unwrap().nnz();
    let t = Instant::now();
    let sol = solver.solve(&SolveOptions::default()).unwrap();
    let t_solve = t.elapsed().as_secs_f64();
    let tm = &sol.timings;
    let it = sol.newton.iterations;
    let hist: Vec<String> = sol
        .newton
        .residual_history
        .iter()
        .map(|v| format!("{v:.1e}"))
        .collect();
    eprintln!(
        "{order:?} h = {h}: {} triangles, {nf} free DOFs, nnz(upper) {nnz}\n  mesh {t_mesh:.2} s, setup {t_setup:.2} s, \
         Newton {it} iterations in {t_solve:.2} s: assembly {:.2} s / {} evals ({:.3} s each), \
         symbolic {:.2} s, numeric {:.2} s / {} ({:.3} s each), solves {:.3} s ({:.4} s each)\n  \
         residuals [{}]\n  peak RSS {:.0} MiB",
        mesh.triangles.len(),
        tm.assembly,
        tm.n_assemblies,
        tm.assembly / tm.n_assemblies as f64,
        tm.symbolic,
        tm.numeric,
        tm.n_factorizations,
        tm.numeric / tm.n_factorizations as f64,
        tm.solve,
        tm.solve / it as f64,
        hist.join(", "),
        peak_rss_mib()
    );
}

#[test]
#[ignore]
fn timings_1e5_dofs() {
    run(Order::P1, 2.0 / 316.0);
    run(Order::P2, 2.0 / 158.0);
}

#[test]
#[ignore]
fn timings_1e6_dofs() {
    run(Order::P1, 2.0 / 1000.0);
    run(Order::P2, 2.0 / 500.0);
}
