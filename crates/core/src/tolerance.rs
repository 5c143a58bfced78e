//! Every tolerance of the pipeline lives here, named and documented, so that no stage grows
//! its own scattered epsilon (the centerline crate's duplicate-point threshold is the one
//! exception: that crate depends on nothing of ours). Geometry decisions that must be exact
//! (orientation, intersection) use the `robust` crate's adaptive predicates instead and need
//! no tolerance at all.

/// Tolerances, in millimetres unless said otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// A layer whose thickness at a ring is at or below this is treated as absent there: its
    /// inner and outer boundary vertices are merged into one, so the layer pinches to a knife
    /// edge instead of leaving a sliver of round-off thickness. 1e-9 mm is far below any
    /// physical thickness and far above the round-off of radii of order 10 mm (about 2e-15).
    pub zero_thickness: f64,
    /// The fold check requires `curvature * offset < 1 - fold_margin` everywhere, so that a
    /// sweep that merely touches its own envelope is rejected too.
    pub fold_margin: f64,
    /// An area file covers the centerline when its normalised first length is at or below this
    /// fraction of the centerline length; a smaller gap at the start is filled with the first
    /// row's area (with a warning). AneuPy's own sample lumen profile starts 0.37% in.
    pub coverage: f64,
    /// Mesh booleans (the `csg` crate), relative to the inputs' size (their largest absolute
    /// coordinate), so it is dimensionless: a vertex of one input this close to a plane, an edge
    /// line or a vertex of the other is treated as lying on it, and constructed intersection
    /// points that round this close to another point of the same triangle are merged. Faces
    /// that coincide but were rotated or translated separately from their exact positions are
    /// then coincident for the boolean, as exactly coplanar ones are. 1e-12 is about 4500 ulps
    /// of a coordinate, far above the few ulps a rigid motion or a construction moves a point,
    /// and for models of order 100 mm it is 1e-10 mm, far below any feature worth keeping.
    pub boolean_snap: f64,
    /// A 3D contour (a segmentation's) must lie in its section plane, the plane perpendicular
    /// to the centerline at its station, to within this fraction of its largest radius: its
    /// points are projected into that plane, and a contour tilted further would be distorted
    /// by the projection rather than lofted as given. 2% is a tenth of a millimetre on a 5 mm
    /// neck, about a segmentation's voxel.
    pub contour_plane: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances { zero_thickness: 1e-9, fold_margin: 1e-6, coverage: 0.02, boolean_snap: 1e-12, contour_plane: 0.02 }
    }
}
