//! Shared helpers for the FEM tests (a module of the `fem` test binary; it has no tests
//! of its own): a seeded generator, point location by brute force, the thick-coil A_φ and
//! the uniformly magnetized cylinder with its exact field.
#![allow(dead_code)]

use fluxmap::fem::{
    self, BoundaryCondition, Formulation, MagnetDirection, Order, PointFn, Problem, RegionSpec,
    SolveOptions, testmesh,
};
use fluxmap::math::MU0;
use fluxmap::math::Vec2;
use fluxmap::sources::gauss::gauss_legendre;
use std::f64::consts::PI;

/// Deterministic xorshift in [0, 1).
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The first element of `sol` that contains `p` (barycentric coordinates ≥ −1e-12).
pub fn find_element(sol: &fem::Solution, p: Vec2) -> Option<usize> {
    (0..sol.space().n_elements()).find(|&e| {
        sol.space()
            .geometry(e)
            .barycentric(p)
            .iter()
            .all(|&l| l >= -1e-12)
    })
}

/// Exact A_φ (Wb/m) at (ρ, z) of a thick coil (radii `r_in`–`r_out`, length `len`, centred
/// at z = 0, current density `j`): the loop potential integrated over the winding
/// cross-section (Gauss–Legendre in r and z, trapezoidal rule in the azimuth).
pub fn thick_coil_a_phi(r_in: f64, r_out: f64, len: f64, j: f64, rho: f64, z: f64) -> f64 {
    if rho <= 0.0 {
        return 0.0;
    }
    let gr = gauss_legendre(10);
    let gz = gauss_legendre(24);
    let nphi = 96;
    let mut acc = 0.0;
    for (xr, wr) in gr.x.iter().zip(&gr.w) {
        let a = 0.5 * (r_in + r_out) + 0.5 * (r_out - r_in) * xr;
        for (xz, wz) in gz.x.iter().zip(&gz.w) {
            let zc = 0.5 * len * xz;
            let dz = z - zc;
            let mut s = 0.0;
            for k in 0..nphi {
                let phi = 2.0 * PI * k as f64 / nphi as f64;
                let c = phi.cos();
                s += c / (a * a + rho * rho - 2.0 * a * rho * c + dz * dz).sqrt();
            }
            s *= 2.0 * PI / nphi as f64;
            acc += wr * wz * a * s;
        }
    }
    // dI = J dr dz; A = μ0 dI a/(4π) ∮ cos φ / |r − r'| dφ.
    MU0 * j / (4.0 * PI) * acc * 0.25 * (r_out - r_in) * len
}

/// Coercivity of the magnetized cylinder (A/m; μr = 1).
pub const HC: f64 = 8.0e5;
/// Direction of its magnetization (rad, ≈ 31.5°).
pub const ALPHA: f64 = 0.55;

/// Exact A and B of the unit cylinder magnetized with `HC` along `ALPHA`, at `p` inside or
/// outside it.
pub fn magnet_exact(p: Vec2, inside: bool) -> (f64, Vec2) {
    let (mx, my) = (HC * ALPHA.cos(), HC * ALPHA.sin());
    let r2 = p.x * p.x + p.y * p.y;
    let (x, y) = (p.x, p.y);
    if inside {
        // A = μ0/2 (M_x y − M_y x) → B = μ0 M / 2.
        (
            MU0 / 2.0 * (mx * y - my * x),
            Vec2::new(MU0 * mx / 2.0, MU0 * my / 2.0),
        )
    } else {
        // A = μ0 a²/(2r²) (M_x y − M_y x): 2-D dipole.
        let s = mx * y - my * x;
        let a = MU0 / (2.0 * r2) * s;
        // ∂A/∂x, ∂A/∂y
        let ax = MU0 / 2.0 * (-my / r2 - 2.0 * x * s / (r2 * r2));
        let ay = MU0 / 2.0 * (mx / r2 - 2.0 * y * s / (r2 * r2));
        (a, Vec2::new(ay, -ax))
    }
}

/// The magnetized unit cylinder in air (regions "magnet", "air") on a disk of radius 2 with
/// mesh size `h`, exact Dirichlet data at r = 2.
pub fn magnet_solution(order: Order, h: f64) -> fem::Solution {
    let mesh = testmesh::disk(&[1.0, 2.0], &["magnet", "air"], h, None);
    let problem = Problem::new(Formulation::Planar { depth: 1.0 }, order)
        .region(
            "magnet",
            RegionSpec::linear(1.0).with_magnet(HC, MagnetDirection::Angle(ALPHA)),
        )
        .region("air", RegionSpec::air())
        .boundary(
            "outer",
            BoundaryCondition::DirichletFn(PointFn::new(|p| magnet_exact(p, false).0)),
        );
    fem::solve(&mesh, &problem, &SolveOptions::default()).expect("magnet solve")
}
