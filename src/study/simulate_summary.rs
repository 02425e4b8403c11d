//! The figures of merit of a `fluxmap simulate` run for its `--json` summary (issue 5):
//! tracking error, thrust use and saturation per thruster, the magnetic peaks with where
//! and when they occur, and clearances per obstacle.
//!
//! Frames and units: positions in FCC (m), wrench in body axes about the CV (N, N·m), B in
//! FCC (T), times in s.

use serde_json::{Value, json};

use crate::blimp::collision::{Clearance, ClearanceReport};
use crate::blimp::magnetic::position_fcc;
use crate::blimp::sim::log::SimLog;
use crate::blimp::thrusters::Thruster;
use crate::math::{Vec3, frames};

fn point(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn clearance_json(c: &Clearance) -> Value {
    json!({
        "distance_m": c.distance_m,
        "time_s": c.time_s,
        "position_fcc_m": point(&c.point_fcc),
    })
}

/// A clearance report: detector, nearest wall, every wall (keyed by `Wall::name`), the
/// check's resolution and whether the hull leaves the cavern.
pub fn clearance_report_json(r: &ClearanceReport) -> Value {
    let walls: serde_json::Map<String, Value> = r
        .walls
        .iter()
        .map(|(w, c)| (w.name().to_string(), clearance_json(c)))
        .collect();
    let mut nearest = clearance_json(&r.cavern);
    nearest["wall"] = json!(r.cavern_wall.name());
    json!({
        "detector": clearance_json(&r.detector),
        "cavern_nearest_wall": nearest,
        "cavern_walls": walls,
        "leaves_cavern": r.leaves_cavern(),
        "max_step_m": r.max_step_m,
    })
}

/// The sample index where `v(k)` is largest (first one on ties).
fn argmax(n: usize, v: impl Fn(usize) -> f64) -> usize {
    (0..n).fold(0, |best, k| if v(k) > v(best) { k } else { best })
}

/// Time and FCC position of sample `k`, merged into `extra`.
fn at(log: &SimLog, k: usize, mut extra: Value) -> Value {
    extra["time_s"] = json!(log.t[k]);
    extra["position_fcc_m"] = json!(point(&position_fcc(&log.eta[k])));
    extra
}

/// Tracking error: RMS and largest ‖e‖ of position (with its time), per FCC axis, and the
/// largest attitude error per Euler angle.
pub fn tracking_json(log: &SimLog) -> Value {
    let n = log.len();
    let fcc: Vec<Vec3> = log
        .error
        .iter()
        .map(|e| frames::ned_to_fcc() * Vec3::new(e[0], e[1], e[2]))
        .collect();
    let kmax = argmax(n, |k| fcc[k].norm());
    let rms_axis = |i: usize| (fcc.iter().map(|e| e[i] * e[i]).sum::<f64>() / n as f64).sqrt();
    let max_axis = |i: usize| fcc.iter().fold(0.0f64, |m, e| m.max(e[i].abs()));
    let max_angle = |i: usize| log.error.iter().fold(0.0f64, |m, e| m.max(e[3 + i].abs()));
    json!({
        "rms_position_error_m": (fcc.iter().map(|e| e.norm_squared()).sum::<f64>() / n as f64).sqrt(),
        "max_position_error": at(log, kmax, json!({ "error_m": fcc[kmax].norm() })),
        "rms_position_error_fcc_xyz_m": [rms_axis(0), rms_axis(1), rms_axis(2)],
        "max_abs_position_error_fcc_xyz_m": [max_axis(0), max_axis(1), max_axis(2)],
        "max_abs_attitude_error_phi_theta_psi_rad": [max_angle(0), max_angle(1), max_angle(2)],
    })
}

/// Thrust use: per thruster the largest |command|, its limit, the fraction used and the
/// time at the limit; overall the largest |command| and the time any thruster is at its
/// limit.
pub fn thrust_json(log: &SimLog, thrusters: &[Thruster]) -> Value {
    let n = log.len();
    let dt = log.control_period_s();
    let per: Vec<Value> = thrusters
        .iter()
        .enumerate()
        .map(|(j, th)| {
            let max = (0..n).fold(0.0f64, |m, k| m.max(log.commands(k)[j].abs()));
            let saturated = (0..n).filter(|&k| log.saturated_at(k)[j]).count();
            json!({
                "name": th.name,
                "max_abs_thrust_n": max,
                "max_thrust_n": th.max_thrust_n,
                "fraction_of_max": max / th.max_thrust_n,
                "saturation_time_s": saturated as f64 * dt,
            })
        })
        .collect();
    let s = log.summary();
    json!({
        "max_abs_thrust_n": s.max_thrust_n,
        "saturation_time_s": s.saturation_time_s,
        "thrusters": per,
    })
}

/// Magnetic peaks: per body axis the torque of largest magnitude (signed) with its time and
/// position, the largest |F| (with the body force vector there) and the largest |B| at the
/// CV along the flown path.
pub fn magnetic_json(log: &SimLog, b_cv_fcc: &[Vec3]) -> Value {
    let n = log.len();
    let d = &log.disturbance;
    let torque: Vec<Value> = (0..3)
        .map(|i| {
            let k = argmax(n, |k| d[k][3 + i].abs());
            at(log, k, json!({ "torque_nm": d[k][3 + i] }))
        })
        .collect();
    let force = |k: usize| Vec3::new(d[k][0], d[k][1], d[k][2]);
    let kf = argmax(n, |k| force(k).norm());
    let kb = argmax(n, |k| b_cv_fcc[k].norm());
    json!({
        "peak_torque_body": { "x": torque[0], "y": torque[1], "z": torque[2] },
        "peak_force": at(log, kf, json!({
            "magnitude_n": force(kf).norm(),
            "force_body_n": point(&force(kf)),
        })),
        "max_b": at(log, kb, json!({
            "magnitude_t": b_cv_fcc[kb].norm(),
            "b_fcc_t": point(&b_cv_fcc[kb]),
        })),
    })
}

/// The stderr warnings of a clearance report (`what`: "the planned route", "the flown
/// path"): one line per wall the hull crosses and one for detector contact.
pub fn clearance_warnings(what: &str, r: &ClearanceReport) -> Vec<String> {
    let mut out = Vec::new();
    if r.detector.distance_m <= 0.0 {
        let c = &r.detector;
        out.push(format!(
            "warning: {what} touches the detector envelope: clearance {:.4} m at t = {} s, \
             centre ({}, {}, {}) m FCC",
            c.distance_m, c.time_s, c.point_fcc.x, c.point_fcc.y, c.point_fcc.z
        ));
    }
    for (w, c) in &r.walls {
        if c.distance_m <= 0.0 {
            out.push(format!(
                "warning: {what} leaves the cavern through the {} wall: clearance {:.4} m at \
                 t = {} s, centre ({}, {}, {}) m FCC",
                w.name(),
                c.distance_m,
                c.time_s,
                c.point_fcc.x,
                c.point_fcc.y,
                c.point_fcc.z
            ));
        }
    }
    out
}
