//! Parametric 3-D meshes of coaxial motor geometry: solid cylinders, tubes and disks along
//! the z axis inside a spherical air domain, meshed as a meridian (r, z) half-plane and
//! revolved ([`super::revolve_meridian`]).
//!
//! A [`CoaxialModel`] is a list of [`CoaxialPart`]s (each the rectangle
//! [r_inner, r_outer] × [z_min, z_max] of the meridian half plane, revolved: r_inner = 0 is
//! a solid cylinder or disk) and the air sphere of radius `outer_radius` centred at the
//! origin. Parts may touch (equal coordinates, e.g. an end cap's z_min = a tube's z_max)
//! and then share a conforming interface; they must not overlap. The meridian geometry:
//! every part edge split at every part corner on it, the axis r = 0 from −R to R, the
//! semicircle of radius R, and a construction box one `air_size_near` around the parts
//! (the *near layer*).
//!
//! Sizes (in the sense of [`super::RegionLabel::mesh_size`]: the meridian triangles'
//! target size, refined by area): part p's elements have size `mesh_size`, or less where
//! the part is thin: with `min_layers` > 1, at most its thickness (the smaller of its
//! radial and axial extents) divided by `min_layers`, so that a thin wall gets that many element layers across
//! ([`CoaxialModel::part_size`]; the thin-shell study of validation/fem3d.md#fluxmap-against-the-reference); air elements
//! are at most `air_size_near` inside the near layer box, and grow with distance at the
//! rate `grading` (the 2-D mesher's [`MeshOptions::grading`]) from the box and the part
//! surfaces up to `air_size_far` (also the size on the outer sphere, together with the
//! mesher's arc resolution of 5°). In φ the sectors have the arc length r · 2π/n_phi, so
//! elements are flat near the axis (their φ-extent shrinks with r; inherent in a revolved
//! mesh).
//! Air pockets enclosed by parts (e.g. between a magnet and a capped cover) are air too.
//!
//! Regions: the parts' names in order, then `"air"`. Boundary tags (see
//! [`super::meridian`]): `"outer"` (tag 0, normals outward) and `"A|B"` for each touching
//! pair (A the part listed first, `"air"` last; normals from A into B), e.g.
//! `"magnet|air"`, `"cover|cap"`.
//!
//! ```no_run
//! use fluxmap::mesh::{CoaxialModel, CoaxialPart, MeshQuality3d};
//!
//! let model = CoaxialModel::new(
//!     vec![
//!         CoaxialPart::new("magnet", 0.0, 5e-3, -10e-3, 10e-3, 1e-3),
//!         CoaxialPart::new("cover", 9e-3, 10e-3, -15e-3, 15e-3, 1e-3),
//!     ],
//!     0.3,
//! );
//! let mesh = model.mesh()?;
//! println!("{}", MeshQuality3d::of(&mesh));
//! # Ok::<(), fluxmap::mesh::MeshError>(())
//! ```

use super::coaxial_check::{air_pockets, check_model};
use super::error::MeshError;
use super::meridian::tag_interfaces;
use super::{Geometry, Mesh2d, Mesh3d, MeshOptions, mesh_geometry, revolve_meridian};
use crate::math::Vec2;
use std::collections::{HashMap, HashSet};

/// Smallest allowed `outer_radius` / (largest distance of a part from the origin).
pub const MIN_OUTER_RATIO: f64 = 2.0;

/// One coaxial part: the solid of revolution of the meridian rectangle
/// [r_inner, r_outer] × [z_min, z_max] (m) about the z axis.
#[derive(Clone, Debug, PartialEq)]
pub struct CoaxialPart {
    /// Region name (unique, not `"air"`, without `|`).
    pub name: String,
    /// Inner radius (m), 0 for a solid cylinder or disk.
    pub r_inner: f64,
    /// Outer radius (m), > `r_inner`.
    pub r_outer: f64,
    /// Lower end (m).
    pub z_min: f64,
    /// Upper end (m), > `z_min`.
    pub z_max: f64,
    /// Element size (m).
    pub mesh_size: f64,
}

impl CoaxialPart {
    /// A part from its name, radii, ends and element size (all lengths in m).
    pub fn new(
        name: &str,
        r_inner: f64,
        r_outer: f64,
        z_min: f64,
        z_max: f64,
        mesh_size: f64,
    ) -> CoaxialPart {
        CoaxialPart {
            name: name.to_string(),
            r_inner,
            r_outer,
            z_min,
            z_max,
            mesh_size,
        }
    }
}

/// Coaxial parts in an air sphere (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct CoaxialModel {
    /// The parts.
    pub parts: Vec<CoaxialPart>,
    /// Radius of the air sphere centred at the origin (m); at least [`MIN_OUTER_RATIO`]
    /// times the largest distance of a part from the origin.
    pub outer_radius: f64,
    /// Largest air element size within one `air_size_near` of the parts' bounding
    /// cylinder (m).
    pub air_size_near: f64,
    /// Largest air element size (m), reached towards the outer sphere; ≥ `air_size_near`.
    pub air_size_far: f64,
    /// Growth rate of the element size per element layer away from the parts (≥ 1).
    pub grading: f64,
    /// Number of sectors of the revolution; `None` chooses [`CoaxialModel::n_phi`].
    pub n_phi: Option<usize>,
    /// Least number of element layers across each part's thickness (1 ..= [`MAX_LAYERS`]);
    /// 1 leaves the sizes as given.
    pub min_layers: usize,
}

/// Largest [`CoaxialModel::min_layers`].
pub const MAX_LAYERS: usize = 16;

impl CoaxialModel {
    /// A model with the default air sizes: `air_size_near` = the largest part size,
    /// `air_size_far` = the larger of `outer_radius` / 10 and `air_size_near`, grading 1.25
    /// (the 2-D mesher's default), and the default number of sectors.
    pub fn new(parts: Vec<CoaxialPart>, outer_radius: f64) -> CoaxialModel {
        let near = parts.iter().map(|p| p.mesh_size).fold(0.0, f64::max);
        CoaxialModel {
            parts,
            outer_radius,
            air_size_near: near,
            air_size_far: (0.1 * outer_radius).max(near),
            grading: MeshOptions::default().grading,
            n_phi: None,
            min_layers: 1,
        }
    }

    /// The element size of `part` in the meridian: its `mesh_size`, and for `min_layers`
    /// above 1 at most its thickness (the smaller of r_outer − r_inner and z_max − z_min)
    /// divided by `min_layers`.
    pub fn part_size(&self, part: &CoaxialPart) -> f64 {
        if self.min_layers <= 1 {
            return part.mesh_size;
        }
        let thickness = (part.r_outer - part.r_inner).min(part.z_max - part.z_min);
        part.mesh_size.min(thickness / self.min_layers as f64)
    }

    /// Check every dimension and size (see [`MeshError::BadPart`], [`MeshError::BadPartName`],
    /// [`MeshError::PartsOverlap`], [`MeshError::OuterTooClose`] and
    /// [`MeshError::BadOption`] for the model-level keys).
    pub fn validate(&self) -> Result<(), MeshError> {
        check_model(self)
    }

    /// The number of sectors: `n_phi` if given, else ⌈2π r_max / h_min⌉ (r_max the largest
    /// outer radius, h_min the smallest part `mesh_size`, before the `min_layers` cap: the
    /// layers refine the meridian only) rounded up to a multiple of 4, at least 16, so that
    /// the arc length at r_max is about the part size. Assumes a valid model.
    pub fn n_phi(&self) -> usize {
        self.n_phi.unwrap_or_else(|| {
            let r_max = self.parts.iter().map(|p| p.r_outer).fold(0.0, f64::max);
            let h_min = self
                .parts
                .iter()
                .map(|p| p.mesh_size)
                .fold(f64::INFINITY, f64::min);
            let n = (std::f64::consts::TAU * r_max / h_min).ceil().max(1.0) as usize;
            n.div_ceil(4).saturating_mul(4).max(16)
        })
    }

    /// The near-layer box [0, r] × [z_lo, z_hi] (m): the parts' bounding box grown by
    /// `air_size_near`.
    pub(crate) fn near_box(&self) -> (f64, f64, f64) {
        let m = self.air_size_near;
        let r = self.parts.iter().map(|p| p.r_outer).fold(0.0, f64::max);
        let lo = self
            .parts
            .iter()
            .map(|p| p.z_min)
            .fold(f64::INFINITY, f64::min);
        let hi = self
            .parts
            .iter()
            .map(|p| p.z_max)
            .fold(f64::NEG_INFINITY, f64::max);
        (r + m, lo - m, hi + m)
    }

    /// The meridian geometry model (validated first; see the module documentation).
    pub fn meridian_geometry(&self) -> Result<Geometry, MeshError> {
        self.validate()?;
        let big_r = self.outer_radius;
        let mut g = Geometry::new();
        let outer = g.add_boundary("outer");
        let part_tag = g.add_boundary("interface");
        let axis = g.add_boundary("axis");
        let near = g.add_boundary("near");
        let (rb, zb, zt) = self.near_box();
        // Corner points (exact coordinates; equal coordinates of touching parts coincide).
        let mut corners: Vec<Vec2> = vec![Vec2::new(0.0, -big_r), Vec2::new(0.0, big_r)];
        for p in &self.parts {
            for r in [p.r_inner, p.r_outer] {
                corners.extend([Vec2::new(r, p.z_min), Vec2::new(r, p.z_max)]);
            }
        }
        let mut ids: HashMap<[u64; 2], usize> = HashMap::new();
        let mut point = |g: &mut Geometry, p: Vec2| {
            // +0.0 for -0.0, so both spell the same point.
            let key = [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits()];
            *ids.entry(key).or_insert_with(|| g.add_point(p.x, p.y))
        };
        let mut pieces: HashSet<[usize; 2]> = HashSet::new();
        for p in &self.parts {
            let (a, b, c, d) = (
                Vec2::new(p.r_inner, p.z_min),
                Vec2::new(p.r_outer, p.z_min),
                Vec2::new(p.r_outer, p.z_max),
                Vec2::new(p.r_inner, p.z_max),
            );
            let mut sides = vec![(a, b), (b, c), (d, c)];
            if p.r_inner > 0.0 {
                sides.push((a, d));
            }
            for (s, e) in sides {
                // Split at every corner strictly inside the side (sides are axis-parallel).
                let mut cut: Vec<Vec2> = corners
                    .iter()
                    .filter(|q| on_side(**q, s, e))
                    .copied()
                    .collect();
                cut.extend([s, e]);
                let along = if s.y == e.y { 0 } else { 1 };
                cut.sort_by(|u, v| u[along].total_cmp(&v[along]));
                cut.dedup();
                for w in cut.windows(2) {
                    let (i, j) = (point(&mut g, w[0]), point(&mut g, w[1]));
                    if pieces.insert([i.min(j), i.max(j)]) {
                        g.add_segment(i, j, part_tag);
                    }
                }
            }
        }
        // The near-layer box (a construction curve, dropped from the tags).
        let box_pts =
            [(0.0, zb), (rb, zb), (rb, zt), (0.0, zt)].map(|(r, z)| point(&mut g, Vec2::new(r, z)));
        for w in box_pts.windows(2) {
            g.add_segment(w[0], w[1], near);
        }
        let (south, north) = (
            point(&mut g, Vec2::new(0.0, -big_r)),
            point(&mut g, Vec2::new(0.0, big_r)),
        );
        // The axis, split at every point on it.
        let mut on_axis: Vec<(f64, usize)> = g
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.x == 0.0)
            .map(|(i, p)| (p.y, i))
            .collect();
        on_axis.sort_by(|u, v| u.0.total_cmp(&v.0));
        for w in on_axis.windows(2) {
            g.add_segment(w[0].1, w[1].1, axis);
        }
        g.add_arc(south, north, 180.0, outer);
        // Labels: parts, the near layer, the far air, enclosed air pockets.
        for p in &self.parts {
            let seed = Vec2::new(0.5 * (p.r_inner + p.r_outer), 0.5 * (p.z_min + p.z_max));
            g.add_label(&p.name, seed, self.part_size(p));
        }
        let m = self.air_size_near;
        g.add_label(
            AIR,
            Vec2::new(rb - 0.5 * m, 0.5 * (zb + zt)),
            self.air_size_near,
        );
        let box_extent = rb.hypot(zb.abs().max(zt.abs()));
        g.add_label(
            AIR,
            Vec2::new(0.5 * (box_extent + big_r), 0.0),
            self.air_size_far,
        );
        for seed in air_pockets(&self.parts) {
            g.add_label(AIR, seed, self.air_size_near);
        }
        Ok(g)
    }

    /// The meshed meridian (r, z) mesh with the interface tags of the module
    /// documentation.
    pub fn meridian(&self) -> Result<Mesh2d, MeshError> {
        let g = self.meridian_geometry()?;
        let opts = MeshOptions {
            grading: self.grading,
            max_size: self.air_size_far,
            ..MeshOptions::default()
        };
        let mut m = mesh_geometry(&g, &opts)?;
        tag_interfaces(&mut m, "outer");
        Ok(m)
    }

    /// Estimated tetrahedra of [`CoaxialModel::mesh`], from the parts alone (a lower bound:
    /// the air is left out): each part's meridian rectangle of area A at size h
    /// ([`CoaxialModel::part_size`]) gets
    /// A / (√3/4 · h²) triangles, each revolved into 3 tetrahedra per sector. Infinite or
    /// NaN for degenerate sizes.
    pub fn estimate_tets(&self) -> f64 {
        let triangles: f64 = self
            .parts
            .iter()
            .map(|p| {
                let h = self.part_size(p);
                (p.r_outer - p.r_inner) * (p.z_max - p.z_min) / (0.25 * 3f64.sqrt() * h * h)
            })
            .sum();
        3.0 * self.n_phi() as f64 * triangles
    }

    /// The tetrahedral mesh: [`CoaxialModel::meridian`] revolved into
    /// [`CoaxialModel::n_phi`] sectors.
    pub fn mesh(&self) -> Result<Mesh3d, MeshError> {
        revolve_meridian(&self.meridian()?, self.n_phi())
    }
}

/// Region name of the air.
pub const AIR: &str = "air";

/// Whether `q` lies strictly inside the axis-parallel side s–e.
fn on_side(q: Vec2, s: Vec2, e: Vec2) -> bool {
    if s.y == e.y {
        q.y == s.y && q.x > s.x.min(e.x) && q.x < s.x.max(e.x)
    } else {
        q.x == s.x && q.y > s.y.min(e.y) && q.y < s.y.max(e.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tet_estimate_scales_as_the_inverse_cube_of_the_size() {
        let model = |h: f64| {
            CoaxialModel::new(
                vec![CoaxialPart::new("magnet", 0.0, 5e-3, -1e-2, 1e-2, h)],
                0.1,
            )
        };
        let (coarse, fine) = (model(1e-3).estimate_tets(), model(0.5e-3).estimate_tets());
        // 1/h² meridian triangles × n_φ ∝ 1/h sectors (n_φ rounded up to a multiple of 4).
        assert!((6.0..10.0).contains(&(fine / coarse)), "{coarse} {fine}");
        assert!(model(1e-12).estimate_tets() > 1e25);
    }

    #[test]
    fn wall_layers_refine_thin_parts_in_the_meridian_only() {
        let tube = |layers: usize| {
            let mut m = CoaxialModel::new(
                vec![
                    CoaxialPart::new("magnet", 0.0, 5e-3, -1e-2, 1e-2, 1.5e-3),
                    CoaxialPart::new("cover", 9e-3, 10e-3, -1.5e-2, 1.5e-2, 1.5e-3),
                ],
                0.1,
            );
            m.min_layers = layers;
            m
        };
        let (one, three) = (tube(1), tube(3));
        // The 1 mm wall: 1.5 mm as given → 1/3 mm; the 10 mm magnet keeps its size; the
        // sectors follow the unrefined size.
        assert_eq!(one.part_size(&one.parts[1]), 1.5e-3);
        assert!((three.part_size(&three.parts[1]) - 1e-3 / 3.0).abs() < 1e-15);
        assert_eq!(three.part_size(&three.parts[0]), 1.5e-3);
        assert_eq!(one.n_phi(), three.n_phi());
        // Three layers through the wall in the meshed meridian: the cover's triangles have
        // at least three across (mean area of a 1/3 mm triangle or less).
        let m = three.meridian().unwrap();
        let cover = m.region_names.iter().position(|r| r == "cover").unwrap() as u32;
        let (mut area, mut n) = (0.0, 0usize);
        for (t, &r) in m.triangles.iter().zip(&m.triangle_region) {
            if r == cover {
                let [a, b, c] = t.map(|i| m.nodes[i]);
                area += 0.5 * (b - a).perp(&(c - a)).abs();
                n += 1;
            }
        }
        assert!(area / n as f64 <= 0.25 * 3f64.sqrt() * (1e-3 / 3.0f64).powi(2) * 1.2);
        assert!(three.estimate_tets() > 5.0 * one.estimate_tets());
        for bad in [0, MAX_LAYERS + 1] {
            let e = tube(bad).validate().unwrap_err().to_string();
            assert!(e.contains("min_layers"), "{e}");
        }
    }
}
