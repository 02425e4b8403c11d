//! The disturbance map file (schema: `docs/disturbance-map.md`): a SPEC §6 field map (see
//! `io::files::field_map`) plus the force and torque on a fixed dipole at every node,
//! `/force`, `/torque` `[nx,ny,nz,3]` (N, N·m, FCC frame), and their worst cases over
//! the moment's orientation, `/force_max`, `/torque_max` `[nx,ny,nz]`; the moment is in
//! the root attributes `moment_fcc_Am2` and, when it was given in body axes,
//! `moment_body_Am2` and `attitude_roll_pitch_yaw_rad`. Written by x-slabs
//! ([`DisturbanceMapWriter`], with the `.vti` twin of [`disturbance_vti_arrays`] and
//! [`write_vti_slab`]), read whole ([`read_disturbance_map`]).

use std::path::Path;

use crate::field::grid::Grid3;
use crate::io::files::field_map::{
    FieldMapData, FieldMapReadError, FieldMapSpec, FieldMapWriter, read_field_map,
};
use crate::io::formats::atomic::Staged;
use crate::io::formats::h5read::{H5ReadError, check_shape, read_dataset_f64};
use crate::io::formats::h5write::{AttrValue, DatasetId, H5Dtype, H5WriteError};
use crate::io::formats::vtk::{VtiArray, VtiWriter, VtkError};
use crate::math::{FieldSample, Vec3};

/// The dipole of a disturbance map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceMoment {
    /// The moment in FCC components (A·m²).
    pub fcc_am2: Vec3,
    /// When the moment was given in body axes: those components (A·m²) and the attitude
    /// (roll, pitch, yaw in rad, SPEC §1) that turned them into `fcc_am2`.
    pub body: Option<(Vec3, Vec3)>,
}

impl DisturbanceMoment {
    /// The root attributes of the moment.
    fn attrs(&self) -> Vec<(String, AttrValue)> {
        let v = |x: &Vec3| AttrValue::F64Array(x.as_slice().to_vec());
        let mut out = vec![("moment_fcc_Am2".into(), v(&self.fcc_am2))];
        if let Some((moment, attitude)) = &self.body {
            out.push(("moment_body_Am2".into(), v(moment)));
            out.push(("attitude_roll_pitch_yaw_rad".into(), v(attitude)));
        }
        out
    }
}

/// Force and torque at a run of nodes, in grid order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Wrenches {
    /// F = Gᵀ m (N, FCC).
    pub force_n: Vec<Vec3>,
    /// τ = m × B (N·m, FCC).
    pub torque_n_m: Vec<Vec3>,
    /// Largest |F| over the orientations of a moment of magnitude |m| (N).
    pub force_max_n: Vec<f64>,
    /// Largest |τ| over the orientations (N·m).
    pub torque_max_n_m: Vec<f64>,
}

impl Wrenches {
    /// Empty vectors with room for `n` nodes.
    pub fn with_capacity(n: usize) -> Wrenches {
        Wrenches {
            force_n: Vec::with_capacity(n),
            torque_n_m: Vec::with_capacity(n),
            force_max_n: Vec::with_capacity(n),
            torque_max_n_m: Vec::with_capacity(n),
        }
    }

    /// Number of nodes, checking that the four columns agree.
    fn len(&self) -> Result<usize, H5WriteError> {
        let n = self.force_n.len();
        for (name, len) in [
            ("/torque", self.torque_n_m.len()),
            ("/force_max", self.force_max_n.len()),
            ("/torque_max", self.torque_max_n_m.len()),
        ] {
            if len != n {
                return Err(H5WriteError::RaggedRows {
                    dataset: name.into(),
                    len,
                    row_len: n as u64,
                });
            }
        }
        Ok(n)
    }
}

/// Flat x, y, z components.
fn flat(a: &[Vec3]) -> Vec<f64> {
    a.iter().flat_map(|v| [v.x, v.y, v.z]).collect()
}

/// Streaming writer of a disturbance map: x-slabs of field samples and their wrenches.
#[derive(Debug)]
pub struct DisturbanceMapWriter {
    map: FieldMapWriter,
    /// `/force`, `/torque`, `/force_max`, `/torque_max`.
    ids: [DatasetId; 4],
}

impl DisturbanceMapWriter {
    /// Plan the layout on `grid` (the input map's `source_toml` and `on_source` mask are
    /// carried over), create the temporary file and write the grid axes.
    pub fn create(
        path: &Path,
        grid: Grid3,
        source_toml: &str,
        moment: &DisturbanceMoment,
    ) -> Result<DisturbanceMapWriter, H5WriteError> {
        let [nx, ny, nz] = grid.shape();
        let mut spec = FieldMapSpec::new(grid, source_toml);
        spec.on_source = true;
        spec.extra_root_attrs = moment.attrs();
        let (map, ids) = FieldMapWriter::create_with(path, &spec, |p| {
            let mut ids = Vec::with_capacity(4);
            for (name, shape, unit) in [
                ("/force", &[nx, ny, nz, 3][..], "N"),
                ("/torque", &[nx, ny, nz, 3], "N m"),
                ("/force_max", &[nx, ny, nz], "N"),
                ("/torque_max", &[nx, ny, nz], "N m"),
            ] {
                let id = p.add_dataset(name, shape, H5Dtype::F64)?;
                p.set_dataset_attr(id, "units", AttrValue::Str(unit.into()))?;
                ids.push(id);
            }
            Ok([ids[0], ids[1], ids[2], ids[3]])
        })?;
        Ok(DisturbanceMapWriter { map, ids })
    }

    /// Write the field samples and wrenches of the x-planes from `i0` (same number of
    /// nodes, whole planes, grid order).
    pub fn write_slab(
        &self,
        i0: usize,
        samples: &[FieldSample],
        wrenches: &Wrenches,
    ) -> Result<(), H5WriteError> {
        let n = wrenches.len()?;
        if n != samples.len() {
            return Err(H5WriteError::RaggedRows {
                dataset: "/force".into(),
                len: n,
                row_len: samples.len() as u64,
            });
        }
        self.map.write_slab(i0, samples)?;
        let w = self.map.writer();
        let [force, torque, force_max, torque_max] = self.ids;
        w.write_rows(force, i0, &flat(&wrenches.force_n))?;
        w.write_rows(torque, i0, &flat(&wrenches.torque_n_m))?;
        w.write_rows(force_max, i0, &wrenches.force_max_n)?;
        w.write_rows(torque_max, i0, &wrenches.torque_max_n_m)
    }

    /// Check completeness and fsync; the file for
    /// [`commit_all`](crate::io::formats::atomic::commit_all).
    pub fn stage(self) -> Result<Staged, H5WriteError> {
        self.map.stage()
    }
}

/// Bytes per node of a disturbance map file: the field map plus force, torque and their
/// worst cases as f64.
pub const H5_BYTES_PER_NODE: u64 =
    crate::io::files::field_map::H5_BYTES_PER_NODE + 8 * (3 + 3 + 1 + 1);
/// Bytes per point of a disturbance map's `.vti`: force, torque and their worst cases.
pub const VTI_BYTES_PER_POINT: u64 = 8 * (3 + 3 + 1 + 1);

/// The point arrays of a disturbance map's `.vti` (B and gradB are not repeated), in the
/// order [`write_vti_slab`] fills them.
pub fn disturbance_vti_arrays() -> [VtiArray; 4] {
    [
        VtiArray::vector("force"),
        VtiArray::vector("torque"),
        VtiArray::scalar("force_max"),
        VtiArray::scalar("torque_max"),
    ]
}

/// Write the wrenches of the x-planes from `i0` to a `.vti` created with
/// [`disturbance_vti_arrays`].
pub fn write_vti_slab(v: &VtiWriter, i0: usize, wrenches: &Wrenches) -> Result<(), VtkError> {
    v.write_slab(0, i0, &flat(&wrenches.force_n))?;
    v.write_slab(1, i0, &flat(&wrenches.torque_n_m))?;
    v.write_slab(2, i0, &wrenches.force_max_n)?;
    v.write_slab(3, i0, &wrenches.torque_max_n_m)
}

/// Why a disturbance map could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DisturbanceMapReadError {
    /// The field map part is unreadable or not in the SPEC §6 layout.
    #[error(transparent)]
    Map(#[from] FieldMapReadError),
    /// A disturbance dataset or attribute is missing or has the wrong shape or type.
    #[error(transparent)]
    H5(#[from] H5ReadError),
}

/// A disturbance map read into memory.
#[derive(Debug, Clone)]
pub struct DisturbanceMapData {
    /// The field map it is built on.
    pub field: FieldMapData,
    /// The wrenches at every node, in grid order.
    pub wrenches: Wrenches,
    /// The dipole.
    pub moment: DisturbanceMoment,
}

/// Read a whole disturbance map: the field map checks of
/// [`FieldMapReader::open`](crate::io::files::field_map::FieldMapReader::open), then the four
/// disturbance datasets (shapes against the grid) and the moment attributes.
pub fn read_disturbance_map(path: &Path) -> Result<DisturbanceMapData, DisturbanceMapReadError> {
    let field = read_field_map(path)?;
    let [nx, ny, nz] = field.grid.shape();
    let read = |name: &str, shape: Vec<usize>| -> Result<Vec<f64>, H5ReadError> {
        let (found, v) = read_dataset_f64(path, name)?;
        check_shape(path, name, found, shape)?;
        Ok(v)
    };
    let vectors = |v: Vec<f64>| v.chunks_exact(3).map(Vec3::from_column_slice).collect();
    let wrenches = Wrenches {
        force_n: vectors(read("/force", vec![nx, ny, nz, 3])?),
        torque_n_m: vectors(read("/torque", vec![nx, ny, nz, 3])?),
        force_max_n: read("/force_max", vec![nx, ny, nz])?,
        torque_max_n_m: read("/torque_max", vec![nx, ny, nz])?,
    };
    let vector = |name: &str| -> Result<Option<Vec3>, H5ReadError> {
        match field.attrs.iter().find(|(k, _)| k == name) {
            None => Ok(None),
            Some((_, AttrValue::F64Array(v))) if v.len() == 3 => {
                Ok(Some(Vec3::from_column_slice(v)))
            }
            Some(_) => Err(H5ReadError::AttributeType {
                path: path.to_path_buf(),
                object: "/".into(),
                name: name.into(),
                expected: "array of 3 numbers",
            }),
        }
    };
    let fcc_am2 = vector("moment_fcc_Am2")?.ok_or_else(|| H5ReadError::MissingAttribute {
        path: path.to_path_buf(),
        object: "/".into(),
        name: "moment_fcc_Am2".into(),
    })?;
    let body = vector("moment_body_Am2")?.zip(vector("attitude_roll_pitch_yaw_rad")?);
    Ok(DisturbanceMapData {
        field,
        wrenches,
        moment: DisturbanceMoment { fcc_am2, body },
    })
}
