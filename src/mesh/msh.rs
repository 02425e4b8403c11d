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

use super::{BoundaryEdge, Mesh2d};
use std::collections::{BTreeMap, BTreeSet, HashMap};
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
    /// An element type other than triangles, lines and points.
    #[error(
        "msh line {line}: element type {element_type} ({name}) in entity (dim {dim}, tag \
         {entity}) is not supported; only 3-node triangles (type 2), 2-node lines (type 1) \
         and points (type 15)"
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
pub fn write_msh<W: Write>(mesh: &Mesh2d, mut w: W) -> Result<(), MshError> {
    let nr = mesh.region_names.len();
    let nb = mesh.boundary_names.len();
    let nn = mesh.nodes.len();
    if mesh.triangle_region.len() != mesh.triangles.len() {
        return Err(MshError::BadMesh(format!(
            "{} triangles but {} triangle regions",
            mesh.triangles.len(),
            mesh.triangle_region.len()
        )));
    }
    for (k, t) in mesh.triangles.iter().enumerate() {
        if t.iter().any(|&i| i >= nn) {
            return Err(MshError::BadMesh(format!(
                "triangle {k} refers to a missing node"
            )));
        }
        if mesh.triangle_region[k] as usize >= nr {
            return Err(MshError::BadMesh(format!(
                "triangle {k} has region {} but only {nr} region names",
                mesh.triangle_region[k]
            )));
        }
    }
    for (k, e) in mesh.boundary_edges.iter().enumerate() {
        if e.nodes.iter().any(|&i| i >= nn) || e.tag as usize >= nb {
            return Err(MshError::BadMesh(format!(
                "boundary edge {k} refers to a missing node or an unnamed tag {}",
                e.tag
            )));
        }
    }
    if nr == 0 && nn > 0 {
        return Err(MshError::BadMesh("a mesh with nodes but no regions".into()));
    }
    // Physical names are quoted, one per line: " becomes ', line breaks become spaces.
    let quote = |s: &str| s.replace('"', "'").replace(['\n', '\r'], " ");
    writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
    writeln!(w, "$PhysicalNames\n{}", nr + nb)?;
    for (t, n) in mesh.boundary_names.iter().enumerate() {
        writeln!(w, "1 {} \"{}\"", t + 1, quote(n))?;
    }
    for (r, n) in mesh.region_names.iter().enumerate() {
        writeln!(w, "2 {} \"{}\"", r + 1, quote(n))?;
    }
    writeln!(w, "$EndPhysicalNames")?;

    // Bounding boxes of entities.
    let empty = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let grow = |b: &mut [f64; 4], p: [f64; 2]| {
        b[0] = b[0].min(p[0]);
        b[1] = b[1].min(p[1]);
        b[2] = b[2].max(p[0]);
        b[3] = b[3].max(p[1]);
    };
    let mut sbox = vec![empty; nr];
    let mut node_entity = vec![usize::MAX; nn];
    for (k, t) in mesh.triangles.iter().enumerate() {
        let r = mesh.triangle_region[k] as usize;
        for &i in t {
            grow(&mut sbox[r], mesh.nodes[i]);
            node_entity[i] = node_entity[i].min(r);
        }
    }
    let mut cbox = vec![empty; nb];
    for e in &mesh.boundary_edges {
        for &i in &e.nodes {
            grow(&mut cbox[e.tag as usize], mesh.nodes[i]);
        }
    }
    let fix = |b: [f64; 4]| if b[0].is_finite() { b } else { [0.0; 4] };
    writeln!(w, "$Entities\n0 {nb} {nr} 0")?;
    for (t, b) in cbox.iter().enumerate() {
        let b = fix(*b);
        writeln!(
            w,
            "{} {} {} 0 {} {} 0 1 {} 0",
            t + 1,
            b[0],
            b[1],
            b[2],
            b[3],
            t + 1
        )?;
    }
    for (r, b) in sbox.iter().enumerate() {
        let b = fix(*b);
        writeln!(
            w,
            "{} {} {} 0 {} {} 0 1 {} 0",
            r + 1,
            b[0],
            b[1],
            b[2],
            b[3],
            r + 1
        )?;
    }
    writeln!(w, "$EndEntities")?;

    // Nodes: one block per surface (unused nodes go to the first surface).
    for e in node_entity.iter_mut() {
        if *e == usize::MAX {
            *e = 0;
        }
    }
    let mut by_entity: Vec<Vec<usize>> = vec![Vec::new(); nr.max(1)];
    for (i, &e) in node_entity.iter().enumerate() {
        by_entity[e].push(i);
    }
    let blocks = by_entity.iter().filter(|v| !v.is_empty()).count();
    writeln!(
        w,
        "$Nodes\n{} {} {} {}",
        blocks,
        nn,
        if nn > 0 { 1 } else { 0 },
        nn
    )?;
    for (r, ids) in by_entity.iter().enumerate() {
        if ids.is_empty() {
            continue;
        }
        writeln!(w, "2 {} 0 {}", r + 1, ids.len())?;
        for &i in ids {
            writeln!(w, "{}", i + 1)?;
        }
        for &i in ids {
            let p = mesh.nodes[i];
            writeln!(w, "{} {} 0", p[0], p[1])?;
        }
    }
    writeln!(w, "$EndNodes")?;

    // Elements: lines per boundary tag, then triangles per region.
    let mut lines: Vec<Vec<usize>> = vec![Vec::new(); nb];
    for (k, e) in mesh.boundary_edges.iter().enumerate() {
        lines[e.tag as usize].push(k);
    }
    let mut tris: Vec<Vec<usize>> = vec![Vec::new(); nr];
    for (k, &r) in mesh.triangle_region.iter().enumerate() {
        tris[r as usize].push(k);
    }
    let ne = mesh.boundary_edges.len() + mesh.triangles.len();
    let blocks = lines.iter().filter(|v| !v.is_empty()).count()
        + tris.iter().filter(|v| !v.is_empty()).count();
    writeln!(
        w,
        "$Elements\n{} {} {} {}",
        blocks,
        ne,
        if ne > 0 { 1 } else { 0 },
        ne
    )?;
    // Element tags keep the mesh order: edge k → k + 1, triangle k → #edges + k + 1.
    let nl = mesh.boundary_edges.len();
    for (t, ks) in lines.iter().enumerate() {
        if ks.is_empty() {
            continue;
        }
        writeln!(w, "1 {} 1 {}", t + 1, ks.len())?;
        for &k in ks {
            let n = mesh.boundary_edges[k].nodes;
            writeln!(w, "{} {} {}", k + 1, n[0] + 1, n[1] + 1)?;
        }
    }
    for (r, ks) in tris.iter().enumerate() {
        if ks.is_empty() {
            continue;
        }
        writeln!(w, "2 {} 2 {}", r + 1, ks.len())?;
        for &k in ks {
            let n = mesh.triangles[k];
            writeln!(w, "{} {} {} {}", nl + k + 1, n[0] + 1, n[1] + 1, n[2] + 1)?;
        }
    }
    writeln!(w, "$EndElements")?;
    w.flush()?;
    Ok(())
}

/// Name of a Gmsh element type (for error messages).
fn element_name(t: u32) -> &'static str {
    match t {
        1 => "2-node line",
        2 => "3-node triangle",
        3 => "4-node quadrangle",
        4 => "4-node tetrahedron",
        5 => "8-node hexahedron",
        6 => "6-node prism",
        7 => "5-node pyramid",
        8 => "3-node second-order line",
        9 => "6-node second-order triangle",
        10 => "9-node second-order quadrangle",
        11 => "10-node second-order tetrahedron",
        15 => "1-node point",
        16 => "8-node second-order quadrangle",
        21 => "10-node third-order triangle",
        _ => "unknown",
    }
}

/// Line-oriented token reader with line numbers.
struct Lines<'a> {
    lines: std::iter::Enumerate<std::str::Lines<'a>>,
    line: usize,
}

impl<'a> Lines<'a> {
    fn next_line(&mut self) -> Option<&'a str> {
        for (i, l) in self.lines.by_ref() {
            self.line = i + 1;
            let t = l.trim();
            if !t.is_empty() {
                return Some(t);
            }
        }
        None
    }
    fn err(&self, message: impl Into<String>) -> MshError {
        MshError::Format {
            line: self.line,
            message: message.into(),
        }
    }
    fn expect_line(&mut self, what: &str) -> Result<&'a str, MshError> {
        self.next_line()
            .ok_or_else(|| self.err(format!("unexpected end of file, expected {what}")))
    }
    fn numbers<T: std::str::FromStr>(&mut self, what: &str) -> Result<Vec<T>, MshError> {
        let l = self.expect_line(what)?;
        l.split_whitespace()
            .map(|s| s.parse::<T>())
            .collect::<Result<Vec<T>, _>>()
            .map_err(|_| self.err(format!("expected {what}, found '{l}'")))
    }
    fn skip_section(&mut self, name: &str) -> Result<(), MshError> {
        let end = format!("$End{}", name);
        while let Some(l) = self.next_line() {
            if l == end {
                return Ok(());
            }
        }
        Err(self.err(format!("missing {end}")))
    }
    fn end_section(&mut self, name: &str) -> Result<(), MshError> {
        let l = self.expect_line(&format!("$End{name}"))?;
        if l != format!("$End{name}") {
            return Err(self.err(format!("expected $End{name}, found '{l}'")));
        }
        Ok(())
    }
}

fn need<T: Copy>(v: &[T], n: usize, lines: &Lines, what: &str) -> Result<(), MshError> {
    if v.len() < n {
        Err(lines.err(format!("expected {what} ({n} numbers), found {}", v.len())))
    } else {
        Ok(())
    }
}

/// Read a Gmsh 4.1 ASCII mesh (see the module documentation for what is accepted).
pub fn read_msh<R: BufRead>(mut r: R) -> Result<Mesh2d, MshError> {
    let mut text = String::new();
    r.read_to_string(&mut text)?;
    read_msh_str(&text)
}

/// [`read_msh`] from a string.
pub fn read_msh_str(text: &str) -> Result<Mesh2d, MshError> {
    let mut ls = Lines {
        lines: text.lines().enumerate(),
        line: 0,
    };
    let mut version_ok = false;
    let mut names: BTreeMap<(u32, i64), String> = BTreeMap::new();
    // (dim, entity tag) → physical tags
    let mut entity_phys: HashMap<(u32, i64), Vec<i64>> = HashMap::new();
    let mut node_index: HashMap<u64, usize> = HashMap::new();
    let mut coords: Vec<[f64; 3]> = Vec::new();
    let mut node_tags: Vec<u64> = Vec::new();
    // (triangle nodes as tags, surface entity), (line nodes, curve entity), line numbers
    let mut tri_el: Vec<(u64, [u64; 3], i64, usize)> = Vec::new();
    let mut line_el: Vec<(u64, [u64; 2], i64, usize)> = Vec::new();
    while let Some(l) = ls.next_line() {
        if !l.starts_with('$') {
            return Err(ls.err(format!("expected a section header, found '{l}'")));
        }
        let sec = &l[1..];
        match sec {
            "MeshFormat" => {
                let f = ls.expect_line("version line")?;
                let parts: Vec<&str> = f.split_whitespace().collect();
                if parts.len() < 3 {
                    return Err(ls.err("malformed $MeshFormat"));
                }
                if parts[0] != "4.1" {
                    return Err(MshError::UnsupportedVersion {
                        version: parts[0].to_string(),
                    });
                }
                if parts[1] != "0" {
                    return Err(MshError::Binary);
                }
                version_ok = true;
                ls.end_section("MeshFormat")?;
            }
            _ if !version_ok => {
                return Err(ls.err("the file must start with $MeshFormat"));
            }
            "PhysicalNames" => {
                let n: Vec<usize> = ls.numbers("number of physical names")?;
                need(&n, 1, &ls, "number of physical names")?;
                for _ in 0..n[0] {
                    let l = ls.expect_line("physical name")?;
                    let mut it = l.splitn(3, char::is_whitespace);
                    let dim = it.next().and_then(|s| s.parse::<u32>().ok());
                    let tag = it.next().and_then(|s| s.trim().parse::<i64>().ok());
                    let name = it.next().map(|s| s.trim().trim_matches('"').to_string());
                    match (dim, tag, name) {
                        (Some(d), Some(t), Some(nm)) => {
                            names.insert((d, t), nm);
                        }
                        _ => return Err(ls.err(format!("malformed physical name '{l}'"))),
                    }
                }
                ls.end_section("PhysicalNames")?;
            }
            "Entities" => {
                let c: Vec<usize> = ls.numbers("entity counts")?;
                need(&c, 4, &ls, "entity counts")?;
                for (dim, &count) in c.iter().take(4).enumerate() {
                    for _ in 0..count {
                        let v: Vec<f64> = ls.numbers("entity")?;
                        // point: tag x y z nphys phys...; others: tag 6 bbox nphys phys...
                        let np_at = if dim == 0 { 4 } else { 7 };
                        need(&v, np_at + 1, &ls, "entity")?;
                        let np = v[np_at] as usize;
                        need(&v, np_at + 1 + np, &ls, "entity physical tags")?;
                        let phys: Vec<i64> = v[np_at + 1..np_at + 1 + np]
                            .iter()
                            .map(|&x| x as i64)
                            .collect();
                        entity_phys.insert((dim as u32, v[0] as i64), phys);
                    }
                }
                ls.end_section("Entities")?;
            }
            "Nodes" => {
                let h: Vec<u64> = ls.numbers("node header")?;
                need(&h, 4, &ls, "node header")?;
                coords.reserve(h[1] as usize);
                for _ in 0..h[0] {
                    let b: Vec<i64> = ls.numbers("node block header")?;
                    need(&b, 4, &ls, "node block header")?;
                    let parametric = b[2] != 0;
                    let n = b[3] as usize;
                    let start = node_tags.len();
                    for _ in 0..n {
                        let t: Vec<u64> = ls.numbers("node tag")?;
                        need(&t, 1, &ls, "node tag")?;
                        node_tags.extend(t);
                        if node_tags.len() - start >= n {
                            break;
                        }
                    }
                    if node_tags.len() - start != n {
                        return Err(ls.err("wrong number of node tags in block"));
                    }
                    for k in 0..n {
                        let x: Vec<f64> = ls.numbers("node coordinates")?;
                        need(&x, 3, &ls, "node coordinates")?;
                        let _ = parametric;
                        let tag = node_tags[start + k];
                        if node_index.insert(tag, coords.len()).is_some() {
                            return Err(ls.err(format!("duplicate node tag {tag}")));
                        }
                        coords.push([x[0], x[1], x[2]]);
                    }
                }
                ls.end_section("Nodes")?;
            }
            "Elements" => {
                let h: Vec<u64> = ls.numbers("element header")?;
                need(&h, 4, &ls, "element header")?;
                for _ in 0..h[0] {
                    let b: Vec<i64> = ls.numbers("element block header")?;
                    need(&b, 4, &ls, "element block header")?;
                    let (dim, ent, ty, n) = (b[0] as u32, b[1], b[2] as u32, b[3] as usize);
                    let header_line = ls.line;
                    let nodes = match ty {
                        1 => 2,
                        2 => 3,
                        15 => 1,
                        _ => {
                            return Err(MshError::UnsupportedElement {
                                line: header_line,
                                element_type: ty,
                                name: element_name(ty),
                                dim,
                                entity: ent,
                            });
                        }
                    };
                    for _ in 0..n {
                        let v: Vec<u64> = ls.numbers("element")?;
                        need(&v, 1 + nodes, &ls, "element")?;
                        match ty {
                            1 => line_el.push((v[0], [v[1], v[2]], ent, ls.line)),
                            2 => tri_el.push((v[0], [v[1], v[2], v[3]], ent, ls.line)),
                            _ => {}
                        }
                    }
                }
                ls.end_section("Elements")?;
            }
            _ => {
                if sec.starts_with("End") {
                    return Err(ls.err(format!("unexpected '{l}'")));
                }
                let name = sec.to_string();
                ls.skip_section(&name)?;
            }
        }
    }
    if !version_ok {
        return Err(MshError::Format {
            line: 1,
            message: "not a Gmsh file (no $MeshFormat)".into(),
        });
    }
    if tri_el.is_empty() {
        return Err(MshError::NoTriangles);
    }
    // Physical groups → regions and boundary tags, by increasing physical tag.
    let phys_of = |dim: u32, ent: i64| {
        entity_phys
            .get(&(dim, ent))
            .and_then(|v| v.first().copied())
    };
    let mut region_tags: BTreeSet<i64> = names.keys().filter(|k| k.0 == 2).map(|k| k.1).collect();
    for &(_, _, ent, _) in &tri_el {
        match phys_of(2, ent) {
            Some(p) => {
                region_tags.insert(p);
            }
            None => return Err(MshError::NoPhysicalSurface { entity: ent }),
        }
    }
    let mut bnd_tags: BTreeSet<i64> = names.keys().filter(|k| k.0 == 1).map(|k| k.1).collect();
    for &(_, _, ent, _) in &line_el {
        if let Some(p) = phys_of(1, ent) {
            bnd_tags.insert(p);
        }
    }
    let region_of: HashMap<i64, u32> = region_tags
        .iter()
        .enumerate()
        .map(|(i, &t)| (t, i as u32))
        .collect();
    let bnd_of: HashMap<i64, u32> = bnd_tags
        .iter()
        .enumerate()
        .map(|(i, &t)| (t, i as u32))
        .collect();
    let region_names = region_tags
        .iter()
        .map(|&t| names.get(&(2, t)).cloned().unwrap_or(format!("region{t}")))
        .collect();
    let boundary_names = bnd_tags
        .iter()
        .map(|&t| {
            names
                .get(&(1, t))
                .cloned()
                .unwrap_or(format!("boundary{t}"))
        })
        .collect();
    tri_el.sort_by_key(|e| e.0);
    line_el.sort_by_key(|e| e.0);
    line_el.retain(|e| phys_of(1, e.2).is_some());
    // Used nodes, numbered by increasing tag.
    let mut used: Vec<(u64, usize)> = Vec::new();
    let mut seen = vec![false; coords.len()];
    let mut lookup = |tag: u64, line: usize| -> Result<usize, MshError> {
        let &i = node_index
            .get(&tag)
            .ok_or(MshError::MissingNode { line, node: tag })?;
        if !seen[i] {
            seen[i] = true;
            used.push((tag, i));
        }
        Ok(i)
    };
    let mut tri_raw = Vec::with_capacity(tri_el.len());
    for &(_, t, ent, line) in &tri_el {
        tri_raw.push((
            [
                lookup(t[0], line)?,
                lookup(t[1], line)?,
                lookup(t[2], line)?,
            ],
            ent,
        ));
    }
    let mut line_raw = Vec::with_capacity(line_el.len());
    for &(_, l, ent, line) in &line_el {
        line_raw.push(([lookup(l[0], line)?, lookup(l[1], line)?], ent));
    }
    used.sort_unstable();
    let mut newid = vec![usize::MAX; coords.len()];
    let mut nodes: Vec<[f64; 2]> = Vec::with_capacity(used.len());
    for &(_, i) in &used {
        newid[i] = nodes.len();
        nodes.push([coords[i][0], coords[i][1]]);
    }
    let mut triangles = Vec::with_capacity(tri_raw.len());
    let mut triangle_region = Vec::with_capacity(tri_raw.len());
    for &(t, ent) in &tri_raw {
        let [a, b, c] = t.map(|i| newid[i]);
        let (pa, pb, pc) = (nodes[a], nodes[b], nodes[c]);
        let o = (pb[0] - pa[0]) * (pc[1] - pa[1]) - (pb[1] - pa[1]) * (pc[0] - pa[0]);
        triangles.push(if o < 0.0 { [a, c, b] } else { [a, b, c] });
        let p = phys_of(2, ent).expect("checked above");
        triangle_region.push(region_of[&p]);
    }
    let boundary_edges: Vec<BoundaryEdge> = line_raw
        .iter()
        .map(|&(l, ent)| BoundaryEdge {
            nodes: l.map(|i| newid[i]),
            tag: bnd_of[&phys_of(1, ent).expect("retained")],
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
