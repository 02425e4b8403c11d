//! Gmsh `.msh` 4.1 ASCII writer and reader for tetrahedral meshes ([`Mesh3d`]).
//!
//! **Writing** ([`write_msh3d`]): `$MeshFormat` (4.1, ASCII), `$PhysicalNames`,
//! `$Entities`, `$Nodes`, `$Elements`:
//! - region r is volume entity r+1 in 3-D physical group r+1 named `region_names[r]`;
//!   its tetrahedra are elements of type 4 (4-node tetrahedron);
//! - boundary tag t is surface entity t+1 in 2-D physical group t+1 named
//!   `boundary_names[t]`; its faces are elements of type 2 (3-node triangle), node order
//!   kept;
//! - node tag = node index + 1, each node classified on the volume of the lowest-numbered
//!   region among its tetrahedra, coordinates with round-trip precision; element tags
//!   follow the mesh order (faces first), so [`read_msh3d`] restores the same `Mesh3d`.
//!
//! The writer streams to any [`std::io::Write`]; the caller makes the file atomic.
//!
//! **Reading** ([`read_msh3d`]) accepts 4.1 ASCII files (Gmsh, meshio, [`write_msh3d`]):
//! tetrahedra (type 4) on volume entities, each volume's (first) physical tag giving the
//! region; triangles (type 2) on surface entities with a physical tag give boundary faces;
//! points (type 15), lines (type 1) and triangles on surfaces without a physical group are
//! ignored. Regions and boundary tags are numbered by increasing physical tag, named from
//! `$PhysicalNames` (or `region<tag>` / `boundary<tag>`). Errors: another version or
//! binary format, any other element type (prisms, second-order tetrahedra…),
//! tetrahedra in a volume without a physical group, no tetrahedra, missing nodes.
//! Negatively oriented tetrahedra are reoriented (last two nodes swapped); unused nodes
//! are dropped; nodes are numbered by increasing node tag and elements by increasing
//! element tag.

use super::msh::MshError;
use super::msh_parse::{Element, UsedNodes, parse};
use super::msh_write::MshMesh;
use super::{BoundaryFace, Mesh3d};
use std::io::{BufRead, Write};

/// Write `mesh` as Gmsh 4.1 ASCII (see the module documentation).
pub fn write_msh3d<W: Write>(mesh: &Mesh3d, w: W) -> Result<(), MshError> {
    MshMesh {
        dim: 3,
        face_type: 2,
        cell_type: 4,
        cell_words: ("tetrahedron", "tetrahedra"),
        face_word: "boundary face",
        node_count: mesh.nodes.len(),
        node: &|i| mesh.nodes[i],
        cells: &mesh.tets,
        cell_region: &mesh.tet_region,
        face_count: mesh.boundary_faces.len(),
        face: &|k| (mesh.boundary_faces[k].nodes, mesh.boundary_faces[k].tag),
        region_names: &mesh.region_names,
        boundary_names: &mesh.boundary_names,
    }
    .write(w)
}

/// Read a Gmsh 4.1 ASCII tetrahedral mesh (see the module documentation).
pub fn read_msh3d<R: BufRead>(mut r: R) -> Result<Mesh3d, MshError> {
    let mut text = String::new();
    r.read_to_string(&mut text)?;
    read_msh3d_str(&text)
}

/// [`read_msh3d`] from a string.
pub fn read_msh3d_str(text: &str) -> Result<Mesh3d, MshError> {
    let raw = parse(
        text,
        &[(1, 2), (2, 3), (4, 4)],
        "4-node tetrahedra (type 4), 3-node triangles (type 2), 2-node lines (type 1) and \
         points (type 15)",
    )?;
    let mut tet_el: Vec<Element<4>> = Vec::new();
    let mut tri_el: Vec<Element<3>> = Vec::new();
    for e in &raw.elements {
        let n = e.nodes;
        match e.ty {
            4 => tet_el.push((e.tag, n, e.entity, e.line)),
            2 if raw.phys_of(2, e.entity).is_some() => {
                tri_el.push((e.tag, [n[0], n[1], n[2]], e.entity, e.line))
            }
            _ => {}
        }
    }
    if tet_el.is_empty() {
        return Err(MshError::NoTetrahedra);
    }
    let (region_of, region_names) =
        raw.region_groups(3, &tet_el, |entity| MshError::NoPhysicalVolume { entity })?;
    let (bnd_of, boundary_names) = raw.numbered_groups(
        2,
        tri_el.iter().filter_map(|e| raw.phys_of(2, e.2)),
        "boundary",
    );
    tet_el.sort_by_key(|e| e.0);
    tri_el.sort_by_key(|e| e.0);
    let mut used = UsedNodes::new(&raw);
    let tet_raw = used.lookup_elements(&raw, &tet_el)?;
    let tri_raw = used.lookup_elements(&raw, &tri_el)?;
    let (newid, used) = used.finish();
    let mut mesh = Mesh3d {
        nodes: used.iter().map(|&(_, i)| raw.coords[i]).collect(),
        tets: Vec::with_capacity(tet_raw.len()),
        tet_region: Vec::with_capacity(tet_raw.len()),
        region_names,
        boundary_faces: tri_raw
            .iter()
            .map(|&(t, ent)| BoundaryFace {
                nodes: t.map(|i| newid[i]),
                tag: bnd_of[&raw.phys_of(2, ent).expect("filtered above")],
            })
            .collect(),
        boundary_names,
    };
    for &(t, ent) in &tet_raw {
        mesh.tets.push(t.map(|i| newid[i]));
        let p = raw.phys_of(3, ent).expect("checked above");
        mesh.tet_region.push(region_of[&p]);
        let k = mesh.tets.len() - 1;
        if mesh.tet_volume(k) < 0.0 {
            mesh.tets[k].swap(2, 3);
        }
    }
    Ok(mesh)
}
