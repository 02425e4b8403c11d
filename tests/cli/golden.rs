//! Golden outputs: every shipped field source, model, motor, scenario and vehicle, run
//! through its command at a coarse setting, writes the bytes recorded in `tests/golden/`
//! (one manifest per case: the arguments, exit status and a hash of stderr, then each
//! output file's length and FNV-1a hash; JSON summaries without their wall-time fields). Restructuring must leave them unchanged;
//! a change of results is recorded on purpose with
//! `FLUXMAP_GOLDEN_UPDATE=1 cargo test --release --test cli golden::` and reviewed in the diff.
//! A shipped input without a manifest fails until one is recorded.

use crate::cli_common;

use cli_common::{
    DIPOLE_FIT, DISTURBANCE, FixtureRun, IMPORT_TABLE, PROBE_POINTS, files, fixture, fluxmap,
    strip_wall_time,
};
use std::fs;
use std::path::{Path, PathBuf};

/// 64-bit FNV-1a: a stable content hash without a dependency (not for security).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn update_mode() -> bool {
    std::env::var_os("FLUXMAP_GOLDEN_UPDATE").is_some_and(|v| v == "1")
}

fn manifest_path(case: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{case}.txt"))
}

/// Run `args` in `dir`, hash the outputs `outs` (files or directories, removed afterwards
/// so that the next case starts clean) and stdout (as stripped JSON when `json`), and
/// compare with (or, in update mode, write) the case's manifest.
fn golden(dir: &Path, case: &str, args: &[&str], outs: &[&str], json: bool) {
    let o = fluxmap(args, dir);
    let mut text = format!(
        "# fluxmap {}\nstatus {}\nstderr {:016x}\n",
        args.join(" "),
        o.status.code().map_or("signal".into(), |c| c.to_string()),
        fnv1a(&o.stderr)
    );
    // A failing run (a shipped scenario that tumbles by design) is recorded by its status
    // and messages; its outputs are not written.
    let outs = if o.status.success() { outs } else { &[] };
    for out in outs {
        let p = dir.join(out);
        assert!(p.exists(), "{case}: fluxmap {args:?} wrote no {out}");
        let mut found = Vec::new();
        if p.is_dir() {
            files(&p, &format!("{out}/"), &mut found);
            fs::remove_dir_all(&p).unwrap();
        } else {
            found.push((out.to_string(), fs::read(&p).unwrap()));
            fs::remove_file(&p).unwrap();
        }
        for (name, bytes) in found {
            text += &format!("{name} {} {:016x}\n", bytes.len(), fnv1a(&bytes));
        }
    }
    let stdout = if json && o.status.success() {
        let mut v: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{case}: stdout is not JSON: {e}"));
        strip_wall_time(&mut v);
        serde_json::to_vec(&v).unwrap()
    } else {
        o.stdout.clone()
    };
    text += &format!("stdout {} {:016x}\n", stdout.len(), fnv1a(&stdout));
    let path = manifest_path(case);
    if update_mode() {
        fs::create_dir_all(path.parent().unwrap()).unwrap();
        fs::write(&path, &text).unwrap();
        return;
    }
    let want = fs::read_to_string(&path).unwrap_or_else(|_| {
        panic!(
            "{case}: no golden manifest {} — record it with FLUXMAP_GOLDEN_UPDATE=1",
            path.display()
        )
    });
    assert!(
        want == text,
        "{case}: outputs differ from the golden manifest {}\n--- recorded\n{want}--- now\n{text}",
        path.display()
    );
}

/// [`golden`] of a run shared with the determinism tests.
fn golden_run(dir: &Path, run: &FixtureRun) {
    golden(dir, run.case, run.args, run.outs, run.json);
}

/// Shipped input files of one folder with the extension `.toml`, sorted.
fn shipped(dir: &Path, sub: &str) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir.join(sub))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| format!("{sub}/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    v.sort();
    v
}

/// Case name of an input file: `fields/fcc-hh.toml` → `fields-fcc-hh`.
fn case_of(prefix: &str, file: &str) -> String {
    let stem = file.trim_end_matches(".toml").replace('/', "-");
    format!("{prefix}-{stem}")
}

#[test]
fn field_maps_probes_imports_and_disturbance() {
    let dir = fixture();
    let d = dir.path();
    let grid = ["--x=-20:20:5", "--y=-16:20:4", "--z=-45:45:7"];
    let builtin = [&["fieldmap"][..], &grid, &["--out=o.h5", "--json"]].concat();
    golden(d, "fieldmap-builtin", &builtin, &["o.h5"], true);
    for f in shipped(d, "fields") {
        let a = [
            &["fieldmap", f.as_str()][..],
            &grid,
            &["--out=o.h5", "--vtk=o.vti", "--json"],
        ]
        .concat();
        golden(d, &case_of("fieldmap", &f), &a, &["o.h5", "o.vti"], true);
    }
    golden_run(d, &PROBE_POINTS);
    let a = [
        "probe",
        "fields/fcc-hh.toml",
        "--line=0,0,-40:0,1,40:9",
        "--out=o.csv",
    ];
    golden(d, "probe-line", &a, &["o.csv"], false);
    golden_run(d, &IMPORT_TABLE);
    golden_run(d, &DISTURBANCE);
}

#[test]
fn fem2d_models_and_motor_sweeps() {
    let dir = fixture();
    let d = dir.path();
    for f in shipped(d, "meshes") {
        let text = fs::read_to_string(d.join(&f)).unwrap();
        if text.contains("[cover]") {
            let a = [
                "torque-sweep",
                f.as_str(),
                "--order=1",
                "--mesh-size=4",
                "--angles=0:90:3",
                "--field=0.3",
                "--r-m=5",
                "--l-m=20",
                "--out=o.h5",
                "--csv=o.csv",
                "--plot=o.svg",
                "--json",
            ];
            golden(
                d,
                &case_of("torque-sweep", &f),
                &a,
                &["o.h5", "o.csv", "o.svg"],
                true,
            );
        } else {
            let a = [
                "fem2d",
                f.as_str(),
                "--refine=0.3",
                "--out=o.h5",
                "--vtk=o.vtu",
                "--mesh-out=o.msh",
                "--json",
            ];
            golden(
                d,
                &case_of("fem2d", &f),
                &a,
                &["o.h5", "o.vtu", "o.msh"],
                true,
            );
        }
    }
    golden_run(d, &DIPOLE_FIT);
}

#[test]
fn scenarios_vehicles_and_feasibility() {
    let dir = fixture();
    let d = dir.path();
    for f in shipped(d, "scenarios") {
        let text = fs::read_to_string(d.join(&f)).unwrap();
        if text.contains("[monte_carlo]") {
            let a = [
                "simulate",
                f.as_str(),
                "--map=map.h5",
                "--monte-carlo=4",
                "--out=bands.csv",
                "--json",
            ];
            golden(d, &case_of("simulate-mc", &f), &a, &["bands.csv"], true);
        }
        let a = [
            "simulate",
            f.as_str(),
            "--map=map.h5",
            "--out=o.h5",
            "--csv=o.csv",
            "--json",
        ];
        golden(d, &case_of("simulate", &f), &a, &["o.h5", "o.csv"], true);
    }
    let a = [
        "simulate",
        "scenarios/ct-120s-lifted-ideal-motors.toml",
        "--map=map.h5",
        "--out=o.h5",
        "--plot=figs",
    ];
    golden(d, "simulate-plots", &a, &["o.h5", "figs"], false);
    for f in shipped(d, "vehicles") {
        let a = ["blimp", "analyze", f.as_str(), "--json"];
        golden(d, &case_of("blimp-analyze", &f), &a, &[], true);
        let a = [
            "feasibility",
            "--map=map.h5",
            "--vehicle",
            f.as_str(),
            "--moment-max=1.41",
            "--out=o.h5",
            "--vtk=o.vti",
            "--plot=o.svg",
            "--slice=y=0",
            "--json",
        ];
        golden(
            d,
            &case_of("feasibility", &f),
            &a,
            &["o.h5", "o.vti", "o.svg"],
            true,
        );
    }
    let a = ["blimp", "analyze", "vehicles/balloon1.toml"];
    golden(d, "blimp-analyze-text", &a, &[], false);
}
