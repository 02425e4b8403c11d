//! The optional `[monte_carlo]` table of a scenario file: what `fluxmap simulate
//! --monte-carlo N` draws (src/blimp/sim/monte_carlo.rs). Every key is optional; the
//! defaults below (`UncertainParams::typical`) apply key by key, and 0 makes a quantity
//! nominal.
//!
//! ```toml
//! [monte_carlo]
//! seed = 2026                         # case i's draws depend only on (seed, i)
//! mass_rel_sigma = 0.02               # normal, relative σ in [0, 0.25)
//! buoyancy_rel_sigma = 0.02
//! cg_z_rel_sigma = 0.05               # z_G, the CG's offset below the CV
//! damping_rel_half_width = 0.3        # uniform in [1 − h, 1 + h), h in [0, 1)
//! added_mass_rel_half_width = 0.2     # through the air density
//! max_thrust_rel_half_width = 0.1     # every thruster's T_max
//! moment = "sphere"                   # body moment: "nominal", "sphere" (uniform direction,
//! moment_magnitude_am2 = 1.0          #   |m| default |body_moment_am2|) or "cone"
//! # moment_cone_deg = 10              #   (|m| nominal, direction within the cone's half angle)
//! percentiles = [5, 50, 95]           # of the bands and the per-run summaries
//! ```
//!
//! With a per-motor load the moment draw is ignored (the motors' dipoles are the model's).
//!
//! Valid ranges (errors name the key and line): `seed` ≥ 0 (integer); the `*_rel_sigma`
//! keys [0, 0.25); the `*_rel_half_width` keys [0, 1); `moment_magnitude_am2` [0, 1e6] A·m²
//! (as `disturbance.body_moment_am2`); `moment_cone_deg` [0, 180] °; each of `percentiles`
//! [0, 100], at least one.

use serde::Deserialize;
use toml::Spanned;

use crate::blimp::scenario::MonteCarloSettings;
use crate::blimp::sim::monte_carlo::{MomentSpread, Spread, UncertainParams};
use crate::io::formats::toml_diag::{Diag, Limits, TomlError};
use crate::math::Vec3;

type S<T> = Spanned<T>;

/// The raw table (serde).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMonteCarlo {
    seed: Option<S<i64>>,
    mass_rel_sigma: Option<S<f64>>,
    buoyancy_rel_sigma: Option<S<f64>>,
    cg_z_rel_sigma: Option<S<f64>>,
    damping_rel_half_width: Option<S<f64>>,
    added_mass_rel_half_width: Option<S<f64>>,
    max_thrust_rel_half_width: Option<S<f64>>,
    moment: Option<S<String>>,
    moment_magnitude_am2: Option<S<f64>>,
    moment_cone_deg: Option<S<f64>>,
    percentiles: Option<S<Vec<S<f64>>>>,
}

/// Validates `raw` (None = all defaults); `nominal_moment` is the scenario's body moment.
pub(super) fn monte_carlo_settings(
    d: &Diag<'_>,
    raw: Option<&RawMonteCarlo>,
    nominal_moment: Option<Vec3>,
) -> Result<MonteCarloSettings, TomlError> {
    let def = UncertainParams::typical(MomentSpread::Nominal);
    let empty = RawMonteCarlo::default();
    let r = raw.unwrap_or(&empty);
    // A relative spread below `limit`: `def` when absent, 0 → nominal.
    let rel = |key: &str, v: &S<f64>, limit: f64| -> Result<f64, TomlError> {
        let x = d.finite(format!("monte_carlo.{key}"), v)?;
        if !(0.0..limit).contains(&x) {
            return Err(d.invalid(
                format!("monte_carlo.{key}"),
                v.span(),
                format!("must lie in [0, {limit}) (got {x})"),
            ));
        }
        Ok(x)
    };
    let normal = |key, v: &Option<S<f64>>, def: Spread| match v {
        None => Ok(def),
        Some(v) => rel(key, v, 0.25).map(|s| match s {
            0.0 => Spread::Nominal,
            rel_sigma => Spread::Normal { rel_sigma },
        }),
    };
    let uniform = |key, v: &Option<S<f64>>, def: Spread| match v {
        None => Ok(def),
        Some(v) => rel(key, v, 1.0).map(|h| match h {
            0.0 => Spread::Nominal,
            rel_half_width => Spread::Uniform { rel_half_width },
        }),
    };
    let nominal = nominal_moment.unwrap_or_else(Vec3::zeros);
    let kind = r.moment.as_ref().map_or("sphere", |m| m.get_ref().as_str());
    let only = |key: &str, v: &Option<S<f64>>, kind_needed: &str| match v {
        Some(v) if kind != kind_needed => Err(d.invalid(
            format!("monte_carlo.{key}"),
            v.span(),
            format!("belongs to moment = {kind_needed:?}, not {kind:?}"),
        )),
        _ => Ok(()),
    };
    only("moment_magnitude_am2", &r.moment_magnitude_am2, "sphere")?;
    only("moment_cone_deg", &r.moment_cone_deg, "cone")?;
    let moment = match kind {
        "nominal" => MomentSpread::Nominal,
        "sphere" => {
            let magnitude_am2 = match &r.moment_magnitude_am2 {
                Some(v) => d.within(
                    "monte_carlo.moment_magnitude_am2".into(),
                    v,
                    Limits::closed(0.0, 1e6, "A·m²"),
                )?,
                None => nominal.norm(),
            };
            MomentSpread::UniformSphere { magnitude_am2 }
        }
        "cone" => {
            let Some(v) = &r.moment_cone_deg else {
                let span = r.moment.as_ref().map_or(0..0, |m| m.span());
                return Err(d.invalid(
                    "monte_carlo.moment_cone_deg".into(),
                    span,
                    "moment = \"cone\" needs moment_cone_deg",
                ));
            };
            let a = d.finite("monte_carlo.moment_cone_deg".into(), v)?;
            if !(0.0..=180.0).contains(&a) || nominal.norm() == 0.0 {
                return Err(d.invalid(
                    "monte_carlo.moment_cone_deg".into(),
                    v.span(),
                    format!(
                        "needs a half angle in [0, 180]° (got {a}) and a non-zero \
                         disturbance.body_moment_am2"
                    ),
                ));
            }
            MomentSpread::Cone {
                half_angle_rad: a.to_radians(),
            }
        }
        other => {
            let span = r.moment.as_ref().map_or(0..0, |m| m.span());
            return Err(d.invalid(
                "monte_carlo.moment".into(),
                span,
                format!(
                    "unknown moment spread {other:?}, expected \"nominal\", \"sphere\" or \"cone\""
                ),
            ));
        }
    };
    let seed = match &r.seed {
        None => 2026,
        Some(v) if *v.get_ref() >= 0 => *v.get_ref() as u64,
        Some(v) => {
            return Err(d.invalid(
                "monte_carlo.seed".into(),
                v.span(),
                format!("must be >= 0 (got {})", v.get_ref()),
            ));
        }
    };
    let percentiles = match &r.percentiles {
        None => vec![5.0, 50.0, 95.0],
        Some(list) => {
            let ps = list
                .get_ref()
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let x = d.finite(format!("monte_carlo.percentiles[{i}]"), p)?;
                    if !(0.0..=100.0).contains(&x) {
                        return Err(d.invalid(
                            format!("monte_carlo.percentiles[{i}]"),
                            p.span(),
                            format!("must lie in [0, 100] (got {x})"),
                        ));
                    }
                    Ok(x)
                })
                .collect::<Result<Vec<_>, TomlError>>()?;
            // Each percentile names a column of the bands files: a repeat would name two.
            if let Some(i) = (1..ps.len()).find(|&i| ps[..i].contains(&ps[i])) {
                return Err(d.invalid(
                    format!("monte_carlo.percentiles[{i}]"),
                    list.get_ref()[i].span(),
                    format!("{} is given twice", ps[i]),
                ));
            }
            if ps.is_empty() {
                return Err(d.invalid(
                    "monte_carlo.percentiles".into(),
                    list.span(),
                    "needs at least one percentile",
                ));
            }
            ps
        }
    };
    Ok(MonteCarloSettings {
        seed,
        params: UncertainParams {
            mass: normal("mass_rel_sigma", &r.mass_rel_sigma, def.mass)?,
            buoyancy: normal("buoyancy_rel_sigma", &r.buoyancy_rel_sigma, def.buoyancy)?,
            damping: uniform(
                "damping_rel_half_width",
                &r.damping_rel_half_width,
                def.damping,
            )?,
            added_mass: uniform(
                "added_mass_rel_half_width",
                &r.added_mass_rel_half_width,
                def.added_mass,
            )?,
            cg_z: normal("cg_z_rel_sigma", &r.cg_z_rel_sigma, def.cg_z)?,
            max_thrust: uniform(
                "max_thrust_rel_half_width",
                &r.max_thrust_rel_half_width,
                def.max_thrust,
            )?,
            moment,
        },
        percentiles,
    })
}
