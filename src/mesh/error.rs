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
