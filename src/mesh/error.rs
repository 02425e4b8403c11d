//! Errors of geometry validation and meshing.

/// Why a geometry model could not be meshed. Every variant names the offending item
/// (point or curve index, region name, a location in m).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The model has no curves.
    #[error("the geometry has no curves")]
    NoCurves,
    /// The model has no region labels.
    #[error("the geometry has no region labels (seed points); nothing to mesh")]
    NoLabels,
    /// A point coordinate is NaN or infinite.
    #[error("point {index} has a non-finite coordinate ({x}, {y}) m")]
    NonFinitePoint {
        /// Point index.
        index: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// Two points of the model are (numerically) the same point.
    #[error("points {first} and {second} coincide at ({x}, {y}) m; use one point")]
    CoincidentPoints {
        /// First point index.
        first: usize,
        /// Second point index.
        second: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A curve refers to a point index that does not exist.
    #[error("curve {curve} refers to point {point}, but the model has only {count} points")]
    BadPointIndex {
        /// Curve index.
        curve: usize,
        /// The bad point index.
        point: usize,
        /// Number of points.
        count: usize,
    },
    /// A curve is degenerate (zero length, bad sweep angle, bad radius).
    #[error("curve {curve} is degenerate: {reason}")]
    DegenerateCurve {
        /// Curve index.
        curve: usize,
        /// What is wrong.
        reason: String,
    },
    /// A curve's boundary tag has no name.
    #[error("curve {curve} has boundary tag {tag}, but only {count} boundary names are given")]
    UnknownTag {
        /// Curve index.
        curve: usize,
        /// The tag.
        tag: u32,
        /// Number of boundary names.
        count: usize,
    },
    /// A point lies on the interior of a curve that is not split there (a T-junction).
    #[error(
        "point {point} at ({x}, {y}) m lies on curve {curve}, which is not split there; \
         split the curve at that point (two curves sharing it)"
    )]
    PointOnCurve {
        /// Point index.
        point: usize,
        /// Curve index.
        curve: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// Two curves cross away from a shared point.
    #[error(
        "curves {first} and {second} intersect at ({x}, {y}) m where they share no point; \
         split both at a common point there"
    )]
    CurvesIntersect {
        /// First curve index.
        first: usize,
        /// Second curve index.
        second: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// Two curves overlap along a piece of positive length.
    #[error("curves {first} and {second} overlap near ({x}, {y}) m")]
    CurvesOverlap {
        /// First curve index.
        first: usize,
        /// Second curve index.
        second: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// Two curves are so close that their discretizations cross.
    #[error(
        "curves {first} and {second} come too close near ({x}, {y}) m for their \
         discretization (the polygonal arcs cross); lower max_arc_angle_deg or the mesh size \
         there, or move the curves apart"
    )]
    CurvesTooClose {
        /// First curve index.
        first: usize,
        /// Second curve index.
        second: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A region's mesh size is not a positive finite number.
    #[error("region '{region}': mesh size {size} must be positive and finite")]
    BadMeshSize {
        /// Region (label) name.
        region: String,
        /// The given size (m).
        size: f64,
    },
    /// A label's seed point is not finite.
    #[error("region '{region}': seed point ({x}, {y}) m is not finite")]
    BadSeed {
        /// Region name.
        region: String,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A label's seed point lies exactly on a curve.
    #[error("label '{region}' at ({x}, {y}) m lies on curve {curve}; move it inside its region")]
    LabelOnCurve {
        /// Region name.
        region: String,
        /// Curve index.
        curve: usize,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A label's region is not closed: it is connected to the outside of the model.
    #[error(
        "label '{region}' at ({x}, {y}) m is not enclosed by closed curves: its region reaches \
         the outside of the model{hint}"
    )]
    UnclosedRegion {
        /// Region name.
        region: String,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
        /// Extra hint (curve ends not connected to anything), may be empty.
        hint: String,
    },
    /// Two labels lie in the same closed region.
    #[error(
        "labels '{first}' and '{second}' lie in the same closed region (overlapping labels: \
         the curve that should separate them is missing or not closed){hint}"
    )]
    OverlappingLabels {
        /// First label name.
        first: String,
        /// Second label name.
        second: String,
        /// Extra hint (curve ends not connected to anything), may be empty.
        hint: String,
    },
    /// A closed region has no label.
    #[error(
        "the closed region containing ({x}, {y}) m has no label; add a region label (seed \
         point) inside it, or a hole label if it must not be meshed"
    )]
    UnlabelledRegion {
        /// x of a point inside the region (m).
        x: f64,
        /// y (m).
        y: f64,
    },
    /// A meshing option is out of range.
    #[error("mesh option {name} = {value} is invalid: {reason}")]
    BadOption {
        /// Option name.
        name: &'static str,
        /// Given value.
        value: f64,
        /// Valid range.
        reason: &'static str,
    },
    /// Refinement would exceed the node limit.
    #[error(
        "the mesh would exceed {limit} nodes; raise MeshOptions::max_nodes or coarsen the \
         size field"
    )]
    TooManyNodes {
        /// The limit.
        limit: usize,
    },
    /// The sizes of a model call for more nodes than the limit (estimated before meshing).
    #[error(
        "region '{region}' (mesh_size = {mesh_size:e} m over {area_m2:e} m²) makes the mesh \
         need ≈ {estimated_nodes:.3e} nodes, more than the limit of {limit} \
         (MeshOptions::max_nodes; fluxmap sets it from the memory limit, --max-memory); \
         increase the regions' `mesh_size`"
    )]
    TooFine {
        /// The region contributing most nodes.
        region: String,
        /// Its mesh size (m).
        mesh_size: f64,
        /// Its area (m²).
        area_m2: f64,
        /// Estimated nodes of the whole mesh.
        estimated_nodes: f64,
        /// The limit.
        limit: usize,
    },
    /// A meridian mesh to revolve is not a valid (r, z) half-plane mesh.
    #[error("meridian mesh: {what}")]
    BadMeridian {
        /// What is wrong (names the node, triangle or edge).
        what: String,
    },
    /// A coaxial part has an invalid dimension or mesh size.
    #[error("part '{part}': {key} = {value} is invalid: {reason}")]
    BadPart {
        /// Part name.
        part: String,
        /// The parameter (`r_inner`, `r_outer`, `z_min`, `z_max`, `mesh_size`).
        key: &'static str,
        /// Its value (m).
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// A coaxial part's name is empty, repeated, reserved or contains the separator `|`.
    #[error("part {index} has an invalid name '{name}': {reason}")]
    BadPartName {
        /// Index of the part in the model.
        index: usize,
        /// The name.
        name: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// Two coaxial parts overlap (their meridian rectangles share interior points).
    #[error(
        "parts '{first}' and '{second}' overlap in r ∈ [{r_min}, {r_max}] m, z ∈ [{z_min},          {z_max}] m; parts may touch (equal faces) but not overlap"
    )]
    PartsOverlap {
        /// First part name.
        first: String,
        /// Second part name.
        second: String,
        /// Overlap box: smallest r (m).
        r_min: f64,
        /// Largest r (m).
        r_max: f64,
        /// Smallest z (m).
        z_min: f64,
        /// Largest z (m).
        z_max: f64,
    },
    /// Neighbouring coaxial parts have coordinates that nearly, but not exactly, coincide
    /// (a gap or step far below the mesh resolution).
    #[error(
        "parts '{first}' ({first_key} = {first_value}) and '{second}' ({second_key} = \
         {second_value}) nearly touch; make the values equal for touching parts, or move \
         them apart"
    )]
    PartsNearlyTouch {
        /// First part name.
        first: String,
        /// Its parameter.
        first_key: &'static str,
        /// Its value (m).
        first_value: f64,
        /// Second part name.
        second: String,
        /// Its parameter.
        second_key: &'static str,
        /// Its value (m).
        second_value: f64,
    },
    /// A coaxial part reaches too close to (or beyond) the outer sphere.
    #[error(
        "part '{part}' reaches {extent} m from the origin; outer_radius = {outer_radius} m          must be at least {min_ratio} times that"
    )]
    OuterTooClose {
        /// The part reaching farthest from the origin.
        part: String,
        /// Its largest distance from the origin (m).
        extent: f64,
        /// The outer sphere's radius (m).
        outer_radius: f64,
        /// Required ratio outer_radius / extent.
        min_ratio: f64,
    },
    /// An internal consistency failure (a bug, or input beyond floating-point resolution).
    #[error("internal meshing failure near ({x}, {y}) m: {what}")]
    Internal {
        /// What failed.
        what: String,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
    },
}
