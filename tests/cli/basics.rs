//! End-to-end tests of the `fluxmap` binary: outputs, formats, and clean failures.

use crate::cli_common as common;

use common::{fluxmap, fluxmap_json, only_files, repo, stderr};
use std::path::Path;
use std::process::Command;

fn read(path: &Path, name: &str) -> (Vec<u64>, Vec<f64>) {
    let f = hdf5_pure::File::open(path).unwrap();
    let d = f.dataset(name).unwrap();
    (d.shape().unwrap(), d.read_f64().unwrap())
}

fn probe_rows(csv: &str) -> Vec<Vec<f64>> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn fieldmap_matches_probe_and_has_spec_layout() {
    let dir = tempfile::tempdir().unwrap();
    let summary = fluxmap_json(
        &[
            "fieldmap",
            &repo("fields/fcc-hh.toml"),
            "--x",
            "-12:12:5",
            "--y=-8:8:3",
            "--z",
            "-20:20:6",
            "--out",
            "m.h5",
            "--vtk",
            "m.vti",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(summary["summary"]["points"], 90);
    let m = dir.path().join("m.h5");
    let (shape, b) = read(&m, "B");
    assert_eq!(shape, vec![5, 3, 6, 3]);
    let (gshape, g) = read(&m, "gradB");
    assert_eq!(gshape, vec![5, 3, 6, 3, 3]);
    let (_, x) = read(&m, "grid/x");
    assert_eq!(x, vec![-12.0, -6.0, 0.0, 6.0, 12.0]);
    let f = hdf5_pure::File::open(&m).unwrap();
    let attrs = f.root().attrs().unwrap();
    let text = |k: &str| {
        attrs
            .get(k)
            .and_then(|v| v.as_str())
            .unwrap_or_else(|| panic!("attribute {k}: {:?}", attrs.get(k)))
            .to_string()
    };
    assert_eq!(text("frame"), "FCC");
    assert_eq!(
        text("source_toml"),
        std::fs::read_to_string(repo("fields/fcc-hh.toml")).unwrap()
    );

    // The same points through `probe` give the same numbers (index (i, j, k) = (4, 0, 1)).
    let o = fluxmap(
        &[
            "probe",
            &repo("fields/fcc-hh.toml"),
            "--line",
            "12,-8,-12:12,-8,-4:2",
            "--out",
            "p.csv",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let rows = probe_rows(&std::fs::read_to_string(dir.path().join("p.csv")).unwrap());
    let idx = (4 * 3) * 6 + 1;
    for c in 0..3 {
        assert_eq!(rows[0][3 + c], b[3 * idx + c]);
    }
    for c in 0..9 {
        assert_eq!(rows[0][6 + c], g[9 * idx + c], "gradB component {c}");
    }
    assert!(dir.path().join("m.vti").exists());
}

#[test]
fn default_fieldmap_command_is_the_main_job() {
    // `fieldmap` with no arguments must parse the built-in model and choose the default
    // grid; run it with a small explicit grid to keep the test quick, and check --help.
    let dir = tempfile::tempdir().unwrap();
    let o = fluxmap(
        &["fieldmap", "--x", "0:0:1", "--y", "0:0:1", "--z=-1:1:3"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, b) = read(&dir.path().join("cavern-field.h5"), "B");
    // Centre of the baseline magnet: main coil alone gives 4 T, the forward coils add.
    assert!(b[5] > 4.0 && b[5] < 4.5, "Bz(0) = {}", b[5]); // point 1 of 3, component z
    let h = fluxmap(&["fieldmap", "--help"], dir.path());
    assert!(String::from_utf8_lossy(&h.stdout).contains("Examples"));
}

#[test]
fn bad_inputs_fail_cleanly_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[[solenoid]]\ncenter=[0.0,0.0,0.0]\naxis=[0.0,0.0,1.0]\ninner_radius=2.0\nouter_radius=1.0\nlength=1.0\ncurrent_density=1.0\n",
    )
    .unwrap();
    let o = fluxmap(
        &[
            "fieldmap", "bad.toml", "--x", "0:1:2", "--y", "0:1:2", "--z", "0:1:2", "--out", "o.h5",
        ],
        dir.path(),
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("bad.toml:4") && e.contains("inner_radius"),
        "{e}"
    );
    assert_eq!(only_files(dir.path()), vec!["bad.toml"]);

    let o = fluxmap(&["fieldmap", "--x", "1:0:3", "--out", "o.h5"], dir.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("less than"), "{}", stderr(&o));

    let o = fluxmap(
        &["probe", "nonexistent.toml", "--line", "0,0,0:1,1,1:3"],
        dir.path(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("nonexistent.toml"), "{}", stderr(&o));

    std::fs::write(dir.path().join("pts.csv"), "x_m,y_m\n1,2\n").unwrap();
    let o = fluxmap(
        &[
            "probe",
            &repo("fields/fcc-hh.toml"),
            "--points",
            "pts.csv",
            "--out",
            "o.csv",
        ],
        dir.path(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("z_m"), "{}", stderr(&o));

    std::fs::write(dir.path().join("t.txt"), "0 0 0 1 2 3\n1 0 0 1 2\n").unwrap();
    let o = fluxmap(&["import", "t.txt", "--out", "o.h5"], dir.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("t.txt:2"), "{}", stderr(&o));

    std::fs::write(dir.path().join("notamap.h5"), "garbage").unwrap();
    let o = fluxmap(
        &[
            "disturbance",
            "--map",
            "notamap.h5",
            "--moment",
            "1,0,1",
            "--out",
            "o.h5",
        ],
        dir.path(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("notamap.h5"), "{}", stderr(&o));
    assert_eq!(
        only_files(dir.path()),
        vec!["bad.toml", "notamap.h5", "pts.csv", "t.txt"]
    );
}

#[test]
fn import_round_trips_a_table_and_disturbance_follows_spec() {
    let dir = tempfile::tempdir().unwrap();
    // A linear, divergence- and curl-free field B = B0 + A x (A symmetric traceless):
    // the imported gradient must be exactly A, and F = Aᵀ m, τ = m × B.
    let a = [[0.01, 0.02, 0.0], [0.02, -0.03, 0.005], [0.0, 0.005, 0.02]];
    let b0 = [0.1, -0.2, 0.5];
    let mut text = String::from("x [mm] y [mm] z [mm] Bx [T] By [T] Bz [T]\n---------\n");
    for k in 0..4 {
        for j in 0..3 {
            for i in 0..2 {
                let p = [i as f64 * 500.0, j as f64 * 250.0 - 250.0, k as f64 * 100.0];
                let bx: Vec<f64> = (0..3)
                    .map(|r| b0[r] + (0..3).map(|c| a[r][c] * p[c] * 1e-3).sum::<f64>())
                    .collect();
                text += &format!("{} {} {} {} {} {}\n", p[0], p[1], p[2], bx[0], bx[1], bx[2]);
            }
        }
    }
    std::fs::write(dir.path().join("t.txt"), text).unwrap();
    let o = fluxmap(
        &["import", "t.txt", "--units", "mm", "--out", "imp.h5"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (shape, g) = read(&dir.path().join("imp.h5"), "gradB");
    assert_eq!(shape, vec![2, 3, 4, 3, 3]);
    for n in 0..24 {
        for r in 0..3 {
            for c in 0..3 {
                assert!((g[9 * n + 3 * r + c] - a[r][c]).abs() < 1e-12);
            }
        }
    }
    let o = fluxmap(
        &[
            "disturbance",
            "--map",
            "imp.h5",
            "--moment",
            "1,0,2",
            "--out",
            "d.h5",
            "--json",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, f) = read(&dir.path().join("d.h5"), "force");
    let (_, t) = read(&dir.path().join("d.h5"), "torque");
    let (_, b) = read(&dir.path().join("imp.h5"), "B");
    let m = [1.0, 0.0, 2.0];
    for n in 0..24 {
        for i in 0..3 {
            let fi: f64 = (0..3).map(|j| a[j][i] * m[j]).sum();
            assert!((f[3 * n + i] - fi).abs() < 1e-12);
        }
        let bb = &b[3 * n..3 * n + 3];
        let tau = [
            m[1] * bb[2] - m[2] * bb[1],
            m[2] * bb[0] - m[0] * bb[2],
            m[0] * bb[1] - m[1] * bb[0],
        ];
        for i in 0..3 {
            assert!((t[3 * n + i] - tau[i]).abs() < 1e-15);
        }
    }
    let (_, tm) = read(&dir.path().join("d.h5"), "torque_max");
    let bn = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
    assert!((tm[0] - 5f64.sqrt() * bn).abs() < 1e-14);
}

#[test]
fn interrupted_fieldmap_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_fluxmap"))
        .args([
            "fieldmap",
            "--x",
            "-30:30:300",
            "--y",
            "-30:30:300",
            "--z",
            "-40:40:400",
            "--out",
            "big.h5",
        ])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the temporary exists (the run takes tens of seconds), then Ctrl-C it.
    let t0 = std::time::Instant::now();
    while only_files(dir.path()).is_empty() {
        assert!(t0.elapsed().as_secs() < 60, "no temporary file appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert!(
        only_files(dir.path()).is_empty(),
        "left behind: {:?}",
        only_files(dir.path())
    );
}

#[test]
fn fem2d_writes_results() {
    let dir = tempfile::tempdir().unwrap();
    let s = fluxmap_json(
        &[
            "fem2d",
            &repo("meshes/bldc-ec32-no-rotor.toml"),
            "--out",
            "r.h5",
            "--vtk",
            "r.vtu",
            "--mesh-out",
            "r.msh",
            "--sample-circle",
            "1.0,36",
            "--json",
        ],
        dir.path(),
    );
    let offset = s["circle_fits"][0]["planar_multipole"]["dipole_offset_from_y_deg"]
        .as_f64()
        .unwrap();
    assert!((offset.abs() - 90.0).abs() < 0.1, "{offset}");
    assert!(s["newton"]["iterations"].as_u64().unwrap() >= 1);
    let (shape, _) = read(&dir.path().join("r.h5"), "mesh/nodes");
    assert_eq!(shape[1], 2);
    assert_eq!(
        only_files(dir.path()),
        vec!["r-samples.csv", "r.h5", "r.msh", "r.vtu"]
    );
    let vtu = std::fs::read_to_string(dir.path().join("r.vtu")).unwrap();
    let cells: usize = vtu
        .split("NumberOfCells=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        cells > 1000 && vtu.contains("Name=\"B_nodal\"") && vtu.trim_end().ends_with("</VTKFile>")
    );
    let csv = std::fs::read_to_string(dir.path().join("r-samples.csv")).unwrap();
    assert_eq!(csv.lines().count(), 37);
}

#[test]
fn fem2d_solves_on_a_msh_mesh_read_back() {
    // A round conductor in air inside a tagged outer circle (A = 0): meshing it natively
    // and solving on the same mesh read back from .msh must give the same energy.
    let dir = tempfile::tempdir().unwrap();
    let model = "[problem]\nkind = \"planar\"\norder = 2\n\n[[circle]]\ncenter = [0.0, 0.0]\nradius = 0.01\n\n\
        [[circle]]\ncenter = [0.0, 0.0]\nradius = 0.1\nboundary = \"outer\"\n\n\
        [[region]]\nname = \"wire\"\nlabel = [0.0, 0.0]\nmaterial = \"air\"\nmesh_size = 0.002\ncurrent_density = 1e6\n\n\
        [[region]]\nname = \"air\"\nlabel = [0.05, 0.0]\nmaterial = \"air\"\nmesh_size = 0.01\n\n\
        [[boundary]]\nname = \"outer\"\ncondition = \"dirichlet\"\n";
    std::fs::write(dir.path().join("wire.toml"), model).unwrap();
    let energy = |args: &[&str]| {
        let s = fluxmap_json(args, dir.path());
        s["energy_j"].as_f64().unwrap()
    };
    let w1 = energy(&[
        "fem2d",
        "wire.toml",
        "--out",
        "a.h5",
        "--mesh-out",
        "wire.msh",
        "--json",
    ]);
    let w2 = energy(&[
        "fem2d",
        "wire.toml",
        "--mesh",
        "wire.msh",
        "--out",
        "b.h5",
        "--json",
    ]);
    assert!((w1 - w2).abs() < 1e-12 * w1.abs(), "{w1} vs {w2}");
    // Exact energy per metre of a wire of radius a in a shell of radius b with A = 0 there:
    // W = μ0 I²/(4π) (1/4 + ln(b/a)), I = J π a².
    let i = 1e6 * std::f64::consts::PI * 1e-4;
    let exact =
        4e-7 * std::f64::consts::PI * i * i / (4.0 * std::f64::consts::PI) * (0.25 + 10f64.ln());
    // The wire is meshed as a 72-gon (5° arcs): its area, hence I, is short by
    // 1 − sin(5°)/(5° in rad) ≈ 1.3e-3, so W is short by ≈ 2.5e-3.
    let rel = (w1 - exact) / exact;
    assert!(
        rel < 0.0 && rel > -4e-3,
        "W = {w1}, exact {exact}, relative {rel}"
    );
}

/// A reader that stops early (`fluxmap probe … | head -1`) must end fluxmap quietly by
/// SIGPIPE, not with a "Broken pipe" panic on the next write.
#[cfg(unix)]
#[test]
fn output_into_a_closed_pipe_ends_without_a_panic() {
    use std::io::{BufRead, BufReader};
    use std::os::unix::process::ExitStatusExt;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_fluxmap"))
        .args(["probe", "--line", "0,0,0:0,0,10:200000"])
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/fields/fcc-hh.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn fluxmap");
    let mut header = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut header)
        .unwrap();
    assert!(header.starts_with("x_m,y_m,z_m,Bx_T"), "{header}");
    // The reader is dropped here, closing the pipe while fluxmap still has rows to write.
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "stderr: {err}");
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
}
