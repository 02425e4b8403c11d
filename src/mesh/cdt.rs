//! Constrained Delaunay triangulation: triangle-based data structure, Bowyer–Watson point
//! insertion respecting constraints, stochastic and straight-line walks, edge flips and
//! constraint (segment) insertion by Sloan's flip algorithm.
//!
//! Conventions: triangle vertices are counter-clockwise; edge `e` of a triangle is the
//! edge opposite vertex `e`, running from `v[(e+1)%3]` to `v[(e+2)%3]`. Neighbours are
//! encoded as `(triangle << 2) | edge` of the neighbour's matching edge, or [`NONE`].
//! A nonzero constraint mark `c[e]` (curve index + 1) makes an edge a constrained
//! subsegment; marks are kept equal on both sides.

use super::predicates::{incircle, orient2d};
use crate::math::Vec2;

/// No triangle / no vertex.
pub(crate) const NONE: u32 = u32::MAX;

#[inline(always)]
pub(crate) fn enc(t: u32, e: usize) -> u32 {
    (t << 2) | e as u32
}
#[inline(always)]
pub(crate) fn dec(x: u32) -> (u32, usize) {
    (x >> 2, (x & 3) as usize)
}
#[inline(always)]
pub(crate) fn nx(e: usize) -> usize {
    if e == 2 { 0 } else { e + 1 }
}
#[inline(always)]
pub(crate) fn pv(e: usize) -> usize {
    if e == 0 { 2 } else { e - 1 }
}

/// One triangle.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Tri {
    pub v: [u32; 3],
    pub n: [u32; 3],
    pub c: [u32; 3],
    pub region: u32,
}

impl Tri {
    /// The neighbours across the unconstrained edges (c = 0) that have one, in edge order:
    /// the steps of a flood fill of a region.
    pub fn open_neighbours(&self) -> impl Iterator<Item = u32> + '_ {
        (0..3)
            .filter(|&e| self.c[e] == 0 && self.n[e] != NONE)
            .map(|e| dec(self.n[e]).0)
    }
}

/// A cavity boundary edge (a→b counter-clockwise around the cavity).
#[derive(Clone, Copy, Debug)]
struct BEdge {
    a: u32,
    b: u32,
    outer: u32,
    cons: u32,
    region: u32,
}

/// Result of a straight-line walk.
pub(crate) enum Walk {
    /// The target lies in (or on the boundary of) this triangle.
    Found(u32),
    /// The walk crossed this constrained edge (triangle, edge) before reaching the target.
    Blocked(u32, usize),
    /// Degenerate start (should not happen).
    Failed,
}

/// Why a constraint could not be inserted.
#[derive(Clone, Copy, Debug)]
pub(crate) enum SegError {
    /// A vertex lies on the open segment.
    VertexOnSegment(u32),
    /// The segment crosses a constrained edge with this mark (curve index + 1);
    /// approximate crossing point; the longer of the two edges' lengths.
    Crossing(u32, Vec2, f64),
    /// The triangulation is inconsistent or a walk exceeded its work bound (a bug, or
    /// input beyond floating-point resolution): what failed, near which point.
    Internal(&'static str, Vec2),
}

/// The triangulation.
pub(crate) struct Cdt {
    pub pts: Vec<Vec2>,
    pub tris: Vec<Tri>,
    /// One triangle incident to each vertex.
    pub vtri: Vec<u32>,
    mark: Vec<u32>,
    epoch: u32,
    cavity: Vec<u32>,
    bnd: Vec<BEdge>,
    stack: Vec<u32>,
    start_of: Vec<u32>,
    /// Triangles created by the last cavity commit.
    pub new_tris: Vec<u32>,
    rng: u64,
}

/// How a rotation of [`Cdt::rotate_to_edge`] ended.
enum Rotation {
    /// The search is over: the edge found, or none (the rotation closed, or met a
    /// triangle without u).
    Done(Option<(u32, usize)>),
    /// It reached the hull (or its bound) first.
    Hull,
}

impl Cdt {
    /// A triangulation holding only a large triangle around `bbox` = [xmin, ymin, xmax,
    /// ymax]. Vertices 0, 1, 2 are its corners.
    pub fn new(bbox: [f64; 4], capacity: usize) -> Cdt {
        let cx = 0.5 * (bbox[0] + bbox[2]);
        let cy = 0.5 * (bbox[1] + bbox[3]);
        let w = (bbox[2] - bbox[0])
            .max(bbox[3] - bbox[1])
            .max(f64::MIN_POSITIVE);
        let r = 20.0 * w;
        let pts = vec![
            Vec2::new(cx - 0.866 * r * 2.0, cy - r),
            Vec2::new(cx + 0.866 * r * 2.0, cy - r),
            Vec2::new(cx, cy + 2.0 * r),
        ];
        let mut cdt = Cdt {
            pts: Vec::with_capacity(capacity),
            tris: Vec::with_capacity(2 * capacity),
            vtri: Vec::with_capacity(capacity),
            mark: Vec::with_capacity(2 * capacity),
            epoch: 0,
            cavity: Vec::new(),
            bnd: Vec::new(),
            stack: Vec::new(),
            start_of: Vec::with_capacity(capacity),
            new_tris: Vec::new(),
            rng: 0x2545_f491_4f6c_dd1d,
        };
        cdt.pts.extend(pts);
        cdt.tris.push(Tri {
            v: [0, 1, 2],
            n: [NONE; 3],
            c: [0; 3],
            region: NONE,
        });
        cdt.mark.push(0);
        cdt.vtri.extend([0, 0, 0]);
        cdt.start_of.extend([NONE; 3]);
        cdt
    }

    #[inline]
    fn rand(&mut self) -> u64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        self.rng
    }

    #[inline]
    pub fn p(&self, v: u32) -> Vec2 {
        self.pts[v as usize]
    }

    #[inline]
    pub fn is_super(v: u32) -> bool {
        v < 3
    }

    /// Add a vertex (not yet connected); returns its index.
    pub fn push_vertex(&mut self, p: Vec2) -> u32 {
        self.pts.push(p);
        self.vtri.push(NONE);
        self.start_of.push(NONE);
        (self.pts.len() - 1) as u32
    }

    #[inline]
    pub fn orient_tri(&self, t: u32) -> f64 {
        let v = self.tris[t as usize].v;
        orient2d(self.p(v[0]), self.p(v[1]), self.p(v[2]))
    }

    /// Stochastic visibility walk from `t` to the triangle containing `p` (closed).
    /// Returns NONE if `p` is outside the bounding triangle or not finite. The walk is
    /// bounded by ten steps per triangle; past that (a walk that keeps circling, which
    /// randomisation makes unlikely but does not exclude) every triangle is tested.
    pub fn locate(&mut self, p: Vec2, mut t: u32) -> u32 {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return NONE;
        }
        let mut steps = 0usize;
        'walk: loop {
            steps += 1;
            if steps > 10 * self.tris.len() + 100 {
                return self.locate_brute_force(p);
            }
            let r = (self.rand() % 3) as usize;
            let tri = self.tris[t as usize];
            let mut e = r;
            for _ in 0..3 {
                let a = self.p(tri.v[nx(e)]);
                let b = self.p(tri.v[pv(e)]);
                if orient2d(a, b, p) < 0.0 {
                    let n = tri.n[e];
                    if n == NONE {
                        return NONE;
                    }
                    t = dec(n).0;
                    continue 'walk;
                }
                e = nx(e);
            }
            return t;
        }
    }

    /// The first triangle containing `p` (closed), testing all of them; NONE if none does.
    fn locate_brute_force(&self, p: Vec2) -> u32 {
        (0..self.tris.len() as u32)
            .find(|&t| {
                let v = self.tris[t as usize].v;
                (0..3).all(|e| orient2d(self.p(v[nx(e)]), self.p(v[pv(e)]), p) >= 0.0)
            })
            .unwrap_or(NONE)
    }

    /// Straight-line walk from the centroid of `t0` towards `p`, stopping at the first
    /// constrained edge crossed.
    pub fn walk_to(&self, p: Vec2, t0: u32) -> Walk {
        let tri = self.tris[t0 as usize];
        let [a, b, c] = tri.v.map(|v| self.p(v));
        let o = (a + b + c) / 3.0;
        // Exit edge of t0.
        let mut cur = None;
        for e in 0..3 {
            let va = self.p(tri.v[nx(e)]);
            let vb = self.p(tri.v[pv(e)]);
            if orient2d(va, vb, p) < 0.0 && orient2d(o, p, va) <= 0.0 && orient2d(o, p, vb) > 0.0 {
                cur = Some((t0, e));
                break;
            }
        }
        let Some((mut t, mut e)) = cur else {
            // p inside t0 (closed), or a degenerate start.
            let inside =
                (0..3).all(|e| orient2d(self.p(tri.v[nx(e)]), self.p(tri.v[pv(e)]), p) >= 0.0);
            return if inside {
                Walk::Found(t0)
            } else {
                Walk::Failed
            };
        };
        let mut steps = 0usize;
        loop {
            steps += 1;
            if steps > self.tris.len() + 10 {
                return Walk::Failed;
            }
            let tri = &self.tris[t as usize];
            if tri.c[e] != 0 {
                return Walk::Blocked(t, e);
            }
            let n = tri.n[e];
            if n == NONE {
                return Walk::Failed;
            }
            let (t2, e2) = dec(n);
            let tri2 = &self.tris[t2 as usize];
            let x = self.p(tri2.v[e2]);
            let va = self.p(tri2.v[pv(e2)]); // right end (a)
            let vb = self.p(tri2.v[nx(e2)]); // left end (b)
            if orient2d(o, p, x) > 0.0 {
                // exit through (a, x): edge opposite b
                if orient2d(va, x, p) < 0.0 {
                    t = t2;
                    e = nx(e2);
                    continue;
                }
            } else if orient2d(x, vb, p) < 0.0 {
                // exit through (x, b): edge opposite a
                t = t2;
                e = pv(e2);
                continue;
            }
            return Walk::Found(t2);
        }
    }

    /// Bowyer–Watson cavity of `p` grown from `t0` (which must contain `p`), not crossing
    /// constrained edges. Returns false if the cavity is not star-shaped from `p`.
    pub fn find_cavity(&mut self, p: Vec2, t0: u32) -> bool {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.epoch = 1;
        }
        let ep = self.epoch;
        self.cavity.clear();
        self.bnd.clear();
        self.stack.clear();
        self.mark[t0 as usize] = ep;
        self.cavity.push(t0);
        self.stack.push(t0);
        while let Some(t) = self.stack.pop() {
            let tri = self.tris[t as usize];
            for e in 0..3 {
                let n = tri.n[e];
                if n != NONE && tri.c[e] == 0 {
                    let tn = dec(n).0;
                    if self.mark[tn as usize] == ep {
                        continue;
                    }
                    let v = self.tris[tn as usize].v;
                    if incircle(self.p(v[0]), self.p(v[1]), self.p(v[2]), p) > 0.0 {
                        self.mark[tn as usize] = ep;
                        self.cavity.push(tn);
                        self.stack.push(tn);
                        continue;
                    }
                }
                self.bnd.push(BEdge {
                    a: tri.v[nx(e)],
                    b: tri.v[pv(e)],
                    outer: n,
                    cons: tri.c[e],
                    region: tri.region,
                });
            }
        }
        self.bnd
            .iter()
            .all(|be| orient2d(self.pts[be.a as usize], self.pts[be.b as usize], p) > 0.0)
    }

    /// Is triangle `t` in the last cavity?
    pub fn in_cavity(&self, t: u32) -> bool {
        self.mark[t as usize] == self.epoch
    }

    /// Vertices on the boundary of the last cavity.
    pub fn cavity_vertices(&self) -> impl Iterator<Item = u32> + '_ {
        self.bnd.iter().map(|b| b.a)
    }

    /// Constrained edges on the boundary of the last cavity: (a, b, mark).
    pub fn cavity_constraints(&self) -> impl Iterator<Item = (u32, u32, u32)> + '_ {
        self.bnd
            .iter()
            .filter(|b| b.cons != 0)
            .map(|b| (b.a, b.b, b.cons))
    }

    /// Replace the last cavity by the star of vertex `pv_` (already pushed). New
    /// triangles are in `new_tris`, in counter-clockwise order around the vertex starting
    /// anywhere; each has layout `[a, b, pv_]`.
    pub fn commit_cavity(&mut self, pvx: u32) {
        self.new_tris.clear();
        let nb = self.bnd.len();
        for i in 0..nb {
            let be = self.bnd[i];
            let t = if i < self.cavity.len() {
                self.cavity[i]
            } else {
                self.tris.push(Tri::default());
                self.mark.push(0);
                (self.tris.len() - 1) as u32
            };
            self.tris[t as usize] = Tri {
                v: [be.a, be.b, pvx],
                n: [NONE, NONE, be.outer],
                c: [0, 0, be.cons],
                region: be.region,
            };
            if be.outer != NONE {
                let (to, eo) = dec(be.outer);
                self.tris[to as usize].n[eo] = enc(t, 2);
            }
            self.start_of[be.a as usize] = t;
            self.vtri[be.a as usize] = t;
            self.new_tris.push(t);
        }
        for i in 0..nb {
            let t = self.new_tris[i];
            let b = self.tris[t as usize].v[1];
            let t2 = self.start_of[b as usize];
            self.tris[t as usize].n[0] = enc(t2, 1);
            self.tris[t2 as usize].n[1] = enc(t, 0);
        }
        self.vtri[pvx as usize] = self.new_tris[0];
    }

    /// Connect the already pushed vertex `v` by Bowyer–Watson from the triangle `t0`
    /// containing it. `Err(existing vertex)` if the point coincides with a vertex,
    /// `Err(NONE)` if the cavity is not star-shaped (the point lies on a constrained edge).
    pub fn insert_existing(&mut self, v: u32, t0: u32) -> Result<(), u32> {
        let p = self.p(v);
        for &w in &self.tris[t0 as usize].v {
            if self.pts[w as usize] == p {
                return Err(w);
            }
        }
        if !self.find_cavity(p, t0) {
            return Err(NONE);
        }
        self.commit_cavity(v);
        Ok(())
    }

    /// Set the constraint mark of edge (t, e) on both sides.
    pub fn set_constraint(&mut self, t: u32, e: usize, c: u32) {
        self.tris[t as usize].c[e] = c;
        let n = self.tris[t as usize].n[e];
        if n != NONE {
            let (t2, e2) = dec(n);
            self.tris[t2 as usize].c[e2] = c;
        }
    }

    /// The triangle and edge index of the directed edge u→v (counter-clockwise in that
    /// triangle), if the edge exists.
    pub fn find_edge(&self, u: u32, v: u32) -> Option<(u32, usize)> {
        let t0 = self.vtri[u as usize];
        if t0 == NONE {
            return None;
        }
        // Rotate counter-clockwise around u; when that hits the hull, clockwise from t0.
        match self.rotate_to_edge(t0, u, v, nx) {
            Rotation::Done(found) => found,
            Rotation::Hull => match self.rotate_to_edge(t0, u, v, pv) {
                Rotation::Done(found) => found,
                Rotation::Hull => None,
            },
        }
    }

    /// One rotation of [`Cdt::find_edge`] around u from triangle t0: each step crosses
    /// the edge `step(i)` of the triangle (i = the index of u in it; `nx` turns
    /// counter-clockwise, `pv` clockwise). A rotation meets each triangle at most once,
    /// so the triangle count bounds it even on a corrupted neighbour structure.
    fn rotate_to_edge(&self, t0: u32, u: u32, v: u32, step: fn(usize) -> usize) -> Rotation {
        let mut t = t0;
        for _ in 0..self.tris.len() + 1 {
            let tri = &self.tris[t as usize];
            let Some(i) = tri.v.iter().position(|&x| x == u) else {
                return Rotation::Done(None);
            };
            if tri.v[nx(i)] == v {
                return Rotation::Done(Some((t, pv(i))));
            }
            let n = tri.n[step(i)];
            if n == NONE {
                return Rotation::Hull;
            }
            t = dec(n).0;
            if t == t0 {
                return Rotation::Done(None);
            }
        }
        Rotation::Hull
    }

    /// Flip edge e of triangle t (must be interior and unconstrained). Afterwards t =
    /// [p, a, q] and the neighbour t2 = [q, b, p], where p was t's apex and q the
    /// neighbour's; the new diagonal is edge 1 of both.
    pub fn flip(&mut self, t: u32, e: usize) {
        let (t2, e2) = dec(self.tris[t as usize].n[e]);
        let tr = self.tris[t as usize];
        let tr2 = self.tris[t2 as usize];
        let p = tr.v[e];
        let a = tr.v[nx(e)];
        let b = tr.v[pv(e)];
        let q = tr2.v[e2];
        let n_aq = tr2.n[nx(e2)];
        let c_aq = tr2.c[nx(e2)];
        let n_qb = tr2.n[pv(e2)];
        let c_qb = tr2.c[pv(e2)];
        let n_bp = tr.n[nx(e)];
        let c_bp = tr.c[nx(e)];
        let n_pa = tr.n[pv(e)];
        let c_pa = tr.c[pv(e)];
        self.tris[t as usize] = Tri {
            v: [p, a, q],
            n: [n_aq, enc(t2, 1), n_pa],
            c: [c_aq, 0, c_pa],
            region: tr.region,
        };
        self.tris[t2 as usize] = Tri {
            v: [q, b, p],
            n: [n_bp, enc(t, 1), n_qb],
            c: [c_bp, 0, c_qb],
            region: tr2.region,
        };
        let relink = |s: &mut Self, n: u32, tt: u32, ee: usize| {
            if n != NONE {
                let (to, eo) = dec(n);
                s.tris[to as usize].n[eo] = enc(tt, ee);
            }
        };
        relink(self, n_aq, t, 0);
        relink(self, n_pa, t, 2);
        relink(self, n_bp, t2, 0);
        relink(self, n_qb, t2, 2);
        self.vtri[p as usize] = t;
        self.vtri[a as usize] = t;
        self.vtri[q as usize] = t;
        self.vtri[b as usize] = t2;
    }

    /// Is edge (t, e) locally Delaunay (or constrained / on the hull)?
    pub fn is_locally_delaunay(&self, t: u32, e: usize) -> bool {
        let tri = &self.tris[t as usize];
        if tri.c[e] != 0 || tri.n[e] == NONE {
            return true;
        }
        let (t2, e2) = dec(tri.n[e]);
        let q = self.tris[t2 as usize].v[e2];
        let v = tri.v;
        incircle(self.p(v[0]), self.p(v[1]), self.p(v[2]), self.p(q)) <= 0.0
    }

    /// Insert the constraint a–b with mark `cons` (Sloan's algorithm: flip away the
    /// crossing edges, then restore the Delaunay property by Lawson flips).
    pub fn insert_segment(&mut self, a: u32, b: u32, cons: u32) -> Result<(), SegError> {
        if let Some((t, e)) = self.find_edge(a, b) {
            self.set_constraint(t, e, cons);
            return Ok(());
        }
        let pa = self.p(a);
        let pb = self.p(b);
        let on_open_segment = |s: &Self, x: u32| {
            let px = s.p(x);
            let d = pb - pa;
            let t = (px - pa).dot(&d);
            t > 0.0 && t < d.norm_squared()
        };
        // Find the triangle around a whose opposite edge the segment crosses.
        let t0 = self.vtri[a as usize];
        let mut t = t0;
        let mut start = None;
        for _ in 0..self.tris.len() + 1 {
            let tri = self.tris[t as usize];
            let i = tri.v.iter().position(|&x| x == a).expect("vtri consistent");
            let u = tri.v[nx(i)];
            let w = tri.v[pv(i)];
            let ou = orient2d(pa, pb, self.p(u));
            let ow = orient2d(pa, pb, self.p(w));
            if ou == 0.0 && on_open_segment(self, u) {
                return Err(SegError::VertexOnSegment(u));
            }
            if ow == 0.0 && on_open_segment(self, w) {
                return Err(SegError::VertexOnSegment(w));
            }
            if ou < 0.0 && ow > 0.0 {
                start = Some((t, i));
                break;
            }
            let n = tri.n[nx(i)];
            if n == NONE {
                break;
            }
            t = dec(n).0;
            if t == t0 {
                break;
            }
        }
        let Some((mut t, mut e)) = start else {
            return Err(SegError::Internal(
                "no triangle around the segment's first end faces the segment",
                pa,
            ));
        };
        // Walk, collecting crossing edges as (right, left) vertex pairs. Each step enters a
        // new triangle along the segment, so the triangle count bounds the walk.
        let mut crossing: std::collections::VecDeque<(u32, u32)> = Default::default();
        let mut steps = 0usize;
        loop {
            steps += 1;
            if steps > self.tris.len() + 1 {
                return Err(SegError::Internal(
                    "the walk along the segment visited more triangles than exist",
                    pa,
                ));
            }
            let tri = self.tris[t as usize];
            let r = tri.v[nx(e)];
            let l = tri.v[pv(e)];
            if tri.c[e] != 0 {
                let x = seg_intersection(pa, pb, self.p(r), self.p(l));
                let l = (pa - pb).norm().max((self.p(r) - self.p(l)).norm());
                return Err(SegError::Crossing(tri.c[e], x, l));
            }
            crossing.push_back((r, l));
            if tri.n[e] == NONE {
                return Err(SegError::Internal(
                    "the walk along the segment left the triangulation",
                    pa,
                ));
            }
            let (t2, e2) = dec(tri.n[e]);
            let x = self.tris[t2 as usize].v[e2];
            if x == b {
                break;
            }
            let ox = orient2d(pa, pb, self.p(x));
            if ox == 0.0 {
                return Err(SegError::VertexOnSegment(x));
            }
            // t2 = [x, l, r] in CCW order starting at x: edges (r, x) opposite l and
            // (x, l) opposite r.
            t = t2;
            e = if ox < 0.0 { pv(e2) } else { nx(e2) };
            // Check the orientation bookkeeping: edge e of t2 goes right→left.
            debug_assert!({
                let tt = self.tris[t as usize];
                orient2d(pa, pb, self.p(tt.v[nx(e)])) < 0.0
                    && orient2d(pa, pb, self.p(tt.v[pv(e)])) > 0.0
            });
        }
        // Sloan's flipping removes k crossing edges in O(k²) queue visits.
        let mut new_edges: Vec<(u32, u32)> = Vec::new();
        let k = crossing.len();
        let bound = k.saturating_mul(k).saturating_mul(8).max(1_000_000);
        let mut guard = 0usize;
        while let Some((r, l)) = crossing.pop_front() {
            guard += 1;
            if guard > bound {
                return Err(SegError::Internal(
                    "flipping away the edges crossing the segment did not finish",
                    pa,
                ));
            }
            let Some((t, e)) = self.find_edge(r, l) else {
                continue;
            };
            let tri = self.tris[t as usize];
            let p = tri.v[e];
            let (t2, e2) = dec(tri.n[e]);
            let q = self.tris[t2 as usize].v[e2];
            let (pp, pq) = (self.p(p), self.p(q));
            let o1 = orient2d(pp, pq, self.p(r));
            let o2 = orient2d(pp, pq, self.p(l));
            if (o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0) {
                self.flip(t, e);
                let op = orient2d(pa, pb, pp);
                let oq = orient2d(pa, pb, pq);
                if p != a && p != b && q != a && q != b && op * oq < 0.0 {
                    if op < 0.0 {
                        crossing.push_back((p, q));
                    } else {
                        crossing.push_back((q, p));
                    }
                } else {
                    new_edges.push((p, q));
                }
            } else {
                crossing.push_back((r, l));
            }
        }
        let (t, e) = self.find_edge(a, b).ok_or(SegError::Internal(
            "the segment is not an edge after flipping away the crossing edges",
            pa,
        ))?;
        self.set_constraint(t, e, cons);
        // Lawson restoration on the new edges (and their neighbours, as flips cascade).
        // Lawson flips terminate on a valid triangulation (exact predicates); the bound only
        // turns a broken invariant into an error instead of a spin or a silently
        // non-Delaunay mesh.
        let mut stack = new_edges;
        let bound = self.tris.len().saturating_mul(64).max(10_000_000);
        let mut guard = 0usize;
        while let Some((u, v)) = stack.pop() {
            guard += 1;
            if guard > bound {
                return Err(SegError::Internal(
                    "restoring the Delaunay property after inserting the segment did not \
                     finish",
                    pa,
                ));
            }
            let Some((t, e)) = self.find_edge(u, v) else {
                continue;
            };
            if self.is_locally_delaunay(t, e) {
                continue;
            }
            let tri = self.tris[t as usize];
            let p = tri.v[e];
            let (ea, eb) = (tri.v[nx(e)], tri.v[pv(e)]);
            let (t2, e2) = dec(tri.n[e]);
            let q = self.tris[t2 as usize].v[e2];
            // Only flip if convex (it is, when not locally Delaunay, for a valid
            // triangulation: the quad of a non-Delaunay edge is convex).
            let (pp, pq) = (self.p(p), self.p(q));
            let o1 = orient2d(pp, pq, self.p(ea));
            let o2 = orient2d(pp, pq, self.p(eb));
            if !((o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0)) {
                continue;
            }
            self.flip(t, e);
            stack.extend([(ea, q), (q, eb), (eb, p), (p, ea)]);
        }
        Ok(())
    }
}

/// Intersection point of segments p0p1 and q0q1 (for error messages).
fn seg_intersection(p0: Vec2, p1: Vec2, q0: Vec2, q1: Vec2) -> Vec2 {
    let r = p1 - p0;
    let s = q1 - q0;
    let den = r.perp(&s);
    if den == 0.0 {
        return p0;
    }
    let t = (q0 - p0).perp(&s) / den;
    p0 + r * t
}

/// Circumcentre of (a, b, c).
#[inline]
pub(crate) fn circumcenter(a: Vec2, b: Vec2, c: Vec2) -> Vec2 {
    let (u, w) = (b - a, c - a);
    let d = 2.0 * u.perp(&w);
    let (b2, c2) = (u.norm_squared(), w.norm_squared());
    a + Vec2::new(w.y * b2 - u.y * c2, u.x * c2 - w.x * b2) / d
}

/// Hilbert-curve index of (x, y) in [0, 1)² on a 2^16 grid.
pub(crate) fn hilbert_index(x: f64, y: f64) -> u64 {
    let n: u32 = 1 << 16;
    let mut xi = ((x.clamp(0.0, 1.0) * (n - 1) as f64) as u32).min(n - 1);
    let mut yi = ((y.clamp(0.0, 1.0) * (n - 1) as f64) as u32).min(n - 1);
    let mut d: u64 = 0;
    let mut s = n / 2;
    while s > 0 {
        let rx = u32::from(xi & s > 0);
        let ry = u32::from(yi & s > 0);
        d += (s as u64) * (s as u64) * ((3 * rx) ^ ry) as u64;
        if ry == 0 {
            if rx == 1 {
                xi = n - 1 - xi;
                yi = n - 1 - yi;
            }
            std::mem::swap(&mut xi, &mut yi);
        }
        s /= 2;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Insert `p` by walking from the previous vertex's triangle; returns the vertex.
    fn insert(cdt: &mut Cdt, p: Vec2) -> u32 {
        let v = cdt.push_vertex(p);
        let start = cdt.vtri[v as usize - 1];
        let t = cdt.locate(p, start);
        assert_ne!(t, NONE, "{p:?} not located");
        cdt.insert_existing(v, t).expect("inserted");
        v
    }

    fn contains(cdt: &Cdt, t: u32, p: Vec2) -> bool {
        let v = cdt.tris[t as usize].v;
        (0..3).all(|e| orient2d(cdt.p(v[nx(e)]), cdt.p(v[pv(e)]), p) >= 0.0)
    }

    /// A jittered 8 × 8 grid in the unit square.
    fn grid() -> (Cdt, Vec<u32>) {
        let mut cdt = Cdt::new([0.0, 0.0, 1.0, 1.0], 64);
        let mut vs = Vec::new();
        for j in 0..8 {
            for i in 0..8 {
                let jit = 0.01 * (((i * 7 + j * 13) % 5) as f64 - 2.0);
                vs.push(insert(
                    &mut cdt,
                    Vec2::new(i as f64 / 7.0 + jit, j as f64 / 7.0 - jit),
                ));
            }
        }
        (cdt, vs)
    }

    #[test]
    fn locate_refuses_non_finite_and_outside_points_and_agrees_with_brute_force() {
        let (mut cdt, vs) = grid();
        // Non-finite points made every orientation test false, so the walk "found" its
        // start triangle.
        for p in [
            Vec2::new(f64::NAN, 0.5),
            Vec2::new(0.5, f64::NAN),
            Vec2::new(f64::INFINITY, 0.5),
            Vec2::new(0.5, f64::NEG_INFINITY),
        ] {
            assert_eq!(cdt.locate(p, 0), NONE, "{p:?}");
        }
        assert_eq!(cdt.locate(Vec2::new(1e6, 1e6), 0), NONE);
        // Vertices, edge midpoints, points a hair off them, a 1e-308 neighbourhood.
        let mut pts = Vec::new();
        for &v in &vs {
            let q = cdt.p(v);
            pts.extend([q, q + Vec2::new(1e-308, 0.0), q - Vec2::new(0.0, 1e-300)]);
        }
        for t in &cdt.tris {
            let [a, b, _] = t.v.map(|v| cdt.p(v));
            pts.push((a + b) * 0.5);
        }
        for p in pts {
            let t = cdt.locate(p, 0);
            assert!(t != NONE && contains(&cdt, t, p), "{p:?} in {t}");
            let tb = cdt.locate_brute_force(p);
            assert!(
                tb != NONE && contains(&cdt, tb, p),
                "{p:?} brute force {tb}"
            );
        }
    }

    #[test]
    fn find_edge_sees_every_edge_of_a_vertex_of_high_degree() {
        // A centre joined to 25 000 points on a circle: its rotation is longer than the
        // 2 × 10 000 steps the search used to stop after (the edge was then "missing").
        let n = 25_000;
        let mut cdt = Cdt::new([-1.0, -1.0, 1.0, 1.0], n + 1);
        let c = insert(&mut cdt, Vec2::zeros());
        let ring: Vec<u32> = (0..n)
            .map(|k| {
                let th = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                insert(&mut cdt, Vec2::new(th.cos(), th.sin()))
            })
            .collect();
        let missing: Vec<u32> = ring
            .iter()
            .copied()
            .step_by(97)
            .filter(|&v| cdt.find_edge(c, v).is_none() || cdt.find_edge(v, c).is_none())
            .collect();
        assert!(missing.is_empty(), "edges to {missing:?} not found");
        assert!(cdt.find_edge(ring[0], ring[n / 2]).is_none());
    }

    #[test]
    fn a_broken_neighbour_link_is_an_internal_error_not_a_panic() {
        let (mut cdt, vs) = grid();
        let (a, b) = (vs[0], vs[63]);
        // Cut every link between triangles not incident to a: the walk along a–b leaves
        // the triangulation after its first step.
        for t in cdt.tris.iter_mut() {
            if !t.v.contains(&a) {
                t.n = [NONE; 3];
            }
        }
        match cdt.insert_segment(a, b, 1) {
            Err(SegError::Internal(what, p)) => {
                assert!(what.contains("segment"), "{what}");
                assert_eq!(p, cdt.p(a));
            }
            other => panic!("expected an internal error, got {other:?}"),
        }
    }
}
