//! ParaView output: VTK XML ImageData (`.vti`) with raw appended binary data.
//!
//! The file holds point-data arrays on the map grid: scalars (1 component: `Bmag`,
//! `force_max`…), vectors (3: `B`, `force`, `torque`) and tensors (9, row-major
//! `T[3·i + j]`: `gradB` with `gradB[3i+j] = ∂B_i/∂x_j`). Data are `Float64`, little-endian,
//! in an `<AppendedData encoding="raw">` block with `UInt64` size headers.
//!
//! # Streaming x-slabs
//!
//! VTK orders points **x fastest** (`(k·ny + j)·nx + i`), the reverse of the grid / HDF5
//! order (x slowest). The writer accepts x-slabs in grid order (as produced by
//! the field grid's `slab_points`), in any order. Slabs are held in memory up to a budget (default
//! [`DEFAULT_BUFFER_BYTES`]); past it they are appended, as they came, to a spool file
//! beside the output. [`VtiWriter::stage`] then writes the appended data block front to
//! back, a block of z-planes at a time, gathering each block from the held and spooled
//! slabs. Neither file is ever pre-sized or written with holes: a stopped run leaves
//! temporaries no larger than what it computed.
//!
//! Like the HDF5 writer, data go to temporaries `.NAME.tmp-PID-N` beside the output
//! (`io::formats::atomic`); [`VtiWriter::stage`] fsyncs, a writer dropped before it removes them.

use super::atomic::{CommitError, OutputFileError, Staged, TempFile};
use super::h5write::{pwrite, read_at};
use std::fs::File;
use std::path::Path;
use std::sync::Mutex;

/// Default memory budget of slabs held before they go to the spool (bytes).
pub const DEFAULT_BUFFER_BYTES: usize = 256 << 20;
/// Memory for one block of z-planes of one array while the data block is written (bytes).
const BLOCK_BYTES: usize = 64 << 20;

/// Errors of the VTK writer, naming the file or array concerned.
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    /// Bad array definition (empty or duplicate name, no arrays).
    #[error("VTK array {name:?}: {reason}")]
    InvalidArray {
        /// Array name.
        name: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// Array index out of range.
    #[error("VTK array index {index} out of range ({count} arrays)")]
    UnknownArray {
        /// Index passed.
        index: usize,
        /// Arrays in the file.
        count: usize,
    },
    /// Slab data length is not a whole number of x-planes.
    #[error("VTK array {name:?}: {len} values is not a whole number of x-planes of {plane} values")]
    RaggedSlab {
        /// Array name.
        name: String,
        /// Values passed.
        len: usize,
        /// Values per x-plane (`ny·nz·components`).
        plane: usize,
    },
    /// Slab past the end of the grid.
    #[error("VTK array {name:?}: x-planes {i0}..{i1} exceed nx = {nx}")]
    SlabOutOfRange {
        /// Array name.
        name: String,
        /// First plane.
        i0: usize,
        /// One past the last plane.
        i1: usize,
        /// Planes in the grid.
        nx: usize,
    },
    /// [`VtiWriter::finish`] found x-planes never written.
    #[error("VTK array {name:?}: x-planes {i0}..{i1} were never written")]
    Incomplete {
        /// Array name.
        name: String,
        /// First missing plane.
        i0: usize,
        /// One past the last missing plane of the first gap.
        i1: usize,
    },
    /// The file could not be created or written.
    #[error(transparent)]
    File(#[from] OutputFileError),
    /// The finished file could not be renamed into place.
    #[error(transparent)]
    Commit(#[from] CommitError),
}

type Result<T> = std::result::Result<T, VtkError>;

/// Kind of a point-data array.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VtiKind {
    /// 1 component.
    Scalar,
    /// 3 components `(x, y, z)`.
    Vector,
    /// 9 components, row-major `T[3·i + j]`.
    Tensor,
}

impl VtiKind {
    /// Number of components.
    pub fn components(self) -> usize {
        match self {
            VtiKind::Scalar => 1,
            VtiKind::Vector => 3,
            VtiKind::Tensor => 9,
        }
    }
}

/// A point-data array of the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VtiArray {
    /// Array name shown in ParaView.
    pub name: String,
    /// Scalar, vector or tensor.
    pub kind: VtiKind,
}

impl VtiArray {
    /// A scalar array.
    pub fn scalar(name: impl Into<String>) -> VtiArray {
        VtiArray {
            name: name.into(),
            kind: VtiKind::Scalar,
        }
    }
    /// A 3-vector array.
    pub fn vector(name: impl Into<String>) -> VtiArray {
        VtiArray {
            name: name.into(),
            kind: VtiKind::Vector,
        }
    }
    /// A 3×3 tensor array (row-major).
    pub fn tensor(name: impl Into<String>) -> VtiArray {
        VtiArray {
            name: name.into(),
            kind: VtiKind::Tensor,
        }
    }
}

/// Where a slab's values are.
#[derive(Debug)]
enum SlabData {
    /// Held in memory.
    Memory(Vec<f64>),
    /// In the spool file, little-endian f64 from this byte offset.
    Spool(u64),
}

#[derive(Debug)]
struct Slab {
    i0: usize,
    planes: usize,
    data: SlabData,
}

#[derive(Debug)]
struct ArrayState {
    name: String,
    comps: usize,
    /// Absolute file offset of the first value (after the UInt64 size header).
    data_offset: u64,
    slabs: Vec<Slab>,
    written: Vec<(usize, usize)>,
}

#[derive(Debug)]
struct State {
    arrays: Vec<ArrayState>,
    /// Bytes of slabs held in memory.
    held_bytes: usize,
    budget: usize,
    /// The spool (created when the budget is first exceeded) and its length.
    spool: Option<(TempFile, u64)>,
}

/// Streaming `.vti` writer; see the [module docs](self). Methods take `&self` (internally
/// locked), so slabs may be handed in from several threads.
#[derive(Debug)]
pub struct VtiWriter {
    temp: TempFile,
    shape: [usize; 3],
    /// The size headers `(offset, bytes)` and the closing tags `(offset, text)`, written
    /// by [`finish`](Self::finish) so the temporary is never pre-sized.
    size_headers: Vec<(u64, u64)>,
    footer_at: u64,
    state: Mutex<State>,
}

fn xml_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

fn io_err<'a>(op: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> VtkError + 'a {
    move |source| OutputFileError::io(op, path)(source).into()
}

/// The lattice of an ImageData file: points per axis, first point and spacing (m; a
/// single-point axis may give any spacing, 1 is written).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageGrid {
    /// Points along x, y, z.
    pub shape: [usize; 3],
    /// Coordinates of the first point (m).
    pub origin: [f64; 3],
    /// Point spacing along x, y, z (m).
    pub spacing: [f64; 3],
}

impl VtiWriter {
    /// Create the temporary file, write the XML header, the size headers and the closing
    /// tags, and preallocate the data. Array names must be unique and non-empty.
    pub fn create(
        final_path: impl AsRef<Path>,
        grid: &ImageGrid,
        arrays: &[VtiArray],
    ) -> Result<VtiWriter> {
        let final_path = final_path.as_ref().to_path_buf();
        if arrays.is_empty() {
            return Err(VtkError::InvalidArray {
                name: String::new(),
                reason: "a .vti file needs at least one array",
            });
        }
        for (n, a) in arrays.iter().enumerate() {
            if a.name.is_empty() {
                return Err(VtkError::InvalidArray {
                    name: a.name.clone(),
                    reason: "empty name",
                });
            }
            if arrays[..n].iter().any(|b| b.name == a.name) {
                return Err(VtkError::InvalidArray {
                    name: a.name.clone(),
                    reason: "duplicate name",
                });
            }
        }
        OutputFileError::check_file_name(&final_path)?;
        let [nx, ny, nz] = grid.shape;
        let n = (nx * ny * nz) as u64;
        // XML header with offsets relative to the byte after '_'.
        let mut rel = 0u64;
        let mut rel_offsets = Vec::new();
        for a in arrays {
            rel_offsets.push(rel);
            rel += 8 + n * a.kind.components() as u64 * 8;
        }
        let spacing = |h: f64| if h > 0.0 { h } else { 1.0 };
        let first_of = |k: VtiKind| {
            arrays
                .iter()
                .find(|a| a.kind == k)
                .map(|a| format!(" {}=\"{}\"", kind_attr(k), xml_escape(&a.name)))
                .unwrap_or_default()
        };
        fn kind_attr(k: VtiKind) -> &'static str {
            match k {
                VtiKind::Scalar => "Scalars",
                VtiKind::Vector => "Vectors",
                VtiKind::Tensor => "Tensors",
            }
        }
        let extent = format!("0 {} 0 {} 0 {}", nx - 1, ny - 1, nz - 1);
        let mut xml = String::new();
        xml.push_str("<?xml version=\"1.0\"?>\n");
        xml.push_str(
            "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" \
             header_type=\"UInt64\">\n",
        );
        xml.push_str(&format!(
            "  <ImageData WholeExtent=\"{extent}\" Origin=\"{:?} {:?} {:?}\" Spacing=\"{:?} {:?} {:?}\">\n",
            grid.origin[0],
            grid.origin[1],
            grid.origin[2],
            spacing(grid.spacing[0]),
            spacing(grid.spacing[1]),
            spacing(grid.spacing[2]),
        ));
        xml.push_str(&format!("    <Piece Extent=\"{extent}\">\n"));
        xml.push_str(&format!(
            "      <PointData{}{}{}>\n",
            first_of(VtiKind::Scalar),
            first_of(VtiKind::Vector),
            first_of(VtiKind::Tensor)
        ));
        for (a, off) in arrays.iter().zip(&rel_offsets) {
            xml.push_str(&format!(
                "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" \
                 format=\"appended\" offset=\"{off}\"/>\n",
                xml_escape(&a.name),
                a.kind.components()
            ));
        }
        xml.push_str("      </PointData>\n      <CellData>\n      </CellData>\n    </Piece>\n");
        xml.push_str("  </ImageData>\n  <AppendedData encoding=\"raw\">\n   _");
        let base = xml.len() as u64;
        let temp = TempFile::create(&final_path).map_err(io_err("create", &final_path))?;
        let w = VtiWriter {
            temp,
            shape: grid.shape,
            size_headers: arrays
                .iter()
                .zip(&rel_offsets)
                .map(|(a, &off)| (base + off, n * a.kind.components() as u64 * 8))
                .collect(),
            footer_at: base + rel,
            state: Mutex::new(State {
                arrays: arrays
                    .iter()
                    .zip(&rel_offsets)
                    .map(|(a, &off)| ArrayState {
                        name: a.name.clone(),
                        comps: a.kind.components(),
                        data_offset: base + off + 8,
                        slabs: Vec::new(),
                        written: Vec::new(),
                    })
                    .collect(),
                held_bytes: 0,
                budget: DEFAULT_BUFFER_BYTES,
                spool: None,
            }),
        };
        pwrite(w.file(), xml.as_bytes(), 0).map_err(io_err("write", w.temp.path()))?;
        Ok(w)
    }

    /// Set the memory budget for slabs held before they go to the spool (bytes; default
    /// [`DEFAULT_BUFFER_BYTES`]).
    pub fn set_buffer_bytes(&self, bytes: usize) {
        self.lock().budget = bytes;
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn file(&self) -> &File {
        self.temp.file()
    }

    /// Path of the temporary file being written.
    pub fn temp_path(&self) -> &Path {
        self.temp.path()
    }

    /// Hand in x-planes `i0..i0 + planes` of array `array` (index into the `arrays` given
    /// to [`create`](Self::create)); `data` is in grid order (x slowest, z fastest), each
    /// node's components consecutive. The data are copied (held, or appended to the spool)
    /// and written by [`stage`](Self::stage). Writing a plane twice is allowed, but which
    /// copy ends up in the file is unspecified.
    pub fn write_slab(&self, array: usize, i0: usize, data: &[f64]) -> Result<()> {
        let [nx, ny, nz] = self.shape;
        let mut st = self.lock();
        let count = st.arrays.len();
        let a = st.arrays.get(array).ok_or(VtkError::UnknownArray {
            index: array,
            count,
        })?;
        let plane = ny * nz * a.comps;
        if !data.len().is_multiple_of(plane) {
            return Err(VtkError::RaggedSlab {
                name: a.name.clone(),
                len: data.len(),
                plane,
            });
        }
        let planes = data.len() / plane;
        if i0 + planes > nx {
            return Err(VtkError::SlabOutOfRange {
                name: a.name.clone(),
                i0,
                i1: i0 + planes,
                nx,
            });
        }
        if planes == 0 {
            return Ok(());
        }
        let bytes = data.len() * 8;
        if st.held_bytes > 0 && st.held_bytes + bytes > st.budget {
            self.spool_held(&mut st)?;
        }
        st.arrays[array].slabs.push(Slab {
            i0,
            planes,
            data: SlabData::Memory(data.to_vec()),
        });
        st.arrays[array].written.push((i0, i0 + planes));
        st.held_bytes += bytes;
        if st.held_bytes >= st.budget {
            self.spool_held(&mut st)?;
        }
        Ok(())
    }

    /// Appends every slab held in memory to the spool (created on first use).
    fn spool_held(&self, st: &mut State) -> Result<()> {
        if st.spool.is_none() {
            let t = TempFile::create(self.temp.target())
                .map_err(io_err("create", self.temp.target()))?;
            st.spool = Some((t, 0));
        }
        let (spool, len) = st.spool.as_mut().expect("spool created above");
        let mut buf = Vec::new();
        for a in &mut st.arrays {
            for slab in &mut a.slabs {
                if let SlabData::Memory(v) = &slab.data {
                    buf.clear();
                    buf.extend(v.iter().flat_map(|x| x.to_le_bytes()));
                    pwrite(spool.file(), &buf, *len).map_err(io_err("write", spool.path()))?;
                    slab.data = SlabData::Spool(*len);
                    *len += buf.len() as u64;
                }
            }
        }
        st.held_bytes = 0;
        Ok(())
    }

    /// Writes array `a`'s values x-fastest into the data block, front to back, one block
    /// of z-planes at a time gathered from the held and spooled slabs.
    fn write_array(&self, a: &ArrayState, spool: Option<&TempFile>) -> Result<()> {
        let [nx, ny, nz] = self.shape;
        let c = a.comps;
        let kb = (BLOCK_BYTES / (nx * ny * c * 8).max(1)).clamp(1, nz);
        let tmp = self.temp.path();
        let mut out = vec![0.0f64; nx * ny * kb * c];
        let mut raw = vec![0u8; kb * c * 8];
        let mut scratch = vec![0.0f64; kb * c];
        let mut bytes = Vec::with_capacity(out.len() * 8);
        for k0 in (0..nz).step_by(kb) {
            let n = (k0 + kb).min(nz) - k0;
            for slab in &a.slabs {
                for di in 0..slab.planes {
                    let i = slab.i0 + di;
                    for j in 0..ny {
                        // The run of z values k0..k0 + n at (i, j): contiguous in a slab.
                        let base = ((di * ny + j) * nz + k0) * c;
                        let vals: &[f64] = match &slab.data {
                            SlabData::Memory(v) => &v[base..base + n * c],
                            SlabData::Spool(off) => {
                                let t = spool.expect("a spooled slab has a spool");
                                let r = &mut raw[..n * c * 8];
                                read_at(t.file(), r, off + base as u64 * 8)
                                    .map_err(io_err("read", t.path()))?;
                                for (x, b) in scratch.iter_mut().zip(r.chunks_exact(8)) {
                                    *x = f64::from_le_bytes(b.try_into().expect("8 bytes"));
                                }
                                &scratch[..n * c]
                            }
                        };
                        for kk in 0..n {
                            let dst = ((kk * ny + j) * nx + i) * c;
                            out[dst..dst + c].copy_from_slice(&vals[kk * c..kk * c + c]);
                        }
                    }
                }
            }
            bytes.clear();
            bytes.extend(out[..nx * ny * n * c].iter().flat_map(|x| x.to_le_bytes()));
            let at = a.data_offset + ((k0 * ny * nx * c) as u64) * 8;
            pwrite(self.file(), &bytes, at).map_err(io_err("write", tmp))?;
        }
        Ok(())
    }

    /// Flush buffered slabs, check that every x-plane of every array was written, write
    /// the size headers and closing tags and fsync: the complete file, ready to be
    /// committed with the run's other outputs
    /// ([`commit_all`](crate::io::formats::atomic::commit_all)). On error the temporary is removed.
    pub fn stage(self) -> Result<Staged> {
        {
            let mut st = self.lock();
            let nx = self.shape[0];
            for a in &mut st.arrays {
                a.written.sort_unstable();
                let mut covered = 0;
                for &(s, e) in &a.written {
                    if s > covered {
                        break;
                    }
                    covered = covered.max(e);
                }
                if covered < nx {
                    let next = a
                        .written
                        .iter()
                        .map(|&(s, _)| s)
                        .find(|&s| s > covered)
                        .unwrap_or(nx);
                    return Err(VtkError::Incomplete {
                        name: a.name.clone(),
                        i0: covered,
                        i1: next,
                    });
                }
            }
            let spool = st.spool.as_ref().map(|(t, _)| t);
            for a in &st.arrays {
                self.write_array(a, spool)?;
            }
            // The spool is removed with the state when the writer is dropped.
        }
        let tmp = self.temp.path().to_path_buf();
        for &(off, nbytes) in &self.size_headers {
            pwrite(self.file(), &nbytes.to_le_bytes(), off).map_err(io_err("write", &tmp))?;
        }
        pwrite(self.file(), FOOTER, self.footer_at).map_err(io_err("write", &tmp))?;
        self.temp.stage().map_err(io_err("fsync", &tmp))
    }

    /// [`stage`](Self::stage) and rename into place (an output written alone).
    pub fn finish(self) -> Result<()> {
        Ok(self.stage()?.commit()?)
    }
}

/// Closing tags after the appended data.
const FOOTER: &[u8] = b"\n  </AppendedData>\n</VTKFile>\n";
