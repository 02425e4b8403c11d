//! Map interpolation: exactness, observed convergence orders, boundary behaviour, and
//! serial/parallel agreement.

use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::field::interp::{FieldMap, Method};
use fluxmap::io::files::field_map::{self, FieldMapSpec, FieldMapWriter};
use fluxmap::math::{FieldSample, FieldSource, Mat3, Vec3};

/// Deterministic pseudo-random numbers in [0, 1) (xorshift64*).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point_in(&mut self, g: &Grid3) -> Vec3 {
        let lo = g.min_corner();
        let hi = g.max_corner();
        Vec3::new(
            lo.x + (hi.x - lo.x) * self.next(),
            lo.y + (hi.y - lo.y) * self.next(),
            lo.z + (hi.z - lo.z) * self.next(),
        )
    }
}

/// A field source defined by a closure (for tests).
struct Analytic<F: Fn(Vec3) -> FieldSample + Send + Sync>(F);
impl<F: Fn(Vec3) -> FieldSample + Send + Sync> FieldSource for Analytic<F> {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        for (p, o) in points.iter().zip(out) {
            o.accumulate(&(self.0)(*p));
        }
    }
}

fn dipole(p: Vec3) -> FieldSample {
    let p0 = Vec3::new(0.2, -0.3, 1.9); // outside the unit box used below
    let m = Vec3::new(300.0, -100.0, 1000.0);
    let (b, g) = fluxmap::sources::dipole_field_and_jacobian(&p0, &m, &p).expect("off the dipole");
    FieldSample {
        b,
        g,
        on_source: false,
    }
}

fn cube(n: usize) -> Grid3 {
    let a = Axis::new(-0.5, 0.5, n).unwrap();
    Grid3::new(a, a, a).unwrap()
}

fn rel_err(a: &FieldSample, b: &FieldSample) -> (f64, f64) {
    ((a.b - b.b).norm(), (a.g - b.g).norm())
}

#[test]
fn dipole_field_reference_is_consistent() {
    // Central differences of B match the analytic Jacobian (validates the test field).
    let p = Vec3::new(0.1, 0.2, -0.3);
    let s = dipole(p);
    let h = 1e-5;
    for j in 0..3 {
        let mut e = Vec3::zeros();
        e[j] = h;
        let d = (dipole(p + e).b - dipole(p - e).b) / (2.0 * h);
        for i in 0..3 {
            assert!((d[i] - s.g[(i, j)]).abs() < 1e-7 * s.g.norm());
        }
    }
    assert!(s.g.trace().abs() < 1e-14 * s.g.norm());
}

fn max_errors(n: usize, method: Method, pts: &[Vec3]) -> (f64, f64) {
    let map = FieldMap::from_source(cube(n), &Analytic(dipole));
    let mut eb: f64 = 0.0;
    let mut eg: f64 = 0.0;
    for &p in pts {
        let (a, b) = rel_err(&map.sample(p, method).unwrap(), &dipole(p));
        eb = eb.max(a);
        eg = eg.max(b);
    }
    (eb, eg)
}

#[test]
fn observed_convergence_orders() {
    let mut rng = Rng(0x1234_5678);
    let g = cube(3);
    let pts: Vec<Vec3> = (0..3000).map(|_| rng.point_in(&g)).collect();
    for (method, expected, tol) in [(Method::Trilinear, 2.0, 0.2), (Method::Tricubic, 4.0, 0.35)] {
        let ns = [9, 17, 33, 65];
        let errs: Vec<(f64, f64)> = ns.iter().map(|&n| max_errors(n, method, &pts)).collect();
        let mut report = String::new();
        for w in 0..ns.len() - 1 {
            let ob = (errs[w].0 / errs[w + 1].0).log2();
            let og = (errs[w].1 / errs[w + 1].1).log2();
            report += &format!(
                "{method:?} h=1/{}→1/{}: |ΔB| {:.3e}→{:.3e} order {ob:.2}; |ΔG| order {og:.2}\n",
                ns[w] - 1,
                ns[w + 1] - 1,
                errs[w].0,
                errs[w + 1].0
            );
        }
        println!("{report}");
        // Asymptotic regime: the last two refinements.
        for w in 1..ns.len() - 1 {
            let ob = (errs[w].0 / errs[w + 1].0).log2();
            let og = (errs[w].1 / errs[w + 1].1).log2();
            assert!(
                (ob - expected).abs() < tol,
                "B order {ob} for {method:?}\n{report}"
            );
            assert!(
                (og - expected).abs() < tol,
                "G order {og} for {method:?}\n{report}"
            );
        }
    }
}

#[test]
fn trilinear_is_exact_for_linear_fields_and_tricubic_for_cubics() {
    let a = Mat3::new(1.0, 0.5, -0.2, 0.5, -3.0, 0.7, -0.2, 0.7, 2.0);
    let c = Vec3::new(0.1, -0.2, 4.0);
    let linear = |p: Vec3| FieldSample {
        b: a * p + c,
        g: a,
        on_source: false,
    };
    // Degree ≤ 3 in each coordinate, including the x³y³z³ cross term.
    let cubic = |p: Vec3| {
        let (x, y, z) = (p.x, p.y, p.z);
        let b = Vec3::new(
            x * x * x - 2.0 * y * y * z + x * y * z + 1.0,
            x * x * x * y * y * y * z * z * z + 0.5 * z * z * z - y,
            3.0 * x * y * y - z * z * x + 2.0,
        );
        let g = Mat3::new(
            3.0 * x * x + y * z,
            -4.0 * y * z + x * z,
            -2.0 * y * y + x * y,
            3.0 * x * x * y * y * y * z * z * z,
            3.0 * x * x * x * y * y * z * z * z - 1.0,
            3.0 * x * x * x * y * y * y * z * z + 1.5 * z * z,
            3.0 * y * y - z * z,
            6.0 * x * y,
            -2.0 * z * x,
        );
        FieldSample {
            b,
            g,
            on_source: false,
        }
    };
    let grid = Grid3::new(
        Axis::new(-1.0, 1.5, 6).unwrap(),
        Axis::new(0.0, 2.0, 5).unwrap(),
        Axis::new(-0.5, 0.7, 7).unwrap(),
    )
    .unwrap();
    let lin_map = FieldMap::from_source(grid, &Analytic(linear));
    let cub_map = FieldMap::from_source(grid, &Analytic(cubic));
    let mut rng = Rng(99);
    let mut pts: Vec<Vec3> = (0..2000).map(|_| rng.point_in(&grid)).collect();
    pts.push(grid.min_corner());
    pts.push(grid.max_corner());
    pts.push(grid.point(3, 2, 4));
    for &p in &pts {
        let e = linear(p);
        for m in [Method::Trilinear, Method::Tricubic] {
            let s = lin_map.sample(p, m).unwrap();
            assert!(
                (s.b - e.b).norm() < 1e-13 * (1.0 + e.b.norm()),
                "{m:?} at {p:?}"
            );
            assert!((s.g - e.g).norm() < 1e-13 * (1.0 + e.g.norm()));
        }
        let e = cubic(p);
        let s = cub_map.sample(p, Method::Tricubic).unwrap();
        assert!(
            (s.b - e.b).norm() < 1e-11 * (1.0 + e.b.norm()),
            "{:?} vs {:?}",
            s.b,
            e.b
        );
        assert!((s.g - e.g).norm() < 1e-11 * (1.0 + e.g.norm()));
    }
    // Trilinear is not exact for the cubic (sanity check of the test itself).
    let p = Vec3::new(0.33, 1.1, 0.05);
    assert!((cub_map.sample(p, Method::Trilinear).unwrap().b - cubic(p).b).norm() > 1e-4);
}

#[test]
fn outside_points_error_in_checked_api_and_clamp_in_field_source() {
    let grid = cube(5);
    let map = FieldMap::from_source(grid, &Analytic(dipole)).with_method(Method::Trilinear);
    let p = Vec3::new(0.7, 0.0, -0.1);
    let e = map.sample(p, Method::Tricubic).unwrap_err();
    assert_eq!(e.point, p);
    let msg = e.to_string();
    assert!(
        msg.contains("(0.7, 0, -0.1)") && msg.contains("[-0.5, 0.5]"),
        "{msg}"
    );
    assert!(
        map.sample_many(&[Vec3::zeros(), p], Method::Trilinear)
            .is_err()
    );
    assert!(
        map.par_sample_many(&[Vec3::zeros(), p], Method::Trilinear)
            .is_err()
    );
    // Within the documented tolerance of a face: inside.
    assert!(map.contains(&Vec3::new(0.5 + 1e-12, -0.5 - 1e-12, 0.0)));
    // FieldSource: clamped to the nearest boundary point, and accumulated (added).
    let clamped = Vec3::new(0.5, 0.0, -0.1);
    let mut out = vec![FieldSample::ZERO; 1];
    map.accumulate_field(&[p], &mut out);
    map.accumulate_field(&[p], &mut out);
    let s = map.sample(clamped, Method::Trilinear).unwrap();
    assert!((out[0].b - 2.0 * s.b).norm() <= 1e-15 * s.b.norm());
    assert!((out[0].g - 2.0 * s.g).norm() <= 1e-15 * s.g.norm());
    // NaN in, NaN out, no panic.
    let n = map.sample_clamped(Vec3::new(f64::NAN, 0.0, 0.0), Method::Tricubic);
    assert!(n.b.x.is_nan());
}

#[test]
fn serial_and_parallel_batches_agree() {
    let grid = cube(12);
    let map = FieldMap::from_source(grid, &Analytic(dipole));
    let mut rng = Rng(7);
    let pts: Vec<Vec3> = (0..20_000).map(|_| rng.point_in(&grid)).collect();
    for m in [Method::Trilinear, Method::Tricubic] {
        let a = map.sample_many(&pts, m).unwrap();
        let b = map.par_sample_many(&pts, m).unwrap();
        assert_eq!(a, b);
        // FieldSource path (parallel above its threshold) gives the same numbers.
        let c = map.clone().with_method(m).field_and_jacobian(&pts);
        assert_eq!(a, c);
    }
}

#[test]
fn degenerate_axes_and_on_source_mask() {
    // Planar map (ny = 1), axes with 2 and 3 nodes.
    let grid = Grid3::new(
        Axis::new(0.0, 1.0, 2).unwrap(),
        Axis::single(0.25).unwrap(),
        Axis::new(-1.0, 1.0, 3).unwrap(),
    )
    .unwrap();
    let a = Mat3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
    let f = |p: Vec3| FieldSample {
        b: a * p,
        g: a,
        on_source: p.x == 1.0 && p.z == 1.0,
    };
    let map = FieldMap::from_source(grid, &Analytic(f));
    for m in [Method::Trilinear, Method::Tricubic] {
        let p = Vec3::new(0.3, 0.25, -0.2);
        let s = map.sample(p, m).unwrap();
        assert!((s.b - a * p).norm() < 1e-14);
        // The flagged node (1, 0, 2) is in the tricubic (3-node z) stencil only.
        assert_eq!(s.on_source, m == Method::Tricubic);
        assert!(map.sample(Vec3::new(0.3, 0.26, 0.0), m).is_err());
        // Stencil touching the flagged node reports on_source.
        assert!(map.sample(Vec3::new(0.9, 0.25, 0.9), m).unwrap().on_source);
    }
}

#[test]
fn map_written_to_hdf5_interpolates_like_the_original() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.h5");
    let grid = cube(9);
    let src = FieldMap::from_source(grid, &Analytic(dipole));
    let w = FieldMapWriter::create(&path, &FieldMapSpec::new(grid, "")).unwrap();
    for i in 0..9 {
        let s: Vec<FieldSample> = grid
            .slab_points(i..i + 1)
            .map(|p| src.sample(p, Method::Trilinear).unwrap())
            .collect();
        w.write_slab(i, &s).unwrap();
    }
    w.finish().unwrap();
    let back = field_map::read_field_map(&path)
        .unwrap()
        .into_field_map()
        .unwrap();
    assert_eq!(back.b(), src.b());
    assert_eq!(back.g(), src.g());
    let p = Vec3::new(0.123, -0.321, 0.222);
    assert_eq!(
        back.sample(p, Method::Tricubic).unwrap(),
        src.sample(p, Method::Tricubic).unwrap()
    );
}
