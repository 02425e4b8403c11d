//! Permanent magnets (`fluxmap::sources::magnet`): every kernel against a reference written
//! here and independent of it — numerical quadrature of the surface charge `σ = J·n`
//! (composite Gauss–Legendre over each face), a thin thick-solenoid (axial cylinder), the
//! dipole and a high-order volume quadrature of dipoles (far field), finite differences
//! (Jacobian), Maxwell's equations (trace, symmetry), rotations, and the surface conventions.
//! Observed worst errors are printed (run with `--nocapture`).

use fluxmap::math::{FieldSample, FieldSource, MU0, Mat3, Vec3};
use fluxmap::sources::gauss::rule;
use fluxmap::sources::{
    CircularLoop, CuboidMagnet, CylinderMagnet, SourceModel, SphereMagnet, ThickSolenoid,
    cuboid_field_and_jacobian, cylinder_field_and_jacobian, dipole_field_and_jacobian,
    sphere_field_and_jacobian,
};
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------
// references

/// Composite Gauss–Legendre rule on `[lo, hi]`: `panels` panels of 16 nodes.
fn composite(lo: f64, hi: f64, panels: usize) -> Vec<(f64, f64)> {
    let g = rule(16);
    let w = (hi - lo) / panels as f64;
    let mut out = Vec::with_capacity(panels * 16);
    for k in 0..panels {
        let m = lo + (k as f64 + 0.5) * w;
        for (x, wt) in g.x.iter().zip(&g.w) {
            out.push((m + 0.5 * w * x, 0.5 * w * wt));
        }
    }
    out
}

/// `μ0 H` of a surface charge: `(1/4π) Σ σ w (r − r')/|r − r'|³` over `(r', σ w)` nodes.
fn charge_field(nodes: &[(Vec3, f64)], p: &Vec3) -> Vec3 {
    let mut h = Vec3::zeros();
    let mut comp = Vec3::zeros();
    for (q, s) in nodes {
        let d = p - q;
        let r2 = d.norm_squared();
        let y = d * (s / (r2 * r2.sqrt())) - comp;
        let t = h + y;
        comp = (t - h) - y;
        h = t;
    }
    h / (4.0 * PI)
}

/// Surface-charge nodes of a cuboid (half sides `h`, polarization `j`, local frame).
fn cuboid_charges(h: &Vec3, j: &Vec3, panels: usize) -> Vec<(Vec3, f64)> {
    let mut nodes = Vec::new();
    for n in 0..3 {
        let (a, b) = ((n + 1) % 3, (n + 2) % 3);
        let ua = composite(-h[a], h[a], panels);
        let ub = composite(-h[b], h[b], panels);
        for sgn in [1.0, -1.0] {
            let sigma = sgn * j[n];
            for (xa, wa) in &ua {
                for (xb, wb) in &ub {
                    let mut q = Vec3::zeros();
                    q[n] = sgn * h[n];
                    q[a] = *xa;
                    q[b] = *xb;
                    nodes.push((q, sigma * wa * wb));
                }
            }
        }
    }
    nodes
}

/// Surface-charge nodes of a cylinder (radius `a`, half height `c`): mantle
/// `σ = J_t·ρ̂'` (composite Gauss in φ' and z'), end caps `σ = ±J_z` (Gauss in r', φ').
fn cylinder_charges(a: f64, c: f64, j: &Vec3, panels: usize) -> Vec<(Vec3, f64)> {
    let mut nodes = Vec::new();
    let phis = composite(0.0, 2.0 * PI, 4 * panels);
    for (phi, wp) in &phis {
        let (s, co) = phi.sin_cos();
        let sigma = j.x * co + j.y * s;
        for (z, wz) in composite(-c, c, panels) {
            nodes.push((Vec3::new(a * co, a * s, z), sigma * a * wp * wz));
        }
        for (r, wr) in composite(0.0, a, panels) {
            for sgn in [1.0, -1.0] {
                nodes.push((Vec3::new(r * co, r * s, sgn * c), sgn * j.z * r * wr * wp));
            }
        }
    }
    nodes
}

/// Relative error `|a − b|/|b|`.
fn rel(a: &Vec3, b: &Vec3) -> f64 {
    (a - b).norm() / b.norm()
}

/// Deterministic pseudo-random numbers in [0, 1) (xorshift; no dependency).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn vec(&mut self, half: f64) -> Vec3 {
        Vec3::new(
            self.range(-half, half),
            self.range(-half, half),
            self.range(-half, half),
        )
    }
}

/// Distance of a local point from the surface of a box of half sides `h`.
fn box_surface_distance(h: &Vec3, p: &Vec3) -> f64 {
    let q = p.abs() - h;
    let outside = q.map(|v| v.max(0.0)).norm();
    (outside + q.max().min(0.0)).abs()
}

/// Distance of a local point from the surface of a cylinder (radius `a`, half height `c`).
fn cylinder_surface_distance(a: f64, c: f64, p: &Vec3) -> f64 {
    let d = [p.x.hypot(p.y) - a, p.z.abs() - c];
    let outside = d[0].max(0.0).hypot(d[1].max(0.0));
    (outside + d[0].max(d[1]).min(0.0)).abs()
}

/// Central differences of B (step `h`) against G; relative to |G|.
fn fd_error(f: &dyn Fn(&Vec3) -> (Vec3, Mat3), p: &Vec3, h: f64) -> f64 {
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

fn rotation(axis: Vec3, angle: f64) -> Mat3 {
    *nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).matrix()
}

// ---------------------------------------------------------------------------------------
// sphere

#[test]
fn sphere_is_exact_inside_and_outside() {
    let (d, j) = (0.03, Vec3::new(0.4, -1.1, 0.7));
    let m = j * (PI * d * d * d / 6.0 / MU0);
    let mut rng = Rng(3);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let p = rng.vec(0.06);
        let (b, g) = sphere_field_and_jacobian(d, &j, &p);
        if p.norm() < 0.5 * d {
            assert_eq!(b, j * (2.0 / 3.0));
            assert_eq!(g, Mat3::zeros());
        } else {
            let (bd, gd) = dipole_field_and_jacobian(&Vec3::zeros(), &m, &p).unwrap();
            worst = worst.max(rel(&b, &bd)).max((g - gd).norm() / gd.norm());
        }
    }
    eprintln!("sphere vs dipole outside: {worst:.2e}");
    assert!(worst < 1e-15);
    // surface: mean of both sides
    let p = Vec3::new(0.0, 0.0, 0.5 * d);
    let (b, _) = sphere_field_and_jacobian(d, &j, &p);
    let out = dipole_field_and_jacobian(&Vec3::zeros(), &m, &p).unwrap().0;
    assert!(rel(&b, &(0.5 * (out + j * (2.0 / 3.0)))) < 1e-15);
}

// ---------------------------------------------------------------------------------------
// cuboid and cylinder against surface-charge quadrature

#[test]
fn cuboid_matches_surface_charge_quadrature() {
    let dims = Vec3::new(0.02, 0.03, 0.015);
    let h = dims * 0.5;
    let j = Vec3::new(0.4, -0.7, 1.2);
    let nodes = cuboid_charges(&h, &j, 24);
    let mut rng = Rng(11);
    let (mut worst, mut n) = (0.0f64, 0);
    while n < 25 {
        let p = rng.vec(0.03);
        if box_surface_distance(&h, &p) < 0.1 * 0.015 {
            continue;
        }
        n += 1;
        let (b, _) = cuboid_field_and_jacobian(&dims, &j, &p).unwrap();
        let inside = (0..3).all(|i| p[i].abs() < h[i]);
        let reference = charge_field(&nodes, &p) + if inside { j } else { Vec3::zeros() };
        worst = worst.max(rel(&b, &reference));
    }
    eprintln!("cuboid vs surface-charge quadrature: {worst:.2e}");
    assert!(worst < 1e-9, "{worst:e}");
}

#[test]
fn cylinder_matches_surface_charge_quadrature() {
    let (d, hgt) = (0.02, 0.015);
    let (a, c) = (0.5 * d, 0.5 * hgt);
    let mut worst_by = [0.0f64; 2];
    for (case, j) in [Vec3::new(1.1, -0.4, 0.0), Vec3::new(0.5, 0.3, -0.9)]
        .iter()
        .enumerate()
    {
        let nodes = cylinder_charges(a, c, j, 24);
        let mut rng = Rng(5 + case as u64);
        let mut n = 0;
        while n < 25 {
            let p = rng.vec(0.025);
            if cylinder_surface_distance(a, c, &p) < 0.1 * 0.015 {
                continue;
            }
            n += 1;
            let (b, _) = cylinder_field_and_jacobian(d, hgt, j, &p).unwrap();
            let inside = p.x.hypot(p.y) < a && p.z.abs() < c;
            let reference = charge_field(&nodes, &p) + if inside { *j } else { Vec3::zeros() };
            worst_by[case] = worst_by[case].max(rel(&b, &reference));
        }
    }
    eprintln!(
        "cylinder vs surface-charge quadrature: diametral {:.2e}, tilted {:.2e}",
        worst_by[0], worst_by[1]
    );
    assert!(worst_by[0] < 1e-9 && worst_by[1] < 1e-9, "{worst_by:?}");
}

#[test]
fn axial_cylinder_equals_current_sheet() {
    // A uniformly axially magnetized cylinder is the surface current K = J/μ0 on its
    // mantle: reference 1, that sheet as a stack of closed-form loops (composite Gauss in
    // z'); reference 2, a thick solenoid with winding [a − ε, a + ε] and current density
    // K/(2ε) (differs by O((ε/d)²) at distance d, and the thin winding costs it digits).
    let (d, hgt, jz) = (0.02, 0.01, 1.2);
    let (a, c) = (0.5 * d, 0.5 * hgt);
    let k = jz / MU0;
    let loops: Vec<CircularLoop> = composite(-c, c, 60)
        .into_iter()
        .map(|(z, w)| CircularLoop {
            name: "l".into(),
            center: Vec3::new(0.0, 0.0, z),
            axis: Vec3::z(),
            radius: a,
            current: k * w,
        })
        .collect();
    let eps = 1e-6 * a;
    let sol = ThickSolenoid {
        name: "t".into(),
        center: Vec3::zeros(),
        axis: Vec3::z(),
        inner_radius: a - eps,
        outer_radius: a + eps,
        length: hgt,
        current_density: k / (2.0 * eps),
    };
    let mut rng = Rng(21);
    let (mut worst_b, mut worst_g, mut worst_sol, mut n) = (0.0f64, 0.0f64, 0.0f64, 0);
    while n < 200 {
        let p = rng.vec(0.03);
        if cylinder_surface_distance(a, c, &p) < 0.05 * a {
            continue;
        }
        n += 1;
        let (b, g) = cylinder_field_and_jacobian(d, hgt, &Vec3::new(0.0, 0.0, jz), &p).unwrap();
        let mut r = FieldSample::ZERO;
        for l in &loops {
            r.accumulate(&l.field_and_jacobian(&[p])[0]);
        }
        worst_b = worst_b.max(rel(&b, &r.b));
        worst_g = worst_g.max((g - r.g).norm() / r.g.norm());
        let s = sol.field_and_jacobian(&[p])[0];
        worst_sol = worst_sol
            .max(rel(&b, &s.b))
            .max((g - s.g).norm() / s.g.norm());
    }
    eprintln!(
        "axial cylinder vs loop stack: B {worst_b:.2e}, G {worst_g:.2e}; vs thin thick solenoid: {worst_sol:.2e}"
    );
    assert!(
        worst_b < 1e-12 && worst_g < 1e-12,
        "{worst_b:e} {worst_g:e}"
    );
    assert!(worst_sol < 1e-9, "{worst_sol:e}");
}

// ---------------------------------------------------------------------------------------
// far field

/// High-order volume quadrature of point dipoles (n Gauss nodes per axis) of a cuboid.
fn cuboid_dipoles(h: &Vec3, j: &Vec3, p: &Vec3, n: usize) -> (Vec3, Mat3) {
    let g = rule(n);
    let m0 = j * (h.x * h.y * h.z / MU0);
    let (mut b, mut gg) = (Vec3::zeros(), Mat3::zeros());
    for (x, wx) in g.x.iter().zip(&g.w) {
        for (y, wy) in g.x.iter().zip(&g.w) {
            for (z, wz) in g.x.iter().zip(&g.w) {
                let q = Vec3::new(h.x * x, h.y * y, h.z * z);
                let (bi, gi) = dipole_field_and_jacobian(&q, &(m0 * (wx * wy * wz)), p).unwrap();
                b += bi;
                gg += gi;
            }
        }
    }
    (b, gg)
}

/// Volume quadrature of point dipoles of a cylinder: Gauss in r' (weight r') and z',
/// trapezoidal rule in φ'.
fn cylinder_dipoles(a: f64, c: f64, j: &Vec3, p: &Vec3, n: usize, nphi: usize) -> (Vec3, Mat3) {
    let g = rule(n);
    let (mut b, mut gg) = (Vec3::zeros(), Mat3::zeros());
    for (r, wr) in g.x.iter().zip(&g.w) {
        let rr = 0.5 * a * (r + 1.0);
        for k in 0..nphi {
            let (s, co) = (2.0 * PI * k as f64 / nphi as f64).sin_cos();
            for (z, wz) in g.x.iter().zip(&g.w) {
                let w = 0.5 * a * wr * rr * (2.0 * PI / nphi as f64) * c * wz;
                let q = Vec3::new(rr * co, rr * s, c * z);
                let (bi, gi) = dipole_field_and_jacobian(&q, &(j * (w / MU0)), p).unwrap();
                b += bi;
                gg += gi;
            }
        }
    }
    (b, gg)
}

#[test]
fn far_fields_equal_the_dipole_and_volume_quadrature() {
    let dims = Vec3::new(0.02, 0.03, 0.015);
    let j = Vec3::new(0.4, -0.7, 1.2);
    let (d, hgt) = (0.02, 0.015);
    let jc = Vec3::new(0.5, 0.3, -0.9);
    let mut rng = Rng(8);
    let (mut w_cub, mut w_cyl, mut w_dip_cub, mut w_dip_cyl) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..100 {
        let dir = rng.vec(1.0).normalize();
        // 1.5 to 1000 circumradii
        let r = 0.02 * 10f64.powf(rng.range(0.2, 3.0));
        let p = dir * r;
        let (b, g) = cuboid_field_and_jacobian(&dims, &j, &p).unwrap();
        let (br, gr) = cuboid_dipoles(&(dims * 0.5), &j, &p, 24);
        w_cub = w_cub.max(rel(&b, &br)).max((g - gr).norm() / gr.norm());
        let (b2, g2) = cylinder_field_and_jacobian(d, hgt, &jc, &p).unwrap();
        let (br2, gr2) = cylinder_dipoles(0.5 * d, 0.5 * hgt, &jc, &p, 24, 96);
        let e = rel(&b2, &br2).max((g2 - gr2).norm() / gr2.norm());
        if e > 1e-12 {
            eprintln!(
                "cylinder far {p:?} r/size={:.1}: B {:.2e} G {:.2e}",
                r / 0.02,
                rel(&b2, &br2),
                (g2 - gr2).norm() / gr2.norm()
            );
        }
        w_cyl = w_cyl.max(e);
        if r > 0.02 * 999.0 * 0.5 {
            let m = j * (dims.x * dims.y * dims.z / MU0);
            let (bd, _) = dipole_field_and_jacobian(&Vec3::zeros(), &m, &p).unwrap();
            w_dip_cub = w_dip_cub.max(rel(&b, &bd));
            let mc = jc * (PI * 0.25 * d * d * hgt / MU0);
            let (bd, _) = dipole_field_and_jacobian(&Vec3::zeros(), &mc, &p).unwrap();
            w_dip_cyl = w_dip_cyl.max(rel(&b2, &bd));
        }
    }
    eprintln!(
        "far field vs volume quadrature: cuboid {w_cub:.2e}, cylinder {w_cyl:.2e}; \
         vs dipole beyond 500 sizes: cuboid {w_dip_cub:.2e}, cylinder {w_dip_cyl:.2e}"
    );
    assert!(w_cub < 1e-12 && w_cyl < 1e-12, "{w_cub:e} {w_cyl:e}");
    // the quadrupole part is (size/r)² ≈ 1e-6 relative at 1000 sizes
    assert!(w_dip_cub < 1e-5 && w_dip_cyl < 1e-5);
    // exactly along the far axis, 1e3 sizes: same again
    let p = Vec3::new(0.0, 0.0, 30.0);
    let (b, _) = cylinder_field_and_jacobian(d, hgt, &jc, &p).unwrap();
    let (br, _) = cylinder_dipoles(0.5 * d, 0.5 * hgt, &jc, &p, 24, 96);
    assert!(rel(&b, &br) < 1e-12, "{}", rel(&b, &br));
}

// ---------------------------------------------------------------------------------------
// Jacobian and Maxwell

#[test]
fn jacobians_match_finite_differences_and_maxwell() {
    let dims = Vec3::new(0.02, 0.03, 0.015);
    let j = Vec3::new(0.4, -0.7, 1.2);
    let (d, hgt) = (0.02, 0.015);
    let jc = Vec3::new(0.5, 0.3, -0.9);
    let cub = |q: &Vec3| cuboid_field_and_jacobian(&dims, &j, q).unwrap();
    let cyl = |q: &Vec3| cylinder_field_and_jacobian(d, hgt, &jc, q).unwrap();
    let sph = |q: &Vec3| sphere_field_and_jacobian(d, &jc, q);
    let mut rng = Rng(99);
    let mut worst = [[0.0f64; 3]; 3]; // [kind][fd, trace, asym]
    let mut n = 0;
    while n < 300 {
        let p = rng.vec(0.04);
        let near = box_surface_distance(&(dims * 0.5), &p)
            .min(cylinder_surface_distance(0.5 * d, 0.5 * hgt, &p))
            .min((p.norm() - 0.5 * d).abs());
        if near < 0.05 * 0.015 {
            continue;
        }
        n += 1;
        for (k, f) in [&cub as &dyn Fn(&Vec3) -> (Vec3, Mat3), &cyl, &sph]
            .iter()
            .enumerate()
        {
            let (_, g) = f(&p);
            if g == Mat3::zeros() {
                continue; // inside the sphere
            }
            worst[k][0] = worst[k][0].max(fd_error(*f, &p, 1e-7));
            worst[k][1] = worst[k][1].max(g.trace().abs() / g.norm());
            worst[k][2] = worst[k][2].max((g - g.transpose()).norm() / g.norm());
        }
    }
    eprintln!(
        "[fd, |trace|/|G|, |G−Gᵀ|/|G|]: cuboid {:?}, cylinder {:?}, sphere {:?}",
        worst[0].map(|v| format!("{v:.1e}")),
        worst[1].map(|v| format!("{v:.1e}")),
        worst[2].map(|v| format!("{v:.1e}"))
    );
    for w in worst {
        assert!(w[0] < 1e-6 && w[1] < 1e-12 && w[2] < 1e-12, "{w:?}");
    }
}

// ---------------------------------------------------------------------------------------
// surfaces, edges, corners

#[test]
fn surfaces_edges_and_corners_are_finite_and_documented() {
    let dims = Vec3::new(0.02, 0.03, 0.015);
    let h = dims * 0.5;
    let j = Vec3::new(0.4, -0.7, 1.2);
    // faces: mean of both sides, finite Jacobian
    for p in [
        Vec3::new(h.x, 0.003, -0.002),
        Vec3::new(0.001, -h.y, 0.004),
        Vec3::new(0.002, 0.001, h.z),
    ] {
        let (b, g) = cuboid_field_and_jacobian(&dims, &j, &p).unwrap();
        let n = p
            .component_mul(&h.map(|v| 1.0 / v))
            .map(|v| if v.abs() == 1.0 { v } else { 0.0 });
        let e = 1e-9;
        let bi = cuboid_field_and_jacobian(&dims, &j, &(p - n * e))
            .unwrap()
            .0;
        let bo = cuboid_field_and_jacobian(&dims, &j, &(p + n * e))
            .unwrap()
            .0;
        assert!(rel(&b, &(0.5 * (bi + bo))) < 1e-6, "{p:?}");
        assert!(g.iter().all(|v| v.is_finite()));
    }
    // edges and corners: None (on_source), and finite just off them
    for p in [
        Vec3::new(h.x, h.y, 0.001),
        Vec3::new(h.x, -h.y, h.z),
        Vec3::new(-h.x, 0.0, -h.z),
    ] {
        assert!(cuboid_field_and_jacobian(&dims, &j, &p).is_none(), "{p:?}");
        for off in [1e-12, 1e-6] {
            let q = p * (1.0 + off);
            let (b, g) = cuboid_field_and_jacobian(&dims, &j, &q).unwrap();
            assert!(b.iter().chain(g.iter()).all(|v| v.is_finite()), "{q:?}");
        }
    }
    // line extensions of edges and face planes outside the magnet: finite and smooth
    let p = Vec3::new(h.x, h.y, 0.02);
    let (b, g) = cuboid_field_and_jacobian(&dims, &j, &p).unwrap();
    let (b2, _) = cuboid_field_and_jacobian(&dims, &j, &(p + Vec3::new(1e-9, 1e-9, 0.0))).unwrap();
    assert!(rel(&b, &b2) < 1e-6 && g.iter().all(|v| v.is_finite()));

    // cylinder
    let (d, hgt) = (0.02, 0.015);
    let (a, c) = (0.5 * d, 0.5 * hgt);
    for jc in [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.3, -0.5, 0.8),
    ] {
        // rim: None; just off: finite
        assert!(cylinder_field_and_jacobian(d, hgt, &jc, &Vec3::new(a, 0.0, c)).is_none());
        assert!(cylinder_field_and_jacobian(d, hgt, &jc, &Vec3::new(0.0, -a, -c)).is_none());
        let (b, g) =
            cylinder_field_and_jacobian(d, hgt, &jc, &Vec3::new(a * (1.0 + 1e-9), 0.0, c)).unwrap();
        assert!(b.iter().chain(g.iter()).all(|v| v.is_finite()));
        // mantle, end face and axis: finite, mean of both sides
        for (p, n) in [
            (Vec3::new(a * 0.6, a * 0.8, 0.002), Vec3::new(0.6, 0.8, 0.0)),
            (Vec3::new(0.003, -0.001, c), Vec3::z()),
            (Vec3::new(0.0, 0.0, -c), Vec3::z()),
        ] {
            let (b, g) = cylinder_field_and_jacobian(d, hgt, &jc, &p).unwrap();
            assert!(b.iter().chain(g.iter()).all(|v| v.is_finite()), "{p:?}");
            let e = 1e-9;
            let bi = cylinder_field_and_jacobian(d, hgt, &jc, &(p - n * e))
                .unwrap()
                .0;
            let bo = cylinder_field_and_jacobian(d, hgt, &jc, &(p + n * e))
                .unwrap()
                .0;
            assert!(rel(&b, &(0.5 * (bi + bo))) < 1e-6, "{jc:?} {p:?}");
        }
        // exactly on the axis and at the centre
        for p in [Vec3::zeros(), Vec3::new(0.0, 0.0, 0.05)] {
            let (b, g) = cylinder_field_and_jacobian(d, hgt, &jc, &p).unwrap();
            assert!(b.iter().chain(g.iter()).all(|v| v.is_finite()), "{p:?}");
        }
    }

    // through the model: on_source set on an edge, nothing added
    let model = SourceModel {
        cuboids: vec![CuboidMagnet {
            name: "c".into(),
            position: Vec3::zeros(),
            orientation: Mat3::identity(),
            dimensions: dims,
            polarization: j,
        }],
        ..Default::default()
    };
    let s = model.field_and_jacobian(&[Vec3::new(h.x, h.y, 0.0)])[0];
    assert!(s.on_source && s.b == Vec3::zeros());
}

// ---------------------------------------------------------------------------------------
// rotation and the model

#[test]
fn rotated_magnets_equal_unrotated_at_rotated_points() {
    let r = rotation(Vec3::new(0.3, -0.7, 0.5), 1.1);
    let pos = Vec3::new(0.1, -0.2, 0.05);
    let j = Vec3::new(0.4, -0.7, 1.2);
    let model = SourceModel {
        cuboids: vec![CuboidMagnet {
            name: "c".into(),
            position: pos,
            orientation: r,
            dimensions: Vec3::new(0.02, 0.03, 0.015),
            polarization: j,
        }],
        cylinders: vec![CylinderMagnet {
            name: "y".into(),
            position: pos,
            orientation: r,
            diameter: 0.02,
            height: 0.01,
            polarization: j,
        }],
        spheres: vec![SphereMagnet {
            name: "s".into(),
            position: pos,
            orientation: r,
            diameter: 0.01,
            polarization: j,
        }],
        ..Default::default()
    };
    let mut rng = Rng(4);
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        let local = rng.vec(0.04);
        let s: FieldSample = model.field_and_jacobian(&[pos + r * local])[0];
        let (b1, g1) =
            cuboid_field_and_jacobian(&Vec3::new(0.02, 0.03, 0.015), &j, &local).unwrap();
        let (b2, g2) = cylinder_field_and_jacobian(0.02, 0.01, &j, &local).unwrap();
        let (b3, g3) = sphere_field_and_jacobian(0.01, &j, &local);
        let b = r * (b1 + b2 + b3);
        let g = r * (g1 + g2 + g3) * r.transpose();
        worst = worst.max(rel(&s.b, &b)).max((s.g - g).norm() / g.norm());
    }
    eprintln!("rotated model vs local kernels: {worst:.2e}");
    assert!(worst < 1e-13);
    // magnetization: inside the sphere (which is inside the other two) all three add
    let m = model.magnetization_a_per_m(&pos);
    assert!(rel(&m, &(r * j * (3.0 / MU0))) < 1e-15);
    assert_eq!(
        model.magnetization_a_per_m(&(pos + Vec3::new(1.0, 0.0, 0.0))),
        Vec3::zeros()
    );
    // diametral J turned by a rotation about the axis equals the rotated field
    let rz = rotation(Vec3::z(), 0.7);
    let p = Vec3::new(0.013, -0.004, 0.003);
    let (b, g) =
        cylinder_field_and_jacobian(0.02, 0.01, &(rz * Vec3::new(1.0, 0.0, 0.2)), &p).unwrap();
    let (b0, g0) =
        cylinder_field_and_jacobian(0.02, 0.01, &Vec3::new(1.0, 0.0, 0.2), &(rz.transpose() * p))
            .unwrap();
    assert!(
        rel(&b, &(rz * b0)) < 1e-14 && (g - rz * g0 * rz.transpose()).norm() < 1e-14 * g.norm()
    );
}
