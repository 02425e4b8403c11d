//! `fluxmap fem2d`: mesh, solve and post-process a 2-D model.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use serde_json::json;

use super::Fem2dArgs;
use crate::fem::Order;
use crate::fem::estimate::{fem2d_bytes, max_fem2d_nodes};
use crate::fem::sample::sample_bytes;
use crate::field::multipole2d::{fit_planar_multipole, thesis_3d_dipole_number};
use crate::io::files::fem2d_result::{
    fem2d_output_bytes, fem2d_samples_csv_bytes, write_fem2d_h5, write_fem2d_vtu,
};
use crate::io::files::fem2d_toml::{ProblemKind, load_fem2d_model};
use crate::io::formats::atomic::{AtomicFile, RunFiles, commit_all};
use crate::math::budget::MemoryBudget;
use crate::mesh::{MeshOptions, MeshQuality, read_msh, write_msh};
use crate::study::fem2d::{
    NestedStartOptions, build_fem2d, field_at, sample_circle, setup_from_mesh, solve_fem2d,
    solve_fem2d_nested,
};

fn default_samples_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fem2d".into());
    out.with_file_name(format!("{stem}-samples.csv"))
}

pub(super) fn fem2d(a: Fem2dArgs) -> Result<()> {
    let t0 = Instant::now();
    let mut files = RunFiles::new();
    files.input("model", &a.model)?;
    if let Some(m) = &a.mesh {
        files.input("--mesh", m)?;
    }
    let (mut spec, text) = load_fem2d_model(&a.model)?;
    for (key, path) in &spec.referenced_files {
        files.input(&format!("`{key}` in {}", a.model.display()), path)?;
    }
    let samples_path = (!a.sample_circle.is_empty() || !a.sample_line.is_empty()).then(|| {
        a.samples
            .clone()
            .unwrap_or_else(|| default_samples_path(&a.out))
    });
    let samples = a.sample_circle.iter().map(|&(_, n)| n as u64).sum::<u64>()
        + a.sample_line.iter().map(|l| l.0.len() as u64).sum::<u64>();
    // The sizes of the mesh-sized outputs are known only after meshing: planned at 0
    // here, checked against the free space again once the mesh exists (before the solve).
    files.output("--out", &a.out, 0)?;
    if let Some(p) = &a.vtk {
        files.output("--vtk", p, 0)?;
    }
    if let Some(p) = &a.mesh_out {
        files.output("--mesh-out", p, 0)?;
    }
    if let Some(p) = &samples_path {
        files.output("--samples", p, fem2d_samples_csv_bytes(samples))?;
    }
    files.check()?;
    let t_load = t0.elapsed().as_secs_f64();
    if let Some(l) = a.linear_solver {
        spec.linear_solver = l.solver();
    }
    if let Some(o) = a.order {
        spec.order = o;
    }
    spec.refine_mesh_sizes(a.refine);
    let origin = a.model.display().to_string();
    let budget = MemoryBudget::global();
    budget.check(
        &format!("{samples} sample points"),
        sample_bytes(samples),
        "the N of `--sample-circle` and `--sample-line`",
    )?;
    let order = if spec.order == 1 {
        Order::P1
    } else {
        Order::P2
    };
    let setup = match &a.mesh {
        Some(p) => {
            let file = std::fs::File::open(p)
                .with_context(|| format!("cannot open mesh {}", p.display()))?;
            let mesh = read_msh(std::io::BufReader::new(file))
                .with_context(|| format!("reading mesh {}", p.display()))?;
            setup_from_mesh(&spec, &origin, mesh)?
        }
        None => {
            // The mesher refuses, before refining, sizes whose nodes cannot be solved in
            // the memory budget.
            let opts = MeshOptions {
                max_nodes: max_fem2d_nodes(budget.limit_bytes(), order),
                ..MeshOptions::default()
            };
            build_fem2d(&spec, &origin, &opts)?
        }
    };
    budget.check(
        &format!("the FEM solve of {} nodes", setup.mesh.nodes.len()),
        fem2d_bytes(setup.mesh.nodes.len() as f64, order),
        "the regions' `mesh_size` (and --refine, or the --mesh file)",
    )?;
    let sizes = fem2d_output_bytes(&setup.mesh, text.len());
    let mut late = vec![("--out", sizes.h5)];
    if a.vtk.is_some() {
        late.push(("--vtk", sizes.vtu));
    }
    if a.mesh_out.is_some() {
        late.push(("--mesh-out", sizes.msh));
    }
    files.recheck_space(&late)?;
    let t_mesh = t0.elapsed().as_secs_f64() - t_load;
    let quality = MeshQuality::of(&setup.mesh);
    if !a.json {
        eprintln!("{quality}");
    }
    let t1 = Instant::now();
    // A model meshed here may start Newton from a coarser mesh of itself; a given mesh
    // has no coarser sibling.
    let solved = if a.mesh.is_some() {
        solve_fem2d(&spec, &setup).map(|s| (s, None))
    } else {
        solve_fem2d_nested(&spec, &setup, &origin, &NestedStartOptions::default())
    };
    let (sol, nested) = solved.with_context(|| format!("solving {origin}"))?;
    let t_solve = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();

    let probe = sol.probe()?;
    let formulation = sol.formulation();
    let mut fits = Vec::new();
    let mut rows: Vec<String> = Vec::new();
    for &(r, n) in &a.sample_circle {
        let s = sample_circle(&setup, &probe, formulation, [0.0, 0.0], r, n)
            .map_err(anyhow::Error::msg)?;
        for c in &s {
            let (x, y) = (r * c.theta.cos(), r * c.theta.sin());
            let (sn, cs) = c.theta.sin_cos();
            let (b1, b2) = (c.b_r * cs - c.b_theta * sn, c.b_r * sn + c.b_theta * cs);
            rows.push(format!(
                "circle,{r:e},{:e},{x:e},{y:e},{b1:e},{b2:e},{:e},{:e}",
                c.theta.to_degrees(),
                c.b_r,
                c.b_theta
            ));
        }
        if spec.kind == ProblemKind::Planar {
            // Up to the 4th harmonic; the fit needs 2·order + 2 samples (--sample-circle
            // accepts N ≥ 8, enough for order 3).
            let fit = fit_planar_multipole(&s, r, 4.min((n - 2) / 2))
                .with_context(|| format!("--sample-circle {r:e},{n}"))?;
            let (theta_star, m3d) = thesis_3d_dipole_number(&s, r);
            fits.push(json!({
                "radius_m": r, "samples": n, "planar_multipole": fit,
                "thesis_3d_formula": { "theta_star_deg": theta_star,
                    "offset_from_y_deg": 90.0 - theta_star, "m_Am2": m3d,
                    "note": "m = 2 pi r^3 B_r(theta*)/mu0 treats the 2-D field as a 3-D dipole's; reported only to compare with the thesis" },
            }));
        }
    }
    for l in &a.sample_line {
        for p in &l.0 {
            let b = field_at(&setup, &probe, formulation, *p).ok_or_else(|| {
                anyhow::anyhow!("line point ({:e}, {:e}) m is outside the mesh", p[0], p[1])
            })?;
            rows.push(format!(
                "line,,,{:e},{:e},{:e},{:e},,",
                p[0], p[1], b[0], b[1]
            ));
        }
    }

    let mut forces = Vec::new();
    for group in &a.torque {
        let names: Vec<&str> = group.split('+').map(str::trim).collect();
        let ft = crate::fem::region_force_torque(&sol, &setup.problem, &names, [0.0, 0.0])
            .with_context(|| format!("force/torque on {group}"))?;
        forces.push(json!({ "regions": names, "about_m": [0.0, 0.0], "force_n": ft.force, "torque_nm": ft.torque,
                            "method": "weighted Maxwell stress tensor (eggshell), 2 element layers of air" }));
    }
    let mut circuits = serde_json::Map::new();
    for c in &spec.circuits {
        if let Ok(l) = sol.flux_linkage(&c.name) {
            circuits.insert(
                c.name.clone(),
                json!({ "current_a": c.current, "flux_linkage_wb": l }),
            );
        }
    }
    let tm = &sol.timings;
    // The summary stored in the HDF5 file holds no wall-clock times, so the same inputs
    // give the same output bytes; `--json` adds them (`timings_s`).
    let mut summary = json!({
        "command": "fem2d",
        "model": origin,
        "kind": if spec.kind == ProblemKind::Planar { "planar" } else { "axisymmetric" },
        "order": spec.order,
        "refine": a.refine,
        "depth_m": if spec.kind == ProblemKind::Planar { Some(spec.depth) } else { None },
        "mesh": { "nodes": quality.nodes, "triangles": quality.triangles,
                  "min_angle_deg": quality.min_angle_deg, "mean_min_angle_deg": quality.mean_min_angle_deg },
        "dofs": sol.potential().len(),
        "newton": { "iterations": sol.newton.iterations, "residual_history": sol.newton.residual_history,
                    "linear_solver": sol.newton.linear_solver.map(|l| l.name()),
                    "pcg_iterations": sol.newton.pcg_iterations,
                    "linear_residuals": sol.newton.linear_residuals,
                    "nested_start": nested.as_ref().map(|n| json!({ "coarse_nodes": n.nodes,
                        "coarse_newton_iterations": n.newton_iterations })) },
        "energy_j": sol.energy(),
        "coenergy_j": sol.coenergy(),
        "circuits": circuits,
        "circle_fits": fits,
        "forces": forces,
    });
    let stored_summary = serde_json::to_string_pretty(&summary)?;
    // Wall-clock phases (s). The solver's parts (setup … preconditioner; `triangular_solves`
    // is the Krylov iterations' time with multigrid) add up to
    // less than solve_total: the rest is vector work and line-search bookkeeping.
    // Writing the outputs comes after this summary.
    summary["timings_s"] = json!({ "load_model": t_load, "mesh_and_build": t_mesh, "solve_total": t_solve,
                   "setup": tm.setup, "assembly": tm.assembly, "assemblies": tm.n_assemblies,
                   "symbolic": tm.symbolic, "numeric": tm.numeric,
                   "factorizations": tm.n_factorizations, "triangular_solves": tm.solve,
                   "preconditioner": tm.preconditioner, "preconditioner_setups": tm.n_preconditioner_setups,
                   "nested_start": nested.as_ref().map(|n| n.seconds),
                   "post": t2.elapsed().as_secs_f64() });
    let summary_text = serde_json::to_string_pretty(&summary)?;

    let mut staged = vec![
        write_fem2d_h5(&a.out, &setup.mesh, &sol, &text, &stored_summary)
            .with_context(|| format!("writing {}", a.out.display()))?,
    ];
    if let Some(p) = &a.vtk {
        staged.push(
            write_fem2d_vtu(p, &setup.mesh, &sol)
                .with_context(|| format!("writing {}", p.display()))?,
        );
    }
    if let Some(p) = &a.mesh_out {
        let mut f = AtomicFile::create(p).with_context(|| format!("creating {}", p.display()))?;
        write_msh(&setup.mesh, &mut f).with_context(|| format!("writing {}", p.display()))?;
        staged.push(f.stage()?);
    }
    if let Some(p) = &samples_path {
        let mut f = AtomicFile::create(p).with_context(|| format!("creating {}", p.display()))?;
        // Planar: (x, y), (Bx, By); axisymmetric: (r, z), (Br, Bz). Circle rows add the
        // polar components about the origin.
        let cols = if spec.kind == ProblemKind::Planar {
            "x_m,y_m,Bx_T,By_T"
        } else {
            "r_m,z_m,Br_T,Bz_T"
        };
        writeln!(
            f,
            "kind,radius_m,theta_deg,{cols},Bpolar_r_T,Bpolar_theta_T"
        )?;
        for r in &rows {
            writeln!(f, "{r}")?;
        }
        staged.push(f.stage()?);
    }
    commit_all(staged)?;
    if a.json {
        println!("{summary_text}");
    } else {
        eprintln!(
            "solved {origin}: {} DOFs, {} Newton iterations, W = {:.6e} J, {:.2} s mesh + {:.2} s solve; wrote {}",
            sol.potential().len(),
            sol.newton.iterations,
            sol.energy(),
            t_mesh,
            t_solve,
            a.out.display()
        );
    }
    Ok(())
}
