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
//! [[cuboid]]     # name?, position (m), dimensions = [lx, ly, lz] (full sides, m),
//!                # polarization = [Jx, Jy, Jz] (T, local frame), orientation?
//! [[cylinder]]   # name?, position, diameter, height (m; axis = local z), polarization,
//!                # orientation?
//! [[sphere]]     # name?, position, diameter, polarization, orientation?
//! ```
//!
//! Magnet orientation (optional, default identity; at most one of the two keys): the rotation
//! `R` taking local to model components (`p_model = position + R p_local`; its columns are
//! the magnet's axes in the model frame, magpylib's convention), given as
//! `rotation = [[R00, R01, R02], [R10, R11, R12], [R20, R21, R22]]` (rows of R; orthonormal
//! to 1e-9 in every entry of `RᵀR − I`, determinant +1 to 1e-9) or
//! `quaternion = [w, x, y, z]` (scalar first; normalised on reading, so any finite non-zero
//! quaternion is accepted). The polarization `J = μ0 M` is given in the local frame and turns
//! with the magnet.
//!
//! Every problem is reported with the key and the 1-based line it is on: unknown or missing
//! keys, arrays of the wrong length (short or long), values outside the ranges below,
//! zero-length axes, `inner_radius ≥ outer_radius`, both or neither of `current_density` /
//! `central_field`, polylines with fewer than two points or zero-length segments, and a file
//! that defines no source at all.
//!
//! Valid ranges (inclusive; chosen so that every field and gradient the kernels compute from
//! the file stays finite — B ≲ μ0·I/length ≈ 1e15 T at the extremes — not to match any
//! shipped file):
//!
//! | key | range |
//! |---|---|
//! | `center`, `position`, `points[i]` components | \|x\| ≤ 1e6 m |
//! | `inner_radius`, `outer_radius`, `length`, `radius` | 1e-9 m ≤ value ≤ 1e6 m |
//! | `axis` components | finite, not all zero (normalised without overflow) |
//! | `current_density` (given or derived from `central_field`) | \|J\| ≤ 1e15 A/m² |
//! | `central_field`, `uniform.field` components | \|B\| ≤ 1e4 T |
//! | `current` | \|I\| ≤ 1e12 A |
//! | `moment` components | \|m\| ≤ 1e12 A·m² |
//! | `dimensions` components, `diameter`, `height` (magnets) | 1e-9 m ≤ value ≤ 1e6 m |
//! | `polarization` components and \|J\| (magnets) | ≤ 100 T |
//! | `rotation` entries | finite; orthonormal to 1e-9, det +1 to 1e-9 |
//! | `quaternion` components | finite, not all zero (normalised without overflow) |

use serde::Deserialize;
use toml::Spanned;

use crate::io::formats::toml_diag::{self, Diag, Exact, Limits, TomlError};
use crate::math::{Mat3, Vec3};
use crate::sources::{
    CircularLoop, CuboidMagnet, CylinderMagnet, PointDipole, Polyline, SourceModel, SphereMagnet,
    ThickSolenoid,
};

/// The FCC-hh baseline detector magnet (`fields/fcc-hh.toml`), built into the binary so
/// that `fluxmap fieldmap` works with no arguments.
pub const FCC_HH_TOML: &str = include_str!("../../../fields/fcc-hh.toml");

/// An error in a source file: [`TomlError`] names the file, line and key.
pub type SourceTomlError = TomlError;

/// Positions and vertex coordinates (m).
const POSITION_M: Limits = Limits::magnitude(1e6, "m");
/// Radii and lengths (m).
const SIZE_M: Limits = Limits::closed(1e-9, 1e6, "m");
/// Azimuthal current density (A/m²).
const CURRENT_DENSITY: Limits = Limits::magnitude(1e15, "A/m²");
/// Central and uniform fields (T).
const FIELD_T: Limits = Limits::magnitude(1e4, "T");
/// Filament currents (A).
const CURRENT_A: Limits = Limits::magnitude(1e12, "A");
/// Dipole moment components (A·m²).
const MOMENT: Limits = Limits::magnitude(1e12, "A·m²");
/// Magnet polarization components and magnitude (T).
const POLARIZATION_T: Limits = Limits::magnitude(100.0, "T");
/// Tolerance of a magnet's `rotation` matrix: orthonormality and determinant.
const ROTATION_TOL: f64 = 1e-9;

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
    #[serde(default)]
    cuboid: Vec<RawCuboid>,
    #[serde(default)]
    cylinder: Vec<RawCylinder>,
    #[serde(default)]
    sphere: Vec<RawSphere>,
}

type S<T> = Spanned<T>;
/// A spanned `[x, y, z]` of exactly three numbers.
type V3 = S<Exact<f64, 3>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolenoid {
    name: Option<String>,
    center: V3,
    axis: V3,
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
    center: V3,
    axis: V3,
    radius: S<f64>,
    current: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPolyline {
    name: Option<String>,
    points: S<Vec<Exact<f64, 3>>>,
    current: S<f64>,
    #[serde(default)]
    closed: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDipole {
    name: Option<String>,
    position: V3,
    moment: V3,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCuboid {
    name: Option<String>,
    position: V3,
    dimensions: V3,
    polarization: V3,
    rotation: Option<S<Exact<Exact<f64, 3>, 3>>>,
    quaternion: Option<S<Exact<f64, 4>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCylinder {
    name: Option<String>,
    position: V3,
    diameter: S<f64>,
    height: S<f64>,
    polarization: V3,
    rotation: Option<S<Exact<Exact<f64, 3>, 3>>>,
    quaternion: Option<S<Exact<f64, 4>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSphere {
    name: Option<String>,
    position: V3,
    diameter: S<f64>,
    polarization: V3,
    rotation: Option<S<Exact<Exact<f64, 3>, 3>>>,
    quaternion: Option<S<Exact<f64, 4>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawUniform {
    field: V3,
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
    /// A vector whose every component lies in `lim` (the message names the component).
    fn vec3(&self, key: String, v: &V3, lim: Limits) -> Result<Vec3, SourceTomlError> {
        self.vec3_at(key, v.span(), v.get_ref(), lim)
    }

    fn vec3_at(
        &self,
        key: String,
        span: std::ops::Range<usize>,
        a: &[f64; 3],
        lim: Limits,
    ) -> Result<Vec3, SourceTomlError> {
        let c = |i: usize| self.within_at(format!("{key}[{i}]"), span.clone(), a[i], lim);
        Ok(Vec3::new(c(0)?, c(1)?, c(2)?))
    }

    /// The unit vector along `v`: any finite, non-zero components. Scaled by the largest
    /// component first, so that huge components (1e308) normalise instead of overflowing.
    fn unit_axis(&self, key: String, v: &V3) -> Result<Vec3, SourceTomlError> {
        let a = v.get_ref();
        if let Some(i) = a.iter().position(|x| !x.is_finite()) {
            return Err(self.invalid(
                format!("{key}[{i}]"),
                v.span(),
                format!("{} is not a finite number", a[i]),
            ));
        }
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if scale == 0.0 {
            return Err(self.invalid(key, v.span(), "axis has zero length"));
        }
        let s = Vec3::new(a[0] / scale, a[1] / scale, a[2] / scale);
        Ok(s / s.norm())
    }

    /// A magnet's polarization: components and magnitude within [`POLARIZATION_T`].
    fn polarization(&self, key: String, v: &V3) -> Result<Vec3, SourceTomlError> {
        let j = self.vec3(key.clone(), v, POLARIZATION_T)?;
        self.within_at(key, v.span(), j.norm(), POLARIZATION_T)
            .map_err(|e| match e {
                TomlError::Invalid {
                    origin,
                    line,
                    key,
                    message,
                } => TomlError::Invalid {
                    origin,
                    line,
                    key,
                    message: format!("magnitude {message}"),
                },
                other => other,
            })?;
        Ok(j)
    }

    /// A magnet's orientation from `rotation` (rows of R) or `quaternion` ([w, x, y, z]);
    /// identity when neither is given (module docs).
    fn orientation(
        &self,
        key: impl Fn(&str) -> String,
        rotation: &Option<S<Exact<Exact<f64, 3>, 3>>>,
        quaternion: &Option<S<Exact<f64, 4>>>,
    ) -> Result<Mat3, SourceTomlError> {
        match (rotation, quaternion) {
            (None, None) => Ok(Mat3::identity()),
            (Some(r), Some(_)) => Err(self.invalid(
                key("rotation"),
                r.span(),
                "give at most one of `rotation` and `quaternion`, not both",
            )),
            (Some(r), None) => {
                let rows = r.get_ref();
                let mut m = Mat3::zeros();
                for i in 0..3 {
                    for j in 0..3 {
                        let x = rows[i][j];
                        if !x.is_finite() {
                            return Err(self.invalid(
                                format!("{}[{i}][{j}]", key("rotation")),
                                r.span(),
                                format!("{x} is not a finite number"),
                            ));
                        }
                        m[(i, j)] = x;
                    }
                }
                let off = (m.transpose() * m - Mat3::identity()).abs().max();
                if off > ROTATION_TOL {
                    return Err(self.invalid(
                        key("rotation"),
                        r.span(),
                        format!(
                            "must be orthonormal to {ROTATION_TOL:e} (largest entry of RᵀR − I is {off:e})"
                        ),
                    ));
                }
                let det = m.determinant();
                if (det - 1.0).abs() > ROTATION_TOL {
                    return Err(self.invalid(
                        key("rotation"),
                        r.span(),
                        format!("must be a proper rotation, determinant +1 (got {det})"),
                    ));
                }
                Ok(m)
            }
            (None, Some(q)) => {
                let a = q.get_ref();
                if let Some(i) = a.iter().position(|x| !x.is_finite()) {
                    return Err(self.invalid(
                        format!("{}[{i}]", key("quaternion")),
                        q.span(),
                        format!("{} is not a finite number", a[i]),
                    ));
                }
                let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                if scale == 0.0 {
                    return Err(self.invalid(
                        key("quaternion"),
                        q.span(),
                        "quaternion has zero length",
                    ));
                }
                // Scaled first so that the norm cannot overflow; nalgebra normalises.
                let q = nalgebra::Quaternion::new(a[0], a[1], a[2], a[3]) / scale;
                Ok(nalgebra::UnitQuaternion::from_quaternion(q)
                    .to_rotation_matrix()
                    .into_inner())
            }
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
        let center = c.vec3(k("center"), &s.center, POSITION_M)?;
        let axis = c.unit_axis(k("axis"), &s.axis)?;
        let r_in = c.within(k("inner_radius"), &s.inner_radius, SIZE_M)?;
        let r_out = c.within(k("outer_radius"), &s.outer_radius, SIZE_M)?;
        if r_in >= r_out {
            return Err(c.invalid(
                k("inner_radius"),
                s.inner_radius.span(),
                format!("inner_radius {r_in} must be < outer_radius {r_out}"),
            ));
        }
        let length = c.within(k("length"), &s.length, SIZE_M)?;
        let current_density = match (&s.current_density, &s.central_field) {
            (Some(j), None) => c.within(k("current_density"), j, CURRENT_DENSITY)?,
            (None, Some(b)) => {
                let b0 = c.within(k("central_field"), b, FIELD_T)?;
                let j = ThickSolenoid::current_density_for_central_field(r_in, r_out, length, b0);
                CURRENT_DENSITY.check(j).map_err(|m| {
                    c.invalid(
                        k("central_field"),
                        b.span(),
                        format!("needs a current density that {m}"),
                    )
                })?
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
            center: c.vec3(k("center"), &l.center, POSITION_M)?,
            axis: c.unit_axis(k("axis"), &l.axis)?,
            radius: c.within(k("radius"), &l.radius, SIZE_M)?,
            current: c.within(k("current"), &l.current, CURRENT_A)?,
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
        let points = pts
            .iter()
            .enumerate()
            .map(|(j, a)| {
                c.vec3_at(
                    format!("polyline[{i}].points[{j}]"),
                    p.points.span(),
                    a,
                    POSITION_M,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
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
            current: c.within(k("current"), &p.current, CURRENT_A)?,
            closed: p.closed,
        });
    }

    for (i, d) in raw.dipole.iter().enumerate() {
        let k = |f: &str| format!("dipole[{i}].{f}");
        model.dipoles.push(PointDipole {
            name: d.name.clone().unwrap_or_else(|| format!("dipole[{i}]")),
            position: c.vec3(k("position"), &d.position, POSITION_M)?,
            moment: c.vec3(k("moment"), &d.moment, MOMENT)?,
        });
    }

    for (i, m) in raw.cuboid.iter().enumerate() {
        let k = |f: &str| format!("cuboid[{i}].{f}");
        model.cuboids.push(CuboidMagnet {
            name: m.name.clone().unwrap_or_else(|| format!("cuboid[{i}]")),
            position: c.vec3(k("position"), &m.position, POSITION_M)?,
            orientation: c.orientation(k, &m.rotation, &m.quaternion)?,
            dimensions: c.vec3(k("dimensions"), &m.dimensions, SIZE_M)?,
            polarization: c.polarization(k("polarization"), &m.polarization)?,
        });
    }

    for (i, m) in raw.cylinder.iter().enumerate() {
        let k = |f: &str| format!("cylinder[{i}].{f}");
        model.cylinders.push(CylinderMagnet {
            name: m.name.clone().unwrap_or_else(|| format!("cylinder[{i}]")),
            position: c.vec3(k("position"), &m.position, POSITION_M)?,
            orientation: c.orientation(k, &m.rotation, &m.quaternion)?,
            diameter: c.within(k("diameter"), &m.diameter, SIZE_M)?,
            height: c.within(k("height"), &m.height, SIZE_M)?,
            polarization: c.polarization(k("polarization"), &m.polarization)?,
        });
    }

    for (i, m) in raw.sphere.iter().enumerate() {
        let k = |f: &str| format!("sphere[{i}].{f}");
        model.spheres.push(SphereMagnet {
            name: m.name.clone().unwrap_or_else(|| format!("sphere[{i}]")),
            position: c.vec3(k("position"), &m.position, POSITION_M)?,
            orientation: c.orientation(k, &m.rotation, &m.quaternion)?,
            diameter: c.within(k("diameter"), &m.diameter, SIZE_M)?,
            polarization: c.polarization(k("polarization"), &m.polarization)?,
        });
    }

    if let Some(u) = &raw.uniform {
        model.uniform = c.vec3("uniform.field".into(), &u.field, FIELD_T)?;
    }
    let no_sources = model.solenoids.is_empty()
        && model.loops.is_empty()
        && model.polylines.is_empty()
        && model.dipoles.is_empty()
        && model.cuboids.is_empty()
        && model.cylinders.is_empty()
        && model.spheres.is_empty()
        && raw.uniform.is_none();
    if no_sources {
        // A model with nothing in it would give an all-zero map: surely not what was meant.
        return Err(c.invalid(
            "(file)".into(),
            0..0,
            "defines no source: give at least one [[solenoid]], [[loop]], [[polyline]], \
             [[dipole]], [[cuboid]], [[cylinder]], [[sphere]] or a [uniform] field",
        ));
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
            e.contains("t.toml:7") && e.contains("length") && e.contains("[1e-9, 1e6] m"),
            "{e}"
        );
        let e = err(&GOOD.replace("[0.0, 0.0, 2.0]", "[0.0, 0.0, 0.0]"));
        assert!(e.contains("t.toml:4") && e.contains("zero length"), "{e}");
        let e = err(&GOOD.replace("length = 19.0", "length = inf"));
        assert!(
            e.contains("finite") && e.contains("solenoid[0].length"),
            "{e}"
        );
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

    #[test]
    fn arrays_of_the_wrong_length_name_key_and_line() {
        for (from, to, line, key) in [
            (
                "center = [0.0, 0.0, 0.0]",
                "center = [0, 0, 1, 9]",
                3,
                "center",
            ),
            ("center = [0.0, 0.0, 0.0]", "center = [0, 0]", 3, "center"),
            ("axis = [0.0, 0.0, 2.0]", "axis = [0, 0, 2, 0]", 4, "axis"),
        ] {
            let e = err(&GOOD.replace(from, to));
            assert!(
                e.contains(&format!("t.toml:{line}")) && e.contains(key) && e.contains("length"),
                "{to}: {e}"
            );
        }
        let e = err("[[polyline]]\npoints = [[0,0,0],[1,0,0,5]]\ncurrent = 1.0\n");
        assert!(
            e.contains("t.toml:2") && e.contains("points") && e.contains("4"),
            "{e}"
        );
        let e = err("[[dipole]]\nposition = [0,0,0]\nmoment = [0,0,1,0]\n");
        assert!(e.contains("t.toml:3") && e.contains("moment"), "{e}");
    }

    #[test]
    fn values_out_of_range_name_key_and_line() {
        for (from, to, line, key) in [
            (
                "outer_radius = 6.0",
                "outer_radius = 1e308",
                6,
                "solenoid[0].outer_radius",
            ),
            ("length = 19.0", "length = 1e308", 7, "solenoid[0].length"),
            (
                "center = [0.0, 0.0, 0.0]",
                "center = [0, 0, 1e308]",
                3,
                "solenoid[0].center[2]",
            ),
            (
                "current_density = 6.757259e6",
                "current_density = 1e308",
                8,
                "current_density",
            ),
            (
                "current_density = 6.757259e6",
                "central_field = 1e308",
                8,
                "central_field",
            ),
            (
                "inner_radius = 5.45",
                "inner_radius = 1e-300",
                5,
                "inner_radius",
            ),
        ] {
            let e = err(&GOOD.replace(from, to));
            assert!(
                e.contains(&format!("t.toml:{line}"))
                    && e.contains(key)
                    && e.contains("must lie in"),
                "{to}: {e}"
            );
        }
        // a central field within its range whose current density would not be
        let e = err(&GOOD
            .replace("inner_radius = 5.45", "inner_radius = 1e-9")
            .replace("outer_radius = 6.0", "outer_radius = 2e-9")
            .replace("length = 19.0", "length = 1e-9")
            .replace("current_density = 6.757259e6", "central_field = 1e4"));
        assert!(
            e.contains("central_field") && e.contains("current density"),
            "{e}"
        );
        let e = err("[[loop]]\ncenter=[0,0,0]\naxis=[0,0,1]\nradius=1.0\ncurrent=1e308\n");
        assert!(
            e.contains("t.toml:5") && e.contains("loop[0].current"),
            "{e}"
        );
        let e = err("[[dipole]]\nposition=[0,0,0]\nmoment=[0,0,1e308]\n");
        assert!(
            e.contains("t.toml:3") && e.contains("dipole[0].moment[2]"),
            "{e}"
        );
    }

    #[test]
    fn huge_axis_components_normalise() {
        let m = parse_source_model(
            &GOOD.replace("[0.0, 0.0, 2.0]", "[1e308, 1e308, 1e308]"),
            "t.toml",
        )
        .unwrap();
        let a = m.solenoids[0].axis;
        assert!(
            (a - Vec3::new(1.0, 1.0, 1.0) / 3f64.sqrt()).norm() < 1e-15,
            "{a:?}"
        );
        let e = err(&GOOD.replace("[0.0, 0.0, 2.0]", "[0.0, nan, 1.0]"));
        assert!(e.contains("axis[1]") && e.contains("finite"), "{e}");
    }

    #[test]
    fn a_file_without_sources_is_refused() {
        for text in ["", "# nothing\n", "solenoid = []\n"] {
            let e = err(text);
            assert!(
                e.contains("t.toml") && e.contains("no source"),
                "{text:?}: {e}"
            );
        }
        let m = parse_source_model("[uniform]\nfield = [0, 0, 1]\n", "t.toml").unwrap();
        assert_eq!(m.uniform, Vec3::z());
    }

    const MAGNETS: &str = "[[cuboid]]\nname = \"c\"\nposition = [0.1, 0, 0]\ndimensions = [0.01, 0.02, 0.03]\n\
        polarization = [0, 0, 1.2]\nquaternion = [0.9, 0.1, -0.3, 0.2]\n\
        [[cylinder]]\nposition = [0, 0.1, 0]\ndiameter = 0.02\nheight = 0.01\npolarization = [1.0, 0, 0.5]\n\
        rotation = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]\n\
        [[sphere]]\nposition = [0, 0, 0.1]\ndiameter = 0.01\npolarization = [0, 1, 0]\n";

    #[test]
    fn magnets_parse_with_orientations() {
        let m = parse_source_model(MAGNETS, "t.toml").unwrap();
        let r = m.cuboids[0].orientation;
        assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-15);
        assert!((r.determinant() - 1.0).abs() < 1e-15);
        assert_eq!(m.cylinders[0].orientation * Vec3::x(), Vec3::y());
        assert_eq!(m.cylinders[0].name, "cylinder[0]");
        assert_eq!(m.spheres[0].orientation, Mat3::identity());
        // an unnormalised quaternion [w, x, y, z] about z by 90° (Hamilton, v ↦ q v q*): x → y
        let text = "[[sphere]]\nposition = [0.0, 0.0, 0.0]\ndiameter = 0.1\npolarization = [0.0, 0.0, 1.0]\nquaternion = [2.0, 0.0, 0.0, 2.0]\n";
        let q = parse_source_model(text, "q.toml").unwrap().spheres[0].orientation;
        assert!((q * Vec3::x() - Vec3::y()).norm() < 1e-15);
        assert!((q * Vec3::z() - Vec3::z()).norm() < 1e-15);
    }

    #[test]
    fn magnet_errors_name_key_and_line() {
        for (from, to, line, key, what) in [
            (
                "dimensions = [0.01, 0.02, 0.03]",
                "dimensions = [0.01, 0, 0.03]",
                4,
                "cuboid[0].dimensions[1]",
                "[",
            ),
            (
                "diameter = 0.02",
                "diameter = -1",
                9,
                "cylinder[0].diameter",
                "[",
            ),
            (
                "height = 0.01",
                "height = 2e6",
                10,
                "cylinder[0].height",
                "[",
            ),
            (
                "polarization = [0, 0, 1.2]",
                "polarization = [0, 0, 101]",
                5,
                "cuboid[0].polarization[2]",
                "[",
            ),
            (
                "polarization = [0, 0, 1.2]",
                "polarization = [80, 0, 80]",
                5,
                "cuboid[0].polarization",
                "magnitude",
            ),
            (
                "position = [0.1, 0, 0]",
                "position = [2e6, 0, 0]",
                3,
                "cuboid[0].position[0]",
                "[",
            ),
            (
                "quaternion = [0.9, 0.1, -0.3, 0.2]",
                "quaternion = [0, 0, 0, 0]",
                6,
                "cuboid[0].quaternion",
                "zero length",
            ),
            (
                "quaternion = [0.9, 0.1, -0.3, 0.2]",
                "quaternion = [0, nan, 0, 1]",
                6,
                "cuboid[0].quaternion[1]",
                "finite",
            ),
            (
                "quaternion = [0.9, 0.1, -0.3, 0.2]",
                "quaternion = [1, 0, 0]",
                6,
                "quaternion",
                "length",
            ),
            (
                "[[0, -1, 0], [1, 0, 0], [0, 0, 1]]",
                "[[0, -1, 0], [1, 0, 0], [0, 0, -1]]",
                12,
                "cylinder[0].rotation",
                "determinant",
            ),
            (
                "[[0, -1, 0], [1, 0, 0], [0, 0, 1]]",
                "[[0, -1, 0], [1, 0, 0], [0, 0, 1.01]]",
                12,
                "cylinder[0].rotation",
                "orthonormal",
            ),
            (
                "[[0, -1, 0], [1, 0, 0], [0, 0, 1]]",
                "[[0, -1, 0], [1, 0, 0]]",
                12,
                "rotation",
                "length",
            ),
            (
                "diameter = 0.01",
                "diameter = 0.01\nrotation = [[1,0,0],[0,1,0],[0,0,1]]\nquaternion = [1,0,0,0]",
                16,
                "sphere[0].rotation",
                "at most one",
            ),
            (
                "diameter = 0.01",
                "diameter = 0.01\ncolour = 1",
                16,
                "colour",
                "",
            ),
        ] {
            let text = MAGNETS.replace(from, to);
            assert_ne!(text, MAGNETS, "{from}");
            let e = err(&text);
            assert!(
                e.contains(&format!("t.toml:{line}")) && e.contains(key) && e.contains(what),
                "{to}: {e}"
            );
        }
    }
}
