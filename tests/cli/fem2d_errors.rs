//! `fluxmap fem2d` on bad models: one end-to-end run per kind of model error (issue 3).
//! Each run must exit with status 1, name the problem on stderr (region or label name,
//! model-file line, B–H table line) and leave no output or temporary file behind.

use crate::cli_common as common;

use common::{fluxmap, only_files, repo, stderr};

/// A valid model (mm): a steel yoke and a round coil in an air box with A = 0 on its
/// outside. Each bad model below differs from it by one edit.
const BASE: &str = r#"[problem]
kind = "planar"
length_unit = "mm"
depth = 10.0

[[material]]
name = "steel"
bh_table = "steel.csv"

[[polyline]]
points = [[-40.0, -40.0], [40.0, -40.0], [40.0, 40.0], [-40.0, 40.0]]
closed = true
boundary = "outer"

[[polyline]]
points = [[-20.0, -5.0], [20.0, -5.0], [20.0, 5.0], [-20.0, 5.0]]
closed = true

[[circle]]
center = [0.0, 20.0]
radius = 5.0

[[region]]
name = "air"
label = [-30.0, 30.0]
material = "air"
mesh_size = 4.0

[[region]]
name = "yoke"
label = [0.0, 0.0]
material = "steel"
mesh_size = 2.0

[[region]]
name = "coil"
label = [0.0, 20.0]
material = "air"
mesh_size = 1.0
current_density = 2e6

[[boundary]]
name = "outer"
condition = "dirichlet"
"#;

/// A B–H table whose H falls between its rows 3 and 4 (file line 5).
const NON_MONOTONE_BH: &str = "H_A_per_m,B_T\n0,0\n100,0.5\n300,1.0\n200,1.2\n1000,1.5\n";

/// Files of a fresh model directory.
const INPUTS: [&str; 3] = ["bad.csv", "m.toml", "steel.csv"];

/// Every output option at once, so a failed run has the chance to leave each kind behind.
const ARGS: [&str; 10] = [
    "fem2d",
    "m.toml",
    "--out",
    "r.h5",
    "--vtk",
    "r.vtu",
    "--mesh-out",
    "r.msh",
    "--sample-circle",
    "0.03,8",
];

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    1 + text
        .lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("`{needle}` not in the model"))
}

/// `text` with `from` replaced by `to` (which must occur exactly once).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "`{from}`");
    text.replacen(from, to, 1)
}

/// Write `model` (with the B–H tables) into a fresh directory and run `fluxmap fem2d` on
/// it with every output option and `extra`.
fn run(model: &str, extra: &[&str]) -> (tempfile::TempDir, std::process::Output) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        repo("meshes/data/steel_bh.csv"),
        dir.path().join("steel.csv"),
    )
    .unwrap();
    std::fs::write(dir.path().join("bad.csv"), NON_MONOTONE_BH).unwrap();
    std::fs::write(dir.path().join("m.toml"), model).unwrap();
    let args: Vec<&str> = ARGS.iter().chain(extra).copied().collect();
    let o = fluxmap(&args, dir.path());
    (dir, o)
}

/// Run a bad model: exit status 1 (an error, not a panic) with one `error: …` message,
/// nothing written; returns stderr.
fn run_bad(model: &str, extra: &[&str]) -> String {
    let (dir, o) = run(model, extra);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.starts_with("error: ") && e.trim_end().lines().count() == 1,
        "{e}"
    );
    assert_eq!(only_files(dir.path()), INPUTS, "{e}");
    println!("{e}");
    e
}

fn assert_names(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "`{p}` missing from: {e}");
    }
}

#[test]
fn base_model_solves_and_writes_every_output() {
    let (dir, o) = run(BASE, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut want: Vec<&str> = INPUTS.to_vec();
    want.extend(["r-samples.csv", "r.h5", "r.msh", "r.vtu"]);
    want.sort_unstable();
    assert_eq!(only_files(dir.path()), want);
    // The size estimates checked against the free space (after meshing, before the solve;
    // the samples CSV at plan time) are upper bounds of the files written, not wild ones.
    use fluxmap::io::files::fem2d_result::{fem2d_output_bytes, fem2d_samples_csv_bytes};
    let mesh =
        fluxmap::mesh::read_msh_str(&std::fs::read_to_string(dir.path().join("r.msh")).unwrap())
            .unwrap();
    let est = fem2d_output_bytes(&mesh, BASE.len());
    for (name, estimate) in [
        ("r.h5", est.h5),
        ("r.vtu", est.vtu),
        ("r.msh", est.msh),
        ("r-samples.csv", fem2d_samples_csv_bytes(8)),
    ] {
        let size = std::fs::metadata(dir.path().join(name)).unwrap().len();
        assert!(
            size <= estimate && estimate <= 4 * size + (1 << 18),
            "{name}: {size} bytes written, {estimate} estimated"
        );
    }
}

#[test]
fn unclosed_region_names_the_label_and_the_open_curve() {
    let model = edit(
        BASE,
        "closed = true\nboundary = \"outer\"",
        "closed = false\nboundary = \"outer\"",
    );
    let e = run_bad(&model, &[]);
    assert_names(
        &e,
        &[
            "error: m.toml: label 'air' at (-0.03, 0.03) m is not enclosed",
            "point 0 (-0.04, -0.04) m",
            "point 3 (-0.04, 0.04) m",
            &format!("region 'air' at line {}", line_of(&model, "[-30.0, 30.0]")),
            // The `[[polyline]]` header of the outer box.
            &format!(
                "curves with a free end at line {}",
                line_of(&model, "[[polyline]]")
            ),
        ],
    );
}

#[test]
fn region_without_label_names_a_point_inside_it() {
    let start = BASE.find("[[region]]\nname = \"coil\"").unwrap();
    let end = BASE.find("[[boundary]]").unwrap();
    let model = format!("{}{}", &BASE[..start], &BASE[end..]);
    let e = run_bad(&model, &[]);
    assert_names(
        &e,
        &[
            "error: m.toml: the closed region containing (",
            "has no label",
        ],
    );
    // The point named lies inside the coil circle, the region left without a label.
    let xy = e.split("containing (").nth(1).unwrap();
    let xy = &xy[..xy.find(") m").unwrap()];
    let v: Vec<f64> = xy.split(", ").map(|t| t.parse().unwrap()).collect();
    let r = (v[0] * v[0] + (v[1] - 0.02) * (v[1] - 0.02)).sqrt();
    assert!(r < 0.005, "({}, {}) m is not inside the coil", v[0], v[1]);
}

#[test]
fn overlapping_labels_name_both_labels_and_their_lines() {
    let model = edit(
        BASE,
        "[[boundary]]",
        "[[region]]\nname = \"shim\"\nlabel = [10.0, 0.0]\nmaterial = \"air\"\nmesh_size = 1.0\n\n[[boundary]]",
    );
    let e = run_bad(&model, &[]);
    assert_names(
        &e,
        &[
            "error: m.toml: labels 'yoke' and 'shim' lie in the same closed region",
            &format!("region 'yoke' at line {}", line_of(&model, "[0.0, 0.0]")),
            &format!("region 'shim' at line {}", line_of(&model, "[10.0, 0.0]")),
        ],
    );
}

#[test]
fn unknown_material_names_it_and_its_line() {
    let model = edit(BASE, "material = \"steel\"", "material = \"stele\"");
    let e = run_bad(&model, &[]);
    assert_names(
        &e,
        &[
            &format!("m.toml:{}:", line_of(&model, "\"stele\"")),
            "`region[1].material`",
            "unknown material `stele`",
        ],
    );
}

#[test]
fn non_monotone_bh_table_names_the_table_line() {
    let model = edit(BASE, "\"steel.csv\"", "\"bad.csv\"");
    let e = run_bad(&model, &[]);
    assert_names(
        &e,
        &[
            &format!("m.toml:{}:", line_of(&model, "bad.csv")),
            "`material[0].bh_table`",
            "bad.csv",
            "not strictly monotone at line 5",
            "H = 200 A/m, B = 1.2 T after H = 300 A/m",
        ],
    );
}

#[test]
fn zero_mesh_size_names_the_region_key_and_line() {
    let model = edit(BASE, "mesh_size = 2.0", "mesh_size = 0.0");
    let e = run_bad(&model, &[]);
    assert_names(
        &e,
        &[
            &format!("m.toml:{}:", line_of(&model, "mesh_size = 0.0")),
            "`region[1].mesh_size`",
            "must be > 0 (got 0)",
        ],
    );
    // A zero refinement factor (it divides every mesh size) is a usage error of the flag.
    let (dir, o) = run(BASE, &["--refine", "0"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_names(&e, &["--refine", "`0` is outside [0.001, 1000]"]);
    assert_eq!(only_files(dir.path()), INPUTS, "{e}");
}

#[test]
fn crossing_curves_name_their_model_lines() {
    // Not one of the six kinds, but the same path: the mesher numbers curves in geometry
    // order (segments, arcs, circles, then polyline pieces; the coil circle is curve 0, the
    // yoke box curves 4 to 7), and the message maps them back to the model's tables.
    let model = edit(BASE, "center = [0.0, 20.0]", "center = [0.0, 8.0]");
    let e = run_bad(&model, &[]);
    let yoke = line_of(&model, "[[-20.0, -5.0]") - 1; // its `[[polyline]]` header
    assert_names(
        &e,
        &[
            "curves 0 and 7 intersect at (0.004, 0.005) m",
            &format!("curve 0 at line {}", line_of(&model, "[[circle]]")),
            &format!("curve 7 at line {yoke}"),
        ],
    );
}

#[test]
fn names_reserved_for_the_open_boundary_are_refused() {
    let model = edit(BASE, "name = \"yoke\"", "name = \"kelvin_exterior\"");
    let e = run_bad(&model, &[]);
    assert_names(
        &e,
        &[
            "m.toml:",
            "`region[1].name`",
            "`kelvin_exterior` is reserved",
        ],
    );
    for reserved in ["open_boundary", "kelvin_rim"] {
        let model = edit(
            &BASE.replace("name = \"outer\"", &format!("name = \"{reserved}\"")),
            "boundary = \"outer\"",
            &format!("boundary = \"{reserved}\""),
        );
        let e = run_bad(&model, &[]);
        assert_names(
            &e,
            &[
                // The line of the curve's table, the first [[polyline]].
                &format!("m.toml:{}:", line_of(&model, "[[polyline]]")),
                &format!("`boundary = \"{reserved}\"`"),
                "reserved",
            ],
        );
    }
}
