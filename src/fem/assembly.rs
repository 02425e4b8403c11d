//! Discretization of a [`Problem`] on a mesh: DOF map, Dirichlet/free splitting, the fixed
//! sparsity pattern of the reduced (free-DOF) system with a precomputed element → value
//! scatter map, and the element kernels for the residual and the consistent Jacobian.
//!
//! Weak form (both formulations, `c(v)` = the "curl" of a test function, `w` = quadrature
//! weight × area, × r for axisymmetric):
//!
//! `R_a(u) = Σ_q w [ H(B)·c(φ_a) − J φ_a ]`,  `H(B) = ν(|B|) B − H_c m̂`,  `B = Σ_b u_b c(φ_b)`,
//!
//! with `c(φ) = (∂φ/∂y, −∂φ/∂x)` (planar `A_z`) or `c(φ) = (−∂φ/∂z, ∂φ/∂r + φ/r)`
//! (axisymmetric `A_φ`). `∫ H·c(v)` is the weak form of `curl H = J`; the magnet enters as the
//! source `∫ H_c m̂ · c(v)` (the equivalent magnetization current `curl(H_c m̂)` including its
//! surface part on the magnet boundary, without any explicit surface term). The Jacobian is
//! `K_ab = Σ_q w c(φ_a)ᵀ [ν I + (dH/dB − ν) b̂ b̂ᵀ] c(φ_b)`, exactly the derivative of `R`.
//!
//! Axisymmetric `A_φ`: the exact field has `A_φ = O(r)` at the axis with `B_z` finite; with
//! `A_φ = 0` imposed on the axis every basis function of a free DOF vanishes at the axis, so
//! `φ/r` is bounded and all quadrature points (strictly interior) are safe; P1/P2 can represent
//! `A_φ = B_0 r/2` exactly near the axis, so `B_r = 0`, `B_z = B_0` are reproduced at r = 0.
//! (The alternative `u = r A_φ` with weight `1/r` has an unbounded element energy for P1/P2
//! elements with an edge on the axis.)

use super::bh::BhCurve;
use super::error::FemError;
use super::pattern::{assemble_elements, element_pattern};
use super::problem::{BoundaryCondition, Formulation, Magnet, Material, PointFn, Problem};
use super::quadrature::TriangleRule;
use super::space::{FeSpace, Order, eval_basis};
use super::sparse::CscPattern;
use crate::math::{MU0, Vec2};
use crate::mesh::Mesh2d;
use std::sync::Arc;

/// Compiled per-region data.
#[derive(Clone, Debug)]
pub(crate) struct RegionData {
    pub nu: f64,
    pub curve: Option<Arc<BhCurve>>,
    pub j: f64,
    pub magnet: Option<Magnet>,
    pub nu_scale: Option<PointFn>,
}

/// Compiled circuit: name, current, (region index, turns / area) pairs.
#[derive(Clone, Debug)]
pub(crate) struct CircuitData {
    pub name: String,
    pub current: f64,
    pub parts: Vec<(usize, f64)>,
}

/// A problem discretized on a mesh (see the module docs).
#[derive(Debug)]
pub struct Discretization {
    pub(crate) space: Arc<FeSpace>,
    pub(crate) formulation: Formulation,
    pub(crate) elem_region: Vec<u32>,
    pub(crate) region_names: Vec<String>,
    pub(crate) regions: Vec<RegionData>,
    pub(crate) region_area: Vec<f64>,
    pub(crate) base_j: Vec<f64>,
    pub(crate) circuits: Vec<CircuitData>,
    /// Dirichlet value of each DOF (`None`: free).
    pub(crate) fixed: Vec<Option<f64>>,
    /// Free index of each DOF (`usize::MAX`: fixed).
    pub(crate) free_index: Vec<usize>,
    pub(crate) n_free: usize,
    pub(crate) pattern: Option<CscPattern>,
    /// Per element, per upper local pair: position in the value array (`u32::MAX`: skipped).
    scatter: Vec<u32>,
    pub(crate) rule: TriangleRule,
    pub(crate) nonlinear: bool,
}

impl Discretization {
    /// Validate `problem` against `mesh` and build the DOF map, Dirichlet data, sparsity
    /// pattern and scatter map.
    pub fn new(mesh: &Mesh2d, problem: &Problem) -> Result<Discretization, FemError> {
        let ne = mesh.triangles.len();
        if mesh.triangle_region.len() != ne {
            return Err(FemError::InvalidMesh(format!(
                "{} triangles but {} region indices",
                ne,
                mesh.triangle_region.len()
            )));
        }
        if ne == 0 {
            return Err(FemError::InvalidMesh("no triangles".into()));
        }
        let nreg = mesh.region_names.len();
        if let Some((e, &r)) = mesh
            .triangle_region
            .iter()
            .enumerate()
            .find(|&(_, &r)| r as usize >= nreg)
        {
            return Err(FemError::BadElement {
                element: e,
                reason: format!("region index {r} out of range ({nreg} region names)"),
            });
        }
        if let Formulation::Planar { depth } = problem.formulation
            && !(depth.is_finite() && depth > 0.0)
        {
            return Err(FemError::InvalidOption(format!(
                "planar depth must be finite and > 0, got {depth}"
            )));
        }
        let axisym = problem.formulation == Formulation::Axisymmetric;
        if axisym && let Some((i, p)) = mesh.nodes.iter().enumerate().find(|(_, p)| p.x < 0.0) {
            return Err(FemError::NegativeRadius { node: i, r: p.x });
        }
        let known_regions = mesh.region_names.join(", ");
        for name in problem.regions.keys() {
            if !mesh.region_names.contains(name) {
                return Err(FemError::UnknownRegion {
                    region: name.clone(),
                    context: "region specification".into(),
                    known: known_regions.clone(),
                });
            }
        }
        let space = FeSpace::new(mesh, problem.order, &problem.node_links)?;

        // Regions.
        let mut regions = Vec::with_capacity(nreg);
        let mut base_j = Vec::with_capacity(nreg);
        let mut region_area = vec![0.0; nreg];
        for (e, &r) in mesh.triangle_region.iter().enumerate() {
            region_area[r as usize] += space.geometry(e).area;
        }
        let mut nonlinear = false;
        for name in &mesh.region_names {
            let spec = problem
                .regions
                .get(name)
                .ok_or_else(|| FemError::MissingRegion {
                    region: name.clone(),
                })?;
            let bad = |reason: String| FemError::InvalidRegion {
                region: name.clone(),
                reason,
            };
            let (nu, curve) = match &spec.material {
                Material::Linear { mu_r } => {
                    if !(mu_r.is_finite() && *mu_r > 0.0) {
                        return Err(bad(format!(
                            "relative permeability must be > 0, got {mu_r}"
                        )));
                    }
                    (1.0 / (MU0 * mu_r), None)
                }
                Material::Nonlinear(c) => {
                    nonlinear = true;
                    (1.0 / (MU0 * c.mu_r_initial()), Some(c.clone()))
                }
            };
            if !spec.current_density.is_finite() {
                return Err(bad(format!(
                    "current density {} is not finite",
                    spec.current_density
                )));
            }
            if let Some(m) = &spec.magnet
                && !m.hc.is_finite()
            {
                return Err(bad(format!("magnet coercivity {} is not finite", m.hc)));
            }
            base_j.push(spec.current_density);
            regions.push(RegionData {
                nu,
                curve,
                j: spec.current_density,
                magnet: spec.magnet.clone(),
                nu_scale: spec.nu_scale.clone(),
            });
        }
        // Circuits.
        let mut circuits = Vec::with_capacity(problem.circuits.len());
        for c in &problem.circuits {
            if !c.current.is_finite() {
                return Err(FemError::InvalidCircuit {
                    circuit: c.name.clone(),
                    reason: format!("current {} is not finite", c.current),
                });
            }
            let mut parts = Vec::new();
            for cr in &c.regions {
                let ri = mesh
                    .region_names
                    .iter()
                    .position(|n| *n == cr.region)
                    .ok_or_else(|| FemError::UnknownRegion {
                        region: cr.region.clone(),
                        context: format!("circuit '{}'", c.name),
                        known: known_regions.clone(),
                    })?;
                if region_area[ri].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
                    || !cr.turns.is_finite()
                {
                    return Err(FemError::InvalidCircuit {
                        circuit: c.name.clone(),
                        reason: format!(
                            "region '{}' has area {} m² and {} turns",
                            cr.region, region_area[ri], cr.turns
                        ),
                    });
                }
                parts.push((ri, cr.turns / region_area[ri]));
            }
            circuits.push(CircuitData {
                name: c.name.clone(),
                current: c.current,
                parts,
            });
        }

        // Dirichlet data.
        let nd = space.n_dofs();
        let mut fixed: Vec<Option<f64>> = vec![None; nd];
        let known_b = mesh.boundary_names.join(", ");
        for name in problem.boundaries.keys() {
            if !mesh.boundary_names.contains(name) {
                return Err(FemError::UnknownBoundary {
                    boundary: name.clone(),
                    known: known_b.clone(),
                });
            }
        }
        for (k, be) in mesh.boundary_edges.iter().enumerate() {
            let tag = be.tag as usize;
            let name = mesh
                .boundary_names
                .get(tag)
                .ok_or_else(|| FemError::BadBoundaryEdge {
                    edge: k,
                    reason: format!(
                        "tag {tag} has no name ({} boundary names)",
                        mesh.boundary_names.len()
                    ),
                })?;
            let dofs = space.edge_dofs(be.nodes[0], be.nodes[1]).ok_or_else(|| {
                FemError::BadBoundaryEdge {
                    edge: k,
                    reason: format!(
                        "nodes {:?} (boundary '{name}') are not an edge of the mesh",
                        be.nodes
                    ),
                }
            })?;
            match problem.boundaries.get(name) {
                Some(BoundaryCondition::Dirichlet(v)) => {
                    if !v.is_finite() {
                        return Err(FemError::InvalidOption(format!(
                            "boundary '{name}': Dirichlet value {v} is not finite"
                        )));
                    }
                    for d in dofs {
                        fixed[d] = Some(*v);
                    }
                }
                Some(BoundaryCondition::DirichletFn(f)) => {
                    for d in dofs {
                        let v = f.eval(space.dof_coords()[d]);
                        if !v.is_finite() {
                            return Err(FemError::NonFinite(format!(
                                "Dirichlet data of boundary '{name}' at {:?}",
                                space.dof_coords()[d]
                            )));
                        }
                        fixed[d] = Some(v);
                    }
                }
                Some(BoundaryCondition::Neumann) | None => {}
            }
        }
        for &(node, v) in &problem.fixed_nodes {
            let d = space.node_dof(node).ok_or_else(|| {
                FemError::InvalidMesh(format!("fixed node {node} is not a vertex of any triangle"))
            })?;
            if !v.is_finite() {
                return Err(FemError::InvalidOption(format!(
                    "fixed node {node}: value {v} is not finite"
                )));
            }
            fixed[d] = Some(v);
        }
        if axisym {
            // A_φ = 0 on the axis (DOFs at r = 0, relative to the mesh extent).
            let rmax = mesh.nodes.iter().fold(0.0f64, |m, p| m.max(p.x));
            let tol = 1e-12 * rmax.max(f64::MIN_POSITIVE);
            for (d, p) in space.dof_coords().iter().enumerate() {
                if p.x <= tol {
                    fixed[d] = Some(0.0);
                }
            }
        }
        // Every connected part of the mesh must reach a fixed DOF, or A is determined only
        // up to a constant there (singular matrix).
        {
            let mut parent: Vec<usize> = (0..nd).collect();
            fn root(p: &mut [usize], mut i: usize) -> usize {
                while p[i] != i {
                    p[i] = p[p[i]];
                    i = p[i];
                }
                i
            }
            for e in 0..ne {
                let d = space.element_dofs(e);
                let r0 = root(&mut parent, d[0]);
                for &x in &d[1..] {
                    let r = root(&mut parent, x);
                    if r != r0 {
                        parent[r] = r0;
                    }
                }
            }
            let mut anchored = vec![false; nd];
            for (d, fx) in fixed.iter().enumerate() {
                if fx.is_some() {
                    let r = root(&mut parent, d);
                    anchored[r] = true;
                }
            }
            for e in 0..ne {
                let r = root(&mut parent, space.element_dofs(e)[0]);
                if !anchored[r] {
                    return Err(FemError::FloatingPotential {
                        region: mesh.region_names[mesh.triangle_region[e] as usize].clone(),
                        element: e,
                    });
                }
            }
        }
        let mut free_index = vec![usize::MAX; nd];
        let mut n_free = 0;
        for d in 0..nd {
            if fixed[d].is_none() {
                free_index[d] = n_free;
                n_free += 1;
            }
        }
        // Planar P1: B is constant per element, so the centroid rule is exact for the
        // Jacobian, the residual, J·φ and uniform magnets (and 2nd-order for varying
        // magnetization patterns). Planar P2: B is linear — 3 points are exact for linear
        // materials, 6 points (degree 4) for the nonlinear ν(|B|). Axisymmetric: the
        // integrands carry r and φ/r; degree 5 / 8 rules.
        let rule = TriangleRule::of_degree(match (axisym, problem.order, nonlinear) {
            (false, Order::P1, _) => 1,
            (false, Order::P2, false) => 2,
            (false, Order::P2, true) => 4,
            (true, Order::P1, _) => 5,
            (true, Order::P2, _) => 8,
        });
        let mut disc = Discretization {
            space: Arc::new(space),
            formulation: problem.formulation,
            elem_region: mesh.triangle_region.clone(),
            region_names: mesh.region_names.clone(),
            regions,
            region_area,
            base_j,
            circuits,
            fixed,
            free_index,
            n_free,
            pattern: None,
            scatter: Vec::new(),
            rule,
            nonlinear,
        };
        disc.update_current_densities();
        disc.build_pattern()?;
        Ok(disc)
    }

    fn update_current_densities(&mut self) {
        for (r, rd) in self.regions.iter_mut().enumerate() {
            rd.j = self.base_j[r];
        }
        for c in &self.circuits {
            for &(ri, t_over_a) in &c.parts {
                self.regions[ri].j += c.current * t_over_a;
            }
        }
    }

    /// Set the current (A) of circuit `name` (the matrix pattern and, for linear problems,
    /// the matrix itself are unchanged; only the right-hand side changes).
    pub fn set_circuit_current(&mut self, name: &str, current: f64) -> Result<(), FemError> {
        if !current.is_finite() {
            return Err(FemError::InvalidCircuit {
                circuit: name.into(),
                reason: format!("current {current} is not finite"),
            });
        }
        let c = self
            .circuits
            .iter_mut()
            .find(|c| c.name == name)
            .ok_or_else(|| FemError::UnknownCircuit(name.into()))?;
        c.current = current;
        self.update_current_densities();
        Ok(())
    }

    fn build_pattern(&mut self) -> Result<(), FemError> {
        let space = &*self.space;
        let nl = space.order().n_local();
        let ne = space.n_elements();
        let nf = self.n_free;
        if nf == 0 {
            return Ok(());
        }
        let (pattern, scatter) =
            element_pattern(nf, ne, nl, &self.free_index, |e| space.element_dofs(e))?;
        self.pattern = Some(pattern);
        self.scatter = scatter;
        Ok(())
    }

    /// DOF index of each free unknown (free index → DOF).
    pub fn free_dofs(&self) -> Vec<usize> {
        (0..self.free_index.len())
            .filter(|&d| self.free_index[d] != usize::MAX)
            .collect()
    }

    /// Dirichlet value of DOF `d` (`None` if it is free).
    pub fn dirichlet_value(&self, d: usize) -> Option<f64> {
        self.fixed.get(d).copied().flatten()
    }

    /// Full DOF vector with the Dirichlet values set and the free DOFs taken from `free`.
    pub fn expand(&self, free: &[f64]) -> Vec<f64> {
        self.fixed
            .iter()
            .zip(&self.free_index)
            .map(|(fx, &fi)| fx.unwrap_or_else(|| if fi < free.len() { free[fi] } else { 0.0 }))
            .collect()
    }

    /// Residual `R(u)` on the free DOFs and, when `values` is given, the Jacobian values on
    /// the pattern. `u` is the full DOF vector. Errors on non-finite material response.
    pub fn evaluate(
        &self,
        u: &[f64],
        residual: &mut [f64],
        values: Option<&mut [f64]>,
    ) -> Result<(), FemError> {
        let space = &*self.space;
        assemble_elements(
            space.n_elements(),
            space.order().n_local(),
            (&self.free_index, &self.scatter),
            |e| space.element_dofs(e),
            |e, want_k, ke, re| self.element(e, u, want_k, ke, re),
            residual,
            values,
        )
        .map_err(|e| {
            FemError::NonFinite(format!(
                "material response in element {e} (region '{}')",
                self.region_names[self.elem_region[e] as usize]
            ))
        })?;
        Ok(())
    }

    /// Element residual `re` (and upper-triangle Jacobian `ke` when `want_k`); false if a
    /// non-finite value appeared.
    fn element(&self, e: usize, u: &[f64], want_k: bool, ke: &mut [f64], re: &mut [f64]) -> bool {
        let nl = self.space.order().n_local();
        let g = self.space.geometry(e);
        let dofs = self.space.element_dofs(e);
        let rd = &self.regions[self.elem_region[e] as usize];
        let axisym = self.formulation == Formulation::Axisymmetric;
        let mut ul = [0.0; 6];
        for a in 0..nl {
            ul[a] = u[dofs[a]];
        }
        ke.iter_mut().for_each(|x| *x = 0.0);
        re[..nl].iter_mut().for_each(|x| *x = 0.0);
        let mut phi = [0.0; 6];
        let mut grad = [Vec2::zeros(); 6];
        let mut c = [Vec2::zeros(); 6];
        for (lam, &wq) in self.rule.points.iter().zip(&self.rule.weights) {
            eval_basis(self.space.order(), lam, &g.grad_lambda, &mut phi, &mut grad);
            let x = g.point(lam);
            let mut w = g.area * wq;
            if axisym {
                let r = x.x;
                w *= r;
                let ir = 1.0 / r;
                for a in 0..nl {
                    c[a] = Vec2::new(-grad[a].y, grad[a].x + phi[a] * ir);
                }
            } else {
                for a in 0..nl {
                    c[a] = Vec2::new(grad[a].y, -grad[a].x);
                }
            }
            let mut b = Vec2::zeros();
            for a in 0..nl {
                b += c[a] * ul[a];
            }
            let scale = rd.nu_scale.as_ref().map_or(1.0, |f| f.eval(x));
            let b2 = b.norm_squared();
            let (nu, t) = match &rd.curve {
                None => (rd.nu * scale, 0.0),
                Some(curve) => {
                    let (nu, dh) = curve.nu_and_dh(b2.sqrt());
                    let t = if b2 > 0.0 { (dh - nu) / b2 } else { 0.0 };
                    (nu * scale, t * scale)
                }
            };
            let mut h = b * nu;
            if let Some(m) = &rd.magnet {
                h -= m.direction.at(x) * m.hc;
            }
            for a in 0..nl {
                re[a] += w * (h.dot(&c[a]) - rd.j * phi[a]);
            }
            if want_k {
                let mut m = 0;
                if t == 0.0 {
                    for a in 0..nl {
                        for b in a..nl {
                            ke[m] += w * nu * c[a].dot(&c[b]);
                            m += 1;
                        }
                    }
                } else {
                    let mut bc = [0.0; 6];
                    for a in 0..nl {
                        bc[a] = b.dot(&c[a]);
                    }
                    for a in 0..nl {
                        for b in a..nl {
                            ke[m] += w * (nu * c[a].dot(&c[b]) + t * bc[a] * bc[b]);
                            m += 1;
                        }
                    }
                }
            }
        }
        re[..nl].iter().all(|v| v.is_finite())
    }

    /// The FE space.
    pub fn space(&self) -> &Arc<FeSpace> {
        &self.space
    }
    /// Number of free (unknown) DOFs.
    pub fn n_free(&self) -> usize {
        self.n_free
    }
    /// Sparsity pattern of the reduced system (`None` if every DOF is fixed).
    pub fn pattern(&self) -> Option<&CscPattern> {
        self.pattern.as_ref()
    }
    /// Whether any region is nonlinear.
    pub fn is_nonlinear(&self) -> bool {
        self.nonlinear
    }
    /// Formulation.
    pub fn formulation(&self) -> Formulation {
        self.formulation
    }
    /// Region names (index = region id of the mesh).
    pub fn region_names(&self) -> &[String] {
        &self.region_names
    }
    /// Region of element `e`.
    pub fn element_region(&self, e: usize) -> usize {
        self.elem_region[e] as usize
    }
    /// Cross-section area of each region (m²).
    pub fn region_areas(&self) -> &[f64] {
        &self.region_area
    }
    /// Current density of each region (A/m², imposed + circuits).
    pub fn region_current_density(&self, r: usize) -> f64 {
        self.regions[r].j
    }
}
