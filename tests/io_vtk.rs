//! `.vti` writer: parse the file back (XML header + appended raw block) and check values.

use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::io::vtk::{VtiArray, VtiWriter, VtkError};
use std::collections::HashMap;

fn grid() -> Grid3 {
    Grid3::new(
        Axis::new(-1.0, 2.0, 4).unwrap(),
        Axis::new(0.5, 0.5, 1).unwrap(),
        Axis::new(0.0, 0.4, 5).unwrap(),
    )
    .unwrap()
}

fn grid2() -> Grid3 {
    Grid3::new(
        Axis::new(0.0, 1.0, 7).unwrap(),
        Axis::new(-1.0, 1.0, 3).unwrap(),
        Axis::new(0.0, 0.4, 5).unwrap(),
    )
    .unwrap()
}

fn val(i: usize, j: usize, k: usize, c: usize, a: usize) -> f64 {
    (a * 100000 + i * 1000 + j * 100 + k * 10 + c) as f64 + 0.5
}

/// Slab `i0..i1` of array `a` in grid order.
fn slab(g: &Grid3, a: usize, comps: usize, i0: usize, i1: usize) -> Vec<f64> {
    let [_, ny, nz] = g.shape();
    let mut v = Vec::new();
    for i in i0..i1 {
        for j in 0..ny {
            for k in 0..nz {
                for c in 0..comps {
                    v.push(val(i, j, k, c, a));
                }
            }
        }
    }
    v
}

fn attr<'a>(tag: &'a str, name: &str) -> &'a str {
    let key = format!(" {name}=\"");
    let s = tag.find(&key).unwrap_or_else(|| panic!("{name} in {tag}")) + key.len();
    let e = s + tag[s..].find('"').unwrap();
    &tag[s..e]
}

struct Parsed {
    header: String,
    arrays: HashMap<String, (usize, Vec<f64>)>,
}

fn parse(bytes: &[u8]) -> Parsed {
    let marker = b"<AppendedData encoding=\"raw\">";
    let pos = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .unwrap();
    let us = pos + bytes[pos..].iter().position(|&b| b == b'_').unwrap();
    let header = String::from_utf8(bytes[..us].to_vec()).unwrap();
    let base = us + 1;
    let mut arrays = HashMap::new();
    let mut last_end = base;
    for tag in header.split("<DataArray").skip(1) {
        let tag = &tag[..tag.find("/>").unwrap()];
        assert_eq!(attr(tag, "type"), "Float64");
        assert_eq!(attr(tag, "format"), "appended");
        let name = attr(tag, "Name").to_string();
        let comps: usize = attr(tag, "NumberOfComponents").parse().unwrap();
        let off: usize = attr(tag, "offset").parse().unwrap();
        let at = base + off;
        assert_eq!(at, last_end, "blocks are packed in declaration order");
        let n = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
        let data: Vec<f64> = bytes[at + 8..at + 8 + n]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        last_end = at + 8 + n;
        arrays.insert(name, (comps, data));
    }
    let tail = std::str::from_utf8(&bytes[last_end..]).unwrap();
    assert_eq!(tail, "\n  </AppendedData>\n</VTKFile>\n");
    Parsed { header, arrays }
}

fn check_values(g: &Grid3, p: &Parsed, names: &[(&str, usize)]) {
    let [nx, ny, nz] = g.shape();
    for (a, &(name, comps)) in names.iter().enumerate() {
        let (c, data) = &p.arrays[name];
        assert_eq!(*c, comps);
        assert_eq!(data.len(), g.len() * comps);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    for cc in 0..comps {
                        let idx = ((k * ny + j) * nx + i) * comps + cc;
                        assert_eq!(
                            data[idx],
                            val(i, j, k, cc, a),
                            "{name} at ({i},{j},{k}) c{cc}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn vti_header_and_values_roundtrip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.vti");
    let g = grid();
    let arrays = [
        VtiArray::vector("B"),
        VtiArray::scalar("Bmag"),
        VtiArray::tensor("gradB"),
    ];
    let w = VtiWriter::create(&path, &g, &arrays).unwrap();
    for (i0, i1) in [(2, 4), (0, 1), (1, 2)] {
        for (a, arr) in arrays.iter().enumerate() {
            w.write_slab(a, i0, &slab(&g, a, arr.kind.components(), i0, i1))
                .unwrap();
        }
    }
    assert!(!path.exists());
    w.finish().unwrap();
    let p = parse(&std::fs::read(&path).unwrap());
    assert!(
        p.header
            .starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\"")
    );
    assert!(
        p.header
            .contains("byte_order=\"LittleEndian\" header_type=\"UInt64\"")
    );
    assert!(p.header.contains("WholeExtent=\"0 3 0 0 0 4\""));
    assert!(p.header.contains("Origin=\"-1.0 0.5 0.0\""));
    assert!(p.header.contains("Spacing=\"1.0 1.0 0.1\""), "{}", p.header);
    assert!(
        p.header
            .contains("Scalars=\"Bmag\" Vectors=\"B\" Tensors=\"gradB\"")
    );
    check_values(&g, &p, &[("B", 3), ("Bmag", 1), ("gradB", 9)]);
}

#[test]
fn vti_small_buffer_many_flushes_scrambled_slabs() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.vti");
    let g = grid2();
    let arrays = [VtiArray::vector("force"), VtiArray::scalar("a&b<\"c\">")];
    let w = VtiWriter::create(&path, &g, &arrays).unwrap();
    w.set_buffer_bytes(700); // forces a flush every couple of slabs
    for (i0, i1) in [(5, 7), (0, 2), (3, 4), (2, 3), (4, 5)] {
        w.write_slab(1, i0, &slab(&g, 1, 1, i0, i1)).unwrap();
        w.write_slab(0, i0, &slab(&g, 0, 3, i0, i1)).unwrap();
    }
    w.finish().unwrap();
    let p = parse(&std::fs::read(&path).unwrap());
    assert!(p.header.contains("Name=\"a&amp;b&lt;&quot;c&quot;&gt;\""));
    let mut p = p;
    let esc = p.arrays.remove("a&amp;b&lt;&quot;c&quot;&gt;").unwrap();
    p.arrays.insert("s".into(), esc);
    check_values(&g, &p, &[("force", 3), ("s", 1)]);
}

#[test]
fn vti_errors_and_cleanup() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("e.vti");
    let g = grid2();
    assert!(matches!(
        VtiWriter::create(&path, &g, &[VtiArray::scalar("a"), VtiArray::vector("a")]),
        Err(VtkError::InvalidArray { .. })
    ));
    let w = VtiWriter::create(&path, &g, &[VtiArray::vector("B")]).unwrap();
    assert!(matches!(
        w.write_slab(1, 0, &[0.0; 45]),
        Err(VtkError::UnknownArray { index: 1, count: 1 })
    ));
    assert!(matches!(
        w.write_slab(0, 0, &[0.0; 44]),
        Err(VtkError::RaggedSlab { plane: 45, .. })
    ));
    assert!(matches!(
        w.write_slab(0, 6, &[0.0; 90]),
        Err(VtkError::SlabOutOfRange {
            i0: 6,
            i1: 8,
            nx: 7,
            ..
        })
    ));
    w.write_slab(0, 0, &[0.0; 90]).unwrap();
    w.write_slab(0, 4, &[0.0; 45]).unwrap();
    match w.finish() {
        Err(VtkError::Incomplete { name, i0: 2, i1: 4 }) => assert_eq!(name, "B"),
        other => panic!("unexpected {other:?}"),
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    {
        let w = VtiWriter::create(&path, &g, &[VtiArray::vector("B")]).unwrap();
        assert!(w.temp_path().exists());
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
