//! Trajectories (LSPB, cubic, quintic), route sampling and collision clearance (issue 5,
//! SPEC §5.1, §2.1). Run with `--nocapture` to see the measured continuity jumps and
//! clearances quoted in validation/blimp.md#trajectories-clearance-and-magnetic-disturbance.

use fluxmap::blimp::collision::{
    BlimpHull, Cavern, CollisionError, DetectorEnvelope, PathPose, Scene, Wall,
};
use fluxmap::blimp::route::{route_poses, sample_times};
use fluxmap::blimp::trajectory::{
    Cubic, Lspb, Lspb3, Quintic, TrajectoryError, thesis_route_120s, thesis_route_400s,
};
use fluxmap::field::disturbance::body_to_fcc;
use fluxmap::math::{Mat3, Vec3};
use nalgebra::{Matrix4, Matrix6, Vector4, Vector6};

/// Blimpduino balloon 1 (SPEC §5): a = 0.4064 m, b = 0.150 m.
const HULL: BlimpHull = BlimpHull {
    semi_major_m: 0.4064,
    semi_minor_m: 0.150,
};

/// Largest jumps of position and velocity across every piece boundary of `traj`, from
/// one-sided samples `eps` away, with the part the smooth motion explains removed.
fn boundary_jumps(traj: &Lspb, eps: f64) -> (f64, f64) {
    let (mut dp, mut dv) = (0.0f64, 0.0f64);
    for &t in &traj.boundaries()[1..] {
        let (l, r) = (traj.sample(t - eps), traj.sample(t + eps));
        // Predict each side to t with its own velocity/acceleration and compare there.
        let pl = l.position + l.velocity * eps + 0.5 * l.acceleration * eps * eps;
        let pr = r.position - r.velocity * eps + 0.5 * r.acceleration * eps * eps;
        let vl = l.velocity + l.acceleration * eps;
        let vr = r.velocity - r.acceleration * eps;
        dp = dp.max((pl - pr).abs());
        dv = dv.max((vl - vr).abs());
    }
    (dp, dv)
}

fn uneven_route() -> Lspb {
    Lspb::new(
        &[2.0, -3.0, -3.0, 7.5, 1.0, 4.0],
        &[6.0, 3.0, 9.0, 4.0, 5.0],
        &[1.5, 0.7, 2.0, 1.1, 3.0, 0.4],
    )
    .unwrap()
}

#[test]
fn lspb_position_and_velocity_are_continuous_at_every_blend_boundary() {
    let eps = 1e-6;
    let mut cases: Vec<(String, Lspb)> = vec![("uneven 6-point".into(), uneven_route())];
    for (name, r) in [
        ("400 s", thesis_route_400s()),
        ("120 s", thesis_route_120s()),
    ] {
        for (k, axis) in r.axes().iter().enumerate() {
            cases.push((format!("thesis {name} axis {k}"), axis.clone()));
        }
    }
    for (name, traj) in &cases {
        let (dp, dv) = boundary_jumps(traj, eps);
        println!("LSPB {name}: max |Δposition| = {dp:.3e} m, max |Δvelocity| = {dv:.3e} m/s");
        assert!(dp < 1e-12, "{name}: position jump {dp}");
        assert!(dv < 1e-12, "{name}: velocity jump {dv}");
        // The acceleration does jump at boundaries (a blend starts): the one-sided samples
        // resolve a discontinuity, so the check above can fail.
        if traj.blend_accelerations().iter().all(|&a| a == 0.0) {
            continue;
        }
        let jumps = traj.boundaries()[1..]
            .iter()
            .filter(|&&t| {
                (traj.sample(t + eps).acceleration - traj.sample(t - eps).acceleration).abs() > 1e-9
            })
            .count();
        assert!(jumps > 0, "{name}: no acceleration jump seen");
    }
}

#[test]
fn lspb_meets_end_points_at_rest_and_follows_the_via_point_lines() {
    let via = [2.0, -3.0, -3.0, 7.5, 1.0, 4.0];
    let traj = uneven_route();
    let times = traj.via_times().to_vec();
    let t_end = traj.duration();
    assert_eq!(t_end, 27.0);
    let s0 = traj.sample(0.0);
    let s1 = traj.sample(t_end);
    assert_eq!((s0.position, s0.velocity), (2.0, 0.0));
    assert!((s1.position - 4.0).abs() < 1e-13 && s1.velocity == 0.0);
    // Held outside [0, T].
    assert_eq!(traj.sample(-5.0).position, 2.0);
    assert!((traj.sample(t_end + 5.0).position - 4.0).abs() < 1e-13);
    // Interior via points: the blend cuts the corner by θ̈_k t_k² / 8 at T_k.
    let blends = [1.5, 0.7, 2.0, 1.1, 3.0, 0.4];
    for k in 1..via.len() - 1 {
        let a = traj.blend_accelerations()[k];
        let p = traj.sample(times[k]).position;
        let expect = via[k] + a * blends[k] * blends[k] / 8.0;
        assert!((p - expect).abs() < 1e-12, "via {k}: {p} vs {expect}");
    }
    // Interior linear parts lie on the line through their two via points.
    for j in 1..via.len() - 2 {
        let mid = 0.5 * (times[j] + times[j + 1]);
        let slope = (via[j + 1] - via[j]) / (times[j + 1] - times[j]);
        let s = traj.sample(mid);
        assert!((s.position - (via[j] + slope * (mid - times[j]))).abs() < 1e-12);
        assert!((s.velocity - slope).abs() < 1e-13 && s.acceleration == 0.0);
    }
}

#[test]
fn lspb_acceleration_is_bounded_by_the_blend_accelerations() {
    for traj in [uneven_route(), thesis_route_400s().axes()[2].clone()] {
        let amax = traj
            .blend_accelerations()
            .iter()
            .fold(0.0f64, |m, a| m.max(a.abs()));
        let n = 200_000;
        let mut seen = 0.0f64;
        for i in 0..=n {
            let t = traj.duration() * i as f64 / n as f64;
            seen = seen.max(traj.sample(t).acceleration.abs());
        }
        assert!(seen <= amax, "{seen} > {amax}");
        assert!(
            seen == amax,
            "the largest blend is sampled: {seen} vs {amax}"
        );
    }
}

#[test]
fn thesis_400s_route_has_the_hand_computed_blends() {
    let r = thesis_route_400s();
    assert_eq!(r.duration(), 400.0);
    let [x, y, z] = r.axes();
    assert!(x.blend_accelerations().iter().all(|&a| a == 0.0));
    // y: rise 20 m in the first segment at 20 / (100 − 2.5) m/s, reached in the 5 s blend.
    let v12 = 20.0 / 97.5;
    let ay = y.blend_accelerations();
    assert!((ay[0] - v12 / 5.0).abs() < 1e-15);
    assert!((ay[1] + v12 / 10.0).abs() < 1e-15);
    // z: 80 m in 200 s = 0.4 m/s, blended in 10 s at both ends of the cruise.
    let az = z.blend_accelerations();
    assert!((az[1] - 0.04).abs() < 1e-15 && (az[2] + 0.04).abs() < 1e-15);
    assert_eq!((az[0], az[3]), (0.0, 0.0));
    let mid = r.sample(200.0);
    assert!((mid.position - Vec3::new(0.0, 10.0, 0.0)).norm() < 1e-12);
    assert!((mid.velocity - Vec3::new(0.0, 0.0, 0.4)).norm() < 1e-15);
    let end = r.sample(400.0);
    assert!((end.position - Vec3::new(0.0, -10.0, 40.0)).norm() < 1e-12);
    assert_eq!(thesis_route_120s().duration(), 120.0);
}

#[test]
fn per_axis_blends_and_absolute_times() {
    let via = [
        Vec3::zeros(),
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(4.0, 0.0, -1.0),
    ];
    let r = Lspb3::with_axis_blends(
        &via,
        &[5.0, 5.0],
        [&[1.0, 1.0, 1.0], &[2.0, 0.5, 1.0], &[0.5, 3.0, 0.5]],
    )
    .unwrap();
    assert!((r.axes()[1].blend_accelerations()[0] - (2.0 / 4.0) / 2.0).abs() < 1e-15);
    let a = Lspb::from_times(&[0.0, 1.0, 0.0], &[10.0, 12.0, 15.0], &[0.5, 0.5, 0.5]).unwrap();
    let b = Lspb::new(&[0.0, 1.0, 0.0], &[2.0, 3.0], &[0.5, 0.5, 0.5]).unwrap();
    assert_eq!(a, b);
}

#[test]
fn lspb_input_errors_name_the_problem() {
    use TrajectoryError as E;
    let bad = |r: Result<Lspb, E>| r.unwrap_err();
    assert_eq!(
        bad(Lspb::new(&[1.0], &[], &[1.0])),
        E::TooFewViaPoints { found: 1 }
    );
    assert!(matches!(
        bad(Lspb::new(&[0.0, 1.0, 2.0], &[1.0], &[0.1; 3])),
        E::CountMismatch {
            what: "segment durations",
            expected: 2,
            found: 1
        }
    ));
    assert!(matches!(
        bad(Lspb::new(&[0.0, 1.0], &[1.0], &[0.1])),
        E::CountMismatch {
            what: "blend durations",
            ..
        }
    ));
    assert_eq!(
        bad(Lspb::new(&[0.0, 1.0, 2.0], &[1.0, -2.0], &[0.1; 3])),
        E::NonPositiveDuration {
            index: 1,
            value: -2.0
        }
    );
    assert!(matches!(
        bad(Lspb::new(&[0.0, f64::NAN], &[1.0], &[0.1; 2])),
        E::NonFinite {
            what: "via point",
            index: 1,
            ..
        }
    ));
    assert_eq!(
        bad(Lspb::new(&[0.0, 1.0], &[1.0], &[0.1, 0.0])),
        E::NonPositiveBlend {
            index: 1,
            value: 0.0
        }
    );
    // Segment 1 (interior, 2 s) with blends 3 and 2 s: 2 − 1.5 − 1 = −0.5 s.
    let e = bad(Lspb::new(
        &[0.0, 1.0, 2.0, 3.0],
        &[10.0, 2.0, 10.0],
        &[1.0, 3.0, 2.0, 1.0],
    ));
    assert_eq!(
        e,
        E::BlendsTooLong {
            segment: 1,
            duration_s: 2.0,
            linear_s: -0.5
        }
    );
    assert!(e.to_string().contains("segment 1"), "{e}");
    // First segment: the whole first blend counts.
    assert!(matches!(
        bad(Lspb::new(&[0.0, 1.0, 2.0], &[3.0, 10.0], &[2.5, 1.5, 1.0])),
        E::BlendsTooLong { segment: 0, .. }
    ));
    assert_eq!(
        bad(Lspb::from_times(
            &[0.0, 1.0, 2.0],
            &[0.0, 5.0, 5.0],
            &[0.1; 3]
        )),
        E::NonMonotoneTimes {
            index: 2,
            value: 5.0,
            previous: 5.0
        }
    );
    assert!(Cubic::new(0.0, 1.0, 0.0, 0.0, 0.0).is_err());
    assert!(Quintic::new(0.0, 1.0, 0.0, 0.0, 0.0, f64::INFINITY, 1.0).is_err());
    assert!(matches!(
        sample_times(10.0, 0.0),
        Err(E::NonPositiveStep { .. })
    ));
}

#[test]
fn cubic_meets_its_boundary_conditions_and_matches_a_linear_solve() {
    let (p0, pf, v0, vf, t) = (1.5, -2.0, 0.3, -0.7, 4.0);
    let c = Cubic::new(p0, pf, v0, vf, t).unwrap();
    let (s0, s1) = (c.sample(0.0), c.sample(t));
    assert!((s0.position - p0).abs() < 1e-15 && (s0.velocity - v0).abs() < 1e-15);
    assert!((s1.position - pf).abs() < 1e-13 && (s1.velocity - vf).abs() < 1e-13);
    // Independent: the 4×4 system of thesis eq. 4.8–4.11 solved by LU.
    let m = Matrix4::new(
        1.0,
        0.0,
        0.0,
        0.0,
        1.0,
        t,
        t * t,
        t * t * t,
        0.0,
        1.0,
        0.0,
        0.0,
        0.0,
        1.0,
        2.0 * t,
        3.0 * t * t,
    );
    let a = m.lu().solve(&Vector4::new(p0, pf, v0, vf)).unwrap();
    for i in 0..4 {
        assert!((a[i] - c.coefficients()[i]).abs() < 1e-13, "a{i}");
    }
    let mid = c.sample(1.3);
    let expect_acc = 2.0 * a[2] + 6.0 * a[3] * 1.3;
    assert!((mid.acceleration - expect_acc).abs() < 1e-13);
}

#[test]
fn quintic_meets_its_boundary_conditions_and_matches_a_linear_solve() {
    let (p0, pf, v0, vf, a0, af, t) = (-1.0, 3.0, 0.5, 0.0, -0.2, 0.4, 2.5);
    let q = Quintic::new(p0, pf, v0, vf, a0, af, t).unwrap();
    let (s0, s1) = (q.sample(0.0), q.sample(t));
    assert!((s0.position - p0).abs() < 1e-15);
    assert!((s0.velocity - v0).abs() < 1e-15);
    assert!((s0.acceleration - a0).abs() < 1e-15);
    assert!((s1.position - pf).abs() < 1e-12);
    assert!((s1.velocity - vf).abs() < 1e-12);
    assert!((s1.acceleration - af).abs() < 1e-12);
    let row = |d: usize| -> [f64; 6] {
        let mut r = [0.0; 6];
        for (i, ri) in r.iter_mut().enumerate().skip(d) {
            let fall: f64 = (0..d).map(|k| (i - k) as f64).product();
            *ri = fall * t.powi((i - d) as i32);
        }
        r
    };
    let mut m = Matrix6::zeros();
    for d in 0..3 {
        m[(2 * d, d)] = (1..=d).map(|k| k as f64).product::<f64>();
        for (j, v) in row(d).iter().enumerate() {
            m[(2 * d + 1, j)] = *v;
        }
    }
    let a = m.lu().solve(&Vector6::new(p0, pf, v0, vf, a0, af)).unwrap();
    for i in 0..6 {
        assert!(
            (a[i] - q.coefficients()[i]).abs() < 1e-12,
            "a{i}: {} vs {}",
            a[i],
            q.coefficients()[i]
        );
    }
    // Clamped outside [0, T].
    assert_eq!(q.sample(-1.0), q.sample(0.0));
    assert_eq!(q.sample(9.0), q.sample(t));
}

#[test]
fn route_sampling_at_10_hz() {
    let t = sample_times(400.0, 0.1).unwrap();
    assert_eq!(t.len(), 4001);
    assert_eq!(t[4000], 400.0);
    assert!((t[1234] - 123.4).abs() < 1e-12);
    let t = sample_times(1.05, 0.1).unwrap();
    assert_eq!(t.len(), 12);
    assert_eq!(t[11], 1.05);
}

fn scene(hull: BlimpHull) -> Scene {
    Scene::new(DetectorEnvelope::default(), Cavern::default(), hull).unwrap()
}

fn pose(t: f64, p: Vec3, r: Mat3) -> PathPose {
    PathPose {
        time_s: t,
        position_fcc: p,
        body_to_fcc: r,
    }
}

#[test]
fn clearances_match_the_analytic_distances() {
    let ball = BlimpHull {
        semi_major_m: 0.5,
        semi_minor_m: 0.5,
    };
    let s = scene(ball);
    let i = Mat3::identity();
    let cases = [
        (Vec3::new(12.0, 0.0, 0.0), 1.5),                  // radial
        (Vec3::new(0.0, -7.0, 27.0), 1.5),                 // beyond the end cap
        (Vec3::new(8.0, 6.0, 26.0), 0.5),                  // rim: (ρ = 10, |z| = 26)
        (Vec3::new(11.0, 0.0, 26.0), 2.0f64.sqrt() - 0.5), // rim edge, diagonal
        (Vec3::new(0.0, 9.8, 0.0), -0.7),                  // penetrating from above
    ];
    // parry's GJK/EPA on the cylinder converges to a few µm at the curved rim.
    for (p, d) in cases {
        let got = s.detector_clearance(&pose(0.0, p, i));
        println!(
            "ball at {:?}: clearance {got:.9} m, exact {d:.9} m, error {:.1e} m",
            p.as_slice(),
            got - d
        );
        assert!((got - d).abs() < 1e-5, "{p:?}: {got} vs {d}");
    }
    let (c, wall) = s.cavern_clearance(&pose(0.0, Vec3::new(15.0, 20.0, 30.0), i));
    assert!(
        (c - 2.0).abs() < 1e-6 && wall == Wall::PlusX,
        "{c} {wall:?}"
    );
    let (c, wall) = s.cavern_clearance(&pose(0.0, Vec3::new(0.0, 0.0, 40.0), i));
    assert!(
        (c + 7.5).abs() < 1e-6 && wall == Wall::PlusZ,
        "{c} {wall:?}"
    );
    let (c, wall) = s.cavern_clearance(&pose(0.0, Vec3::new(-3.0, -9.0, 0.0), i));
    assert!(
        (c - 0.5).abs() < 1e-6 && wall == Wall::Floor,
        "{c} {wall:?}"
    );
    // Every wall at once, ball at (15, 20, 30) in the 35 × 35 × 66 m box: the plane
    // distances minus the radius, in `Wall::ALL` order.
    let each = s.wall_clearances(&pose(0.0, Vec3::new(15.0, 20.0, 30.0), i));
    let exact = [29.5, 4.5, 32.0, 2.0, 62.5, 2.5];
    for ((wall, got), (want_wall, want)) in each.iter().zip(Wall::ALL.iter().zip(exact)) {
        assert_eq!(wall, want_wall);
        assert!(
            (got - want).abs() < 1e-6,
            "{}: {got} vs {want}",
            wall.name()
        );
    }
    // A path's report keeps each wall's own minimum and time.
    let path = [
        pose(0.0, Vec3::new(15.0, 20.0, 30.0), i),
        pose(1.0, Vec3::new(-3.0, -9.0, 0.0), i),
        pose(2.0, Vec3::new(0.0, 0.0, 40.0), i),
    ];
    let r = s.clearance(&path).unwrap();
    let by = |w: Wall| r.walls.iter().find(|(x, _)| *x == w).unwrap().1;
    assert!((by(Wall::Floor).distance_m - 0.5).abs() < 1e-6);
    assert_eq!(by(Wall::Floor).time_s, 1.0);
    assert!((by(Wall::PlusX).distance_m - 2.0).abs() < 1e-6);
    assert_eq!(by(Wall::PlusX).time_s, 0.0);
    assert!((by(Wall::PlusZ).distance_m + 7.5).abs() < 1e-6);
    assert_eq!(by(Wall::PlusZ).time_s, 2.0);
    assert_eq!(r.cavern_wall, Wall::PlusZ);
    assert!(r.leaves_cavern());
}

#[test]
fn the_capsule_turns_with_the_attitude() {
    let s = scene(HULL);
    let level = body_to_fcc(0.0, 0.0, 0.0); // nose along FCC z
    // Above the top: only b counts; in front of the end cap: a.
    let top = s.detector_clearance(&pose(0.0, Vec3::new(0.0, 10.2, 0.0), level));
    assert!((top - 0.05).abs() < 1e-6, "{top}");
    let front = s.detector_clearance(&pose(0.0, Vec3::new(0.0, 0.0, 25.5), level));
    assert!((front - (0.5 - 0.4064)).abs() < 1e-6, "{front}");
    // Nose pitched up 90° (θ = π/2: body x = NED up = FCC y): now a counts above the top.
    let up = body_to_fcc(0.0, std::f64::consts::FRAC_PI_2, 0.0);
    let top = s.detector_clearance(&pose(0.0, Vec3::new(0.0, 10.5, 0.0), up));
    assert!((top - (0.5 - 0.4064)).abs() < 1e-6, "{top}");
}

#[test]
fn the_thesis_route_touches_the_detector_and_leaves_a_66_m_cavern() {
    let s = scene(HULL);
    let poses = route_poses(&thesis_route_400s(), 0.1, body_to_fcc(0.0, 0.0, 0.0)).unwrap();
    let report = s.clearance(&poses).unwrap();
    println!("thesis 400 s route, balloon-1 hull: {report:?}");
    // The cruise runs at y = 10 m over an envelope of radius 10 m: the hull sinks b into it.
    assert!((report.detector.distance_m + 0.150).abs() < 1e-6);
    assert_eq!(report.detector.point_fcc.y, 10.0);
    assert!(report.detector.point_fcc.z.abs() <= 25.0);
    // The route's ends at z = ±40 m lie beyond the 33 m half length; the hull reaches a
    // further 0.4064 m (nose along z).
    assert!((report.cavern.distance_m + 7.4064).abs() < 1e-6);
    assert!(matches!(report.cavern_wall, Wall::MinusZ | Wall::PlusZ));
    assert!(
        (report.max_step_m - 0.04).abs() < 1e-9,
        "{}",
        report.max_step_m
    );
    // The checked API refuses it, naming the first contact: the cruise line is
    // z = −40 + 0.4 (t − 100) m, the nose reaches the end-cap rim z = −25 m at
    // z_c = −25.4064 m, t = 136.484 s; the first 10 Hz sample past it is t = 136.5 s
    // (z_c = −25.4 m), where the nose hemisphere overlaps the rim by b − 0.1436 m.
    let err = s.check_path(&poses).unwrap_err();
    println!("check_path: {err}");
    match err {
        CollisionError::HitsDetector {
            time_s,
            point_fcc,
            distance_m,
        } => {
            assert!((time_s - 136.5).abs() < 1e-9, "{time_s}");
            assert!((point_fcc - Vec3::new(0.0, 10.0, -25.4)).norm() < 1e-9);
            assert!((distance_m - (0.1436 - 0.15)).abs() < 1e-5, "{distance_m}");
        }
        e => panic!("{e}"),
    }
    // The 120 s variant flies the same line faster (80 m in 60 s): first contact at
    // t = 30 + 14.5936 / (4/3) = 40.945 s, first sample after it 41.0 s.
    let fast = route_poses(&thesis_route_120s(), 0.1, body_to_fcc(0.0, 0.0, 0.0)).unwrap();
    match s.check_path(&fast).unwrap_err() {
        CollisionError::HitsDetector { time_s, .. } => assert!((time_s - 41.0).abs() < 1e-9),
        e => panic!("{e}"),
    }
    // The bare centre line (a tiny hull) only touches: clearance 0 less the hull.
    let dot = scene(BlimpHull {
        semi_major_m: 1e-6,
        semi_minor_m: 1e-6,
    });
    let r = dot.clearance(&poses).unwrap();
    assert!(
        (r.detector.distance_m + 1e-6).abs() < 1e-9,
        "{}",
        r.detector.distance_m
    );
}

#[test]
fn a_route_lifted_one_metre_clears_the_detector() {
    let via = [
        Vec3::new(0.0, -10.0 + 0.5, -30.0),
        Vec3::new(0.0, 11.0, -30.0),
        Vec3::new(0.0, 11.0, 30.0),
        Vec3::new(0.0, -10.0 + 0.5, 30.0),
    ];
    let r = Lspb3::new(&via, &[100.0, 200.0, 100.0], &[5.0, 10.0, 10.0, 5.0]).unwrap();
    let poses = route_poses(&r, 0.1, body_to_fcc(0.0, 0.0, 0.0)).unwrap();
    let report = scene(HULL).check_path(&poses).unwrap();
    println!("lifted route: {report:?}");
    assert!((report.detector.distance_m - 0.85).abs() < 1e-6);
    // Start and end 0.5 m above the floor, ends 3 m inside the end walls less a.
    assert!((report.cavern.distance_m - (0.5 - 0.15)).abs() < 1e-6);
    assert_eq!(report.cavern_wall, Wall::Floor);
}

#[test]
fn a_flown_pose_is_placed_by_its_ned_position_and_euler_angles() {
    use fluxmap::blimp::Vec6;
    let eta = Vec6::new(-30.0, 1.0, -10.5, 0.1, 0.2, 0.3);
    let p = PathPose::from_eta(12.5, &eta);
    // NED north = FCC z, east = FCC −x, down = FCC −y.
    assert_eq!(p.position_fcc, Vec3::new(-1.0, 10.5, -30.0));
    assert!((p.body_to_fcc - body_to_fcc(0.1, 0.2, 0.3)).norm() == 0.0);
    // Level, 0.5 m above the envelope top (NED down = −10.5 m): clearance 0.5 − b.
    let level = PathPose::from_eta(0.0, &Vec6::new(0.0, 0.0, -10.5, 0.0, 0.0, 0.0));
    assert!((scene(HULL).detector_clearance(&level) - 0.35).abs() < 1e-6);
}

#[test]
fn collision_input_errors() {
    let bad = BlimpHull {
        semi_major_m: 0.1,
        semi_minor_m: 0.2,
    };
    let e = Scene::new(DetectorEnvelope::default(), Cavern::default(), bad).unwrap_err();
    assert!(e.to_string().contains("smaller than b"), "{e}");
    let cavern = Cavern {
        floor_y_m: 5.0,
        ceiling_y_m: 5.0,
        ..Cavern::default()
    };
    assert!(Scene::new(DetectorEnvelope::default(), cavern, HULL).is_err());
    let s = scene(HULL);
    assert_eq!(s.clearance(&[]).unwrap_err(), CollisionError::EmptyPath);
    let p = pose(0.0, Vec3::new(f64::NAN, 0.0, 0.0), Mat3::identity());
    assert_eq!(
        s.clearance(&[p]).unwrap_err(),
        CollisionError::NonFinite { index: 0 }
    );
}
