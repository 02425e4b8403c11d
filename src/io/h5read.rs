//! Reading HDF5 field maps (SPEC §6) and generic datasets/attributes back.
//!
//! Uses `hdf5-pure`'s streaming reader ([`hdf5_pure::File::open_streaming`]): metadata and
//! data are fetched on demand and field arrays are decoded in x-slab windows
//! (`read_f64_rows`), so the peak memory of [`read_field_map`] is the returned arrays plus
//! one window (≤ 64 MiB), never a second full copy.
//!
//! `hdf5-pure` is an implementation independent of [`h5write`](super::h5write), which
//! makes it a useful cross-check of the writer in the tests.

use super::h5write::AttrValue;
use crate::field::grid::{Axis, Grid3, GridError};
use crate::field::interp::{FieldMap, FieldMapError};
use crate::math::{Mat3, Vec3};
use std::path::{Path, PathBuf};

/// Largest decoded window read at once by [`read_field_map`] (bytes).
const WINDOW_BYTES: u64 = 64 << 20;

/// Relative tolerance on node spacing when checking that a map axis is uniform.
pub const SPACING_RTOL: f64 = 1e-9;

/// Errors of reading HDF5 files; each names the file and the object concerned.
#[derive(Debug, thiserror::Error)]
pub enum H5ReadError {
    /// The file cannot be opened as HDF5.
    #[error("cannot open HDF5 file {path:?}: {source}")]
    Open {
        /// File path.
        path: PathBuf,
        /// Reader error.
        #[source]
        source: hdf5_pure::Error,
    },
    /// A required dataset is absent (or is not a dataset).
    #[error("{path:?}: missing dataset {dataset:?}: {source}")]
    MissingDataset {
        /// File path.
        path: PathBuf,
        /// Dataset path inside the file.
        dataset: String,
        /// Reader error.
        #[source]
        source: hdf5_pure::Error,
    },
    /// A group or dataset whose attributes were requested is absent.
    #[error("{path:?}: missing object {object:?}: {source}")]
    MissingObject {
        /// File path.
        path: PathBuf,
        /// Object path inside the file.
        object: String,
        /// Reader error.
        #[source]
        source: hdf5_pure::Error,
    },
    /// Reading or decoding a dataset or attribute failed.
    #[error("{path:?}: cannot read {object:?}: {source}")]
    Read {
        /// File path.
        path: PathBuf,
        /// Object path inside the file.
        object: String,
        /// Reader error.
        #[source]
        source: hdf5_pure::Error,
    },
    /// A dataset's shape differs from what the map layout requires.
    #[error("{path:?}: dataset {dataset:?} has shape {found:?}, expected {expected:?}")]
    WrongShape {
        /// File path.
        path: PathBuf,
        /// Dataset path.
        dataset: String,
        /// Required shape.
        expected: Vec<usize>,
        /// Shape in the file.
        found: Vec<usize>,
    },
    /// A dataset's element type differs from what is required.
    #[error("{path:?}: dataset {dataset:?} has element type {found}, expected {expected}")]
    WrongDtype {
        /// File path.
        path: PathBuf,
        /// Dataset path.
        dataset: String,
        /// Required type.
        expected: &'static str,
        /// Type in the file.
        found: String,
    },
    /// A required attribute is absent.
    #[error("{path:?}: object {object:?} has no attribute {name:?}")]
    MissingAttribute {
        /// File path.
        path: PathBuf,
        /// Object path.
        object: String,
        /// Attribute name.
        name: String,
    },
    /// An attribute has the wrong type.
    #[error("{path:?}: attribute {name:?} of {object:?} is not a {expected}")]
    AttributeType {
        /// File path.
        path: PathBuf,
        /// Object path.
        object: String,
        /// Attribute name.
        name: String,
        /// Required kind.
        expected: &'static str,
    },
    /// The map is not in the FCC frame.
    #[error("{path:?}: map frame is {frame:?}, expected \"FCC\"")]
    WrongFrame {
        /// File path.
        path: PathBuf,
        /// Frame attribute found.
        frame: String,
    },
    /// A grid axis is not a valid linspace (e.g. decreasing, non-finite, empty).
    #[error("{path:?}: grid axis {axis:?} is invalid: {source}")]
    BadAxis {
        /// File path.
        path: PathBuf,
        /// Axis dataset (`/grid/x`…).
        axis: String,
        /// Why.
        #[source]
        source: GridError,
    },
    /// A grid axis is not uniformly spaced.
    #[error(
        "{path:?}: grid axis {axis:?} is not uniform: node {index} is at {value}, \
         uniform spacing puts it at {expected} (tolerance {tolerance:e})"
    )]
    NonUniformAxis {
        /// File path.
        path: PathBuf,
        /// Axis dataset.
        axis: String,
        /// Offending node index.
        index: usize,
        /// Stored coordinate.
        value: f64,
        /// Coordinate implied by uniform spacing.
        expected: f64,
        /// Absolute tolerance applied.
        tolerance: f64,
    },
}

type Result<T> = std::result::Result<T, H5ReadError>;

/// A SPEC §6 field map read into memory.
#[derive(Debug, Clone)]
pub struct FieldMapData {
    /// The regular grid of `/grid/x`, `/grid/y`, `/grid/z`.
    pub grid: Grid3,
    /// `/B` at every node, in grid order (x slowest, z fastest), T.
    pub b: Vec<Vec3>,
    /// `/gradB` at every node, `g[n][(i, j)] = ∂B_i/∂x_j`, T/m.
    pub g: Vec<Mat3>,
    /// `/on_source` mask if present (nonzero = node on a singular set).
    pub on_source: Option<Vec<bool>>,
    /// Root attribute `frame` (always `"FCC"` once read successfully).
    pub frame: String,
    /// Root attribute `units`.
    pub units: String,
    /// Root attribute `source_toml`: the exact input text.
    pub source_toml: String,
    /// Root attribute `fluxmap_version`.
    pub fluxmap_version: String,
    /// All root attributes (including the four above), sorted by name.
    pub attrs: Vec<(String, AttrValue)>,
}

impl FieldMapData {
    /// Turn the map into an interpolating [`FieldMap`] (with the `/on_source` mask if the
    /// file has one).
    pub fn into_field_map(self) -> std::result::Result<FieldMap, FieldMapError> {
        let map = FieldMap::new(self.grid, self.b, self.g)?;
        match self.on_source {
            Some(m) => map.with_on_source(m),
            None => Ok(map),
        }
    }
}

fn open(path: &Path) -> Result<hdf5_pure::File> {
    hdf5_pure::File::open_streaming(path).map_err(|source| H5ReadError::Open {
        path: path.to_path_buf(),
        source,
    })
}

fn dataset(file: &hdf5_pure::File, path: &Path, name: &str) -> Result<hdf5_pure::Dataset> {
    file.dataset(name)
        .map_err(|source| H5ReadError::MissingDataset {
            path: path.to_path_buf(),
            dataset: name.to_string(),
            source,
        })
}

fn read_err(path: &Path, object: &str) -> impl FnOnce(hdf5_pure::Error) -> H5ReadError {
    let (path, object) = (path.to_path_buf(), object.to_string());
    move |source| H5ReadError::Read {
        path,
        object,
        source,
    }
}

fn shape_of(ds: &hdf5_pure::Dataset, path: &Path, name: &str) -> Result<Vec<usize>> {
    Ok(ds
        .shape()
        .map_err(read_err(path, name))?
        .into_iter()
        .map(|d| d as usize)
        .collect())
}

fn require_dtype(
    ds: &hdf5_pure::Dataset,
    path: &Path,
    name: &str,
    want: hdf5_pure::DType,
    label: &'static str,
) -> Result<()> {
    let dt = ds.dtype().map_err(read_err(path, name))?;
    if dt != want {
        return Err(H5ReadError::WrongDtype {
            path: path.to_path_buf(),
            dataset: name.to_string(),
            expected: label,
            found: dt.to_string(),
        });
    }
    Ok(())
}

/// Read a whole numeric dataset as `f64` (integer and `f32` data are converted):
/// returns `(shape, values in C order)`.
pub fn read_dataset_f64(path: impl AsRef<Path>, name: &str) -> Result<(Vec<usize>, Vec<f64>)> {
    let path = path.as_ref();
    let file = open(path)?;
    let ds = dataset(&file, path, name)?;
    let shape = shape_of(&ds, path, name)?;
    let v = ds.read_f64().map_err(read_err(path, name))?;
    Ok((shape, v))
}

/// Read a whole `u8` dataset: returns `(shape, values in C order)`.
pub fn read_dataset_u8(path: impl AsRef<Path>, name: &str) -> Result<(Vec<usize>, Vec<u8>)> {
    let path = path.as_ref();
    let file = open(path)?;
    let ds = dataset(&file, path, name)?;
    require_dtype(&ds, path, name, hdf5_pure::DType::U8, "u8")?;
    let shape = shape_of(&ds, path, name)?;
    let v = ds.read_u8().map_err(read_err(path, name))?;
    Ok((shape, v))
}

/// Shape of a dataset.
pub fn dataset_shape(path: impl AsRef<Path>, name: &str) -> Result<Vec<usize>> {
    let path = path.as_ref();
    let file = open(path)?;
    let ds = dataset(&file, path, name)?;
    shape_of(&ds, path, name)
}

fn convert_attr(v: hdf5_pure::AttrValue) -> Option<AttrValue> {
    use hdf5_pure::AttrValue as A;
    Some(match v {
        A::F64(x) => AttrValue::F64(x),
        A::F32(x) => AttrValue::F64(x.into()),
        A::F64Array(x) => AttrValue::F64Array(x),
        A::F32Array(x) => AttrValue::F64Array(x.into_iter().map(f64::from).collect()),
        A::I64(x) => AttrValue::I64(x),
        A::I32(x) => AttrValue::I64(x.into()),
        A::I16(x) => AttrValue::I64(x.into()),
        A::I8(x) => AttrValue::I64(x.into()),
        A::U64(x) => AttrValue::U64(x),
        A::U32(x) => AttrValue::U64(x.into()),
        A::U16(x) => AttrValue::U64(x.into()),
        A::U8(x) => AttrValue::U64(x.into()),
        A::String(s) | A::AsciiString(s) | A::VarLenString(s) | A::VarLenAsciiString(s) => {
            AttrValue::Str(s)
        }
        A::StringSized { value, .. } | A::AsciiStringSized { value, .. } => AttrValue::Str(value),
        _ => return None,
    })
}

fn attrs_of(file: &hdf5_pure::File, path: &Path, object: &str) -> Result<Vec<(String, AttrValue)>> {
    let missing = |source| H5ReadError::MissingObject {
        path: path.to_path_buf(),
        object: object.to_string(),
        source,
    };
    let trimmed = object.trim_matches('/');
    let map = if trimmed.is_empty() {
        file.root().attrs()
    } else if let Ok(g) = file.group(object) {
        g.attrs()
    } else {
        file.dataset(object).map_err(missing)?.attrs()
    }
    .map_err(read_err(path, object))?;
    let mut out: Vec<(String, AttrValue)> = map
        .into_iter()
        .filter_map(|(k, v)| convert_attr(v).map(|v| (k, v)))
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// All attributes of a group or dataset (`"/"` = root), sorted by name. Strings of any
/// storage (fixed or variable length) come back as [`AttrValue::Str`]; narrower integer
/// and float types are widened; attributes of other types (compound, references, string
/// arrays…) are omitted.
pub fn read_attributes(path: impl AsRef<Path>, object: &str) -> Result<Vec<(String, AttrValue)>> {
    let path = path.as_ref();
    let file = open(path)?;
    attrs_of(&file, path, object)
}

/// One attribute of a group or dataset (see [`read_attributes`]).
pub fn read_attr(path: impl AsRef<Path>, object: &str, name: &str) -> Result<AttrValue> {
    let path = path.as_ref();
    read_attributes(path, object)?
        .into_iter()
        .find(|(k, _)| k == name)
        .map(|(_, v)| v)
        .ok_or_else(|| H5ReadError::MissingAttribute {
            path: path.to_path_buf(),
            object: object.to_string(),
            name: name.to_string(),
        })
}

fn string_attr(attrs: &[(String, AttrValue)], path: &Path, name: &str) -> Result<String> {
    match attrs.iter().find(|(k, _)| k == name) {
        None => Err(H5ReadError::MissingAttribute {
            path: path.to_path_buf(),
            object: "/".into(),
            name: name.into(),
        }),
        Some((_, AttrValue::Str(s) | AttrValue::FixedStr(s))) => Ok(s.clone()),
        Some(_) => Err(H5ReadError::AttributeType {
            path: path.to_path_buf(),
            object: "/".into(),
            name: name.into(),
            expected: "string",
        }),
    }
}

/// Check that `values` is a uniform linspace and return it as an [`Axis`].
pub fn axis_from_coordinates(path: &Path, axis: &str, values: &[f64]) -> Result<Axis> {
    let bad = |source| H5ReadError::BadAxis {
        path: path.to_path_buf(),
        axis: axis.to_string(),
        source,
    };
    let n = values.len();
    if n == 0 {
        return Err(bad(GridError::NoPoints));
    }
    let (first, last) = (values[0], values[n - 1]);
    let a = Axis::new(first, last, n).map_err(bad)?;
    let h = a.spacing();
    let scale = first.abs().max(last.abs());
    let tol = SPACING_RTOL * h + 8.0 * f64::EPSILON * scale;
    for (i, &v) in values.iter().enumerate() {
        let expected = first + i as f64 * h;
        let dev = (v - expected).abs();
        if dev.is_nan() || dev > tol {
            return Err(H5ReadError::NonUniformAxis {
                path: path.to_path_buf(),
                axis: axis.to_string(),
                index: i,
                value: v,
                expected,
                tolerance: tol,
            });
        }
    }
    Ok(a)
}

fn check_shape(path: &Path, name: &str, found: Vec<usize>, expected: Vec<usize>) -> Result<()> {
    if found != expected {
        return Err(H5ReadError::WrongShape {
            path: path.to_path_buf(),
            dataset: name.to_string(),
            expected,
            found,
        });
    }
    Ok(())
}

/// Slab `i0..i1` of the map arrays, in grid order.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSlab {
    /// First x-plane.
    pub i0: usize,
    /// B at the slab's nodes (T).
    pub b: Vec<Vec3>,
    /// G at the slab's nodes (T/m), `g[n][(i, j)] = ∂B_i/∂x_j`.
    pub g: Vec<Mat3>,
    /// On-source mask, if the file has `/on_source`.
    pub on_source: Option<Vec<bool>>,
}

/// An opened and validated SPEC §6 field map whose arrays are read on demand, x-slab by
/// x-slab, with memory bounded by the slab (for processing maps larger than memory, e.g.
/// computing a disturbance map from a field map).
#[derive(Debug)]
pub struct FieldMapReader {
    path: PathBuf,
    file: hdf5_pure::File,
    grid: Grid3,
    attrs: Vec<(String, AttrValue)>,
    frame: String,
    units: String,
    source_toml: String,
    fluxmap_version: String,
    has_on_source: bool,
}

impl FieldMapReader {
    /// Open `path` and validate the layout: root attributes `frame` (must be `"FCC"`),
    /// `units`, `source_toml`, `fluxmap_version` (strings); uniform `/grid/x|y|z`
    /// (to [`SPACING_RTOL`]); `/B [nx,ny,nz,3]`, `/gradB [nx,ny,nz,3,3]` of `f64`; optional
    /// `/on_source [nx,ny,nz]` of `u8`. `/Bmag` is not read (it is derived from `/B`).
    pub fn open(path: impl AsRef<Path>) -> Result<FieldMapReader> {
        let path = path.as_ref();
        let file = open(path)?;
        let attrs = attrs_of(&file, path, "/")?;
        let frame = string_attr(&attrs, path, "frame")?;
        if frame != "FCC" {
            return Err(H5ReadError::WrongFrame {
                path: path.to_path_buf(),
                frame,
            });
        }
        let units = string_attr(&attrs, path, "units")?;
        let source_toml = string_attr(&attrs, path, "source_toml")?;
        let fluxmap_version = string_attr(&attrs, path, "fluxmap_version")?;

        let mut axes = Vec::with_capacity(3);
        for name in ["/grid/x", "/grid/y", "/grid/z"] {
            let ds = dataset(&file, path, name)?;
            require_dtype(&ds, path, name, hdf5_pure::DType::F64, "f64")?;
            let shape = shape_of(&ds, path, name)?;
            if shape.len() != 1 {
                return Err(H5ReadError::WrongShape {
                    path: path.to_path_buf(),
                    dataset: name.to_string(),
                    expected: vec![shape.iter().product()],
                    found: shape,
                });
            }
            let v = ds.read_f64().map_err(read_err(path, name))?;
            axes.push(axis_from_coordinates(path, name, &v)?);
        }
        let grid =
            Grid3::new(axes[0], axes[1], axes[2]).map_err(|source| H5ReadError::BadAxis {
                path: path.to_path_buf(),
                axis: "/grid".into(),
                source,
            })?;
        let [nx, ny, nz] = grid.shape();
        for (name, shape) in [
            ("/B", vec![nx, ny, nz, 3]),
            ("/gradB", vec![nx, ny, nz, 3, 3]),
        ] {
            let ds = dataset(&file, path, name)?;
            require_dtype(&ds, path, name, hdf5_pure::DType::F64, "f64")?;
            check_shape(path, name, shape_of(&ds, path, name)?, shape)?;
        }
        let has_on_source = match file.dataset("/on_source") {
            Err(_) => false,
            Ok(ds) => {
                require_dtype(&ds, path, "/on_source", hdf5_pure::DType::U8, "u8")?;
                check_shape(
                    path,
                    "/on_source",
                    shape_of(&ds, path, "/on_source")?,
                    vec![nx, ny, nz],
                )?;
                true
            }
        };
        Ok(FieldMapReader {
            path: path.to_path_buf(),
            file,
            grid,
            attrs,
            frame,
            units,
            source_toml,
            fluxmap_version,
            has_on_source,
        })
    }

    /// The map grid.
    pub fn grid(&self) -> &Grid3 {
        &self.grid
    }

    /// All root attributes, sorted by name.
    pub fn attrs(&self) -> &[(String, AttrValue)] {
        &self.attrs
    }

    /// Root attribute `source_toml`.
    pub fn source_toml(&self) -> &str {
        &self.source_toml
    }

    /// Root attribute `units`.
    pub fn units(&self) -> &str {
        &self.units
    }

    /// Root attribute `fluxmap_version`.
    pub fn fluxmap_version(&self) -> &str {
        &self.fluxmap_version
    }

    /// Whether the file has `/on_source`.
    pub fn has_on_source(&self) -> bool {
        self.has_on_source
    }

    fn read_rows(
        &self,
        name: &str,
        i0: usize,
        count: usize,
        row_values: usize,
    ) -> Result<Vec<f64>> {
        let ds = dataset(&self.file, &self.path, name)?;
        let v = ds
            .read_f64_rows(i0 as u64, count as u64)
            .map_err(read_err(&self.path, name))?;
        if v.len() != count * row_values {
            return Err(H5ReadError::WrongShape {
                path: self.path.clone(),
                dataset: name.to_string(),
                expected: vec![count * row_values],
                found: vec![v.len()],
            });
        }
        Ok(v)
    }

    /// Read x-planes `slab` (clamped to the grid; memory ~ 100 bytes per node of the slab).
    pub fn read_slab(&self, slab: std::ops::Range<usize>) -> Result<MapSlab> {
        let nx = self.grid.x.n();
        let i1 = slab.end.min(nx);
        let i0 = slab.start.min(i1);
        let count = i1 - i0;
        let plane = self.grid.plane_len();
        let vb = self.read_rows("/B", i0, count, plane * 3)?;
        let b = vb.chunks_exact(3).map(Vec3::from_column_slice).collect();
        drop(vb);
        let vg = self.read_rows("/gradB", i0, count, plane * 9)?;
        let g = vg.chunks_exact(9).map(Mat3::from_row_slice).collect();
        drop(vg);
        let on_source = if self.has_on_source {
            let ds = dataset(&self.file, &self.path, "/on_source")?;
            let v = ds
                .read_u8_rows(i0 as u64, count as u64)
                .map_err(read_err(&self.path, "/on_source"))?;
            Some(v.into_iter().map(|x| x != 0).collect())
        } else {
            None
        };
        Ok(MapSlab {
            i0,
            b,
            g,
            on_source,
        })
    }

    /// Read the whole map into memory (≈ 97 bytes per node: a 300×300×400 map needs
    /// 3.5 GB), decoding in windows of at most 64 MiB.
    pub fn read_all(self) -> Result<FieldMapData> {
        let n = self.grid.len();
        let mut b = Vec::with_capacity(n);
        let mut g = Vec::with_capacity(n);
        let mut on: Option<Vec<bool>> = self.has_on_source.then(|| Vec::with_capacity(n));
        let nx = self.grid.x.n();
        let per_plane = (self.grid.plane_len() * 9 * 8) as u64;
        let step = (WINDOW_BYTES / per_plane.max(1)).max(1) as usize;
        let mut i0 = 0;
        while i0 < nx {
            let s = self.read_slab(i0..i0 + step)?;
            b.extend_from_slice(&s.b);
            g.extend_from_slice(&s.g);
            if let (Some(o), Some(m)) = (on.as_mut(), s.on_source) {
                o.extend_from_slice(&m);
            }
            i0 += step;
        }
        Ok(FieldMapData {
            grid: self.grid,
            b,
            g,
            on_source: on,
            frame: self.frame,
            units: self.units,
            source_toml: self.source_toml,
            fluxmap_version: self.fluxmap_version,
            attrs: self.attrs,
        })
    }
}

/// Read a whole SPEC §6 field map into memory; see [`FieldMapReader::open`] for the
/// checks and [`FieldMapReader::read_slab`] for bounded-memory access.
pub fn read_field_map(path: impl AsRef<Path>) -> Result<FieldMapData> {
    FieldMapReader::open(path)?.read_all()
}
