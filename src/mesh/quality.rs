//! Mesh quality statistics.

use super::Mesh2d;
use crate::math::Vec2;
use std::fmt;

/// Width of the minimum-angle histogram bins (degrees).
pub const HISTOGRAM_BIN_DEG: f64 = 5.0;
/// Number of bins: [0, 5), [5, 10), …, [55, 60].
pub const HISTOGRAM_BINS: usize = 12;

/// Quality statistics of a triangle mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshQuality {
    /// Number of triangles.
    pub triangles: usize,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of tagged boundary edges.
    pub boundary_edges: usize,
    /// Smallest angle of any triangle (degrees).
    pub min_angle_deg: f64,
    /// Largest angle of any triangle (degrees).
    pub max_angle_deg: f64,
    /// Mean over triangles of the smallest angle (degrees).
    pub mean_min_angle_deg: f64,
    /// Histogram of the triangles' smallest angles: bin k counts triangles with minimum
    /// angle in [5k, 5k+5) degrees (the last bin includes 60°).
    pub min_angle_histogram: [usize; HISTOGRAM_BINS],
    /// Smallest triangle area (m²).
    pub min_area: f64,
    /// Largest triangle area (m²).
    pub max_area: f64,
    /// Mean triangle area (m²).
    pub mean_area: f64,
    /// Sum of the triangle areas (m²).
    pub total_area: f64,
    /// Smallest circumradius / shortest-edge ratio (1/√3 ≈ 0.577 for an equilateral
    /// triangle).
    pub min_radius_edge: f64,
    /// Largest circumradius / shortest-edge ratio (1/(2 sin θ_min) of the worst triangle).
    pub max_radius_edge: f64,
    /// Shortest edge length (m).
    pub min_edge: f64,
    /// Longest edge length (m).
    pub max_edge: f64,
    /// Triangles per region (index = region).
    pub triangles_per_region: Vec<usize>,
    /// Number of clockwise or degenerate triangles (0 for a valid mesh).
    pub inverted: usize,
}

impl MeshQuality {
    /// Compute the statistics of `mesh`.
    pub fn of(mesh: &Mesh2d) -> MeshQuality {
        let mut q = MeshQuality {
            triangles: mesh.triangles.len(),
            nodes: mesh.nodes.len(),
            boundary_edges: mesh.boundary_edges.len(),
            min_angle_deg: f64::INFINITY,
            max_angle_deg: 0.0,
            mean_min_angle_deg: 0.0,
            min_angle_histogram: [0; HISTOGRAM_BINS],
            min_area: f64::INFINITY,
            max_area: 0.0,
            mean_area: 0.0,
            total_area: 0.0,
            min_radius_edge: f64::INFINITY,
            max_radius_edge: 0.0,
            min_edge: f64::INFINITY,
            max_edge: 0.0,
            triangles_per_region: cells_per_region(
                &mesh.triangle_region,
                mesh.triangles.len(),
                mesh.region_names.len(),
            ),
            inverted: 0,
        };
        let mut sum_min = 0.0;
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.nodes[i]);
            let area = 0.5 * (b - a).perp(&(c - a));
            if area <= 0.0 {
                q.inverted += 1;
            }
            let l = |p: Vec2, r: Vec2| (p - r).norm();
            let (la, lb, lc) = (l(b, c), l(c, a), l(a, b));
            // Angles from the law of cosines via atan2 for accuracy.
            let ang = |opp: f64, s1: f64, s2: f64| {
                let cosv = ((s1 * s1 + s2 * s2 - opp * opp) / (2.0 * s1 * s2)).clamp(-1.0, 1.0);
                cosv.acos().to_degrees()
            };
            let angles = [ang(la, lb, lc), ang(lb, lc, la), ang(lc, la, lb)];
            let amin = angles.iter().cloned().fold(f64::INFINITY, f64::min);
            let amax = angles.iter().cloned().fold(0.0, f64::max);
            q.min_angle_deg = q.min_angle_deg.min(amin);
            q.max_angle_deg = q.max_angle_deg.max(amax);
            sum_min += amin;
            let bin = ((amin / HISTOGRAM_BIN_DEG) as usize).min(HISTOGRAM_BINS - 1);
            q.min_angle_histogram[bin] += 1;
            let aa = area.abs();
            q.min_area = q.min_area.min(aa);
            q.max_area = q.max_area.max(aa);
            q.total_area += area;
            let lmin = la.min(lb).min(lc);
            let lmax = la.max(lb).max(lc);
            q.min_edge = q.min_edge.min(lmin);
            q.max_edge = q.max_edge.max(lmax);
            let re = if aa > 0.0 {
                la * lb * lc / (4.0 * aa) / lmin
            } else {
                f64::INFINITY
            };
            q.min_radius_edge = q.min_radius_edge.min(re);
            q.max_radius_edge = q.max_radius_edge.max(re);
        }
        if q.triangles > 0 {
            q.mean_min_angle_deg = sum_min / q.triangles as f64;
            q.mean_area = q.total_area / q.triangles as f64;
        } else {
            q.min_angle_deg = 0.0;
            q.min_area = 0.0;
            q.min_radius_edge = 0.0;
            q.min_edge = 0.0;
        }
        q
    }
}

/// Number of cells in each of `regions` regions, from the region of each of the first
/// `cells` cells (regions out of range are not counted).
pub(super) fn cells_per_region(cell_region: &[u32], cells: usize, regions: usize) -> Vec<usize> {
    let mut count = vec![0; regions];
    for &r in cell_region.iter().take(cells) {
        if let Some(n) = count.get_mut(r as usize) {
            *n += 1;
        }
    }
    count
}

/// The edge-length line of a quality summary, and the count of inverted `cells` if any.
pub(super) fn write_edges_and_inverted(
    f: &mut fmt::Formatter<'_>,
    [min_edge, max_edge]: [f64; 2],
    inverted: usize,
    cells: &str,
) -> fmt::Result {
    writeln!(f, "  edge (m): min {min_edge:.4e}, max {max_edge:.4e}")?;
    if inverted > 0 {
        writeln!(f, "  INVERTED or degenerate {cells}: {inverted}")?;
    }
    Ok(())
}

impl fmt::Display for MeshQuality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "mesh: {} triangles, {} nodes, {} boundary edges",
            self.triangles, self.nodes, self.boundary_edges
        )?;
        writeln!(
            f,
            "  angles (deg): min {:.2}, max {:.2}, mean of minimum {:.2}",
            self.min_angle_deg, self.max_angle_deg, self.mean_min_angle_deg
        )?;
        writeln!(
            f,
            "  radius/shortest edge: min {:.4}, max {:.4}",
            self.min_radius_edge, self.max_radius_edge
        )?;
        writeln!(
            f,
            "  area (m^2): min {:.4e}, mean {:.4e}, max {:.4e}, total {:.6e}",
            self.min_area, self.mean_area, self.max_area, self.total_area
        )?;
        write_edges_and_inverted(
            f,
            [self.min_edge, self.max_edge],
            self.inverted,
            "triangles",
        )?;
        writeln!(f, "  minimum-angle histogram:")?;
        let peak = self
            .min_angle_histogram
            .iter()
            .cloned()
            .max()
            .unwrap_or(0)
            .max(1);
        for (k, &n) in self.min_angle_histogram.iter().enumerate() {
            let lo = k as f64 * HISTOGRAM_BIN_DEG;
            let bar = (40 * n).div_ceil(peak);
            writeln!(
                f,
                "    {:>4.0}-{:<4.0} {:>10} {}",
                lo,
                lo + HISTOGRAM_BIN_DEG,
                n,
                "#".repeat(if n > 0 { bar.max(1) } else { 0 })
            )?;
        }
        Ok(())
    }
}
