//! Issue 11 item 10: determinism. Every command, run twice on the same inputs in the same
//! directory, writes byte-identical output files, and its JSON summary is the same once
//! the wall-time fields (`seconds`, `points_per_second`, `wall_s`, `timings_s`, ...) are
//! removed.

use crate::cli_common;

use std::fs;
use std::path::Path;

use cli_common::{
    DIPOLE_FIT, DISTURBANCE, FixtureRun, IMPORT_TABLE, PROBE_POINTS, files, fixture, fluxmap,
    stderr, strip_wall_time,
};

/// Run `args` twice in `dir`; the outputs `outs` (files or directories) of both runs and the
/// JSON on stdout (if `json`) must agree.
fn twice(dir: &Path, args: &[&str], outs: &[&str], json: bool) {
    let mut results = Vec::new();
    for run in 0..2 {
        let o = fluxmap(args, dir);
        assert!(o.status.success(), "fluxmap {args:?}: {}", stderr(&o));
        let keep = dir.join(format!("run{run}"));
        fs::create_dir_all(&keep).unwrap();
        for out in outs {
            let p = dir.join(out);
            assert!(p.exists(), "fluxmap {args:?} wrote no {out}");
            fs::rename(&p, keep.join(out.replace('/', "_"))).unwrap();
        }
        let mut fs_out = Vec::new();
        files(&keep, "", &mut fs_out);
        let summary = json.then(|| {
            let mut v: serde_json::Value = serde_json::from_slice(&o.stdout)
                .unwrap_or_else(|e| panic!("fluxmap {args:?}: stdout is not JSON: {e}"));
            strip_wall_time(&mut v);
            v
        });
        results.push((fs_out, summary));
    }
    let (a, b) = (&results[0], &results[1]);
    assert_eq!(
        a.0.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.0.iter().map(|f| &f.0).collect::<Vec<_>>(),
        "fluxmap {args:?}: different output files"
    );
    for (fa, fb) in a.0.iter().zip(&b.0) {
        let first = fa.1.iter().zip(&fb.1).position(|(x, y)| x != y);
        assert!(
            fa.1 == fb.1,
            "fluxmap {args:?}: {} differs between two runs ({} vs {} bytes, first difference at byte {first:?})",
            fa.0,
            fa.1.len(),
            fb.1.len()
        );
    }
    assert_eq!(a.1, b.1, "fluxmap {args:?}: JSON summaries differ");
}

/// [`twice`] of a run shared with the golden tests.
fn twice_run(dir: &Path, run: &FixtureRun) {
    twice(dir, run.args, run.outs, run.json);
}

#[test]
fn fieldmap_is_deterministic() {
    let dir = fixture();
    let a = [
        "fieldmap",
        "fields/fcc-hh-forward-dipoles.toml",
        "--x=-20:20:9",
        "--y=-16:20:8",
        "--z=-45:45:11",
        "--out=o.h5",
        "--vtk=o.vti",
        "--json",
    ];
    twice(dir.path(), &a, &["o.h5", "o.vti"], true);
}

#[test]
fn probe_is_deterministic() {
    let dir = fixture();
    twice_run(dir.path(), &PROBE_POINTS);
    let a = [
        "probe",
        "fields/fcc-hh.toml",
        "--line=0,0,-40:0,1,40:41",
        "--out=l.csv",
    ];
    twice(dir.path(), &a, &["l.csv"], false);
}

#[test]
fn import_is_deterministic() {
    let dir = fixture();
    twice_run(dir.path(), &IMPORT_TABLE);
}

#[test]
fn disturbance_is_deterministic() {
    let dir = fixture();
    twice_run(dir.path(), &DISTURBANCE);
}

#[test]
fn fem2d_is_deterministic() {
    let dir = fixture();
    let a = [
        "fem2d",
        "meshes/bldc-ec32.toml",
        "--refine=0.3",
        "--sample-circle=1e-3,36",
        "--torque=magnet",
        "--out=o.h5",
        "--vtk=o.vtu",
        "--mesh-out=o.msh",
        "--samples=s.csv",
        "--json",
    ];
    twice(dir.path(), &a, &["o.h5", "o.vtu", "o.msh", "s.csv"], true);
    let a = [
        "fem2d",
        "meshes/fcc-hh-axisym.toml",
        "--refine=0.2",
        "--sample-line=0,-40:0,40:21",
        "--out=a.h5",
        "--samples=a.csv",
    ];
    twice(dir.path(), &a, &["a.h5", "a.csv"], false);
}

#[test]
fn dipole_fit_is_deterministic() {
    let dir = fixture();
    twice_run(dir.path(), &DIPOLE_FIT);
}

#[test]
fn torque_sweep_is_deterministic() {
    let dir = fixture();
    let a = [
        "torque-sweep",
        "meshes/motor-linear.toml",
        "--order=1",
        "--mesh-size=4",
        "--angles=0:90:2",
        "--field=0.3",
        "--out=o.h5",
        "--csv=o.csv",
        "--plot=o.svg",
        "--json",
    ];
    twice(dir.path(), &a, &["o.h5", "o.csv", "o.svg"], true);
}

#[test]
fn simulate_is_deterministic() {
    let dir = fixture();
    let a = [
        "simulate",
        "scenarios/ct-120s-lifted-ideal-motors.toml",
        "--map=map.h5",
        "--out=o.h5",
        "--csv=o.csv",
        "--plot=figs",
        "--json",
    ];
    twice(dir.path(), &a, &["o.h5", "o.csv", "figs"], true);
    let a = [
        "simulate",
        "scenarios/pid-400s-lifted-mc.toml",
        "--monte-carlo=4",
        "--out=bands.csv",
        "--json",
    ];
    twice(dir.path(), &a, &["bands.csv"], true);
}

#[test]
fn feasibility_is_deterministic() {
    let dir = fixture();
    let a = [
        "feasibility",
        "--map=map.h5",
        "--vehicle=vehicles/balloon1.toml",
        "--moment-max=1.41",
        "--out=o.h5",
        "--vtk=o.vti",
        "--plot=o.svg",
        "--slice=y=0",
        "--json",
    ];
    twice(dir.path(), &a, &["o.h5", "o.vti", "o.svg"], true);
}

#[test]
fn blimp_analyze_is_deterministic() {
    let dir = fixture();
    twice(
        dir.path(),
        &["blimp", "analyze", "vehicles/balloon2.toml", "--json"],
        &[],
        true,
    );
    let a = ["blimp", "analyze", "vehicles/balloon1.toml"];
    let (x, y) = (fluxmap(&a, dir.path()), fluxmap(&a, dir.path()));
    assert!(x.status.success(), "{}", stderr(&x));
    assert_eq!(x.stdout, y.stdout, "blimp analyze text report differs");
}
