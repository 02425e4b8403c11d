//! Torque-sweep validation, the CSV/HDF5 sweep readers and the motor model TOML.

use std::path::Path;

use fluxmap::io::files::motor_model::{
    FitMethod, MotorModel, format_motor_model, load_motor_model, parse_motor_model,
    write_motor_model,
};
use fluxmap::io::files::torque_sweep::{load_sweep, parse_sweep_csv, read_sweep_file};
use fluxmap::io::formats::h5write::{AttrValue, H5Dtype, H5Plan, H5Writer};
use fluxmap::magnet::{M2Law, SweepError, SweepOptions, TorqueSweep};

fn csv(text: &str, options: &SweepOptions) -> Result<TorqueSweep, SweepError> {
    parse_sweep_csv(text, "s.csv").unwrap().validate(options)
}

/// A bench CSV with `n` angles 0, 10, … at field `b` (written in the B_T column if given).
fn bench(n: usize, b: Option<f64>) -> String {
    let mut t = String::from(if b.is_some() {
        "theta_deg,torque_Nm,B_T\n"
    } else {
        "theta_deg,torque_Nm\n"
    });
    for i in 0..n {
        let theta = 10.0 * i as f64;
        let tau = -0.5 * theta.to_radians().cos();
        match b {
            Some(b) => t += &format!("{theta},{tau},{b}\n"),
            None => t += &format!("{theta},{tau}\n"),
        }
    }
    t
}

fn no_options() -> SweepOptions {
    SweepOptions::default()
}

#[test]
fn fewer_than_eight_angles_is_an_error() {
    let e = csv(&bench(7, Some(0.3)), &no_options()).unwrap_err();
    assert!(
        matches!(e, SweepError::TooFewAngles { count: 7, .. }),
        "{e}"
    );
    let m = e.to_string();
    assert!(m.contains("s.csv") && m.contains("7 distinct angles") && m.contains("at least 8"));
    assert_eq!(
        csv(&bench(8, Some(0.3)), &no_options()).unwrap().fields[0]
            .theta_deg
            .len(),
        8
    );
}

#[test]
fn a_missing_field_is_an_error_and_field_can_be_given() {
    let e = csv(&bench(12, None), &no_options()).unwrap_err();
    assert!(e.to_string().contains("missing field value"), "{e}");
    let s = csv(
        &bench(12, None),
        &SweepOptions {
            field_t: Some(0.25),
            ..no_options()
        },
    )
    .unwrap();
    assert_eq!(s.fields[0].field_t, 0.25);
    // A B_T column with an empty cell: named by line and column.
    let text = bench(12, Some(0.3)).replacen(",0.3\n", ",\n", 3);
    let e = csv(&text, &no_options()).unwrap_err().to_string();
    assert!(
        e.contains("s.csv:2") && e.contains("missing value in column `B_T`"),
        "{e}"
    );
}

#[test]
fn non_finite_values_are_errors_naming_line_and_column() {
    let text = bench(12, Some(0.3)).replace("\n40,", "\n40,NaN,0.3\n#");
    let e = csv(&text, &no_options()).unwrap_err().to_string();
    assert!(
        e.contains("s.csv:6") && e.contains("torque") && e.contains("NaN"),
        "{e}"
    );
    let text = bench(12, Some(0.3)).replacen(",0.3\n", ",inf\n", 1);
    let e = csv(&text, &no_options()).unwrap_err().to_string();
    assert!(
        e.contains("s.csv:2") && e.contains("`B_T`") && e.contains("inf"),
        "{e}"
    );
    let text = bench(12, Some(0.3)).replacen(",0.3\n", ",-0.3\n", 1);
    let e = csv(&text, &no_options()).unwrap_err().to_string();
    assert!(e.contains("s.csv:2") && e.contains("negative"), "{e}");
}

#[test]
fn angles_are_normalised_closing_samples_dropped_and_repeats_rejected() {
    // 0…350 plus 360: the closing sample is dropped with a note.
    let mut text = bench(36, Some(0.3));
    text += "360,-0.5,0.3\n";
    let s = csv(&text, &no_options()).unwrap();
    assert_eq!(s.fields[0].theta_deg.len(), 36);
    assert!(
        s.notes
            .iter()
            .any(|n| n.contains("s.csv:38") && n.contains("closing"))
    );
    assert!(
        !s.notes.iter().any(|n| n.contains("modulo")),
        "{:?}",
        s.notes
    );
    // −90 … 260 is the same sweep shifted; angles come back sorted in [0, 360).
    let text = "theta_deg,torque_Nm,B_T\n".to_string()
        + &(0..36)
            .map(|i| format!("{},{},0.3\n", -90 + 10 * i, i))
            .collect::<String>();
    let s = csv(&text, &no_options()).unwrap();
    let f = &s.fields[0];
    assert_eq!(f.theta_deg[0], 0.0);
    assert_eq!(f.tau_total_n_m[0], 9.0);
    assert!(f.theta_deg.windows(2).all(|w| w[0] < w[1]) && f.theta_deg[35] == 350.0);
    assert!(s.notes.iter().any(|n| n.contains("modulo 360")));
    // A true repeat names both lines.
    let text = bench(12, Some(0.3)) + "20,0.1,0.3\n";
    let e = csv(&text, &no_options()).unwrap_err().to_string();
    assert!(
        e.contains("s.csv:14") && e.contains("repeats s.csv:4"),
        "{e}"
    );
}

#[test]
fn fields_are_grouped_selected_and_zero_field_skipped() {
    let body = |t: String| t.split_once('\n').unwrap().1.to_string();
    let text = bench(10, Some(0.1)) + &body(bench(10, Some(0.3))) + &body(bench(10, Some(0.0)));
    let s = csv(&text, &no_options()).unwrap();
    assert_eq!(
        s.fields.iter().map(|f| f.field_t).collect::<Vec<_>>(),
        [0.1, 0.3]
    );
    assert!(s.notes.iter().any(|n| n.contains("B = 0 T skipped")));
    assert_eq!(s.reference().field_t, 0.3);
    let pick = |b| SweepOptions {
        field_t: Some(b),
        ..no_options()
    };
    let s = csv(&text, &pick(0.1)).unwrap();
    assert_eq!(s.fields.len(), 1);
    let e = csv(&text, &pick(0.2)).unwrap_err().to_string();
    assert!(
        e.contains("no rows at B = 0.2 T") && e.contains("0.1, 0.3"),
        "{e}"
    );
    let e = csv(&bench(10, Some(0.0)), &no_options()).unwrap_err();
    assert!(matches!(e, SweepError::NoNonzeroField { .. }), "{e}");
}

/// FEM-format CSV with `geometries` × 12 angles at 0.3 T.
fn fem_csv(geometries: &[(f64, f64)]) -> String {
    let mut t =
        String::from("B_T,r_m_mm,l_m_mm,theta_deg,tau_magnet_Nm,tau_cover_Nm,tau_total_Nm\n");
    for &(r, l) in geometries {
        for i in 0..12 {
            let th = 30.0 * i as f64;
            let (m, c) = (-0.3 * r * th.to_radians().cos(), 0.1 * l);
            t += &format!("0.3,{r},{l},{th},{m},{c},{}\n", m + c);
        }
    }
    t
}

#[test]
fn geometries_must_be_chosen_when_there_are_several() {
    let one = csv(&fem_csv(&[(5.0, 10.0)]), &no_options()).unwrap();
    assert_eq!(one.geometry_mm, Some((5.0, 10.0)));
    assert!(one.has_components());
    let text = fem_csv(&[(8.0, 10.0), (5.0, 2.5)]);
    let e = csv(&text, &no_options()).unwrap_err().to_string();
    assert!(
        e.contains("2 motor geometries") && e.contains("(5.0, 2.5)"),
        "{e}"
    );
    let pick = |g| SweepOptions {
        geometry_mm: Some(g),
        ..no_options()
    };
    let s = csv(&text, &pick((8.0, 10.0))).unwrap();
    assert_eq!(s.fields[0].tau_magnet_n_m.as_ref().unwrap()[0], -0.3 * 8.0);
    let e = csv(&text, &pick((9.0, 10.0))).unwrap_err().to_string();
    assert!(e.contains("no rows with (r_m, l_m) = (9.0, 10.0)"), "{e}");
    let e = csv(&bench(10, Some(0.3)), &pick((9.0, 10.0))).unwrap_err();
    assert!(matches!(e, SweepError::NoGeometry { .. }), "{e}");
}

#[test]
fn geometry_field_and_part_torques_are_bounded_naming_line_and_column() {
    let e = |text: String| csv(&text, &no_options()).unwrap_err().to_string();
    // Row 3 of the FEM CSV (line 4) holds (r_m, l_m) = (5, 10) at θ = 60°.
    let fem = fem_csv(&[(5.0, 10.0)]);
    for (from, to, column, range) in [
        ("0.3,5,10,60,", "0.3,-5,10,60,", "r_m_mm", "(0, 1e6] mm"),
        ("0.3,5,10,60,", "0.3,5,0,60,", "l_m_mm", "(0, 1e6] mm"),
        ("0.3,5,10,60,", "2e4,5,10,60,", "B_T", "[0, 1e4] T"),
    ] {
        let m = e(fem.replacen(from, to, 1));
        assert!(
            m.contains("s.csv:4") && m.contains(&format!("`{column}`")) && m.contains(range),
            "{m}"
        );
    }
    let header = "B_T,r_m_mm,l_m_mm,theta_deg,tau_magnet_Nm,tau_cover_Nm,tau_total_Nm\n";
    for (row, column) in [
        ("0.3,5,10,60,2e9,1,1\n", "tau_magnet_Nm"),
        ("0.3,5,10,60,1,-2e9,1\n", "tau_cover_Nm"),
    ] {
        let body: String = fem
            .lines()
            .skip(1)
            .take(2)
            .map(|l| format!("{l}\n"))
            .collect();
        let m = e(format!("{header}{body}{row}"));
        assert!(
            m.contains("s.csv:4") && m.contains(&format!("`{column}`")) && m.contains("1e9"),
            "{m}"
        );
    }
    let given = SweepOptions {
        field_t: Some(2e4),
        geometry_mm: None,
    };
    let m = csv(&bench(12, None), &given).unwrap_err().to_string();
    assert!(
        m.contains("s.csv (given field)") && m.contains("[0, 1e4] T"),
        "{m}"
    );
}

/// Write `columns` as 1-D root datasets with a `source_toml` attribute.
fn write_h5(path: &Path, columns: &[(&str, Vec<f64>)]) {
    let mut plan = H5Plan::new();
    let ids: Vec<_> = columns
        .iter()
        .map(|(n, v)| {
            plan.add_dataset(&format!("/{n}"), &[v.len()], H5Dtype::F64)
                .unwrap()
        })
        .collect();
    plan.set_attr("/", "source_toml", AttrValue::Str("[motor]\n".into()))
        .unwrap();
    let w = H5Writer::create(path, &plan).unwrap();
    for (id, (_, v)) in ids.iter().zip(columns) {
        w.write_all(*id, v).unwrap();
    }
    w.finish().unwrap();
}

/// The FEM CSV's columns, for the HDF5 writer.
fn columns_of(text: &str) -> Vec<(String, Vec<f64>)> {
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for l in lines {
        for (c, v) in l.split(',').enumerate() {
            cols[c].push(v.parse().unwrap());
        }
    }
    names.into_iter().zip(cols).collect()
}

#[test]
fn hdf5_sweep_reads_like_the_csv_and_checks_its_datasets() {
    let dir = tempfile::tempdir().unwrap();
    let text = fem_csv(&[(5.0, 10.0)]);
    let cols = columns_of(&text);
    let borrowed: Vec<(&str, Vec<f64>)> =
        cols.iter().map(|(n, v)| (n.as_str(), v.clone())).collect();
    // Recognised by its signature, not its name.
    let p = dir.path().join("sweep.dat");
    write_h5(&p, &borrowed);
    let from_h5 = load_sweep(&p, &no_options()).unwrap();
    let from_csv = csv(&text, &no_options()).unwrap();
    assert_eq!(from_h5.fields, from_csv.fields);
    assert_eq!(from_h5.geometry_mm, Some((5.0, 10.0)));
    assert_eq!(read_sweep_file(&p).unwrap().rows.len(), 12);

    let mut extra = borrowed.clone();
    extra.push(("temperature_C", vec![20.0; 12]));
    let q = dir.path().join("extra.h5");
    write_h5(&q, &extra);
    let e = load_sweep(&q, &no_options()).unwrap_err().to_string();
    assert!(e.contains("temperature_C") && e.contains("unknown"), "{e}");

    let mut short = borrowed.clone();
    short[0].1.pop();
    let q = dir.path().join("short.h5");
    write_h5(&q, &short);
    let e = load_sweep(&q, &no_options()).unwrap_err().to_string();
    assert!(
        e.contains("shape [11]") && e.contains("expected [12]"),
        "{e}"
    );

    let q = dir.path().join("no-theta.h5");
    let without: Vec<(&str, Vec<f64>)> = borrowed
        .iter()
        .filter(|(n, _)| *n != "theta_deg")
        .cloned()
        .collect();
    write_h5(&q, &without);
    let e = load_sweep(&q, &no_options()).unwrap_err().to_string();
    assert!(e.contains("missing required column `theta_deg`"), "{e}");

    let q = dir.path().join("nan.h5");
    let mut nan = borrowed.clone();
    nan[3].1[4] = f64::NAN;
    write_h5(&q, &nan);
    let e = load_sweep(&q, &no_options()).unwrap_err().to_string();
    assert!(e.contains("nan.h5 row 4") && e.contains("theta_deg"), "{e}");
}

fn sample_model() -> MotorModel {
    MotorModel {
        method: FitMethod::LeastSquares,
        source: Some("runs/sweep \"3\".csv".into()),
        m1_am2: 1.7642000000000002,
        m2_am2: 2.1031,
        offset_deg: -0.1234567890123,
        field_t: 0.3,
        flip_width: 1e-5,
        m2_vs_field: vec![(0.1, 0.9), (0.2, 1.6), (0.3, 2.1031)],
        m2_law: Some(M2Law {
            m2_sat_am2: 2.6,
            b_sat_t: 0.21,
        }),
    }
}

#[test]
fn motor_model_round_trips_exactly() {
    let m = sample_model();
    let text = format_motor_model(&m);
    assert!(text.starts_with("# fluxmap motor magnetic model (from dipole-fit of"));
    assert_eq!(parse_motor_model(&text, "m.toml").unwrap(), m);
    let minimal = MotorModel {
        method: FitMethod::Thesis,
        source: None,
        m2_vs_field: Vec::new(),
        m2_law: None,
        flip_width: 0.0,
        ..m
    };
    let text = format_motor_model(&minimal);
    assert_eq!(parse_motor_model(&text, "m.toml").unwrap(), minimal);
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("motor.toml");
    write_motor_model(&p, &minimal).unwrap().commit().unwrap();
    assert_eq!(load_motor_model(&p).unwrap(), minimal);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn motor_model_errors_name_key_and_line() {
    let good = format_motor_model(&sample_model());
    let bad = |from: &str, to: &str| {
        assert!(good.contains(from), "{from}");
        parse_motor_model(&good.replacen(from, to, 1), "m.toml")
            .unwrap_err()
            .to_string()
    };
    let e = bad("field_T = 0.3\n", "field_T = 0.3\nmass_kg = 0.006\n");
    assert!(e.contains("m.toml:") && e.contains("mass_kg"), "{e}");
    let e = bad("flip_width = 1e-5", "flip_width = -1.0");
    assert!(
        e.contains("m.toml:9") && e.contains("motor.flip_width"),
        "{e}"
    );
    let e = bad("field_T = 0.3\n", "field_T = 0.0\n");
    assert!(e.contains("motor.field_T") && e.contains("> 0"), "{e}");
    let e = bad("field_T = 0.2", "field_T = 0.05");
    assert!(
        e.contains("m2_vs_field[1].field_T") && e.contains("increase"),
        "{e}"
    );
    let e = bad("method = \"least-squares\"", "method = \"magic\"");
    assert!(e.contains("m.toml:3") && e.contains("magic"), "{e}");
    let e = bad("m1_Am2 = 1.7642000000000002", "m1_Am2 = nan");
    assert!(e.contains("motor.m1_Am2") && e.contains("finite"), "{e}");
    let e = bad("offset_deg = -0.1234567890123", "offset_deg = 200.0");
    assert!(e.contains("motor.offset_deg"), "{e}");
    let e = bad("b_sat_T = 0.21", "b_sat_T = 0.0");
    assert!(e.contains("motor.m2_law.b_sat_T"), "{e}");
    let e = parse_motor_model("[motor]\nmethod = \"thesis\"\n", "m.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("m1_Am2"), "{e}");
}

#[test]
fn motor_model_m2_follows_the_law_or_the_table() {
    let m = sample_model();
    assert!((m.m2_at(0.15) - 2.6 * (0.15f64 / 0.21).tanh()).abs() < 1e-15);
    let table = MotorModel { m2_law: None, ..m };
    assert_eq!(table.m2_at(0.0), 0.0);
    assert!((table.m2_at(0.05) - 0.45).abs() < 1e-15);
    assert!((table.m2_at(0.25) - 0.5 * (1.6 + 2.1031)).abs() < 1e-12);
    assert_eq!(table.m2_at(0.4), 2.1031);
    let single = MotorModel {
        m2_vs_field: Vec::new(),
        ..table.clone()
    };
    assert!((single.m2_at(0.15) - 0.5 * 2.1031).abs() < 1e-12);
    assert_eq!(table.torque_model().flip_width, 1e-5);
}
