//! Model data of a 3-D magnetostatic problem in the total magnetic scalar potential ψ
//! (`H = −∇ψ`): per-region materials, a uniform applied field and the far-field boundary.

use crate::fem::bh::BhCurve;
use crate::fem::space::Order;
use crate::math::Vec3;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Constitutive law of a region, `B(H)`.
#[derive(Clone, Debug)]
pub enum Material {
    /// Vacuum/air: `B = μ0 H`.
    Air,
    /// Linear isotropic: `B = μ0 μr H` (μr > 0).
    Linear {
        /// Relative permeability.
        mu_r: f64,
    },
    /// Nonlinear isotropic soft iron: `|B| = B(|H|)` from a tabulated curve, `B ∥ H`.
    Nonlinear(Arc<BhCurve>),
    /// Permanent magnet: `B = μ0 μr H + B_r`, remanence vector `B_r` (T) in the mesh frame.
    Magnet {
        /// Recoil relative permeability.
        mu_r: f64,
        /// Remanence vector (T); `|B_r| = μ0 μr H_c`.
        br: Vec3,
    },
}

/// Outer-boundary treatment of the reduced potential `φ = ψ + H_a·x` (the field the bodies add
/// to the applied one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FarField {
    /// First-order asymptotic (Robin) condition `∂φ/∂n = −2 φ (x−c)·n / |x−c|²`: exact for the
    /// dipole part of the reduced potential on a sphere centred at `c`; the quadrupole part
    /// leaves an error of relative order `(size/R)`, the octupole `(size/R)²`.
    Dipole,
    /// `φ = 0` (ψ = −H_a·x) on the boundary: the reduced field is cut off (error of relative
    /// order `(size/R)³` in the interior for a dipole source). For comparisons.
    Dirichlet,
}

/// A 3-D scalar-potential problem: build it with the chained setters, then solve with
/// [`super::MagnetostaticSolver`].
#[derive(Clone, Debug)]
pub struct Problem {
    /// Element order.
    pub order: Order,
    /// Material of every mesh region (by name).
    pub regions: BTreeMap<String, Material>,
    /// Uniform applied flux density `B_a = μ0 H_a` (T), any direction.
    pub applied_b: Vec3,
    /// Name of the outer boundary surface of the mesh.
    pub outer_boundary: String,
    /// Its treatment.
    pub far_field: FarField,
    /// Expansion centre `c` of the far-field condition (m).
    pub center: Vec3,
}

impl Problem {
    /// An empty problem of `order` with the outer boundary tag `outer` (Robin/dipole
    /// condition about the origin, no applied field).
    pub fn new(order: Order, outer: &str) -> Problem {
        Problem {
            order,
            regions: BTreeMap::new(),
            applied_b: Vec3::zeros(),
            outer_boundary: outer.to_string(),
            far_field: FarField::Dipole,
            center: Vec3::zeros(),
        }
    }

    /// Set the material of region `name`.
    pub fn region(mut self, name: &str, m: Material) -> Problem {
        self.regions.insert(name.to_string(), m);
        self
    }

    /// Set the uniform applied field (T).
    pub fn applied_field(mut self, b: Vec3) -> Problem {
        self.applied_b = b;
        self
    }

    /// Set the far-field treatment.
    pub fn far_field(mut self, f: FarField) -> Problem {
        self.far_field = f;
        self
    }
}
