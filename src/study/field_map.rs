//! Gridded field maps (SPEC §6): evaluate a [`FieldSource`] on a regular grid and stream
//! the result to HDF5 (and optionally VTK) in bounded memory.
//!
//! The grid is walked in C order (x slowest) in runs of at most [`CHUNK_POINTS`] points;
//! each run is evaluated in parallel and written at its offset in contiguous datasets, so peak memory is a few run buffers whatever the grid size. With `--vtk` the
//! runs are whole x-planes (VTK stores x fastest), so memory is then ≈ 250 B × ny·nz at
//! least. Both files are written under temporary names and renamed together, only when
//! both are complete (`io::formats::atomic`).

use std::path::Path;
use std::time::Instant;

use crate::field::FieldSource;
use crate::field::batch::evaluate_parallel;
use crate::field::grid::Grid3;
use crate::io::files::field_map::{FieldMapSpec, FieldMapWriter, vti_grid};
use crate::io::formats::atomic::{CommitError, RunFiles, commit_all};
use crate::io::formats::h5write::H5WriteError;
use crate::io::formats::vtk::{VtiArray, VtiWriter, VtkError};
use crate::math::{FieldSample, Vec3};

/// Target number of points per slab (≈ 13 MB of samples).
pub const CHUNK_POINTS: usize = 1 << 17;

/// A failure while producing a map; no output file is left behind.
#[derive(Debug, thiserror::Error)]
pub enum MapError {
    /// HDF5 output failed.
    #[error(transparent)]
    H5(#[from] H5WriteError),
    /// VTK output failed.
    #[error(transparent)]
    Vtk(#[from] VtkError),
    /// The finished outputs could not be renamed into place.
    #[error(transparent)]
    Commit(#[from] CommitError),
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
    /// Largest |∇·B| = |trace G| relative to ‖G‖ over the grid, a consistency check of the
    /// Jacobians (round-off level for exact sources).
    pub max_rel_divergence: f64,
    /// Wall time (s).
    pub seconds: f64,
    /// Evaluated and written points per second.
    pub points_per_second: f64,
}

/// x-planes per slab for `grid`: about [`CHUNK_POINTS`] points, at least one plane.
pub fn planes_per_slab(grid: &Grid3) -> usize {
    (CHUNK_POINTS / grid.plane_len().max(1)).max(1)
}

/// The VTK arrays of a field map, in the order [`write_vti_field_slab`] fills them.
pub fn field_vti_arrays() -> [VtiArray; 3] {
    [
        VtiArray::vector("B"),
        VtiArray::scalar("Bmag"),
        VtiArray::tensor("gradB"),
    ]
}

/// Write B, |B| and the row-major Jacobian of the slab starting at x-plane `i0`.
pub fn write_vti_field_slab(
    v: &VtiWriter,
    i0: usize,
    samples: &[FieldSample],
) -> Result<(), VtkError> {
    let b: Vec<f64> = samples.iter().flat_map(|s| [s.b.x, s.b.y, s.b.z]).collect();
    v.write_slab(0, i0, &b)?;
    let bm: Vec<f64> = samples.iter().map(|s| s.b.norm()).collect();
    v.write_slab(1, i0, &bm)?;
    let g: Vec<f64> = samples
        .iter()
        .flat_map(|s| s.g.transpose().iter().copied().collect::<Vec<_>>())
        .collect();
    v.write_slab(2, i0, &g)
}

/// The points of the flat C-order index range `range` of `grid`.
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

/// Register the outputs of a map run in `files` — the HDF5 map `out` and an optional `.vti`
/// `vtk`, sized `points` × their bytes per point, named `labels` (`["--out", "--vtk"]` in the
/// CLI) in messages — and check every file planned (inputs, collisions, directories, free
/// space) before the work starts.
pub fn plan_map_outputs(
    files: &mut RunFiles,
    labels: [&str; 2],
    out: &Path,
    vtk: Option<&Path>,
    points: u64,
    h5_bytes_per_point: u64,
    vti_bytes_per_point: u64,
) -> Result<(), CommitError> {
    files.output(labels[0], out, points.saturating_mul(h5_bytes_per_point))?;
    if let Some(v) = vtk {
        files.output(labels[1], v, points.saturating_mul(vti_bytes_per_point))?;
    }
    files.check()
}

/// Evaluate `source` on `grid` and write the SPEC §6 map (with `/on_source`) to `out`,
/// and a `.vti` to `vtk`. `progress` is called with the number of points done so far.
pub fn write_field_map(
    source: &(impl FieldSource + ?Sized),
    grid: &Grid3,
    source_toml: &str,
    out: &Path,
    vtk: Option<&Path>,
    progress: &dyn Fn(u64),
) -> Result<MapSummary, MapError> {
    let t0 = Instant::now();
    let mut spec = FieldMapSpec::new(*grid, source_toml);
    spec.on_source = true;
    let h5 = FieldMapWriter::create(out, &spec)?;
    let vti = vtk
        .map(|p| VtiWriter::create(p, &vti_grid(grid), &field_vti_arrays()))
        .transpose()?;
    // Without VTK, chunks are flat C-order runs of at most CHUNK_POINTS points, so memory
    // is bounded for any grid shape. VTK's x-fastest order is written by whole x-planes.
    let n = grid.len();
    let step = if vti.is_some() {
        planes_per_slab(grid) * grid.plane_len()
    } else {
        CHUNK_POINTS
    };
    let mut stats = Stats::default();
    let mut samples = Vec::new();
    for start in (0..n).step_by(step.max(1)) {
        let end = (start + step).min(n);
        let pts = grid_points(grid, start..end);
        samples.resize(pts.len(), FieldSample::ZERO);
        evaluate_parallel(source, &pts, &mut samples);
        for (p, s) in pts.iter().zip(&samples) {
            stats.add(p, s);
        }
        h5.write_points(start, &samples)?;
        if let Some(v) = &vti {
            write_vti_field_slab(v, start / grid.plane_len(), &samples)?;
        }
        progress(end as u64);
    }
    let mut staged = vec![h5.stage()?];
    if let Some(v) = vti {
        staged.push(v.stage()?);
    }
    commit_all(staged)?;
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
