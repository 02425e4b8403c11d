//! Graded size field: the lower envelope of cones h(x) = min_p (h_p + α·|x − p|) over
//! source points p with sizes h_p, evaluated by branch-and-bound on a static k-d tree.

use crate::math::Vec2;

/// A k-d tree node: children or a leaf range, bounding box and the minimum source size.
#[derive(Clone, Copy, Debug)]
struct Node {
    bbox: [f64; 4],
    hmin: f64,
    /// Leaf: `first..first+count` into the point arrays. Inner: children at `left`,
    /// `left + 1`.
    first: u32,
    count: u32,
    left: u32,
}

/// The envelope of cones of slope `alpha` over the sources.
#[derive(Clone, Debug)]
pub(crate) struct SizeField {
    pts: Vec<Vec2>,
    h: Vec<f64>,
    nodes: Vec<Node>,
    alpha: f64,
}

const LEAF: usize = 8;

impl SizeField {
    /// Build from sources (point, size). `alpha` ≥ 0 is the growth slope (grading − 1).
    pub fn new(sources: &[(Vec2, f64)], alpha: f64) -> SizeField {
        let mut idx: Vec<usize> = (0..sources.len()).collect();
        let mut nodes = Vec::with_capacity(2 * sources.len() / LEAF + 2);
        nodes.push(Node {
            bbox: [0.0; 4],
            hmin: f64::INFINITY,
            first: 0,
            count: 0,
            left: 0,
        });
        if !idx.is_empty() {
            build(&mut nodes, 0, sources, &mut idx, 0, 0);
        }
        SizeField {
            pts: idx.iter().map(|&i| sources[i].0).collect(),
            h: idx.iter().map(|&i| sources[i].1).collect(),
            nodes,
            alpha,
        }
    }

    /// h(x); infinite when there are no sources.
    pub fn eval(&self, x: Vec2) -> f64 {
        self.eval_below(x, f64::INFINITY)
    }

    /// min(h(x), `upper`): exact h(x) when `upper` ≥ h(x) is a known upper bound (e.g.
    /// h(v) + α|x − v| for a point v with exact h(v), as h is α-Lipschitz), which prunes
    /// the search.
    pub fn eval_below(&self, x: Vec2, upper: f64) -> f64 {
        if self.pts.is_empty() {
            return upper;
        }
        let mut best = upper;
        let mut stack: [(u32, f64); 64] = [(0, 0.0); 64];
        let mut sp = 1usize;
        stack[0] = (0, self.bound(0, x));
        // Each node is pushed at most once (it has one parent): the node count bounds the
        // search.
        for _ in 0..self.nodes.len() {
            if sp == 0 {
                break;
            }
            sp -= 1;
            let (ni, lb) = stack[sp];
            if lb >= best {
                continue;
            }
            let n = self.nodes[ni as usize];
            if n.count > 0 {
                for k in n.first as usize..(n.first + n.count) as usize {
                    let p = self.pts[k];
                    let d = (p - x).norm();
                    let v = self.h[k] + self.alpha * d;
                    if v < best {
                        best = v;
                    }
                }
            } else {
                let (l, r) = (n.left, n.left + 1);
                let bl = self.bound(l, x);
                let br = self.bound(r, x);
                // Push the worse child first so the better one is explored first. `build`
                // stops splitting below depth 40, so the stack cannot overflow; dropping a
                // subtree instead would return a size larger than h(x) without a sign.
                assert!(
                    sp + 2 <= stack.len(),
                    "size-field tree deeper than its stack"
                );
                if bl < br {
                    stack[sp] = (r, br);
                    stack[sp + 1] = (l, bl);
                } else {
                    stack[sp] = (l, bl);
                    stack[sp + 1] = (r, br);
                }
                sp += 2;
            }
        }
        best
    }

    #[inline]
    fn bound(&self, ni: u32, x: Vec2) -> f64 {
        let n = &self.nodes[ni as usize];
        let dx = (n.bbox[0] - x.x).max(x.x - n.bbox[2]).max(0.0);
        let dy = (n.bbox[1] - x.y).max(x.y - n.bbox[3]).max(0.0);
        n.hmin + self.alpha * (dx * dx + dy * dy).sqrt()
    }
}

fn build(
    nodes: &mut Vec<Node>,
    ni: usize,
    src: &[(Vec2, f64)],
    idx: &mut [usize],
    offset: usize,
    depth: usize,
) {
    let mut bbox = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut hmin = f64::INFINITY;
    for &i in idx.iter() {
        let (p, h) = src[i];
        bbox[0] = bbox[0].min(p[0]);
        bbox[1] = bbox[1].min(p[1]);
        bbox[2] = bbox[2].max(p[0]);
        bbox[3] = bbox[3].max(p[1]);
        hmin = hmin.min(h);
    }
    nodes[ni].bbox = bbox;
    nodes[ni].hmin = hmin;
    if idx.len() <= LEAF || depth > 40 {
        nodes[ni].first = offset as u32;
        nodes[ni].count = idx.len() as u32;
        return;
    }
    let axis = if bbox[2] - bbox[0] >= bbox[3] - bbox[1] {
        0
    } else {
        1
    };
    let mid = idx.len() / 2;
    idx.select_nth_unstable_by(mid, |&a, &b| src[a].0[axis].total_cmp(&src[b].0[axis]));
    let left = nodes.len();
    let blank = Node {
        bbox: [0.0; 4],
        hmin: 0.0,
        first: 0,
        count: 0,
        left: 0,
    };
    nodes.push(blank);
    nodes.push(blank);
    nodes[ni].left = left as u32;
    nodes[ni].count = 0;
    let (lo, hi) = idx.split_at_mut(mid);
    build(nodes, left, src, lo, offset, depth + 1);
    build(nodes, left + 1, src, hi, offset + mid, depth + 1);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        let mut s = 1u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let src: Vec<(Vec2, f64)> = (0..3000)
            .map(|_| (Vec2::new(rnd(), rnd()), 0.001 + 0.1 * rnd()))
            .collect();
        let f = SizeField::new(&src, 0.25);
        for _ in 0..2000 {
            let x = Vec2::new(2.0 * rnd() - 0.5, 2.0 * rnd() - 0.5);
            let brute = src
                .iter()
                .map(|(p, h)| h + 0.25 * (p - x).norm())
                .fold(f64::INFINITY, f64::min);
            assert!((f.eval(x) - brute).abs() <= 1e-15 * brute, "{x:?}");
            // With an upper bound from a source point: still exact.
            let (p, h) = src[(x.x.to_bits() % 3000) as usize];
            let ub = h + 0.25 * (p - x).norm();
            assert!((f.eval_below(x, ub) - brute).abs() <= 1e-15 * brute);
        }
    }
}
