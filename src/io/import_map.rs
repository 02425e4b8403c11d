//! `fluxmap import`: a CST/COMSOL/Opera field table to a SPEC §6 map, with the gradient
//! from the grid ([`crate::field::gradient`], second order).

use std::path::Path;

use crate::field::gradient::{GradientError, grid_jacobian};
use crate::field::grid::{Axis, Grid3, GridError};
use crate::io::fieldmap::{MapError, field_map_plan, standard_attributes, write_grid_axes};
use crate::io::h5write::H5Writer;
use crate::io::table_import::{TableError, parse_field_table};
use crate::io::vtk::VtkWriter;

/// Why an import failed; nothing is written.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The table is malformed.
    #[error(transparent)]
    Table(#[from] TableError),
    /// The table's coordinates do not form a valid grid.
    #[error("{origin}: {source}")]
    Grid {
        /// File name.
        origin: String,
        /// The grid problem.
        source: GridError,
    },
    /// Gradients cannot be formed on this grid.
    #[error("{origin}: {source}")]
    Gradient {
        /// File name.
        origin: String,
        /// The gradient problem.
        source: GradientError,
    },
    /// Writing the map failed.
    #[error(transparent)]
    Map(#[from] MapError),
}

/// Summary of an import.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ImportSummary {
    /// Grid shape `[nx, ny, nz]`.
    pub shape: [usize; 3],
    /// Grid spacing (m) per axis (0 for a single-node axis).
    pub spacing_m: [f64; 3],
    /// Largest |B| (T).
    pub max_bmag_t: f64,
    /// How the gradient was computed.
    pub gradient: &'static str,
}

const GRADIENT_METHOD: &str = "second-order finite differences on the grid (central inside, one-sided 3-point at faces; \
    normal derivatives of a planar table from div B = 0 and curl B = 0)";

/// Parse `text` (table file `origin`, coordinates × `scale` → m) and write the map.
pub fn import_table(text: &str, origin: &str, scale: f64, out: &Path, vtk: Option<&Path>) -> Result<ImportSummary, ImportError> {
    let table = parse_field_table(text, origin, scale)?;
    let grid_err = |source| ImportError::Grid { origin: origin.to_string(), source };
    let ax = |a: (f64, f64, usize)| Axis::new(a.0, a.1, a.2);
    let grid = Grid3::new(
        ax(table.axes[0]).map_err(grid_err)?,
        ax(table.axes[1]).map_err(grid_err)?,
        ax(table.axes[2]).map_err(grid_err)?,
    )
    .map_err(grid_err)?;
    let spacing = [grid.x.spacing(), grid.y.spacing(), grid.z.spacing()];
    let g = grid_jacobian(grid.shape(), spacing, &table.b).map_err(|source| ImportError::Gradient {
        origin: origin.to_string(),
        source,
    })?;

    let mut attrs = standard_attributes("");
    attrs.push(("source_table".into(), origin.into()));
    attrs.push(("gradient_method".into(), GRADIENT_METHOD.into()));
    let mut h5 = H5Writer::create(out, field_map_plan(&grid, &attrs)).map_err(MapError::from)?;
    write_grid_axes(&mut h5, &grid).map_err(MapError::from)?;
    let b: Vec<f64> = table.b.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    let gf: Vec<f64> = g.iter().flat_map(|m| m.transpose().iter().copied().collect::<Vec<_>>()).collect();
    let bm: Vec<f64> = table.b.iter().map(|v| v.norm()).collect();
    h5.write_f64("B", 0, &b).map_err(MapError::from)?;
    h5.write_f64("gradB", 0, &gf).map_err(MapError::from)?;
    h5.write_f64("Bmag", 0, &bm).map_err(MapError::from)?;
    h5.write_u8("on_source", 0, &vec![0u8; bm.len()]).map_err(MapError::from)?;
    if let Some(p) = vtk {
        let mut v = VtkWriter::create(p, &grid, &[("B", 3), ("Bmag", 1), ("gradB", 9)]).map_err(MapError::from)?;
        v.write_points(0, &[&b, &bm, &gf]).map_err(MapError::from)?;
        v.finish().map_err(MapError::from)?;
    }
    h5.finish().map_err(MapError::from)?;
    Ok(ImportSummary {
        shape: grid.shape(),
        spacing_m: spacing,
        max_bmag_t: bm.iter().copied().fold(0.0, f64::max),
        gradient: GRADIENT_METHOD,
    })
}
