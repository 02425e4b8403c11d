//! Least-squares fit of the two-dipole model (see [`model`](super::model)) to a sweep:
//!
//! τ(θ, B_k) = B_k m1 sin(θ − 90° + δ) + B_k m2_k tanh(cos θ / w) sin θ,
//!
//! with m1, δ and w shared by all field values and one m2_k per field (fitted to the law
//! m2(B) = m2_sat tanh(B/B_s) when there are ≥ 3 fields, [`m2_law`](super::m2_law)).
//!
//! For a fixed w the model is linear in (m1 cos δ, m1 sin δ, m2_k), so the start is the
//! best linear least-squares solution over a log grid of w (0.002 … 20) — no guessing, and
//! it contains the thesis's hard flip (small w) and the linear induced moment (large w).
//! Levenberg–Marquardt then refines all parameters. Standard errors are σ²(JᵀJ)⁻¹ with
//! σ² = SSR/(n − p); residual RMS is √(SSR/n), N·m. A search that does not converge is a
//! [`FitError`] naming the sweep, the iterations, the final cost, gradient and step and
//! the reason, unless [`LsqOptions::best_iterate`] asks for the last iterate.
//!
//! The component fits fit the same model terms to the magnet torque alone (m1, δ) and to
//! the cover torque alone (w, m2_k), the least-squares form of the thesis's component fits.

use nalgebra::{DMatrix, DVector};

pub use super::levmar::{FitError, LmStop};
use super::levmar::{LmSolution, levenberg_marquardt};
use super::m2_law::{M2LawFit, fit_m2_law, fit_m2_law_best_iterate};
use super::model::TorqueModel;
use super::sweep::TorqueSweep;

/// Flip widths of the start grid: 40 values, logarithmic from 0.002 to 20.
const WIDTH_GRID: (f64, f64, usize) = (0.002, 20.0, 40);
/// Feasible flip widths during the search.
const WIDTH_BOUNDS: (f64, f64) = (1e-6, 1e4);

/// A fitted value and its standard error (`None` when the data do not determine it, or
/// the parameter was held fixed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The value.
    pub value: f64,
    /// One standard error, same units.
    pub std_err: Option<f64>,
}

impl Estimate {
    fn fixed(value: f64) -> Estimate {
        Estimate {
            value,
            std_err: None,
        }
    }
}

/// Choices of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LsqOptions {
    /// Fit the offset δ of the rotor moment (otherwise δ = 0).
    pub fit_offset: bool,
    /// Return the last iterate of a search that did not converge (with `converged:
    /// false`) instead of a [`FitError`]. Off by default: an unconverged fit is not a
    /// result.
    pub best_iterate: bool,
}

impl Default for LsqOptions {
    fn default() -> Self {
        LsqOptions {
            fit_offset: true,
            best_iterate: false,
        }
    }
}

/// Results at one field value.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldFit {
    /// Field B, T.
    pub field_t: f64,
    /// Induced moment m2 at this field, A·m².
    pub m2_am2: Estimate,
    /// RMS of the residuals at this field, N·m.
    pub residual_rms_n_m: f64,
    /// The first stable equilibrium of the fitted curve in [0°, 360°), with its standard
    /// error propagated from the parameter covariance (implicit-function theorem).
    pub equilibrium_deg: Option<Estimate>,
    /// Every stable equilibrium of the fitted curve, degrees ascending.
    pub stable_equilibria_deg: Vec<f64>,
}

/// The least-squares fit of the total torque.
#[derive(Debug, Clone, PartialEq)]
pub struct LsqFit {
    /// Rotor moment m1, A·m².
    pub m1_am2: Estimate,
    /// Rotor offset δ, degrees (0 with no error when not fitted).
    pub offset_deg: Estimate,
    /// Flip width w.
    pub flip_width: Estimate,
    /// Per field value, ascending.
    pub fields: Vec<FieldFit>,
    /// RMS of all residuals, N·m.
    pub residual_rms_n_m: f64,
    /// Samples fitted.
    pub rows: usize,
    /// Parameters fitted.
    pub parameters: usize,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Whether the search stopped on a convergence criterion (false only with
    /// [`LsqOptions::best_iterate`]).
    pub converged: bool,
    /// m2(B) law, with ≥ 3 fields.
    pub m2_law: Option<M2LawFit>,
}

impl LsqFit {
    /// The fitted model's field-independent parameters.
    pub fn model(&self) -> TorqueModel {
        TorqueModel {
            m1_am2: self.m1_am2.value,
            offset_deg: self.offset_deg.value,
            flip_width: self.flip_width.value,
        }
    }

    /// The result at the reference (largest) field.
    pub fn reference(&self) -> &FieldFit {
        self.fields.last().expect("a fit has a field")
    }
}

/// The component fits: m1, δ from the magnet torque alone; w, m2_k from the cover torque.
#[derive(Debug, Clone, PartialEq)]
pub struct ComponentFit {
    /// Rotor moment m1 from τ_magnet, A·m².
    pub m1_am2: Estimate,
    /// Rotor offset δ from τ_magnet, degrees.
    pub offset_deg: Estimate,
    /// RMS of the magnet-torque residuals, N·m.
    pub magnet_rms_n_m: f64,
    /// Flip width w from τ_cover.
    pub flip_width: Estimate,
    /// (B, m2) per field from τ_cover, T and A·m².
    pub m2_am2: Vec<(f64, Estimate)>,
    /// RMS of the cover-torque residuals, N·m.
    pub cover_rms_n_m: f64,
    /// Whether both searches stopped on a convergence criterion (false only with
    /// [`LsqOptions::best_iterate`]).
    pub converged: bool,
}

/// One sample: angle (deg), field (T), field index, torque (N·m).
#[derive(Debug, Clone, Copy)]
struct Row {
    theta_deg: f64,
    field_t: f64,
    k: usize,
    tau_n_m: f64,
}

/// Which model terms are fitted, and where their parameters sit in the vector
/// `[m1, δ, w, m2_0 … m2_{K−1}]` (absent terms take no slot).
#[derive(Debug, Clone, Copy)]
struct Layout {
    magnet: bool,
    offset: bool,
    cover: bool,
    n_fields: usize,
}

impl Layout {
    fn m1(&self) -> Option<usize> {
        self.magnet.then_some(0)
    }
    fn delta(&self) -> Option<usize> {
        (self.magnet && self.offset).then_some(1)
    }
    fn width(&self) -> Option<usize> {
        let before = usize::from(self.magnet) + usize::from(self.magnet && self.offset);
        self.cover.then_some(before)
    }
    fn m2(&self, k: usize) -> Option<usize> {
        self.width().map(|w| w + 1 + k)
    }
    fn len(&self) -> usize {
        let magnet = usize::from(self.magnet) + usize::from(self.magnet && self.offset);
        self.width().map_or(magnet, |w| w + 1 + self.n_fields)
    }
    fn get(&self, p: &[f64], slot: Option<usize>, default: f64) -> f64 {
        slot.map_or(default, |j| p[j])
    }
    fn model(&self, p: &[f64]) -> TorqueModel {
        TorqueModel {
            m1_am2: self.get(p, self.m1(), 0.0),
            offset_deg: self.get(p, self.delta(), 0.0),
            flip_width: self.get(p, self.width(), 0.0),
        }
    }

    /// Model torque of `row` and its gradient ∂τ/∂p into `grad`.
    fn torque(&self, p: &[f64], row: &Row, grad: &mut [f64]) -> f64 {
        grad.fill(0.0);
        let b = row.field_t;
        let (st, ct) = row.theta_deg.to_radians().sin_cos();
        let mut tau = 0.0;
        if let Some(j1) = self.m1() {
            let m1 = p[j1];
            let (sd, cd) = (row.theta_deg + self.get(p, self.delta(), 0.0))
                .to_radians()
                .sin_cos();
            tau -= b * m1 * cd;
            grad[j1] = -b * cd;
            if let Some(jd) = self.delta() {
                grad[jd] = b * m1 * sd * std::f64::consts::PI / 180.0;
            }
        }
        if let (Some(jw), Some(jm)) = (self.width(), self.m2(row.k)) {
            let (w, m2) = (p[jw], p[jm]);
            let f = (ct / w).tanh();
            tau += b * m2 * f * st;
            grad[jw] = -b * m2 * st * (1.0 - f * f) * ct / (w * w);
            grad[jm] = b * f * st;
        }
        tau
    }

    /// ∂τ/∂θ per degree at `row`'s angle.
    fn slope_per_deg(&self, p: &[f64], row: &Row) -> f64 {
        let b = row.field_t;
        let (st, ct) = row.theta_deg.to_radians().sin_cos();
        let mut d = 0.0;
        if let Some(j1) = self.m1() {
            let sd = (row.theta_deg + self.get(p, self.delta(), 0.0))
                .to_radians()
                .sin();
            d += b * p[j1] * sd;
        }
        if let (Some(jw), Some(jm)) = (self.width(), self.m2(row.k)) {
            let (w, m2) = (p[jw], p[jm]);
            let f = (ct / w).tanh();
            d += b * m2 * ((1.0 - f * f) * (-st / w) * st + f * ct);
        }
        d * std::f64::consts::PI / 180.0
    }
}

/// Fit the total torque of every field of `sweep`. Errors: the search, or that of the
/// m2(B) law, did not converge (see [`LsqOptions::best_iterate`]).
pub fn fit_total(sweep: &TorqueSweep, options: &LsqOptions) -> Result<LsqFit, FitError> {
    let rows = rows_of(sweep, |f| Some(f.tau_total_n_m.clone()));
    let layout = Layout {
        magnet: true,
        offset: options.fit_offset,
        cover: true,
        n_fields: sweep.fields.len(),
    };
    let s = solve(&layout, &rows, options, || {
        format!("least-squares fit of the total torque of {}", sweep.origin)
    })?;
    let est = |slot: Option<usize>| {
        slot.map_or(Estimate::fixed(0.0), |j| Estimate {
            value: s.params[j],
            std_err: s.std_err(j),
        })
    };
    let model = layout.model(&s.params);
    let mut fields = Vec::with_capacity(sweep.fields.len());
    for (k, fs) in sweep.fields.iter().enumerate() {
        let m2 = est(layout.m2(k));
        let stable = model.stable_equilibria_deg(fs.field_t, m2.value);
        let equilibrium_deg = stable.first().map(|&theta_deg| {
            let row = Row {
                theta_deg,
                field_t: fs.field_t,
                k,
                tau_n_m: 0.0,
            };
            Estimate {
                value: theta_deg,
                std_err: equilibrium_std_err(&layout, &s, &row),
            }
        });
        fields.push(FieldFit {
            field_t: fs.field_t,
            m2_am2: m2,
            residual_rms_n_m: rms_where(&s, &rows, |r| r.k == k),
            equilibrium_deg,
            stable_equilibria_deg: stable,
        });
    }
    let points: Vec<(f64, f64)> = fields.iter().map(|f| (f.field_t, f.m2_am2.value)).collect();
    let m2_law = if options.best_iterate {
        fit_m2_law_best_iterate(&points)
    } else {
        fit_m2_law(&points).map_err(|e| e.of(&format!("{} (least squares)", sweep.origin)))?
    };
    Ok(LsqFit {
        m1_am2: est(layout.m1()),
        offset_deg: est(layout.delta()),
        flip_width: est(layout.width()),
        m2_law,
        fields,
        residual_rms_n_m: rms_where(&s, &rows, |_| true),
        rows: rows.len(),
        parameters: layout.len(),
        iterations: s.iterations,
        converged: s.converged,
    })
}

/// Fit the magnet and cover torques separately; `Ok(None)` unless every field has both.
/// Errors: a search did not converge (see [`LsqOptions::best_iterate`]).
pub fn fit_components(
    sweep: &TorqueSweep,
    options: &LsqOptions,
) -> Result<Option<ComponentFit>, FitError> {
    if !sweep.has_components() {
        return Ok(None);
    }
    let n_fields = sweep.fields.len();
    let magnet_rows = rows_of(sweep, |f| f.tau_magnet_n_m.clone());
    let magnet = Layout {
        magnet: true,
        offset: options.fit_offset,
        cover: false,
        n_fields,
    };
    let sm = solve(&magnet, &magnet_rows, options, || {
        format!("least-squares fit of the magnet torque of {}", sweep.origin)
    })?;
    let cover_rows = rows_of(sweep, |f| f.tau_cover_n_m.clone());
    let cover = Layout {
        magnet: false,
        offset: false,
        cover: true,
        n_fields,
    };
    let sc = solve(&cover, &cover_rows, options, || {
        format!("least-squares fit of the cover torque of {}", sweep.origin)
    })?;
    let est = |s: &LmSolution, slot: Option<usize>| {
        slot.map_or(Estimate::fixed(0.0), |j| Estimate {
            value: s.params[j],
            std_err: s.std_err(j),
        })
    };
    Ok(Some(ComponentFit {
        m1_am2: est(&sm, magnet.m1()),
        offset_deg: est(&sm, magnet.delta()),
        magnet_rms_n_m: rms_where(&sm, &magnet_rows, |_| true),
        flip_width: est(&sc, cover.width()),
        m2_am2: sweep
            .fields
            .iter()
            .enumerate()
            .map(|(k, f)| (f.field_t, est(&sc, cover.m2(k))))
            .collect(),
        cover_rms_n_m: rms_where(&sc, &cover_rows, |_| true),
        converged: sm.converged && sc.converged,
    }))
}

fn rows_of(
    sweep: &TorqueSweep,
    column: impl Fn(&super::sweep::FieldSweep) -> Option<Vec<f64>>,
) -> Vec<Row> {
    let mut rows = Vec::new();
    for (k, f) in sweep.fields.iter().enumerate() {
        let tau = column(f).expect("caller checked the column exists");
        for (&theta_deg, &tau_n_m) in f.theta_deg.iter().zip(&tau) {
            rows.push(Row {
                theta_deg,
                field_t: f.field_t,
                k,
                tau_n_m,
            });
        }
    }
    rows
}

fn rms_where(s: &LmSolution, rows: &[Row], keep: impl Fn(&Row) -> bool) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for (r, row) in s.residuals.iter().zip(rows) {
        if keep(row) {
            sum += r * r;
            n += 1;
        }
    }
    (sum / n.max(1) as f64).sqrt()
}

/// Standard error of a zero θ* of τ: ∂θ*/∂p = −(∂τ/∂p)/(∂τ/∂θ), σ² = gᵀ C g.
fn equilibrium_std_err(layout: &Layout, s: &LmSolution, row: &Row) -> Option<f64> {
    if !s.determined.iter().any(|&d| d) {
        return None;
    }
    let mut grad = vec![0.0; layout.len()];
    layout.torque(&s.params, row, &mut grad);
    let slope = layout.slope_per_deg(&s.params, row);
    let g = DVector::from_iterator(grad.len(), grad.iter().map(|d| -d / slope));
    let var = (g.transpose() * &s.covariance * &g)[(0, 0)];
    (var.is_finite() && var >= 0.0).then(|| var.sqrt())
}

/// Linear start over the width grid, then Levenberg–Marquardt; an unconverged search is
/// an error naming `what` unless `options.best_iterate`.
fn solve(
    layout: &Layout,
    rows: &[Row],
    options: &LsqOptions,
    what: impl FnOnce() -> String,
) -> Result<LmSolution, FitError> {
    let p0 = linear_start(layout, rows);
    let eval = |p: &[f64], r: &mut DVector<f64>, j: &mut DMatrix<f64>| {
        let mut grad = vec![0.0; layout.len()];
        for (i, row) in rows.iter().enumerate() {
            r[i] = layout.torque(p, row, &mut grad) - row.tau_n_m;
            for (c, g) in grad.iter().enumerate() {
                j[(i, c)] = *g;
            }
        }
    };
    let feasible = |p: &[f64]| {
        layout
            .width()
            .is_none_or(|j| p[j] > WIDTH_BOUNDS.0 && p[j] < WIDTH_BOUNDS.1)
    };
    let s = levenberg_marquardt(rows.len(), &eval, &feasible, &p0);
    if options.best_iterate {
        Ok(s)
    } else {
        s.require_converged(what)
    }
}

/// The best linear least-squares solution in (m1 cos δ, m1 sin δ, m2_k) over the width
/// grid, converted to the parameter vector.
fn linear_start(layout: &Layout, rows: &[Row]) -> Vec<f64> {
    let widths: Vec<Option<f64>> = if layout.cover {
        let (lo, hi, n) = WIDTH_GRID;
        (0..n)
            .map(|i| Some(lo * (hi / lo).powf(i as f64 / (n - 1) as f64)))
            .collect()
    } else {
        vec![None]
    };
    let n_lin = usize::from(layout.magnet)
        + usize::from(layout.magnet && layout.offset)
        + if layout.cover { layout.n_fields } else { 0 };
    let y = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.tau_n_m));
    let mut best: Option<(f64, Option<f64>, DVector<f64>)> = None;
    for w in widths {
        let mut x = DMatrix::zeros(rows.len(), n_lin);
        for (i, r) in rows.iter().enumerate() {
            let (st, ct) = r.theta_deg.to_radians().sin_cos();
            let mut c = 0;
            if layout.magnet {
                x[(i, c)] = -r.field_t * ct;
                c += 1;
                if layout.offset {
                    x[(i, c)] = r.field_t * st;
                    c += 1;
                }
            }
            if let Some(w) = w {
                x[(i, c + r.k)] = r.field_t * (ct / w).tanh() * st;
            }
        }
        // Bounded sweeps (nalgebra's plain `svd` iterates without end on non-finite
        // entries, which the sweep's validation excludes).
        let Some(svd) = nalgebra::linalg::SVD::try_new(x.clone(), true, true, f64::EPSILON, 10_000)
        else {
            continue;
        };
        let Ok(coef) = svd.solve(&y, 1e-14) else {
            continue;
        };
        let ssr = (&x * &coef - &y).norm_squared();
        if best.as_ref().is_none_or(|b| ssr < b.0) {
            best = Some((ssr, w, coef));
        }
    }
    let (_, w, coef) = best.expect("the SVD solve of a full-column design succeeds");
    let mut p = vec![0.0; layout.len()];
    let mut c = 0;
    if let Some(j1) = layout.m1() {
        let a = coef[0];
        let b = if layout.offset { coef[1] } else { 0.0 };
        c = if layout.offset { 2 } else { 1 };
        // Keep δ in [−90°, 90°]: a reversed rotor shows as m1 < 0, not as δ ≈ 180°.
        let sign = if a < 0.0 { -1.0 } else { 1.0 };
        p[j1] = sign * (a * a + b * b).sqrt();
        if let Some(jd) = layout.delta() {
            p[jd] = (sign * b).atan2(sign * a).to_degrees();
        }
    }
    if let (Some(jw), Some(w)) = (layout.width(), w) {
        p[jw] = w;
        for k in 0..layout.n_fields {
            p[layout.m2(k).expect("cover layout")] = coef[c + k];
        }
    }
    p
}
