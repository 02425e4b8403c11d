//! One linear 3-D motor system, exported and solved by fluxmap's multigrid-preconditioned CG
//! (issue 12 item 5: the peer of `validation/petsc_gamg.py`).
//!
//! `cargo run --release --example system_export -- --order p1|p2 --h MM [--out DIR]`
//!
//! The motor of `meshes/motor-cst.toml` (geometry, magnet, mesh settings; `--h` replaces its
//! element size) with the cover's B–H curve replaced by a linear μr 1000 and an applied
//! field of 0.3 T along mesh x. The system is the one the Newton driver solves for a linear
//! problem: `A = J` on the free DOFs, `b = −R(u_D)` (residual at the Dirichlet lift), solved
//! from zero to `‖b − A x‖₂ ≤ ½·1e-10 ‖b‖₂` (½ the default Newton tolerance, as
//! `LinearSolver::Multigrid` does for linear systems) with the hierarchy of the solver
//! (`NewtonSystem::multigrid_options` and `coarse_prolongation`: P1 level first for P2).
//!
//! With `--out DIR` writes little-endian `.npy` files: `indptr.npy` (i8, n + 1),
//! `indices.npy` (i4), `data.npy` (f8) — the FULL symmetric matrix in CSR, both triangles,
//! column indices sorted — and `b.npy`, `x.npy` (fluxmap's solution), `f8`, n each.
//! Prints one JSON line: sizes, set-up and solve seconds, iterations, residuals,
//! preconditioner bytes and the process's peak RSS (`VmHWM`).
use fluxmap::fem::amg::Amg;
use fluxmap::fem::three;
use fluxmap::fem::{NewtonSystem, Order, SolveOptions};
use fluxmap::io::files::motor3d_toml::{SweepOverrides, load_motor3d};
use fluxmap::math::{MU0, Vec3};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// `/proc/self/status` field in bytes (`VmHWM`, `VmRSS`).
fn status_bytes(key: &str) -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(':'))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .map_or(0, |kb| kb * 1024)
}

/// Write a 1-D `.npy` (format 1.0) of `n` little-endian items of type `descr`.
fn write_npy(
    path: &Path,
    descr: &str,
    n: usize,
    bytes: impl Iterator<Item = [u8; 8]>,
    width: usize,
) {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({n},), }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut w = std::io::BufWriter::new(std::fs::File::create(path).expect("create .npy"));
    w.write_all(b"\x93NUMPY\x01\x00").unwrap();
    w.write_all(&(header.len() as u16).to_le_bytes()).unwrap();
    w.write_all(header.as_bytes()).unwrap();
    for b in bytes {
        w.write_all(&b[..width]).unwrap();
    }
    w.flush().unwrap();
}

fn f8(path: &Path, v: &[f64]) {
    write_npy(path, "<f8", v.len(), v.iter().map(|x| x.to_le_bytes()), 8);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: &str| {
        let i = args.iter().position(|a| a == k)?;
        args.get(i + 1).cloned()
    };
    let order = match arg("--order").as_deref() {
        Some("p2") | Some("2") => Order::P2,
        _ => Order::P1,
    };
    let h_mm: f64 = arg("--h").map_or(1.5, |s| s.parse().expect("--h MM"));
    let out = arg("--out");

    let t = Instant::now();
    let overrides = SweepOverrides {
        order: Some(if order == Order::P2 { 2 } else { 1 }),
        mesh_size_mm: Some(h_mm),
        ..SweepOverrides::default()
    };
    let spec = load_motor3d(Path::new("meshes/motor-cst.toml"), &overrides).expect("motor");
    let geometry = &spec.geometries[0];
    let mesh = geometry.mesh().expect("mesh");
    let mesh_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mag = &spec.magnetics;
    let br = MU0 * mag.magnet_mu_r * mag.magnet_hc;
    let mut p = three::Problem::new(order, "outer")
        .region(
            "magnet",
            three::Material::Magnet {
                mu_r: mag.magnet_mu_r,
                br: Vec3::new(-br, 0.0, 0.0),
            },
        )
        .region("air", three::Material::Air)
        .applied_field(Vec3::new(0.3, 0.0, 0.0));
    for c in geometry.cover_regions() {
        p = p.region(c, three::Material::Linear { mu_r: 1000.0 });
    }
    let disc = three::Discretization::new(&mesh, &p).expect("discretization");
    drop(mesh);
    let n = disc.n_free();
    let pattern = disc.pattern().expect("free DOFs");
    let mut values = vec![0.0; pattern.nnz()];
    let mut b = vec![0.0; n];
    let lift = disc.expand(&vec![0.0; n]);
    disc.evaluate(&lift, &mut b, Some(&mut values))
        .expect("assembly");
    b.iter_mut().for_each(|v| *v = -*v);
    let assembly_s = t.elapsed().as_secs_f64();

    // Set-up as `NewtonState::setup_multigrid` times it: first prolongator + hierarchy.
    let rss_before = status_bytes("VmRSS");
    let t = Instant::now();
    let first = disc.coarse_prolongation().expect("P1 in P2");
    let mut amg = Amg::new(pattern, &values, first, disc.multigrid_options()).expect("AMG");
    let setup_s = t.elapsed().as_secs_f64();
    let rss_setup = status_bytes("VmRSS").saturating_sub(rss_before);
    drop(values);

    let tol = 0.5 * SolveOptions::default().tolerance;
    let b_norm = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut x = vec![0.0; n];
    let t = Instant::now();
    let o = amg.pcg(&b, &mut x, tol * b_norm, 500).expect("PCG");
    let solve_s = t.elapsed().as_secs_f64();
    let a = amg.matrix();
    let mut r = vec![0.0; n];
    a.residual(&b, &x, &mut r);
    let true_rel = r.iter().map(|v| v * v).sum::<f64>().sqrt() / b_norm;

    if let Some(dir) = &out {
        let dir = Path::new(dir);
        std::fs::create_dir_all(dir).expect("output directory");
        let mut ptr = Vec::with_capacity(n + 1);
        ptr.push(0i64);
        for i in 0..n {
            ptr.push(ptr[i] + a.row(i).0.len() as i64);
        }
        write_npy(
            &dir.join("indptr.npy"),
            "<i8",
            n + 1,
            ptr.iter().map(|v| v.to_le_bytes()),
            8,
        );
        let cols = (0..n).flat_map(|i| a.row(i).0.iter().map(|&c| u64::from(c).to_le_bytes()));
        write_npy(&dir.join("indices.npy"), "<i4", a.nnz(), cols, 4);
        let vals = (0..n).flat_map(|i| a.row(i).1.iter().map(|v| v.to_le_bytes()));
        write_npy(&dir.join("data.npy"), "<f8", a.nnz(), vals, 8);
        f8(&dir.join("b.npy"), &b);
        f8(&dir.join("x.npy"), &x);
    }
    let json = serde_json::json!({
        "solver": "fluxmap SA-AMG + CG",
        "order": if order == Order::P2 { "p2" } else { "p1" },
        "h_mm": h_mm,
        "threads": rayon::current_num_threads(),
        "unknowns": n,
        "nnz_full": a.nnz(),
        "mesh_s": mesh_s,
        "assembly_s": assembly_s,
        "setup_s": setup_s,
        "solve_s": solve_s,
        "iterations": o.iterations,
        "converged": o.converged,
        "rel_residual": o.residual_norm / b_norm,
        "true_rel_residual": true_rel,
        "tolerance": tol,
        "levels": amg.level_orders(),
        "operator_complexity": amg.operator_complexity(),
        "preconditioner_bytes": amg.bytes(),
        "fine_matrix_bytes": a.bytes(),
        // Beyond the finest matrix and its refresh map (16 B per upper entry, csr.rs).
        "hierarchy_bytes": amg.bytes() - a.bytes() - 16 * pattern.nnz(),
        "setup_rss_increase_bytes": rss_setup,
        "peak_rss_bytes": status_bytes("VmHWM"),
        "export_dir": out,
    });
    println!("{json}");
}
