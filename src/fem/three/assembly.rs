//! Discretization of a [`Problem`] on a [`Mesh3d`]: DOF map, far-field boundary terms,
//! sparsity pattern, and the element kernels of the residual and the consistent Jacobian.
//!
//! # Weak form
//! With `H = −∇ψ` and `B = B(H)` (including magnets' remanence), `∇·B = 0` reads
//! `R_a(ψ) = −∫ B(−∇ψ)·∇φ_a dV + ∮_Γ φ_a μ0 [κ ψ + κ H_a·x + H_a·n] dS = 0`, where the
//! boundary term is the dipole (Robin) condition on the reduced potential `φ = ψ + H_a·x`,
//! `∂φ/∂n = −κ φ` with `κ = 2 (x−c)·n/|x−c|²` (see [`FarField::Dipole`]). `R` is the gradient
//! of the convex co-energy functional `Π(ψ) = ∫ [w′(H) + B_r·H] dV + ∮ ½ μ0 κ ψ² + …`, so the
//! Jacobian `K_ab = ∫ ∇φ_a·(∂B/∂H)·∇φ_b dV + ∮ μ0 κ φ_a φ_b dS` is symmetric positive
//! definite. A uniform field with no bodies is reproduced exactly (ψ = −H_a·x is linear).

use super::law::Law;
use super::problem::{FarField, Problem};
use super::quadrature::TetRule;
use super::space::FeSpace;
use super::tet::TET_EDGES;
use crate::fem::amg::{AmgOptions, p1_in_p2_prolongation};
use crate::fem::csr::CsrMatrix;
use crate::fem::error::FemError;
use crate::fem::newton::NewtonSystem;
use crate::fem::pattern::{assemble_elements, element_pattern};
use crate::fem::quadrature::TriangleRule;
use crate::fem::space::{Order, eval_basis};
use crate::fem::sparse::CscPattern;
use crate::math::{MU0, Vec2, Vec3};
use crate::mesh::Mesh3d;
use std::collections::HashMap;
use std::sync::Arc;

/// A constant (field-independent) entry of the boundary matrix on the free DOFs.
#[derive(Clone, Copy, Debug)]
struct BoundaryEntry {
    /// Free indices (row ≤ column) and DOFs of the pair.
    fa: usize,
    fb: usize,
    da: usize,
    db: usize,
    /// Position in the pattern's values.
    pos: usize,
    val: f64,
}

/// A problem discretized on a tetrahedral mesh (see the module docs).
#[derive(Debug)]
pub struct Discretization {
    space: Arc<FeSpace>,
    rule: TetRule,
    elem_region: Vec<u32>,
    region_names: Vec<String>,
    laws: Vec<Law>,
    free_index: Vec<usize>,
    /// Boundary DOFs with Dirichlet data (DOF index), for [`FarField::Dirichlet`].
    dirichlet: Vec<usize>,
    n_free: usize,
    pattern: Option<CscPattern>,
    scatter: Vec<u32>,
    boundary: Vec<BoundaryEntry>,
    /// `(free index, g)`: load `H_a·g` of the far-field condition.
    boundary_load: Vec<(usize, Vec3)>,
    h_applied: Vec3,
    nonlinear: bool,
}

impl Discretization {
    /// Validate `problem` against `mesh` and discretize it.
    pub fn new(mesh: &Mesh3d, problem: &Problem) -> Result<Discretization, FemError> {
        if mesh.tet_region.len() != mesh.tets.len() {
            return Err(FemError::InvalidMesh(format!(
                "{} tetrahedra but {} region indices",
                mesh.tets.len(),
                mesh.tet_region.len()
            )));
        }
        let known = mesh.region_names.join(", ");
        for name in problem.regions.keys() {
            if !mesh.region_names.contains(name) {
                return Err(FemError::UnknownRegion {
                    region: name.clone(),
                    context: "3-D problem".into(),
                    known: known.clone(),
                });
            }
        }
        let mut laws = Vec::with_capacity(mesh.region_names.len());
        for name in &mesh.region_names {
            let m = problem
                .regions
                .get(name)
                .ok_or_else(|| FemError::MissingRegion {
                    region: name.clone(),
                })?;
            check_material(name, m)?;
            laws.push(Law::of(m));
        }
        for (e, &r) in mesh.tet_region.iter().enumerate() {
            if r as usize >= laws.len() {
                return Err(FemError::InvalidMesh(format!(
                    "tetrahedron {e} has region index {r} ≥ {}",
                    laws.len()
                )));
            }
        }
        if !problem.applied_b.iter().all(|c| c.is_finite()) {
            return Err(FemError::InvalidOption(format!(
                "applied field {:?} T is not finite",
                problem.applied_b.as_slice()
            )));
        }
        let tag = mesh
            .boundary_index(&problem.outer_boundary)
            .ok_or_else(|| FemError::UnknownBoundary {
                boundary: problem.outer_boundary.clone(),
                known: mesh.boundary_names.join(", "),
            })? as u32;
        let space = Arc::new(FeSpace::new(mesh, problem.order)?);
        let faces = outer_faces(mesh, tag)?;
        let nd = space.n_dofs();
        let mut free_index = vec![0usize; nd];
        let mut dirichlet = Vec::new();
        if problem.far_field == FarField::Dirichlet {
            let mut fixed = vec![false; nd];
            for f in &faces {
                let dofs = space.face_dofs(f.nodes).ok_or_else(|| {
                    FemError::InvalidMesh("outer boundary face not on a tetrahedron".into())
                })?;
                for d in dofs {
                    fixed[d] = true;
                }
            }
            let mut k = 0;
            for d in 0..nd {
                if fixed[d] {
                    free_index[d] = usize::MAX;
                    dirichlet.push(d);
                } else {
                    free_index[d] = k;
                    k += 1;
                }
            }
        } else {
            for (d, f) in free_index.iter_mut().enumerate() {
                *f = d;
            }
        }
        let n_free = free_index.iter().filter(|&&f| f != usize::MAX).count();
        let nl = space.n_local();
        let (pattern, scatter) = if n_free > 0 {
            let (p, s) = element_pattern(n_free, space.n_elements(), nl, &free_index, |e| {
                space.element_dofs(e)
            })?;
            (Some(p), s)
        } else {
            (None, Vec::new())
        };
        let nonlinear = laws.iter().any(|l| l.is_nonlinear());
        let mut disc = Discretization {
            rule: TetRule::of_degree(2 * (problem.order.degree() - 1)),
            elem_region: mesh.tet_region.clone(),
            region_names: mesh.region_names.clone(),
            laws,
            free_index,
            dirichlet,
            n_free,
            pattern,
            scatter,
            boundary: Vec::new(),
            boundary_load: Vec::new(),
            h_applied: problem.applied_b / MU0,
            nonlinear,
            space,
        };
        if problem.far_field == FarField::Dipole {
            disc.build_dipole_condition(&faces, problem.center)?;
        }
        Ok(disc)
    }

    /// Robin matrix entries and load vectors of the dipole far-field condition.
    fn build_dipole_condition(&mut self, faces: &[OuterFace], c: Vec3) -> Result<(), FemError> {
        let order = self.space.order();
        let nl = if order == Order::P1 { 3 } else { 6 };
        let rule = TriangleRule::of_degree(5);
        let mut entries: HashMap<(usize, usize), f64> = HashMap::new();
        let mut load: HashMap<usize, Vec3> = HashMap::new();
        let mut phi = [0.0; 6];
        let mut grad = [Vec2::zeros(); 6];
        let gl0 = [Vec2::zeros(); 3];
        for f in faces {
            let dofs = self.space.face_dofs(f.nodes).ok_or_else(|| {
                FemError::InvalidMesh("outer boundary face not on a tetrahedron".into())
            })?;
            for (l, &w) in rule.points.iter().zip(&rule.weights) {
                eval_basis(order, l, &gl0, &mut phi, &mut grad);
                let mut x = Vec3::zeros();
                for (&lk, v) in l.iter().zip(&f.vertices) {
                    x += v * lk;
                }
                let d = x - c;
                let r2 = d.dot(&d);
                if r2 == 0.0 {
                    return Err(FemError::InvalidMesh(
                        "the far-field centre lies on the outer boundary".into(),
                    ));
                }
                let n = f.normal;
                let kappa = 2.0 * d.dot(&n) / r2;
                let wq = w * f.area * MU0;
                for a in 0..nl {
                    let fa = self.free_index[dofs[a]];
                    if fa == usize::MAX {
                        continue;
                    }
                    *load.entry(fa).or_insert_with(Vec3::zeros) += (x * kappa + n) * (wq * phi[a]);
                    for b in 0..nl {
                        let fb = self.free_index[dofs[b]];
                        if fb == usize::MAX || fb < fa {
                            continue;
                        }
                        *entries.entry((fa, fb)).or_insert(0.0) += wq * kappa * phi[a] * phi[b];
                    }
                }
            }
        }
        let pattern = self.pattern.as_ref().ok_or(FemError::NoFreeDofs)?;
        let mut free_dof = vec![0usize; self.n_free];
        for (d, &f) in self.free_index.iter().enumerate() {
            if f != usize::MAX {
                free_dof[f] = d;
            }
        }
        let mut list: Vec<BoundaryEntry> = Vec::with_capacity(entries.len());
        for ((fa, fb), val) in entries {
            let pos = pattern.position(fa, fb).ok_or_else(|| {
                FemError::InvalidMesh("outer boundary face DOFs not coupled by an element".into())
            })?;
            list.push(BoundaryEntry {
                fa,
                fb,
                da: free_dof[fa],
                db: free_dof[fb],
                pos,
                val,
            });
        }
        list.sort_by_key(|e| (e.fb, e.fa));
        let mut load: Vec<(usize, Vec3)> = load.into_iter().collect();
        load.sort_by_key(|e| e.0);
        self.boundary = list;
        self.boundary_load = load;
        Ok(())
    }

    /// Set the uniform applied field `B_a` (T). Only the load changes: a linear problem keeps
    /// its factorization.
    pub fn set_applied_field(&mut self, b: Vec3) -> Result<(), FemError> {
        if !b.iter().all(|c| c.is_finite()) {
            return Err(FemError::InvalidOption(format!(
                "applied field {:?} T is not finite",
                b.as_slice()
            )));
        }
        self.h_applied = b / MU0;
        Ok(())
    }

    /// `(DOF, free index)` of every free DOF.
    pub fn free_dofs(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.free_index
            .iter()
            .enumerate()
            .filter(|(_, f)| **f != usize::MAX)
            .map(|(d, &f)| (d, f))
    }

    /// Applied field `H_a` (A/m).
    pub fn applied_h(&self) -> Vec3 {
        self.h_applied
    }

    /// The FE space.
    pub fn space(&self) -> &Arc<FeSpace> {
        &self.space
    }

    /// Region names (mesh order).
    pub fn region_names(&self) -> &[String] {
        &self.region_names
    }

    /// Region index of element `e`.
    pub fn element_region(&self, e: usize) -> usize {
        self.elem_region[e] as usize
    }

    pub(crate) fn laws(&self) -> &[Law] {
        &self.laws
    }

    fn element(&self, e: usize, u: &[f64], want_k: bool, ke: &mut [f64], re: &mut [f64]) -> bool {
        let nl = self.space.n_local();
        let g = self.space.geometry(e);
        let dofs = self.space.element_dofs(e);
        let law = &self.laws[self.elem_region[e] as usize];
        let mut ul = [0.0; 10];
        for a in 0..nl {
            ul[a] = u[dofs[a]];
        }
        ke.iter_mut().for_each(|x| *x = 0.0);
        re[..nl].iter_mut().for_each(|x| *x = 0.0);
        let mut phi = [0.0; 10];
        let mut grad = [Vec3::zeros(); 10];
        for (l, &wq) in self.rule.points.iter().zip(&self.rule.weights) {
            super::tet::eval_tet_basis(nl, l, &g.grad_lambda, &mut phi, &mut grad);
            let w = g.volume * wq;
            let mut h = Vec3::zeros();
            for a in 0..nl {
                h -= grad[a] * ul[a];
            }
            let r = law.response(h);
            for a in 0..nl {
                re[a] -= w * r.b.dot(&grad[a]);
            }
            if want_k {
                let mut m = 0;
                if r.t == 0.0 {
                    for a in 0..nl {
                        for b in a..nl {
                            ke[m] += w * r.mu * grad[a].dot(&grad[b]);
                            m += 1;
                        }
                    }
                } else {
                    let mut hg = [0.0; 10];
                    for a in 0..nl {
                        hg[a] = r.hhat.dot(&grad[a]);
                    }
                    for a in 0..nl {
                        for b in a..nl {
                            ke[m] += w * (r.mu * grad[a].dot(&grad[b]) + r.t * hg[a] * hg[b]);
                            m += 1;
                        }
                    }
                }
            }
        }
        re[..nl].iter().all(|v| v.is_finite())
    }
}

fn check_material(name: &str, m: &super::problem::Material) -> Result<(), FemError> {
    use super::problem::Material as M;
    let bad = |reason: String| FemError::InvalidRegion {
        region: name.to_string(),
        reason,
    };
    match m {
        M::Air | M::Nonlinear(_) => Ok(()),
        M::Linear { mu_r } => {
            if mu_r.is_finite() && *mu_r > 0.0 {
                Ok(())
            } else {
                Err(bad(format!(
                    "relative permeability must be > 0 (got {mu_r})"
                )))
            }
        }
        M::Magnet { mu_r, br } => {
            if !(mu_r.is_finite() && *mu_r > 0.0) {
                Err(bad(format!(
                    "magnet recoil permeability must be > 0 (got {mu_r})"
                )))
            } else if !br.iter().all(|c| c.is_finite()) {
                Err(bad(format!(
                    "magnet remanence {:?} T is not finite",
                    br.as_slice()
                )))
            } else {
                Ok(())
            }
        }
    }
}

/// An outer boundary triangle with its outward unit normal.
#[derive(Clone, Copy, Debug)]
pub(crate) struct OuterFace {
    pub nodes: [usize; 3],
    pub vertices: [Vec3; 3],
    pub normal: Vec3,
    pub area: f64,
}

/// The faces tagged `tag`, oriented outwards using the tetrahedron each one bounds; errors if
/// a tagged face is not a face of exactly one tetrahedron (then it is not an outer boundary).
fn outer_faces(mesh: &Mesh3d, tag: u32) -> Result<Vec<OuterFace>, FemError> {
    let mut want: HashMap<[usize; 3], (usize, usize)> = HashMap::new();
    for (k, f) in mesh.boundary_faces.iter().enumerate() {
        if f.tag == tag {
            let mut s = f.nodes;
            s.sort_unstable();
            want.insert(s, (k, 0));
        }
    }
    if want.is_empty() {
        return Err(FemError::UnknownBoundary {
            boundary: mesh.boundary_names[tag as usize].clone(),
            known: "(the tag has no faces)".into(),
        });
    }
    let mut inner_vertex: HashMap<[usize; 3], usize> = HashMap::new();
    for t in &mesh.tets {
        for skip in 0..4 {
            let mut s = [0usize; 3];
            let mut k = 0;
            for (j, &n) in t.iter().enumerate() {
                if j != skip {
                    s[k] = n;
                    k += 1;
                }
            }
            s.sort_unstable();
            if let Some(entry) = want.get_mut(&s) {
                entry.1 += 1;
                inner_vertex.insert(s, t[skip]);
            }
        }
    }
    let mut out = Vec::with_capacity(want.len());
    for (s, (k, count)) in want {
        if count != 1 {
            return Err(FemError::BadBoundaryEdge {
                edge: k,
                reason: format!(
                    "outer boundary face {:?} belongs to {count} tetrahedra (must be 1)",
                    mesh.boundary_faces[k].nodes
                ),
            });
        }
        let v = s.map(|i| mesh.nodes[i]);
        let p = mesh.nodes[inner_vertex[&s]];
        let n = (v[1] - v[0]).cross(&(v[2] - v[0]));
        let len = n.norm();
        let sign = if n.dot(&(p - v[0])) > 0.0 { -1.0 } else { 1.0 };
        out.push(OuterFace {
            nodes: s,
            vertices: v,
            normal: n * sign / len,
            area: 0.5 * len,
        });
    }
    out.sort_by_key(|f| f.nodes);
    Ok(out)
}

/// Free DOFs above which [`crate::fem::LinearSolver::Auto`] picks multigrid in 3-D.
pub const ITERATIVE_ABOVE_3D: usize = 15_000;

impl NewtonSystem for Discretization {
    fn n_free(&self) -> usize {
        self.n_free
    }

    fn is_nonlinear(&self) -> bool {
        self.nonlinear
    }

    fn pattern(&self) -> Option<&CscPattern> {
        self.pattern.as_ref()
    }

    /// 3-D Cholesky factors fill in heavily (a factorization costs tens of triangular
    /// solves), so nonlinear Newton steps reuse a stale factor as a PCG preconditioner.
    fn prefers_stale_factor(&self) -> bool {
        true
    }

    /// Above this many unknowns a 3-D factor's fill-in costs more time and memory than
    /// multigrid-preconditioned CG (validation/performance.md#fem-solvers-multigrid-superposition-ordering).
    fn iterative_above(&self) -> usize {
        ITERATIVE_ABOVE_3D
    }

    /// Chebyshev degree 3 for P2: on the P2 motor 34 instead of 45 CG iterations and ≈ 30 %
    /// less time per solve; P1 keeps 2 (the same time or faster, validation/performance.md#fem-solvers-multigrid-superposition-ordering).
    fn multigrid_options(&self) -> AmgOptions {
        let degree = if self.space.order() == Order::P2 {
            3
        } else {
            2
        };
        AmgOptions {
            smoother_degree: degree,
            ..AmgOptions::default()
        }
    }

    fn coarse_prolongation(&self) -> Result<Option<CsrMatrix>, FemError> {
        let s = &*self.space;
        if s.order() != Order::P2 {
            return Ok(None);
        }
        let elements = (0..s.n_elements()).map(|e| s.element_dofs(e));
        p1_in_p2_prolongation(&self.free_index, elements, &TET_EDGES).map(Some)
    }

    fn expand(&self, free: &[f64]) -> Vec<f64> {
        let mut u: Vec<f64> = self
            .free_index
            .iter()
            .map(|&f| if f < free.len() { free[f] } else { 0.0 })
            .collect();
        let h = self.h_applied;
        let x = self.space.dof_coords();
        for &d in &self.dirichlet {
            u[d] = -h.dot(&x[d]);
        }
        u
    }

    fn evaluate(
        &self,
        u: &[f64],
        residual: &mut [f64],
        mut values: Option<&mut [f64]>,
    ) -> Result<(), FemError> {
        let space = &*self.space;
        assemble_elements(
            space.n_elements(),
            space.n_local(),
            (&self.free_index, &self.scatter),
            |e| space.element_dofs(e),
            |e, want_k, ke, re| self.element(e, u, want_k, ke, re),
            residual,
            values.as_deref_mut(),
        )
        .map_err(|e| {
            FemError::NonFinite(format!(
                "material response in element {e} (region '{}')",
                self.region_names[self.elem_region[e] as usize]
            ))
        })?;
        for be in &self.boundary {
            residual[be.fa] += be.val * u[be.db];
            if be.fa != be.fb {
                residual[be.fb] += be.val * u[be.da];
            }
            if let Some(v) = values.as_deref_mut() {
                v[be.pos] += be.val;
            }
        }
        let h = self.h_applied;
        for (f, g) in &self.boundary_load {
            residual[*f] += h.dot(g);
        }
        Ok(())
    }
}
