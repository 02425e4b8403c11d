//! Interpolation of a real FCC-hh field map against the exact kernels: the error at random
//! off-node points and its observed order under grid refinement (trilinear ≈ 2,
//! tricubic ≈ 4). Run with `--nocapture` to see the numbers.

use fluxmap::field::FieldSource;
use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::field::interp::{FieldMap, Method};
use fluxmap::io::files::source_toml::{FCC_HH_TOML, parse_source_model};
use fluxmap::math::Vec3;

/// A cavern block beside the main solenoid's end, ≥ 2 m from every winding.
fn grid(h: f64) -> Grid3 {
    let n = |a: f64, b: f64| ((b - a) / h).round() as usize + 1;
    Grid3::new(
        Axis::new(8.0, 16.0, n(8.0, 16.0)).unwrap(),
        Axis::new(-4.0, 4.0, n(-4.0, 4.0)).unwrap(),
        Axis::new(8.0, 24.0, n(8.0, 24.0)).unwrap(),
    )
    .unwrap()
}

#[test]
fn fcc_hh_map_interpolation_error_and_order() {
    let model = parse_source_model(FCC_HH_TOML, "fcc-hh.toml").unwrap();
    let mut state: u64 = 12345;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    // Probe points away from the faces so that both stencils are interior ones.
    let probes: Vec<Vec3> = (0..400)
        .map(|_| Vec3::new(9.0 + 6.0 * next(), -3.0 + 6.0 * next(), 9.0 + 14.0 * next()))
        .collect();
    let exact = model.field_and_jacobian(&probes);
    let bscale = exact.iter().map(|s| s.b.norm()).fold(0.0, f64::max);
    let gscale = exact.iter().map(|s| s.g.norm()).fold(0.0, f64::max);
    let mut errs = Vec::new();
    for h in [0.5, 0.25, 0.125] {
        let map = FieldMap::from_source(grid(h), &model);
        let mut e = [[0.0f64; 2]; 2];
        for (m, method) in [Method::Trilinear, Method::Tricubic]
            .into_iter()
            .enumerate()
        {
            // RMS over the probes: a steadier estimator of the order than the maximum.
            for (p, x) in probes.iter().zip(&exact) {
                let s = map.sample(*p, method).unwrap();
                e[m][0] += ((s.b - x.b).norm() / bscale).powi(2) / probes.len() as f64;
                e[m][1] += ((s.g - x.g).norm() / gscale).powi(2) / probes.len() as f64;
            }
            e[m] = e[m].map(f64::sqrt);
        }
        println!(
            "h = {h} m: RMS trilinear |ΔB|/|B|max = {:.2e}, |ΔG| = {:.2e}; tricubic |ΔB| = {:.2e}, |ΔG| = {:.2e}",
            e[0][0], e[0][1], e[1][0], e[1][1]
        );
        errs.push(e);
    }
    for w in errs.windows(2) {
        let order = |m: usize, q: usize| (w[0][m][q] / w[1][m][q]).log2();
        println!(
            "observed orders: trilinear B {:.2}, tricubic B {:.2}, tricubic G {:.2}",
            order(0, 0),
            order(1, 0),
            order(1, 1)
        );
        assert!(
            (1.7..2.3).contains(&order(0, 0)),
            "trilinear order {}",
            order(0, 0)
        );
        assert!(
            (3.3..4.7).contains(&order(1, 0)),
            "tricubic order {}",
            order(1, 0)
        );
        assert!(order(1, 1) > 3.0, "tricubic G order {}", order(1, 1));
    }
    // At the 0.5 m spacing of the default cavern map, tricubic is good to ~1e-4 of |B|max here.
    assert!(errs[0][1][0] < 1e-4, "tricubic at 0.5 m: {}", errs[0][1][0]);
}
