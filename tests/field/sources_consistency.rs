//! Physics-consistency matrix for the field kernels of `fluxmap::sources`: every kernel is
//! checked against an independent reference (closed forms, direct quadrature of other
//! kernels, conservation laws, finite differences, symmetries). Observed worst errors are
//! printed (run with `--nocapture`).

use crate::field_common::cavern_points;
use fluxmap::math::{FieldSample, FieldSource, MU0, Mat3, Vec3};
use fluxmap::sources::gauss::rule;
use fluxmap::sources::{
    CircularLoop, CylindricalField, PointDipole, Polyline, SourceModel, ThickSolenoid,
    dipole_field_and_jacobian, loop_field_and_jacobian, loop_field_cylindrical,
    polyline_field_and_jacobian, segment_field_and_jacobian, sheet_field_cylindrical,
    thick_solenoid_axial_field, thick_solenoid_field_and_jacobian,
    thick_solenoid_field_cylindrical,
};
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------
// helpers

fn sol(center: Vec3, axis: Vec3, r_in: f64, r_out: f64, length: f64, j: f64) -> ThickSolenoid {
    ThickSolenoid {
        name: "s".into(),
        center,
        axis,
        inner_radius: r_in,
        outer_radius: r_out,
        length,
        current_density: j,
    }
}

fn lp(center: Vec3, axis: Vec3, radius: f64, current: f64) -> CircularLoop {
    CircularLoop {
        name: "l".into(),
        center,
        axis,
        radius,
        current,
    }
}

/// Cylindrical field as a plain array `[Bρ, Bz, ∂Bρ/∂ρ, ∂Bρ/∂z, ∂Bz/∂ρ, ∂Bz/∂z]`.
fn arr(f: &CylindricalField) -> [f64; 6] {
    [
        f.b_rho,
        f.b_z,
        f.db_rho_drho,
        f.db_rho_dz,
        f.db_z_drho,
        f.db_z_dz,
    ]
}

/// Field of a unit-current loop of radius r at height zp, seen at (rho, z).
fn loop_at(r: f64, zp: f64, rho: f64, z: f64) -> [f64; 6] {
    arr(&loop_field_cylindrical(r, 1.0, rho, z - zp).expect("reference loop hit"))
}

/// As [`loop_at`], zero when the point is on that loop's wire.
fn loop_at_or_zero(r: f64, zp: f64, rho: f64, z: f64) -> [f64; 6] {
    loop_field_cylindrical(r, 1.0, rho, z - zp)
        .map(|f| arr(&f))
        .unwrap_or([0.0; 6])
}

/// Independent reference for points OUTSIDE the winding: 2-D Gauss–Legendre quadrature of
/// loop fields over the (r, z') cross-section, with recursive subdivision until each cell is
/// no larger than 0.4 times its distance to the field point (16×16 nodes per cell).
fn ref_outside(r_in: f64, r_out: f64, length: f64, j: f64, rho: f64, z: f64) -> [f64; 6] {
    let mut acc = [0.0; 6];
    let mut stack = vec![(r_in, r_out, -0.5 * length, 0.5 * length)];
    let g = rule(16);
    while let Some((r0, r1, z0, z1)) = stack.pop() {
        let dr = (r0 - rho).max(rho - r1).max(0.0);
        let dz = (z0 - z).max(z - z1).max(0.0);
        let d = dr.hypot(dz);
        let (wr, wz) = (r1 - r0, z1 - z0);
        assert!(d > 0.0, "ref_outside used at an inside point");
        if wr.max(wz) > 0.4 * d {
            if wr >= wz {
                let m = 0.5 * (r0 + r1);
                stack.push((r0, m, z0, z1));
                stack.push((m, r1, z0, z1));
            } else {
                let m = 0.5 * (z0 + z1);
                stack.push((r0, r1, z0, m));
                stack.push((r0, r1, m, z1));
            }
            continue;
        }
        for (xr, w1) in g.x.iter().zip(&g.w) {
            let r = 0.5 * (r0 + r1) + 0.5 * wr * xr;
            for (xz, w2) in g.x.iter().zip(&g.w) {
                let zp = 0.5 * (z0 + z1) + 0.5 * wz * xz;
                let f = loop_at(r, zp, rho, z);
                let w = 0.25 * wr * wz * w1 * w2 * j;
                for q in 0..6 {
                    acc[q] += w * f[q];
                }
            }
        }
    }
    acc
}

/// Geometric breakpoints of [0, 1] towards `v0` with smallest panel `t0`.
fn graded(v0: f64, t0: f64) -> Vec<f64> {
    let mut pts = vec![0.0, 1.0, v0];
    let mut t = t0;
    while t < 1.0 {
        for p in [v0 - t, v0 + t] {
            if p > 0.0 && p < 1.0 {
                pts.push(p);
            }
        }
        t *= 2.0;
    }
    pts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    pts.dedup();
    pts
}

/// Independent reference for B at any point, in particular INSIDE the winding: the
/// cross-section is split into the four (signed) triangles apex = field point, base = one
/// side; each is mapped with the Duffy transform `x = P + u (Q(v) − P)` (area element
/// `u h ℓ du dv` cancels the 1/d singularity of the loop field at the point), with geometric
/// grading in u towards the apex and in v towards the foot of the perpendicular.
fn ref_duffy(r_in: f64, r_out: f64, length: f64, j: f64, rho: f64, z: f64) -> [f64; 2] {
    let hl = 0.5 * length;
    let c = [(r_in, -hl), (r_out, -hl), (r_out, hl), (r_in, hl)];
    let gv = rule(16);
    let gu = rule(12);
    let mut acc = [0.0; 2];
    for i in 0..4 {
        let (a, b) = (c[i], c[(i + 1) % 4]);
        let e = (b.0 - a.0, b.1 - a.1);
        let l2 = e.0 * e.0 + e.1 * e.1;
        let ap = (a.0 - rho, a.1 - z);
        let cross = ap.0 * e.1 - ap.1 * e.0; // signed h·ℓ
        if cross.abs() < 1e-300 {
            continue;
        }
        let h = cross.abs() / l2.sqrt();
        let v0 = (-(ap.0 * e.0 + ap.1 * e.1) / l2).clamp(0.0, 1.0);
        let vb = graded(v0, 1e-3 * h / l2.sqrt());
        let ub = {
            let mut u = vec![0.0];
            let mut t = 2f64.powi(-45);
            while t < 1.0 {
                u.push(t);
                t *= 2.0;
            }
            u.push(1.0);
            u
        };
        for vw in vb.windows(2) {
            let (v_lo, v_hi) = (vw[0], vw[1]);
            for (xv, wv) in gv.x.iter().zip(&gv.w) {
                let v = 0.5 * (v_lo + v_hi) + 0.5 * (v_hi - v_lo) * xv;
                let w = (ap.0 + v * e.0, ap.1 + v * e.1); // Q − P
                for uw in ub.windows(2) {
                    let (u_lo, u_hi) = (uw[0], uw[1]);
                    for (xu, wu) in gu.x.iter().zip(&gu.w) {
                        let u = 0.5 * (u_lo + u_hi) + 0.5 * (u_hi - u_lo) * xu;
                        let (r, zp) = (rho + u * w.0, z + u * w.1);
                        // (a node within 1e-12 r of the apex carries weight ~1e-12 of a
                        // bounded integrand: dropping it is harmless)
                        let f = loop_at_or_zero(r, zp, rho, z);
                        let wt = 0.25 * (v_hi - v_lo) * (u_hi - u_lo) * wv * wu * u * cross * j;
                        acc[0] += wt * f[0];
                        acc[1] += wt * f[1];
                    }
                }
            }
        }
    }
    acc
}

fn fd_jacobian(f: impl Fn(&Vec3) -> Vec3, p: &Vec3, h: f64) -> Mat3 {
    // 4th-order central differences
    let mut g = Mat3::zeros();
    for j in 0..3 {
        let mut e = Vec3::zeros();
        e[j] = h;
        let d = (f(&(p - 2.0 * e)) - 8.0 * f(&(p - e)) + 8.0 * f(&(p + e)) - f(&(p + 2.0 * e)))
            / (12.0 * h);
        g.set_column(j, &d);
    }
    g
}

fn rodrigues(axis: Vec3, angle: f64) -> Mat3 {
    let k = axis.normalize();
    let kx = Mat3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    Mat3::identity() + kx * angle.sin() + kx * kx * (1.0 - angle.cos())
}

/// One source kind evaluated at a point.
type KindFn<'a> = Box<dyn Fn(&Vec3) -> FieldSample + 'a>;

const MAIN: (f64, f64, f64, f64) = (5.45, 6.0, 19.0, 6.757259e6);
const FWD: (f64, f64, f64, f64) = (2.80, 3.07, 3.4, 2.351382e7);

// ---------------------------------------------------------------------------------------
// tests

#[test]
fn axis_closed_form_vs_off_axis_kernel_on_and_near_axis() {
    let (ri, ro, l, j) = MAIN;
    // analytic dBz/dz on the axis
    let tp = |zeta: f64| {
        let (so, si) = (ro.hypot(zeta), ri.hypot(zeta));
        ((ro + so) / (ri + si)).ln()
            + zeta * zeta * (1.0 / (so * (ro + so)) - 1.0 / (si * (ri + si)))
    };
    let dbz = |z: f64| 0.5 * MU0 * j * (tp(z + 0.5 * l) - tp(z - 0.5 * l));
    let mut worst: f64 = 0.0;
    for z in [0.0, 3.0, 9.0, 9.5, 9.6, 12.0, 25.0, -7.0, 100.0, 1000.0] {
        let b0 = thick_solenoid_axial_field(ri, ro, l, j, z);
        let d0 = dbz(z);
        for rho in [0.0, 1e-9, 1e-6, 1e-5] {
            let f = thick_solenoid_field_cylindrical(ri, ro, l, j, rho, z);
            // Bz(ρ) = B0 − ρ² B0''/4 + …: the correction is < 1e-12 relative for ρ ≤ 1e-5
            // conditioning of the closed form (its two end terms cancel far away)
            let tq = |zeta: f64| zeta * ((ro + ro.hypot(zeta)) / (ri + ri.hypot(zeta))).ln();
            let kappa = (tq(z + 0.5 * l).abs() + tq(z - 0.5 * l).abs())
                / (tq(z + 0.5 * l) - tq(z - 0.5 * l)).abs();
            let e1 = (f.b_z - b0).abs() / b0.abs() / (1.0 + 0.01 * kappa);
            let kd = (tp(z + 0.5 * l).abs() + tp(z - 0.5 * l).abs())
                / (tp(z + 0.5 * l) - tp(z - 0.5 * l)).abs();
            let e2 = (f.db_z_dz - d0).abs() / d0.abs().max(b0.abs() / ro) / (1.0 + 0.01 * kd);
            let e3 = (f.b_rho_over_rho + 0.5 * d0).abs()
                / d0.abs().max(b0.abs() / ro)
                / (1.0 + 0.01 * kd);
            // (the closed-form derivative itself loses ~(z/r)³ digits beyond 100 m: B only there)
            let (e2, e3) = if z.abs() > 100.0 {
                (0.0, 0.0)
            } else {
                (e2, e3)
            };
            worst = worst.max(e1).max(e2).max(e3);
            assert!(
                e1 < 1e-11 && e2 < 1e-10 && e3 < 1e-10,
                "z={z} ρ={rho}: {e1:e} {e2:e} {e3:e}"
            );
        }
    }
    eprintln!("axis: worst rel error {worst:.2e}");
}

#[test]
fn loop_far_field_is_dipole_and_matches_biot_savart() {
    let axis = Vec3::new(0.2, 0.3, 0.9).normalize();
    // small loop: dipole to (R/r)² ≈ 1e-12
    let l = lp(Vec3::new(1.0, -2.0, 0.5), axis, 1e-3, 7.0);
    let m = axis * (7.0 * PI * 1e-6);
    let mut worst: f64 = 0.0;
    for d in [
        Vec3::new(1000.0, 0.0, 0.0),
        Vec3::new(300.0, -500.0, 800.0),
        Vec3::new(0.0, 0.0, 1e4),
    ] {
        let p = l.center + d;
        let f = loop_field_and_jacobian(&l, &p);
        let (bd, gd) = dipole_field_and_jacobian(&l.center, &m, &p).unwrap();
        let e = ((f.b - bd).norm() / bd.norm()).max((f.g - gd).norm() / gd.norm());
        worst = worst.max(e);
        assert!(e < 1e-10, "{d:?}: {e:e}");
    }
    // a large loop at 1 km and 10 km vs direct Biot–Savart (trapezoidal rule, exact for
    // this periodic integrand up to rounding)
    let big = lp(Vec3::zeros(), Vec3::z(), 6.0, 1000.0);
    for p in [
        Vec3::new(700.0, 300.0, 600.0),
        Vec3::new(1e4, 0.0, 200.0),
        Vec3::new(0.0, 3.0, -1000.0),
    ] {
        let n = 2000;
        let mut b = Vec3::zeros();
        for k in 0..n {
            let ph = 2.0 * PI * k as f64 / n as f64;
            let (s, c) = ph.sin_cos();
            let x = Vec3::new(6.0 * c, 6.0 * s, 0.0);
            let dl = Vec3::new(-6.0 * s, 6.0 * c, 0.0) * (2.0 * PI / n as f64);
            let r = p - x;
            b += dl.cross(&r) / r.norm().powi(3);
        }
        b *= MU0 * 1000.0 / (4.0 * PI);
        let f = loop_field_and_jacobian(&big, &p);
        let e = (f.b - b).norm() / b.norm();
        worst = worst.max(e);
        assert!(e < 1e-10, "{p:?}: {e:e}");
    }
    eprintln!("loop far field: worst rel error {worst:.2e}");
}

fn rel6(a: &[f64; 6], b: &[f64; 6], bscale: f64, gscale: f64) -> f64 {
    let eb = (a[0] - b[0]).hypot(a[1] - b[1]) / bscale;
    let eg = (2..6).map(|q| (a[q] - b[q]).abs()).fold(0.0, f64::max) / gscale;
    eb.max(eg)
}

#[test]
fn thick_solenoid_vs_2d_loop_quadrature_outside_near_and_far() {
    let mut worst: f64 = 0.0;
    let mut bad = vec![];
    for (ri, ro, l, j) in [MAIN, FWD] {
        let hl = 0.5 * l;
        let pts = [
            (0.0, 0.0),
            (0.5 * ri, 0.3 * hl),
            (ri - 1e-3, 0.0),
            (ri - 1e-7, 0.5 * hl),
            (ro + 1e-6, 0.0),
            (ro + 0.01, hl - 0.01),
            (0.5 * (ri + ro), hl + 1e-6),
            (0.5 * (ri + ro), -hl - 1e-3),
            (ro + 1e-4, hl + 1e-4),
            (ri - 0.2, hl + 0.3),
            (2.0 * ro, 3.0 * hl),
            (8.0, 25.0),
            (700.0, 700.0),
            (1e4, 10.0),
            (3.0, 1e4),
            (0.0, 1000.0),
            (0.0, -100.0),
        ];
        for (rho, z) in pts {
            let f = arr(&thick_solenoid_field_cylindrical(ri, ro, l, j, rho, z));
            let r = ref_outside(ri, ro, l, j, rho, z);
            let bs = r[0].hypot(r[1]);
            let gs = (2..6).map(|q| r[q].abs()).fold(0.0, f64::max);
            // G of this 2-D reference is limited (~1e-9) by its quadrature of the 1/d²
            // Jacobian integrand right at the winding surface: there compare B only (G near
            // the surface is checked by the 1-D end-loop reference below)
            let dwin = (ri - rho)
                .max(rho - ro)
                .max(0.0)
                .hypot((z.abs() - 0.5 * l).max(0.0));
            let e = if dwin < 1e-3 {
                (f[0] - r[0]).hypot(f[1] - r[1]) / bs
            } else {
                rel6(&f, &r, bs, gs.max(bs / ro.max(rho.hypot(z))))
            };
            worst = worst.max(e);
            if e >= 1e-10 {
                bad.push(format!(
                    "({ri},{ro},{l}) at ρ={rho} z={z}: rel err {e:e}\n{f:?}\n{r:?}"
                ));
            }
        }
    }
    eprintln!("thick solenoid vs 2-D loop quadrature (outside): worst rel error {worst:.2e}");
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn thick_solenoid_vs_duffy_reference_inside_winding() {
    let mut worst: f64 = 0.0;
    for (ri, ro, l, j) in [MAIN, FWD] {
        let hl = 0.5 * l;
        let w = ro - ri;
        let pts = [
            (ri + 0.5 * w, 0.0),
            (ri + 0.1 * w, 0.7 * hl),
            (ri + 0.9 * w, -0.2 * hl),
            (ri + 1e-6, 0.1),
            (ro - 1e-9, 0.0),
            (ri + 0.3 * w, hl - 1e-3),
            (ri + 0.6 * w, hl - 1e-7),
            (ri + 0.6 * w, -hl + 1e-9),
            (ri + 1e-4, hl - 1e-4),
            (ri + 0.4 * w, hl),
            // outside points too (signed triangles): a cross-check of both references
            (ro + 1e-3, 0.2),
            (ri + 0.5 * w, hl + 1e-3),
        ];
        for (rho, z) in pts {
            let f = thick_solenoid_field_cylindrical(ri, ro, l, j, rho, z);
            let r = ref_duffy(ri, ro, l, j, rho, z);
            let bs = r[0].hypot(r[1]);
            let e = (f.b_rho - r[0]).hypot(f.b_z - r[1]) / bs;
            worst = worst.max(e);
            assert!(
                e < 1e-10,
                "({ri},{ro},{l}) at ρ={rho} z={z}: rel err {e:e}: {:?} vs {r:?}",
                (f.b_rho, f.b_z)
            );
        }
    }
    eprintln!("thick solenoid vs Duffy 2-D reference (inside/near): worst rel error {worst:.2e}");
}

#[test]
fn inside_winding_jacobian_fd_curl_and_div() {
    let (ri, ro, l, j) = FWD;
    let s = sol(
        Vec3::new(0.3, -0.1, 2.0),
        Vec3::new(0.1, -0.4, 0.9).normalize(),
        ri,
        ro,
        l,
        j,
    );
    let frame = fluxmap::sources::AxisFrame::new(s.center, s.axis);
    let mut worst_fd: f64 = 0.0;
    let mut worst_id: f64 = 0.0;
    for (rho, zl, phi) in [
        (2.9, 0.0, 0.3),
        (2.81, 1.0, 2.0),
        (3.06, -1.5, -1.0),
        (2.95, 1.69, 4.0),
    ] {
        let local = Vec3::new(rho * f64::cos(phi), rho * f64::sin(phi), zl);
        let p = s.center + frame.rot * local;
        let f = thick_solenoid_field_and_jacobian(&s, &p);
        let fd = fd_jacobian(|x| thick_solenoid_field_and_jacobian(&s, x).b, &p, 1e-4);
        let gs = f.g.norm();
        let e = (f.g - fd).norm() / gs;
        worst_fd = worst_fd.max(e);
        assert!(e < 1e-8, "FD at {local:?}: {e:e}");
        // ∇·B = 0, ∇×B = μ0 J φ̂
        let g = f.g;
        let curl = Vec3::new(
            g[(2, 1)] - g[(1, 2)],
            g[(0, 2)] - g[(2, 0)],
            g[(1, 0)] - g[(0, 1)],
        );
        let phihat = frame.rot * Vec3::new(-f64::sin(phi), f64::cos(phi), 0.0);
        let e1 = g.trace().abs() / gs;
        let e2 = (curl - phihat * (MU0 * j)).norm() / (MU0 * j);
        worst_id = worst_id.max(e1).max(e2);
        assert!(e1 < 1e-12 && e2 < 1e-12, "div {e1:e} curl {e2:e}");
    }
    eprintln!(
        "inside winding: G vs 4th-order FD {worst_fd:.2e}, div/curl identities {worst_id:.2e}"
    );
}

#[test]
fn dbdz_inside_vs_brute_end_loop_quadrature() {
    // ∂B/∂z = J ∫ dr [B_loop(r, z − z1) − B_loop(r, z − z2)], brute force: 32-node composite GL on
    // 400 uniform panels plus a geometrically graded split at r = ρ.
    let (ri, ro, l, j) = MAIN;
    let mut worst: f64 = 0.0;
    let mut worst_off_face: f64 = 0.0;
    for (rho, z) in [
        (5.7, 0.0),
        (5.5, 9.0),
        (5.9, -9.4),
        (5.46, 9.499),
        (3.0, 9.5),
        (6.5, 9.6),
        (5.45 - 1e-7, 4.75),
        (6.000001, 0.0),
        (5.8, 9.5 + 1e-6),
        (5.8, 9.5 - 1e-5),
    ] {
        let f = thick_solenoid_field_cylindrical(ri, ro, l, j, rho, z);
        let mut pts: Vec<f64> = (0..=400)
            .map(|k| ri + (ro - ri) * k as f64 / 400.0)
            .collect();
        if rho > ri && rho < ro {
            let mut t = 1e-12;
            while t < 0.01 {
                pts.push(rho - t);
                pts.push(rho + t);
                t *= 2.0;
            }
            pts.push(rho);
        }
        pts.retain(|&p| p >= ri && p <= ro);
        pts.sort_by(|a, b| a.partial_cmp(b).unwrap());
        pts.dedup();
        let g = rule(32);
        let (mut dz, mut dr) = (0.0, 0.0);
        for w in pts.windows(2) {
            for (x, wt) in g.x.iter().zip(&g.w) {
                let r = 0.5 * (w[0] + w[1]) + 0.5 * (w[1] - w[0]) * x;
                let a = loop_at(r, -0.5 * l, rho, z);
                let b = loop_at(r, 0.5 * l, rho, z);
                let c = 0.5 * (w[1] - w[0]) * wt * j;
                dr += c * (a[0] - b[0]);
                dz += c * (a[1] - b[1]);
            }
        }
        let sc = f.b_z.hypot(f.b_rho) / ro;
        let e = (f.db_z_dz - dz).abs().max((f.db_rho_dz - dr).abs()) / sc;
        worst = worst.max(e);
        // within 1e-3 of an end face this brute reference (r = ρ + δ rounded, no exact
        // mirror pairs) is itself only good to ~1e-9
        let near_face = (z.abs() - 0.5 * l).abs() < 1e-3;
        let tol = if near_face { 3e-9 } else { 1e-10 };
        if !near_face {
            worst_off_face = worst_off_face.max(e);
        }
        assert!(
            e < tol,
            "ρ={rho} z={z}: {e:e} ({} vs {dz}, {} vs {dr})",
            f.db_z_dz,
            f.db_rho_dz
        );
    }
    eprintln!(
        "∂B/∂z vs brute end-loop quadrature: worst rel error {worst:.2e} (of |B|/r_out); \
         {worst_off_face:.2e} more than 1e-3 from an end face"
    );
}

#[test]
fn thin_shell_solenoid_tends_to_sheet() {
    let (a, l, k) = (1.2, 2.0, 5e4);
    let mut errs = vec![];
    for eps in [1e-2, 5e-3] {
        let mut worst: f64 = 0.0;
        for (rho, z) in [(0.0, 0.0), (0.5, 0.8), (1.5, 0.3), (1.0, 1.5), (3.0, -2.0)] {
            let f = arr(&thick_solenoid_field_cylindrical(
                a - 0.5 * eps,
                a + 0.5 * eps,
                l,
                k / eps,
                rho,
                z,
            ));
            let s = arr(&sheet_field_cylindrical(a, -0.5 * l, 0.5 * l, k, rho, z).unwrap());
            let bs = s[0].hypot(s[1]);
            worst = worst.max(rel6(&f, &s, bs, bs));
        }
        errs.push(worst);
    }
    // second-order convergence in the shell thickness (the first moment vanishes)
    let ratio = errs[0] / errs[1];
    eprintln!("thin shell vs sheet: errors {errs:?}, ratio {ratio:.3}");
    assert!(errs[1] < 1e-5 && (ratio - 4.0).abs() < 0.2, "{errs:?}");
}

#[test]
fn amperes_law_around_the_winding_cross_section() {
    let mut worst: f64 = 0.0;
    for (ri, ro, l, j) in [MAIN, FWD] {
        let (m1, m2) = (0.05, 0.2);
        // corners of the path in (ρ, z), traversed z-up outside, inward on top, down inside
        let c = [
            (ro + m1, -0.5 * l - m2),
            (ro + m1, 0.5 * l + m2),
            (ri - m1, 0.5 * l + m2),
            (ri - m1, -0.5 * l - m2),
        ];
        let g = rule(24);
        let mut circ = 0.0;
        for i in 0..4 {
            let (a, b) = (c[i], c[(i + 1) % 4]);
            let np = 160;
            for k in 0..np {
                let (t0, t1) = (k as f64 / np as f64, (k + 1) as f64 / np as f64);
                for (x, w) in g.x.iter().zip(&g.w) {
                    let t = 0.5 * (t0 + t1) + 0.5 * (t1 - t0) * x;
                    let (rho, z) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                    let f = thick_solenoid_field_cylindrical(ri, ro, l, j, rho, z);
                    circ += 0.5 * (t1 - t0) * w * (f.b_rho * (b.0 - a.0) + f.b_z * (b.1 - a.1));
                }
            }
        }
        // this orientation has the azimuthal current on its left-hand side: −μ0 I_enc
        let expect = -MU0 * j * (ro - ri) * l;
        let e = (circ - expect).abs() / expect.abs();
        worst = worst.max(e);
        assert!(e < 1e-12, "{circ} vs {expect}: {e:e}");
    }
    eprintln!("Ampère: worst rel error {worst:.2e}");
}

#[test]
fn divergence_and_symmetry_outside_sources() {
    let model = fcc_model();
    let mut worst: f64 = 0.0;
    for p in [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 2.0, 3.0),
        Vec3::new(6.001, 0.0, 0.0),
        Vec3::new(4.0, -3.5, 9.6),
        Vec3::new(-2.0, 1.9, 14.0),
        Vec3::new(10.0, 10.0, 30.0),
        Vec3::new(0.0, 1e-7, 15.7),
        Vec3::new(800.0, 0.0, 600.0),
    ] {
        let f = model.field_and_jacobian(&[p])[0];
        // G vanishes at the symmetry centre: scale by |B|/r_out as well
        let gs = f.g.norm().max(f.b.norm() / 6.0);
        let e = (f.g.trace().abs() / gs).max((f.g - f.g.transpose()).norm() / gs);
        worst = worst.max(e);
        assert!(e < 1e-11, "{p:?}: {e:e}");
    }
    eprintln!("div/curl outside: worst {worst:.2e}");
}

/// B and G of a model's (axis-z) solenoids by the 2-D loop-quadrature reference.
fn reference_model_field(model: &SourceModel, p: Vec3) -> (Vec3, Mat3) {
    let (mut b, mut g) = (Vec3::zeros(), Mat3::zeros());
    for s in &model.solenoids {
        let q = p - s.center;
        let rho = q.x.hypot(q.y);
        let r = ref_outside(
            s.inner_radius,
            s.outer_radius,
            s.length,
            s.current_density,
            rho,
            q.z,
        );
        let cf = CylindricalField {
            b_rho: r[0],
            b_z: r[1],
            b_rho_over_rho: r[0] / rho,
            db_rho_drho: r[2],
            db_rho_dz: r[3],
            db_z_drho: r[4],
            db_z_dz: r[5],
        };
        let (bb, gg) = fluxmap::sources::axisym::cylindrical_to_cartesian(&q, &cf);
        b += bb;
        g += gg;
    }
    (b, g)
}

fn fcc_model() -> SourceModel {
    let (ri, ro, l, j) = MAIN;
    let (fi, fo, fl, fj) = FWD;
    SourceModel {
        solenoids: vec![
            sol(Vec3::zeros(), Vec3::z(), ri, ro, l, j),
            sol(Vec3::new(0.0, 0.0, 14.0), Vec3::z(), fi, fo, fl, fj),
            sol(Vec3::new(0.0, 0.0, -14.0), Vec3::z(), fi, fo, fl, fj),
        ],
        ..Default::default()
    }
}

#[test]
fn analytic_jacobians_vs_finite_differences_every_kind() {
    let model = SourceModel {
        solenoids: vec![sol(
            Vec3::new(0.1, 0.2, -0.3),
            Vec3::new(0.3, 0.4, 0.866).normalize(),
            0.5,
            0.7,
            1.3,
            2e6,
        )],
        loops: vec![lp(
            Vec3::new(-0.4, 0.0, 0.5),
            Vec3::new(1.0, 0.0, 0.0),
            0.3,
            500.0,
        )],
        polylines: vec![Polyline {
            name: "p".into(),
            points: vec![
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(1.5, 1.0, 0.2),
                Vec3::new(1.5, 1.6, 0.0),
                Vec3::new(1.0, 1.4, -0.1),
            ],
            current: 300.0,
            closed: true,
        }],
        dipoles: vec![PointDipole {
            name: "d".into(),
            position: Vec3::new(0.0, -1.0, 0.0),
            moment: Vec3::new(0.3, 0.1, -0.5),
        }],
        uniform: Vec3::new(0.01, 0.0, 0.02),
        ..Default::default()
    };
    let mut worst: f64 = 0.0;
    for p in [
        Vec3::new(0.2, 0.3, 0.1),
        Vec3::new(1.2, 1.3, 0.3),
        Vec3::new(-0.5, 0.1, 0.4),
        Vec3::new(0.0, -0.6, 0.2),
        Vec3::new(0.7, 0.2, 0.0),
    ] {
        let f = model.field_and_jacobian(&[p])[0];
        let fd = fd_jacobian(|x| model.field_and_jacobian(&[*x])[0].b, &p, 1e-4);
        let e = (f.g - fd).norm() / f.g.norm();
        worst = worst.max(e);
        assert!(e < 1e-8, "{p:?}: {e:e}");
        // per kind as well
        let kinds: Vec<KindFn> = vec![
            Box::new(|x| thick_solenoid_field_and_jacobian(&model.solenoids[0], x)),
            Box::new(|x| loop_field_and_jacobian(&model.loops[0], x)),
            Box::new(|x| polyline_field_and_jacobian(&model.polylines[0], x)),
            Box::new(|x| {
                let (b, g) = dipole_field_and_jacobian(
                    &model.dipoles[0].position,
                    &model.dipoles[0].moment,
                    x,
                )
                .unwrap();
                FieldSample {
                    b,
                    g,
                    on_source: false,
                }
            }),
        ];
        for k in &kinds {
            let f = k(&p);
            let fd = fd_jacobian(|x| k(x).b, &p, 1e-4);
            let e = (f.g - fd).norm() / f.g.norm();
            worst = worst.max(e);
            assert!(e < 1e-8, "{p:?}: {e:e}");
        }
    }
    eprintln!("analytic G vs 4th-order FD (all kinds): worst {worst:.2e}");
}

#[test]
fn scale_invariance() {
    let (ri, ro, l, j) = FWD;
    let mut worst: f64 = 0.0;
    for s in [1e-3, 0.37, 25.0] {
        for (rho, z) in [
            (0.0, 0.5),
            (1.0, 1.0),
            (2.9, 0.3),
            (3.1, 1.7),
            (2.9, 1.7),
            (10.0, -5.0),
        ] {
            let a = thick_solenoid_field_cylindrical(ri, ro, l, j, rho, z);
            let b = thick_solenoid_field_cylindrical(s * ri, s * ro, s * l, j / s, s * rho, s * z);
            let bs = a.b_rho.hypot(a.b_z);
            let (aa, mut bb) = (arr(&a), arr(&b));
            bb[2..].iter_mut().for_each(|v| *v *= s);
            let e = rel6(&aa, &bb, bs, bs / ro);
            worst = worst.max(e);
            assert!(e < 1e-12, "s={s} ρ={rho} z={z}: {e:e}");
            let la = loop_field_cylindrical(1.3, 2.0, rho, z).unwrap();
            let lb = loop_field_cylindrical(1.3 * s, 2.0 * s, s * rho, s * z).unwrap();
            let (la, mut lb) = (arr(&la), arr(&lb));
            lb[2..].iter_mut().for_each(|v| *v *= s);
            let bs = la[0].hypot(la[1]);
            let e = rel6(&la, &lb, bs, bs);
            worst = worst.max(e);
            assert!(e < 1e-12, "loop s={s}: {e:e}");
        }
    }
    eprintln!("scale invariance: worst {worst:.2e}");
}

#[test]
fn superposition_of_split_coils() {
    let (ri, ro, l, j) = MAIN;
    let rm = 5.7;
    let mut worst: f64 = 0.0;
    for (x, y, z) in [
        (0.0, 0.0, 0.0),
        (5.6, 0.1, 3.0),
        (5.8, 0.0, 9.5),
        (3.0, 4.0, 9.4),
        (7.0, 1.0, -20.0),
        (5.46, 0.0, -9.0),
    ] {
        let p = Vec3::new(x, y, z);
        let full =
            thick_solenoid_field_and_jacobian(&sol(Vec3::zeros(), Vec3::z(), ri, ro, l, j), &p);
        // radial split and axial split
        let parts = SourceModel {
            solenoids: vec![
                sol(Vec3::zeros(), Vec3::z(), ri, rm, l, j),
                sol(Vec3::zeros(), Vec3::z(), rm, ro, l, j),
            ],
            ..Default::default()
        };
        let halves = SourceModel {
            solenoids: vec![
                sol(
                    Vec3::new(0.0, 0.0, -0.25 * l),
                    Vec3::z(),
                    ri,
                    ro,
                    0.5 * l,
                    j,
                ),
                sol(Vec3::new(0.0, 0.0, 0.25 * l), Vec3::z(), ri, ro, 0.5 * l, j),
            ],
            ..Default::default()
        };
        for m in [parts, halves] {
            let f = m.field_and_jacobian(&[p])[0];
            let e = ((f.b - full.b).norm() / full.b.norm())
                .max((f.g - full.g).norm() / (full.b.norm() / ro));
            // the split planes/cylinders pass through some points: G there is the mean of the
            // two one-sided limits on the internal face, so compare B always and G only off faces
            let on_face = (x.hypot(y) - rm).abs() < 1e-12 || z.abs() < 1e-12;
            let e = if on_face {
                (f.b - full.b).norm() / full.b.norm()
            } else {
                e
            };
            worst = worst.max(e);
            assert!(e < 1e-11, "{p:?}: {e:e}");
        }
    }
    eprintln!("superposition (split coils): worst {worst:.2e}");
}

#[test]
fn rotation_and_translation_covariance() {
    let (ri, ro, l, j) = FWD;
    let rot = rodrigues(Vec3::new(0.3, -0.7, 0.2), 1.1);
    let c = Vec3::new(3.0, -2.0, 7.0);
    let s = sol(c, rot * Vec3::z(), ri, ro, l, j);
    let lo = lp(c, rot * Vec3::z(), 1.1, 300.0);
    let mut worst: f64 = 0.0;
    for q in [
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(2.9, 0.1, 0.5),
        Vec3::new(-1.0, 4.0, 2.0),
        Vec3::new(0.0, 0.0, 30.0),
    ] {
        let p = c + rot * q;
        for (a, b) in [
            (
                thick_solenoid_field_and_jacobian(&s, &p),
                thick_solenoid_field_and_jacobian(&sol(Vec3::zeros(), Vec3::z(), ri, ro, l, j), &q),
            ),
            (
                loop_field_and_jacobian(&lo, &p),
                loop_field_and_jacobian(&lp(Vec3::zeros(), Vec3::z(), 1.1, 300.0), &q),
            ),
        ] {
            let bb = rot * b.b;
            let gg = rot * b.g * rot.transpose();
            let e = ((a.b - bb).norm() / bb.norm()).max((a.g - gg).norm() / gg.norm());
            worst = worst.max(e);
            assert!(e < 1e-12, "{q:?}: {e:e}");
        }
        // segments and dipoles
        let (a0, b0) = (Vec3::new(-0.5, 0.2, 0.1), Vec3::new(0.7, -0.3, 0.4));
        let (x, gx) =
            segment_field_and_jacobian(&(c + rot * a0), &(c + rot * b0), 10.0, &p).unwrap();
        let (y, gy) = segment_field_and_jacobian(&a0, &b0, 10.0, &q).unwrap();
        let e = ((x - rot * y).norm() / y.norm())
            .max((gx - rot * gy * rot.transpose()).norm() / gy.norm());
        worst = worst.max(e);
        assert!(e < 1e-12);
        let m = Vec3::new(0.3, 0.2, -1.0);
        let (x, gx) = dipole_field_and_jacobian(&c, &(rot * m), &p).unwrap();
        let (y, gy) = dipole_field_and_jacobian(&Vec3::zeros(), &m, &q).unwrap();
        let e = ((x - rot * y).norm() / y.norm())
            .max((gx - rot * gy * rot.transpose()).norm() / gy.norm());
        worst = worst.max(e);
        assert!(e < 1e-12);
    }
    eprintln!("rotation/translation covariance: worst {worst:.2e}");
}

#[test]
fn polygon_converges_to_loop() {
    let (r, i) = (0.8, 50.0);
    let l = lp(Vec3::zeros(), Vec3::z(), r, i);
    let pts = [
        Vec3::new(0.2, 0.1, 0.3),
        Vec3::new(1.5, 0.3, -0.4),
        Vec3::new(0.0, 0.0, 2.0),
    ];
    let mut errs = vec![];
    for n in [256usize, 512, 1024] {
        // polygon with the same enclosed area as the circle (removes the leading area error
        // only partially; the error is still O(1/n²))
        let poly = Polyline {
            name: "p".into(),
            points: (0..n)
                .map(|k| {
                    let a = 2.0 * PI * (k as f64 + 0.5) / n as f64;
                    Vec3::new(r * a.cos(), r * a.sin(), 0.0)
                })
                .collect(),
            current: i,
            closed: true,
        };
        let mut worst: f64 = 0.0;
        for p in &pts {
            let a = polyline_field_and_jacobian(&poly, p);
            let b = loop_field_and_jacobian(&l, p);
            worst =
                worst.max(((a.b - b.b).norm() / b.b.norm()).max((a.g - b.g).norm() / b.g.norm()));
        }
        errs.push(worst);
    }
    eprintln!("polygon → loop errors {errs:?}");
    assert!(errs[2] < 1e-5);
    for w in errs.windows(2) {
        assert!((w[0] / w[1] - 4.0).abs() < 0.1, "{errs:?}");
    }
}

#[test]
fn on_source_points_are_flagged_and_finite() {
    let model = SourceModel {
        solenoids: vec![sol(Vec3::zeros(), Vec3::z(), 1.0, 1.2, 2.0, 1e6)],
        loops: vec![lp(Vec3::new(0.0, 0.0, 3.0), Vec3::z(), 0.5, 100.0)],
        polylines: vec![Polyline {
            name: "p".into(),
            points: vec![
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(2.0, 1.0, 0.0),
                Vec3::new(3.0, 1.0, 0.0),
            ],
            current: 10.0,
            closed: false,
        }],
        dipoles: vec![PointDipole {
            name: "d".into(),
            position: Vec3::new(-2.0, 0.0, 0.0),
            moment: Vec3::z(),
        }],
        uniform: Vec3::zeros(),
        ..Default::default()
    };
    let on = [
        Vec3::new(0.5, 0.0, 3.0),
        Vec3::new(0.0, -0.5, 3.0 + 1e-13),
        Vec3::new(2.0, 0.5, 0.0),
        Vec3::new(2.0, 1.0, 0.0),
        Vec3::new(3.0, 1.0, 0.0),
        Vec3::new(-2.0, 0.0, 0.0),
    ];
    let off = [
        Vec3::new(0.5, 0.0, 3.001),
        Vec3::new(2.0, 2.0, 0.0),
        Vec3::new(1.1, 0.0, 1.0),
        Vec3::new(1.2, 0.0, 1.0),
        Vec3::new(0.0, 0.0, 0.0),
    ];
    let fo = model.field_and_jacobian(&on);
    for (p, f) in on.iter().zip(&fo) {
        assert!(f.on_source, "{p:?}");
        assert!(f.b.iter().chain(f.g.iter()).all(|v| v.is_finite()), "{p:?}");
        // the value is the sum of the other sources (the solenoid's, at least)
        let s = thick_solenoid_field_and_jacobian(&model.solenoids[0], p);
        assert!((f.b - s.b).norm() < (f.b.norm() + s.b.norm()));
    }
    // loop wire point: exactly the solenoid + polyline + dipole contributions
    let f = fo[0];
    let rest = SourceModel {
        loops: vec![],
        ..model.clone()
    }
    .field_and_jacobian(&[on[0]])[0];
    assert_eq!(f.b, rest.b);
    for f in model.field_and_jacobian(&off) {
        assert!(!f.on_source && f.b.iter().chain(f.g.iter()).all(|v| v.is_finite()));
    }
}

#[test]
fn segment_extension_line_and_ampere_for_a_long_wire() {
    // long straight wire along x: circulation on a circle around it = μ0 I (to the truncation)
    let (a, b) = (Vec3::new(-1e6, 0.0, 0.0), Vec3::new(1e6, 0.0, 0.0));
    let n = 64;
    let rr = 0.3;
    let mut circ = 0.0;
    for k in 0..n {
        let t = 2.0 * PI * k as f64 / n as f64;
        let p = Vec3::new(0.1, rr * t.cos(), rr * t.sin());
        let dl = Vec3::new(0.0, -rr * t.sin(), rr * t.cos()) * (2.0 * PI / n as f64);
        circ += segment_field_and_jacobian(&a, &b, 5.0, &p)
            .unwrap()
            .0
            .dot(&dl);
    }
    let e = (circ - MU0 * 5.0).abs() / (MU0 * 5.0);
    assert!(e < 1e-10, "{e:e}");
    // on the extension: B = 0 and G equals the limit from nearby points
    let (x, g) =
        segment_field_and_jacobian(&Vec3::zeros(), &Vec3::x(), 1.0, &Vec3::new(-2.0, 0.0, 0.0))
            .unwrap();
    assert_eq!(x, Vec3::zeros());
    let (_, g2) = segment_field_and_jacobian(
        &Vec3::zeros(),
        &Vec3::x(),
        1.0,
        &Vec3::new(-2.0, 1e-8, -1e-8),
    )
    .unwrap();
    assert!((g - g2).norm() < 1e-7 * g.norm());
    let fd = fd_jacobian(
        |p| {
            segment_field_and_jacobian(&Vec3::zeros(), &Vec3::x(), 1.0, p)
                .unwrap()
                .0
        },
        &Vec3::new(-2.0, 0.0, 0.0),
        1e-3,
    );
    assert!((g - fd).norm() < 1e-8 * g.norm());
}

#[test]
fn far_points_1km_and_10km() {
    let model = fcc_model();
    let mut worst: f64 = 0.0;
    for p in [
        Vec3::new(1000.0, 0.0, 0.0),
        Vec3::new(0.0, 600.0, 800.0),
        Vec3::new(1e4, 0.0, 0.0),
        Vec3::new(3000.0, 4000.0, -8660.0),
    ] {
        let f = model.field_and_jacobian(&[p])[0];
        // reference: 2-D loop quadrature of each coil
        let (b, g) = reference_model_field(&model, p);
        let e = ((f.b - b).norm() / b.norm()).max((f.g - g).norm() / g.norm());
        worst = worst.max(e);
        assert!(e < 1e-10, "{p:?}: {e:e}");
        assert!(f.b.iter().chain(f.g.iter()).all(|v| v.is_finite()));
    }
    eprintln!("far field (1–10 km) vs 2-D loop quadrature: worst {worst:.2e}");
}

#[test]
fn jacobian_jumps_across_winding_faces_and_face_value_is_the_mean() {
    let (ri, ro, l, j) = MAIN;
    let hl = 0.5 * l;
    let mu0j = MU0 * j;
    let mut worst: f64 = 0.0;
    // end face z = L/2 at ρ = 5.8: only ∂Bρ/∂z jumps (by −μ0 J going outwards)
    let a = arr(&thick_solenoid_field_cylindrical(
        ri,
        ro,
        l,
        j,
        5.8,
        hl - 1e-11,
    ));
    let b = arr(&thick_solenoid_field_cylindrical(
        ri,
        ro,
        l,
        j,
        5.8,
        hl + 1e-11,
    ));
    let c = arr(&thick_solenoid_field_cylindrical(ri, ro, l, j, 5.8, hl));
    for q in 0..6 {
        let jump = if q == 3 { -mu0j } else { 0.0 };
        let e1 = ((b[q] - a[q]) - jump).abs() / mu0j;
        let e2 = (c[q] - 0.5 * (a[q] + b[q])).abs() / mu0j;
        worst = worst.max(e1).max(e2);
        assert!(
            e1 < 1e-9 && e2 < 1e-9,
            "end face, component {q}: {a:?} {b:?} {c:?}"
        );
    }
    // radial face ρ = r_out at z = 3: only ∂Bz/∂ρ jumps (by +μ0 J going outwards)
    let a = arr(&thick_solenoid_field_cylindrical(
        ri,
        ro,
        l,
        j,
        ro - 1e-11,
        3.0,
    ));
    let b = arr(&thick_solenoid_field_cylindrical(
        ri,
        ro,
        l,
        j,
        ro + 1e-11,
        3.0,
    ));
    let c = arr(&thick_solenoid_field_cylindrical(ri, ro, l, j, ro, 3.0));
    for q in 0..6 {
        let jump = if q == 4 { mu0j } else { 0.0 };
        let e1 = ((b[q] - a[q]) - jump).abs() / mu0j;
        let e2 = (c[q] - 0.5 * (a[q] + b[q])).abs() / mu0j;
        worst = worst.max(e1).max(e2);
        assert!(
            e1 < 1e-9 && e2 < 1e-9,
            "radial face, component {q}: {a:?} {b:?} {c:?}"
        );
    }
    // approaching the end face from inside converges (no blow-up of the graded quadrature)
    let lim = arr(&thick_solenoid_field_cylindrical(
        ri,
        ro,
        l,
        j,
        5.8,
        hl - 1e-12,
    ));
    for k in 3..12 {
        let eps = 10f64.powi(-k);
        let v = arr(&thick_solenoid_field_cylindrical(
            ri,
            ro,
            l,
            j,
            5.8,
            hl - eps,
        ));
        let d = (0..6).map(|q| (v[q] - lim[q]).abs()).fold(0.0, f64::max) / mu0j;
        assert!(d < 1e3 * eps, "ε={eps:e}: {d:e}");
    }
    eprintln!("face jumps / mean values: worst {worst:.2e} (of μ0 J)");
}

#[test]
fn random_cavern_points_vs_2d_loop_quadrature() {
    // the adaptive node choice over the distribution the benchmark uses
    let model = fcc_model();
    let mut worst: f64 = 0.0;
    for p in cavern_points(150, &model, 0x2545_F491_4F6C_DD1D) {
        let f = model.field_and_jacobian(&[p])[0];
        let (b, g) = reference_model_field(&model, p);
        let e = ((f.b - b).norm() / b.norm()).max((f.g - g).norm() / g.norm().max(b.norm() / 6.0));
        worst = worst.max(e);
        assert!(e < 1e-10, "{p:?}: {e:e}");
    }
    eprintln!("random cavern points (150) vs 2-D loop quadrature: worst {worst:.2e}");
}
