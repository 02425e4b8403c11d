//! End-to-end tests of `fluxmap dipole-fit`: JSON values from synthetic sweeps, the motor
//! model file, and clean failures that write nothing.

use fluxmap::io::files::motor_model::{FitMethod, load_motor_model};
use fluxmap::magnet::TorqueModel;

use crate::cli_common;
use cli_common::{fluxmap, fluxmap_json, only_files as files, stderr};

const TRUTH: TorqueModel = TorqueModel {
    m1_am2: 1.7642,
    offset_deg: -2.0,
    flip_width: 0.1,
};

/// A bench CSV `theta_deg,torque_Nm[,B_T]` from [`TRUTH`]: `n` angles from 0° in steps
/// of 360°/n, at each (B, m2).
fn bench_csv(fields: &[(f64, f64)], n: usize, with_b: bool) -> String {
    let mut t = String::from(if with_b {
        "theta_deg,torque_Nm,B_T\n"
    } else {
        "theta_deg,torque_Nm\n"
    });
    for &(b, m2) in fields {
        for i in 0..n {
            let th = 360.0 * i as f64 / n as f64;
            let tau = TRUTH.torque(th, b, m2);
            t += &if with_b {
                format!("{th:?},{tau:?},{b:?}\n")
            } else {
                format!("{th:?},{tau:?}\n")
            };
        }
    }
    t
}

fn close(v: &serde_json::Value, want: f64, tol: f64) -> bool {
    v.as_f64().is_some_and(|x| (x - want).abs() < tol)
}

#[test]
fn synthetic_sweep_gives_the_model_parameters_and_a_loadable_model() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("sweep.csv"),
        bench_csv(&[(0.1, 1.1), (0.2, 1.8), (0.3, 2.1031)], 72, true),
    )
    .unwrap();
    let j = fluxmap_json(
        &[
            "dipole-fit",
            "sweep.csv",
            "--model-out",
            "motor.toml",
            "--json",
        ],
        dir.path(),
    );
    let lsq = &j["lsq"];
    assert!(close(&lsq["m1"], 1.7642, 1e-8), "{lsq}");
    assert!(close(&lsq["m2"], 2.1031, 1e-8), "{lsq}");
    assert!(close(&lsq["offset_deg"], -2.0, 1e-8), "{lsq}");
    assert!(close(&lsq["flip_width"], 0.1, 1e-8), "{lsq}");
    assert!(lsq["residual_rms"].as_f64().unwrap() < 1e-12);
    assert!(lsq["uncertainties"]["m1"].as_f64().unwrap() < 1e-10);
    assert_eq!(lsq["field_T"], 0.3);
    assert_eq!(lsq["per_field"].as_array().unwrap().len(), 3);
    assert!(close(&lsq["per_field"][1]["m2"], 1.8, 1e-8));
    let eq = TRUTH.stable_equilibria_deg(0.3, 2.1031)[0];
    assert!(close(&lsq["equilibrium_deg"], eq, 1e-8), "{lsq}");
    assert!(lsq["m2_law"]["m2_sat"].is_number());
    // The thesis procedure: m1 = −τ(0)/B = m1 cos δ exactly; it ignores the offset.
    let th = &j["thesis"];
    assert!(
        close(&th["m1"], 1.7642 * 2f64.to_radians().cos(), 1e-12),
        "{th}"
    );
    assert_eq!(th["offset_deg"], 0.0);
    assert!(th["m2"].is_number() && th["residual_rms"].is_number());
    assert_eq!(th["per_field"].as_array().unwrap().len(), 3);

    let m = load_motor_model(&dir.path().join("motor.toml")).unwrap();
    assert_eq!(m.method, FitMethod::LeastSquares);
    assert_eq!(m.m1_am2, lsq["m1"].as_f64().unwrap());
    assert_eq!(m.m2_am2, lsq["m2"].as_f64().unwrap());
    assert_eq!(m.field_t, 0.3);
    assert_eq!(m.m2_vs_field.len(), 3);
    assert!(m.m2_law.is_some());
    assert_eq!(m.source.as_deref(), Some("sweep.csv"));

    // The plot: one panel per field with the samples and both fitted curves.
    let o = fluxmap(
        &["dipole-fit", "sweep.csv", "--plot", "fit.svg"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.path().join("fit.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("well-formed SVG");
    let class = |n: &roxmltree::Node, c: &str| n.attribute("class") == Some(c);
    let titles: Vec<&str> = doc
        .descendants()
        .filter(|n| class(n, "panel-title"))
        .filter_map(|n| n.text())
        .collect();
    assert_eq!(
        titles,
        [
            "B = 0.1 T: τ_total",
            "B = 0.2 T: τ_total",
            "B = 0.3 T: τ_total"
        ]
    );
    let series: Vec<(&str, usize)> = doc
        .descendants()
        .filter(|n| class(n, "series"))
        .map(|g| {
            let markers = g.children().filter(|c| c.has_tag_name("circle")).count();
            (g.attribute("data-name").unwrap(), markers)
        })
        .collect();
    assert_eq!(series.len(), 9, "{series:?}");
    for field in series.chunks(3) {
        assert_eq!(field[0], ("τ_total samples", 72));
        assert!(field[1].0.starts_with("thesis: m1 = ") && field[1].1 == 0);
        assert!(field[2].0.starts_with("least squares: m1 = 1.7642, m2 = "));
    }
    assert!(series[8].0.ends_with("m2 = 2.1031 A·m²"), "{series:?}");
}

#[test]
fn field_option_and_thesis_only_model() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("bench.csv"),
        bench_csv(&[(0.3, 2.1031)], 36, false),
    )
    .unwrap();
    let o = fluxmap(
        &[
            "dipole-fit",
            "bench.csv",
            "--field",
            "0.3",
            "--method",
            "thesis",
            "--model-out",
            "m.toml",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("thesis procedure") && !text.contains("least squares"),
        "{text}"
    );
    let m = load_motor_model(&dir.path().join("m.toml")).unwrap();
    assert_eq!(m.method, FitMethod::Thesis);
    assert_eq!((m.flip_width, m.offset_deg), (0.0, 0.0));
    assert!((m.m1_am2 - 1.7642 * 2f64.to_radians().cos()).abs() < 1e-12);
    // --method lsq --no-offset: the offset is held at 0 and reported without an error.
    let j = fluxmap_json(
        &[
            "dipole-fit",
            "bench.csv",
            "--field",
            "0.3",
            "--method",
            "lsq",
            "--no-offset",
            "--json",
        ],
        dir.path(),
    );
    assert!(j.get("thesis").is_none());
    assert_eq!(j["lsq"]["offset_deg"], 0.0);
    assert!(j["lsq"]["uncertainties"]["offset_deg"].is_null());
    assert!(j["lsq"]["residual_rms"].as_f64().unwrap() > 1e-4);
}

#[test]
fn bad_sweeps_fail_with_a_clear_message_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, String, &[&str], &[&str]); 4] = [
        (
            "seven.csv",
            bench_csv(&[(0.3, 2.1)], 7, true),
            &[],
            &["7 distinct angles", "at least 8"],
        ),
        (
            "no-field.csv",
            bench_csv(&[(0.3, 2.1)], 36, false),
            &[],
            &["missing field value", "--field"],
        ),
        (
            "empty-b.csv",
            bench_csv(&[(0.3, 2.1)], 36, true).replacen(",0.3\n", ",\n", 1),
            &[],
            &["empty-b.csv:2", "missing value in column `B_T`"],
        ),
        (
            "nan.csv",
            bench_csv(&[(0.3, 2.1)], 36, true).replacen("\n10.0,", "\n10.0,nan,0.3\n#", 1),
            &["--method", "lsq"],
            &["nan.csv:3", "torque", "NaN"],
        ),
    ];
    for (name, text, extra, want) in &cases {
        std::fs::write(dir.path().join(name), text).unwrap();
        let mut args = vec!["dipole-fit", name, "--model-out", "motor.toml", "--json"];
        args.extend_from_slice(extra);
        let o = fluxmap(&args, dir.path());
        assert!(!o.status.success(), "{name} should fail");
        let e = stderr(&o);
        for w in *want {
            assert!(e.contains(w), "{name}: {e:?} lacks {w:?}");
        }
        assert!(o.stdout.is_empty(), "{name}: printed {:?}", o.stdout);
        assert!(!dir.path().join("motor.toml").exists(), "{name}");
    }
    let mut want: Vec<String> = cases.iter().map(|c| c.0.to_string()).collect();
    want.sort();
    assert_eq!(files(dir.path()), want, "no output or temporary file left");

    // The model file may not replace the sweep.
    let o = fluxmap(
        &[
            "dipole-fit",
            "no-field.csv",
            "--field",
            "0.3",
            "--model-out",
            "no-field.csv",
        ],
        dir.path(),
    );
    assert!(
        !o.status.success() && stderr(&o).contains("would overwrite"),
        "{}",
        stderr(&o)
    );
    // A plot that cannot be written: an error naming it, and no model file either.
    for (plot, needle) in [
        (
            "no/such/dir/fit.svg",
            "--plot no/such/dir/fit.svg: directory no/such/dir does not exist",
        ),
        (
            "no-field.csv",
            "--plot no-field.csv would overwrite an input of the run, sweep = no-field.csv",
        ),
        (
            "motor.toml",
            "--plot motor.toml and --model-out motor.toml are the same file",
        ),
    ] {
        let o = fluxmap(
            &[
                "dipole-fit",
                "no-field.csv",
                "--field",
                "0.3",
                "--model-out",
                "motor.toml",
                "--plot",
                plot,
            ],
            dir.path(),
        );
        assert!(!o.status.success(), "--plot {plot} succeeded");
        assert!(stderr(&o).contains(needle), "{}", stderr(&o));
        assert_eq!(files(dir.path()), want, "--plot {plot}: wrote files");
    }
}

#[test]
fn geometry_flags_are_checked_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.csv"), bench_csv(&[(0.3, 2.1)], 36, true)).unwrap();
    for (flag, value) in [
        ("--r-m", "-5"),
        ("--l-m", "0"),
        ("--r-m", "nan"),
        ("--l-m", "2e6"),
    ] {
        let mut args = vec!["dipole-fit", "s.csv", "--r-m", "5", "--l-m", "10"];
        let at = args.iter().position(|a| *a == flag).unwrap();
        args[at + 1] = value;
        let o = fluxmap(&args, dir.path());
        assert_eq!(o.status.code(), Some(2), "{flag} {value}");
        let e = stderr(&o);
        assert!(e.contains(flag) && e.contains("[1e-6, 1e6] mm"), "{e}");
    }
}

/// A sweep the least-squares model cannot fit: τ = B · 0.5 N·m/T · sin 2θ, the torque of
/// a cover with a linear (unsaturated) response and no rotor moment, is the w → ∞ limit of
/// the model's flip, so the search slides w outwards until its iteration limit. That used
/// to be reported as a fit (`"converged": false` in the JSON, the model file written);
/// now the run fails naming the search and writes nothing.
#[test]
fn a_sweep_the_search_cannot_fit_is_an_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("theta_deg,torque_Nm,B_T\n");
    for b in [0.1, 0.2, 0.3] {
        for i in 0..36 {
            let th = 10.0 * i as f64;
            let tau = b * 0.5 * (2.0 * th.to_radians()).sin();
            text += &format!("{th:?},{tau:?},{b:?}\n");
        }
    }
    std::fs::write(dir.path().join("linear.csv"), &text).unwrap();
    for method in [&[][..], &["--method", "lsq"][..]] {
        let mut args = vec![
            "dipole-fit",
            "linear.csv",
            "--model-out",
            "motor.toml",
            "--plot",
            "fit.svg",
            "--json",
        ];
        args.extend_from_slice(method);
        let o = fluxmap(&args, dir.path());
        assert!(!o.status.success(), "{method:?}: the fit succeeded");
        let e = stderr(&o);
        for w in [
            "least-squares fit of the total torque of linear.csv",
            "did not converge (the iteration limit was reached) after 500 iterations",
            "final cost",
            "gradient norm",
            "last accepted step norm",
        ] {
            assert!(e.contains(w), "{method:?}: {e:?} lacks {w:?}");
        }
        assert!(o.stdout.is_empty(), "{method:?}: printed {:?}", o.stdout);
        assert_eq!(files(dir.path()), ["linear.csv"], "{method:?}: wrote files");
    }
    // The thesis procedure has no search: the same sweep gives its numbers.
    let o = fluxmap(
        &["dipole-fit", "linear.csv", "--method", "thesis", "--json"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
}
