//! B–H tables (CSV, `H, B` rows in A/m and T; schema in `docs/bh-curve.md`): read whole, at
//! most [`MAX_TEXT_INPUT_BYTES`] and [`MAX_BH_ROWS`](crate::fem::bh::MAX_BH_ROWS) rows, into a
//! validated [`BhCurve`].

use std::path::Path;

use crate::fem::bh::BhCurve;
use crate::fem::error::BhError;
use crate::io::formats::text_input::{MAX_TEXT_INPUT_BYTES, read_text_input};

/// Why a B–H table could not be read.
#[derive(Debug, thiserror::Error)]
pub enum BhTableError {
    /// The file could not be read (missing, unreadable, too large, not UTF-8).
    #[error("cannot read {path}: {source}")]
    Read {
        /// The table's path.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file's content is not a valid table.
    #[error("{path}: {source}")]
    Table {
        /// The table's path.
        path: String,
        /// What is wrong, with the line.
        source: BhError,
    },
}

/// Reads and validates the B–H table at `path`.
pub fn read_bh_table(path: &Path) -> Result<BhCurve, BhTableError> {
    let shown = || path.display().to_string();
    let text =
        read_text_input(path, MAX_TEXT_INPUT_BYTES).map_err(|source| BhTableError::Read {
            path: shown(),
            source,
        })?;
    BhCurve::from_csv_str(&text).map_err(|source| BhTableError::Table {
        path: shown(),
        source,
    })
}
