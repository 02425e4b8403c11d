//! Data safety of every run (issue 11 items 1–3): an output is never written over an input
//! (also one named inside an input file) or over another output, a run's outputs appear
//! all together or not at all, and SIGINT/SIGTERM/SIGHUP or a SIGKILL leave no output and
//! no temporary that the next run does not clean up.

use crate::cli_common;

use cli_common::{fcc_map, fluxmap, only_files, repo, stderr};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn md5ish(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

/// A project tree like the repository's: scenarios/, vehicles/ and a coarse map
/// `cavern-field.h5` beside them (what `scenarios/station-hold.toml` reads as
/// `../cavern-field.h5`).
fn project(dir: &Path) {
    for sub in ["scenarios", "vehicles"] {
        std::fs::create_dir(dir.join(sub)).unwrap();
    }
    for f in ["scenarios/station-hold.toml", "vehicles/balloon1.toml"] {
        std::fs::copy(repo(f), dir.join(f)).unwrap();
    }
    fcc_map(dir, "-20:20:11", "-16:20:10", "-45:45:31");
    std::fs::rename(dir.join("map.h5"), dir.join("cavern-field.h5")).unwrap();
}

#[test]
fn an_output_is_never_an_input_named_inside_an_input() {
    let dir = tempfile::tempdir().unwrap();
    project(dir.path());
    let before = md5ish(&dir.path().join("cavern-field.h5"));
    let o = fluxmap(
        &[
            "simulate",
            "scenarios/station-hold.toml",
            "--out",
            "cavern-field.h5",
        ],
        dir.path(),
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("--out cavern-field.h5") && e.contains("disturbance.map"),
        "{e}"
    );
    assert_eq!(md5ish(&dir.path().join("cavern-field.h5")), before);
    // The vehicle named by the scenario, through `..` and a hard link.
    std::fs::hard_link(
        dir.path().join("vehicles/balloon1.toml"),
        dir.path().join("v-link.csv"),
    )
    .unwrap();
    for out in ["scenarios/../vehicles/balloon1.toml", "v-link.csv"] {
        let o = fluxmap(
            &[
                "simulate",
                "scenarios/station-hold.toml",
                "--out",
                "run.h5",
                "--csv",
                out,
            ],
            dir.path(),
        );
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(
            e.contains("`vehicle` in scenarios/station-hold.toml"),
            "{e}"
        );
    }
    assert_eq!(
        only_files(dir.path()),
        ["cavern-field.h5", "scenarios", "v-link.csv", "vehicles"]
    );
}

#[test]
fn two_outputs_of_one_run_may_not_be_the_same_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let cases: [&[&str]; 3] = [
        &[
            "fieldmap",
            "--x=-1:1:3",
            "--y=-1:1:3",
            "--z=-1:1:3",
            "--out",
            "o.h5",
            "--vtk",
            "o.h5",
        ],
        &[
            "fieldmap",
            "--x=-1:1:3",
            "--y=-1:1:3",
            "--z=-1:1:3",
            "--out",
            "o.h5",
            "--vtk",
            "sub/../o.h5",
        ],
        &[
            "fem2d",
            &repo("meshes/fcc-hh-axisym.toml"),
            "--out",
            "r.h5",
            "--mesh-out",
            "r.h5",
        ],
    ];
    for args in cases {
        let o = fluxmap(args, dir.path());
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(e.contains("are the same file"), "{e}");
    }
    assert_eq!(only_files(dir.path()), ["sub"]);
}

#[test]
fn an_unwritable_second_output_fails_before_the_work_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    project(dir.path());
    let cases: [&[&str]; 4] = [
        &[
            "feasibility",
            "--map",
            "cavern-field.h5",
            "--vehicle",
            "vehicles/balloon1.toml",
            "--moment-max",
            "1",
            "--out",
            "f.h5",
            "--plot",
            "nodir/s.svg",
            "--slice",
            "y=0",
        ],
        &[
            "fem2d",
            &repo("meshes/fcc-hh-axisym.toml"),
            "--out",
            "x.h5",
            "--vtk",
            "nodir/x.vtu",
        ],
        &[
            "simulate",
            "scenarios/station-hold.toml",
            "--out",
            "o.h5",
            "--plot",
            "o.h5",
        ],
        &[
            "fieldmap",
            "--x=-1:1:3",
            "--y=-1:1:3",
            "--z=-1:1:3",
            "--out",
            "m.h5",
            "--vtk",
            "nodir/m.vti",
        ],
    ];
    for args in cases {
        let t0 = Instant::now();
        let o = fluxmap(args, dir.path());
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(
            e.contains("nodir") || e.contains("the same file"),
            "{args:?}: {e}"
        );
        assert!(t0.elapsed() < Duration::from_secs(30));
        assert_eq!(
            only_files(dir.path()),
            ["cavern-field.h5", "scenarios", "vehicles"],
            "{args:?}"
        );
    }
}

#[test]
fn a_plot_directory_appears_with_the_other_outputs() {
    let dir = tempfile::tempdir().unwrap();
    project(dir.path());
    let o = fluxmap(
        &[
            "simulate",
            "scenarios/station-hold.toml",
            "--out",
            "run.csv",
            "--plot",
            "figs",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(only_files(&dir.path().join("figs")).len(), 8);
    assert_eq!(
        only_files(dir.path()),
        [
            "cavern-field.h5",
            "figs",
            "run.csv",
            "scenarios",
            "vehicles"
        ]
    );
}

/// A long fieldmap run (about 10⁷ points), started in `dir`.
fn long_fieldmap(dir: &Path, out: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_fluxmap"))
        .args([
            "fieldmap",
            "--x=-20:20:201",
            "--y=-16:20:181",
            "--z=-45:45:301",
            "--out",
            out,
            "--vtk",
            "big.vti",
        ])
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start fluxmap")
}

/// Waits until a temporary of `name` exists in `dir` (the run has started writing).
fn wait_for_temporary(dir: &Path, name: &str) {
    let t0 = Instant::now();
    let prefix = format!(".{name}.tmp-");
    while !only_files(dir).iter().any(|f| f.starts_with(&prefix)) {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no temporary appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(200));
}

/// Waits for `child` (killing it after 120 s) and returns its exit code and stderr.
fn finish(mut child: Child) -> (Option<i32>, String) {
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut e = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut e).unwrap();
            return (status.code(), e);
        }
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("fluxmap did not stop after the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sigint_sigterm_and_sighup_remove_every_temporary() {
    for (sig, name) in [
        (libc::SIGTERM, "SIGTERM"),
        (libc::SIGHUP, "SIGHUP"),
        (libc::SIGINT, "SIGINT"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let child = long_fieldmap(dir.path(), "big.h5");
        wait_for_temporary(dir.path(), "big.h5");
        // SAFETY: signalling our own child process.
        unsafe { libc::kill(child.id() as libc::pid_t, sig) };
        let (code, e) = finish(child);
        assert_eq!(code, Some(128 + sig), "{name}: {e}");
        assert!(
            e.contains(&format!("interrupted ({name}): no output written")),
            "{name}: {e}"
        );
        assert!(
            only_files(dir.path()).is_empty(),
            "{name}: left {:?}",
            only_files(dir.path())
        );
    }
}

#[test]
fn a_temporary_left_by_sigkill_is_removed_by_the_next_run_of_the_same_target() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = long_fieldmap(dir.path(), "big.h5");
    wait_for_temporary(dir.path(), "big.h5");
    child.kill().unwrap();
    child.wait().unwrap();
    let left = only_files(dir.path());
    assert!(
        left.iter().any(|f| f.starts_with(".big.h5.tmp-")),
        "SIGKILL left {left:?}"
    );
    assert!(!left.contains(&"big.h5".to_string()));
    // Never pre-sized: each temporary is no larger than the data in it (no sparse holes;
    // the full map would be about 1.2 GB).
    for f in &left {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(dir.path().join(f)).unwrap();
        assert!(
            m.len() <= m.blocks() * 512 + (1 << 20),
            "{f}: {} bytes long but {} bytes on disk",
            m.len(),
            m.blocks() * 512
        );
    }
    let o = fluxmap(
        &[
            "fieldmap",
            "--x=-1:1:3",
            "--y=-1:1:3",
            "--z=-1:1:3",
            "--out",
            "big.h5",
            "--vtk",
            "big.vti",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(only_files(dir.path()), ["big.h5", "big.vti"]);
}
