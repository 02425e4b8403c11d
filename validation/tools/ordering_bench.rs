//! Fill-reducing ordering comparison for the direct Cholesky: AMD vs nested dissection on
//! the sparsity patterns of real models (factor entries, analysis and numeric
//! factorization times).
//!
//! `ordering_bench 2d MODEL.toml REFINE ORDER` (the `fluxmap fem2d` model, `--refine`,
//! `--order`) or `ordering_bench 3d H_MM ORDER` (the default 3-D motor geometry at mesh
//! size `H_MM` mm). `NUMERIC=0` skips the numeric factorizations (symbolic analysis only).
//!
//! The values are a diagonally dominant matrix on the model's pattern (off-diagonal −1,
//! diagonal = row count + 1): the LLᵀ factorization does no pivoting, so its cost depends
//! on the pattern and the ordering only, not on the values.
use fluxmap::fem::newton::NewtonSystem;
use fluxmap::fem::sparse::{CscPattern, Ordering, SparseCholesky};
use fluxmap::fem::three;
use fluxmap::fem::{Discretization, Order};
use fluxmap::io::files::fem2d_toml::load_fem2d_model;
use fluxmap::magnet::torque_sweep::MotorGeometry;
use fluxmap::math::Vec3;
use fluxmap::mesh::MeshOptions;
use fluxmap::study::fem2d::build_fem2d;
use std::time::Instant;

fn pattern_2d(model: &str, refine: f64, order: u32) -> CscPattern {
    let (mut spec, origin) = load_fem2d_model(std::path::Path::new(model)).unwrap();
    spec.order = order as _;
    for r in &mut spec.regions {
        r.mesh_size /= refine;
    }
    if let Some(o) = &mut spec.open_boundary {
        o.mesh_size /= refine;
    }
    let opts = MeshOptions {
        max_nodes: 50_000_000,
        ..MeshOptions::default()
    };
    let setup = build_fem2d(&spec, &origin, &opts).unwrap();
    println!("mesh: {} nodes", setup.mesh.nodes.len());
    let disc = Discretization::new(&setup.mesh, &setup.problem).unwrap();
    disc.pattern().unwrap().clone()
}

fn pattern_3d(h_mm: f64, order: u32) -> CscPattern {
    let mut g = MotorGeometry::spec_default();
    g.mesh_size = h_mm * 1e-3;
    let mesh = g.mesh().unwrap();
    println!("mesh: {} nodes, {} tets", mesh.nodes.len(), mesh.tets.len());
    let order = if order == 1 { Order::P1 } else { Order::P2 };
    let mut p = three::Problem::new(order, "outer")
        .region(
            "magnet",
            three::Material::Magnet {
                mu_r: 1.05,
                br: Vec3::new(-1.3, 0.0, 0.0),
            },
        )
        .region("air", three::Material::Air);
    for c in g.cover_regions() {
        p = p.region(c, three::Material::Linear { mu_r: 1000.0 });
    }
    let disc = three::Discretization::new(&mesh, &p).unwrap();
    NewtonSystem::pattern(&disc).unwrap().clone()
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(" ")
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let t = Instant::now();
    let pattern = match a.get(1).map(String::as_str) {
        Some("2d") => pattern_2d(&a[2], a[3].parse().unwrap(), a[4].parse().unwrap()),
        Some("3d") => pattern_3d(a[2].parse().unwrap(), a[3].parse().unwrap()),
        _ => panic!("usage: ordering_bench 2d MODEL REFINE ORDER | 3d H_MM ORDER"),
    };
    let numeric = std::env::var("NUMERIC").map_or(true, |v| v != "0");
    println!(
        "pattern: n = {}, nnz(upper) = {} ({:.1} s to build)",
        pattern.n(),
        pattern.nnz(),
        t.elapsed().as_secs_f64()
    );
    let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
    let mut count = vec![0.0f64; pattern.n()];
    for j in 0..pattern.n() {
        for &i in &ri[cp[j]..cp[j + 1]] {
            if i != j {
                count[i] += 1.0;
                count[j] += 1.0;
            }
        }
    }
    let mut vals = vec![-1.0; pattern.nnz()];
    for j in 0..pattern.n() {
        vals[cp[j + 1] - 1] = count[j] + 1.0;
    }
    for ord in [Ordering::NestedDissection, Ordering::Amd] {
        let t = Instant::now();
        let mut c = SparseCholesky::analyze_with(&pattern, 0, ord).unwrap();
        let t_sym = t.elapsed().as_secs_f64();
        print!(
            "{ord:?}: factor nnz {} ({:.2} GB), analysis {t_sym:.2} s [load {}]",
            c.factor_nnz(),
            c.factor_nnz() as f64 * 8e-9,
            load()
        );
        if numeric {
            let t = Instant::now();
            c.factorize(&vals).unwrap();
            let t_num = t.elapsed().as_secs_f64();
            let mut x = vec![1.0; pattern.n()];
            let t = Instant::now();
            c.solve_in_place(&mut x).unwrap();
            print!(
                ", numeric {t_num:.2} s, solve {:.3} s [load {}]",
                t.elapsed().as_secs_f64(),
                load()
            );
        }
        println!();
    }
}
