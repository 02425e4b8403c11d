//! Problem description: formulation, element order, per-region materials and sources,
//! circuits, boundary conditions and node links. Plain data with builder helpers, so a TOML
//! model reader (or a test) fills it and hands it with a [`Mesh2d`](crate::mesh::Mesh2d) to
//! [`solve`](super::solve) or [`MagnetostaticSolver`](super::MagnetostaticSolver).
//!
//! # Conventions
//! * **Planar** (`x, y`): unknown `A_z`, `B = (∂A/∂y, −∂A/∂x)`; all integrals are per unit
//!   depth, the stated `depth` (m) multiplies energies and flux linkages reported "total".
//! * **Axisymmetric** (`r, z`, r ≥ 0): unknown `A_φ`, `B = (−∂A/∂z, ∂A/∂r + A/r)`; integrals
//!   carry the weight `r` and the reported energies / flux linkages include the `2π`.
//! * Current density `J` is along `+z` (planar) or `+φ` (axisymmetric), A/m².
//! * Magnets: `B = μ0 μr (H + H_c m̂)`, i.e. `H = ν B − H_c m̂` with `m̂` the unit
//!   magnetization direction; the remanence is `B_r = μ0 μr H_c`.

use super::bh::BhCurve;
use super::space::Order;
use crate::math::Vec2;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Scalar function of a point (m) — used for Dirichlet data and reluctivity scaling.
#[derive(Clone)]
pub struct PointFn(pub Arc<dyn Fn(Vec2) -> f64 + Send + Sync>);

impl PointFn {
    /// Wrap a closure.
    pub fn new(f: impl Fn(Vec2) -> f64 + Send + Sync + 'static) -> PointFn {
        PointFn(Arc::new(f))
    }
    /// Evaluate at `p`.
    #[inline]
    pub fn eval(&self, p: Vec2) -> f64 {
        (self.0)(p)
    }
}

impl std::fmt::Debug for PointFn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PointFn(..)")
    }
}

/// 2-D formulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Formulation {
    /// Planar `A_z(x, y)`, per unit depth; `depth` (m) scales the "total" quantities.
    Planar {
        /// Length in z (m) used for total energy and flux linkage.
        depth: f64,
    },
    /// Axisymmetric `A_φ(r, z)` with r-weighted integrals and `A_φ = 0` on the axis.
    Axisymmetric,
}

/// Magnetic material law of a region.
#[derive(Clone, Debug)]
pub enum Material {
    /// Linear, isotropic: `B = μ0 μr H` (air: `mu_r = 1`).
    Linear {
        /// Relative permeability (> 0).
        mu_r: f64,
    },
    /// Nonlinear soft iron with a tabulated curve.
    Nonlinear(Arc<BhCurve>),
}

/// Direction pattern of a permanent magnet's magnetization.
#[derive(Clone, Debug)]
pub enum MagnetDirection {
    /// Fixed direction at `angle` (rad) from the +x (planar) or +r (axisymmetric) axis
    /// towards +y / +z.
    Angle(f64),
    /// Radially outward from `center` (planar: a point in the plane; axisymmetric: use
    /// `Angle(0)` for +r instead). Use a negative `H_c` for inward.
    Radial {
        /// Centre of the pattern (m).
        center: Vec2,
    },
    /// Tangential (counter-clockwise) about `center`; negative `H_c` for clockwise.
    Tangential {
        /// Centre of the pattern (m).
        center: Vec2,
    },
}

impl MagnetDirection {
    /// Unit direction at point `p` (zero at the pattern centre for radial/tangential).
    pub fn at(&self, p: Vec2) -> Vec2 {
        match *self {
            MagnetDirection::Angle(a) => Vec2::new(a.cos(), a.sin()),
            MagnetDirection::Radial { center } | MagnetDirection::Tangential { center } => {
                let d = p - center;
                let r = d.norm();
                if r == 0.0 {
                    return Vec2::zeros();
                }
                if matches!(self, MagnetDirection::Radial { .. }) {
                    d / r
                } else {
                    Vec2::new(-d.y, d.x) / r
                }
            }
        }
    }
}

/// Permanent magnet: coercivity and direction (see the module conventions).
#[derive(Clone, Debug)]
pub struct Magnet {
    /// Coercivity `H_c` (A/m), e.g. 994 529 for N42 with μr = 1.05 (B_r ≈ 1.31 T).
    pub hc: f64,
    /// Magnetization direction pattern.
    pub direction: MagnetDirection,
}

/// Material and sources of one mesh region.
#[derive(Clone, Debug)]
pub struct RegionSpec {
    /// Material law.
    pub material: Material,
    /// Imposed current density (A/m²), in addition to circuit currents.
    pub current_density: f64,
    /// Permanent magnet, if any.
    pub magnet: Option<Magnet>,
    /// Optional position-dependent factor multiplying the reluctivity (hook for
    /// coordinate-transformation regions such as axisymmetric Kelvin exteriors).
    pub nu_scale: Option<PointFn>,
}

impl RegionSpec {
    /// Air (μr = 1), no sources.
    pub fn air() -> RegionSpec {
        RegionSpec::linear(1.0)
    }
    /// Linear material with relative permeability `mu_r`.
    pub fn linear(mu_r: f64) -> RegionSpec {
        RegionSpec {
            material: Material::Linear { mu_r },
            current_density: 0.0,
            magnet: None,
            nu_scale: None,
        }
    }
    /// Nonlinear material with curve `curve`.
    pub fn nonlinear(curve: Arc<BhCurve>) -> RegionSpec {
        RegionSpec {
            material: Material::Nonlinear(curve),
            current_density: 0.0,
            magnet: None,
            nu_scale: None,
        }
    }
    /// Set the imposed current density (A/m²).
    pub fn with_current_density(mut self, j: f64) -> RegionSpec {
        self.current_density = j;
        self
    }
    /// Add a permanent magnet.
    pub fn with_magnet(mut self, hc: f64, direction: MagnetDirection) -> RegionSpec {
        self.magnet = Some(Magnet { hc, direction });
        self
    }
}

/// One region of a circuit: `turns` conductors (signed: negative for return conductors) of
/// the circuit current pass through the region's cross-section, spread uniformly, so the
/// region's current density is `turns · I / area`.
#[derive(Clone, Debug, PartialEq)]
pub struct CircuitRegion {
    /// Region name.
    pub region: String,
    /// Signed number of turns in that region.
    pub turns: f64,
}

/// A series circuit: one current through several (signed) regions.
#[derive(Clone, Debug, PartialEq)]
pub struct Circuit {
    /// Circuit name (used for lookups and in errors).
    pub name: String,
    /// Current (A).
    pub current: f64,
    /// Regions in series.
    pub regions: Vec<CircuitRegion>,
}

impl Circuit {
    /// Circuit `name` carrying `current` (A) through `(region, turns)` pairs.
    pub fn new(name: &str, current: f64, regions: &[(&str, f64)]) -> Circuit {
        Circuit {
            name: name.to_string(),
            current,
            regions: regions
                .iter()
                .map(|&(r, t)| CircuitRegion {
                    region: r.to_string(),
                    turns: t,
                })
                .collect(),
        }
    }
}

/// Boundary condition on a tagged boundary.
#[derive(Clone, Debug)]
pub enum BoundaryCondition {
    /// `A = value` (Wb/m planar, Wb/m for `A_φ`).
    Dirichlet(f64),
    /// `A = f(x, y)` evaluated at each boundary DOF.
    DirichletFn(PointFn),
    /// Homogeneous Neumann (`ν ∂A/∂n = 0`: tangential H vanishes, flux lines cross the
    /// boundary at right angles — a symmetry plane or an ideal-iron boundary). This is also
    /// what an untagged or unlisted boundary gets.
    Neumann,
}

/// A complete magnetostatic problem (everything but the mesh).
#[derive(Clone, Debug)]
pub struct Problem {
    /// Planar or axisymmetric.
    pub formulation: Formulation,
    /// Element order.
    pub order: Order,
    /// Specification of every mesh region, by region name.
    pub regions: BTreeMap<String, RegionSpec>,
    /// Circuits.
    pub circuits: Vec<Circuit>,
    /// Boundary conditions by boundary name (unlisted boundaries: homogeneous Neumann).
    pub boundaries: BTreeMap<String, BoundaryCondition>,
    /// Pairs of mesh nodes identified with each other (same potential), e.g. the outer
    /// circle of a Kelvin exterior disk with the interior domain's outer circle.
    pub node_links: Vec<(usize, usize)>,
    /// Dirichlet values at individual mesh nodes `(node, A)`, e.g. `A = 0` at the centre of
    /// a Kelvin exterior disk (the image of infinity). Applied after the boundary conditions.
    pub fixed_nodes: Vec<(usize, f64)>,
}

impl Problem {
    /// Empty problem of `formulation` and `order`.
    pub fn new(formulation: Formulation, order: Order) -> Problem {
        Problem {
            formulation,
            order,
            regions: BTreeMap::new(),
            circuits: Vec::new(),
            boundaries: BTreeMap::new(),
            node_links: Vec::new(),
            fixed_nodes: Vec::new(),
        }
    }
    /// Set the specification of region `name`.
    pub fn region(mut self, name: &str, spec: RegionSpec) -> Problem {
        self.regions.insert(name.to_string(), spec);
        self
    }
    /// Set the condition on boundary `name`.
    pub fn boundary(mut self, name: &str, bc: BoundaryCondition) -> Problem {
        self.boundaries.insert(name.to_string(), bc);
        self
    }
    /// Identify mesh nodes `a` and `b` (same potential).
    pub fn link_nodes(mut self, a: usize, b: usize) -> Problem {
        self.node_links.push((a, b));
        self
    }
    /// Fix the potential at mesh node `node` to `value`.
    pub fn fix_node(mut self, node: usize, value: f64) -> Problem {
        self.fixed_nodes.push((node, value));
        self
    }
    /// Add a circuit.
    pub fn circuit(mut self, c: Circuit) -> Problem {
        self.circuits.push(c);
        self
    }
}
