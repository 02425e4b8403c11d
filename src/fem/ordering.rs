//! Nested-dissection fill-reducing ordering of a symmetric sparsity pattern, for the direct
//! Cholesky path ([`super::sparse::SparseCholesky`]).
//!
//! Why: minimum-degree orderings (faer's AMD) are local and greedy; on 2-D and especially
//! 3-D finite-element meshes a dissection ordering bounds the fill by the size of the
//! separators (`O(n log n)` in 2-D, `O(n^{4/3})` in 3-D for well-shaped meshes) and gives
//! a balanced elimination tree, which the supernodal factorization can also run in
//! parallel.
//!
//! Method: automatic nested dissection by level structures — A. George, "Nested dissection
//! of a regular finite element mesh", SIAM J. Numer. Anal. 10 (1973) 345–363; A. George and
//! J. W. H. Liu, "An automatic nested dissection algorithm for irregular finite element
//! problems", SIAM J. Numer. Anal. 15 (1978) 1053–1069; A. George and J. W. H. Liu,
//! *Computer Solution of Large Sparse Positive Definite Systems* (Prentice-Hall, 1981),
//! ch. 8. For each connected part: a pseudo-peripheral vertex (Gibbs–Poole–Stockmeyer
//! sweeps) and the far end of its level structure as two roots; for each rooted level
//! structure, the level minimizing separator size over the product of the side sizes, with
//! separator vertices that have no neighbour on the far side moved off the separator
//! (trimming); the better of the two separators numbered last, the two sides dissected in
//! turn. Parts of at most [`LEAF_SIZE`] vertices are ordered by exact
//! minimum degree on their own subgraph (bit-set elimination graph). Disconnected parts
//! are dissected independently (no separator between them).
//!
//! Work bounds: every BFS is over the current part only, the pseudo-peripheral search is
//! limited to [`MAX_SWEEPS`] sweeps, the work list is popped at most `2n + 1` times (each
//! pop numbers at least one vertex or splits a disconnected part into connected ones), and
//! a global edge-visit budget (a constant times `nnz · log₂ n`) makes pathological graphs
//! whose level structures never balance fall back to numbering the remaining parts as
//! they are, so the ordering cost stays near `O(nnz log n)` on every input.

use super::error::FemError;
use super::sparse::CscPattern;

/// Parts with at most this many vertices are not dissected further but ordered by minimum
/// degree on their subgraph (one machine word per vertex holds its elimination-graph row).
pub const LEAF_SIZE: usize = 64;

/// Gibbs–Poole–Stockmeyer sweeps for the pseudo-peripheral root of each part. The
/// eccentricity rarely grows after two or three; the bound keeps the cost per part a small
/// multiple of one BFS.
pub const MAX_SWEEPS: usize = 4;

/// Edge visits allowed per `nnz · (log₂ n + 1)` before the remaining parts are numbered as
/// they are (see the module notes): generous for meshes, which need about a dozen.
const WORK_FACTOR: usize = 48;

/// A permutation of `0..n` with its inverse, in faer's convention: `forward[k]` is the
/// original index placed at position `k` (the `k`-th eliminated), `inverse[i]` the
/// position of original index `i`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Permutation {
    forward: Vec<usize>,
    inverse: Vec<usize>,
}

impl Permutation {
    /// Permutation from its forward array; errors unless it is a bijection of `0..n`.
    pub fn from_forward(forward: Vec<usize>) -> Result<Permutation, FemError> {
        let n = forward.len();
        let mut inverse = vec![usize::MAX; n];
        for (k, &i) in forward.iter().enumerate() {
            if i >= n || inverse[i] != usize::MAX {
                return Err(FemError::Solver(format!(
                    "not a permutation: entry {k} is {i} (n = {n}, out of range or repeated)"
                )));
            }
            inverse[i] = k;
        }
        Ok(Permutation { forward, inverse })
    }
    /// Order `n`.
    pub fn len(&self) -> usize {
        self.forward.len()
    }
    /// Whether `n = 0`.
    pub fn is_empty(&self) -> bool {
        self.forward.is_empty()
    }
    /// `forward[k]`: the original index at position `k`.
    pub fn forward(&self) -> &[usize] {
        &self.forward
    }
    /// `inverse[i]`: the position of original index `i`.
    pub fn inverse(&self) -> &[usize] {
        &self.inverse
    }
}

/// Adjacency of the symmetric pattern without the diagonal, both triangles, compressed rows.
struct Graph {
    xadj: Vec<usize>,
    adj: Vec<usize>,
}

impl Graph {
    fn of(pattern: &CscPattern) -> Graph {
        let n = pattern.n();
        let (cp, ri) = (pattern.col_ptr(), pattern.row_idx());
        let mut deg = vec![0usize; n + 1];
        for j in 0..n {
            for &i in &ri[cp[j]..cp[j + 1]] {
                if i != j {
                    deg[i] += 1;
                    deg[j] += 1;
                }
            }
        }
        let mut xadj = vec![0usize; n + 1];
        for v in 0..n {
            xadj[v + 1] = xadj[v] + deg[v];
        }
        let mut fill = xadj[..n].to_vec();
        let mut adj = vec![0usize; xadj[n]];
        for j in 0..n {
            for &i in &ri[cp[j]..cp[j + 1]] {
                if i != j {
                    adj[fill[i]] = j;
                    fill[i] += 1;
                    adj[fill[j]] = i;
                    fill[j] += 1;
                }
            }
        }
        Graph { xadj, adj }
    }
    fn neighbours(&self, v: usize) -> &[usize] {
        &self.adj[self.xadj[v]..self.xadj[v + 1]]
    }
}

/// A part still to be ordered: its vertices take positions `first..first + vertices.len()`.
struct Part {
    vertices: Vec<usize>,
    first: usize,
}

/// Scratch shared by all parts (each array of length `n`).
struct Work<'g> {
    g: &'g Graph,
    /// `part_id[v]`: the id of the part `v` currently belongs to (membership test).
    part_id: Vec<usize>,
    /// `seen[v] == stamp`: visited by the current BFS.
    seen: Vec<usize>,
    /// BFS level of `v` in the current level structure.
    level: Vec<usize>,
    /// Local index of `v` inside a leaf.
    local: Vec<usize>,
    stamp: usize,
    next_id: usize,
    /// Remaining edge visits (see [`WORK_FACTOR`]).
    budget: usize,
    /// Output: `position[v]`.
    position: Vec<usize>,
}

impl Work<'_> {
    fn new_stamp(&mut self) -> usize {
        self.stamp += 1;
        self.stamp
    }

    /// Level structure of the part `id` rooted at `root`: vertices in BFS order, level
    /// boundaries (`levels[k]..levels[k + 1]` is level `k`). Sets `level[v]`.
    fn bfs(&mut self, root: usize, id: usize) -> (Vec<usize>, Vec<usize>) {
        let stamp = self.new_stamp();
        let mut order = vec![root];
        let mut levels = vec![0usize];
        self.seen[root] = stamp;
        self.level[root] = 0;
        let mut head = 0;
        let mut level_end = 1;
        let mut depth = 0;
        // Each vertex of the part enters `order` once: at most |part| iterations.
        while head < order.len() {
            if head == level_end {
                levels.push(head);
                level_end = order.len();
                depth += 1;
            }
            let v = order[head];
            head += 1;
            let nb = self.g.neighbours(v);
            self.budget = self.budget.saturating_sub(nb.len() + 1);
            for &u in nb {
                if self.part_id[u] == id && self.seen[u] != stamp {
                    self.seen[u] = stamp;
                    self.level[u] = depth + 1;
                    order.push(u);
                }
            }
        }
        levels.push(order.len());
        (order, levels)
    }

    /// The vertex of `vs` (non-empty) with the fewest neighbours inside part `id`: the GPS
    /// choice of the next root in a level of a pseudo-peripheral search.
    fn min_degree_vertex(&self, vs: &[usize], id: usize) -> usize {
        let degree = |v: usize| {
            self.g
                .neighbours(v)
                .iter()
                .filter(|&&u| self.part_id[u] == id)
                .count()
        };
        vs.iter()
            .copied()
            .min_by_key(|&v| degree(v))
            .unwrap_or(vs[0])
    }

    /// Number `vertices` at positions `first..` in the given order.
    fn place(&mut self, vertices: &[usize], first: usize) {
        for (k, &v) in vertices.iter().enumerate() {
            self.position[v] = first + k;
        }
    }

    /// Minimum-degree order of a part of at most [`LEAF_SIZE`] vertices (edges to other
    /// parts ignored: they are to separators numbered later or to already-separated parts).
    fn order_leaf(&mut self, part: &Part, id: usize) {
        let m = part.vertices.len();
        debug_assert!(m <= LEAF_SIZE);
        for (k, &v) in part.vertices.iter().enumerate() {
            self.local[v] = k;
        }
        let mut rows = [0u64; LEAF_SIZE];
        for (k, &v) in part.vertices.iter().enumerate() {
            for &u in self.g.neighbours(v) {
                if self.part_id[u] == id && u != v {
                    rows[k] |= 1u64 << self.local[u];
                }
            }
        }
        let mut remaining: u64 = if m == 64 { u64::MAX } else { (1u64 << m) - 1 };
        for step in 0..m {
            let mut best = usize::MAX;
            let mut best_deg = u32::MAX;
            for (k, row) in rows.iter().enumerate().take(m) {
                if remaining & (1u64 << k) != 0 {
                    let d = (row & remaining).count_ones();
                    if d < best_deg {
                        best_deg = d;
                        best = k;
                    }
                }
            }
            let bit = 1u64 << best;
            remaining &= !bit;
            let clique = rows[best] & remaining;
            let mut rest = clique;
            while rest != 0 {
                let u = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                rows[u] |= clique & !(1u64 << u);
            }
            self.position[part.vertices[best]] = part.first + step;
        }
    }

    /// Order one part: a leaf, a split into connected components, or one dissection step.
    /// Pushes the resulting sub-parts onto `stack`.
    fn process(&mut self, part: Part, stack: &mut Vec<Part>) -> Result<(), FemError> {
        let id = self.next_id;
        self.next_id += 1;
        for &v in &part.vertices {
            self.part_id[v] = id;
        }
        let m = part.vertices.len();
        if m <= LEAF_SIZE {
            self.order_leaf(&part, id);
            return Ok(());
        }
        if self.budget == 0 {
            self.place(&part.vertices, part.first);
            return Ok(());
        }
        let (order, levels) = self.bfs(part.vertices[0], id);
        if order.len() < m {
            // Disconnected: each component becomes its own part (no separator needed). A
            // found component leaves part `id` (fresh id), so later searches skip it.
            let mut first = part.first;
            let mut comp = order;
            let mut cursor = 0;
            // At most m components, each found once.
            for _ in 0..m {
                let cid = self.next_id;
                self.next_id += 1;
                for &v in &comp {
                    self.part_id[v] = cid;
                }
                let len = comp.len();
                stack.push(Part {
                    vertices: comp,
                    first,
                });
                first += len;
                while cursor < m && self.part_id[part.vertices[cursor]] != id {
                    cursor += 1;
                }
                if cursor == m {
                    break;
                }
                comp = self.bfs(part.vertices[cursor], id).0;
            }
            return Ok(());
        }
        self.dissect(part, id, order, levels, stack);
        Ok(())
    }

    /// Separator level `k ∈ 1..` of the level structure (`order`, `levels`) minimizing
    /// `|S| / (|A|·|B|)` — separator size traded against balance — with `S` the level-`k`
    /// vertices having a neighbour in level `k + 1` (the others join side `A`, see
    /// [`Self::dissect`]). `None` if no level leaves both sides non-empty.
    fn best_level(&mut self, order: &[usize], levels: &[usize], id: usize) -> Option<(usize, f64)> {
        let n_levels = levels.len() - 1;
        let mut best: Option<(usize, f64)> = None;
        for k in 1..n_levels.saturating_sub(1) {
            let mut s = 0usize;
            for &v in &order[levels[k]..levels[k + 1]] {
                let nb = self.g.neighbours(v);
                self.budget = self.budget.saturating_sub(nb.len() + 1);
                if nb
                    .iter()
                    .any(|&u| self.part_id[u] == id && self.level[u] == k + 1)
                {
                    s += 1;
                }
            }
            let a = (levels[k + 1] - s) as f64;
            let b = (order.len() - levels[k + 1]) as f64;
            if b < 1.0 {
                continue;
            }
            let cost = s as f64 / (a * b);
            if best.is_none_or(|(_, c)| cost < c) {
                best = Some((k, cost));
            }
        }
        best
    }

    /// One dissection step of the connected part `id` (`order`, `levels`: a level
    /// structure from `part.vertices[0]`).
    fn dissect(
        &mut self,
        part: Part,
        id: usize,
        mut order: Vec<usize>,
        mut levels: Vec<usize>,
        stack: &mut Vec<Part>,
    ) {
        // Pseudo-peripheral root: restart from a minimum-degree vertex of the last level
        // while the eccentricity grows.
        for _ in 0..MAX_SWEEPS {
            let depth = levels.len() - 2;
            let root = self.min_degree_vertex(&order[levels[depth]..levels[depth + 1]], id);
            let (o, l) = self.bfs(root, id);
            let grew = l.len() > levels.len();
            order = o;
            levels = l;
            if !grew {
                break;
            }
        }
        let n_levels = levels.len() - 1;
        if n_levels < 3 {
            // Diameter ≤ 1: (nearly) a clique, nothing to separate; its fill is dense anyway.
            self.place(&order, part.first);
            return;
        }
        let mut choice = self.best_level(&order, &levels, id);
        {
            // The far end of this level structure as a second root: its levels cut the
            // part at other places, often with a smaller separator; keep the better one
            // (and leave `level` describing the kept structure).
            let depth = levels.len() - 2;
            let root2 = self.min_degree_vertex(&order[levels[depth]..levels[depth + 1]], id);
            let root1 = order[0];
            let (o2, l2) = self.bfs(root2, id);
            let c2 = self.best_level(&o2, &l2, id);
            if c2.is_some_and(|c| choice.is_none_or(|c1| c.1 < c1.1)) {
                order = o2;
                levels = l2;
                choice = c2;
            } else {
                let (o1, l1) = self.bfs(root1, id);
                order = o1;
                levels = l1;
            }
        }
        let choice = choice.map(|c| c.0);
        let Some(k) = choice else {
            self.place(&order, part.first);
            return;
        };
        // Sides: A = levels < k, B = levels > k. A separator vertex with no neighbour in B
        // can join A without creating an A–B edge (George & Liu's trimming).
        let mut side_a: Vec<usize> = order[..levels[k]].to_vec();
        let mut sep = Vec::with_capacity(levels[k + 1] - levels[k]);
        for &v in &order[levels[k]..levels[k + 1]] {
            let nb = self.g.neighbours(v);
            self.budget = self.budget.saturating_sub(nb.len() + 1);
            let touches_b = nb
                .iter()
                .any(|&u| self.part_id[u] == id && self.level[u] == k + 1);
            if touches_b {
                sep.push(v);
            } else {
                side_a.push(v);
            }
        }
        let side_b: Vec<usize> = order[levels[k + 1]..].to_vec();
        let first_b = part.first + side_a.len();
        let first_sep = first_b + side_b.len();
        self.place(&sep, first_sep);
        stack.push(Part {
            vertices: side_a,
            first: part.first,
        });
        stack.push(Part {
            vertices: side_b,
            first: first_b,
        });
    }
}

/// Nested-dissection ordering of the graph of a symmetric pattern (see the module notes).
/// Handles any `n ≥ 0`, disconnected graphs and isolated vertices.
pub fn nested_dissection(pattern: &CscPattern) -> Result<Permutation, FemError> {
    let n = pattern.n();
    let g = Graph::of(pattern);
    let log2n = (usize::BITS - n.leading_zeros()) as usize + 1;
    let mut w = Work {
        g: &g,
        part_id: vec![0; n],
        seen: vec![0; n],
        level: vec![0; n],
        local: vec![0; n],
        stamp: 0,
        next_id: 1,
        budget: WORK_FACTOR
            .saturating_mul(g.adj.len() + n)
            .saturating_mul(log2n),
        position: vec![usize::MAX; n],
    };
    let mut stack = vec![Part {
        vertices: (0..n).collect(),
        first: 0,
    }];
    // Each pop numbers at least one vertex, or splits a disconnected part into connected
    // parts whose next pop numbers at least one: at most 2n + 1 pops.
    for _ in 0..2 * n + 1 {
        let Some(part) = stack.pop() else { break };
        w.process(part, &mut stack)?;
    }
    if !stack.is_empty() {
        return Err(FemError::Solver(
            "nested dissection did not terminate within its bound".into(),
        ));
    }
    let mut forward = vec![usize::MAX; n];
    for (v, &p) in w.position.iter().enumerate() {
        if p >= n {
            return Err(FemError::Solver(format!(
                "nested dissection left vertex {v} unnumbered"
            )));
        }
        forward[p] = v;
    }
    Permutation::from_forward(forward)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Pattern (upper triangle, diagonal included) of the graph with these edges.
    pub(crate) fn pattern_of_edges(n: usize, edges: &[(usize, usize)]) -> CscPattern {
        let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for &(a, b) in edges {
            let (i, j) = (a.min(b), a.max(b));
            if i != j {
                cols[j].push(i);
            }
        }
        let mut cp = vec![0];
        let mut ri = Vec::new();
        for mut c in cols {
            c.sort_unstable();
            c.dedup();
            ri.extend(c);
            cp.push(ri.len());
        }
        CscPattern::new(n, cp, ri).unwrap()
    }

    /// Edges of the `nx × ny × nz` grid graph (7-point stencil; `nz = 1` for 2-D).
    pub(crate) fn grid_edges(nx: usize, ny: usize, nz: usize) -> Vec<(usize, usize)> {
        let id = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
        let mut e = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if i + 1 < nx {
                        e.push((id(i, j, k), id(i + 1, j, k)));
                    }
                    if j + 1 < ny {
                        e.push((id(i, j, k), id(i, j + 1, k)));
                    }
                    if k + 1 < nz {
                        e.push((id(i, j, k), id(i, j, k + 1)));
                    }
                }
            }
        }
        e
    }

    fn lcg(state: &mut u64) -> u64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        *state >> 33
    }

    fn check_bijective(n: usize, edges: &[(usize, usize)]) -> Permutation {
        let p = nested_dissection(&pattern_of_edges(n, edges)).unwrap();
        assert_eq!(p.len(), n);
        let mut seen = vec![false; n];
        for (k, &i) in p.forward().iter().enumerate() {
            assert!(i < n && !seen[i], "entry {k} = {i}");
            seen[i] = true;
            assert_eq!(p.inverse()[i], k);
        }
        p
    }

    #[test]
    fn permutation_is_bijective_on_assorted_graphs() {
        check_bijective(0, &[]);
        check_bijective(1, &[]);
        check_bijective(2, &[(0, 1)]);
        // Path (long, thin level structures).
        let path: Vec<_> = (0..999).map(|i| (i, i + 1)).collect();
        check_bijective(1000, &path);
        // Grids, 2-D and 3-D, and a 1 × n strip.
        check_bijective(37 * 23, &grid_edges(37, 23, 1));
        check_bijective(9 * 8 * 7, &grid_edges(9, 8, 7));
        check_bijective(500, &grid_edges(500, 1, 1));
        // Disconnected: two grids, isolated vertices, a clique.
        let mut e = grid_edges(20, 20, 1);
        e.extend(
            grid_edges(15, 15, 1)
                .iter()
                .map(|&(a, b)| (a + 400, b + 400)),
        );
        for a in 700..800 {
            for b in a + 1..800 {
                e.push((a, b));
            }
        }
        check_bijective(900, &e);
        // Random sparse graphs (many small components and a giant one), and a star.
        let mut s = 7u64;
        for (n, m) in [(300usize, 200usize), (2000, 3000), (2000, 8000)] {
            let e: Vec<_> = (0..m)
                .map(|_| (lcg(&mut s) as usize % n, lcg(&mut s) as usize % n))
                .collect();
            check_bijective(n, &e);
        }
        let star: Vec<_> = (1..400).map(|i| (0, i)).collect();
        check_bijective(400, &star);
    }

    #[test]
    fn separator_of_a_path_is_numbered_last() {
        // A path of 2·LEAF_SIZE + 1 vertices: the pseudo-peripheral root is an end, the
        // middle vertex separates, and it is eliminated last.
        let n = 2 * LEAF_SIZE + 1;
        let path: Vec<_> = (0..n - 1).map(|i| (i, i + 1)).collect();
        let p = check_bijective(n, &path);
        assert_eq!(p.forward()[n - 1], LEAF_SIZE);
    }

    #[test]
    fn from_forward_rejects_non_permutations() {
        assert!(Permutation::from_forward(vec![0, 0]).is_err());
        assert!(Permutation::from_forward(vec![0, 2]).is_err());
        assert_eq!(
            Permutation::from_forward(vec![1, 0]).unwrap().inverse(),
            &[1, 0]
        );
    }
}
