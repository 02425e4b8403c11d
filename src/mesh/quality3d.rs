//! Quality statistics of a tetrahedral mesh.
//!
//! Per tetrahedron: signed volume V; the six dihedral angles θ_ij = π − ∠(n_i, n_j)
//! between the outward normals of the faces opposite nodes i and j; the radius ratio
//! ρ = 3 r_in / R_circ (1 for the regular tetrahedron, → 0 for degenerate ones), with
//! r_in = 3V / (sum of face areas) and R_circ = |a|²(b×c) + |b|²(c×a) + |c|²(a×b)| / (12 V)
//! for the edge vectors a, b, c from node 0.

use super::Mesh3d;
use super::mesh3d::six_volume;
use super::quality::{cells_per_region, write_edges_and_inverted};
use crate::math::Vec3;
use std::fmt;

/// Quality statistics of a [`Mesh3d`].
#[derive(Clone, Debug, PartialEq)]
pub struct MeshQuality3d {
    /// Number of tetrahedra.
    pub tets: usize,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of tagged boundary faces.
    pub boundary_faces: usize,
    /// Smallest tetrahedron volume (m³; signed, so ≤ 0 flags inverted elements).
    pub min_volume: f64,
    /// Largest tetrahedron volume (m³).
    pub max_volume: f64,
    /// Sum of the signed volumes (m³).
    pub total_volume: f64,
    /// Smallest dihedral angle of any tetrahedron (degrees).
    pub min_dihedral_deg: f64,
    /// Largest dihedral angle of any tetrahedron (degrees).
    pub max_dihedral_deg: f64,
    /// Smallest radius ratio 3 r_in / R_circ.
    pub min_radius_ratio: f64,
    /// Mean radius ratio.
    pub mean_radius_ratio: f64,
    /// Shortest edge (m).
    pub min_edge: f64,
    /// Longest edge (m).
    pub max_edge: f64,
    /// Tetrahedra per region (index = region).
    pub tets_per_region: Vec<usize>,
    /// Number of tetrahedra with a volume ≤ 0 (0 for a valid mesh).
    pub inverted: usize,
}

/// Shape measures of one tetrahedron.
struct TetShape {
    volume: f64,
    min_dihedral: f64,
    max_dihedral: f64,
    radius_ratio: f64,
    min_edge: f64,
    max_edge: f64,
}

fn shape(p: [Vec3; 4]) -> TetShape {
    let (a, b, c) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
    let six_v = six_volume(p);
    // Area vectors of the faces opposite each node, all inward for six_v > 0 (the angle
    // between two of them is the angle between the outward normals).
    let faces = [
        (p[3] - p[1]).cross(&(p[2] - p[1])),
        b.cross(&c),
        c.cross(&a),
        a.cross(&b),
    ];
    let areas = faces.map(|f| f.norm());
    let (mut dmin, mut dmax) = (f64::INFINITY, 0.0f64);
    for i in 0..4 {
        for j in i + 1..4 {
            let cosv = (faces[i].dot(&faces[j]) / (areas[i] * areas[j])).clamp(-1.0, 1.0);
            let theta = std::f64::consts::PI - cosv.acos();
            dmin = dmin.min(theta);
            dmax = dmax.max(theta);
        }
    }
    let num =
        faces[1] * a.norm_squared() + faces[2] * b.norm_squared() + faces[3] * c.norm_squared();
    let volume = six_v / 6.0;
    let radius_ratio = if six_v > 0.0 {
        let r_circ = num.norm() / (2.0 * six_v);
        let r_in = 3.0 * volume / areas.iter().map(|s| 0.5 * s).sum::<f64>();
        3.0 * r_in / r_circ
    } else {
        0.0
    };
    let edges = [a, b, c, p[2] - p[1], p[3] - p[1], p[3] - p[2]].map(|e| e.norm());
    TetShape {
        volume,
        min_dihedral: dmin.to_degrees(),
        max_dihedral: dmax.to_degrees(),
        radius_ratio,
        min_edge: edges.iter().copied().fold(f64::INFINITY, f64::min),
        max_edge: edges.iter().copied().fold(0.0, f64::max),
    }
}

impl MeshQuality3d {
    /// Compute the statistics of `mesh`.
    pub fn of(mesh: &Mesh3d) -> MeshQuality3d {
        let mut q = MeshQuality3d {
            tets: mesh.tets.len(),
            nodes: mesh.nodes.len(),
            boundary_faces: mesh.boundary_faces.len(),
            min_volume: f64::INFINITY,
            max_volume: f64::NEG_INFINITY,
            total_volume: 0.0,
            min_dihedral_deg: f64::INFINITY,
            max_dihedral_deg: 0.0,
            min_radius_ratio: f64::INFINITY,
            mean_radius_ratio: 0.0,
            min_edge: f64::INFINITY,
            max_edge: 0.0,
            tets_per_region: cells_per_region(
                &mesh.tet_region,
                mesh.tets.len(),
                mesh.region_names.len(),
            ),
            inverted: 0,
        };
        let mut sum_ratio = 0.0;
        for t in &mesh.tets {
            let s = shape(t.map(|i| mesh.nodes[i]));
            if s.volume <= 0.0 {
                q.inverted += 1;
            }
            q.min_volume = q.min_volume.min(s.volume);
            q.max_volume = q.max_volume.max(s.volume);
            q.total_volume += s.volume;
            q.min_dihedral_deg = q.min_dihedral_deg.min(s.min_dihedral);
            q.max_dihedral_deg = q.max_dihedral_deg.max(s.max_dihedral);
            q.min_radius_ratio = q.min_radius_ratio.min(s.radius_ratio);
            sum_ratio += s.radius_ratio;
            q.min_edge = q.min_edge.min(s.min_edge);
            q.max_edge = q.max_edge.max(s.max_edge);
        }
        if q.tets > 0 {
            q.mean_radius_ratio = sum_ratio / q.tets as f64;
        } else {
            q.min_volume = 0.0;
            q.max_volume = 0.0;
            q.min_dihedral_deg = 0.0;
            q.min_radius_ratio = 0.0;
            q.min_edge = 0.0;
        }
        q
    }
}

impl fmt::Display for MeshQuality3d {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "mesh: {} tetrahedra, {} nodes, {} boundary faces",
            self.tets, self.nodes, self.boundary_faces
        )?;
        writeln!(
            f,
            "  dihedral angles (deg): min {:.2}, max {:.2}",
            self.min_dihedral_deg, self.max_dihedral_deg
        )?;
        writeln!(
            f,
            "  radius ratio 3 r_in/R_circ: min {:.4}, mean {:.4}",
            self.min_radius_ratio, self.mean_radius_ratio
        )?;
        writeln!(
            f,
            "  volume (m^3): min {:.4e}, max {:.4e}, total {:.6e}",
            self.min_volume, self.max_volume, self.total_volume
        )?;
        write_edges_and_inverted(
            f,
            [self.min_edge, self.max_edge],
            self.inverted,
            "tetrahedra",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_tetrahedron_is_perfect() {
        // Positively oriented (the other order has volume −8/3 and ratio 0).
        let s = shape([
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(1.0, -1.0, -1.0),
            Vec3::new(-1.0, -1.0, 1.0),
        ]);
        let theta = (1.0f64 / 3.0).acos().to_degrees(); // 70.528779°
        assert!((s.min_dihedral - theta).abs() < 1e-9 && (s.max_dihedral - theta).abs() < 1e-9);
        assert!((s.radius_ratio - 1.0).abs() < 1e-12);
        assert!((s.volume - 8.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn corner_tetrahedron() {
        // Unit corner: dihedrals 90° (three edges at the origin) and acos(1/√3) (the
        // others); R_circ = √3/2, r_in = 1/(3 + √3).
        let s = shape([Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::z()]);
        assert!((s.max_dihedral - 90.0).abs() < 1e-9);
        let small = (1.0f64 / 3.0f64.sqrt()).acos().to_degrees();
        assert!((s.min_dihedral - small).abs() < 1e-9);
        let expect = 3.0 / (3.0 + 3.0f64.sqrt()) / (3.0f64.sqrt() / 2.0);
        assert!((s.radius_ratio - expect).abs() < 1e-12);
    }
}
