//! Source-model TOML files (`fields/*.toml`, issue 2 / SPEC §2, §6).
//!
//! ```toml
//! [[solenoid]]                 # thick finite solenoid, uniform azimuthal current density
//! name = "main"
//! center = [0.0, 0.0, 0.0]     # m, FCC frame
//! axis = [0.0, 0.0, 1.0]       # any direction; normalised
//! inner_radius = 5.45          # m
//! outer_radius = 6.00
//! length = 19.0
//! current_density = 6.757259e6 # A/m²; OR central_field = 4.0 (T, this coil alone)
//! [[loop]]       # name?, center, axis, radius, current (A)
//! [[polyline]]   # name?, points = [[x,y,z], ...], current (A), closed = true|false
//! [[dipole]]     # name?, position, moment = [mx, my, mz] (A·m²)
//! [uniform]      # field = [Bx, By, Bz] (T)
//! ```
//!
//! Every problem is reported with the key and the 1-based line it is on: unknown or missing
//! keys, non-finite numbers, zero-length axes, `inner_radius ≥ outer_radius`, `length ≤ 0`,
//! both or neither of `current_density` / `central_field`, polylines with fewer than two
//! points or zero-length segments.

use serde::Deserialize;
use toml::Spanned;

use crate::io::toml_diag::{self, Diag, TomlError};
use crate::math::Vec3;
use crate::sources::{CircularLoop, PointDipole, Polyline, SourceModel, ThickSolenoid};

/// The FCC-hh baseline detector magnet (`fields/fcc-hh.toml`), built into the binary so
/// that `fluxmap fieldmap` works with no arguments.
pub const FCC_HH_TOML: &str = include_str!("../../fields/fcc-hh.toml");

/// An error in a source file: [`TomlError`] names the file, line and key.
pub type SourceTomlError = TomlError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    solenoid: Vec<RawSolenoid>,
    #[serde(default, rename = "loop")]
    loops: Vec<RawLoop>,
    #[serde(default)]
    polyline: Vec<RawPolyline>,
    #[serde(default)]
    dipole: Vec<RawDipole>,
    uniform: Option<RawUniform>,
}

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolenoid {
    name: Option<String>,
    center: S<[f64; 3]>,
    axis: S<[f64; 3]>,
    inner_radius: S<f64>,
    outer_radius: S<f64>,
    length: S<f64>,
    current_density: Option<S<f64>>,
    central_field: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLoop {
    name: Option<String>,
    center: S<[f64; 3]>,
    axis: S<[f64; 3]>,
    radius: S<f64>,
    current: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPolyline {
    name: Option<String>,
    points: S<Vec<[f64; 3]>>,
    current: S<f64>,
    #[serde(default)]
    closed: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDipole {
    name: Option<String>,
    position: S<[f64; 3]>,
    moment: S<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUniform {
    field: S<[f64; 3]>,
}

/// [`Diag`] plus the vector checks of source files.
struct Checker<'a>(Diag<'a>);

impl<'a> std::ops::Deref for Checker<'a> {
    type Target = Diag<'a>;
    fn deref(&self) -> &Diag<'a> {
        &self.0
    }
}

impl Checker<'_> {
    fn vec3(&self, key: String, v: &S<[f64; 3]>) -> Result<Vec3, SourceTomlError> {
        let a = v.get_ref();
        if a.iter().all(|x| x.is_finite()) {
            Ok(Vec3::new(a[0], a[1], a[2]))
        } else {
            Err(self.invalid(key, v.span(), format!("{a:?} has a non-finite component")))
        }
    }

    fn unit_axis(&self, key: String, v: &S<[f64; 3]>) -> Result<Vec3, SourceTomlError> {
        let a = self.vec3(key.clone(), v)?;
        let n = a.norm();
        if n > 0.0 && n.is_finite() {
            Ok(a / n)
        } else {
            Err(self.invalid(key, v.span(), "axis has zero length"))
        }
    }
}

/// Parse a source model from TOML text; `origin` names the file in messages.
pub fn parse_source_model(text: &str, origin: &str) -> Result<SourceModel, SourceTomlError> {
    let raw: RawFile = toml_diag::from_str(text, origin)?;
    let c = Checker(Diag { text, origin });
    let mut model = SourceModel::default();

    for (i, s) in raw.solenoid.iter().enumerate() {
        let k = |f: &str| format!("solenoid[{i}].{f}");
        let center = c.vec3(k("center"), &s.center)?;
        let axis = c.unit_axis(k("axis"), &s.axis)?;
        let r_in = c.positive(k("inner_radius"), &s.inner_radius)?;
        let r_out = c.positive(k("outer_radius"), &s.outer_radius)?;
        if r_in >= r_out {
            return Err(c.invalid(
                k("inner_radius"),
                s.inner_radius.span(),
                format!("inner_radius {r_in} must be < outer_radius {r_out}"),
            ));
        }
        let length = c.positive(k("length"), &s.length)?;
        let current_density = match (&s.current_density, &s.central_field) {
            (Some(j), None) => c.finite(k("current_density"), j)?,
            (None, Some(b)) => {
                let b0 = c.finite(k("central_field"), b)?;
                ThickSolenoid::current_density_for_central_field(r_in, r_out, length, b0)
            }
            (Some(j), Some(_)) => {
                return Err(c.invalid(
                    k("current_density"),
                    j.span(),
                    "give exactly one of `current_density` and `central_field`, not both",
                ));
            }
            (None, None) => {
                return Err(c.invalid(
                    k("current_density"),
                    s.length.span(),
                    "missing: give exactly one of `current_density` (A/m²) and `central_field` (T)",
                ));
            }
        };
        model.solenoids.push(ThickSolenoid {
            name: s.name.clone().unwrap_or_else(|| format!("solenoid[{i}]")),
            center,
            axis,
            inner_radius: r_in,
            outer_radius: r_out,
            length,
            current_density,
        });
    }

    for (i, l) in raw.loops.iter().enumerate() {
        let k = |f: &str| format!("loop[{i}].{f}");
        model.loops.push(CircularLoop {
            name: l.name.clone().unwrap_or_else(|| format!("loop[{i}]")),
            center: c.vec3(k("center"), &l.center)?,
            axis: c.unit_axis(k("axis"), &l.axis)?,
            radius: c.positive(k("radius"), &l.radius)?,
            current: c.finite(k("current"), &l.current)?,
        });
    }

    for (i, p) in raw.polyline.iter().enumerate() {
        let k = |f: &str| format!("polyline[{i}].{f}");
        let pts = p.points.get_ref();
        if pts.len() < 2 {
            return Err(c.invalid(
                k("points"),
                p.points.span(),
                "a polyline needs at least two points",
            ));
        }
        let mut points = Vec::with_capacity(pts.len());
        for (j, a) in pts.iter().enumerate() {
            if !a.iter().all(|x| x.is_finite()) {
                return Err(c.invalid(
                    format!("polyline[{i}].points[{j}]"),
                    p.points.span(),
                    "non-finite coordinate",
                ));
            }
            points.push(Vec3::new(a[0], a[1], a[2]));
        }
        let n = points.len();
        let segments = if p.closed { n } else { n - 1 };
        for j in 0..segments {
            if (points[(j + 1) % n] - points[j]).norm() == 0.0 {
                return Err(c.invalid(
                    format!("polyline[{i}].points[{}]", (j + 1) % n),
                    p.points.span(),
                    format!("repeats point {j}: zero-length segment"),
                ));
            }
        }
        model.polylines.push(Polyline {
            name: p.name.clone().unwrap_or_else(|| format!("polyline[{i}]")),
            points,
            current: c.finite(k("current"), &p.current)?,
            closed: p.closed,
        });
    }

    for (i, d) in raw.dipole.iter().enumerate() {
        let k = |f: &str| format!("dipole[{i}].{f}");
        model.dipoles.push(PointDipole {
            name: d.name.clone().unwrap_or_else(|| format!("dipole[{i}]")),
            position: c.vec3(k("position"), &d.position)?,
            moment: c.vec3(k("moment"), &d.moment)?,
        });
    }

    if let Some(u) = &raw.uniform {
        model.uniform = c.vec3("uniform.field".into(), &u.field)?;
    }
    Ok(model)
}

/// Read and parse a source model file.
pub fn load_source_model(path: &std::path::Path) -> Result<(SourceModel, String), SourceTomlError> {
    let origin = path.display().to_string();
    let text = toml_diag::read_text(path)?;
    let model = parse_source_model(&text, &origin)?;
    Ok((model, text))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse_source_model(text, "t.toml").unwrap_err().to_string()
    }

    const GOOD: &str = "[[solenoid]]\nname = \"main\"\ncenter = [0.0, 0.0, 0.0]\naxis = [0.0, 0.0, 2.0]\n\
        inner_radius = 5.45\nouter_radius = 6.0\nlength = 19.0\ncurrent_density = 6.757259e6\n";

    #[test]
    fn parses_and_normalises_axis() {
        let m = parse_source_model(GOOD, "t.toml").unwrap();
        assert_eq!(m.solenoids.len(), 1);
        assert_eq!(m.solenoids[0].axis, Vec3::z());
        assert_eq!(m.solenoids[0].name, "main");
    }

    #[test]
    fn built_in_fcc_hh_parses() {
        let m = parse_source_model(FCC_HH_TOML, "fcc-hh.toml").unwrap();
        assert_eq!(m.solenoids.len(), 3);
    }

    #[test]
    fn unknown_key_names_key_and_line() {
        let e = err(&format!("{GOOD}colour = \"red\"\n"));
        assert!(e.contains("t.toml:9") && e.contains("colour"), "{e}");
    }

    #[test]
    fn missing_key_is_named() {
        let e = err(&GOOD.replace("length = 19.0\n", ""));
        assert!(e.contains("length"), "{e}");
    }

    #[test]
    fn geometric_errors_name_key_and_line() {
        let e = err(&GOOD.replace("inner_radius = 5.45", "inner_radius = 6.5"));
        assert!(
            e.contains("t.toml:5") && e.contains("solenoid[0].inner_radius"),
            "{e}"
        );
        let e = err(&GOOD.replace("length = 19.0", "length = 0.0"));
        assert!(
            e.contains("t.toml:7") && e.contains("length") && e.contains("> 0"),
            "{e}"
        );
        let e = err(&GOOD.replace("[0.0, 0.0, 2.0]", "[0.0, 0.0, 0.0]"));
        assert!(e.contains("t.toml:4") && e.contains("zero length"), "{e}");
        let e = err(&GOOD.replace("length = 19.0", "length = inf"));
        assert!(e.contains("finite"), "{e}");
        let e = err(&GOOD.replace("current_density = 6.757259e6", "central_field = nan"));
        assert!(e.contains("central_field") && e.contains("finite"), "{e}");
    }

    #[test]
    fn exactly_one_of_current_density_and_central_field() {
        let e = err(&format!("{GOOD}central_field = 4.0\n"));
        assert!(e.contains("exactly one"), "{e}");
        let e = err(&GOOD.replace("current_density = 6.757259e6\n", ""));
        assert!(e.contains("exactly one"), "{e}");
    }

    #[test]
    fn polyline_checks() {
        let e = err("[[polyline]]\npoints = [[0.0,0.0,0.0]]\ncurrent = 1.0\n");
        assert!(e.contains("at least two"), "{e}");
        let e = err("[[polyline]]\npoints = [[0.0,0.0,0.0],[0.0,0.0,0.0]]\ncurrent = 1.0\n");
        assert!(e.contains("zero-length"), "{e}");
        let m = parse_source_model(
            "[[polyline]]\npoints = [[0.0,0.0,0.0],[1.0,0.0,0.0],[1.0,1.0,0.0]]\ncurrent = 2.0\nclosed = true\n\
             [[dipole]]\nposition=[1.0,2.0,3.0]\nmoment=[0.0,0.0,1.0]\n[uniform]\nfield=[0.0,0.1,0.0]\n",
            "t.toml",
        )
        .unwrap();
        assert!(m.polylines[0].closed);
        assert_eq!(m.uniform, Vec3::new(0.0, 0.1, 0.0));
        assert_eq!(m.dipoles[0].name, "dipole[0]");
    }
}
