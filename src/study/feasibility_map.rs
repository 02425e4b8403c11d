//! `fluxmap feasibility`: the feasibility model of [`crate::blimp::feasibility`] over a
//! field map, and its HDF5 and VTK outputs.
//!
//! HDF5 layout: `/grid/x|y|z` (m), `/ratio [nx,ny,nz,k]` (demand/capacity per channel,
//! dimensionless), `/feasible [nx,ny,nz]` (u8, 1 = every ratio ≤ 1), `/limiting_channel
//! [nx,ny,nz]` (u8, index of the largest ratio), `/moment_limit [nx,ny,nz]` (A·m², the
//! largest free moment magnitude the point tolerates); the channel names (comma separated) are
//! the `channels` attribute of the root and of both per-channel datasets. Root attributes:
//! `frame`, `vehicle_toml` (the vehicle file), `map` (input path), `moment_max_Am2`,
//! `fixed_moment_body_Am2`, `tilt_max_deg`, `drift_max_m_s`, `yaw_deg`, `capacities`,
//! `trim`, `fluxmap_version`.

use std::path::Path;

use crate::blimp::feasibility::{FeasibilityBatch, FeasibilityModel};
use crate::field::grid::Grid3;
use crate::io::files::field_map::GridAxes;
use crate::io::files::field_map::{FieldMapReadError, FieldMapReader, vti_grid};
use crate::io::formats::atomic::Staged;
use crate::io::formats::h5write::{
    AttrValue, FLUXMAP_VERSION, H5Dtype, H5Plan, H5WriteError, H5Writer,
};
use crate::io::formats::vtk::{VtiArray, VtiWriter, VtkError};
use crate::study::field_map::planes_per_slab;

/// Why a feasibility map failed; nothing is written.
#[derive(Debug, thiserror::Error)]
pub enum FeasibilityMapError {
    /// The input map is unreadable or not in the SPEC layout.
    #[error(transparent)]
    Read(#[from] FieldMapReadError),
    /// HDF5 output failed.
    #[error(transparent)]
    H5(#[from] H5WriteError),
    /// VTK output failed.
    #[error(transparent)]
    Vtk(#[from] VtkError),
}

/// The model evaluated at every node of a map.
#[derive(Debug, Clone)]
pub struct FeasibilityMap {
    /// The map grid.
    pub grid: Grid3,
    /// Per-node results in grid order (x slowest, z fastest).
    pub batch: FeasibilityBatch,
}

/// Evaluate `model` at every node of `map`, reading a few x-planes at a time;
/// `progress(done, total)` counts nodes.
pub fn evaluate_map(
    map: &FieldMapReader,
    model: &FeasibilityModel,
    progress: &dyn Fn(u64, u64),
) -> Result<FeasibilityMap, FeasibilityMapError> {
    let grid = *map.grid();
    let nx = grid.x.n();
    let rows = planes_per_slab(&grid);
    let k = model.channels().len();
    let mut batch = FeasibilityBatch {
        ratio: Vec::with_capacity(grid.len() * k),
        feasible: Vec::with_capacity(grid.len()),
        limiting: Vec::with_capacity(grid.len()),
        moment_limit_am2: Vec::with_capacity(grid.len()),
    };
    for i0 in (0..nx).step_by(rows) {
        let slab = map.read_slab(i0..(i0 + rows).min(nx))?;
        let part = model.evaluate_batch(&slab.b, &slab.g);
        batch.ratio.extend(part.ratio);
        batch.feasible.extend(part.feasible);
        batch.limiting.extend(part.limiting);
        batch.moment_limit_am2.extend(part.moment_limit_am2);
        progress(
            ((i0 + rows).min(nx) * grid.plane_len()) as u64,
            grid.len() as u64,
        );
    }
    Ok(FeasibilityMap { grid, batch })
}

/// Write the HDF5 feasibility map (layout in the module docs); `vehicle_toml` is the
/// vehicle file's text and `map_path` the input map's name, both stored as attributes.
/// Returns the complete file for [`commit_all`](crate::io::formats::atomic::commit_all).
pub fn write_feasibility_h5(
    out: &Path,
    result: &FeasibilityMap,
    model: &FeasibilityModel,
    vehicle_toml: &str,
    map_path: &str,
) -> Result<Staged, FeasibilityMapError> {
    let grid = &result.grid;
    let [nx, ny, nz] = grid.shape();
    let k = model.channels().len();
    let names = AttrValue::Str(model.channels().join(","));
    let p = model.params();
    let mut plan = H5Plan::new();
    let axes = GridAxes::plan(&mut plan, grid)?;
    let ratio = plan.add_dataset("/ratio", &[nx, ny, nz, k], H5Dtype::F64)?;
    let feasible = plan.add_dataset("/feasible", &[nx, ny, nz], H5Dtype::U8)?;
    let limiting = plan.add_dataset("/limiting_channel", &[nx, ny, nz], H5Dtype::U8)?;
    let limit = plan.add_dataset("/moment_limit", &[nx, ny, nz], H5Dtype::F64)?;
    plan.set_dataset_attr(limit, "units", AttrValue::Str("A m^2".into()))?;
    plan.set_dataset_attr(ratio, "units", AttrValue::Str("1".into()))?;
    plan.set_dataset_attr(ratio, "channels", names.clone())?;
    plan.set_dataset_attr(limiting, "channels", names.clone())?;
    let root: [(&str, AttrValue); 12] = [
        ("frame", AttrValue::Str("FCC".into())),
        ("channels", names),
        ("vehicle_toml", AttrValue::Str(vehicle_toml.into())),
        ("map", AttrValue::Str(map_path.into())),
        ("moment_max_Am2", AttrValue::F64(p.moment_max_am2)),
        (
            "fixed_moment_body_Am2",
            AttrValue::F64Array(p.fixed_moment_body_am2.as_slice().to_vec()),
        ),
        ("tilt_max_deg", AttrValue::F64(p.tilt_max_rad.to_degrees())),
        ("drift_max_m_s", AttrValue::F64(p.drift_max_m_s)),
        ("yaw_deg", AttrValue::F64(p.yaw_rad.to_degrees())),
        (
            "capacities",
            AttrValue::F64Array(model.capacities().to_vec()),
        ),
        ("trim", AttrValue::F64Array(model.trim().to_vec())),
        ("fluxmap_version", AttrValue::Str(FLUXMAP_VERSION.into())),
    ];
    for (name, value) in root {
        plan.set_attr("/", name, value)?;
    }
    let w = H5Writer::create(out, &plan)?;
    axes.write(&w, grid)?;
    let b = &result.batch;
    w.write_all(ratio, &b.ratio)?;
    let flags: Vec<u8> = b.feasible.iter().map(|&f| u8::from(f)).collect();
    w.write_all(feasible, &flags)?;
    w.write_all(limiting, &b.limiting)?;
    w.write_all(limit, &b.moment_limit_am2)?;
    Ok(w.stage()?)
}

/// Write a VTK ImageData file: `ratio_<channel>` per channel, `max_ratio`, `feasible`
/// (0/1), `limiting_channel` (index) and `moment_limit` (A·m²) as scalars. Returns the
/// complete file for [`commit_all`](crate::io::formats::atomic::commit_all).
pub fn write_feasibility_vti(
    out: &Path,
    result: &FeasibilityMap,
    model: &FeasibilityModel,
) -> Result<Staged, FeasibilityMapError> {
    let names = model.channels();
    let k = names.len();
    let mut arrays: Vec<VtiArray> = names
        .iter()
        .map(|n| VtiArray::scalar(format!("ratio_{n}")))
        .collect();
    arrays.extend(
        ["max_ratio", "feasible", "limiting_channel", "moment_limit"].map(VtiArray::scalar),
    );
    let v = VtiWriter::create(out, &vti_grid(&result.grid), &arrays)?;
    let b = &result.batch;
    for c in 0..k {
        let col: Vec<f64> = b.ratio.iter().skip(c).step_by(k).copied().collect();
        v.write_slab(c, 0, &col)?;
    }
    let max: Vec<f64> = b
        .ratio
        .chunks(k)
        .zip(&b.limiting)
        .map(|(r, &l)| r[l as usize])
        .collect();
    v.write_slab(k, 0, &max)?;
    let flags: Vec<f64> = b.feasible.iter().map(|&f| f64::from(u8::from(f))).collect();
    v.write_slab(k + 1, 0, &flags)?;
    let lim: Vec<f64> = b.limiting.iter().map(|&l| f64::from(l)).collect();
    v.write_slab(k + 2, 0, &lim)?;
    v.write_slab(k + 3, 0, &b.moment_limit_am2)?;
    Ok(v.stage()?)
}
