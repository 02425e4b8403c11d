//! Robust geometric predicates: `orient2d` and `incircle` with exact signs.
//!
//! Each predicate first evaluates the determinant in floating point and accepts the sign
//! when it exceeds Shewchuk's forward error bound ("filter A"). Otherwise the determinant
//! is re-evaluated exactly with floating-point expansion arithmetic (Shewchuk 1997,
//! "Adaptive Precision Floating-Point Arithmetic and Fast Robust Geometric Predicates"):
//! the coordinate differences are formed as exact two-term expansions and all products and
//! sums are carried out without rounding error, so the sign returned is the sign of the
//! exact determinant of the given `f64` inputs. When all coordinate differences happen to
//! be exact in floating point (the common case for nearby points, Sterbenz lemma) a
//! shorter exact evaluation is used.
//!
//! Requirements: IEEE-754 binary64 with round-to-nearest-even (Rust's `f64`), no
//! overflow/underflow of the intermediate products (coordinates well inside ±1e150 and
//! differences not subnormal — always the case for meshes in metres).

use crate::math::Vec2;

const EPSILON: f64 = f64::EPSILON * 0.5; // 2^-53, Shewchuk's epsilon
const SPLITTER: f64 = 134_217_729.0; // 2^27 + 1
const CCW_ERRBOUND_A: f64 = (3.0 + 16.0 * EPSILON) * EPSILON;
const ICC_ERRBOUND_A: f64 = (10.0 + 96.0 * EPSILON) * EPSILON;

#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    let av = x - bv;
    let br = b - bv;
    let ar = a - av;
    (x, ar + br)
}

#[inline(always)]
fn two_diff(a: f64, b: f64) -> (f64, f64) {
    let x = a - b;
    let bv = a - x;
    let av = x + bv;
    let br = bv - b;
    let ar = a - av;
    (x, ar + br)
}

#[inline(always)]
fn split(a: f64) -> (f64, f64) {
    let c = SPLITTER * a;
    let abig = c - a;
    let ahi = c - abig;
    (ahi, a - ahi)
}

#[inline(always)]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    two_product_presplit(a, b, split(b))
}

/// [`two_product`] with `b` already split (`(bhi, blo) = split(b)`).
#[inline(always)]
fn two_product_presplit(a: f64, b: f64, (bhi, blo): (f64, f64)) -> (f64, f64) {
    let x = a * b;
    let (ahi, alo) = split(a);
    let err1 = x - ahi * bhi;
    let err2 = err1 - alo * bhi;
    let err3 = err2 - ahi * blo;
    (x, alo * blo - err3)
}

/// `h = e + f` for nonoverlapping expansions (least significant component first), zero
/// components eliminated. Returns the length of `h`. `h` must hold `e.len() + f.len()`.
fn expansion_sum(e: &[f64], f: &[f64], h: &mut [f64]) -> usize {
    // Shewchuk's fast_expansion_sum_zeroelim (needs round-to-even).
    if e.is_empty() {
        h[..f.len()].copy_from_slice(f);
        return f.len();
    }
    if f.is_empty() {
        h[..e.len()].copy_from_slice(e);
        return e.len();
    }
    let mut e = Components::new(e);
    let mut f = Components::new(f);
    let mut q = smaller_next(&mut e, &mut f);
    let mut hlen = 0usize;
    if e.more() && f.more() {
        let (qn, hh) = fast_two_sum(smaller_next(&mut e, &mut f), q);
        q = qn;
        push_nonzero(h, &mut hlen, hh);
        while e.more() && f.more() {
            let (qn, hh) = two_sum(q, smaller_next(&mut e, &mut f));
            q = qn;
            push_nonzero(h, &mut hlen, hh);
        }
    }
    for rest in [&mut e, &mut f] {
        while rest.more() {
            let (qn, hh) = two_sum(q, rest.take());
            q = qn;
            push_nonzero(h, &mut hlen, hh);
        }
    }
    if q != 0.0 || hlen == 0 {
        h[hlen] = q;
        hlen += 1;
    }
    hlen
}

/// The components of an expansion not yet merged by [`expansion_sum`].
struct Components<'a> {
    e: &'a [f64],
    /// Index of the current component.
    i: usize,
    /// The current component (0 after the last).
    now: f64,
}

impl<'a> Components<'a> {
    fn new(e: &'a [f64]) -> Self {
        Components { e, i: 0, now: e[0] }
    }

    /// Whether a component is left.
    fn more(&self) -> bool {
        self.i < self.e.len()
    }

    /// The current component; moves on to the next.
    fn take(&mut self) -> f64 {
        let x = self.now;
        self.i += 1;
        self.now = if self.i < self.e.len() {
            self.e[self.i]
        } else {
            0.0
        };
        x
    }
}

/// The next component of the merge of `e` and `f`: the one of smaller magnitude.
#[inline(always)]
fn smaller_next(e: &mut Components, f: &mut Components) -> f64 {
    if (f.now > e.now) == (f.now > -e.now) {
        e.take()
    } else {
        f.take()
    }
}

/// Append `x` to `h[..*hlen]` unless it is zero (zero elimination).
#[inline(always)]
fn push_nonzero(h: &mut [f64], hlen: &mut usize, x: f64) {
    if x != 0.0 {
        h[*hlen] = x;
        *hlen += 1;
    }
}

#[inline(always)]
fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
    let x = a + b;
    let bv = x - a;
    (x, b - bv)
}

/// `h = b * e` (zero-eliminating). `h` must hold `2 * e.len()`. Returns the length.
fn scale_expansion(e: &[f64], b: f64, h: &mut [f64]) -> usize {
    if e.is_empty() || b == 0.0 {
        h[0] = 0.0;
        return 1;
    }
    let bsplit = split(b);
    let prod = |a: f64| two_product_presplit(a, b, bsplit);
    let (mut q, hh) = prod(e[0]);
    let mut hlen = 0;
    push_nonzero(h, &mut hlen, hh);
    for &ei in &e[1..] {
        let (p1, p0) = prod(ei);
        let (sum, hh) = two_sum(q, p0);
        push_nonzero(h, &mut hlen, hh);
        let (qn, hh) = fast_two_sum(p1, sum);
        q = qn;
        push_nonzero(h, &mut hlen, hh);
    }
    if q != 0.0 || hlen == 0 {
        h[hlen] = q;
        hlen += 1;
    }
    hlen
}

/// `out = e * f` for expansions (`e` of up to 32 components). `out` must hold
/// `2 * e.len() * f.len()`; `tmp` is scratch of the same size. Returns the length.
fn expansion_product(e: &[f64], f: &[f64], out: &mut [f64], tmp: &mut [f64]) -> usize {
    let mut len = 1;
    out[0] = 0.0;
    let mut scaled = [0.0f64; 64];
    for &fi in f {
        let slen = scale_expansion(e, fi, &mut scaled[..2 * e.len()]);
        tmp[..len].copy_from_slice(&out[..len]);
        len = expansion_sum(&tmp[..len], &scaled[..slen], out);
    }
    len
}

#[inline]
fn sign_of(e: &[f64]) -> f64 {
    // The most significant component is the last one (nonoverlapping, zero-eliminated).
    for &x in e.iter().rev() {
        if x != 0.0 {
            return x;
        }
    }
    0.0
}

/// Twice the signed area of triangle (a, b, c): positive when counter-clockwise,
/// negative when clockwise, zero when collinear (exact sign).
#[inline]
pub fn orient2d(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    let detleft = (a.x - c.x) * (b.y - c.y);
    let detright = (a.y - c.y) * (b.x - c.x);
    let det = detleft - detright;
    let detsum = if detleft > 0.0 {
        if detright <= 0.0 {
            return det;
        }
        detleft + detright
    } else if detleft < 0.0 {
        if detright >= 0.0 {
            return det;
        }
        -detleft - detright
    } else {
        return det;
    };
    let errbound = CCW_ERRBOUND_A * detsum;
    if det >= errbound || -det >= errbound {
        return det;
    }
    orient2d_exact(a, b, c)
}

#[cold]
fn orient2d_exact(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    let (acx, acxt) = two_diff(a.x, c.x);
    let (acy, acyt) = two_diff(a.y, c.y);
    let (bcx, bcxt) = two_diff(b.x, c.x);
    let (bcy, bcyt) = two_diff(b.y, c.y);
    let e_acx = [acxt, acx];
    let e_bcy = [bcyt, bcy];
    let e_acy = [-acyt, -acy];
    let e_bcx = [bcxt, bcx];
    let mut p1 = [0.0; 8];
    let mut p2 = [0.0; 8];
    let mut tmp = [0.0; 8];
    let l1 = expansion_product(&e_acx, &e_bcy, &mut p1, &mut tmp);
    let l2 = expansion_product(&e_acy, &e_bcx, &mut p2, &mut tmp);
    let mut d = [0.0; 16];
    let ld = expansion_sum(&p1[..l1], &p2[..l2], &mut d);
    sign_of(&d[..ld])
}

/// Positive when `d` lies strictly inside the circle through `a`, `b`, `c` (which must be
/// counter-clockwise), negative when strictly outside, zero when cocircular (exact sign).
#[inline]
pub fn incircle(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> f64 {
    let adx = a.x - d.x;
    let bdx = b.x - d.x;
    let cdx = c.x - d.x;
    let ady = a.y - d.y;
    let bdy = b.y - d.y;
    let cdy = c.y - d.y;

    let bdxcdy = bdx * cdy;
    let cdxbdy = cdx * bdy;
    let alift = adx * adx + ady * ady;
    let cdxady = cdx * ady;
    let adxcdy = adx * cdy;
    let blift = bdx * bdx + bdy * bdy;
    let adxbdy = adx * bdy;
    let bdxady = bdx * ady;
    let clift = cdx * cdx + cdy * cdy;

    let det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
    let permanent = (bdxcdy.abs() + cdxbdy.abs()) * alift
        + (cdxady.abs() + adxcdy.abs()) * blift
        + (adxbdy.abs() + bdxady.abs()) * clift;
    let errbound = ICC_ERRBOUND_A * permanent;
    if det > errbound || -det > errbound {
        return det;
    }
    incircle_exact(a, b, c, d)
}

/// Exact determinant of the lifted 3×3 system from exact difference expansions.
#[cold]
fn incircle_exact(a: Vec2, b: Vec2, c: Vec2, d: Vec2) -> f64 {
    let (adx, adxt) = two_diff(a.x, d.x);
    let (ady, adyt) = two_diff(a.y, d.y);
    let (bdx, bdxt) = two_diff(b.x, d.x);
    let (bdy, bdyt) = two_diff(b.y, d.y);
    let (cdx, cdxt) = two_diff(c.x, d.x);
    let (cdy, cdyt) = two_diff(c.y, d.y);
    if adxt == 0.0 && adyt == 0.0 && bdxt == 0.0 && bdyt == 0.0 && cdxt == 0.0 && cdyt == 0.0 {
        return incircle_exact_simple(adx, ady, bdx, bdy, cdx, cdy);
    }
    incircle_full(
        [adx, adxt, ady, adyt],
        [bdx, bdxt, bdy, bdyt],
        [cdx, cdxt, cdy, cdyt],
    )
}

/// Exact incircle from two-term difference expansions `[x, x_tail, y, y_tail]`.
fn incircle_full(a: [f64; 4], b: [f64; 4], c: [f64; 4]) -> f64 {
    let [adx, adxt, ady, adyt] = a;
    let [bdx, bdxt, bdy, bdyt] = b;
    let [cdx, cdxt, cdy, cdyt] = c;
    let ax = [adxt, adx];
    let ay = [adyt, ady];
    let bx = [bdxt, bdx];
    let by = [bdyt, bdy];
    let cx = [cdxt, cdx];
    let cy = [cdyt, cdy];
    // p*q + r*s (16 components max).
    let product_sum = |p: &[f64; 2], q: &[f64; 2], r: &[f64; 2], s: &[f64; 2], out: &mut [f64]| {
        let mut t1 = [0.0; 8];
        let mut t2 = [0.0; 8];
        let mut tt = [0.0; 8];
        let l1 = expansion_product(p, q, &mut t1, &mut tt);
        let l2 = expansion_product(r, s, &mut t2, &mut tt);
        expansion_sum(&t1[..l1], &t2[..l2], out)
    };
    // 2×2 cross terms p*q - r*s.
    let cross =
        |p, q, r: &[f64; 2], s, out: &mut [f64; 16]| product_sum(p, q, &[-r[0], -r[1]], s, out);
    let mut bc = [0.0; 16];
    let mut ca = [0.0; 16];
    let mut ab = [0.0; 16];
    let lbc = cross(&bx, &cy, &cx, &by, &mut bc);
    let lca = cross(&cx, &ay, &ax, &cy, &mut ca);
    let lab = cross(&ax, &by, &bx, &ay, &mut ab);
    let lift = |x, y, out: &mut [f64; 16]| product_sum(x, x, y, y, out);
    let mut la = [0.0; 16];
    let mut lb = [0.0; 16];
    let mut lc = [0.0; 16];
    let lla = lift(&ax, &ay, &mut la);
    let llb = lift(&bx, &by, &mut lb);
    let llc = lift(&cx, &cy, &mut lc);
    lifted_sum_sign::<512, 1024, 1536>(
        [&la[..lla], &lb[..llb], &lc[..llc]],
        [&bc[..lbc], &ca[..lca], &ab[..lab]],
    )
}

/// Exact incircle determinant when the differences are exact doubles.
fn incircle_exact_simple(adx: f64, ady: f64, bdx: f64, bdy: f64, cdx: f64, cdy: f64) -> f64 {
    let cross = |p: f64, q: f64, r: f64, s: f64| -> ([f64; 4], usize) {
        let (x1, y1) = two_product(p, q);
        let (x2, y2) = two_product(r, s);
        let mut out = [0.0; 4];
        let n = expansion_sum(&[y1, x1], &[-y2, -x2], &mut out);
        (out, n)
    };
    let lift = |x: f64, y: f64| -> ([f64; 4], usize) {
        let (x1, y1) = two_product(x, x);
        let (x2, y2) = two_product(y, y);
        let mut out = [0.0; 4];
        let n = expansion_sum(&[y1, x1], &[y2, x2], &mut out);
        (out, n)
    };
    let (bc, lbc) = cross(bdx, cdy, cdx, bdy);
    let (ca, lca) = cross(cdx, ady, adx, cdy);
    let (ab, lab) = cross(adx, bdy, bdx, ady);
    let (la, lla) = lift(adx, ady);
    let (lb, llb) = lift(bdx, bdy);
    let (lc, llc) = lift(cdx, cdy);
    lifted_sum_sign::<32, 64, 96>(
        [&la[..lla], &lb[..llb], &lc[..llc]],
        [&bc[..lbc], &ca[..lca], &ab[..lab]],
    )
}

/// Sign of the incircle determinant `lift[0]·cross[0] + lift[1]·cross[1] +
/// lift[2]·cross[2]` from the lifted terms and the 2×2 cross terms (expansions). `T`
/// bounds the components of each product, `S1` (= 2 `T`) and `S2` (= 3 `T`) those of the
/// partial sums.
fn lifted_sum_sign<const T: usize, const S1: usize, const S2: usize>(
    lift: [&[f64]; 3],
    cross: [&[f64]; 3],
) -> f64 {
    let mut tmp = [0.0f64; T];
    let mut t = [[0.0f64; T]; 3];
    let mut n = [0; 3];
    for k in 0..3 {
        n[k] = expansion_product(lift[k], cross[k], &mut t[k], &mut tmp);
    }
    let mut s1 = [0.0f64; S1];
    let n1 = expansion_sum(&t[0][..n[0]], &t[1][..n[1]], &mut s1);
    let mut s2 = [0.0f64; S2];
    let n2 = expansion_sum(&s1[..n1], &t[2][..n[2]], &mut s2);
    sign_of(&s2[..n2])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Coordinates k / 2^20 with |k| < 2^20: exact integer arithmetic in i128 gives the
    /// reference sign.
    fn exact_orient(a: [i64; 2], b: [i64; 2], c: [i64; 2]) -> i128 {
        let (ax, ay, bx, by, cx, cy) = (
            a[0] as i128,
            a[1] as i128,
            b[0] as i128,
            b[1] as i128,
            c[0] as i128,
            c[1] as i128,
        );
        (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
    }

    fn exact_incircle(a: [i64; 2], b: [i64; 2], c: [i64; 2], d: [i64; 2]) -> i128 {
        let f = |p: [i64; 2]| ((p[0] - d[0]) as i128, (p[1] - d[1]) as i128);
        let (adx, ady) = f(a);
        let (bdx, bdy) = f(b);
        let (cdx, cdy) = f(c);
        let al = adx * adx + ady * ady;
        let bl = bdx * bdx + bdy * bdy;
        let cl = cdx * cdx + cdy * cdy;
        al * (bdx * cdy - cdx * bdy) + bl * (cdx * ady - adx * cdy) + cl * (adx * bdy - bdx * ady)
    }

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn int(&mut self, range: i64) -> i64 {
            (self.next() % (2 * range as u64 + 1)) as i64 - range
        }
    }

    fn to_f(p: [i64; 2], offset: f64) -> Vec2 {
        let s = 1.0 / (1u64 << 20) as f64;
        Vec2::new(offset + p[0] as f64 * s, offset + p[1] as f64 * s)
    }

    #[test]
    fn orient_matches_exact_on_near_degenerate_inputs() {
        let mut rng = Rng(0x9e3779b97f4a7c15);
        let mut zeros = 0;
        for i in 0..20000 {
            // Points on or near a random line: many exact zeros.
            let a = [rng.int(1 << 19), rng.int(1 << 19)];
            let d = [rng.int(1000), rng.int(1000)];
            let k = rng.int(200);
            let j = rng.int(2);
            let b = [a[0] + d[0] * 3, a[1] + d[1] * 3];
            let c = [a[0] + d[0] * k + j, a[1] + d[1] * k];
            // Offset 0.5 (power of two scale): all coordinates still exact doubles.
            let off = if i % 2 == 0 { 0.0 } else { 0.5 };
            let r = exact_orient(a, b, c).signum();
            let got = orient2d(to_f(a, off), to_f(b, off), to_f(c, off));
            assert_eq!(
                got.partial_cmp(&0.0).unwrap() as i32,
                r as i32,
                "{a:?} {b:?} {c:?}"
            );
            if r == 0 {
                zeros += 1;
            }
        }
        assert!(zeros > 1000);
    }

    #[test]
    fn incircle_matches_exact_on_near_cocircular_inputs() {
        let mut rng = Rng(12345);
        let mut zeros = 0;
        // Pythagorean-like: points on integer circles x² + y² = r² (r = 5^k products).
        let circle_pts: Vec<[i64; 2]> = {
            let r2: i64 = 5i64.pow(2) * 13i64.pow(2) * 17i64.pow(2);
            let r = (r2 as f64).sqrt() as i64;
            (-r..=r)
                .filter_map(|x| {
                    let y2 = r2 - x * x;
                    let y = (y2 as f64).sqrt().round() as i64;
                    (y * y == y2).then_some([x, y])
                })
                .flat_map(|p| [p, [p[0], -p[1]]])
                .collect()
        };
        assert!(circle_pts.len() > 20);
        for i in 0..20000 {
            let n = circle_pts.len() as u64;
            let pick = |rng: &mut Rng| circle_pts[(rng.next() % n) as usize];
            let centre = [rng.int(1 << 18), rng.int(1 << 18)];
            let mut p = [
                pick(&mut rng),
                pick(&mut rng),
                pick(&mut rng),
                pick(&mut rng),
            ];
            for q in p.iter_mut() {
                q[0] += centre[0];
                q[1] += centre[1];
            }
            if i % 3 == 1 {
                p[3][0] += rng.int(1);
            }
            let (a, b, c, d) = (p[0], p[1], p[2], p[3]);
            let o = exact_orient(a, b, c);
            if o == 0 {
                continue;
            }
            let (b, c) = if o > 0 { (b, c) } else { (c, b) };
            let off = if i % 2 == 0 { 0.0 } else { 3.0 };
            let r = exact_incircle(a, b, c, d).signum();
            let got = incircle(to_f(a, off), to_f(b, off), to_f(c, off), to_f(d, off));
            assert_eq!(
                got.partial_cmp(&0.0).unwrap() as i32,
                r as i32,
                "{a:?} {b:?} {c:?} {d:?}"
            );
            // The general expansion path on the same input (zero tails).
            let [fa, fb, fc, fd] = [a, b, c, d].map(|p| to_f(p, off));
            let diff = |p: Vec2| [p.x - fd.x, 0.0, p.y - fd.y, 0.0];
            let full = incircle_full(diff(fa), diff(fb), diff(fc));
            assert_eq!(full.partial_cmp(&0.0).unwrap() as i32, r as i32);
            if r == 0 {
                zeros += 1;
            }
        }
        assert!(zeros > 1000);
    }

    #[test]
    fn inexact_differences_are_consistent_under_permutation() {
        // a, b, c on the unit circle centred at (1, 0) (rounded), d within ~2^-60 of the
        // origin (which is on that circle): differences are inexact, so the general path
        // runs. Cyclic permutations must agree.
        let mut rng = Rng(777);
        let mut nonzero = 0;
        for _ in 0..5000 {
            let d = Vec2::new(
                rng.int(1 << 12) as f64 * 2f64.powi(-70),
                rng.int(1 << 12) as f64 * 2f64.powi(-70),
            );
            let mut pts = [Vec2::zeros(); 3];
            for (k, p) in pts.iter_mut().enumerate() {
                let ang = 0.5 + (k as f64) * 1.7 + (rng.int(100) as f64) * 1e-3;
                *p = Vec2::new(1.0 + ang.cos(), ang.sin());
            }
            let [a, b, c] = pts;
            if orient2d(a, b, c) <= 0.0 {
                continue;
            }
            let r1 = incircle(a, b, c, d).signum();
            let r2 = incircle(b, c, a, d).signum();
            let r3 = incircle(c, a, b, d).signum();
            assert_eq!(r1, r2);
            assert_eq!(r1, r3);
            if r1 != 0.0 {
                nonzero += 1;
            }
        }
        assert!(nonzero > 100);
    }
}
