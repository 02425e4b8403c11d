//! The writer shared by the 2-D and 3-D Gmsh `.msh` 4.1 ASCII writers: the mesh is seen
//! as cells (triangles or tetrahedra) in regions and boundary elements (edges or faces)
//! with tags; the callers ([`super::msh::write_msh`], [`super::msh3d::write_msh3d`]) say
//! which, and this module checks the mesh and writes every section.

use super::msh::MshError;
use crate::math::Vec3;
use std::io::Write;

/// A mesh to write: `C`-node cells of dimension `dim` and `F`-node boundary elements of
/// dimension `dim - 1`.
pub(crate) struct MshMesh<'a, const F: usize, const C: usize> {
    /// Dimension of the cells (2 or 3).
    pub dim: usize,
    /// Gmsh element type of the boundary elements.
    pub face_type: u32,
    /// Gmsh element type of the cells.
    pub cell_type: u32,
    /// A cell and cells, in error messages ("triangle", "triangles").
    pub cell_words: (&'static str, &'static str),
    /// A boundary element, in error messages ("boundary edge").
    pub face_word: &'static str,
    /// Number of nodes.
    pub node_count: usize,
    /// Coordinates of node i (z = 0 for planar meshes).
    pub node: &'a dyn Fn(usize) -> Vec3,
    /// Node indices of the cells.
    pub cells: &'a [[usize; C]],
    /// Region of each cell.
    pub cell_region: &'a [u32],
    /// Number of boundary elements.
    pub face_count: usize,
    /// Node indices and tag of boundary element k.
    pub face: &'a dyn Fn(usize) -> ([usize; F], u32),
    /// Region names (index = region).
    pub region_names: &'a [String],
    /// Boundary tag names (index = tag).
    pub boundary_names: &'a [String],
}

impl<const F: usize, const C: usize> MshMesh<'_, F, C> {
    /// Refuse a mesh whose indices do not fit its lists.
    fn check(&self) -> Result<(), MshError> {
        let (nr, nb, nn) = (
            self.region_names.len(),
            self.boundary_names.len(),
            self.node_count,
        );
        let (cell, cells) = self.cell_words;
        if self.cell_region.len() != self.cells.len() {
            return Err(MshError::BadMesh(format!(
                "{} {cells} but {} {cell} regions",
                self.cells.len(),
                self.cell_region.len()
            )));
        }
        for (k, t) in self.cells.iter().enumerate() {
            if t.iter().any(|&i| i >= nn) {
                return Err(MshError::BadMesh(format!(
                    "{cell} {k} refers to a missing node"
                )));
            }
            if self.cell_region[k] as usize >= nr {
                return Err(MshError::BadMesh(format!(
                    "{cell} {k} has region {} but only {nr} region names",
                    self.cell_region[k]
                )));
            }
        }
        for k in 0..self.face_count {
            let (nodes, tag) = (self.face)(k);
            if nodes.iter().any(|&i| i >= nn) || tag as usize >= nb {
                return Err(MshError::BadMesh(format!(
                    "{} {k} refers to a missing node or an unnamed tag {tag}",
                    self.face_word
                )));
            }
        }
        if nr == 0 && nn > 0 {
            return Err(MshError::BadMesh("a mesh with nodes but no regions".into()));
        }
        Ok(())
    }

    /// Check the mesh, then write it (see the modules of the callers for the layout).
    pub fn write<W: Write>(&self, mut w: W) -> Result<(), MshError> {
        self.check()?;
        let dim = self.dim;
        let fdim = dim - 1;
        let nr = self.region_names.len();
        let nb = self.boundary_names.len();
        let nn = self.node_count;
        // Physical names are quoted, one per line: " becomes ', line breaks become spaces.
        let quote = |s: &str| s.replace('"', "'").replace(['\n', '\r'], " ");
        writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
        writeln!(w, "$PhysicalNames\n{}", nr + nb)?;
        for (t, n) in self.boundary_names.iter().enumerate() {
            writeln!(w, "{fdim} {} \"{}\"", t + 1, quote(n))?;
        }
        for (r, n) in self.region_names.iter().enumerate() {
            writeln!(w, "{dim} {} \"{}\"", r + 1, quote(n))?;
        }
        writeln!(w, "$EndPhysicalNames")?;

        // Bounding boxes of entities ([min, max] per coordinate).
        let empty = [f64::INFINITY, f64::INFINITY, f64::INFINITY].map(|x| [x, -x]);
        let grow = |b: &mut [[f64; 2]; 3], p: Vec3| {
            for k in 0..3 {
                b[k][0] = b[k][0].min(p[k]);
                b[k][1] = b[k][1].max(p[k]);
            }
        };
        let mut cell_box = vec![empty; nr];
        let mut node_entity = vec![usize::MAX; nn];
        for (k, t) in self.cells.iter().enumerate() {
            let r = self.cell_region[k] as usize;
            for &i in t {
                grow(&mut cell_box[r], (self.node)(i));
                node_entity[i] = node_entity[i].min(r);
            }
        }
        let mut face_box = vec![empty; nb];
        for k in 0..self.face_count {
            let (nodes, tag) = (self.face)(k);
            for i in nodes {
                grow(&mut face_box[tag as usize], (self.node)(i));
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
        // Entity counts: points, curves, surfaces, volumes.
        let mut counts = [0; 4];
        counts[fdim] = nb;
        counts[dim] = nr;
        let [n0, n1, n2, n3] = counts;
        writeln!(w, "$Entities\n{n0} {n1} {n2} {n3}")?;
        for (t, b) in face_box.iter().enumerate() {
            writeln!(w, "{} {} 1 {} 0", t + 1, bbox(b), t + 1)?;
        }
        for (r, b) in cell_box.iter().enumerate() {
            writeln!(w, "{} {} 1 {} 0", r + 1, bbox(b), r + 1)?;
        }
        writeln!(w, "$EndEntities")?;

        // Nodes: one block per region entity (unused nodes go to the first one).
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
            writeln!(w, "{dim} {} 0 {}", r + 1, ids.len())?;
            for &i in ids {
                writeln!(w, "{}", i + 1)?;
            }
            for &i in ids {
                let p = (self.node)(i);
                writeln!(w, "{} {} {}", p[0], p[1], p[2])?;
            }
        }
        writeln!(w, "$EndNodes")?;

        // Elements: boundary elements per tag, then cells per region.
        let mut faces: Vec<Vec<usize>> = vec![Vec::new(); nb];
        for k in 0..self.face_count {
            faces[(self.face)(k).1 as usize].push(k);
        }
        let mut cells: Vec<Vec<usize>> = vec![Vec::new(); nr];
        for (k, &r) in self.cell_region.iter().enumerate() {
            cells[r as usize].push(k);
        }
        let nf = self.face_count;
        let ne = nf + self.cells.len();
        let blocks = faces.iter().chain(&cells).filter(|v| !v.is_empty()).count();
        writeln!(w, "$Elements\n{blocks} {ne} {} {ne}", usize::from(ne > 0))?;
        // Element tags keep the mesh order: boundary element k → k + 1, cell k →
        // #boundary elements + k + 1.
        write_blocks(&mut w, (fdim, self.face_type), &faces, 0, |k| {
            (self.face)(k).0
        })?;
        write_blocks(&mut w, (dim, self.cell_type), &cells, nf, |k| self.cells[k])?;
        writeln!(w, "$EndElements")?;
        w.flush()?;
        Ok(())
    }
}

/// Element blocks of dimension `edim` and type `ty`, one per non-empty group (entity
/// tag = group index + 1), element k tagged `first + k + 1`.
fn write_blocks<W: Write, const N: usize>(
    w: &mut W,
    (edim, ty): (usize, u32),
    groups: &[Vec<usize>],
    first: usize,
    nodes: impl Fn(usize) -> [usize; N],
) -> Result<(), MshError> {
    for (g, ks) in groups.iter().enumerate() {
        if ks.is_empty() {
            continue;
        }
        writeln!(w, "{edim} {} {ty} {}", g + 1, ks.len())?;
        for &k in ks {
            write!(w, "{}", first + k + 1)?;
            for n in nodes(k) {
                write!(w, " {}", n + 1)?;
            }
            writeln!(w)?;
        }
    }
    Ok(())
}
