//! Gridded field maps (SPEC §6): evaluate a [`FieldSource`] on a regular grid and stream
//! the result to HDF5 (and optionally VTK) in bounded memory.
//!
//! The grid is walked in C order (x slowest) in chunks of at most [`CHUNK_POINTS`] points;
//! each chunk is evaluated in parallel and written at its offset in preallocated
//! contiguous datasets, so peak memory is a few chunk buffers whatever the grid size.
//! Both files are written under temporary names and renamed only when complete.

use std::path::Path;
use std::time::Instant;

use crate::field::FieldSource;
use crate::field::batch::evaluate_parallel;
use crate::field::grid::Grid3;
use crate::io::h5write::{H5Error, H5Plan, H5Writer};
use crate::io::vtk::{VtkError, VtkWriter};
use crate::math::{FieldSample, Vec3};

/// Points evaluated and written per chunk (≈ 14 MB of samples).
pub const CHUNK_POINTS: usize = 1 << 17;

/// A failure while producing a map; no output file is left behind.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// HDF5 output failed.
    #[error(transparent)]
    H5(#[from] H5Error),
    /// VTK output failed.
    #[error(transparent)]
    Vtk(#[from] VtkError),
}

/// What a map run produced, for reports and `--json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MapSummary {
    /// Grid shape `[nx, ny, nz]`.
    pub shape: [usize; 3],
    /// Number of grid points.
    pub points: usize,
    /// Points lying on a filament wire or dipole (B there holds only the other sources).
    pub on_source_points: usize,
    /// Largest |B| on the grid (T).
    pub max_bmag_t: f64,
    /// Where the largest |B| is (m).
    pub max_bmag_at_m: [f64; 3],
    /// Largest |∇·B| = |trace G| relative to ‖G‖ over the grid (a consistency check:
    /// ≈ 1e-12 for exact sources outside windings; inside a winding G is not symmetric but
    /// is still traceless).
    pub max_rel_divergence: f64,
    /// Wall time (s).
    pub seconds: f64,
    /// Evaluated points per second.
    pub points_per_second: f64,
}

/// Root attributes of a map besides the grid: `frame`, `units`, `source_toml`,
/// `fluxmap_version`, plus any extras (e.g. import provenance).
pub fn standard_attributes(source_toml: &str) -> Vec<(String, String)> {
    vec![
        ("frame".into(), "FCC".into()),
        (
            "units".into(),
            "grid: m; B, Bmag: T; gradB: T/m, gradB[..., i, j] = dB_i/dx_j".into(),
        ),
        ("source_toml".into(), source_toml.into()),
        ("fluxmap_version".into(), env!("CARGO_PKG_VERSION").into()),
    ]
}

/// The HDF5 layout of a field map on `grid`: `/grid/{x,y,z}`, `/B`, `/gradB`, `/Bmag`,
/// `/on_source`, with the given root attributes.
pub fn field_map_plan(grid: &Grid3, attributes: &[(String, String)]) -> H5Plan {
    let [nx, ny, nz] = grid.shape().map(|n| n as u64);
    let mut plan = H5Plan::new();
    plan.add_group("grid");
    plan.add_dataset_f64("grid/x", &[nx]);
    plan.add_dataset_f64("grid/y", &[ny]);
    plan.add_dataset_f64("grid/z", &[nz]);
    plan.add_dataset_f64("B", &[nx, ny, nz, 3]);
    plan.add_dataset_f64("gradB", &[nx, ny, nz, 3, 3]);
    plan.add_dataset_f64("Bmag", &[nx, ny, nz]);
    plan.add_dataset_u8("on_source", &[nx, ny, nz]);
    for (k, v) in attributes {
        plan.set_root_attr_str(k, v);
    }
    plan
}

/// Write `/grid/{x,y,z}` of `grid`.
pub fn write_grid_axes(w: &mut H5Writer, grid: &Grid3) -> Result<(), H5Error> {
    w.write_f64("grid/x", 0, &grid.x.coordinates())?;
    w.write_f64("grid/y", 0, &grid.y.coordinates())?;
    w.write_f64("grid/z", 0, &grid.z.coordinates())?;
    Ok(())
}

/// Points of the flat C-order index range `range` of `grid`.
pub fn grid_points(grid: &Grid3, range: std::ops::Range<usize>) -> Vec<Vec3> {
    range
        .map(|idx| {
            let (i, j, k) = grid.unravel(idx);
            grid.point(i, j, k)
        })
        .collect()
}

/// Running statistics over the samples of a map.
#[derive(Default)]
struct Stats {
    on_source: usize,
    max_bmag: f64,
    max_at: Vec3,
    max_div: f64,
}

impl Stats {
    fn add(&mut self, p: &Vec3, s: &FieldSample) {
        self.on_source += usize::from(s.on_source);
        let m = s.b.norm();
        if m > self.max_bmag {
            self.max_bmag = m;
            self.max_at = *p;
        }
        let gn = s.g.norm();
        if gn > 0.0 {
            self.max_div = self.max_div.max(s.g.trace().abs() / gn);
        }
    }
}

/// Evaluate `source` on `grid` and write the SPEC §6 map to `out` (and a `.vti` to
/// `vtk`). `progress` is called with the number of points done so far.
pub fn write_field_map(
    source: &(impl FieldSource + ?Sized),
    grid: &Grid3,
    source_toml: &str,
    out: &Path,
    vtk: Option<&Path>,
    progress: &dyn Fn(u64),
) -> Result<MapSummary, MapError> {
    let t0 = Instant::now();
    let mut h5 = H5Writer::create(out, field_map_plan(grid, &standard_attributes(source_toml)))?;
    write_grid_axes(&mut h5, grid)?;
    let mut vti = match vtk {
        Some(p) => Some(VtkWriter::create(p, grid, &[("B", 3), ("Bmag", 1), ("gradB", 9)])?),
        None => None,
    };
    let n = grid.len();
    let mut stats = Stats::default();
    let mut samples = vec![FieldSample::ZERO; CHUNK_POINTS.min(n)];
    let (mut b, mut g, mut bm, mut on) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for start in (0..n).step_by(CHUNK_POINTS) {
        let end = (start + CHUNK_POINTS).min(n);
        let pts = grid_points(grid, start..end);
        let s = &mut samples[..end - start];
        evaluate_parallel(source, &pts, s);
        b.clear();
        g.clear();
        bm.clear();
        on.clear();
        for (p, x) in pts.iter().zip(s.iter()) {
            stats.add(p, x);
            b.extend_from_slice(x.b.as_slice());
            g.extend(x.g.transpose().iter()); // row-major: i then j
            bm.push(x.b.norm());
            on.push(u8::from(x.on_source));
        }
        h5.write_f64("B", start as u64 * 3, &b)?;
        h5.write_f64("gradB", start as u64 * 9, &g)?;
        h5.write_f64("Bmag", start as u64, &bm)?;
        h5.write_u8("on_source", start as u64, &on)?;
        if let Some(v) = vti.as_mut() {
            v.write_points(start, &[&b, &bm, &g])?;
        }
        progress(end as u64);
    }
    if let Some(v) = vti {
        v.finish()?;
    }
    h5.finish()?;
    let seconds = t0.elapsed().as_secs_f64();
    Ok(MapSummary {
        shape: grid.shape(),
        points: n,
        on_source_points: stats.on_source,
        max_bmag_t: stats.max_bmag,
        max_bmag_at_m: stats.max_at.into(),
        max_rel_divergence: stats.max_div,
        seconds,
        points_per_second: n as f64 / seconds.max(1e-9),
    })
}
