//! Simulation scenario files (TOML) for `fluxmap simulate`, e.g. `scenarios/pid-400s.toml`,
//! parsed into a [`crate::blimp::scenario::Scenario`] (schema: `docs/scenario-toml.md`).
//! Paths are relative to the scenario file; positions in the FCC frame (SPEC §1: origin at
//! the IP, z along the beam, y up), SI units.
//!
//! ```toml
//! vehicle = "../vehicles/balloon1.toml"  # vehicle file (src/io/files/vehicle_toml.rs)
//! attitude = "euler"                     # optional: "euler" (default; a run reaching
//!                                        #   θ = ±90° stops with an error) or "quaternion"
//!
//! [route]                                # LSPB through via points (thesis §4.4.3)
//! via_fcc_m = [[0, -10, -40], [0, 12, -40], [0, 12, 40], [0, -10, 40]]
//! durations_s = [100, 200, 100]          # n - 1 segment durations, > 0
//! blends_s = [5, 10, 10, 5]              # n blend durations
//! dt_s = 0.1                             # optional: control period, default 0.1 s
//!
//! # ... or, instead of [route], hold one point (any controller; meant for station keeping):
//! # [hold]
//! # position_fcc_m = [0, -5, -30]        # the pose held: this point, level, nose along +z
//! # duration_s = 120                     # simulated time, > 0
//! # dt_s = 0.1                           # optional, as in [route]
//!
//! [controller]
//! kind = "pid"                           # the cascade PID autopilot (thesis §5.5)
//! # kind = "computed_torque"             # thesis appendix C.4.2, allocated to the thrusters
//! # kp_per_s2 = 60                       #   optional, default 60 (thesis)
//! # kd_per_s = 15.49                     #   optional, default 2√60 (thesis)
//! # feed_forward = true                  #   optional, default true: cancel the magnetic
//! #                                      #   wrench at the current state (same map and load)
//! # allocation_weights = [1, 1, 1, 1, 1, 1]  # optional: thrust-allocation weights on
//! #                                      #   [X, Y, Z, K, M, N], default all 1
//! # kind = "lqr"                         # src/blimp/sim/lqr_autopilot.rs; Bryson's rule from
//! # max_position_m = 0.1                 #   the largest deviations, all optional (defaults
//! # max_velocity_m_s = 1                 #   shown; the thrust ones default to the thrusters'
//! # max_pitch_rate_rad_s = 2             #   T_max); yaw by the PID autopilot's yaw loop
//! # max_pitch_rad = 1
//! # max_surge_thrust_n = 0.6
//! # max_vertical_thrust_n = 0.3
//! # kind = "station_keeping"             # src/blimp/sim/station_autopilot.rs: altitude PD
//! # range_alpha = 0.5                    #   on the smoothed range, yaw PID, horizontal PD on
//! # median_window = 5                    #   median-filtered tracking data; holds the
//! # bandwidth_rad_s = 0.5                #   reference (the [hold] point, or the route)
//!
//! [disturbance]                          # optional table
//! body_moment_am2 = [1, 0, 1]            # total moment fixed in body axes (A·m²), or:
//! # motors = "default"                   # one dipole per motor (MagneticLoad::default_motors)
//! # rotor_angle_deg = 0                  #   optional: rotor angle at t = 0 (all motors)
//! # rotor_rate_deg_s = 0                 #   optional: rotor spin rate; 0 = fixed rotors
//! map = "cavern-field.h5"                # field map (HDF5); `--map` overrides
//!
//! [vehicle_override]                     # optional table
//! thrusters = "ideal_six_axis"           # blimp::thrusters::ideal_six_axis: fully actuated
//! max_thrust_n = 0.3                     # optional, default the vehicle's largest T_max
//! ```
//!
//! An optional `[monte_carlo]` table sets what `--monte-carlo N` draws
//! (src/io/files/monte_carlo_toml.rs).
//!
//! `body_moment_am2` and `motors` are mutually exclusive. Spinning rotors are sampled by the
//! integrator (4 RK4 stages per control period): a real rotor speed (thousands of rpm) is
//! aliased, so use the rate only for slow rotation studies.
//!
//! Unknown keys, wrong types, arrays of the wrong length (short or long), values outside the
//! ranges below, keys of another controller kind and an unknown kind are errors naming the
//! key and its line; so are invalid routes (the trajectory's own message, at
//! `route.durations_s`). Whether a moment has a map to act in is the caller's check (`--map`
//! may supply it); how many samples a run needs (duration / dt) is checked against memory by
//! the command.
//!
//! Valid ranges (inclusive; generous, not tuned to the shipped files):
//!
//! | key | range |
//! |---|---|
//! | `via_fcc_m`, `position_fcc_m` components | \|x\| ≤ 1e6 m |
//! | `durations_s`, `duration_s` | (0, 1e7] s |
//! | `blends_s` | [0, 1e7] s |
//! | `dt_s` | [1e-6, 1e3] s |
//! | `kp_per_s2`, `kd_per_s`, `bandwidth_rad_s` | (0, 1e6] (s⁻², s⁻¹, rad/s) |
//! | `allocation_weights` entries | [0, 1e6] |
//! | `max_position_m`, `max_velocity_m_s`, `max_pitch_rate_rad_s`, `max_pitch_rad`, `max_*_thrust_n` | (0, 1e6] (SI) |
//! | `range_alpha` | (0, 1] |
//! | `median_window` | odd, 1 ≤ w ≤ 1001 |
//! | `body_moment_am2` components | \|m\| ≤ 1e6 A·m² |
//! | `rotor_angle_deg` | \|α₀\| ≤ 1e6 ° |
//! | `rotor_rate_deg_s` | \|ω\| ≤ 1e7 °/s |
//! | `vehicle_override.max_thrust_n` | (0, 1e6] N |

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::blimp::scenario::{ControllerSpec, MotorsSpec, Scenario, ThrusterOverride};
use crate::blimp::sim::lqr_autopilot::LqrSettings;
use crate::blimp::sim::runner::Attitude;
use crate::blimp::sim::station_autopilot::StationSettings;
use crate::blimp::thrusters::ideal_six_axis;
use crate::blimp::trajectory::Lspb3;
use crate::blimp::vehicle::Vehicle;
use crate::io::files::monte_carlo_toml::{RawMonteCarlo, monte_carlo_settings};
use crate::io::files::vehicle_toml::load_vehicle;
use crate::io::formats::toml_diag::{self, Diag, Exact, Limits, TomlError};
use crate::math::Vec3;

type S<T> = Spanned<T>;

const POSITION_M: Limits = Limits::magnitude(1e6, "m");
const DURATION_S: Limits = Limits::positive(1e7, "s");
const BLEND_S: Limits = Limits::closed(0.0, 1e7, "s");
const DT_S: Limits = Limits::closed(1e-6, 1e3, "s");
/// Gains, bandwidths and the LQR's largest deviations (SI units of each key).
const SETTING: Limits = Limits::positive(1e6, "");
const WEIGHT: Limits = Limits::closed(0.0, 1e6, "");
const ALPHA: Limits = Limits::positive(1.0, "");
const MAX_MEDIAN_WINDOW: i64 = 1001;
const MOMENT_AM2: Limits = Limits::magnitude(1e6, "A·m²");
const ROTOR_ANGLE_DEG: Limits = Limits::magnitude(1e6, "°");
const ROTOR_RATE_DEG_S: Limits = Limits::magnitude(1e7, "°/s");
const THRUST_N: Limits = Limits::positive(1e6, "N");

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    vehicle: S<String>,
    route: Option<RawRoute>,
    hold: Option<RawHold>,
    controller: RawController,
    disturbance: Option<RawDisturbance>,
    vehicle_override: Option<RawOverride>,
    attitude: Option<S<String>>,
    monte_carlo: Option<RawMonteCarlo>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoute {
    via_fcc_m: S<Vec<Exact<S<f64>, 3>>>,
    durations_s: S<Vec<S<f64>>>,
    blends_s: S<Vec<S<f64>>>,
    dt_s: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHold {
    position_fcc_m: Exact<S<f64>, 3>,
    duration_s: S<f64>,
    dt_s: Option<S<f64>>,
}

/// All keys of every kind; [`controller`] refuses those that do not belong to the kind.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    kind: S<String>,
    kp_per_s2: Option<S<f64>>,
    kd_per_s: Option<S<f64>>,
    feed_forward: Option<S<bool>>,
    allocation_weights: Option<Exact<S<f64>, 6>>,
    max_position_m: Option<S<f64>>,
    max_velocity_m_s: Option<S<f64>>,
    max_pitch_rate_rad_s: Option<S<f64>>,
    max_pitch_rad: Option<S<f64>>,
    max_surge_thrust_n: Option<S<f64>>,
    max_vertical_thrust_n: Option<S<f64>>,
    range_alpha: Option<S<f64>>,
    median_window: Option<S<i64>>,
    bandwidth_rad_s: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDisturbance {
    body_moment_am2: Option<Exact<S<f64>, 3>>,
    motors: Option<S<String>>,
    rotor_angle_deg: Option<S<f64>>,
    rotor_rate_deg_s: Option<S<f64>>,
    map: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOverride {
    thrusters: S<String>,
    max_thrust_n: Option<S<f64>>,
}

fn vec3(d: &Diag<'_>, key: &str, v: &[S<f64>; 3], lim: Limits) -> Result<Vec3, TomlError> {
    let c = |k: usize| d.within(format!("{key}[{k}]"), &v[k], lim);
    Ok(Vec3::new(c(0)?, c(1)?, c(2)?))
}

/// The route of `[route]`, or the held point of `[hold]` as a route at rest; with Δt.
fn reference(d: &Diag<'_>, raw: &RawScenario) -> Result<(Lspb3, Option<Vec3>, f64), TomlError> {
    let dt = |v: &Option<S<f64>>, key: &str| match v {
        Some(v) => d.within(key.into(), v, DT_S),
        None => Ok(0.1),
    };
    match (&raw.route, &raw.hold) {
        (Some(r), None) => {
            let via = r
                .via_fcc_m
                .get_ref()
                .iter()
                .enumerate()
                .map(|(i, p)| vec3(d, &format!("route.via_fcc_m[{i}]"), p, POSITION_M))
                .collect::<Result<Vec<_>, TomlError>>()?;
            let list = |key: &str, v: &S<Vec<S<f64>>>, lim: Limits| {
                v.get_ref()
                    .iter()
                    .enumerate()
                    .map(|(i, x)| d.within(format!("route.{key}[{i}]"), x, lim))
                    .collect::<Result<Vec<_>, TomlError>>()
            };
            let durations = list("durations_s", &r.durations_s, DURATION_S)?;
            let blends = list("blends_s", &r.blends_s, BLEND_S)?;
            let route = Lspb3::new(&via, &durations, &blends)
                .map_err(|e| d.invalid("route".into(), r.durations_s.span(), e.to_string()))?;
            Ok((route, None, dt(&r.dt_s, "route.dt_s")?))
        }
        (None, Some(h)) => {
            let p = vec3(d, "hold.position_fcc_m", &h.position_fcc_m, POSITION_M)?;
            let duration = d.within("hold.duration_s".into(), &h.duration_s, DURATION_S)?;
            // Two equal via points: the LSPB is the point at rest (its blends do not matter).
            let blend = 0.25 * duration;
            let route = Lspb3::new(&[p, p], &[duration], &[blend, blend])
                .map_err(|e| d.invalid("hold".into(), h.duration_s.span(), e.to_string()))?;
            Ok((route, Some(p), dt(&h.dt_s, "hold.dt_s")?))
        }
        (Some(r), Some(h)) => Err(d.invalid(
            "hold".into(),
            h.duration_s.span(),
            format!(
                "a scenario has either [route] (line {}) or [hold], not both",
                d.line(r.durations_s.span())
            ),
        )),
        (None, None) => Err(d.invalid(
            "route".into(),
            0..0,
            "missing: give a [route] or a [hold] table",
        )),
    }
}

/// An optional controller key: name, span of its value if given, the kinds that accept it.
type KindKey<'a> = (&'a str, Option<std::ops::Range<usize>>, &'a [&'a str]);

fn controller(d: &Diag<'_>, c: &RawController) -> Result<ControllerSpec, TomlError> {
    let kind = c.kind.get_ref().as_str();
    // (key, line span if present) of every optional key, and the kinds it belongs to.
    let keys: [KindKey<'_>; 13] = [
        (
            "kp_per_s2",
            c.kp_per_s2.as_ref().map(|v| v.span()),
            &["computed_torque"],
        ),
        (
            "kd_per_s",
            c.kd_per_s.as_ref().map(|v| v.span()),
            &["computed_torque"],
        ),
        (
            "feed_forward",
            c.feed_forward.as_ref().map(|v| v.span()),
            &["computed_torque"],
        ),
        (
            "allocation_weights",
            c.allocation_weights.as_ref().map(|v| v[0].span()),
            &["computed_torque"],
        ),
        (
            "max_position_m",
            c.max_position_m.as_ref().map(|v| v.span()),
            &["lqr"],
        ),
        (
            "max_velocity_m_s",
            c.max_velocity_m_s.as_ref().map(|v| v.span()),
            &["lqr"],
        ),
        (
            "max_pitch_rate_rad_s",
            c.max_pitch_rate_rad_s.as_ref().map(|v| v.span()),
            &["lqr"],
        ),
        (
            "max_pitch_rad",
            c.max_pitch_rad.as_ref().map(|v| v.span()),
            &["lqr"],
        ),
        (
            "max_surge_thrust_n",
            c.max_surge_thrust_n.as_ref().map(|v| v.span()),
            &["lqr"],
        ),
        (
            "max_vertical_thrust_n",
            c.max_vertical_thrust_n.as_ref().map(|v| v.span()),
            &["lqr"],
        ),
        (
            "range_alpha",
            c.range_alpha.as_ref().map(|v| v.span()),
            &["station_keeping"],
        ),
        (
            "median_window",
            c.median_window.as_ref().map(|v| v.span()),
            &["station_keeping"],
        ),
        (
            "bandwidth_rad_s",
            c.bandwidth_rad_s.as_ref().map(|v| v.span()),
            &["station_keeping"],
        ),
    ];
    const KINDS: [&str; 4] = ["pid", "computed_torque", "lqr", "station_keeping"];
    if !KINDS.contains(&kind) {
        return Err(d.invalid(
            "controller.kind".into(),
            c.kind.span(),
            format!("unknown controller {kind:?}, expected one of {KINDS:?}"),
        ));
    }
    for (key, span, kinds) in keys {
        if let Some(span) = span
            && !kinds.contains(&kind)
        {
            return Err(d.invalid(
                format!("controller.{key}"),
                span,
                format!("not a setting of kind {kind:?} (it belongs to {kinds:?})"),
            ));
        }
    }
    let positive = |key: &str, v: &Option<S<f64>>| -> Result<Option<f64>, TomlError> {
        v.as_ref()
            .map(|v| d.within(format!("controller.{key}"), v, SETTING))
            .transpose()
    };
    Ok(match kind {
        "pid" => ControllerSpec::Pid,
        "computed_torque" => ControllerSpec::ComputedTorque {
            kp_per_s2: positive("kp_per_s2", &c.kp_per_s2)?.unwrap_or(60.0),
            kd_per_s: positive("kd_per_s", &c.kd_per_s)?.unwrap_or(2.0 * 60f64.sqrt()),
            feed_forward: c.feed_forward.as_ref().is_none_or(|v| *v.get_ref()),
            allocation_weights: match &c.allocation_weights {
                Some(w) => {
                    let mut out = [0.0; 6];
                    for (k, v) in w.iter().enumerate() {
                        out[k] =
                            d.within(format!("controller.allocation_weights[{k}]"), v, WEIGHT)?;
                    }
                    out
                }
                None => [1.0; 6],
            },
        },
        "lqr" => {
            let def = LqrSettings::default();
            ControllerSpec::Lqr(LqrSettings {
                max_position_m: positive("max_position_m", &c.max_position_m)?
                    .unwrap_or(def.max_position_m),
                max_velocity_m_s: positive("max_velocity_m_s", &c.max_velocity_m_s)?
                    .unwrap_or(def.max_velocity_m_s),
                max_pitch_rate_rad_s: positive("max_pitch_rate_rad_s", &c.max_pitch_rate_rad_s)?
                    .unwrap_or(def.max_pitch_rate_rad_s),
                max_pitch_rad: positive("max_pitch_rad", &c.max_pitch_rad)?
                    .unwrap_or(def.max_pitch_rad),
                max_surge_thrust_n: positive("max_surge_thrust_n", &c.max_surge_thrust_n)?,
                max_vertical_thrust_n: positive("max_vertical_thrust_n", &c.max_vertical_thrust_n)?,
            })
        }
        _ => {
            let def = StationSettings::default();
            let alpha = match &c.range_alpha {
                Some(v) => d.within("controller.range_alpha".into(), v, ALPHA)?,
                None => def.range_alpha,
            };
            let window = match &c.median_window {
                Some(v) => {
                    let w = *v.get_ref();
                    if !(1..=MAX_MEDIAN_WINDOW).contains(&w) || w % 2 == 0 {
                        return Err(d.invalid(
                            "controller.median_window".into(),
                            v.span(),
                            format!("must be odd and in [1, {MAX_MEDIAN_WINDOW}] (got {w})"),
                        ));
                    }
                    w as usize
                }
                None => def.median_window,
            };
            ControllerSpec::StationKeeping(StationSettings {
                range_alpha: alpha,
                median_window: window,
                bandwidth_rad_s: positive("bandwidth_rad_s", &c.bandwidth_rad_s)?
                    .unwrap_or(def.bandwidth_rad_s),
                floor_down_m: def.floor_down_m,
            })
        }
    })
}

/// Moment, motors and map of `[disturbance]`.
type DisturbanceParts = (Option<Vec3>, Option<MotorsSpec>, Option<PathBuf>);

fn disturbance(
    d: &Diag<'_>,
    dist: &RawDisturbance,
    dir: &Path,
) -> Result<DisturbanceParts, TomlError> {
    let moment = dist
        .body_moment_am2
        .as_ref()
        .map(|m| vec3(d, "disturbance.body_moment_am2", m, MOMENT_AM2))
        .transpose()?;
    let motors = match &dist.motors {
        Some(m) => {
            if m.get_ref() != "default" {
                return Err(d.invalid(
                    "disturbance.motors".into(),
                    m.span(),
                    format!("unknown motor set {:?}, expected \"default\"", m.get_ref()),
                ));
            }
            if moment.is_some() {
                return Err(d.invalid(
                    "disturbance.motors".into(),
                    m.span(),
                    "give either body_moment_am2 or motors, not both",
                ));
            }
            let deg = |key: &str, v: &Option<S<f64>>, lim| -> Result<f64, TomlError> {
                Ok(v.as_ref()
                    .map(|v| d.within(format!("disturbance.{key}"), v, lim))
                    .transpose()?
                    .unwrap_or(0.0)
                    .to_radians())
            };
            Some(MotorsSpec {
                rotor_angle_rad: deg("rotor_angle_deg", &dist.rotor_angle_deg, ROTOR_ANGLE_DEG)?,
                rotor_rate_rad_s: deg(
                    "rotor_rate_deg_s",
                    &dist.rotor_rate_deg_s,
                    ROTOR_RATE_DEG_S,
                )?,
            })
        }
        None => {
            for (key, v) in [
                ("rotor_angle_deg", &dist.rotor_angle_deg),
                ("rotor_rate_deg_s", &dist.rotor_rate_deg_s),
            ] {
                if let Some(v) = v {
                    return Err(d.invalid(
                        format!("disturbance.{key}"),
                        v.span(),
                        "a rotor setting needs `motors`",
                    ));
                }
            }
            None
        }
    };
    Ok((moment, motors, dist.map.as_ref().map(|m| dir.join(m))))
}

fn apply_override(
    d: &Diag<'_>,
    o: &RawOverride,
    vehicle: Vehicle,
) -> Result<(Vehicle, ThrusterOverride), TomlError> {
    if o.thrusters.get_ref() != "ideal_six_axis" {
        return Err(d.invalid(
            "vehicle_override.thrusters".into(),
            o.thrusters.span(),
            format!(
                "unknown thruster set {:?}, expected \"ideal_six_axis\"",
                o.thrusters.get_ref()
            ),
        ));
    }
    let max_thrust_n = match &o.max_thrust_n {
        Some(v) => d.within("vehicle_override.max_thrust_n".into(), v, THRUST_N)?,
        None => vehicle
            .thrusters()
            .iter()
            .map(|t| t.max_thrust_n)
            .fold(0.0, f64::max),
    };
    let mut params = vehicle.params().clone();
    params.thrusters = ideal_six_axis(max_thrust_n);
    let vehicle = Vehicle::new(params).map_err(|e| {
        d.invalid(
            "vehicle_override.thrusters".into(),
            o.thrusters.span(),
            e.to_string(),
        )
    })?;
    Ok((vehicle, ThrusterOverride::IdealSixAxis { max_thrust_n }))
}

/// Parse and validate a scenario from TOML text; `origin` names the file in messages and
/// relative paths are resolved against `dir`. The vehicle file is read and validated too.
pub fn parse_scenario(text: &str, origin: &str, dir: &Path) -> Result<Scenario, TomlError> {
    let raw: RawScenario = toml_diag::from_str(text, origin)?;
    let d = Diag { text, origin };
    let (route, hold_fcc_m, dt_s) = reference(&d, &raw)?;
    let controller = controller(&d, &raw.controller)?;
    let (body_moment_am2, motors, map_path) = match &raw.disturbance {
        None => (None, None, None),
        Some(dist) => disturbance(&d, dist, dir)?,
    };
    let vehicle_path = dir.join(raw.vehicle.get_ref());
    // A file that cannot be read is the scenario's `vehicle` key's problem; errors inside
    // the vehicle file name that file.
    let vehicle = load_vehicle(&vehicle_path).map_err(|e| match e {
        TomlError::Io { origin, source } => d.invalid(
            "vehicle".into(),
            raw.vehicle.span(),
            format!("cannot read {origin}: {source}"),
        ),
        other => other,
    })?;
    let (vehicle, thrusters_override) = match &raw.vehicle_override {
        Some(o) => {
            let (v, o) = apply_override(&d, o, vehicle)?;
            (v, Some(o))
        }
        None => (vehicle, None),
    };
    let attitude = match &raw.attitude {
        None => Attitude::Euler,
        Some(a) => match a.get_ref().as_str() {
            "euler" => Attitude::Euler,
            "quaternion" => Attitude::Quaternion,
            other => {
                return Err(d.invalid(
                    "attitude".into(),
                    a.span(),
                    format!("unknown attitude {other:?}, expected \"euler\" or \"quaternion\""),
                ));
            }
        },
    };
    let monte_carlo = monte_carlo_settings(&d, raw.monte_carlo.as_ref(), body_moment_am2)?;
    Ok(Scenario {
        vehicle_path,
        vehicle,
        route,
        hold_fcc_m,
        dt_s,
        controller,
        body_moment_am2,
        motors,
        map_path,
        thrusters_override,
        attitude,
        monte_carlo,
    })
}

/// Read and validate a scenario file (and the vehicle file it names).
pub fn load_scenario(path: &Path) -> Result<Scenario, TomlError> {
    let text = toml_diag::read_text(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    parse_scenario(&text, &path.display().to_string(), dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "vehicle = \"../vehicles/balloon1.toml\"\n\
        [route]\n\
        via_fcc_m = [[0, -10, -40], [0, 12, -40], [0, 12, 40]]\n\
        durations_s = [100, 200]\n\
        blends_s = [5, 10, 5]\n\
        dt_s = 0.1\n\
        [controller]\n\
        kind = \"computed_torque\"\n\
        allocation_weights = [1, 1, 1, 1, 1, 1]\n\
        [disturbance]\n\
        body_moment_am2 = [1e-3, 0, 0]\n\
        [monte_carlo]\n\
        moment_magnitude_am2 = 1e-3\n";

    fn parse(text: &str) -> Result<Scenario, TomlError> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        parse_scenario(text, "s.toml", &dir)
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn good_scenario_parses() {
        let s = parse(GOOD).unwrap();
        assert_eq!(s.dt_s, 0.1);
    }

    #[test]
    fn shipped_scenarios_are_within_the_ranges() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        for e in std::fs::read_dir(&dir).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "toml") {
                load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
            }
        }
    }

    #[test]
    fn arrays_of_the_wrong_length_name_key_and_line() {
        for (from, to, line, key) in [
            ("[0, 12, 40]]", "[0, 12, 40, 1]]", 3, "via_fcc_m"),
            (
                "[1, 1, 1, 1, 1, 1]",
                "[1, 1, 1, 1, 1, 1, 1]",
                9,
                "allocation_weights",
            ),
            ("[1e-3, 0, 0]", "[1e-3, 0, 0, 0]", 11, "body_moment_am2"),
        ] {
            let e = err(&GOOD.replace(from, to));
            assert!(
                e.contains(&format!("s.toml:{line}:")) && e.contains(key) && e.contains("length"),
                "{to}: {e}"
            );
        }
    }

    #[test]
    fn out_of_range_values_name_key_and_line() {
        for (from, to, line, key) in [
            (
                "durations_s = [100, 200]",
                "durations_s = [100, 1e308]",
                4,
                "route.durations_s[1]",
            ),
            (
                "blends_s = [5, 10, 5]",
                "blends_s = [5, 1e9, 5]",
                5,
                "route.blends_s[1]",
            ),
            ("dt_s = 0.1", "dt_s = 1e-9", 6, "route.dt_s"),
            (
                "[0, 12, -40]",
                "[0, 1e308, -40]",
                3,
                "route.via_fcc_m[1][1]",
            ),
            (
                "[1, 1, 1, 1, 1, 1]",
                "[1, 1, 1e308, 1, 1, 1]",
                9,
                "allocation_weights[2]",
            ),
            ("[1e-3, 0, 0]", "[1e308, 0, 0]", 11, "body_moment_am2[0]"),
            (
                "moment_magnitude_am2 = 1e-3",
                "moment_magnitude_am2 = 1e308",
                13,
                "monte_carlo.moment_magnitude_am2",
            ),
            (
                "kind = \"computed_torque\"",
                "kind = \"computed_torque\"\nkp_per_s2 = 1e308",
                9,
                "kp_per_s2",
            ),
        ] {
            let e = err(&GOOD.replace(from, to));
            assert!(
                e.contains(&format!("s.toml:{line}:"))
                    && e.contains(key)
                    && e.contains("must lie in"),
                "{to}: {e}"
            );
        }
    }
}
