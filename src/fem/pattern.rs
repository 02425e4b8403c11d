//! Sparsity pattern of a finite-element Jacobian on the free DOFs, the element → pattern
//! scatter map, and the parallel element loop that assembles residual and Jacobian through
//! it; shared by the 2-D and 3-D discretizations.

use super::error::FemError;
use super::sparse::CscPattern;
use rayon::prelude::*;

/// Elements per parallel work item.
const CHUNK: usize = 1024;

/// Work items evaluated before their results are scattered (bounds the buffer).
const BATCH: usize = 64;

/// Stored local Jacobian entries of an element with `nl` DOFs (upper triangle incl. diagonal).
pub const fn n_upper(nl: usize) -> usize {
    nl * (nl + 1) / 2
}

/// Assemble the residual on the free DOFs and, when `values` is given, the Jacobian values on
/// the pattern of [`element_pattern`] (its `free_index` and scatter map), from an element
/// kernel evaluated in parallel.
///
/// `kernel(e, want_k, ke, re)` fills the element's upper-triangle Jacobian `ke`
/// ([`n_upper`]`(nl)` entries, row-major, when `want_k`) and residual `re` (`nl` entries) and
/// returns false when a non-finite value appeared; the first such element is the `Err`.
/// Scattering is serial in element order, so the result does not depend on the thread count.
pub fn assemble_elements<'a, D, K>(
    ne: usize,
    nl: usize,
    (free_index, scatter): (&[usize], &[u32]),
    element_dofs: D,
    kernel: K,
    residual: &mut [f64],
    mut values: Option<&mut [f64]>,
) -> Result<(), usize>
where
    D: Fn(usize) -> &'a [usize] + Sync,
    K: Fn(usize, bool, &mut [f64], &mut [f64]) -> bool + Sync,
{
    let nu_ = n_upper(nl);
    residual.iter_mut().for_each(|r| *r = 0.0);
    if let Some(v) = values.as_deref_mut() {
        v.iter_mut().for_each(|x| *x = 0.0);
    }
    let want_k = values.is_some();
    let per_chunk = CHUNK * (nu_ + nl);
    let mut buf = vec![0.0; BATCH * per_chunk];
    let n_chunks = ne.div_ceil(CHUNK);
    let mut c0 = 0;
    while c0 < n_chunks {
        let c1 = (c0 + BATCH).min(n_chunks);
        let bad: Option<usize> = buf[..(c1 - c0) * per_chunk]
            .par_chunks_mut(per_chunk)
            .enumerate()
            .map(|(k, out)| {
                let c = c0 + k;
                let (e0, e1) = (c * CHUNK, ((c + 1) * CHUNK).min(ne));
                for e in e0..e1 {
                    let o = (e - e0) * (nu_ + nl);
                    let (ke, re) = out[o..o + nu_ + nl].split_at_mut(nu_);
                    if !kernel(e, want_k, ke, re) {
                        return Some(e);
                    }
                }
                None
            })
            .reduce(|| None, |a, b| a.or(b));
        if let Some(e) = bad {
            return Err(e);
        }
        for c in c0..c1 {
            let out = &buf[(c - c0) * per_chunk..];
            let (e0, e1) = (c * CHUNK, ((c + 1) * CHUNK).min(ne));
            for e in e0..e1 {
                let o = (e - e0) * (nu_ + nl);
                let dofs = element_dofs(e);
                for a in 0..nl {
                    let f = free_index[dofs[a]];
                    if f != usize::MAX {
                        residual[f] += out[o + nu_ + a];
                    }
                }
                if let Some(v) = values.as_deref_mut() {
                    let sc = &scatter[e * nu_..(e + 1) * nu_];
                    for m in 0..nu_ {
                        let p = sc[m];
                        if p != u32::MAX {
                            v[p as usize] += out[o + m];
                        }
                    }
                }
            }
        }
        c0 = c1;
    }
    Ok(())
}

/// Upper-triangle CSC pattern of the Jacobian of `ne` elements with `nl` local DOFs each
/// (`element_dofs(e)`, global DOF indices), restricted to the free DOFs (`free_index[d]` is
/// the free index of DOF `d`, `usize::MAX` when fixed; `nf` free DOFs), and the scatter map:
/// for element `e`, local pair `(a, b ≥ a)` in row-major upper-triangle order, the position in
/// the pattern's values (`u32::MAX` when either DOF is fixed).
pub fn element_pattern<'a, F>(
    nf: usize,
    ne: usize,
    nl: usize,
    free_index: &[usize],
    element_dofs: F,
) -> Result<(CscPattern, Vec<u32>), FemError>
where
    F: Fn(usize) -> &'a [usize] + Sync,
{
    // Free DOF → elements (CSR).
    let mut cnt = vec![0usize; nf + 1];
    for e in 0..ne {
        for &d in element_dofs(e) {
            let f = free_index[d];
            if f != usize::MAX {
                cnt[f + 1] += 1;
            }
        }
    }
    for i in 0..nf {
        cnt[i + 1] += cnt[i];
    }
    let mut fill = cnt.clone();
    let mut adj = vec![0u32; cnt[nf]];
    for e in 0..ne {
        for &d in element_dofs(e) {
            let f = free_index[d];
            if f != usize::MAX {
                adj[fill[f]] = e as u32;
                fill[f] += 1;
            }
        }
    }
    // Columns in parallel chunks: rows ≤ col among the free DOFs of adjacent elements.
    let chunks: Vec<(Vec<usize>, Vec<usize>)> = (0..nf.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (j0, j1) = (c * CHUNK, ((c + 1) * CHUNK).min(nf));
            let mut lens = Vec::with_capacity(j1 - j0);
            let mut rows = Vec::new();
            let mut tmp = Vec::new();
            for j in j0..j1 {
                tmp.clear();
                for &e in &adj[cnt[j]..cnt[j + 1]] {
                    for &d in element_dofs(e as usize) {
                        let f = free_index[d];
                        if f <= j {
                            tmp.push(f);
                        }
                    }
                }
                tmp.sort_unstable();
                tmp.dedup();
                lens.push(tmp.len());
                rows.extend_from_slice(&tmp);
            }
            (lens, rows)
        })
        .collect();
    let mut col_ptr = Vec::with_capacity(nf + 1);
    col_ptr.push(0usize);
    let total: usize = chunks.iter().map(|c| c.1.len()).sum();
    if total >= u32::MAX as usize {
        return Err(FemError::Solver(format!(
            "{total} matrix entries exceed the 32-bit scatter map"
        )));
    }
    let mut row_idx = Vec::with_capacity(total);
    for (lens, rows) in chunks {
        for l in lens {
            let last = *col_ptr.last().unwrap_or(&0);
            col_ptr.push(last + l);
        }
        row_idx.extend_from_slice(&rows);
    }
    let pattern = CscPattern::new(nf, col_ptr, row_idx)?;
    // Scatter map.
    let nu_ = n_upper(nl);
    let mut scatter = vec![u32::MAX; ne * nu_];
    scatter
        .par_chunks_mut(nu_ * CHUNK)
        .enumerate()
        .for_each(|(c, out)| {
            for (k, slot) in out.chunks_mut(nu_).enumerate() {
                let dofs = element_dofs(c * CHUNK + k);
                let mut m = 0;
                for a in 0..nl {
                    for b in a..nl {
                        let (fa, fb) = (free_index[dofs[a]], free_index[dofs[b]]);
                        if fa != usize::MAX && fb != usize::MAX {
                            slot[m] = pattern.position(fa, fb).map_or(u32::MAX, |p| p as u32);
                        }
                        m += 1;
                    }
                }
            }
        });
    Ok((pattern, scatter))
}
