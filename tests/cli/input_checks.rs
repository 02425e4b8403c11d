//! Values checked at the boundary (issue 11 items 5–8): arrays of the wrong length, values
//! outside the documented ranges, models without sources, command-line counts and
//! magnitudes, and files validated even where options replace their values. Every case
//! must fail promptly (exit 1) with a message naming the file, line and key (or the
//! option), and write nothing.

use crate::cli_common;

use std::path::Path;
use std::process::Output;

use cli_common::{only_files, repo};

/// Run `fluxmap` with `args` in `dir`, failing on a hang ([`cli_common::HANG_GUARD`]).
fn fluxmap_guarded(args: &[&str], dir: &Path) -> Output {
    cli_common::fluxmap_within(args, dir, cli_common::HANG_GUARD)
}

/// Run a command that must be refused: exit 1, stderr containing every one of `want`, and
/// no file left in `dir` other than `inputs`.
fn refused(args: &[&str], dir: &Path, inputs: &[&str], want: &[&str]) -> String {
    refused_with(1, args, dir, inputs, want)
}

/// A command-line value refused by its parser: a usage error (exit 2), otherwise as
/// [`refused`].
fn bad_usage(args: &[&str], dir: &Path, inputs: &[&str], want: &[&str]) -> String {
    refused_with(2, args, dir, inputs, want)
}

fn refused_with(code: i32, args: &[&str], dir: &Path, inputs: &[&str], want: &[&str]) -> String {
    let o = fluxmap_guarded(args, dir);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    for w in want {
        assert!(err.contains(w), "{args:?}: want {w:?} in: {err}");
    }
    let mut expected: Vec<String> = inputs.iter().map(|s| s.to_string()).collect();
    expected.sort();
    assert_eq!(only_files(dir), expected, "{args:?} left files");
    err
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    1 + text
        .lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("{needle:?} not in the text"))
}

const SOLENOID: &str = "[[solenoid]]\nname = \"main\"\ncenter = [0.0, 0.0, 0.0]\n\
    axis = [0.0, 0.0, 1.0]\ninner_radius = 5.45\nouter_radius = 6.0\nlength = 19.0\n\
    current_density = 6.757259e6\n";

/// `probe` and `fieldmap` on a source file whose `from` is replaced by `to`: refused
/// promptly, naming the file, the line and `key`.
fn source_refused(from: &str, to: &str, key: &str, what: &str) {
    let dir = tempfile::tempdir().unwrap();
    let text = SOLENOID.replace(from, to);
    assert_ne!(text, SOLENOID, "{from:?} not in the model");
    std::fs::write(dir.path().join("s.toml"), &text).unwrap();
    let place = format!("s.toml:{}:", line_of(&text, to.lines().next().unwrap()));
    let want = [place.as_str(), key, what];
    refused(
        &["probe", "s.toml", "--line", "0,0,0:1,1,1:3"],
        dir.path(),
        &["s.toml"],
        &want,
    );
    refused(
        &[
            "fieldmap",
            "s.toml",
            "--x=-1:1:3",
            "--y=-1:1:3",
            "--z=-1:1:3",
            "--out",
            "m.h5",
        ],
        dir.path(),
        &["s.toml"],
        &want,
    );
}

#[test]
fn source_arrays_with_extra_elements_are_refused() {
    source_refused(
        "center = [0.0, 0.0, 0.0]",
        "center = [0, 0, 1, 9]",
        "center",
        "invalid length 4",
    );
    source_refused(
        "axis = [0.0, 0.0, 1.0]",
        "axis = [0, 0, 1, 0]",
        "axis",
        "exactly 3",
    );
}

#[test]
fn huge_solenoid_sizes_and_positions_are_refused_promptly() {
    source_refused(
        "outer_radius = 6.0",
        "outer_radius = 1e308",
        "`solenoid[0].outer_radius`",
        "must lie in",
    );
    source_refused(
        "length = 19.0",
        "length = 1e308",
        "`solenoid[0].length`",
        "must lie in",
    );
    source_refused(
        "center = [0.0, 0.0, 0.0]",
        "center = [0.0, 0.0, 1e308]",
        "`solenoid[0].center[2]`",
        "must lie in",
    );
}

#[test]
fn huge_currents_are_refused_not_written_as_inf() {
    source_refused(
        "current_density = 6.757259e6",
        "current_density = 1e308",
        "`solenoid[0].current_density`",
        "A/m²",
    );
    source_refused(
        "current_density = 6.757259e6",
        "central_field = 1e308",
        "`solenoid[0].central_field`",
        "T",
    );
    let dir = tempfile::tempdir().unwrap();
    let text = "[[loop]]\ncenter = [0, 0, 0]\naxis = [0, 0, 1]\nradius = 1.0\ncurrent = 1e308\n";
    std::fs::write(dir.path().join("l.toml"), text).unwrap();
    refused(
        &["probe", "l.toml", "--line", "0,0,0:1,1,1:3"],
        dir.path(),
        &["l.toml"],
        &["l.toml:5:", "`loop[0].current`", "must lie in"],
    );
}

#[test]
fn huge_axis_components_are_normalised_not_called_zero() {
    let dir = tempfile::tempdir().unwrap();
    let text = SOLENOID.replace("axis = [0.0, 0.0, 1.0]", "axis = [1e308, 1e308, 1e308]");
    std::fs::write(dir.path().join("s.toml"), text).unwrap();
    let o = fluxmap_guarded(
        &[
            "probe",
            "s.toml",
            "--line",
            "0,0,0:1,1,1:3",
            "--out",
            "p.csv",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_source_file_without_sources_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("empty.toml"), "# nothing here\n").unwrap();
    for args in [
        &["probe", "empty.toml", "--line", "0,0,0:1,1,1:3"][..],
        &[
            "fieldmap",
            "empty.toml",
            "--x=-1:1:3",
            "--y=-1:1:3",
            "--z=-1:1:3",
            "--out",
            "m.h5",
        ][..],
    ] {
        refused(
            args,
            dir.path(),
            &["empty.toml"],
            &["empty.toml", "no source"],
        );
    }
}

#[test]
fn command_line_counts_and_coordinates_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let src = repo("fields/fcc-hh.toml");
    bad_usage(
        &["probe", &src, "--line", "0,0,0:0,0,1:1000000000"],
        dir.path(),
        &[],
        &["--line", "1000000000", "10000000"],
    );
    bad_usage(
        &["probe", &src, "--line", "1e308,0,0:-1e308,0,0:3"],
        dir.path(),
        &[],
        &["--line", "1e308", "1e6 m"],
    );
    bad_usage(
        &["fieldmap", "--x=-1e308:1e308:3", "--out", "m.h5"],
        dir.path(),
        &[],
        &["--x", "1e308", "1e6 m"],
    );
    bad_usage(
        &["fieldmap", "--x=-1:1:100000000", "--out", "m.h5"],
        dir.path(),
        &[],
        &["--x", "at most 10000000 points"],
    );
    std::fs::write(dir.path().join("m.toml"), FEM2D).unwrap();
    bad_usage(
        &[
            "fem2d",
            "m.toml",
            "--out",
            "o.h5",
            "--sample-circle",
            "10,1000000000",
        ],
        dir.path(),
        &["m.toml"],
        &["--sample-circle", "10,1000000000"],
    );
    std::fs::write(dir.path().join("motor.toml"), MOTOR).unwrap();
    refused(
        &[
            "torque-sweep",
            "motor.toml",
            "--out",
            "s.csv",
            "--angles",
            "0:90:1000000000",
        ],
        dir.path(),
        &["m.toml", "motor.toml"],
        &["--angles", "at most 100000 angles"],
    );
}

const MOTOR: &str = "[magnet]\nradius_mm = 5.0\nlength_mm = 20.0\n\n[cover]\nmu_r = 1000.0\n\n\
    [mesh]\nsize_mm = 2.0\norder = 1\n\n[sweep]\nfields_T = [0.1, 0.3]\nangles = \"0:90:4\"\n";

#[test]
fn torque_sweep_validates_the_file_where_options_replace_it() {
    for (from, to, key, option) in [
        (
            "size_mm = 2.0",
            "size_mm = nan",
            "`mesh.size_mm`",
            "--mesh-size=1",
        ),
        ("order = 1", "order = 0", "`mesh.order`", "--order=2"),
        (
            "angles = \"0:90:4\"",
            "angles = \"zz\"",
            "`sweep.angles`",
            "--angles=0:90:3",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let text = MOTOR.replace(from, to);
        std::fs::write(dir.path().join("motor.toml"), &text).unwrap();
        let place = format!("motor.toml:{}:", line_of(&text, to));
        refused(
            &["torque-sweep", "motor.toml", "--out", "s.csv", option],
            dir.path(),
            &["motor.toml"],
            &[&place, key],
        );
    }
}

#[test]
fn vehicle_gravity_and_extreme_values_are_refused() {
    let good = std::fs::read_to_string(repo("vehicles/balloon1.toml")).unwrap();
    for (from, to, key, what) in [
        (
            "gravity_m_s2 = 9.81",
            "gravity_m_s2 = 0",
            "`vehicle.gravity_m_s2`",
            "no weight",
        ),
        (
            "gravity_m_s2 = 9.81",
            "gravity_m_s2 = 1e308",
            "`vehicle.gravity_m_s2`",
            "must lie in",
        ),
        (
            "buoyancy_N = 0.3532",
            "buoyancy_N = 1e308",
            "`vehicle.buoyancy_N`",
            "must lie in",
        ),
        (
            "air_density_kg_m3 = 1.2",
            "air_density_kg_m3 = 1e308",
            "`hull.air_density_kg_m3`",
            "must lie in",
        ),
        (
            "linear = [0.01, 0.01, 0.01,",
            "linear = [1e308, 1e308, 1e308,",
            "`damping.linear[0]`",
            "must lie in",
        ),
        (
            "cg_m = [0.0, 0.0, 0.1858]",
            "cg_m = [0.0, 0.0, 0.1858, 0.0]",
            "cg_m",
            "invalid length 4",
        ),
        (
            "linear = [0.01,",
            "linear = [0.0, 0.01,",
            "linear",
            "invalid length 7",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let text = good.replacen(from, to, 1);
        assert_ne!(text, good, "{from:?} not in the vehicle");
        std::fs::write(dir.path().join("v.toml"), &text).unwrap();
        let place = format!("v.toml:{}:", line_of(&text, to));
        refused(
            &["blimp", "analyze", "v.toml"],
            dir.path(),
            &["v.toml"],
            &[&place, key, what],
        );
    }
}

/// A scenario flying `v.toml` (a copy of the shipped vehicle) with no field map.
const SCENARIO: &str = "vehicle = \"v.toml\"\n[route]\n\
    via_fcc_m = [[0, -10, -40], [0, 12, -40], [0, 12, 40]]\n\
    durations_s = [100, 200]\nblends_s = [5, 10, 5]\ndt_s = 0.1\n\
    [controller]\nkind = \"computed_torque\"\nallocation_weights = [1, 1, 1, 1, 1, 1]\n\
    [monte_carlo]\npercentiles = [5, 50, 95]\n";

#[test]
fn scenario_arrays_and_values_are_checked() {
    let vehicle = std::fs::read_to_string(repo("vehicles/balloon1.toml")).unwrap();
    for (from, to, key, what) in [
        (
            "[0, 12, 40]]",
            "[0, 12, 40, 1]]",
            "via_fcc_m",
            "invalid length 4",
        ),
        (
            "[1, 1, 1, 1, 1, 1]",
            "[1, 1, 1, 1, 1, 1, 1]",
            "allocation_weights",
            "invalid length 7",
        ),
        (
            "durations_s = [100, 200]",
            "durations_s = [100, 1e308]",
            "`route.durations_s[1]`",
            "must lie in",
        ),
        ("dt_s = 0.1", "dt_s = 1e-9", "`route.dt_s`", "must lie in"),
        (
            "percentiles = [5, 50, 95]",
            "percentiles = [5, 50, 195]",
            "`monte_carlo.percentiles[2]`",
            "[0, 100]",
        ),
        (
            "percentiles = [5, 50, 95]",
            "percentiles = [5, 50, 5]",
            "`monte_carlo.percentiles[2]`",
            "5 is given twice",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("v.toml"), &vehicle).unwrap();
        let text = SCENARIO.replace(from, to);
        assert_ne!(text, SCENARIO, "{from:?} not in the scenario");
        std::fs::write(dir.path().join("s.toml"), &text).unwrap();
        let place = format!("s.toml:{}:", line_of(&text, to));
        refused(
            &["simulate", "s.toml", "--out", "run.h5"],
            dir.path(),
            &["s.toml", "v.toml"],
            &[&place, key, what],
        );
    }
}

const FEM2D: &str = "[problem]\nkind = \"planar\"\nlength_unit = \"mm\"\ndepth = 30.0\n\n\
    [open_boundary]\ncenter = [0.0, 0.0]\nradius = 100.0\nmesh_size = 5.0\n\n\
    [[material]]\nname = \"N42\"\nmu_r = 1.05\ncoercivity = 994529.0\n\
    magnetization_angle_deg = 90.0\n\n[[circle]]\ncenter = [0.0, 0.0]\nradius = 8.0\n\n\
    [[region]]\nlabel = [0.0, 0.0]\nmaterial = \"N42\"\nmesh_size = 2.0\n\n\
    [[region]]\nlabel = [50.0, 0.0]\nmaterial = \"air\"\nmesh_size = 4.0\n";

#[test]
fn fem2d_arrays_sizes_and_mesh_sizes_are_checked() {
    for (from, to, key, what) in [
        (
            "label = [50.0, 0.0]",
            "label = [50.0, 0.0, 1.0]",
            "label",
            "invalid length 3",
        ),
        (
            "radius = 8.0",
            "radius = 1e308",
            "`circle[0].radius`",
            "must lie in",
        ),
        (
            "mesh_size = 2.0",
            "mesh_size = 1e-9",
            "`region[0].mesh_size`",
            "extent",
        ),
        (
            "mesh_size = 4.0",
            "mesh_size = nan",
            "`region[1].mesh_size`",
            "not a finite number",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let text = FEM2D.replace(from, to);
        assert_ne!(text, FEM2D, "{from:?} not in the model");
        std::fs::write(dir.path().join("m.toml"), &text).unwrap();
        let place = format!("m.toml:{}:", line_of(&text, to));
        refused(
            &["fem2d", "m.toml", "--out", "o.h5"],
            dir.path(),
            &["m.toml"],
            &[&place, key, what],
        );
    }
}
