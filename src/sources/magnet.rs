//! Uniformly polarized permanent magnets: cuboid, solid cylinder, sphere.
//!
//! Frame: the magnet's local frame, centred on the magnet (the cuboid's edges and the
//! cylinder's axis along the local axes, cylinder axis = local z). Units: m (sizes, points),
//! T (polarization `J = μ0 M`, B), T/m (Jacobian `G[(i, j)] = ∂B_i/∂x_j`). The model structs
//! ([`CuboidMagnet`](super::CuboidMagnet), [`CylinderMagnet`](super::CylinderMagnet),
//! [`SphereMagnet`](super::SphereMagnet)) rotate points into this frame and
//! the results back (`B = R b`, `G = R g Rᵀ`).
//!
//! Method (all three). A body of uniform magnetization has `H = (∇∇ψ) M`, where
//! `ψ(r) = (1/4π) ∫_V dV'/|r − r'|` is the Newtonian potential of the body (the magnetic
//! potential is `Φ = −M·∇ψ`); so `μ0 H = (∇∇ψ) J`, `G = (∂³ψ) J` (J is constant, so the
//! Jacobian has no contribution from it) and `B = μ0 H + χ J` with `χ` the inside indicator.
//! B is divergence-free and curl-free away from the surfaces (inside too: no currents),
//! so `G` is symmetric and traceless there.
//!
//! * Sphere (diameter `d`, `a = d/2`): outside exactly the dipole `m = J V/μ0`,
//!   `V = π d³/6`; inside `B = 2J/3`, `G = 0`. On the surface `|r| = a` (to 1e-15 relative)
//!   the mean of the inside and outside limits of B and G is returned.
//! * Cuboid (full sides `(2a, 2b, 2c)`): the corner sums of Yang (IEEE Trans. Magn. 26
//!   (1990) 1283), Engel-Herbert & Hesjedal (J. Appl. Phys. 97 (2005) 074504) and
//!   Camacho & Sosa (Rev. Mex. Fís. E 59 (2013) 8), written here through ψ: with
//!   `u = r − corner`, `s_c = ±1` (product over axes of +1 for an upper corner),
//!   `ψ_ii = (1/4π) Σ s_c atan(u_j u_k /(u_i R))` and, for `i ≠ k` with `l` the third axis,
//!   `ψ_ik = −(1/4π) Σ s_c ln(u_l + R)`; the Jacobian needs the third derivatives
//!   `ψ_xyz = −(1/4π) Σ s_c/R`, `ψ_iik = −(1/4π) Σ s_c u_i /(R (u_l + R))` and
//!   `ψ_iii = −Σ_{k≠i} ψ_kki` (Laplace). The log and `1/(R(u_l+R))` terms are evaluated per
//!   edge (the two corners sharing `u_i, u_k`) in forms without cancellation (see
//!   `edge_terms`). The corner sums cancel far away (relative rounding ~1e-16·(r/a)³, about
//!   1e-13 at the switch), so beyond [`FAR_RADII`] circumradii `r_c` the cuboid is evaluated
//!   as a 5×5×5 Gauss–Legendre sum of point dipoles over its volume: along axis i the
//!   integrand is analytic in a Bernstein ellipse of parameter `ρ ≥ 2 r/h_i ≥ 2·FAR_RADII·r_c/h_i`,
//!   so the error is `≲ ρ^{−10}`: 4e-16 for a cube at the switch, 1e-13 at worst (a needle),
//!   falling like `r^{−10}` beyond. Measured against a 24³-node quadrature: ≤ 2e-13 over
//!   1.5–1000 circumradii (tests/field/permanent_magnets.rs).
//! * Cylinder (radius `a = d/2`, half-height `c = h/2`), `J = J_z ẑ + J_t` split in an axial
//!   and a diametral part:
//!   - axial: exactly the field of the equivalent surface current `K = J_z/μ0` on the mantle,
//!     the closed-form sheet of Derby & Olbert (Am. J. Phys. 78 (2010) 229) with Bulirsch's
//!     `cel` ([`sheet_field_cylindrical`]); far beyond an end plane (cancellation factor
//!     `κ = ζ g²/(a² h) > 300`, as for the thick solenoid) and beyond [`FAR_RADII`]
//!     circumradii (where the sheet's elliptic combinations cancel like `(ρ/a)²`) a
//!     Gauss–Legendre sum of closed-form loops over z' instead (nodes from the Bernstein
//!     ellipse through the loops' singularity, ~1e-15).
//!   - diametral (`J_t` along local x after a rotation about z): `ψ` is axisymmetric, so with
//!     `g = ∇ψ` the field is `μ0 H = (a cos φ, −b sin φ, c cos φ)` in `(ρ̂, φ̂, ẑ)` with
//!     `b = g_ρ/ρ`, `a = ∂_ρ g_ρ = −b − B_z^ax`, `c = ∂_z g_ρ = B_ρ^ax` (`B^ax`: the axial
//!     magnet's field per unit `J_z`, from the sheet above; Laplace `∇²ψ = −χ`). The one new
//!     function is `b = −((ρ+a)²/(4πρ²)) Σ_e ±(ζ_e/g_e) [cel(k_e, 1, p, 1) − p cel(k_e, p, 1, 1)]`
//!     (`ζ_e = z ± c`, `g_e² = (ρ+a)² + ζ_e²`, `k_e² = ((ρ−a)² + ζ_e²)/g_e²`,
//!     `p = ((ρ−a)/(ρ+a))²`), the closed form of the mantle-charge integral
//!     `b = −(a²/4π) ∫₀^{2π} sin²φ' Σ_e ±ζ_e/(s² D_e) dφ'` (this is the complete-elliptic form
//!     of the azimuthal integrals of Caciagli et al., JMMM 456 (2018) 423). The ρ- and
//!     z-derivatives come from `∇×H = 0`, `∇·H = 0`: `∂_ρ b = (a − b)/ρ`, `∂_z b = c/ρ`,
//!     `∂_ρ c = ∂_z a`, `∂_ρ a = (b − a)/ρ − ∂_z c`. The closed form divides by
//!     `n² = (4ρa/(ρ+a)²)²` and by ρ, so it is used only where the point is near the mantle
//!     (`q = (ρ² + a² + ζ_min²)/(2ρa) < cosh(1.25)`, `ζ_min` the distance beyond the nearer end
//!     plane, 0 between them: `0.27 a ≲ ρ ≲ 3.4 a`, `n ≥ 0.54`). Elsewhere (near the axis,
//!     far out) the mantle charge `σ = J_t·ρ̂'` is summed over 32 lines by the periodic
//!     trapezoidal rule in φ' with the z'-integral of each line in closed form; that rule's
//!     error is `≈ 2 e^{−32 acosh q} < 1e-17` there for B (the integrand is analytic in the
//!     strip `|Im φ'| < acosh q`; the Jacobian's integrand has higher-order poles, a factor
//!     ~32² more, measured 2e-14 at the switch). This is a quadrature in φ' (exponentially convergent, not a
//!     closed form), documented and tested to 1e-12 against the closed form where both apply.
//!
//! Surfaces. On a face (cuboid), the mantle or an end face (cylinder) or the surface
//! (sphere) B jumps; the value returned there is the mean of both one-sided limits (the
//! `atan` terms of a face plane are 0, `χ = ½`), and G is finite (for flat faces it is
//! continuous across them). On the cuboid's edges and corners and on the cylinder's rim
//! circles B diverges like a logarithm: there the kernels return `None` (the model sets
//! `FieldSample::on_source` and adds nothing; magpylib returns 0 there). A point within
//! 1e-12 radii of a rim circle (cylinder, as the sheet kernel) or exactly on an edge line
//! segment (cuboid: any non-finite intermediate for a finite point) counts as on it; points
//! off them get finite values however close (G grows like 1/distance).
//!
//! Non-finite or overflowing points give NaN (crate rule, `super` module docs).

use super::axisym::{CylindricalField, cylindrical_to_cartesian};
use super::circular_loop::loop_field_cylindrical;
use super::dipole::dipole_field_and_jacobian;
use super::elliptic::cel;
use super::gauss::rule;
use super::thick_solenoid::{bernstein, nodes_for, sheet_field_cylindrical};
use crate::math::{MU0, Mat3, Vec3};
use std::f64::consts::PI;

/// Beyond this many circumradii from its centre a cuboid is evaluated by the volume
/// quadrature of point dipoles and the axial part of a cylinder by a sum of loops (module
/// docs).
pub const FAR_RADII: f64 = 10.0;

/// Gauss–Legendre nodes per axis of the cuboid's far-field volume quadrature.
const FAR_NODES: usize = 5;

/// Lines of the cylinder's trapezoidal rule in φ'.
const RING_LINES: usize = 32;

/// `acosh q` above which the trapezoidal rule is used for the diametral cylinder.
const RING_ACOSH_MIN: f64 = 1.25;

/// Cancellation factor above which the axial cylinder is a Gauss sum of loops.
const KAPPA_LOOPS: f64 = 300.0;

#[inline]
fn nan_pair() -> (Vec3, Mat3) {
    (Vec3::repeat(f64::NAN), Mat3::repeat(f64::NAN))
}

/// Inside indicator along one axis: 1 inside `(−h, h)`, ½ on the boundary, 0 outside.
#[inline]
fn chi(v: f64, h: f64) -> f64 {
    let a = v.abs();
    if a < h {
        1.0
    } else if a == h {
        0.5
    } else {
        0.0
    }
}

// ---------------------------------------------------------------------------------------
// sphere

/// B (T) and Jacobian (T/m) at the local point `p` (m, centre at the origin) of a sphere of
/// `diameter` (m) with uniform polarization `j` (T): the dipole `m = J π d³/(6 μ0)` outside,
/// `2J/3` and zero Jacobian inside, the mean of both on the surface (module docs).
pub fn sphere_field_and_jacobian(diameter: f64, j: &Vec3, p: &Vec3) -> (Vec3, Mat3) {
    let a = 0.5 * diameter;
    let r2 = p.norm_squared();
    if !r2.is_finite() {
        return nan_pair();
    }
    let a2 = a * a;
    let inside = (2.0 / 3.0) * j;
    if r2 < a2 * (1.0 - 1e-15) {
        return (inside, Mat3::zeros());
    }
    let m = j * (PI * diameter * diameter * diameter / (6.0 * MU0));
    let (b, g) = dipole_field_and_jacobian(&Vec3::zeros(), &m, p).unwrap_or_else(nan_pair);
    if r2 <= a2 * (1.0 + 1e-15) {
        return (0.5 * (b + inside), 0.5 * g);
    }
    (b, g)
}

// ---------------------------------------------------------------------------------------
// cuboid

/// Per-edge terms of the cuboid sums for the edge along axis `l` at perpendicular offsets
/// with `ρ² = u_i² + u_k²`, from the upper corner's `wu = x_l − h_l` and the lower one's
/// `wd = x_l + h_l` (`wd − wu = 2h_l`): `[ln(wu+Ru) − ln(wd+Rd), f(wu) − f(wd), 1/Ru − 1/Rd]`
/// with `f(w) = 1/(R (w+R))`. Where both corners lie on one side of the point
/// (`wu ≥ 0` or `wd ≤ 0`) each difference is written without cancellation
/// (`ln(w+R) = ln ρ² − ln(R−w)` for `w < 0`); between them the point is beside the edge and
/// `ρ² = 0` means on it (infinite log: the caller reports the edge).
#[inline]
fn edge_terms(rho2: f64, wu: f64, wd: f64, two_h: f64) -> [f64; 3] {
    let ru = (rho2 + wu * wu).sqrt();
    let rd = (rho2 + wd * wd).sqrt();
    let sw = wu + wd;
    let sr = ru + rd;
    let d2 = two_h * sw; // wd² − wu²
    let inv_r = d2 / (ru * rd * sr);
    if wu >= 0.0 {
        let ln = (-two_h * (1.0 + sw / sr) / (wd + rd)).ln_1p();
        let num = d2 * (1.0 + (rho2 + wd * wd + wu * wu) / (rd * wd + ru * wu));
        let f = num / (ru * rd * (wu + ru) * (wd + rd));
        [ln, f, inv_r]
    } else if wd <= 0.0 {
        let ln = (-two_h * (1.0 - sw / sr) / (ru - wu)).ln_1p();
        let f = d2 / (ru * rd * (wd * ru + wu * rd));
        [ln, f, inv_r]
    } else {
        // wu < 0 < wd: beside the edge
        let ln = rho2.ln() - (ru - wu).ln() - (wd + rd).ln();
        let f = (ru - wu) / (ru * rho2) - 1.0 / (rd * (wd + rd));
        [ln, f, inv_r]
    }
}

/// Near-field closed form of the cuboid (module docs) at local `p`, half sides `h`.
fn cuboid_closed_form(h: &Vec3, j: &Vec3, p: &Vec3) -> (Vec3, Mat3) {
    let k = 1.0 / (4.0 * PI);
    // Hessian H[i][k] of ψ and third derivatives: t_iik[i][k] = ψ_iik, t_xyz.
    let mut hess = [[0.0f64; 3]; 3];
    let mut t_iik = [[0.0f64; 3]; 3];
    let mut t_xyz = 0.0;
    for l in 0..3 {
        let (i, kk) = ((l + 1) % 3, (l + 2) % 3);
        let wu = p[l] - h[l];
        let wd = p[l] + h[l];
        let mut s_ln = 0.0;
        let mut s_fi = 0.0;
        let mut s_fk = 0.0;
        let mut s_r = 0.0;
        for si in [1.0, -1.0] {
            let ui = p[i] - si * h[i];
            for sk in [1.0, -1.0] {
                let uk = p[kk] - sk * h[kk];
                let [ln, f, ir] = edge_terms(ui * ui + uk * uk, wu, wd, 2.0 * h[l]);
                let s = si * sk;
                s_ln += s * ln;
                s_fi += s * ui * f;
                s_fk += s * uk * f;
                s_r += s * ir;
            }
        }
        hess[i][kk] = -k * s_ln;
        hess[kk][i] = -k * s_ln;
        t_iik[i][kk] = -k * s_fi;
        t_iik[kk][i] = -k * s_fk;
        if l == 2 {
            t_xyz = -k * s_r;
        }
    }
    // diagonal: corner sums of atan(u_j u_k/(u_i R)); u_i = 0 gives the mean (0) of the
    // two one-sided limits ±π/2.
    for i in 0..3 {
        let (jj, kk) = ((i + 1) % 3, (i + 2) % 3);
        let mut s = 0.0;
        for si in [1.0, -1.0] {
            let ui = p[i] - si * h[i];
            for sj in [1.0, -1.0] {
                let uj = p[jj] - sj * h[jj];
                for sk in [1.0, -1.0] {
                    let uk = p[kk] - sk * h[kk];
                    if ui != 0.0 {
                        let r = (ui * ui + uj * uj + uk * uk).sqrt();
                        s += si * sj * sk * (uj * uk / (ui * r)).atan();
                    }
                }
            }
        }
        hess[i][i] = k * s;
    }
    // third-derivative tensor T[a][b][c], symmetric
    let t = |a: usize, b: usize, c: usize| -> f64 {
        let mut idx = [a, b, c];
        idx.sort_unstable();
        let [x, y, z] = idx;
        if x != y && y != z {
            t_xyz
        } else if x == y && y == z {
            // ψ_iii = −Σ_{k≠i} ψ_kki
            -(0..3).filter(|&q| q != x).map(|q| t_iik[q][x]).sum::<f64>()
        } else if x == y {
            t_iik[x][z]
        } else {
            t_iik[z][x]
        }
    };
    let chi_all = chi(p.x, h.x) * chi(p.y, h.y) * chi(p.z, h.z);
    let mut b = Vec3::zeros();
    let mut g = Mat3::zeros();
    for a in 0..3 {
        b[a] = (0..3).map(|c| hess[a][c] * j[c]).sum::<f64>() + chi_all * j[a];
        for bb in 0..3 {
            g[(a, bb)] = (0..3).map(|c| t(a, bb, c) * j[c]).sum();
        }
    }
    (b, g)
}

/// Far field: Gauss–Legendre sum of point dipoles over the volume of a box of half sides
/// `h` (cuboid) with polarization `j`.
fn cuboid_far(h: &Vec3, j: &Vec3, p: &Vec3) -> (Vec3, Mat3) {
    let gr = rule(FAR_NODES);
    let vol = 8.0 * h.x * h.y * h.z;
    let m0 = j * (vol / (8.0 * MU0));
    let mut b = Vec3::zeros();
    let mut g = Mat3::zeros();
    for (xa, wa) in gr.x.iter().zip(&gr.w) {
        for (xb, wb) in gr.x.iter().zip(&gr.w) {
            for (xc, wc) in gr.x.iter().zip(&gr.w) {
                let q = Vec3::new(h.x * xa, h.y * xb, h.z * xc);
                let m = m0 * (wa * wb * wc);
                if let Some((bi, gi)) = dipole_field_and_jacobian(&q, &m, p) {
                    b += bi;
                    g += gi;
                }
            }
        }
    }
    (b, g)
}

/// B (T) and Jacobian (T/m) at the local point `p` (m, centre at the origin, edges along the
/// local axes) of a cuboid of full side lengths `dimensions` (m) with uniform polarization
/// `j` (T); `None` on an edge or corner (module docs).
pub fn cuboid_field_and_jacobian(dimensions: &Vec3, j: &Vec3, p: &Vec3) -> Option<(Vec3, Mat3)> {
    let h = 0.5 * dimensions;
    let r2 = p.norm_squared();
    if !r2.is_finite() {
        return Some(nan_pair());
    }
    if r2 > FAR_RADII * FAR_RADII * h.norm_squared() {
        return Some(cuboid_far(&h, j, p));
    }
    let (b, g) = cuboid_closed_form(&h, j, p);
    if b.iter().chain(g.iter()).all(|v| v.is_finite()) {
        Some((b, g))
    } else {
        None // on an edge or corner: logarithmic divergence
    }
}

// ---------------------------------------------------------------------------------------
// cylinder

/// Axial part per unit `J_z` (T): the equivalent sheet `K = 1/μ0` on the mantle, or far
/// beyond an end plane (κ > 300) or beyond [`FAR_RADII`] circumradii a Gauss–Legendre sum of
/// loops over z'. `None` on a rim circle.
fn cylinder_axial(a: f64, c: f64, rho: f64, z: f64) -> Option<CylindricalField> {
    let (z1, z2) = (z + c, z - c);
    let far = rho * rho + z * z > FAR_RADII * FAR_RADII * (a * a + c * c);
    if z1 * z2 > 0.0 || far {
        let zm = z1.abs().min(z2.abs());
        let s2 = (a + rho) * (a + rho);
        let kappa = zm * (zm * zm + s2) / (s2 * 2.0 * c);
        if kappa > KAPPA_LOOPS || far {
            let n = nodes_for(bernstein(-c, c, z, (a - rho).abs()));
            let gr = rule(n);
            let mut acc = [0.0f64; 4];
            for (x, w) in gr.x.iter().zip(&gr.w) {
                let f = loop_field_cylindrical(a, 1.0, rho, z - c * x)?;
                acc[0] += w * f.b_rho_over_rho;
                acc[1] += w * f.b_z;
                acc[2] += w * f.db_rho_dz;
                acc[3] += w * f.db_z_dz;
            }
            // loops of current K dz' = (1/μ0) c w
            let s = c / MU0;
            return Some(CylindricalField::from_maxwell(
                rho,
                s * acc[0],
                s * acc[1],
                s * acc[2],
                s * acc[3],
                0.0,
            ));
        }
    }
    sheet_field_cylindrical(a, -c, c, 1.0 / MU0, rho, z)
}

/// `b = g_ρ/ρ` of the module docs in closed form (near the mantle only).
fn diametral_b(a: f64, c: f64, rho: f64, z: f64) -> f64 {
    let sp = rho + a;
    let dm = rho - a;
    let p = (dm / sp) * (dm / sp);
    let mut sum = 0.0;
    for (sgn, zeta) in [(1.0, z + c), (-1.0, z - c)] {
        let g2 = sp * sp + zeta * zeta;
        let kc = ((dm * dm + zeta * zeta) / g2).sqrt();
        let pc = if p > 0.0 {
            p * cel(kc, p, 1.0, 1.0)
        } else {
            0.0
        };
        sum += sgn * zeta / g2.sqrt() * (cel(kc, 1.0, p, 1.0) - pc);
    }
    -(sp * sp) / (4.0 * PI * rho * rho) * sum
}

/// Diametral part per unit `J_x` (T), near the mantle: closed form (module docs). Returns
/// μ0H (not yet plus χ J) and its Jacobian in the local Cartesian frame.
fn diametral_closed(a: f64, c: f64, x: f64, y: f64, z: f64) -> Option<(Vec3, Mat3)> {
    let rho = x.hypot(y);
    let ax = cylinder_axial(a, c, rho, z)?;
    let (co, si) = (x / rho, y / rho);
    let b = diametral_b(a, c, rho, z);
    let aa = -b - ax.b_z;
    let cc = ax.b_rho;
    let e = aa - b;
    let b_z = ax.b_rho_over_rho;
    let b_r = e / rho;
    let c_z = ax.db_rho_dz;
    let a_z = -b_z - ax.db_z_dz;
    let a_r = -e / rho - c_z;
    let c_r = a_z;
    let e_r = a_r - b_r;
    let e_z = a_z - b_z;
    let h = Vec3::new(b + e * co * co, e * co * si, cc * co);
    // (∂_ρ, ∂_φ, ∂_z) of each Cartesian component
    let d = [
        [b_r + e_r * co * co, -2.0 * e * co * si, b_z + e_z * co * co],
        [e_r * co * si, e * (co * co - si * si), e_z * co * si],
        [c_r * co, -cc * si, c_z * co],
    ];
    let mut g = Mat3::zeros();
    for i in 0..3 {
        let [dr, dp, dz] = d[i];
        g[(i, 0)] = co * dr - si / rho * dp;
        g[(i, 1)] = si * dr + co / rho * dp;
        g[(i, 2)] = dz;
    }
    Some((h, g))
}

/// Field (per unit line charge, without 1/4π) and Jacobian at `(px, py, z)` relative to a
/// line at the origin of the xy-plane spanning `z' ∈ [−c, c]`: `E = ∫ (r − r')/|r − r'|³ dz'`.
#[inline]
fn line_field(px: f64, py: f64, z: f64, c: f64) -> (Vec3, Mat3) {
    let s2 = px * px + py * py;
    let (z1, z2) = (z + c, z - c);
    let d1 = (s2 + z1 * z1).sqrt();
    let d2 = (s2 + z2 * z2).sqrt();
    let nn = 4.0 * c * z; // ζ1² − ζ2²
    let ez = nn / (d1 * d2 * (d1 + d2));
    // 1/D1³ − 1/D2³ = (D2 − D1)(D1² + D1D2 + D2²)/(D1³D2³)
    let dd = -nn / (d1 + d2);
    let inv3 = dd * (d1 * d1 + d1 * d2 + d2 * d2) / (d1 * d1 * d1 * d2 * d2 * d2);
    let (df, ddf_ds2, ezz);
    if z1 * z2 > 0.0 {
        let den = d1 * d2 * (z1 * d2 + z2 * d1);
        df = nn / den;
        let dden = ((d1 * d1 + d2 * d2) * (z1 * d2 + z2 * d1) + d1 * d2 * (z1 * d1 + z2 * d2))
            / (2.0 * d1 * d2);
        ddf_ds2 = -nn * dden / (den * den);
        ezz = -(2.0 * df + 2.0 * s2 * ddf_ds2);
    } else {
        df = (z1 / d1 - z2 / d2) / s2;
        // Q(ζ) = −ζ(2D² + s²)/(s⁴D³);  ∂ΔF/∂(s²) = (Q1 − Q2)/2
        let q = |zeta: f64, d: f64| -zeta * (2.0 * d * d + s2) / (s2 * s2 * d * d * d);
        ddf_ds2 = 0.5 * (q(z1, d1) - q(z2, d2));
        ezz = z1 / (d1 * d1 * d1) - z2 / (d2 * d2 * d2);
    }
    let e = Vec3::new(px * df, py * df, ez);
    let dj = 2.0 * ddf_ds2;
    let g = Mat3::new(
        df + px * px * dj,
        px * py * dj,
        px * inv3,
        px * py * dj,
        df + py * py * dj,
        py * inv3,
        px * inv3,
        py * inv3,
        ezz,
    );
    (e, g)
}

/// Diametral part per unit `J_x` by the trapezoidal rule over the mantle lines (module
/// docs): μ0H and its Jacobian.
fn diametral_ring(a: f64, c: f64, p: &Vec3) -> (Vec3, Mat3) {
    let n = RING_LINES;
    let w = a / (4.0 * PI) * (2.0 * PI / n as f64);
    let mut h = Vec3::zeros();
    let mut g = Mat3::zeros();
    for k in 0..n {
        let (s, co) = (2.0 * PI * k as f64 / n as f64).sin_cos();
        let (e, ge) = line_field(p.x - a * co, p.y - a * s, p.z, c);
        h += e * (w * co);
        g += ge * (w * co);
    }
    (h, g)
}

/// B (T) and Jacobian (T/m) at the local point `p` (m, centre at the origin, axis = local z)
/// of a solid cylinder of `diameter` and `height` (m) with uniform polarization `j` (T);
/// `None` on a rim circle (module docs).
pub fn cylinder_field_and_jacobian(
    diameter: f64,
    height: f64,
    j: &Vec3,
    p: &Vec3,
) -> Option<(Vec3, Mat3)> {
    let a = 0.5 * diameter;
    let c = 0.5 * height;
    if !p.norm_squared().is_finite() {
        return Some(nan_pair());
    }
    let rho = p.x.hypot(p.y);
    let mut b = Vec3::zeros();
    let mut g = Mat3::zeros();
    if j.z != 0.0 {
        let f = cylinder_axial(a, c, rho, p.z)?;
        let (bl, gl) = cylindrical_to_cartesian(p, &f);
        b += bl * j.z;
        g += gl * j.z;
    }
    let jt = j.x.hypot(j.y);
    if jt != 0.0 {
        // rotate so that J_t is along local x
        let (sa, ca) = (j.y / jt, j.x / jt);
        let rot = Mat3::new(ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0);
        let q = rot.tr_mul(p);
        let zmin = (q.z.abs() - c).max(0.0);
        let qq = (rho * rho + a * a + zmin * zmin) / (2.0 * rho * a);
        let (h, gd) = if qq.is_finite() && qq < RING_ACOSH_MIN.cosh() {
            diametral_closed(a, c, q.x, q.y, q.z)?
        } else {
            diametral_ring(a, c, &q)
        };
        let inside = chi(rho, a) * chi(p.z, c);
        let bd = h + Vec3::new(inside, 0.0, 0.0);
        b += rot * bd * jt;
        g += rot * gd * rot.transpose() * jt;
    }
    if b.iter().chain(g.iter()).all(|v| v.is_finite()) {
        Some((b, g))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: &Vec3, b: &Vec3) -> f64 {
        (a - b).norm() / b.norm()
    }

    /// Central differences of B against G.
    fn fd_check(f: &dyn Fn(&Vec3) -> (Vec3, Mat3), p: &Vec3, h: f64) -> f64 {
        let (_, g) = f(p);
        let mut worst: f64 = 0.0;
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = h;
            let d = (f(&(p + e)).0 - f(&(p - e)).0) / (2.0 * h);
            worst = worst.max((g.column(k) - d).norm() / g.norm());
        }
        worst
    }

    #[test]
    fn sphere_inside_and_outside() {
        let j = Vec3::new(0.3, -0.2, 1.1);
        let (b, g) = sphere_field_and_jacobian(0.02, &j, &Vec3::new(0.001, 0.002, -0.003));
        assert!(rel(&b, &(j * (2.0 / 3.0))) < 1e-15 && g == Mat3::zeros());
        let p = Vec3::new(0.03, -0.01, 0.02);
        let m = j * (PI * 0.02f64.powi(3) / 6.0 / MU0);
        let (bd, gd) = dipole_field_and_jacobian(&Vec3::zeros(), &m, &p).unwrap();
        let (b, g) = sphere_field_and_jacobian(0.02, &j, &p);
        assert!(rel(&b, &bd) < 1e-15 && (g - gd).norm() < 1e-15 * gd.norm());
    }

    #[test]
    fn cuboid_cube_centre_and_fd() {
        let dims = Vec3::new(0.02, 0.03, 0.015);
        let j = Vec3::new(0.4, -0.7, 1.2);
        // cube centre: B = 2J/3
        let (b, _) = cuboid_field_and_jacobian(&Vec3::repeat(1.0), &j, &Vec3::zeros()).unwrap();
        assert!(rel(&b, &(j * (2.0 / 3.0))) < 1e-14, "{b:?}");
        let f = |q: &Vec3| cuboid_field_and_jacobian(&dims, &j, q).unwrap();
        for p in [
            Vec3::new(0.013, 0.004, -0.002),
            Vec3::new(0.003, -0.004, 0.002),
            Vec3::new(-0.02, 0.03, 0.011),
            Vec3::new(0.0, 0.0, 0.05),
        ] {
            let e = fd_check(&f, &p, 1e-7);
            assert!(e < 1e-6, "{p:?}: {e}");
            let (_, g) = f(&p);
            assert!(g.trace().abs() < 1e-12 * g.norm(), "{g}");
            assert!((g - g.transpose()).norm() < 1e-12 * g.norm(), "{g}");
        }
    }

    #[test]
    fn cylinder_regimes_agree_at_the_switch_and_fd() {
        let (a, c) = (0.01, 0.0075);
        // on both sides of the switch acosh q = 1.25 (ρ ≈ 0.28 a and 3.5 a between the end
        // planes; ζ_min ≈ 1.3 a on the axis side) both methods are accurate
        let q_lo = RING_ACOSH_MIN.cosh();
        let rho_in = a * (q_lo - (q_lo * q_lo - 1.0).sqrt());
        let rho_out = a * (q_lo + (q_lo * q_lo - 1.0).sqrt());
        let mut worst = (0.0f64, 0.0f64);
        for p in [
            Vec3::new(rho_in * 0.8, rho_in * 0.6, 0.003),
            Vec3::new(-rho_in, 0.0, -0.007),
            Vec3::new(rho_out * 0.6, -rho_out * 0.8, 0.001),
            Vec3::new(0.0, rho_out, 0.009),
            Vec3::new(0.006, 0.008, 0.0075 + 0.012),
        ] {
            let closed = diametral_closed(a, c, p.x, p.y, p.z).unwrap();
            let ring = diametral_ring(a, c, &p);
            worst.0 = worst.0.max(rel(&closed.0, &ring.0));
            worst.1 = worst.1.max((closed.1 - ring.1).norm() / ring.1.norm());
        }
        eprintln!(
            "diametral closed form vs ring at the switch: B {:.1e}, G {:.1e}",
            worst.0, worst.1
        );
        assert!(worst.0 < 1e-13 && worst.1 < 1e-12, "{worst:?}");
        let j = Vec3::new(0.9, 0.0, 0.0);
        for p in [
            Vec3::new(0.004, 0.001, 0.003),
            Vec3::new(0.012, 0.005, 0.002),
            Vec3::new(0.006, -0.009, 0.011),
            Vec3::new(0.02, 0.01, -0.001),
        ] {
            let f = |q: &Vec3| cylinder_field_and_jacobian(2.0 * a, 2.0 * c, &j, q).unwrap();
            let e = fd_check(&f, &p, 1e-8);
            assert!(e < 1e-6, "{p:?}: {e}");
        }
    }
}
