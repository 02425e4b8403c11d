//! The 2-D FEM workflow: from a parsed model ([`Fem2dModelSpec`]) to a mesh and an FEM
//! [`Problem`] (shared geometry points, boundary tags, native meshing, the open boundary),
//! the solve, and field samples anywhere.
//!
//! The open boundary is [`crate::fem::open_boundary`]; sampling through it is
//! [`field_at`] and [`sample_circle`].

use std::sync::Arc;

use crate::fem::open_boundary::{KelvinMap, OpenBoundary, OpenBoundaryError};
use crate::fem::{
    self, BoundaryCondition, Circuit, FieldProbe, Formulation, MagnetDirection, Order, Problem,
    RegionSpec,
};
use crate::field::multipole2d::CircleSample;
use crate::io::files::fem2d_toml::{CurveSpec, Fem2dModelSpec, ProblemKind};
use crate::math::Vec2;
use crate::mesh::{CurveShape, Geometry, Mesh2d, MeshError, MeshOptions, mesh_geometry};
/// Boundary name given to outer edges without a condition (they get A = 0).
pub const DEFAULT_EXTERIOR: &str = "exterior_A0";
/// Tag name of curves without a boundary name.
const INTERFACE: &str = "interface";

/// Why a model could not be turned into a mesh and problem.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The geometry could not be meshed. The mesher's message names the label, curve or
    /// point (curves and points by their index in the meshed geometry); `context` gives
    /// the model-file lines of those regions and curves.
    #[error("{origin}: {source}{context}")]
    Mesh {
        /// Model file.
        origin: String,
        /// The mesher's error (boxed: it is large and errors are rare).
        source: Box<MeshError>,
        /// `" [model file: region 'air' at line 23; …]"`, or empty.
        context: String,
    },
    /// A model inconsistency found while building.
    #[error("{origin}: {message}")]
    Model {
        /// Model file.
        origin: String,
        /// What is wrong.
        message: String,
    },
}

/// A meshed model ready to solve.
#[derive(Clone, Debug)]
pub struct Fem2dSetup {
    /// The mesh (model domain plus, with an open boundary, the image disk).
    pub mesh: Mesh2d,
    /// The FEM problem.
    pub problem: Problem,
    /// The Kelvin map of the open boundary, if any.
    pub kelvin: Option<KelvinMap>,
}

fn polar(c: Vec2, r: f64, t: f64) -> Vec2 {
    c + Vec2::new(t.cos(), t.sin()) * r
}

/// Mark outer edges (used by one triangle) whose tag has no condition as `DEFAULT_EXTERIOR`.
fn tag_default_exterior(m: &mut Mesh2d, conditioned: &[String]) {
    let mut count = std::collections::HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0u8) += 1;
        }
    }
    let exterior = m.boundary_names.len() as u32;
    let mut used = false;
    for e in &mut m.boundary_edges {
        let key = (e.nodes[0].min(e.nodes[1]), e.nodes[0].max(e.nodes[1]));
        let named = m
            .boundary_names
            .get(e.tag as usize)
            .is_some_and(|n| conditioned.contains(n) || n == "axis");
        if count.get(&key) == Some(&1) && !named {
            e.tag = exterior;
            used = true;
        }
    }
    if used {
        m.boundary_names.push(DEFAULT_EXTERIOR.into());
    }
}

/// Regions (materials, magnets, current densities), circuits and named boundary conditions
/// of the model, added to `problem`.
fn add_model_physics(spec: &Fem2dModelSpec, mut problem: Problem) -> Problem {
    let mut seen: Vec<&str> = Vec::new();
    for r in &spec.regions {
        if seen.contains(&r.name.as_str()) {
            continue;
        }
        seen.push(&r.name);
        let m = &spec.materials[r.material];
        let mut rs = match &m.bh_curve {
            Some(c) => RegionSpec::nonlinear(Arc::clone(c)),
            None => RegionSpec::linear(m.mu_r),
        };
        if let Some(hc) = m.coercivity {
            let dir = match r.magnetization_angle {
                Some(a) => MagnetDirection::Angle(a),
                None => m.magnetization.clone(),
            };
            rs = rs.with_magnet(hc, dir);
        }
        if r.current_density != 0.0 {
            rs = rs.with_current_density(r.current_density);
        }
        problem = problem.region(&r.name, rs);
    }
    for (ci, c) in spec.circuits.iter().enumerate() {
        let members: Vec<(&str, f64)> = spec
            .regions
            .iter()
            .filter_map(|r| {
                r.circuit
                    .filter(|x| x.0 == ci)
                    .map(|x| (r.name.as_str(), x.1))
            })
            .collect();
        if !members.is_empty() {
            problem = problem.circuit(Circuit::new(&c.name, c.current, &members));
        }
    }
    for (name, cond) in &spec.boundaries {
        problem = problem.boundary(name, cond.clone());
    }
    problem
}

fn formulation(spec: &Fem2dModelSpec) -> Formulation {
    match spec.kind {
        ProblemKind::Planar => Formulation::Planar { depth: spec.depth },
        ProblemKind::Axisymmetric => Formulation::Axisymmetric,
    }
}

fn new_problem(spec: &Fem2dModelSpec) -> Problem {
    Problem::new(
        formulation(spec),
        if spec.order == 1 {
            Order::P1
        } else {
            Order::P2
        },
    )
}

/// Use an existing mesh (e.g. a Gmsh `.msh` with physical groups named like the model's
/// regions and boundaries) instead of meshing the model's geometry; the model supplies the
/// materials, sources and conditions. Outer edges without a condition get A = 0. An
/// `[open_boundary]` needs the model's own geometry and is refused here.
pub fn setup_from_mesh(
    spec: &Fem2dModelSpec,
    origin: &str,
    mut mesh: Mesh2d,
) -> Result<Fem2dSetup, BuildError> {
    if spec.open_boundary.is_some() {
        return Err(BuildError::Model {
            origin: origin.to_string(),
            message:
                "[open_boundary] builds its own exterior mesh; remove it to solve on a given mesh"
                    .into(),
        });
    }
    let conditioned: Vec<String> = spec.boundaries.iter().map(|b| b.0.clone()).collect();
    tag_default_exterior(&mut mesh, &conditioned);
    let mut problem = new_problem(spec);
    if mesh.boundary_names.iter().any(|n| n == DEFAULT_EXTERIOR) {
        problem = problem.boundary(DEFAULT_EXTERIOR, BoundaryCondition::Dirichlet(0.0));
    }
    problem = add_model_physics(spec, problem);
    Ok(Fem2dSetup {
        mesh,
        problem,
        kelvin: None,
    })
}

/// Mesh the model and build its FEM problem.
pub fn build_fem2d(
    spec: &Fem2dModelSpec,
    origin: &str,
    opts: &MeshOptions,
) -> Result<Fem2dSetup, BuildError> {
    let model_err = |message: String| BuildError::Model {
        origin: origin.to_string(),
        message,
    };
    let mesh_err = |source, context| BuildError::Mesh {
        origin: origin.to_string(),
        source: Box::new(source),
        context,
    };
    let mut extent = spec
        .open_boundary
        .as_ref()
        .map_or(0.0, |o| o.radius + o.center.x.abs() + o.center.y.abs());
    for c in &spec.curves {
        let e = match c.curve {
            CurveSpec::Segment { from, to } => from
                .x
                .abs()
                .max(from.y.abs())
                .max(to.x.abs())
                .max(to.y.abs()),
            CurveSpec::Arc { center, radius, .. } | CurveSpec::Circle { center, radius } => {
                center.x.abs().max(center.y.abs()) + radius
            }
        };
        extent = f64::max(extent, e);
    }
    // Points closer than this are one point: curves that meet share their ends.
    let tol = 1e-9 * extent.max(1e-300);
    let mut g = Geometry::new();
    g.add_boundary(INTERFACE);
    // Model-file line of each geometry curve (`None`: the open-boundary rim).
    let mut curve_line: Vec<Option<usize>> = Vec::new();
    for c in &spec.curves {
        curve_line.push(Some(c.line));
        let tag = match &c.boundary {
            Some(n) => g.boundary_tag(n),
            None => 0,
        };
        match c.curve {
            CurveSpec::Segment { from, to } => {
                let (a, b) = (g.point_within(from, tol), g.point_within(to, tol));
                g.add_segment(a, b, tag);
            }
            CurveSpec::Arc {
                center,
                radius,
                start,
                end,
            } => {
                let (a, b) = (
                    g.point_within(polar(center, radius, start), tol),
                    g.point_within(polar(center, radius, end), tol),
                );
                g.add_arc(a, b, (end - start).to_degrees(), tag);
            }
            CurveSpec::Circle { center, radius } => {
                g.add_circle(center, radius, tag);
            }
        }
    }
    let open = spec.open_boundary.as_ref().map(|o| OpenBoundary {
        formulation: formulation(spec),
        center: o.center,
        radius: o.radius,
        mesh_size: o.mesh_size,
    });
    if let Some(o) = &open {
        o.add_rim(&mut g, tol);
    }
    for r in &spec.regions {
        g.add_label(&r.name, r.label, r.mesh_size);
    }
    curve_line.resize(g.curves.len(), None);
    let mut mesh = mesh_geometry(&g, opts).map_err(|e| {
        let context = mesh_error_context(&e, spec, &g, &curve_line);
        mesh_err(e, context)
    })?;
    let mut problem = new_problem(spec);

    if let Some(o) = &open {
        problem = o
            .attach_exterior(&mut mesh, problem, tol, opts)
            .map_err(|e| match e {
                OpenBoundaryError::Mesh(e) => BuildError::Mesh {
                    origin: origin.to_string(),
                    source: e,
                    context: " [model file: the [open_boundary] image disk]".into(),
                },
                e @ (OpenBoundaryError::Rims(_) | OpenBoundaryError::ReservedName { .. }) => {
                    model_err(e.to_string())
                }
            })?;
    } else {
        let conditioned: Vec<String> = spec.boundaries.iter().map(|b| b.0.clone()).collect();
        tag_default_exterior(&mut mesh, &conditioned);
        if mesh.boundary_names.iter().any(|n| n == DEFAULT_EXTERIOR) {
            problem = problem.boundary(DEFAULT_EXTERIOR, BoundaryCondition::Dirichlet(0.0));
        }
    }

    problem = add_model_physics(spec, problem);
    if open.is_some() && spec.kind == ProblemKind::Planar {
        let net = net_current(spec, &mesh);
        let scale = spec
            .regions
            .iter()
            .map(|r| r.current_density.abs())
            .fold(0.0, f64::max)
            * extent
            * extent
            + spec.circuits.iter().map(|c| c.current.abs()).sum::<f64>() * 1e3;
        if net.abs() > 1e-9 * scale.max(1.0) {
            return Err(model_err(format!(
                "a planar open boundary needs zero net current (A grows like ln r at infinity); the model carries {net:.6e} A"
            )));
        }
    }
    Ok(Fem2dSetup {
        mesh,
        problem,
        kelvin: open.map(|o| o.kelvin_map()),
    })
}

/// Model-file places of what a mesh error of the model geometry `g` names (see
/// [`BuildError::Mesh`]); `curve_line[c]` is the line of geometry curve `c`.
fn mesh_error_context(
    e: &MeshError,
    spec: &Fem2dModelSpec,
    g: &Geometry,
    curve_line: &[Option<usize>],
) -> String {
    let lines = |mut ls: Vec<usize>| {
        ls.sort_unstable();
        ls.dedup();
        let ls: Vec<String> = ls.iter().map(usize::to_string).collect();
        ls.join(", ")
    };
    let region = |name: &str| {
        let ls: Vec<usize> = spec
            .regions
            .iter()
            .filter(|r| r.name == name)
            .map(|r| r.line)
            .collect();
        (!ls.is_empty()).then(|| format!("region '{name}' at line {}", lines(ls)))
    };
    let curve = |c: usize| match curve_line.get(c) {
        Some(Some(l)) => Some(format!("curve {c} at line {l}")),
        Some(None) => Some(format!("curve {c} is part of the [open_boundary] rim")),
        None => None,
    };
    // Curves that end at each point (circles have no end points).
    let mut ends: Vec<Vec<usize>> = vec![Vec::new(); g.points.len()];
    for (c, cv) in g.curves.iter().enumerate() {
        if let CurveShape::Segment { start, end } | CurveShape::Arc { start, end, .. } = cv.shape {
            for p in [start, end] {
                if let Some(v) = ends.get_mut(p) {
                    v.push(c);
                }
            }
        }
    }
    let point = |p: usize| {
        let ls: Vec<usize> = ends.get(p)?.iter().filter_map(|&c| curve_line[c]).collect();
        (!ls.is_empty()).then(|| format!("point {p} ends the curves at line {}", lines(ls)))
    };
    // A free curve end is usually why a region is unclosed or two labels share one.
    let free_ends = || {
        let ls: Vec<usize> = ends
            .iter()
            .filter(|cs| cs.len() == 1)
            .filter_map(|cs| curve_line[cs[0]])
            .collect();
        (!ls.is_empty()).then(|| format!("curves with a free end at line {}", lines(ls)))
    };
    let parts: Vec<Option<String>> = match e {
        MeshError::UnclosedRegion { region: r, .. } => vec![region(r), free_ends()],
        MeshError::OverlappingLabels { first, second, .. } => {
            vec![region(first), region(second), free_ends()]
        }
        MeshError::BadMeshSize { region: r, .. } | MeshError::BadSeed { region: r, .. } => {
            vec![region(r)]
        }
        MeshError::LabelOnCurve {
            region: r,
            curve: c,
            ..
        } => vec![region(r), curve(*c)],
        MeshError::CurvesIntersect { first, second, .. }
        | MeshError::CurvesOverlap { first, second, .. }
        | MeshError::CurvesTooClose { first, second, .. } => vec![curve(*first), curve(*second)],
        MeshError::PointOnCurve {
            point: p, curve: c, ..
        } => vec![point(*p), curve(*c)],
        MeshError::CoincidentPoints { first, second, .. } => vec![point(*first), point(*second)],
        MeshError::DegenerateCurve { curve: c, .. }
        | MeshError::UnknownTag { curve: c, .. }
        | MeshError::BadPointIndex { curve: c, .. } => vec![curve(*c)],
        _ => Vec::new(),
    };
    let parts: Vec<String> = parts.into_iter().flatten().collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!(" [model file: {}]", parts.join("; "))
    }
}

/// Net current through the plane (A): imposed densities times region areas, plus every
/// circuit's current times its signed turns.
fn net_current(spec: &Fem2dModelSpec, mesh: &Mesh2d) -> f64 {
    let mut area = vec![0.0; mesh.region_names.len()];
    for (t, &r) in mesh.triangles.iter().zip(&mesh.triangle_region) {
        let [a, b, c] = t.map(|i| mesh.nodes[i]);
        area[r as usize] += 0.5 * (b - a).perp(&(c - a));
    }
    let mut net = 0.0;
    let mut seen: Vec<&str> = Vec::new();
    for r in &spec.regions {
        if seen.contains(&r.name.as_str()) {
            continue;
        }
        seen.push(&r.name);
        if let Some(i) = mesh.region_names.iter().position(|n| n == &r.name) {
            net += r.current_density * area[i];
        }
        if let Some((c, turns)) = r.circuit {
            net += spec.circuits[c].current * turns;
        }
    }
    net
}

/// Solve a built model with the model's Newton settings.
pub fn solve_fem2d(
    spec: &Fem2dModelSpec,
    setup: &Fem2dSetup,
) -> Result<fem::Solution, fem::FemError> {
    fem::solve(&setup.mesh, &setup.problem, &newton_options(spec))
}

fn newton_options(spec: &Fem2dModelSpec) -> fem::SolveOptions {
    fem::SolveOptions {
        tolerance: spec.newton_tolerance,
        max_iterations: spec.max_newton_iterations,
        linear_solver: spec.linear_solver,
        ..Default::default()
    }
}

/// When and how [`solve_fem2d_nested`] starts Newton from a coarser solve.
#[derive(Clone, Debug, PartialEq)]
pub struct NestedStartOptions {
    /// Only nonlinear models with more nodes than this (default 100 000; the gain was
    /// measured at 9·10⁵ nodes, validation/performance.md#fem-solvers-multigrid-superposition-ordering).
    pub above_nodes: usize,
    /// Element sizes of the coarse mesh in units of the model's (> 1; default 4, about 16×
    /// fewer nodes).
    pub coarsening: f64,
    /// Relative Newton residual of the coarse solve (default 1e-4: an initial guess needs
    /// the saturation pattern, not the digits); the model's own tolerance if that is looser.
    pub tolerance: f64,
}

impl Default for NestedStartOptions {
    fn default() -> NestedStartOptions {
        NestedStartOptions {
            above_nodes: 100_000,
            coarsening: 4.0,
            tolerance: 1e-4,
        }
    }
}

/// What the nested start of [`solve_fem2d_nested`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct NestedStart {
    /// Nodes of the coarse mesh.
    pub nodes: usize,
    /// Newton iterations of the coarse solve.
    pub newton_iterations: usize,
    /// Wall time of meshing, solving and interpolating the coarse model (s).
    pub seconds: f64,
}

/// [`solve_fem2d`] for a model meshed from `spec` (`setup` from [`build_fem2d`]): a
/// nonlinear model with more than `nested.above_nodes` nodes is first solved on a mesh
/// `nested.coarsening` times coarser, and the fine Newton iteration starts from that
/// solution interpolated (nested iteration: Newton starts with the saturation pattern in
/// place and saves steps, each a fine linear solve). The converged result is the same to the
/// model's tolerance. If the coarse model cannot be meshed or solved, the fine solve starts
/// from zero as [`solve_fem2d`] does (the second value is then `None`).
pub fn solve_fem2d_nested(
    spec: &Fem2dModelSpec,
    setup: &Fem2dSetup,
    origin: &str,
    nested: &NestedStartOptions,
) -> Result<(fem::Solution, Option<NestedStart>), fem::FemError> {
    let opts = newton_options(spec);
    let mut solver = fem::MagnetostaticSolver::new(&setup.mesh, &setup.problem)?;
    let start = if solver.discretization().is_nonlinear()
        && setup.mesh.nodes.len() > nested.above_nodes
        && nested.coarsening > 1.0
    {
        coarse_start(spec, origin, &opts, nested, &mut solver)
    } else {
        None
    };
    Ok((solver.solve(&opts)?, start))
}

/// Solve `spec` on a coarser mesh and start `solver` from it; `None` if any step fails.
fn coarse_start(
    spec: &Fem2dModelSpec,
    origin: &str,
    opts: &fem::SolveOptions,
    nested: &NestedStartOptions,
    solver: &mut fem::MagnetostaticSolver,
) -> Option<NestedStart> {
    let t = std::time::Instant::now();
    let mut coarse = spec.clone();
    coarse.refine_mesh_sizes(1.0 / nested.coarsening);
    let setup = build_fem2d(&coarse, origin, &MeshOptions::default()).ok()?;
    let coarse_opts = fem::SolveOptions {
        tolerance: opts.tolerance.max(nested.tolerance),
        ..opts.clone()
    };
    let sol = fem::solve(&setup.mesh, &setup.problem, &coarse_opts).ok()?;
    solver.start_from(&sol).ok()?;
    Some(NestedStart {
        nodes: setup.mesh.nodes.len(),
        newton_iterations: sol.newton.iterations,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// B at `p` in model coordinates: (B_x, B_y) planar, (B_r, B_z) axisymmetric; outside an
/// open boundary through its Kelvin image ([`fem::open_boundary::field_at`]). `None`
/// outside the mesh.
pub fn field_at(
    setup: &Fem2dSetup,
    probe: &FieldProbe,
    formulation: Formulation,
    p: Vec2,
) -> Option<Vec2> {
    fem::open_boundary::field_at(setup.kelvin.as_ref(), probe, formulation, p)
}

/// B_r and B_θ (polar about `center`, θ from +x) at `n` equally spaced angles on a circle.
pub fn sample_circle(
    setup: &Fem2dSetup,
    probe: &FieldProbe,
    formulation: Formulation,
    center: Vec2,
    radius: f64,
    n: usize,
) -> Result<Vec<CircleSample>, String> {
    (0..n)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            let (s, c) = t.sin_cos();
            let p = center + Vec2::new(c, s) * radius;
            let b = field_at(setup, probe, formulation, p).ok_or_else(|| {
                format!(
                    "circle point ({:.6e}, {:.6e}) m is outside the mesh",
                    p.x, p.y
                )
            })?;
            Ok(CircleSample {
                theta: t,
                b_r: b.x * c + b.y * s,
                b_theta: -b.x * s + b.y * c,
            })
        })
        .collect()
}
