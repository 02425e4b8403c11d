//! 3-D motor sweep files (`meshes/motor-cst*.toml`, issue 4): the SPEC §4.2 motor, its
//! materials, the mesh and the sweep that `fluxmap torque-sweep` runs.
//!
//! ```toml
//! [magnet]                     # rotor cylinder, magnetized ⊥ its axis
//! radius_mm = 5.0              # r_m (required)
//! length_mm = 20.0             # l_m (required)
//! mu_r = 1.05                  # recoil permeability (default 1.05, N42)
//! hc_A_per_m = 994529.0        # coercivity H_c, B_r = μ0 μr H_c (default 994 529, N42)
//!
//! [cover]                      # soft-iron tube coaxial with the magnet
//! r_inner_mm = 9.0             # defaults: SPEC §4.2, 9–10 mm, 30 mm long, open ends
//! r_outer_mm = 10.0
//! length_mm = 30.0
//! cap_thickness_mm = 1.0       # optional: end caps of the outer radius; absent = open
//! bh_curve = "data/steel_bh.csv"  # nonlinear B–H table (H_A_per_m,B_T), relative to this file
//! # mu_r = 1000.0              # ... or a linear cover; exactly one of the two
//!
//! [mesh]
//! size_mm = 1.0                # element size in magnet and cover (default 1)
//! outer_radius_mm = 100.0      # air sphere, far-field boundary (default 100)
//! order = 2                    # element order 1 or 2 (default 2)
//! wall_layers = 3              # least element layers across the cover wall (default 1)
//!
//! [sweep]
//! fields_T = [0.3]             # field magnitudes B ≥ 0 along +y (required, distinct)
//! angles = "0:360:73"          # START:STOP:N degrees, N ≥ 2 points, STOP inclusive
//! r_m_mm = [5.0, 8.0]          # optional geometry grid (default: [magnet] radius_mm)
//! l_m_mm = [10.0, 20.0]        # optional (default: [magnet] length_mm); all pairs are run
//! ```
//!
//! Lengths are in mm in the file and in metres in [`MotorSweepSpec`]. Unknown keys, wrong
//! types, values outside the ranges below and duplicate grid values are errors naming the
//! key and its line; every grid geometry is checked by [`MotorGeometry::validate`] (magnet
//! inside the cover, no overlaps) before anything is solved. Command-line values
//! ([`SweepOverrides`]) replace the file's `[sweep]` and `[mesh]` entries and are checked the
//! same way, named by their option; the file's own entries are validated whether or not an
//! option replaces them (a file is either valid or not, whatever the command line says).
//!
//! Valid ranges (inclusive; generous, not tuned to the shipped files):
//!
//! | key | range |
//! |---|---|
//! | every `*_mm` length, `mesh.size_mm`, `r_m_mm` / `l_m_mm` entries | (0, 1e6] mm |
//! | `magnet.mu_r`, `cover.mu_r` | (0, 1e6] |
//! | `magnet.hc_A_per_m` | \|H_c\| ≤ 1e8 A/m |
//! | `sweep.fields_T` entries | [0, 1e4] T |
//! | `mesh.order` | 1 or 2 |
//! | `mesh.wall_layers` | 1 ..= [`crate::mesh::coaxial::MAX_LAYERS`] (16) |
//! | `sweep.angles` | 2 ≤ N ≤ [`MAX_ANGLES`], \|START\|, \|STOP\| ≤ [`MAX_ANGLE_DEG`] ° |
//!
//! The angle count: `torque-sweep` needs only 2 points, but `fluxmap dipole-fit` needs at
//! least [`crate::magnet::sweep::MIN_ANGLES`] distinct angles per field, so a sweep meant
//! for a fit should have ≥ 8.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;
use toml::Spanned;

use crate::fem::Order;
use crate::io::files::bh_table::{BhTableError, read_bh_table};
use crate::io::formats::toml_diag::{self, Diag, Limits, TomlError};
use crate::magnet::{CoverMaterial, MotorError, MotorGeometry, MotorMagnetics};
use crate::mesh::coaxial::MAX_LAYERS;

/// An error in a motor sweep file or in a command-line override.
#[derive(Debug, thiserror::Error)]
pub enum Motor3dError {
    /// Unreadable file, TOML syntax or schema error, or an invalid value (file, line, key).
    #[error(transparent)]
    Toml(#[from] TomlError),
    /// The B–H table of the cover cannot be used.
    #[error("{origin}:{line}: `cover.bh_curve`: {path}: {source}")]
    BhCurve {
        /// Model file.
        origin: String,
        /// Line of the `bh_curve` key.
        line: usize,
        /// Table file.
        path: String,
        /// What is wrong with it.
        source: Box<crate::fem::BhError>,
    },
    /// A command-line override that makes no sense.
    #[error("{option}: {message}")]
    Override {
        /// The option, e.g. `--angles`.
        option: &'static str,
        /// What is wrong.
        message: String,
    },
    /// One geometry of the grid is impossible.
    #[error("{origin}: geometry r_m = {r_m_mm} mm, l_m = {l_m_mm} mm: {source}")]
    Geometry {
        /// Model file.
        origin: String,
        /// Magnet radius (mm).
        r_m_mm: f64,
        /// Magnet length (mm).
        l_m_mm: f64,
        /// The library's reason.
        source: Box<MotorError>,
    },
}

/// Command-line replacements for the file's `[sweep]` and `[mesh]` values (`None` = keep).
#[derive(Clone, Debug, Default)]
pub struct SweepOverrides {
    /// `--field`: field magnitudes (T).
    pub fields_t: Option<Vec<f64>>,
    /// `--angles`: `START:STOP:N`.
    pub angles: Option<String>,
    /// `--r-m`: magnet radii (mm).
    pub r_m_mm: Option<Vec<f64>>,
    /// `--l-m`: magnet lengths (mm).
    pub l_m_mm: Option<Vec<f64>>,
    /// `--order`: 1 or 2.
    pub order: Option<u8>,
    /// `--mesh-size` (mm).
    pub mesh_size_mm: Option<f64>,
}

/// A validated motor sweep: every geometry of the grid, the materials, fields and angles.
#[derive(Clone, Debug)]
pub struct MotorSweepSpec {
    /// The file's text (stored in the HDF5 output as `source_toml`).
    pub source_toml: String,
    /// One geometry per grid point (lengths in m), r_m outer, l_m inner loop.
    pub geometries: Vec<MotorGeometry>,
    /// `(r_m, l_m)` of each geometry in mm, as given (for the output columns).
    pub geometry_mm: Vec<(f64, f64)>,
    /// Materials and element order.
    pub magnetics: MotorMagnetics,
    /// Field magnitudes B (T) along +y.
    pub fields_t: Vec<f64>,
    /// Motor angles θ (degrees from +y towards +x), increasing.
    pub angles_deg: Vec<f64>,
    /// Files the motor file names (`cover.bh_curve` key, resolved path): inputs of a run.
    pub referenced_files: Vec<(String, PathBuf)>,
}

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    magnet: RawMagnet,
    cover: RawCover,
    mesh: Option<RawMesh>,
    sweep: RawSweep,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMagnet {
    radius_mm: S<f64>,
    length_mm: S<f64>,
    mu_r: Option<S<f64>>,
    #[serde(rename = "hc_A_per_m")]
    hc_a_per_m: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCover {
    r_inner_mm: Option<S<f64>>,
    r_outer_mm: Option<S<f64>>,
    length_mm: Option<S<f64>>,
    cap_thickness_mm: Option<S<f64>>,
    bh_curve: Option<S<String>>,
    mu_r: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    size_mm: Option<S<f64>>,
    outer_radius_mm: Option<S<f64>>,
    order: Option<S<i64>>,
    wall_layers: Option<S<i64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    #[serde(rename = "fields_T")]
    fields_t: S<Vec<f64>>,
    angles: Option<S<String>>,
    r_m_mm: Option<S<Vec<f64>>>,
    l_m_mm: Option<S<Vec<f64>>>,
}

/// Most angles of a sweep (each one is a 3-D FEM solve per geometry and field).
pub const MAX_ANGLES: usize = 100_000;
/// Largest magnitude of an angle endpoint (degrees; 100 turns).
pub const MAX_ANGLE_DEG: f64 = 36_000.0;

/// Parse `START:STOP:N` into N equally spaced angles (degrees), STOP included,
/// 2 ≤ N ≤ [`MAX_ANGLES`], |START|, |STOP| ≤ [`MAX_ANGLE_DEG`]
/// ([`crate::math::range::parse_range`]).
pub fn parse_angles(s: &str) -> Result<Vec<f64>, String> {
    let lim = crate::math::range::RangeLimits {
        count_unit: "angles",
        min_n: 2,
        max_n: MAX_ANGLES,
        max_abs: MAX_ANGLE_DEG,
        value_unit: "°",
    };
    let (a, b, n) = crate::math::range::parse_range(s, &lim)
        .map_err(|e| format!("{e} (a sweep: START:STOP:N degrees, e.g. 0:360:73)"))?;
    Ok(crate::math::range::linspace(a, b, n))
}

/// Lengths (mm).
const LENGTH_MM: Limits = Limits::positive(1e6, "mm");
/// Relative permeabilities.
const MU_R: Limits = Limits::positive(1e6, "");
/// Coercivity (A/m).
const HC_A_PER_M: Limits = Limits::magnitude(1e8, "A/m");
/// Field magnitudes (T).
const FIELD_T: Limits = Limits::closed(0.0, 1e4, "T");

/// Check a list of values: non-empty, each within `lim`, and no value twice (a sweep with
/// duplicate rows cannot be fitted).
fn check_list(values: &[f64], lim: Limits) -> Result<(), String> {
    if values.is_empty() {
        return Err("the list is empty".into());
    }
    for (i, &v) in values.iter().enumerate() {
        lim.check(v)?;
        if values[..i].contains(&v) {
            return Err(format!("{v} appears twice"));
        }
    }
    Ok(())
}

/// Read and validate a motor sweep file; relative `bh_curve` paths are taken from the
/// file's directory.
pub fn load_motor3d(
    path: &Path,
    overrides: &SweepOverrides,
) -> Result<MotorSweepSpec, Motor3dError> {
    let text = toml_diag::read_text(path)?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    parse_motor3d(&text, &path.display().to_string(), base, overrides)
}

/// Parse and validate a motor sweep; `origin` names the file in messages.
pub fn parse_motor3d(
    text: &str,
    origin: &str,
    base_dir: &Path,
    overrides: &SweepOverrides,
) -> Result<MotorSweepSpec, Motor3dError> {
    let raw: RawFile = toml_diag::from_str(text, origin)?;
    let d = Diag { text, origin };
    let mm = |key: &str, v: &S<f64>| -> Result<f64, Motor3dError> {
        Ok(d.within(key.into(), v, LENGTH_MM)? / 1e3)
    };
    let opt_mm = |key: &str, v: &Option<S<f64>>, default_mm: f64| match v {
        Some(v) => mm(key, v),
        None => Ok(default_mm / 1e3),
    };
    let over = |option, message: String| Motor3dError::Override { option, message };

    let m = &raw.magnet;
    let magnet_mu_r = match &m.mu_r {
        Some(v) => d.within("magnet.mu_r".into(), v, MU_R)?,
        None => 1.05,
    };
    let magnet_hc = match &m.hc_a_per_m {
        Some(v) => d.within("magnet.hc_A_per_m".into(), v, HC_A_PER_M)?,
        None => 994_529.0,
    };

    let c = &raw.cover;
    let mut referenced_files = Vec::new();
    let cover = match (&c.bh_curve, &c.mu_r) {
        (Some(_), Some(mu)) => {
            return Err(d
                .invalid(
                    "cover.mu_r".into(),
                    mu.span(),
                    "give either `bh_curve` or `mu_r`, not both",
                )
                .into());
        }
        (None, Some(mu)) => CoverMaterial::Linear(d.within("cover.mu_r".into(), mu, MU_R)?),
        (Some(t), None) => {
            let table = base_dir.join(t.get_ref());
            referenced_files.push(("cover.bh_curve".to_string(), table.clone()));
            let curve = read_bh_table(&table).map_err(|e| match e {
                BhTableError::Read { source, .. } => d
                    .invalid(
                        "cover.bh_curve".into(),
                        t.span(),
                        format!("cannot read {}: {source}", table.display()),
                    )
                    .into(),
                BhTableError::Table { source, .. } => Motor3dError::BhCurve {
                    origin: origin.into(),
                    line: d.line(t.span()),
                    path: table.display().to_string(),
                    source: Box::new(source),
                },
            })?;
            CoverMaterial::Nonlinear(Arc::new(curve))
        }
        (None, None) => {
            return Err(TomlError::Syntax {
                origin: origin.into(),
                line: 0,
                message: "[cover] needs a material: `bh_curve = \"table.csv\"` or `mu_r = …`"
                    .into(),
            }
            .into());
        }
    };

    // The file's values first, all validated; then the options that replace them.
    let mesh = raw.mesh.as_ref();
    let file_mesh_size = match mesh.and_then(|m| m.size_mm.as_ref()) {
        Some(v) => mm("mesh.size_mm", v)?,
        None => 1e-3,
    };
    let mesh_size = match overrides.mesh_size_mm {
        Some(h) => {
            check_list(&[h], LENGTH_MM).map_err(|e| over("--mesh-size", e))?;
            h / 1e3
        }
        None => file_mesh_size,
    };
    let outer_radius = opt_mm(
        "mesh.outer_radius_mm",
        &mesh.and_then(|m| m.outer_radius_mm.clone()),
        100.0,
    )?;
    let wall_layers = match mesh.and_then(|m| m.wall_layers.as_ref()) {
        Some(l) => usize::try_from(*l.get_ref())
            .ok()
            .filter(|n| (1..=MAX_LAYERS).contains(n))
            .ok_or_else(|| {
                d.invalid(
                    "mesh.wall_layers".into(),
                    l.span(),
                    format!("{}: expected an integer 1 to {MAX_LAYERS}", l.get_ref()),
                )
            })?,
        None => 1,
    };
    let order_of = |o: i64| match o {
        1 => Some(Order::P1),
        2 => Some(Order::P2),
        _ => None,
    };
    let file_order = match mesh.and_then(|m| m.order.as_ref()) {
        Some(o) => order_of(*o.get_ref()).ok_or_else(|| {
            d.invalid(
                "mesh.order".into(),
                o.span(),
                format!("{}: expected 1 or 2", o.get_ref()),
            )
        })?,
        None => Order::P2,
    };
    let order = match overrides.order {
        Some(o) => {
            order_of(o.into()).ok_or_else(|| over("--order", format!("{o}: expected 1 or 2")))?
        }
        None => file_order,
    };

    let s = &raw.sweep;
    check_list(s.fields_t.get_ref(), FIELD_T)
        .map_err(|e| d.invalid("sweep.fields_T".into(), s.fields_t.span(), e))?;
    let fields_t = match &overrides.fields_t {
        Some(f) => {
            check_list(f, FIELD_T).map_err(|e| over("--field", e))?;
            f.clone()
        }
        None => s.fields_t.get_ref().clone(),
    };
    let file_angles = match &s.angles {
        Some(a) => {
            parse_angles(a.get_ref()).map_err(|e| d.invalid("sweep.angles".into(), a.span(), e))?
        }
        None => parse_angles("0:360:73").expect("valid default"),
    };
    let angles_deg = match &overrides.angles {
        Some(a) => parse_angles(a).map_err(|e| over("--angles", e))?,
        None => file_angles,
    };
    let magnet_r_mm = d.within("magnet.radius_mm".into(), &m.radius_mm, LENGTH_MM)?;
    let magnet_l_mm = d.within("magnet.length_mm".into(), &m.length_mm, LENGTH_MM)?;
    // A grid: the override, else [sweep]'s list, else the single [magnet] value (mm); the
    // file's list is checked either way.
    let grid = |option: &'static str,
                cli: &Option<Vec<f64>>,
                key: &str,
                list: &Option<S<Vec<f64>>>,
                single_mm: f64|
     -> Result<Vec<f64>, Motor3dError> {
        if let Some(l) = list {
            check_list(l.get_ref(), LENGTH_MM).map_err(|e| d.invalid(key.into(), l.span(), e))?;
        }
        if let Some(v) = cli {
            check_list(v, LENGTH_MM).map_err(|e| over(option, e))?;
            return Ok(v.clone());
        }
        Ok(list
            .as_ref()
            .map_or_else(|| vec![single_mm], |l| l.get_ref().clone()))
    };
    let r_grid = grid(
        "--r-m",
        &overrides.r_m_mm,
        "sweep.r_m_mm",
        &s.r_m_mm,
        magnet_r_mm,
    )?;
    let l_grid = grid(
        "--l-m",
        &overrides.l_m_mm,
        "sweep.l_m_mm",
        &s.l_m_mm,
        magnet_l_mm,
    )?;

    let base = MotorGeometry {
        magnet_radius: 0.0,
        magnet_length: 0.0,
        cover_r_inner: opt_mm("cover.r_inner_mm", &c.r_inner_mm, 9.0)?,
        cover_r_outer: opt_mm("cover.r_outer_mm", &c.r_outer_mm, 10.0)?,
        cover_length: opt_mm("cover.length_mm", &c.length_mm, 30.0)?,
        cap_thickness: match &c.cap_thickness_mm {
            Some(t) => Some(mm("cover.cap_thickness_mm", t)?),
            None => None,
        },
        mesh_size,
        outer_radius,
        wall_layers,
    };
    let mut geometries = Vec::with_capacity(r_grid.len() * l_grid.len());
    let mut geometry_mm = Vec::with_capacity(geometries.capacity());
    for &r_m_mm in &r_grid {
        for &l_m_mm in &l_grid {
            let g = MotorGeometry {
                magnet_radius: r_m_mm / 1e3,
                magnet_length: l_m_mm / 1e3,
                ..base.clone()
            };
            g.validate().map_err(|source| Motor3dError::Geometry {
                origin: origin.into(),
                r_m_mm,
                l_m_mm,
                source: Box::new(source),
            })?;
            geometries.push(g);
            geometry_mm.push((r_m_mm, l_m_mm));
        }
    }
    Ok(MotorSweepSpec {
        source_toml: text.to_string(),
        geometries,
        geometry_mm,
        magnetics: MotorMagnetics {
            magnet_mu_r,
            magnet_hc,
            cover,
            order,
        },
        fields_t,
        angles_deg,
        referenced_files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "[magnet]\nradius_mm = 5.0\nlength_mm = 20.0\n\n[cover]\nmu_r = 1000.0\n\n\
        [mesh]\nsize_mm = 2.0\norder = 1\n\n[sweep]\nfields_T = [0.1, 0.3]\nangles = \"0:90:4\"\n\
        r_m_mm = [5.0, 8.0]\n";

    fn parse(text: &str, o: &SweepOverrides) -> Result<MotorSweepSpec, Motor3dError> {
        parse_motor3d(text, "m.toml", Path::new("."), o)
    }

    fn err(text: &str) -> String {
        parse(text, &SweepOverrides::default())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn good_file_gives_the_grid_in_metres() {
        let s = parse(GOOD, &SweepOverrides::default()).unwrap();
        assert_eq!(s.angles_deg, vec![0.0, 30.0, 60.0, 90.0]);
        assert_eq!(s.fields_t, vec![0.1, 0.3]);
        assert_eq!(s.geometries.len(), 2);
        let g = &s.geometries[1];
        assert_eq!((g.magnet_radius, g.magnet_length), (8e-3, 20e-3));
        assert_eq!((g.cover_r_inner, g.cover_r_outer), (9e-3, 10e-3));
        assert_eq!((g.cover_length, g.cap_thickness), (30e-3, None));
        assert_eq!((g.mesh_size, g.outer_radius), (2e-3, 0.1));
        assert_eq!(s.magnetics.order, Order::P1);
        assert!(matches!(s.magnetics.cover, CoverMaterial::Linear(m) if m == 1000.0));
        assert_eq!(s.magnetics.magnet_hc, 994_529.0);
    }

    #[test]
    fn overrides_replace_sweep_and_mesh() {
        let o = SweepOverrides {
            fields_t: Some(vec![0.2]),
            angles: Some("-90:90:3".into()),
            r_m_mm: Some(vec![6.0]),
            l_m_mm: Some(vec![10.0, 30.0]),
            order: Some(2),
            mesh_size_mm: Some(3.0),
        };
        let s = parse(GOOD, &o).unwrap();
        assert_eq!(s.angles_deg, vec![-90.0, 0.0, 90.0]);
        assert_eq!(s.fields_t, vec![0.2]);
        assert_eq!(s.geometries.len(), 2);
        assert_eq!(s.geometries[1].magnet_length, 30e-3);
        assert_eq!(s.geometries[0].mesh_size, 3e-3);
        assert_eq!(s.magnetics.order, Order::P2);
        let bad = |o: SweepOverrides| parse(GOOD, &o).unwrap_err().to_string();
        let m = bad(SweepOverrides {
            angles: Some("0:90:1".into()),
            ..Default::default()
        });
        assert!(m.contains("--angles") && m.contains("at least 2"), "{m}");
        let m = bad(SweepOverrides {
            l_m_mm: Some(vec![31.0]),
            ..Default::default()
        });
        assert!(
            m.contains("l_m = 31 mm") && m.contains("inside the cover"),
            "{m}"
        );
    }

    #[test]
    fn errors_name_key_and_line() {
        let m = err(&GOOD.replace("length_mm = 20.0", "length_mm = -20.0"));
        assert!(
            m.contains("m.toml:3") && m.contains("magnet.length_mm"),
            "{m}"
        );
        let m = err(&GOOD.replace("mu_r = 1000.0", "mu_r = 1000.0\ncolour = 1"));
        assert!(m.contains("m.toml:7") && m.contains("colour"), "{m}");
        let m = err(&GOOD.replace("\"0:90:4\"", "\"0:90:1\""));
        assert!(m.contains("m.toml:14") && m.contains("sweep.angles"), "{m}");
        let m = err(&GOOD.replace("[5.0, 8.0]", "[5.0, 9.0]"));
        assert!(
            m.contains("r_m = 9 mm") && m.contains("magnet radius"),
            "{m}"
        );
        let m = err(&GOOD.replace("[0.1, 0.3]", "[0.3, 0.3]"));
        assert!(m.contains("sweep.fields_T") && m.contains("twice"), "{m}");
        let m = err(&GOOD.replace("order = 1", "order = 3"));
        assert!(m.contains("m.toml:10") && m.contains("mesh.order"), "{m}");
        for bad in ["0", "17", "-1"] {
            let m = err(&GOOD.replace("order = 1", &format!("order = 1\nwall_layers = {bad}")));
            assert!(
                m.contains("m.toml:11") && m.contains("mesh.wall_layers"),
                "{bad}: {m}"
            );
        }
        // A wrong type is the TOML reader's error, at the line.
        let m = err(&GOOD.replace("order = 1", "order = 1\nwall_layers = 2.5"));
        assert!(m.contains("m.toml:11") && m.contains("expected i64"), "{m}");
        let s = parse(
            &GOOD.replace("order = 1", "order = 1\nwall_layers = 3"),
            &SweepOverrides::default(),
        )
        .unwrap();
        assert_eq!(s.geometries[0].wall_layers, 3);
        let m = err(&GOOD.replace("mu_r = 1000.0", "mu_r = 1000.0\nbh_curve = \"x.csv\""));
        assert!(m.contains("not both"), "{m}");
        let m = err(&GOOD.replace("mu_r = 1000.0", "bh_curve = \"no/such.csv\""));
        assert!(
            m.contains("cover.bh_curve") && m.contains("cannot read"),
            "{m}"
        );
        let m = err(&GOOD.replace("mu_r = 1000.0", ""));
        assert!(m.contains("needs a material"), "{m}");
    }

    #[test]
    fn the_file_is_validated_even_where_options_replace_it() {
        let all = SweepOverrides {
            fields_t: Some(vec![0.2]),
            angles: Some("0:90:3".into()),
            r_m_mm: Some(vec![6.0]),
            l_m_mm: Some(vec![10.0]),
            order: Some(2),
            mesh_size_mm: Some(3.0),
        };
        parse(GOOD, &all).unwrap();
        for (from, to, line, key) in [
            ("size_mm = 2.0", "size_mm = nan", 9, "mesh.size_mm"),
            ("order = 1", "order = 0", 10, "mesh.order"),
            ("\"0:90:4\"", "\"zz\"", 14, "sweep.angles"),
            ("[0.1, 0.3]", "[0.1, -0.3]", 13, "sweep.fields_T"),
            (
                "r_m_mm = [5.0, 8.0]",
                "r_m_mm = [5.0, 1e308]",
                15,
                "sweep.r_m_mm",
            ),
        ] {
            let m = parse(&GOOD.replace(from, to), &all)
                .unwrap_err()
                .to_string();
            assert!(
                m.contains(&format!("m.toml:{line}")) && m.contains(key),
                "{to}: {m}"
            );
        }
        // and the options themselves are checked
        let m = parse(
            GOOD,
            &SweepOverrides {
                angles: Some("0:90:1000000000".into()),
                ..Default::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            m.contains("--angles") && m.contains("at most 100000"),
            "{m}"
        );
        let m = parse(
            GOOD,
            &SweepOverrides {
                mesh_size_mm: Some(f64::NAN),
                ..Default::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            m.contains("--mesh-size") && m.contains("must lie in"),
            "{m}"
        );
    }

    #[test]
    fn out_of_range_values_name_key_and_line() {
        for (from, to, line, key) in [
            (
                "radius_mm = 5.0",
                "radius_mm = 1e308",
                2,
                "magnet.radius_mm",
            ),
            ("mu_r = 1000.0", "mu_r = 1e308", 6, "cover.mu_r"),
            ("[0.1, 0.3]", "[0.1, 1e308]", 13, "sweep.fields_T"),
        ] {
            let m = err(&GOOD.replace(from, to));
            assert!(
                m.contains(&format!("m.toml:{line}"))
                    && m.contains(key)
                    && m.contains("must lie in"),
                "{to}: {m}"
            );
        }
    }

    #[test]
    fn shipped_motor_files_are_within_the_ranges() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes");
        for f in ["motor-cst.toml", "motor-cst-grid.toml"] {
            load_motor3d(&dir.join(f), &SweepOverrides::default())
                .unwrap_or_else(|e| panic!("{e}"));
        }
    }

    #[test]
    fn angle_spec_is_inclusive() {
        let a = parse_angles("0:360:73").unwrap();
        assert_eq!((a.len(), a[1], a[72]), (73, 5.0, 360.0));
        assert!(parse_angles("10:0:5").is_err());
        assert!(parse_angles("0:10").is_err());
        assert!(parse_angles("0:x:5").is_err());
    }
}
