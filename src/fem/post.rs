//! Solutions and basic post-processing: potential and flux density in an element (at any
//! barycentric point or physical point inside it), per-element B, stored energy and
//! co-energy, flux linkage of a circuit, and a generic quadrature hook
//! ([`Solution::integrate`]) on which later tools (Maxwell-stress torque, multipole fits,
//! circle sampling with point location) can be built.
//!
//! Energy densities (per unit volume, J/m³): `w = ∫_0^B H_mat(b)·db − H_c m̂·B` and
//! co-energy `w' = B·H − w`, where `H_mat` is the material law without the magnet
//! (`ν B` for linear materials, the tabulated curve for iron) and `H = H_mat − H_c m̂`. For a
//! linear magnet `w' = μ (H + H_c m̂)²/2`. Totals: planar × depth, axisymmetric × 2π (with
//! the r weight).

use super::assembly::{CircuitData, Discretization, RegionData};
use super::error::FemError;
use super::problem::Formulation;
use super::quadrature::TriangleRule;
use super::solver::{NewtonReport, Timings};
use super::space::{FeSpace, eval_basis};
use crate::math::Vec2;
use std::f64::consts::PI;
use std::sync::Arc;

/// A converged solution with what post-processing needs (space, materials, circuits).
#[derive(Clone, Debug)]
pub struct Solution {
    space: Arc<FeSpace>,
    formulation: Formulation,
    elem_region: Vec<u32>,
    region_names: Vec<String>,
    regions: Vec<RegionData>,
    circuits: Vec<CircuitData>,
    a: Vec<f64>,
    rule_degree: u32,
    /// Newton–Raphson record.
    pub newton: NewtonReport,
    /// Timings of the solver up to this solution.
    pub timings: Timings,
}

/// Quadrature-point data passed to [`Solution::integrate`] closures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadPoint {
    /// Element index.
    pub element: usize,
    /// Region index.
    pub region: usize,
    /// Physical point (m).
    pub x: Vec2,
    /// Potential `A_z` or `A_φ` (Wb/m).
    pub a: f64,
    /// Flux density `(B_x, B_y)` or `(B_r, B_z)` (T).
    pub b: Vec2,
}

impl Solution {
    pub(crate) fn new(
        disc: &Discretization,
        a: Vec<f64>,
        newton: NewtonReport,
        timings: Timings,
    ) -> Solution {
        Solution {
            space: disc.space.clone(),
            formulation: disc.formulation,
            elem_region: disc.elem_region.clone(),
            region_names: disc.region_names.clone(),
            regions: disc.regions.clone(),
            circuits: disc.circuits.clone(),
            a,
            rule_degree: disc.rule.degree,
            newton,
            timings,
        }
    }

    /// The FE space.
    pub fn space(&self) -> &FeSpace {
        &self.space
    }
    /// DOF values of the potential (`A_z` or `A_φ`, Wb/m), indexed like
    /// [`FeSpace::dof_coords`].
    pub fn potential(&self) -> &[f64] {
        &self.a
    }
    /// Formulation.
    pub fn formulation(&self) -> Formulation {
        self.formulation
    }

    /// `(A, B)` in element `e` at barycentric coordinates `lam`. In axisymmetric problems a
    /// point on the axis (r = 0) gets the finite limit `B_z = 2 ∂A/∂r`.
    pub fn eval_in_element(&self, e: usize, lam: [f64; 3]) -> Option<(f64, Vec2)> {
        if e >= self.space.n_elements() {
            return None;
        }
        let g = self.space.geometry(e);
        let dofs = self.space.element_dofs(e);
        let mut phi = [0.0; 6];
        let mut grad = [Vec2::zeros(); 6];
        eval_basis(
            self.space.order(),
            &lam,
            &g.grad_lambda,
            &mut phi,
            &mut grad,
        );
        let (mut a, mut ga) = (0.0, Vec2::zeros());
        for (k, &d) in dofs.iter().enumerate() {
            a += self.a[d] * phi[k];
            ga += grad[k] * self.a[d];
        }
        let b = match self.formulation {
            Formulation::Planar { .. } => Vec2::new(ga.y, -ga.x),
            Formulation::Axisymmetric => {
                let r = g.point(&lam).x;
                // A/r → ∂A/∂r on the axis (A = 0 there).
                let a_over_r = if r > 1e-12 * (g.area.sqrt()) {
                    a / r
                } else {
                    ga.x
                };
                Vec2::new(-ga.y, ga.x + a_over_r)
            }
        };
        Some((a, b))
    }

    /// B (T) in element `e` at the physical point `p` (must lie in or on the element;
    /// barycentric coordinates are clamped to the element within 1e-9).
    pub fn b_in_element(&self, e: usize, p: Vec2) -> Option<Vec2> {
        if e >= self.space.n_elements() {
            return None;
        }
        let lam = self.space.geometry(e).barycentric(p);
        if lam.iter().any(|&l| l < -1e-9) {
            return None;
        }
        self.eval_in_element(e, lam).map(|(_, b)| b)
    }

    /// B (T) at each element's centroid (exact element value for P1).
    pub fn b_elements(&self) -> Vec<Vec2> {
        let c = [1.0 / 3.0; 3];
        (0..self.space.n_elements())
            .map(|e| self.eval_in_element(e, c).map_or(Vec2::zeros(), |v| v.1))
            .collect()
    }

    /// `Σ_e ∫_e f(q) dS` with a quadrature of degree ≥ `degree`, the area element including
    /// the `r` weight for axisymmetric problems (no 2π). Hook for error norms, energies
    /// and any field functional.
    pub fn integrate(&self, degree: u32, f: impl Fn(&QuadPoint) -> f64) -> f64 {
        let rule = TriangleRule::of_degree(degree);
        let axisym = self.formulation == Formulation::Axisymmetric;
        let mut total = 0.0;
        for e in 0..self.space.n_elements() {
            let g = self.space.geometry(e);
            let mut s = 0.0;
            for (lam, &w) in rule.points.iter().zip(&rule.weights) {
                let x = g.point(lam);
                if let Some((a, b)) = self.eval_in_element(e, *lam) {
                    let q = QuadPoint {
                        element: e,
                        region: self.elem_region[e] as usize,
                        x,
                        a,
                        b,
                    };
                    s += w * f(&q) * if axisym { x.x } else { 1.0 };
                }
            }
            total += s * g.area;
        }
        total
    }

    fn total_factor(&self) -> f64 {
        match self.formulation {
            Formulation::Planar { depth } => depth,
            Formulation::Axisymmetric => 2.0 * PI,
        }
    }

    fn densities(&self, q: &QuadPoint) -> (f64, f64) {
        let rd = &self.regions[q.region];
        let bm = q.b.norm();
        let scale = rd.nu_scale.as_ref().map_or(1.0, |f| f.eval(q.x));
        let (mut w, hmat) = match &rd.curve {
            None => (0.5 * rd.nu * scale * bm * bm, rd.nu * scale),
            Some(c) => (scale * c.energy_density(bm), scale * c.nu_and_dh(bm).0),
        };
        let mut h = q.b * hmat;
        if let Some(m) = &rd.magnet {
            let d = m.direction.at(q.x);
            w -= m.hc * d.dot(&q.b);
            h -= d * m.hc;
        }
        let bh = h.dot(&q.b);
        (w, bh - w)
    }

    /// Stored magnetic energy `∫ w dV` (J; planar: × depth, axisymmetric: × 2π), see the
    /// module docs for the density.
    pub fn energy(&self) -> f64 {
        self.total_factor() * self.integrate(self.rule_degree(), |q| self.densities(q).0)
    }

    /// Magnetic co-energy `∫ w' dV` (J; planar × depth, axisymmetric × 2π).
    pub fn coenergy(&self) -> f64 {
        self.total_factor() * self.integrate(self.rule_degree(), |q| self.densities(q).1)
    }

    /// Energy of the regions for which `keep(region_name)` is true (J).
    pub fn energy_in(&self, keep: impl Fn(&str) -> bool) -> f64 {
        let sel: Vec<bool> = self.region_names.iter().map(|n| keep(n)).collect();
        self.total_factor()
            * self.integrate(self.rule_degree(), |q| {
                if sel[q.region] {
                    self.densities(q).0
                } else {
                    0.0
                }
            })
    }

    /// The assembly's quadrature degree: energies are then exactly `½ uᵀK u` for linear
    /// problems, consistent with the solved system.
    fn rule_degree(&self) -> u32 {
        self.rule_degree
    }

    /// Flux linkage of circuit `name` (Wb): `Σ_k (N_k/S_k) ∫_{Ω_k} A dS × depth` (planar) or
    /// `Σ_k (N_k/S_k) ∫_{Ω_k} 2π r A_φ dS` (axisymmetric), with signed turns `N_k`.
    pub fn flux_linkage(&self, name: &str) -> Result<f64, FemError> {
        let c = self
            .circuits
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| FemError::UnknownCircuit(name.into()))?;
        let mut weight = vec![0.0; self.region_names.len()];
        for &(ri, t_over_a) in &c.parts {
            weight[ri] += t_over_a;
        }
        let deg = self.space.order().degree() + 1;
        Ok(self.total_factor() * self.integrate(deg, |q| weight[q.region] * q.a))
    }

    /// Circuit current (A) used for this solution.
    pub fn circuit_current(&self, name: &str) -> Result<f64, FemError> {
        self.circuits
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.current)
            .ok_or_else(|| FemError::UnknownCircuit(name.into()))
    }

    /// Region names (index = region id).
    pub fn region_names(&self) -> &[String] {
        &self.region_names
    }
    /// Region index of element `e`.
    pub fn element_region(&self, e: usize) -> usize {
        self.elem_region[e] as usize
    }
}
