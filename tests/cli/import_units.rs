//! End-to-end tests of `fluxmap import` units (issue 11 item 9) and of the exact shapes and
//! byte-order marks of the CSV readers (`probe --points`, `dipole-fit`): the units a CST,
//! COMSOL or Opera header states are applied and recorded, contradictions and non-static
//! tables are refused with file:line, and nothing is written on error.

use std::path::Path;

use fluxmap::io::formats::h5read::{read_attr, read_dataset_f64};
use fluxmap::io::formats::h5write::AttrValue;
use fluxmap::magnet::TorqueModel;
use fluxmap::math::MU0;

use crate::cli_common;
use cli_common::{fluxmap, only_files, repo, stderr};

/// Rows of a 3×2×2 grid with x, y, z = `step` × (i, j, k) and a uniform field `f`, written by
/// `row(point, field)`.
fn grid_rows(step: f64, f: [f64; 3], row: impl Fn([f64; 3], [f64; 3]) -> String) -> String {
    let mut s = String::new();
    for k in 0..2 {
        for j in 0..2 {
            for i in 0..3 {
                s += &row([i as f64 * step, j as f64 * step, k as f64 * step], f);
            }
        }
    }
    s
}

fn ws_row(p: [f64; 3], f: [f64; 3]) -> String {
    format!(
        "{:?} {:?} {:?} {:?} {:?} {:?}\n",
        p[0], p[1], p[2], f[0], f[1], f[2]
    )
}

fn import(dir: &Path, table: &str, extra: &[&str]) -> std::process::Output {
    std::fs::write(dir.join("t.txt"), table).unwrap();
    let mut args = vec!["import", "t.txt", "--out", "map.h5", "--json"];
    args.extend(extra);
    fluxmap(&args, dir)
}

fn json(o: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&o.stdout).unwrap()
}

fn attr_str(path: &Path, name: &str) -> String {
    match read_attr(path, "/", name).unwrap() {
        AttrValue::Str(s) => s,
        other => panic!("{name}: {other:?}"),
    }
}

fn attr_f64(path: &Path, name: &str) -> f64 {
    match read_attr(path, "/", name).unwrap() {
        AttrValue::F64(v) => v,
        other => panic!("{name}: {other:?}"),
    }
}

/// Every node's B (T) equals `want` to a relative `tol`.
fn assert_uniform_b(map: &Path, want: [f64; 3], tol: f64) {
    let (shape, b) = read_dataset_f64(map, "/B").unwrap();
    assert_eq!(shape, vec![3, 2, 2, 3]);
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for n in 0..12 {
        for c in 0..3 {
            assert!(
                (b[3 * n + c] - want[c]).abs() <= tol * scale,
                "B[{n}][{c}] = {} T, want {} T",
                b[3 * n + c],
                want[c]
            );
        }
    }
}

fn assert_grid_x(map: &Path, want_m: [f64; 3]) {
    let (_, x) = read_dataset_f64(map, "/grid/x").unwrap();
    assert_eq!(x.len(), 3);
    for (a, b) in x.iter().zip(want_m) {
        assert!((a - b).abs() < 1e-15, "grid x {x:?}, want {want_m:?}");
    }
}

#[test]
fn cst_h_table_in_mm_gives_mu0_h_on_a_metre_grid() {
    // The case: read as tesla on a metre grid this was |B| = 795 775 T, spacing 10 m.
    let dir = tempfile::tempdir().unwrap();
    let h = [1000.0, -2000.0, 795_774.715_459_476_7];
    let mut table = String::from(
        "            x [mm]           y [mm]           z [mm]       HxRe [A/m]       HxIm [A/m]       HyRe [A/m]       HyIm [A/m]       HzRe [A/m]       HzIm [A/m]\n",
    );
    table += &"-".repeat(150);
    table += "\n";
    table += &grid_rows(10.0, h, |p, f| {
        format!(
            "{:?} {:?} {:?} {:?} 0 {:?} 0 {:?} 0\n",
            p[0], p[1], p[2], f[0], f[1], f[2]
        )
    });
    let o = import(dir.path(), &table, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let map = dir.path().join("map.h5");
    assert_uniform_b(&map, h.map(|v| MU0 * v), 1e-15);
    assert_grid_x(&map, [0.0, 0.01, 0.02]);
    let j = json(&o);
    let s = &j["summary"];
    assert_eq!(s["spacing_m"][0], 0.01);
    assert!(
        (s["max_bmag_t"].as_f64().unwrap() - 1.0).abs() < 1e-5,
        "{s}"
    );
    let u = &s["source_units"];
    assert_eq!(u["length_unit"], "mm");
    assert_eq!(u["length_from"], "header");
    assert_eq!(u["field_quantity"], "H");
    assert_eq!(u["field_unit"], "A/m");
    assert_eq!(u["field_to_t"], MU0);
    // The root attributes say the same, and state the conversion.
    assert_eq!(attr_str(&map, "source_length_unit"), "mm");
    assert_eq!(attr_f64(&map, "source_length_to_m"), 1e-3);
    assert_eq!(attr_str(&map, "source_field_quantity"), "H");
    assert_eq!(attr_str(&map, "source_field_unit"), "A/m");
    assert_eq!(attr_f64(&map, "source_field_to_T"), MU0);
    assert!(attr_str(&map, "field_conversion").contains("B = mu0 H"));
    let su = attr_str(&map, "source_units");
    assert!(su.contains("mm") && su.contains("A/m"), "{su}");
}

#[test]
fn cm_and_gauss_table() {
    let dir = tempfile::tempdir().unwrap();
    let table = format!(
        "x [cm] y [cm] z [cm] Bx [G] By [G] Bz [G]\n{}",
        grid_rows(2.0, [10_000.0, 0.0, -5_000.0], ws_row)
    );
    let o = import(dir.path(), &table, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let map = dir.path().join("map.h5");
    assert_uniform_b(&map, [1.0, 0.0, -0.5], 1e-15);
    assert_grid_x(&map, [0.0, 0.02, 0.04]);
    assert_eq!(attr_str(&map, "source_length_unit"), "cm");
    assert_eq!(attr_str(&map, "source_field_unit"), "G");
    assert_eq!(attr_str(&map, "source_field_quantity"), "B");
    assert_eq!(attr_f64(&map, "source_field_to_T"), 1e-4);
}

#[test]
fn opera_table_with_count_and_terminator_lines() {
    let dir = tempfile::tempdir().unwrap();
    let table = format!(
        "           3           2           2           2\n 1 X [MM]\n 2 Y [MM]\n 3 Z [MM]\n 4 BX [GAUSS]\n 5 BY [GAUSS]\n 6 BZ [GAUSS]\n 0\n{}",
        grid_rows(5.0, [0.0, 20.0, 3.0], |p, f| {
            format!(
                "  {:.12E}  {:.12E}  {:.12E}  {:.12E}  {:.12E}  {:.12E}\n",
                p[0], p[1], p[2], f[0], f[1], f[2]
            )
        })
    );
    let o = import(dir.path(), &table, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let map = dir.path().join("map.h5");
    assert_uniform_b(&map, [0.0, 2e-3, 3e-4], 1e-14);
    assert_grid_x(&map, [0.0, 0.005, 0.01]);
    // The count line must match the rows.
    let bad = table.replacen("           3", "           4", 1);
    let o = import(dir.path(), &bad, &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("t.txt:1:"), "{}", stderr(&o));
    assert!(stderr(&o).contains("16 nodes"), "{}", stderr(&o));
}

#[test]
fn comsol_tables_with_units_in_the_names_or_a_length_unit_line() {
    let dir = tempfile::tempdir().unwrap();
    // Units in the column names, comma separated, extra column.
    let table = format!(
        "% Model: magnet.mph\n% x (mm),y (mm),z (mm),mf.normB (mT),mf.Bx (mT),mf.By (mT),mf.Bz (mT)\n{}",
        grid_rows(1.0, [100.0, 200.0, -300.0], |p, f| format!(
            "{:?},{:?},{:?},374.2,{:?},{:?},{:?}\n",
            p[0], p[1], p[2], f[0], f[1], f[2]
        ))
    );
    let o = import(dir.path(), &table, &["--units", "mm"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let map = dir.path().join("map.h5");
    assert_uniform_b(&map, [0.1, 0.2, -0.3], 1e-15);
    assert_grid_x(&map, [0.0, 0.001, 0.002]);
    assert_eq!(attr_str(&map, "source_field_unit"), "mT");
    // A spreadsheet export: `% Length unit` and the coordinates unitless, columns reordered.
    let table = format!(
        "% Model:              magnet.mph\n% Version:            COMSOL 6.1.0.252\n% Dimension:          3\n% Nodes:              12\n% Expressions:        3\n% Description:        Magnetic flux density, x-component, y-component, z-component\n% Length unit:        mm\n% Z                       Y                        X                        mf.Bz (T)                mf.By (T)                mf.Bx (T)\n{}",
        grid_rows(4.0, [0.1, 0.2, 0.3], |p, f| format!(
            "{:?}  {:?}  {:?}  {:?}  {:?}  {:?}\n",
            p[2], p[1], p[0], f[2], f[1], f[0]
        ))
    );
    let o = import(dir.path(), &table, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_uniform_b(&map, [0.1, 0.2, 0.3], 1e-15);
    assert_grid_x(&map, [0.0, 0.004, 0.008]);
    assert_eq!(json(&o)["summary"]["source_units"]["length_from"], "header");
}

/// `import` of `table` fails, naming `needles`, and leaves only the table.
fn refused(table: &str, extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let o = import(dir.path(), table, extra);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    for n in needles {
        assert!(stderr(&o).contains(n), "`{n}` not in: {}", stderr(&o));
    }
    assert_eq!(only_files(dir.path()), vec!["t.txt"]);
}

#[test]
fn non_zero_imaginary_part_is_refused_naming_line_and_column() {
    let mut table = String::from(
        "x [mm] y [mm] z [mm] BxRe [Vs/m^2] BxIm [Vs/m^2] ByRe [Vs/m^2] ByIm [Vs/m^2] BzRe [Vs/m^2] BzIm [Vs/m^2]\n----\n",
    );
    table += &grid_rows(1.0, [1.0, 2.0, 3.0], |p, f| {
        format!(
            "{:?} {:?} {:?} {:?} 0 {:?} 0 {:?} 0\n",
            p[0], p[1], p[2], f[0], f[1], f[2]
        )
    });
    // Line 7 = the fifth row.
    let mut lines: Vec<String> = table.lines().map(String::from).collect();
    lines[6] = lines[6].replacen(" 2.0 0 ", " 2.0 0.001 ", 1);
    refused(
        &(lines.join("\n") + "\n"),
        &[],
        &["t.txt:7:", "ByIm", "0.001", "imaginary"],
    );
}

#[test]
fn header_units_contradicting_units_flag_are_refused() {
    let table = format!(
        "x [mm] y [mm] z [mm] Bx [T] By [T] Bz [T]\n{}",
        grid_rows(1.0, [1.0, 0.0, 0.0], ws_row)
    );
    refused(
        &table,
        &["--units", "cm"],
        &["t.txt:1:", "mm", "--units cm"],
    );
    refused(
        &table.replacen("Bx [T]", "Bx [A/m]", 1),
        &[],
        &["t.txt:1:", "`Bx`", "A/m"],
    );
    refused(
        &table.replacen("Bx [T]", "Bx [furlong]", 1),
        &[],
        &["t.txt:1:", "furlong"],
    );
}

#[test]
fn headerless_table_warns_about_the_assumed_units() {
    let dir = tempfile::tempdir().unwrap();
    let table = grid_rows(1.0, [0.5, 0.0, 0.0], ws_row);
    let o = import(dir.path(), &table, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: t.txt: the table states no length unit") && err.contains("metres"),
        "{err}"
    );
    assert!(
        err.contains("no field unit") && err.contains("B in T"),
        "{err}"
    );
    let map = dir.path().join("map.h5");
    assert_grid_x(&map, [0.0, 1.0, 2.0]);
    assert_eq!(
        json(&o)["summary"]["source_units"]["length_from"],
        "assumed"
    );
    // --units answers the length question; the field one remains.
    let o = import(dir.path(), &table, &["--units", "in"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("no length unit"), "{}", stderr(&o));
    assert!(stderr(&o).contains("no field unit"), "{}", stderr(&o));
    assert_grid_x(&map, [0.0, 0.0254, 0.0508]);
    assert_eq!(attr_str(&map, "source_length_unit"), "in");
}

#[test]
fn ragged_rows_and_duplicate_columns_are_refused_with_file_and_line() {
    let rows = grid_rows(1.0, [1.0, 0.0, 0.0], ws_row);
    let table = format!("x [m] y [m] z [m] Bx [T] By [T] Bz [T]\n{rows}");
    let mut lines: Vec<&str> = table.lines().collect();
    let long = format!("{} 7", lines[3]);
    lines[3] = &long;
    refused(
        &(lines.join("\n") + "\n"),
        &[],
        &["t.txt:4:", "7 columns", "6"],
    );
    refused(
        &table.replacen("By [T]", "Bx [T]", 1),
        &[],
        &["t.txt:1:", "`Bx` appears twice"],
    );
    // Headerless: each row like the first.
    let mut lines: Vec<&str> = rows.lines().collect();
    let short = "0.0 1.0 0.0 1.0 0.0";
    lines[2] = short;
    refused(&(lines.join("\n") + "\n"), &[], &["t.txt:3:", "5 columns"]);

    // probe --points.
    let dir = tempfile::tempdir().unwrap();
    let probe = |csv: &str| {
        std::fs::write(dir.path().join("pts.csv"), csv).unwrap();
        fluxmap(
            &[
                "probe",
                &repo("fields/fcc-hh.toml"),
                "--points",
                "pts.csv",
                "--out",
                "o.csv",
            ],
            dir.path(),
        )
    };
    for (csv, needles) in [
        (
            "x_m,y_m,z_m\n0,0,1\n0,0,2,9\n",
            &["pts.csv:3:", "4 columns", "3"][..],
        ),
        (
            "x_m,y_m,z_m\n0,0,1\n0,0,2,\n",
            &["pts.csv:3:", "4 columns"][..],
        ),
        (
            "x_m,y_m,z_m,x_m\n0,0,1,0\n",
            &["pts.csv:1:", "`x_m` appears twice"][..],
        ),
    ] {
        let o = probe(csv);
        assert_eq!(o.status.code(), Some(1), "{csv}: {}", stderr(&o));
        for n in needles {
            assert!(stderr(&o).contains(n), "`{n}` not in: {}", stderr(&o));
        }
        assert_eq!(only_files(dir.path()), vec!["pts.csv"]);
    }

    // dipole-fit's sweep CSV.
    for (csv, needles) in [
        (
            "theta_deg,torque_Nm,B_T\n0,1,0.3\n10,1,0.3,4\n",
            &["sweep.csv:3:", "4 cells", "3 columns"][..],
        ),
        (
            "theta_deg,torque_Nm,theta_deg\n0,1,0\n",
            &["sweep.csv:1:", "`theta_deg` appears twice"][..],
        ),
    ] {
        std::fs::write(dir.path().join("sweep.csv"), csv).unwrap();
        let o = fluxmap(
            &["dipole-fit", "sweep.csv", "--model-out", "m.toml"],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(1), "{csv}: {}", stderr(&o));
        for n in needles {
            assert!(stderr(&o).contains(n), "`{n}` not in: {}", stderr(&o));
        }
        assert_eq!(only_files(dir.path()), vec!["pts.csv", "sweep.csv"]);
    }
}

#[test]
fn byte_order_mark_is_accepted_by_import_probe_and_dipole_fit() {
    const BOM: &str = "\u{feff}";
    // import: the BOM must not hide the header (which states mm).
    let dir = tempfile::tempdir().unwrap();
    let table = format!(
        "x [mm] y [mm] z [mm] Bx [T] By [T] Bz [T]\n{}",
        grid_rows(1.0, [1.0, 0.0, 0.0], ws_row)
    );
    let o = import(dir.path(), &format!("{BOM}{table}"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_grid_x(&dir.path().join("map.h5"), [0.0, 0.001, 0.002]);

    // probe --points: the same output as without the mark.
    let points = "x_m,y_m,z_m\n0,1,2\n3,-4,5\n";
    let mut outputs = Vec::new();
    for text in [points.to_string(), format!("{BOM}{points}")] {
        std::fs::write(dir.path().join("pts.csv"), text).unwrap();
        let o = fluxmap(
            &["probe", &repo("fields/fcc-hh.toml"), "--points", "pts.csv"],
            dir.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        outputs.push(o.stdout);
    }
    assert_eq!(outputs[0], outputs[1]);

    // dipole-fit: the same fit as without the mark.
    let model = TorqueModel {
        m1_am2: 1.5,
        offset_deg: 0.0,
        flip_width: 0.1,
    };
    let mut sweep = String::from("theta_deg,torque_Nm,B_T\n");
    for i in 0..72 {
        let th = 5.0 * i as f64;
        sweep += &format!("{th:?},{:?},0.3\n", model.torque(th, 0.3, 0.8));
    }
    let mut fits = Vec::new();
    for text in [sweep.clone(), format!("{BOM}{sweep}")] {
        std::fs::write(dir.path().join("sweep.csv"), text).unwrap();
        let o = fluxmap(&["dipole-fit", "sweep.csv", "--json"], dir.path());
        assert!(o.status.success(), "{}", stderr(&o));
        fits.push(json(&o));
    }
    assert_eq!(fits[0], fits[1]);
    assert!(
        (fits[1]["lsq"]["m1"].as_f64().unwrap() - 1.5).abs() < 1e-8,
        "{}",
        fits[1]
    );
}

#[test]
fn out_of_range_coordinates_fields_and_gradients_are_refused() {
    // A coordinate beyond ±1e6 m (given in mm), a field beyond ±1e6 T (in gauss).
    let mm = "x [mm] y [mm] z [mm] Bx [T] By [T] Bz [T]\n".to_string()
        + &grid_rows(2e9, [1.0, 2.0, 3.0], ws_row);
    refused(&mm, &[], &["t.txt:3:", "`x`", "1e6 m"]);
    let gauss = "x [m] y [m] z [m] Bx [G] By [G] Bz [G]\n".to_string()
        + &grid_rows(1.0, [1.0, 2e11, 3.0], ws_row);
    refused(&gauss, &[], &["t.txt:2:", "`By`", "1e6 T"]);
    // Fields that change by 1 T across 1 nm: a gradient of 1e9·1e3 T/m is beyond the map bound.
    let steep = "x [m] y [m] z [m] Bx [T] By [T] Bz [T]\n".to_string()
        + &grid_rows(1e-9, [0.0; 3], |p, _| ws_row(p, [p[0] * 1e13, 0.0, 0.0]));
    refused(&steep, &[], &["t.txt", "gradient", "T/m"]);
}
