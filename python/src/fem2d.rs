//! 2-D FEM models (`meshes/*.toml`): mesh, solve, sample, force and torque.
//!
//! Only [`field_at`] and [`region_force_torque`] take points here (`math::Vec2`).

use std::path::PathBuf;

use fluxmap::fem::{Solution, region_force_torque};
use fluxmap::io::files::fem2d_toml::{Fem2dModelSpec, load_fem2d_model};
use fluxmap::math::Vec2;
use fluxmap::study::fem2d::{Fem2dSetup, field_at};
use fluxmap::study::fem2d_run::mesh_and_solve;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{array, points};
use crate::{lib_err, value_err};

/// A solved 2-D model (`solve_fem2d`). Coordinates are the model's (m): (x, y) planar,
/// (r, z) axisymmetric; B likewise (B_x, B_y) or (B_r, B_z) in T.
#[pyclass(frozen, module = "fluxmap._fluxmap")]
pub struct Fem2dSolution {
    setup: Fem2dSetup,
    sol: Solution,
    origin: String,
    nodes: usize,
}

#[pymethods]
impl Fem2dSolution {
    /// B (T) at `points` `(n, 2)` (model coordinates, m) → `(n, 2)`; outside an open
    /// boundary through its Kelvin image. A point outside the mesh raises `FluxmapError`.
    fn field<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let p = self::points::<2>(points, "points")?;
        let r = py.detach(|| -> Result<Vec<f64>, String> {
            let probe = self.sol.probe().map_err(|e| e.to_string())?;
            let f = self.sol.formulation();
            let mut out = Vec::with_capacity(2 * p.points.len());
            for q in &p.points {
                let b =
                    field_at(&self.setup, &probe, f, Vec2::new(q[0], q[1])).ok_or_else(|| {
                        format!(
                            "{}: point ({:e}, {:e}) m is outside the mesh",
                            self.origin, q[0], q[1]
                        )
                    })?;
                out.extend([b.x, b.y]);
            }
            Ok(out)
        });
        let data = r.map_err(crate::FluxmapError::new_err)?;
        Ok(array(py, &p.lead, &[2], data).into_any().unbind())
    }

    /// Force (N; planar (F_x, F_y) × depth, axisymmetric (0, F_z)) and torque (N·m about
    /// `about`, planar z × depth) on the body made of `regions` (a list of region names or
    /// `"a+b"`), by the weighted Maxwell stress tensor, as `fluxmap fem2d --torque`.
    #[pyo3(signature = (regions, about = (0.0, 0.0)))]
    fn force_torque<'py>(
        &self,
        py: Python<'py>,
        regions: &Bound<'py, PyAny>,
        about: (f64, f64),
    ) -> PyResult<Bound<'py, PyDict>> {
        let names: Vec<String> = match regions.extract::<String>() {
            Ok(s) => s.split('+').map(|x| x.trim().to_string()).collect(),
            Err(_) => regions.extract()?,
        };
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let ft = py
            .detach(|| {
                region_force_torque(
                    &self.sol,
                    &self.setup.problem,
                    &refs,
                    Vec2::new(about.0, about.1),
                )
            })
            .map_err(|e| lib_err(&e))?;
        let d = PyDict::new(py);
        d.set_item("regions", names)?;
        d.set_item("force_n", (ft.force.x, ft.force.y))?;
        d.set_item("torque_nm", ft.torque)?;
        Ok(d)
    }

    /// Magnetic energy (J; per the model's depth for planar models).
    #[getter]
    fn energy_j(&self) -> f64 {
        self.sol.energy()
    }

    /// Degrees of freedom.
    #[getter]
    fn dofs(&self) -> usize {
        self.sol.potential().len()
    }

    /// Mesh nodes.
    #[getter]
    fn nodes(&self) -> usize {
        self.nodes
    }

    /// Newton iterations of the solve.
    #[getter]
    fn newton_iterations(&self) -> usize {
        self.sol.newton.iterations
    }
}

/// Mesh and solve a 2-D model file (`fluxmap fem2d` without outputs): `order` (1|2) replaces
/// the model's, `refine` divides every element size (above 1 finer). The GIL is released.
#[pyfunction]
#[pyo3(signature = (model, order = None, refine = 1.0))]
fn solve_fem2d(
    py: Python<'_>,
    model: PathBuf,
    order: Option<u8>,
    refine: f64,
) -> PyResult<Fem2dSolution> {
    if !(refine.is_finite() && refine > 0.0) {
        return Err(value_err(format!(
            "refine must be a positive number, got {refine}"
        )));
    }
    if order.is_some_and(|o| o != 1 && o != 2) {
        return Err(value_err(format!(
            "order must be 1 or 2, got {}",
            order.unwrap_or(0)
        )));
    }
    let origin = model.display().to_string();
    let r = py.detach(|| -> Result<_, Box<dyn std::error::Error + Send + Sync>> {
        let (mut spec, _text): (Fem2dModelSpec, String) = load_fem2d_model(&model)?;
        if let Some(o) = order {
            spec.order = o;
        }
        spec.refine_mesh_sizes(refine);
        let (setup, sol, _) = mesh_and_solve(&spec, &origin, None, &mut |_| Ok(()))?;
        Ok((setup, sol))
    });
    let (setup, sol) = r.map_err(|e| lib_err(&*e))?;
    let nodes = setup.mesh.nodes.len();
    Ok(Fem2dSolution {
        setup,
        sol,
        origin,
        nodes,
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Fem2dSolution>()?;
    m.add_function(wrap_pyfunction!(solve_fem2d, m)?)?;
    Ok(())
}
