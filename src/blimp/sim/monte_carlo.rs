//! Monte-Carlo runs of the closed loop under uncertain vehicle parameters and magnetic moment
//! (issue 5): seeded case generation, a batch on the rayon pool through
//! [`super::runner::run_batch`], and percentile bands over the logged time series.
//!
//! # Draws
//!
//! [`UncertainParams`] gives one [`Spread`] per uncertain quantity as a *relative* factor on
//! the nominal value (mass, buoyancy, damping, added mass via the air density, z_G, the
//! thrusters' T_max) and a [`MomentSpread`] for the body-fixed magnetic moment. Case i's
//! draws come from its own [`Xoshiro256StarStar`] stream seeded from (seed, i) alone
//! ([`case_rng`]), always in the same order, so case i is the same whether it runs serially,
//! in parallel, or alone (a subset reproduces). The generators are in [`super::rng`].
//!
//! # Runs and bands
//!
//! [`run_monte_carlo`] draws each case, calls the caller's closure with the drawn vehicle and
//! moment and a reusable [`SimLog`], and reduces each successful log to three series at the
//! control instants: the position error ‖p_d − p‖ (m), the largest |thruster command| (N) and
//! the disturbance torque ‖τ_dist,K..N‖ (N·m; the magnetic torque when the closure's
//! disturbance is the magnetic wrench). Per instant, the requested percentiles over the
//! successful runs form the bands; the per-run [`Summary`] fields and the peak disturbance
//! torque get the same percentiles. Failed runs (tumble, left the map, a draw that makes no
//! valid vehicle) are listed with their case index, time and message and counted — they are
//! never dropped silently, and the bands state how many runs they are over.
//!
//! Percentiles interpolate linearly between order statistics: for n sorted values x₀…x_{n−1}
//! and p ∈ [0, 100], h = (n − 1) p/100, P = x_⌊h⌋ + (h − ⌊h⌋)(x_⌊h⌋+1 − x_⌊h⌋) (Hyndman & Fan
//! type 7, numpy's default).
//!
//! # Use
//!
//! A scenario's study (controller tuned on the nominal vehicle, plant = the drawn one, the
//! drawn moment in the scenario's field map) is [`crate::blimp::scenario::monte_carlo`];
//! [`run_monte_carlo`] takes any closure that flies one case.

use rayon::prelude::*;

use super::super::vehicle::{Vehicle, VehicleError};
use super::SimError;
use super::log::{SimLog, Summary};
use super::rng::{SplitMix64, Xoshiro256StarStar};
use super::runner::run_batch;
use crate::math::Vec3;

/// The generator of case `index` for `seed`: xoshiro256** seeded with
/// SplitMix64(seed)'s first output XOR SplitMix64(index)'s first output, so streams depend
/// only on (seed, index).
pub fn case_rng(seed: u64, index: u64) -> Xoshiro256StarStar {
    let a = SplitMix64(seed).next_u64();
    let b = SplitMix64(index ^ 0xD1B5_4A32_D192_ED03).next_u64();
    Xoshiro256StarStar::from_seed(a ^ b)
}

/// The distribution of a relative factor f multiplying a nominal value.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub enum Spread {
    /// f = 1.
    #[default]
    Nominal,
    /// f = 1 + σ z, z standard normal clamped to ±4 (σ ∈ [0, 0.25), so f > 0).
    Normal {
        /// Relative standard deviation σ.
        rel_sigma: f64,
    },
    /// f uniform in [1 − h, 1 + h) (h ∈ [0, 1)).
    Uniform {
        /// Relative half width h.
        rel_half_width: f64,
    },
}

impl Spread {
    fn check(&self, what: &'static str) -> Result<(), MonteCarloError> {
        let bad = |reason: String| Err(MonteCarloError::Spec { what, reason });
        match *self {
            Spread::Nominal => Ok(()),
            Spread::Normal { rel_sigma } if !(0.0..0.25).contains(&rel_sigma) => bad(format!(
                "relative sigma must be in [0, 0.25) so that 1 ± 4σ > 0 (got {rel_sigma})"
            )),
            Spread::Uniform { rel_half_width } if !(0.0..1.0).contains(&rel_half_width) => bad(
                format!("relative half width must be in [0, 1) (got {rel_half_width})"),
            ),
            _ => Ok(()),
        }
    }

    /// One factor; always consumes the same number of variates per kind.
    fn draw(&self, rng: &mut Xoshiro256StarStar) -> f64 {
        match *self {
            Spread::Nominal => 1.0,
            Spread::Normal { rel_sigma } => 1.0 + rel_sigma * rng.normal().clamp(-4.0, 4.0),
            Spread::Uniform { rel_half_width } => {
                rng.uniform(1.0 - rel_half_width, 1.0 + rel_half_width)
            }
        }
    }
}

/// The distribution of the body-fixed magnetic moment (A·m²).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub enum MomentSpread {
    /// The nominal moment.
    #[default]
    Nominal,
    /// Direction uniform on the sphere, |m| = `magnitude_am2` (≥ 0).
    UniformSphere {
        /// |m| (A·m²).
        magnitude_am2: f64,
    },
    /// |m| = |m_nominal|, direction uniform on the spherical cap within `half_angle_rad`
    /// ([0, π]) of the nominal direction.
    Cone {
        /// Cap half angle (rad).
        half_angle_rad: f64,
    },
}

impl MomentSpread {
    fn check(&self, nominal: &Vec3) -> Result<(), MonteCarloError> {
        let bad = |reason: String| {
            Err(MonteCarloError::Spec {
                what: "moment",
                reason,
            })
        };
        match *self {
            MomentSpread::UniformSphere { magnitude_am2 }
                if !(magnitude_am2.is_finite() && magnitude_am2 >= 0.0) =>
            {
                bad(format!(
                    "magnitude must be finite and >= 0 (got {magnitude_am2})"
                ))
            }
            MomentSpread::Cone { half_angle_rad }
                if !(0.0..=std::f64::consts::PI).contains(&half_angle_rad) =>
            {
                bad(format!(
                    "cone half angle must be in [0, π] (got {half_angle_rad})"
                ))
            }
            MomentSpread::Cone { .. } if nominal.norm() == 0.0 => {
                bad("a cone needs a non-zero nominal moment".into())
            }
            _ if !nominal.iter().all(|c| c.is_finite()) => {
                bad(format!("nominal moment {nominal:?} is not finite"))
            }
            _ => Ok(()),
        }
    }

    fn draw(&self, nominal: &Vec3, rng: &mut Xoshiro256StarStar) -> Vec3 {
        match *self {
            MomentSpread::Nominal => *nominal,
            MomentSpread::UniformSphere { magnitude_am2 } => rng.unit_vector() * magnitude_am2,
            MomentSpread::Cone { half_angle_rad } => {
                // Uniform on the cap: cos α uniform in [cos a, 1], azimuth uniform, about e_z,
                // then rotated onto the nominal direction.
                let cos_a = rng.uniform(half_angle_rad.cos(), 1.0);
                let (s, c) = rng.uniform(0.0, std::f64::consts::TAU).sin_cos();
                let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
                let local = Vec3::new(sin_a * c, sin_a * s, cos_a);
                let axis = nominal.normalize();
                let rot = nalgebra::Rotation3::rotation_between(&Vec3::z(), &axis)
                    // axis = −e_z: any half turn about a horizontal axis.
                    .unwrap_or_else(|| {
                        nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)
                    });
                rot * local * nominal.norm()
            }
        }
    }
}

/// Which quantities are uncertain and how (relative factors on the nominal vehicle).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct UncertainParams {
    /// Rigid-body mass m (the inertia tensor is kept).
    pub mass: Spread,
    /// Buoyancy B.
    pub buoyancy: Spread,
    /// Linear and quadratic damping, all six axes by one factor.
    pub damping: Spread,
    /// Added mass, through the air density (Lamb's M_A ∝ ρ).
    pub added_mass: Spread,
    /// z_G, the CG's offset below the CV (x_G, y_G kept).
    pub cg_z: Spread,
    /// Every thruster's T_max by one factor.
    pub max_thrust: Spread,
    /// The body-fixed magnetic moment.
    pub moment: MomentSpread,
}

impl UncertainParams {
    /// The default study of `fluxmap simulate --monte-carlo` (the `[monte_carlo]` defaults):
    /// mass and buoyancy normal with σ = 2 %, z_G σ = 5 %, damping uniform ±30 %, added mass
    /// ±20 %, T_max ±10 % — build tolerances of a hand-made blimp, not measured spreads —
    /// and `moment` as given.
    pub fn typical(moment: MomentSpread) -> Self {
        Self {
            mass: Spread::Normal { rel_sigma: 0.02 },
            buoyancy: Spread::Normal { rel_sigma: 0.02 },
            damping: Spread::Uniform {
                rel_half_width: 0.3,
            },
            added_mass: Spread::Uniform {
                rel_half_width: 0.2,
            },
            cg_z: Spread::Normal { rel_sigma: 0.05 },
            max_thrust: Spread::Uniform {
                rel_half_width: 0.1,
            },
            moment,
        }
    }
}

/// A Monte-Carlo study: what is uncertain, how many cases, which seed, which percentiles.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MonteCarloSpec {
    /// The distributions.
    pub params: UncertainParams,
    /// Number of cases (≥ 1).
    pub cases: usize,
    /// Seed of the case streams.
    pub seed: u64,
    /// Percentiles of the bands (each in [0, 100]), e.g. [5, 50, 95].
    pub percentiles: Vec<f64>,
}

impl MonteCarloSpec {
    /// `cases` cases with seed `seed` and the p5/p50/p95 bands.
    pub fn new(params: UncertainParams, cases: usize, seed: u64) -> Self {
        Self {
            params,
            cases,
            seed,
            percentiles: vec![5.0, 50.0, 95.0],
        }
    }

    /// Estimated peak bytes of [`run_monte_carlo`] with runs of `samples` samples of a
    /// vehicle with `thrusters` thrusters on `threads` workers: one reused [`SimLog`] per
    /// worker; per case an index, a result and the kept series (t and three bands:
    /// 4 × 8 B per sample); then per band and instant the column over the cases being
    /// sorted (one at a time per worker) and the percentile values (8 B each, twice while
    /// transposed). Saturates at `u64::MAX`.
    pub fn estimate_bytes(&self, samples: u64, thrusters: usize, threads: usize) -> u64 {
        let cases = self.cases as u64;
        let percentiles = self.percentiles.len() as u64;
        let per_case = 8
            + std::mem::size_of::<Result<Reduced, SimError>>() as u64
            + samples.saturating_mul(4 * 8);
        let logs = SimLog::estimate_bytes(samples, thrusters).saturating_mul(threads as u64);
        let columns = cases.saturating_mul(8).saturating_mul(threads as u64);
        let bands = samples
            .saturating_mul(3 * 2 * 8)
            .saturating_mul(percentiles);
        cases
            .saturating_mul(per_case)
            .saturating_add(logs)
            .saturating_add(columns)
            .saturating_add(bands)
    }

    fn check(&self, nominal_moment: &Vec3) -> Result<(), MonteCarloError> {
        if self.cases == 0 {
            return Err(MonteCarloError::Spec {
                what: "cases",
                reason: "must be >= 1".into(),
            });
        }
        if self.percentiles.is_empty()
            || !self.percentiles.iter().all(|p| (0.0..=100.0).contains(p))
        {
            return Err(MonteCarloError::Spec {
                what: "percentiles",
                reason: format!(
                    "need at least one, each in [0, 100] (got {:?})",
                    self.percentiles
                ),
            });
        }
        let p = &self.params;
        p.mass.check("mass")?;
        p.buoyancy.check("buoyancy")?;
        p.damping.check("damping")?;
        p.added_mass.check("added_mass")?;
        p.cg_z.check("cg_z")?;
        p.max_thrust.check("max_thrust")?;
        p.moment.check(nominal_moment)
    }
}

/// The factors drawn for one case (1 = nominal).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CaseFactors {
    /// Mass factor.
    pub mass: f64,
    /// Buoyancy factor.
    pub buoyancy: f64,
    /// Damping factor.
    pub damping: f64,
    /// Added-mass (air density) factor.
    pub added_mass: f64,
    /// z_G factor.
    pub cg_z: f64,
    /// T_max factor.
    pub max_thrust: f64,
}

/// One drawn case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Case index i.
    pub index: usize,
    /// The factors.
    pub factors: CaseFactors,
    /// The body-fixed magnetic moment (A·m²).
    pub moment_am2: Vec3,
    /// The perturbed vehicle.
    pub vehicle: Vehicle,
}

/// Case `index` of `spec` (depends only on the seed and the index). Fails when the drawn
/// parameters make no valid vehicle (e.g. a CG so low that the inertia about it is not
/// positive definite).
pub fn draw_case(
    spec: &MonteCarloSpec,
    nominal: &Vehicle,
    nominal_moment: &Vec3,
    index: usize,
) -> Result<Case, VehicleError> {
    let mut rng = case_rng(spec.seed, index as u64);
    let p = &spec.params;
    let factors = CaseFactors {
        mass: p.mass.draw(&mut rng),
        buoyancy: p.buoyancy.draw(&mut rng),
        damping: p.damping.draw(&mut rng),
        added_mass: p.added_mass.draw(&mut rng),
        cg_z: p.cg_z.draw(&mut rng),
        max_thrust: p.max_thrust.draw(&mut rng),
    };
    let moment_am2 = p.moment.draw(nominal_moment, &mut rng);
    let mut v = nominal.params().clone();
    v.mass_kg *= factors.mass;
    v.buoyancy_n *= factors.buoyancy;
    v.linear_damping *= factors.damping;
    v.quadratic_damping *= factors.damping;
    v.air_density_kg_m3 *= factors.added_mass;
    v.cg_m.z *= factors.cg_z;
    for t in &mut v.thrusters {
        t.max_thrust_n *= factors.max_thrust;
    }
    Ok(Case {
        index,
        factors,
        moment_am2,
        vehicle: Vehicle::new(v)?,
    })
}

/// A Monte-Carlo setup that cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MonteCarloError {
    /// A setting out of range.
    #[error("Monte-Carlo setup: `{what}` {reason}")]
    Spec {
        /// The setting.
        what: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Successful runs logged different numbers of samples (the closure's runs differ in
    /// duration or control period), so no bands over common instants exist.
    #[error(
        "Monte-Carlo runs differ in length: case {first} has {first_len} samples, case \
         {other} has {other_len}"
    )]
    RaggedRuns {
        /// First successful case.
        first: usize,
        /// Its sample count.
        first_len: usize,
        /// A case with another count.
        other: usize,
        /// Its sample count.
        other_len: usize,
    },
}

/// A run that did not finish.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Failure {
    /// Case index.
    pub index: usize,
    /// Time of the failure (s), when the error has one.
    pub t_s: Option<f64>,
    /// The error message.
    pub message: String,
}

/// One successful run's figures.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Case index.
    pub index: usize,
    /// The log's summary.
    pub summary: Summary,
    /// Largest disturbance torque norm over the run (N·m).
    // The key is part of the JSON summary format: its spelling stays.
    #[serde(rename = "peak_disturbance_torque_nm")]
    pub peak_disturbance_torque_n_m: f64,
}

/// Percentiles of one quantity: `values[j]` at `percentiles[j]` of the report.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Distribution {
    /// Quantity name (with unit).
    pub name: &'static str,
    /// Values at the report's percentiles.
    pub values: Vec<f64>,
}

/// A percentile band over the control instants: `values[j][k]` is percentile j at t_k.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Band {
    /// Quantity name (with unit).
    pub name: &'static str,
    /// Per percentile, one value per control instant.
    pub values: Vec<Vec<f64>>,
}

/// The outcome of a study.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MonteCarloReport {
    /// Seed.
    pub seed: u64,
    /// Cases run.
    pub cases: usize,
    /// Percentiles of bands and distributions.
    pub percentiles: Vec<f64>,
    /// Control instants of the bands (s); empty when no run succeeded.
    pub t: Vec<f64>,
    /// ‖p_d − p‖ (m), the largest |command| (N) and ‖τ_dist torque‖ (N·m) bands over the
    /// successful runs.
    pub bands: Vec<Band>,
    /// Successful runs in case order.
    pub runs: Vec<RunSummary>,
    /// Percentiles of the per-run summaries over the successful runs.
    pub summary_distributions: Vec<Distribution>,
    /// Failed runs in case order.
    pub failures: Vec<Failure>,
}

impl MonteCarloReport {
    /// The band named `name`, if any.
    pub fn band(&self, name: &str) -> Option<&Band> {
        self.bands.iter().find(|b| b.name == name)
    }
}

/// Band name of the position error norm.
pub const POSITION_ERROR: &str = "position_error_m";
/// Band name of the largest |thruster command| per instant.
pub const MAX_COMMAND: &str = "max_command_n";
/// Band name of the disturbance torque norm.
pub const DISTURBANCE_TORQUE: &str = "disturbance_torque_nm";

/// Percentile `p` ∈ [0, 100] of `sorted` (ascending, non-empty), type 7 (see module docs).
pub fn percentile_sorted(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let h = (n - 1) as f64 * p / 100.0;
    let lo = (h.floor() as usize).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Percentiles of `values` (sorted in place; NaN sorts last by `total_cmp`).
pub fn percentiles(values: &mut [f64], ps: &[f64]) -> Vec<f64> {
    values.sort_by(f64::total_cmp);
    ps.iter().map(|&p| percentile_sorted(values, p)).collect()
}

/// What a successful run keeps of its log: three series and its summary.
struct Reduced {
    summary: RunSummary,
    t: Vec<f64>,
    series: [Vec<f64>; 3],
}

fn reduce(index: usize, log: &SimLog, summary: Summary) -> Reduced {
    let n = log.len();
    let pos: Vec<f64> = log
        .error
        .iter()
        .map(|e| e.fixed_rows::<3>(0).norm())
        .collect();
    let cmd: Vec<f64> = (0..n)
        .map(|k| log.commands(k).iter().fold(0.0f64, |m, c| m.max(c.abs())))
        .collect();
    let torque: Vec<f64> = log
        .disturbance
        .iter()
        .map(|d| d.fixed_rows::<3>(3).norm())
        .collect();
    let peak = torque.iter().copied().fold(0.0, f64::max);
    Reduced {
        summary: RunSummary {
            index,
            summary,
            peak_disturbance_torque_n_m: peak,
        },
        t: log.t.clone(),
        series: [pos, cmd, torque],
    }
}

/// Draws and runs `spec.cases` cases, serially or on the rayon pool (bit-identical results),
/// and reduces them to bands. `run_one(log, vehicle, moment)` runs one case of the drawn
/// `vehicle` with body moment `moment` (A·m²) into `log` (reused per worker) and returns its
/// summary; its errors become [`Failure`]s, as do draws that make no valid vehicle.
pub fn run_monte_carlo<F>(
    spec: &MonteCarloSpec,
    nominal: &Vehicle,
    nominal_moment: Vec3,
    parallel: bool,
    run_one: F,
) -> Result<MonteCarloReport, MonteCarloError>
where
    F: Fn(&mut SimLog, &Vehicle, Vec3) -> Result<Summary, SimError> + Sync,
{
    spec.check(&nominal_moment)?;
    let indices: Vec<usize> = (0..spec.cases).collect();
    let results = run_batch(&indices, parallel, |log, &i| {
        let case = draw_case(spec, nominal, &nominal_moment, i).map_err(|e| SimError::Config {
            what: "Monte-Carlo draw",
            reason: format!("case {i}: {e}"),
        })?;
        let summary = run_one(log, &case.vehicle, case.moment_am2)?;
        Ok(reduce(i, log, summary))
    });
    let mut ok = Vec::new();
    let mut failures = Vec::new();
    for (i, r) in results.into_iter().enumerate() {
        match r {
            Ok(red) => ok.push(red),
            Err(e) => failures.push(Failure {
                index: i,
                t_s: e.time_s(),
                message: e.to_string(),
            }),
        }
    }
    if let Some(first) = ok.first()
        && let Some(other) = ok.iter().find(|r| r.t.len() != first.t.len())
    {
        return Err(MonteCarloError::RaggedRuns {
            first: first.summary.index,
            first_len: first.t.len(),
            other: other.summary.index,
            other_len: other.t.len(),
        });
    }
    let ps = &spec.percentiles;
    let t = ok.first().map(|r| r.t.clone()).unwrap_or_default();
    let names = [POSITION_ERROR, MAX_COMMAND, DISTURBANCE_TORQUE];
    let bands = names
        .iter()
        .enumerate()
        .map(|(q, &name)| {
            let per_instant: Vec<Vec<f64>> = (0..t.len())
                .into_par_iter()
                .map(|k| {
                    let mut column: Vec<f64> = ok.iter().map(|r| r.series[q][k]).collect();
                    percentiles(&mut column, ps)
                })
                .collect();
            Band {
                name,
                values: (0..ps.len())
                    .map(|j| per_instant.iter().map(|v| v[j]).collect())
                    .collect(),
            }
        })
        .collect();
    let runs: Vec<RunSummary> = ok.iter().map(|r| r.summary).collect();
    let field = |name: &'static str, f: fn(&RunSummary) -> f64| Distribution {
        name,
        values: if runs.is_empty() {
            Vec::new()
        } else {
            percentiles(&mut runs.iter().map(f).collect::<Vec<_>>(), ps)
        },
    };
    let summary_distributions = vec![
        field("rms_position_error_m", |r| r.summary.rms_position_error_m),
        field("max_position_error_m", |r| r.summary.max_position_error_m),
        field("max_attitude_error_rad", |r| {
            r.summary.max_attitude_error_rad
        }),
        field("max_thrust_n", |r| r.summary.max_thrust_n),
        field("saturation_time_s", |r| r.summary.saturation_time_s),
        field("peak_disturbance_torque_nm", |r| {
            r.peak_disturbance_torque_n_m
        }),
    ];
    Ok(MonteCarloReport {
        seed: spec.seed,
        cases: spec.cases,
        percentiles: ps.clone(),
        t,
        bands,
        runs,
        summary_distributions,
        failures,
    })
}

#[cfg(test)]
mod estimate_tests {
    use super::*;

    #[test]
    fn estimate_grows_with_cases_and_saturates() {
        let params = UncertainParams::typical(MomentSpread::default());
        let small = MonteCarloSpec::new(params, 10, 1).estimate_bytes(4001, 4, 2);
        let large = MonteCarloSpec::new(params, 1000, 1).estimate_bytes(4001, 4, 2);
        assert!(large > 90 * small / 10, "{small} {large}");
        // 10¹² cases of a 400 s run: far beyond any machine, not wrapped around.
        let huge = MonteCarloSpec::new(params, 1_000_000_000_000, 1).estimate_bytes(4001, 4, 2);
        assert!(huge > 1u64 << 50, "{huge}");
    }
}
