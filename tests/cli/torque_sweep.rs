//! End-to-end tests of `fluxmap torque-sweep`: a coarse linear-cover sweep checked for
//! consistency (parts add up to the total, eggshell total = ∫ M × B, the B-odd/B-even
//! structure of a linear problem), read back by `dipole-fit`; the shipped motor model at
//! a coarse setting; bad inputs that fail cleanly and write nothing.

use std::path::Path;

use fluxmap::io::files::torque_sweep::read_sweep_file;

use crate::cli_common;
use cli_common::{fluxmap, fluxmap_json, only_files as files, stderr};

/// Coarse motor: SPEC §4.2 dimensions, linear cover (one factorization for every solve).
const COARSE: &str = "[magnet]\nradius_mm = 5.0\nlength_mm = 20.0\n\n[cover]\nmu_r = 1000.0\n\n\
    [mesh]\nsize_mm = 3.0\nouter_radius_mm = 60.0\norder = 1\n\n\
    [sweep]\nfields_T = [0.15, 0.3]\nangles = \"0:330:12\"\n";

/// The CSV's columns by header name.
fn csv_columns(text: &str) -> std::collections::HashMap<String, Vec<f64>> {
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut cols = vec![Vec::new(); names.len()];
    for l in lines {
        for (c, v) in l.split(',').enumerate() {
            cols[c].push(v.parse::<f64>().unwrap());
        }
    }
    names.into_iter().map(String::from).zip(cols).collect()
}

/// Per panel of an SVG figure: its title and (series name, marker count) in order.
fn svg_panels(svg: &str) -> Vec<(String, Vec<(String, usize)>)> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    let class = |n: &roxmltree::Node, c: &str| n.attribute("class") == Some(c);
    doc.descendants()
        .filter(|n| class(n, "panel"))
        .map(|p| {
            let title = p
                .children()
                .find(|n| class(n, "panel-title"))
                .and_then(|n| n.text())
                .unwrap_or_default()
                .to_string();
            let series = p
                .children()
                .filter(|n| class(n, "series"))
                .map(|g| {
                    let markers = g.children().filter(|c| c.has_tag_name("circle")).count();
                    (g.attribute("data-name").unwrap().to_string(), markers)
                })
                .collect();
            (title, series)
        })
        .collect()
}

#[test]
fn coarse_linear_sweep_is_consistent_and_fits() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.toml"), COARSE).unwrap();
    let summary = fluxmap_json(
        &[
            "torque-sweep",
            "m.toml",
            "--out",
            "s.h5",
            "--csv",
            "s.csv",
            "--plot",
            "s.svg",
            "--json",
        ],
        dir.path(),
    );
    // Two fields, one geometry: a panel per torque, a curve per field, 12 samples each.
    let svg = std::fs::read_to_string(dir.path().join("s.svg")).unwrap();
    let panels = svg_panels(&svg);
    let titles: Vec<&str> = panels.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(
        titles,
        [
            "τ_magnet (r_m = 5 mm, l_m = 20 mm)",
            "τ_cover (r_m = 5 mm, l_m = 20 mm)",
            "τ_total (r_m = 5 mm, l_m = 20 mm)"
        ]
    );
    for (_, series) in &panels {
        assert_eq!(
            series,
            &[
                ("B = 0.15 T".to_string(), 12),
                ("B = 0.3 T".to_string(), 12)
            ]
        );
    }
    let g = &summary["geometries"][0];
    let dofs = g["n_dofs"].as_u64().unwrap();
    assert!(dofs > 500 && dofs < 20_000, "{dofs} DOFs");
    assert_eq!(summary["n_solves"], 24);
    // Linear cover: one operator set-up (a factorization or a multigrid hierarchy, by
    // size) serves both fields and all angles.
    let t = &g["timings_s"];
    let setups =
        t["n_factorizations"].as_u64().unwrap() + t["n_preconditioner_setups"].as_u64().unwrap();
    assert_eq!(setups, 1, "{t}");

    let cols = csv_columns(&std::fs::read_to_string(dir.path().join("s.csv")).unwrap());
    assert_eq!(cols.len(), 9);
    let h5 = read_sweep_file(&dir.path().join("s.h5")).unwrap();
    assert_eq!(h5.rows.len(), 24);
    for (i, r) in h5.rows.iter().enumerate() {
        assert_eq!(r.theta_deg, cols["theta_deg"][i]);
        assert_eq!(r.tau_total_n_m, cols["tau_total_Nm"][i]);
        assert_eq!(r.field_t, Some(cols["B_T"][i]));
        assert_eq!((r.r_m_mm, r.l_m_mm), (Some(5.0), Some(20.0)));
    }
    let (tm, tc, tt, mxb) = (
        &cols["tau_magnet_Nm"],
        &cols["tau_cover_Nm"],
        &cols["tau_total_Nm"],
        &cols["tau_total_mxb_Nm"],
    );
    let scale = tt.iter().map(|v| v.abs()).fold(0.0, f64::max);
    assert!(scale > 1e-4, "torques too small: {scale}");
    for i in 0..24 {
        let parts = tm[i] + tc[i] - tt[i];
        assert!(
            parts.abs() < 0.05 * scale,
            "row {i}: magnet + cover − total = {parts}"
        );
        let check = tt[i] - mxb[i];
        assert!(check.abs() < 0.03 * scale, "row {i}: total − M×B = {check}");
    }
    // Measured on this mesh (relative to max |τ_total|): parts 5e-4, M×B 9.4e-3, magnet
    // odd 4e-4, even part 5e-4; the bounds leave ~3–10× margin.
    // θ + 180° reverses the applied field. In a linear problem the magnet torque is odd in
    // B (τ(θ + 180°) = −τ(θ)); the cover's and the total are an odd part ∝ B (exact: the
    // discrete problem is linear) plus an even part ∝ B² (up to the B-independent
    // magnet-on-cover torque, zero by symmetry but not on an unsymmetric mesh).
    let half = 6;
    for k in 0..half {
        let (lo, hi) = (k, k + half); // field 0.15 T rows
        let (lo2, hi2) = (12 + k, 12 + k + half); // field 0.3 T rows
        assert!(
            (tm[lo] + tm[hi]).abs() < 5e-3 * scale,
            "magnet θ={}: {} vs {}",
            cols["theta_deg"][lo],
            tm[lo],
            tm[hi]
        );
        for t in [tc, tt] {
            let (odd1, odd2) = (t[lo] - t[hi], t[lo2] - t[hi2]);
            let (even1, even2) = (t[lo] + t[hi], t[lo2] + t[hi2]);
            assert!(
                (odd2 - 2.0 * odd1).abs() < 0.03 * scale,
                "odd {odd1} {odd2}"
            );
            assert!(
                (even2 - 4.0 * even1).abs() < 0.03 * scale,
                "even {even1} {even2}"
            );
        }
    }
    // τ_magnet(0) = −B m1 < 0; the field along the axis turns nothing else.
    assert!(tm[12] < -0.1 * scale, "τ_magnet(0) = {}", tm[12]);

    let fit = fluxmap(
        &["dipole-fit", "s.h5", "--field", "0.3", "--json"],
        dir.path(),
    );
    assert!(fit.status.success(), "{}", stderr(&fit));
    let f: serde_json::Value = serde_json::from_slice(&fit.stdout).unwrap();
    let m1 = f["thesis"]["per_field"][0]["m1"]
        .as_f64()
        .or_else(|| f["thesis"]["m1"].as_f64())
        .unwrap_or_else(|| panic!("no thesis m1 in {f}"));
    // m1 = −τ(0)/B from the same file.
    assert!((m1 + tt[12] / 0.3).abs() < 1e-9 * m1.abs().max(1.0), "{m1}");
    let fit = fluxmap(
        &[
            "dipole-fit",
            "s.csv",
            "--field",
            "0.15",
            "--plot",
            "fit.svg",
        ],
        dir.path(),
    );
    assert!(fit.status.success(), "{}", stderr(&fit));
    // A sweep with components: total, magnet and cover panels, samples and both fits.
    let panels = svg_panels(&std::fs::read_to_string(dir.path().join("fit.svg")).unwrap());
    let titles: Vec<&str> = panels.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(
        titles,
        [
            "B = 0.15 T: τ_total",
            "B = 0.15 T: τ_magnet",
            "B = 0.15 T: τ_cover"
        ]
    );
    let fits = [("τ_total", "m1"), ("τ_magnet", "m1"), ("τ_cover", "m2")];
    for ((_, series), (data, moment)) in panels.iter().zip(fits) {
        assert_eq!(series.len(), 3, "{series:?}");
        assert_eq!(series[0], (format!("{data} samples"), 12));
        assert!(
            series[1].0.starts_with(&format!("thesis: {moment} = ")),
            "{series:?}"
        );
        assert!(
            series[2]
                .0
                .starts_with(&format!("least squares: {moment} = ")),
            "{series:?}"
        );
        assert!(
            series[1].1 == 0 && series[2].1 == 0,
            "curves have no markers"
        );
    }
}

#[test]
fn shipped_motor_at_a_coarse_setting() {
    let dir = tempfile::tempdir().unwrap();
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/motor-cst.toml");
    let o = fluxmap(
        &[
            "torque-sweep",
            model.to_str().unwrap(),
            "--mesh-size",
            "3",
            "--order",
            "1",
            "--angles",
            "0:45:2",
            "--out",
            "s.h5",
            "--csv",
            "s.csv",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let cols = csv_columns(&std::fs::read_to_string(dir.path().join("s.csv")).unwrap());
    // Two angles only: the nonlinear cover needs 8–16 Newton steps per angle (~7 s each on
    // a loaded 2-core machine at 15.7k DOFs).
    assert_eq!(cols["theta_deg"], vec![0.0, 45.0]);
    assert!(cols["B_T"].iter().all(|&b| b == 0.3));
    let (tm, tc) = (&cols["tau_magnet_Nm"], &cols["tau_cover_Nm"]);
    assert!(tm[0] < 0.0, "τ_magnet(0) = {}", tm[0]);
    let (tt, mxb) = (&cols["tau_total_Nm"], &cols["tau_total_mxb_Nm"]);
    assert!(
        (tt[0] - mxb[0]).abs() < 0.03 * tt[0].abs(),
        "{} vs {}",
        tt[0],
        mxb[0]
    );
    assert!(tc[1] > 0.0, "τ_cover(45) = {}", tc[1]);
    assert!(
        cols["newton_iterations"].iter().all(|&n| n >= 1.0),
        "nonlinear cover: Newton iterations"
    );
    assert!(read_sweep_file(&dir.path().join("s.h5")).is_ok());
}

#[test]
fn bad_inputs_fail_cleanly_and_write_nothing() {
    let cases: [(&str, String, &[&str], &[&str]); 7] = [
        (
            "magnet radius ≥ cover inner radius",
            COARSE.replace("radius_mm = 5.0", "radius_mm = 9.0"),
            &[],
            &["magnet radius", "inside the cover"],
        ),
        (
            "negative length",
            COARSE.replace("length_mm = 20.0", "length_mm = -20.0"),
            &[],
            &["m.toml:3", "magnet.length_mm", "> 0"],
        ),
        (
            "magnet overlapping the caps",
            COARSE.replace("mu_r = 1000.0", "mu_r = 1000.0\ncap_thickness_mm = 1.0"),
            &["--l-m", "32"],
            &["magnet length", "inside the cover"],
        ),
        (
            "unknown key",
            COARSE.replace("order = 1", "order = 1\nelement = \"tet\""),
            &[],
            &["m.toml:12", "element"],
        ),
        (
            "one angle",
            COARSE.to_string(),
            &["--angles", "0:0:1"],
            &["--angles", "at least 2"],
        ),
        (
            "zero mesh size",
            COARSE.to_string(),
            &["--mesh-size", "0"],
            &["--mesh-size", "outside [1e-6, 1e6] mm"],
        ),
        (
            "zero Newton tolerance",
            COARSE.to_string(),
            &["--tolerance", "0"],
            &["--tolerance", "(0, 0.1)"],
        ),
    ];
    for (what, toml, extra, needles) in cases {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.toml"), toml).unwrap();
        let mut args = vec!["torque-sweep", "m.toml", "--out", "s.h5", "--csv", "s.csv"];
        args.extend_from_slice(extra);
        let o = fluxmap(&args, dir.path());
        let e = stderr(&o);
        assert!(!o.status.success(), "{what}: succeeded");
        for n in needles {
            assert!(e.contains(n), "{what}: `{n}` not in {e}");
        }
        assert_eq!(files(dir.path()), vec!["m.toml"], "{what}: wrote files");
    }
    // An unwritable plot fails before any solve and leaves nothing; so does a plot that
    // would replace the sweep.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.toml"), COARSE).unwrap();
    for (plot, needle) in [
        (
            "no/such/dir/s.svg",
            "--plot no/such/dir/s.svg: directory no/such/dir does not exist",
        ),
        ("s.h5", "--plot s.h5 and --out s.h5 are the same file"),
    ] {
        let o = fluxmap(
            &[
                "torque-sweep",
                "m.toml",
                "--out",
                "s.h5",
                "--csv",
                "s.csv",
                "--plot",
                plot,
            ],
            dir.path(),
        );
        assert!(!o.status.success(), "--plot {plot} succeeded");
        assert!(stderr(&o).contains(needle), "{}", stderr(&o));
        assert_eq!(
            files(dir.path()),
            vec!["m.toml"],
            "--plot {plot}: wrote files"
        );
    }
}

/// The linear cover superposes three basis solves by default; `--solver per-angle` runs
/// Newton at every point; `--json` names the path, its basis solves and residuals, and both
/// paths give the same torques within the solver tolerance.
#[test]
fn linear_sweep_superposes_and_per_angle_agrees() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.toml"), COARSE).unwrap();
    let run = |extra: &[&str], csv: &str| {
        let mut args = vec![
            "torque-sweep",
            "m.toml",
            "--out",
            "s.h5",
            "--csv",
            csv,
            "--json",
            "--tolerance",
            "1e-10",
        ];
        args.extend_from_slice(extra);
        let summary = fluxmap_json(&args, dir.path());
        let cols = csv_columns(&std::fs::read_to_string(dir.path().join(csv)).unwrap());
        (summary, cols)
    };
    let (sup, sup_cols) = run(&[], "a.csv");
    let (newton, newton_cols) = run(&["--solver", "per-angle"], "b.csv");
    assert_eq!(sup["solver_option"], "auto");
    assert_eq!(newton["solver_option"], "per-angle");
    let (gs, gn) = (&sup["geometries"][0], &newton["geometries"][0]);
    assert_eq!(gs["solver"], "superposition");
    assert_eq!(gn["solver"], "newton");
    let basis = gs["basis_solves"].as_array().unwrap();
    assert_eq!(basis.len(), 3);
    assert_eq!(
        basis[0]["applied_B_T_mesh_frame"],
        serde_json::json!([0.0, 0.0, 0.0])
    );
    assert!(
        basis
            .iter()
            .all(|b| b["final_residual"].as_f64().unwrap() <= 1e-10)
    );
    assert!(gn["basis_solves"].as_array().unwrap().is_empty());
    for g in [gs, gn] {
        let res = g["final_residuals"].as_array().unwrap();
        assert_eq!(res.len(), 2, "one row per field");
        assert!(g["max_final_residual"].as_f64().unwrap() <= 1e-10);
    }
    assert!(sup_cols["newton_iterations"].iter().all(|&n| n == 0.0));
    assert!(newton_cols["newton_iterations"].iter().all(|&n| n >= 1.0));
    let scale = newton_cols["tau_total_Nm"]
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max);
    for c in [
        "tau_magnet_Nm",
        "tau_cover_Nm",
        "tau_total_Nm",
        "tau_total_mxb_Nm",
    ] {
        for (a, b) in sup_cols[c].iter().zip(&newton_cols[c]) {
            assert!((a - b).abs() < 1e-9 * scale, "{c}: {a} vs {b}");
        }
    }
    // Forcing each linear solver: the same torques to the solver tolerance, and the JSON
    // names the one that ran.
    let (direct, direct_cols) = run(&["--linear-solver", "direct"], "c.csv");
    let (mg, mg_cols) = run(&["--linear-solver", "multigrid"], "d.csv");
    for (summary, name) in [(&direct, "direct"), (&mg, "multigrid-pcg")] {
        let basis = summary["geometries"][0]["basis_solves"].as_array().unwrap();
        assert!(
            basis.iter().all(|b| b["linear_solver"] == name),
            "{summary}"
        );
    }
    let mg_basis = &mg["geometries"][0]["basis_solves"][1];
    assert!(
        mg_basis["pcg_iterations"].as_u64().unwrap() > 0,
        "{mg_basis}"
    );
    for (a, b) in direct_cols["tau_total_Nm"]
        .iter()
        .zip(&mg_cols["tau_total_Nm"])
    {
        assert!((a - b).abs() < 1e-8 * scale, "direct {a} vs multigrid {b}");
    }
}
