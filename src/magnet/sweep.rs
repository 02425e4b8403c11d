//! Torque sweeps τ(θ) of a motor in uniform fields, validated once at the boundary.
//!
//! Readers (`io::files::torque_sweep`) turn a file into [`SweepRow`]s; [`TorqueSweep::from_rows`]
//! checks them and groups them by field value. Rules:
//! - every value finite, |θ| ≤ [`MAX_ANGLE_DEG`], every torque (total, magnet, cover)
//!   |τ| ≤ [`MAX_TORQUE_NM`]; fields 0 ≤ B ≤ [`MAX_FIELD_T`] (along +y, SPEC §4.2); B = 0
//!   rows carry no moment information and are dropped with a note; magnet radius and
//!   length 0 < r_m, l_m ≤ [`MAX_LENGTH_MM`];
//! - B given per row or once for the whole file ([`SweepOptions::field_t`]); with a
//!   per-row B, `field_t` selects one field of the file;
//! - rows of several motor geometries (r_m, l_m) need [`SweepOptions::geometry_mm`];
//! - angles are normalised to [0°, 360°); a row a whole turn away from another one (0° and
//!   360°) is the closing sample of a periodic sweep and is dropped with a note; any other
//!   repeated angle is an error;
//! - at least [`MIN_ANGLES`] distinct angles per field.

/// Fewest distinct angles per field value a fit accepts.
pub const MIN_ANGLES: usize = 8;

/// Two angles closer than this (degrees) are the same angle.
const ANGLE_TOL_DEG: f64 = 1e-9;

/// Relative tolerance of matching field values and geometries.
const VALUE_RTOL: f64 = 1e-9;

/// One sample of a sweep as read from a file, before validation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepRow {
    /// 1-based line of a text file, or 0-based row of an HDF5 file (see [`RowUnit`]).
    pub line: usize,
    /// Motor angle θ from +y towards +x, degrees.
    pub theta_deg: f64,
    /// Total torque τ_z, N·m.
    pub tau_total_n_m: f64,
    /// Torque on the rotor magnet alone, N·m, if the file has it.
    pub tau_magnet_n_m: Option<f64>,
    /// Torque on the cover alone, N·m, if the file has it.
    pub tau_cover_n_m: Option<f64>,
    /// Uniform field B along +y, T, if the file gives it per row.
    pub field_t: Option<f64>,
    /// Rotor magnet radius r_m, mm, if the file gives it.
    pub r_m_mm: Option<f64>,
    /// Rotor magnet length l_m, mm, if the file gives it.
    pub l_m_mm: Option<f64>,
}

/// How [`SweepRow::line`] is shown in messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowUnit {
    /// A 1-based text line: `FILE:LINE`.
    Line,
    /// A 0-based dataset row: `FILE row N`.
    Row,
}

/// Choices the file alone does not make.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SweepOptions {
    /// The field (T) of a file without a per-row B, or the field to select from one with it.
    pub field_t: Option<f64>,
    /// The motor geometry (r_m, l_m) in mm to select from a multi-geometry sweep.
    pub geometry_mm: Option<(f64, f64)>,
}

/// The samples at one field value, sorted by angle.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSweep {
    /// Field B along +y, T (> 0).
    pub field_t: f64,
    /// Angles in [0°, 360°), strictly ascending.
    pub theta_deg: Vec<f64>,
    /// Total torque per angle, N·m.
    pub tau_total_n_m: Vec<f64>,
    /// Magnet torque per angle, N·m, when every row has it.
    pub tau_magnet_n_m: Option<Vec<f64>>,
    /// Cover torque per angle, N·m, when every row has it.
    pub tau_cover_n_m: Option<Vec<f64>>,
}

/// A validated sweep: one motor, one or more field values.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueSweep {
    /// The file it came from (for messages).
    pub origin: String,
    /// Motor geometry (r_m, l_m) in mm, when the file gives it.
    pub geometry_mm: Option<(f64, f64)>,
    /// Field values in ascending order.
    pub fields: Vec<FieldSweep>,
    /// What validation did beyond checking (dropped rows, normalised angles).
    pub notes: Vec<String>,
}

/// Largest torque magnitude accepted in a sweep (N·m): motors in a detector field carry
/// about 1 N·m; the bound keeps every product the fits form (τ², τ/B) finite.
pub const MAX_TORQUE_NM: f64 = 1e9;
/// Largest angle magnitude accepted in a sweep (degrees: a hundred turns).
pub const MAX_ANGLE_DEG: f64 = 36_000.0;
/// Largest field accepted in a sweep (T): the bound of the motor file's `fields_T` and of
/// `--field`.
pub const MAX_FIELD_T: f64 = 1e4;
/// Largest magnet radius or length accepted in a sweep (mm): the bound of the motor file's
/// `r_m_mm` and `l_m_mm`.
pub const MAX_LENGTH_MM: f64 = 1e6;

/// A sweep that cannot be fitted; each names the file and, where there is one, the row.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The file has no data rows.
    #[error("{origin}: no data rows")]
    Empty {
        /// File name.
        origin: String,
    },
    /// A value is NaN or infinite.
    #[error("{place}: column `{column}`: {value} is not a finite number")]
    NonFinite {
        /// `FILE:LINE` or `FILE row N`.
        place: String,
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
    },
    /// A value beyond the documented magnitude of its column.
    #[error("{place}: column `{column}`: {value:e} is beyond ±{max:e}")]
    OutOfRange {
        /// `FILE:LINE` or `FILE row N`.
        place: String,
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
        /// The largest magnitude accepted.
        max: f64,
    },
    /// A row lacks a value its column has on other rows.
    #[error("{place}: missing value in column `{column}`")]
    MissingValue {
        /// `FILE:LINE` or `FILE row N`.
        place: String,
        /// Column name.
        column: &'static str,
    },
    /// No per-row field and none supplied.
    #[error(
        "{origin}: missing field value: the sweep has no `B_T` column and no field was given (dipole-fit --field B)"
    )]
    NoField {
        /// File name.
        origin: String,
    },
    /// A field above [`MAX_FIELD_T`], or a magnet radius or length not in
    /// (0, [`MAX_LENGTH_MM`]].
    #[error("{place}: column `{column}`: {value:e} is outside {range}")]
    NotInRange {
        /// `FILE:LINE`, `FILE row N` or `FILE (given field)`.
        place: String,
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
        /// The accepted range with its unit, e.g. `(0, 1e6] mm`.
        range: &'static str,
    },
    /// A negative field value.
    #[error("{place}: field B = {value} T is negative (B is along +y, SPEC §4.2)")]
    NegativeField {
        /// `FILE:LINE` or `FILE row N`.
        place: String,
        /// The value.
        value: f64,
    },
    /// The requested field is not among the file's.
    #[error("{origin}: no rows at B = {field_t} T (the sweep has B = {available:?} T)")]
    FieldNotInSweep {
        /// File name.
        origin: String,
        /// Requested field, T.
        field_t: f64,
        /// Fields in the file, T.
        available: Vec<f64>,
    },
    /// Every row is at B = 0.
    #[error("{origin}: every row is at B = 0 T, which carries no moment information")]
    NoNonzeroField {
        /// File name.
        origin: String,
    },
    /// Several geometries and none chosen.
    #[error(
        "{origin}: the sweep holds {} motor geometries (r_m, l_m) = {list:?} mm; choose one",
        list.len()
    )]
    SeveralGeometries {
        /// File name.
        origin: String,
        /// Geometries (r_m, l_m) in mm.
        list: Vec<(f64, f64)>,
    },
    /// The chosen geometry is not in the file.
    #[error("{origin}: no rows with (r_m, l_m) = {wanted:?} mm (the sweep has {list:?} mm)")]
    GeometryNotInSweep {
        /// File name.
        origin: String,
        /// Requested (r_m, l_m), mm.
        wanted: (f64, f64),
        /// Geometries in the file, mm.
        list: Vec<(f64, f64)>,
    },
    /// A geometry was chosen but the file has none.
    #[error("{origin}: a geometry was chosen but the sweep has no `r_m_mm`/`l_m_mm` columns")]
    NoGeometry {
        /// File name.
        origin: String,
    },
    /// Two rows at the same angle and field.
    #[error("{second}: angle {theta_deg}° at B = {field_t} T repeats {first}")]
    DuplicateAngle {
        /// Place of the first row.
        first: String,
        /// Place of the repeat.
        second: String,
        /// The angle, degrees in [0, 360).
        theta_deg: f64,
        /// The field, T.
        field_t: f64,
    },
    /// A torque and field whose moment τ/B (or its square over the sweep) overflows.
    #[error(
        "{place}: column `{column}`: τ = {torque_n_m:e} N·m at B = {field_t:e} T gives a moment \
         τ/B whose square overflows (the torque is too large or the field, B_T or --field, \
         too small)"
    )]
    MomentOverflow {
        /// `FILE:LINE` or `FILE row N`.
        place: String,
        /// Column name.
        column: &'static str,
        /// The torque, N·m.
        torque_n_m: f64,
        /// The field, T.
        field_t: f64,
    },
    /// Too few distinct angles at one field.
    #[error(
        "{origin}: B = {field_t} T has {count} distinct angles; a fit needs at least {}",
        MIN_ANGLES
    )]
    TooFewAngles {
        /// File name.
        origin: String,
        /// The field, T.
        field_t: f64,
        /// Distinct angles found.
        count: usize,
    },
}

/// A row after the per-row checks.
struct Checked {
    row: SweepRow,
    field_t: f64,
    theta_norm: f64,
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= VALUE_RTOL * a.abs().max(b.abs()).max(1.0)
}

impl TorqueSweep {
    /// Validate `rows` read from `origin` and group them by field (see the module docs).
    pub fn from_rows(
        origin: &str,
        unit: RowUnit,
        rows: &[SweepRow],
        options: &SweepOptions,
    ) -> Result<TorqueSweep, SweepError> {
        let place = |r: &SweepRow| match unit {
            RowUnit::Line => format!("{origin}:{}", r.line),
            RowUnit::Row => format!("{origin} row {}", r.line),
        };
        if rows.is_empty() {
            return Err(SweepError::Empty {
                origin: origin.into(),
            });
        }
        check_values(rows, &place)?;
        let mut notes = Vec::new();
        let (rows, geometry_mm) = select_geometry(origin, rows, options)?;
        let checked = assign_fields(origin, &rows, options, &mut notes)?;

        let fields = distinct_sorted(checked.iter().map(|c| c.field_t));
        let mut out = Vec::with_capacity(fields.len());
        let mut closing = Vec::new();
        for &field_t in &fields {
            let group: Vec<&Checked> = checked
                .iter()
                .filter(|c| same(c.field_t, field_t))
                .collect();
            out.push(field_sweep(origin, field_t, group, &place, &mut closing)?);
        }
        if let Some(first) = closing.first() {
            notes.push(format!(
                "{} periodic closing samples dropped (a whole turn from another row's angle), first {first}",
                closing.len()
            ));
        }
        Ok(TorqueSweep {
            origin: origin.into(),
            geometry_mm,
            fields: out,
            notes,
        })
    }

    /// The field sweep used as the reference (the largest field: most signal).
    pub fn reference(&self) -> &FieldSweep {
        self.fields.last().expect("a validated sweep has a field")
    }

    /// Whether every field has magnet and cover torque columns.
    pub fn has_components(&self) -> bool {
        self.fields
            .iter()
            .all(|f| f.tau_magnet_n_m.is_some() && f.tau_cover_n_m.is_some())
    }
}

/// Finite values everywhere, and a column that some row has must be on every row (the
/// field only when no field is supplied, since then it may be absent altogether).
fn check_values(rows: &[SweepRow], place: &impl Fn(&SweepRow) -> String) -> Result<(), SweepError> {
    type Get = fn(&SweepRow) -> Option<f64>;
    let optional: [(&'static str, Get); 5] = [
        ("tau_magnet_Nm", |r| r.tau_magnet_n_m),
        ("tau_cover_Nm", |r| r.tau_cover_n_m),
        ("B_T", |r| r.field_t),
        ("r_m_mm", |r| r.r_m_mm),
        ("l_m_mm", |r| r.l_m_mm),
    ];
    for r in rows {
        for (column, value, max) in [
            ("theta_deg", r.theta_deg, MAX_ANGLE_DEG),
            ("torque_Nm/tau_total_Nm", r.tau_total_n_m, MAX_TORQUE_NM),
        ] {
            if !value.is_finite() {
                return Err(SweepError::NonFinite {
                    place: place(r),
                    column,
                    value,
                });
            }
            if value.abs() > max {
                return Err(SweepError::OutOfRange {
                    place: place(r),
                    column,
                    value,
                    max,
                });
            }
        }
        for (column, get) in optional {
            if let Some(value) = get(r).filter(|v| !v.is_finite()) {
                return Err(SweepError::NonFinite {
                    place: place(r),
                    column,
                    value,
                });
            }
        }
        for (column, value) in [
            ("tau_magnet_Nm", r.tau_magnet_n_m),
            ("tau_cover_Nm", r.tau_cover_n_m),
        ] {
            if let Some(value) = value.filter(|v| v.abs() > MAX_TORQUE_NM) {
                return Err(SweepError::OutOfRange {
                    place: place(r),
                    column,
                    value,
                    max: MAX_TORQUE_NM,
                });
            }
        }
        if let Some(value) = r.field_t {
            check_field(place(r), value)?;
        }
        for (column, value) in [("r_m_mm", r.r_m_mm), ("l_m_mm", r.l_m_mm)] {
            if let Some(value) = value.filter(|&v| !(v > 0.0 && v <= MAX_LENGTH_MM)) {
                return Err(SweepError::NotInRange {
                    place: place(r),
                    column,
                    value,
                    range: "(0, 1e6] mm",
                });
            }
        }
        if r.r_m_mm.is_some() != r.l_m_mm.is_some() {
            return Err(SweepError::MissingValue {
                place: place(r),
                column: if r.r_m_mm.is_none() {
                    "r_m_mm"
                } else {
                    "l_m_mm"
                },
            });
        }
    }
    for (column, get) in optional {
        if rows.iter().any(|r| get(r).is_some())
            && let Some(r) = rows.iter().find(|r| get(r).is_none())
        {
            return Err(SweepError::MissingValue {
                place: place(r),
                column,
            });
        }
    }
    Ok(())
}

/// A finite field at `place`: refused when negative or above [`MAX_FIELD_T`].
fn check_field(place: String, value: f64) -> Result<(), SweepError> {
    if value < 0.0 {
        return Err(SweepError::NegativeField { place, value });
    }
    if value > MAX_FIELD_T {
        return Err(SweepError::NotInRange {
            place,
            column: "B_T",
            value,
            range: "[0, 1e4] T",
        });
    }
    Ok(())
}

/// Rows of one geometry and that geometry (r_m, l_m) in mm, if the file gives one.
type SelectedRows = (Vec<SweepRow>, Option<(f64, f64)>);

/// The rows of the one (or chosen) geometry.
fn select_geometry(
    origin: &str,
    rows: &[SweepRow],
    options: &SweepOptions,
) -> Result<SelectedRows, SweepError> {
    let geo = |r: &SweepRow| r.r_m_mm.zip(r.l_m_mm);
    let mut list: Vec<(f64, f64)> = Vec::new();
    for g in rows.iter().filter_map(geo) {
        if !list.iter().any(|&(a, b)| same(a, g.0) && same(b, g.1)) {
            list.push(g);
        }
    }
    list.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let wanted = match (options.geometry_mm, list.len()) {
        (None, 0) => return Ok((rows.to_vec(), None)),
        (Some(_), 0) => {
            return Err(SweepError::NoGeometry {
                origin: origin.into(),
            });
        }
        (None, 1) => list[0],
        (None, _) => {
            return Err(SweepError::SeveralGeometries {
                origin: origin.into(),
                list,
            });
        }
        (Some(w), _) => w,
    };
    let picked: Vec<SweepRow> = rows
        .iter()
        .filter(|r| geo(r).is_some_and(|g| same(g.0, wanted.0) && same(g.1, wanted.1)))
        .copied()
        .collect();
    if picked.is_empty() {
        return Err(SweepError::GeometryNotInSweep {
            origin: origin.into(),
            wanted,
            list,
        });
    }
    Ok((picked, Some(wanted)))
}

/// Give every row its field and normalised angle, select the requested field, drop B = 0.
fn assign_fields(
    origin: &str,
    rows: &[SweepRow],
    options: &SweepOptions,
    notes: &mut Vec<String>,
) -> Result<Vec<Checked>, SweepError> {
    if let Some(b) = options.field_t {
        let place = format!("{origin} (given field)");
        if !b.is_finite() {
            return Err(SweepError::NonFinite {
                place,
                column: "B_T",
                value: b,
            });
        }
        check_field(place, b)?;
    }
    let per_row = rows.iter().any(|r| r.field_t.is_some());
    let field_of = |r: &SweepRow| match (per_row, options.field_t) {
        (true, _) => r.field_t,
        (false, given) => given,
    };
    let mut checked = Vec::with_capacity(rows.len());
    for &row in rows {
        let field_t = field_of(&row).ok_or_else(|| SweepError::NoField {
            origin: origin.into(),
        })?;
        let mut theta_norm = row.theta_deg.rem_euclid(360.0);
        if (theta_norm - 360.0).abs() <= ANGLE_TOL_DEG {
            theta_norm = 0.0;
        }
        checked.push(Checked {
            row,
            field_t,
            theta_norm,
        });
    }
    if let (true, Some(b)) = (per_row, options.field_t) {
        let available = distinct_sorted(checked.iter().map(|c| c.field_t));
        checked.retain(|c| same(c.field_t, b));
        if checked.is_empty() {
            return Err(SweepError::FieldNotInSweep {
                origin: origin.into(),
                field_t: b,
                available,
            });
        }
    }
    let zero = checked.iter().filter(|c| c.field_t == 0.0).count();
    if zero > 0 {
        checked.retain(|c| c.field_t > 0.0);
        if checked.is_empty() {
            return Err(SweepError::NoNonzeroField {
                origin: origin.into(),
            });
        }
        notes.push(format!(
            "{zero} rows at B = 0 T skipped (no torque, no moment information)"
        ));
    }
    let wrapped = checked
        .iter()
        .filter(|c| !(0.0..=360.0).contains(&c.row.theta_deg))
        .count();
    if wrapped > 0 {
        notes.push(format!(
            "{wrapped} angles outside [0°, 360°] taken modulo 360°"
        ));
    }
    Ok(checked)
}

/// The distinct values (to [`same`]), ascending.
fn distinct_sorted(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for v in values {
        if !out.iter().any(|&f| same(f, v)) {
            out.push(v);
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

/// Sort one field's rows by angle, drop periodic closing samples (described in
/// `closing`), reject repeats.
/// Refuses torques whose moments τ/B, or the sums of their squares over the `kept`
/// samples that the fits form (m_tot, residuals, J^T J), are not finite at `field_t`:
/// 1e308 N·m, or a field of 1e-308 T, would otherwise be reported as `inf` moments (or
/// break the peak search). A zero field derives no moment and is not checked.
fn check_moment_scale(
    field_t: f64,
    kept: &[&Checked],
    place: &impl Fn(&SweepRow) -> String,
) -> Result<(), SweepError> {
    if field_t == 0.0 {
        return Ok(());
    }
    let n = kept.len() as f64;
    for c in kept {
        let r = &c.row;
        for (column, value) in [
            ("torque_Nm", Some(r.tau_total_n_m)),
            ("tau_magnet_Nm", r.tau_magnet_n_m),
            ("tau_cover_Nm", r.tau_cover_n_m),
        ] {
            let Some(torque_n_m) = value else { continue };
            let m = torque_n_m / field_t;
            // 4 n m²: the squares of a moment pair summed over the samples, with margin.
            if !(4.0 * n * m * m).is_finite() {
                return Err(SweepError::MomentOverflow {
                    place: place(r),
                    column,
                    torque_n_m,
                    field_t,
                });
            }
        }
    }
    Ok(())
}

fn field_sweep(
    origin: &str,
    field_t: f64,
    mut group: Vec<&Checked>,
    place: &impl Fn(&SweepRow) -> String,
    closing: &mut Vec<String>,
) -> Result<FieldSweep, SweepError> {
    group.sort_by(|a, b| a.theta_norm.total_cmp(&b.theta_norm));
    let mut kept: Vec<&Checked> = Vec::with_capacity(group.len());
    for c in group {
        if let Some(prev) = kept.last()
            && (c.theta_norm - prev.theta_norm).abs() <= ANGLE_TOL_DEG
        {
            // Same orientation: a closing sample (a whole turn apart) or a true repeat.
            let turns = (c.row.theta_deg - prev.row.theta_deg) / 360.0;
            if (turns.round() - turns).abs() * 360.0 <= ANGLE_TOL_DEG && turns.round() != 0.0 {
                closing.push(format!(
                    "{}: θ = {}° (of θ = {}° at B = {field_t} T)",
                    place(&c.row),
                    c.row.theta_deg,
                    prev.row.theta_deg
                ));
                continue;
            }
            return Err(SweepError::DuplicateAngle {
                first: place(&prev.row),
                second: place(&c.row),
                theta_deg: c.theta_norm,
                field_t,
            });
        }
        kept.push(c);
    }
    if kept.len() < MIN_ANGLES {
        return Err(SweepError::TooFewAngles {
            origin: origin.into(),
            field_t,
            count: kept.len(),
        });
    }
    check_moment_scale(field_t, &kept, place)?;
    let column = |get: fn(&SweepRow) -> Option<f64>| -> Option<Vec<f64>> {
        kept.iter().map(|c| get(&c.row)).collect()
    };
    Ok(FieldSweep {
        field_t,
        theta_deg: kept.iter().map(|c| c.theta_norm).collect(),
        tau_total_n_m: kept.iter().map(|c| c.row.tau_total_n_m).collect(),
        tau_magnet_n_m: column(|r| r.tau_magnet_n_m),
        tau_cover_n_m: column(|r| r.tau_cover_n_m),
    })
}
