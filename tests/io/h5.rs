//! Streaming HDF5 writer round trips, checked with hdf5-pure (an independent reader).

use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::io::files::disturbance_map::{
    DisturbanceMapWriter, DisturbanceMoment, Wrenches, read_disturbance_map,
};
use fluxmap::io::files::field_map::{self, FieldMapReadError, FieldMapSpec, FieldMapWriter};
use fluxmap::io::formats::atomic::OutputFileError;
use fluxmap::io::formats::h5read::{self, H5ReadError};
use fluxmap::io::formats::h5write::{AttrValue, H5Dtype, H5Plan, H5WriteError, H5Writer};
use fluxmap::math::{FieldSample, Mat3, Vec3};
use rayon::prelude::*;
use std::path::Path;

fn dir_entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn value(i: usize, j: usize) -> f64 {
    (i * 1000 + j) as f64 + 0.25
}

#[test]
fn generic_roundtrip_out_of_order_many_slabs() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.h5");
    let mut plan = H5Plan::new();
    plan.add_group("/grid").unwrap();
    plan.add_group("/grid/sub").unwrap();
    let small = plan.add_dataset("/grid/x", &[5], H5Dtype::F64).unwrap();
    let big = plan
        .add_dataset("/big", &[37, 4, 5, 3], H5Dtype::F64)
        .unwrap();
    let mask = plan
        .add_dataset("/grid/sub/mask", &[7, 3], H5Dtype::U8)
        .unwrap();
    let toml = "# source\n[[solenoid]]\nr_in = 5.0 # ünïcödé\n".repeat(500); // ~20 KB
    plan.set_attr("/", "frame", AttrValue::Str("FCC".into()))
        .unwrap();
    plan.set_attr("/", "source_toml", AttrValue::Str(toml.clone()))
        .unwrap();
    plan.set_attr("/", "fixed", AttrValue::FixedStr("abc".into()))
        .unwrap();
    plan.set_attr("/", "empty", AttrValue::Str(String::new()))
        .unwrap();
    plan.set_attr("/", "pi", AttrValue::F64(std::f64::consts::PI))
        .unwrap();
    plan.set_attr("/", "m", AttrValue::F64Array(vec![1.0, -2.0, 3.5]))
        .unwrap();
    plan.set_attr("/", "i", AttrValue::I64(-42)).unwrap();
    plan.set_attr("/", "u", AttrValue::U64(u64::MAX)).unwrap();
    for k in 0..6 {
        // > 8 attributes on one object
        plan.set_attr("/", &format!("extra{k}"), AttrValue::I64(k))
            .unwrap();
    }
    plan.set_attr("/grid", "note", AttrValue::Str("axes".into()))
        .unwrap();
    plan.set_attr("/big", "units", AttrValue::Str("T".into()))
        .unwrap();

    let w = H5Writer::create(&path, &plan).unwrap();
    assert!(!path.exists(), "nothing under the final name before finish");
    w.write_rows(small, 0, &[0.0, 0.25, 0.5, 0.75, 1.0])
        .unwrap();
    let row_len = 4 * 5 * 3;
    // Slabs of varying thickness, written in a scrambled order.
    let mut slabs = Vec::new();
    let mut start = 0;
    let mut t = 1;
    while start < 37 {
        let end = (start + t).min(37);
        slabs.push(start..end);
        start = end;
        t = t % 4 + 1;
    }
    slabs.reverse();
    slabs.swap(0, 3);
    for s in &slabs {
        let data: Vec<f64> = s
            .clone()
            .flat_map(|i| (0..row_len).map(move |j| value(i, j)))
            .collect();
        w.write_rows(big, s.start, &data).unwrap();
    }
    let m: Vec<u8> = (0..21).map(|v| v as u8).collect();
    w.write_rows(mask, 4, &m[12..]).unwrap();
    w.write_rows(mask, 0, &m[..12]).unwrap();
    w.finish().unwrap();
    assert_eq!(dir_entries(dir.path()), vec!["t.h5".to_string()]);

    // Independent reader, whole-file (buffered) mode.
    let f = hdf5_pure::File::open(&path).unwrap();
    let ds = f.dataset("/big").unwrap();
    assert_eq!(ds.shape().unwrap(), vec![37, 4, 5, 3]);
    let v = ds.read_f64().unwrap();
    for i in 0..37 {
        for j in 0..row_len {
            assert_eq!(v[i * row_len + j], value(i, j));
        }
    }
    assert_eq!(
        f.dataset("/grid/x").unwrap().read_f64().unwrap(),
        vec![0.0, 0.25, 0.5, 0.75, 1.0]
    );
    let ds = f.dataset("/grid/sub/mask").unwrap();
    assert_eq!(ds.dtype().unwrap(), hdf5_pure::DType::U8);
    assert_eq!(ds.read_u8().unwrap(), m);
    let groups = f.root().groups().unwrap();
    assert_eq!(groups, vec!["grid".to_string()]);

    // Attributes through our reader (which goes through hdf5-pure).
    let attrs = h5read::read_attributes(&path, "/").unwrap();
    let get = |n: &str| {
        attrs
            .iter()
            .find(|(k, _)| k == n)
            .map(|(_, v)| v.clone())
            .unwrap()
    };
    assert_eq!(attrs.len(), 14);
    assert_eq!(get("frame"), AttrValue::Str("FCC".into()));
    assert_eq!(get("source_toml"), AttrValue::Str(toml));
    assert_eq!(get("fixed"), AttrValue::Str("abc".into()));
    assert_eq!(get("empty"), AttrValue::Str(String::new()));
    assert_eq!(get("pi"), AttrValue::F64(std::f64::consts::PI));
    assert_eq!(get("m"), AttrValue::F64Array(vec![1.0, -2.0, 3.5]));
    assert_eq!(get("i"), AttrValue::I64(-42));
    assert_eq!(get("u"), AttrValue::U64(u64::MAX));
    assert_eq!(get("extra5"), AttrValue::I64(5));
    assert_eq!(
        h5read::read_attr(&path, "/grid", "note").unwrap(),
        AttrValue::Str("axes".into())
    );
    assert_eq!(
        h5read::read_attr(&path, "/big", "units").unwrap(),
        AttrValue::Str("T".into())
    );
    // Streaming row windows.
    let fs = hdf5_pure::File::open_streaming(&path).unwrap();
    let win = fs.dataset("/big").unwrap().read_f64_rows(10, 3).unwrap();
    assert_eq!(win.len(), 3 * row_len);
    assert_eq!(win[0], value(10, 0));
    assert_eq!(win[3 * row_len - 1], value(12, row_len - 1));
    let (shape, all) = h5read::read_dataset_f64(&path, "/big").unwrap();
    assert_eq!(shape, vec![37, 4, 5, 3]);
    assert_eq!(all, v);
}

#[test]
fn dropped_writer_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dropped.h5");
    let mut plan = H5Plan::new();
    let d = plan.add_dataset("/d", &[4, 2], H5Dtype::F64).unwrap();
    {
        let w = H5Writer::create(&path, &plan).unwrap();
        w.write_rows(d, 0, &[1.0; 4]).unwrap();
        assert!(w.temp_path().exists());
        assert!(
            w.temp_path()
                .file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(".dropped.h5.tmp-")
        );
    }
    assert!(dir_entries(dir.path()).is_empty());

    // A panic while writing (unwinding) also cleans up.
    let p2 = path.clone();
    let plan2 = plan.clone();
    let r = std::panic::catch_unwind(move || {
        let w = H5Writer::create(&p2, &plan2).unwrap();
        w.write_rows(d, 0, &[1.0; 2]).unwrap();
        panic!("simulated failure");
    });
    assert!(r.is_err());
    assert!(dir_entries(dir.path()).is_empty());
}

#[test]
fn incomplete_file_is_refused_and_removed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("inc.h5");
    let mut plan = H5Plan::new();
    let d = plan.add_dataset("/d", &[10, 2], H5Dtype::F64).unwrap();
    let w = H5Writer::create(&path, &plan).unwrap();
    w.write_rows(d, 0, &[1.0; 8]).unwrap();
    w.write_rows(d, 6, &[1.0; 8]).unwrap();
    match w.finish() {
        Err(H5WriteError::Incomplete {
            dataset,
            missing_start: 4,
            missing_end: 6,
            n_rows: 10,
        }) => assert_eq!(dataset, "/d"),
        other => panic!("unexpected {other:?}"),
    }
    assert!(dir_entries(dir.path()).is_empty());
}

#[test]
fn bad_writes_are_typed_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.h5");
    let mut plan = H5Plan::new();
    let d = plan.add_dataset("/d", &[3, 2], H5Dtype::F64).unwrap();
    let other = H5Plan::new().add_dataset("/x", &[1], H5Dtype::F64).unwrap();
    let w = H5Writer::create(&path, &plan).unwrap();
    assert!(matches!(
        w.write_rows(d, 0, &[1u8, 2]),
        Err(H5WriteError::DtypeMismatch { .. })
    ));
    assert!(matches!(
        w.write_rows(d, 0, &[1.0; 3]),
        Err(H5WriteError::RaggedRows { .. })
    ));
    assert!(matches!(
        w.write_rows(d, 2, &[1.0; 4]),
        Err(H5WriteError::RowsOutOfRange {
            end_row: 4,
            n_rows: 3,
            ..
        })
    ));
    assert!(matches!(
        w.write_rows(other, 0, &[1.0]),
        Err(H5WriteError::UnknownDataset { .. })
    ));
    let msg = w.write_rows(d, 2, &[1.0; 4]).unwrap_err().to_string();
    assert!(msg.contains("/d") && msg.contains("2..4"), "{msg}");
    drop(w);
    // Missing directory: error names the path.
    let e = H5Writer::create(dir.path().join("no/such/dir/x.h5"), &plan).unwrap_err();
    assert!(matches!(e, H5WriteError::File(OutputFileError::Io { .. })));
    assert!(e.to_string().contains("no/such/dir"), "{e}");
    // A destination naming no file is refused before anything is created.
    let e = H5Writer::create(dir.path().join(".."), &plan).unwrap_err();
    assert!(
        matches!(e, H5WriteError::File(OutputFileError::NoFileName { .. })),
        "{e}"
    );
}

#[test]
fn finish_replaces_an_existing_file_and_parallel_writes_work() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.h5");
    std::fs::write(&path, b"old contents").unwrap();
    let mut plan = H5Plan::new();
    let n = 64;
    let row = 1000;
    let d = plan.add_dataset("/d", &[n, row], H5Dtype::F64).unwrap();
    let w = H5Writer::create(&path, &plan).unwrap();
    (0..n).into_par_iter().for_each(|i| {
        let data: Vec<f64> = (0..row).map(|j| value(i, j)).collect();
        w.write_rows(d, i, &data).unwrap();
    });
    w.finish().unwrap();
    let (shape, v) = h5read::read_dataset_f64(&path, "/d").unwrap();
    assert_eq!(shape, vec![n, row]);
    assert!(
        v.iter()
            .enumerate()
            .all(|(idx, &x)| x == value(idx / row, idx % row))
    );
    assert_eq!(dir_entries(dir.path()), vec!["p.h5".to_string()]);
}

fn test_grid() -> Grid3 {
    Grid3::new(
        Axis::new(-1.0, 1.0, 6).unwrap(),
        Axis::new(0.0, 0.3, 4).unwrap(),
        Axis::new(-2.0, 3.0, 5).unwrap(),
    )
    .unwrap()
}

fn synthetic(p: Vec3) -> FieldSample {
    // B = A p + c with a symmetric traceless A: curl- and divergence-free.
    let a = Mat3::new(1.0, 0.5, -0.2, 0.5, -3.0, 0.7, -0.2, 0.7, 2.0);
    FieldSample {
        b: a * p + Vec3::new(0.1, -0.2, 4.0),
        g: a,
        on_source: p.x > 0.5 && p.z < 0.0,
    }
}

#[test]
fn field_map_roundtrip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("map.h5");
    let grid = test_grid();
    let mut spec = FieldMapSpec::new(grid, "[[loop]]\nradius = 1.0\n");
    spec.on_source = true;
    spec.extra_root_attrs.push((
        "moment_Am2".into(),
        AttrValue::F64Array(vec![1.0, 0.0, 1.0]),
    ));
    let w = FieldMapWriter::create(&path, &spec).unwrap();
    for slab in [4..6, 0..1, 1..4] {
        let s: Vec<FieldSample> = grid.slab_points(slab.clone()).map(synthetic).collect();
        w.write_slab(slab.start, &s).unwrap();
    }
    w.finish().unwrap();

    let m = field_map::read_field_map(&path).unwrap();
    assert_eq!(m.grid, grid);
    assert_eq!(m.frame, "FCC");
    assert_eq!(m.source_toml, "[[loop]]\nradius = 1.0\n");
    assert_eq!(m.fluxmap_version, env!("CARGO_PKG_VERSION"));
    assert!(m.units.contains("T/m"));
    assert_eq!(m.b.len(), grid.len());
    for idx in 0..grid.len() {
        let (i, j, k) = grid.unravel(idx);
        let s = synthetic(grid.point(i, j, k));
        assert_eq!(m.b[idx], s.b);
        assert_eq!(m.g[idx], s.g, "gradB[...,i,j] = dB_i/dx_j");
        assert_eq!(m.on_source.as_ref().unwrap()[idx], s.on_source);
    }
    // Row-major gradB on disk: element [.., 0, 1] is G[(0,1)] = 0.5, [.., 1, 2] is 0.7.
    let (shape, g) = h5read::read_dataset_f64(&path, "/gradB").unwrap();
    assert_eq!(shape, vec![6, 4, 5, 3, 3]);
    assert_eq!((g[1], g[5]), (0.5, 0.7));
    let (shape, bmag) = h5read::read_dataset_f64(&path, "/Bmag").unwrap();
    assert_eq!(shape, vec![6, 4, 5]);
    assert!((bmag[7] - m.b[7].norm()).abs() < 1e-15);
    assert_eq!(
        h5read::read_attr(&path, "/", "moment_Am2").unwrap(),
        AttrValue::F64Array(vec![1.0, 0.0, 1.0])
    );
    assert_eq!(
        h5read::read_attr(&path, "/gradB", "units").unwrap(),
        AttrValue::Str("T/m".into())
    );
    // Bounded-memory access by x-slab.
    let r = field_map::FieldMapReader::open(&path).unwrap();
    assert_eq!(r.grid(), &grid);
    assert!(r.has_on_source());
    let s = r.read_slab(2..4).unwrap();
    let range = grid.slab_range(2..4);
    assert_eq!(s.i0, 2);
    assert_eq!(s.b, m.b[range.clone()]);
    assert_eq!(s.g, m.g[range.clone()]);
    assert_eq!(s.on_source.unwrap(), m.on_source.as_ref().unwrap()[range]);
    assert_eq!(r.read_slab(5..99).unwrap().b.len(), grid.plane_len());
}

/// Synthetic wrenches of `samples`: multiples of B.
fn wrenches(samples: &[FieldSample]) -> Wrenches {
    Wrenches {
        force_n: samples.iter().map(|x| x.b * 2.0).collect(),
        torque_n_m: samples.iter().map(|x| x.b * 3.0).collect(),
        force_max_n: samples.iter().map(|x| x.b.norm() * 2.0).collect(),
        torque_max_n_m: samples.iter().map(|x| x.b.norm() * 3.0).collect(),
    }
}

#[test]
fn disturbance_map_roundtrip() {
    let dir = tempfile::tempdir().unwrap();
    let grid = test_grid();
    for body in [
        None,
        Some((Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 0.1, 1.5))),
    ] {
        let path = dir.path().join("dist.h5");
        let moment = DisturbanceMoment {
            fcc_am2: Vec3::new(0.5, -1.0, 2.0),
            body,
        };
        let w = DisturbanceMapWriter::create(&path, grid, "[[loop]]\n", &moment).unwrap();
        for slab in [4..6, 0..1, 1..4] {
            let s: Vec<FieldSample> = grid.slab_points(slab.clone()).map(synthetic).collect();
            w.write_slab(slab.start, &s, &wrenches(&s)).unwrap();
        }
        w.stage().unwrap().commit().unwrap();
        let all = wrenches(&grid.slab_points(0..6).map(synthetic).collect::<Vec<_>>());

        let d = read_disturbance_map(&path).unwrap();
        assert_eq!(d.moment, moment);
        assert_eq!(d.wrenches, all);
        assert_eq!(d.field.grid, grid);
        assert_eq!(d.field.source_toml, "[[loop]]\n");
        assert!(d.field.on_source.is_some());
        // Row-major vectors on disk: element [i, j, k, 2] is F_z of node (i, j, k).
        let (shape, f) = h5read::read_dataset_f64(&path, "/force").unwrap();
        assert_eq!(shape, vec![6, 4, 5, 3]);
        assert_eq!(f[3 * 11 + 2], 2.0 * d.field.b[11].z);
        assert_eq!(
            h5read::read_attr(&path, "/torque_max", "units").unwrap(),
            AttrValue::Str("N m".into())
        );
        std::fs::remove_file(&path).unwrap();
    }
    // A field map without the disturbance datasets is not a disturbance map.
    let plain = dir.path().join("plain.h5");
    let w = FieldMapWriter::create(&plain, &FieldMapSpec::new(grid, "")).unwrap();
    w.write_slab(
        0,
        &grid.slab_points(0..6).map(synthetic).collect::<Vec<_>>(),
    )
    .unwrap();
    w.finish().unwrap();
    let e = read_disturbance_map(&plain).unwrap_err().to_string();
    assert!(e.contains("/force"), "{e}");
}

/// Write a map-like file by hand so that reading it fails in a controlled way.
fn write_custom(path: &Path, xs: &[f64], frame: &str, b_shape: &[usize]) {
    write_poked(path, xs, frame, b_shape, None)
}

/// [`write_custom`] with one value of `/B` or `/gradB` (dataset, flat index) replaced.
fn write_poked(
    path: &Path,
    xs: &[f64],
    frame: &str,
    b_shape: &[usize],
    poke: Option<(&str, usize, f64)>,
) {
    let mut p = H5Plan::new();
    p.add_group("/grid").unwrap();
    let x = p.add_dataset("/grid/x", &[xs.len()], H5Dtype::F64).unwrap();
    let y = p.add_dataset("/grid/y", &[1], H5Dtype::F64).unwrap();
    let z = p.add_dataset("/grid/z", &[2], H5Dtype::F64).unwrap();
    let b = p.add_dataset("/B", b_shape, H5Dtype::F64).unwrap();
    let g = p
        .add_dataset("/gradB", &[xs.len(), 1, 2, 3, 3], H5Dtype::F64)
        .unwrap();
    for (k, v) in [
        ("frame", frame),
        ("units", "SI"),
        ("source_toml", ""),
        ("fluxmap_version", "0"),
    ] {
        p.set_attr("/", k, AttrValue::Str(v.into())).unwrap();
    }
    let w = H5Writer::create(path, &p).unwrap();
    w.write_all(x, xs).unwrap();
    w.write_all(y, &[0.0]).unwrap();
    w.write_all(z, &[0.0, 1.0]).unwrap();
    let mut vb = vec![0.0; b_shape.iter().product()];
    let mut vg = vec![0.0; xs.len() * 18];
    match poke {
        Some(("/B", at, v)) => vb[at] = v,
        Some((_, at, v)) => vg[at] = v,
        None => {}
    }
    w.write_all(b, &vb).unwrap();
    w.write_all(g, &vg).unwrap();
    w.finish().unwrap();
}

#[test]
fn field_map_validation_errors() {
    let dir = tempfile::tempdir().unwrap();
    let ok = dir.path().join("ok.h5");
    write_custom(
        &ok,
        &[0.0, 0.1, 0.2, 0.30000000000000004],
        "FCC",
        &[4, 1, 2, 3],
    );
    let m = field_map::read_field_map(&ok).unwrap();
    assert_eq!(m.grid.shape(), [4, 1, 2]);
    assert_eq!(m.source_toml, "");

    let nonuni = dir.path().join("nonuni.h5");
    write_custom(&nonuni, &[0.0, 0.1, 0.25, 0.3], "FCC", &[4, 1, 2, 3]);
    match field_map::read_field_map(&nonuni) {
        Err(FieldMapReadError::NonUniformAxis { axis, index: 2, .. }) => {
            assert_eq!(axis, "/grid/x")
        }
        other => panic!("unexpected {other:?}"),
    }

    // Corrupt values are refused naming the dataset, node and component: a NaN in /B at
    // node (2, 0, 1) component 2 (flat index (2·2 + 1)·3 + 2), gauss-sized /gradB.
    let xs = [0.0, 0.1, 0.2, 0.3];
    let nan = dir.path().join("nan.h5");
    write_poked(&nan, &xs, "FCC", &[4, 1, 2, 3], Some(("/B", 17, f64::NAN)));
    match field_map::read_field_map(&nan) {
        Err(FieldMapReadError::BadValue {
            dataset,
            node: [2, 0, 1],
            component: 2,
            ..
        }) => assert_eq!(dataset, "/B"),
        other => panic!("unexpected {other:?}"),
    }
    let big = dir.path().join("big.h5");
    write_poked(&big, &xs, "FCC", &[4, 1, 2, 3], Some(("/gradB", 9, 2e12)));
    let e = field_map::read_field_map(&big).unwrap_err();
    assert!(
        matches!(
            e,
            FieldMapReadError::BadValue {
                node: [0, 0, 1],
                component: 0,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("/gradB") && e.to_string().contains("T/m"),
        "{e}"
    );
    let far = dir.path().join("far.h5");
    write_custom(&far, &[0.0, 2e6], "FCC", &[2, 1, 2, 3]);
    assert!(matches!(
        field_map::read_field_map(&far),
        Err(FieldMapReadError::CoordinateOutOfRange { value, .. }) if value == 2e6
    ));

    let frame = dir.path().join("frame.h5");
    write_custom(&frame, &[0.0, 1.0], "NED", &[2, 1, 2, 3]);
    assert!(matches!(
        field_map::read_field_map(&frame),
        Err(FieldMapReadError::WrongFrame { frame, .. }) if frame == "NED"
    ));

    let shape = dir.path().join("shape.h5");
    write_custom(&shape, &[0.0, 1.0], "FCC", &[2, 1, 2, 4]);
    let e = field_map::read_field_map(&shape).unwrap_err();
    assert!(
        matches!(e, FieldMapReadError::H5(H5ReadError::WrongShape { ref dataset, .. }) if dataset == "/B"),
        "{e}"
    );

    let e = h5read::read_dataset_f64(&ok, "/nope").unwrap_err();
    assert!(matches!(e, H5ReadError::MissingDataset { ref dataset, .. } if dataset == "/nope"));
    let e = field_map::read_field_map(dir.path().join("absent.h5")).unwrap_err();
    assert!(matches!(e, FieldMapReadError::H5(H5ReadError::Open { .. })));
}

#[test]
fn field_map_in_runs_smaller_than_a_plane() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("runs.h5");
    let grid = test_grid();
    let mut spec = FieldMapSpec::new(grid, "");
    spec.on_source = true;
    let n = grid.len();
    let all: Vec<FieldSample> = grid.slab_points(0..grid.x.n()).map(synthetic).collect();
    // Runs of 7 points (a plane has 20), written back to front.
    let w = FieldMapWriter::create(&path, &spec).unwrap();
    let starts: Vec<usize> = (0..n).step_by(7).collect();
    for &s in starts.iter().rev() {
        w.write_points(s, &all[s..(s + 7).min(n)]).unwrap();
    }
    w.finish().unwrap();
    let (_, b) = h5read::read_dataset_f64(&path, "/B").unwrap();
    let (_, g) = h5read::read_dataset_f64(&path, "/gradB").unwrap();
    for (idx, s) in all.iter().enumerate() {
        assert_eq!(&b[3 * idx..3 * idx + 3], s.b.as_slice());
        assert_eq!(g[9 * idx + 1], s.g[(0, 1)]);
    }
    // One run missing: finish refuses and leaves nothing.
    let path2 = dir.path().join("gap.h5");
    let w = FieldMapWriter::create(&path2, &spec).unwrap();
    for &s in &starts[1..] {
        w.write_points(s, &all[s..(s + 7).min(n)]).unwrap();
    }
    let e = w.finish().unwrap_err().to_string();
    assert!(e.contains("never written"), "{e}");
    assert!(!path2.exists());
    assert!(w_past_end_is_an_error(
        &spec,
        &dir.path().join("end.h5"),
        &all
    ));
}

fn w_past_end_is_an_error(spec: &FieldMapSpec, path: &Path, all: &[FieldSample]) -> bool {
    let w = FieldMapWriter::create(path, spec).unwrap();
    w.write_points(all.len() - 3, &all[..7]).is_err()
}
