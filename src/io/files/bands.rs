//! The Monte-Carlo percentile bands file of `fluxmap simulate --monte-carlo N` (schema:
//! `docs/monte-carlo-bands.md`), its writers and readers:
//! - CSV: `t_s`, then per band one column per percentile, `<band>_p<p>`
//!   (`position_error_m_p5`, …), one row per control instant, numbers in `{:e}` form (the
//!   shortest text that reads back to the same `f64`);
//! - HDF5: `/t` [n] (`units = "s"`) and `/bands/<name>` [n_percentiles, n] with a
//!   `percentiles` attribute; root attributes `scenario_toml`, `seed`, `cases`, `failed`,
//!   `fluxmap_version`.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::blimp::sim::monte_carlo::{
    DISTURBANCE_TORQUE, MAX_COMMAND, MonteCarloReport, POSITION_ERROR,
};
use crate::io::formats::h5read::{H5ReadError, check_shape, read_attr, read_dataset_f64};
use crate::io::formats::h5write::{
    AttrValue, FLUXMAP_VERSION, H5Dtype, H5Plan, H5WriteError, H5Writer,
};

/// The band datasets of an HDF5 bands file, in file order.
pub const BAND_NAMES: [&str; 3] = [POSITION_ERROR, MAX_COMMAND, DISTURBANCE_TORQUE];

/// Column name of band `name` at percentile `p`.
fn column(name: &str, p: f64) -> String {
    format!("{name}_p{p}")
}

/// Writes the bands of `r` as CSV (see the module docs).
pub fn write_bands_csv(w: &mut impl Write, r: &MonteCarloReport) -> io::Result<()> {
    let mut cols = vec!["t_s".to_string()];
    for b in &r.bands {
        cols.extend(r.percentiles.iter().map(|&p| column(b.name, p)));
    }
    writeln!(w, "{}", cols.join(","))?;
    for (k, t) in r.t.iter().enumerate() {
        let mut row = vec![format!("{t:e}")];
        for b in &r.bands {
            row.extend(b.values.iter().map(|v| format!("{:e}", v[k])));
        }
        writeln!(w, "{}", row.join(","))?;
    }
    Ok(())
}

/// Writes the bands of `r` to a temporary file beside `path` and returns the writer:
/// [`H5Writer::finish`] renames it onto `path` (drop it to discard the file).
/// `scenario_toml` is the scenario file's text.
pub fn write_bands_h5(
    path: &Path,
    r: &MonteCarloReport,
    scenario_toml: String,
) -> Result<H5Writer, H5WriteError> {
    let mut plan = H5Plan::new();
    let t = plan.add_dataset("/t", &[r.t.len()], H5Dtype::F64)?;
    plan.set_dataset_attr(t, "units", AttrValue::Str("s".into()))?;
    plan.add_group("/bands")?;
    let mut ids = Vec::new();
    for b in &r.bands {
        let id = plan.add_dataset(
            &format!("/bands/{}", b.name),
            &[r.percentiles.len(), r.t.len()],
            H5Dtype::F64,
        )?;
        plan.set_dataset_attr(
            id,
            "percentiles",
            AttrValue::F64Array(r.percentiles.clone()),
        )?;
        ids.push(id);
    }
    for (name, value) in [
        ("scenario_toml", AttrValue::Str(scenario_toml)),
        ("fluxmap_version", AttrValue::Str(FLUXMAP_VERSION.into())),
        ("seed", AttrValue::I64(r.seed as i64)),
        ("cases", AttrValue::I64(r.cases as i64)),
        ("failed", AttrValue::I64(r.failures.len() as i64)),
    ] {
        plan.set_attr("/", name, value)?;
    }
    let w = H5Writer::create(path, &plan)?;
    w.write_all(t, &r.t)?;
    for (b, id) in r.bands.iter().zip(ids) {
        let flat: Vec<f64> = b.values.iter().flatten().copied().collect();
        w.write_all(id, &flat)?;
    }
    Ok(w)
}

/// One band read back: `values[j][k]` is percentile j at instant k.
#[derive(Debug, Clone, PartialEq)]
pub struct BandSeries {
    /// Band name (with unit).
    pub name: String,
    /// Per percentile, one value per control instant.
    pub values: Vec<Vec<f64>>,
}

/// The bands of a bands file (either format).
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    /// Control instants (s).
    pub t_s: Vec<f64>,
    /// The percentiles, shared by every band.
    pub percentiles: Vec<f64>,
    /// The bands in file order.
    pub bands: Vec<BandSeries>,
}

/// An HDF5 bands file: the bands and the study's root attributes.
#[derive(Debug, Clone, PartialEq)]
pub struct BandsH5 {
    /// The bands.
    pub bands: Bands,
    /// The scenario file's text.
    pub scenario_toml: String,
    /// Seed of the case streams.
    pub seed: i64,
    /// Cases run.
    pub cases: i64,
    /// Cases that failed.
    pub failed: i64,
}

/// A bands file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum BandsReadError {
    /// Reading the file failed.
    #[error("{path:?}: {source}")]
    Io {
        /// File path.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The CSV text does not follow the layout.
    #[error("{path:?}: line {line}: {reason}")]
    Csv {
        /// File path.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The HDF5 file does not follow the layout.
    #[error(transparent)]
    H5(#[from] H5ReadError),
}

/// Splits `<band>_p<p>` into the band name and p.
fn parse_column(col: &str) -> Option<(&str, f64)> {
    let (name, p) = col.rsplit_once("_p")?;
    Some((name, p.parse().ok()?))
}

/// Reads a CSV bands file.
pub fn read_bands_csv(path: &Path) -> Result<Bands, BandsReadError> {
    let text = std::fs::read_to_string(path).map_err(|source| BandsReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let bad = |line: usize, reason: String| BandsReadError::Csv {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    if header[0] != "t_s" {
        return Err(bad(
            1,
            format!("first column is {:?}, expected \"t_s\"", header[0]),
        ));
    }
    let mut bands: Vec<BandSeries> = Vec::new();
    let mut percentiles: Vec<f64> = Vec::new();
    for col in &header[1..] {
        let (name, p) = parse_column(col)
            .ok_or_else(|| bad(1, format!("column {col:?} is not <band>_p<p>")))?;
        if bands.last().is_none_or(|b| b.name != name) {
            bands.push(BandSeries {
                name: name.to_string(),
                values: Vec::new(),
            });
        }
        let first = bands.len() == 1;
        let band = bands.last_mut().expect("pushed above");
        let j = band.values.len();
        match (first, percentiles.get(j)) {
            (true, None) => percentiles.push(p),
            (_, Some(&q)) if q == p => {}
            _ => {
                return Err(bad(
                    1,
                    format!("column {col:?}: the bands' percentiles differ"),
                ));
            }
        }
        band.values.push(Vec::new());
    }
    if bands.iter().any(|b| b.values.len() != percentiles.len()) {
        return Err(bad(1, "the bands' percentiles differ".into()));
    }
    let mut t_s = Vec::new();
    for (i, l) in lines.enumerate() {
        let row: Vec<f64> = l
            .split(',')
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|e| bad(i + 2, format!("{e}")))?;
        if row.len() != header.len() {
            return Err(bad(
                i + 2,
                format!("{} values, expected {}", row.len(), header.len()),
            ));
        }
        t_s.push(row[0]);
        let mut values = row[1..].iter();
        for b in &mut bands {
            for v in &mut b.values {
                v.push(*values.next().expect("row length checked"));
            }
        }
    }
    Ok(Bands {
        t_s,
        percentiles,
        bands,
    })
}

fn i64_attr(path: &Path, name: &str) -> Result<i64, H5ReadError> {
    match read_attr(path, "/", name)? {
        AttrValue::I64(v) => Ok(v),
        _ => Err(H5ReadError::AttributeType {
            path: path.to_path_buf(),
            object: "/".into(),
            name: name.into(),
            expected: "i64",
        }),
    }
}

/// Reads an HDF5 bands file (the bands [`BAND_NAMES`]).
pub fn read_bands_h5(path: &Path) -> Result<BandsH5, BandsReadError> {
    let (_, t_s) = read_dataset_f64(path, "/t")?;
    let mut percentiles = Vec::new();
    let mut bands = Vec::new();
    for name in BAND_NAMES {
        let ds = format!("/bands/{name}");
        let p = match read_attr(path, &ds, "percentiles")? {
            AttrValue::F64Array(p) => p,
            _ => {
                return Err(H5ReadError::AttributeType {
                    path: path.to_path_buf(),
                    object: ds,
                    name: "percentiles".into(),
                    expected: "f64 array",
                }
                .into());
            }
        };
        let (shape, flat) = read_dataset_f64(path, &ds)?;
        check_shape(path, &ds, shape, vec![p.len(), t_s.len()])?;
        let values = if t_s.is_empty() {
            vec![Vec::new(); p.len()]
        } else {
            flat.chunks(t_s.len()).map(<[f64]>::to_vec).collect()
        };
        bands.push(BandSeries {
            name: name.to_string(),
            values,
        });
        percentiles = p;
    }
    let scenario_toml = match read_attr(path, "/", "scenario_toml")? {
        AttrValue::Str(s) | AttrValue::FixedStr(s) => s,
        _ => {
            return Err(H5ReadError::AttributeType {
                path: path.to_path_buf(),
                object: "/".into(),
                name: "scenario_toml".into(),
                expected: "string",
            }
            .into());
        }
    };
    Ok(BandsH5 {
        bands: Bands {
            t_s,
            percentiles,
            bands,
        },
        scenario_toml,
        seed: i64_attr(path, "seed")?,
        cases: i64_attr(path, "cases")?,
        failed: i64_attr(path, "failed")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blimp::sim::monte_carlo::{Band, Failure};

    fn report() -> MonteCarloReport {
        let t = vec![0.0, 0.1, 0.2];
        let band = |name, s: f64| Band {
            name,
            values: vec![
                vec![s, 2.0 * s, 1.0 / 3.0],
                vec![s + 1e-17, 5e-300, -0.0],
                vec![7.5, f64::MAX, 1e-7],
            ],
        };
        MonteCarloReport {
            seed: 2026,
            cases: 4,
            percentiles: vec![5.0, 12.5, 95.0],
            t,
            bands: BAND_NAMES
                .iter()
                .enumerate()
                .map(|(i, n)| band(n, 0.1 * (i as f64 + 1.0)))
                .collect(),
            runs: Vec::new(),
            summary_distributions: Vec::new(),
            failures: vec![Failure {
                index: 3,
                t_s: Some(1.5),
                message: "tumbled".into(),
            }],
        }
    }

    fn expected(r: &MonteCarloReport) -> Bands {
        Bands {
            t_s: r.t.clone(),
            percentiles: r.percentiles.clone(),
            bands: r
                .bands
                .iter()
                .map(|b| BandSeries {
                    name: b.name.to_string(),
                    values: b.values.clone(),
                })
                .collect(),
        }
    }

    #[test]
    fn csv_and_hdf5_read_back_what_was_written() {
        let dir = tempfile::tempdir().unwrap();
        let r = report();
        let csv = dir.path().join("bands.csv");
        let mut f = std::fs::File::create(&csv).unwrap();
        write_bands_csv(&mut f, &r).unwrap();
        drop(f);
        let back = read_bands_csv(&csv).unwrap();
        assert_eq!(back, expected(&r));
        assert!(back.bands[2].values[1][2].is_sign_negative(), "-0 kept");

        let h5 = dir.path().join("bands.h5");
        write_bands_h5(&h5, &r, "vehicle = \"v.toml\"\n".into())
            .unwrap()
            .finish()
            .unwrap();
        let back = read_bands_h5(&h5).unwrap();
        assert_eq!(back.bands, expected(&r));
        assert_eq!(back.scenario_toml, "vehicle = \"v.toml\"\n");
        assert_eq!((back.seed, back.cases, back.failed), (2026, 4, 1));
    }

    #[test]
    fn a_csv_off_the_layout_names_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("bands.csv");
        for (text, needle) in [
            ("time,a_p5\n", "line 1"),
            ("t_s,a_p5,a_p50,b_p5\n", "percentiles differ"),
            ("t_s,a_p5\n0e0,1e0\n1e0\n", "line 3"),
            ("t_s,a5\n", "not <band>_p<p>"),
        ] {
            std::fs::write(&csv, text).unwrap();
            let e = read_bands_csv(&csv).unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }
}
