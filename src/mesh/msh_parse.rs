//! The section parser shared by the 2-D and 3-D Gmsh `.msh` 4.1 ASCII readers: format,
//! physical names, entities with their physical tags, nodes and element blocks. Element
//! types are checked against the caller's list while reading (so the error names the
//! block); building the mesh is left to the caller.

use super::msh::MshError;
use crate::math::Vec3;
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// One element of an accepted type (points excluded).
pub(crate) struct RawElement {
    /// Element tag.
    pub tag: u64,
    /// Gmsh element type.
    pub ty: u32,
    /// Node tags (the first `count` are used).
    pub nodes: [u64; 4],
    /// Entity tag of its block.
    pub entity: i64,
    /// Line of the element.
    pub line: usize,
}

/// An element of `N` nodes taken from [`RawMsh::elements`] by a reader: (element tag,
/// node tags, entity, line).
pub(crate) type Element<const N: usize> = (u64, [u64; N], i64, usize);

/// The content of a `.msh` file.
pub(crate) struct RawMsh {
    /// (dim, physical tag) → name.
    pub names: BTreeMap<(u32, i64), String>,
    /// (dim, entity tag) → physical tags.
    pub entity_phys: HashMap<(u32, i64), Vec<i64>>,
    /// Node tag → index into `coords`.
    pub node_index: HashMap<u64, usize>,
    /// Node coordinates in file order (m).
    pub coords: Vec<Vec3>,
    /// Elements of the accepted types other than points, in file order.
    pub elements: Vec<RawElement>,
}

impl RawMsh {
    /// First physical tag of entity (dim, tag).
    pub fn phys_of(&self, dim: u32, entity: i64) -> Option<i64> {
        self.entity_phys
            .get(&(dim, entity))
            .and_then(|v| v.first().copied())
    }

    /// The cells' regions: the physical groups of dimension `dim` of the `cells`' entities
    /// (and the named ones), as for [`RawMsh::numbered_groups`] with prefix "region";
    /// `unassigned` is the error for a cell whose entity has no physical group.
    pub fn region_groups<const N: usize>(
        &self,
        dim: u32,
        cells: &[Element<N>],
        unassigned: fn(i64) -> MshError,
    ) -> Result<(HashMap<i64, u32>, Vec<String>), MshError> {
        let mut region_used = Vec::with_capacity(cells.len());
        for &(_, _, ent, _) in cells {
            match self.phys_of(dim, ent) {
                Some(p) => region_used.push(p),
                None => return Err(unassigned(ent)),
            }
        }
        Ok(self.numbered_groups(dim, region_used, "region"))
    }

    /// Physical groups of dimension `dim` (the named ones and `used`), numbered by
    /// increasing tag: tag → index, and the names (`{prefix}<tag>` when unnamed).
    pub fn numbered_groups(
        &self,
        dim: u32,
        used: impl IntoIterator<Item = i64>,
        prefix: &str,
    ) -> (HashMap<i64, u32>, Vec<String>) {
        let mut tags: BTreeSet<i64> = self
            .names
            .keys()
            .filter(|k| k.0 == dim)
            .map(|k| k.1)
            .collect();
        tags.extend(used);
        let index = tags
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, i as u32))
            .collect();
        let names = tags
            .iter()
            .map(|&t| {
                self.names
                    .get(&(dim, t))
                    .cloned()
                    .unwrap_or(format!("{prefix}{t}"))
            })
            .collect();
        (index, names)
    }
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

/// Parse a 4.1 ASCII file. `accepted` lists the element types read, with their node
/// counts; point elements (type 15) are always accepted and skipped; any other type is
/// [`MshError::UnsupportedElement`] (its message lists `accepted_desc`).
pub(crate) fn parse(
    text: &str,
    accepted: &[(u32, usize)],
    accepted_desc: &'static str,
) -> Result<RawMsh, MshError> {
    let mut ls = Lines {
        lines: text.lines().enumerate(),
        line: 0,
    };
    let mut version_ok = false;
    let mut raw = RawMsh {
        names: BTreeMap::new(),
        entity_phys: HashMap::new(),
        node_index: HashMap::new(),
        coords: Vec::new(),
        elements: Vec::new(),
    };
    let mut node_tags: Vec<u64> = Vec::new();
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
                            raw.names.insert((d, t), nm);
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
                        // A count beyond the line's length (1e300, say) is a short line,
                        // not an overflowing index.
                        let np = (v[np_at] as usize).min(v.len());
                        need(&v, np_at + 1 + np, &ls, "entity physical tags")?;
                        let phys: Vec<i64> = v[np_at + 1..np_at + 1 + np]
                            .iter()
                            .map(|&x| x as i64)
                            .collect();
                        raw.entity_phys.insert((dim as u32, v[0] as i64), phys);
                    }
                }
                ls.end_section("Entities")?;
            }
            "Nodes" => {
                let h: Vec<u64> = ls.numbers("node header")?;
                need(&h, 4, &ls, "node header")?;
                // Only a hint: the header's count is not trusted with an allocation
                // (a count of 1e18 aborted on the allocation before any node was read).
                raw.coords.reserve((h[1] as usize).min(1 << 20));
                for _ in 0..h[0] {
                    let b: Vec<i64> = ls.numbers("node block header")?;
                    need(&b, 4, &ls, "node block header")?;
                    let n = b[3] as usize;
                    let start = node_tags.len();
                    while node_tags.len() - start < n {
                        let t: Vec<u64> = ls.numbers("node tag")?;
                        need(&t, 1, &ls, "node tag")?;
                        node_tags.extend(t);
                    }
                    if node_tags.len() - start != n {
                        return Err(ls.err("wrong number of node tags in block"));
                    }
                    // Parametric blocks carry (u, v) after x y z; only x y z are read.
                    for k in 0..n {
                        let x: Vec<f64> = ls.numbers("node coordinates")?;
                        need(&x, 3, &ls, "node coordinates")?;
                        let tag = node_tags[start + k];
                        if raw.node_index.insert(tag, raw.coords.len()).is_some() {
                            return Err(ls.err(format!("duplicate node tag {tag}")));
                        }
                        raw.coords.push(Vec3::new(x[0], x[1], x[2]));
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
                    let count = match accepted.iter().find(|a| a.0 == ty) {
                        Some(&(_, c)) => c,
                        None if ty == 15 => 1,
                        None => {
                            return Err(MshError::UnsupportedElement {
                                line: header_line,
                                element_type: ty,
                                name: element_name(ty),
                                dim,
                                entity: ent,
                                accepted: accepted_desc,
                            });
                        }
                    };
                    for _ in 0..n {
                        let v: Vec<u64> = ls.numbers("element")?;
                        need(&v, 1 + count, &ls, "element")?;
                        if ty != 15 {
                            let mut nodes = [0; 4];
                            nodes[..count].copy_from_slice(&v[1..1 + count]);
                            raw.elements.push(RawElement {
                                tag: v[0],
                                ty,
                                nodes,
                                entity: ent,
                                line: ls.line,
                            });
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
    Ok(raw)
}

/// The nodes used by the elements read, renumbered by increasing node tag.
pub(crate) struct UsedNodes {
    used: Vec<(u64, usize)>,
    seen: Vec<bool>,
}

impl UsedNodes {
    /// Nothing used yet.
    pub fn new(raw: &RawMsh) -> UsedNodes {
        UsedNodes {
            used: Vec::new(),
            seen: vec![false; raw.coords.len()],
        }
    }

    /// File index of node `tag` (of an element at `line`), marking it used.
    pub fn lookup(&mut self, raw: &RawMsh, tag: u64, line: usize) -> Result<usize, MshError> {
        let &i = raw
            .node_index
            .get(&tag)
            .ok_or(MshError::MissingNode { line, node: tag })?;
        if !self.seen[i] {
            self.seen[i] = true;
            self.used.push((tag, i));
        }
        Ok(i)
    }

    /// File indices of the nodes `tags` (of an element at `line`), in order, marking them
    /// used.
    pub fn lookup_all<const N: usize>(
        &mut self,
        raw: &RawMsh,
        tags: [u64; N],
        line: usize,
    ) -> Result<[usize; N], MshError> {
        let mut ids = [0; N];
        for k in 0..N {
            ids[k] = self.lookup(raw, tags[k], line)?;
        }
        Ok(ids)
    }

    /// The file indices of the nodes of each element (marking them used) with its entity.
    pub fn lookup_elements<const N: usize>(
        &mut self,
        raw: &RawMsh,
        elements: &[Element<N>],
    ) -> Result<Vec<([usize; N], i64)>, MshError> {
        let mut out = Vec::with_capacity(elements.len());
        for &(_, tags, ent, line) in elements {
            out.push((self.lookup_all(raw, tags, line)?, ent));
        }
        Ok(out)
    }

    /// (file index → new index, with `usize::MAX` for unused nodes; new index → (tag,
    /// file index)).
    pub fn finish(mut self) -> (Vec<usize>, Vec<(u64, usize)>) {
        self.used.sort_unstable();
        let mut newid = vec![usize::MAX; self.seen.len()];
        for (k, &(_, i)) in self.used.iter().enumerate() {
            newid[i] = k;
        }
        (newid, self.used)
    }
}
