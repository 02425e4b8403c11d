//! Symmetric sparse matrices in compressed-column form (upper triangle) and a reusable
//! faer sparse Cholesky solver: symbolic analysis (AMD ordering, elimination tree,
//! supernodal/simplicial structure) **once** per sparsity pattern, then numeric
//! refactorization (`LLᵀ`) for each new set of values — one per Newton step — with the
//! factor storage and workspace reused.
//!
//! The fill-reducing ordering is chosen by [`Ordering`]: faer's approximate minimum degree,
//! or the nested dissection of [`super::ordering`] handed to faer as a custom permutation.
//!
//! faer 0.24 API used: `faer::sparse::linalg::cholesky::factorize_symbolic_cholesky`,
//! `SymbolicCholesky::factorize_numeric_llt` (into caller-owned `L` values) and
//! `LltRef::solve_in_place_with_conj`.

use super::error::FemError;
use super::ordering::{Permutation, nested_dissection};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

/// Fill-reducing ordering of the symbolic analysis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Ordering {
    /// faer's approximate minimum degree: cheap, and good on small or irregular graphs.
    /// The default, as in [`SparseCholesky::analyze`].
    #[default]
    Amd,
    /// Nested dissection ([`super::ordering::nested_dissection`]): separators last, for
    /// large mesh graphs where the fill is governed by separator sizes.
    NestedDissection,
    /// Picks per pattern (see [`Ordering::resolve`]).
    Auto,
}

/// Smallest matrix order for which [`Ordering::Auto`] considers nested dissection: below
/// it any ordering factors in negligible time and AMD is the cheaper analysis.
pub const AUTO_ND_MIN_ORDER: usize = 1000;

/// Stored (upper-triangle, diagonal included) entries per column from which
/// [`Ordering::Auto`] picks nested dissection. The density tells the mesh dimension apart:
/// triangle meshes (P1 and P2) stay below it, tetrahedral meshes (P1 and P2) lie above it.
/// On tetrahedral meshes, whose minimum-degree fill grows fastest, the level-structure
/// dissection of [`super::ordering`] cuts the factor's size and factorization time by large
/// factors; on triangle meshes it saves little fill, the numeric factorization is no faster
/// and its analysis costs more than AMD's, so AMD stays.
pub const AUTO_ND_MIN_ENTRIES_PER_COLUMN: f64 = 7.0;

impl Ordering {
    /// The concrete ordering used for `pattern` ([`Amd`](Ordering::Amd) or
    /// [`NestedDissection`](Ordering::NestedDissection)); `Auto` picks nested dissection
    /// for patterns of at least [`AUTO_ND_MIN_ORDER`] columns with at least
    /// [`AUTO_ND_MIN_ENTRIES_PER_COLUMN`] entries per column, AMD otherwise.
    pub fn resolve(self, pattern: &CscPattern) -> Ordering {
        match self {
            Ordering::Auto => {
                let n = pattern.n();
                if n >= AUTO_ND_MIN_ORDER
                    && pattern.nnz() as f64 >= AUTO_ND_MIN_ENTRIES_PER_COLUMN * n as f64
                {
                    Ordering::NestedDissection
                } else {
                    Ordering::Amd
                }
            }
            o => o,
        }
    }
}

/// Sparsity pattern of a symmetric `n × n` matrix: the upper triangle (`row ≤ col`) in
/// compressed-column form with sorted row indices; the diagonal is always present.
#[derive(Clone, Debug)]
pub struct CscPattern {
    symbolic: SymbolicSparseColMat<usize>,
}

impl CscPattern {
    /// Pattern from column pointers and row indices (upper triangle, sorted, diagonal
    /// included). Errors if the arrays are inconsistent.
    pub fn new(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Result<CscPattern, FemError> {
        let bad = |m: String| FemError::Solver(format!("invalid CSC pattern: {m}"));
        if col_ptr.len() != n + 1 || col_ptr[0] != 0 || col_ptr[n] != row_idx.len() {
            return Err(bad("column pointer array".into()));
        }
        for j in 0..n {
            let (a, b) = (col_ptr[j], col_ptr[j + 1]);
            if b <= a || b > row_idx.len() {
                return Err(bad(format!("column {j} is empty or out of range")));
            }
            let col = &row_idx[a..b];
            if col.windows(2).any(|w| w[0] >= w[1]) || col[b - a - 1] != j {
                return Err(bad(format!(
                    "column {j}: rows not strictly increasing or no diagonal last"
                )));
            }
        }
        // Checked above; faer re-checks in debug builds.
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        Ok(CscPattern { symbolic })
    }

    /// Matrix order.
    pub fn n(&self) -> usize {
        self.symbolic.nrows()
    }
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }
    /// Column pointers.
    pub fn col_ptr(&self) -> &[usize] {
        self.symbolic.col_ptr()
    }
    /// Row indices.
    pub fn row_idx(&self) -> &[usize] {
        self.symbolic.row_idx()
    }
    /// Position of entry `(row, col)` (`row ≤ col`) in the value array.
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let (r, c) = if row <= col { (row, col) } else { (col, row) };
        if c >= self.n() {
            return None;
        }
        let a = self.col_ptr()[c];
        let b = self.col_ptr()[c + 1];
        self.row_idx()[a..b].binary_search(&r).ok().map(|k| a + k)
    }

    /// `y = A x` for the symmetric matrix with these `values` (upper triangle stored).
    pub fn sym_matvec(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        let (cp, ri) = (self.col_ptr(), self.row_idx());
        for j in 0..self.n() {
            for k in cp[j]..cp[j + 1] {
                let i = ri[k];
                let a = values[k];
                y[i] += a * x[j];
                if i != j {
                    y[j] += a * x[i];
                }
            }
        }
    }

    fn as_faer(&self) -> faer::sparse::SymbolicSparseColMatRef<'_, usize> {
        self.symbolic.as_ref()
    }
}

/// Reusable sparse Cholesky (`A = LLᵀ`) of symmetric positive-definite matrices with one
/// fixed [`CscPattern`]: [`analyze`](Self::analyze) once, then
/// [`factorize`](Self::factorize) for each new value array and
/// [`solve_in_place`](Self::solve_in_place) for each right-hand side.
pub struct SparseCholesky {
    pattern: CscPattern,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    work: MemBuffer,
    par: Par,
    ordering: Ordering,
    factorized: bool,
    n_factorizations: usize,
}

impl std::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("n", &self.pattern.n())
            .field("nnz_a", &self.pattern.nnz())
            .field("nnz_l", &self.l_values.len())
            .field("factorized", &self.factorized)
            .finish()
    }
}

impl SparseCholesky {
    /// Symbolic analysis of `pattern` ([`Ordering::Amd`] fill-reducing ordering +
    /// symbolic factor). `threads = 0` uses the rayon pool size, `1` runs sequentially.
    pub fn analyze(pattern: &CscPattern, threads: usize) -> Result<SparseCholesky, FemError> {
        SparseCholesky::analyze_with(pattern, threads, Ordering::Amd)
    }

    /// Symbolic analysis of `pattern` with the given fill-reducing `ordering`.
    pub fn analyze_with(
        pattern: &CscPattern,
        threads: usize,
        ordering: Ordering,
    ) -> Result<SparseCholesky, FemError> {
        if pattern.n() == 0 {
            return Err(FemError::NoFreeDofs);
        }
        let ordering = ordering.resolve(pattern);
        let perm: Option<Permutation> = match ordering {
            Ordering::NestedDissection => Some(nested_dissection(pattern)?),
            _ => None,
        };
        let faer_ordering = match &perm {
            // `Permutation` guarantees a bijection with its inverse, as faer requires.
            Some(p) => SymmetricOrdering::Custom(PermRef::new_checked(
                p.forward(),
                p.inverse(),
                pattern.n(),
            )),
            None => SymmetricOrdering::Amd,
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern.as_faer(),
            Side::Upper,
            faer_ordering,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| FemError::Solver(format!("symbolic Cholesky: {e:?}")))?;
        let par = if threads == 1 {
            Par::Seq
        } else {
            Par::rayon(threads)
        };
        let req = StackReq::or(
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
        );
        let work = MemBuffer::try_new(req)
            .map_err(|_| FemError::Solver("out of memory for Cholesky workspace".into()))?;
        let len = symbolic.len_val();
        let mut l_values = Vec::new();
        l_values
            .try_reserve_exact(len)
            .map_err(|_| FemError::Solver(format!("out of memory for {len} factor entries")))?;
        l_values.resize(len, 0.0);
        Ok(SparseCholesky {
            pattern: pattern.clone(),
            symbolic,
            l_values,
            work,
            par,
            ordering,
            factorized: false,
            n_factorizations: 0,
        })
    }

    /// Numeric factorization of the matrix with `values` on the analysed pattern (reuses the
    /// symbolic structure and the factor storage). Errors if the matrix is not numerically
    /// positive definite (e.g. a floating potential without any Dirichlet condition).
    pub fn factorize(&mut self, values: &[f64]) -> Result<(), FemError> {
        if values.len() != self.pattern.nnz() {
            return Err(FemError::Solver(format!(
                "value array has {} entries, pattern {}",
                values.len(),
                self.pattern.nnz()
            )));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(FemError::NonFinite("system matrix".into()));
        }
        self.factorized = false;
        let a = SparseColMatRef::new(self.pattern.as_faer(), values);
        let stack = MemStack::new(&mut self.work);
        self.symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                a,
                Side::Upper,
                LltRegularization::default(),
                self.par,
                stack,
                Default::default(),
            )
            .map_err(|e| {
                FemError::Factorization(format!(
                    "{e:?} (matrix not positive definite: is every connected part of the \
                     domain tied to a Dirichlet boundary?)"
                ))
            })?;
        self.factorized = true;
        self.n_factorizations += 1;
        Ok(())
    }

    /// Solve `A x = rhs` in place with the current factorization.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), FemError> {
        if !self.factorized {
            return Err(FemError::Solver(
                "solve before a successful factorization".into(),
            ));
        }
        let n = self.pattern.n();
        if rhs.len() != n {
            return Err(FemError::Solver(format!(
                "right-hand side has {} entries, matrix order {n}",
                rhs.len()
            )));
        }
        let llt = LltRef::<'_, usize, f64>::new(&self.symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.work);
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            self.par,
            stack,
        );
        if rhs.iter().any(|v| !v.is_finite()) {
            return Err(FemError::NonFinite("solution of the linear system".into()));
        }
        Ok(())
    }

    /// Matrix order.
    pub fn n(&self) -> usize {
        self.pattern.n()
    }
    /// Number of stored entries of the factor `L`.
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }
    /// The ordering used ([`Ordering::Auto`] resolved).
    pub fn ordering(&self) -> Ordering {
        self.ordering
    }
    /// Number of numeric factorizations done so far.
    pub fn n_factorizations(&self) -> usize {
        self.n_factorizations
    }
    /// The pattern this solver was analysed for.
    pub fn pattern(&self) -> &CscPattern {
        &self.pattern
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tridiagonal_solve_and_refactorize() {
        // 1-D Laplacian, n = 50, upper triangle.
        let n = 50;
        let mut cp = vec![0];
        let mut ri = Vec::new();
        for j in 0..n {
            if j > 0 {
                ri.push(j - 1);
            }
            ri.push(j);
            cp.push(ri.len());
        }
        let p = CscPattern::new(n, cp, ri).unwrap();
        let mut chol = SparseCholesky::analyze(&p, 1).unwrap();
        for scale in [1.0, 3.0] {
            let vals: Vec<f64> = (0..n)
                .flat_map(|j| {
                    if j > 0 {
                        vec![-scale, 2.0 * scale]
                    } else {
                        vec![2.0 * scale]
                    }
                })
                .collect();
            chol.factorize(&vals).unwrap();
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.1).sin()).collect();
            let mut b = vec![0.0; n];
            p.sym_matvec(&vals, &x, &mut b);
            chol.solve_in_place(&mut b).unwrap();
            for i in 0..n {
                assert!((b[i] - x[i]).abs() < 1e-12);
            }
        }
        assert_eq!(chol.n_factorizations(), 2);
        // Indefinite matrix is an error, not a panic.
        let vals: Vec<f64> = (0..n)
            .flat_map(|j| if j > 0 { vec![-1.0, -2.0] } else { vec![-2.0] })
            .collect();
        assert!(matches!(
            chol.factorize(&vals),
            Err(FemError::Factorization(_))
        ));
    }

    use crate::fem::ordering::tests::{grid_edges, pattern_of_edges};

    /// Graph Laplacian of `p` plus `shift` on the diagonal (SPD for `shift > 0`).
    fn shifted_laplacian(p: &CscPattern, shift: f64) -> Vec<f64> {
        let (cp, ri) = (p.col_ptr(), p.row_idx());
        let mut deg = vec![0.0; p.n()];
        for j in 0..p.n() {
            for &i in &ri[cp[j]..cp[j + 1]] {
                if i != j {
                    deg[i] += 1.0;
                    deg[j] += 1.0;
                }
            }
        }
        let mut v = vec![0.0; p.nnz()];
        for j in 0..p.n() {
            for k in cp[j]..cp[j + 1] {
                v[k] = if ri[k] == j { deg[j] + shift } else { -1.0 };
            }
        }
        v
    }

    fn solve_with(p: &CscPattern, vals: &[f64], b: &[f64], ord: Ordering) -> (Vec<f64>, usize) {
        let mut c = SparseCholesky::analyze_with(p, 1, ord).unwrap();
        assert_eq!(c.ordering(), ord);
        c.factorize(vals).unwrap();
        let mut x = b.to_vec();
        c.solve_in_place(&mut x).unwrap();
        (x, c.factor_nnz())
    }

    #[test]
    fn nested_dissection_solves_like_amd_on_grid_laplacians() {
        for (nx, ny, nz) in [(40, 30, 1), (12, 11, 10)] {
            let n = nx * ny * nz;
            let p = pattern_of_edges(n, &grid_edges(nx, ny, nz));
            let vals = shifted_laplacian(&p, 1e-2);
            let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
            let (xa, nnz_a) = solve_with(&p, &vals, &b, Ordering::Amd);
            let (xn, nnz_n) = solve_with(&p, &vals, &b, Ordering::NestedDissection);
            eprintln!("{nx}x{ny}x{nz}: factor nnz AMD {nnz_a}, ND {nnz_n}");
            let scale = xa.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!(
                    (xa[i] - xn[i]).abs() <= 1e-10 * scale,
                    "{i}: {} {}",
                    xa[i],
                    xn[i]
                );
            }
            let mut r = vec![0.0; n];
            p.sym_matvec(&vals, &xn, &mut r);
            for i in 0..n {
                assert!((r[i] - b[i]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn nested_dissection_fill_on_2d_and_3d_grids() {
        // Factor nnz of nested dissection over AMD on one grid's pattern.
        let ratio = |label: &str, n: usize, edges: &[(usize, usize)]| {
            let p = pattern_of_edges(n, edges);
            let amd = SparseCholesky::analyze_with(&p, 1, Ordering::Amd).unwrap();
            let nd = SparseCholesky::analyze_with(&p, 1, Ordering::NestedDissection).unwrap();
            let ratio = nd.factor_nnz() as f64 / amd.factor_nnz() as f64;
            eprintln!(
                "{label}: factor nnz AMD {}, ND {}, ratio {ratio:.3}",
                amd.factor_nnz(),
                nd.factor_nnz()
            );
            ratio
        };
        // Observed 0.88; a regression of the separators (or an inverted permutation
        // convention) shows up as a ratio near or above 1.
        let r2 = ratio("100x100", 10_000, &grid_edges(100, 100, 1));
        assert!(r2 <= 0.95, "ND/AMD factor nnz {r2} on the 100² grid");
        // Observed 0.65: in 3-D the separators' advantage over minimum degree is larger.
        let r3 = ratio("20^3", 8000, &grid_edges(20, 20, 20));
        assert!(r3 <= 0.75, "ND/AMD factor nnz {r3} on the 20³ grid");
    }

    #[test]
    fn auto_picks_nested_dissection_for_3d_element_densities_only() {
        // Triangle-like (5-point grid) → AMD; a 27-point 3-D stencil (tetrahedral-mesh
        // density) → nested dissection; small → AMD.
        let p2 = pattern_of_edges(10_000, &grid_edges(100, 100, 1));
        assert_eq!(Ordering::Auto.resolve(&p2), Ordering::Amd);
        let m = 12;
        let id = |i: usize, j: usize, k: usize| i + m * (j + m * k);
        let mut e = Vec::new();
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    // Neighbours at Chebyshev distance 1 (each pair once; duplicates
                    // would be merged anyway).
                    for dk in 0..=2 {
                        for dj in 0..=2 {
                            for di in 0..=2 {
                                let (a, b, c) = (i + di, j + dj, k + dk);
                                if (1..=m).contains(&a)
                                    && (1..=m).contains(&b)
                                    && (1..=m).contains(&c)
                                {
                                    e.push((id(i, j, k), id(a - 1, b - 1, c - 1)));
                                }
                            }
                        }
                    }
                }
            }
        }
        let p3 = pattern_of_edges(m * m * m, &e);
        assert!(p3.nnz() as f64 >= AUTO_ND_MIN_ENTRIES_PER_COLUMN * p3.n() as f64);
        assert_eq!(Ordering::Auto.resolve(&p3), Ordering::NestedDissection);
        let c = SparseCholesky::analyze_with(&p3, 1, Ordering::Auto).unwrap();
        assert_eq!(c.ordering(), Ordering::NestedDissection);
        let small = pattern_of_edges(
            500,
            &e.iter()
                .filter(|&&(a, b)| a.max(b) < 500)
                .copied()
                .collect::<Vec<_>>(),
        );
        assert_eq!(Ordering::Auto.resolve(&small), Ordering::Amd);
    }
}
