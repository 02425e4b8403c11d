//! A solved 3-D scalar-potential problem: field evaluation, magnetization, moments and the
//! torque of a uniform applied field on the magnetization.

use super::assembly::Discretization;
use super::law::Law;
use super::space::FeSpace;
use super::tet::eval_tet_basis;
use crate::fem::error::FemError;
use crate::fem::newton::{NewtonReport, Timings};
use crate::math::{MU0, Vec3};
use std::sync::Arc;

/// The solution `ψ` with what is needed to evaluate `H`, `B` and `M`.
#[derive(Clone, Debug)]
pub struct Solution {
    space: Arc<FeSpace>,
    laws: Vec<Law>,
    elem_region: Vec<u32>,
    region_names: Vec<String>,
    /// Full DOF vector of the total scalar potential ψ (A).
    pub psi: Vec<f64>,
    /// Applied uniform field `B_a` (T) of this solve.
    pub applied_b: Vec3,
    /// Newton record.
    pub newton: NewtonReport,
    /// Accumulated solver timings (s) at the end of this solve.
    pub timings: Timings,
}

impl Solution {
    pub(crate) fn new(
        disc: &Discretization,
        psi: Vec<f64>,
        newton: NewtonReport,
        timings: Timings,
    ) -> Solution {
        let h = disc.applied_h();
        Solution {
            space: disc.space().clone(),
            laws: disc.laws().to_vec(),
            elem_region: (0..disc.space().n_elements())
                .map(|e| disc.element_region(e) as u32)
                .collect(),
            region_names: disc.region_names().to_vec(),
            psi,
            applied_b: h * MU0,
            newton,
            timings,
        }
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

    /// Whether region `r` is plain air (μ0, no remanence).
    pub fn region_is_air(&self, r: usize) -> bool {
        self.laws[r].is_air()
    }

    /// `(H, B)` in element `e` at barycentric point `l` (A/m, T).
    pub fn h_b_at(&self, e: usize, l: &[f64; 4]) -> (Vec3, Vec3) {
        let nl = self.space.n_local();
        let g = self.space.geometry(e);
        let dofs = self.space.element_dofs(e);
        let mut phi = [0.0; 10];
        let mut grad = [Vec3::zeros(); 10];
        eval_tet_basis(nl, l, &g.grad_lambda, &mut phi, &mut grad);
        let mut h = Vec3::zeros();
        for a in 0..nl {
            h -= grad[a] * self.psi[dofs[a]];
        }
        let r = self.laws[self.elem_region[e] as usize].response(h);
        (h, r.b)
    }

    /// B at the centroid of every element (T).
    pub fn element_b(&self) -> Vec<Vec3> {
        (0..self.space.n_elements())
            .map(|e| self.h_b_at(e, &[0.25; 4]).1)
            .collect()
    }

    fn region_indices(&self, regions: &[&str]) -> Result<Vec<bool>, FemError> {
        let mut sel = vec![false; self.region_names.len()];
        for name in regions {
            let r = self
                .region_names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| FemError::UnknownRegion {
                    region: name.to_string(),
                    context: "3-D post-processing".into(),
                    known: self.region_names.join(", "),
                })?;
            sel[r] = true;
        }
        Ok(sel)
    }

    /// `∫ f(x, H, B) dV` over the elements of the selected regions, with a degree-5 rule.
    fn integrate<const N: usize>(
        &self,
        regions: &[&str],
        f: impl Fn(Vec3, Vec3, Vec3) -> [f64; N],
    ) -> Result<[f64; N], FemError> {
        let sel = self.region_indices(regions)?;
        let rule = super::quadrature::TetRule::of_degree(5);
        let mut acc = [0.0; N];
        for e in 0..self.space.n_elements() {
            if !sel[self.elem_region[e] as usize] {
                continue;
            }
            let g = self.space.geometry(e);
            for (l, &w) in rule.points.iter().zip(&rule.weights) {
                let (h, b) = self.h_b_at(e, l);
                let v = f(g.point(l), h, b);
                for k in 0..N {
                    acc[k] += w * g.volume * v[k];
                }
            }
        }
        Ok(acc)
    }

    /// Volume of the selected regions (m³).
    pub fn volume(&self, regions: &[&str]) -> Result<f64, FemError> {
        Ok(self.integrate(regions, |_, _, _| [1.0])?[0])
    }

    /// Mean B over the selected regions (T).
    pub fn mean_b(&self, regions: &[&str]) -> Result<Vec3, FemError> {
        let v = self.volume(regions)?;
        Ok(Vec3::from(self.integrate(regions, |_, _, b| b.into())?) / v)
    }

    /// Magnetic moment `m = ∫ M dV`, `M = B/μ0 − H`, of the selected regions (A·m²).
    pub fn moment(&self, regions: &[&str]) -> Result<Vec3, FemError> {
        Ok(self
            .integrate(regions, |_, h, b| (b / MU0 - h).into())?
            .into())
    }

    /// Torque of the applied uniform field on the magnetization of the selected regions,
    /// `∫ M × B_a dV` (N·m). Summed over all magnetized bodies it is the exact total torque
    /// (their mutual torques cancel); per body it omits the other bodies' field.
    pub fn applied_field_torque(&self, regions: &[&str]) -> Result<Vec3, FemError> {
        Ok(self.moment(regions)?.cross(&self.applied_b))
    }

    /// Relative L2 error of B over the selected regions against `exact(x)` (dimensionless,
    /// normalised by the L2 norm of the exact field there); points where `exact` returns
    /// `None` are left out (e.g. a layer next to a curved interface).
    pub fn b_error_l2(
        &self,
        regions: &[&str],
        exact: impl Fn(Vec3) -> Option<Vec3>,
    ) -> Result<f64, FemError> {
        let [num, den] = self.integrate(regions, |x, _, b| {
            let Some(be) = exact(x) else {
                return [0.0, 0.0];
            };
            let d = b - be;
            [d.dot(&d), be.dot(&be)]
        })?;
        Ok((num / den).sqrt())
    }
}
