//! The `fluxmap` command line (thin: parsing and reporting; the work is in the library).
//!
//! Errors are reported as `error: …` on stderr with exit status 1 (2 for usage errors,
//! from clap); no output file is left behind on failure.

mod args;
mod blimp;
mod commands;
mod dipole_fit;
mod feasibility;
mod fem2d;
mod progress;
mod simulate;
mod simulate_mc;
mod simulate_output;
mod torque_sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use crate::io::formats::svg_plot::SVG_ESTIMATE_BYTES;

use clap::{Parser, Subcommand};

/// Exact magnetic fields of coil systems, field maps and dipole disturbance maps.
#[derive(Parser, Debug)]
#[command(name = "fluxmap", version, about, long_about = None, propagate_version = true)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Refuse a run whose estimated working memory exceeds SIZE (bytes, or with a K, M, G,
    /// T suffix in powers of 1024, e.g. 512M, 4G; 1M to 16E). Default: the physical memory.
    #[arg(long, global = true, value_name = "SIZE", value_parser = crate::math::budget::MemoryBudget::parse)]
    max_memory: Option<crate::math::budget::MemoryBudget>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Map B and its Jacobian on a regular grid (HDF5, optional VTK).
    #[command(after_help = "Examples:\n  \
        fluxmap fieldmap                                   # built-in FCC-hh magnet, default cavern grid\n  \
        fluxmap fieldmap fields/fcc-hh.toml --x -15:15:61 --y=-15:15:61 --z -33:33:133 --out cavern.h5\n  \
        fluxmap fieldmap coils.toml --x 0:0:1 --y -5:5:101 --z -5:5:101 --out plane.h5 --vtk plane.vti --json\n\n\
        File schemas: docs/source-toml.md (input), docs/field-map.md (output), docs/json.md.")]
    Fieldmap(FieldmapArgs),
    /// B and its Jacobian at given points (CSV out).
    #[command(after_help = "Examples:\n  \
        fluxmap probe fields/fcc-hh.toml --line 0,0,-40:0,0,40:801 --out axis.csv\n  \
        fluxmap probe fields/fcc-hh.toml --points route.csv --out route-field.csv --json\n\n\
        Input CSV: a header naming x_m,y_m,z_m (any order, extra columns ignored).\n\
        Output columns: x_m,y_m,z_m,Bx_T,By_T,Bz_T,dBx_dx_T_per_m,…,dBz_dz_T_per_m (row-major i then j),\n\
        on_source (1 where a point lies on a filament wire or a point dipole).\n\n\
        File schemas: docs/source-toml.md, docs/field-map.md (probe points and samples CSV), docs/json.md.")]
    Probe(ProbeArgs),
    /// Convert a CST/COMSOL/Opera regular-grid field table to a fluxmap HDF5 map.
    #[command(after_help = "Examples:\n  \
        fluxmap import cst-export.txt --out cst-map.h5\n  \
        fluxmap import headerless.txt --units mm --out map.h5 --json\n\n\
        Tables: CST ASCII export (x [mm] ... BxRe [Vs/m^2] or HxRe [A/m] ...), COMSOL spreadsheet\n\
        (% Length unit: mm, % x y z mf.Bx (T) ...), Opera-3d table (count line, 1 X [MM] ...\n\
        4 BX [GAUSS] ..., 0), or headerless x y z Bx By Bz. Named columns are taken by name in any\n\
        order (others ignored); whitespace, commas or semicolons; any row order; %/# comments.\n\
        Units read from the header: mm, cm, m, in; T, Vs/m^2, mT, G, kG; A/m, kA/m, Oe (H becomes\n\
        B = mu0 H). Re/Im pairs: the real part, a non-zero imaginary part is an error. --units\n\
        (mm|cm|m|in) is for a table that states no length unit; contradicting the header is an\n\
        error. Units stated nowhere are read as metres / tesla with a warning. The source units and\n\
        factors are written as root attributes (source_units, source_length_unit, source_length_to_m,\n\
        source_field_quantity, source_field_unit, source_field_to_T, field_conversion) and in --json.\n\
        The gradient is computed from the grid by second-order finite differences\n\
        (central inside, one-sided at the faces); for a planar table the normal derivatives\n\
        follow from div B = 0 and curl B = 0.\n\n\
        File schemas: docs/import-tables.md (input), docs/field-map.md (output), docs/json.md.")]
    Import(ImportArgs),
    /// Force and torque on a dipole everywhere on a field map, plus worst cases over
    /// orientation.
    #[command(after_help = "Examples:\n  \
        fluxmap disturbance --map cavern-field.h5 --moment 1,0,1 --out dist.h5\n  \
        fluxmap disturbance --map cavern-field.h5 --moment 1,0,1 --attitude 0,5,90 --out dist.h5 --json\n\n\
        Without --attitude the moment is in FCC components; with --attitude roll,pitch,yaw (degrees,\n\
        ZYX, SPEC §1) it is in body axes and is rotated body → NED → FCC. Forces and torques are\n\
        written in the FCC frame; force_max = |m| σ_max(G), torque_max = |m| |B|.\n\n\
        File schemas: docs/field-map.md (input), docs/disturbance-map.md (output), docs/json.md.")]
    Disturbance(DisturbanceArgs),
    /// Solve a 2-D (planar or axisymmetric) magnetostatic model with the native FEM.
    #[command(after_help = "Examples:\n  \
        fluxmap fem2d meshes/bldc-ec32.toml --out bldc.h5 --sample-circle 1.0,360 --json\n  \
        fluxmap fem2d meshes/fcc-hh-axisym.toml --out fcc.h5 --vtk fcc.vtu --sample-line 0,-40:0,40:801\n\n\
        Meshes natively (minimum angle 25°), solves with faer sparse Cholesky and Newton–Raphson\n\
        (nonlinear iron), and writes the mesh, A at the vertices and B per element. Sample\n\
        coordinates are in metres, (x, y) planar or (r, z) axisymmetric; samples outside an open\n\
        boundary are evaluated through its exact Kelvin image. A circle sample of a planar model\n\
        is fitted with the 2-D multipole expansion (line dipole m' in A·m per unit length) and\n\
        also reported as the thesis's 3-D number m = 2π r³ B_r(θ*)/μ0.\n\n\
        File schemas: docs/fem2d-toml.md, docs/bh-curve.md, docs/msh.md (input); docs/fem-result.md (output); docs/json.md.")]
    Fem2d(Fem2dArgs),
    /// Fit a motor's magnetic dipoles (rotor m1 ⊥ axis, induced cover m2 along it) to a
    /// torque sweep τ(θ) in uniform fields.
    #[command(after_help = "Examples:\n  \
        fluxmap dipole-fit bench.csv --field 0.3 --model-out motor.toml\n  \
        fluxmap dipole-fit sweep.h5 --r-m 8 --l-m 10 --method lsq --json\n  \
        fluxmap dipole-fit sweep.csv --plot fit.svg\n\n\
        Sweep columns: theta_deg, torque_Nm (or tau_total_Nm), optional B_T, r_m_mm and l_m_mm,\n\
        tau_magnet_Nm, tau_cover_Nm (CSV with a header, or HDF5 1-D datasets of those names).\n\
        theta is the motor axis angle from +y towards +x, B is along +y (SPEC §4.2).\n\n\
        thesis: the procedure of SPEC §4.3 (m1 = -tau(0)/B, m2 = max(tau - tau1)/B, stable zero\n\
        crossing, m_tot projections). lsq: least squares of\n\
        tau = B m1 sin(theta - 90° + offset) + B m2(B) tanh(cos(theta)/w) sin(theta), m1, offset and w\n\
        shared by all fields, one m2 per field (and m2 = m2_sat tanh(B/B_s) with >= 3 fields);\n\
        standard errors from sigma^2 (J^T J)^-1. JSON keys per method: m1, m2 (A m^2, at the\n\
        largest field), offset_deg, residual_rms (N m), uncertainties, equilibrium_deg, per_field.\n\
        --model-out writes the least-squares model when it was fitted, else the thesis one.\n\n\
        File schemas: docs/torque-sweep.md (input), docs/dipole-fit.md, docs/motor-model.md (output), docs/json.md.")]
    DipoleFit(DipoleFitArgs),
    /// Torque τ(θ) on the SPEC §4.2 motor (magnet, cover, total) by 3-D FEM, over lists of
    /// fields and magnet geometries, as a sweep file for `dipole-fit`.
    #[command(after_help = "Examples:\n  \
        fluxmap torque-sweep meshes/motor-cst.toml --out sweep.h5 --csv sweep.csv\n  \
        fluxmap torque-sweep meshes/motor-cst-grid.toml --out grid.h5 --json\n  \
        fluxmap torque-sweep meshes/motor-cst.toml --field 0.1,0.3 --r-m 5,8 --l-m 10 \
        --mesh-size 2 --order 1 --out quick.h5 --plot quick.svg\n\n\
        The motor file (schema in docs/motor3d-toml.md and the comments of meshes/motor-cst.toml)\n\
        gives magnet, cover, mesh and [sweep]; options override [sweep] and [mesh]. The mesh is\n\
        fixed (motor axis = mesh z) and the field B along +y is rotated; theta is the motor axis\n\
        angle from +y towards +x. Geometries run in parallel, angles in order with warm starts.\n\
        Columns (HDF5 1-D datasets, CSV header): B_T, r_m_mm, l_m_mm, theta_deg, tau_magnet_Nm,\n\
        tau_cover_Nm, tau_total_Nm (eggshell Maxwell stress about the motor centre),\n\
        tau_total_mxb_Nm (integral of M x B_a over the motor: independent check of the total),\n\
        newton_iterations. HDF5 root attribute source_toml = the motor file.\n\n\
        File schemas: docs/motor3d-toml.md, docs/bh-curve.md (input), docs/torque-sweep.md (output), docs/json.md.")]
    TorqueSweep(TorqueSweepArgs),
    /// Blimp vehicle model tools (`fluxmap blimp analyze VEHICLE.toml`).
    #[command(subcommand)]
    Blimp(blimp::BlimpCommand),
    /// Fly a blimp scenario (vehicle, route or held point, PID / computed-torque / LQR /
    /// station-keeping autopilot, optional field map) in closed loop and write the time
    /// series, or percentile bands of a Monte-Carlo study.
    #[command(after_help = "Examples:\n  \
        fluxmap simulate scenarios/pid-400s-lifted-m1e-3.toml --map cavern-field.h5 --out run.h5 --plot figs --json\n  \
        fluxmap simulate scenarios/ct-120s-lifted-ideal.toml --map cavern-field.h5 --out run.csv\n  \
        fluxmap simulate scenarios/pid-400s-lifted-mc.toml --map cavern-field.h5 --monte-carlo 1000 --out bands.csv --json\n\n\
        Schema in docs/scenario-toml.md ([monte_carlo]: docs/monte-carlo-toml.md). Before the\n\
        run the route is checked against the detector envelope (error), the cavern walls\n\
        (warning) and the map's coverage; the reference is the route (FCC) in NED with the Euler\n\
        angles held at zero. --out RUN.h5 or RUN.csv: t_s, pose, body velocity, des_*\n\
        (reference), err_* (reference - state), thrust_<name>_N, magnetic force/torque (body)\n\
        and B at the CV (FCC); layout in docs/run.md. With --monte-carlo N, --out holds t_s and\n\
        the p-th percentile bands of the position error, largest thrust command and\n\
        disturbance torque (columns <band>_p<p>); failed cases are counted and listed in\n\
        --json. Nothing is written when a single run fails.\n\n\
        File schemas: docs/scenario-toml.md, docs/vehicle-toml.md, docs/monte-carlo-toml.md, docs/field-map.md (input); docs/run.md, docs/monte-carlo-bands.md (output); docs/json.md.")]
    Simulate(simulate::SimulateArgs),
    /// Where the vehicle's thrusters and pendulum can still hold station against the
    /// worst-case force and torque on a moment of any orientation (HDF5, VTK, SVG slice).
    #[command(after_help = "Examples:\n  \
        fluxmap feasibility --map cavern-field.h5 --vehicle vehicles/balloon1.toml --moment-max 1.41 \
        --out feas.h5 --plot feas-y0.svg --slice y=0 --json\n\n\
        Channels: one per thruster (|thrust|/T_max, hover trim included), roll_tilt and pitch_tilt\n\
        (|sin tilt|/sin tilt_max), sway_drift (|unbalanced Y|/(D_v drift_max)); worst case over all\n\
        orientations of the moment, per channel, at level attitude and the given heading. Model:\n\
        src/blimp/feasibility.rs.\n\n\
        File schemas: docs/field-map.md, docs/vehicle-toml.md (input), docs/feasibility-map.md (output), docs/json.md.")]
    Feasibility(feasibility::FeasibilityArgs),
}

/// Arguments of `fluxmap torque-sweep`.
#[derive(clap::Args, Debug)]
struct TorqueSweepArgs {
    /// Motor sweep file (TOML, see meshes/motor-cst.toml).
    motor: PathBuf,
    /// Field magnitudes B along +y (T, in [0, 1e4]), comma separated; replaces [sweep] fields_T.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = args::parse_sweep_field_t)]
    field: Option<Vec<f64>>,
    /// Angles START:STOP:N in degrees (STOP included, N ≥ 2); replaces [sweep] angles.
    #[arg(long, allow_hyphen_values = true)]
    angles: Option<String>,
    /// Magnet radii r_m (mm, in [1e-6, 1e6]), comma separated; replaces [sweep] r_m_mm.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = args::parse_length_mm)]
    r_m: Option<Vec<f64>>,
    /// Magnet lengths l_m (mm, in [1e-6, 1e6]), comma separated; replaces [sweep] l_m_mm.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = args::parse_length_mm)]
    l_m: Option<Vec<f64>>,
    /// Element order (1 or 2); replaces [mesh] order.
    #[arg(long)]
    order: Option<u8>,
    /// Element size in magnet and cover (mm, in [1e-6, 1e6]); replaces [mesh] size_mm.
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_length_mm)]
    mesh_size: Option<f64>,
    /// Relative Newton residual to reach per angle (and of the linear basis solves), in
    /// (0, 0.1). The default 1e-6 is within 1e-5 of max |τ| of a 1e-10 sweep
    /// (validation/fem3d.md#newton-starts-along-a-sweep-same-torques), far below the discretization error; 1e-10 for solver comparisons.
    #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true)]
    tolerance: f64,
    /// How the points are solved: `auto` superposes three basis solves (magnet alone, field
    /// along two axes) for a linear cover and runs Newton per angle for a nonlinear one;
    /// `per-angle` runs Newton at every point also for a linear cover (for validation).
    #[arg(long, value_enum, default_value = "auto")]
    solver: SolverChoice,
    /// Linear solver of every system: `auto` (multigrid-preconditioned CG above 15 000
    /// unknowns, sparse Cholesky below), `direct` or `multigrid`.
    #[arg(long, value_enum, default_value = "auto")]
    linear_solver: LinearSolverChoice,
    /// Output HDF5 sweep.
    #[arg(long)]
    out: PathBuf,
    /// Also write the sweep as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also plot τ_magnet, τ_cover and τ_total vs θ (SVG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    json: bool,
}

/// How `fluxmap torque-sweep` solves its points.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum SolverChoice {
    /// Superposition for a linear cover, Newton per angle for a nonlinear one.
    Auto,
    /// Newton per angle for every point.
    PerAngle,
}

/// The linear solver of the FEM systems (`--linear-solver`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum LinearSolverChoice {
    /// Multigrid-preconditioned CG for large systems, sparse Cholesky for small ones.
    Auto,
    /// Sparse Cholesky.
    Direct,
    /// Conjugate gradients preconditioned by algebraic multigrid.
    Multigrid,
}

impl LinearSolverChoice {
    fn solver(self) -> crate::fem::LinearSolver {
        match self {
            LinearSolverChoice::Auto => crate::fem::LinearSolver::Auto,
            LinearSolverChoice::Direct => crate::fem::LinearSolver::Direct,
            LinearSolverChoice::Multigrid => crate::fem::LinearSolver::MULTIGRID_DEFAULT,
        }
    }
}

/// Which fits `fluxmap dipole-fit` runs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum FitChoice {
    /// The thesis procedure (SPEC §4.3).
    Thesis,
    /// The least-squares fit.
    Lsq,
    /// Both.
    Both,
}

/// Arguments of `fluxmap dipole-fit`.
#[derive(clap::Args, Debug)]
struct DipoleFitArgs {
    /// Torque sweep: CSV (theta_deg,torque_Nm[,B_T] or the FEM sweep columns) or HDF5.
    sweep: PathBuf,
    /// Field B along +y (T): for a sweep without a B_T column, or selecting one field of
    /// a sweep with several; in (0, 1e4].
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_field_t)]
    field: Option<f64>,
    /// Which fits to run.
    #[arg(long, value_enum, default_value = "both")]
    method: FitChoice,
    /// Rotor magnet radius (mm, in [1e-6, 1e6]) of the geometry to fit in a multi-geometry
    /// sweep.
    #[arg(long, requires = "l_m", allow_hyphen_values = true, value_parser = args::parse_length_mm)]
    r_m: Option<f64>,
    /// Rotor magnet length (mm, in [1e-6, 1e6]) of the geometry to fit in a multi-geometry
    /// sweep.
    #[arg(long, requires = "r_m", allow_hyphen_values = true, value_parser = args::parse_length_mm)]
    l_m: Option<f64>,
    /// Hold the rotor offset at 0 in the least-squares fits.
    #[arg(long)]
    no_offset: bool,
    /// Write the motor magnetic model (TOML, see src/io/files/motor_model.rs).
    #[arg(long)]
    model_out: Option<PathBuf>,
    /// Plot the samples and the fitted curves, one row of panels per field (SVG).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print a JSON summary on stdout instead of the text one.
    #[arg(long)]
    json: bool,
}

/// Arguments of `fluxmap fem2d`.
#[derive(clap::Args, Debug)]
struct Fem2dArgs {
    /// Model TOML (see `meshes/*.toml`).
    model: PathBuf,
    /// Output HDF5 result (mesh, A, B, summary).
    #[arg(long)]
    out: PathBuf,
    /// Also write a VTK unstructured grid (.vtu) for ParaView.
    #[arg(long)]
    vtk: Option<PathBuf>,
    /// Also write the mesh as Gmsh .msh 4.1.
    #[arg(long)]
    mesh_out: Option<PathBuf>,
    /// Solve on this Gmsh .msh 4.1 mesh (physical groups named like the model's regions
    /// and boundaries) instead of meshing the model's geometry.
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// Sample B on a circle about the origin: R[,N] (m; N = 360 by default).
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_circle)]
    sample_circle: Vec<(f64, usize)>,
    /// Sample B on a line x0,y0:x1,y1:N (m).
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_line2)]
    sample_line: Vec<args::PointLine2>,
    /// Force and torque (about the origin) on a region or a `+`-joined group of regions,
    /// by the weighted Maxwell stress tensor; repeatable.
    #[arg(long)]
    torque: Vec<String>,
    /// Element order, overriding the model's `problem.order` (1 or 2).
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=2))]
    order: Option<u8>,
    /// Linear solver of the Newton systems, overriding the model's `problem.linear_solver`.
    #[arg(long, value_enum)]
    linear_solver: Option<LinearSolverChoice>,
    /// Divide every mesh size of the model by F (in [1e-3, 1e3]; e.g. 2 for ≈ 4× the
    /// elements).
    #[arg(long, default_value_t = 1.0, value_parser = args::parse_refine)]
    refine: f64,
    /// CSV file for the samples (default: the --out name with -samples.csv).
    #[arg(long)]
    samples: Option<PathBuf>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    json: bool,
}

/// Arguments of `fluxmap fieldmap`.
#[derive(clap::Args, Debug)]
struct FieldmapArgs {
    /// Source model TOML (default: the built-in FCC-hh baseline, fields/fcc-hh.toml).
    source: Option<PathBuf>,
    /// x range START:STOP:N in m (default -20:20:81).
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_range)]
    x: Option<(f64, f64, usize)>,
    /// y range START:STOP:N in m (default -16:20:73).
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_range)]
    y: Option<(f64, f64, usize)>,
    /// z range START:STOP:N in m (default -45:45:181).
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_range)]
    z: Option<(f64, f64, usize)>,
    /// Output HDF5 map.
    #[arg(long, default_value = "cavern-field.h5")]
    out: PathBuf,
    /// Also write a VTK ImageData file for ParaView.
    #[arg(long)]
    vtk: Option<PathBuf>,
    /// Print a machine-readable JSON summary on stdout.
    #[arg(long)]
    json: bool,
}

/// Arguments of `fluxmap probe`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("where").required(true).args(["points", "line"])))]
struct ProbeArgs {
    /// Source model TOML.
    source: PathBuf,
    /// CSV of points (header x_m,y_m,z_m).
    #[arg(long)]
    points: Option<PathBuf>,
    /// A line of points x0,y0,z0:x1,y1,z1:N (m).
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_line)]
    line: Option<args::PointLine>,
    /// Output CSV (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print a JSON summary (on stdout; requires --out).
    #[arg(long, requires = "out")]
    json: bool,
}

/// Coordinate units of an imported table.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Units {
    /// Millimetres.
    Mm,
    /// Centimetres.
    Cm,
    /// Metres.
    M,
    /// Inches.
    In,
}

/// Arguments of `fluxmap import`.
#[derive(clap::Args, Debug)]
struct ImportArgs {
    /// ASCII table exported by CST, COMSOL or Opera.
    table: PathBuf,
    /// Units of the coordinate columns, for a table that does not state them (one that
    /// does must agree). Without both, metres (with a warning).
    #[arg(long, value_enum)]
    units: Option<Units>,
    /// Output HDF5 map.
    #[arg(long)]
    out: PathBuf,
    /// Also write a VTK ImageData file.
    #[arg(long)]
    vtk: Option<PathBuf>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    json: bool,
}

/// Arguments of `fluxmap disturbance`.
#[derive(clap::Args, Debug)]
struct DisturbanceArgs {
    /// Field map (HDF5, SPEC §6 layout).
    #[arg(long)]
    map: PathBuf,
    /// Dipole moment mx,my,mz (A·m²): FCC components, or body components with --attitude.
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_vec3)]
    moment: crate::math::Vec3,
    /// Vehicle attitude roll,pitch,yaw in degrees (moment given in body axes).
    #[arg(long, allow_hyphen_values = true, value_parser = args::parse_vec3)]
    attitude: Option<crate::math::Vec3>,
    /// Output HDF5 disturbance map.
    #[arg(long)]
    out: PathBuf,
    /// Also write a VTK ImageData file.
    #[arg(long)]
    vtk: Option<PathBuf>,
    /// Print a JSON summary on stdout.
    #[arg(long)]
    json: bool,
}

/// Entry point of the `fluxmap` binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(budget) = cli.max_memory {
        crate::math::budget::MemoryBudget::set_global(budget);
    }
    install_signal_handlers();
    let result = match cli.command {
        Command::Fieldmap(a) => commands::fieldmap(a),
        Command::Probe(a) => commands::probe(a),
        Command::Import(a) => commands::import(a),
        Command::Disturbance(a) => commands::disturbance(a),
        Command::Fem2d(a) => fem2d::fem2d(a),
        Command::DipoleFit(a) => dipole_fit::dipole_fit(a),
        Command::TorqueSweep(a) => torque_sweep::torque_sweep(a),
        Command::Blimp(c) => blimp::blimp(c),
        Command::Simulate(a) => simulate::simulate(a),
        Command::Feasibility(a) => feasibility::feasibility(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!(
                "error: {}",
                crate::math::error_text::error_chain(e.as_ref())
            );
            ExitCode::FAILURE
        }
    }
}

/// SIGINT, SIGTERM and SIGHUP: remove every temporary output (a commit in progress is
/// finished first, so either no output or all of them exist), say so, exit 128 + signal.
fn install_signal_handlers() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        eprintln!(
            "warning: cannot install signal handlers; an interrupted run may leave temporaries"
        );
        return;
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            let name = match sig {
                SIGINT => "SIGINT",
                SIGTERM => "SIGTERM",
                _ => "SIGHUP",
            };
            match crate::io::formats::atomic::interrupt() {
                crate::io::formats::atomic::Interrupted::NothingWritten => {
                    eprintln!("interrupted ({name}): no output written")
                }
                crate::io::formats::atomic::Interrupted::Committed(n) => {
                    eprintln!("interrupted ({name}) after the run's {n} output(s) were written")
                }
            }
            std::process::exit(128 + sig);
        }
    });
}
