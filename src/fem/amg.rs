//! Smoothed-aggregation algebraic multigrid (SA-AMG) for the symmetric positive-definite
//! systems of P1 elements, and a two-level p-multigrid for P2 on top of it, used as the
//! preconditioner of conjugate gradients ([`super::krylov::pcg`]).
//!
//! Method (P. Vaněk, J. Mandel, M. Brezina, *Computing* 56 (1996) 179; the variant of
//! pyamg's `smoothed_aggregation_solver`):
//! - **strength**: `j` is a strong neighbour of `i` when `|a_ij| ≥ θ √(|a_ii a_jj|)`;
//! - **aggregation**: the greedy three-pass standard aggregation (root nodes whose strong
//!   neighbours are all free, then attach, then leftovers);
//! - **tentative prolongator** `T`: the constant (the near-null space of a scalar Laplacian),
//!   normalised per aggregate;
//! - **smoothed prolongator** `P = (I − ω D⁻¹A) T`, `ω = 4 / (3 ρ(D⁻¹A))`;
//! - **coarse operators** by the Galerkin product `Pᵀ A P`, down to at most
//!   [`AmgOptions::max_coarse`] unknowns, solved there by sparse Cholesky;
//! - **smoother**: Chebyshev polynomials in `D⁻¹A` on `[ρ/30, 1.1 ρ]` (M. Adams et al.,
//!   *J. Comput. Phys.* 188 (2003) 593), the same polynomial before and after the coarse
//!   correction, so the V-cycle is a symmetric positive-definite preconditioner.
//!   `ρ` is estimated by Lanczos on `D^{-½} A D^{-½}`.
//!
//! For P2 the first coarse space is P1 on the same mesh: the caller passes the interpolation
//! of P1 into P2 on the free DOFs as the first prolongator (not smoothed), and SA coarsens
//! the resulting P1 operator further.
//!
//! Two levels of use: [`Amg::new`] builds the hierarchy (aggregates and prolongators), and
//! [`Amg::refresh`] takes new matrix values on the same pattern (a Newton step) and
//! recomputes the coarse operators and smoothers with the prolongators kept.

use super::csr::{CsrMatrix, SymmetricCsr};
use super::error::FemError;
use super::krylov::{PcgOutcome, dot, norm, pcg};
use super::sparse::{CscPattern, SparseCholesky};

/// Settings of the hierarchy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmgOptions {
    /// Strength threshold θ in `[0, 1)`; 0 = every matrix connection is strong.
    pub strength_threshold: f64,
    /// Largest coarsest-level order (solved by Cholesky there), ≥ 1.
    pub max_coarse: usize,
    /// Most levels, including the finest, ≥ 2.
    pub max_levels: usize,
    /// Chebyshev smoother degree (matrix products per smoothing), 1..=8.
    pub smoother_degree: usize,
    /// Threads of the coarse factorization (0 = rayon pool).
    pub threads: usize,
}

impl Default for AmgOptions {
    fn default() -> Self {
        AmgOptions {
            strength_threshold: 0.0,
            max_coarse: 1500,
            max_levels: 25,
            smoother_degree: 2,
            threads: 0,
        }
    }
}

impl AmgOptions {
    fn validate(&self) -> Result<(), FemError> {
        let bad = |m: String| Err(FemError::InvalidOption(format!("multigrid: {m}")));
        if !(0.0..1.0).contains(&self.strength_threshold) {
            return bad(format!(
                "strength threshold must be in [0, 1) (got {})",
                self.strength_threshold
            ));
        }
        if self.max_coarse == 0 || self.max_levels < 2 {
            return bad(format!(
                "max_coarse ≥ 1 and max_levels ≥ 2 (got {}, {})",
                self.max_coarse, self.max_levels
            ));
        }
        if !(1..=8).contains(&self.smoother_degree) {
            return bad(format!(
                "smoother degree must be in 1..=8 (got {})",
                self.smoother_degree
            ));
        }
        Ok(())
    }
}

/// Ratio of the upper to the lower end of the Chebyshev smoothing interval.
const CHEBYSHEV_RATIO: f64 = 30.0;
/// Safety factor on the Lanczos estimate of `ρ(D⁻¹A)` (Ritz values lie below it).
const RHO_SAFETY: f64 = 1.1;
/// Lanczos steps of the spectral-radius estimate.
const LANCZOS_STEPS: usize = 15;
/// Coarsening slower than this ratio of unknowns stops the hierarchy.
const MIN_COARSENING: f64 = 0.85;

/// One level below the finest: its operator and the smoother data.
#[derive(Clone, Debug)]
struct Level {
    a: CsrMatrix,
    inv_diag: Vec<f64>,
    rho: f64,
}

/// Prolongator from level `k + 1` to level `k` and its transpose (the restriction).
#[derive(Clone, Debug)]
struct Transfer {
    p: CsrMatrix,
    r: CsrMatrix,
}

/// Levels and transfers (everything of the V-cycle but the coarse factor).
struct Hierarchy {
    fine: SymmetricCsr,
    fine_inv_diag: Vec<f64>,
    fine_rho: f64,
    coarse: Vec<Level>,
    transfers: Vec<Transfer>,
    degree: usize,
}

/// The multigrid hierarchy (see the module docs).
pub struct Amg {
    h: Hierarchy,
    chol: SparseCholesky,
    setup_bytes: usize,
}

impl std::fmt::Debug for Amg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Amg")
            .field("orders", &self.level_orders())
            .field("bytes", &self.setup_bytes)
            .finish()
    }
}

impl Amg {
    /// Build the hierarchy of the symmetric matrix `values` on the upper-triangle `pattern`.
    /// `first` is an optional fixed first prolongator (`n × n_coarse`, e.g. P1 → P2
    /// interpolation); SA aggregation coarsens from there on.
    pub fn new(
        pattern: &CscPattern,
        values: &[f64],
        first: Option<CsrMatrix>,
        opts: AmgOptions,
    ) -> Result<Amg, FemError> {
        opts.validate()?;
        let fine = SymmetricCsr::new(pattern, values)?;
        let n = fine.matrix().n_rows();
        if let Some(p) = &first
            && p.n_rows() != n
        {
            return Err(FemError::Solver(format!(
                "first prolongator has {} rows, matrix order {n}",
                p.n_rows()
            )));
        }
        let (fine_inv_diag, fine_rho) = smoother_data(fine.matrix())?;
        let mut h = Hierarchy {
            fine,
            fine_inv_diag,
            fine_rho,
            coarse: Vec::new(),
            transfers: Vec::new(),
            degree: opts.smoother_degree,
        };
        let mut pending_first = first;
        while h.coarse.len() + 1 < opts.max_levels {
            let depth = h.coarse.len();
            let (a, inv_diag, rho) = h.level(depth);
            let na = a.n_rows();
            if na <= opts.max_coarse && pending_first.is_none() {
                break;
            }
            let p = match pending_first.take() {
                Some(p) => p,
                None => {
                    let t = tentative(a, opts.strength_threshold);
                    smooth_prolongator(a, inv_diag, rho, &t)?
                }
            };
            let r = p.transpose();
            let ac = r.matmul(&a.matmul(&p)?)?;
            let nc = ac.n_rows();
            if nc == 0 {
                break;
            }
            let stalled = nc as f64 > MIN_COARSENING * na as f64;
            let (inv_diag, rho) = smoother_data(&ac)?;
            h.transfers.push(Transfer { p, r });
            h.coarse.push(Level {
                a: ac,
                inv_diag,
                rho,
            });
            if stalled {
                break;
            }
        }
        let (cp, cv) = h.bottom().to_symmetric_upper()?;
        let mut chol = SparseCholesky::analyze(&cp, opts.threads)?;
        chol.factorize(&cv)?;
        let mut amg = Amg {
            h,
            chol,
            setup_bytes: 0,
        };
        amg.setup_bytes = amg.count_bytes();
        Ok(amg)
    }

    /// New values of the finest matrix on the same pattern: recompute the Galerkin coarse
    /// operators, the smoothers and the coarse factor, keeping aggregates and prolongators.
    pub fn refresh(&mut self, values: &[f64]) -> Result<(), FemError> {
        let h = &mut self.h;
        h.fine.refresh(values)?;
        let (d, rho) = smoother_data(h.fine.matrix())?;
        h.fine_inv_diag = d;
        h.fine_rho = rho;
        for k in 0..h.coarse.len() {
            let a = h.level(k).0;
            let t = &h.transfers[k];
            let ac = t.r.matmul(&a.matmul(&t.p)?)?;
            let (inv_diag, rho) = smoother_data(&ac)?;
            h.coarse[k] = Level {
                a: ac,
                inv_diag,
                rho,
            };
        }
        let (_, cv) = h.bottom().to_symmetric_upper()?;
        self.chol.factorize(&cv)
    }

    /// The finest matrix (full symmetric storage), for the Krylov products.
    pub fn matrix(&self) -> &CsrMatrix {
        self.h.fine.matrix()
    }

    /// Unknowns per level, finest first.
    pub fn level_orders(&self) -> Vec<usize> {
        (0..=self.h.coarse.len())
            .map(|k| self.h.level(k).0.n_rows())
            .collect()
    }

    /// Operator complexity: stored entries of all levels over those of the finest.
    pub fn operator_complexity(&self) -> f64 {
        let total: usize = self.h.coarse.iter().map(|l| l.a.nnz()).sum();
        1.0 + total as f64 / self.matrix().nnz().max(1) as f64
    }

    /// Bytes held by the hierarchy (matrices, transfers, smoother data, coarse factor).
    pub fn bytes(&self) -> usize {
        self.setup_bytes
    }

    fn count_bytes(&self) -> usize {
        let h = &self.h;
        let fine = h.fine.bytes();
        let levels: usize = h
            .coarse
            .iter()
            .map(|l| l.a.bytes() + l.inv_diag.len() * 8)
            .sum();
        let transfers: usize = h.transfers.iter().map(|t| t.p.bytes() + t.r.bytes()).sum();
        fine + levels + transfers + self.chol.factor_nnz() * 8
    }

    /// One V-cycle from a zero guess: `z ≈ A⁻¹ r`.
    pub fn apply(&mut self, r: &[f64], z: &mut [f64]) -> Result<(), FemError> {
        self.h.cycle(&mut self.chol, 0, r, z)
    }

    /// Solve `A x = b` by conjugate gradients preconditioned with one V-cycle per
    /// iteration, from the guess in `x`, to `‖b − A x‖₂ ≤ target` or `max_iterations`.
    pub fn pcg(
        &mut self,
        b: &[f64],
        x: &mut [f64],
        target: f64,
        max_iterations: usize,
    ) -> Result<PcgOutcome, FemError> {
        let Amg { h, chol, .. } = self;
        let a = h.fine.matrix();
        pcg(
            |u: &[f64], out: &mut [f64]| a.matvec(u, out),
            |r: &[f64], z: &mut [f64]| h.cycle(chol, 0, r, z),
            b,
            x,
            target,
            max_iterations,
        )
    }
}

impl Hierarchy {
    /// Operator, inverse diagonal and `ρ` of level `k` (0 = finest).
    fn level(&self, k: usize) -> (&CsrMatrix, &[f64], f64) {
        if k == 0 {
            (self.fine.matrix(), &self.fine_inv_diag, self.fine_rho)
        } else {
            let l = &self.coarse[k - 1];
            (&l.a, &l.inv_diag, l.rho)
        }
    }

    fn bottom(&self) -> &CsrMatrix {
        self.level(self.coarse.len()).0
    }

    fn cycle(
        &self,
        chol: &mut SparseCholesky,
        k: usize,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<(), FemError> {
        if k == self.coarse.len() {
            x.copy_from_slice(b);
            return chol.solve_in_place(x);
        }
        let n = b.len();
        let mut r = vec![0.0; n];
        let mut d = vec![0.0; n];
        x.iter_mut().for_each(|v| *v = 0.0);
        let (a, inv_diag, rho) = self.level(k);
        let smooth = |x: &mut [f64], r: &mut [f64], d: &mut [f64], zero: bool| {
            chebyshev(a, inv_diag, rho, self.degree, b, x, r, d, zero)
        };
        smooth(x, &mut r, &mut d, true);
        a.residual(b, x, &mut r);
        let t = &self.transfers[k];
        let mut bc = vec![0.0; t.p.n_cols()];
        t.r.matvec(&r, &mut bc);
        let mut xc = vec![0.0; bc.len()];
        self.cycle(chol, k + 1, &bc, &mut xc)?;
        t.p.matvec(&xc, &mut d);
        for (xi, di) in x.iter_mut().zip(&d) {
            *xi += di;
        }
        smooth(x, &mut r, &mut d, false);
        Ok(())
    }
}

/// Interpolation of the P1 (vertex) functions into a P2 Lagrange space, on the free DOFs:
/// the first prolongator of the two-level p-multigrid. `elements` yields each element's P2
/// DOFs (vertices first, then edge midpoints in the order of `edges`, pairs of local
/// vertices); `free_index[d]` is the free index of DOF `d` or `usize::MAX` when fixed.
/// The coarse unknowns are the free vertex DOFs in increasing DOF order; a midpoint takes
/// ½ of each free end vertex (a fixed end contributes its homogeneous correction, 0).
pub fn p1_in_p2_prolongation<'a>(
    free_index: &[usize],
    elements: impl Iterator<Item = &'a [usize]>,
    edges: &[[usize; 2]],
) -> Result<CsrMatrix, FemError> {
    const NONE: usize = usize::MAX;
    let n_vertices = edges.iter().flatten().max().map_or(0, |m| m + 1);
    let nd = free_index.len();
    let bad = |m: String| FemError::Solver(format!("P1 → P2 interpolation: {m}"));
    // Vertex DOFs first (coarse numbering), then midpoints (each once).
    let mut is_vertex = vec![false; nd];
    let elements: Vec<&[usize]> = elements.collect();
    for dofs in &elements {
        if dofs.len() != n_vertices + edges.len() {
            return Err(bad(format!(
                "element with {} DOFs, expected {}",
                dofs.len(),
                n_vertices + edges.len()
            )));
        }
        for &d in &dofs[..n_vertices] {
            *is_vertex
                .get_mut(d)
                .ok_or_else(|| bad(format!("DOF {d} out of range")))? = true;
        }
    }
    let mut coarse = vec![NONE; nd];
    let mut n_coarse = 0;
    for d in 0..nd {
        if is_vertex[d] && free_index[d] != NONE {
            coarse[d] = n_coarse;
            n_coarse += 1;
        }
    }
    let n_free = free_index.iter().filter(|&&f| f != NONE).count();
    let mut triplets = Vec::with_capacity(n_free * 2);
    let mut done = vec![false; nd];
    for d in 0..nd {
        if coarse[d] != NONE {
            triplets.push((free_index[d], coarse[d], 1.0));
            done[d] = true;
        }
    }
    for dofs in &elements {
        for (m, [a, b]) in edges.iter().enumerate() {
            let d = dofs[n_vertices + m];
            if done[d] || free_index[d] == NONE {
                continue;
            }
            done[d] = true;
            for v in [dofs[*a], dofs[*b]] {
                if coarse[v] != NONE {
                    triplets.push((free_index[d], coarse[v], 0.5));
                }
            }
        }
    }
    CsrMatrix::from_triplets(n_free, n_coarse, &triplets)
}

/// Inverse diagonal and the (safety-scaled) estimate of `ρ(D⁻¹A)`. Errors on a
/// non-positive or non-finite diagonal (not an SPD matrix).
fn smoother_data(a: &CsrMatrix) -> Result<(Vec<f64>, f64), FemError> {
    let diag = a.diagonal();
    if let Some((i, d)) = diag
        .iter()
        .enumerate()
        .find(|(_, d)| !(d.is_finite() && **d > 0.0))
    {
        return Err(FemError::Solver(format!(
            "multigrid: diagonal entry {i} is {d} (the matrix is not positive definite)"
        )));
    }
    let inv: Vec<f64> = diag.iter().map(|d| 1.0 / d).collect();
    let rho = lanczos_max_eigenvalue(a, &inv, LANCZOS_STEPS) * RHO_SAFETY;
    if !(rho.is_finite() && rho > 0.0) {
        return Err(FemError::NonFinite(
            "multigrid: spectral radius estimate".into(),
        ));
    }
    Ok((inv, rho))
}

/// Largest Ritz value of `S = D^{-½} A D^{-½}` after `steps` Lanczos steps from a fixed
/// pseudo-random start (deterministic runs); stops early on an invariant subspace.
fn lanczos_max_eigenvalue(a: &CsrMatrix, inv_diag: &[f64], steps: usize) -> f64 {
    let n = inv_diag.len();
    let s: Vec<f64> = inv_diag.iter().map(|d| d.sqrt()).collect();
    let mut v: Vec<f64> = (0..n)
        .map(|i| {
            let h = (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            0.5 + ((h >> 40) as f64) / (1u64 << 24) as f64
        })
        .collect();
    let nv = norm(&v);
    v.iter_mut().for_each(|x| *x /= nv);
    let mut v_prev = vec![0.0; n];
    let (mut alphas, mut betas) = (Vec::new(), Vec::new());
    let mut beta = 0.0;
    let mut tmp = vec![0.0; n];
    let mut w = vec![0.0; n];
    for _ in 0..steps.min(n) {
        for i in 0..n {
            tmp[i] = s[i] * v[i];
        }
        a.matvec(&tmp, &mut w);
        for i in 0..n {
            w[i] = s[i] * w[i] - beta * v_prev[i];
        }
        let alpha = dot(&w, &v);
        for i in 0..n {
            w[i] -= alpha * v[i];
        }
        alphas.push(alpha);
        beta = norm(&w);
        if beta <= 1e-12 * alpha.abs() {
            break;
        }
        betas.push(beta);
        for i in 0..n {
            v_prev[i] = v[i];
            v[i] = w[i] / beta;
        }
    }
    let m = alphas.len();
    let t = nalgebra::DMatrix::from_fn(m, m, |i, j| {
        if i == j {
            alphas[i]
        } else if i + 1 == j || j + 1 == i {
            betas[i.min(j)]
        } else {
            0.0
        }
    });
    t.symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Chebyshev smoothing of `A x = b` with `degree` products, from `x` (taken as zero when
/// `zero_guess`, saving one product). `r`, `d` are scratch.
#[allow(clippy::too_many_arguments)]
fn chebyshev(
    a: &CsrMatrix,
    inv_diag: &[f64],
    rho: f64,
    degree: usize,
    b: &[f64],
    x: &mut [f64],
    r: &mut [f64],
    d: &mut [f64],
    zero_guess: bool,
) {
    let (lo, hi) = (rho / CHEBYSHEV_RATIO, rho);
    let theta = 0.5 * (hi + lo);
    let delta = 0.5 * (hi - lo);
    let sigma = theta / delta;
    let mut rho_k = 1.0 / sigma;
    if zero_guess {
        r.copy_from_slice(b);
    } else {
        a.residual(b, x, r);
    }
    for i in 0..x.len() {
        d[i] = inv_diag[i] * r[i] / theta;
    }
    for k in 0..degree {
        for (xi, di) in x.iter_mut().zip(d.iter()) {
            *xi += di;
        }
        if k + 1 == degree {
            break;
        }
        a.residual(b, x, r);
        let rho_next = 1.0 / (2.0 * sigma - rho_k);
        let (c1, c2) = (rho_next * rho_k, 2.0 * rho_next / delta);
        for i in 0..x.len() {
            d[i] = c1 * d[i] + c2 * inv_diag[i] * r[i];
        }
        rho_k = rho_next;
    }
}

/// Strong neighbours of row `i` (see the module docs).
fn strong_neighbours<'a>(
    a: &'a CsrMatrix,
    diag: &'a [f64],
    theta: f64,
    i: usize,
) -> impl Iterator<Item = usize> + 'a {
    let (c, v) = a.row(i);
    c.iter().zip(v).filter_map(move |(&j, &x)| {
        let j = j as usize;
        (j != i && x != 0.0 && x.abs() >= theta * (diag[i] * diag[j]).abs().sqrt()).then_some(j)
    })
}

/// Standard aggregation and the normalised constant tentative prolongator.
fn tentative(a: &CsrMatrix, theta: f64) -> CsrMatrix {
    let n = a.n_rows();
    let diag = a.diagonal();
    const NONE: usize = usize::MAX;
    let mut agg = vec![NONE; n];
    let mut n_agg = 0;
    // Pass 1: roots whose strong neighbourhood is entirely unaggregated.
    for i in 0..n {
        if agg[i] != NONE {
            continue;
        }
        let mut any = false;
        let mut free = true;
        for j in strong_neighbours(a, &diag, theta, i) {
            any = true;
            if agg[j] != NONE {
                free = false;
                break;
            }
        }
        if any && free {
            agg[i] = n_agg;
            for j in strong_neighbours(a, &diag, theta, i) {
                agg[j] = n_agg;
            }
            n_agg += 1;
        }
    }
    // Pass 2: attach to the aggregate of the strongest pass-1 neighbour.
    let first = agg.clone();
    for (i, g_i) in agg.iter_mut().enumerate() {
        if *g_i != NONE {
            continue;
        }
        let (c, v) = a.row(i);
        let best = c
            .iter()
            .zip(v)
            .filter(|(j, _)| **j as usize != i && first[**j as usize] != NONE)
            .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
            .map(|(j, _)| first[*j as usize]);
        if let Some(g) = best {
            *g_i = g;
        }
    }
    // Pass 3: leftovers (e.g. isolated nodes) form aggregates with their free neighbours.
    for i in 0..n {
        if agg[i] != NONE {
            continue;
        }
        agg[i] = n_agg;
        for j in strong_neighbours(a, &diag, theta, i) {
            if agg[j] == NONE {
                agg[j] = n_agg;
            }
        }
        n_agg += 1;
    }
    let mut size = vec![0usize; n_agg];
    for &g in &agg {
        size[g] += 1;
    }
    let t: Vec<(usize, usize, f64)> = agg
        .iter()
        .enumerate()
        .map(|(i, &g)| (i, g, 1.0 / (size[g] as f64).sqrt()))
        .collect();
    // Indices are in range by construction.
    CsrMatrix::from_triplets(n, n_agg, &t).unwrap_or_else(|_| unreachable!())
}

/// `P = T − ω D⁻¹ A T`, `ω = 4/(3ρ)`.
fn smooth_prolongator(
    a: &CsrMatrix,
    inv_diag: &[f64],
    rho: f64,
    t: &CsrMatrix,
) -> Result<CsrMatrix, FemError> {
    let omega = 4.0 / (3.0 * rho);
    let mut at = a.matmul(t)?;
    let s: Vec<f64> = inv_diag.iter().map(|d| omega * d).collect();
    at.scale_rows(&s);
    t.sub(&at)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Upper-triangle pattern and values of the 7-point (or 5-point, `nz = 1`) Laplacian
    /// on an `nx × ny × nz` grid with Dirichlet walls, coefficient `kappa(x, y, z)` per cell
    /// face by the harmonic mean of the two node coefficients.
    fn laplacian(
        nx: usize,
        ny: usize,
        nz: usize,
        kappa: impl Fn(usize, usize, usize) -> f64,
    ) -> (CscPattern, Vec<f64>) {
        let id = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
        let n = nx * ny * nz;
        let mut cp = vec![0];
        let mut ri = Vec::new();
        let mut vals = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let me = id(i, j, k);
                    let km = kappa(i, j, k);
                    let face = |o: f64| 2.0 * km * o / (km + o);
                    let mut diag = 0.0;
                    let mut nb = Vec::new();
                    let dims = if nz == 1 { 2 } else { 3 };
                    for dim in 0..dims {
                        for s in [-1i64, 1] {
                            let (mut a, mut b, mut c) = (i as i64, j as i64, k as i64);
                            match dim {
                                0 => a += s,
                                1 => b += s,
                                _ => c += s,
                            }
                            let inside = a >= 0
                                && b >= 0
                                && c >= 0
                                && (a as usize) < nx
                                && (b as usize) < ny
                                && (c as usize) < nz;
                            if inside {
                                let (a, b, c) = (a as usize, b as usize, c as usize);
                                let f = face(kappa(a, b, c));
                                diag += f;
                                let other = id(a, b, c);
                                if other < me {
                                    nb.push((other, -f));
                                }
                            } else {
                                diag += 2.0 * km;
                            }
                        }
                    }
                    nb.sort_by_key(|p| p.0);
                    for (o, v) in nb {
                        ri.push(o);
                        vals.push(v);
                    }
                    ri.push(me);
                    vals.push(diag);
                    cp.push(ri.len());
                }
            }
        }
        (CscPattern::new(n, cp, ri).unwrap(), vals)
    }

    fn solve_iterations(p: &CscPattern, v: &[f64], first: Option<CsrMatrix>) -> (usize, f64) {
        let mut amg = Amg::new(p, v, first, AmgOptions::default()).unwrap();
        let n = p.n();
        let x_true: Vec<f64> = (0..n)
            .map(|i| ((i * 7919) % 1000) as f64 / 500.0 - 1.0)
            .collect();
        let mut b = vec![0.0; n];
        p.sym_matvec(v, &x_true, &mut b);
        let mut x = vec![0.0; n];
        let o = amg.pcg(&b, &mut x, 1e-10 * norm(&b), 500).unwrap();
        assert!(o.converged, "{o:?}");
        let err = x
            .iter()
            .zip(&x_true)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (o.iterations, err)
    }

    #[test]
    fn iterations_stay_bounded_under_refinement_2d_and_3d() {
        let mut its2 = Vec::new();
        for m in [40, 80, 160] {
            let (p, v) = laplacian(m, m, 1, |_, _, _| 1.0);
            let (it, err) = solve_iterations(&p, &v, None);
            assert!(err < 1e-6, "2-D {m}: error {err}");
            its2.push(it);
        }
        let mut its3 = Vec::new();
        for m in [12, 24, 40] {
            let (p, v) = laplacian(m, m, m, |_, _, _| 1.0);
            let (it, err) = solve_iterations(&p, &v, None);
            assert!(err < 1e-6, "3-D {m}: error {err}");
            its3.push(it);
        }
        // Plain CG needs O(m) iterations (≈ 3× from 40 to 160); multigrid a bounded number.
        for its in [&its2, &its3] {
            let (lo, hi) = (its[0], *its.last().unwrap());
            assert!(
                hi <= 25 && hi as f64 <= 1.3 * lo as f64,
                "{its2:?} {its3:?}"
            );
        }
    }

    #[test]
    fn coefficient_jumps_of_a_thousand_do_not_break_the_preconditioner() {
        // A high-permeability slab (κ = 1000) through a unit-κ box, as a cover in air.
        let m = 30;
        let kappa = |i: usize, _j: usize, k: usize| {
            if (10..13).contains(&i) && k < 20 {
                1000.0
            } else {
                1.0
            }
        };
        let (p, v) = laplacian(m, m, m, kappa);
        let (it, err) = solve_iterations(&p, &v, None);
        assert!(it <= 30 && err < 1e-5, "{it} iterations, error {err}");
    }

    #[test]
    fn refresh_follows_new_values_and_hierarchy_is_small() {
        let (p, v) = laplacian(50, 50, 1, |_, _, _| 1.0);
        let mut amg = Amg::new(&p, &v, None, AmgOptions::default()).unwrap();
        let orders = amg.level_orders();
        assert!(
            orders.len() >= 2 && *orders.last().unwrap() <= 1500,
            "{orders:?}"
        );
        assert!(
            amg.operator_complexity() < 2.0,
            "{}",
            amg.operator_complexity()
        );
        // Scaled matrix: the preconditioned operator is unchanged, so one cycle scales too.
        let w: Vec<f64> = v.iter().map(|x| 4.0 * x).collect();
        let r: Vec<f64> = (0..p.n()).map(|i| (i as f64 * 0.01).sin()).collect();
        let mut z1 = vec![0.0; p.n()];
        amg.apply(&r, &mut z1).unwrap();
        amg.refresh(&w).unwrap();
        let mut z2 = vec![0.0; p.n()];
        amg.apply(&r, &mut z2).unwrap();
        for (a, b) in z1.iter().zip(&z2) {
            assert!((a - 4.0 * b).abs() <= 1e-9 * a.abs().max(1e-3), "{a} {b}");
        }
    }

    #[test]
    fn invalid_options_and_indefinite_matrices_are_errors() {
        let (p, v) = laplacian(5, 5, 1, |_, _, _| 1.0);
        let o = AmgOptions {
            smoother_degree: 0,
            ..AmgOptions::default()
        };
        assert!(matches!(
            Amg::new(&p, &v, None, o),
            Err(FemError::InvalidOption(_))
        ));
        let neg: Vec<f64> = v.iter().map(|x| -x).collect();
        assert!(Amg::new(&p, &neg, None, AmgOptions::default()).is_err());
    }
}
