//! Result files of a 2-D solve: the HDF5 result file and the VTU file, and their size
//! estimates.
//!
//! HDF5 layout: `/mesh/nodes [N,2]` (m), `/mesh/triangles [T,3]` (u32, counter-clockwise),
//! `/mesh/triangle_region [T]` (u32, index into the `region_names` attribute, one name per
//! line), `/A [N]` (Wb/m: A_z planar, A_φ axisymmetric, at the mesh vertices), `/B [T,2]`
//! (T at element centroids: (B_x, B_y) planar, (B_r, B_z) axisymmetric); root attributes
//! `kind`, `units`, `model_toml` (the exact input), `fluxmap_version`, `summary_json`.

use std::io::Write;
use std::path::Path;

use crate::fem::{Formulation, Solution};
use crate::io::formats::atomic::{AtomicFile, Staged};
use crate::io::formats::h5write::{AttrValue, H5Dtype, H5Plan, H5WriteError, H5Writer};
use crate::math::Vec2;
use crate::mesh::Mesh2d;

/// Characters of one `f64` in a text output at most (`{:e}` or shortest round trip, e.g.
/// `-1.2345678901234567e-308`) and of one index with its separator.
const TEXT_NUMBER: u64 = 25;
const TEXT_INDEX: u64 = 11;
/// Headers, attributes, the summary JSON and HDF5 metadata: a generous allowance.
const FIXED_OVERHEAD: u64 = 1 << 17;

/// Estimated sizes (bytes) of the result files of a mesh, known once the mesh is, for the
/// free-space check before solving and writing
/// ([`RunFiles::recheck_space`](crate::io::formats::atomic::RunFiles::recheck_space)). Text numbers
/// are counted at their longest, so the estimates err high.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fem2dOutputBytes {
    /// The HDF5 result ([`write_fem2d_h5`]).
    pub h5: u64,
    /// The `.vtu` ([`write_fem2d_vtu`]).
    pub vtu: u64,
    /// The `.msh` ([`crate::mesh::write_msh`]).
    pub msh: u64,
}

/// [`Fem2dOutputBytes`] of `mesh`; `model_toml_bytes` is the length of the model text
/// stored in the HDF5 file.
pub fn fem2d_output_bytes(mesh: &Mesh2d, model_toml_bytes: usize) -> Fem2dOutputBytes {
    let n = mesh.nodes.len() as u64;
    let t = mesh.triangles.len() as u64;
    let e = mesh.boundary_edges.len() as u64;
    let names: u64 = mesh.region_names.iter().map(|r| r.len() as u64 + 1).sum();
    // HDF5: nodes [n,2] f64, A [n] f64; triangles [t,3] u32, region [t] u32, B [t,2] f64.
    let h5 = n
        .saturating_mul(3 * 8)
        .saturating_add(t.saturating_mul(3 * 4 + 4 + 2 * 8))
        .saturating_add(model_toml_bytes as u64 + names + FIXED_OVERHEAD);
    // VTU: one point per (node, region) pair (points are duplicated at interfaces), each
    // with coordinates, A, B_nodal, |B_nodal| and the node index; per cell the
    // connectivity, offset, type, B, |B| and region.
    let mut pairs: Vec<(usize, u32)> = mesh
        .triangles
        .iter()
        .zip(&mesh.triangle_region)
        .flat_map(|(tri, &r)| tri.iter().map(move |&v| (v, r)))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    let points = pairs.len() as u64;
    let vtu = points
        .saturating_mul(6 * TEXT_NUMBER + TEXT_INDEX)
        .saturating_add(t.saturating_mul(5 * TEXT_INDEX + 3 * TEXT_NUMBER + 2))
        .saturating_add(4 * names + FIXED_OVERHEAD);
    // MSH 4.1: a tag line and an "x y 0" line per node; a line per boundary edge and per
    // triangle.
    let msh = n
        .saturating_mul(2 * TEXT_NUMBER + 2 + TEXT_INDEX)
        .saturating_add(e.saturating_mul(3 * TEXT_INDEX))
        .saturating_add(t.saturating_mul(4 * TEXT_INDEX))
        .saturating_add(names + FIXED_OVERHEAD);
    Fem2dOutputBytes { h5, vtu, msh }
}

/// Estimated bytes of the samples CSV for `rows` sample points: at most nine numbers a
/// row, known from the command line before any work.
pub fn fem2d_samples_csv_bytes(rows: u64) -> u64 {
    rows.saturating_mul(9 * TEXT_NUMBER + 10)
        .saturating_add(256)
}

/// A at the mesh vertices (from the element solution at each vertex).
pub fn vertex_potential(mesh: &Mesh2d, sol: &Solution) -> Vec<f64> {
    let mut a = vec![0.0; mesh.nodes.len()];
    for (e, t) in mesh.triangles.iter().enumerate() {
        for (k, &n) in t.iter().enumerate() {
            let mut lam = [0.0; 3];
            lam[k] = 1.0;
            if let Some((v, _)) = sol.eval_in_element(e, lam) {
                a[n] = v;
            }
        }
    }
    a
}

/// Write the HDF5 result (see the module docs); returns the complete file for
/// [`commit_all`](crate::io::formats::atomic::commit_all).
pub fn write_fem2d_h5(
    path: &Path,
    m: &Mesh2d,
    sol: &Solution,
    model_toml: &str,
    summary_json: &str,
) -> Result<Staged, H5WriteError> {
    let (n, t) = (m.nodes.len(), m.triangles.len());
    let mut p = H5Plan::new();
    p.add_group("/mesh")?;
    let nodes = p.add_dataset("/mesh/nodes", &[n, 2], H5Dtype::F64)?;
    let tris = p.add_dataset("/mesh/triangles", &[t, 3], H5Dtype::U32)?;
    let reg = p.add_dataset("/mesh/triangle_region", &[t], H5Dtype::U32)?;
    let a = p.add_dataset("/A", &[n], H5Dtype::F64)?;
    let b = p.add_dataset("/B", &[t, 2], H5Dtype::F64)?;
    let (kind, units) = match sol.formulation() {
        Formulation::Planar { .. } => (
            "planar",
            "nodes m; A = A_z Wb/m; B = (Bx, By) T at element centroids",
        ),
        Formulation::Axisymmetric => (
            "axisymmetric",
            "nodes (r, z) m; A = A_phi Wb/m; B = (Br, Bz) T at element centroids",
        ),
    };
    p.set_attr("/", "kind", AttrValue::Str(kind.into()))?;
    p.set_attr("/", "units", AttrValue::Str(units.into()))?;
    p.set_attr("/", "model_toml", AttrValue::Str(model_toml.into()))?;
    p.set_attr(
        "/",
        "fluxmap_version",
        AttrValue::Str(env!("CARGO_PKG_VERSION").into()),
    )?;
    p.set_attr(
        "/",
        "region_names",
        AttrValue::Str(m.region_names.join("\n")),
    )?;
    p.set_attr("/", "summary_json", AttrValue::Str(summary_json.into()))?;
    let w = H5Writer::create(path, &p)?;
    w.write_all(
        nodes,
        &m.nodes
            .iter()
            .flat_map(|p| [p.x, p.y])
            .collect::<Vec<f64>>(),
    )?;
    w.write_all(
        tris,
        &m.triangles
            .iter()
            .flatten()
            .map(|&i| i as u32)
            .collect::<Vec<u32>>(),
    )?;
    w.write_all(reg, &m.triangle_region)?;
    w.write_all(a, &vertex_potential(m, sol))?;
    w.write_all(
        b,
        &sol.b_elements()
            .into_iter()
            .flat_map(|b| [b.x, b.y])
            .collect::<Vec<f64>>(),
    )?;
    w.stage()
}

/// A string array for VTK XML `FieldData` in ASCII: each string as its byte values,
/// terminated by a 0 (how VTK's own writer stores a `vtkStringArray`).
fn vtk_ascii_strings(names: &[String]) -> String {
    let mut out = String::new();
    for n in names {
        for b in n.bytes() {
            out += &format!("{b} ");
        }
        out += "0\n";
    }
    out
}

/// Write the VTK XML unstructured grid (ASCII, `.vtu`) of the solution; returns the
/// complete file for [`commit_all`](crate::io::formats::atomic::commit_all).
///
/// **Points are duplicated at material interfaces**: the grid has one point per
/// (mesh node, region) pair ([`crate::fem::nodal_b_by_region`]), and each triangle uses the
/// points of its own region. A node inside a region is one point; a node on the boundary
/// between k regions is k coincident points. The smoothed point field `B_nodal` is
/// therefore continuous inside every region and jumps exactly at interfaces, as the
/// physical field does (the tangential B jumps by the permeability ratio, or by μ0 H_c at a
/// magnet edge), instead of being smeared over the element layers next to them (an average
/// over all elements at a node would mix, e.g., iron and air values at an iron surface).
/// In ParaView, colour by `B_nodal` for the smoothed field or by the cell array `B` for the
/// raw element values, and use `Threshold` on `region` to show one region. Regions share
/// no points, so every connected piece of the grid (as `Connectivity` finds them) lies in
/// one region.
///
/// Contents (coordinates: (x, y, 0) m planar, (r, z, 0) m axisymmetric):
/// - point data `A` (Wb/m; A_z planar, A_φ axisymmetric; equal on the copies of a node),
///   `B_nodal` (T; (B_x, B_y, 0) or (B_r, B_z, 0): area-weighted average over the node's
///   elements *of that region*), `Bmag_nodal` (T) and `node` (the mesh node index, the
///   row of `/mesh/nodes` in the HDF5 result);
/// - cell data `B` (T, at the element centroid), `Bmag` (T) and `region` (index into the
///   field-data string array `region_names`, as `/mesh/triangle_region` in the HDF5 file).
pub fn write_fem2d_vtu(path: &Path, m: &Mesh2d, sol: &Solution) -> std::io::Result<Staged> {
    let by_region = crate::fem::nodal_b_by_region(sol);
    let a_node = vertex_potential(m, sol);
    let mut f = AtomicFile::create(path)?;
    writeln!(f, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        f,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(
        f,
        "<UnstructuredGrid><FieldData><DataArray type=\"String\" Name=\"region_names\" NumberOfTuples=\"{}\" format=\"ascii\">",
        m.region_names.len()
    )?;
    write!(f, "{}", vtk_ascii_strings(&m.region_names))?;
    writeln!(f, "</DataArray></FieldData>")?;
    writeln!(
        f,
        "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        by_region.len(),
        m.triangles.len()
    )?;
    writeln!(
        f,
        r#"<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">"#
    )?;
    for &n in &by_region.node_of {
        let p = m.nodes[n];
        writeln!(f, "{:e} {:e} 0", p.x, p.y)?;
    }
    writeln!(f, "</DataArray></Points>")?;
    writeln!(
        f,
        r#"<Cells><DataArray type="Int64" Name="connectivity" format="ascii">"#
    )?;
    for c in &by_region.corners {
        writeln!(f, "{} {} {}", c[0], c[1], c[2])?;
    }
    writeln!(
        f,
        r#"</DataArray><DataArray type="Int64" Name="offsets" format="ascii">"#
    )?;
    for k in 1..=m.triangles.len() {
        writeln!(f, "{}", 3 * k)?;
    }
    writeln!(
        f,
        r#"</DataArray><DataArray type="UInt8" Name="types" format="ascii">"#
    )?;
    for _ in &m.triangles {
        writeln!(f, "5")?;
    }
    writeln!(f, "</DataArray></Cells>")?;
    writeln!(
        f,
        r#"<PointData Scalars="A" Vectors="B_nodal"><DataArray type="Float64" Name="A" format="ascii">"#
    )?;
    for &n in &by_region.node_of {
        writeln!(f, "{:e}", a_node[n])?;
    }
    writeln!(
        f,
        r#"</DataArray><DataArray type="Float64" Name="B_nodal" NumberOfComponents="3" format="ascii">"#
    )?;
    for v in &by_region.values {
        writeln!(f, "{:e} {:e} 0", v[0], v[1])?;
    }
    writeln!(
        f,
        r#"</DataArray><DataArray type="Float64" Name="Bmag_nodal" format="ascii">"#
    )?;
    for v in &by_region.values {
        writeln!(f, "{:e}", (v[0] * v[0] + v[1] * v[1]).sqrt())?;
    }
    writeln!(
        f,
        r#"</DataArray><DataArray type="Int64" Name="node" format="ascii">"#
    )?;
    for n in &by_region.node_of {
        writeln!(f, "{n}")?;
    }
    writeln!(f, "</DataArray></PointData>")?;
    writeln!(
        f,
        r#"<CellData Scalars="region" Vectors="B"><DataArray type="Float64" Name="B" NumberOfComponents="3" format="ascii">"#
    )?;
    let b = sol.b_elements();
    for v in &b {
        writeln!(f, "{:e} {:e} 0", v[0], v[1])?;
    }
    writeln!(
        f,
        r#"</DataArray><DataArray type="Float64" Name="Bmag" format="ascii">"#
    )?;
    for v in &b {
        writeln!(f, "{:e}", (v[0] * v[0] + v[1] * v[1]).sqrt())?;
    }
    writeln!(
        f,
        r#"</DataArray><DataArray type="Int32" Name="region" format="ascii">"#
    )?;
    for r in &m.triangle_region {
        writeln!(f, "{r}")?;
    }
    writeln!(
        f,
        "</DataArray></CellData></Piece></UnstructuredGrid></VTKFile>"
    )?;
    f.stage()
}

/// One row of the samples CSV of a 2-D solve, in model coordinates (m) and T: planar
/// `(x, y)`, `(B_x, B_y)`; axisymmetric `(r, z)`, `(B_r, B_z)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fem2dSampleRow {
    /// A point of a sample circle about the origin, with B also in polar components.
    Circle {
        /// Circle radius (m).
        radius_m: f64,
        /// Polar angle from +x (degrees).
        theta_deg: f64,
        /// Point.
        point_m: Vec2,
        /// B in model components.
        b_t: Vec2,
        /// B_r and B_θ about the origin.
        b_polar_t: Vec2,
    },
    /// A point of a sample line.
    Line {
        /// Point.
        point_m: Vec2,
        /// B in model components.
        b_t: Vec2,
    },
}

/// Stages the samples CSV at `path` (see `docs/fem-result.md`): header
/// `kind,radius_m,theta_deg,<x>,<y>,<Bx>,<By>,Bpolar_r_T,Bpolar_theta_T` with the model's
/// coordinate names, one row per sample, numbers in `{:e}`.
pub fn write_fem2d_samples_csv(
    path: &Path,
    formulation: Formulation,
    rows: &[Fem2dSampleRow],
) -> std::io::Result<Staged> {
    let mut f = AtomicFile::create(path)?;
    let cols = match formulation {
        Formulation::Planar { .. } => "x_m,y_m,Bx_T,By_T",
        Formulation::Axisymmetric => "r_m,z_m,Br_T,Bz_T",
    };
    writeln!(
        f,
        "kind,radius_m,theta_deg,{cols},Bpolar_r_T,Bpolar_theta_T"
    )?;
    for r in rows {
        match *r {
            Fem2dSampleRow::Circle {
                radius_m,
                theta_deg,
                point_m: p,
                b_t: b,
                b_polar_t: bp,
            } => writeln!(
                f,
                "circle,{radius_m:e},{theta_deg:e},{:e},{:e},{:e},{:e},{:e},{:e}",
                p.x, p.y, b.x, b.y, bp.x, bp.y
            )?,
            Fem2dSampleRow::Line { point_m: p, b_t: b } => {
                writeln!(f, "line,,,{:e},{:e},{:e},{:e},,", p.x, p.y, b.x, b.y)?
            }
        }
    }
    f.stage()
}
