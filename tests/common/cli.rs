//! Shared helpers for the end-to-end tests of the `fluxmap` binary (a module of the
//! `cli` and `robustness` test binaries; it has no tests of its own).
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Run `fluxmap` with `args` in `dir`.
pub fn fluxmap(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluxmap"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run fluxmap")
}

/// Run `fluxmap` with `args` in `dir` like [`fluxmap`]; the run must succeed (the test
/// fails with its stderr otherwise). Its JSON on stdout.
pub fn fluxmap_json(args: &[&str], dir: &Path) -> serde_json::Value {
    let o = fluxmap(args, dir);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Longest a run that should answer promptly may take before it counts as a hang
/// (generous: a debug build on a loaded machine; the point is that a hang fails the test
/// instead of blocking CI).
pub const HANG_GUARD: Duration = Duration::from_secs(20);

/// Run `fluxmap` with `args` in `dir` like [`fluxmap`], killing it (and failing the test)
/// when it runs past `limit`. Its output is read while it runs, so a chatty run cannot
/// block on a full pipe.
pub fn fluxmap_within(args: &[&str], dir: &Path, limit: Duration) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fluxmap"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run fluxmap");
    let drain = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let out = drain(Box::new(child.stdout.take().expect("piped stdout")));
    let err = drain(Box::new(child.stderr.take().expect("piped stderr")));
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait for fluxmap") {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("fluxmap {args:?} still running after {limit:?}: a hang");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: out.join().expect("stdout reader"),
        stderr: err.join().expect("stderr reader"),
    }
}

/// Numbers that break inputs: not finite, at the ends of the f64 range, zero and signs,
/// tiny and huge magnitudes, the largest i64 (shared by the mutation and parser tests).
pub const EXTREME_NUMBERS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-0.0",
    "-1",
    "1e-308",
    "1e-9",
    "1e9",
    "9223372036854775807",
];

/// Absolute path of a file of the repository.
pub fn repo(p: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(p)
        .display()
        .to_string()
}

/// The run's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file name in `dir` (hidden temporaries included), sorted.
pub fn only_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A numeric CSV file: its header and its rows.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Write `dir/to`, a copy of the motor sweep file `dir/from` whose nonlinear steel cover is
/// replaced by a linear μr = 1000 one (a quick torque sweep: superposition, no Newton).
pub fn linear_motor_copy(dir: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(dir.join(from)).expect("read motor file");
    let bh = "bh_curve = \"data/steel_bh.csv\"";
    assert!(text.contains(bh), "{from} has no {bh}");
    std::fs::write(dir.join(to), text.replace(bh, "mu_r = 1000.0")).expect("write motor copy");
}

/// Copy the shipped input folders (`fields`, `meshes`, `meshes/data`, `scenarios`,
/// `vehicles`) into `dir`, the files for which `keep` holds.
pub fn copy_shipped_inputs(dir: &Path, keep: impl Fn(&Path) -> bool) {
    for sub in ["fields", "meshes", "meshes/data", "scenarios", "vehicles"] {
        std::fs::create_dir_all(dir.join(sub)).expect("create input folder");
        for e in std::fs::read_dir(repo(sub)).expect("read shipped folder") {
            let p = e.expect("folder entry").path();
            if p.is_file() && keep(&p) {
                std::fs::copy(&p, dir.join(sub).join(p.file_name().expect("file name")))
                    .expect("copy shipped input");
            }
        }
    }
}

/// `fluxmap fieldmap` of the built-in FCC-hh magnet on the grid `x`, `y`, `z`
/// (`START:STOP:N`) into `dir/map.h5`.
pub fn fcc_map(dir: &Path, x: &str, y: &str, z: &str) {
    let (x, y, z) = (format!("--x={x}"), format!("--y={y}"), format!("--z={z}"));
    let o = fluxmap(&["fieldmap", &x, &y, &z, "--out", "map.h5"], dir);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// JSON keys that hold wall-clock measurements (removed before comparing).
pub const WALL_TIME_KEYS: &[&str] = &[
    "seconds",
    "points_per_second",
    "wall_s",
    "timings_s",
    "elapsed_s",
    "cases_per_second",
    "wall_time_s",
];

pub fn strip_wall_time(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !WALL_TIME_KEYS.contains(&k.as_str()));
            m.values_mut().for_each(strip_wall_time);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_wall_time),
        _ => {}
    }
}

/// Every file under `dir` (relative path, bytes), sorted.
pub fn files(dir: &Path, rel: &str, out: &mut Vec<(String, Vec<u8>)>) {
    let mut entries: Vec<_> = fs::read_dir(dir).unwrap().map(|e| e.unwrap()).collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let name = format!("{rel}{}", e.file_name().to_string_lossy());
        if e.path().is_dir() {
            files(&e.path(), &format!("{name}/"), out);
        } else {
            out.push((name, fs::read(e.path()).unwrap()));
        }
    }
}

/// A run of a command on the [`fixture`] whose outputs both the golden and the
/// determinism tests check.
pub struct FixtureRun {
    /// Name of its golden manifest.
    pub case: &'static str,
    /// The arguments of `fluxmap`.
    pub args: &'static [&'static str],
    /// The output files (or folders) it writes.
    pub outs: &'static [&'static str],
    /// Whether it prints a JSON summary.
    pub json: bool,
}

/// `probe` at the fixture's points.
pub const PROBE_POINTS: FixtureRun = FixtureRun {
    case: "probe-points",
    args: &[
        "probe",
        "fields/fcc-hh.toml",
        "--points=points.csv",
        "--out=o.csv",
        "--json",
    ],
    outs: &["o.csv"],
    json: true,
};

/// `import` of the fixture's table.
pub const IMPORT_TABLE: FixtureRun = FixtureRun {
    case: "import-table",
    args: &["import", "table.txt", "--out=o.h5", "--vtk=o.vti", "--json"],
    outs: &["o.h5", "o.vti"],
    json: true,
};

/// `disturbance` of a moment in the fixture's map.
pub const DISTURBANCE: FixtureRun = FixtureRun {
    case: "disturbance",
    args: &[
        "disturbance",
        "--map=map.h5",
        "--moment=1,0,1",
        "--attitude=0,5,90",
        "--out=o.h5",
        "--vtk=o.vti",
        "--json",
    ],
    outs: &["o.h5", "o.vti"],
    json: true,
};

/// `dipole-fit` of the fixture's sweep.
pub const DIPOLE_FIT: FixtureRun = FixtureRun {
    case: "dipole-fit",
    args: &[
        "dipole-fit",
        "sweep.csv",
        "--field=0.3",
        "--model-out=m.toml",
        "--plot=fit.svg",
        "--json",
    ],
    outs: &["m.toml", "fit.svg"],
    json: true,
};

/// A run directory with the shipped inputs, a small map, points, a table and a sweep.
pub fn fixture() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    copy_shipped_inputs(d, |_| true);
    // A linear cover for a quick torque sweep (the B-H curve takes ~8 s).
    linear_motor_copy(d, "meshes/motor-cst.toml", "meshes/motor-linear.toml");
    fcc_map(d, "-20:20:11", "-16:20:10", "-45:45:31");
    fs::copy(d.join("map.h5"), d.join("cavern-field.h5")).unwrap();
    fs::write(
        d.join("points.csv"),
        "x_m,y_m,z_m\n0,0,0\n1,2,3\n-4,5,-20\n7,-8,30\n",
    )
    .unwrap();
    let mut table = String::from("x [mm] y [mm] z [mm] Bx [T] By [T] Bz [T]\n");
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..4 {
                table += &format!("{i} {j} {k} {} {} 0.5\n", 0.1 * j as f64, 0.03 * k as f64);
            }
        }
    }
    fs::write(d.join("table.txt"), table).unwrap();
    let mut sweep = String::from("theta_deg,torque_Nm\n");
    for n in 0..37 {
        let t = ((n * 10) as f64).to_radians();
        let tau = 0.15 * (t - std::f64::consts::FRAC_PI_2).sin()
            + 0.015 * (t.cos() / 0.3).tanh() * t.sin();
        sweep += &format!("{},{tau:e}\n", n * 10);
    }
    fs::write(d.join("sweep.csv"), sweep).unwrap();
    dir
}
