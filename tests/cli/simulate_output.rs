//! The outputs of `fluxmap simulate`: HDF5 (read back with hdf5-pure, equal to the CSV bit
//! for bit), the SVG figure set, the clearance and peak reporting of `--json`, and that a
//! refused or failing run writes none of them.

use crate::cli_common;
use cli_common::{fcc_map, fluxmap, only_files, read_csv, repo, stderr};

use std::path::Path;

use fluxmap::math::Vec3;
use serde_json::Value;

/// The short route of tests/cli/simulate.rs: rise 4 m at z = −40 m, 10 m along +z, descend
/// (FCC), 80 s, moment [1e-3, 0, 1e-3] A·m². Its ends lie beyond the cavern's −z wall
/// (z = −33 m), which is reported, not refused.
const SCENARIO: &str = "vehicle = \"VEHICLE\"\n\n[route]\n\
    via_fcc_m = [[0, -10, -40], [0, -6, -40], [0, -6, -30], [0, -10, -30]]\n\
    durations_s = [20, 40, 20]\nblends_s = [5, 10, 10, 5]\ndt_s = 0.1\n\n\
    [controller]\nkind = \"pid\"\n\n\
    [disturbance]\nbody_moment_am2 = [1e-3, 0, 1e-3]\nmap = \"map.h5\"\n";

/// Balloon 1's hull (vehicles/balloon1.toml): semi-axes a, b (m).
const A_M: f64 = 0.4064;
const B_M: f64 = 0.150;

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    fcc_map(dir.path(), "-2:2:5", "-12:0:13", "-42:-28:15");
    let text = SCENARIO.replace("VEHICLE", &repo("vehicles/balloon1.toml"));
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    dir
}

fn as_refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn hdf5_equals_the_csv_and_the_figures_and_summary_are_complete() {
    let dir = setup();
    let d = dir.path();
    let o = fluxmap(
        &[
            "simulate", "s.toml", "--out", "run.h5", "--csv", "run.csv", "--plot", "plots",
            "--json",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    let (header, rows) = read_csv(&d.join("run.csv"));
    let n = rows.len();
    assert_eq!(n, 801);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let column = |name: &str| -> Vec<f64> { rows.iter().map(|r| r[col(name)]).collect() };

    // HDF5 against the CSV, bit for bit.
    let f = hdf5_pure::File::open(d.join("run.h5")).unwrap();
    let read = |name: &str, cols: usize| {
        let ds = f.dataset(name).unwrap();
        let shape = ds.shape().unwrap();
        let want = if cols == 0 {
            vec![n as u64]
        } else {
            vec![n as u64, cols as u64]
        };
        assert_eq!(shape, want, "{name}");
        ds.read_f64().unwrap()
    };
    assert_eq!(read("/t", 0), column("t_s"));
    let pose = ["x_m", "y_m", "z_m", "phi_rad", "theta_rad", "psi_rad"];
    let twist = ["u_m_s", "v_m_s", "w_m_s", "p_rad_s", "q_rad_s", "r_rad_s"];
    let des: Vec<String> = pose.iter().map(|p| format!("des_{p}")).collect();
    let err_cols: Vec<String> = pose.iter().map(|p| format!("err_{p}")).collect();
    let thrust: Vec<String> = ["starboard", "port", "vertical"]
        .iter()
        .map(|t| format!("thrust_{t}_N"))
        .collect();
    let wrench = [
        "Fx_mag_body_N",
        "Fy_mag_body_N",
        "Fz_mag_body_N",
        "Mx_mag_body_Nm",
        "My_mag_body_Nm",
        "Mz_mag_body_Nm",
    ];
    let b = ["Bx_cv_fcc_T", "By_cv_fcc_T", "Bz_cv_fcc_T"];
    let same = |ds: &str, names: &[&str]| {
        let v = read(ds, names.len());
        for (i, name) in names.iter().enumerate() {
            let c = column(name);
            for k in 0..n {
                assert_eq!(v[k * names.len() + i], c[k], "{ds}[{k}, {i}] vs {name}");
            }
        }
        v
    };
    let eta = same("/eta", &pose);
    same("/nu", &twist);
    same("/eta_des", &as_refs(&des));
    same("/error", &as_refs(&err_cols));
    let t = same("/thrust", &as_refs(&thrust));
    same("/magnetic_wrench_body", &wrench);
    same("/B_cv_fcc", &b);
    // FCC position = R_FCC · NED position (x_FCC = east, y_FCC = −down, z_FCC = north).
    let p = read("/position_fcc", 3);
    for k in 0..n {
        let want = [eta[6 * k + 1], -eta[6 * k + 2], eta[6 * k]];
        assert_eq!(&p[3 * k..3 * k + 3], &want, "position_fcc[{k}]");
    }
    // Saturation flags: u8, 1 exactly where the command is at ±T_max = 0.3 N.
    let sat = f.dataset("/saturated").unwrap();
    assert_eq!(sat.dtype().unwrap(), hdf5_pure::DType::U8);
    let s = sat.read_u8().unwrap();
    assert_eq!(s.len(), 3 * n);
    for (flag, thrust) in s.iter().zip(&t) {
        assert_eq!(
            *flag == 1,
            (thrust.abs() - 0.3).abs() < 1e-12,
            "{flag} {thrust}"
        );
    }
    let attr = |object: &str, name: &str| match fluxmap::io::formats::h5read::read_attr(
        d.join("run.h5"),
        object,
        name,
    )
    .unwrap()
    {
        fluxmap::io::formats::h5write::AttrValue::Str(s) => s,
        other => panic!("{name}: {other:?}"),
    };
    assert_eq!(
        attr("/", "scenario_toml"),
        std::fs::read_to_string(d.join("s.toml")).unwrap()
    );
    assert_eq!(
        attr("/", "vehicle_toml"),
        std::fs::read_to_string(repo("vehicles/balloon1.toml")).unwrap()
    );
    assert_eq!(attr("/", "controller"), "pid");
    assert_eq!(attr("/", "fluxmap_version"), env!("CARGO_PKG_VERSION"));
    assert!(attr("/", "frames").contains("NED"));
    assert!(attr("/", "units").starts_with("SI"));
    assert_eq!(attr("/thrust", "thruster_names"), "starboard,port,vertical");
    assert_eq!(attr("/B_cv_fcc", "frame"), "FCC");

    // Figures: every listed file is well-formed SVG with the expected series.
    let plots: Vec<String> = j["outputs"]["plots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap().to_string())
        .collect();
    let names: Vec<String> = plots
        .iter()
        .map(|p| {
            Path::new(p)
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    let mut on_disk = only_files(&d.join("plots"));
    on_disk.sort();
    let mut listed = names.clone();
    listed.sort();
    assert_eq!(listed, on_disk);
    let expect: &[(&str, &[&str])] = &[
        (
            "path.svg",
            &[
                "desired route",
                "flown path",
                "detector envelope",
                "cavern walls",
            ],
        ),
        ("position_velocity.svg", &["z desired", "z flown", "u", "w"]),
        ("attitude.svg", &["θ desired", "θ flown", "q"]),
        ("tracking_error.svg", &["e_x", "e_y", "e_z", "‖e‖", "e_θ"]),
        ("thrust.svg", &["T_vertical", "+T_max", "−T_max"]),
        ("magnetic_wrench.svg", &["F_x", "|F|", "τ_y"]),
        ("field.svg", &["B_x", "B_z", "|B|"]),
        (
            "clearance.svg",
            &["detector envelope", "nearest cavern wall"],
        ),
    ];
    assert_eq!(names.len(), expect.len());
    for (file, series) in expect {
        let svg = std::fs::read_to_string(d.join("plots").join(file)).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{file}: {e}"));
        let have: Vec<&str> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("series"))
            .filter_map(|n| n.attribute("data-name"))
            .collect();
        for s in *series {
            assert!(have.contains(s), "{file}: {s:?} not in {have:?}");
        }
    }
    // Summary: peaks against the CSV.
    let argmax = |v: &[f64]| (0..v.len()).fold(0, |b, k| if v[k] > v[b] { k } else { b });
    let my = column("My_mag_body_Nm");
    let k = argmax(&my.iter().map(|x| x.abs()).collect::<Vec<_>>());
    let peak_y = &j["magnetic"]["peak_torque_body"]["y"];
    assert_eq!(peak_y["torque_nm"].as_f64().unwrap(), my[k]);
    assert_eq!(peak_y["time_s"].as_f64().unwrap(), rows[k][0]);
    assert_eq!(
        peak_y["position_fcc_m"][2].as_f64().unwrap(),
        rows[k][col("x_m")],
        "FCC z = NED north"
    );
    assert!(my[k].abs() > 1e-6);
    let bmag: Vec<f64> = rows
        .iter()
        .map(|r| Vec3::new(r[col(b[0])], r[col(b[1])], r[col(b[2])]).norm())
        .collect();
    let kb = argmax(&bmag);
    assert_eq!(
        j["magnetic"]["max_b"]["magnitude_t"].as_f64().unwrap(),
        bmag[kb]
    );
    let fmag: Vec<f64> = rows
        .iter()
        .map(|r| Vec3::new(r[col(wrench[0])], r[col(wrench[1])], r[col(wrench[2])]).norm())
        .collect();
    let kf = argmax(&fmag);
    assert_eq!(
        j["magnetic"]["peak_force"]["magnitude_n"].as_f64().unwrap(),
        fmag[kf]
    );
    let tv = column("thrust_vertical_N");
    let tmax = tv.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let th = &j["thrust"]["thrusters"][2];
    assert_eq!(th["name"], "vertical");
    assert_eq!(th["max_abs_thrust_n"].as_f64().unwrap(), tmax);
    assert_eq!(th["fraction_of_max"].as_f64().unwrap(), tmax / 0.3);
    let e2: Vec<f64> = rows
        .iter()
        .map(|r| {
            let e = Vec3::new(r[col("err_x_m")], r[col("err_y_m")], r[col("err_z_m")]);
            e.norm_squared()
        })
        .collect();
    let rms = (e2.iter().sum::<f64>() / n as f64).sqrt();
    let got = j["tracking"]["rms_position_error_m"].as_f64().unwrap();
    assert!((got - rms).abs() <= 1e-15 * rms.max(1.0), "{got} vs {rms}");
    assert_eq!(j["outputs"]["csv"], "run.csv");
    assert_eq!(j["outputs"]["out"], "run.h5");

    // Clearance: the route starts at z = −40 m, 7 m beyond the −z wall (z = −33 m), so the
    // capsule's tip is a further a in: −(7 + a); at the floor y = −10 m it sinks b in. The
    // flown path agrees within its tracking error (< 1.5 cm, tests/cli/simulate.rs).
    for key in ["route_clearance", "flown_clearance"] {
        let c = &j[key];
        let tol = if key == "route_clearance" {
            1e-6
        } else {
            0.015
        };
        assert_eq!(c["leaves_cavern"], true, "{key}");
        let mz = &c["cavern_walls"]["-z"];
        let got = mz["distance_m"].as_f64().unwrap();
        assert!((got + 7.0 + A_M).abs() < tol, "{key}: -z {got}");
        assert!(
            mz["time_s"].as_f64().unwrap() < 20.0,
            "{key}: on the first leg"
        );
        let floor = c["cavern_walls"]["floor"]["distance_m"].as_f64().unwrap();
        assert!((floor + B_M).abs() < tol, "{key}: floor {floor}");
        assert_eq!(c["cavern_nearest_wall"]["wall"], "-z");
        // The detector's end cap (z = −25 m) is 5 m ahead of the flight leg's end at
        // z = −30 m (radius 6 m < 10 m, nose along z): clearance 5 − a.
        let det = c["detector"]["distance_m"].as_f64().unwrap();
        assert!((det - (5.0 - A_M)).abs() < tol, "{key}: detector {det}");
        // The ceiling is 31 m above the floor-level start: clearance 25 − y_max − b.
        let ceiling = c["cavern_walls"]["ceiling"]["distance_m"].as_f64().unwrap();
        assert!(
            (ceiling - (25.0 + 6.0 - B_M)).abs() < tol,
            "{key}: ceiling {ceiling}"
        );
    }
    assert!(
        err.contains("warning: the planned route leaves the cavern through the -z wall"),
        "{err}"
    );
    assert!(
        err.contains("warning: the flown path leaves the cavern through the -z wall"),
        "{err}"
    );
}

#[test]
fn csv_out_and_unknown_extensions() {
    let dir = setup();
    let d = dir.path();
    let o = fluxmap(&["simulate", "s.toml", "--out", "run.txt"], d);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("run.txt") && err.contains(".h5"), "{err}");
    let o = fluxmap(&["simulate", "s.toml", "--out", "run.CSV"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&d.join("run.CSV"));
    assert_eq!(header[0], "t_s");
    assert_eq!(rows.len(), 801);
    assert_eq!(only_files(d), vec!["map.h5", "run.CSV", "s.toml"]);
}

/// A refused scenario (the thesis route touches the detector) and a run that fails half-way
/// (the thesis moment tumbles the lifted route) write no time series, CSV or figure, and
/// create no plot directory.
#[test]
fn refused_and_failing_runs_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fcc_map(d, "-2:2:3", "-12:14:14", "-42:42:29");
    for (scenario, needle) in [
        ("pid-400s.toml", "hits the detector envelope"),
        ("pid-400s-lifted.toml", "Euler-angle kinematics singular"),
    ] {
        let o = fluxmap(
            &[
                "simulate",
                &repo(&format!("scenarios/{scenario}")),
                "--map",
                "map.h5",
                "--out",
                "run.h5",
                "--csv",
                "run.csv",
                "--plot",
                "plots",
                "--json",
            ],
            d,
        );
        assert!(!o.status.success(), "{scenario}");
        assert!(o.stdout.is_empty());
        assert!(stderr(&o).contains(needle), "{}", stderr(&o));
        assert_eq!(only_files(d), vec!["map.h5"], "{scenario}");
    }
}
