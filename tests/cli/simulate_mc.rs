//! End-to-end tests of `fluxmap simulate --monte-carlo N` and of the scenario's `attitude`
//! key: a short route near the cavern end in a coarse FCC-hh map (as tests/cli/simulate.rs),
//! bands reproducible across thread counts, HDF5 = CSV, clean failures with no output.

use crate::cli_common;
use cli_common::{fcc_map, fluxmap, fluxmap_json, only_files, read_csv, repo, stderr};

use std::path::Path;
use std::process::{Command, Output};

/// Rise 4 m at z = −40 m, fly 10 m along +z, descend (FCC), 80 s.
const ROUTE: &str = "via_fcc_m = [[0, -10, -40], [0, -6, -40], [0, -6, -30], [0, -10, -30]]\n\
                     durations_s = [20, 40, 20]\nblends_s = [5, 10, 10, 5]\ndt_s = 0.1";

/// The scenario text: `top` before the tables, `extra` tables after them.
fn scenario(dir: &Path, top: &str, moment: &str, extra: &str) {
    let vehicle = repo("vehicles/balloon1.toml");
    let text = format!(
        "vehicle = {vehicle:?}\n{top}\n[route]\n{ROUTE}\n\n[controller]\nkind = \"pid\"\n\n\
         [disturbance]\nbody_moment_am2 = {moment}\nmap = \"map.h5\"\n{extra}\n"
    );
    std::fs::write(dir.join("s.toml"), text).unwrap();
}

fn setup(top: &str, moment: &str, extra: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    fcc_map(dir.path(), "-2:2:5", "-12:0:13", "-42:-28:15");
    scenario(dir.path(), top, moment, extra);
    dir
}

fn with_threads(threads: &str, args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluxmap"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(dir)
        .output()
        .expect("run fluxmap")
}

const MC: &str = "\n[monte_carlo]\nseed = 11\nmoment = \"sphere\"\nmoment_magnitude_am2 = 1e-3\n";

/// 24 drawn runs: the bands CSV has t_s and three bands × (p5, p50, p95), ordered per
/// instant; one and two threads give the same bytes; the HDF5 bands equal the CSV's; the
/// JSON counts every case; the band plot parses as SVG.
#[test]
fn bands_are_ordered_reproducible_and_equal_in_csv_and_hdf5() {
    let dir = setup("", "[1e-3, 0, 0]", MC);
    let d = dir.path();
    let run = |threads, out: &str, plot: bool| {
        let mut args = vec![
            "simulate",
            "s.toml",
            "--monte-carlo",
            "24",
            "--out",
            out,
            "--json",
        ];
        if plot {
            args.extend(["--plot", "plots"]);
        }
        let o = with_threads(threads, &args, d);
        assert!(o.status.success(), "{}", stderr(&o));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    let j1 = run("1", "one.csv", false);
    let j2 = run("2", "two.csv", true);
    assert_eq!(
        std::fs::read(d.join("one.csv")).unwrap(),
        std::fs::read(d.join("two.csv")).unwrap()
    );
    assert_eq!(j1["summary_distributions"], j2["summary_distributions"]);
    assert_eq!(j2["threads"], 2);
    let ok = j2["succeeded"].as_u64().unwrap();
    assert_eq!(ok + j2["failed"].as_u64().unwrap(), 24);
    assert!(ok >= 20, "{j2}");

    let (header, rows) = read_csv(&d.join("two.csv"));
    let bands = ["position_error_m", "max_command_n", "disturbance_torque_nm"];
    let mut want = vec!["t_s".to_string()];
    for b in bands {
        for p in ["5", "50", "95"] {
            want.push(format!("{b}_p{p}"));
        }
    }
    assert_eq!(header, want);
    assert_eq!(rows.len(), 801, "80 s at 10 Hz, both ends");
    for r in &rows {
        for b in 0..3 {
            let (p5, p50, p95) = (r[1 + 3 * b], r[2 + 3 * b], r[3 + 3 * b]);
            assert!(p5 <= p50 && p50 <= p95, "{r:?}");
        }
    }
    // Starting on the route at rest: no error at t = 0; the moment is felt (|τ| ≤ |m||B|).
    assert_eq!(rows[0][1..4], [0.0, 0.0, 0.0]);
    let peak_torque = rows.iter().map(|r| r[9]).fold(0.0, f64::max);
    assert!(
        peak_torque > 0.0 && peak_torque < 1e-3 * 0.5,
        "{peak_torque}"
    );
    // Tracking stays within a metre on this short route.
    let worst = rows.iter().map(|r| r[3]).fold(0.0, f64::max);
    assert!(worst > 1e-4 && worst < 1.0, "{worst}");

    let svg = std::fs::read_to_string(d.join("plots/monte_carlo_bands.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert!(doc.descendants().any(|n| n.text() == Some("p95")));

    let j3 = run("2", "bands.h5", false);
    assert_eq!(j3["summary_distributions"], j2["summary_distributions"]);
    let f = hdf5_pure::File::open(d.join("bands.h5")).unwrap();
    let t = f.dataset("/t").unwrap().read_f64().unwrap();
    assert_eq!(t, rows.iter().map(|r| r[0]).collect::<Vec<_>>());
    for (b, name) in bands.iter().enumerate() {
        let ds = f.dataset(&format!("/bands/{name}")).unwrap();
        assert_eq!(ds.shape().unwrap(), vec![3, 801]);
        let v = ds.read_f64().unwrap();
        for p in 0..3 {
            for (k, r) in rows.iter().enumerate() {
                assert_eq!(v[p * 801 + k], r[1 + 3 * b + p], "{name} p{p} k{k}");
            }
        }
    }
}

/// A different seed draws different vehicles; the same seed repeats exactly.
#[test]
fn the_seed_selects_the_draws() {
    let dir = setup("", "[1e-3, 0, 0]", MC);
    let d = dir.path();
    let run = |out: &str| {
        let o = fluxmap(
            &["simulate", "s.toml", "--monte-carlo", "6", "--out", out],
            d,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(d.join(out)).unwrap()
    };
    let a = run("a.csv");
    assert_eq!(a, run("b.csv"));
    scenario(d, "", "[1e-3, 0, 0]", &MC.replace("seed = 11", "seed = 12"));
    assert_ne!(a, run("c.csv"));
}

/// Bad Monte-Carlo input fails before any run, names the problem, and writes nothing.
#[test]
fn bad_monte_carlo_settings_are_refused_without_output() {
    let cases: [(&str, &str, &[&str], &[&str]); 6] = [
        ("", MC, &["--monte-carlo", "0"], &["--monte-carlo", ">= 1"]),
        (
            "",
            "\n[monte_carlo]\nmass_rel_sigma = 0.01\nbogus = 1\n",
            &["--monte-carlo", "4"],
            &["bogus", "s.toml:18:"],
        ),
        (
            "",
            "\n[monte_carlo]\npercentiles = [5, 101]\n",
            &["--monte-carlo", "4"],
            &["monte_carlo.percentiles[1]", "[0, 100]"],
        ),
        (
            "",
            "\n[monte_carlo]\nmoment = \"cone\"\n",
            &["--monte-carlo", "4"],
            &["moment_cone_deg"],
        ),
        (
            "",
            "\n[monte_carlo]\nmass_rel_sigma = 0.3\n",
            &["--monte-carlo", "4"],
            &["monte_carlo.mass_rel_sigma", "[0, 0.25)"],
        ),
        (
            "attitude = \"polar\"",
            "",
            &[],
            &["attitude", "unknown attitude \"polar\""],
        ),
    ];
    for (top, extra, args, needles) in cases {
        let dir = setup(top, "[1e-3, 0, 0]", extra);
        let d = dir.path();
        let before = only_files(d);
        let mut all = vec!["simulate", "s.toml", "--out", "bands.csv", "--json"];
        all.extend_from_slice(args);
        let o = fluxmap(&all, d);
        let err = stderr(&o);
        assert!(!o.status.success(), "{top} {extra}: {err}");
        assert!(o.stdout.is_empty());
        for n in needles {
            assert!(err.contains(n), "{n:?} not in {err}");
        }
        assert_eq!(only_files(d), before, "{err}");
    }
    // --csv belongs to single runs.
    let dir = setup("", "[1e-3, 0, 0]", MC);
    let d = dir.path();
    let before = only_files(d);
    let o = fluxmap(
        &[
            "simulate",
            "s.toml",
            "--monte-carlo",
            "2",
            "--out",
            "b.csv",
            "--csv",
            "c.csv",
        ],
        d,
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--csv"), "{}", stderr(&o));
    assert_eq!(only_files(d), before);
}

/// `attitude = "quaternion"` flies the same ODE in other coordinates: on a benign run the
/// time series agree with the Euler run to the integrator's accuracy.
#[test]
fn quaternion_attitude_matches_euler_on_a_benign_run() {
    let dir = setup("", "[1e-3, 0, 1e-3]", "");
    let d = dir.path();
    let o = fluxmap(&["simulate", "s.toml", "--out", "euler.csv"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    scenario(d, "attitude = \"quaternion\"", "[1e-3, 0, 1e-3]", "");
    let o = fluxmap(&["simulate", "s.toml", "--out", "quat.csv"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h1, e) = read_csv(&d.join("euler.csv"));
    let (h2, q) = read_csv(&d.join("quat.csv"));
    assert_eq!(h1, h2);
    assert_eq!(e.len(), q.len());
    let mut worst = 0.0f64;
    for (a, b) in e.iter().zip(&q) {
        for c in 1..7 {
            worst = worst.max((a[c] - b[c]).abs());
        }
    }
    println!("max |η_euler − η_quat| = {worst:e}");
    assert!(worst < 1e-6, "{worst}");
    assert!(
        e.iter().zip(&q).any(|(a, b)| a[1..7] != b[1..7]),
        "two integrations"
    );
}

/// The shipped Monte-Carlo scenario in a coarse map of the whole route: 8 drawn runs of the
/// 400 s route, most of which finish with sub-metre tracking.
#[test]
fn shipped_monte_carlo_scenario_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fcc_map(d, "-2:2:3", "-12:14:14", "-42:42:29");
    let j = fluxmap_json(
        &[
            "simulate",
            &repo("scenarios/pid-400s-lifted-mc.toml"),
            "--map",
            "map.h5",
            "--monte-carlo",
            "8",
            "--out",
            "bands.csv",
            "--json",
        ],
        d,
    );
    assert_eq!(j["cases"], 8);
    assert!(j["succeeded"].as_u64().unwrap() >= 6, "{j}");
    let (_, rows) = read_csv(&d.join("bands.csv"));
    assert_eq!(rows.len(), 4001);
    let p50_max = rows.iter().map(|r| r[2]).fold(0.0, f64::max);
    assert!(p50_max > 1e-3 && p50_max < 3.0, "{p50_max}");
}
