//! A sphere of radius a inside an air ball of radius R, both centred at the origin: the
//! model of the exact-solution tests of the 3-D FEM (permeable sphere in a uniform field,
//! uniformly magnetized sphere).
//!
//! Regions `"sphere"` and `"air"`; boundary tags `"outer"` (the sphere of radius R, normals
//! outward) and `"sphere|air"` (the sphere's surface, normals pointing into the air); see
//! [`super::meridian`] for the naming. The meridian is meshed by the 2-D mesher (graded
//! from the sphere's surface with the default grading 1.25) and revolved by
//! [`super::revolve_meridian`].

use super::error::MeshError;
use super::meridian::tag_interfaces;
use super::{Geometry, Mesh2d, Mesh3d, MeshOptions, mesh_geometry, revolve_meridian};
use crate::math::Vec2;

/// Region name of the sphere.
pub const SPHERE_REGION: &str = "sphere";

/// The meridian (r, z) mesh of the sphere-in-sphere model: a half-disk of radius
/// `radius` (element size `h_inner`, m) inside a half-disk of radius `outer_radius`
/// (air, element size growing from the sphere's surface up to `h_outer`), tagged as in
/// the module documentation.
///
/// Errors ([`MeshError::BadOption`]): a non-positive or non-finite radius or size, or
/// `outer_radius <= radius`.
pub fn sphere_meridian(
    radius: f64,
    outer_radius: f64,
    h_inner: f64,
    h_outer: f64,
) -> Result<Mesh2d, MeshError> {
    for (name, value) in [
        ("radius", radius),
        ("outer_radius", outer_radius),
        ("h_inner", h_inner),
        ("h_outer", h_outer),
    ] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(MeshError::BadOption {
                name,
                value,
                reason: "must be positive and finite",
            });
        }
    }
    if outer_radius <= radius {
        return Err(MeshError::BadOption {
            name: "outer_radius",
            value: outer_radius,
            reason: "must be larger than the sphere's radius",
        });
    }
    let mut g = Geometry::new();
    let outer = g.add_boundary("outer");
    let surface = g.add_boundary("surface");
    let axis = g.add_boundary("axis");
    let z = [-outer_radius, -radius, radius, outer_radius].map(|z| g.add_point(0.0, z));
    for k in 0..3 {
        g.add_segment(z[k], z[k + 1], axis);
    }
    g.add_arc(z[1], z[2], 180.0, surface);
    g.add_arc(z[0], z[3], 180.0, outer);
    g.add_label(SPHERE_REGION, Vec2::new(0.5 * radius, 0.0), h_inner);
    g.add_label(
        "air",
        Vec2::new(0.5 * (radius + outer_radius), 0.0),
        h_outer,
    );
    let mut m = mesh_geometry(&g, &MeshOptions::default())?;
    tag_interfaces(&mut m, "outer");
    Ok(m)
}

/// [`sphere_meridian`] revolved into `n_phi` sectors (≥ 3): the tetrahedral
/// sphere-in-sphere mesh.
pub fn sphere_mesh(
    radius: f64,
    outer_radius: f64,
    h_inner: f64,
    h_outer: f64,
    n_phi: usize,
) -> Result<Mesh3d, MeshError> {
    revolve_meridian(
        &sphere_meridian(radius, outer_radius, h_inner, h_outer)?,
        n_phi,
    )
}
