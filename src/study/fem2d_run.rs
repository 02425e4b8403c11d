//! `fluxmap fem2d` as one call: load a 2-D model (or a given mesh), check its files, memory
//! and disk, mesh, solve, post-process (circle and line samples, multipole fits of the
//! circles, forces and torques, flux linkages) and write every output together.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;

use crate::fem::estimate::{fem2d_bytes, max_fem2d_nodes};
use crate::fem::sample::sample_bytes;
use crate::fem::{FemError, LinearSolver, Order, Solution, region_force_torque};
use crate::field::multipole2d::{MultipoleFitError, fit_planar_multipole, thesis_3d_dipole_number};
use crate::io::files::fem2d_result::{
    Fem2dSampleRow, fem2d_output_bytes, fem2d_samples_csv_bytes, write_fem2d_h5,
    write_fem2d_samples_csv, write_fem2d_vtu,
};
use crate::io::files::fem2d_toml::{Fem2dModelSpec, ModelTomlError, ProblemKind, load_fem2d_model};
use crate::io::formats::atomic::{AtomicFile, CommitError, RunFiles, commit_all};
use crate::io::formats::h5write::H5WriteError;
use crate::math::Vec2;
use crate::math::budget::{BudgetError, MemoryBudget};
use crate::mesh::{Mesh2d, MeshOptions, MeshQuality, MshError, read_msh, write_msh};
use crate::study::fem2d::{
    BuildError, Fem2dSetup, NestedStart, NestedStartOptions, build_fem2d, field_at, sample_circle,
    setup_from_mesh, solve_fem2d, solve_fem2d_nested,
};

/// What to solve and what to write: the options of `fluxmap fem2d`.
#[derive(Debug, Clone)]
pub struct Fem2dRequest<'a> {
    /// The model (TOML).
    pub model: &'a Path,
    /// A Gmsh mesh to solve on instead of meshing the model.
    pub mesh: Option<&'a Path>,
    /// The HDF5 result.
    pub out: &'a Path,
    /// A `.vtu` of the result.
    pub vtk: Option<&'a Path>,
    /// The mesh as `.msh`.
    pub mesh_out: Option<&'a Path>,
    /// The samples CSV (default: beside `out`, `<stem>-samples.csv`, when there are samples).
    pub samples: Option<&'a Path>,
    /// Circles about the origin: radius (m) and number of points.
    pub sample_circles: &'a [(f64, usize)],
    /// Lines of points (m).
    pub sample_lines: &'a [Vec<Vec2>],
    /// Region groups for force and torque (`"rotor+magnet"`).
    pub torque_groups: &'a [String],
    /// Element order (1 or 2) instead of the model's.
    pub order: Option<u8>,
    /// Linear solver instead of the model's.
    pub linear_solver: Option<LinearSolver>,
    /// Divide every element size by this (above 1 finer).
    pub refine: f64,
}

/// What a run reports: the summary stored in the HDF5 file plus wall-clock phases.
#[derive(Debug, Clone)]
pub struct Fem2dRun {
    /// The `--json` summary: the stored summary plus `timings_s`.
    pub summary: serde_json::Value,
    /// Degrees of freedom.
    pub dofs: usize,
    /// Newton iterations of the solve.
    pub newton_iterations: usize,
    /// Magnetic energy (J; per depth as in the summary).
    pub energy_j: f64,
    /// Meshing and building (s).
    pub mesh_s: f64,
    /// Solving (s).
    pub solve_s: f64,
}

/// Why a 2-D run failed; every message names the file, option or region concerned.
#[derive(Debug, thiserror::Error)]
pub enum Fem2dRunError {
    /// An input is missing or an output cannot be written (nothing is written).
    #[error(transparent)]
    Files(#[from] CommitError),
    /// The model file is invalid.
    #[error(transparent)]
    Model(#[from] ModelTomlError),
    /// The run would not fit the memory budget.
    #[error(transparent)]
    Budget(#[from] BudgetError),
    /// The `--mesh` file cannot be opened.
    #[error("cannot open mesh {path}: {source}")]
    OpenMesh {
        /// The mesh file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The `--mesh` file is not a usable mesh.
    #[error("reading mesh {path}: {source}")]
    ReadMesh {
        /// The mesh file.
        path: PathBuf,
        /// The parser's error.
        source: MshError,
    },
    /// The model could not be meshed or built.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The solve failed.
    #[error("solving {origin}: {source}")]
    Solve {
        /// The model file.
        origin: String,
        /// The solver's error.
        source: FemError,
    },
    /// A sample point lies outside the mesh, or post-processing failed.
    #[error("{0}")]
    Sample(String),
    /// The multipole fit of a sample circle failed.
    #[error("--sample-circle {radius_m:e},{points}: {source}")]
    Fit {
        /// Circle radius (m).
        radius_m: f64,
        /// Points on it.
        points: usize,
        /// The fit's error.
        source: MultipoleFitError,
    },
    /// Force and torque of a region group could not be computed.
    #[error("force/torque on {group}: {source}")]
    Force {
        /// The group as given.
        group: String,
        /// Why.
        source: FemError,
    },
    /// Writing the HDF5 result failed.
    #[error("writing {path}: {source}")]
    WriteH5 {
        /// The file.
        path: PathBuf,
        /// Why.
        source: H5WriteError,
    },
    /// Writing a text output or the `.vtu` failed.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Writing the `.msh` failed.
    #[error("writing {path}: {source}")]
    WriteMesh {
        /// The file.
        path: PathBuf,
        /// Why.
        source: MshError,
    },
}

/// The samples CSV beside `out` when none is given: `<stem>-samples.csv`.
pub fn default_samples_path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fem2d".into());
    out.with_file_name(format!("{stem}-samples.csv"))
}

/// Set the model up on `mesh`, or mesh it (the mesher refuses, before refining, sizes whose
/// nodes cannot be solved in the memory budget), check the FEM system of that mesh against
/// the budget, call `meshed` (e.g. to check outputs sized by the mesh), and solve: Newton
/// starts from a coarser mesh of the model when it was meshed here (a given mesh has no
/// coarser sibling). The mesh-and-solve sequence of `fluxmap fem2d` and of the Python
/// `solve_fem2d`.
pub fn mesh_and_solve(
    spec: &Fem2dModelSpec,
    origin: &str,
    mesh: Option<Mesh2d>,
    meshed: &mut dyn FnMut(&Fem2dSetup) -> Result<(), Fem2dRunError>,
) -> Result<(Fem2dSetup, Solution, Option<NestedStart>), Fem2dRunError> {
    let budget = MemoryBudget::global();
    let order = if spec.order == 1 {
        Order::P1
    } else {
        Order::P2
    };
    let given = mesh.is_some();
    let setup = match mesh {
        Some(mesh) => setup_from_mesh(spec, origin, mesh)?,
        None => {
            let opts = MeshOptions {
                max_nodes: max_fem2d_nodes(budget.limit_bytes(), order),
                ..MeshOptions::default()
            };
            build_fem2d(spec, origin, &opts)?
        }
    };
    budget.check(
        &format!("the FEM solve of {} nodes", setup.mesh.nodes.len()),
        fem2d_bytes(setup.mesh.nodes.len() as f64, order),
        "the regions' `mesh_size` (and --refine, or the --mesh file)",
    )?;
    meshed(&setup)?;
    let solved = if given {
        solve_fem2d(spec, &setup).map(|s| (s, None))
    } else {
        solve_fem2d_nested(spec, &setup, origin, &NestedStartOptions::default())
    };
    let (sol, nested) = solved.map_err(|source| Fem2dRunError::Solve {
        origin: origin.to_string(),
        source,
    })?;
    Ok((setup, sol, nested))
}

/// Runs `r`: inputs and outputs checked before any work, memory estimated before meshing
/// and solving, free space rechecked once the mesh is known, all outputs committed together.
/// `on_mesh` sees the mesh quality before the solve (the CLI prints it).
pub fn run_fem2d(
    r: &Fem2dRequest,
    on_mesh: &mut dyn FnMut(&MeshQuality),
) -> Result<Fem2dRun, Fem2dRunError> {
    let t0 = Instant::now();
    let mut files = RunFiles::new();
    files.input("model", r.model)?;
    if let Some(m) = r.mesh {
        files.input("--mesh", m)?;
    }
    let (mut spec, text) = load_fem2d_model(r.model)?;
    for (key, path) in &spec.referenced_files {
        files.input(&format!("`{key}` in {}", r.model.display()), path)?;
    }
    let sampling = !r.sample_circles.is_empty() || !r.sample_lines.is_empty();
    let samples_path = sampling.then(|| {
        r.samples
            .map_or_else(|| default_samples_path(r.out), Path::to_path_buf)
    });
    let samples = r.sample_circles.iter().map(|&(_, n)| n as u64).sum::<u64>()
        + r.sample_lines.iter().map(|l| l.len() as u64).sum::<u64>();
    // The sizes of the mesh-sized outputs are known only after meshing: planned at 0
    // here, checked against the free space again once the mesh exists (before the solve).
    files.output("--out", r.out, 0)?;
    if let Some(p) = r.vtk {
        files.output("--vtk", p, 0)?;
    }
    if let Some(p) = r.mesh_out {
        files.output("--mesh-out", p, 0)?;
    }
    if let Some(p) = &samples_path {
        files.output("--samples", p, fem2d_samples_csv_bytes(samples))?;
    }
    files.check()?;
    let t_load = t0.elapsed().as_secs_f64();
    if let Some(l) = r.linear_solver {
        spec.linear_solver = l;
    }
    if let Some(o) = r.order {
        spec.order = o;
    }
    spec.refine_mesh_sizes(r.refine);
    let origin = r.model.display().to_string();
    let budget = MemoryBudget::global();
    budget.check(
        &format!("{samples} sample points"),
        sample_bytes(samples),
        "the N of `--sample-circle` and `--sample-line`",
    )?;
    let mesh = match r.mesh {
        Some(p) => {
            let file = std::fs::File::open(p).map_err(|source| Fem2dRunError::OpenMesh {
                path: p.to_path_buf(),
                source,
            })?;
            let mesh = read_msh(std::io::BufReader::new(file)).map_err(|source| {
                Fem2dRunError::ReadMesh {
                    path: p.to_path_buf(),
                    source,
                }
            })?;
            Some(mesh)
        }
        None => None,
    };
    let mut t_mesh = 0.0;
    let mut t1 = Instant::now();
    let mut quality = None;
    let (setup, sol, nested) = mesh_and_solve(&spec, &origin, mesh, &mut |setup| {
        let sizes = fem2d_output_bytes(&setup.mesh, text.len());
        let mut late = vec![("--out", sizes.h5)];
        if r.vtk.is_some() {
            late.push(("--vtk", sizes.vtu));
        }
        if r.mesh_out.is_some() {
            late.push(("--mesh-out", sizes.msh));
        }
        files.recheck_space(&late)?;
        t_mesh = t0.elapsed().as_secs_f64() - t_load;
        let q = MeshQuality::of(&setup.mesh);
        on_mesh(&q);
        quality = Some(q);
        t1 = Instant::now();
        Ok(())
    })?;
    let t_solve = t1.elapsed().as_secs_f64();
    let quality = quality.expect("mesh_and_solve calls `meshed` before solving");
    let t2 = Instant::now();

    let probe = sol
        .probe()
        .map_err(|e| Fem2dRunError::Sample(e.to_string()))?;
    let formulation = sol.formulation();
    let mut fits = Vec::new();
    let mut rows = Vec::new();
    for &(radius, n) in r.sample_circles {
        let s = sample_circle(&setup, &probe, formulation, Vec2::zeros(), radius, n)
            .map_err(Fem2dRunError::Sample)?;
        for c in &s {
            let (sn, cs) = c.theta.sin_cos();
            rows.push(Fem2dSampleRow::Circle {
                radius_m: radius,
                theta_deg: c.theta.to_degrees(),
                point_m: Vec2::new(radius * cs, radius * sn),
                b_t: Vec2::new(c.b_r * cs - c.b_theta * sn, c.b_r * sn + c.b_theta * cs),
                b_polar_t: Vec2::new(c.b_r, c.b_theta),
            });
        }
        if spec.kind == ProblemKind::Planar {
            // Up to the 4th harmonic; the fit needs 2·order + 2 samples (--sample-circle
            // accepts N ≥ 8, enough for order 3).
            let fit = fit_planar_multipole(&s, radius, 4.min((n - 2) / 2)).map_err(|source| {
                Fem2dRunError::Fit {
                    radius_m: radius,
                    points: n,
                    source,
                }
            })?;
            let (theta_star, m3d) = thesis_3d_dipole_number(&s, radius);
            fits.push(json!({
                "radius_m": radius, "samples": n, "planar_multipole": fit,
                "thesis_3d_formula": { "theta_star_deg": theta_star,
                    "offset_from_y_deg": 90.0 - theta_star, "m_Am2": m3d,
                    "note": "m = 2 pi r^3 B_r(theta*)/mu0 treats the 2-D field as a 3-D dipole's; reported only to compare with the thesis" },
            }));
        }
    }
    for line in r.sample_lines {
        for p in line {
            let b = field_at(&setup, &probe, formulation, *p).ok_or_else(|| {
                Fem2dRunError::Sample(format!(
                    "line point ({:e}, {:e}) m is outside the mesh",
                    p.x, p.y
                ))
            })?;
            rows.push(Fem2dSampleRow::Line {
                point_m: *p,
                b_t: b,
            });
        }
    }

    let mut forces = Vec::new();
    for group in r.torque_groups {
        let names: Vec<&str> = group.split('+').map(str::trim).collect();
        let ft =
            region_force_torque(&sol, &setup.problem, &names, Vec2::zeros()).map_err(|source| {
                Fem2dRunError::Force {
                    group: group.clone(),
                    source,
                }
            })?;
        forces.push(json!({ "regions": names, "about_m": [0.0, 0.0], "force_n": [ft.force.x, ft.force.y], "torque_nm": ft.torque,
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
        "refine": r.refine,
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
    let stored_summary =
        serde_json::to_string_pretty(&summary).expect("a JSON value always serializes");
    // Wall-clock phases (s). The solver's parts (setup … preconditioner; `triangular_solves`
    // is the Krylov iterations' time with multigrid) add up to less than solve_total: the
    // rest is vector work and line-search bookkeeping. Writing the outputs comes after.
    summary["timings_s"] = json!({ "load_model": t_load, "mesh_and_build": t_mesh, "solve_total": t_solve,
                   "setup": tm.setup, "assembly": tm.assembly, "assemblies": tm.n_assemblies,
                   "symbolic": tm.symbolic, "numeric": tm.numeric,
                   "factorizations": tm.n_factorizations, "triangular_solves": tm.solve,
                   "preconditioner": tm.preconditioner, "preconditioner_setups": tm.n_preconditioner_setups,
                   "nested_start": nested.as_ref().map(|n| n.seconds),
                   "post": t2.elapsed().as_secs_f64() });

    let write_err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| Fem2dRunError::Write { path, source }
    };
    let mut staged = vec![
        write_fem2d_h5(r.out, &setup.mesh, &sol, &text, &stored_summary).map_err(|source| {
            Fem2dRunError::WriteH5 {
                path: r.out.to_path_buf(),
                source,
            }
        })?,
    ];
    if let Some(p) = r.vtk {
        staged.push(write_fem2d_vtu(p, &setup.mesh, &sol).map_err(write_err(p))?);
    }
    if let Some(p) = r.mesh_out {
        let mut f = AtomicFile::create(p).map_err(write_err(p))?;
        write_msh(&setup.mesh, &mut f).map_err(|source| Fem2dRunError::WriteMesh {
            path: p.to_path_buf(),
            source,
        })?;
        staged.push(f.stage().map_err(write_err(p))?);
    }
    if let Some(p) = &samples_path {
        staged.push(write_fem2d_samples_csv(p, formulation, &rows).map_err(write_err(p))?);
    }
    commit_all(staged)?;
    Ok(Fem2dRun {
        summary,
        dofs: sol.potential().len(),
        newton_iterations: sol.newton.iterations,
        energy_j: sol.energy(),
        mesh_s: t_mesh,
        solve_s: t_solve,
    })
}
