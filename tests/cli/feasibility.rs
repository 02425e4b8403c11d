//! End-to-end tests of `fluxmap feasibility` on a coarse map of the FCC-hh coils made by
//! `fluxmap fieldmap`: the HDF5 layout read back by hdf5-pure, the ratios against the
//! library model evaluated on the map's own B and ∇B, the JSON against the datasets, the
//! SVG slice, and clean failures (message naming the problem, non-zero exit, no output).

use crate::cli_common;
use cli_common::{fluxmap, only_files, repo, stderr};

use std::path::Path;

use fluxmap::blimp::feasibility::{FeasibilityModel, FeasibilityParams};
use fluxmap::io::files::feasibility_map::read_feasibility_map;
use fluxmap::io::files::vehicle_toml::load_vehicle;
use fluxmap::io::formats::h5read::read_attr;
use fluxmap::io::formats::h5write::AttrValue;
use fluxmap::math::{Mat3, Vec3};

fn map(dir: &Path) {
    let o = fluxmap(
        &[
            "fieldmap",
            "--x",
            "-2:2:3",
            "--y=-12:0:4",
            "--z",
            "-44:-34:5",
            "--out",
            "map.h5",
        ],
        dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

fn run(dir: &Path, extra: &[&str]) -> std::process::Output {
    let vehicle = repo("vehicles/balloon1.toml");
    let mut args = vec![
        "feasibility",
        "--map",
        "map.h5",
        "--vehicle",
        &vehicle,
        "--out",
        "feas.h5",
    ];
    args.extend_from_slice(extra);
    fluxmap(&args, dir)
}

fn f64s(f: &hdf5_pure::File, name: &str) -> (Vec<u64>, Vec<f64>) {
    let d = f.dataset(name).unwrap();
    (d.shape().unwrap(), d.read_f64().unwrap())
}

fn u8s(f: &hdf5_pure::File, name: &str) -> (Vec<u64>, Vec<u8>) {
    let d = f.dataset(name).unwrap();
    (d.shape().unwrap(), d.read_u8().unwrap())
}

#[test]
fn coarse_map_gives_the_library_ratios_in_the_spec_layout() {
    let dir = tempfile::tempdir().unwrap();
    map(dir.path());
    let o = run(
        dir.path(),
        &[
            "--moment-max",
            "0.05",
            "--vtk",
            "feas.vti",
            "--plot",
            "slice.svg",
            "--slice",
            "x=0.4",
            "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        only_files(dir.path()),
        ["feas.h5", "feas.vti", "map.h5", "slice.svg"]
    );
    let f = hdf5_pure::File::open(dir.path().join("feas.h5")).unwrap();
    let (shape, ratio) = f64s(&f, "/ratio");
    assert_eq!(shape, [3, 4, 5, 6]);
    let (fshape, feasible) = u8s(&f, "/feasible");
    assert_eq!(fshape, [3, 4, 5]);
    let (_, limiting) = u8s(&f, "/limiting_channel");
    let (lshape, limit) = f64s(&f, "/moment_limit");
    assert_eq!(lshape, [3, 4, 5]);
    assert_eq!(f64s(&f, "/grid/y").1, [-12.0, -8.0, -4.0, 0.0]);
    let attr = |name| read_attr(dir.path().join("feas.h5"), "/", name).unwrap();
    let vehicle_text = std::fs::read_to_string(repo("vehicles/balloon1.toml")).unwrap();
    assert_eq!(attr("vehicle_toml"), AttrValue::Str(vehicle_text));
    assert_eq!(attr("moment_max_Am2"), AttrValue::F64(0.05));
    assert_eq!(attr("tilt_max_deg"), AttrValue::F64(10.0));
    assert_eq!(
        attr("channels"),
        AttrValue::Str("starboard,port,vertical,roll_tilt,pitch_tilt,sway_drift".into())
    );
    // The library reader gives back what hdf5-pure sees.
    let file = read_feasibility_map(&dir.path().join("feas.h5")).unwrap();
    assert_eq!(file.map.batch.ratio, ratio);
    assert_eq!(file.map.batch.limiting, limiting);
    assert_eq!(file.map.batch.moment_limit_am2, limit);
    let flags: Vec<u8> = file
        .map
        .batch
        .feasible
        .iter()
        .map(|&f| u8::from(f))
        .collect();
    assert_eq!(flags, feasible);
    assert_eq!(file.map.grid.shape(), [3, 4, 5]);
    assert_eq!(file.channels.len(), 6);
    assert_eq!(file.channels[5], "sway_drift");
    assert_eq!(
        (
            file.moment_max_am2,
            file.tilt_max_deg,
            file.drift_max_m_s,
            file.yaw_deg
        ),
        (0.05, 10.0, 0.1, 0.0)
    );
    assert_eq!(file.fixed_moment_body_am2, Vec3::zeros());
    assert_eq!((file.capacities.len(), file.trim.len()), (6, 6));
    assert_eq!(file.map_path, "map.h5");

    // The library model on the map's own B and gradB.
    let m = hdf5_pure::File::open(dir.path().join("map.h5")).unwrap();
    let (_, b) = f64s(&m, "/B");
    let (_, g) = f64s(&m, "/gradB");
    let model = FeasibilityModel::new(
        &load_vehicle(Path::new(&repo("vehicles/balloon1.toml"))).unwrap(),
        FeasibilityParams {
            moment_max_am2: 0.05,
            fixed_moment_body_am2: Vec3::zeros(),
            tilt_max_rad: 10f64.to_radians(),
            drift_max_m_s: 0.1,
            yaw_rad: 0.0,
        },
    )
    .unwrap();
    let mut expect = [0.0; 6];
    for p in 0..60 {
        let bp = Vec3::from_column_slice(&b[3 * p..3 * p + 3]);
        let gp = Mat3::from_row_slice(&g[9 * p..9 * p + 9]);
        model.ratios(&bp, &gp, &mut expect);
        for c in 0..6 {
            let r = ratio[6 * p + c];
            assert!((r - expect[c]).abs() <= 1e-12 * expect[c], "{p} {c}");
        }
        let worst = expect.iter().cloned().fold(0.0, f64::max);
        assert_eq!(feasible[p] == 1, worst <= 1.0);
        assert_eq!(expect[limiting[p] as usize], worst);
        // At the moment limit the largest ratio is exactly 1.
        let at_limit = FeasibilityModel::new(
            &load_vehicle(Path::new(&repo("vehicles/balloon1.toml"))).unwrap(),
            FeasibilityParams {
                moment_max_am2: limit[p],
                ..*model.params()
            },
        )
        .unwrap()
        .worst_demands(&bp, &gp);
        let top = at_limit
            .iter()
            .zip(model.capacities())
            .map(|(d, c)| d / c)
            .fold(0.0, f64::max);
        assert!((top - 1.0).abs() < 1e-9, "{p}: {top}");
    }

    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let s = &json["summary"];
    let count = feasible.iter().filter(|&&v| v == 1).count();
    assert_eq!(s["feasible_points"], count);
    assert!(count > 0 && count < 60, "a mixed map: {count} of 60");
    assert_eq!(s["slice"]["value_m"], 0.0);
    let max_port = ratio.iter().skip(1).step_by(6).cloned().fold(0.0, f64::max);
    assert_eq!(s["channels"]["port"]["max_ratio"], max_port);

    // The slice plot: three heat maps of 5 (z) × 4 (y) cells and the feasible outline.
    let svg = std::fs::read_to_string(dir.path().join("slice.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let panels = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("panel"))
        .count();
    assert_eq!(panels, 3);
    assert_eq!(
        doc.descendants()
            .filter(|n| n.attribute("class") == Some("outline"))
            .count(),
        3
    );
}

fn fails(dir: &Path, extra: &[&str], needle: &str) {
    let before = only_files(dir);
    let o = run(dir, extra);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains(needle), "{needle:?} not in {e}");
    assert_eq!(only_files(dir), before, "no output on failure");
}

#[test]
fn bad_inputs_are_refused_without_output() {
    let dir = tempfile::tempdir().unwrap();
    map(dir.path());
    let plot = ["--plot", "p.svg"];
    fails(dir.path(), &["--moment-max", "0"], "--moment-max");
    fails(dir.path(), &["--moment-max", "-1"], "--moment-max");
    fails(
        dir.path(),
        &["--moment-max", "1", "--tilt-max-deg", "95"],
        "--tilt-max-deg",
    );
    fails(
        dir.path(),
        &["--moment-max", "1", plot[0], plot[1], "--slice", "y=3"],
        "outside the map",
    );
    fails(
        dir.path(),
        &["--moment-max", "1", plot[0], plot[1], "--slice", "w=0"],
        "unknown axis",
    );
    std::fs::write(dir.path().join("junk.h5"), "not hdf5").unwrap();
    // The run fails, naming `needle`, and leaves the directory as it was.
    let refused = |map: &str, vehicle: &str, needle: &str| {
        let before = only_files(dir.path());
        let o = fluxmap(
            &[
                "feasibility",
                "--map",
                map,
                "--vehicle",
                vehicle,
                "--moment-max",
                "1",
                "--out",
                "feas.h5",
            ],
            dir.path(),
        );
        assert!(!o.status.success());
        assert!(stderr(&o).contains(needle), "{}", stderr(&o));
        assert_eq!(only_files(dir.path()), before);
    };
    let vehicle = repo("vehicles/balloon1.toml");
    for (map, needle) in [("junk.h5", "junk.h5"), ("missing.h5", "missing.h5")] {
        refused(map, &vehicle, needle);
    }
    let text = std::fs::read_to_string(&vehicle).unwrap();
    std::fs::write(
        dir.path().join("bad.toml"),
        text.replace("mass_kg = 0.058", "mass_kg = -0.058"),
    )
    .unwrap();
    refused("map.h5", "bad.toml", "mass_kg");
}
