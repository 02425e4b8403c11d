//! End-to-end tests of the resource guards and degenerate-model errors (issue 11 items 4, 5
//! and 7): each case must exit promptly with status 1 (not a panic's 101, not a kill), name
//! the estimate and the key or flag in its message, and leave no file behind. Every run is
//! spawned and killed after a generous limit, so a regression to a hang fails instead of
//! stalling the suite. Memory limits are given with --max-memory where the outcome would
//! otherwise depend on the machine's physical memory.

use crate::cli_common;
use cli_common::{fcc_map, only_files, repo};

use std::path::Path;

/// Runs `fluxmap args` in `dir`, failing on a hang ([`cli_common::HANG_GUARD`]); returns
/// (exit code, stderr).
fn run_bounded(args: &[&str], dir: &Path) -> (Option<i32>, String) {
    let o = cli_common::fluxmap_within(args, dir, cli_common::HANG_GUARD);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Asserts a prompt clean refusal naming every one of `needles`, with no new file in `dir`.
fn refused(args: &[&str], dir: &Path, needles: &[&str]) {
    let before = only_files(dir);
    let (code, err) = run_bounded(args, dir);
    assert_eq!(code, Some(1), "exit status of {args:?}; stderr:\n{err}");
    assert!(err.starts_with("error: "), "{err}");
    for n in needles {
        assert!(
            err.contains(n),
            "{n:?} not in the message of {args:?}:\n{err}"
        );
    }
    assert_eq!(only_files(dir), before, "no output may be left by {args:?}");
}

/// The station-hold scenario without its disturbance, its vehicle by absolute path, with
/// `from` replaced by `to`, as `dir/name`.
fn scenario(dir: &Path, name: &str, from: &str, to: &str) {
    let text = std::fs::read_to_string(repo("scenarios/station-hold.toml")).unwrap();
    let text = text[..text.find("[disturbance]").unwrap()]
        .replace("../vehicles/balloon1.toml", &repo("vehicles/balloon1.toml"));
    assert!(text.contains(from), "{from} not in the scenario");
    std::fs::write(dir.join(name), text.replace(from, to)).unwrap();
}

#[test]
fn simulate_refuses_sample_counts_that_cannot_be_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Out of the keys' ranges: refused at the key by the loader.
    scenario(d, "long.toml", "duration_s = 120", "duration_s = 1e308");
    scenario(d, "fine.toml", "dt_s = 0.1", "dt_s = 1e-9");
    scenario(d, "big.toml", "duration_s = 120", "duration_s = 1e9");
    for (s, key) in [
        ("long.toml", "duration_s"),
        ("fine.toml", "dt_s"),
        ("big.toml", "duration_s"),
    ] {
        refused(&["simulate", s, "--out", "run.csv"], d, &[s, key]);
    }
    // Each in range, together 1e13 control periods: past the step bound.
    let text = std::fs::read_to_string(repo("scenarios/station-hold.toml")).unwrap();
    assert!(text.contains("duration_s = 120") && text.contains("dt_s = 0.1"));
    scenario(d, "many.toml", "duration_s = 120", "duration_s = 1e7");
    let many = std::fs::read_to_string(d.join("many.toml")).unwrap();
    std::fs::write(
        d.join("many.toml"),
        many.replace("dt_s = 0.1", "dt_s = 1e-6"),
    )
    .unwrap();
    refused(
        &["simulate", "many.toml", "--out", "run.csv"],
        d,
        &["duration_s", "dt_s"],
    );
}

#[test]
fn simulate_refuses_a_log_over_the_memory_limit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 1e7 s at 0.1 s: 1e8 samples of ≈ 280 B, far over 1 GiB, under the step bound.
    scenario(d, "long.toml", "duration_s = 120", "duration_s = 1e7");
    refused(
        &[
            "simulate",
            "long.toml",
            "--out",
            "run.h5",
            "--max-memory",
            "1G",
        ],
        d,
        &["time series", "GiB", "1.0 GiB", "duration_s"],
    );
}

#[test]
fn simulate_refuses_a_monte_carlo_study_over_the_memory_limit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    scenario(d, "hold.toml", "duration_s = 120", "duration_s = 120");
    refused(
        &[
            "simulate",
            "hold.toml",
            "--monte-carlo",
            "1000000000000",
            "--out",
            "bands.csv",
        ],
        d,
        &["Monte-Carlo", "--monte-carlo", "PiB"],
    );
}

/// A planar magnet in an open air disc, sizes in metres; `size` is the magnet's mesh size.
fn fem2d_model(dir: &Path, size: &str) {
    let text = format!(
        r#"[problem]
kind = "planar"
depth = 0.03

[open_boundary]
center = [0.0, 0.0]
radius = 0.1
mesh_size = 0.005

[[material]]
name = "N42"
mu_r = 1.05
coercivity = 994529.0
magnetization_angle_deg = 90.0

[[circle]]
center = [0.0, 0.0]
radius = 0.008

[[region]]
name = "magnet"
label = [0.0, 0.0]
material = "N42"
mesh_size = {size}

[[region]]
name = "gap"
label = [0.05, 0.0]
material = "air"
mesh_size = 0.002
"#
    );
    std::fs::write(dir.join("model.toml"), text).unwrap();
}

#[test]
fn fem2d_refuses_mesh_sizes_before_meshing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 1e-9 m aborted in the curve discretization: now below the model's size rule, refused
    // at the key. 3e-5 m (1e-5 m meshed for minutes) is allowed by the rule but needs
    // ≈ 2.7e5 nodes: refused by the node estimate before meshing.
    fem2d_model(d, "1e-9");
    refused(
        &["fem2d", "model.toml", "--out", "r.h5"],
        d,
        &["model.toml:", "region[0].mesh_size", "extent"],
    );
    fem2d_model(d, "3e-5");
    refused(
        &[
            "fem2d",
            "model.toml",
            "--out",
            "r.h5",
            "--max-memory",
            "256M",
        ],
        d,
        &[
            "region 'magnet'",
            "mesh_size = 3e-5 m",
            "nodes",
            "--max-memory",
        ],
    );
    // A billion circle samples located one by one ran for hours: more than 10⁷ are a
    // usage error of the flag; 10⁷ do not fit 1 GiB.
    fem2d_model(d, "0.002");
    refused(
        &[
            "fem2d",
            "model.toml",
            "--out",
            "r.h5",
            "--sample-circle",
            "0.01,10000000",
            "--max-memory",
            "1G",
        ],
        d,
        &["10000000 sample points", "GiB", "--sample-circle"],
    );
}

#[test]
fn torque_sweep_refuses_angle_counts_and_mesh_sizes_over_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let motor = repo("meshes/motor-cst.toml");
    refused(
        &[
            "torque-sweep",
            &motor,
            "--angles",
            "0:90:1000000000",
            "--out",
            "s.h5",
            "--max-memory",
            "8G",
        ],
        d,
        &["--angles", "at most 100000 angles"],
    );
    // 0.05 mm aborted allocating 32 GB of tetrahedra; 1e-6 mm in the meridian mesher.
    for size in ["0.05", "1e-6"] {
        refused(
            &[
                "torque-sweep",
                &motor,
                "--mesh-size",
                size,
                "--out",
                "s.h5",
                "--max-memory",
                "8G",
            ],
            d,
            &["--mesh-size"],
        );
    }
}

#[test]
fn probe_refuses_a_line_over_the_memory_limit() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    refused(
        &[
            "probe",
            &repo("fields/fcc-hh.toml"),
            "--line",
            "0,0,-1:0,0,1:2000000",
            "--out",
            "p.csv",
            "--max-memory",
            "32M",
        ],
        d,
        &["2000000 probe points", "MiB", "--line"],
    );
}

#[test]
fn max_memory_values_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["0", "1K", "4X", "-1G", "nan", "17E"] {
        let flag = format!("--max-memory={bad}");
        let (code, err) = run_bounded(&["blimp", "analyze", "x.toml", &flag], dir.path());
        assert_eq!(code, Some(2), "{bad}: {err}");
        assert!(
            err.contains("--max-memory") && err.contains("1M and 16E"),
            "{err}"
        );
    }
    assert!(only_files(dir.path()).is_empty());
}

#[test]
fn degenerate_vehicles_are_errors_not_panics_or_hangs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = std::fs::read_to_string(repo("vehicles/balloon1.toml")).unwrap();
    std::fs::write(
        d.join("none.toml"),
        &text[..text.find("[[thruster]]").unwrap()],
    )
    .unwrap();
    refused(&["blimp", "analyze", "none.toml"], d, &["no thrusters"]);
    // Out of range: refused at the key (the analysis itself refuses non-finite trims,
    // tested in the library).
    for (from, to, key) in [
        ("buoyancy_N = 0.3532", "buoyancy_N = 1e308", "buoyancy_N"),
        (
            "gravity_m_s2 = 9.81",
            "gravity_m_s2 = 1e308",
            "gravity_m_s2",
        ),
        (
            "air_density_kg_m3 = 1.2",
            "air_density_kg_m3 = 1e308",
            "air_density_kg_m3",
        ),
    ] {
        assert!(text.contains(from));
        std::fs::write(d.join("v.toml"), text.replace(from, to)).unwrap();
        refused(
            &["blimp", "analyze", "v.toml"],
            d,
            &["v.toml:", key, "1e308"],
        );
    }
}

#[test]
fn overflowing_moments_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A sweep whose torques are all 1e308 (panicked in the thesis peak search), and a
    // sane one at a field of 1e-308 T (moments of 1e305 A·m² written as inf).
    let mut huge = String::from("theta_deg,torque_Nm\n");
    let mut sane = huge.clone();
    for k in 0..12 {
        let theta = 30.0 * k as f64;
        huge.push_str(&format!("{theta},1e308\n"));
        sane.push_str(&format!("{theta},{}\n", -3e-3 * theta.to_radians().cos()));
    }
    std::fs::write(d.join("huge.csv"), huge).unwrap();
    std::fs::write(d.join("sane.csv"), sane).unwrap();
    refused(
        &[
            "dipole-fit",
            "huge.csv",
            "--field",
            "0.3",
            "--model-out",
            "m.toml",
        ],
        d,
        &["huge.csv:2", "torque_Nm", "beyond"],
    );
    refused(
        &[
            "dipole-fit",
            "sane.csv",
            "--field",
            "1e-308",
            "--model-out",
            "m.toml",
        ],
        d,
        &["--field", "overflows"],
    );
    fcc_map(d, "-2:2:3", "-12:0:4", "-44:-34:5");
    // Components beyond ±1e12 A·m² are a usage error of the flag (exit 2).
    let o = cli_common::fluxmap_within(
        &[
            "disturbance",
            "--map",
            "map.h5",
            "--moment",
            "1e308,0,1e308",
            "--out",
            "dist.h5",
        ],
        d,
        cli_common::HANG_GUARD,
    );
    let e = cli_common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--moment") && e.contains("1e308"), "{e}");
    assert!(!d.join("dist.h5").exists());
    // --moment-max beyond 1e12 A·m² is a usage error of the flag (exit 2).
    let o = cli_common::fluxmap_within(
        &[
            "feasibility",
            "--map",
            "map.h5",
            "--vehicle",
            &repo("vehicles/balloon1.toml"),
            "--moment-max",
            "1e308",
            "--out",
            "feas.h5",
        ],
        d,
        cli_common::HANG_GUARD,
    );
    let e = cli_common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--moment-max") && e.contains("1e308"), "{e}");
    assert!(!d.join("feas.h5").exists());
}
