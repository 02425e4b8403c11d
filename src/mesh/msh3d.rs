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
use super::msh_parse::{UsedNodes, parse};
use super::{BoundaryFace, Mesh3d};
use std::io::{BufRead, Write};

/// Write `mesh` as Gmsh 4.1 ASCII (see the module documentation).
pub fn write_msh3d<W: Write>(mesh: &Mesh3d, mut w: W) -> Result<(), MshError> {
    check_for_writing(mesh)?;
    let nr = mesh.region_names.len();
    let nb = mesh.boundary_names.len();
    let nn = mesh.nodes.len();
    let quote = |s: &str| s.replace('"', "'").replace(['\n', '\r'], " ");
    writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
    writeln!(w, "$PhysicalNames\n{}", nr + nb)?;
    for (t, n) in mesh.boundary_names.iter().enumerate() {
        writeln!(w, "2 {} \"{}\"", t + 1, quote(n))?;
    }
    for (r, n) in mesh.region_names.iter().enumerate() {
        writeln!(w, "3 {} \"{}\"", r + 1, quote(n))?;
    }
    writeln!(w, "$EndPhysicalNames")?;

    let empty = [f64::INFINITY, f64::INFINITY, f64::INFINITY].map(|x| [x, -x]);
    let grow = |b: &mut [[f64; 2]; 3], p: [f64; 3]| {
        for k in 0..3 {
            b[k][0] = b[k][0].min(p[k]);
            b[k][1] = b[k][1].max(p[k]);
        }
    };
    let mut vbox = vec![empty; nr];
    let mut node_entity = vec![usize::MAX; nn];
    for (k, t) in mesh.tets.iter().enumerate() {
        let r = mesh.tet_region[k] as usize;
        for &i in t {
            grow(&mut vbox[r], mesh.nodes[i]);
            node_entity[i] = node_entity[i].min(r);
        }
    }
    let mut sbox = vec![empty; nb];
    for f in &mesh.boundary_faces {
        for &i in &f.nodes {
            grow(&mut sbox[f.tag as usize], mesh.nodes[i]);
        }
    }
    let bbox = |b: &[[f64; 2]; 3]| {
        if b[0][0].is_finite() {
            format!(
                "{} {} {} {} {} {}",
                b[0][0], b[1][0], b[2][0], b[0][1], b[1][1], b[2][1]
            )
        } else {
            "0 0 0 0 0 0".to_string()
        }
    };
    writeln!(w, "$Entities\n0 0 {nb} {nr}")?;
    for (t, b) in sbox.iter().enumerate() {
        writeln!(w, "{} {} 1 {} 0", t + 1, bbox(b), t + 1)?;
    }
    for (r, b) in vbox.iter().enumerate() {
        writeln!(w, "{} {} 1 {} 0", r + 1, bbox(b), r + 1)?;
    }
    writeln!(w, "$EndEntities")?;

    // Nodes: one block per volume (unused nodes go to the first volume).
    let mut by_entity: Vec<Vec<usize>> = vec![Vec::new(); nr.max(1)];
    for (i, &e) in node_entity.iter().enumerate() {
        by_entity[if e == usize::MAX { 0 } else { e }].push(i);
    }
    let blocks = by_entity.iter().filter(|v| !v.is_empty()).count();
    writeln!(w, "$Nodes\n{blocks} {nn} {} {nn}", usize::from(nn > 0))?;
    for (r, ids) in by_entity.iter().enumerate() {
        if ids.is_empty() {
            continue;
        }
        writeln!(w, "3 {} 0 {}", r + 1, ids.len())?;
        for &i in ids {
            writeln!(w, "{}", i + 1)?;
        }
        for &i in ids {
            let p = mesh.nodes[i];
            writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
        }
    }
    writeln!(w, "$EndNodes")?;

    let mut faces: Vec<Vec<usize>> = vec![Vec::new(); nb];
    for (k, f) in mesh.boundary_faces.iter().enumerate() {
        faces[f.tag as usize].push(k);
    }
    let mut tets: Vec<Vec<usize>> = vec![Vec::new(); nr];
    for (k, &r) in mesh.tet_region.iter().enumerate() {
        tets[r as usize].push(k);
    }
    let nf = mesh.boundary_faces.len();
    let ne = nf + mesh.tets.len();
    let blocks = faces.iter().chain(&tets).filter(|v| !v.is_empty()).count();
    writeln!(w, "$Elements\n{blocks} {ne} {} {ne}", usize::from(ne > 0))?;
    // Element tags keep the mesh order: face k → k + 1, tetrahedron k → #faces + k + 1.
    for (t, ks) in faces.iter().enumerate() {
        if ks.is_empty() {
            continue;
        }
        writeln!(w, "2 {} 2 {}", t + 1, ks.len())?;
        for &k in ks {
            let n = mesh.boundary_faces[k].nodes;
            writeln!(w, "{} {} {} {}", k + 1, n[0] + 1, n[1] + 1, n[2] + 1)?;
        }
    }
    for (r, ks) in tets.iter().enumerate() {
        if ks.is_empty() {
            continue;
        }
        writeln!(w, "3 {} 4 {}", r + 1, ks.len())?;
        for &k in ks {
            let n = mesh.tets[k];
            writeln!(
                w,
                "{} {} {} {} {}",
                nf + k + 1,
                n[0] + 1,
                n[1] + 1,
                n[2] + 1,
                n[3] + 1
            )?;
        }
    }
    writeln!(w, "$EndElements")?;
    w.flush()?;
    Ok(())
}

fn check_for_writing(mesh: &Mesh3d) -> Result<(), MshError> {
    let (nr, nb, nn) = (
        mesh.region_names.len(),
        mesh.boundary_names.len(),
        mesh.nodes.len(),
    );
    if mesh.tet_region.len() != mesh.tets.len() {
        return Err(MshError::BadMesh(format!(
            "{} tetrahedra but {} tetrahedron regions",
            mesh.tets.len(),
            mesh.tet_region.len()
        )));
    }
    for (k, t) in mesh.tets.iter().enumerate() {
        if t.iter().any(|&i| i >= nn) {
            return Err(MshError::BadMesh(format!(
                "tetrahedron {k} refers to a missing node"
            )));
        }
        if mesh.tet_region[k] as usize >= nr {
            return Err(MshError::BadMesh(format!(
                "tetrahedron {k} has region {} but only {nr} region names",
                mesh.tet_region[k]
            )));
        }
    }
    for (k, f) in mesh.boundary_faces.iter().enumerate() {
        if f.nodes.iter().any(|&i| i >= nn) || f.tag as usize >= nb {
            return Err(MshError::BadMesh(format!(
                "boundary face {k} refers to a missing node or an unnamed tag {}",
                f.tag
            )));
        }
    }
    if nr == 0 && nn > 0 {
        return Err(MshError::BadMesh("a mesh with nodes but no regions".into()));
    }
    Ok(())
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
    let mut tet_el: Vec<(u64, [u64; 4], i64, usize)> = Vec::new();
    let mut tri_el: Vec<(u64, [u64; 3], i64, usize)> = Vec::new();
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
    let mut region_used = Vec::with_capacity(tet_el.len());
    for &(_, _, ent, _) in &tet_el {
        match raw.phys_of(3, ent) {
            Some(p) => region_used.push(p),
            None => return Err(MshError::NoPhysicalVolume { entity: ent }),
        }
    }
    let (region_of, region_names) = raw.numbered_groups(3, region_used, "region");
    let (bnd_of, boundary_names) = raw.numbered_groups(
        2,
        tri_el.iter().filter_map(|e| raw.phys_of(2, e.2)),
        "boundary",
    );
    tet_el.sort_by_key(|e| e.0);
    tri_el.sort_by_key(|e| e.0);
    let mut used = UsedNodes::new(&raw);
    let mut tet_raw = Vec::with_capacity(tet_el.len());
    for &(_, t, ent, line) in &tet_el {
        let mut ids = [0; 4];
        for k in 0..4 {
            ids[k] = used.lookup(&raw, t[k], line)?;
        }
        tet_raw.push((ids, ent));
    }
    let mut tri_raw = Vec::with_capacity(tri_el.len());
    for &(_, t, ent, line) in &tri_el {
        let mut ids = [0; 3];
        for k in 0..3 {
            ids[k] = used.lookup(&raw, t[k], line)?;
        }
        tri_raw.push((ids, ent));
    }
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
