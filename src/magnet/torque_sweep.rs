//! Torque sweeps of the SPEC §4.2 motor by 3-D FEM: a permanent-magnet rotor cylinder
//! (radius r_m, length l_m, magnetized ⊥ its axis) coaxial inside a soft-iron cover tube
//! (optionally with end caps), in a uniform field B along +y, the motor axis at angle θ from
//! +y towards +x in the x–y plane.
//!
//! The mesh is fixed (motor axis = mesh z axis, rotor magnetization along mesh −x) and the
//! field is rotated: in mesh coordinates `B_a(θ) = B (−sin θ, 0, cos θ)`, and the lab torque
//! about +z is `τ_z = −τ_y(mesh)` (the lab frame is the mesh frame turned so that mesh z →
//! a(θ) = (sin θ, cos θ, 0), mesh x → (cos θ, −sin θ, 0), mesh y → −z). Torques on the magnet,
//! on the cover (tube + caps) and on the whole motor come from the eggshell Maxwell stress
//! ([`three::ShellWeightField::thickness`], [`SHELL_THICKNESS_PER_SIZE`] element sizes of air) about the motor centre; `∫ M × B_a dV` over the whole
//! motor is reported as an independent check of the total.
//!
//! One [`MotorSweepSolver`] per geometry keeps the discretization, the symbolic Cholesky
//! analysis (and for a linear cover the numeric factor) and the last solution across angles.
//!
//! With a linear cover the operator does not depend on the field, so
//! [`MotorSweepSolver::sweep`] solves three basis cases once (magnet alone, applied field
//! along mesh x and along mesh z) and gets every angle and every field magnitude by
//! superposition ([`three::MagnetostaticSolver::superpose`]); the torques per angle are then
//! post-processing.
//! A nonlinear cover keeps Newton per angle, started from the quadratic extrapolation of
//! the last three angles' solutions ([`SweepPredictor`], [`SWEEP_PREDICTOR_ORDER`]; the
//! previous solution while fewer are known) with the preconditioner of the previous angle
//! reused. [`SweepPath`] forces either path.

use crate::fem::bh::BhCurve;
use crate::fem::continuation::SweepPredictor;
use crate::fem::error::FemError;
use crate::fem::estimate::fem3d_bytes;
use crate::fem::newton::SolveOptions;
use crate::fem::space::Order;
use crate::fem::three::{self, BasisSolve, SuperpositionBasis};
use crate::math::{MU0, Vec3};
use crate::mesh::{CoaxialModel, CoaxialPart, Mesh3d, MeshError};
use std::sync::Arc;

/// Motor geometry and mesh settings (all lengths in m).
#[derive(Clone, Debug, PartialEq)]
pub struct MotorGeometry {
    /// Rotor magnet radius r_m.
    pub magnet_radius: f64,
    /// Rotor magnet length l_m.
    pub magnet_length: f64,
    /// Cover tube inner radius.
    pub cover_r_inner: f64,
    /// Cover tube outer radius.
    pub cover_r_outer: f64,
    /// Cover tube length.
    pub cover_length: f64,
    /// End-cap thickness (disks of the cover's outer radius closing both ends); `None` = open.
    pub cap_thickness: Option<f64>,
    /// Element size in the magnet and the cover.
    pub mesh_size: f64,
    /// Radius of the air sphere (far-field boundary).
    pub outer_radius: f64,
    /// Least element layers across the cover's wall and caps (1 ..=
    /// [`crate::mesh::coaxial::MAX_LAYERS`]; [`CoaxialModel::min_layers`]); 1 = `mesh_size`
    /// everywhere.
    pub wall_layers: usize,
}

/// Errors of the motor sweep: geometry, mesh or solve, each naming the problem.
#[derive(Debug, thiserror::Error)]
pub enum MotorError {
    /// A dimension is not positive/finite or the parts do not nest as the model says.
    #[error("motor geometry: {key}: {reason}")]
    Geometry {
        /// The offending parameter.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Meshing failed.
    #[error("motor mesh: {0}")]
    Mesh(#[from] MeshError),
    /// The FEM solve failed.
    #[error("motor FEM: {0}")]
    Fem(#[from] FemError),
}

impl MotorGeometry {
    /// The SPEC §4.2 default: cover r 9–10 mm, 30 mm long, open; magnet r 5 mm, 20 mm long.
    pub fn spec_default() -> MotorGeometry {
        MotorGeometry {
            magnet_radius: 5e-3,
            magnet_length: 20e-3,
            cover_r_inner: 9e-3,
            cover_r_outer: 10e-3,
            cover_length: 30e-3,
            cap_thickness: None,
            mesh_size: 1e-3,
            outer_radius: 0.1,
            wall_layers: 1,
        }
    }

    /// Check dimensions and that the magnet sits inside the cover.
    pub fn validate(&self) -> Result<(), MotorError> {
        let geo = |key, reason: String| MotorError::Geometry { key, reason };
        for (key, v) in [
            ("magnet radius", self.magnet_radius),
            ("magnet length", self.magnet_length),
            ("cover inner radius", self.cover_r_inner),
            ("cover outer radius", self.cover_r_outer),
            ("cover length", self.cover_length),
            ("mesh size", self.mesh_size),
            ("outer radius", self.outer_radius),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(geo(key, format!("must be positive and finite (got {v} m)")));
            }
        }
        if let Some(t) = self.cap_thickness
            && !(t.is_finite() && t > 0.0)
        {
            return Err(geo(
                "cap thickness",
                format!("must be positive and finite (got {t} m)"),
            ));
        }
        if self.cover_r_inner >= self.cover_r_outer {
            return Err(geo(
                "cover inner radius",
                format!(
                    "{} m must be smaller than the outer radius {} m",
                    self.cover_r_inner, self.cover_r_outer
                ),
            ));
        }
        if self.magnet_radius >= self.cover_r_inner {
            return Err(geo(
                "magnet radius",
                format!(
                    "{} m: the magnet must lie inside the cover (inner radius {} m)",
                    self.magnet_radius, self.cover_r_inner
                ),
            ));
        }
        if self.magnet_length > self.cover_length {
            return Err(geo(
                "magnet length",
                format!(
                    "{} m: the magnet must lie inside the cover (length {} m)",
                    self.magnet_length, self.cover_length
                ),
            ));
        }
        Ok(())
    }

    /// Names of the cover's regions (tube and caps).
    pub fn cover_regions(&self) -> Vec<&'static str> {
        if self.cap_thickness.is_some() {
            vec!["cover", "cap_low", "cap_high"]
        } else {
            vec!["cover"]
        }
    }

    /// The coaxial mesh model: regions `magnet`, `cover` (+ `cap_low`, `cap_high`), `air`.
    pub fn coaxial_model(&self) -> Result<CoaxialModel, MotorError> {
        self.validate()?;
        let h = self.mesh_size;
        let (lm, lc) = (0.5 * self.magnet_length, 0.5 * self.cover_length);
        let mut parts = vec![
            CoaxialPart::new("magnet", 0.0, self.magnet_radius, -lm, lm, h),
            CoaxialPart::new("cover", self.cover_r_inner, self.cover_r_outer, -lc, lc, h),
        ];
        if let Some(t) = self.cap_thickness {
            parts.push(CoaxialPart::new(
                "cap_low",
                0.0,
                self.cover_r_outer,
                -lc - t,
                -lc,
                h,
            ));
            parts.push(CoaxialPart::new(
                "cap_high",
                0.0,
                self.cover_r_outer,
                lc,
                lc + t,
                h,
            ));
        }
        let mut m = CoaxialModel::new(parts, self.outer_radius);
        m.air_size_near = 2.0 * h;
        m.min_layers = self.wall_layers;
        Ok(m)
    }

    /// Estimated bytes of meshing and solving this geometry at `order`: the coaxial
    /// model's tetrahedra ([`CoaxialModel::estimate_tets`], volume / h³ in effect) through
    /// [`crate::fem::estimate::fem3d_bytes`]. Saturates at `u64::MAX`.
    pub fn estimate_bytes(&self, order: Order) -> Result<u64, MotorError> {
        Ok(fem3d_bytes(self.coaxial_model()?.estimate_tets(), order))
    }

    /// The tetrahedral mesh.
    pub fn mesh(&self) -> Result<Mesh3d, MotorError> {
        Ok(self.coaxial_model()?.mesh()?)
    }
}

/// Cover material.
#[derive(Clone, Debug)]
pub enum CoverMaterial {
    /// Linear, relative permeability μr.
    Linear(f64),
    /// Nonlinear B–H curve.
    Nonlinear(Arc<BhCurve>),
}

/// Materials and discretization of the motor.
#[derive(Clone, Debug)]
pub struct MotorMagnetics {
    /// Magnet recoil permeability (N42: 1.05).
    pub magnet_mu_r: f64,
    /// Magnet coercivity H_c (A/m; N42: 994 529); remanence `B_r = μ0 μr H_c`.
    pub magnet_hc: f64,
    /// Cover material.
    pub cover: CoverMaterial,
    /// Element order.
    pub order: Order,
}

/// How a sweep gets the solution of each (field, angle) point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SweepPath {
    /// Superposition when the cover is linear, Newton per angle otherwise.
    #[default]
    Auto,
    /// Newton per angle for every point, also for a linear cover (the path of earlier
    /// sweeps, for validating superposition).
    PerAngle,
    /// Superposition; a nonlinear cover is refused ([`FemError::NotLinear`]).
    Superposition,
}

/// The solver that produced a [`TorquePoint`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointSolver {
    /// Newton iteration at this field and angle (started from the previous points).
    Newton,
    /// Combination of the basis solutions of a linear problem, no solve.
    Superposition,
}

impl PointSolver {
    /// Name in summaries: `"newton"` or `"superposition"`.
    pub fn name(self) -> &'static str {
        match self {
            PointSolver::Newton => "newton",
            PointSolver::Superposition => "superposition",
        }
    }
}

/// Torques (z, lab frame, about the motor centre) at one field and angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorquePoint {
    /// Field magnitude B (T), along +y.
    pub field_t: f64,
    /// Motor angle θ (degrees from +y towards +x).
    pub theta_deg: f64,
    /// Torque on the magnet (N·m).
    pub tau_magnet: f64,
    /// Torque on the cover (tube + caps) (N·m).
    pub tau_cover: f64,
    /// Torque on the whole motor, eggshell around magnet + cover (N·m).
    pub tau_total: f64,
    /// `(∫ M × B_a dV)_z` over the motor: independent total (N·m).
    pub tau_total_mxb: f64,
    /// Newton iterations of this solve.
    pub newton_iterations: usize,
    /// Numeric Cholesky factorizations of this solve.
    pub factorizations: usize,
    /// PCG iterations of this solve (stale-factor preconditioning, see
    /// [`LinearSolver`](crate::fem::LinearSolver)).
    pub pcg_iterations: usize,
    /// How this point's solution was obtained (Newton counts above are 0 for superposition).
    pub solver: PointSolver,
    /// Final relative residual of this point's solution (normalised as in
    /// [`crate::fem::newton`]; measured on the combined solution for superposition).
    pub residual: f64,
}

/// The points of one geometry's sweep with the basis solves behind them.
#[derive(Clone, Debug)]
pub struct MotorSweep {
    /// Every point, fields outer, angles inner.
    pub points: Vec<TorquePoint>,
    /// Basis solves of superposition (magnet alone, then field along mesh x and z); empty
    /// when every point was solved by Newton.
    pub basis: Vec<BasisSolve>,
}

/// A reusable sweep solver for one geometry (see the module docs).
pub struct MotorSweepSolver {
    solver: three::MagnetostaticSolver,
    cover: Vec<&'static str>,
    weights: Option<[three::ShellWeightField; 3]>,
    /// The geometry's element size (m), which sets the stress shells' thickness.
    mesh_size: f64,
    n_tets: usize,
}

/// Order of the polynomial predictor of Newton's start along the angles of a sweep
/// ([`SweepPredictor`]): quadratic through the last three solutions, the order with the
/// fewest Newton steps on the nonlinear motor (validation/performance.md#newton-starts-along-a-sweep).
pub const SWEEP_PREDICTOR_ORDER: usize = 2;

/// Thickness of the eggshell stress shells around magnet, cover and motor, in units of
/// [`MotorGeometry::mesh_size`]: about the two element layers of an unrefined mesh.
pub const SHELL_THICKNESS_PER_SIZE: f64 = 2.0;

/// Estimated bytes of the results of a sweep of `rows` (geometry, field, angle) points:
/// one [`TorquePoint`] per point, plus the flat row of the output columns (9 × 8 B) and
/// one copy of it while a writer builds its columns. Saturates at `u64::MAX`.
pub fn sweep_result_bytes(rows: u64) -> u64 {
    rows.saturating_mul(std::mem::size_of::<TorquePoint>() as u64 + 2 * 9 * 8)
}

impl MotorSweepSolver {
    /// Mesh `geometry` and set up the problem.
    pub fn new(
        geometry: &MotorGeometry,
        mag: &MotorMagnetics,
    ) -> Result<MotorSweepSolver, MotorError> {
        if !(mag.magnet_mu_r.is_finite() && mag.magnet_mu_r > 0.0 && mag.magnet_hc.is_finite()) {
            return Err(MotorError::Geometry {
                key: "magnet",
                reason: format!(
                    "mu_r must be > 0 and H_c finite (got {}, {})",
                    mag.magnet_mu_r, mag.magnet_hc
                ),
            });
        }
        let mesh = geometry.mesh()?;
        let br = MU0 * mag.magnet_mu_r * mag.magnet_hc;
        let cover_mat = match &mag.cover {
            CoverMaterial::Linear(mu_r) => three::Material::Linear { mu_r: *mu_r },
            CoverMaterial::Nonlinear(c) => three::Material::Nonlinear(c.clone()),
        };
        let mut p = three::Problem::new(mag.order, "outer")
            .region(
                "magnet",
                three::Material::Magnet {
                    mu_r: mag.magnet_mu_r,
                    br: Vec3::new(-br, 0.0, 0.0),
                },
            )
            .region("air", three::Material::Air);
        let cover = geometry.cover_regions();
        for c in &cover {
            p = p.region(c, cover_mat.clone());
        }
        Ok(MotorSweepSolver {
            solver: three::MagnetostaticSolver::new(&mesh, &p)?,
            cover,
            weights: None,
            mesh_size: geometry.mesh_size,
            n_tets: mesh.tets.len(),
        })
    }

    /// Number of DOFs.
    pub fn n_dofs(&self) -> usize {
        self.solver.discretization().space().n_dofs()
    }

    /// Number of tetrahedra.
    pub fn n_tets(&self) -> usize {
        self.n_tets
    }

    /// The underlying solver (timings).
    pub fn solver(&self) -> &three::MagnetostaticSolver {
        &self.solver
    }

    /// Solve at field `b` (T) and motor angle `theta_deg` by Newton (warm start from the
    /// previous solve) and evaluate the torques.
    pub fn torque_at(
        &mut self,
        b: f64,
        theta_deg: f64,
        opts: &SolveOptions,
    ) -> Result<TorquePoint, MotorError> {
        self.solver.set_applied_field(applied_field(b, theta_deg))?;
        let sol = self.solver.solve(opts)?;
        self.torques(&sol, b, theta_deg, PointSolver::Newton)
    }

    /// Solve the superposition basis of a linear cover: magnet alone, applied field along
    /// mesh x and along mesh z (the plane the field turns in). [`FemError::NotLinear`] for
    /// a nonlinear cover.
    pub fn superposition_basis(
        &mut self,
        opts: &SolveOptions,
    ) -> Result<SuperpositionBasis, MotorError> {
        Ok(self.solver.superposition_basis([true, false, true], opts)?)
    }

    /// The torques at field `b` (T) and angle `theta_deg` from `basis` (see
    /// [`three::MagnetostaticSolver::superpose`]), no solve.
    pub fn torque_superposed(
        &mut self,
        basis: &SuperpositionBasis,
        b: f64,
        theta_deg: f64,
    ) -> Result<TorquePoint, MotorError> {
        let sol = self.solver.superpose(basis, applied_field(b, theta_deg))?;
        self.torques(&sol, b, theta_deg, PointSolver::Superposition)
    }

    /// Every field in `fields_t` (T) over `angles_deg` (degrees), fields outer, along `path`;
    /// `on_point` runs after each point (progress). A superposed point whose combined
    /// solution misses the tolerance is solved by Newton instead (and recorded so).
    pub fn sweep(
        &mut self,
        fields_t: &[f64],
        angles_deg: &[f64],
        opts: &SolveOptions,
        path: SweepPath,
        mut on_point: impl FnMut(),
    ) -> Result<MotorSweep, MotorError> {
        let basis = match path {
            SweepPath::PerAngle => None,
            SweepPath::Auto if !self.solver.is_linear() => None,
            SweepPath::Auto | SweepPath::Superposition => Some(self.superposition_basis(opts)?),
        };
        let mut points = Vec::with_capacity(fields_t.len() * angles_deg.len());
        let mut predictor = SweepPredictor::new(SWEEP_PREDICTOR_ORDER)?;
        for &b in fields_t {
            predictor.reset();
            for &a in angles_deg {
                let point = self.sweep_point(basis.as_ref(), b, a, opts, &mut predictor)?;
                points.push(point);
                on_point();
            }
        }
        Ok(MotorSweep {
            points,
            basis: basis.map(|b| b.solves().to_vec()).unwrap_or_default(),
        })
    }

    fn sweep_point(
        &mut self,
        basis: Option<&SuperpositionBasis>,
        b: f64,
        theta_deg: f64,
        opts: &SolveOptions,
        predictor: &mut SweepPredictor,
    ) -> Result<TorquePoint, MotorError> {
        match basis.map(|bs| self.torque_superposed(bs, b, theta_deg)) {
            Some(Err(MotorError::Fem(FemError::SuperpositionResidual { .. }))) | None => {
                if let Some(start) = predictor.predict(theta_deg) {
                    self.solver.set_start_free(start)?;
                }
                let point = self.torque_at(b, theta_deg, opts)?;
                predictor.push(theta_deg, self.solver.start_free());
                Ok(point)
            }
            Some(r) => r,
        }
    }

    /// Eggshell weights, built on the first solution (they depend on the mesh only).
    fn weights(
        &mut self,
        sol: &three::Solution,
    ) -> Result<&[three::ShellWeightField; 3], MotorError> {
        if self.weights.is_none() {
            let all = self.motor_regions();
            // A shell of fixed physical thickness: graph layers shrink with the wall
            // layers of a refined thin cover and made the P1 cover torque erratic
            // (validation/fem3d.md#fluxmap-against-the-reference).
            let t = SHELL_THICKNESS_PER_SIZE * self.mesh_size;
            self.weights = Some([
                three::ShellWeightField::thickness(sol, &["magnet"], t)?,
                three::ShellWeightField::thickness(sol, &self.cover, t)?,
                three::ShellWeightField::thickness(sol, &all, t)?,
            ]);
        }
        self.weights.as_ref().ok_or_else(|| {
            MotorError::Fem(FemError::InvalidOption("eggshell weights missing".into()))
        })
    }

    /// Magnet and cover regions.
    fn motor_regions(&self) -> Vec<&'static str> {
        let mut all = vec!["magnet"];
        all.extend(self.cover.iter().copied());
        all
    }

    /// Post-processing of one solution: eggshell torques and the M × B check.
    fn torques(
        &mut self,
        sol: &three::Solution,
        b: f64,
        theta_deg: f64,
        solver: PointSolver,
    ) -> Result<TorquePoint, MotorError> {
        let all = self.motor_regions();
        let w = self.weights(sol)?;
        let tz = |k: usize| -> Result<f64, MotorError> {
            Ok(-w[k].force_torque(sol, Vec3::zeros())?.torque[1])
        };
        Ok(TorquePoint {
            field_t: b,
            theta_deg,
            tau_magnet: tz(0)?,
            tau_cover: tz(1)?,
            tau_total: tz(2)?,
            tau_total_mxb: -sol.applied_field_torque(&all)?[1],
            newton_iterations: sol.newton.iterations,
            factorizations: sol.newton.factorizations,
            pcg_iterations: sol.newton.pcg_iterations,
            solver,
            residual: sol.newton.residual_history.last().copied().unwrap_or(0.0),
        })
    }
}

/// The applied field in mesh coordinates at lab field `b` (T) along +y and motor angle
/// `theta_deg` (see the module docs).
fn applied_field(b: f64, theta_deg: f64) -> Vec3 {
    let th = theta_deg.to_radians();
    Vec3::new(-b * th.sin(), 0.0, b * th.cos())
}

/// Sweep every field in `fields_t` (T) over `angles_deg` (degrees) on one geometry with
/// [`SweepPath::Auto`]: superposition for a linear cover, Newton per angle (in order,
/// each started from the angles before it) for a nonlinear one.
pub fn sweep_geometry(
    geometry: &MotorGeometry,
    mag: &MotorMagnetics,
    fields_t: &[f64],
    angles_deg: &[f64],
    opts: &SolveOptions,
) -> Result<Vec<TorquePoint>, MotorError> {
    let mut s = MotorSweepSolver::new(geometry, mag)?;
    Ok(s.sweep(fields_t, angles_deg, opts, SweepPath::Auto, || {})?
        .points)
}
