//! The feasibility map file (schema: `docs/feasibility-map.md`): the model of
//! [`crate::blimp::feasibility`] at every node of a field map, as HDF5
//! ([`write_feasibility_h5`], read back by [`read_feasibility_map`]) and as a VTK ImageData
//! twin ([`write_feasibility_vti`]).
//!
//! HDF5 layout: `/grid/x|y|z` (m), `/ratio [nx,ny,nz,k]` (demand/capacity per channel,
//! dimensionless), `/feasible [nx,ny,nz]` (u8, 1 = every ratio ≤ 1), `/limiting_channel
//! [nx,ny,nz]` (u8, index of the largest ratio), `/moment_limit [nx,ny,nz]` (A·m², the
//! largest free moment magnitude the point tolerates); the channel names (comma separated) are
//! the `channels` attribute of the root and of both per-channel datasets. Root attributes:
//! `frame`, `vehicle_toml` (the vehicle file), `map` (input path), `moment_max_Am2`,
//! `fixed_moment_body_Am2`, `tilt_max_deg`, `drift_max_m_s`, `yaw_deg`, `capacities`,
//! `trim`, `fluxmap_version`.

use std::path::{Path, PathBuf};

use crate::blimp::feasibility::{FeasibilityBatch, FeasibilityModel};
use crate::field::grid::Grid3;
use crate::io::files::field_map::{FieldMapReadError, GridAxes, read_grid, vti_grid};
use crate::io::formats::atomic::Staged;
use crate::io::formats::h5read::{
    H5ReadError, attrs_of, check_shape, dataset, open, read_err, require_dtype, shape_of,
    string_attr,
};
use crate::io::formats::h5write::{
    AttrValue, FLUXMAP_VERSION, H5Dtype, H5Plan, H5WriteError, H5Writer,
};
use crate::io::formats::vtk::{VtiArray, VtiWriter, VtkError};
use crate::math::Vec3;

/// The model evaluated at every node of a map.
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibilityMap {
    /// The map grid.
    pub grid: Grid3,
    /// Per-node results in grid order (x slowest, z fastest).
    pub batch: FeasibilityBatch,
}

/// A feasibility file that could not be written; nothing appears under its name.
#[derive(Debug, thiserror::Error)]
pub enum FeasibilityWriteError {
    /// HDF5 output failed.
    #[error(transparent)]
    H5(#[from] H5WriteError),
    /// VTK output failed.
    #[error(transparent)]
    Vtk(#[from] VtkError),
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
) -> Result<Staged, FeasibilityWriteError> {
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
) -> Result<Staged, FeasibilityWriteError> {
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

// Reading

/// Why a feasibility map could not be read.
#[derive(Debug, thiserror::Error)]
pub enum FeasibilityMapReadError {
    /// Opening or reading the file, a missing or mistyped dataset or attribute.
    #[error(transparent)]
    H5(#[from] H5ReadError),
    /// The grid axes are not a uniform grid.
    #[error(transparent)]
    Grid(#[from] FieldMapReadError),
    /// An attribute that contradicts the datasets.
    #[error("{}: {message}", path.display())]
    Layout {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A feasibility map read back: the per-node results and the run's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibilityMapFile {
    /// Grid and per-node results.
    pub map: FeasibilityMap,
    /// Channel names, in `/ratio` order.
    pub channels: Vec<String>,
    /// Magnitude m0 of the free moment (A·m²).
    pub moment_max_am2: f64,
    /// The fixed moment in body axes (A·m²).
    pub fixed_moment_body_am2: Vec3,
    /// Largest roll/pitch tilt (degrees).
    pub tilt_max_deg: f64,
    /// Largest sideways drift (m/s).
    pub drift_max_m_s: f64,
    /// Heading of the level vehicle (degrees).
    pub yaw_deg: f64,
    /// Capacity per channel.
    pub capacities: Vec<f64>,
    /// Hover trim per channel.
    pub trim: Vec<f64>,
    /// The vehicle file's text.
    pub vehicle_toml: String,
    /// The input map's path as given.
    pub map_path: String,
    /// The writing crate's version.
    pub fluxmap_version: String,
}

/// Read a feasibility map written by [`write_feasibility_h5`], checking every dataset's
/// type and shape against the grid and the `channels` attribute.
pub fn read_feasibility_map(path: &Path) -> Result<FeasibilityMapFile, FeasibilityMapReadError> {
    let file = open(path)?;
    let attrs = attrs_of(&file, path, "/")?;
    let layout = |message: String| FeasibilityMapReadError::Layout {
        path: path.to_path_buf(),
        message,
    };
    let number = |name: &str| match attrs.iter().find(|(k, _)| k == name) {
        Some((_, AttrValue::F64(v))) => Ok(*v),
        _ => Err(layout(format!("root attribute `{name}` is not a number"))),
    };
    let numbers = |name: &str, len: usize| match attrs.iter().find(|(k, _)| k == name) {
        Some((_, AttrValue::F64Array(v))) if v.len() == len => Ok(v.clone()),
        _ => Err(layout(format!(
            "root attribute `{name}` is not an array of {len} numbers"
        ))),
    };
    let frame = string_attr(&attrs, path, "frame")?;
    if frame != "FCC" {
        return Err(layout(format!("frame is {frame:?}, expected \"FCC\"")));
    }
    let channels: Vec<String> = string_attr(&attrs, path, "channels")?
        .split(',')
        .map(String::from)
        .collect();
    let k = channels.len();
    let grid = read_grid(&file, path)?;
    let [nx, ny, nz] = grid.shape();
    let read = |name: &str, shape: Vec<usize>, dtype, label| {
        let ds = dataset(&file, path, name)?;
        require_dtype(&ds, path, name, dtype, label)?;
        check_shape(path, name, shape_of(&ds, path, name)?, shape)?;
        Ok::<_, H5ReadError>(ds)
    };
    let f64s = |name: &str, shape: Vec<usize>| {
        read(name, shape, hdf5_pure::DType::F64, "f64")?
            .read_f64()
            .map_err(read_err(path, name))
    };
    let u8s = |name: &str| {
        read(name, vec![nx, ny, nz], hdf5_pure::DType::U8, "u8")?
            .read_u8()
            .map_err(read_err(path, name))
    };
    let batch = FeasibilityBatch {
        ratio: f64s("/ratio", vec![nx, ny, nz, k])?,
        feasible: u8s("/feasible")?.into_iter().map(|f| f != 0).collect(),
        limiting: u8s("/limiting_channel")?,
        moment_limit_am2: f64s("/moment_limit", vec![nx, ny, nz])?,
    };
    let body = numbers("fixed_moment_body_Am2", 3)?;
    Ok(FeasibilityMapFile {
        map: FeasibilityMap { grid, batch },
        moment_max_am2: number("moment_max_Am2")?,
        fixed_moment_body_am2: Vec3::from_column_slice(&body),
        tilt_max_deg: number("tilt_max_deg")?,
        drift_max_m_s: number("drift_max_m_s")?,
        yaw_deg: number("yaw_deg")?,
        capacities: numbers("capacities", k)?,
        trim: numbers("trim", k)?,
        vehicle_toml: string_attr(&attrs, path, "vehicle_toml")?,
        map_path: string_attr(&attrs, path, "map")?,
        fluxmap_version: string_attr(&attrs, path, "fluxmap_version")?,
        channels,
    })
}
