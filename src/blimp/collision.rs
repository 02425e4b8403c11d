//! Clearance of a route or flown path from the detector and the cavern walls (issue 5), with
//! parry3d (`parry3d-f64`) distance and contact queries; our nalgebra vectors are converted
//! to parry's glam vectors at this boundary only.
//!
//! Geometry, FCC frame (SPEC §1: origin at the interaction point, z along the beam, y up):
//! - **Detector envelope**: solid cylinder about z, centred at the IP, Ø20 m × 50 m
//!   (SPEC §2.1), i.e. radius 10 m, |z| ≤ 25 m.
//! - **Cavern**: the box the blimp must stay inside. Length 66 m along z (SPEC §2.1; thesis
//!   §4.2.1, "the detector installation needs a longitudinal dimension of 66 m"). Width
//!   35 m along x: *assumption*, read from the 35000 mm dimension of the thesis's
//!   Fig. 4.4 (the OCR keeps only the number). Floor at y = −10 m: the thesis routes take
//!   off from and land at y = −10 m ("rise from the ground", thesis §5.8), the bottom line
//!   of the envelope. Ceiling at y = +25 m: *assumption* (a 35 m high cavern). All four
//!   numbers are fields of [`Cavern`], so other dimensions are a constructor call away.
//!   Each wall is a parry half-space (solid rock beyond the plane), so a contact query gives
//!   the exact signed distance from the cavern's inside, also for a hull already outside.
//! - **Blimp hull**: the capsule of radius b and total length 2a along body x that
//!   encloses the prolate spheroid of semi-axes a > b (conservative by at most
//!   (√2 − 1)·b near the ends).
//!
//! Distances are signed: positive = gap, negative = penetration depth (parry's contact
//! `dist`). Clearance is evaluated at the path's samples only; [`ClearanceReport`] states the
//! largest step between samples, the resolution of the check.
//!
//! Only detector contact is an error ([`Scene::check_path`]); leaving the cavern is reported
//! per wall ([`ClearanceReport::walls`]) and left to the caller to warn about. The detector
//! envelope is the SPEC's hardware; the cavern box is partly assumed (width, ceiling) and its
//! 66 m is the detector installation's length, while the thesis's own routes end at
//! z = ±40 m, so refusing them on it would refuse the scenarios this tool is to reproduce.

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Capsule, Cylinder, HalfSpace, Shape};

use super::Vec6;
use crate::field::disturbance::body_to_fcc;
use crate::math::{Mat3, Vec3, frames};

/// Contact queries see gaps up to this size (m); larger gaps are computed by `distance`.
const PREDICTION_M: f64 = 1.0e4;

/// The detector envelope: a solid cylinder about FCC z centred at the IP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorEnvelope {
    /// Radius (m).
    pub radius_m: f64,
    /// Half length along z (m).
    pub half_length_m: f64,
}

impl Default for DetectorEnvelope {
    /// Ø20 m × 50 m (SPEC §2.1).
    fn default() -> Self {
        DetectorEnvelope {
            radius_m: 10.0,
            half_length_m: 25.0,
        }
    }
}

/// The cavern's inside, an axis-aligned box in the FCC frame (see the module docs for the
/// default dimensions and their sources).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cavern {
    /// Half length along z (m).
    pub half_length_m: f64,
    /// Half width along x (m).
    pub half_width_m: f64,
    /// Floor height y (m).
    pub floor_y_m: f64,
    /// Ceiling height y (m).
    pub ceiling_y_m: f64,
}

impl Default for Cavern {
    /// 66 m long, 35 m wide, floor at y = −10 m, ceiling at y = +25 m (module docs).
    fn default() -> Self {
        Cavern {
            half_length_m: 33.0,
            half_width_m: 17.5,
            floor_y_m: -10.0,
            ceiling_y_m: 25.0,
        }
    }
}

/// A wall of the cavern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wall {
    /// y = floor.
    Floor,
    /// y = ceiling.
    Ceiling,
    /// x = −half width.
    MinusX,
    /// x = +half width.
    PlusX,
    /// z = −half length.
    MinusZ,
    /// z = +half length.
    PlusZ,
}

impl Wall {
    /// The six walls, in the order [`Scene::wall_clearances`] and
    /// [`ClearanceReport::walls`] list them.
    pub const ALL: [Wall; 6] = [
        Wall::Floor,
        Wall::Ceiling,
        Wall::MinusX,
        Wall::PlusX,
        Wall::MinusZ,
        Wall::PlusZ,
    ];

    /// Short name for reports: `floor`, `ceiling`, `-x`, `+x`, `-z`, `+z` (FCC axes).
    pub fn name(self) -> &'static str {
        match self {
            Wall::Floor => "floor",
            Wall::Ceiling => "ceiling",
            Wall::MinusX => "-x",
            Wall::PlusX => "+x",
            Wall::MinusZ => "-z",
            Wall::PlusZ => "+z",
        }
    }
}

/// The blimp's envelope dimensions (prolate spheroid semi-axes, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlimpHull {
    /// Semi-major axis a along body x (m).
    pub semi_major_m: f64,
    /// Semi-minor axis b (m).
    pub semi_minor_m: f64,
}

/// Invalid geometry or path, or a path that hits the detector.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CollisionError {
    /// A dimension is not positive and finite, or a < b, or the cavern floor is not below
    /// its ceiling.
    #[error("invalid collision geometry: {0}")]
    Geometry(String),
    /// The path has no samples.
    #[error("the path to check has no samples")]
    EmptyPath,
    /// A sample has a non-finite time or position.
    #[error("path sample {index} has a non-finite time or position")]
    NonFinite {
        /// Sample index.
        index: usize,
    },
    /// The hull touches or crosses the detector envelope.
    #[error(
        "the route hits the detector envelope at t = {time_s} s, blimp centre ({}, {}, {}) m \
         (FCC), signed clearance {distance_m:.4} m",
        point_fcc.x, point_fcc.y, point_fcc.z
    )]
    HitsDetector {
        /// Time of the first sample in contact (s).
        time_s: f64,
        /// Blimp centre there (m, FCC).
        point_fcc: Vec3,
        /// Signed clearance there (m, ≤ 0).
        distance_m: f64,
    },
}

/// One sample of a path: time, centre of the blimp and its attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPose {
    /// Time (s).
    pub time_s: f64,
    /// Blimp centre of volume (m, FCC).
    pub position_fcc: Vec3,
    /// Rotation body → FCC (e.g. `field::disturbance::body_to_fcc(φ, θ, ψ)`).
    pub body_to_fcc: Mat3,
}

impl PathPose {
    /// The sample of a flown path at time `time_s` (s) with pose η = [x, y, z, φ, θ, ψ]
    /// (NED, origin at the IP; m, rad).
    pub fn from_eta(time_s: f64, eta: &Vec6) -> PathPose {
        PathPose {
            time_s,
            position_fcc: frames::ned_to_fcc() * Vec3::new(eta[0], eta[1], eta[2]),
            body_to_fcc: body_to_fcc(eta[3], eta[4], eta[5]),
        }
    }
}

/// The smallest signed clearance over a path and where it occurred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Signed clearance (m; negative = penetration depth).
    pub distance_m: f64,
    /// Time of the sample (s).
    pub time_s: f64,
    /// Blimp centre there (m, FCC).
    pub point_fcc: Vec3,
}

/// Clearances of a whole path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClearanceReport {
    /// Smallest clearance from the detector envelope.
    pub detector: Clearance,
    /// Smallest clearance from the cavern walls (negative: the hull leaves the cavern).
    pub cavern: Clearance,
    /// The wall of that smallest clearance.
    pub cavern_wall: Wall,
    /// Smallest clearance from each wall, in [`Wall::ALL`] order (negative: the hull is
    /// beyond that wall at that sample).
    pub walls: [(Wall, Clearance); 6],
    /// Largest distance between consecutive sample centres (m): the check's resolution.
    pub max_step_m: f64,
}

impl ClearanceReport {
    /// Whether the hull leaves the cavern (touches or crosses a wall) at some sample.
    pub fn leaves_cavern(&self) -> bool {
        self.cavern.distance_m <= 0.0
    }
}

/// Detector and cavern, ready for queries.
#[derive(Debug, Clone)]
pub struct Scene {
    envelope: DetectorEnvelope,
    cavern: Cavern,
    detector: Cylinder,
    walls: Vec<(Wall, Pose, HalfSpace)>,
    hull: BlimpHull,
}

fn positive(what: &str, v: f64) -> Result<(), CollisionError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(CollisionError::Geometry(format!(
            "{what} must be positive and finite, got {v}"
        )))
    }
}

fn vector(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// FCC → the detector cylinder's frame, whose axis is parry's local y:
/// (x, y, z) ↦ (x, z, −y), a proper rotation.
fn to_cylinder_frame(v: &Vec3) -> Vector {
    Vector::new(v.x, v.z, -v.y)
}

impl Scene {
    /// Validated scene for a blimp `hull` (a ≥ b > 0) in `cavern` around `detector`.
    pub fn new(
        detector: DetectorEnvelope,
        cavern: Cavern,
        hull: BlimpHull,
    ) -> Result<Scene, CollisionError> {
        positive("detector radius", detector.radius_m)?;
        positive("detector half length", detector.half_length_m)?;
        positive("cavern half length", cavern.half_length_m)?;
        positive("cavern half width", cavern.half_width_m)?;
        positive("hull semi-minor axis b", hull.semi_minor_m)?;
        positive("hull semi-major axis a", hull.semi_major_m)?;
        if hull.semi_major_m < hull.semi_minor_m {
            return Err(CollisionError::Geometry(format!(
                "hull semi-major axis a = {} m is smaller than b = {} m",
                hull.semi_major_m, hull.semi_minor_m
            )));
        }
        let height = cavern.ceiling_y_m - cavern.floor_y_m;
        if !(height > 0.0 && height.is_finite()) {
            return Err(CollisionError::Geometry(format!(
                "cavern floor y = {} m must be below its ceiling y = {} m",
                cavern.floor_y_m, cavern.ceiling_y_m
            )));
        }
        let (hw, hl) = (cavern.half_width_m, cavern.half_length_m);
        // Each half-space is the rock beyond one wall: its plane through `at`, its outward
        // normal pointing back into the cavern.
        let wall = |wall, at: Vec3, normal: Vec3| {
            (
                wall,
                Pose::from_translation(vector(&at)),
                HalfSpace::new(vector(&normal)),
            )
        };
        let walls = vec![
            wall(
                Wall::Floor,
                Vec3::new(0.0, cavern.floor_y_m, 0.0),
                Vec3::y(),
            ),
            wall(
                Wall::Ceiling,
                Vec3::new(0.0, cavern.ceiling_y_m, 0.0),
                -Vec3::y(),
            ),
            wall(Wall::MinusX, Vec3::new(-hw, 0.0, 0.0), Vec3::x()),
            wall(Wall::PlusX, Vec3::new(hw, 0.0, 0.0), -Vec3::x()),
            wall(Wall::MinusZ, Vec3::new(0.0, 0.0, -hl), Vec3::z()),
            wall(Wall::PlusZ, Vec3::new(0.0, 0.0, hl), -Vec3::z()),
        ];
        Ok(Scene {
            envelope: detector,
            cavern,
            detector: Cylinder::new(detector.half_length_m, detector.radius_m),
            walls,
            hull,
        })
    }

    /// The detector envelope of this scene.
    pub fn detector_envelope(&self) -> DetectorEnvelope {
        self.envelope
    }

    /// The cavern of this scene.
    pub fn cavern(&self) -> Cavern {
        self.cavern
    }

    /// Capsule segment ends (m, FCC) of the hull at `pose`.
    fn hull_ends(&self, pose: &PathPose) -> (Vec3, Vec3) {
        let half = self.hull.semi_major_m - self.hull.semi_minor_m;
        let axis = pose.body_to_fcc * Vec3::x() * half;
        (pose.position_fcc - axis, pose.position_fcc + axis)
    }

    /// Signed clearance (m) of the hull at `pose` from the detector envelope.
    pub fn detector_clearance(&self, pose: &PathPose) -> f64 {
        let (a, b) = self.hull_ends(pose);
        let capsule = Capsule::new(
            to_cylinder_frame(&a),
            to_cylinder_frame(&b),
            self.hull.semi_minor_m,
        );
        signed_distance(&capsule, &Pose::IDENTITY, &self.detector)
    }

    /// Smallest signed clearance (m) of the hull at `pose` from the cavern walls, and the
    /// wall.
    pub fn cavern_clearance(&self, pose: &PathPose) -> (f64, Wall) {
        self.wall_clearances(pose)
            .into_iter()
            .map(|(wall, d)| (d, wall))
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .expect("six walls")
    }

    /// Signed clearance (m) of the hull at `pose` from each wall, in [`Wall::ALL`] order.
    pub fn wall_clearances(&self, pose: &PathPose) -> [(Wall, f64); 6] {
        let (a, b) = self.hull_ends(pose);
        let capsule = Capsule::new(vector(&a), vector(&b), self.hull.semi_minor_m);
        std::array::from_fn(|k| {
            let (wall, at, slab) = &self.walls[k];
            (*wall, signed_distance(&capsule, at, slab))
        })
    }

    /// Clearances of a whole path (no error for contact; see [`check_path`](Self::check_path)).
    pub fn clearance(&self, path: &[PathPose]) -> Result<ClearanceReport, CollisionError> {
        if path.is_empty() {
            return Err(CollisionError::EmptyPath);
        }
        if let Some(index) = path
            .iter()
            .position(|p| !(p.time_s.is_finite() && p.position_fcc.iter().all(|c| c.is_finite())))
        {
            return Err(CollisionError::NonFinite { index });
        }
        let at = |p: &PathPose, d: f64| Clearance {
            distance_m: d,
            time_s: p.time_s,
            point_fcc: p.position_fcc,
        };
        let mut detector = at(&path[0], f64::INFINITY);
        let mut walls = Wall::ALL.map(|w| (w, detector));
        for p in path {
            let d = self.detector_clearance(p);
            if d < detector.distance_m {
                detector = at(p, d);
            }
            for ((_, best), (_, c)) in walls.iter_mut().zip(self.wall_clearances(p)) {
                if c < best.distance_m {
                    *best = at(p, c);
                }
            }
        }
        let (cavern_wall, cavern) = *walls
            .iter()
            .min_by(|x, y| x.1.distance_m.total_cmp(&y.1.distance_m))
            .expect("six walls");
        let max_step_m = path
            .windows(2)
            .map(|w| (w[1].position_fcc - w[0].position_fcc).norm())
            .fold(0.0, f64::max);
        Ok(ClearanceReport {
            detector,
            cavern,
            cavern_wall,
            walls,
            max_step_m,
        })
    }

    /// [`clearance`](Self::clearance), but a path whose hull touches or crosses the detector
    /// envelope (clearance ≤ 0) is an error naming the first such sample.
    pub fn check_path(&self, path: &[PathPose]) -> Result<ClearanceReport, CollisionError> {
        let report = self.clearance(path)?;
        if report.detector.distance_m <= 0.0 {
            let hit = path
                .iter()
                .map(|p| (p, self.detector_clearance(p)))
                .find(|(_, d)| *d <= 0.0)
                .expect("the minimum is in contact");
            return Err(CollisionError::HitsDetector {
                time_s: hit.0.time_s,
                point_fcc: hit.0.position_fcc,
                distance_m: hit.1,
            });
        }
        Ok(report)
    }
}

/// Signed distance (m) between `shape` at `pose` and the capsule (identity pose).
///
/// The shape goes first: parry3d-f64 0.31's support-map–half-space contact passes the
/// relative pose on unchanged when it swaps the arguments, which is only right for a
/// half-space at the origin; with the half-space first the pose is the one it expects.
fn signed_distance(capsule: &Capsule, pose: &Pose, shape: &dyn Shape) -> f64 {
    let contact = query::contact(pose, shape, &Pose::IDENTITY, capsule, PREDICTION_M)
        .expect("parry supports capsule queries against cylinders and half-spaces");
    match contact {
        Some(c) => c.dist,
        None => {
            query::distance(pose, shape, &Pose::IDENTITY, capsule)
                .expect("parry supports capsule queries against cylinders and half-spaces")
                .distance
        }
    }
}
