//! `fluxmap import`: a CST/COMSOL/Opera field table to a SPEC §6 map, with the gradient
//! from the grid ([`crate::field::gradient`], second order) and the table's units recorded
//! in the root attributes (`source_units`, `source_length_unit`, `source_length_to_m`,
//! `source_field_quantity`, `source_field_unit`, `source_field_to_T`, `field_conversion`).

use std::path::Path;

use crate::field::gradient::{GradientError, grid_jacobian};
use crate::field::grid::{Axis, Grid3, GridError};
use crate::io::files::field_map::MAX_MAP_GRADB_T_PER_M;
use crate::io::files::field_map::{FieldMapSpec, FieldMapWriter, vti_grid};
use crate::io::files::table_import::{LengthUnit, SourceUnits, TableError, parse_field_table};
use crate::io::formats::atomic::commit_all;
use crate::io::formats::h5write::AttrValue;
use crate::io::formats::vtk::VtiWriter;
use crate::math::FieldSample;
use crate::study::field_map::{MapError, field_vti_arrays, write_vti_field_slab};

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
    /// The finite-difference gradient exceeds what a map may hold (the table's spacing is
    /// far below the scale on which its field varies, or the field is huge).
    #[error(
        "{origin}: the gradient at node {node:?} reaches {value:e} T/m, beyond the \
         ±{MAX_MAP_GRADB_T_PER_M:e} T/m a field map may hold"
    )]
    GradientOutOfRange {
        /// File name.
        origin: String,
        /// Grid node (x, y, z indices).
        node: [usize; 3],
        /// The largest component there (T/m).
        value: f64,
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
    /// The units the table was read in.
    pub source_units: SourceUnits,
    /// Assumptions made for units the table does not state.
    pub warnings: Vec<String>,
}

const GRADIENT_METHOD: &str = "second-order finite differences on the grid (central inside, one-sided 3-point at faces; \
    normal derivatives of a planar table from div B = 0 and curl B = 0)";

/// Parse `text` (table file `origin`; `length` = the caller's coordinate unit, checked
/// against the one the table states) and write the map. On error nothing is written.
pub fn import_table(
    text: &str,
    origin: &str,
    length: Option<LengthUnit>,
    out: &Path,
    vtk: Option<&Path>,
) -> Result<ImportSummary, ImportError> {
    let table = parse_field_table(text, origin, length)?;
    let units = table.units;
    let grid_err = |source| ImportError::Grid {
        origin: origin.to_string(),
        source,
    };
    let ax = |a: (f64, f64, usize)| Axis::new(a.0, a.1, a.2);
    let grid = Grid3::new(
        ax(table.axes[0]).map_err(grid_err)?,
        ax(table.axes[1]).map_err(grid_err)?,
        ax(table.axes[2]).map_err(grid_err)?,
    )
    .map_err(grid_err)?;
    let spacing = [grid.x.spacing(), grid.y.spacing(), grid.z.spacing()];
    let g =
        grid_jacobian(grid.shape(), spacing, &table.b).map_err(|source| ImportError::Gradient {
            origin: origin.to_string(),
            source,
        })?;
    // The map readers refuse such a file: refuse it before it is written.
    if let Some(n) = g.iter().position(|g| g.amax() > MAX_MAP_GRADB_T_PER_M) {
        let [_, ny, nz] = grid.shape();
        return Err(ImportError::GradientOutOfRange {
            origin: origin.to_string(),
            node: [n / (ny * nz), n / nz % ny, n % nz],
            value: g[n].amax(),
        });
    }

    let samples: Vec<FieldSample> = table
        .b
        .iter()
        .zip(&g)
        .map(|(b, g)| FieldSample {
            b: *b,
            g: *g,
            on_source: false,
        })
        .collect();
    let mut spec = FieldMapSpec::new(grid, format!("# imported from {origin}: no source model\n"));
    spec.extra_root_attrs
        .push(("source_table".into(), AttrValue::Str(origin.into())));
    spec.extra_root_attrs.push((
        "gradient_method".into(),
        AttrValue::Str(GRADIENT_METHOD.into()),
    ));
    let str_attr = |s: &str| AttrValue::Str(s.into());
    spec.extra_root_attrs.extend([
        ("source_units".into(), str_attr(&units.describe())),
        (
            "source_length_unit".into(),
            str_attr(units.length_unit.symbol()),
        ),
        (
            "source_length_to_m".into(),
            AttrValue::F64(units.length_to_m),
        ),
        (
            "source_field_quantity".into(),
            str_attr(&format!("{:?}", units.field_quantity)),
        ),
        (
            "source_field_unit".into(),
            str_attr(units.field_unit.symbol()),
        ),
        ("source_field_to_T".into(), AttrValue::F64(units.field_to_t)),
        ("field_conversion".into(), str_attr(&units.conversion())),
    ]);
    let h5 = FieldMapWriter::create(out, &spec).map_err(MapError::from)?;
    h5.write_slab(0, &samples).map_err(MapError::from)?;
    let mut staged = Vec::new();
    if let Some(p) = vtk {
        let v =
            VtiWriter::create(p, &vti_grid(&grid), &field_vti_arrays()).map_err(MapError::from)?;
        write_vti_field_slab(&v, 0, &samples).map_err(MapError::from)?;
        staged.push(v.stage().map_err(MapError::from)?);
    }
    staged.push(h5.stage().map_err(MapError::from)?);
    commit_all(staged).map_err(MapError::from)?;
    Ok(ImportSummary {
        shape: grid.shape(),
        spacing_m: spacing,
        max_bmag_t: table.b.iter().map(|b| b.norm()).fold(0.0, f64::max),
        gradient: GRADIENT_METHOD,
        source_units: units,
        warnings: table.warnings,
    })
}
