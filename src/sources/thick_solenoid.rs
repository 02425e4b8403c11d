//! Thick finite solenoid (uniform azimuthal current density in a rectangular cross-section)
//! and the thin current sheet it is built from.
//!
//! Frame: the coil axis is the local z axis, the coil is centred on the origin and occupies
//! `r_in ≤ ρ ≤ r_out`, `|z| ≤ L/2`; current counter-clockwise seen from +z for `J > 0`, so
//! `B_z > 0` at the centre. Units: m, A/m² (J), A/m (sheet K), T, T/m.
//!
//! Method. A thin sheet of radius `r`, `z1 ≤ z' ≤ z2`, surface current `K`, has the closed
//! form of Derby & Olbert, Am. J. Phys. 78 (2010) 229 (with `ζ_e = z − z_e`,
//! `g_e² = (r+ρ)² + ζ_e²`, `kc_e² = ((r−ρ)² + ζ_e²)/g_e²`, `γ = (r−ρ)/(r+ρ)`):
//! `B_z = μ0K/π · r/(r+ρ) · Σ_e ±(ζ_e/g_e) cel(kc_e, γ², 1, γ)` and
//! `B_ρ = μ0K/π · Σ_e ±(r/g_e) cel(kc_e, 1, 1, −1)`, where `cel(kc,1,1,−1) = −m H₃(m)` is
//! written through the positive integral `H₃` so that `B_ρ/ρ` keeps full accuracy at the
//! axis (`m_e/ρ = 4r/g_e²`). The thick coil integrates sheets over `r` with composite
//! Gauss–Legendre quadrature (below). Its Jacobian is analytic: a sheet is a stack of
//! loops, so `∂B/∂z = J ∫dr [B_loop(r, ζ₁) − B_loop(r, ζ₂)]` (end-loop fields, evaluated with
//! the same elliptic integrals as the sheet), `∂B_ρ/∂ρ = −B_ρ/ρ − ∂B_z/∂z` (∇·B = 0) and
//! `∂B_z/∂ρ = ∂B_ρ/∂z − μ0 J χ` (Ampère, `(∇×B)_φ = μ0 J`), with `χ = 1` inside the winding,
//! 0 outside, ½ on a face and ¼ on an edge of the cross-section (mean of the one-sided
//! limits, where the Jacobian jumps).
//!
//! Quadrature in r. The integrands, as functions of the sheet radius, are analytic except at
//! the complex points `r = ρ ± i ζ_e` (where the point would lie on a sheet edge / end loop)
//! and, when the point lies inside the coil's z range, the jump of `B_z` across the sheet at
//! `r = ρ`. The interval is split at `r = ρ` when the point's ρ lies in the winding (and it is
//! inside or near the z range; the split is mirror-symmetric so principal values on the end
//! faces cancel exactly). Each sub-interval gets the number of nodes `n` that the Bernstein
//! ellipse through the nearest singularity predicts for ~1e-15 (`ρ_B^{−2n} ≤ e^{−34.6}`),
//! at least 3; if more than 16 are needed it is bisected. Far from the coil this gives
//! 3 nodes, a few winding thicknesses away 4–6, and near or inside the winding a geometric
//! refinement towards the singularity.
//!
//! Far beyond an end plane (cancellation factor `κ = ζ g²/((r_in+ρ)² L) > 300`, i.e. far
//! along the axis direction) the two end terms of each sheet cancel, so there the coil is
//! integrated instead as a tensor Gauss–Legendre sum of closed-form loops over the
//! cross-section (few nodes: the point is far).
//!
//! Singular behaviour: B is finite everywhere; the Jacobian diverges logarithmically at the
//! four edges of the cross-section (finite values are returned arbitrarily close).
//!
//! Work bound and non-finite arguments. The adaptive quadrature evaluates at most
//! `MAX_INTERVALS` (4096) sub-intervals per point and every elliptic iteration at most
//! `MAX_AGM_STEPS` (40) steps (`super::elliptic`). A point or coil whose geometry overflows
//! (coordinates or sizes near 1e154 m and beyond, where `g² = (r+ρ)² + ζ²` is infinite), a
//! non-finite point, or a point the quadrature cannot resolve within the bound gets a
//! field and Jacobian of NaN, promptly — never a wrong finite number and never a hang. The
//! source files bound every size and position (src/io/files/source_toml.rs), so only a caller's
//! extreme field point can meet this.

use super::axisym::{AxisFrame, CylindricalField};
use super::circular_loop::{LOOP_WIRE_TOL, loop_field_cylindrical};
use super::elliptic::{CelStart, bulirsch, loop_integrals};
use super::gauss::rule;
use super::model::ThickSolenoid;
use crate::math::{FieldSample, FieldSource, MU0, Vec3};
use std::f64::consts::PI;

/// Largest Gauss–Legendre rule used per sub-interval before bisecting.
const NMAX: usize = 16;
/// Smallest rule (polynomial part of the far field).
const NMIN: usize = 3;
/// `2 n ln ρ_B ≥ TOL_EXP` selects n (≈ 1.5e-15 nominal).
const TOL_EXP: f64 = 34.0;
/// Bisection depth limit (reached only below `hmin`-sized intervals in practice).
const MAX_DEPTH: u32 = 64;
/// Work bound of one point's adaptive quadrature: most sub-intervals evaluated. The
/// geometric refinement towards a singularity needs ≲ 4 × 2 × 48 ≈ 400; a point needing
/// more is reported as not converged (NaN, module docs).
const MAX_INTERVALS: usize = 4096;

/// Cancellation factor of the sheet formulas above which [`loops_2d`] is used.
const KAPPA_LOOPS: f64 = 300.0;

/// Nodes for ~1e-15 from the Bernstein parameter (at least [`NMIN`], at most the table).
#[inline(always)]
pub(crate) fn nodes_for(rb: f64) -> usize {
    let lr = rb.ln();
    if lr > 0.0 {
        ((TOL_EXP / (2.0 * lr)).ceil() as usize).clamp(NMIN, super::gauss::MAX_NODES)
    } else {
        super::gauss::MAX_NODES
    }
}

/// Far-from-the-ends evaluation: tensor Gauss–Legendre quadrature of closed-form loop
/// fields over the (r, z') cross-section. Only used where the point is far (κ > 300), so
/// the integrand is analytic over the whole cross-section; node counts from the Bernstein
/// ellipses through the nearest singularities `z' = z ± i·dist(ρ, [r_in, r_out])` and
/// `r = ρ ± i·dist(z, [−L/2, L/2])`.
fn loops_2d(r_in: f64, r_out: f64, length: f64, j: f64, rho: f64, z: f64) -> CylindricalField {
    let hl = 0.5 * length;
    let dr = (r_in - rho).max(rho - r_out).max(0.0);
    let dz = (z.abs() - hl).max(0.0);
    let nz = nodes_for(bernstein(-hl, hl, z, dr));
    let nr = nodes_for(bernstein(r_in, r_out, rho, dz).min(bernstein(r_in, r_out, -rho, dz)));
    let (gz, gr) = (rule(nz), rule(nr));
    let (mr, hr) = (0.5 * (r_in + r_out), 0.5 * (r_out - r_in));
    let mut acc = [0.0f64; 6];
    for (xr, wr) in gr.x.iter().zip(&gr.w) {
        let r = hr * *xr + mr;
        for (xz, wz) in gz.x.iter().zip(&gz.w) {
            let zp = hl * xz;
            if let Some(f) = loop_field_cylindrical(r, 1.0, rho, z - zp) {
                let w = wr * wz;
                acc[0] += w * f.b_rho_over_rho;
                acc[1] += w * f.b_z;
                acc[2] += w * f.db_rho_dz;
                acc[3] += w * f.db_z_dz;
            }
        }
    }
    let c = j * hr * hl;
    CylindricalField::from_maxwell(rho, c * acc[0], c * acc[1], c * acc[2], c * acc[3], 0.0)
}

/// Sheet (per unit surface current) and end-loop (per unit current) terms of `L` ends at
/// once, without the common factor μ0/π. Lane `i` is the end at axial offset `ζ = zeta[i]` of
/// the sheet of radius `r = ρ + δ`, `δ = delta[i]` (passed exactly): returns, per lane,
/// `[ζ/g·cel(kc,γ²,1,γ), (r/g)(4r/g²)H₃, B_z^loop, B_ρ^loop]` (`γ = δ/(r+ρ)`), or `None` if
/// an elliptic iteration did not converge (overflowing geometry, module docs). All ends run
/// through one lane-batched Bulirsch iteration ([`bulirsch`]).
#[inline(always)]
fn end_terms<const L: usize>(delta: &[f64; L], zeta: &[f64; L], rho: f64) -> Option<[[f64; 4]; L]> {
    let mut r = [0.0f64; L];
    let mut gam = [0.0f64; L];
    let mut ig = [0.0f64; L];
    let mut ig2 = [0.0f64; L];
    let mut kc2 = [0.0f64; L];
    let mut m = [0.0f64; L];
    let mut kc = [0.0f64; L];
    let mut start = [CelStart::default(); L];
    for i in 0..L {
        let ri = rho + delta[i];
        let si = ri + rho;
        let gi = delta[i] / si;
        let z = zeta[i];
        let g2 = si * si + z * z;
        let i2 = 1.0 / g2;
        r[i] = ri;
        gam[i] = gi;
        ig2[i] = i2;
        ig[i] = i2.sqrt();
        kc2[i] = (delta[i] * delta[i] + z * z) * i2;
        m[i] = 4.0 * ri * rho * i2;
        kc[i] = kc2[i].sqrt();
        // cel(kc, γ², 1, γ) with √(γ²) = |γ| (γ = 0 only off the z range, where both ends'
        // jumps cancel: run p = 1, b = 0 and take the mean value K below)
        start[i] = if gi != 0.0 {
            CelStart::sqrt_p(gi.abs(), 1.0, gi)
        } else {
            CelStart::sqrt_p(1.0, 1.0, 0.0)
        };
    }
    let el = bulirsch(&kc, Some(&start))?;
    let mut t = [[0.0f64; 4]; L];
    for i in 0..L {
        let (b, d) = (el.b[i], el.d[i]);
        let c = if gam[i] != 0.0 { el.general[i] } else { b + d };
        let li = loop_integrals(m[i], kc2[i], b, d, el.h3[i]);
        let cl = r[i] * ig2[i] * ig[i];
        let mh5 = 3.0 * m[i] * li.h5;
        // end-loop B_z: far form, or (m > ½) the form exactly antisymmetric about the wire
        let bz = if m[i] <= 0.5 {
            r[i] * li.j3 - rho * mh5
        } else {
            delta[i] * li.j3 + 2.0 * rho * li.d
        };
        t[i] = [
            zeta[i] * ig[i] * c,
            4.0 * r[i] * r[i] * ig[i] * ig2[i] * li.h3,
            cl * bz,
            cl * zeta[i] * mh5,
        ];
    }
    Some(t)
}

/// `Σ_i w_i f(δ_i)` of the integrand `f(δ) = [B_z sheet, B_ρ/ρ sheet, ΔB_z end loops,
/// ΔB_ρ end loops]` at sheet radius `r = ρ + δ` (all without μ0/π), from the [`end_terms`]
/// of each node's ends `ζ₁` (`end1`) and `ζ₂` (`end2`).
#[inline(always)]
fn weighted_sum(
    w: &[f64],
    delta: &[f64],
    rho: f64,
    end1: &[[f64; 4]],
    end2: &[[f64; 4]],
) -> [f64; 4] {
    // −0 is the exact additive identity: one node of weight 1 (the sheet) gets its terms
    // bit for bit, signed zeros included.
    let mut part = [-0.0f64; 4];
    for i in 0..w.len() {
        let r = rho + delta[i];
        let fac = r / (r + rho);
        let (a, b) = (&end1[i], &end2[i]);
        part[0] += w[i] * fac * (a[0] - b[0]);
        part[1] += w[i] * (b[1] - a[1]);
        part[2] += w[i] * (a[2] - b[2]);
        part[3] += w[i] * (a[3] - b[3]);
    }
    part
}

/// Lanes of the batched interval evaluation (two ends per node).
const LMAX: usize = 2 * NMAX;

/// Gauss–Legendre sum over one sub-interval `δ ∈ [mid − half, mid + half]` of the
/// integrand of [`weighted_sum`] (not yet multiplied by `half`), with `n` nodes: the `2n`
/// ends form the lanes of one [`end_terms`] call.
#[inline]
fn interval_terms(n: usize, mid: f64, half: f64, rho: f64, z1: f64, z2: f64) -> [f64; 4] {
    // One arm per node count: the lane count must be a compile-time constant for the lane
    // loops to be unrolled and vectorised, and padding a smaller n into a wider arm would
    // cost a full Bulirsch evaluation per idle lane; over a cavern's points a few small n
    // dominate. The arms are one source (`interval_lanes`), monomorphised.
    match n {
        3 => interval_lanes::<6>(mid, half, rho, z1, z2),
        4 => interval_lanes::<8>(mid, half, rho, z1, z2),
        5 => interval_lanes::<10>(mid, half, rho, z1, z2),
        6 => interval_lanes::<12>(mid, half, rho, z1, z2),
        7 => interval_lanes::<14>(mid, half, rho, z1, z2),
        8 => interval_lanes::<16>(mid, half, rho, z1, z2),
        9 => interval_lanes::<18>(mid, half, rho, z1, z2),
        10 => interval_lanes::<20>(mid, half, rho, z1, z2),
        11 => interval_lanes::<22>(mid, half, rho, z1, z2),
        12 => interval_lanes::<24>(mid, half, rho, z1, z2),
        13 => interval_lanes::<26>(mid, half, rho, z1, z2),
        14 => interval_lanes::<28>(mid, half, rho, z1, z2),
        15 => interval_lanes::<30>(mid, half, rho, z1, z2),
        _ => interval_lanes::<LMAX>(mid, half, rho, z1, z2),
    }
}

/// [`interval_terms`] with `L = 2n` lanes fixed at compile time.
#[inline(always)]
fn interval_lanes<const L: usize>(mid: f64, half: f64, rho: f64, z1: f64, z2: f64) -> [f64; 4] {
    let n = L / 2;
    let gr = rule(n);
    let mut delta = [0.0f64; L];
    let mut zeta = [0.0f64; L];
    for i in 0..n {
        let d = half * gr.x[i] + mid;
        delta[i] = d;
        delta[i + n] = d;
        zeta[i] = z1;
        zeta[i + n] = z2;
    }
    let Some(t) = end_terms(&delta, &zeta, rho) else {
        return [f64::NAN; 4];
    };
    weighted_sum(&gr.w, &delta[..n], rho, &t[..n], &t[n..])
}

/// Semi-axis parameter ρ_B of the Bernstein ellipse of `[lo, hi]` through `x + i y`.
#[inline(always)]
pub(crate) fn bernstein(lo: f64, hi: f64, x: f64, y: f64) -> f64 {
    let il = 2.0 / (hi - lo);
    let zx = (2.0 * x - (lo + hi)) * 0.5 * il;
    let zy = y * il;
    let zy2 = zy * zy;
    let a = 0.5 * (((zx - 1.0) * (zx - 1.0) + zy2).sqrt() + ((zx + 1.0) * (zx + 1.0) + zy2).sqrt());
    a + (a * a - 1.0).max(0.0).sqrt()
}

/// The adaptive quadrature in δ = r − ρ for one field point.
struct Quad {
    rho: f64,
    z1: f64,
    z2: f64,
    y1: f64,
    y2: f64,
    hmin: f64,
    /// Sub-intervals left of the [`MAX_INTERVALS`] budget.
    budget: std::cell::Cell<usize>,
}

impl Quad {
    /// Add the integral over `δ ∈ [lo, hi]` into `acc`: one Gauss–Legendre rule if the
    /// Bernstein estimate allows ≤ NMAX nodes (or the interval is below `hmin`, or the
    /// depth limit is hit), else bisect (recursion depth ≤ log2(width/hmin) + 1 ≈ 48).
    fn integrate(&self, lo: f64, hi: f64, depth: u32, acc: &mut [f64; 4]) {
        let left = self.budget.get();
        if left == 0 {
            *acc = [f64::NAN; 4]; // not converged within the work bound (module docs)
            return;
        }
        self.budget.set(left - 1);
        let len = hi - lo;
        let rb = bernstein(lo, hi, 0.0, self.y1)
            .min(bernstein(lo, hi, 0.0, self.y2))
            .min(bernstein(lo, hi, -2.0 * self.rho, 0.0));
        let lr = rb.ln();
        let need = if lr > 0.0 {
            (TOL_EXP / (2.0 * lr)).ceil()
        } else {
            f64::INFINITY
        };
        let mid = 0.5 * (lo + hi);
        if need > NMAX as f64 && len > self.hmin && depth < MAX_DEPTH {
            self.integrate(lo, mid, depth + 1, acc);
            self.integrate(mid, hi, depth + 1, acc);
            return;
        }
        let n = (need as usize).clamp(NMIN, NMAX);
        let half = 0.5 * len;
        let part = interval_terms(n, mid, half, self.rho, self.z1, self.z2);
        for q in 0..4 {
            acc[q] += half * part[q];
        }
    }
}

/// Cylindrical field and derivatives of a thick solenoid (see the module docs) at local
/// `(rho ≥ 0, z)`: inner/outer radius `r_in < r_out` (m), `length` (m), current density `j`
/// (A/m²).
pub fn thick_solenoid_field_cylindrical(
    r_in: f64,
    r_out: f64,
    length: f64,
    j: f64,
    rho: f64,
    z: f64,
) -> CylindricalField {
    let hl = 0.5 * length;
    let width = r_out - r_in;
    let hmin = 1e-14 * width;
    // Points within 1e-13 winding widths of an end plane are put on it: the end-loop
    // integral is then an exact principal value (mean of both sides) and χ = ½ matches it.
    let ftol = 1e-13 * width;
    let z = if (z - hl).abs() <= ftol {
        hl
    } else if (z + hl).abs() <= ftol {
        -hl
    } else {
        z
    };
    let z1 = z + hl;
    let z2 = z - hl;
    // Beyond an end plane the sheet formulas are differences of two end terms; far along
    // the axis they cancel like κ ≈ ζ g²/((r_in+ρ)² L). There, integrate loops over the
    // cross-section instead (all contributions of one sign, no cancellation).
    if z1 * z2 > 0.0 {
        let zm = z1.abs().min(z2.abs());
        let s2 = (r_in + rho) * (r_in + rho);
        let kappa = zm * (zm * zm + s2) / (s2 * length);
        if kappa > KAPPA_LOOPS {
            return loops_2d(r_in, r_out, length, j, rho, z);
        }
    }
    let da = r_in - rho;
    let db = r_out - rho;
    let q = Quad {
        rho,
        z1,
        z2,
        y1: z1.abs(),
        y2: z2.abs(),
        hmin,
        budget: std::cell::Cell::new(MAX_INTERVALS),
    };
    let mut acc = [0.0f64; 4];
    let inside_r = rho > r_in && rho < r_out;
    if inside_r && ((z2 <= 0.0 && z1 >= 0.0) || z1.abs().min(z2.abs()) < width) {
        let hs = (-da).min(db);
        q.integrate(-hs, 0.0, 0, &mut acc);
        q.integrate(0.0, hs, 0, &mut acc);
        if -da > hs {
            q.integrate(da, -hs, 0, &mut acc);
        }
        if db > hs {
            q.integrate(hs, db, 0, &mut acc);
        }
    } else {
        q.integrate(da, db, 0, &mut acc);
    }
    let c = MU0 / PI * j;
    let chi = |v: f64, lo: f64, hi: f64| {
        if v > lo && v < hi {
            1.0
        } else if v == lo || v == hi {
            0.5
        } else {
            0.0
        }
    };
    let inside = chi(rho, r_in, r_out) * chi(z, -hl, hl);
    let t = acc.map(|v| c * v);
    CylindricalField::from_maxwell(rho, t[1], t[0], t[3], t[2], MU0 * j * inside)
}

/// Thin cylindrical current sheet of `radius` (m) between `z1 < z2` (m, local axis) with
/// azimuthal surface current density `k` (A/m): cylindrical field and derivatives at
/// `(rho, z)` (closed form, Derby & Olbert 2010; Jacobian from the end loops as above).
/// On the sheet (`ρ = radius`, `z1 < z < z2`) `B_z` jumps by `μ0 K`; the returned value there
/// is the mean. `None` within `1e-12·radius` of an edge circle (where `B_ρ` diverges like a log).
pub fn sheet_field_cylindrical(
    radius: f64,
    z1: f64,
    z2: f64,
    k: f64,
    rho: f64,
    z: f64,
) -> Option<CylindricalField> {
    let delta = radius - rho;
    let (a1, a2) = (z - z1, z - z2);
    let tol2 = (LOOP_WIRE_TOL * radius).powi(2);
    if delta * delta + a1 * a1 <= tol2 || delta * delta + a2 * a2 <= tol2 {
        return None;
    }
    let ends = |zeta| end_terms(&[delta], &[zeta], rho).unwrap_or([[f64::NAN; 4]]);
    let t = weighted_sum(&[1.0], &[delta], rho, &ends(a1), &ends(a2));
    let t = t.map(|v| MU0 / PI * k * v);
    Some(CylindricalField::from_maxwell(
        rho, t[1], t[0], t[3], t[2], 0.0,
    ))
}

/// Exact on-axis field `B_z(0, 0, z)` (T) of a thick solenoid centred at z = 0 (SPEC §2):
/// `μ0 J/2 · [ζ₁ ln((r_out+√(r_out²+ζ₁²))/(r_in+√(r_in²+ζ₁²))) − ζ₂ ln(…ζ₂…)]`, `ζ_{1,2} = z ± L/2`
/// (logs evaluated with `ln_1p`). Far from the coil the two terms cancel: the relative
/// rounding error grows like `(|z|/r)²·|z|/L`·1e-16 (≈1e-13 at 100 m for the FCC-hh main
/// coil); the off-axis kernel has no such loss.
pub fn thick_solenoid_axial_field(r_in: f64, r_out: f64, length: f64, j: f64, z: f64) -> f64 {
    // ln((r_o + S_o)/(r_i + S_i)) = ln1p((r_o − r_i + (r_o² − r_i²)/(S_o + S_i)) / (r_i + S_i))
    let t = |zeta: f64| {
        let (so, si) = (r_out.hypot(zeta), r_in.hypot(zeta));
        let dr = r_out - r_in;
        zeta * ((dr + dr * (r_out + r_in) / (so + si)) / (r_in + si)).ln_1p()
    };
    0.5 * MU0 * j * (t(z + 0.5 * length) - t(z - 0.5 * length))
}

impl ThickSolenoid {
    /// Central field per unit current density (T per A/m²) of a thick solenoid:
    /// `μ0 (L/2) ln((r_out + √(r_out² + L²/4)) / (r_in + √(r_in² + L²/4)))`.
    pub fn central_field_per_current_density(r_in: f64, r_out: f64, length: f64) -> f64 {
        thick_solenoid_axial_field(r_in, r_out, length, 1.0, 0.0)
    }

    /// Current density (A/m²) that gives the central field `b0` (T).
    pub fn current_density_for_central_field(r_in: f64, r_out: f64, length: f64, b0: f64) -> f64 {
        b0 / Self::central_field_per_current_density(r_in, r_out, length)
    }
}

/// B (T) and Jacobian (T/m) of the thick solenoid `s` at the global point `point` (m).
pub fn thick_solenoid_field_and_jacobian(s: &ThickSolenoid, point: &Vec3) -> FieldSample {
    let mut out = FieldSample::ZERO;
    s.accumulate_field(std::slice::from_ref(point), std::slice::from_mut(&mut out));
    out
}

impl FieldSource for ThickSolenoid {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        let frame = AxisFrame::new(self.center, self.axis);
        let (r_in, r_out, length, j) = (
            self.inner_radius,
            self.outer_radius,
            self.length,
            self.current_density,
        );
        let field = |rho, z| {
            Some(thick_solenoid_field_cylindrical(
                r_in, r_out, length, j, rho, z,
            ))
        };
        for (p, o) in points.iter().zip(out.iter_mut()) {
            frame.accumulate_source(p, field, o);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fcc_hh_sanity_numbers() {
        let j = ThickSolenoid::current_density_for_central_field(5.45, 6.0, 19.0, 4.0);
        assert!((j - 6.757259e6).abs() < 5e-7 * j, "{j}");
        let j = ThickSolenoid::current_density_for_central_field(2.80, 3.07, 3.4, 4.0);
        assert!((j - 2.351382e7).abs() < 5e-7 * j, "{j}");
        let f = thick_solenoid_field_cylindrical(5.45, 6.0, 19.0, 6.757259e6, 0.0, 0.0);
        assert!((f.b_z - 4.0).abs() < 1e-5, "{}", f.b_z);
    }

    #[test]
    fn axis_matches_closed_form() {
        for z in [0.0, 1.0, 9.0, 9.5, 10.0, 30.0, -4.0] {
            let f = thick_solenoid_field_cylindrical(5.45, 6.0, 19.0, 1e6, 0.0, z);
            let r = thick_solenoid_axial_field(5.45, 6.0, 19.0, 1e6, z);
            assert!(
                (f.b_z - r).abs() < 2e-13 * r.abs().max(1e-3),
                "z={z}: {} vs {r}",
                f.b_z
            );
        }
    }

    #[test]
    fn overflowing_geometry_gives_nan_promptly() {
        let far = |rho: f64, z: f64| thick_solenoid_field_cylindrical(5.45, 6.0, 19.0, 1e6, rho, z);
        for (rho, z) in [(1e308, 0.0), (0.0, -1e308), (1e200, 1e200), (f64::NAN, 0.0)] {
            let f = far(rho, z);
            assert!(f.b_z.is_nan() && f.db_z_dz.is_nan(), "({rho}, {z}): {f:?}");
        }
        // a coil whose size overflows the geometry, at an ordinary point
        let f = thick_solenoid_field_cylindrical(5.45, 1e308, 19.0, 1e6, 1.0, 0.0);
        assert!(f.b_z.is_nan(), "{f:?}");
        let f = thick_solenoid_field_cylindrical(5.45, 6.0, 1e308, 1e6, 1.0, 0.0);
        assert!(f.b_z.is_nan(), "{f:?}");
        // still finite (and tiny) at 1e6 m, the largest coordinate the inputs allow
        let f = far(1e6, 1e6);
        assert!(f.b_z.is_finite() && f.b_z.abs() < 1e-9, "{f:?}");
    }

    #[test]
    fn sheet_interior_jump_is_mu0_k() {
        let k = 1000.0;
        let a = sheet_field_cylindrical(1.0, -1.0, 1.0, k, 1.0 - 1e-9, 0.3).unwrap();
        let b = sheet_field_cylindrical(1.0, -1.0, 1.0, k, 1.0 + 1e-9, 0.3).unwrap();
        assert!(((a.b_z - b.b_z) - MU0 * k).abs() < 1e-8 * MU0 * k);
        assert!((a.b_rho - b.b_rho).abs() < 1e-8 * MU0 * k);
    }
}
