//! # Example 2: field map → disturbance map
//!
//! The map workflow of `fluxmap fieldmap` and `fluxmap disturbance` through the library:
//! load the FCC-hh detector magnet (`fields/fcc-hh.toml`, three coaxial solenoids), write its
//! SPEC §6 field map (B in T, ∂B_i/∂x_j in T/m, FCC frame: z along the beam, y up) on a small
//! grid in the cavern outside the windings with [`write_field_map`], turn it into the
//! disturbance map of a fixed dipole `m` (A·m², FCC components) with
//! [`write_disturbance_map`], and read the force `/force` (N) back from the HDF5 file with
//! [`read_disturbance_map`].
//!
//! Physics: a point dipole in a field feels `F = ∇(m·B) = Gᵀ m` and `τ = m × B`. Outside
//! the windings ∇×B = 0, so G is symmetric and the force is also `(m·∇)B = G m`; at a grid
//! node the map holds the source's exact B and G, so the force read back from the file
//! equals `G m` of a direct [`FieldSource::field_and_jacobian`] call up to rounding.
//!
//! Run: `cargo run --release --example ex02_map_disturbance`
use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::io::files::disturbance_map::read_disturbance_map;
use fluxmap::io::files::source_toml::load_source_model;
use fluxmap::math::{FieldSource, Vec3};
use fluxmap::study::disturbance_map::write_disturbance_map;
use fluxmap::study::field_map::write_field_map;
use std::path::Path;

/// The force at one grid node: from the disturbance file and directly from the source.
pub struct Outcome {
    /// The node (m, FCC).
    pub node: Vec3,
    /// Force read back from `/force` (N, FCC).
    pub force_map: Vec3,
    /// `(m·∇)B = G m` from the source model at the node (N, FCC).
    pub force_direct: Vec3,
    /// Largest |F| over the grid (N) from the disturbance summary.
    pub max_force_n: f64,
}

/// Map the FCC-hh magnet on a 4 × 3 × 5 grid (x 7…10 m, y −2…2 m, z 0…20 m) into `dir`
/// and compare the force on `m` at node (i, j, k) = (1, 2, 3).
pub fn run(dir: &Path) -> Result<Outcome, Box<dyn std::error::Error>> {
    let fields = Path::new(env!("CARGO_MANIFEST_DIR")).join("fields/fcc-hh.toml");
    let (model, text) = load_source_model(&fields)?;
    let grid = Grid3::new(
        Axis::new(7.0, 10.0, 4)?,
        Axis::new(-2.0, 2.0, 3)?,
        Axis::new(0.0, 20.0, 5)?,
    )?;
    let (map, dist) = (dir.join("field.h5"), dir.join("disturbance.h5"));
    write_field_map(&model, &grid, &text, &map, None, &|_| {})?;
    let m = Vec3::new(0.3, -0.2, 1.0);
    let summary = write_disturbance_map(&map, m, None, &dist, None, &|_, _| {})?;

    let force = read_disturbance_map(&dist)?.wrenches.force_n;
    let (i, j, k) = (1, 2, 3);
    let node = grid.point(i, j, k);
    let g = model.field_and_jacobian(&[node])[0].g;
    Ok(Outcome {
        node,
        force_map: force[grid.index(i, j, k)],
        force_direct: g * m,
        max_force_n: summary.max_force_n,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let o = run(dir.path())?;
    println!("node (m):            {:?}", o.node.as_slice());
    println!("F from /force (N):   {:?}", o.force_map.as_slice());
    println!("(m·∇)B direct (N):   {:?}", o.force_direct.as_slice());
    let rel = (o.force_map - o.force_direct).norm() / o.force_direct.norm();
    println!("relative difference: {rel:.2e}");
    println!("max |F| on the grid: {:.6e} N", o.max_force_n);
    Ok(())
}
