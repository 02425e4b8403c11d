//! 2-D meshes: the triangle mesh type shared by the mesher and the FEM, native meshing of
//! geometry models, quality statistics and Gmsh `.msh` 4.1 I/O.
//!
//! - [`Geometry`] (points, segments, arcs, circles, region labels) → [`mesh_geometry`] →
//!   [`Mesh2d`]: constrained Delaunay triangulation with quality refinement;
//! - [`MeshQuality`]: angle/area/radius-edge statistics with a printable summary;
//! - [`msh`]: Gmsh `.msh` 4.1 ASCII writer and reader.

pub(crate) mod cdt;
pub mod error;
pub mod geometry;
pub mod mesher;
pub mod msh;
pub mod predicates;
pub mod quality;
pub(crate) mod sizefield;

pub use error::MeshError;
pub use geometry::{Curve, CurveShape, Geometry, MeshOptions, RegionLabel};
pub use mesher::{MeshReport, mesh_geometry, mesh_geometry_report};
pub use msh::{MshError, read_msh, read_msh_str, write_msh};
pub use quality::MeshQuality;

/// A tagged boundary edge of a [`Mesh2d`] (a piece of a geometry curve).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoundaryEdge {
    /// The two node indices, in the curve's direction.
    pub nodes: [usize; 2],
    /// Tag of the geometry curve (boundary) it belongs to.
    pub tag: u32,
}

/// A linear (3-node) triangle mesh in the plane.
///
/// Coordinates are `(x, y)` in m for planar problems and `(r, z)` for axisymmetric ones
/// (r ≥ 0). Triangles are counter-clockwise. Higher-order elements are built from this
/// mesh by the FEM (edge midpoints), so the mesh itself is always P1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh2d {
    /// Node coordinates (m).
    pub nodes: Vec<[f64; 2]>,
    /// Node indices of each triangle, counter-clockwise.
    pub triangles: Vec<[usize; 3]>,
    /// Region index of each triangle (index into `region_names`).
    pub triangle_region: Vec<u32>,
    /// Names of the regions (the labels of the geometry model).
    pub region_names: Vec<String>,
    /// Edges lying on tagged geometry curves (interfaces and outer boundaries).
    pub boundary_edges: Vec<BoundaryEdge>,
    /// Names of the boundary tags (index = tag).
    pub boundary_names: Vec<String>,
}
