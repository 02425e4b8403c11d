//! Typed errors of the FEM core. Every variant names what went wrong and where (element
//! index, region or boundary name, table line), so a model error can be traced back to its
//! source without a debugger.

use thiserror::Error;

/// Errors of B–H table parsing and validation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BhError {
    /// A data line could not be parsed as two numbers `H, B`.
    #[error("B-H table line {line}: {reason}")]
    Parse {
        /// 1-based line number in the input text.
        line: usize,
        /// What was wrong.
        reason: String,
    },
    /// The table is not strictly increasing in both H and B (a point that breaks it).
    #[error(
        "B-H table is not strictly monotone at line {line} (row {row}: H = {h} A/m, B = {b} T \
         after H = {h_prev} A/m, B = {b_prev} T)"
    )]
    NotMonotone {
        /// 1-based line number in the input text (or row index + 1 for in-memory tables).
        line: usize,
        /// 0-based data row index.
        row: usize,
        /// H of the offending row (A/m).
        h: f64,
        /// B of the offending row (T).
        b: f64,
        /// H of the previous row (A/m).
        h_prev: f64,
        /// B of the previous row (T).
        b_prev: f64,
    },
    /// More rows than [`MAX_BH_ROWS`](crate::fem::bh::MAX_BH_ROWS).
    #[error(
        "B-H table has more than {} rows (found at least {points})",
        crate::fem::bh::MAX_BH_ROWS
    )]
    TooLong {
        /// Rows found (counting stops just past the limit).
        points: usize,
    },
    /// Fewer than two distinct points (after the implicit origin).
    #[error("B-H table has {points} point(s); at least 2 are needed (including B = H = 0)")]
    TooShort {
        /// Number of points found.
        points: usize,
    },
    /// A value outside 0 ≤ H ≤ 1e10 A/m, 0 ≤ B ≤ 100 T (or not finite).
    #[error(
        "B-H table line {line}: invalid value H = {h}, B = {b} (need 0 ≤ H ≤ 1e10 A/m, \
         0 ≤ B ≤ 100 T)"
    )]
    InvalidValue {
        /// 1-based line number.
        line: usize,
        /// H (A/m).
        h: f64,
        /// B (T).
        b: f64,
    },
    /// The table does not start at the origin and its first point is not on a line through it
    /// that could be prepended (B > 0 with H = 0, i.e. a remanent curve).
    #[error("B-H table must start at H = 0, B = 0 (first row line {line}: H = {h}, B = {b})")]
    NotThroughOrigin {
        /// 1-based line number.
        line: usize,
        /// H (A/m).
        h: f64,
        /// B (T).
        b: f64,
    },
}

/// Errors of the FEM core (model checks, assembly, factorization, Newton).
#[derive(Debug, Error)]
pub enum FemError {
    /// The mesh arrays are inconsistent (lengths, indices).
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A triangle is degenerate or clockwise.
    #[error("element {element}: {reason}")]
    BadElement {
        /// Triangle index.
        element: usize,
        /// What is wrong (e.g. non-positive area).
        reason: String,
    },
    /// A boundary edge is not an edge of any triangle, or refers to an unknown tag.
    #[error("boundary edge {edge}: {reason}")]
    BadBoundaryEdge {
        /// Index into `Mesh2d::boundary_edges`.
        edge: usize,
        /// What is wrong.
        reason: String,
    },
    /// A mesh region has no specification in the problem.
    #[error("region '{region}' of the mesh has no material/source specification")]
    MissingRegion {
        /// Region name.
        region: String,
    },
    /// The problem names a region that the mesh does not have.
    #[error("{context}: unknown region '{region}' (mesh regions: {known})")]
    UnknownRegion {
        /// Region name.
        region: String,
        /// Where it was referenced (e.g. "circuit 'phase A'").
        context: String,
        /// Comma-separated list of the mesh's region names.
        known: String,
    },
    /// The problem names a boundary that the mesh does not have.
    #[error("unknown boundary '{boundary}' (mesh boundaries: {known})")]
    UnknownBoundary {
        /// Boundary name.
        boundary: String,
        /// Comma-separated list of the mesh's boundary names.
        known: String,
    },
    /// An unknown circuit name was used.
    #[error("unknown circuit '{0}'")]
    UnknownCircuit(String),
    /// A region's material or source parameters are invalid.
    #[error("region '{region}': {reason}")]
    InvalidRegion {
        /// Region name.
        region: String,
        /// What is wrong.
        reason: String,
    },
    /// A circuit is invalid (zero-area region, non-finite current...).
    #[error("circuit '{circuit}': {reason}")]
    InvalidCircuit {
        /// Circuit name.
        circuit: String,
        /// What is wrong.
        reason: String,
    },
    /// A B–H table error, with the region that uses it when known.
    #[error("B-H curve{}: {source}", region.as_ref().map(|r| format!(" of region '{r}'")).unwrap_or_default())]
    Bh {
        /// Region that uses the curve (if known).
        region: Option<String>,
        /// The table error.
        #[source]
        source: BhError,
    },
    /// An axisymmetric mesh has a node with r < 0.
    #[error("axisymmetric mesh: node {node} has r = {r} < 0")]
    NegativeRadius {
        /// Node index.
        node: usize,
        /// Its radius (m).
        r: f64,
    },
    /// A connected part of the mesh has no Dirichlet DOF (nor a link to one): the potential
    /// is undetermined there.
    #[error(
        "no Dirichlet condition reaches the part of the mesh containing region '{region}' \
         (element {element}): the potential is undetermined (add a Dirichlet boundary)"
    )]
    FloatingPotential {
        /// A region in the floating part.
        region: String,
        /// An element in the floating part.
        element: usize,
    },
    /// Invalid option value.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// All degrees of freedom are fixed by Dirichlet conditions (nothing to solve) — not an
    /// error for the solver, but reported when a factorization is requested.
    #[error("the problem has no free degrees of freedom")]
    NoFreeDofs,
    /// The sparse Cholesky factorization failed (matrix not positive definite: typically a
    /// floating potential — no Dirichlet condition — or a non-physical material).
    #[error("sparse Cholesky factorization failed: {0}")]
    Factorization(String),
    /// Out of memory or another solver-library failure.
    #[error("sparse solver: {0}")]
    Solver(String),
    /// A non-finite value appeared (NaN/inf in residual, solution or material law).
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// Newton–Raphson did not reach the requested residual.
    #[error(
        "Newton-Raphson did not converge in {iterations} iterations: relative residual {residual:.3e} \
         > tolerance {tolerance:.1e} (history: {})",
        fmt_hist(history)
    )]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Final relative residual.
        residual: f64,
        /// Requested tolerance.
        tolerance: f64,
        /// Relative residual after each iteration (entry 0 = initial guess).
        history: Vec<f64>,
    },
    /// A preconditioned conjugate-gradient solve of a linear (or Newton) system did not
    /// reach its tolerance within its iteration limit, or broke down.
    #[error(
        "conjugate gradients ({preconditioner}) did not converge in Newton step {newton_step}: \
         {iterations} iterations, relative residual {residual:.3e} > target {target:.1e}{}",
        if *breakdown { " (breakdown: the matrix or the preconditioner is not positive definite)" } else { "" }
    )]
    IterativeNotConverged {
        /// The preconditioner ("multigrid").
        preconditioner: &'static str,
        /// Newton step (1-based) whose system failed.
        newton_step: usize,
        /// CG iterations done.
        iterations: usize,
        /// Final `‖J δ + R‖ / ‖R‖`.
        residual: f64,
        /// Requested relative residual.
        target: f64,
        /// Whether CG stopped on a non-positive curvature.
        breakdown: bool,
    },
    /// Superposition of source cases was asked of a problem whose operator depends on the
    /// solution (a nonlinear material): its solutions do not add up.
    #[error(
        "{operation} needs a linear problem, but region '{region}' is nonlinear \
         (solve each source case by Newton instead)"
    )]
    NotLinear {
        /// What was asked (e.g. "superposition of applied-field cases").
        operation: String,
        /// A nonlinear region.
        region: String,
    },
    /// A superposition basis was used for a source it does not span (an applied-field
    /// component along an axis that has no basis solution) or with another solver.
    #[error("superposition basis: {0}")]
    SuperpositionBasis(String),
    /// A solution combined from basis solutions misses the tolerance (the basis solutions
    /// were accurate, but round-off of the combination grows with the ratio of the combined
    /// sources to the basis sources).
    #[error("superposed solution: relative residual {residual:.3e} > tolerance {tolerance:.1e}")]
    SuperpositionResidual {
        /// Relative residual of the combined solution.
        residual: f64,
        /// Tolerance the basis was solved to.
        tolerance: f64,
    },
}

fn fmt_hist(h: &[f64]) -> String {
    h.iter()
        .map(|v| format!("{v:.2e}"))
        .collect::<Vec<_>>()
        .join(", ")
}
