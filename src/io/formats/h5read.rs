//! Reading HDF5 datasets and attributes back (the SPEC §6 field-map reader built on this is
//! [`crate::io::files::field_map`]).
//!
//! Uses `hdf5-pure`'s streaming reader ([`hdf5_pure::File::open_streaming`]): metadata and
//! data are fetched on demand.
//!
//! `hdf5-pure` is an implementation independent of [`h5write`](super::h5write), which
//! makes it a useful cross-check of the writer in the tests.

use super::h5write::AttrValue;
use std::path::{Path, PathBuf};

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
}

type Result<T> = std::result::Result<T, H5ReadError>;

pub(crate) fn open(path: &Path) -> Result<hdf5_pure::File> {
    hdf5_pure::File::open_streaming(path).map_err(|source| H5ReadError::Open {
        path: path.to_path_buf(),
        source,
    })
}

pub(crate) fn dataset(
    file: &hdf5_pure::File,
    path: &Path,
    name: &str,
) -> Result<hdf5_pure::Dataset> {
    file.dataset(name)
        .map_err(|source| H5ReadError::MissingDataset {
            path: path.to_path_buf(),
            dataset: name.to_string(),
            source,
        })
}

pub(crate) fn read_err(path: &Path, object: &str) -> impl FnOnce(hdf5_pure::Error) -> H5ReadError {
    let (path, object) = (path.to_path_buf(), object.to_string());
    move |source| H5ReadError::Read {
        path,
        object,
        source,
    }
}

pub(crate) fn shape_of(ds: &hdf5_pure::Dataset, path: &Path, name: &str) -> Result<Vec<usize>> {
    Ok(ds
        .shape()
        .map_err(read_err(path, name))?
        .into_iter()
        .map(|d| d as usize)
        .collect())
}

pub(crate) fn require_dtype(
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

pub(crate) fn attrs_of(
    file: &hdf5_pure::File,
    path: &Path,
    object: &str,
) -> Result<Vec<(String, AttrValue)>> {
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

pub(crate) fn string_attr(
    attrs: &[(String, AttrValue)],
    path: &Path,
    name: &str,
) -> Result<String> {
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

pub(crate) fn check_shape(
    path: &Path,
    name: &str,
    found: Vec<usize>,
    expected: Vec<usize>,
) -> Result<()> {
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
