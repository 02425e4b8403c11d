//! VTK writers, checked by parsing the files back: the `.vti` map writer (XML header +
//! appended raw block) and the 2-D FEM `.vtu` (ASCII, points duplicated per region).

use fluxmap::field::grid::{Axis, Grid3};
use fluxmap::io::files::fem2d_result::write_fem2d_vtu;
use fluxmap::io::files::fem2d_toml::parse_fem2d_model;
use fluxmap::io::files::field_map::vti_grid;
use fluxmap::io::formats::vtk::{VtiArray, VtiWriter, VtkError};
use fluxmap::math::Vec2;
use fluxmap::mesh::MeshOptions;
use fluxmap::study::fem2d::{build_fem2d, solve_fem2d};
use std::collections::HashMap;
use std::path::Path;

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
    let w = VtiWriter::create(&path, &vti_grid(&g), &arrays).unwrap();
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
    let w = VtiWriter::create(&path, &vti_grid(&g), &arrays).unwrap();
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
        VtiWriter::create(
            &path,
            &vti_grid(&g),
            &[VtiArray::scalar("a"), VtiArray::vector("a")]
        ),
        Err(VtkError::InvalidArray { .. })
    ));
    let w = VtiWriter::create(&path, &vti_grid(&g), &[VtiArray::vector("B")]).unwrap();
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
        let w = VtiWriter::create(&path, &vti_grid(&g), &[VtiArray::vector("B")]).unwrap();
        assert!(w.temp_path().exists());
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// The data arrays of an ASCII `.vtu`, by name (the point coordinates as `Points`), and
/// its string arrays (VTK's ASCII encoding: byte values, each string ended by a 0).
struct Vtu {
    arrays: HashMap<String, Vec<f64>>,
    strings: HashMap<String, Vec<String>>,
}

fn parse_vtu(text: &str) -> Vtu {
    let mut arrays = HashMap::new();
    let mut strings = HashMap::new();
    for chunk in text.split("<DataArray").skip(1) {
        let open = chunk.find('>').unwrap();
        let tag = &chunk[..open];
        let body = &chunk[open + 1..chunk.find("</DataArray>").unwrap()];
        assert_eq!(attr(tag, "format"), "ascii");
        let name = if tag.contains(" Name=\"") {
            attr(tag, "Name").to_string()
        } else {
            "Points".to_string()
        };
        if attr(tag, "type") == "String" {
            let bytes: Vec<u8> = body
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            let v: Vec<String> = bytes
                .split(|&b| b == 0)
                .filter(|s| !s.is_empty())
                .map(|s| String::from_utf8(s.to_vec()).unwrap())
                .collect();
            assert_eq!(
                v.len(),
                attr(tag, "NumberOfTuples").parse::<usize>().unwrap()
            );
            strings.insert(name, v);
        } else {
            let v = body
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect();
            arrays.insert(name, v);
        }
    }
    Vtu { arrays, strings }
}

/// Coaxial conductor: a wire (r < a, J) in an iron tube (a < r < b, μr = 10) in air, A = 0
/// on r = c. Exact: H_θ = J r/2 inside the wire, J a²/(2r) outside, B_θ = μ0 μr H_θ, so
/// the tangential B jumps by ×10 at r = a and by ÷10 at r = b. The VTU's per-region nodal
/// B must follow each side of both jumps; the all-elements average mixes them.
#[test]
fn fem2d_vtu_nodal_field_keeps_interface_jumps() {
    use std::f64::consts::PI;
    let (a, b, j, mu_r) = (0.01, 0.02, 1e6, 10.0);
    let model = format!(
        "[problem]\nkind = \"planar\"\n\n[[material]]\nname = \"iron\"\nmu_r = {mu_r}\n\n\
         [[circle]]\ncenter = [0.0, 0.0]\nradius = {a}\n\n[[circle]]\ncenter = [0.0, 0.0]\nradius = {b}\n\n\
         [[circle]]\ncenter = [0.0, 0.0]\nradius = 0.05\nboundary = \"outer\"\n\n\
         [[region]]\nname = \"wire\"\nlabel = [0.0, 0.0]\nmaterial = \"air\"\nmesh_size = 0.001\ncurrent_density = {j}\n\n\
         [[region]]\nname = \"tube\"\nlabel = [0.015, 0.0]\nmaterial = \"iron\"\nmesh_size = 0.001\n\n\
         [[region]]\nname = \"air\"\nlabel = [0.03, 0.0]\nmaterial = \"air\"\nmesh_size = 0.002\n\n\
         [[boundary]]\nname = \"outer\"\ncondition = \"dirichlet\"\n"
    );
    let spec = parse_fem2d_model(&model, "coax.toml", Path::new(".")).unwrap();
    let setup = build_fem2d(&spec, "coax.toml", &MeshOptions::default()).unwrap();
    let sol = solve_fem2d(&spec, &setup).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("coax.vtu");
    write_fem2d_vtu(&path, &setup.mesh, &sol)
        .unwrap()
        .commit()
        .unwrap();
    let vtu = parse_vtu(&std::fs::read_to_string(&path).unwrap());
    let m = &setup.mesh;
    let names = &vtu.strings["region_names"];
    assert_eq!(names, &m.region_names);
    let region_id = |n: &str| names.iter().position(|x| x == n).unwrap();
    let (wire, tube) = (region_id("wire"), region_id("tube"));

    // Each point takes the region of the cells using it; all of them must agree.
    let pts = &vtu.arrays["Points"];
    let conn = &vtu.arrays["connectivity"];
    let cell_region = &vtu.arrays["region"];
    let node = &vtu.arrays["node"];
    let np = node.len();
    assert_eq!(pts.len(), 3 * np);
    assert_eq!(conn.len(), 3 * m.triangles.len());
    let mut point_region = vec![None; np];
    for (c, tri) in conn.chunks(3).enumerate() {
        let r = cell_region[c] as usize;
        assert_eq!(r, m.triangle_region[c] as usize);
        for &p in tri {
            let slot = &mut point_region[p as usize];
            assert!(
                slot.is_none_or(|q| q == r),
                "point {p} is shared by two regions"
            );
            *slot = Some(r);
        }
    }
    // One point per (node, region): interface nodes twice, every other node once.
    let radius = |p: Vec2| p.norm();
    let on = |r: f64, s: f64| (r - s).abs() < 1e-9 * s;
    let interface_nodes = m
        .nodes
        .iter()
        .filter(|&&p| on(radius(p), a) || on(radius(p), b))
        .count();
    assert!(interface_nodes > 100);
    assert_eq!(np, m.nodes.len() + interface_nodes);

    let smeared = fluxmap::fem::nodal_b(&sol);
    let bn = &vtu.arrays["B_nodal"];
    let a_pt = &vtu.arrays["A"];
    let mut a_of_node = vec![None; m.nodes.len()];
    let (mut worst_region, mut best_smeared, mut interior_diff) = (0.0f64, f64::INFINITY, 0.0f64);
    // Smallest ratio (error of the all-element average) / (error of the one-sided value).
    let mut min_gain = f64::INFINITY;
    for k in 0..np {
        let n = node[k] as usize;
        let p = Vec2::new(pts[3 * k], pts[3 * k + 1]);
        assert_eq!(p, m.nodes[n], "point {k} is not at its mesh node");
        // A is continuous: every copy of a node has the same value.
        assert!(a_of_node[n].is_none_or(|v| v == a_pt[k]));
        a_of_node[n] = Some(a_pt[k]);
        let (b_vtu, b_avg) = (Vec2::new(bn[3 * k], bn[3 * k + 1]), smeared[n]);
        let r = radius(p);
        if !(on(r, a) || on(r, b)) {
            interior_diff =
                interior_diff.max((b_vtu.x - b_avg.x).abs() + (b_vtu.y - b_avg.y).abs());
            continue;
        }
        let reg = point_region[k].unwrap();
        let mu = if reg == tube { mu_r } else { 1.0 };
        let h = if reg == wire {
            j * r / 2.0
        } else {
            j * a * a / (2.0 * r)
        };
        let bt = 4e-7 * PI * mu * h;
        let exact = Vec2::new(-bt * p.y / r, bt * p.x / r);
        let err = |v: Vec2| (v - exact).norm() / bt;
        let (e_vtu, e_avg) = (err(b_vtu), err(b_avg));
        worst_region = worst_region.max(e_vtu);
        best_smeared = best_smeared.min(e_avg);
        min_gain = min_gain.min(e_avg / e_vtu);
    }
    println!(
        "interface nodes {interface_nodes}: one-sided nodal B max rel. error {worst_region:.3e}, \
         all-element average min rel. error {best_smeared:.3e}, smallest error ratio {min_gain:.1}"
    );
    // Away from interfaces the per-region and the all-element averages are the same.
    assert!(interior_diff < 1e-12, "{interior_diff}");
    assert!(worst_region < 0.05, "{worst_region}");
    assert!(best_smeared > 0.1, "{best_smeared}");
    assert!(min_gain > 5.0, "{min_gain}");
}
