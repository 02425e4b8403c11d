//! A small, self-contained, **streaming** HDF5 writer for field maps.
//!
//! `hdf5-pure` (used for reading, see [`h5read`](super::h5read)) needs every dataset in
//! memory to create a file, and a 300×300×400 map holds 2.6 GB of `gradB` alone. This
//! writer instead plans the whole file up front from the list of groups, datasets (shape +
//! element type) and attributes, writes all metadata and then lets the caller fill the
//! datasets **row range by row range** (leading dimension), in any order and from any
//! thread. Peak memory is the caller's slab (plus datasets of at most 4 MiB held aside).
//!
//! # What is written (HDF5 file format specification 3.0 / 4.0)
//!
//! - superblock version 2 (readable by HDF5 ≥ 1.8), 8-byte offsets and lengths;
//! - version-2 object headers (`OHDR`, Jenkins lookup3 checksums), one chunk each;
//! - groups in compact ("new style") link storage: Link Info, Group Info and hard-link
//!   Link messages;
//! - datasets of little-endian `f64` or `u8` with **contiguous** layout, each with
//!   Dataspace (v2), Datatype, Fill Value (v3, library default: never-written regions read
//!   as 0) and Data Layout (v3) messages;
//! - compact attributes (Attribute Info + Attribute messages v3): UTF-8 strings
//!   (variable-length, in one global heap collection, so h5py returns `str` and multi-KB
//!   texts such as `source_toml` fit; or fixed-length), `f64` scalar and 1-D array, `i64`
//!   and `u64` scalars.
//!
//! # Crash safety
//!
//! Data goes to a temporary `.NAME.tmp-PID-N` beside the target (the commit protocol of
//! [`atomic`](super::atomic)). The file is never pre-sized: the largest dataset's region
//! comes first and is written in place as rows arrive; the other datasets wait in memory
//! (small ones) or in append-only spool temporaries and are copied in at the end, so a
//! stopped run leaves a temporary no larger than the data computed. [`H5Writer::stage`]
//! checks that every row of every dataset was written and fsyncs; the run's outputs are
//! then renamed together ([`finish`](H5Writer::finish) does both for a file written
//! alone). A writer dropped before (error, panic) removes its temporaries; a signal handler
//! removes them through [`atomic::interrupt`](super::atomic::interrupt); after a SIGKILL
//! the next run writing the same target removes them.
//!
//! # Example
//!
//! ```no_run
//! use fluxmap::io::formats::h5write::{AttrValue, H5Dtype, H5Plan, H5Writer};
//! let mut plan = H5Plan::new();
//! plan.add_group("/grid")?;
//! let x = plan.add_dataset("/grid/x", &[3], H5Dtype::F64)?;
//! let b = plan.add_dataset("/B", &[3, 2, 2, 3], H5Dtype::F64)?;
//! plan.set_attr("/", "frame", AttrValue::Str("FCC".into()))?;
//! let w = H5Writer::create("map.h5", &plan)?;
//! w.write_rows(x, 0, &[0.0, 0.5, 1.0])?;
//! w.write_rows(b, 2, &[0.0; 12])?; // row 2 first: any order
//! w.write_rows(b, 0, &[0.0; 24])?; // rows 0 and 1
//! w.finish()?;
//! # Ok::<(), fluxmap::io::formats::h5write::H5WriteError>(())
//! ```

use crate::io::formats::atomic::{CommitError, OutputFileError, Staged, TempFile};
use std::collections::HashMap;
use std::fs::File;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// The HDF5 "undefined address" (all bits set).
const UNDEF: u64 = u64::MAX;
/// Largest body of one object-header message (its size field is 2 bytes).
const MAX_MESSAGE: usize = u16::MAX as usize;
/// Bytes converted and written per system call in [`H5Writer::write_rows`].
const WRITE_CHUNK_BYTES: usize = 1 << 20;
/// Datasets at least this large start on a 4 KiB boundary.
const PAGE_ALIGN_THRESHOLD: u64 = 64 * 1024;

static PLAN_COUNTER: AtomicU64 = AtomicU64::new(1);

/// Errors of planning and writing an HDF5 file; each names the object, dataset, attribute
/// or file concerned.
#[derive(Debug, thiserror::Error)]
pub enum H5WriteError {
    /// An object path is malformed (empty component, `.`/`..`, NUL, too long…).
    #[error("invalid HDF5 object path {path:?}: {reason}")]
    InvalidPath {
        /// The path as given.
        path: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Two objects with the same path.
    #[error("HDF5 object {path:?} is already planned")]
    DuplicatePath {
        /// The repeated path.
        path: String,
    },
    /// The parent of a new object is not a planned group.
    #[error("cannot add {path:?}: parent {parent:?} is not a planned group")]
    MissingParent {
        /// The object being added.
        path: String,
        /// Its parent path.
        parent: String,
    },
    /// An attribute was attached to an object that is not planned.
    #[error("no planned HDF5 object {path:?}")]
    NoSuchObject {
        /// The requested object path.
        path: String,
    },
    /// Two attributes with the same name on one object.
    #[error("attribute {name:?} is already set on {object:?}")]
    DuplicateAttribute {
        /// Object path.
        object: String,
        /// Attribute name.
        name: String,
    },
    /// An attribute name or value that this writer cannot store.
    #[error("attribute {name:?} on {object:?}: {reason}")]
    InvalidAttribute {
        /// Object path.
        object: String,
        /// Attribute name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A dataset shape that is not supported.
    #[error("dataset {path:?}: invalid shape {shape:?}: {reason}")]
    InvalidShape {
        /// Dataset path.
        path: String,
        /// The requested shape.
        shape: Vec<usize>,
        /// What is wrong.
        reason: &'static str,
    },
    /// A [`DatasetId`] that does not belong to the plan this writer was created from.
    #[error("dataset handle #{index} does not belong to this file's plan")]
    UnknownDataset {
        /// Index carried by the handle.
        index: usize,
    },
    /// The element type of a write does not match the dataset's.
    #[error("dataset {dataset:?} holds {expected:?} elements, not {got:?}")]
    DtypeMismatch {
        /// Dataset path.
        dataset: String,
        /// The dataset's element type.
        expected: H5Dtype,
        /// The type of the data passed.
        got: H5Dtype,
    },
    /// The data length is not a whole number of rows.
    #[error("dataset {dataset:?}: {len} values is not a whole number of rows of {row_len} values")]
    RaggedRows {
        /// Dataset path.
        dataset: String,
        /// Number of values passed.
        len: usize,
        /// Values per row (product of the trailing dimensions).
        row_len: u64,
    },
    /// Rows past the end of the leading dimension.
    #[error("dataset {dataset:?}: rows {first_row}..{end_row} exceed its {n_rows} rows")]
    RowsOutOfRange {
        /// Dataset path.
        dataset: String,
        /// First row of the write.
        first_row: u64,
        /// One past the last row of the write.
        end_row: u64,
        /// Rows in the dataset.
        n_rows: u64,
    },
    /// [`H5Writer::finish`] found rows that were never written.
    #[error(
        "dataset {dataset:?}: rows {missing_start}..{missing_end} (of {n_rows}) were never written"
    )]
    Incomplete {
        /// Dataset path.
        dataset: String,
        /// First missing row.
        missing_start: u64,
        /// One past the last row of the first missing range.
        missing_end: u64,
        /// Rows in the dataset.
        n_rows: u64,
    },
    /// A write past the end of a dataset (flat element indices).
    #[error("dataset {dataset:?}: elements {first}..{end} are outside its {total} elements")]
    ElementsOutOfRange {
        /// Dataset path.
        dataset: String,
        /// First element written.
        first: u64,
        /// One past the last element written.
        end: u64,
        /// Number of elements in the dataset.
        total: u64,
    },
    /// The file could not be created or written.
    #[error(transparent)]
    File(#[from] OutputFileError),
    /// The finished file could not be renamed into place.
    #[error(transparent)]
    Commit(#[from] CommitError),
}

type Result<T> = std::result::Result<T, H5WriteError>;

/// Element type of a dataset (always stored little-endian).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum H5Dtype {
    /// IEEE 754 binary64.
    F64,
    /// Unsigned 8-bit integer (masks such as `/on_source`).
    U8,
    /// Unsigned 32-bit integer (mesh connectivity, region indices).
    U32,
}

impl H5Dtype {
    /// Bytes per element.
    pub fn size(self) -> u64 {
        match self {
            H5Dtype::F64 => 8,
            H5Dtype::U8 => 1,
            H5Dtype::U32 => 4,
        }
    }

    fn encode(self) -> Vec<u8> {
        match self {
            H5Dtype::F64 => f64_datatype(),
            H5Dtype::U8 => int_datatype(1, false),
            H5Dtype::U32 => int_datatype(4, false),
        }
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for u8 {}
    impl Sealed for u32 {}
}

/// Rust element types that [`H5Writer::write_rows`] accepts (`f64`, `u8`, `u32`).
pub trait H5Element: Copy + sealed::Sealed {
    /// The dataset element type this Rust type is written as.
    const DTYPE: H5Dtype;
    /// Append the little-endian encoding of `self`.
    fn put_le(self, out: &mut Vec<u8>);
}

impl H5Element for f64 {
    const DTYPE: H5Dtype = H5Dtype::F64;
    #[inline]
    fn put_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl H5Element for u8 {
    const DTYPE: H5Dtype = H5Dtype::U8;
    #[inline]
    fn put_le(self, out: &mut Vec<u8>) {
        out.push(self);
    }
}

impl H5Element for u32 {
    const DTYPE: H5Dtype = H5Dtype::U32;
    #[inline]
    fn put_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

/// An attribute value.
#[derive(Debug, Clone, PartialEq)]
pub enum AttrValue {
    /// UTF-8 string, stored as a variable-length string (h5py reads it as `str`; MATLAB's
    /// `h5readatt` as `char`). Any length. An empty string is stored as a fixed-length
    /// string of one NUL byte (reads back as `""`).
    Str(String),
    /// UTF-8 string stored as a fixed-length, NUL-padded string of exactly its byte length
    /// (h5py reads it as `bytes`). Limited to ~64 KiB by the object-header message size.
    FixedStr(String),
    /// `f64` scalar.
    F64(f64),
    /// Non-empty 1-D `f64` array (e.g. a dipole moment `[mx, my, mz]`).
    F64Array(Vec<f64>),
    /// `i64` scalar.
    I64(i64),
    /// `u64` scalar.
    U64(u64),
}

/// Handle of a planned dataset, returned by [`H5Plan::add_dataset`] and used with
/// [`H5Writer::write_rows`] on a writer created from that plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DatasetId {
    plan: u64,
    index: usize,
}

#[derive(Debug, Clone)]
enum Kind {
    Group { children: Vec<usize> },
    Dataset { shape: Vec<u64>, dtype: H5Dtype },
}

#[derive(Debug, Clone)]
struct PlanObject {
    path: String,
    name: String,
    kind: Kind,
    attrs: Vec<(String, AttrValue)>,
}

/// The complete description of a file: groups, datasets and attributes. Build it, then
/// hand it to [`H5Writer::create`].
///
/// Object paths are absolute (`"/grid/x"`; a missing leading `/` is added), the root is
/// `"/"`, and a parent group must be added before its children.
#[derive(Debug, Clone)]
pub struct H5Plan {
    id: u64,
    objects: Vec<PlanObject>,
    by_path: HashMap<String, usize>,
    datasets: Vec<usize>,
}

impl Default for H5Plan {
    fn default() -> Self {
        Self::new()
    }
}

fn normalize_path(path: &str) -> Result<String> {
    let bad = |reason| H5WriteError::InvalidPath {
        path: path.to_string(),
        reason,
    };
    let trimmed = path.strip_prefix('/').unwrap_or(path);
    if trimmed.is_empty() {
        return Ok("/".to_string());
    }
    let mut out = String::with_capacity(path.len() + 1);
    for comp in trimmed.split('/') {
        validate_name(comp).map_err(bad)?;
        out.push('/');
        out.push_str(comp);
    }
    Ok(out)
}

fn validate_name(name: &str) -> std::result::Result<(), &'static str> {
    if name.is_empty() {
        Err("empty name component")
    } else if name == "." || name == ".." {
        Err("'.' and '..' are not object names")
    } else if name.contains('\0') {
        Err("names cannot contain NUL")
    } else if name.len() > 4096 {
        Err("name longer than 4096 bytes")
    } else {
        Ok(())
    }
}

fn split_parent(path: &str) -> (&str, &str) {
    let pos = path.rfind('/').unwrap_or(0);
    let parent = if pos == 0 { "/" } else { &path[..pos] };
    (parent, &path[pos + 1..])
}

impl H5Plan {
    /// An empty plan holding only the root group.
    pub fn new() -> H5Plan {
        let root = PlanObject {
            path: "/".into(),
            name: String::new(),
            kind: Kind::Group {
                children: Vec::new(),
            },
            attrs: Vec::new(),
        };
        H5Plan {
            id: PLAN_COUNTER.fetch_add(1, Ordering::Relaxed),
            objects: vec![root],
            by_path: HashMap::from([("/".to_string(), 0)]),
            datasets: Vec::new(),
        }
    }

    fn add_object(&mut self, path: &str, kind: Kind) -> Result<usize> {
        let path = normalize_path(path)?;
        if path == "/" || self.by_path.contains_key(&path) {
            return Err(H5WriteError::DuplicatePath { path });
        }
        let (parent, name) = split_parent(&path);
        let parent_idx = match self.by_path.get(parent) {
            Some(&p) if matches!(self.objects[p].kind, Kind::Group { .. }) => p,
            _ => {
                return Err(H5WriteError::MissingParent {
                    parent: parent.to_string(),
                    path,
                });
            }
        };
        let idx = self.objects.len();
        let name = name.to_string();
        if let Kind::Group { children } = &mut self.objects[parent_idx].kind {
            children.push(idx);
        }
        self.by_path.insert(path.clone(), idx);
        self.objects.push(PlanObject {
            path,
            name,
            kind,
            attrs: Vec::new(),
        });
        Ok(idx)
    }

    /// Plan a group; its parent must already be planned.
    pub fn add_group(&mut self, path: &str) -> Result<()> {
        self.add_object(
            path,
            Kind::Group {
                children: Vec::new(),
            },
        )
        .map(|_| ())
    }

    /// Plan a contiguous dataset of the given shape (row-major, rank 1…32, every dimension
    /// ≥ 1) and element type; returns the handle to write it with.
    pub fn add_dataset(
        &mut self,
        path: &str,
        shape: &[usize],
        dtype: H5Dtype,
    ) -> Result<DatasetId> {
        let invalid = |reason| H5WriteError::InvalidShape {
            path: path.to_string(),
            shape: shape.to_vec(),
            reason,
        };
        if shape.is_empty() || shape.len() > 32 {
            return Err(invalid("rank must be 1..=32"));
        }
        if shape.contains(&0) {
            return Err(invalid("every dimension must be at least 1"));
        }
        let mut bytes: u64 = dtype.size();
        for &d in shape {
            bytes = bytes
                .checked_mul(d as u64)
                .ok_or_else(|| invalid("size overflows 64 bits"))?;
        }
        if bytes > (1u64 << 62) {
            return Err(invalid("dataset larger than 2^62 bytes"));
        }
        let shape = shape.iter().map(|&d| d as u64).collect();
        let idx = self.add_object(path, Kind::Dataset { shape, dtype })?;
        self.datasets.push(idx);
        Ok(DatasetId {
            plan: self.id,
            index: self.datasets.len() - 1,
        })
    }

    /// Attach an attribute to a planned group or dataset (`"/"` is the root group).
    pub fn set_attr(&mut self, object: &str, name: &str, value: AttrValue) -> Result<()> {
        let path = normalize_path(object)?;
        let &idx = self
            .by_path
            .get(&path)
            .ok_or(H5WriteError::NoSuchObject { path: path.clone() })?;
        self.set_attr_at(idx, name, value)
    }

    /// Attach an attribute to a planned dataset by handle.
    pub fn set_dataset_attr(&mut self, ds: DatasetId, name: &str, value: AttrValue) -> Result<()> {
        let idx = self.dataset_object(ds)?;
        self.set_attr_at(idx, name, value)
    }

    fn dataset_object(&self, ds: DatasetId) -> Result<usize> {
        if ds.plan != self.id || ds.index >= self.datasets.len() {
            return Err(H5WriteError::UnknownDataset { index: ds.index });
        }
        Ok(self.datasets[ds.index])
    }

    fn set_attr_at(&mut self, idx: usize, name: &str, value: AttrValue) -> Result<()> {
        let obj = &self.objects[idx];
        let invalid = |reason: String| H5WriteError::InvalidAttribute {
            object: obj.path.clone(),
            name: name.to_string(),
            reason,
        };
        if name.is_empty() || name.contains('\0') {
            return Err(invalid("name must be non-empty and NUL-free".into()));
        }
        match &value {
            AttrValue::F64Array(v) if v.is_empty() => {
                return Err(invalid("empty arrays are not supported".into()));
            }
            AttrValue::Str(s) | AttrValue::FixedStr(s) if s.contains('\0') => {
                return Err(invalid("strings cannot contain NUL".into()));
            }
            AttrValue::Str(s) if s.len() > u32::MAX as usize => {
                return Err(invalid("strings are limited to 4 GiB".into()));
            }
            _ => {}
        }
        if obj.attrs.iter().any(|(n, _)| n == name) {
            return Err(H5WriteError::DuplicateAttribute {
                object: obj.path.clone(),
                name: name.to_string(),
            });
        }
        // Size check now, so the error points at the offending call.
        let size = attribute_message(name, &value, HeapRef::default()).len();
        if size > MAX_MESSAGE {
            return Err(invalid(format!(
                "encoded size {size} bytes exceeds the {MAX_MESSAGE}-byte header message limit \
                 (use AttrValue::Str for long strings)"
            )));
        }
        if name.len() > 60_000 {
            return Err(invalid("name too long".into()));
        }
        self.objects[idx].attrs.push((name.to_string(), value));
        Ok(())
    }

    /// Shape of a planned dataset.
    pub fn dataset_shape(&self, ds: DatasetId) -> Result<Vec<usize>> {
        let idx = self.dataset_object(ds)?;
        match &self.objects[idx].kind {
            Kind::Dataset { shape, .. } => Ok(shape.iter().map(|&d| d as usize).collect()),
            Kind::Group { .. } => unreachable!("dataset handles index datasets"),
        }
    }

    /// Handle of the planned dataset at `path`, if any.
    pub fn dataset(&self, path: &str) -> Option<DatasetId> {
        let path = normalize_path(path).ok()?;
        let &obj = self.by_path.get(&path)?;
        let index = self.datasets.iter().position(|&d| d == obj)?;
        Some(DatasetId {
            plan: self.id,
            index,
        })
    }
}

// ---------------------------------------------------------------------------------------
// Encoding helpers

/// Jenkins lookup3 `hashlittle` with seed 0, the checksum of HDF5 metadata blocks.
pub fn lookup3(data: &[u8]) -> u32 {
    #[inline]
    fn mix(a: &mut u32, b: &mut u32, c: &mut u32) {
        *a = a.wrapping_sub(*c);
        *a ^= c.rotate_left(4);
        *c = c.wrapping_add(*b);
        *b = b.wrapping_sub(*a);
        *b ^= a.rotate_left(6);
        *a = a.wrapping_add(*c);
        *c = c.wrapping_sub(*b);
        *c ^= b.rotate_left(8);
        *b = b.wrapping_add(*a);
        *a = a.wrapping_sub(*c);
        *a ^= c.rotate_left(16);
        *c = c.wrapping_add(*b);
        *b = b.wrapping_sub(*a);
        *b ^= a.rotate_left(19);
        *a = a.wrapping_add(*c);
        *c = c.wrapping_sub(*b);
        *c ^= b.rotate_left(4);
        *b = b.wrapping_add(*a);
    }
    #[inline]
    fn finalize(a: &mut u32, b: &mut u32, c: &mut u32) {
        *c ^= *b;
        *c = c.wrapping_sub(b.rotate_left(14));
        *a ^= *c;
        *a = a.wrapping_sub(c.rotate_left(11));
        *b ^= *a;
        *b = b.wrapping_sub(a.rotate_left(25));
        *c ^= *b;
        *c = c.wrapping_sub(b.rotate_left(16));
        *a ^= *c;
        *a = a.wrapping_sub(c.rotate_left(4));
        *b ^= *a;
        *b = b.wrapping_sub(a.rotate_left(14));
        *c ^= *b;
        *c = c.wrapping_sub(b.rotate_left(24));
    }
    let word = |s: &[u8]| -> u32 {
        let mut w = [0u8; 4];
        w[..s.len()].copy_from_slice(s);
        u32::from_le_bytes(w)
    };
    // The reference mixes the length modulo 2^32.
    let init = 0xdead_beef_u32.wrapping_add(data.len() as u32);
    let (mut a, mut b, mut c) = (init, init, init);
    let mut rest = data;
    while rest.len() > 12 {
        a = a.wrapping_add(word(&rest[0..4]));
        b = b.wrapping_add(word(&rest[4..8]));
        c = c.wrapping_add(word(&rest[8..12]));
        mix(&mut a, &mut b, &mut c);
        rest = &rest[12..];
    }
    if rest.is_empty() {
        return c;
    }
    let mut tail = [0u8; 12];
    tail[..rest.len()].copy_from_slice(rest);
    a = a.wrapping_add(word(&tail[0..4]));
    b = b.wrapping_add(word(&tail[4..8]));
    c = c.wrapping_add(word(&tail[8..12]));
    finalize(&mut a, &mut b, &mut c);
    c
}

fn put_u16(buf: &mut Vec<u8>, v: u16) {
    buf.extend_from_slice(&v.to_le_bytes());
}
fn put_u32(buf: &mut Vec<u8>, v: u32) {
    buf.extend_from_slice(&v.to_le_bytes());
}
fn put_u64(buf: &mut Vec<u8>, v: u64) {
    buf.extend_from_slice(&v.to_le_bytes());
}

fn pad8(n: u64) -> u64 {
    n.div_ceil(8) * 8
}

/// Datatype message: IEEE little-endian binary64.
fn f64_datatype() -> Vec<u8> {
    // class 1 (floating point), version 1; bit field: little-endian, mantissa
    // normalization "implied" (bits 4-5 = 2), sign bit at 63.
    let mut b = vec![0x11, 0x20, 63, 0];
    put_u32(&mut b, 8);
    put_u16(&mut b, 0); // bit offset
    put_u16(&mut b, 64); // precision
    b.extend_from_slice(&[52, 11, 0, 52]); // exponent location/size, mantissa location/size
    put_u32(&mut b, 1023); // exponent bias
    b
}

/// Datatype message: little-endian fixed-point integer.
fn int_datatype(size: u32, signed: bool) -> Vec<u8> {
    let mut b = vec![0x10, if signed { 0x08 } else { 0x00 }, 0, 0];
    put_u32(&mut b, size);
    put_u16(&mut b, 0);
    put_u16(&mut b, (size * 8) as u16);
    b
}

fn is_ascii(s: &str) -> bool {
    s.bytes().all(|c| c < 0x80)
}

/// Datatype message: fixed-length NUL-padded string of `size` bytes.
fn fixed_string_datatype(size: u32, utf8: bool) -> Vec<u8> {
    let mut b = vec![0x13, 0x01 | if utf8 { 0x10 } else { 0 }, 0, 0];
    put_u32(&mut b, size);
    b
}

/// Datatype message: variable-length string (NUL-terminated padding, as libhdf5 writes).
fn vlen_string_datatype(utf8: bool) -> Vec<u8> {
    let mut b = vec![0x19, 0x01, u8::from(utf8), 0];
    put_u32(&mut b, 16);
    b.extend_from_slice(&int_datatype(1, false));
    b
}

/// Dataspace message v2: scalar for `None`, simple with these dimensions otherwise.
fn dataspace(dims: Option<&[u64]>) -> Vec<u8> {
    match dims {
        None => vec![2, 0, 0, 0],
        Some(d) => {
            let mut b = vec![2, d.len() as u8, 0, 1];
            for &n in d {
                put_u64(&mut b, n);
            }
            b
        }
    }
}

/// Where a variable-length string attribute's bytes live in the global heap.
#[derive(Debug, Clone, Copy, Default)]
struct HeapRef {
    collection: u64,
    index: u32,
}

fn attribute_message(name: &str, value: &AttrValue, heap: HeapRef) -> Vec<u8> {
    let (dt, ds, data): (Vec<u8>, Vec<u8>, Vec<u8>) = match value {
        AttrValue::Str(s) if s.is_empty() => {
            (fixed_string_datatype(1, false), dataspace(None), vec![0])
        }
        AttrValue::Str(s) => {
            let mut data = Vec::with_capacity(16);
            put_u32(&mut data, s.len() as u32);
            put_u64(&mut data, heap.collection);
            put_u32(&mut data, heap.index);
            (vlen_string_datatype(!is_ascii(s)), dataspace(None), data)
        }
        AttrValue::FixedStr(s) => {
            let bytes = if s.is_empty() {
                vec![0]
            } else {
                s.as_bytes().to_vec()
            };
            (
                fixed_string_datatype(bytes.len() as u32, !is_ascii(s)),
                dataspace(None),
                bytes,
            )
        }
        AttrValue::F64(v) => (f64_datatype(), dataspace(None), v.to_le_bytes().to_vec()),
        AttrValue::F64Array(v) => (
            f64_datatype(),
            dataspace(Some(&[v.len() as u64])),
            v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        ),
        AttrValue::I64(v) => (
            int_datatype(8, true),
            dataspace(None),
            v.to_le_bytes().to_vec(),
        ),
        AttrValue::U64(v) => (
            int_datatype(8, false),
            dataspace(None),
            v.to_le_bytes().to_vec(),
        ),
    };
    let mut b = vec![3, 0];
    put_u16(&mut b, (name.len() + 1).min(u16::MAX as usize) as u16);
    put_u16(&mut b, dt.len() as u16);
    put_u16(&mut b, ds.len() as u16);
    b.push(u8::from(!is_ascii(name))); // name character set
    b.extend_from_slice(name.as_bytes());
    b.push(0);
    b.extend_from_slice(&dt);
    b.extend_from_slice(&ds);
    b.extend_from_slice(&data);
    b
}

/// Message type codes (HDF5 spec IV.A.2).
mod msg {
    pub const DATASPACE: u8 = 0x01;
    pub const LINK_INFO: u8 = 0x02;
    pub const DATATYPE: u8 = 0x03;
    pub const FILL_VALUE: u8 = 0x05;
    pub const LINK: u8 = 0x06;
    pub const LAYOUT: u8 = 0x08;
    pub const GROUP_INFO: u8 = 0x0A;
    pub const ATTRIBUTE: u8 = 0x0C;
    pub const ATTRIBUTE_INFO: u8 = 0x15;
    /// Message flag: the message is constant.
    pub const FLAG_CONSTANT: u8 = 0x01;
}

/// Serialize a version-2 object header holding `messages` (type, flags, body).
fn object_header(messages: &[(u8, u8, Vec<u8>)], n_attrs: usize) -> Vec<u8> {
    let body: usize = messages.iter().map(|(_, _, d)| 4 + d.len()).sum();
    let (mut flags, width) = if body <= 0xFF {
        (0u8, 1)
    } else if body <= 0xFFFF {
        (1, 2)
    } else {
        (2, 4)
    };
    // More than the default 8 compact attributes: store the phase-change thresholds so
    // the library's view of the storage state matches what is on disk.
    let phase = n_attrs > 8;
    if phase {
        flags |= 0x10;
    }
    let mut b = Vec::with_capacity(body + 20);
    b.extend_from_slice(b"OHDR");
    b.push(2);
    b.push(flags);
    if phase {
        put_u16(&mut b, n_attrs.min(u16::MAX as usize) as u16);
        put_u16(&mut b, 6);
    }
    b.extend_from_slice(&(body as u64).to_le_bytes()[..width]);
    for (ty, fl, data) in messages {
        b.push(*ty);
        put_u16(&mut b, data.len() as u16);
        b.push(*fl);
        b.extend_from_slice(data);
    }
    let ck = lookup3(&b);
    put_u32(&mut b, ck);
    b
}

fn attribute_info_message() -> Vec<u8> {
    let mut b = vec![0, 0];
    put_u64(&mut b, UNDEF); // fractal heap
    put_u64(&mut b, UNDEF); // name index B-tree
    b
}

fn link_message(name: &str, address: u64) -> Vec<u8> {
    let len = name.len();
    let (width_bits, width) = if len <= 0xFF {
        (0u8, 1)
    } else if len <= 0xFFFF {
        (1, 2)
    } else {
        (2, 4)
    };
    let utf8 = !is_ascii(name);
    let mut b = vec![1, width_bits | if utf8 { 0x10 } else { 0 }];
    if utf8 {
        b.push(1);
    }
    b.extend_from_slice(&(len as u64).to_le_bytes()[..width]);
    b.extend_from_slice(name.as_bytes());
    put_u64(&mut b, address);
    b
}

/// Everything computed about the file layout.
struct Layout {
    /// Address of each object's header.
    header_addr: Vec<u64>,
    /// Global heap collection address (if any vlen strings).
    heap_addr: u64,
    /// Heap reference of each (object, attribute).
    heap_refs: HashMap<(usize, usize), HeapRef>,
    /// Data address of each object (datasets only; 0 for groups).
    data_addr: Vec<u64>,
    eof: u64,
}

fn encode_object(plan: &H5Plan, idx: usize, lay: &Layout) -> Vec<u8> {
    let obj = &plan.objects[idx];
    let mut m: Vec<(u8, u8, Vec<u8>)> = Vec::new();
    match &obj.kind {
        Kind::Group { children } => {
            // Link Info has the Attribute Info layout: no creation order, and undefined
            // fractal heap / name index addresses (links are stored compactly).
            m.push((msg::LINK_INFO, 0, attribute_info_message()));
            m.push((msg::GROUP_INFO, 0, vec![0, 0]));
            for &c in children {
                m.push((
                    msg::LINK,
                    0,
                    link_message(&plan.objects[c].name, lay.header_addr[c]),
                ));
            }
        }
        Kind::Dataset { shape, dtype } => {
            m.push((msg::DATASPACE, 0, dataspace(Some(shape))));
            m.push((msg::DATATYPE, msg::FLAG_CONSTANT, dtype.encode()));
            // Fill value v3, flags 0x0a: allocation "late", fill written "if set", no
            // user-defined value (the library default; unwritten bytes read as zero).
            m.push((msg::FILL_VALUE, msg::FLAG_CONSTANT, vec![3, 0x0a]));
            let size: u64 = shape.iter().product::<u64>() * dtype.size();
            let mut l = vec![3, 1]; // version 3, contiguous
            put_u64(&mut l, lay.data_addr[idx]);
            put_u64(&mut l, size);
            m.push((msg::LAYOUT, 0, l));
        }
    }
    if !obj.attrs.is_empty() {
        m.push((msg::ATTRIBUTE_INFO, 0, attribute_info_message()));
        for (a, (name, value)) in obj.attrs.iter().enumerate() {
            let heap = lay.heap_refs.get(&(idx, a)).copied().unwrap_or_default();
            m.push((msg::ATTRIBUTE, 0, attribute_message(name, value, heap)));
        }
    }
    object_header(&m, obj.attrs.len())
}

/// Serialize the global heap collection holding `strings` (object indices 1..).
fn global_heap(strings: &[&str]) -> Vec<u8> {
    let used: u64 = 16
        + strings
            .iter()
            .map(|s| 16 + pad8(s.len() as u64))
            .sum::<u64>();
    // libhdf5 reads at least 4096 bytes of a collection; keep a trailing free-space object.
    let size = (used + 16).max(4096);
    let mut b = Vec::with_capacity(size as usize);
    b.extend_from_slice(b"GCOL");
    b.extend_from_slice(&[1, 0, 0, 0]);
    put_u64(&mut b, size);
    for (i, s) in strings.iter().enumerate() {
        put_u16(&mut b, (i + 1) as u16);
        put_u16(&mut b, 0); // reference count
        put_u32(&mut b, 0); // reserved
        put_u64(&mut b, s.len() as u64);
        b.extend_from_slice(s.as_bytes());
        b.resize(
            b.len() + (pad8(s.len() as u64) - s.len() as u64) as usize,
            0,
        );
    }
    // Free space: object index 0, its size counts its own header.
    put_u16(&mut b, 0);
    put_u16(&mut b, 0);
    put_u32(&mut b, 0);
    put_u64(&mut b, size - used);
    b.resize(size as usize, 0);
    b
}

/// Layout, encoded object headers, and the global heap collection (if any).
type Planned = (Layout, Vec<Vec<u8>>, Option<Vec<u8>>);

fn plan_layout(plan: &H5Plan) -> Result<Planned> {
    let n = plan.objects.len();
    let mut lay = Layout {
        header_addr: vec![0; n],
        heap_addr: UNDEF,
        heap_refs: HashMap::new(),
        data_addr: vec![0; n],
        eof: 0,
    };
    // Variable-length strings → one global heap collection.
    let mut strings: Vec<&str> = Vec::new();
    let mut refs = Vec::new();
    for (o, obj) in plan.objects.iter().enumerate() {
        for (a, (_, v)) in obj.attrs.iter().enumerate() {
            if let AttrValue::Str(s) = v
                && !s.is_empty()
            {
                strings.push(s);
                refs.push((o, a));
            }
        }
    }
    if strings.len() > u16::MAX as usize {
        return Err(H5WriteError::InvalidAttribute {
            object: "/".into(),
            name: "*".into(),
            reason: format!("too many string attributes ({})", strings.len()),
        });
    }
    // Pass 1: sizes (addresses are fixed-width, so sizes do not depend on them).
    let sizes: Vec<u64> = (0..n)
        .map(|i| encode_object(plan, i, &lay).len() as u64)
        .collect();
    let mut cursor = 48u64; // superblock v2 with 8-byte offsets
    for (addr, size) in lay.header_addr.iter_mut().zip(&sizes) {
        *addr = cursor;
        cursor = pad8(cursor + size);
    }
    let heap = if strings.is_empty() {
        None
    } else {
        let h = global_heap(&strings);
        lay.heap_addr = cursor;
        for (k, r) in refs.iter().enumerate() {
            lay.heap_refs.insert(
                *r,
                HeapRef {
                    collection: cursor,
                    index: (k + 1) as u32,
                },
            );
        }
        cursor = pad8(cursor + h.len() as u64);
        Some(h)
    };
    // Data regions: the largest dataset first (it is written in place as it streams, so
    // the file grows from the front), then the others in plan order (copied in from
    // their spools by `H5Writer::stage`, see `Sink`).
    let size_of = |i: usize| match &plan.objects[i].kind {
        Kind::Dataset { shape, dtype } => shape.iter().product::<u64>() * dtype.size(),
        _ => 0,
    };
    let mut order = plan.datasets.clone();
    if let Some(k) = (0..order.len()).max_by_key(|&k| (size_of(order[k]), std::cmp::Reverse(k))) {
        let first = order.remove(k);
        order.insert(0, first);
    }
    for i in order {
        let size = size_of(i);
        if size >= PAGE_ALIGN_THRESHOLD {
            cursor = cursor.div_ceil(4096) * 4096;
        }
        lay.data_addr[i] = cursor;
        cursor = pad8(cursor + size);
    }
    lay.eof = cursor;
    // Pass 2: real encodings.
    let headers: Vec<Vec<u8>> = (0..n).map(|i| encode_object(plan, i, &lay)).collect();
    debug_assert!(
        headers
            .iter()
            .zip(&sizes)
            .all(|(h, &s)| h.len() as u64 == s)
    );
    Ok((lay, headers, heap))
}

fn superblock(eof: u64, root: u64) -> Vec<u8> {
    let mut b = Vec::with_capacity(48);
    b.extend_from_slice(b"\x89HDF\r\n\x1a\n");
    b.extend_from_slice(&[2, 8, 8, 0]); // version 2, offset/length sizes, consistency flags
    put_u64(&mut b, 0); // base address
    put_u64(&mut b, UNDEF); // superblock extension
    put_u64(&mut b, eof);
    put_u64(&mut b, root);
    let ck = lookup3(&b);
    put_u32(&mut b, ck);
    b
}

// ---------------------------------------------------------------------------------------
// Writer

#[derive(Debug)]
struct DsInfo {
    path: String,
    dtype: H5Dtype,
    offset: u64,
    n_rows: u64,
    row_len: u64,
    sink: Sink,
}

/// Where a dataset's elements go until [`H5Writer::stage`]. Only the first data region of
/// the file is written in place; the others are held aside and copied in at the end, so
/// the temporary never has holes (a stopped run leaves a file no larger than what it
/// computed, not a sparse file of the full planned size).
#[derive(Debug)]
enum Sink {
    /// Written at its place in the file.
    Direct,
    /// A small dataset held in memory (its encoded bytes).
    Memory(Mutex<Vec<u8>>),
    /// A larger one in its own temporary file, at offset = position within the dataset.
    Spool(TempFile),
}

/// Datasets up to this size (bytes) wait in memory rather than in a spool file.
const MEMORY_SINK_BYTES: u64 = 4 << 20;

/// An open, preallocated HDF5 file being filled; see the [module docs](self).
///
/// `write_rows` takes `&self`, so slabs may be written concurrently from several threads
/// (positioned writes; the writer is `Sync`).
#[derive(Debug)]
pub struct H5Writer {
    temp: TempFile,
    plan_id: u64,
    /// Planned file length (the end of the last data region).
    eof: u64,
    datasets: Vec<DsInfo>,
    written: Mutex<Vec<Vec<(u64, u64)>>>,
}

fn io_err<'a>(
    op: &'static str,
    path: &'a Path,
) -> impl FnOnce(std::io::Error) -> H5WriteError + 'a {
    move |source| OutputFileError::io(op, path)(source).into()
}

#[cfg(unix)]
fn write_at(file: &File, buf: &[u8], offset: u64) -> std::io::Result<()> {
    use std::os::unix::fs::FileExt;
    file.write_all_at(buf, offset)
}

#[cfg(windows)]
fn write_at(file: &File, mut buf: &[u8], mut offset: u64) -> std::io::Result<()> {
    use std::os::windows::fs::FileExt;
    while !buf.is_empty() {
        let n = file.seek_write(buf, offset)?;
        if n == 0 {
            return Err(std::io::ErrorKind::WriteZero.into());
        }
        buf = &buf[n..];
        offset += n as u64;
    }
    Ok(())
}

/// Copies the whole spool `t` into `file` at `offset`, in blocks.
fn copy_spool(t: &TempFile, file: &File, offset: u64, tmp: &Path) -> Result<()> {
    let len = t.file().metadata().map_err(io_err("read", t.path()))?.len();
    let mut buf = vec![0u8; (WRITE_CHUNK_BYTES as u64).min(len.max(1)) as usize];
    let mut pos = 0u64;
    while pos < len {
        let n = buf.len().min((len - pos) as usize);
        read_at(t.file(), &mut buf[..n], pos).map_err(io_err("read", t.path()))?;
        pwrite(file, &buf[..n], offset + pos).map_err(io_err("write", tmp))?;
        pos += n as u64;
    }
    Ok(())
}

#[cfg(unix)]
pub(crate) fn read_at(file: &File, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
    use std::os::unix::fs::FileExt;
    file.read_exact_at(buf, offset)
}

#[cfg(windows)]
pub(crate) fn read_at(file: &File, mut buf: &mut [u8], mut offset: u64) -> std::io::Result<()> {
    use std::os::windows::fs::FileExt;
    while !buf.is_empty() {
        let n = file.seek_read(buf, offset)?;
        if n == 0 {
            return Err(std::io::ErrorKind::UnexpectedEof.into());
        }
        buf = &mut buf[n..];
        offset += n as u64;
    }
    Ok(())
}

/// Positioned write shared with the VTK writer.
pub(crate) fn pwrite(file: &File, buf: &[u8], offset: u64) -> std::io::Result<()> {
    write_at(file, buf, offset)
}

impl H5Writer {
    /// Create the temporary file next to `final_path`, write all metadata of `plan` and
    /// preallocate the data regions (sparse where the filesystem supports it).
    pub fn create(final_path: impl AsRef<Path>, plan: &H5Plan) -> Result<H5Writer> {
        let final_path = final_path.as_ref();
        OutputFileError::check_file_name(final_path)?;
        let (lay, headers, heap) = plan_layout(plan)?;
        // From here on, the writer owns the temporary file and removes it on drop.
        let temp = TempFile::create(final_path).map_err(io_err("create", final_path))?;
        let first_data = plan.datasets.iter().map(|&i| lay.data_addr[i]).min();
        let mut datasets = Vec::with_capacity(plan.datasets.len());
        for &i in &plan.datasets {
            let obj = &plan.objects[i];
            let Kind::Dataset { shape, dtype } = &obj.kind else {
                unreachable!("dataset list holds datasets")
            };
            let bytes = shape.iter().product::<u64>() * dtype.size();
            let sink = if Some(lay.data_addr[i]) == first_data {
                Sink::Direct
            } else if bytes <= MEMORY_SINK_BYTES {
                Sink::Memory(Mutex::new(vec![0; bytes as usize]))
            } else {
                Sink::Spool(TempFile::create(final_path).map_err(io_err("create", final_path))?)
            };
            datasets.push(DsInfo {
                path: obj.path.clone(),
                dtype: *dtype,
                offset: lay.data_addr[i],
                n_rows: shape[0],
                row_len: shape[1..].iter().product(),
                sink,
            });
        }
        let mut writer = H5Writer {
            temp,
            plan_id: plan.id,
            eof: 0,
            datasets,
            written: Mutex::new(vec![Vec::new(); plan.datasets.len()]),
        };
        // Metadata: superblock, object headers, heap — one contiguous buffer. The data
        // regions are not pre-sized: the file grows as rows are written.
        let mut meta = superblock(lay.eof, lay.header_addr[0]);
        for (i, h) in headers.iter().enumerate() {
            meta.resize(lay.header_addr[i] as usize, 0);
            meta.extend_from_slice(h);
        }
        if let Some(h) = heap {
            meta.resize(lay.heap_addr as usize, 0);
            meta.extend_from_slice(&h);
        }
        pwrite(writer.file(), &meta, 0).map_err(io_err("write metadata to", writer.temp_path()))?;
        writer.eof = lay.eof;
        Ok(writer)
    }

    fn file(&self) -> &File {
        self.temp.file()
    }

    /// Path of the temporary file being written.
    pub fn temp_path(&self) -> &Path {
        self.temp.path()
    }

    /// The destination the file is renamed to by [`finish`](Self::finish).
    pub fn final_path(&self) -> &Path {
        self.temp.target()
    }

    fn info(&self, ds: DatasetId) -> Result<&DsInfo> {
        if ds.plan != self.plan_id {
            return Err(H5WriteError::UnknownDataset { index: ds.index });
        }
        self.datasets
            .get(ds.index)
            .ok_or(H5WriteError::UnknownDataset { index: ds.index })
    }

    /// Write whole rows `first_row..first_row + data.len()/row_len` of a dataset, where a
    /// row is one index of the leading dimension (`row_len` = product of the trailing
    /// dimensions; for `/B [nx,ny,nz,3]` a row is one x-plane of `ny·nz·3` values).
    /// Rows may be written in any order, and rewritten (last write wins).
    pub fn write_rows<T: H5Element>(
        &self,
        ds: DatasetId,
        first_row: usize,
        data: &[T],
    ) -> Result<()> {
        let info = self.info(ds)?;
        let len = data.len() as u64;
        if !len.is_multiple_of(info.row_len) {
            return Err(H5WriteError::RaggedRows {
                dataset: info.path.clone(),
                len: data.len(),
                row_len: info.row_len,
            });
        }
        let rows = len / info.row_len;
        let end = (first_row as u64).saturating_add(rows);
        if end > info.n_rows {
            return Err(H5WriteError::RowsOutOfRange {
                dataset: info.path.clone(),
                first_row: first_row as u64,
                end_row: end,
                n_rows: info.n_rows,
            });
        }
        self.write_elements(ds, first_row as u64 * info.row_len, data)
    }

    /// Write `data` at flat element index `first` (C order) of a dataset: any contiguous
    /// run, so a caller can stream pieces smaller than a row. Pieces may come in any order
    /// and be rewritten (last write wins); `finish` checks that every element was written.
    pub fn write_elements<T: H5Element>(
        &self,
        ds: DatasetId,
        first: u64,
        data: &[T],
    ) -> Result<()> {
        let info = self.info(ds)?;
        if T::DTYPE != info.dtype {
            return Err(H5WriteError::DtypeMismatch {
                dataset: info.path.clone(),
                expected: info.dtype,
                got: T::DTYPE,
            });
        }
        let total = info.n_rows * info.row_len;
        let end = first.saturating_add(data.len() as u64);
        if end > total {
            return Err(H5WriteError::ElementsOutOfRange {
                dataset: info.path.clone(),
                first,
                end,
                total,
            });
        }
        if data.is_empty() {
            return Ok(());
        }
        let esize = info.dtype.size();
        let mut offset = first * esize;
        let per_chunk = (WRITE_CHUNK_BYTES / esize as usize).max(1);
        let mut buf = Vec::with_capacity(per_chunk.min(data.len()) * esize as usize);
        for chunk in data.chunks(per_chunk) {
            buf.clear();
            for &v in chunk {
                v.put_le(&mut buf);
            }
            match &info.sink {
                Sink::Direct => pwrite(self.file(), &buf, info.offset + offset)
                    .map_err(io_err("write", self.temp.path()))?,
                Sink::Memory(m) => {
                    let mut m = m.lock().unwrap_or_else(|e| e.into_inner());
                    m[offset as usize..offset as usize + buf.len()].copy_from_slice(&buf);
                }
                Sink::Spool(t) => {
                    pwrite(t.file(), &buf, offset).map_err(io_err("write", t.path()))?
                }
            }
            offset += buf.len() as u64;
        }
        let mut w = self.written.lock().unwrap_or_else(|e| e.into_inner());
        w[ds.index].push((first, end));
        Ok(())
    }

    /// Write a whole dataset at once (`data.len()` must equal its element count).
    pub fn write_all<T: H5Element>(&self, ds: DatasetId, data: &[T]) -> Result<()> {
        let info = self.info(ds)?;
        let total = info.n_rows * info.row_len;
        if data.len() as u64 != total {
            return Err(H5WriteError::RowsOutOfRange {
                dataset: info.path.clone(),
                first_row: 0,
                end_row: data.len() as u64 / info.row_len.max(1),
                n_rows: info.n_rows,
            });
        }
        self.write_rows(ds, 0, data)
    }

    /// First range of rows of dataset `index` with an element not yet written, if any
    /// (`ranges` are written element ranges).
    fn missing(&self, index: usize, ranges: &mut [(u64, u64)]) -> Option<(u64, u64)> {
        let info = &self.datasets[index];
        let n = info.n_rows * info.row_len;
        let rows = |(s, e): (u64, u64)| (s / info.row_len, e.div_ceil(info.row_len));
        ranges.sort_unstable();
        let mut covered = 0u64;
        for &(s, e) in ranges.iter() {
            if s > covered {
                return Some(rows((covered, s)));
            }
            covered = covered.max(e);
        }
        (covered < n).then(|| rows((covered, n)))
    }

    /// Check that every row of every dataset was written and fsync: the complete file,
    /// ready to be committed with the run's other outputs
    /// ([`commit_all`](crate::io::formats::atomic::commit_all)). On error the temporary file is
    /// removed.
    pub fn stage(self) -> Result<Staged> {
        let mut written =
            std::mem::take(&mut *self.written.lock().unwrap_or_else(|e| e.into_inner()));
        for (i, ranges) in written.iter_mut().enumerate() {
            if let Some((s, e)) = self.missing(i, ranges) {
                return Err(H5WriteError::Incomplete {
                    dataset: self.datasets[i].path.clone(),
                    missing_start: s,
                    missing_end: e,
                    n_rows: self.datasets[i].n_rows,
                });
            }
        }
        let tmp = self.temp.path().to_path_buf();
        // The datasets held aside, into their places in address order (the file grows at
        // its end).
        let mut aside: Vec<&DsInfo> = self
            .datasets
            .iter()
            .filter(|d| !matches!(d.sink, Sink::Direct))
            .collect();
        aside.sort_by_key(|d| d.offset);
        for d in aside {
            match &d.sink {
                Sink::Direct => {}
                Sink::Memory(m) => {
                    let m = m.lock().unwrap_or_else(|e| e.into_inner());
                    pwrite(self.file(), &m, d.offset).map_err(io_err("write", &tmp))?;
                }
                Sink::Spool(t) => copy_spool(t, self.file(), d.offset, &tmp)?,
            }
        }
        // Every row is written, so only alignment padding after the last region may be
        // missing; the superblock's end-of-file address must match the length.
        self.temp
            .file()
            .set_len(self.eof)
            .map_err(io_err("extend", &tmp))?;
        self.temp.stage().map_err(io_err("fsync", &tmp))
    }

    /// [`stage`](Self::stage) and rename onto the final path (an output written alone;
    /// replaces an existing file there). On error nothing appears under the final name.
    pub fn finish(self) -> Result<()> {
        Ok(self.stage()?.commit()?)
    }
}

// ---------------------------------------------------------------------------------------
/// Version string written to `fluxmap_version` by default (the crate version).
pub const FLUXMAP_VERSION: &str = env!("CARGO_PKG_VERSION");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup3_matches_reference_vectors() {
        // lookup3.c self-test: hashlittle("Four score and seven years ago", 30, 0).
        assert_eq!(lookup3(b"Four score and seven years ago"), 0x1777_0551);
        assert_eq!(lookup3(b""), 0xdead_beef);
        const PROBE: [u8; 14] = [1, 8, 15, 22, 29, 36, 43, 50, 57, 64, 71, 78, 85, 92];
        assert_eq!(lookup3(&PROBE[..1]), 0x04ec_883b);
        assert_eq!(lookup3(&PROBE[..12]), 0x3891_9c27);
        assert_eq!(lookup3(&PROBE[..13]), 0xe1f0_cbae);
        assert_eq!(lookup3(&PROBE[..14]), 0x49ef_0328);
    }

    #[test]
    fn paths_are_validated() {
        let mut p = H5Plan::new();
        assert!(matches!(
            p.add_dataset("/a//b", &[1], H5Dtype::F64),
            Err(H5WriteError::InvalidPath { .. })
        ));
        assert!(matches!(
            p.add_dataset("/missing/b", &[1], H5Dtype::F64),
            Err(H5WriteError::MissingParent { .. })
        ));
        p.add_group("g").unwrap();
        assert!(matches!(
            p.add_group("/g"),
            Err(H5WriteError::DuplicatePath { .. })
        ));
        assert!(matches!(
            p.add_dataset("/g/x", &[2, 0], H5Dtype::F64),
            Err(H5WriteError::InvalidShape { .. })
        ));
        let x = p.add_dataset("/g/x", &[2, 3], H5Dtype::F64).unwrap();
        assert_eq!(p.dataset("g/x"), Some(x));
        assert_eq!(p.dataset_shape(x).unwrap(), vec![2, 3]);
        assert!(matches!(
            p.set_attr("/nope", "a", AttrValue::F64(1.0)),
            Err(H5WriteError::NoSuchObject { .. })
        ));
        p.set_attr("/g/x", "a", AttrValue::F64(1.0)).unwrap();
        assert!(matches!(
            p.set_attr("/g/x", "a", AttrValue::F64(1.0)),
            Err(H5WriteError::DuplicateAttribute { .. })
        ));
        assert!(matches!(
            p.set_attr("/", "big", AttrValue::FixedStr("x".repeat(70_000))),
            Err(H5WriteError::InvalidAttribute { .. })
        ));
        // Long strings are fine as variable-length strings.
        p.set_attr("/", "big", AttrValue::Str("x".repeat(70_000)))
            .unwrap();
    }
}
