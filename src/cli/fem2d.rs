//! `fluxmap fem2d`: mesh, solve and post-process a 2-D model (the work is
//! [`crate::study::fem2d_run::run_fem2d`]).

use anyhow::Result;

use super::Fem2dArgs;
use crate::math::Vec2;
use crate::study::fem2d_run::{Fem2dRequest, run_fem2d};

pub(super) fn fem2d(a: Fem2dArgs) -> Result<()> {
    let lines: Vec<Vec<Vec2>> = a.sample_line.iter().map(|l| l.0.clone()).collect();
    let request = Fem2dRequest {
        model: &a.model,
        mesh: a.mesh.as_deref(),
        out: &a.out,
        vtk: a.vtk.as_deref(),
        mesh_out: a.mesh_out.as_deref(),
        samples: a.samples.as_deref(),
        sample_circles: &a.sample_circle,
        sample_lines: &lines,
        torque_groups: &a.torque,
        order: a.order,
        linear_solver: a.linear_solver.map(|l| l.solver()),
        refine: a.refine,
    };
    let json = a.json;
    let run = run_fem2d(&request, &mut |quality| {
        if !json {
            eprintln!("{quality}");
        }
    })?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&run.summary)?);
    } else {
        eprintln!(
            "solved {}: {} DOFs, {} Newton iterations, W = {:.6e} J, {:.2} s mesh + {:.2} s solve; wrote {}",
            a.model.display(),
            run.dofs,
            run.newton_iterations,
            run.energy_j,
            run.mesh_s,
            run.solve_s,
            a.out.display()
        );
    }
    Ok(())
}
