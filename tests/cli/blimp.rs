//! End-to-end tests of `fluxmap blimp analyze`: JSON content for the shipped balloon 1, the
//! text report, and clean failures (error naming key and line, non-zero exit, no stdout).

use crate::cli_common;
use cli_common::{fluxmap, fluxmap_json, only_files, repo, stderr};

fn json_of(args: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    fluxmap_json(args, dir.path())
}

#[test]
fn analyze_json_has_matrices_modes_ranks_and_transfer_functions() {
    let v = json_of(&[
        "blimp",
        "analyze",
        &repo("vehicles/balloon1.toml"),
        "--json",
    ]);
    let m = v["mass_matrix"].as_array().unwrap();
    assert_eq!(m.len(), 6);
    let mz = m[2][2].as_f64().unwrap();
    let long = &v["longitudinal"];
    assert_eq!(long["states"], serde_json::json!(["u", "w", "q", "theta"]));
    assert_eq!(long["a"].as_array().unwrap().len(), 4);
    assert_eq!(long["controllability_rank"], 4);
    assert_eq!(v["lateral"]["controllability_rank"], 1);
    let mut names: Vec<&str> = long["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["heave", "pitch pendulum", "pitch pendulum", "surge"]
    );
    let heave = v["transfer_functions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["name"] == "heave")
        .unwrap();
    let num = heave["numerator"][0].as_f64().unwrap();
    assert!(
        (num * mz - 1.0).abs() < 1e-9,
        "heave gain {num} vs 1/m_z' {}",
        1.0 / mz
    );
    assert!((heave["dc_gain"].as_f64().unwrap() - 100.0).abs() < 1e-6);
    let trim = v["trim_n"].as_array().unwrap();
    assert_eq!(trim[2][0], "vertical");
    assert!((trim[2][1].as_f64().unwrap() + v["excess_weight_n"].as_f64().unwrap()).abs() < 1e-12);
}

#[test]
fn analyze_text_report_names_modes_and_warns_about_saturated_trim() {
    let dir = tempfile::tempdir().unwrap();
    let o = fluxmap(
        &["blimp", "analyze", &repo("vehicles/balloon1.toml")],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "surge",
        "heave",
        "pitch pendulum",
        "sway",
        "yaw",
        "roll pendulum",
        "rank 4 of 4",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    let o = fluxmap(
        &["blimp", "analyze", &repo("vehicles/balloon2.toml")],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("warning: the hover trim needs more than T_max from: vertical"),
        "{text}"
    );
    assert!(only_files(dir.path()).is_empty(), "analyze writes no files");
}

#[test]
fn bad_vehicle_files_fail_cleanly_naming_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(repo("vehicles/balloon1.toml")).unwrap();
    let line = |needle: &str| 1 + good.lines().position(|l| l.starts_with(needle)).unwrap();
    let cases = [
        (
            good.replacen("mass_kg = 0.058", "mass_kg = -1.0", 1),
            format!(
                "bad.toml:{}: `vehicle.mass_kg`: must be > 0",
                line("mass_kg")
            ),
        ),
        (
            good.replacen(
                "gravity_m_s2 = 9.81",
                "gravity_m_s2 = 9.81\ncolour = \"red\"",
                1,
            ),
            format!(
                "bad.toml:{}: unknown field `colour`",
                line("gravity_m_s2") + 1
            ),
        ),
        (
            good.replacen("semi_major_m = 0.4064", "semi_major_m = 0.1", 1),
            format!("bad.toml:{}: `hull.semi_minor_m`", line("semi_minor_m")),
        ),
    ];
    for (text, want) in cases {
        std::fs::write(dir.path().join("bad.toml"), text).unwrap();
        let o = fluxmap(&["blimp", "analyze", "bad.toml", "--json"], dir.path());
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains(&want), "{} (want {want})", stderr(&o));
        assert!(o.stdout.is_empty(), "no partial output");
    }
    let o = fluxmap(&["blimp", "analyze", "missing.toml"], dir.path());
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cannot read missing.toml"),
        "{}",
        stderr(&o)
    );
    assert_eq!(only_files(dir.path()), ["bad.toml"]);
}
