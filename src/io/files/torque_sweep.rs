//! Torque sweeps (SPEC §4.3, §6) on disk: reading a CSV or HDF5 sweep into [`SweepRow`]s,
//! and writing the FEM sweep of `torque-sweep` in both formats (schema:
//! `docs/torque-sweep.md`).
//!
//! Columns (CSV header names, or HDF5 root dataset names), units in the names:
//!
//! | column | meaning | |
//! | --- | --- | --- |
//! | `theta_deg` | motor angle θ from +y towards +x (SPEC §4.2) | required |
//! | `torque_Nm` or `tau_total_Nm` | total torque τ_z | required, one of the two |
//! | `B_T` | uniform field along +y | optional (else `--field`) |
//! | `r_m_mm`, `l_m_mm` | rotor magnet radius and length | optional, together |
//! | `tau_magnet_Nm`, `tau_cover_Nm` | torque on the magnet, on the cover | optional |
//! | `tau_total_mxb_Nm`, `newton_iterations` | `torque-sweep`'s M × B check, solver count | ignored |
//!
//! A measured bench sweep is `theta_deg,torque_Nm[,B_T]`; the FEM sweep (`torque-sweep`,
//! [`WRITTEN_COLUMNS`]) is `B_T,r_m_mm,l_m_mm,theta_deg,tau_magnet_Nm,tau_cover_Nm,
//! tau_total_Nm,tau_total_mxb_Nm,newton_iterations`, as CSV ([`write_sweep_csv`]) or as an
//! HDF5 file of 1-D datasets of those names (one row per solve, same length) with a root
//! attribute `source_toml` ([`write_sweep_h5`]). Unknown columns are an error naming them.
//!
//! CSV: comma separated, first non-blank line not starting with `#` is the header, `#`
//! lines are comments, an empty cell is a missing value. HDF5 is recognised by its
//! signature, whatever the file name.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::io::formats::atomic::{AtomicFile, Staged};
use crate::io::formats::h5read::{H5ReadError, read_dataset_f64};
use crate::io::formats::h5write::{AttrValue, H5Dtype, H5Plan, H5WriteError, H5Writer};
use crate::magnet::TorquePoint;
use crate::magnet::sweep::{RowUnit, SweepError, SweepOptions, SweepRow, TorqueSweep};

/// Every column a sweep may have.
pub const SWEEP_COLUMNS: [&str; 8] = [
    "theta_deg",
    "torque_Nm",
    "tau_total_Nm",
    "B_T",
    "r_m_mm",
    "l_m_mm",
    "tau_magnet_Nm",
    "tau_cover_Nm",
];

/// Columns `torque-sweep` writes for inspection; accepted and not used by the fits.
pub const IGNORED_COLUMNS: [&str; 2] = ["tau_total_mxb_Nm", "newton_iterations"];

/// The HDF5 file signature (format specification §2.2).
const HDF5_SIGNATURE: &[u8; 8] = b"\x89HDF\r\n\x1a\n";

/// A sweep file that cannot be read; each names the file and, for CSV, the line.
#[derive(Debug, thiserror::Error)]
pub enum SweepIoError {
    /// The file cannot be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// File name.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Columns (or HDF5 objects) this format does not have.
    #[error(
        "{origin}: unknown column(s) {names:?}; a sweep has theta_deg, torque_Nm or tau_total_Nm, and optionally B_T, r_m_mm, l_m_mm, tau_magnet_Nm, tau_cover_Nm"
    )]
    UnknownColumns {
        /// File name.
        origin: String,
        /// The unknown names.
        names: Vec<String>,
    },
    /// A required column is missing, or columns contradict each other.
    #[error("{origin}: {message}")]
    Columns {
        /// File name.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// A malformed CSV line.
    #[error("{origin}:{line}: {message}")]
    Csv {
        /// File name.
        origin: String,
        /// 1-based line.
        line: usize,
        /// What is wrong, naming the column.
        message: String,
    },
    /// An HDF5 dataset cannot be read.
    #[error(transparent)]
    H5(#[from] H5ReadError),
    /// The HDF5 root group cannot be listed.
    #[error("{origin}: cannot list the HDF5 root group: {source}")]
    H5List {
        /// File name.
        origin: String,
        /// Reader error.
        source: hdf5_pure::Error,
    },
    /// An HDF5 column is not 1-D or has another length than the first one.
    #[error("{origin}: dataset `{dataset}` has shape {shape:?}, expected [{expected}]")]
    H5Shape {
        /// File name.
        origin: String,
        /// Dataset name.
        dataset: String,
        /// Its shape.
        shape: Vec<usize>,
        /// The common length of the columns.
        expected: usize,
    },
    /// The rows were read but do not make a sweep.
    #[error(transparent)]
    Sweep(#[from] SweepError),
}

/// The rows of a sweep file, before validation.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepFile {
    /// File name, for messages.
    pub origin: String,
    /// Whether [`SweepRow::line`] is a text line or a dataset row.
    pub unit: RowUnit,
    /// The rows in file order.
    pub rows: Vec<SweepRow>,
}

impl SweepFile {
    /// Validate the rows into a [`TorqueSweep`].
    pub fn validate(&self, options: &SweepOptions) -> Result<TorqueSweep, SweepError> {
        TorqueSweep::from_rows(&self.origin, self.unit, &self.rows, options)
    }
}

/// Where each known column is, by index into the file's columns.
struct ColumnMap {
    theta: usize,
    total: usize,
    field: Option<usize>,
    r_m: Option<usize>,
    l_m: Option<usize>,
    magnet: Option<usize>,
    cover: Option<usize>,
}

impl ColumnMap {
    fn new(names: &[String], origin: &str) -> Result<ColumnMap, SweepIoError> {
        let unknown: Vec<String> = names
            .iter()
            .filter(|n| {
                !SWEEP_COLUMNS.contains(&n.as_str()) && !IGNORED_COLUMNS.contains(&n.as_str())
            })
            .cloned()
            .collect();
        if !unknown.is_empty() {
            return Err(SweepIoError::UnknownColumns {
                origin: origin.into(),
                names: unknown,
            });
        }
        let columns_err = |message: String| SweepIoError::Columns {
            origin: origin.into(),
            message,
        };
        for (i, n) in names.iter().enumerate() {
            if names[..i].contains(n) {
                return Err(columns_err(format!("column `{n}` appears twice")));
            }
        }
        let find = |name: &str| names.iter().position(|n| n == name);
        let theta = find("theta_deg")
            .ok_or_else(|| columns_err("missing required column `theta_deg`".into()))?;
        let total = match (find("torque_Nm"), find("tau_total_Nm")) {
            (Some(i), None) | (None, Some(i)) => i,
            (Some(_), Some(_)) => {
                return Err(columns_err(
                    "both `torque_Nm` and `tau_total_Nm` given; they are the same quantity".into(),
                ));
            }
            (None, None) => {
                return Err(columns_err(
                    "missing required column `torque_Nm` (or `tau_total_Nm`)".into(),
                ));
            }
        };
        let (r_m, l_m) = (find("r_m_mm"), find("l_m_mm"));
        if r_m.is_some() != l_m.is_some() {
            let missing = if r_m.is_none() { "r_m_mm" } else { "l_m_mm" };
            return Err(columns_err(format!(
                "missing column `{missing}`: `r_m_mm` and `l_m_mm` come together"
            )));
        }
        Ok(ColumnMap {
            theta,
            total,
            field: find("B_T"),
            r_m,
            l_m,
            magnet: find("tau_magnet_Nm"),
            cover: find("tau_cover_Nm"),
        })
    }

    /// A row from one value per file column (`None` = empty cell); the required columns
    /// must have a value, `missing` reports the one that has not.
    fn row<E>(
        &self,
        line: usize,
        values: &[Option<f64>],
        missing: impl Fn(usize) -> E,
    ) -> Result<SweepRow, E> {
        let get = |c: Option<usize>| c.and_then(|c| values[c]);
        Ok(SweepRow {
            line,
            theta_deg: values[self.theta].ok_or_else(|| missing(self.theta))?,
            tau_total_n_m: values[self.total].ok_or_else(|| missing(self.total))?,
            tau_magnet_n_m: get(self.magnet),
            tau_cover_n_m: get(self.cover),
            field_t: get(self.field),
            r_m_mm: get(self.r_m),
            l_m_mm: get(self.l_m),
        })
    }
}

/// Parse CSV sweep text; `origin` names the file in messages.
pub fn parse_sweep_csv(text: &str, origin: &str) -> Result<SweepFile, SweepIoError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let csv_err = |line: usize, message: String| SweepIoError::Csv {
        origin: origin.into(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines.next().ok_or_else(|| SweepIoError::Columns {
        origin: origin.into(),
        message: "empty file: expected a header such as theta_deg,torque_Nm,B_T".into(),
    })?;
    let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    // Checked here as well as in ColumnMap::new, so that a CSV's message names the line.
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(csv_err(
                header_line,
                format!("column `{n}` appears twice in the header"),
            ));
        }
    }
    let map = ColumnMap::new(&names, origin)?;
    let mut rows = Vec::new();
    for (line, l) in lines {
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(csv_err(
                line,
                format!(
                    "row has {} cells, the header has {} columns",
                    cells.len(),
                    names.len()
                ),
            ));
        }
        let values = cells
            .iter()
            .zip(&names)
            .map(|(&cell, name)| {
                if cell.is_empty() {
                    return Ok(None);
                }
                cell.parse::<f64>().map(Some).map_err(|_| {
                    csv_err(line, format!("`{cell}` in column `{name}` is not a number"))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(map.row(line, &values, |c| {
            csv_err(line, format!("missing value in column `{}`", names[c]))
        })?);
    }
    Ok(SweepFile {
        origin: origin.into(),
        unit: RowUnit::Line,
        rows,
    })
}

/// Read an HDF5 sweep: 1-D root datasets named like the CSV columns.
pub fn read_sweep_h5(path: &Path) -> Result<SweepFile, SweepIoError> {
    let origin = path.display().to_string();
    let list_err = |source| SweepIoError::H5List {
        origin: origin.clone(),
        source,
    };
    let file = hdf5_pure::File::open_streaming(path).map_err(|source| H5ReadError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    let root = file.root();
    let mut names = root.datasets().map_err(list_err)?;
    let groups = root.groups().map_err(list_err)?;
    if !groups.is_empty() {
        return Err(SweepIoError::UnknownColumns {
            origin,
            names: groups
                .into_iter()
                .map(|g| format!("{g}/ (group)"))
                .collect(),
        });
    }
    names.sort_by_key(|n| SWEEP_COLUMNS.iter().position(|c| c == n));
    let map = ColumnMap::new(&names, &origin)?;
    let mut columns = Vec::with_capacity(names.len());
    for name in &names {
        let (shape, values) = read_dataset_f64(path, &format!("/{name}"))?;
        let expected = columns.first().map_or(values.len(), |c: &Vec<f64>| c.len());
        if shape.len() != 1 || values.len() != expected {
            return Err(SweepIoError::H5Shape {
                origin,
                dataset: name.clone(),
                shape,
                expected,
            });
        }
        columns.push(values);
    }
    let n = columns.first().map_or(0, Vec::len);
    let rows = (0..n)
        .map(|i| {
            let values: Vec<Option<f64>> = columns.iter().map(|c| Some(c[i])).collect();
            map.row(i, &values, |_| {
                unreachable!("every HDF5 row has every column")
            })
        })
        .collect::<Result<Vec<_>, SweepIoError>>()?;
    Ok(SweepFile {
        origin,
        unit: RowUnit::Row,
        rows,
    })
}

/// Read a sweep file, HDF5 or CSV by its content.
pub fn read_sweep_file(path: &Path) -> Result<SweepFile, SweepIoError> {
    let io_err = |source| SweepIoError::Io {
        path: path.display().to_string(),
        source,
    };
    let bytes = std::fs::read(path).map_err(io_err)?;
    if bytes.starts_with(HDF5_SIGNATURE) {
        return read_sweep_h5(path);
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        io_err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("neither HDF5 nor UTF-8 text ({e})"),
        ))
    })?;
    parse_sweep_csv(&text, &path.display().to_string())
}

/// Read and validate a sweep file.
pub fn load_sweep(path: &Path, options: &SweepOptions) -> Result<TorqueSweep, SweepIoError> {
    Ok(read_sweep_file(path)?.validate(options)?)
}

// Writing

/// The columns `torque-sweep` writes, in order: the FEM columns of [`SWEEP_COLUMNS`], then
/// the [`IGNORED_COLUMNS`] (the M × B check and the Newton iteration count, 0 for a
/// superposed point).
pub const WRITTEN_COLUMNS: [&str; 9] = [
    "B_T",
    "r_m_mm",
    "l_m_mm",
    "theta_deg",
    "tau_magnet_Nm",
    "tau_cover_Nm",
    "tau_total_Nm",
    "tau_total_mxb_Nm",
    "newton_iterations",
];

/// One written row, in [`WRITTEN_COLUMNS`] order.
pub type WrittenRow = [f64; WRITTEN_COLUMNS.len()];

/// The written row of point `p` of the geometry (`r_m_mm`, `l_m_mm`).
pub fn written_row(r_m_mm: f64, l_m_mm: f64, p: &TorquePoint) -> WrittenRow {
    [
        p.field_t,
        r_m_mm,
        l_m_mm,
        p.theta_deg,
        p.tau_magnet,
        p.tau_cover,
        p.tau_total,
        p.tau_total_mxb,
        p.newton_iterations as f64,
    ]
}

/// Disk estimate of an HDF5 sweep of `rows` rows (bytes, saturating).
pub fn sweep_h5_bytes(rows: u64) -> u64 {
    rows.saturating_mul(8 * WRITTEN_COLUMNS.len() as u64)
        .saturating_add(1 << 16)
}

/// Disk estimate of a CSV sweep of `rows` rows (bytes, saturating).
pub fn sweep_csv_bytes(rows: u64) -> u64 {
    rows.saturating_mul(24 * WRITTEN_COLUMNS.len() as u64)
}

/// A sweep file that cannot be written; nothing appears under its name.
#[derive(Debug, thiserror::Error)]
pub enum SweepWriteError {
    /// The HDF5 file.
    #[error("writing {}: {source}", path.display())]
    H5 {
        /// The output.
        path: PathBuf,
        /// Writer error.
        source: H5WriteError,
    },
    /// The CSV file.
    #[error("writing {}: {source}", path.display())]
    Io {
        /// The output.
        path: PathBuf,
        /// I/O error.
        source: std::io::Error,
    },
}

/// The HDF5 sweep of `rows` with the motor file's text `source_toml` as root attribute,
/// complete and ready for [`commit_all`](crate::io::formats::atomic::commit_all).
pub fn write_sweep_h5(
    path: &Path,
    source_toml: &str,
    rows: &[WrittenRow],
) -> Result<Staged, SweepWriteError> {
    let write = || -> Result<Staged, H5WriteError> {
        let mut plan = H5Plan::new();
        let ids = WRITTEN_COLUMNS
            .iter()
            .map(|n| plan.add_dataset(&format!("/{n}"), &[rows.len()], H5Dtype::F64))
            .collect::<Result<Vec<_>, _>>()?;
        plan.set_attr("/", "source_toml", AttrValue::Str(source_toml.into()))?;
        let w = H5Writer::create(path, &plan)?;
        for (c, id) in ids.iter().enumerate() {
            let column: Vec<f64> = rows.iter().map(|r| r[c]).collect();
            w.write_all(*id, &column)?;
        }
        w.stage()
    };
    write().map_err(|source| SweepWriteError::H5 {
        path: path.to_path_buf(),
        source,
    })
}

/// The CSV sweep of `rows` (header, then numbers in shortest round-trip form), complete and
/// ready for [`commit_all`](crate::io::formats::atomic::commit_all).
pub fn write_sweep_csv(path: &Path, rows: &[WrittenRow]) -> Result<Staged, SweepWriteError> {
    let write = || -> std::io::Result<Staged> {
        let mut f = AtomicFile::create(path)?;
        writeln!(f, "{}", WRITTEN_COLUMNS.join(","))?;
        for r in rows {
            let cells: Vec<String> = r.iter().map(|v| v.to_string()).collect();
            writeln!(f, "{}", cells.join(","))?;
        }
        f.stage()
    };
    write().map_err(|source| SweepWriteError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bench_and_fem_headers_map_to_rows() {
        let f = parse_sweep_csv(
            "# bench run 3\ntheta_deg,torque_Nm,B_T\n0,-0.5,0.3\n\n10, -0.4 ,0.3\n",
            "b.csv",
        )
        .unwrap();
        assert_eq!(f.rows.len(), 2);
        assert_eq!(f.rows[1].line, 5);
        assert_eq!(f.rows[1].tau_total_n_m, -0.4);
        assert_eq!(f.rows[1].field_t, Some(0.3));
        let f = parse_sweep_csv(
            "B_T,r_m_mm,l_m_mm,theta_deg,tau_magnet_Nm,tau_cover_Nm,tau_total_Nm\n0.3,5,10,20,1,2,3\n",
            "f.csv",
        )
        .unwrap();
        let r = f.rows[0];
        assert_eq!(
            (
                r.theta_deg,
                r.tau_magnet_n_m,
                r.tau_cover_n_m,
                r.tau_total_n_m
            ),
            (20.0, Some(1.0), Some(2.0), 3.0)
        );
        assert_eq!((r.r_m_mm, r.l_m_mm), (Some(5.0), Some(10.0)));
    }

    #[test]
    fn written_sweeps_read_back_in_both_formats() {
        let dir = tempfile::tempdir().unwrap();
        let rows: Vec<WrittenRow> = (0..3)
            .map(|i| {
                [
                    0.3,
                    5.0,
                    10.0,
                    45.0 * i as f64,
                    -0.1,
                    0.2,
                    1.0 / 3.0,
                    0.1,
                    2.0,
                ]
            })
            .collect();
        let (h5, csv) = (dir.path().join("s.h5"), dir.path().join("s.csv"));
        let staged = vec![
            write_sweep_h5(&h5, "[motor]\n", &rows).unwrap(),
            write_sweep_csv(&csv, &rows).unwrap(),
        ];
        crate::io::formats::atomic::commit_all(staged).unwrap();
        for path in [&h5, &csv] {
            let f = read_sweep_file(path).unwrap();
            assert_eq!(f.rows.len(), 3);
            let r = f.rows[2];
            assert_eq!(
                (r.field_t, r.r_m_mm, r.l_m_mm, r.theta_deg),
                (Some(0.3), Some(5.0), Some(10.0), 90.0)
            );
            assert_eq!(
                (r.tau_magnet_n_m, r.tau_cover_n_m, r.tau_total_n_m),
                (Some(-0.1), Some(0.2), 1.0 / 3.0)
            );
        }
    }

    #[test]
    fn column_errors_name_the_columns() {
        let e = |t: &str| parse_sweep_csv(t, "s.csv").unwrap_err().to_string();
        let m = e("theta_deg,torque_Nm,temp_C\n0,1,20\n");
        assert!(m.contains("temp_C") && m.contains("unknown"), "{m}");
        let m = e("theta_deg,B_T\n0,1\n");
        assert!(m.contains("missing required column `torque_Nm`"), "{m}");
        let m = e("torque_Nm\n1\n");
        assert!(m.contains("`theta_deg`"), "{m}");
        let m = e("theta_deg,torque_Nm,tau_total_Nm\n0,1,1\n");
        assert!(m.contains("both"), "{m}");
        let m = e("theta_deg,torque_Nm,r_m_mm\n0,1,5\n");
        assert!(m.contains("`l_m_mm`"), "{m}");
        let m = e("theta_deg,torque_Nm,torque_Nm\n0,1,1\n");
        assert!(
            m.contains("s.csv:1") && m.contains("`torque_Nm` appears twice"),
            "{m}"
        );
        let m = e("# c\ntheta_deg,torque_Nm\n0,1\n5\n");
        assert!(
            m.contains("s.csv:4") && m.contains("1 cells") && m.contains("2 columns"),
            "{m}"
        );
        let f = parse_sweep_csv("\u{feff}theta_deg,torque_Nm\n0,1\n", "s.csv").unwrap();
        assert_eq!(f.rows[0].tau_total_n_m, 1.0);
        let m = e("theta_deg,torque_Nm\n0,1\n5,x\n");
        assert!(
            m.contains("s.csv:3") && m.contains("`x`") && m.contains("torque_Nm"),
            "{m}"
        );
        let m = e("theta_deg,torque_Nm\n0,1,2\n");
        assert!(m.contains("s.csv:2") && m.contains("3 cells"), "{m}");
        let m = e("theta_deg,torque_Nm\n,1\n");
        assert!(m.contains("s.csv:2") && m.contains("`theta_deg`"), "{m}");
        let m = e("\n# only a comment\n");
        assert!(m.contains("empty file"), "{m}");
    }
}
