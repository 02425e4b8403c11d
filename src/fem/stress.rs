//! Force and torque on a group of regions by the weighted Maxwell stress tensor (the
//! "eggshell" method, as FEMM's weighted stress tensor block integral; Henrotte et al. show
//! it equals the virtual-work force of a virtual displacement field `g`).
//!
//! # Formulation
//! Let the body `Ω_b` be the union of the selected regions and `g` a continuous P1 function
//! with `g = 1` on every node of the body, `g = 0` on the mesh boundary and on every node of
//! a non-air region outside the body, smooth in between (in air). With the Maxwell tensor of
//! air, `T = ν0 (B ⊗ B − ½|B|² I)` (divergence-free where there is no current, magnet or
//! iron), the surface force `∮ T·n dS` on any contour in the air around the body equals
//!
//! `F = −∫ T·∇g dA`,  `τ_z = −∫ [(x − x0)(T·∇g)_y − (y − y0)(T·∇g)_x] dA`,
//!
//! where the integrand is non-zero only in the shell `0 < g < 1` (elements where `g` is not
//! constant). Planar results are multiplied by the problem depth (N, N·m). Axisymmetric:
//! only the axial force `F_z = −2π ∫ (T·∇g)_z r dA` is meaningful (the net radial force on
//! a ring vanishes, and there is no torque about the axis); it is returned as
//! `force = [0, F_z]`, `torque = 0`.
//!
//! Because `g` is an average over a whole layer of elements, the result is much less
//! sensitive to the local field error than a line integral on one contour.
//!
//! # Weight function ([`ShellWeight`])
//! - `Layers(k)` (default `k = 2`): graph distance through air elements. `g = 1 − d/k` at a
//!   node `d ≤ k` edge hops from the body (hops through air elements only), 0 beyond. The
//!   shell is the `k` element layers around the body. Cheap (no solve).
//! - `Laplace`: `g` solves the P1 Laplace equation in the air connected to the body, 1 on
//!   the body, 0 on the mesh boundary and on other materials (FEMM-like); clamped to
//!   `[0, 1]`. Costs one sparse Cholesky solve of the size of the air mesh; the shell is then
//!   the whole air region, which averages the error of the field best.
//!
//! # Requirements (errors otherwise)
//! The body must be surrounded by air (`μr = 1`, linear, no current density, not in any
//! circuit, no magnet, no reluctivity scaling such as a Kelvin exterior): a body node on the
//! mesh boundary or shared with a non-air region outside the body is an
//! [`FemError::InvalidRegion`] naming the node. Include touching iron/magnets in the body
//! instead (e.g. a whole rotor). Exception: in axisymmetric problems the symmetry axis
//! (r = 0) is not a barrier — the boundary term there has weight r = 0 — so a plunger or
//! a coil on the axis is fine. Planar symmetry planes of half models are not supported (the
//! mesh boundary is always treated as the outside of the shell). Materials are read from the [`Problem`] the solution was
//! computed from (the [`Solution`] keeps them private).

use super::error::FemError;
use super::post::Solution;
use super::problem::{Formulation, Material, Problem};
use super::quadrature::TriangleRule;
use super::sparse::{CscPattern, SparseCholesky};
use crate::math::{MU0, Vec2};
use std::collections::VecDeque;
use std::f64::consts::PI;

/// Construction of the weight function `g` (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShellWeight {
    /// `g = 1 − d/k` at graph distance `d ≤ k` through air elements (`k ≥ 1` layers).
    Layers(usize),
    /// Harmonic `g` in the air around the body (one sparse solve).
    Laplace,
}

/// Options of [`region_force_torque_with`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StressOptions {
    /// Weight function.
    pub weight: ShellWeight,
}

impl Default for StressOptions {
    fn default() -> Self {
        StressOptions {
            weight: ShellWeight::Layers(2),
        }
    }
}

/// Force and torque on a body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceTorque {
    /// Force (N): planar `(F_x, F_y)` × depth; axisymmetric `(0, F_z)` (with the 2π).
    pub force: Vec2,
    /// Torque about the given point (N·m), planar z-component × depth; 0 for axisymmetric.
    pub torque: f64,
    /// Number of elements where `∇g ≠ 0`.
    pub shell_elements: usize,
    /// Area of those elements (m²).
    pub shell_area: f64,
}

/// The nodal weight function of a body (see [`shell_weight`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ShellWeightField {
    /// `g` at each mesh node (1 on the body, 0 outside the shell).
    pub g: Vec<f64>,
    /// Elements where `g` is not constant (all in air).
    pub shell_elements: Vec<usize>,
}

/// Whether the region `name` of `problem` is plain air (see the module docs).
fn is_air(problem: &Problem, name: &str) -> Result<bool, FemError> {
    let spec = problem
        .regions
        .get(name)
        .ok_or_else(|| FemError::MissingRegion {
            region: name.to_string(),
        })?;
    let linear_air = matches!(spec.material, Material::Linear { mu_r } if mu_r == 1.0);
    let in_circuit = problem
        .circuits
        .iter()
        .any(|c| c.regions.iter().any(|r| r.region == name && r.turns != 0.0));
    Ok(linear_air
        && spec.current_density == 0.0
        && spec.magnet.is_none()
        && spec.nu_scale.is_none()
        && !in_circuit)
}

/// The weight function `g` of the body made of `regions` (see the module docs).
pub fn shell_weight(
    sol: &Solution,
    problem: &Problem,
    regions: &[&str],
    weight: ShellWeight,
) -> Result<ShellWeightField, FemError> {
    if problem.formulation != sol.formulation() {
        return Err(FemError::InvalidOption(format!(
            "force/torque: the problem's formulation {:?} is not the solution's {:?}",
            problem.formulation,
            sol.formulation()
        )));
    }
    if regions.is_empty() {
        return Err(FemError::InvalidOption(
            "force/torque: no body region given".into(),
        ));
    }
    if weight == ShellWeight::Layers(0) {
        return Err(FemError::InvalidOption(
            "force/torque: ShellWeight::Layers needs at least 1 layer".into(),
        ));
    }
    let names = sol.region_names();
    let mut body_reg = vec![false; names.len()];
    for r in regions {
        let i = names
            .iter()
            .position(|n| n == r)
            .ok_or_else(|| FemError::UnknownRegion {
                region: r.to_string(),
                context: "force/torque body".into(),
                known: names.join(", "),
            })?;
        body_reg[i] = true;
    }
    let air_reg: Vec<bool> = names
        .iter()
        .map(|n| is_air(problem, n))
        .collect::<Result<_, _>>()?;

    let space = sol.space();
    let nodes = space.nodes();
    let tris = space.triangles();
    let nn = nodes.len();
    let ne = tris.len();
    // Node roles.
    let mut body = vec![false; nn];
    // Blocking reason: the region index of a non-air outside element, or usize::MAX for the
    // mesh boundary.
    let mut blocked: Vec<Option<usize>> = vec![None; nn];
    for (e, t) in tris.iter().enumerate() {
        let r = sol.element_region(e);
        if body_reg[r] {
            for &n in t {
                body[n] = true;
            }
        } else if !air_reg[r] {
            for &n in t {
                blocked[n] = Some(r);
            }
        }
    }
    // Mesh-boundary nodes get g = 0, except on the symmetry axis of an axisymmetric
    // problem: there the boundary term of the shell integral carries the weight r = 0, so a
    // body may touch (or contain part of) the axis.
    let axisym = sol.formulation() == Formulation::Axisymmetric;
    let extent = nodes
        .iter()
        .fold(0.0f64, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    for n in mesh_boundary_nodes(tris) {
        if !(axisym && nodes[n].x.abs() <= 1e-12 * extent) {
            blocked[n] = Some(usize::MAX);
        }
    }
    for n in 0..nn {
        if let (true, Some(r)) = (body[n], blocked[n]) {
            let body_name = tris
                .iter()
                .enumerate()
                .find(|(e, t)| body_reg[sol.element_region(*e)] && t.contains(&n))
                .map_or_else(
                    || regions[0].to_string(),
                    |(e, _)| names[sol.element_region(e)].clone(),
                );
            let what = if r == usize::MAX {
                "lies on the mesh boundary".to_string()
            } else {
                format!("is shared with the non-air region '{}'", names[r])
            };
            return Err(FemError::InvalidRegion {
                region: body_name,
                reason: format!(
                    "force/torque body node {n} at ({:.6e}, {:.6e}) {what}: the \
                     stress-tensor shell needs air all around the body (include touching \
                     materials in the body)",
                    nodes[n].x, nodes[n].y
                ),
            });
        }
    }
    // Node → air elements (CSR).
    let air_elem: Vec<bool> = (0..ne)
        .map(|e| {
            let r = sol.element_region(e);
            air_reg[r] && !body_reg[r]
        })
        .collect();
    let mut start = vec![0usize; nn + 1];
    for (e, t) in tris.iter().enumerate() {
        if air_elem[e] {
            for &n in t {
                start[n + 1] += 1;
            }
        }
    }
    for i in 0..nn {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut adj = vec![0usize; start[nn]];
    for (e, t) in tris.iter().enumerate() {
        if air_elem[e] {
            for &n in t {
                adj[fill[n]] = e;
                fill[n] += 1;
            }
        }
    }
    // BFS distance from the body through air elements, not entering blocked nodes.
    let max_depth = match weight {
        ShellWeight::Layers(k) => k,
        ShellWeight::Laplace => usize::MAX,
    };
    let mut dist = vec![usize::MAX; nn];
    let mut queue = VecDeque::new();
    for n in 0..nn {
        if body[n] {
            dist[n] = 0;
            queue.push_back(n);
        }
    }
    while let Some(n) = queue.pop_front() {
        let d = dist[n];
        if d >= max_depth {
            continue;
        }
        for &e in &adj[start[n]..start[n + 1]] {
            for &m in &tris[e] {
                if dist[m] == usize::MAX && blocked[m].is_none() {
                    dist[m] = d + 1;
                    queue.push_back(m);
                }
            }
        }
    }
    let g = match weight {
        ShellWeight::Layers(k) => dist
            .iter()
            .map(|&d| {
                if d <= k {
                    1.0 - d as f64 / k as f64
                } else {
                    0.0
                }
            })
            .collect(),
        ShellWeight::Laplace => laplace_weight(sol, &dist, &body, &air_elem)?,
    };
    let shell_elements = (0..ne)
        .filter(|&e| {
            let t = tris[e];
            let (a, b, c) = (g[t[0]], g[t[1]], g[t[2]]);
            a != b || b != c
        })
        .collect::<Vec<_>>();
    for &e in &shell_elements {
        if !air_elem[e] {
            // Cannot happen by construction (body and blocked nodes are separated).
            return Err(FemError::InvalidRegion {
                region: names[sol.element_region(e)].clone(),
                reason: format!("force/torque: shell element {e} is not air"),
            });
        }
    }
    Ok(ShellWeightField { g, shell_elements })
}

/// Nodes on edges that belong to exactly one triangle.
fn mesh_boundary_nodes(tris: &[[usize; 3]]) -> Vec<usize> {
    let mut edges: Vec<(usize, usize)> = tris
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        if j - i == 1 {
            out.push(edges[i].0);
            out.push(edges[i].1);
        }
        i = j;
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Harmonic weight: free nodes are the non-body nodes reached from the body (finite
/// `dist`); P1 Laplace over the air elements; Dirichlet 1 on the body, 0 elsewhere.
fn laplace_weight(
    sol: &Solution,
    dist: &[usize],
    body: &[bool],
    air_elem: &[bool],
) -> Result<Vec<f64>, FemError> {
    let space = sol.space();
    let tris = space.triangles();
    let nn = dist.len();
    let mut free = vec![usize::MAX; nn];
    let mut nf = 0;
    for n in 0..nn {
        if dist[n] != usize::MAX && !body[n] {
            free[n] = nf;
            nf += 1;
        }
    }
    let mut g: Vec<f64> = body.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
    if nf == 0 {
        return Ok(g);
    }
    let elems: Vec<usize> = (0..tris.len())
        .filter(|&e| air_elem[e] && tris[e].iter().any(|&n| free[n] != usize::MAX))
        .collect();
    // Upper-triangle pattern.
    let mut pairs: Vec<(usize, usize)> = Vec::with_capacity(6 * elems.len() + nf);
    for &e in &elems {
        for &a in &tris[e] {
            for &b in &tris[e] {
                let (fa, fb) = (free[a], free[b]);
                if fa != usize::MAX && fb != usize::MAX && fa <= fb {
                    pairs.push((fb, fa)); // (col, row) for column-major sorting
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut col_ptr = vec![0usize; nf + 1];
    let mut row_idx = Vec::with_capacity(pairs.len());
    for &(c, r) in &pairs {
        col_ptr[c + 1] += 1;
        row_idx.push(r);
    }
    for j in 0..nf {
        col_ptr[j + 1] += col_ptr[j];
    }
    let pattern = CscPattern::new(nf, col_ptr, row_idx)?;
    let mut values = vec![0.0; pattern.nnz()];
    let mut rhs = vec![0.0; nf];
    for &e in &elems {
        let geo = space.geometry(e);
        let gl = geo.grad_lambda;
        let t = tris[e];
        for i in 0..3 {
            let fi = free[t[i]];
            if fi == usize::MAX {
                continue;
            }
            for j in 0..3 {
                let k = geo.area * gl[i].dot(&gl[j]);
                let fj = free[t[j]];
                if fj == usize::MAX {
                    rhs[fi] -= k * g[t[j]];
                } else if fi <= fj {
                    let pos = pattern.position(fi, fj).ok_or_else(|| {
                        FemError::Solver("shell Laplace: entry missing from pattern".into())
                    })?;
                    values[pos] += k;
                }
            }
        }
    }
    let mut chol = SparseCholesky::analyze(&pattern, 0)?;
    chol.factorize(&values)?;
    chol.solve_in_place(&mut rhs)?;
    for n in 0..nn {
        if free[n] != usize::MAX {
            let v = rhs[free[n]];
            if !v.is_finite() {
                return Err(FemError::NonFinite("shell Laplace weight".into()));
            }
            g[n] = v.clamp(0.0, 1.0);
        }
    }
    Ok(g)
}

/// Force and torque (about `about`) on the body made of `regions`, with the default
/// options (`ShellWeight::Layers(2)`). `problem` is the problem `sol` was solved from (it
/// supplies the materials to check that the shell is air).
pub fn region_force_torque(
    sol: &Solution,
    problem: &Problem,
    regions: &[&str],
    about: Vec2,
) -> Result<ForceTorque, FemError> {
    region_force_torque_with(sol, problem, regions, about, &StressOptions::default())
}

/// [`region_force_torque`] with options.
pub fn region_force_torque_with(
    sol: &Solution,
    problem: &Problem,
    regions: &[&str],
    about: Vec2,
    opts: &StressOptions,
) -> Result<ForceTorque, FemError> {
    if !(about.x.is_finite() && about.y.is_finite()) {
        return Err(FemError::InvalidOption(format!(
            "force/torque: torque centre {:?} is not finite",
            about.as_slice()
        )));
    }
    let w = shell_weight(sol, problem, regions, opts.weight)?;
    stress_integral(sol, &w, about)
}

/// `−∫ T·∇g` and its moment over the shell of `w` (see the module docs). `w` normally
/// comes from [`shell_weight`]; a hand-made one must have one finite `g` per mesh node and
/// list (in `shell_elements`) every element where `g` is not constant, all in air — this
/// function checks only the sizes, indices and finiteness.
pub fn stress_integral(
    sol: &Solution,
    w: &ShellWeightField,
    about: Vec2,
) -> Result<ForceTorque, FemError> {
    let space = sol.space();
    let tris = space.triangles();
    if w.g.len() != space.nodes().len() || w.g.iter().any(|v| !v.is_finite()) {
        return Err(FemError::InvalidOption(format!(
            "force/torque: weight field has {} values (need {} finite values, one per node)",
            w.g.len(),
            space.nodes().len()
        )));
    }
    if let Some(&e) = w.shell_elements.iter().find(|&&e| e >= tris.len()) {
        return Err(FemError::InvalidOption(format!(
            "force/torque: shell element {e} out of range ({} elements)",
            tris.len()
        )));
    }
    let axisym = sol.formulation() == Formulation::Axisymmetric;
    let p = space.order().degree();
    let rule = TriangleRule::of_degree(2 * (p - 1) + 1);
    let nu0 = 1.0 / MU0;
    let (mut f, mut tz, mut area) = (Vec2::zeros(), 0.0, 0.0);
    for &e in &w.shell_elements {
        let geo = space.geometry(e);
        let t = tris[e];
        let gl = geo.grad_lambda;
        let grad_g = gl[0] * w.g[t[0]] + gl[1] * w.g[t[1]] + gl[2] * w.g[t[2]];
        let (gx, gy) = (grad_g.x, grad_g.y);
        let (mut ev, mut et) = (Vec2::zeros(), 0.0);
        for (lam, &wq) in rule.points.iter().zip(&rule.weights) {
            let Some((_, b)) = sol.eval_in_element(e, *lam) else {
                continue;
            };
            let x = geo.point(lam);
            let half = 0.5 * (b.x * b.x - b.y * b.y);
            let bxy = b.x * b.y;
            let tv = Vec2::new(half * gx + bxy * gy, bxy * gx - half * gy) * nu0;
            let wr = if axisym { wq * x.x } else { wq };
            ev += tv * wr;
            et += wr * (x - about).perp(&tv);
        }
        f -= ev * geo.area;
        tz -= et * geo.area;
        area += geo.area;
    }
    let (force, torque) = match sol.formulation() {
        Formulation::Planar { depth } => (f * depth, tz * depth),
        Formulation::Axisymmetric => (Vec2::new(0.0, 2.0 * PI * f.y), 0.0),
    };
    Ok(ForceTorque {
        force,
        torque,
        shell_elements: w.shell_elements.len(),
        shell_area: area,
    })
}
