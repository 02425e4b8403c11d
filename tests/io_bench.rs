//! Manual I/O measurements and validation-file generation (all `#[ignore]`).
//!
//! ```text
//! cargo test --release --test io_bench -- --ignored --nocapture            # all
//! FLUXMAP_IO_OUT=/tmp/out cargo test --release --test io_bench write_validation_files -- --ignored
//! /usr/bin/time -v target/release/deps/io_bench-HASH rss_200x200x300 --ignored --nocapture
//! ```

use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::io::h5write::{AttrValue, FieldMapSpec, FieldMapWriter};
use fluxmap::io::vtk::{VtiArray, VtiWriter};
use fluxmap::math::{FieldSample, Vec3};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// Point dipole `m` at `p0`: B and its (symmetric, traceless) Jacobian.
fn dipole(p: Vec3, p0: Vec3, m: Vec3) -> FieldSample {
    let (b, g) = fluxmap::sources::dipole_field_and_jacobian(&p0, &m, &p).expect("off the dipole");
    FieldSample {
        b,
        g,
        on_source: false,
    }
}

fn field(p: Vec3) -> FieldSample {
    dipole(p, Vec3::new(0.3, -2.0, 0.1), Vec3::new(0.0, 1.0e4, 3.0e3))
}

fn grid(nx: usize, ny: usize, nz: usize) -> Grid3 {
    Grid3::new(
        Axis::new(-1.0, 1.0, nx).unwrap(),
        Axis::new(-0.5, 1.5, ny).unwrap(),
        Axis::new(-2.0, 2.0, nz).unwrap(),
    )
    .unwrap()
}

fn out_dir() -> PathBuf {
    let d = std::env::var_os("FLUXMAP_IO_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("fluxmap-io-bench"));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write the map of `g` in slabs of `slab` x-planes (samples computed in parallel).
fn write_map(path: &std::path::Path, g: Grid3, slab: usize, disturbance: bool) {
    let mut spec = FieldMapSpec::new(g, "# test map\n[[dipole]]\nm = [0.0, 1.0e4, 3.0e3]\n");
    spec.on_source = true;
    spec.disturbance = disturbance;
    let moment = Vec3::new(1.0, 0.0, 1.0);
    if disturbance {
        spec.extra_root_attrs.push((
            "moment_Am2".into(),
            AttrValue::F64Array(vec![moment.x, moment.y, moment.z]),
        ));
    }
    let w = FieldMapWriter::create(path, &spec).unwrap();
    let nx = g.x.n();
    let mut i0 = 0;
    while i0 < nx {
        let i1 = (i0 + slab).min(nx);
        let pts = g.slab_points_vec(i0..i1);
        let s: Vec<FieldSample> = pts.par_iter().map(|&p| field(p)).collect();
        w.write_slab(i0, &s).unwrap();
        if disturbance {
            let f: Vec<Vec3> = s.iter().map(|x| x.g.transpose() * moment).collect();
            let t: Vec<Vec3> = s.iter().map(|x| moment.cross(&x.b)).collect();
            let fm: Vec<f64> = s
                .iter()
                .map(|x| moment.norm() * x.g.singular_values().max())
                .collect();
            let tm: Vec<f64> = s.iter().map(|x| moment.norm() * x.b.norm()).collect();
            w.write_disturbance_slab(i0, &f, &t, &fm, &tm).unwrap();
        }
        i0 = i1;
    }
    w.finish().unwrap();
}

fn write_vti(path: &std::path::Path, g: Grid3, slab: usize) {
    let arrays = [
        VtiArray::vector("B"),
        VtiArray::scalar("Bmag"),
        VtiArray::tensor("gradB"),
    ];
    let w = VtiWriter::create(path, &g, &arrays).unwrap();
    let nx = g.x.n();
    let mut i0 = 0;
    while i0 < nx {
        let i1 = (i0 + slab).min(nx);
        let pts = g.slab_points_vec(i0..i1);
        let s: Vec<FieldSample> = pts.par_iter().map(|&p| field(p)).collect();
        let b: Vec<f64> = s.iter().flat_map(|x| [x.b.x, x.b.y, x.b.z]).collect();
        let bm: Vec<f64> = s.iter().map(|x| x.b.norm()).collect();
        let gr: Vec<f64> = s
            .iter()
            .flat_map(|x| (0..9).map(move |n| x.g[(n / 3, n % 3)]))
            .collect();
        w.write_slab(0, i0, &b).unwrap();
        w.write_slab(1, i0, &bm).unwrap();
        w.write_slab(2, i0, &gr).unwrap();
        i0 = i1;
    }
    w.finish().unwrap();
}

/// Every attribute kind, UTF-8 names, > 8 attributes, nested groups, a u8 dataset.
fn write_generic(path: &std::path::Path) {
    use fluxmap::io::h5write::{H5Dtype, H5Plan, H5Writer};
    let mut p = H5Plan::new();
    p.add_group("/grüppe").unwrap();
    p.add_group("/grüppe/inner").unwrap();
    let d = p
        .add_dataset("/grüppe/inner/mask", &[3, 4], H5Dtype::U8)
        .unwrap();
    let e = p.add_dataset("/x", &[2], H5Dtype::F64).unwrap();
    let attrs = [
        ("vlen_ascii", AttrValue::Str("FCC".into())),
        ("vlen_utf8", AttrValue::Str("µ0 = 4π·10⁻⁷ H/m".into())),
        ("vlen_big", AttrValue::Str("line\n".repeat(20_000))),
        ("empty", AttrValue::Str(String::new())),
        ("fixed_ascii", AttrValue::FixedStr("abc".into())),
        ("fixed_utf8", AttrValue::FixedStr("Ωmega".into())),
        ("f64", AttrValue::F64(-1.5e-300)),
        ("f64_array", AttrValue::F64Array(vec![1.0, 2.0, 3.0])),
        ("i64", AttrValue::I64(i64::MIN)),
        ("u64", AttrValue::U64(u64::MAX)),
        ("naïve_name", AttrValue::I64(7)),
    ];
    for (k, v) in attrs {
        p.set_attr("/", k, v).unwrap();
    }
    p.set_attr("/grüppe/inner/mask", "units", AttrValue::Str("1".into()))
        .unwrap();
    let w = H5Writer::create(path, &p).unwrap();
    w.write_all(d, &(0..12u8).collect::<Vec<_>>()).unwrap();
    w.write_all(e, &[f64::INFINITY, f64::NAN]).unwrap();
    w.finish().unwrap();
}

#[test]
#[ignore]
fn write_validation_files() {
    let d = out_dir();
    write_map(&d.join("map.h5"), grid(9, 7, 11), 2, false);
    write_map(&d.join("disturbance.h5"), grid(6, 5, 4), 4, true);
    write_vti(&d.join("map.vti"), grid(9, 7, 11), 2);
    write_generic(&d.join("generic.h5"));
    println!(
        "wrote {}/map.h5, disturbance.h5, map.vti, generic.h5",
        d.display()
    );
}

#[test]
#[ignore]
fn throughput_100() {
    let d = out_dir();
    let g = grid(100, 100, 100);
    let bytes = g.len() as f64 * 8.0 * (3.0 + 9.0 + 1.0 + 0.125);
    // Field evaluation alone, for reference.
    let t0 = Instant::now();
    let mut sink = 0.0;
    for i in 0..100 {
        let pts = g.slab_points_vec(i..i + 1);
        let s: Vec<FieldSample> = pts.par_iter().map(|&p| field(p)).collect();
        sink += s[0].b.x;
    }
    let t_eval = t0.elapsed().as_secs_f64();
    let path = d.join("tp100.h5");
    let t0 = Instant::now();
    write_map(&path, g, 10, false);
    let t_h5 = t0.elapsed().as_secs_f64();
    let vpath = d.join("tp100.vti");
    let t0 = Instant::now();
    write_vti(&vpath, g, 10);
    let t_vti = t0.elapsed().as_secs_f64();
    println!(
        "100^3 map ({:.0} MB data): field eval {t_eval:.2} s; HDF5 total {t_h5:.2} s \
         ({:.0} MB/s incl. eval, {:.0} MB/s excl.); VTI total {t_vti:.2} s ({:.0} MB/s excl. eval) [{sink:e}]",
        bytes / 1e6,
        bytes / 1e6 / t_h5,
        bytes / 1e6 / (t_h5 - t_eval).max(1e-9),
        bytes / 1e6 / (t_vti - t_eval).max(1e-9),
    );
    std::fs::remove_file(&path).unwrap();
    std::fs::remove_file(&vpath).unwrap();
}

#[test]
#[ignore]
fn rss_200x200x300() {
    let d = out_dir();
    let g = grid(200, 200, 300);
    let path = d.join("rss.h5");
    let t0 = Instant::now();
    write_map(&path, g, 8, false);
    let t = t0.elapsed().as_secs_f64();
    let size = std::fs::metadata(&path).unwrap().len();
    println!(
        "200x200x300 map: {:.2} GB in {t:.1} s ({:.0} MB/s incl. field evaluation)",
        size as f64 / 1e9,
        size as f64 / 1e6 / t
    );
    // Read a window back to make sure it is sane.
    let f = hdf5_pure::File::open_streaming(&path).unwrap();
    let w = f.dataset("/B").unwrap().read_f64_rows(123, 1).unwrap();
    let p = g.point(123, 0, 0);
    assert_eq!(w[0], field(p).b.x);
    std::fs::remove_file(&path).unwrap();
    if std::env::var_os("FLUXMAP_IO_VTI").is_some() {
        let vpath = d.join("rss.vti");
        let t0 = Instant::now();
        write_vti(&vpath, g, 8);
        let size = std::fs::metadata(&vpath).unwrap().len();
        println!(
            "200x200x300 vti: {:.2} GB in {:.1} s",
            size as f64 / 1e9,
            t0.elapsed().as_secs_f64()
        );
        std::fs::remove_file(&vpath).unwrap();
    }
}

/// Read a map written by another tool: `FLUXMAP_IO_READ=map.h5 cargo test --release
/// --test io_bench read_external_map -- --ignored --nocapture`.
#[test]
#[ignore]
fn read_external_map() {
    let Some(path) = std::env::var_os("FLUXMAP_IO_READ") else {
        println!("FLUXMAP_IO_READ not set; nothing to do");
        return;
    };
    let m = fluxmap::io::h5read::read_field_map(&path).unwrap();
    let map = m.clone().into_field_map().unwrap();
    let c = (map.grid().min_corner() + map.grid().max_corner()) / 2.0;
    let s = map
        .sample(c, fluxmap::field::interp::Method::Tricubic)
        .unwrap();
    println!(
        "grid {:?}, frame {}, units {:?}, version {}, source_toml {} bytes, on_source {}; B(centre) = {:?}",
        m.grid.shape(),
        m.frame,
        m.units,
        m.fluxmap_version,
        m.source_toml.len(),
        m.on_source.is_some(),
        s.b
    );
}
