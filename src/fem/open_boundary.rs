//! Exact open boundary of a 2-D model (Kelvin transformation).
//!
//! The model domain is the disk (planar) or right half-disk (axisymmetric) of radius R
//! about `c`. Its exterior is mapped by the inversion `x' = c' + R² (x − c)/|x − c|²` onto a
//! second disk of radius R centred at `c'` (placed 3R away: along +x planar, along +z on the
//! axis axisymmetric), meshed as its own region, and the two rims are tied node by node at
//! equal polar angles (both rims are frozen curves with the same number of equal edges).
//! Planar: the 2-D Dirichlet energy is invariant under inversion, so the image region is
//! plain air and the image of infinity is a gauge point (A fixed there; the problem must
//! carry no net current, or A would grow like ln r). Axisymmetric: with the flux function
//! ψ = r A_φ the energy density is ν|∇ψ|²/r; under the inversion r = R² r'/ρ'² (ρ' the
//! distance to c' on the axis), so the image region solved with the standard A_φ
//! formulation is exact when its reluctivity is scaled by ρ'²/R² (and A' = A on the rim,
//! where r = r'). Both are exact for any R: the field near the device does not depend on
//! where the domain is cut.
//!
//! Use: [`OpenBoundary::add_rim`] on the model geometry, mesh it, then
//! [`OpenBoundary::attach_exterior`] meshes the image disk into the same mesh and adds the
//! rim ties, the gauge or the scaled reluctivity and the image region to the problem;
//! [`field_at`] evaluates B anywhere, through the image outside the rim.

use super::{FieldProbe, Formulation, PointFn, Problem, RegionSpec};
use crate::math::Vec2;
use crate::mesh::{
    BoundaryEdge, Geometry, Mesh2d, MeshError, MeshOptions, boundary_nodes_by_angle, mesh_geometry,
    pair_by_angle,
};

/// Name of the image region of an open boundary.
pub const KELVIN_REGION: &str = "kelvin_exterior";
/// Boundary name of the open-boundary rim of the model domain.
pub const OPEN_RIM: &str = "open_boundary";
/// Boundary name of the image disk's rim.
const KELVIN_RIM: &str = "kelvin_rim";
/// Boundary names an open boundary adds: a model may not use them for its own curves.
pub const RESERVED_BOUNDARY_NAMES: [&str; 2] = [OPEN_RIM, KELVIN_RIM];

/// Why the exterior of an open boundary could not be built.
#[derive(Debug, thiserror::Error)]
pub enum OpenBoundaryError {
    /// The image disk could not be meshed.
    #[error("the open-boundary image disk: {0}")]
    Mesh(Box<MeshError>),
    /// The nodes of the two rims do not pair by angle (the mesh was not made from a geometry
    /// with [`OpenBoundary::add_rim`], or the rim was modified).
    #[error("open boundary rims: {0}")]
    Rims(String),
    /// The model already has a region named [`KELVIN_REGION`] or a boundary named
    /// `kelvin_rim`, which the exterior would silently merge with its own.
    #[error("the model's {what} `{name}` is reserved for the open boundary's exterior")]
    ReservedName {
        /// `"region"` or `"boundary"`.
        what: &'static str,
        /// The name.
        name: &'static str,
    },
}

/// An open boundary: the circle beyond which space is open, and the edge length on both
/// rims.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenBoundary {
    /// Planar or axisymmetric (an axisymmetric rim is a half-circle centred on the axis).
    pub formulation: Formulation,
    /// Centre of the model disk (m; `(r, z)` with r = 0 axisymmetric).
    pub center: Vec2,
    /// Radius R (m).
    pub radius: f64,
    /// Edge length on the rims and element size in the image disk (m).
    pub mesh_size: f64,
}

impl OpenBoundary {
    /// The map between the exterior of the model disk and the image disk.
    pub fn kelvin_map(&self) -> KelvinMap {
        KelvinMap {
            center: self.center,
            image_center: match self.formulation {
                Formulation::Planar { .. } => {
                    Vec2::new(self.center.x + 3.0 * self.radius, self.center.y)
                }
                Formulation::Axisymmetric => Vec2::new(0.0, self.center.y + 3.0 * self.radius),
            },
            radius: self.radius,
        }
    }

    /// Add the rim to the model geometry `g` (boundary name [`OPEN_RIM`]): a frozen circle
    /// planar; axisymmetric, a frozen half-circle closed along the axis (tag `axis`), split
    /// at the geometry's points on the axis. Points within `tol` (m, per coordinate) of an
    /// existing point are that point.
    pub fn add_rim(&self, g: &mut Geometry, tol: f64) {
        let axis_points: Vec<f64> = g
            .points
            .iter()
            .filter(|p| p.x == 0.0)
            .map(|p| p.y)
            .collect();
        add_rim(
            g,
            tol,
            self.formulation,
            (self.center, self.radius, self.mesh_size),
            OPEN_RIM,
            &axis_points,
        );
    }

    /// Mesh the image disk (with `opts`; `tol` as in [`add_rim`](Self::add_rim)) and merge
    /// it into `mesh`, the mesh of a geometry given [`add_rim`](Self::add_rim), as region
    /// [`KELVIN_REGION`]; tie the rims node by node (not on the axis, where A = 0 already),
    /// and fix the image of infinity (planar) or scale the image region's reluctivity
    /// (axisymmetric). Returns `problem` with those additions.
    pub fn attach_exterior(
        &self,
        mesh: &mut Mesh2d,
        mut problem: Problem,
        tol: f64,
        opts: &MeshOptions,
    ) -> Result<Problem, OpenBoundaryError> {
        if mesh.region_names.iter().any(|n| n == KELVIN_REGION) {
            return Err(OpenBoundaryError::ReservedName {
                what: "region",
                name: KELVIN_REGION,
            });
        }
        if mesh.boundary_names.iter().any(|n| n == KELVIN_RIM) {
            return Err(OpenBoundaryError::ReservedName {
                what: "boundary",
                name: KELVIN_RIM,
            });
        }
        let k = self.kelvin_map();
        let mut gk = Geometry::new();
        add_rim(
            &mut gk,
            tol,
            self.formulation,
            (k.image_center, k.radius, self.mesh_size),
            KELVIN_RIM,
            &[],
        );
        let axisymmetric = self.formulation == Formulation::Axisymmetric;
        let seed = if axisymmetric {
            Vec2::new(0.5 * k.radius, k.image_center.y)
        } else {
            k.image_center
        };
        gk.add_label(KELVIN_REGION, seed, self.mesh_size);
        let img = mesh_geometry(&gk, opts).map_err(|e| OpenBoundaryError::Mesh(Box::new(e)))?;
        let dev_tag = mesh
            .boundary_names
            .iter()
            .position(|n| n == OPEN_RIM)
            .ok_or_else(|| {
                OpenBoundaryError::Rims(format!("the mesh has no `{OPEN_RIM}` boundary"))
            })? as u32;
        let img_tag = img
            .boundary_names
            .iter()
            .position(|n| n == KELVIN_RIM)
            .expect("rim tag") as u32;
        // Merge the image mesh into the model mesh.
        let off = mesh.nodes.len();
        let region = mesh.region_names.len() as u32;
        mesh.region_names.push(KELVIN_REGION.into());
        let tag_map: Vec<u32> = img
            .boundary_names
            .iter()
            .map(|n| mesh.boundary_tag(n))
            .collect();
        mesh.nodes.extend(img.nodes.iter().copied());
        mesh.triangles.extend(
            img.triangles
                .iter()
                .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
        );
        mesh.triangle_region
            .extend(img.triangle_region.iter().map(|_| region));
        mesh.boundary_edges
            .extend(img.boundary_edges.iter().map(|e| BoundaryEdge {
                nodes: [e.nodes[0] + off, e.nodes[1] + off],
                tag: tag_map[e.tag as usize],
            }));
        let da = boundary_nodes_by_angle(mesh, dev_tag, k.center);
        let ia = boundary_nodes_by_angle(mesh, tag_map[img_tag as usize], k.image_center);
        let pairs =
            pair_by_angle(&da, &ia, 1e-9).map_err(|e| OpenBoundaryError::Rims(e.to_string()))?;
        for [a, b] in pairs {
            let on_axis = axisymmetric && mesh.nodes[a].x == 0.0;
            if !on_axis {
                problem = problem.link_nodes(a, b);
            }
        }
        let mut kelvin_spec = RegionSpec::air();
        if axisymmetric {
            let (zc, r2) = (k.image_center.y, k.radius * k.radius);
            kelvin_spec.nu_scale = Some(PointFn::new(move |p| {
                (p.x * p.x + (p.y - zc) * (p.y - zc)) / r2
            }));
        } else {
            // Gauge: the image of infinity (the node nearest the image centre).
            let c = k.image_center;
            let gauge = (off..mesh.nodes.len())
                .min_by(|&i, &j| {
                    (mesh.nodes[i] - c)
                        .norm_squared()
                        .total_cmp(&(mesh.nodes[j] - c).norm_squared())
                })
                .expect("image nodes");
            problem = problem.fix_node(gauge, 0.0);
        }
        Ok(problem.region(KELVIN_REGION, kelvin_spec))
    }
}

/// The exact Kelvin map of an open boundary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KelvinMap {
    /// Centre of the model disk (m).
    pub center: Vec2,
    /// Centre of the image disk (m).
    pub image_center: Vec2,
    /// Radius R (m).
    pub radius: f64,
}

impl KelvinMap {
    /// The image of a point outside the model disk (`None` inside it).
    pub fn image_of(&self, p: Vec2) -> Option<Vec2> {
        let d = p - self.center;
        let r2 = d.norm_squared();
        if r2 <= self.radius * self.radius {
            return None;
        }
        let s = self.radius * self.radius / r2;
        Some(self.image_center + d * s)
    }

    /// Planar: B at `p` (outside the disk) from B' at its image. With A(p) = A'(p') and
    /// the inversion's Jacobian `J = (R²/r²)(I − 2 r̂ r̂ᵀ)`, ∇A = Jᵀ ∇'A'; B = (∂A/∂y, −∂A/∂x).
    pub fn planar_field_from_image(&self, p: Vec2, b_image: Vec2) -> Vec2 {
        let d = p - self.center;
        let r2 = d.norm_squared();
        let (ux, uy) = (d.x / r2.sqrt(), d.y / r2.sqrt());
        let s = self.radius * self.radius / r2;
        let grad_img = Vec2::new(-b_image.y, b_image.x); // (∂A'/∂x', ∂A'/∂y')
        let gx = s * ((1.0 - 2.0 * ux * ux) * grad_img.x - 2.0 * ux * uy * grad_img.y);
        let gy = s * (-2.0 * ux * uy * grad_img.x + (1.0 - 2.0 * uy * uy) * grad_img.y);
        Vec2::new(gy, -gx)
    }
}

impl KelvinMap {
    /// Axisymmetric: B = (B_r, B_z) at `p` (outside the half-disk) from B' at its image
    /// `q`. The flux function ψ = r A is continuous through the map, ψ(p) = ψ'(q) with
    /// ψ' = r' Â, ∂ψ'/∂r' = r' B'_z, ∂ψ'/∂z' = −r' B'_r; ∇ψ = Jᵀ ∇'ψ' with the inversion's
    /// Jacobian, and B_r = −(1/r) ∂ψ/∂z, B_z = (1/r) ∂ψ/∂r.
    pub fn axisymmetric_field_from_image(&self, p: Vec2, q: Vec2, b_image: Vec2) -> Vec2 {
        let d = p - self.center;
        let r2 = d.norm_squared();
        let (ux, uy) = (d.x / r2.sqrt(), d.y / r2.sqrt());
        let s = self.radius * self.radius / r2;
        let g = Vec2::new(q.x * b_image.y, -q.x * b_image.x);
        let gr = s * ((1.0 - 2.0 * ux * ux) * g.x - 2.0 * ux * uy * g.y);
        let gz = s * (-2.0 * ux * uy * g.x + (1.0 - 2.0 * uy * uy) * g.y);
        Vec2::new(-gz / p.x, gr / p.x)
    }
}

/// B at `p` in model coordinates: (B_x, B_y) planar, (B_r, B_z) axisymmetric; with an open
/// boundary (`kelvin`), outside its rim the field comes from the image. `None` outside the
/// mesh.
pub fn field_at(
    kelvin: Option<&KelvinMap>,
    probe: &FieldProbe,
    formulation: Formulation,
    p: Vec2,
) -> Option<Vec2> {
    // The image disk lies 3R away from the model disk, so locating in the whole mesh is
    // unambiguous for both p and its image.
    match kelvin.and_then(|k| k.image_of(p).map(|q| (k, q))) {
        None => probe.b_at(p),
        Some((k, q)) => {
            let b = probe.b_at(q)?;
            Some(match formulation {
                Formulation::Planar { .. } => k.planar_field_from_image(p, b),
                Formulation::Axisymmetric => k.axisymmetric_field_from_image(p, q, b),
            })
        }
    }
}

/// The disk (planar) or right half-disk (axisymmetric) rim of radius `r` about `c`, tagged
/// `rim`; on the axis the half-disk is closed by axis segments split at `axis_points`.
fn add_rim(
    g: &mut Geometry,
    tol: f64,
    formulation: Formulation,
    circle: (Vec2, f64, f64),
    rim: &str,
    axis_points: &[f64],
) {
    let (c, r, size) = circle;
    let tag = g.boundary_tag(rim);
    // Frozen: the same number of equal edges on both rims, so their nodes pair by angle.
    let per_turn = ((std::f64::consts::TAU * r / size).ceil() as usize).max(32);
    match formulation {
        Formulation::Planar { .. } => {
            g.add_circle_frozen(c, r, per_turn, tag);
        }
        Formulation::Axisymmetric => {
            let (bot, top) = (
                g.point_within(Vec2::new(0.0, c.y - r), tol),
                g.point_within(Vec2::new(0.0, c.y + r), tol),
            );
            let arc = g.add_arc(bot, top, 180.0, tag);
            g.curves[arc].frozen = Some(per_turn / 2);
            let axis = g.boundary_tag("axis");
            let mut zs: Vec<f64> = axis_points
                .iter()
                .copied()
                .filter(|z| (*z - c.y).abs() < r)
                .collect();
            zs.sort_by(f64::total_cmp);
            let mut prev = top;
            for z in zs.iter().rev() {
                let i = g.point_within(Vec2::new(0.0, *z), tol);
                if i != prev {
                    g.add_segment(prev, i, axis);
                    prev = i;
                }
            }
            g.add_segment(prev, bot, axis);
        }
    }
}
