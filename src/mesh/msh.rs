//! Gmsh `.msh` 4.1 ASCII writer and reader.
//!
//! **Writing** ([`write_msh`]) produces `$MeshFormat` (4.1, ASCII), `$PhysicalNames`,
//! `$Entities`, `$Nodes` and `$Elements`:
//! - region r of the [`Mesh2d`] is surface entity r+1 in 2-D physical group r+1 named
//!   `region_names[r]`; its triangles are elements of type 2;
//! - boundary tag t is curve entity t+1 in 1-D physical group t+1 named
//!   `boundary_names[t]`; its boundary edges are elements of type 1 (in the curve's
//!   direction);
//! - node tag = node index + 1; each node is classified on the surface of the
//!   lowest-numbered region among its triangles; coordinates are written with
//!   round-trip precision, z = 0; element tags follow the mesh order (edges first), so
//!   [`read_msh`] restores the same `Mesh2d`.
//!
//! The writer streams to any [`std::io::Write`]; the caller makes the file atomic.
//! Tetrahedral meshes: [`super::msh3d`].
//!
//! **Reading** ([`read_msh`]) accepts 4.1 ASCII files (as written by Gmsh, meshio or
//! [`write_msh`]): triangles (type 2) on surface entities give the triangles, each
//! surface's (first) physical tag giving the region; lines (type 1) on curve entities with
//! a physical tag give boundary edges; point elements (type 15) and lines on curves
//! without a physical group are ignored. Regions and boundary tags are numbered by
//! increasing physical tag (so a file written here reads back identically); names come
//! from `$PhysicalNames` (or `region<tag>` / `boundary<tag>` when unnamed). Errors:
//! another version or binary format, any other element type (quadrangles, second-order
//! elements, 3-D elements…), triangles on a surface without a physical group, nodes off
//! the z = 0 plane, missing nodes. (Files re-written by meshio 5 declare no curve
//! entities, so their lines carry no physical group and are ignored: such a mesh reads
//! with regions but without boundary edges.) Clockwise triangles are reoriented; unused
//! nodes are dropped; nodes are numbered by increasing node tag and elements by
//! increasing element tag.

use super::msh_parse::{Element, UsedNodes, parse};
use super::msh_write::MshMesh;
use super::{BoundaryEdge, Mesh2d};
use crate::math::{Vec2, Vec3};
use std::io::{BufRead, Write};

/// Errors of `.msh` reading and writing.
#[derive(Debug, thiserror::Error)]
pub enum MshError {
    /// An I/O error.
    #[error("msh I/O: {0}")]
    Io(#[from] std::io::Error),
    /// Malformed content.
    #[error("msh line {line}: {message}")]
    Format {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Not a 4.1 file.
    #[error(
        "msh: version {version} is not supported (only 4.1; re-export with Gmsh's -format msh41)"
    )]
    UnsupportedVersion {
        /// The version string of the file.
        version: String,
    },
    /// Binary file.
    #[error("msh: binary files are not supported (export as ASCII, Gmsh option -bin 0)")]
    Binary,
    /// An element type the reader does not accept (2-D: other than triangles, lines and
    /// points; 3-D: other than tetrahedra, triangles, lines and points).
    #[error(
        "msh line {line}: element type {element_type} ({name}) in entity (dim {dim}, tag \
         {entity}) is not supported; only {accepted}"
    )]
    UnsupportedElement {
        /// Line of the element block header.
        line: usize,
        /// Gmsh element type number.
        element_type: u32,
        /// Its name.
        name: &'static str,
        /// Entity dimension.
        dim: u32,
        /// Entity tag.
        entity: i64,
        /// The element types accepted.
        accepted: &'static str,
    },
    /// Triangles on a surface that belongs to no physical group.
    #[error(
        "msh: surface {entity} has triangles but no physical group; define a 2-D physical \
         group (region) for every meshed surface"
    )]
    NoPhysicalSurface {
        /// Surface entity tag.
        entity: i64,
    },
    /// Tetrahedra in a volume that belongs to no physical group.
    #[error(
        "msh: volume {entity} has tetrahedra but no physical group; define a 3-D physical \
         group (region) for every meshed volume"
    )]
    NoPhysicalVolume {
        /// Volume entity tag.
        entity: i64,
    },
    /// No tetrahedra at all (3-D reader).
    #[error("msh: the file has no tetrahedra")]
    NoTetrahedra,
    /// No triangles at all.
    #[error("msh: the file has no triangles")]
    NoTriangles,
    /// A node off the z = 0 plane.
    #[error("msh: node {node} has z = {z}; only planar meshes in z = 0 are supported")]
    NonPlanar {
        /// Node tag.
        node: u64,
        /// Its z coordinate.
        z: f64,
    },
    /// An element refers to a node that does not exist.
    #[error("msh line {line}: element refers to missing node {node}")]
    MissingNode {
        /// Line of the element.
        line: usize,
        /// The node tag.
        node: u64,
    },
    /// The mesh to write is inconsistent.
    #[error("msh write: {0}")]
    BadMesh(String),
}

/// Write `mesh` as Gmsh 4.1 ASCII.
pub fn write_msh<W: Write>(mesh: &Mesh2d, w: W) -> Result<(), MshError> {
    MshMesh {
        dim: 2,
        face_type: 1,
        cell_type: 2,
        cell_words: ("triangle", "triangles"),
        face_word: "boundary edge",
        node_count: mesh.nodes.len(),
        node: &|i| {
            let p = mesh.nodes[i];
            Vec3::new(p.x, p.y, 0.0)
        },
        cells: &mesh.triangles,
        cell_region: &mesh.triangle_region,
        face_count: mesh.boundary_edges.len(),
        face: &|k| (mesh.boundary_edges[k].nodes, mesh.boundary_edges[k].tag),
        region_names: &mesh.region_names,
        boundary_names: &mesh.boundary_names,
    }
    .write(w)
}

/// Read a Gmsh 4.1 ASCII mesh (see the module documentation for what is accepted).
pub fn read_msh<R: BufRead>(mut r: R) -> Result<Mesh2d, MshError> {
    let mut text = String::new();
    r.read_to_string(&mut text)?;
    read_msh_str(&text)
}

/// [`read_msh`] from a string.
pub fn read_msh_str(text: &str) -> Result<Mesh2d, MshError> {
    let raw = parse(
        text,
        &[(1, 2), (2, 3)],
        "3-node triangles (type 2), 2-node lines (type 1) and points (type 15)",
    )?;
    // (element tag, node tags, entity, line)
    let mut tri_el: Vec<Element<3>> = Vec::new();
    let mut line_el: Vec<Element<2>> = Vec::new();
    for e in &raw.elements {
        let n = e.nodes;
        match e.ty {
            1 => line_el.push((e.tag, [n[0], n[1]], e.entity, e.line)),
            _ => tri_el.push((e.tag, [n[0], n[1], n[2]], e.entity, e.line)),
        }
    }
    if tri_el.is_empty() {
        return Err(MshError::NoTriangles);
    }
    // Physical groups → regions and boundary tags, by increasing physical tag.
    let (region_of, region_names) =
        raw.region_groups(2, &tri_el, |entity| MshError::NoPhysicalSurface { entity })?;
    let (bnd_of, boundary_names) = raw.numbered_groups(
        1,
        line_el.iter().filter_map(|e| raw.phys_of(1, e.2)),
        "boundary",
    );
    tri_el.sort_by_key(|e| e.0);
    line_el.sort_by_key(|e| e.0);
    line_el.retain(|e| raw.phys_of(1, e.2).is_some());
    let mut used = UsedNodes::new(&raw);
    let tri_raw = used.lookup_elements(&raw, &tri_el)?;
    let line_raw = used.lookup_elements(&raw, &line_el)?;
    let (newid, used) = used.finish();
    let coords = &raw.coords;
    let nodes: Vec<Vec2> = used
        .iter()
        .map(|&(_, i)| Vec2::new(coords[i][0], coords[i][1]))
        .collect();
    let mut triangles = Vec::with_capacity(tri_raw.len());
    let mut triangle_region = Vec::with_capacity(tri_raw.len());
    for &(t, ent) in &tri_raw {
        let [a, b, c] = t.map(|i| newid[i]);
        let (pa, pb, pc) = (nodes[a], nodes[b], nodes[c]);
        let o = (pb - pa).perp(&(pc - pa));
        triangles.push(if o < 0.0 { [a, c, b] } else { [a, b, c] });
        let p = raw.phys_of(2, ent).expect("checked above");
        triangle_region.push(region_of[&p]);
    }
    let boundary_edges: Vec<BoundaryEdge> = line_raw
        .iter()
        .map(|&(l, ent)| BoundaryEdge {
            nodes: l.map(|i| newid[i]),
            tag: bnd_of[&raw.phys_of(1, ent).expect("retained")],
        })
        .collect();
    // Planarity.
    let scale = coords
        .iter()
        .map(|c| c[0].abs().max(c[1].abs()))
        .fold(0.0f64, f64::max)
        .max(f64::MIN_POSITIVE);
    for &(tag, i) in &used {
        let z = coords[i][2];
        if z.abs() > 1e-9 * scale {
            return Err(MshError::NonPlanar { node: tag, z });
        }
    }
    Ok(Mesh2d {
        nodes,
        triangles,
        triangle_region,
        region_names,
        boundary_edges,
        boundary_names,
    })
}
