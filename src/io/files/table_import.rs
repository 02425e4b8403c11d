//! Regular-grid ASCII field tables as CST, COMSOL or Opera export them, with their units.
//!
//! Layouts read (a UTF-8 byte-order mark is skipped; cells are separated by whitespace,
//! commas or semicolons; rows in any order; comment lines start with `%`, `#` or `//`):
//!
//! - **CST** "Export plot data" (ASCII): a header line `x [mm] y [mm] z [mm] HxRe [A/m]
//!   HxIm [A/m] …` (or `BxRe [Vs/m^2] …`, or plain `Bx [T] …`), then a `-----` line.
//! - **COMSOL** spreadsheet export: `%` lines, among them `% Length unit: mm`, the last
//!   one naming the columns, `% X  Y  Z  mf.Bx (T)  mf.By (T)  mf.Bz (T)` (or `% x (mm),
//!   …`); a physics prefix such as `mf.` is dropped.
//! - **Opera-3d** table: a count line `n1 n2 n3 [2]`, one line `k NAME [UNIT]` per column
//!   (`1 X [MM]` … `4 BX [GAUSS]` …), a `0` line, then the rows; `n1·n2·n3` must be the
//!   number of rows.
//! - **Headerless**: columns `x y z Bx By Bz`, further columns ignored.
//!
//! A header that names `x`, `y`, `z` and three field components (B or H, any order, other
//! columns ignored) selects them by name. Units: lengths mm, cm, m, in; flux density T,
//! Vs/m², mT, G, kG; field strength A/m, kA/m, Oe, turned into B = μ0 H with μ0 =
//! [`MU0`]. Real/imaginary pairs (`BxRe`/`BxIm`): the real part is the
//! static field, a non-zero imaginary part is refused. Coordinates stated in the header must
//! agree with the caller's length unit; what neither states is taken as metres / tesla and
//! reported in [`FieldTable::warnings`]. The points must form a complete regular grid,
//! each node exactly once; every data row has the header's (or the first row's) number of
//! cells.

use crate::io::files::field_map::MAX_MAP_B_T;
use crate::math::{MAX_COORD_M, MU0, Vec3};

/// Length unit of a table's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LengthUnit {
    /// Millimetre.
    Mm,
    /// Centimetre.
    Cm,
    /// Metre.
    M,
    /// Inch (25.4 mm).
    In,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::Mm => 1e-3,
            LengthUnit::Cm => 1e-2,
            LengthUnit::M => 1.0,
            LengthUnit::In => 0.0254,
        }
    }

    /// The unit's symbol (`mm`, `cm`, `m`, `in`).
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Mm => "mm",
            LengthUnit::Cm => "cm",
            LengthUnit::M => "m",
            LengthUnit::In => "in",
        }
    }

    /// Parse a unit as CST (`mm`), COMSOL (`mm`) or Opera (`MM`, `METRE`, `INCH`) write it.
    pub fn parse(unit: &str) -> Option<LengthUnit> {
        Some(match unit.trim().to_ascii_lowercase().as_str() {
            "mm" | "millimetre" | "millimeter" | "millimetres" | "millimeters" => LengthUnit::Mm,
            "cm" | "centimetre" | "centimeter" | "centimetres" | "centimeters" => LengthUnit::Cm,
            "m" | "metre" | "meter" | "metres" | "meters" => LengthUnit::M,
            "in" | "inch" | "inches" => LengthUnit::In,
            _ => return None,
        })
    }
}

/// Which field a table holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum FieldQuantity {
    /// Flux density B.
    B,
    /// Field strength H (converted with B = μ0 H).
    H,
}

/// Unit of a table's field columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum FieldUnit {
    /// Tesla.
    #[serde(rename = "T")]
    Tesla,
    /// Volt-second per square metre (= T), as CST writes it.
    #[serde(rename = "Vs/m^2")]
    VoltSecondPerM2,
    /// Millitesla.
    #[serde(rename = "mT")]
    MilliTesla,
    /// Gauss (1e-4 T).
    #[serde(rename = "G")]
    Gauss,
    /// Kilogauss (0.1 T).
    #[serde(rename = "kG")]
    KiloGauss,
    /// Ampere per metre (H).
    #[serde(rename = "A/m")]
    AmperePerM,
    /// Kiloampere per metre (H).
    #[serde(rename = "kA/m")]
    KiloAmperePerM,
    /// Oersted (H, 1000/(4π) A/m).
    #[serde(rename = "Oe")]
    Oersted,
}

impl FieldUnit {
    /// Parse a unit as CST (`Vs/m^2`, `A/m`), COMSOL (`T`, `mT`) or Opera (`TESLA`,
    /// `GAUSS`, `OERSTED`) write it.
    pub fn parse(unit: &str) -> Option<FieldUnit> {
        let u = unit.trim();
        // mT and MT differ only in case; Opera writes its units in capitals but has no
        // megatesla, so the comparison is case-insensitive.
        Some(
            match u
                .to_ascii_lowercase()
                .replace(['*', '.', '·', ' '], "")
                .as_str()
            {
                "t" | "tesla" => FieldUnit::Tesla,
                "vs/m^2" | "vs/m2" | "vs/m²" | "wb/m^2" | "wb/m2" | "wb/m²" => {
                    FieldUnit::VoltSecondPerM2
                }
                "mt" | "millitesla" => FieldUnit::MilliTesla,
                "g" | "gauss" | "gs" => FieldUnit::Gauss,
                "kg" | "kgauss" | "kilogauss" => FieldUnit::KiloGauss,
                "a/m" | "am^-1" | "am-1" => FieldUnit::AmperePerM,
                "ka/m" => FieldUnit::KiloAmperePerM,
                "oe" | "oersted" => FieldUnit::Oersted,
                _ => return None,
            },
        )
    }

    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            FieldUnit::Tesla => "T",
            FieldUnit::VoltSecondPerM2 => "Vs/m^2",
            FieldUnit::MilliTesla => "mT",
            FieldUnit::Gauss => "G",
            FieldUnit::KiloGauss => "kG",
            FieldUnit::AmperePerM => "A/m",
            FieldUnit::KiloAmperePerM => "kA/m",
            FieldUnit::Oersted => "Oe",
        }
    }

    /// B or H.
    pub fn quantity(self) -> FieldQuantity {
        match self {
            FieldUnit::AmperePerM | FieldUnit::KiloAmperePerM | FieldUnit::Oersted => {
                FieldQuantity::H
            }
            _ => FieldQuantity::B,
        }
    }

    /// Tesla of B per unit of the table's value (μ0 × A/m per unit for H).
    pub fn tesla_per_unit(self) -> f64 {
        match self {
            FieldUnit::Tesla | FieldUnit::VoltSecondPerM2 => 1.0,
            FieldUnit::MilliTesla => 1e-3,
            FieldUnit::Gauss => 1e-4,
            FieldUnit::KiloGauss => 0.1,
            FieldUnit::AmperePerM => MU0,
            FieldUnit::KiloAmperePerM => 1e3 * MU0,
            FieldUnit::Oersted => MU0 * 1e3 / (4.0 * std::f64::consts::PI),
        }
    }
}

/// Where a unit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum UnitOrigin {
    /// Stated in the table's header.
    #[serde(rename = "header")]
    Header,
    /// Given by the caller (`--units`).
    #[serde(rename = "--units")]
    Caller,
    /// Stated nowhere: SI assumed.
    #[serde(rename = "assumed")]
    Assumed,
}

impl UnitOrigin {
    fn word(self) -> &'static str {
        match self {
            UnitOrigin::Header => "header",
            UnitOrigin::Caller => "--units",
            UnitOrigin::Assumed => "assumed",
        }
    }
}

/// The units a table was read in, and the factors that made SI of them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SourceUnits {
    /// Unit of the coordinates.
    pub length_unit: LengthUnit,
    /// Metres per coordinate unit.
    pub length_to_m: f64,
    /// Where the length unit came from.
    pub length_from: UnitOrigin,
    /// Which field the table holds.
    pub field_quantity: FieldQuantity,
    /// Unit of the field columns.
    pub field_unit: FieldUnit,
    /// Tesla of B per unit of the field columns (μ0 per A/m for H).
    pub field_to_t: f64,
    /// Where the field unit came from.
    pub field_from: UnitOrigin,
}

impl SourceUnits {
    /// One line for people: `coordinates in mm (header); field H in A/m (header), B = mu0 H`.
    pub fn describe(&self) -> String {
        format!(
            "coordinates in {} ({}); field {:?} in {} ({}), {}",
            self.length_unit.symbol(),
            self.length_from.word(),
            self.field_quantity,
            self.field_unit.symbol(),
            self.field_from.word(),
            self.conversion()
        )
    }

    /// How the field columns became B (T).
    pub fn conversion(&self) -> String {
        match self.field_quantity {
            FieldQuantity::H => format!(
                "B = mu0 H with mu0 = 4 pi 1e-7 H/m (B/T = {:e} x value)",
                self.field_to_t
            ),
            FieldQuantity::B => format!("B/T = {:e} x value", self.field_to_t),
        }
    }
}

/// A parsed table: per-axis `(start, stop, n)` in m and B at the nodes in C order
/// (x slowest).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldTable {
    /// `(start, stop, n)` for x, y, z (m).
    pub axes: [(f64, f64, usize); 3],
    /// Flux density (T) at each node, index `(i*ny + j)*nz + k`.
    pub b: Vec<Vec3>,
    /// The units the table was read in.
    pub units: SourceUnits,
    /// Assumptions made for units the table does not state (one sentence each).
    pub warnings: Vec<String>,
}

/// What is wrong with a table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableProblem {
    /// A unit the reader does not know.
    #[error("column `{column}`: unknown {kind} unit `{unit}` ({known})")]
    UnknownUnit {
        /// Column (or `Length unit` line).
        column: String,
        /// `length` or `field`.
        kind: &'static str,
        /// The unit as written.
        unit: String,
        /// The units that are known.
        known: &'static str,
    },
    /// A B column in an H unit or the reverse.
    #[error("column `{column}` is {named} but its unit `{unit}` is one of {unit_quantity}")]
    QuantityMismatch {
        /// Column name.
        column: String,
        /// What the name says.
        named: &'static str,
        /// The unit as written.
        unit: String,
        /// What the unit says.
        unit_quantity: &'static str,
    },
    /// Two columns of one kind in different units.
    #[error("column `{first}` is in {first_unit} but `{second}` in {second_unit}")]
    MixedUnits {
        /// First column.
        first: String,
        /// Its unit.
        first_unit: String,
        /// Second column.
        second: String,
        /// Its unit.
        second_unit: String,
    },
    /// Field columns of B and of H.
    #[error("columns `{first}` and `{second}` mix flux density B and field strength H")]
    MixedQuantities {
        /// A B column.
        first: String,
        /// An H column.
        second: String,
    },
    /// A column name appears twice.
    #[error("column `{column}` appears twice in the header")]
    DuplicateColumn {
        /// The name.
        column: String,
    },
    /// Two columns hold the same coordinate or component (a sweep or time series).
    #[error(
        "columns `{first}` and `{second}` hold the same quantity: a table must hold one static solution (export a single time step or parameter value)"
    )]
    SameComponentTwice {
        /// The first column.
        first: String,
        /// The second one.
        second: String,
    },
    /// A needed column is not in the header.
    #[error("the header has no column `{column}` (it needs x, y, z and Bx, By, Bz or Hx, Hy, Hz)")]
    MissingColumn {
        /// The missing name.
        column: String,
    },
    /// The table's length unit differs from the caller's.
    #[error(
        "the header states coordinates in {stated}, but --units {given} was given; drop --units or correct it"
    )]
    UnitsContradict {
        /// Unit in the header.
        stated: &'static str,
        /// Unit given by the caller.
        given: &'static str,
    },
    /// An imaginary part that is not zero.
    #[error(
        "column `{column}` = {value}: a non-zero imaginary part is not a static field (export the static or real solution)"
    )]
    NonZeroImaginary {
        /// The imaginary column.
        column: String,
        /// Its value.
        value: f64,
    },
    /// A row with another number of cells than the header or the first row.
    #[error("row has {found} columns, {reference} has {expected}")]
    RaggedRow {
        /// Cells in this row.
        found: usize,
        /// Cells expected.
        expected: usize,
        /// `the header` or `the first data row (line n)`.
        reference: String,
    },
    /// A headerless row with fewer than six cells.
    #[error("expected at least 6 columns (x y z Bx By Bz), found {found}")]
    TooFewColumns {
        /// Cells found.
        found: usize,
    },
    /// A value that is not finite.
    #[error("non-finite value {value} in column `{column}`")]
    NonFinite {
        /// Column name.
        column: String,
        /// The value.
        value: f64,
    },
    /// A value beyond what fluxmap accepts once in SI units (coordinates ±1e6 m, field
    /// components ±1e6 T; H columns are converted to B first).
    #[error("column `{column}`: {value} {unit} (in SI) is beyond ±{bound:e} {unit}")]
    OutOfRange {
        /// Column name.
        column: String,
        /// The value in SI units.
        value: f64,
        /// The bound applied.
        bound: f64,
        /// m or T.
        unit: &'static str,
    },
    /// A line after the first data row that is not a row of numbers.
    #[error("not a row of numbers: `{text}`")]
    NotNumbers {
        /// The line.
        text: String,
    },
    /// A malformed Opera header.
    #[error("Opera table header: {0}")]
    OperaHeader(String),
    /// The Opera count line does not match the rows.
    #[error("the count line states {stated} nodes ({counts}) but the table has {rows} rows")]
    OperaCount {
        /// n1·n2·n3.
        stated: usize,
        /// The count line's numbers.
        counts: String,
        /// Rows read.
        rows: usize,
    },
    /// No data rows.
    #[error("no data rows (x y z Bx By Bz) found")]
    NoData,
    /// Coordinates of one axis off an even step.
    #[error(
        "{axis} axis: coordinates are not evenly spaced: {value_m} m is off the step {step_m} m grid"
    )]
    UnevenAxis {
        /// `x`, `y` or `z`.
        axis: &'static str,
        /// The coordinate (m).
        value_m: f64,
        /// The mean step (m).
        step_m: f64,
    },
    /// A node given twice.
    #[error("duplicates the grid node of line {first_line}")]
    DuplicateNode {
        /// The line that gave it first.
        first_line: usize,
    },
    /// A node not given.
    #[error(
        "{rows} rows do not fill the {nx}×{ny}×{nz} grid the coordinates span: node ({}, {}, {}) m is missing",
        node_m[0], node_m[1], node_m[2]
    )]
    MissingNode {
        /// Rows read.
        rows: usize,
        /// Grid size along x.
        nx: usize,
        /// Grid size along y.
        ny: usize,
        /// Grid size along z.
        nz: usize,
        /// The missing node (m).
        node_m: [f64; 3],
    },
}

/// A malformed table: where and what.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}:{line}: {problem}")]
pub struct TableError {
    /// File name.
    pub origin: String,
    /// 1-based line (0 for whole-file problems).
    pub line: usize,
    /// What is wrong (boxed: the variants carry column names and units, and the error
    /// travels through every `Result` of the reader).
    pub problem: Box<TableProblem>,
}

/// What a header column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    /// Coordinate 0, 1, 2 = x, y, z.
    Coord(usize),
    /// A field component along `axis`, real or imaginary part.
    Field {
        axis: usize,
        quantity: FieldQuantity,
        imaginary: bool,
    },
    /// Anything else (ignored).
    Other,
}

/// A header column: its name as written, its unit if stated, its role.
#[derive(Debug, Clone)]
struct Column {
    name: String,
    unit: Option<String>,
    role: Role,
}

/// The role of a column name: `x`, `Bx`, `BxRe`, `HyIm`, `mf.Bz` (a COMSOL physics prefix is
/// dropped), `BX` (Opera); case-insensitive.
fn role_of(name: &str) -> Role {
    let base = name.rsplit('.').next().unwrap_or(name).to_ascii_lowercase();
    match base.as_str() {
        "x" => return Role::Coord(0),
        "y" => return Role::Coord(1),
        "z" => return Role::Coord(2),
        _ => {}
    }
    let b = base.as_bytes();
    if b.len() < 2 {
        return Role::Other;
    }
    let quantity = match b[0] {
        b'b' => FieldQuantity::B,
        b'h' => FieldQuantity::H,
        _ => return Role::Other,
    };
    let axis = match b[1] {
        b'x' => 0,
        b'y' => 1,
        b'z' => 2,
        _ => return Role::Other,
    };
    let imaginary = match &base[2..] {
        "" | "re" => false,
        "im" => true,
        _ => return Role::Other,
    };
    Role::Field {
        axis,
        quantity,
        imaginary,
    }
}

fn is_separator(c: char) -> bool {
    c.is_whitespace() || c == ',' || c == ';'
}

/// Split a header line into `(name, unit)` pairs: `x [mm]`, `mf.Bx (T)`, `x[mm],y[mm]`.
fn header_columns(line: &str) -> Vec<Column> {
    let mut cols: Vec<Column> = Vec::new();
    let mut rest = line;
    loop {
        rest = rest.trim_start_matches(is_separator);
        let Some(c) = rest.chars().next() else { break };
        if let Some(close) = match c {
            '[' => Some(']'),
            '(' => Some(')'),
            _ => None,
        } {
            let end = rest.find(close).unwrap_or(rest.len());
            let unit = rest[1..end].trim().to_string();
            rest = &rest[(end + 1).min(rest.len())..];
            match cols.last_mut() {
                Some(col) if col.unit.is_none() => col.unit = Some(unit),
                _ => cols.push(Column {
                    name: format!("{c}{unit}{close}"),
                    unit: None,
                    role: Role::Other,
                }),
            }
            continue;
        }
        // COMSOL qualifies the columns of a sweep or a time series: `mf.Bx (T) @ t=0.1`.
        if let (Some(q), Some(col)) = (rest.strip_prefix('@'), cols.last_mut()) {
            let q = q.trim_start();
            let end = q.find(is_separator).unwrap_or(q.len());
            col.name = format!("{} @ {}", col.name, &q[..end]);
            rest = &q[end..];
            continue;
        }
        let end = rest
            .find(|c: char| is_separator(c) || c == '[' || c == '(')
            .unwrap_or(rest.len());
        cols.push(Column {
            name: rest[..end].to_string(),
            unit: None,
            role: role_of(&rest[..end]),
        });
        rest = &rest[end..];
    }
    cols
}

/// Whether the columns name x, y and z (a column header, not a title or a rule line).
fn names_coordinates(cols: &[Column]) -> bool {
    (0..3).all(|a| cols.iter().any(|c| c.role == Role::Coord(a)))
}

fn numbers(line: &str) -> Option<Vec<f64>> {
    line.split(is_separator)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().ok())
        .collect()
}

fn comment_text(line: &str) -> Option<&str> {
    line.strip_prefix('%')
        .or_else(|| line.strip_prefix("//"))
        .or_else(|| line.strip_prefix('#'))
}

/// What the lines before the data say.
struct Layout {
    /// 1-based line of the column header and its columns (None: headerless).
    header: Option<(usize, Vec<Column>)>,
    /// A COMSOL `% Length unit:` line: its 1-based line and the unit as written.
    length_line: Option<(usize, String)>,
    /// An Opera count line: its 1-based line and numbers.
    opera_count: Option<(usize, Vec<usize>)>,
    /// 0-based index of the first line after the header.
    data_start: usize,
}

/// An Opera table starts with a count line of 3 or 4 integers followed by `1 NAME [UNIT]`.
fn opera_layout(
    lines: &[&str],
    err: &impl Fn(usize, TableProblem) -> TableError,
) -> Result<Option<Layout>, TableError> {
    let mut it = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((i0, first)) = it.next() else {
        return Ok(None);
    };
    let counts: Option<Vec<usize>> = first.split_whitespace().map(|s| s.parse().ok()).collect();
    let Some(counts) = counts.filter(|c| (3..=4).contains(&c.len())) else {
        return Ok(None);
    };
    let opens_definitions = it
        .next()
        .is_some_and(|(_, l)| l.split_whitespace().next() == Some("1") && numbers(l).is_none());
    if !opens_definitions {
        return Ok(None);
    }
    let mut cols = Vec::new();
    for (i, raw) in lines.iter().enumerate().skip(i0 + 1) {
        let l = raw.trim();
        if l.is_empty() {
            continue;
        }
        if l == "0" {
            return Ok(Some(Layout {
                header: Some((i0 + 2, cols)),
                length_line: None,
                opera_count: Some((i0 + 1, counts)),
                data_start: i + 1,
            }));
        }
        let (k, def) = l.split_once(char::is_whitespace).unwrap_or((l, ""));
        if k.parse::<usize>().ok() != Some(cols.len() + 1) {
            return Err(err(
                i + 1,
                TableProblem::OperaHeader(format!(
                    "expected column definition `{} NAME [UNIT]` or the `0` that ends the header, found `{l}`",
                    cols.len() + 1
                )),
            ));
        }
        let mut def_cols = header_columns(def);
        if def_cols.len() != 1 {
            return Err(err(
                i + 1,
                TableProblem::OperaHeader(format!("column definition `{l}` is not `NAME [UNIT]`")),
            ));
        }
        cols.push(def_cols.remove(0));
    }
    Err(err(
        0,
        TableProblem::OperaHeader("no `0` line ends the column definitions".into()),
    ))
}

/// CST, COMSOL or headerless: the header lines are those before the first row of numbers.
fn generic_layout(lines: &[&str]) -> Layout {
    let mut layout = Layout {
        header: None,
        length_line: None,
        opera_count: None,
        data_start: lines.len(),
    };
    for (i, raw) in lines.iter().enumerate() {
        let l = raw.trim();
        if l.is_empty() {
            continue;
        }
        let text = match comment_text(l) {
            Some(t) => t.trim(),
            None if numbers(l).is_some() => {
                layout.data_start = i;
                break;
            }
            None => l,
        };
        if let Some(rest) = text
            .get(..11)
            .filter(|p| p.eq_ignore_ascii_case("length unit"))
            .map(|_| &text[11..])
        {
            let unit = rest.trim_start_matches(|c: char| c == ':' || is_separator(c));
            layout.length_line = Some((i + 1, unit.trim().to_string()));
            continue;
        }
        let cols = header_columns(text);
        if names_coordinates(&cols) {
            layout.header = Some((i + 1, cols));
        }
    }
    layout
}

/// Positions of x, y, z and the three real components, the imaginary components, and the
/// field quantity, from a header.
type ColumnIndex = ([usize; 6], Vec<usize>, FieldQuantity);

fn index_columns(cols: &[Column]) -> Result<ColumnIndex, TableProblem> {
    for (i, c) in cols.iter().enumerate() {
        if cols[..i]
            .iter()
            .any(|p| p.name.eq_ignore_ascii_case(&c.name))
        {
            return Err(TableProblem::DuplicateColumn {
                column: c.name.clone(),
            });
        }
    }
    for (i, c) in cols.iter().enumerate() {
        if let Some(p) = cols[..i]
            .iter()
            .find(|p| p.role != Role::Other && p.role == c.role)
        {
            return Err(TableProblem::SameComponentTwice {
                first: p.name.clone(),
                second: c.name.clone(),
            });
        }
    }
    let find = |role: Role| cols.iter().position(|c| c.role == role);
    let mut idx = [0usize; 6];
    for (a, name) in ["x", "y", "z"].iter().enumerate() {
        idx[a] = find(Role::Coord(a)).ok_or_else(|| TableProblem::MissingColumn {
            column: name.to_string(),
        })?;
    }
    let fields: Vec<(usize, &Column)> = cols
        .iter()
        .enumerate()
        .filter(|(_, c)| matches!(c.role, Role::Field { .. }))
        .collect();
    let Some(&(_, first)) = fields.first() else {
        return Err(TableProblem::MissingColumn {
            column: "Bx".into(),
        });
    };
    let Role::Field { quantity, .. } = first.role else {
        unreachable!("filtered on Role::Field")
    };
    if let Some((_, other)) = fields
        .iter()
        .find(|(_, c)| !matches!(c.role, Role::Field { quantity: q, .. } if q == quantity))
    {
        return Err(TableProblem::MixedQuantities {
            first: first.name.clone(),
            second: other.name.clone(),
        });
    }
    let q = format!("{quantity:?}");
    let mut imag = Vec::new();
    for (a, axis) in ["x", "y", "z"].iter().enumerate() {
        let re = find(Role::Field {
            axis: a,
            quantity,
            imaginary: false,
        });
        let im = find(Role::Field {
            axis: a,
            quantity,
            imaginary: true,
        });
        idx[3 + a] = re.ok_or_else(|| TableProblem::MissingColumn {
            column: if im.is_some() {
                format!("{q}{axis}Re")
            } else {
                format!("{q}{axis}")
            },
        })?;
        imag.extend(im);
    }
    Ok((idx, imag, quantity))
}

/// The one unit stated by the columns `which` (all that state one must agree).
fn common_unit<'c>(
    cols: &'c [Column],
    which: &[usize],
) -> Result<Option<(&'c Column, &'c str)>, TableProblem> {
    let mut found: Option<(&Column, &str)> = None;
    for &i in which {
        let c = &cols[i];
        let Some(u) = c.unit.as_deref() else { continue };
        match found {
            Some((f, fu)) if !fu.eq_ignore_ascii_case(u) => {
                return Err(TableProblem::MixedUnits {
                    first: f.name.clone(),
                    first_unit: fu.into(),
                    second: c.name.clone(),
                    second_unit: u.into(),
                });
            }
            Some(_) => {}
            None => found = Some((c, u)),
        }
    }
    Ok(found)
}

const LENGTH_UNITS: &str = "mm, cm, m, in";
const FIELD_UNITS: &str = "T, Vs/m^2, mT, G, kG, A/m, kA/m, Oe";

/// Parse a table. `length` is the caller's coordinate unit (`--units`), which must agree
/// with one the table states; without either the coordinates are metres (a warning).
pub fn parse_field_table(
    text: &str,
    origin: &str,
    length: Option<LengthUnit>,
) -> Result<FieldTable, TableError> {
    let err = |line: usize, problem: TableProblem| TableError {
        origin: origin.to_string(),
        line,
        problem: Box::new(problem),
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<&str> = text.lines().collect();
    let layout = match opera_layout(&lines, &err)? {
        Some(l) => l,
        None => generic_layout(&lines),
    };
    let header_line = layout.header.as_ref().map_or(0, |h| h.0);
    let mut warnings = Vec::new();

    // Columns and units from the header.
    let (idx, imag, quantity, names, stated_length, stated_field) = match &layout.header {
        Some((line, cols)) => {
            let (idx, imag, quantity) = index_columns(cols).map_err(|p| err(*line, p))?;
            let length_cols = common_unit(cols, &idx[..3]).map_err(|p| err(*line, p))?;
            let mut field_which = idx[3..].to_vec();
            field_which.extend(&imag);
            let field_cols = common_unit(cols, &field_which).map_err(|p| err(*line, p))?;
            let names: Vec<String> = cols.iter().map(|c| c.name.clone()).collect();
            let stated_length = length_cols.map(|(c, u)| (c.name.clone(), u.to_string(), *line));
            let stated_field = field_cols.map(|(c, u)| (c.name.clone(), u.to_string()));
            (
                idx,
                imag,
                quantity,
                Some(names),
                stated_length,
                stated_field,
            )
        }
        None => (
            [0, 1, 2, 3, 4, 5],
            Vec::new(),
            FieldQuantity::B,
            None,
            None,
            None,
        ),
    };
    let parse_length = |column: &str, unit: &str, line: usize| {
        LengthUnit::parse(unit).ok_or_else(|| {
            err(
                line,
                TableProblem::UnknownUnit {
                    column: column.into(),
                    kind: "length",
                    unit: unit.into(),
                    known: LENGTH_UNITS,
                },
            )
        })
    };
    let mut stated: Option<(LengthUnit, usize)> = None;
    if let Some((column, unit, line)) = &stated_length {
        stated = Some((parse_length(column, unit, *line)?, *line));
    }
    if let Some((line, unit)) = &layout.length_line {
        let u = parse_length("Length unit", unit, *line)?;
        if let Some((c, _)) = stated.filter(|(c, _)| *c != u) {
            return Err(err(
                *line,
                TableProblem::MixedUnits {
                    first: "x".into(),
                    first_unit: c.symbol().into(),
                    second: "Length unit".into(),
                    second_unit: u.symbol().into(),
                },
            ));
        }
        stated = Some((u, *line));
    }
    let (length_unit, length_from) = match (stated, length) {
        (Some((s, line)), Some(g)) if s != g => {
            return Err(err(
                line,
                TableProblem::UnitsContradict {
                    stated: s.symbol(),
                    given: g.symbol(),
                },
            ));
        }
        (Some((s, _)), _) => (s, UnitOrigin::Header),
        (None, Some(g)) => (g, UnitOrigin::Caller),
        (None, None) => {
            warnings.push(format!(
                "{origin}: the table states no length unit and --units was not given: coordinates read as metres"
            ));
            (LengthUnit::M, UnitOrigin::Assumed)
        }
    };
    let (field_unit, field_from) = match &stated_field {
        Some((column, unit)) => {
            let u = FieldUnit::parse(unit).ok_or_else(|| {
                err(
                    header_line,
                    TableProblem::UnknownUnit {
                        column: column.clone(),
                        kind: "field",
                        unit: unit.clone(),
                        known: FIELD_UNITS,
                    },
                )
            })?;
            if u.quantity() != quantity {
                let what = |q| match q {
                    FieldQuantity::B => "a flux density B",
                    FieldQuantity::H => "a field strength H",
                };
                return Err(err(
                    header_line,
                    TableProblem::QuantityMismatch {
                        column: column.clone(),
                        named: what(quantity),
                        unit: unit.clone(),
                        unit_quantity: what(u.quantity()),
                    },
                ));
            }
            (u, UnitOrigin::Header)
        }
        None => {
            let u = match quantity {
                FieldQuantity::B => FieldUnit::Tesla,
                FieldQuantity::H => FieldUnit::AmperePerM,
            };
            warnings.push(format!(
                "{origin}: the table states no field unit: the field columns are read as {quantity:?} in {}",
                u.symbol()
            ));
            (u, UnitOrigin::Assumed)
        }
    };
    let units = SourceUnits {
        length_unit,
        length_to_m: length_unit.metres(),
        length_from,
        field_quantity: quantity,
        field_unit,
        field_to_t: field_unit.tesla_per_unit(),
        field_from,
    };

    // The rows.
    let column_name = |c: usize| match &names {
        Some(n) => n[c].clone(),
        None => ["x", "y", "z", "Bx", "By", "Bz"]
            .get(c)
            .map_or(format!("column {}", c + 1), |s| s.to_string()),
    };
    let mut expected: Option<(usize, String)> =
        names.as_ref().map(|n| (n.len(), "the header".to_string()));
    let mut rows: Vec<(usize, [f64; 6])> = Vec::new();
    for (n, raw) in lines.iter().enumerate().skip(layout.data_start) {
        let l = raw.trim();
        if l.is_empty() || comment_text(l).is_some() {
            continue;
        }
        let Some(v) = numbers(l) else {
            return Err(err(n + 1, TableProblem::NotNumbers { text: l.into() }));
        };
        match &expected {
            Some((count, reference)) if v.len() != *count => {
                return Err(err(
                    n + 1,
                    TableProblem::RaggedRow {
                        found: v.len(),
                        expected: *count,
                        reference: reference.clone(),
                    },
                ));
            }
            Some(_) => {}
            None if v.len() < 6 => {
                return Err(err(n + 1, TableProblem::TooFewColumns { found: v.len() }));
            }
            None => expected = Some((v.len(), format!("the first data row (line {})", n + 1))),
        }
        for &c in idx.iter().chain(&imag) {
            if !v[c].is_finite() {
                return Err(err(
                    n + 1,
                    TableProblem::NonFinite {
                        column: column_name(c),
                        value: v[c],
                    },
                ));
            }
        }
        if let Some(&c) = imag.iter().find(|&&c| v[c] != 0.0) {
            return Err(err(
                n + 1,
                TableProblem::NonZeroImaginary {
                    column: column_name(c),
                    value: v[c],
                },
            ));
        }
        let mut r = [0.0; 6];
        for (k, &c) in idx.iter().enumerate() {
            let factor = if k < 3 {
                units.length_to_m
            } else {
                units.field_to_t
            };
            r[k] = v[c] * factor;
            let (bound, unit) = if k < 3 {
                (MAX_COORD_M, "m")
            } else {
                (MAX_MAP_B_T, "T")
            };
            if r[k].abs() > bound {
                return Err(err(
                    n + 1,
                    TableProblem::OutOfRange {
                        column: column_name(c),
                        value: r[k],
                        bound,
                        unit,
                    },
                ));
            }
        }
        rows.push((n + 1, r));
    }
    if rows.is_empty() {
        return Err(err(0, TableProblem::NoData));
    }
    if let Some((line, counts)) = &layout.opera_count {
        let stated: usize = counts[..3].iter().product();
        if stated != rows.len() {
            return Err(err(
                *line,
                TableProblem::OperaCount {
                    stated,
                    counts: format!("{} × {} × {}", counts[0], counts[1], counts[2]),
                    rows: rows.len(),
                },
            ));
        }
    }
    let (axes, b) = assemble_grid(&rows).map_err(|(line, p)| err(line, p))?;
    Ok(FieldTable {
        axes,
        b,
        units,
        warnings,
    })
}

/// Distinct sorted values of one coordinate, merged within `tol`, and checked to be
/// evenly spaced.
fn axis_of(
    mut v: Vec<f64>,
    tol: f64,
    axis: &'static str,
) -> Result<(f64, f64, usize), TableProblem> {
    v.sort_by(f64::total_cmp);
    let mut u: Vec<f64> = Vec::new();
    for x in v {
        if u.last().is_none_or(|&l| x - l > tol) {
            u.push(x);
        }
    }
    let n = u.len();
    if n == 1 {
        return Ok((u[0], u[0], 1));
    }
    let h = (u[n - 1] - u[0]) / (n - 1) as f64;
    for (i, x) in u.iter().enumerate() {
        if (x - (u[0] + i as f64 * h)).abs() > tol.max(1e-6 * h) {
            return Err(TableProblem::UnevenAxis {
                axis,
                value_m: *x,
                step_m: h,
            });
        }
    }
    Ok((u[0], u[n - 1], n))
}

/// Grid axes and B in C order from rows `(line, [x, y, z, Bx, By, Bz])` in SI; an error
/// carries its line (0 for the whole table).
#[allow(clippy::type_complexity)]
fn assemble_grid(
    rows: &[(usize, [f64; 6])],
) -> Result<([(f64, f64, usize); 3], Vec<Vec3>), (usize, TableProblem)> {
    let mut axes = [(0.0, 0.0, 0); 3];
    for (a, ax) in axes.iter_mut().enumerate() {
        let vals: Vec<f64> = rows.iter().map(|r| r.1[a]).collect();
        let extent = vals.iter().fold(0.0f64, |m, &x| m.max(x.abs())).max(1e-300);
        *ax = axis_of(vals, 1e-9 * extent, ["x", "y", "z"][a]).map_err(|p| (0, p))?;
    }
    let shape = [axes[0].2, axes[1].2, axes[2].2];
    let total: usize = shape.iter().product();
    let mut b = vec![Vec3::zeros(); total];
    let mut seen = vec![0usize; total];
    for (line, r) in rows {
        let mut ijk = [0usize; 3];
        for a in 0..3 {
            let (s, e, n) = axes[a];
            ijk[a] = if n == 1 {
                0
            } else {
                ((r[a] - s) / ((e - s) / (n - 1) as f64)).round() as usize
            };
        }
        let idx = (ijk[0] * shape[1] + ijk[1]) * shape[2] + ijk[2];
        if seen[idx] != 0 {
            return Err((
                *line,
                TableProblem::DuplicateNode {
                    first_line: seen[idx],
                },
            ));
        }
        seen[idx] = *line;
        b[idx] = Vec3::new(r[3], r[4], r[5]);
    }
    if let Some(missing) = seen.iter().position(|&l| l == 0) {
        let ijk = [
            missing / (shape[1] * shape[2]),
            (missing / shape[2]) % shape[1],
            missing % shape[2],
        ];
        let c = |a: usize| {
            let (s, e, n) = axes[a];
            if n == 1 {
                s
            } else {
                s + (e - s) * ijk[a] as f64 / (n - 1) as f64
            }
        };
        return Err((
            0,
            TableProblem::MissingNode {
                rows: rows.len(),
                nx: shape[0],
                ny: shape[1],
                nz: shape[2],
                node_m: [c(0), c(1), c(2)],
            },
        ));
    }
    Ok((axes, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(text: &str, length: Option<LengthUnit>) -> (usize, TableProblem) {
        let e = parse_field_table(text, "t", length).unwrap_err();
        (e.line, *e.problem)
    }

    /// A 2×2×2 grid at `0`/`step` with B (or H) = `(i, j, k)` + `offset`, rows as `fmt` writes
    /// them.
    fn cube(step: f64, fmt: impl Fn([f64; 3], [f64; 3]) -> String) -> String {
        let mut s = String::new();
        for i in 0..2 {
            for j in 0..2 {
                for k in 0..2 {
                    let p = [i as f64 * step, j as f64 * step, k as f64 * step];
                    s += &fmt(p, [i as f64 + 1.0, j as f64 + 2.0, k as f64 + 3.0]);
                }
            }
        }
        s
    }

    #[test]
    fn cst_style_shuffled_rows_in_mm() {
        let mut text =
            String::from("x [mm]  y [mm]  z [mm]  Bx [T]  By [T]  Bz [T]\n-----------------\n");
        let mut rows = Vec::new();
        for i in 0..3 {
            for j in 0..2 {
                for k in 0..4 {
                    let (x, y, z) = (i as f64 * 10.0 - 10.0, j as f64 * 5.0, k as f64 * 2.0);
                    rows.push(format!("{x} {y} {z} {} {} {}\n", x * 0.1, y, z + 100.0 * x));
                }
            }
        }
        rows.reverse();
        rows.swap(3, 17);
        text.extend(rows);
        let t = parse_field_table(&text, "t.txt", None).unwrap();
        assert_eq!(t.axes[0], (-0.01, 0.01, 3));
        assert_eq!(t.axes[2].2, 4);
        let idx = (2 * 2 + 1) * 4 + 3; // x = +10 mm, y = 5 mm, z = 6 mm
        assert_eq!(t.b[idx], Vec3::new(1.0, 5.0, 6.0 + 1000.0));
        assert_eq!(t.units.length_from, UnitOrigin::Header);
        assert!(t.warnings.is_empty());
        // The same unit given by the caller is no contradiction.
        assert!(parse_field_table(&text, "t.txt", Some(LengthUnit::Mm)).is_ok());
    }

    #[test]
    fn cst_h_field_with_re_im_pairs_becomes_mu0_h() {
        let head = "x [mm] y [mm] z [mm] HxRe [A/m] HxIm [A/m] HyRe [A/m] HyIm [A/m] HzRe [A/m] HzIm [A/m]\n---\n";
        let body = cube(10.0, |p, h| {
            format!(
                "{} {} {} {} 0 {} 0 {} 0\n",
                p[0], p[1], p[2], h[0], h[1], h[2]
            )
        });
        let t = parse_field_table(&format!("{head}{body}"), "t", None).unwrap();
        assert_eq!(t.axes[0], (0.0, 0.01, 2));
        assert_eq!(t.b[7], Vec3::new(2.0, 3.0, 4.0) * MU0);
        assert_eq!(t.units.field_quantity, FieldQuantity::H);
        assert_eq!(t.units.field_unit, FieldUnit::AmperePerM);
        let bad = body.replacen("1 0 2 0 3 0", "1 0 2 0.5 3 0", 1);
        let (line, p) = problem(&format!("{head}{bad}"), None);
        assert_eq!(line, 3);
        assert!(
            matches!(&p, TableProblem::NonZeroImaginary { column, value } if column == "HyIm" && *value == 0.5),
            "{p}"
        );
    }

    #[test]
    fn columns_by_name_in_any_order_with_extras() {
        let head = "% Model: m.mph\n% Length unit: cm\n% mf.normB (G)  Z  mf.Bz (G)  Y  X  mf.By (G)  mf.Bx (G)\n";
        let body = cube(1.0, |p, b| {
            format!("9 {} {} {} {} {} {}\n", p[2], b[2], p[1], p[0], b[1], b[0])
        });
        let t = parse_field_table(&format!("{head}{body}"), "t", None).unwrap();
        assert_eq!(t.axes[1], (0.0, 0.01, 2));
        assert_eq!(t.b[1], Vec3::new(1e-4, 2e-4, 4e-4));
        assert_eq!(t.units.field_unit, FieldUnit::Gauss);
    }

    #[test]
    fn opera_table() {
        let head = " 2 2 2 2\n 1 X [CM]\n 2 Y [CM]\n 3 Z [CM]\n 4 BX [KGAUSS]\n 5 BY [KGAUSS]\n 6 BZ [KGAUSS]\n 0\n";
        let body = cube(5.0, |p, b| {
            format!(
                "{} {} {} {}E+00 {} {}\n",
                p[0], p[1], p[2], b[0], b[1], b[2]
            )
        });
        let t = parse_field_table(&format!("{head}{body}"), "t", None).unwrap();
        assert_eq!(t.axes[2], (0.0, 0.05, 2));
        assert!((t.b[0] - Vec3::new(0.1, 0.2, 0.3)).norm() < 1e-15);
        let (line, p) = problem(
            &format!("{}{body}", head.replacen("2 2 2", "2 2 3", 1)),
            None,
        );
        assert_eq!(line, 1);
        assert!(
            matches!(
                p,
                TableProblem::OperaCount {
                    stated: 12,
                    rows: 8,
                    ..
                }
            ),
            "{p}"
        );
        let (line, p) = problem(&head.replacen(" 2 Y", " 3 Y", 1), None);
        assert_eq!(line, 3);
        assert!(matches!(p, TableProblem::OperaHeader(_)), "{p}");
    }

    #[test]
    fn units_checked_against_the_caller_and_each_other() {
        let rows = "0 0 0 1 2 3\n";
        let h = |s: &str| format!("{s}\n{rows}");
        let (line, p) = problem(
            &h("x [mm] y [mm] z [mm] Bx [T] By [T] Bz [T]"),
            Some(LengthUnit::Cm),
        );
        assert_eq!(line, 1);
        assert_eq!(
            p,
            TableProblem::UnitsContradict {
                stated: "mm",
                given: "cm"
            }
        );
        let (_, p) = problem(&h("x [mm] y [mm] z [cm] Bx [T] By [T] Bz [T]"), None);
        assert!(matches!(p, TableProblem::MixedUnits { .. }), "{p}");
        let (_, p) = problem(&h("x [mm] y [mm] z [mm] Bx [A/m] By [A/m] Bz [A/m]"), None);
        assert!(matches!(p, TableProblem::QuantityMismatch { .. }), "{p}");
        let (_, p) = problem(&h("x [mm] y [mm] z [mm] Bx [T] Hy [A/m] Bz [T]"), None);
        assert!(matches!(p, TableProblem::MixedQuantities { .. }), "{p}");
        let (_, p) = problem(&h("x [furlong] y z Bx By Bz"), None);
        assert!(
            matches!(p, TableProblem::UnknownUnit { kind: "length", .. }),
            "{p}"
        );
        let (_, p) = problem(&h("x y z Bx By Bx"), None);
        assert_eq!(
            p,
            TableProblem::DuplicateColumn {
                column: "Bx".into()
            }
        );
        let (_, p) = problem(
            &h("% X Y Z mf.Bx (T) @ t=0 mf.By (T) @ t=0 mf.Bz (T) @ t=0 mf.Bx (T) @ t=1"),
            None,
        );
        assert_eq!(
            p,
            TableProblem::SameComponentTwice {
                first: "mf.Bx @ t=0".into(),
                second: "mf.Bx @ t=1".into()
            }
        );
        let (_, p) = problem(&h("x y z Bx By"), None);
        assert_eq!(
            p,
            TableProblem::MissingColumn {
                column: "Bz".into()
            }
        );
        let (_, p) = problem(
            &h("% Length unit: mm\n% x (cm) y (cm) z (cm) Bx By Bz"),
            None,
        );
        assert!(matches!(p, TableProblem::MixedUnits { .. }), "{p}");
        // Stated nowhere: metres and tesla, with a warning for each.
        let t = parse_field_table(&format!("\u{feff}{rows}"), "t", None).unwrap();
        assert_eq!(t.units.length_from, UnitOrigin::Assumed);
        assert_eq!(t.warnings.len(), 2, "{:?}", t.warnings);
        let t = parse_field_table(rows, "t", Some(LengthUnit::In)).unwrap();
        assert_eq!(t.units.length_from, UnitOrigin::Caller);
        assert_eq!(t.units.length_to_m, 0.0254);
    }

    #[test]
    fn field_units_convert_to_tesla() {
        for (u, t) in [
            ("Vs/m^2", 1.0),
            ("mT", 1e-3),
            ("GAUSS", 1e-4),
            ("kG", 0.1),
            ("kA/m", 1e3 * MU0),
            ("Oe", 1e-4),
        ] {
            let f = FieldUnit::parse(u).unwrap();
            assert!((f.tesla_per_unit() - t).abs() <= 1e-15 * t, "{u}");
        }
        assert_eq!(FieldUnit::parse("furlong"), None);
    }

    #[test]
    fn bad_tables_name_the_problem() {
        let e = parse_field_table("0 0 0 1 2 3\n1 0 0 1 2\n", "t", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("t:2") && e.contains("5 columns"), "{e}");
        let (line, p) = problem("x y z Bx By Bz\n0 0 0 1 2 3 4\n", None);
        assert_eq!(line, 2);
        assert!(
            matches!(
                p,
                TableProblem::RaggedRow {
                    found: 7,
                    expected: 6,
                    ..
                }
            ),
            "{p}"
        );
        let e = parse_field_table(
            "0 0 0 1 2 3\n1 0 0 1 2 3\n0 0 0 1 1 1\n3 0 0 1 1 1\n",
            "t",
            None,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("evenly spaced"), "{e}");
        let e = parse_field_table("0 0 0 1 2 3\n1 0 0 1 2 3\n0 1 0 1 1 1\n", "t", None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("do not fill"), "{e}");
        let (line, p) = problem("0 0 0 1 2 3\n1 0 0 1 2 3\n1 0 0 1 2 3\n0 0 0 1 1 1\n", None);
        assert!(line == 3 || line == 4);
        assert!(matches!(p, TableProblem::DuplicateNode { .. }), "{p}");
        assert_eq!(problem("header only\n", None).1, TableProblem::NoData);
        let (_, p) = problem("0 0 0 1 2 3\n0 0 2e6 1 2 3\n", None);
        assert!(
            matches!(&p, TableProblem::OutOfRange { column, unit: "m", .. } if column == "z"),
            "{p}"
        );
        let (_, p) = problem("0 0 0 1 2e300 3\n", None);
        assert!(
            matches!(&p, TableProblem::OutOfRange { column, unit: "T", .. } if column == "By"),
            "{p}"
        );
        let (_, p) = problem("0 0 0 1 nan 3\n", None);
        assert!(
            matches!(&p, TableProblem::NonFinite { column, .. } if column == "By"),
            "{p}"
        );
        let (line, p) = problem("0 0 0 1 2 3\nx 0 0 1 2 3\n", None);
        assert_eq!(line, 2);
        assert!(matches!(p, TableProblem::NotNumbers { .. }), "{p}");
    }
}
