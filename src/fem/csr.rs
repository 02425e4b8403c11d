//! General sparse matrices in compressed-row form for the iterative solvers: products with
//! vectors (rayon over row blocks), transposes and sparse–sparse products (Gustavson's
//! row-by-row algorithm), and conversion to and from the symmetric upper-triangle
//! [`CscPattern`] storage that assembly produces.
//!
//! Column indices are `u32` (half the memory of `usize` on the largest matrices); orders
//! above `u32::MAX` are refused when a matrix is built.

use super::error::FemError;
use super::sparse::CscPattern;
use rayon::prelude::*;

/// Rows per parallel task of products; below this a product runs on one thread.
const ROW_BLOCK: usize = 4096;

/// A sparse `n_rows × n_cols` matrix in compressed-row form, column indices sorted in each
/// row.
#[derive(Clone, Debug, PartialEq)]
pub struct CsrMatrix {
    n_cols: usize,
    row_ptr: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
}

/// Positions of one upper-triangle entry in the full symmetric [`CsrMatrix`]: the entry
/// `(i, j)` and, off the diagonal, its mirror `(j, i)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Mirror {
    upper: usize,
    lower: usize,
}

/// The full symmetric matrix of an upper-triangle [`CscPattern`] and the map that refreshes
/// its values from a new value array on the same pattern (Newton steps).
#[derive(Clone, Debug)]
pub struct SymmetricCsr {
    matrix: CsrMatrix,
    map: Vec<Mirror>,
}

impl SymmetricCsr {
    /// Full matrix from the upper triangle `pattern` with `values`.
    pub fn new(pattern: &CscPattern, values: &[f64]) -> Result<SymmetricCsr, FemError> {
        let n = pattern.n();
        check_order(n)?;
        check_len(values.len(), pattern.nnz(), "value array")?;
        let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
        // Row i of the full matrix: column i's upper entries (rows < i are (r, i) → row r),
        // so count per row first.
        let mut count = vec![0usize; n];
        for j in 0..n {
            for &i in &ri[cp[j]..cp[j + 1]] {
                count[i] += 1;
                if i != j {
                    count[j] += 1;
                }
            }
        }
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        for c in &count {
            row_ptr.push(row_ptr.last().copied().unwrap_or(0) + c);
        }
        let nnz = row_ptr[n];
        let mut col = vec![0u32; nnz];
        let mut next: Vec<usize> = row_ptr[..n].to_vec();
        let mut map = Vec::with_capacity(pattern.nnz());
        // Processing the columns in order fills every row sorted: row j first receives the
        // mirrors (j, r), r < j, of column j, then its diagonal, then (j, j') for j' > j.
        for j in 0..n {
            for &i in &ri[cp[j]..cp[j + 1]] {
                let upper = next[i];
                col[upper] = j as u32;
                next[i] += 1;
                let lower = if i != j {
                    let p = next[j];
                    col[p] = i as u32;
                    next[j] += 1;
                    p
                } else {
                    upper
                };
                map.push(Mirror { upper, lower });
            }
        }
        let mut s = SymmetricCsr {
            matrix: CsrMatrix {
                n_cols: n,
                row_ptr,
                col,
                val: vec![0.0; nnz],
            },
            map,
        };
        s.refresh(values)?;
        Ok(s)
    }

    /// Take new `values` on the same upper-triangle pattern.
    pub fn refresh(&mut self, values: &[f64]) -> Result<(), FemError> {
        check_len(values.len(), self.map.len(), "value array")?;
        for (m, &v) in self.map.iter().zip(values) {
            self.matrix.val[m.upper] = v;
            self.matrix.val[m.lower] = v;
        }
        Ok(())
    }

    /// The full matrix.
    pub fn matrix(&self) -> &CsrMatrix {
        &self.matrix
    }

    /// Bytes held (the matrix and the refresh map).
    pub fn bytes(&self) -> usize {
        self.matrix.bytes() + self.map.len() * std::mem::size_of::<Mirror>()
    }
}

fn check_order(n: usize) -> Result<(), FemError> {
    if n > u32::MAX as usize {
        return Err(FemError::Solver(format!(
            "matrix order {n} exceeds the iterative solvers' limit {}",
            u32::MAX
        )));
    }
    Ok(())
}

fn check_len(got: usize, want: usize, what: &str) -> Result<(), FemError> {
    if got != want {
        return Err(FemError::Solver(format!(
            "{what} has {got} entries, expected {want}"
        )));
    }
    Ok(())
}

impl CsrMatrix {
    /// Matrix from triplets `(row, col, value)`; duplicates are summed. Errors on an index
    /// out of range or an order above `u32::MAX`.
    pub fn from_triplets(
        n_rows: usize,
        n_cols: usize,
        triplets: &[(usize, usize, f64)],
    ) -> Result<CsrMatrix, FemError> {
        check_order(n_rows.max(n_cols))?;
        let mut count = vec![0usize; n_rows];
        for &(r, c, _) in triplets {
            if r >= n_rows || c >= n_cols {
                return Err(FemError::Solver(format!(
                    "triplet ({r}, {c}) outside a {n_rows} × {n_cols} matrix"
                )));
            }
            count[r] += 1;
        }
        let mut row_ptr = vec![0usize; n_rows + 1];
        for r in 0..n_rows {
            row_ptr[r + 1] = row_ptr[r] + count[r];
        }
        let mut next = row_ptr[..n_rows].to_vec();
        let mut col = vec![0u32; triplets.len()];
        let mut val = vec![0.0; triplets.len()];
        for &(r, c, v) in triplets {
            col[next[r]] = c as u32;
            val[next[r]] = v;
            next[r] += 1;
        }
        let mut m = CsrMatrix {
            n_cols,
            row_ptr,
            col,
            val,
        };
        m.sort_rows();
        m.sum_duplicates();
        Ok(m)
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.row_ptr.len() - 1
    }
    /// Number of columns.
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.val.len()
    }
    /// Bytes held by the arrays.
    pub fn bytes(&self) -> usize {
        self.row_ptr.len() * 8 + self.col.len() * 4 + self.val.len() * 8
    }

    /// Columns and values of row `r`.
    pub fn row(&self, r: usize) -> (&[u32], &[f64]) {
        let (a, b) = (self.row_ptr[r], self.row_ptr[r + 1]);
        (&self.col[a..b], &self.val[a..b])
    }

    /// Position of entry `(r, c)` in the value array.
    fn position(&self, r: usize, c: usize) -> Option<usize> {
        let (a, b) = (self.row_ptr[r], self.row_ptr[r + 1]);
        self.col[a..b]
            .binary_search(&(c as u32))
            .ok()
            .map(|k| a + k)
    }

    /// The diagonal (0 where no entry is stored).
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n_rows())
            .map(|r| self.position(r, r).map_or(0.0, |p| self.val[p]))
            .collect()
    }

    /// `y = A x`.
    pub fn matvec(&self, x: &[f64], y: &mut [f64]) {
        debug_assert_eq!(x.len(), self.n_cols);
        debug_assert_eq!(y.len(), self.n_rows());
        let row = |(r, out): (usize, &mut f64)| {
            let (a, b) = (self.row_ptr[r], self.row_ptr[r + 1]);
            let mut s = 0.0;
            for k in a..b {
                s += self.val[k] * x[self.col[k] as usize];
            }
            *out = s;
        };
        if y.len() < ROW_BLOCK {
            y.iter_mut().enumerate().for_each(|(r, o)| row((r, o)));
        } else {
            y.par_iter_mut()
                .enumerate()
                .with_min_len(ROW_BLOCK)
                .for_each(row);
        }
    }

    /// `y = b − A x` (the residual).
    pub fn residual(&self, b: &[f64], x: &[f64], y: &mut [f64]) {
        self.matvec(x, y);
        for (yi, bi) in y.iter_mut().zip(b) {
            *yi = bi - *yi;
        }
    }

    /// The transpose.
    pub fn transpose(&self) -> CsrMatrix {
        let (nr, nc) = (self.n_rows(), self.n_cols);
        let mut count = vec![0usize; nc];
        for &c in &self.col {
            count[c as usize] += 1;
        }
        let mut row_ptr = vec![0usize; nc + 1];
        for c in 0..nc {
            row_ptr[c + 1] = row_ptr[c] + count[c];
        }
        let mut next = row_ptr[..nc].to_vec();
        let mut col = vec![0u32; self.nnz()];
        let mut val = vec![0.0; self.nnz()];
        for r in 0..nr {
            let (a, b) = (self.row_ptr[r], self.row_ptr[r + 1]);
            for k in a..b {
                let c = self.col[k] as usize;
                col[next[c]] = r as u32;
                val[next[c]] = self.val[k];
                next[c] += 1;
            }
        }
        // Rows visited in increasing order: columns come out sorted.
        CsrMatrix {
            n_cols: nr,
            row_ptr,
            col,
            val,
        }
    }

    /// The product `A B` (Gustavson: one dense accumulator per task, rows in parallel
    /// blocks). Explicit zeros from cancellation are kept so that the structure depends only
    /// on the operands' structures.
    pub fn matmul(&self, b: &CsrMatrix) -> Result<CsrMatrix, FemError> {
        if self.n_cols != b.n_rows() {
            return Err(FemError::Solver(format!(
                "product of a {}×{} and a {}×{} matrix",
                self.n_rows(),
                self.n_cols,
                b.n_rows(),
                b.n_cols
            )));
        }
        let nr = self.n_rows();
        let nc = b.n_cols;
        let blocks: Vec<(usize, usize)> = (0..nr)
            .step_by(ROW_BLOCK)
            .map(|s| (s, (s + ROW_BLOCK).min(nr)))
            .collect();
        let parts: Vec<(Vec<usize>, Vec<u32>, Vec<f64>)> = blocks
            .par_iter()
            .map_init(
                || (vec![usize::MAX; nc], Vec::<u32>::new()),
                |(marker, touched), &(s, e)| {
                    let mut lens = Vec::with_capacity(e - s);
                    let mut cols = Vec::new();
                    let mut vals = Vec::new();
                    for r in s..e {
                        let start = cols.len();
                        touched.clear();
                        let (ac, av) = self.row(r);
                        for (&k, &a) in ac.iter().zip(av) {
                            let (bc, bv) = b.row(k as usize);
                            for (&c, &v) in bc.iter().zip(bv) {
                                let c = c as usize;
                                if marker[c] == usize::MAX {
                                    marker[c] = cols.len();
                                    cols.push(c as u32);
                                    vals.push(a * v);
                                    touched.push(c as u32);
                                } else {
                                    vals[marker[c]] += a * v;
                                }
                            }
                        }
                        for &c in touched.iter() {
                            marker[c as usize] = usize::MAX;
                        }
                        sort_pairs(&mut cols[start..], &mut vals[start..]);
                        lens.push(cols.len() - start);
                    }
                    (lens, cols, vals)
                },
            )
            .collect();
        let nnz: usize = parts.iter().map(|p| p.1.len()).sum();
        let mut row_ptr = Vec::with_capacity(nr + 1);
        row_ptr.push(0);
        let mut col = Vec::with_capacity(nnz);
        let mut val = Vec::with_capacity(nnz);
        for (lens, c, v) in parts {
            for l in lens {
                row_ptr.push(row_ptr.last().copied().unwrap_or(0) + l);
            }
            col.extend_from_slice(&c);
            val.extend_from_slice(&v);
        }
        Ok(CsrMatrix {
            n_cols: nc,
            row_ptr,
            col,
            val,
        })
    }

    /// The upper triangle of this (square, symmetric) matrix as a [`CscPattern`] and its
    /// values, for a direct factorization. Errors if a diagonal entry is missing.
    pub fn to_symmetric_upper(&self) -> Result<(CscPattern, Vec<f64>), FemError> {
        let n = self.n_rows();
        // Column j of the upper triangle = row j's entries with column ≤ j (symmetry).
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for j in 0..n {
            let (c, v) = self.row(j);
            for (&i, &x) in c.iter().zip(v) {
                if i as usize <= j {
                    row_idx.push(i as usize);
                    values.push(x);
                }
            }
            col_ptr.push(row_idx.len());
        }
        Ok((CscPattern::new(n, col_ptr, row_idx)?, values))
    }

    /// Scale row `r` by `s[r]` in place (`A ← diag(s) A`).
    pub fn scale_rows(&mut self, s: &[f64]) {
        for (r, sr) in s.iter().enumerate() {
            let (a, b) = (self.row_ptr[r], self.row_ptr[r + 1]);
            self.val[a..b].iter_mut().for_each(|v| *v *= sr);
        }
    }

    /// `A − B` for matrices of equal shape (union of the structures).
    pub fn sub(&self, b: &CsrMatrix) -> Result<CsrMatrix, FemError> {
        if self.n_rows() != b.n_rows() || self.n_cols != b.n_cols {
            return Err(FemError::Solver(
                "difference of matrices of unequal shape".into(),
            ));
        }
        let mut row_ptr = Vec::with_capacity(self.n_rows() + 1);
        row_ptr.push(0);
        let mut col = Vec::with_capacity(self.nnz() + b.nnz());
        let mut val = Vec::with_capacity(self.nnz() + b.nnz());
        for r in 0..self.n_rows() {
            let (ac, av) = self.row(r);
            let (bc, bv) = b.row(r);
            let (mut i, mut j) = (0, 0);
            while i < ac.len() || j < bc.len() {
                let take_a = j >= bc.len() || (i < ac.len() && ac[i] < bc[j]);
                let take_b = i >= ac.len() || (j < bc.len() && bc[j] < ac[i]);
                if take_a {
                    col.push(ac[i]);
                    val.push(av[i]);
                    i += 1;
                } else if take_b {
                    col.push(bc[j]);
                    val.push(-bv[j]);
                    j += 1;
                } else {
                    col.push(ac[i]);
                    val.push(av[i] - bv[j]);
                    i += 1;
                    j += 1;
                }
            }
            row_ptr.push(col.len());
        }
        Ok(CsrMatrix {
            n_cols: self.n_cols,
            row_ptr,
            col,
            val,
        })
    }

    fn sort_rows(&mut self) {
        for r in 0..self.n_rows() {
            let (a, b) = (self.row_ptr[r], self.row_ptr[r + 1]);
            sort_pairs(&mut self.col[a..b], &mut self.val[a..b]);
        }
    }

    fn sum_duplicates(&mut self) {
        let mut row_ptr = Vec::with_capacity(self.row_ptr.len());
        row_ptr.push(0);
        let mut w = 0;
        for r in 0..self.n_rows() {
            let (a, b) = (self.row_ptr[r], self.row_ptr[r + 1]);
            let row_start = w;
            for k in a..b {
                if w > row_start && self.col[w - 1] == self.col[k] {
                    self.val[w - 1] += self.val[k];
                } else {
                    self.col[w] = self.col[k];
                    self.val[w] = self.val[k];
                    w += 1;
                }
            }
            row_ptr.push(w);
        }
        self.col.truncate(w);
        self.val.truncate(w);
        self.row_ptr = row_ptr;
    }
}

/// Sort `cols` ascending, permuting `vals` alongside (rows are short: insertion sort).
fn sort_pairs(cols: &mut [u32], vals: &mut [f64]) {
    for i in 1..cols.len() {
        let (c, v) = (cols[i], vals[i]);
        let mut j = i;
        while j > 0 && cols[j - 1] > c {
            cols[j] = cols[j - 1];
            vals[j] = vals[j - 1];
            j -= 1;
        }
        cols[j] = c;
        vals[j] = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense(m: &CsrMatrix) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; m.n_cols()]; m.n_rows()];
        for (r, row) in d.iter_mut().enumerate() {
            let (c, v) = m.row(r);
            for (&c, &v) in c.iter().zip(v) {
                row[c as usize] += v;
            }
        }
        d
    }

    fn sample(n_rows: usize, n_cols: usize, seed: u64) -> CsrMatrix {
        let mut s = seed;
        let mut t = Vec::new();
        for r in 0..n_rows {
            for _ in 0..4 {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let c = (s >> 33) as usize % n_cols;
                t.push((r, c, ((s >> 11) % 1000) as f64 / 100.0 - 5.0));
            }
        }
        CsrMatrix::from_triplets(n_rows, n_cols, &t).unwrap()
    }

    #[test]
    fn product_transpose_and_matvec_match_dense_arithmetic() {
        let a = sample(37, 23, 1);
        let b = sample(23, 41, 2);
        let (da, db) = (dense(&a), dense(&b));
        let ab = dense(&a.matmul(&b).unwrap());
        for r in 0..37 {
            for c in 0..41 {
                let want: f64 = (0..23).map(|k| da[r][k] * db[k][c]).sum();
                assert!((ab[r][c] - want).abs() < 1e-12, "({r},{c})");
            }
        }
        let at = dense(&a.transpose());
        for r in 0..37 {
            for c in 0..23 {
                assert_eq!(at[c][r], da[r][c]);
            }
        }
        let x: Vec<f64> = (0..23).map(|i| (i as f64).sin()).collect();
        let mut y = vec![0.0; 37];
        a.matvec(&x, &mut y);
        let mut yt = vec![0.0; 23];
        a.transpose().matvec(&y, &mut yt);
        for r in 0..37 {
            let want: f64 = (0..23).map(|k| da[r][k] * x[k]).sum();
            assert!((y[r] - want).abs() < 1e-12);
        }
        for c in 0..23 {
            let want: f64 = (0..37).map(|r| da[r][c] * y[r]).sum();
            assert!((yt[c] - want).abs() < 1e-10);
        }
        let d = dense(&a.sub(&a).unwrap());
        assert!(d.iter().flatten().all(|&v| v == 0.0));
    }

    #[test]
    fn symmetric_storage_round_trips_and_refreshes() {
        // Upper triangle of a 5×5 symmetric matrix with a few off-diagonals.
        let cp = vec![0, 1, 3, 4, 7, 9];
        let ri = vec![0, 0, 1, 2, 0, 2, 3, 1, 4];
        let p = CscPattern::new(5, cp, ri).unwrap();
        let v: Vec<f64> = (1..=9).map(|k| k as f64).collect();
        let mut s = SymmetricCsr::new(&p, &v).unwrap();
        let d = dense(s.matrix());
        for (r, row) in d.iter().enumerate() {
            for (c, x) in row.iter().enumerate() {
                assert_eq!(*x, d[c][r]);
            }
        }
        let x: Vec<f64> = (0..5).map(|i| 1.0 + i as f64).collect();
        let (mut y1, mut y2) = (vec![0.0; 5], vec![0.0; 5]);
        p.sym_matvec(&v, &x, &mut y1);
        s.matrix().matvec(&x, &mut y2);
        assert_eq!(y1, y2);
        let (p2, v2) = s.matrix().to_symmetric_upper().unwrap();
        assert_eq!(p2.col_ptr(), p.col_ptr());
        assert_eq!(v2, v);
        let w: Vec<f64> = v.iter().map(|x| -x).collect();
        s.refresh(&w).unwrap();
        s.matrix().matvec(&x, &mut y2);
        assert!(y1.iter().zip(&y2).all(|(a, b)| *a == -*b));
    }
}
