//! Vehicle files (TOML) for the blimp model ([`crate::blimp::vehicle`]), e.g.
//! `vehicles/balloon1.toml`. SI units; body axes x forward, y starboard, z down, about the
//! centre of volume (CV).
//!
//! ```toml
//! [vehicle]
//! name = "Blimpduino 2, balloon 1"   # optional, defaults to the file name
//! mass_kg = 0.058                    # total rigid-body mass m, > 0
//! inertia_kgm2 = [[0.006, 0, 0], [0, 0.007, 0], [0, 0, 0.002]]  # about the CV, SPD
//! cg_m = [0.0, 0.0, 0.1858]          # r_G, CG relative to the CV
//! buoyancy_N = 0.3532                # B, >= 0, acting at the CV
//! gravity_m_s2 = 9.81                # g, >= 0 (W = m g)
//!
//! [hull]                             # prolate spheroid for Lamb's added mass
//! semi_major_m = 0.4064              # a (along x), > b
//! semi_minor_m = 0.150               # b = c, > 0
//! air_density_kg_m3 = 1.2            # >= 0
//! added_mass = true                  # optional, default true
//!
//! [damping]
//! linear = [0.01, 0.01, 0.01, 1.6e-4, 5.3e-4, 5.3e-4]   # kg/s (u, v, w), kg m^2/s (p, q, r)
//! quadratic = [0, 0, 0, 0, 0, 0]     # optional: kg/m, kg m^2; D = diag(linear + quadratic |nu|)
//!
//! [[thruster]]                       # any number; the analysis needs starboard, port, vertical
//! name = "starboard"
//! position_m = [0.0, 0.10, 0.337]    # point of application about the CV
//! direction = [1.0, 0.0, 0.0]        # positive thrust direction (normalised on reading)
//! max_thrust_N = 0.3                 # saturation |T| <= max_thrust_N, > 0
//! ```
//!
//! Unknown keys, missing keys, wrong types, arrays of the wrong length (short or long),
//! values outside the ranges below and physically meaningless values (b >= a, a non-SPD
//! inertia, …) are errors naming the key and its line.
//!
//! Valid ranges (inclusive; generous bounds for any airship-like vehicle, chosen so that
//! forces, accelerations and time constants stay finite — not tuned to the shipped files):
//!
//! | key | range |
//! |---|---|
//! | `mass_kg` | [1e-6, 1e6] kg (a lighter body would overflow M⁻¹ times a force) |
//! | `inertia_kgm2` entries | \|I\| ≤ 1e9 kg m² |
//! | `cg_m`, `position_m` components | \|x\| ≤ 1e3 m |
//! | `buoyancy_N` | [0, 1e8] N |
//! | `gravity_m_s2` | [1e-3, 1e3] m/s² (0 is refused: no weight, no pendulum) |
//! | `semi_major_m`, `semi_minor_m` | [1e-6, 1e3] m |
//! | `air_density_kg_m3` | [0, 1e4] kg/m³ |
//! | `damping.linear`, `damping.quadratic` entries | [0, 1e6] (kg/s, kg m²/s; kg/m, kg m²) |
//! | `direction` components | \|x\| ≤ 1e6, not all zero |
//! | `max_thrust_N` | (0, 1e6] N |

use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use crate::blimp::Vec6;
use crate::blimp::thrusters::Thruster;
use crate::blimp::vehicle::{Vehicle, VehicleParams};
use crate::io::formats::toml_diag::{self, Diag, Exact, Limits, TomlError};
use crate::math::{Mat3, Vec3};

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    vehicle: RawVehicle,
    hull: RawHull,
    damping: RawDamping,
    #[serde(default)]
    thruster: Vec<RawThruster>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVehicle {
    name: Option<String>,
    mass_kg: S<f64>,
    inertia_kgm2: S<Exact<Exact<S<f64>, 3>, 3>>,
    cg_m: S<Exact<S<f64>, 3>>,
    #[serde(rename = "buoyancy_N")]
    buoyancy: S<f64>,
    gravity_m_s2: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHull {
    semi_major_m: S<f64>,
    semi_minor_m: S<f64>,
    air_density_kg_m3: S<f64>,
    added_mass: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDamping {
    linear: S<Exact<S<f64>, 6>>,
    quadratic: Option<S<Exact<S<f64>, 6>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawThruster {
    name: S<String>,
    position_m: S<Exact<S<f64>, 3>>,
    direction: S<Exact<S<f64>, 3>>,
    #[serde(rename = "max_thrust_N")]
    max_thrust: S<f64>,
}

const MASS_KG: Limits = Limits::closed(1e-6, 1e6, "kg");
const INERTIA_KGM2: Limits = Limits::magnitude(1e9, "kg m²");
const OFFSET_M: Limits = Limits::magnitude(1e3, "m");
const BUOYANCY_N: Limits = Limits::closed(0.0, 1e8, "N");
const GRAVITY_M_S2: Limits = Limits::closed(1e-3, 1e3, "m/s²");
const HULL_M: Limits = Limits::closed(1e-6, 1e3, "m");
const AIR_DENSITY: Limits = Limits::closed(0.0, 1e4, "kg/m³");
const DAMPING: Limits = Limits::closed(0.0, 1e6, "");
const DIRECTION: Limits = Limits::magnitude(1e6, "");
const MAX_THRUST_N: Limits = Limits::positive(1e6, "N");

/// Spans of every key, so that a [`crate::blimp::vehicle::VehicleError`] can name its line;
/// every number is checked against its documented range on the way in.
struct Spans<'a> {
    d: &'a Diag<'a>,
    spans: HashMap<String, Range<usize>>,
}

impl Spans<'_> {
    fn num(&mut self, key: String, v: &S<f64>, lim: Limits) -> Result<f64, TomlError> {
        self.spans.insert(key.clone(), v.span());
        self.d.within(key, v, lim)
    }

    fn vec<const N: usize>(
        &mut self,
        key: &str,
        v: &S<Exact<S<f64>, N>>,
        lim: Limits,
    ) -> Result<[f64; N], TomlError> {
        self.spans.insert(key.to_string(), v.span());
        let mut out = [0.0; N];
        for (i, x) in v.get_ref().iter().enumerate() {
            out[i] = self.num(format!("{key}[{i}]"), x, lim)?;
        }
        Ok(out)
    }

    /// The span of `key`, else of its longest recorded prefix (`a.b[1]` → `a.b`).
    fn find(&self, key: &str) -> Range<usize> {
        let mut k = key;
        loop {
            if let Some(s) = self.spans.get(k) {
                return s.clone();
            }
            match k.rfind(['[', '.']) {
                Some(i) => k = &k[..i],
                None => return 0..0,
            }
        }
    }
}

/// Parse and validate a vehicle from TOML text; `origin` names the file in messages.
pub fn parse_vehicle(text: &str, origin: &str) -> Result<Vehicle, TomlError> {
    let raw: RawFile = toml_diag::from_str(text, origin)?;
    let d = Diag { text, origin };
    let mut sp = Spans {
        d: &d,
        spans: HashMap::new(),
    };
    let v = &raw.vehicle;
    sp.spans
        .insert("vehicle.inertia_kgm2".into(), v.inertia_kgm2.span());
    let mut inertia = Mat3::zeros();
    for (i, row) in v.inertia_kgm2.get_ref().iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            inertia[(i, j)] = sp.num(format!("vehicle.inertia_kgm2[{i}][{j}]"), x, INERTIA_KGM2)?;
        }
    }
    let lin = sp.vec("damping.linear", &raw.damping.linear, DAMPING)?;
    let quad = match &raw.damping.quadratic {
        Some(q) => sp.vec("damping.quadratic", q, DAMPING)?,
        None => [0.0; 6],
    };
    let mut thrusters = Vec::with_capacity(raw.thruster.len());
    for (i, t) in raw.thruster.iter().enumerate() {
        sp.spans
            .insert(format!("thruster[{i}].name"), t.name.span());
        thrusters.push(Thruster {
            name: t.name.get_ref().clone(),
            position_m: Vec3::from(sp.vec(
                &format!("thruster[{i}].position_m"),
                &t.position_m,
                OFFSET_M,
            )?),
            direction: Vec3::from(sp.vec(
                &format!("thruster[{i}].direction"),
                &t.direction,
                DIRECTION,
            )?),
            max_thrust_n: sp.num(
                format!("thruster[{i}].max_thrust_N"),
                &t.max_thrust,
                MAX_THRUST_N,
            )?,
        });
    }
    let gravity_m_s2 = match *v.gravity_m_s2.get_ref() {
        // Say why, not just the range: zero gravity is a plausible typo for "no weight".
        0.0 => Err(d.invalid(
            "vehicle.gravity_m_s2".into(),
            v.gravity_m_s2.span(),
            format!(
                "must lie in {GRAVITY_M_S2} (got 0: without gravity the vehicle has no weight \
                 and no pendulum restoring moment, and the analysis is undefined)"
            ),
        )),
        _ => sp.num("vehicle.gravity_m_s2".into(), &v.gravity_m_s2, GRAVITY_M_S2),
    }?;
    let params = VehicleParams {
        name: v.name.clone().unwrap_or_else(|| origin.to_string()),
        mass_kg: sp.num("vehicle.mass_kg".into(), &v.mass_kg, MASS_KG)?,
        inertia_kgm2: inertia,
        cg_m: Vec3::from(sp.vec("vehicle.cg_m", &v.cg_m, OFFSET_M)?),
        buoyancy_n: sp.num("vehicle.buoyancy_N".into(), &v.buoyancy, BUOYANCY_N)?,
        gravity_m_s2,
        hull_semi_major_m: sp.num("hull.semi_major_m".into(), &raw.hull.semi_major_m, HULL_M)?,
        hull_semi_minor_m: sp.num("hull.semi_minor_m".into(), &raw.hull.semi_minor_m, HULL_M)?,
        air_density_kg_m3: sp.num(
            "hull.air_density_kg_m3".into(),
            &raw.hull.air_density_kg_m3,
            AIR_DENSITY,
        )?,
        added_mass: raw.hull.added_mass.unwrap_or(true),
        linear_damping: Vec6::from(lin),
        quadratic_damping: Vec6::from(quad),
        thrusters,
    };
    Vehicle::new(params).map_err(|e| {
        let key = e.key();
        let message = e.to_string();
        // The error text starts with the quoted key; keep only what follows it.
        let message = message
            .strip_prefix(&format!("`{key}`: "))
            .unwrap_or(&message)
            .to_string();
        d.invalid(key.clone(), sp.find(&key), message)
    })
}

/// Read and validate a vehicle file.
pub fn load_vehicle(path: &Path) -> Result<Vehicle, TomlError> {
    let text = toml_diag::read_text(path)?;
    parse_vehicle(&text, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = include_str!("../../../vehicles/balloon1.toml");

    fn err(text: &str) -> String {
        parse_vehicle(text, "v.toml").unwrap_err().to_string()
    }

    /// The 1-based line of the first occurrence of `needle` in `GOOD`.
    fn line_of(needle: &str) -> usize {
        1 + GOOD[..GOOD.find(needle).unwrap()].matches('\n').count()
    }

    #[test]
    fn shipped_vehicle_parses() {
        parse_vehicle(GOOD, "v.toml").unwrap();
    }

    #[test]
    fn arrays_of_the_wrong_length_name_key_and_line() {
        for (from, to, key) in [
            (
                "cg_m = [0.0, 0.0, 0.1858]",
                "cg_m = [0.0, 0.0, 0.1858, 1.0]",
                "cg_m",
            ),
            (
                "[0.0, 0.0, 0.002]]",
                "[0.0, 0.0, 0.002, 0.0]]",
                "inertia_kgm2",
            ),
            ("linear = [0.01,", "linear = [0.0, 0.01,", "linear"),
            (
                "direction = [1.0, 0.0, 0.0]",
                "direction = [1.0, 0.0, 0.0, 0.0]",
                "direction",
            ),
            (
                "position_m = [0.0, 0.10, 0.3367]",
                "position_m = [0.0, 0.10]",
                "position_m",
            ),
        ] {
            let line = line_of(from);
            let e = err(&GOOD.replacen(from, to, 1));
            assert!(
                e.contains(&format!("v.toml:{line}:")) && e.contains(key) && e.contains("length"),
                "{to}: {e}"
            );
        }
    }

    #[test]
    fn out_of_range_values_name_key_and_line() {
        for (from, to, key) in [
            (
                "buoyancy_N = 0.3532",
                "buoyancy_N = 1e308",
                "vehicle.buoyancy_N",
            ),
            (
                "gravity_m_s2 = 9.81",
                "gravity_m_s2 = 1e308",
                "vehicle.gravity_m_s2",
            ),
            (
                "air_density_kg_m3 = 1.2",
                "air_density_kg_m3 = 1e308",
                "hull.air_density_kg_m3",
            ),
            (
                "quadratic = [0.0,",
                "quadratic = [1e308,",
                "damping.quadratic[0]",
            ),
            ("mass_kg = 0.058", "mass_kg = 1e308", "vehicle.mass_kg"),
            (
                "max_thrust_N = 0.3",
                "max_thrust_N = 1e308",
                "thruster[0].max_thrust_N",
            ),
        ] {
            let line = line_of(from);
            let e = err(&GOOD.replacen(from, to, 1));
            assert!(
                e.contains(&format!("v.toml:{line}:"))
                    && e.contains(key)
                    && e.contains("must lie in"),
                "{to}: {e}"
            );
        }
        let e = err(&GOOD.replace("gravity_m_s2 = 9.81", "gravity_m_s2 = 0"));
        let line = line_of("gravity_m_s2");
        assert!(
            e.contains(&format!("v.toml:{line}:"))
                && e.contains("gravity_m_s2")
                && e.contains("no weight"),
            "{e}"
        );
    }
}
