//! Meshes: the triangle and tetrahedron mesh types shared by the meshers and the FEM,
//! native meshing of 2-D geometry models and of 3-D coaxial (motor-like) geometry,
//! quality statistics and Gmsh `.msh` 4.1 I/O.
//!
//! **2-D**
//! - [`Geometry`] (points, segments, arcs, circles, region labels with target sizes;
//!   plain data, see [`geometry`] for the rules) → [`mesh_geometry`] → [`Mesh2d`]:
//!   constrained Delaunay triangulation with Ruppert/Shewchuk quality refinement
//!   (minimum angle ≥ [`MeshOptions::min_angle_deg`] away from small input angles, area
//!   from a graded size field), regions by flood fill from the seeds, tagged boundary
//!   edges on every curve, nodes exactly on the curves (on the circle, to round-off, for
//!   arcs). See [`mesher`] for the algorithm.
//! - Frozen curves ([`Curve::frozen`], [`Geometry::add_circle_frozen`]): a fixed
//!   discretization that refinement never splits; with [`boundary_nodes_by_angle`] and
//!   [`pair_by_angle`], the node-by-node tie of two circles with the same polar angles
//!   (the exact Kelvin transformation of an open boundary).
//! - [`MeshQuality`]: angle/area/radius-edge statistics with a printable summary.
//! - [`msh`]: Gmsh `.msh` 4.1 ASCII writer (to any `std::io::Write`; the caller makes the
//!   file atomic) and reader (meshes made by Gmsh, with physical groups).
//! - [`predicates`]: exact-sign `orient2d` / `incircle`.
//!
//! **3-D** ([`Mesh3d`]: positively oriented linear tetrahedra, regions, tagged faces)
//! - [`revolve_meridian`]: an (r, z) meridian [`Mesh2d`] revolved about the z axis into
//!   n sectors, prisms / pyramids / tetrahedra split conformingly by the
//!   minimum-index diagonal rule (see [`revolve`]).
//! - [`CoaxialModel`] ([`coaxial`]): parametric coaxial cylinders, tubes and disks in an
//!   air sphere, validated, meshed as a graded meridian and revolved; interface tags
//!   named `"A|B"` by the regions they separate ([`meridian`]).
//! - [`sphere_mesh`] / [`sphere_meridian`] ([`sphere`]): a sphere in an air ball, for the
//!   3-D FEM's exact-solution tests.
//! - [`MeshQuality3d`]: volume, dihedral-angle, radius-ratio and edge statistics.
//! - [`msh3d`]: `.msh` 4.1 writer and reader for tetrahedra (Gmsh tetrahedral meshes with
//!   physical groups read as well).
//!
//! ```
//! use fluxmap::math::Vec2;
//! use fluxmap::mesh::{Geometry, MeshOptions, MeshQuality, mesh_geometry, write_msh};
//!
//! let mut g = Geometry::new();
//! let outer = g.add_boundary("outer");
//! let iface = g.add_boundary("interface");
//! let square = [(0.0, 0.0), (0.1, 0.0), (0.1, 0.1), (0.0, 0.1)].map(|(x, y)| Vec2::new(x, y));
//! g.add_polygon(&square, outer);
//! g.add_circle(Vec2::new(0.05, 0.05), 0.02, iface);
//! g.add_label("air", Vec2::new(0.005, 0.005), 5e-3);
//! g.add_label("iron", Vec2::new(0.05, 0.05), 2e-3);
//! let mesh = mesh_geometry(&g, &MeshOptions::default())?;
//! let q = MeshQuality::of(&mesh);
//! assert!(q.min_angle_deg >= 25.0);
//! println!("{q}");
//! let mut out = Vec::new();
//! write_msh(&mesh, &mut out)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod boundary;
pub(crate) mod cdt;
pub mod coaxial;
mod coaxial_check;
pub mod error;
pub mod geometry;
pub mod meridian;
pub mod mesh3d;
pub mod mesher;
pub mod msh;
pub mod msh3d;
mod msh_parse;
mod msh_write;
pub mod predicates;
pub mod quality;
pub mod quality3d;
pub mod revolve;
pub(crate) mod sizefield;
pub mod sphere;

use crate::math::Vec2;
pub use boundary::{AngleMismatch, boundary_nodes_by_angle, pair_by_angle};
pub use coaxial::{CoaxialModel, CoaxialPart};
pub use error::MeshError;
pub use geometry::{Curve, CurveShape, Geometry, MeshOptions, RegionLabel};
pub use meridian::tag_interfaces;
pub use mesh3d::{BoundaryFace, Mesh3d};
pub use mesher::{MeshReport, mesh_geometry, mesh_geometry_report};
pub use msh::{MshError, read_msh, read_msh_str, write_msh};
pub use msh3d::{read_msh3d, read_msh3d_str, write_msh3d};
pub use quality::MeshQuality;
pub use quality3d::MeshQuality3d;
pub use revolve::revolve_meridian;
pub use sphere::{sphere_meridian, sphere_mesh};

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
/// Coordinates ([`Vec2`], as every 2-D point and vector of the crate) are `(x, y)` in m
/// for planar problems and `(r, z)` for axisymmetric ones (r ≥ 0). Triangles are counter-clockwise. Higher-order elements are built from this
/// mesh by the FEM (edge midpoints), so the mesh itself is always P1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh2d {
    /// Node coordinates (m).
    pub nodes: Vec<Vec2>,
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

impl Mesh2d {
    /// The tag of boundary `name`, added to the names if the mesh has none yet.
    pub fn boundary_tag(&mut self, name: &str) -> u32 {
        match self.boundary_names.iter().position(|n| n == name) {
            Some(i) => i as u32,
            None => {
                self.boundary_names.push(name.into());
                (self.boundary_names.len() - 1) as u32
            }
        }
    }
}
