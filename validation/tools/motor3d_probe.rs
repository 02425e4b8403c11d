//! Scratch: solves of the SPEC §4.2 motor at a list of angles (timing/accuracy exploration).
//!
//! `motor3d_probe H ORDER R_OUT STEP_DEG MAX_DEG` (H, R_OUT in m); environment: `ANGLES=0,30`
//! (instead of the steps), `TOL` (Newton tolerance), `LIN=direct` (no stale-factor PCG),
//! `LIN=mg` (multigrid-preconditioned CG), `COVER_MU=1000` (linear cover instead of the steel curve), `HIST` (Newton histories),
//! `LS=none|bt` (line search), `PRED=k` (sweep predictor of order k, 0–3).
use fluxmap::fem::three;
use fluxmap::fem::{Order, SolveOptions};
use fluxmap::math::{MU0, Vec3};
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
    let curve = Arc::new(
        fluxmap::io::files::bh_table::read_bh_table(std::path::Path::new(
            "meshes/data/steel_bh.csv",
        ))
        .unwrap(),
    );
    let br = MU0 * 1.05 * 994_529.0;
    let p = three::Problem::new(order, "outer")
        .region(
            "magnet",
            three::Material::Magnet {
                mu_r: 1.05,
                br: Vec3::new(-br, 0.0, 0.0),
            },
        )
        .region(
            "cover",
            match std::env::var("COVER_MU") {
                Ok(m) => three::Material::Linear {
                    mu_r: m.parse().unwrap(),
                },
                Err(_) => three::Material::Nonlinear(curve),
            },
        )
        .region("air", three::Material::Air);
    let mut s = three::MagnetostaticSolver::new(&mesh, &p).unwrap();
    let b0 = 0.3;
    let step: f64 = args.get(4).map_or(40.0, |s| s.parse().unwrap());
    let max_deg: f64 = args.get(5).map_or(90.0, |s| s.parse().unwrap());
    let tol: f64 = std::env::var("TOL").map_or(1e-10, |s| s.parse().unwrap());
    let angles: Vec<f64> = match std::env::var("ANGLES") {
        Ok(list) => list.split(',').map(|a| a.parse().unwrap()).collect(),
        Err(_) => (0..=((max_deg / step).round() as usize))
            .map(|k| k as f64 * step)
            .collect(),
    };
    let pred: usize = std::env::var("PRED").map_or(0, |s| s.parse().unwrap());
    let mut predictor = fluxmap::fem::continuation::SweepPredictor::new(pred).unwrap();
    for deg in angles {
        if let Some(v) = predictor.predict(deg) {
            s.set_start_free(v).unwrap();
        }
        let th = deg.to_radians();
        s.set_applied_field(Vec3::new(-b0 * th.sin(), 0.0, b0 * th.cos()))
            .unwrap();
        let t = std::time::Instant::now();
        let mut opts = SolveOptions {
            tolerance: tol,
            ..SolveOptions::default()
        };
        if let Ok(v) = std::env::var("LIN") {
            opts.linear_solver = match v.as_str() {
                "direct" => fluxmap::fem::LinearSolver::Direct,
                "mg" => fluxmap::fem::LinearSolver::MULTIGRID_DEFAULT,
                _ => fluxmap::fem::LinearSolver::Auto,
            };
        }
        if let Ok(v) = std::env::var("LS") {
            opts.line_search = match v.as_str() {
                "none" => fluxmap::fem::LineSearch::None,
                "bt" => fluxmap::fem::LineSearch::Backtracking,
                _ => fluxmap::fem::LineSearch::Energy,
            };
        }
        let sol = s.solve(&opts).unwrap();
        let dt = t.elapsed().as_secs_f64();
        predictor.push(deg, s.start_free());
        if std::env::var("HIST").is_ok() {
            println!(
                "history {:?}\nsteps {:.2?}",
                sol.newton.residual_history, sol.newton.step_lengths
            );
        }
        let tz = |names: &[&str]| {
            let w = three::ShellWeightField::layers(&sol, names, 2).unwrap();
            -w.force_torque(&sol, Vec3::zeros()).unwrap().torque[1]
        };
        let (tm, tc, tt) = (tz(&["magnet"]), tz(&["cover"]), tz(&["magnet", "cover"]));
        let direct = -sol.applied_field_torque(&["magnet", "cover"]).unwrap()[1];
        println!(
            "theta {deg:5.1}: tau_magnet {tm:.6e} tau_cover {tc:.6e} sum {:.6e} tau_total {tt:.6e} int MxB {direct:.6e} | newton {} fact {} pcg {} solve {dt:.2} s dofs {}",
            tm + tc,
            sol.newton.iterations,
            sol.newton.factorizations,
            sol.newton.pcg_iterations,
            sol.space().n_dofs()
        );
    }
    if let Some(m) = s.multigrid() {
        println!(
            "multigrid levels {:?}, complexity {:.2}, {} MB",
            m.level_orders(),
            m.operator_complexity(),
            m.bytes() >> 20
        );
    }
    println!("{:?}", s.timings());
}
