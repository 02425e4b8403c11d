//! The SPEC §6 field map file: HDF5 layout of `/grid/x|y|z`, `/B`, `/gradB`, `/Bmag`,
//! optional `/on_source` (and the datasets of a file kind built on it, such as
//! `io::files::disturbance_map`), with the root attributes `frame`,
//! `units`, `source_toml` and `fluxmap_version` (schema: `docs/field-map.md`); its writer
//! ([`FieldMapWriter`], streaming slabs into a planned file) and its reader
//! ([`FieldMapReader`], validating the layout and reading x-slabs on demand;
//! [`read_field_map`] for the whole map), and the lattice of its `.vti` twin ([`vti_grid`]).
//!
//! The reader decodes field arrays in x-slab windows (`read_f64_rows`), so the peak memory
//! of [`read_field_map`] is the returned arrays plus one window (≤ 64 MiB), never a second
//! full copy.

use std::path::{Path, PathBuf};

use crate::field::grid::{Axis, Grid3, GridError};
use crate::field::interp::{FieldMap, FieldMapError};
use crate::io::formats::atomic::Staged;
use crate::io::formats::h5read::{
    H5ReadError, attrs_of, check_shape, dataset, open, read_err, require_dtype, shape_of,
    string_attr,
};
use crate::io::formats::h5write::{
    AttrValue, DatasetId, FLUXMAP_VERSION, H5Dtype, H5Plan, H5WriteError, H5Writer,
};
use crate::io::formats::vtk::ImageGrid;
use crate::math::{FieldSample, MAX_COORD_M, Mat3, Vec3};

/// Relative tolerance on node spacing when checking that a map axis is uniform.
pub const SPACING_RTOL: f64 = 1e-9;

/// Largest decoded window read at once by [`read_field_map`] (bytes).
const WINDOW_BYTES: u64 = 64 << 20;

/// Why a field map could not be read: an HDF5 error, or a layout SPEC §6 does not allow.
#[derive(Debug, thiserror::Error)]
pub enum FieldMapReadError {
    /// Opening or reading the file, or a dataset of the wrong shape or type.
    #[error(transparent)]
    H5(#[from] H5ReadError),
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
    /// A grid coordinate lies beyond ±[`MAX_COORD_M`].
    #[error(
        "{path:?}: grid axis {axis:?} reaches {value} m, beyond the ±{MAX_COORD_M:e} m fluxmap accepts"
    )]
    CoordinateOutOfRange {
        /// File path.
        path: PathBuf,
        /// Axis dataset.
        axis: String,
        /// The offending end of the axis (m).
        value: f64,
    },
    /// A value of `/B` or `/gradB` is not finite or beyond its bound ([`MAX_MAP_B_T`],
    /// [`MAX_MAP_GRADB_T_PER_M`]): a corrupt file or a table in other units.
    #[error(
        "{path:?}: {dataset} at node (i, j, k) = {node:?}, component {component}, is {value};          values must be finite with magnitude <= {bound:e} {unit}"
    )]
    BadValue {
        /// File path.
        path: PathBuf,
        /// Dataset (`/B` or `/gradB`).
        dataset: String,
        /// Grid node (x, y, z indices).
        node: [usize; 3],
        /// Component in row-major order (`gradB`: 3 i + j).
        component: usize,
        /// The stored value.
        value: f64,
        /// The bound applied.
        bound: f64,
        /// Its unit.
        unit: &'static str,
    },
}

type Result<T> = std::result::Result<T, FieldMapReadError>;

/// Largest |component| of `/B` a map may hold (T): far above any magnet (a node 1 µm from
/// a 10 kA wire sees 2 kT), low enough to catch a map in gauss or A/m taken for tesla.
pub const MAX_MAP_B_T: f64 = 1e6;

/// Largest |component| of `/gradB` a map may hold (T/m).
pub const MAX_MAP_GRADB_T_PER_M: f64 = 1e12;

/// The `.vti` lattice of `grid` (points per axis, first point, spacing in m).
pub fn vti_grid(grid: &Grid3) -> ImageGrid {
    ImageGrid {
        shape: grid.shape(),
        origin: [grid.x.start(), grid.y.start(), grid.z.start()],
        spacing: [grid.x.spacing(), grid.y.spacing(), grid.z.spacing()],
    }
}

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

/// Check that `values` is a uniform linspace and return it as an [`Axis`].
pub fn axis_from_coordinates(path: &Path, axis: &str, values: &[f64]) -> Result<Axis> {
    let bad = |source| FieldMapReadError::BadAxis {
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
    if let Some(&value) = [first, last].iter().find(|v| v.abs() > MAX_COORD_M) {
        return Err(FieldMapReadError::CoordinateOutOfRange {
            path: path.to_path_buf(),
            axis: axis.to_string(),
            value,
        });
    }
    let h = a.spacing();
    let scale = first.abs().max(last.abs());
    let tol = SPACING_RTOL * h + 8.0 * f64::EPSILON * scale;
    for (i, &v) in values.iter().enumerate() {
        let expected = first + i as f64 * h;
        let dev = (v - expected).abs();
        if dev.is_nan() || dev > tol {
            return Err(FieldMapReadError::NonUniformAxis {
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

/// The uniform grid of a regular-grid file's `/grid/x|y|z` (1-D `f64`, to
/// [`SPACING_RTOL`]).
pub(crate) fn read_grid(file: &hdf5_pure::File, path: &Path) -> Result<Grid3> {
    let mut axes = Vec::with_capacity(3);
    for name in ["/grid/x", "/grid/y", "/grid/z"] {
        let ds = dataset(file, path, name)?;
        require_dtype(&ds, path, name, hdf5_pure::DType::F64, "f64")?;
        let shape = shape_of(&ds, path, name)?;
        if shape.len() != 1 {
            return Err(H5ReadError::WrongShape {
                path: path.to_path_buf(),
                dataset: name.to_string(),
                expected: vec![shape.iter().product()],
                found: shape,
            }
            .into());
        }
        let v = ds.read_f64().map_err(read_err(path, name))?;
        axes.push(axis_from_coordinates(path, name, &v)?);
    }
    Grid3::new(axes[0], axes[1], axes[2]).map_err(|source| FieldMapReadError::BadAxis {
        path: path.to_path_buf(),
        axis: "/grid".into(),
        source,
    })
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
            return Err(FieldMapReadError::WrongFrame {
                path: path.to_path_buf(),
                frame,
            });
        }
        let units = string_attr(&attrs, path, "units")?;
        let source_toml = string_attr(&attrs, path, "source_toml")?;
        let fluxmap_version = string_attr(&attrs, path, "fluxmap_version")?;
        let grid = read_grid(&file, path)?;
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
            }
            .into());
        }
        self.check_values(name, i0, row_values, &v)?;
        Ok(v)
    }

    /// Refuses a non-finite or out-of-bound value read from x-planes starting at `i0`.
    fn check_values(&self, name: &str, i0: usize, row_values: usize, v: &[f64]) -> Result<()> {
        let (bound, unit) = match name {
            "/B" => (MAX_MAP_B_T, "T"),
            _ => (MAX_MAP_GRADB_T_PER_M, "T/m"),
        };
        let Some(at) = v.iter().position(|x| !x.is_finite() || x.abs() > bound) else {
            return Ok(());
        };
        let per_node = row_values / self.grid.plane_len().max(1);
        let node = at / per_node;
        let (nx_rest, nz) = (node / self.grid.z.n(), node % self.grid.z.n());
        let (i, j) = (nx_rest / self.grid.y.n(), nx_rest % self.grid.y.n());
        Err(FieldMapReadError::BadValue {
            path: self.path.clone(),
            dataset: name.to_string(),
            node: [i0 + i, j, nz],
            component: at % per_node,
            value: v[at],
            bound,
            unit,
        })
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

// Writing

type WriteResult<T> = std::result::Result<T, H5WriteError>;

/// Bytes per node of a field map file (SPEC §6): B, gradB and |B| as f64, `on_source` as u8.
pub const H5_BYTES_PER_NODE: u64 = 8 * (3 + 9 + 1) + 1;
/// Bytes per point of a field map's `.vti`: B, |B| and gradB as f64.
pub const VTI_BYTES_PER_POINT: u64 = 8 * (3 + 1 + 9);

/// Default `units` attribute of a field map.
pub const FIELD_MAP_UNITS: &str =
    "SI: grid m, B T, gradB T/m, Bmag T, force N, torque N m, moment A m^2";

/// The planned `/grid/x|y|z` axes (m) of a regular-grid file (SPEC §6).
#[derive(Debug, Clone, Copy)]
pub struct GridAxes([DatasetId; 3]);

impl GridAxes {
    /// Adds the `/grid` group and its three 1-D axes (`units = "m"`) of `grid` to `plan`.
    pub fn plan(plan: &mut H5Plan, grid: &Grid3) -> WriteResult<GridAxes> {
        let [nx, ny, nz] = grid.shape();
        plan.add_group("/grid")?;
        let ids = [
            plan.add_dataset("/grid/x", &[nx], H5Dtype::F64)?,
            plan.add_dataset("/grid/y", &[ny], H5Dtype::F64)?,
            plan.add_dataset("/grid/z", &[nz], H5Dtype::F64)?,
        ];
        for id in ids {
            plan.set_dataset_attr(id, "units", AttrValue::Str("m".into()))?;
        }
        Ok(GridAxes(ids))
    }

    /// Writes the node coordinates of `grid` (the grid the axes were planned for).
    pub fn write(&self, w: &H5Writer, grid: &Grid3) -> WriteResult<()> {
        let [ax, ay, az] = self.0;
        w.write_all(ax, &grid.x.coordinates())?;
        w.write_all(ay, &grid.y.coordinates())?;
        w.write_all(az, &grid.z.coordinates())
    }
}

/// What goes into a SPEC §6 field map besides `/grid/*`, `/B`, `/gradB` and `/Bmag`.
#[derive(Debug, Clone)]
pub struct FieldMapSpec {
    /// The map grid.
    pub grid: Grid3,
    /// Root attribute `units` (e.g. [`FIELD_MAP_UNITS`]).
    pub units: String,
    /// Root attribute `source_toml`: the exact input text.
    pub source_toml: String,
    /// Root attribute `fluxmap_version` (e.g. [`FLUXMAP_VERSION`]).
    pub fluxmap_version: String,
    /// Also write the `u8` mask `/on_source [nx,ny,nz]`.
    pub on_source: bool,
    /// Further root attributes (e.g. an imported map's source units, a disturbance map's
    /// moment). `frame = "FCC"` is always written and must not be repeated here.
    pub extra_root_attrs: Vec<(String, AttrValue)>,
}

impl FieldMapSpec {
    /// A plain field map (no `/on_source`, no further attributes) with the default units
    /// and version strings.
    pub fn new(grid: Grid3, source_toml: impl Into<String>) -> FieldMapSpec {
        FieldMapSpec {
            grid,
            units: FIELD_MAP_UNITS.into(),
            source_toml: source_toml.into(),
            fluxmap_version: FLUXMAP_VERSION.into(),
            on_source: false,
            extra_root_attrs: Vec::new(),
        }
    }
}

/// Streaming writer of a SPEC §6 field map (`/grid/x|y|z` written at creation; then
/// x-slabs of field samples, in any order, possibly from several threads).
#[derive(Debug)]
pub struct FieldMapWriter {
    w: H5Writer,
    grid: Grid3,
    b: DatasetId,
    g: DatasetId,
    bmag: DatasetId,
    on_source: Option<DatasetId>,
}

impl FieldMapWriter {
    /// Plan the layout, create the temporary file and write the grid axes.
    pub fn create(path: impl AsRef<Path>, spec: &FieldMapSpec) -> WriteResult<FieldMapWriter> {
        Ok(FieldMapWriter::create_with(path, spec, |_| Ok(()))?.0)
    }

    /// [`create`](Self::create) with further datasets: `extra` plans them after the field
    /// map's own (a file kind built on the field map, e.g. the disturbance map) and returns
    /// their handles, to be written through [`writer`](Self::writer).
    pub fn create_with<T>(
        path: impl AsRef<Path>,
        spec: &FieldMapSpec,
        extra: impl FnOnce(&mut H5Plan) -> WriteResult<T>,
    ) -> WriteResult<(FieldMapWriter, T)> {
        let grid = spec.grid;
        let [nx, ny, nz] = grid.shape();
        let mut p = H5Plan::new();
        let axes = GridAxes::plan(&mut p, &grid)?;
        let b = p.add_dataset("/B", &[nx, ny, nz, 3], H5Dtype::F64)?;
        let g = p.add_dataset("/gradB", &[nx, ny, nz, 3, 3], H5Dtype::F64)?;
        let bmag = p.add_dataset("/Bmag", &[nx, ny, nz], H5Dtype::F64)?;
        let on_source = if spec.on_source {
            Some(p.add_dataset("/on_source", &[nx, ny, nz], H5Dtype::U8)?)
        } else {
            None
        };
        let extra = extra(&mut p)?;
        p.set_attr("/", "frame", AttrValue::Str("FCC".into()))?;
        p.set_attr("/", "units", AttrValue::Str(spec.units.clone()))?;
        p.set_attr("/", "source_toml", AttrValue::Str(spec.source_toml.clone()))?;
        p.set_attr(
            "/",
            "fluxmap_version",
            AttrValue::Str(spec.fluxmap_version.clone()),
        )?;
        for (name, value) in &spec.extra_root_attrs {
            p.set_attr("/", name, value.clone())?;
        }
        for (id, unit) in [(b, "T"), (g, "T/m"), (bmag, "T")] {
            p.set_dataset_attr(id, "units", AttrValue::Str(unit.into()))?;
        }
        let w = H5Writer::create(path, &p)?;
        axes.write(&w, &grid)?;
        let writer = FieldMapWriter {
            w,
            grid,
            b,
            g,
            bmag,
            on_source,
        };
        Ok((writer, extra))
    }

    /// The grid being written.
    pub fn grid(&self) -> &Grid3 {
        &self.grid
    }

    /// The underlying generic writer (e.g. to look up paths).
    pub fn writer(&self) -> &H5Writer {
        &self.w
    }

    fn planes(&self, i0: usize, len: usize, what: &str) -> WriteResult<()> {
        let plane = self.grid.plane_len();
        if !len.is_multiple_of(plane) {
            return Err(H5WriteError::RaggedRows {
                dataset: what.to_string(),
                len,
                row_len: plane as u64,
            });
        }
        let end = i0 as u64 + (len / plane) as u64;
        if end > self.grid.x.n() as u64 {
            return Err(H5WriteError::RowsOutOfRange {
                dataset: what.to_string(),
                first_row: i0 as u64,
                end_row: end,
                n_rows: self.grid.x.n() as u64,
            });
        }
        Ok(())
    }

    /// Write B, gradB, |B| (and the on-source mask, if planned) of the x-planes
    /// `i0..i0 + samples.len()/(ny·nz)`; `samples` is in grid order (see
    /// [`Grid3::slab_points`]).
    pub fn write_slab(&self, i0: usize, samples: &[FieldSample]) -> WriteResult<()> {
        self.planes(i0, samples.len(), "/B")?;
        self.write_points(i0 * self.grid.plane_len(), samples)
    }

    /// Write B, gradB, |B| (and the on-source mask) of the grid points with flat C-order
    /// indices `first..first + samples.len()`: any run, smaller than a plane if need be.
    pub fn write_points(&self, first: usize, samples: &[FieldSample]) -> WriteResult<()> {
        let first = first as u64;
        let mut v = Vec::with_capacity(samples.len() * 3);
        v.extend(samples.iter().flat_map(|s| [s.b.x, s.b.y, s.b.z]));
        self.w.write_elements(self.b, 3 * first, &v)?;
        v.clear();
        v.extend(samples.iter().map(|s| s.b.norm()));
        self.w.write_elements(self.bmag, first, &v)?;
        v.clear();
        v.reserve(samples.len() * 9);
        for s in samples {
            for i in 0..3 {
                for j in 0..3 {
                    v.push(s.g[(i, j)]);
                }
            }
        }
        self.w.write_elements(self.g, 9 * first, &v)?;
        if let Some(id) = self.on_source {
            let m: Vec<u8> = samples.iter().map(|s| u8::from(s.on_source)).collect();
            self.w.write_elements(id, first, &m)?;
        }
        Ok(())
    }

    /// Check completeness and fsync (see [`H5Writer::stage`]).
    pub fn stage(self) -> WriteResult<Staged> {
        self.w.stage()
    }

    /// Check completeness, fsync and rename into place (see [`H5Writer::finish`]).
    pub fn finish(self) -> WriteResult<()> {
        self.w.finish()
    }
}
