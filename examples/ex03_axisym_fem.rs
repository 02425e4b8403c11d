//! # Example 3: the FCC-hh magnet by 2-D axisymmetric FEM against Biot–Savart
//!
//! The `fluxmap fem2d` workflow through the library: parse the shipped model
//! `meshes/fcc-hh-axisym.toml` (the three coils of `fields/fcc-hh.toml` in air, (r, z) in m,
//! exact Kelvin open boundary outside a 60 m circle) with
//! [`fluxmap::io::files::fem2d_toml::load_fem2d_model`], optionally coarsen it with
//! [`Fem2dModelSpec::refine_mesh_sizes`], mesh and assemble it with [`build_fem2d`], solve it
//! with [`solve_fem2d`] (P2 elements for A_φ) and sample (B_r, B_z) in T with [`field_at`],
//! which also reaches points beyond the open boundary through their Kelvin images.
//!
//! Physics: air-core coils are linear, so the FEM solution converges to the exact field of
//! the same current distribution. The reference is the analytic Biot–Savart engine on
//! `fields/fcc-hh.toml`, evaluated in the meridian plane y = 0 (B_r = B_x, B_z = B_z at
//! (x, y, z) = (r, 0, z)). The example prints both at a few points and the largest
//! difference relative to the 4 T central field.
//!
//! Run: `cargo run --release --example ex03_axisym_fem`
use fluxmap::io::files::{fem2d_toml::load_fem2d_model, source_toml::load_source_model};
use fluxmap::math::{FieldSource, Vec2, Vec3};
use fluxmap::mesh::MeshOptions;
use fluxmap::study::fem2d::{build_fem2d, field_at, solve_fem2d};
use std::path::Path;

/// Sample points (r, z) in m: centre, forward-coil centre, bore, cavern, far field, and one
/// beyond the 60 m open boundary.
pub const POINTS: [Vec2; 8] = [
    Vec2::new(0.0, 0.0),
    Vec2::new(0.0, 14.0),
    Vec2::new(2.0, 5.0),
    Vec2::new(8.0, 0.0),
    Vec2::new(10.0, 12.0),
    Vec2::new(4.0, -20.0),
    Vec2::new(15.0, 30.0),
    Vec2::new(40.0, 50.0),
];

/// FEM and Biot–Savart (B_r, B_z) in T at each of [`POINTS`], and the mesh size.
pub struct Outcome {
    /// Mesh nodes.
    pub nodes: usize,
    /// (B_r, B_z) by FEM (T).
    pub fem: Vec<Vec2>,
    /// (B_r, B_z) by Biot–Savart (T).
    pub exact: Vec<Vec2>,
}

/// Solve the shipped model with every element size divided by `refine` (1 = as shipped,
/// below 1 coarser) and sample it at [`POINTS`].
pub fn run(refine: f64) -> Result<Outcome, Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("meshes/fcc-hh-axisym.toml");
    let (mut spec, _) = load_fem2d_model(&path)?;
    spec.refine_mesh_sizes(refine);
    let setup = build_fem2d(&spec, &path.display().to_string(), &MeshOptions::default())?;
    let sol = solve_fem2d(&spec, &setup)?;
    let probe = sol.probe()?;
    let (coils, _) = load_source_model(&root.join("fields/fcc-hh.toml"))?;
    let mut out = Outcome {
        nodes: setup.mesh.nodes.len(),
        fem: Vec::new(),
        exact: Vec::new(),
    };
    for p in POINTS {
        let b = field_at(&setup, &probe, sol.formulation(), p).ok_or("point outside the mesh")?;
        let e = coils.field_and_jacobian(&[Vec3::new(p.x, 0.0, p.y)])[0].b;
        out.fem.push(b);
        out.exact.push(Vec2::new(e.x, e.z));
    }
    Ok(out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let o = run(1.0)?;
    println!("{} nodes", o.nodes);
    let mut worst: f64 = 0.0;
    for ((p, f), e) in POINTS.iter().zip(&o.fem).zip(&o.exact) {
        let d = (f - e).norm() / 4.0;
        worst = worst.max(d);
        println!(
            "(r, z) = ({:5.1}, {:5.1}) m: FEM ({:+.6e}, {:+.6e}) T, Biot–Savart ({:+.6e}, {:+.6e}) T, |Δ|/4 T = {d:.2e}",
            p.x, p.y, f.x, f.y, e.x, e.y
        );
    }
    println!("worst |Δ|/4 T = {worst:.3e}");
    Ok(())
}
