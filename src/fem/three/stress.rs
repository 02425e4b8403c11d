//! Force and torque on a group of regions by the weighted Maxwell stress tensor (eggshell
//! method), the 3-D counterpart of [`crate::fem::stress`].
//!
//! With the body `Ω_b` (union of the selected regions) and a continuous P1 weight `g` = 1 on
//! the body's nodes, 0 on the mesh boundary and on other non-air regions, and decaying through
//! air in between, the surface force on any closed surface in the air around the body is
//!
//! `F = −∫ T·∇g dV`,  `τ = −∫ (x − x0) × (T·∇g) dV`,  `T = (B ⊗ B − ½|B|² I)/μ0`,
//!
//! where only the shell elements (air, `g` not constant) contribute. `B` is the total field
//! (applied + reaction), so in a uniform applied field the body's torque includes the
//! applied field's torque on it. Weight: `g = 1 − d/k` at graph distance `d ≤ k` edge hops
//! through air elements (`k` layers, [`ShellWeightField::layers`]), or `g = 1 − d/t` at path
//! length `d ≤ t` (m) through air ([`ShellWeightField::thickness`]), the shell for bodies
//! whose mesh is refined locally (thin walls).

use super::quadrature::TetRule;
use super::solution::Solution;
use super::space::FeSpace;
use crate::fem::error::FemError;
use crate::math::{MU0, Vec3};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Force and torque on a body (N, N·m, about the stated point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceTorque {
    /// Force (N).
    pub force: Vec3,
    /// Torque (N·m) about `center`.
    pub torque: Vec3,
    /// Reference point of the torque (m).
    pub center: Vec3,
}

/// The eggshell weight of one body on one mesh (reusable for every solution on that mesh).
#[derive(Clone, Debug)]
pub struct ShellWeightField {
    /// Weight per vertex DOF.
    g: Vec<f64>,
    /// Elements where `g` is not constant (all air).
    shell: Vec<usize>,
    n_dofs: usize,
}

impl ShellWeightField {
    /// Weight of the union of `body` regions, `layers` (≥ 1) element layers of air thick.
    /// Errors if a body node lies on the mesh boundary or on a non-air region outside the body
    /// (include touching parts in the body), or if no air surrounds the body.
    pub fn layers(
        sol: &Solution,
        body: &[&str],
        layers: usize,
    ) -> Result<ShellWeightField, FemError> {
        if layers == 0 {
            return Err(FemError::InvalidOption("eggshell needs ≥ 1 layer".into()));
        }
        let graph = ShellGraph::new(sol, body)?;
        let nv = graph.is_body.len();
        let mut dist = vec![usize::MAX; nv];
        let mut front: Vec<usize> = (0..nv).filter(|&x| graph.is_body[x]).collect();
        for &x in &front {
            dist[x] = 0;
        }
        for d in 1..=layers {
            let mut next = Vec::new();
            for &x in &front {
                for e in graph.air_elements(x) {
                    for y in graph.verts(e) {
                        if dist[y] == usize::MAX && !graph.forbidden[y] {
                            dist[y] = d;
                            next.push(y);
                        }
                    }
                }
            }
            front = next;
        }
        let g = dist
            .iter()
            .map(|&d| {
                if d == usize::MAX {
                    0.0
                } else {
                    1.0 - d as f64 / layers as f64
                }
            })
            .collect();
        graph.weight(g, body)
    }

    /// Weight of the union of `body` regions over a shell of air of physical `thickness` (m,
    /// positive and finite): `g = 1 − d/thickness`, `d` the shortest path from the body
    /// along edges of air elements (Dijkstra, Euclidean edge lengths), 0 beyond the
    /// thickness and on the mesh boundary and other non-air regions. Unlike
    /// [`ShellWeightField::layers`], the shell does not shrink where the mesh is refined next
    /// to the body (a thin wall resolved by several element layers), so it averages the
    /// stress over the same volume of air at any resolution. Errors as
    /// [`ShellWeightField::layers`], and for a bad thickness.
    pub fn thickness(
        sol: &Solution,
        body: &[&str],
        thickness: f64,
    ) -> Result<ShellWeightField, FemError> {
        if !(thickness > 0.0 && thickness.is_finite()) {
            return Err(FemError::InvalidOption(format!(
                "eggshell thickness must be positive and finite (got {thickness} m)"
            )));
        }
        let graph = ShellGraph::new(sol, body)?;
        let x = sol.space().dof_coords();
        let nv = graph.is_body.len();
        let mut dist = vec![f64::INFINITY; nv];
        // Non-negative f64 order as their bit patterns; Reverse for a min-heap.
        let mut heap = BinaryHeap::new();
        for v in (0..nv).filter(|&v| graph.is_body[v]) {
            dist[v] = 0.0;
            heap.push(Reverse((0u64, v)));
        }
        // Each vertex is settled once; each pop either settles or is stale: at most one push
        // per relaxation, so the loop is bounded by the air elements' edge count.
        while let Some(Reverse((bits, v))) = heap.pop() {
            let dv = f64::from_bits(bits);
            if dv > dist[v] || dv >= thickness {
                continue;
            }
            for e in graph.air_elements(v) {
                for w in graph.verts(e) {
                    if graph.forbidden[w] || graph.is_body[w] {
                        continue;
                    }
                    let dw = dv + (x[v] - x[w]).norm();
                    if dw < dist[w] {
                        dist[w] = dw;
                        heap.push(Reverse((dw.to_bits(), w)));
                    }
                }
            }
        }
        let g = dist
            .iter()
            .map(|&d| (1.0 - d / thickness).max(0.0))
            .collect();
        graph.weight(g, body)
    }

    /// Number of shell elements.
    pub fn n_shell_elements(&self) -> usize {
        self.shell.len()
    }

    /// Force and torque about `center` on the body, from solution `sol` (same mesh and order
    /// as the weight was built on).
    pub fn force_torque(&self, sol: &Solution, center: Vec3) -> Result<ForceTorque, FemError> {
        let space = sol.space();
        if space.n_dofs() != self.n_dofs {
            return Err(FemError::InvalidOption(
                "eggshell weight built on a different mesh/space".into(),
            ));
        }
        let rule = TetRule::of_degree(if space.n_local() == 4 { 2 } else { 5 });
        let (mut f, mut t) = (Vec3::zeros(), Vec3::zeros());
        for &e in &self.shell {
            let geo = space.geometry(e);
            let d = space.element_dofs(e);
            let mut gg = Vec3::zeros();
            for (dk, gl) in d[..4].iter().zip(&geo.grad_lambda) {
                gg += gl * self.g[*dk];
            }
            for (l, &w) in rule.points.iter().zip(&rule.weights) {
                let (_, b) = sol.h_b_at(e, l);
                let bg = b.dot(&gg);
                let b2 = b.dot(&b);
                let wv = w * geo.volume / MU0;
                let tg = (b * bg - gg * (0.5 * b2)) * wv;
                let r = geo.point(l) - center;
                f -= tg;
                t -= r.cross(&tg);
            }
        }
        Ok(ForceTorque {
            force: f,
            torque: t,
            center,
        })
    }
}

/// The vertex graph of a body's eggshell: which vertices are the body's, which must have
/// weight 0, and the air elements around each vertex.
struct ShellGraph<'a> {
    space: &'a FeSpace,
    is_body: Vec<bool>,
    forbidden: Vec<bool>,
    /// CSR of vertex → air elements.
    start: Vec<usize>,
    elements: Vec<usize>,
}

impl<'a> ShellGraph<'a> {
    fn new(sol: &'a Solution, body: &[&str]) -> Result<ShellGraph<'a>, FemError> {
        let space = sol.space();
        let names = sol.region_names();
        let mut in_body = vec![false; names.len()];
        for b in body {
            let r = names
                .iter()
                .position(|n| n == b)
                .ok_or_else(|| FemError::UnknownRegion {
                    region: b.to_string(),
                    context: "eggshell body".into(),
                    known: names.join(", "),
                })?;
            in_body[r] = true;
        }
        let ne = space.n_elements();
        let verts = |e: usize| -> [usize; 4] {
            let d = space.element_dofs(e);
            [d[0], d[1], d[2], d[3]]
        };
        let nv = (0..ne)
            .flat_map(|e| verts(e).into_iter())
            .max()
            .map_or(0, |m| m + 1);
        // Boundary vertices: on faces that belong to one tetrahedron.
        let mut face_count: HashMap<[usize; 3], u8> = HashMap::with_capacity(2 * ne);
        for e in 0..ne {
            let v = verts(e);
            for skip in 0..4 {
                let mut f = [0; 3];
                let mut k = 0;
                for (j, &x) in v.iter().enumerate() {
                    if j != skip {
                        f[k] = x;
                        k += 1;
                    }
                }
                f.sort_unstable();
                *face_count.entry(f).or_insert(0) += 1;
            }
        }
        let mut forbidden = vec![false; nv];
        for (f, c) in &face_count {
            if *c == 1 {
                for &x in f {
                    forbidden[x] = true;
                }
            }
        }
        let mut is_body = vec![false; nv];
        for e in 0..ne {
            let r = sol.element_region(e);
            for x in verts(e) {
                if in_body[r] {
                    is_body[x] = true;
                } else if !sol.region_is_air(r) {
                    forbidden[x] = true;
                }
            }
        }
        if let Some(x) = (0..nv).find(|&x| is_body[x] && forbidden[x]) {
            return Err(FemError::InvalidRegion {
                region: body.join("+"),
                reason: format!(
                    "body node {x} lies on the mesh boundary or on a non-air region outside the \
                     body; the stress shell must lie in air (include touching parts in the body)"
                ),
            });
        }
        let air: Vec<usize> = (0..ne)
            .filter(|&e| sol.region_is_air(sol.element_region(e)))
            .collect();
        let mut start = vec![0usize; nv + 1];
        for &e in &air {
            for x in verts(e) {
                start[x + 1] += 1;
            }
        }
        for i in 0..nv {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut elements = vec![0usize; start[nv]];
        for &e in &air {
            for x in verts(e) {
                elements[fill[x]] = e;
                fill[x] += 1;
            }
        }
        Ok(ShellGraph {
            space,
            is_body,
            forbidden,
            start,
            elements,
        })
    }

    fn verts(&self, e: usize) -> [usize; 4] {
        let d = self.space.element_dofs(e);
        [d[0], d[1], d[2], d[3]]
    }

    fn air_elements(&self, v: usize) -> impl Iterator<Item = usize> + '_ {
        self.elements[self.start[v]..self.start[v + 1]]
            .iter()
            .copied()
    }

    /// The weight `g` (per vertex) with its shell: the elements where it is not constant.
    fn weight(&self, g: Vec<f64>, body: &[&str]) -> Result<ShellWeightField, FemError> {
        let shell: Vec<usize> = (0..self.space.n_elements())
            .filter(|&e| {
                let v = self.verts(e).map(|x| g[x]);
                v.iter().any(|&w| w != v[0])
            })
            .collect();
        if shell.is_empty() {
            return Err(FemError::InvalidRegion {
                region: body.join("+"),
                reason: "no air around the body: the stress shell is empty".into(),
            });
        }
        Ok(ShellWeightField {
            g,
            shell,
            n_dofs: self.space.n_dofs(),
        })
    }
}
