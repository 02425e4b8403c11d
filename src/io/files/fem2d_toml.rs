//! 2-D magnetostatic model files (`meshes/*.toml`, issue 3), FEMM-like.
//!
//! ```toml
//! [problem]
//! kind = "planar"          # or "axisymmetric": coordinates are (r, z), r ≥ 0
//! length_unit = "mm"       # unit of every coordinate, radius and mesh size ("m" default)
//! depth = 30.0             # planar only: depth (length units) for energy, force, torque
//! order = 2                # element order, 1 or 2 (default 2)
//! newton_tolerance = 1e-10 # relative residual of the nonlinear solve (default 1e-10)
//! max_newton_iterations = 50
//! linear_solver = "auto"   # "direct" (Cholesky), "multigrid" (AMG-preconditioned CG) or
//!                          # "auto" (multigrid above 2·10⁵ unknowns; default)
//!
//! [open_boundary]          # optional: the outside of this circle is open space
//! center = [0.0, 0.0]      # planar: exact Kelvin transformation of the exterior;
//! radius = 100.0           # axisymmetric: centre on the axis (r = 0)
//! mesh_size = 5.0
//!
//! [[material]]             # "air" (μr = 1) is built in
//! name = "N42"
//! mu_r = 1.05              # linear relative permeability ...
//! coercivity = 994529.0    # ... and a permanent magnet (H_c, A/m)
//! magnetization = "angle"  # "angle" (default), "radial" or "tangential"
//! magnetization_angle_deg = 90.0
//! [[material]]
//! name = "steel"
//! bh_table = "data/steel_bh.csv"  # nonlinear: CSV H_A_per_m,B_T, path relative to this file
//! [[circuit]]
//! name = "A"
//! current = 3.0            # A
//!
//! [[segment]]              # geometry: segments, arcs, circles, polylines
//! from = [0.0, 0.0]        # each may carry `boundary = "name"`
//! to = [1.0, 0.0]
//! [[arc]]
//! center = [0.0, 0.0]
//! radius = 8.0
//! start_deg = 0.0          # counter-clockwise from start to end
//! end_deg = 90.0
//! [[circle]]
//! center = [0.0, 0.0]
//! radius = 20.0
//! [[polyline]]
//! points = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
//! closed = true
//!
//! [[region]]               # a label point inside each region (FEMM's block label)
//! name = "magnet"
//! label = [0.0, 0.0]
//! material = "N42"
//! mesh_size = 0.5
//! current_density = 0.0    # A/m² (optional)
//! circuit = "A"            # optional, with `turns` (signed; series circuits across regions)
//! turns = 100
//! magnetization_angle_deg = 90.0  # optional per-region override of the material's
//!
//! [[boundary]]             # conditions on tagged curves (untagged outer curves: A = 0)
//! name = "outer"
//! condition = "dirichlet"  # A = value, or "neumann" (∂A/∂n = 0)
//! value = 0.0
//! ```
//!
//! Everything is converted to metres on load. Problems are reported with key and line:
//! unknown keys, unknown materials or circuits, duplicate names, arrays of the wrong length
//! (short or long), values outside the ranges below, negative r in an axisymmetric model, a
//! missing or non-monotone B–H table.
//!
//! Valid ranges (inclusive; lengths in the file's `length_unit`, bounds stated in metres;
//! generous, not tuned to the shipped models):
//!
//! | key | range |
//! |---|---|
//! | coordinates (`center`, `from`, `to`, `points`, `label` components) | \|x\| ≤ 1e6 m |
//! | `radius`, `depth` | [1e-9, 1e6] m |
//! | `mesh_size` (regions, `open_boundary`) | (0, 1e6] m and ≥ extent × 1e-4 (below) |
//! | `start_deg`, `end_deg`, `magnetization_angle_deg` | \|θ\| ≤ 1e6 ° |
//! | `mu_r` | (0, 1e6] |
//! | `coercivity` | \|H_c\| ≤ 1e8 A/m |
//! | `current` | \|I\| ≤ 1e12 A |
//! | `turns` | \|N\| ≤ 1e9 |
//! | `current_density` | \|J\| ≤ 1e15 A/m² |
//! | `boundary.value` | \|A\| ≤ 1e6 Wb/m |
//! | `newton_tolerance` | [1e-15, 1] |
//! | `max_newton_iterations` | [1, 10000] |
//! | `linear_solver` | `"auto"`, `"direct"`, `"multigrid"` |
//!
//! Mesh-size rule: the extent is the larger side of the bounding box of every curve and the
//! open boundary; a mesh size below `1e-4 ×` extent (over 10⁸ triangles across the model) is
//! refused at its key before anything is meshed.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use std::sync::Arc;

use crate::fem::open_boundary::{KELVIN_REGION, RESERVED_BOUNDARY_NAMES};
use crate::fem::{BhCurve, BoundaryCondition, MagnetDirection};
use crate::io::files::bh_table::{BhTableError, read_bh_table};
use crate::io::formats::toml_diag::{self, Diag, Exact, Limits, TomlError};
use crate::math::Vec2;

/// An error in a 2-D model file, with the place it was found.
#[derive(Debug, thiserror::Error)]
pub enum ModelTomlError {
    /// Unreadable file, TOML syntax or schema error, or an invalid value (file, line, key).
    #[error(transparent)]
    Toml(#[from] TomlError),
    /// A B–H table that cannot be read or used.
    #[error("{origin}:{line}: `{key}`: {path}: {source}")]
    BhTable {
        /// Model file.
        origin: String,
        /// Line of the `bh_table` key.
        line: usize,
        /// Dotted key.
        key: String,
        /// Table file.
        path: String,
        /// What is wrong with it (with its line).
        source: Box<crate::fem::BhError>,
    },
}

/// Planar or axisymmetric.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProblemKind {
    /// (x, y), fields uniform along z; results per unit depth times `depth`.
    Planar,
    /// (r, z), fields independent of the azimuth.
    Axisymmetric,
}

/// A material of the model.
#[derive(Clone, Debug)]
pub struct MaterialSpec {
    /// Name used by regions.
    pub name: String,
    /// Relative permeability (linear materials and magnets; unused with a B–H curve).
    pub mu_r: f64,
    /// Coercivity H_c (A/m) of a permanent magnet.
    pub coercivity: Option<f64>,
    /// Magnetization pattern of a magnet (radial and tangential about the origin).
    pub magnetization: MagnetDirection,
    /// Tabulated nonlinear B–H curve.
    pub bh_curve: Option<Arc<BhCurve>>,
}

/// A geometry curve (coordinates in m).
#[derive(Clone, Debug, PartialEq)]
pub enum CurveSpec {
    /// Straight segment.
    Segment {
        /// Start point.
        from: Vec2,
        /// End point.
        to: Vec2,
    },
    /// Counter-clockwise circular arc from `start` to `end` (rad).
    Arc {
        /// Centre.
        center: Vec2,
        /// Radius.
        radius: f64,
        /// Start angle (rad).
        start: f64,
        /// End angle (rad), > start.
        end: f64,
    },
    /// Full circle.
    Circle {
        /// Centre.
        center: Vec2,
        /// Radius.
        radius: f64,
    },
}

/// A curve with its optional boundary name.
#[derive(Clone, Debug, PartialEq)]
pub struct TaggedCurve {
    /// The curve.
    pub curve: CurveSpec,
    /// Boundary name, if the curve carries a condition or is to be reported.
    pub boundary: Option<String>,
    /// 1-based line in the model file (for later error messages).
    pub line: usize,
}

/// A region (block label).
#[derive(Clone, Debug, PartialEq)]
pub struct RegionSpec {
    /// Region name (default `region[i]`).
    pub name: String,
    /// Label point (m).
    pub label: Vec2,
    /// Index into [`Fem2dModelSpec::materials`].
    pub material: usize,
    /// Target element size (m).
    pub mesh_size: f64,
    /// Imposed current density (A/m²).
    pub current_density: f64,
    /// Circuit index and signed turns.
    pub circuit: Option<(usize, f64)>,
    /// Magnetization angle override (rad).
    pub magnetization_angle: Option<f64>,
    /// 1-based line of the region's label.
    pub line: usize,
}

/// A circuit: a current shared by regions in series.
#[derive(Clone, Debug, PartialEq)]
pub struct CircuitSpec {
    /// Name.
    pub name: String,
    /// Current (A).
    pub current: f64,
}

/// The open-boundary circle.
#[derive(Clone, Debug, PartialEq)]
pub struct OpenBoundarySpec {
    /// Centre (m).
    pub center: Vec2,
    /// Radius (m).
    pub radius: f64,
    /// Element size on it (m).
    pub mesh_size: f64,
}

/// A validated 2-D model, in metres.
#[derive(Clone, Debug)]
pub struct Fem2dModelSpec {
    /// Planar or axisymmetric.
    pub kind: ProblemKind,
    /// Depth (m) for planar energies, forces and torques.
    pub depth: f64,
    /// Element order (1 or 2).
    pub order: u8,
    /// Newton relative residual tolerance.
    pub newton_tolerance: f64,
    /// Newton iteration limit.
    pub max_newton_iterations: usize,
    /// Linear solver of the Newton systems (`problem.linear_solver`).
    pub linear_solver: crate::fem::LinearSolver,
    /// Materials (index 0 is the built-in air).
    pub materials: Vec<MaterialSpec>,
    /// Circuits.
    pub circuits: Vec<CircuitSpec>,
    /// Geometry curves.
    pub curves: Vec<TaggedCurve>,
    /// Regions.
    pub regions: Vec<RegionSpec>,
    /// Named boundary conditions.
    pub boundaries: Vec<(String, BoundaryCondition)>,
    /// Open boundary, if any.
    pub open_boundary: Option<OpenBoundarySpec>,
    /// Files the model names (`material[i].bh_table` key, resolved path): inputs of a run.
    pub referenced_files: Vec<(String, PathBuf)>,
}

impl Fem2dModelSpec {
    /// Divide every element size (regions and open boundary) by `refine`: above 1 finer,
    /// below 1 coarser (`fem2d --refine`, the nested start's coarse copy).
    pub fn refine_mesh_sizes(&mut self, refine: f64) {
        for r in &mut self.regions {
            r.mesh_size /= refine;
        }
        if let Some(o) = &mut self.open_boundary {
            o.mesh_size /= refine;
        }
    }
}

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    problem: S<RawProblem>,
    open_boundary: Option<S<RawOpen>>,
    #[serde(default)]
    material: Vec<S<RawMaterial>>,
    #[serde(default)]
    circuit: Vec<S<RawCircuit>>,
    #[serde(default)]
    segment: Vec<S<RawSegment>>,
    #[serde(default)]
    arc: Vec<S<RawArc>>,
    #[serde(default)]
    circle: Vec<S<RawCircle>>,
    #[serde(default)]
    polyline: Vec<S<RawPolyline>>,
    #[serde(default)]
    region: Vec<S<RawRegion>>,
    #[serde(default)]
    boundary: Vec<S<RawBoundary>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawProblem {
    kind: S<String>,
    length_unit: Option<S<String>>,
    depth: Option<S<f64>>,
    order: Option<S<i64>>,
    newton_tolerance: Option<S<f64>>,
    max_newton_iterations: Option<S<i64>>,
    linear_solver: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOpen {
    center: S<Exact<f64, 2>>,
    radius: S<f64>,
    mesh_size: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    name: S<String>,
    mu_r: Option<S<f64>>,
    coercivity: Option<S<f64>>,
    magnetization: Option<S<String>>,
    magnetization_angle_deg: Option<S<f64>>,
    bh_table: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCircuit {
    name: S<String>,
    current: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    from: S<Exact<f64, 2>>,
    to: S<Exact<f64, 2>>,
    boundary: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArc {
    center: S<Exact<f64, 2>>,
    radius: S<f64>,
    start_deg: S<f64>,
    end_deg: S<f64>,
    boundary: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCircle {
    center: S<Exact<f64, 2>>,
    radius: S<f64>,
    boundary: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPolyline {
    points: S<Vec<Exact<f64, 2>>>,
    #[serde(default)]
    closed: bool,
    boundary: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRegion {
    name: Option<String>,
    label: S<Exact<f64, 2>>,
    material: S<String>,
    mesh_size: S<f64>,
    current_density: Option<S<f64>>,
    circuit: Option<S<String>>,
    turns: Option<S<f64>>,
    magnetization_angle_deg: Option<S<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBoundary {
    name: S<String>,
    condition: S<String>,
    value: Option<S<f64>>,
}

/// Largest coordinate, radius, depth or mesh size (m).
const MAX_LENGTH_M: f64 = 1e6;
/// Smallest radius or depth (m): a nanometre, far below any machine's features.
const MIN_SIZE_M: f64 = 1e-9;
/// Smallest mesh size relative to the model's extent (module docs).
const MIN_MESH_SIZE_RATIO: f64 = 1e-4;
const ANGLE_DEG: Limits = Limits::magnitude(1e6, "°");
const MU_R: Limits = Limits::positive(1e6, "");
const COERCIVITY: Limits = Limits::magnitude(1e8, "A/m");
const CURRENT_A: Limits = Limits::magnitude(1e12, "A");
const TURNS: Limits = Limits::magnitude(1e9, "");
const CURRENT_DENSITY: Limits = Limits::magnitude(1e15, "A/m²");
const POTENTIAL: Limits = Limits::magnitude(1e6, "Wb/m");
const NEWTON_TOLERANCE: Limits = Limits::closed(1e-15, 1.0, "");
const MAX_NEWTON_ITERATIONS: i64 = 10_000;

/// [`Diag`] plus the unit conversion of a model.
struct Ctx<'a> {
    d: Diag<'a>,
    /// Metres per file length unit.
    unit: f64,
    /// The file's length unit, in messages.
    unit_name: &'static str,
}

impl<'a> std::ops::Deref for Ctx<'a> {
    type Target = Diag<'a>;
    fn deref(&self) -> &Diag<'a> {
        &self.d
    }
}

impl Ctx<'_> {
    fn err(
        &self,
        key: String,
        span: std::ops::Range<usize>,
        message: impl Into<String>,
    ) -> ModelTomlError {
        self.invalid(key, span, message).into()
    }
    /// A positive length in model units (≤ [`MAX_LENGTH_M`]), converted to m.
    fn length(&self, key: String, v: &S<f64>) -> Result<f64, ModelTomlError> {
        let lim = Limits::positive(MAX_LENGTH_M / self.unit, self.unit_name);
        Ok(self.within(key, v, lim)? * self.unit)
    }
    /// A radius or depth in model units ([`MIN_SIZE_M`] to [`MAX_LENGTH_M`]), converted to m.
    fn size(&self, key: String, v: &S<f64>) -> Result<f64, ModelTomlError> {
        let lim = Limits::closed(
            MIN_SIZE_M / self.unit,
            MAX_LENGTH_M / self.unit,
            self.unit_name,
        );
        Ok(self.within(key, v, lim)? * self.unit)
    }
    /// A point in model units (|x| ≤ [`MAX_LENGTH_M`]), converted to m.
    fn point(&self, key: String, v: &S<Exact<f64, 2>>) -> Result<Vec2, ModelTomlError> {
        self.point_at(key, v.span(), v.get_ref())
    }
    fn point_at(
        &self,
        key: String,
        span: std::ops::Range<usize>,
        p: &[f64; 2],
    ) -> Result<Vec2, ModelTomlError> {
        let lim = Limits::magnitude(MAX_LENGTH_M / self.unit, self.unit_name);
        let c = |i: usize| self.within_at(format!("{key}[{i}]"), span.clone(), p[i], lim);
        Ok(Vec2::new(c(0)? * self.unit, c(1)? * self.unit))
    }
}

/// Parse a model; `origin` names it in messages and relative `bh_table` paths are taken
/// from `base_dir`.
pub fn parse_fem2d_model(
    text: &str,
    origin: &str,
    base_dir: &Path,
) -> Result<Fem2dModelSpec, ModelTomlError> {
    let raw: RawModel = toml_diag::from_str(text, origin)?;
    let p = raw.problem.get_ref();
    let mut c = Ctx {
        d: Diag { text, origin },
        unit: 1.0,
        unit_name: "m",
    };
    let kind = match p.kind.get_ref().as_str() {
        "planar" => ProblemKind::Planar,
        "axisymmetric" => ProblemKind::Axisymmetric,
        other => {
            return Err(c.err(
                "problem.kind".into(),
                p.kind.span(),
                format!("`{other}`: expected \"planar\" or \"axisymmetric\""),
            ));
        }
    };
    if let Some(u) = &p.length_unit {
        (c.unit, c.unit_name) = match u.get_ref().as_str() {
            "m" => (1.0, "m"),
            "mm" => (1e-3, "mm"),
            "cm" => (1e-2, "cm"),
            other => {
                return Err(c.err(
                    "problem.length_unit".into(),
                    u.span(),
                    format!("`{other}`: expected \"m\", \"cm\" or \"mm\""),
                ));
            }
        };
    }
    let depth = match (&p.depth, kind) {
        (Some(d), ProblemKind::Planar) => c.size("problem.depth".into(), d)?,
        (Some(d), ProblemKind::Axisymmetric) => {
            return Err(c.err(
                "problem.depth".into(),
                d.span(),
                "an axisymmetric model has no depth",
            ));
        }
        (None, _) => 1.0,
    };
    let order = match &p.order {
        None => 2,
        Some(o) if *o.get_ref() == 1 || *o.get_ref() == 2 => *o.get_ref() as u8,
        Some(o) => {
            return Err(c.err(
                "problem.order".into(),
                o.span(),
                format!("{}: element order must be 1 or 2", o.get_ref()),
            ));
        }
    };
    let newton_tolerance = match &p.newton_tolerance {
        Some(t) => c.within("problem.newton_tolerance".into(), t, NEWTON_TOLERANCE)?,
        None => 1e-10,
    };
    let linear_solver = match &p.linear_solver {
        None => crate::fem::LinearSolver::Auto,
        Some(n) => crate::fem::LinearSolver::from_name(n.get_ref())
            .map_err(|e| c.err("problem.linear_solver".into(), n.span(), e.to_string()))?,
    };
    let max_newton_iterations = match &p.max_newton_iterations {
        Some(m) if (1..=MAX_NEWTON_ITERATIONS).contains(m.get_ref()) => *m.get_ref() as usize,
        Some(m) => {
            return Err(c.err(
                "problem.max_newton_iterations".into(),
                m.span(),
                format!(
                    "must lie in [1, {MAX_NEWTON_ITERATIONS}] (got {})",
                    m.get_ref()
                ),
            ));
        }
        None => 50,
    };

    let air = MaterialSpec {
        name: "air".into(),
        mu_r: 1.0,
        coercivity: None,
        magnetization: MagnetDirection::Angle(0.0),
        bh_curve: None,
    };
    let mut materials = vec![air];
    let mut referenced_files = Vec::new();
    for (i, m) in raw.material.iter().enumerate() {
        let m = m.get_ref();
        let k = |f: &str| format!("material[{i}].{f}");
        let name = m.name.get_ref().clone();
        if materials.iter().any(|x| x.name == name) {
            return Err(c.err(
                k("name"),
                m.name.span(),
                format!("material `{name}` is defined twice (\"air\" is built in)"),
            ));
        }
        let mu_r = match &m.mu_r {
            Some(v) => c.within(k("mu_r"), v, MU_R)?,
            None => 1.0,
        };
        let bh_curve = match &m.bh_table {
            Some(t) => {
                if m.mu_r.is_some() {
                    return Err(c.err(
                        k("mu_r"),
                        t.span(),
                        "give either `mu_r` or `bh_table`, not both",
                    ));
                }
                let path: PathBuf = base_dir.join(t.get_ref());
                referenced_files.push((k("bh_table"), path.clone()));
                let curve = read_bh_table(&path).map_err(|e| match e {
                    BhTableError::Read { source, .. } => c.err(
                        k("bh_table"),
                        t.span(),
                        format!("cannot read {}: {source}", path.display()),
                    ),
                    BhTableError::Table { source, .. } => ModelTomlError::BhTable {
                        origin: origin.to_string(),
                        line: c.line(t.span()),
                        key: k("bh_table"),
                        path: path.display().to_string(),
                        source: Box::new(source),
                    },
                })?;
                Some(Arc::new(curve))
            }
            None => None,
        };
        let coercivity = match &m.coercivity {
            Some(h) => Some(c.within(k("coercivity"), h, COERCIVITY)?),
            None => None,
        };
        let angle = match &m.magnetization_angle_deg {
            Some(a) => c
                .within(k("magnetization_angle_deg"), a, ANGLE_DEG)?
                .to_radians(),
            None => 0.0,
        };
        let magnetization = match m
            .magnetization
            .as_ref()
            .map(|s| (s.get_ref().as_str(), s.span()))
        {
            None | Some(("angle", _)) => MagnetDirection::Angle(angle),
            Some(("radial", _)) => MagnetDirection::Radial {
                center: Vec2::zeros(),
            },
            Some(("tangential", _)) => MagnetDirection::Tangential {
                center: Vec2::zeros(),
            },
            Some((other, span)) => {
                return Err(c.err(
                    k("magnetization"),
                    span,
                    format!("`{other}`: expected \"angle\", \"radial\" or \"tangential\""),
                ));
            }
        };
        materials.push(MaterialSpec {
            name,
            mu_r,
            coercivity,
            magnetization,
            bh_curve,
        });
    }

    let mut circuits: Vec<CircuitSpec> = Vec::new();
    for (i, ci) in raw.circuit.iter().enumerate() {
        let ci = ci.get_ref();
        let name = ci.name.get_ref().clone();
        if circuits.iter().any(|x| x.name == name) {
            return Err(c.err(
                format!("circuit[{i}].name"),
                ci.name.span(),
                format!("circuit `{name}` is defined twice"),
            ));
        }
        circuits.push(CircuitSpec {
            name,
            current: c.within(format!("circuit[{i}].current"), &ci.current, CURRENT_A)?,
        });
    }

    let mut curves = Vec::new();
    let check_r = |c: &Ctx, key: String, span: std::ops::Range<usize>, pts: &[Vec2]| {
        if kind == ProblemKind::Axisymmetric && pts.iter().any(|p| p.x < 0.0) {
            Err(c.err(key, span, "axisymmetric models live in r ≥ 0"))
        } else {
            Ok(())
        }
    };
    for (i, s) in raw.segment.iter().enumerate() {
        let (sp, s) = (s.span(), s.get_ref());
        let k = |f: &str| format!("segment[{i}].{f}");
        let (a, b) = (c.point(k("from"), &s.from)?, c.point(k("to"), &s.to)?);
        if a == b {
            return Err(c.err(k("to"), s.to.span(), "zero-length segment"));
        }
        check_r(&c, k("from"), s.from.span(), &[a, b])?;
        curves.push(TaggedCurve {
            curve: CurveSpec::Segment { from: a, to: b },
            boundary: s.boundary.clone(),
            line: c.line(sp),
        });
    }
    for (i, a) in raw.arc.iter().enumerate() {
        let (sp, a) = (a.span(), a.get_ref());
        let k = |f: &str| format!("arc[{i}].{f}");
        let center = c.point(k("center"), &a.center)?;
        let radius = c.size(k("radius"), &a.radius)?;
        let (s0, s1) = (
            c.within(k("start_deg"), &a.start_deg, ANGLE_DEG)?,
            c.within(k("end_deg"), &a.end_deg, ANGLE_DEG)?,
        );
        if !(s1 > s0 && s1 - s0 < 360.0) {
            return Err(c.err(k("end_deg"), a.end_deg.span(), "need start_deg < end_deg < start_deg + 360 (counter-clockwise; use [[circle]] for a full circle)"));
        }
        if kind == ProblemKind::Axisymmetric {
            let (t0, t1) = (s0.to_radians(), s1.to_radians());
            let min_x = (0..=720)
                .map(|n| center.x + radius * (t0 + (t1 - t0) * n as f64 / 720.0).cos())
                .fold(f64::INFINITY, f64::min);
            if min_x < -1e-12 * radius {
                return Err(c.err(k("radius"), a.radius.span(), "the arc reaches r < 0"));
            }
        }
        curves.push(TaggedCurve {
            curve: CurveSpec::Arc {
                center,
                radius,
                start: s0.to_radians(),
                end: s1.to_radians(),
            },
            boundary: a.boundary.clone(),
            line: c.line(sp),
        });
    }
    for (i, ci) in raw.circle.iter().enumerate() {
        let (sp, ci) = (ci.span(), ci.get_ref());
        let k = |f: &str| format!("circle[{i}].{f}");
        let center = c.point(k("center"), &ci.center)?;
        let radius = c.size(k("radius"), &ci.radius)?;
        if kind == ProblemKind::Axisymmetric && center.x - radius < 0.0 {
            return Err(c.err(k("radius"), ci.radius.span(), "the circle reaches r < 0"));
        }
        curves.push(TaggedCurve {
            curve: CurveSpec::Circle { center, radius },
            boundary: ci.boundary.clone(),
            line: c.line(sp),
        });
    }
    for (i, pl) in raw.polyline.iter().enumerate() {
        let (sp, pl) = (pl.span(), pl.get_ref());
        let k = |f: &str| format!("polyline[{i}].{f}");
        let pts = pl
            .points
            .get_ref()
            .iter()
            .enumerate()
            .map(|(j, p)| c.point_at(format!("polyline[{i}].points[{j}]"), pl.points.span(), p))
            .collect::<Result<Vec<_>, _>>()?;
        if pts.len() < 2 {
            return Err(c.err(k("points"), pl.points.span(), "need at least two points"));
        }
        check_r(&c, k("points"), pl.points.span(), &pts)?;
        let n = pts.len();
        let segs = if pl.closed { n } else { n - 1 };
        for j in 0..segs {
            let (a, b) = (pts[j], pts[(j + 1) % n]);
            if a == b {
                return Err(c.err(
                    k("points"),
                    pl.points.span(),
                    format!("points {j} and {} coincide", (j + 1) % n),
                ));
            }
            curves.push(TaggedCurve {
                curve: CurveSpec::Segment { from: a, to: b },
                boundary: pl.boundary.clone(),
                line: c.line(sp.clone()),
            });
        }
    }

    // The open boundary adds these names; a curve of the model carrying one would be merged
    // with the rim.
    if let Some(cv) = curves.iter().find(|cv| {
        cv.boundary
            .as_deref()
            .is_some_and(|b| RESERVED_BOUNDARY_NAMES.contains(&b))
    }) {
        return Err(TomlError::Syntax {
            origin: origin.to_string(),
            line: cv.line,
            message: format!(
                "`boundary = \"{}\"`: the name is reserved for the open boundary's rims \
                 (choose another)",
                cv.boundary.as_deref().unwrap_or_default()
            ),
        }
        .into());
    }
    let mut regions = Vec::new();
    for (i, rs) in raw.region.iter().enumerate() {
        let r = rs.get_ref();
        let k = |f: &str| format!("region[{i}].{f}");
        if r.name.as_deref() == Some(KELVIN_REGION) {
            return Err(c.err(
                k("name"),
                rs.span(),
                format!("`{KELVIN_REGION}` is reserved for the open boundary's exterior"),
            ));
        }
        let mname = r.material.get_ref();
        let material = materials
            .iter()
            .position(|m| &m.name == mname)
            .ok_or_else(|| {
                c.err(
                    k("material"),
                    r.material.span(),
                    format!("unknown material `{mname}`"),
                )
            })?;
        let circuit = match (&r.circuit, &r.turns) {
            (Some(cn), turns) => {
                let idx = circuits
                    .iter()
                    .position(|x| &x.name == cn.get_ref())
                    .ok_or_else(|| {
                        c.err(
                            k("circuit"),
                            cn.span(),
                            format!("unknown circuit `{}`", cn.get_ref()),
                        )
                    })?;
                let t = match turns {
                    Some(t) => c.within(k("turns"), t, TURNS)?,
                    None => 1.0,
                };
                Some((idx, t))
            }
            (None, Some(t)) => {
                return Err(c.err(k("turns"), t.span(), "`turns` needs a `circuit`"));
            }
            (None, None) => None,
        };
        let label = c.point(k("label"), &r.label)?;
        check_r(&c, k("label"), r.label.span(), &[label])?;
        regions.push(RegionSpec {
            name: r.name.clone().unwrap_or_else(|| format!("region[{i}]")),
            label,
            material,
            mesh_size: c.length(k("mesh_size"), &r.mesh_size)?,
            current_density: match &r.current_density {
                Some(j) => c.within(k("current_density"), j, CURRENT_DENSITY)?,
                None => 0.0,
            },
            circuit,
            magnetization_angle: match &r.magnetization_angle_deg {
                Some(a) => Some(
                    c.within(k("magnetization_angle_deg"), a, ANGLE_DEG)?
                        .to_radians(),
                ),
                None => None,
            },
            line: c.line(r.label.span()),
        });
    }
    if regions.is_empty() {
        return Err(TomlError::Invalid {
            origin: origin.into(),
            line: 1,
            key: "region".into(),
            message: "the model has no [[region]] labels".into(),
        }
        .into());
    }

    let mut boundaries: Vec<(String, BoundaryCondition)> = Vec::new();
    for (i, b) in raw.boundary.iter().enumerate() {
        let b = b.get_ref();
        let k = |f: &str| format!("boundary[{i}].{f}");
        let name = b.name.get_ref().clone();
        if !curves
            .iter()
            .any(|cv| cv.boundary.as_deref() == Some(name.as_str()))
        {
            return Err(c.err(
                k("name"),
                b.name.span(),
                format!("no curve carries boundary `{name}`"),
            ));
        }
        let cond = match b.condition.get_ref().as_str() {
            "dirichlet" => BoundaryCondition::Dirichlet(match &b.value {
                Some(v) => c.within(k("value"), v, POTENTIAL)?,
                None => 0.0,
            }),
            "neumann" => BoundaryCondition::Neumann,
            other => {
                return Err(c.err(
                    k("condition"),
                    b.condition.span(),
                    format!("`{other}`: expected \"dirichlet\" or \"neumann\""),
                ));
            }
        };
        boundaries.push((name, cond));
    }

    let open_boundary = match &raw.open_boundary {
        Some(o) => {
            let o = o.get_ref();
            let center = c.point("open_boundary.center".into(), &o.center)?;
            if kind == ProblemKind::Axisymmetric && center.x != 0.0 {
                return Err(c.err(
                    "open_boundary.center".into(),
                    o.center.span(),
                    "axisymmetric: the centre must lie on the axis (r = 0)",
                ));
            }
            Some(OpenBoundarySpec {
                center,
                radius: c.size("open_boundary.radius".into(), &o.radius)?,
                mesh_size: c.length("open_boundary.mesh_size".into(), &o.mesh_size)?,
            })
        }
        None => None,
    };

    // The mesh-size rule (module docs): refuse at the key what would be far too fine.
    let extent = model_extent(&curves, open_boundary.as_ref());
    let min_h = MIN_MESH_SIZE_RATIO * extent;
    let too_fine = |key: String, span, h: f64| -> Result<(), ModelTomlError> {
        if h < min_h {
            return Err(c.err(
                key,
                span,
                format!(
                    "{} {} is below 1e-4 × the model's extent ({} {}): at least {} {}",
                    toml_diag::num(h / c.unit),
                    c.unit_name,
                    toml_diag::num(extent / c.unit),
                    c.unit_name,
                    toml_diag::num(min_h / c.unit),
                    c.unit_name
                ),
            ));
        }
        Ok(())
    };
    for (i, (r, spec)) in raw.region.iter().zip(&regions).enumerate() {
        let r = r.get_ref();
        too_fine(
            format!("region[{i}].mesh_size"),
            r.mesh_size.span(),
            spec.mesh_size,
        )?;
    }
    if let (Some(o), Some(spec)) = (&raw.open_boundary, &open_boundary) {
        too_fine(
            "open_boundary.mesh_size".into(),
            o.get_ref().mesh_size.span(),
            spec.mesh_size,
        )?;
    }

    Ok(Fem2dModelSpec {
        kind,
        depth,
        order,
        newton_tolerance,
        linear_solver,
        max_newton_iterations,
        materials,
        circuits,
        curves,
        regions,
        boundaries,
        open_boundary,
        referenced_files,
    })
}

/// The larger side (m) of the bounding box of `curves` and the open boundary (arcs counted
/// as their full circle: an upper bound is all the mesh-size rule needs); 0 without curves.
fn model_extent(curves: &[TaggedCurve], open: Option<&OpenBoundarySpec>) -> f64 {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut add = |p: Vec2, r: f64| {
        for i in 0..2 {
            lo[i] = lo[i].min(p[i] - r);
            hi[i] = hi[i].max(p[i] + r);
        }
    };
    for cv in curves {
        match &cv.curve {
            CurveSpec::Segment { from, to } => {
                add(*from, 0.0);
                add(*to, 0.0);
            }
            CurveSpec::Arc { center, radius, .. } | CurveSpec::Circle { center, radius } => {
                add(*center, *radius)
            }
        }
    }
    if let Some(o) = open {
        add(o.center, o.radius);
    }
    (hi[0] - lo[0]).max(hi[1] - lo[1]).max(0.0)
}

/// Read and parse a model file.
pub fn load_fem2d_model(path: &Path) -> Result<(Fem2dModelSpec, String), ModelTomlError> {
    let origin = path.display().to_string();
    let text = toml_diag::read_text(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    Ok((parse_fem2d_model(&text, &origin, base)?, text))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"[problem]
kind = "planar"
length_unit = "mm"
depth = 30.0

[open_boundary]
center = [0.0, 0.0]
radius = 100.0
mesh_size = 5.0

[[material]]
name = "N42"
mu_r = 1.05
coercivity = 994529.0
magnetization_angle_deg = 90.0

[[circuit]]
name = "A"
current = 3.0

[[circle]]
center = [0.0, 0.0]
radius = 8.0

[[region]]
label = [0.0, 0.0]
material = "N42"
mesh_size = 0.5

[[region]]
name = "gap"
label = [50.0, 0.0]
material = "air"
mesh_size = 2.0
circuit = "A"
turns = -100
"#;

    fn parse(text: &str) -> Result<Fem2dModelSpec, ModelTomlError> {
        parse_fem2d_model(text, "m.toml", Path::new(env!("CARGO_MANIFEST_DIR")))
    }

    #[test]
    fn parses_in_metres() {
        let m = parse(GOOD).unwrap();
        assert_eq!(m.kind, ProblemKind::Planar);
        assert!((m.depth - 0.03).abs() < 1e-15);
        assert_eq!(
            m.curves[0].curve,
            CurveSpec::Circle {
                center: Vec2::zeros(),
                radius: 0.008
            }
        );
        assert_eq!(m.regions[1].circuit, Some((0, -100.0)));
        assert!(matches!(
            m.materials[1].magnetization,
            MagnetDirection::Angle(a) if a == std::f64::consts::FRAC_PI_2
        ));
        assert_eq!(m.open_boundary.as_ref().unwrap().radius, 0.1);
    }

    #[test]
    fn linear_solver_key_is_parsed_and_unknown_names_are_refused_at_the_key() {
        assert_eq!(
            parse(GOOD).unwrap().linear_solver,
            crate::fem::LinearSolver::Auto
        );
        let with = |v: &str| {
            GOOD.replace(
                "kind = \"planar\"",
                &format!("kind = \"planar\"\nlinear_solver = \"{v}\""),
            )
        };
        assert_eq!(
            parse(&with("multigrid")).unwrap().linear_solver,
            crate::fem::LinearSolver::MULTIGRID_DEFAULT
        );
        assert_eq!(
            parse(&with("direct")).unwrap().linear_solver,
            crate::fem::LinearSolver::Direct
        );
        let e = parse(&with("gmres")).unwrap_err().to_string();
        assert!(
            e.contains("m.toml:3")
                && e.contains("problem.linear_solver")
                && e.contains("auto, direct or multigrid"),
            "{e}"
        );
    }

    #[test]
    fn errors_name_key_and_line() {
        let e = parse(&GOOD.replace("material = \"N42\"", "material = \"unobtainium\""))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.toml:27") && e.contains("unknown material"),
            "{e}"
        );
        let e = parse(&GOOD.replace("mesh_size = 0.5", "mesh_size = 0.0"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("region[0].mesh_size") && e.contains("(0, 1e9] mm"),
            "{e}"
        );
        let e = parse(&GOOD.replace("circuit = \"A\"", "circuit = \"B\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown circuit"), "{e}");
        let e = parse(&GOOD.replace("depth = 30.0", "depht = 30.0"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.toml:4") && e.contains("depht"), "{e}");
        let e = parse(&GOOD.replace("kind = \"planar\"", "kind = \"axisymmetric\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("depth"), "{e}");
        let e = parse(&GOOD.replace("name = \"N42\"", "name = \"air\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("defined twice"), "{e}");
    }

    #[test]
    fn arrays_of_the_wrong_length_name_key_and_line() {
        for (from, to, line, key) in [
            ("label = [0.0, 0.0]", "label = [0.0, 0.0, 1.0]", 26, "label"),
            (
                "center = [0.0, 0.0]\nradius = 8.0",
                "center = [0.0]\nradius = 8.0",
                22,
                "center",
            ),
            (
                "[[circle]]",
                "[[polyline]]\npoints = [[0, 0], [1, 0, 2]]\n[[circle]]",
                22,
                "points",
            ),
        ] {
            let e = parse(&GOOD.replace(from, to)).unwrap_err().to_string();
            assert!(
                e.contains(&format!("m.toml:{line}:")) && e.contains(key) && e.contains("length"),
                "{to}: {e}"
            );
        }
    }

    #[test]
    fn out_of_range_values_name_key_and_line() {
        for (from, to, line, key) in [
            ("radius = 8.0", "radius = 1e308", 23, "circle[0].radius"),
            (
                "radius = 100.0",
                "radius = 1e308",
                8,
                "open_boundary.radius",
            ),
            ("current = 3.0", "current = 1e308", 19, "circuit[0].current"),
            ("mu_r = 1.05", "mu_r = 1e308", 13, "material[0].mu_r"),
            (
                "label = [50.0, 0.0]",
                "label = [1e308, 0.0]",
                32,
                "region[1].label[0]",
            ),
            (
                "mesh_size = 2.0",
                "mesh_size = inf",
                34,
                "region[1].mesh_size",
            ),
        ] {
            let e = parse(&GOOD.replace(from, to)).unwrap_err().to_string();
            assert!(
                e.contains(&format!("m.toml:{line}:"))
                    && e.contains(key)
                    && e.contains("must lie in"),
                "{to}: {e}"
            );
        }
    }

    #[test]
    fn mesh_sizes_far_below_the_extent_are_refused_at_the_key() {
        // extent: the open boundary's 200 mm; the rule's floor is 0.02 mm
        let e = parse(&GOOD.replace("mesh_size = 0.5", "mesh_size = 1e-5"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.toml:28:") && e.contains("region[0].mesh_size") && e.contains("extent"),
            "{e}"
        );
        let e = parse(&GOOD.replace("mesh_size = 5.0", "mesh_size = 1e-9"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.toml:9:") && e.contains("open_boundary.mesh_size"),
            "{e}"
        );
        parse(&GOOD.replace("mesh_size = 0.5", "mesh_size = 0.02")).unwrap();
    }

    #[test]
    fn bh_tables_are_checked() {
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("bad.csv");
        std::fs::write(&bad, "H_A_per_m,B_T\n0,0\n100,0.5\n200,0.4\n300,0.9\n").unwrap();
        let text = GOOD.replace(
            "mu_r = 1.05\n",
            &format!("bh_table = \"{}\"\n", bad.display()),
        );
        let e = parse(&text).unwrap_err().to_string();
        assert!(
            e.contains("m.toml:13") && e.contains("bad.csv") && e.contains("line 4"),
            "{e}"
        );
        let good = GOOD.replace("mu_r = 1.05\n", "bh_table = \"meshes/data/steel_bh.csv\"\n");
        assert!(parse(&good).unwrap().materials[1].bh_curve.is_some());
    }
}

#[cfg(test)]
mod shipped {
    use super::*;

    #[test]
    fn shipped_bldc_models_parse() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes");
        for f in [
            "bldc-ec32.toml",
            "bldc-ec32-coils-off.toml",
            "bldc-ec32-no-rotor.toml",
        ] {
            let (m, _) = load_fem2d_model(&dir.join(f)).unwrap();
            assert_eq!(m.regions.len(), 10, "{f}");
            assert_eq!(m.circuits.len(), 3);
            let slots: f64 = m
                .regions
                .iter()
                .filter_map(|r| r.circuit.map(|c| c.1.abs()))
                .sum();
            assert_eq!(slots, 600.0, "100 turns in each of 6 slots");
        }
        let (m, _) = load_fem2d_model(&dir.join("fcc-hh-axisym.toml")).unwrap();
        assert_eq!(m.kind, ProblemKind::Axisymmetric);
        assert_eq!(m.curves.len(), 12);
        assert_eq!(m.regions[0].current_density, 6.757259e6);
    }
}
