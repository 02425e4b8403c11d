//! Linear analysis of a vehicle about its hover trim (thesis §5.4, §5.8): eigenvalues with
//! mode names, Kalman controllability rank and SISO transfer functions.
//!
//! - Mode names by eigenvector dominance: the eigenvector v of λ (from the null space of
//!   A − λI, complex SVD) is named after its largest |v_i| in the model's own units
//!   (m/s, rad/s, rad): u → surge, w → heave, q or θ → pitch pendulum; v → sway, r → yaw,
//!   p or φ → roll pendulum.
//! - Controllability: rank of [B, AB, …, Aⁿ⁻¹B] counting singular values above
//!   [`RANK_TOL`]·σ_max.
//! - Transfer function y_i/u_k = cᵀ(sI − A)⁻¹b with c = e_i: numerator
//!   det(sI − A + b cᵀ) − det(sI − A) (matrix determinant lemma), characteristic
//!   polynomials by Faddeev–LeVerrier; pole–zero pairs closer than [`CANCEL_TOL`]·max(1, |p|)
//!   are cancelled (the minimal realisation of that channel). Coefficients in descending
//!   powers of s (MATLAB's order).

use nalgebra::{Complex, DMatrix};
use serde::Serialize;

use super::added_mass::{LambFactors, fluid_mass};
use super::linearize::{LinearModel, LinearizeError, hover_trim, jacobians, split};
use super::vehicle::Vehicle;

/// Relative singular-value threshold of the controllability rank.
pub const RANK_TOL: f64 = 1e-10;
/// Relative distance below which a zero cancels a pole.
pub const CANCEL_TOL: f64 = 1e-6;

/// One eigenvalue and its mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Mode name (surge, heave, pitch pendulum, sway, yaw, roll pendulum).
    pub name: String,
    /// The state that dominates the eigenvector.
    pub dominant_state: String,
    /// Re λ (1/s).
    pub re: f64,
    /// Im λ (rad/s).
    pub im: f64,
    /// |λ| (rad/s).
    pub natural_frequency_rad_s: f64,
    /// −Re λ / |λ|.
    pub damping_ratio: f64,
}

/// A linear subsystem with its eigen- and controllability analysis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelAnalysis {
    /// The model (A, B, names).
    #[serde(flatten)]
    pub model: LinearModel,
    /// Eigenvalues sorted by real part then imaginary part.
    pub modes: Vec<Mode>,
    /// Rank of the Kalman controllability matrix.
    pub controllability_rank: usize,
    /// σ_min/σ_max of the controllability matrix.
    pub controllability_sv_ratio: f64,
}

/// A SISO transfer function after pole–zero cancellation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransferFunction {
    /// Channel name (surge, heave, yaw).
    pub name: String,
    /// Input name.
    pub input: String,
    /// Output state name.
    pub output: String,
    /// Numerator coefficients, descending powers of s.
    pub numerator: Vec<f64>,
    /// Denominator coefficients, descending powers, monic.
    pub denominator: Vec<f64>,
    /// Zeros [re, im].
    pub zeros: Vec<[f64; 2]>,
    /// Poles [re, im].
    pub poles: Vec<[f64; 2]>,
    /// Gain at s = 0 (output units per input unit).
    pub dc_gain: f64,
    /// Pole–zero pairs cancelled.
    pub cancelled: usize,
}

/// Everything `fluxmap blimp analyze` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// Vehicle name.
    pub vehicle: String,
    /// Lamb's factors of the hull.
    pub lamb: LambFactors,
    /// Whether M includes them.
    pub added_mass_included: bool,
    /// Displaced-air mass m_f (kg).
    pub fluid_mass_kg: f64,
    /// M = M_RB + M_A (rows).
    pub mass_matrix: Vec<Vec<f64>>,
    /// M_A (rows).
    pub added_mass_matrix: Vec<Vec<f64>>,
    /// Weight minus buoyancy (N).
    pub excess_weight_n: f64,
    /// Hover trim commands (thruster name, N).
    pub trim_n: Vec<(String, f64)>,
    /// Thrusters that would have to exceed T_max to hold the trim.
    pub trim_saturated: Vec<String>,
    /// Longitudinal model.
    pub longitudinal: ModelAnalysis,
    /// Lateral model.
    pub lateral: ModelAnalysis,
    /// Surge u/(T_s+T_p), heave w/T_v, yaw r/(T_s−T_p).
    pub transfer_functions: Vec<TransferFunction>,
}

fn rows6(m: &super::Mat6) -> Vec<Vec<f64>> {
    (0..6)
        .map(|i| (0..6).map(|j| m[(i, j)]).collect())
        .collect()
}

/// Analyse `vehicle` about its hover trim.
pub fn analyze(vehicle: &Vehicle) -> Result<Analysis, LinearizeError> {
    let trim = hover_trim(vehicle)?;
    let jac = jacobians(vehicle, &trim.state)?;
    // The eigen and singular value iterations below do not terminate on inf/NaN entries.
    if !jac.a.iter().chain(jac.b.iter()).all(|v| v.is_finite()) {
        return Err(LinearizeError::NonFinite {
            what: "the Jacobians A = ∂f/∂x, B = ∂f/∂u at trim",
        });
    }
    let (long, lat) = split(vehicle, &jac)?;
    let p = vehicle.params();
    let tfs = vec![
        transfer_function("surge", &long, 0, 0),
        transfer_function("heave", &long, 1, 1),
        transfer_function("yaw", &lat, 2, 0),
    ];
    Ok(Analysis {
        vehicle: p.name.clone(),
        lamb: vehicle.lamb_factors(),
        added_mass_included: p.added_mass,
        fluid_mass_kg: fluid_mass(
            p.hull_semi_major_m,
            p.hull_semi_minor_m,
            p.air_density_kg_m3,
        ),
        mass_matrix: rows6(vehicle.mass_matrix()),
        added_mass_matrix: rows6(vehicle.added_mass()),
        excess_weight_n: vehicle.weight_n() - vehicle.buoyancy_n(),
        trim_n: vehicle
            .thrusters()
            .iter()
            .zip(&trim.commands_n)
            .map(|(t, &c)| (t.name.clone(), c))
            .collect(),
        trim_saturated: trim.saturated.clone(),
        longitudinal: analyze_model(
            long,
            &["surge", "heave", "pitch pendulum", "pitch pendulum"],
        )?,
        lateral: analyze_model(lat, &["sway", "roll pendulum", "yaw", "roll pendulum"])?,
        transfer_functions: tfs,
    })
}

/// Most QR sweeps of the Schur and SVD iterations (nalgebra's default is unbounded; a
/// well-scaled 4×4 or 12×12 model converges in tens).
pub const MAX_DECOMPOSITION_ITERATIONS: usize = 10_000;

/// Eigenvalues (with names from `mode_of_state`, indexed like the states) and
/// controllability of `model`. Errors: non-finite entries, or a decomposition that does not
/// converge within [`MAX_DECOMPOSITION_ITERATIONS`].
pub fn analyze_model(
    model: LinearModel,
    mode_of_state: &[&str],
) -> Result<ModelAnalysis, LinearizeError> {
    let n = model.a.nrows();
    if !model.a.iter().chain(model.b.iter()).all(|v| v.is_finite()) {
        return Err(LinearizeError::NonFinite {
            what: "the linear model (A, B)",
        });
    }
    let schur = nalgebra::linalg::Schur::try_new(
        model.a.clone(),
        f64::EPSILON,
        MAX_DECOMPOSITION_ITERATIONS,
    )
    .ok_or(LinearizeError::NoConvergence {
        what: "the Schur decomposition of A",
        iterations: MAX_DECOMPOSITION_ITERATIONS,
    })?;
    let mut lambdas: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    lambdas.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    let modes = lambdas
        .iter()
        .map(|&l| {
            let v = eigenvector(&model.a, l)?;
            let dom = (0..n)
                .max_by(|&i, &j| v[i].norm().total_cmp(&v[j].norm()))
                .unwrap_or(0);
            let mag = l.norm();
            Ok(Mode {
                name: mode_of_state[dom].to_string(),
                dominant_state: model.states[dom].clone(),
                re: l.re,
                im: l.im,
                natural_frequency_rad_s: mag,
                damping_ratio: if mag > 0.0 { -l.re / mag } else { 0.0 },
            })
        })
        .collect::<Result<Vec<Mode>, LinearizeError>>()?;
    let (controllability_rank, controllability_sv_ratio) = controllability(&model.a, &model.b)?;
    Ok(ModelAnalysis {
        model,
        modes,
        controllability_rank,
        controllability_sv_ratio,
    })
}

/// Unit eigenvector of the real matrix `a` for eigenvalue `l`: the right singular vector of
/// A − λI with the smallest singular value.
fn eigenvector(a: &DMatrix<f64>, l: Complex<f64>) -> Result<Vec<Complex<f64>>, LinearizeError> {
    let n = a.nrows();
    let m = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(a[(i, j)], 0.0) - if i == j { l } else { Complex::new(0.0, 0.0) }
    });
    let svd =
        nalgebra::linalg::SVD::try_new(m, false, true, f64::EPSILON, MAX_DECOMPOSITION_ITERATIONS)
            .ok_or(LinearizeError::NoConvergence {
                what: "the SVD of A − λI",
                iterations: MAX_DECOMPOSITION_ITERATIONS,
            })?;
    let vt = svd.v_t.expect("v_t requested");
    let k = (0..n)
        .min_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]))
        .unwrap_or(0);
    Ok((0..n).map(|j| vt[(k, j)].conj()).collect())
}

/// Rank and σ_min/σ_max of the Kalman matrix [B, AB, …, Aⁿ⁻¹B]; errors when the SVD does
/// not converge within [`MAX_DECOMPOSITION_ITERATIONS`] (e.g. on overflowed entries) or
/// there is no input.
pub fn controllability(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<(usize, f64), LinearizeError> {
    let n = a.nrows();
    let m = b.ncols();
    let mut k = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for i in 0..n {
        k.view_mut((0, i * m), (n, m)).copy_from(&blk);
        blk = a * &blk;
    }
    if m == 0 {
        return Err(LinearizeError::NoThrusters);
    }
    let sv =
        nalgebra::linalg::SVD::try_new(k, false, false, f64::EPSILON, MAX_DECOMPOSITION_ITERATIONS)
            .ok_or(LinearizeError::NoConvergence {
                what: "the SVD of the controllability matrix",
                iterations: MAX_DECOMPOSITION_ITERATIONS,
            })?
            .singular_values;
    let max = sv.max();
    let min = sv.min();
    let rank = sv.iter().filter(|&&s| s > RANK_TOL * max).count();
    Ok((rank, if max > 0.0 { min / max } else { 0.0 }))
}

/// det(sI − A) as coefficients in descending powers (monic), by Faddeev–LeVerrier.
pub fn characteristic_polynomial(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut c = vec![0.0; n + 1];
    c[0] = 1.0;
    let mut mk = DMatrix::<f64>::zeros(n, n);
    let id = DMatrix::<f64>::identity(n, n);
    for k in 1..=n {
        mk = a * &mk + &id * c[k - 1];
        c[k] = -(a * &mk).trace() / k as f64;
    }
    c
}

/// Roots of a polynomial (descending coefficients, leading one non-zero) from its companion
/// matrix.
pub fn polynomial_roots(p: &[f64]) -> Vec<Complex<f64>> {
    let d = p.len().saturating_sub(1);
    if d == 0 {
        return Vec::new();
    }
    let comp = DMatrix::from_fn(d, d, |i, j| {
        if i == 0 {
            -p[j + 1] / p[0]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    comp.complex_eigenvalues().iter().copied().collect()
}

/// Real coefficients (descending) of lead · Π (s − r).
fn from_roots(lead: f64, roots: &[Complex<f64>]) -> Vec<f64> {
    let mut c = vec![Complex::new(lead, 0.0)];
    for &r in roots {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (i, &ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c.iter().map(|z| z.re).collect()
}

fn eval(p: &[f64], s: f64) -> f64 {
    p.iter().fold(0.0, |acc, &c| acc * s + c)
}

/// y/u of state `output` and input `input` of `model`, pole–zero pairs cancelled.
pub fn transfer_function(
    name: &str,
    model: &LinearModel,
    output: usize,
    input: usize,
) -> TransferFunction {
    let n = model.a.nrows();
    let den_full = characteristic_polynomial(&model.a);
    let mut bc = DMatrix::zeros(n, n);
    for i in 0..n {
        bc[(i, output)] = model.b[(i, input)];
    }
    let shifted = characteristic_polynomial(&(&model.a - bc));
    let diff: Vec<f64> = shifted.iter().zip(&den_full).map(|(x, y)| x - y).collect();
    let scale = diff.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
    let first = diff
        .iter()
        .position(|&x| x.abs() > 1e-12 * scale)
        .unwrap_or(diff.len() - 1);
    let num_full = diff[first..].to_vec();
    let mut poles: Vec<Complex<f64>> = model
        .a
        .clone()
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect();
    let mut zeros = polynomial_roots(&num_full);
    let mut cancelled = 0;
    zeros.retain(|z| {
        let hit = poles
            .iter()
            .position(|p| (z - p).norm() <= CANCEL_TOL * p.norm().max(1.0));
        match hit {
            Some(i) => {
                poles.remove(i);
                cancelled += 1;
                false
            }
            None => true,
        }
    });
    let sort = |v: &mut Vec<Complex<f64>>| {
        v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)))
    };
    sort(&mut poles);
    sort(&mut zeros);
    let numerator = from_roots(num_full[0], &zeros);
    let denominator = from_roots(1.0, &poles);
    TransferFunction {
        name: name.into(),
        input: model.inputs[input].clone(),
        output: model.states[output].clone(),
        dc_gain: eval(&numerator, 0.0) / eval(&denominator, 0.0),
        numerator,
        denominator,
        zeros: zeros.iter().map(|z| [z.re, z.im]).collect(),
        poles: poles.iter().map(|p| [p.re, p.im]).collect(),
        cancelled,
    }
}
