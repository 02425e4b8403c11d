//! Motor magnetic model files (TOML), written by `fluxmap dipole-fit --model-out` and read
//! by the blimp simulation (SPEC §5.3: one dipole pair per motor).
//!
//! ```toml
//! # fluxmap motor magnetic model (from dipole-fit of sweep.csv)
//! [motor]
//! method = "least-squares"   # or "thesis"
//! source = "sweep.csv"       # optional: the sweep it was fitted to
//! m1_Am2 = 1.7642            # permanent rotor moment ⊥ motor axis, A·m²
//! m2_Am2 = 2.1031            # induced cover moment along the axis at field_T, A·m²
//! offset_deg = 0.0           # rotor moment offset δ from the perpendicular, degrees
//! field_T = 0.3              # field of m2_Am2, T (> 0)
//! flip_width = 0.0           # w of s = tanh(cos θ / w); 0 = the thesis's hard flip
//!
//! [[motor.m2_vs_field]]      # optional, fields strictly increasing
//! field_T = 0.1
//! m2_Am2 = 0.9
//!
//! [motor.m2_law]             # optional: m2(B) = m2_sat_Am2 · tanh(B / b_sat_T)
//! m2_sat_Am2 = 2.6
//! b_sat_T = 0.2
//! ```
//!
//! Meaning (SPEC §4.2, [`crate::magnet::model`]): with motor axis â and field B, the rotor
//! carries m1 perpendicular to â, turning with the rotor (δ from the perpendicular); the
//! cover carries m2(|B|) · s · â with s = tanh((â·B̂)/w), the sign of â·B̂ for w = 0. The
//! torque in a uniform field in the sweep plane is τ = B m1 sin(θ − 90° + δ) +
//! B m2 s(θ) sin θ. [`MotorModel::m2_at`] gives m2 at any field.
//!
//! Unknown keys, values outside the ranges below and a non-increasing table are errors
//! naming the key and line. Valid ranges (inclusive): moments `m1_Am2`, `m2_Am2`,
//! `m2_sat_Am2` and the table's `m2_Am2` |m| ≤ 1e6 A·m²; fields `field_T`, `b_sat_T` and the
//! table's `field_T` (0, 1e4] T; `offset_deg` [-180, 180] °; `flip_width` [0, 1e6].

use std::io::Write;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::io::formats::atomic::{AtomicFile, Staged};
use crate::io::formats::toml_diag::{self, Diag, Limits, TomlError};
use crate::magnet::{M2Law, TorqueModel};

/// How the model was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum FitMethod {
    /// The thesis procedure (SPEC §4.3).
    #[serde(rename = "thesis")]
    Thesis,
    /// The least-squares fit of the smooth-flip model.
    #[serde(rename = "least-squares")]
    LeastSquares,
}

impl FitMethod {
    /// The name used in the file.
    pub fn name(self) -> &'static str {
        match self {
            FitMethod::Thesis => "thesis",
            FitMethod::LeastSquares => "least-squares",
        }
    }
}

/// A motor magnetic model (see the module docs for the meaning of each field).
#[derive(Debug, Clone, PartialEq)]
pub struct MotorModel {
    /// How it was obtained.
    pub method: FitMethod,
    /// The sweep it was fitted to.
    pub source: Option<String>,
    /// Rotor moment m1, A·m².
    pub m1_am2: f64,
    /// Cover moment m2 at `field_t`, A·m².
    pub m2_am2: f64,
    /// Rotor offset δ, degrees.
    pub offset_deg: f64,
    /// Field of `m2_am2`, T.
    pub field_t: f64,
    /// Flip width w (0 = hard flip).
    pub flip_width: f64,
    /// (B, m2) pairs, T and A·m², fields strictly increasing.
    pub m2_vs_field: Vec<(f64, f64)>,
    /// The fitted m2(B) law, if any.
    pub m2_law: Option<M2Law>,
}

impl MotorModel {
    /// The field-independent torque parameters.
    pub fn torque_model(&self) -> TorqueModel {
        TorqueModel {
            m1_am2: self.m1_am2,
            offset_deg: self.offset_deg,
            flip_width: self.flip_width,
        }
    }

    /// Induced moment m2 at field magnitude `field_t` (T), A·m²: the law if there is one;
    /// otherwise linear interpolation through (0, 0) (an unmagnetised cover at B = 0), the
    /// table and (field_T, m2_Am2), held at the last value beyond the largest field.
    pub fn m2_at(&self, field_t: f64) -> f64 {
        if let Some(law) = &self.m2_law {
            return law.m2_at(field_t);
        }
        let mut pts: Vec<(f64, f64)> = vec![(0.0, 0.0)];
        pts.extend(self.m2_vs_field.iter().copied());
        if !self
            .m2_vs_field
            .iter()
            .any(|&(b, _)| (b - self.field_t).abs() <= 1e-12 * b)
        {
            pts.push((self.field_t, self.m2_am2));
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let b = field_t.abs();
        match pts.iter().position(|&(x, _)| x >= b) {
            None => pts[pts.len() - 1].1,
            Some(0) => pts[0].1,
            Some(i) => {
                let ((x0, y0), (x1, y1)) = (pts[i - 1], pts[i]);
                y0 + (y1 - y0) * (b - x0) / (x1 - x0)
            }
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    motor: RawMotor,
}

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMotor {
    method: FitMethod,
    source: Option<String>,
    #[serde(rename = "m1_Am2")]
    m1: S<f64>,
    #[serde(rename = "m2_Am2")]
    m2: S<f64>,
    offset_deg: S<f64>,
    #[serde(rename = "field_T")]
    field: S<f64>,
    flip_width: S<f64>,
    #[serde(default)]
    m2_vs_field: Vec<RawPoint>,
    m2_law: Option<RawLaw>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPoint {
    #[serde(rename = "field_T")]
    field: S<f64>,
    #[serde(rename = "m2_Am2")]
    m2: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLaw {
    #[serde(rename = "m2_sat_Am2")]
    m2_sat: S<f64>,
    #[serde(rename = "b_sat_T")]
    b_sat: S<f64>,
}

const MOMENT_AM2: Limits = Limits::magnitude(1e6, "A·m²");
const FIELD_T: Limits = Limits::positive(1e4, "T");
const OFFSET_DEG: Limits = Limits::magnitude(180.0, "°");
const FLIP_WIDTH: Limits = Limits::closed(0.0, 1e6, "");

/// Parse a motor model from TOML text; `origin` names the file in messages.
pub fn parse_motor_model(text: &str, origin: &str) -> Result<MotorModel, TomlError> {
    let raw: RawFile = toml_diag::from_str(text, origin)?;
    let d = Diag { text, origin };
    let m = raw.motor;
    let k = |f: &str| format!("motor.{f}");
    let offset_deg = d.within(k("offset_deg"), &m.offset_deg, OFFSET_DEG)?;
    let flip_width = d.within(k("flip_width"), &m.flip_width, FLIP_WIDTH)?;
    let mut m2_vs_field: Vec<(f64, f64)> = Vec::with_capacity(m.m2_vs_field.len());
    for (i, p) in m.m2_vs_field.iter().enumerate() {
        let kp = |f: &str| format!("motor.m2_vs_field[{i}].{f}");
        let b = d.within(kp("field_T"), &p.field, FIELD_T)?;
        if let Some(&(prev, _)) = m2_vs_field.last()
            && b <= prev
        {
            return Err(d.invalid(
                kp("field_T"),
                p.field.span(),
                format!("fields must increase (got {b} after {prev})"),
            ));
        }
        m2_vs_field.push((b, d.within(kp("m2_Am2"), &p.m2, MOMENT_AM2)?));
    }
    let m2_law = match &m.m2_law {
        None => None,
        Some(l) => Some(M2Law {
            m2_sat_am2: d.within(k("m2_law.m2_sat_Am2"), &l.m2_sat, MOMENT_AM2)?,
            b_sat_t: d.within(k("m2_law.b_sat_T"), &l.b_sat, FIELD_T)?,
        }),
    };
    Ok(MotorModel {
        method: m.method,
        source: m.source,
        m1_am2: d.within(k("m1_Am2"), &m.m1, MOMENT_AM2)?,
        m2_am2: d.within(k("m2_Am2"), &m.m2, MOMENT_AM2)?,
        offset_deg,
        field_t: d.within(k("field_T"), &m.field, FIELD_T)?,
        flip_width,
        m2_vs_field,
        m2_law,
    })
}

/// Read and validate a motor model file.
pub fn load_motor_model(path: &Path) -> Result<MotorModel, TomlError> {
    let text = toml_diag::read_text(path)?;
    parse_motor_model(&text, &path.display().to_string())
}

/// The model as TOML text (numbers in shortest round-trip form).
pub fn format_motor_model(m: &MotorModel) -> String {
    let quoted = |s: &str| toml::Value::String(s.to_string()).to_string();
    let mut t = format!(
        "# fluxmap motor magnetic model (from dipole-fit of {})\n[motor]\nmethod = {}\n",
        m.source.as_deref().map_or("a torque sweep".into(), quoted),
        quoted(m.method.name())
    );
    if let Some(s) = &m.source {
        t += &format!("source = {}\n", quoted(s));
    }
    t += &format!(
        "m1_Am2 = {:?}        # permanent rotor moment perpendicular to the motor axis, A m^2\n\
         m2_Am2 = {:?}        # induced cover moment along the axis at field_T, A m^2\n\
         offset_deg = {:?}    # rotor moment offset from the perpendicular, degrees\n\
         field_T = {:?}\n\
         flip_width = {:?}    # w of s = tanh(cos(theta) / w); 0 = hard sign flip\n",
        m.m1_am2, m.m2_am2, m.offset_deg, m.field_t, m.flip_width
    );
    for &(b, m2) in &m.m2_vs_field {
        t += &format!("\n[[motor.m2_vs_field]]\nfield_T = {b:?}\nm2_Am2 = {m2:?}\n");
    }
    if let Some(l) = &m.m2_law {
        t += &format!(
            "\n[motor.m2_law]           # m2(B) = m2_sat_Am2 * tanh(B / b_sat_T)\nm2_sat_Am2 = {:?}\nb_sat_T = {:?}\n",
            l.m2_sat_am2, l.b_sat_t
        );
    }
    t
}

/// Write the model to `path`'s temporary; returns the complete file for
/// [`commit_all`](crate::io::formats::atomic::commit_all) (or [`Staged::commit`] alone).
pub fn write_motor_model(path: &Path, m: &MotorModel) -> std::io::Result<Staged> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(format_motor_model(m).as_bytes())?;
    f.stage()
}
