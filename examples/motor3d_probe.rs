//! Scratch: one solve of the SPEC §4.2 motor at a given angle (timing/accuracy exploration).
use fluxmap::fem::bh::BhCurve;
use fluxmap::fem::three::{Material3d, ScalarPotentialSolver, ScalarProblem, ShellWeight3d};
use fluxmap::fem::{Order, SolveOptions};
use fluxmap::math::MU0;
use fluxmap::mesh::{CoaxialModel, CoaxialPart, MeshQuality3d};
use std::sync::Arc;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let h: f64 = args.get(1).map_or(1e-3, |s| s.parse().unwrap());
    let order = if args.get(2).map(|s| s.as_str()) == Some("2") {
        Order::P2
    } else {
        Order::P1
    };
    let r_out: f64 = args.get(3).map_or(0.1, |s| s.parse().unwrap());
    let t0 = std::time::Instant::now();
    let mut model = CoaxialModel::new(
        vec![
            CoaxialPart::new("magnet", 0.0, 5e-3, -10e-3, 10e-3, h),
            CoaxialPart::new("cover", 9e-3, 10e-3, -15e-3, 15e-3, h),
        ],
        r_out,
    );
    model.air_size_near = 2.0 * h;
    let mesh = model.mesh().unwrap();
    println!(
        "mesh {:.2} s\n{}",
        t0.elapsed().as_secs_f64(),
        MeshQuality3d::of(&mesh)
    );
    let curve =
        Arc::new(BhCurve::from_csv_file(std::path::Path::new("meshes/data/steel_bh.csv")).unwrap());
    let br = MU0 * 1.05 * 994_529.0;
    let p = ScalarProblem::new(order, "outer")
        .region(
            "magnet",
            Material3d::Magnet {
                mu_r: 1.05,
                br: [-br, 0.0, 0.0],
            },
        )
        .region("cover", Material3d::Nonlinear(curve))
        .region("air", Material3d::Air);
    let mut s = ScalarPotentialSolver::new(&mesh, &p).unwrap();
    let b0 = 0.3;
    let step: f64 = args.get(4).map_or(40.0, |s| s.parse().unwrap());
    for k in 0..=((90.0 / step) as usize) {
        let deg = k as f64 * step;
        let th = deg.to_radians();
        s.set_applied_field([-b0 * th.sin(), 0.0, b0 * th.cos()])
            .unwrap();
        let t = std::time::Instant::now();
        let mut opts = SolveOptions::default();
        if let Ok(v) = std::env::var("LS") {
            opts.line_search = match v.as_str() {
                "none" => fluxmap::fem::LineSearch::None,
                "bt" => fluxmap::fem::LineSearch::Backtracking,
                _ => fluxmap::fem::LineSearch::Energy,
            };
        }
        let sol = s.solve(&opts).unwrap();
        let dt = t.elapsed().as_secs_f64();
        if std::env::var("HIST").is_ok() {
            println!(
                "history {:?}\nsteps {:.2?}",
                sol.newton.residual_history, sol.newton.step_lengths
            );
        }
        let tz = |names: &[&str]| {
            let w = ShellWeight3d::layers(&sol, names, 2).unwrap();
            -w.force_torque(&sol, [0.0; 3]).unwrap().torque[1]
        };
        let (tm, tc, tt) = (tz(&["magnet"]), tz(&["cover"]), tz(&["magnet", "cover"]));
        let direct = -sol.applied_field_torque(&["magnet", "cover"]).unwrap()[1];
        println!(
            "theta {deg:5.1}: tau_magnet {tm:.5e} tau_cover {tc:.5e} sum {:.5e} tau_total {tt:.5e} int MxB {direct:.5e} | newton {} solve {dt:.2} s dofs {}",
            tm + tc,
            sol.newton.iterations,
            sol.space().n_dofs()
        );
    }
    println!("{:?}", s.timings());
}
