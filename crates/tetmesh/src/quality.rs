//! Element quality: shape measures of single cells, and a per-region summary of a `VolumeMesh`
//! that a report can print and a test can assert on.
//!
//! The measures are the usual ones, each scaled so that the ideal element scores a fixed value
//! and a degenerate one 0:
//!
//! - tets: the six interior dihedral angles (a sliver has one near 0 even when all its edges and
//!   faces look fine, which is why angles and not edge ratios are reported) and the radius ratio
//!   `3 r / R` (1 for the regular tet);
//! - hexahedra and wedges: the scaled Jacobian, the smallest corner Jacobian with the corner's
//!   edges normalised to unit length (1 for a cube or an equilateral right prism, negative for
//!   an inverted corner).
//!
//! The tet measures do not depend on orientation: a mirrored (inverted) tet has the same angles
//! and radius ratio as the original. Inversion shows up in the signed volume instead, which the
//! summary reports as `RegionQuality::min_volume`.
//!
//! `quality` is parallel but deterministic: every per-cell value is a pure function of the
//! cell's nodes and is computed in parallel into a `Vec` in cell order, and everything that
//! combines cells (sums, minima, sorting for quantiles) then runs sequentially in that order. A
//! parallel floating-point reduction would not do: rayon splits work according to the number of
//! threads, and summation order changes the last bits of a sum.

use crate::error::MeshError;
use aneumesh_core::volume::{CellBlock, CellKind, VolumeMesh};
use glam::DVec3;
use rayon::prelude::*;

/// The six tet edges as `[i, j, k, l]`: the edge runs from node `i` to node `j`, and `k`, `l`
/// are the other two nodes, so the faces `i-j-k` and `i-j-l` meet at the edge. The order is the
/// order of `tet_dihedral_angles`' result: edges 01, 02, 03, 12, 13, 23.
const TET_EDGES: [[usize; 4]; 6] = [[0, 1, 2, 3], [0, 2, 1, 3], [0, 3, 1, 2], [1, 2, 0, 3], [1, 3, 0, 2], [2, 3, 0, 1]];

/// Hex corners as `[c, a, b, d]`: corner `c` with its three edges `c-a`, `c-b`, `c-d` in
/// right-handed order (for the unit cube in `CellKind::Hex8` order each triple is a rotation
/// of `x, y, z`). On the bottom face the edges are (next, previous, up) around the face, on the
/// top face (previous, next, down), because seen from outside the top runs the other way round.
const HEX_CORNERS: [[usize; 4]; 8] =
    [[0, 1, 3, 4], [1, 2, 0, 5], [2, 3, 1, 6], [3, 0, 2, 7], [4, 7, 5, 0], [5, 4, 6, 1], [6, 5, 7, 2], [7, 6, 4, 3]];

/// Wedge corners as `[c, a, b, d]`, by the same rule as `HEX_CORNERS`.
const WEDGE_CORNERS: [[usize; 4]; 6] =
    [[0, 1, 2, 3], [1, 2, 0, 4], [2, 0, 1, 5], [3, 5, 4, 0], [4, 3, 5, 1], [5, 4, 3, 2]];

/// The interior dihedral angles of a tet in degrees, in `[0, 180]`, at edges 01, 02, 03, 12,
/// 13, 23 (in that order).
///
/// At edge `e = p_j - p_i` the angle is the one between the two face normals `e x (p_k - p_i)`
/// and `e x (p_l - p_i)`, which equals the angle between the two faces' half-planes since both
/// normals are the in-plane directions towards `k` and `l` turned by the same quarter turn about
/// `e`. It is taken with `atan2(|n_k x n_l|, n_k . n_l)` rather than `acos` of a normalised dot
/// product: `acos` loses half the digits near 0 and 180 degrees, which is exactly where slivers
/// live. The result does not depend on orientation. A zero-length edge gives 0 at that edge.
pub fn tet_dihedral_angles(p: [DVec3; 4]) -> [f64; 6] {
    TET_EDGES.map(|[i, j, k, l]| {
        let e = p[j] - p[i];
        let nk = e.cross(p[k] - p[i]);
        let nl = e.cross(p[l] - p[i]);
        nk.cross(nl).length().atan2(nk.dot(nl)).to_degrees()
    })
}

/// The smallest of `tet_dihedral_angles`, in degrees.
pub fn tet_min_dihedral(p: [DVec3; 4]) -> f64 {
    tet_dihedral_angles(p).into_iter().fold(f64::INFINITY, nan_min)
}

/// The radius ratio `3 r / R` (inradius over circumradius, scaled by the regular tet's 1/3):
/// 1 for the regular tet, smaller for every other shape, 0 for a degenerate one (including all
/// four points coincident). Independent of orientation.
///
/// With `a, b, c` the edges from node 0 and `d = det(a, b, c) = 6 V`, the inradius is
/// `r = 3 V / A = d / (2 A)` (A the total face area) and the circumcentre, relative to node 0,
/// is `n / (2 d)` with `n = |a|^2 (b x c) + |b|^2 (c x a) + |c|^2 (a x b)`, so
/// `3 r / R = 6 d^2 / (2 A |n|)`. This needs no division by the volume, so it stays finite and
/// tends to 0 as the tet flattens.
pub fn tet_radius_ratio(p: [DVec3; 4]) -> f64 {
    let a = p[1] - p[0];
    let b = p[2] - p[0];
    let c = p[3] - p[0];
    let d = a.cross(b).dot(c);
    let n = a.length_squared() * b.cross(c) + b.length_squared() * c.cross(a) + c.length_squared() * a.cross(b);
    let twice_area =
        a.cross(b).length() + b.cross(c).length() + c.cross(a).length() + (p[2] - p[1]).cross(p[3] - p[1]).length();
    let denominator = twice_area * n.length();
    if denominator == 0.0 {
        return 0.0;
    }
    6.0 * d * d / denominator
}

/// The scaled Jacobian of a trilinear hex (`CellKind::Hex8` node order): the minimum over the
/// 8 corners of `det(e1, e2, e3) / (|e1| |e2| |e3|)`, with the corner's three edges in
/// right-handed order. 1 for any rectangular box, below 1 for every other shape (Hadamard's
/// inequality), negative when a corner is inverted, -1 for a box with top and bottom swapped.
/// A corner with a zero-length edge scores 0.
///
/// This is the Verdict library's corner definition. Verdict also evaluates the Jacobian at the
/// centre (its "principal axes"); that is left out here, as the brief for this module defines
/// the measure over the corners only.
pub fn hex_scaled_jacobian(p: [DVec3; 8]) -> f64 {
    HEX_CORNERS.iter().map(|&corner| corner_scaled_det(&p, corner)).fold(f64::INFINITY, nan_min)
}

/// The scaled Jacobian of a linear wedge (`CellKind::Wedge6`, Gmsh node order): the minimum
/// over the 6 corners of `det(e1, e2, e3) / (|e1| |e2| |e3|)`, with the corner's edges in
/// right-handed order, multiplied by `2 / sqrt(3)`.
///
/// Normalisation: at a corner of a right prism the unscaled value is the sine of the base
/// triangle's angle there, so an equilateral base scores `sin 60 = sqrt(3) / 2` at every
/// corner; the factor `2 / sqrt(3)` (Verdict's) makes that right equilateral prism score 1. A
/// single corner may then exceed 1 (up to `2 / sqrt(3)` at a right angle), but the minimum
/// cannot: each corner's value is at most the sine of its base angle, and the smallest angle
/// of the bottom triangle is at most 60 degrees. Negative when a corner is inverted.
pub fn wedge_scaled_jacobian(p: [DVec3; 6]) -> f64 {
    let min = WEDGE_CORNERS.iter().map(|&corner| corner_scaled_det(&p, corner)).fold(f64::INFINITY, nan_min);
    min * (2.0 / 3f64.sqrt())
}

/// `det(e1, e2, e3) / (|e1| |e2| |e3|)` at one corner, 0 when an edge has zero length (the
/// corner is collapsed, and 0/0 would poison the minimum).
fn corner_scaled_det(p: &[DVec3], [c, a, b, d]: [usize; 4]) -> f64 {
    let e1 = p[a] - p[c];
    let e2 = p[b] - p[c];
    let e3 = p[d] - p[c];
    let lengths = e1.length() * e2.length() * e3.length();
    if lengths == 0.0 {
        return 0.0;
    }
    e1.cross(e2).dot(e3) / lengths
}

/// The minimum of two values that, unlike `f64::min`, passes a NaN on: a cell with NaN
/// coordinates must not vanish from a minimum.
fn nan_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

/// The two Gauss-Legendre points on [0, 1]; each has weight 1/2.
fn gauss2() -> [f64; 2] {
    let h = 0.5 / 3f64.sqrt();
    [0.5 - h, 0.5 + h]
}

/// The Jacobian determinant of the trilinear hex map at `(s, t, u)` in [0, 1]^3, with node 0 at
/// the origin of the parameter cube, node 1 at `s = 1`, node 3 at `t = 1`, node 4 at `u = 1`.
fn hex_jacobian(p: &[DVec3; 8], s: f64, t: f64, u: f64) -> f64 {
    let ds = (1.0 - t) * (1.0 - u) * (p[1] - p[0])
        + t * (1.0 - u) * (p[2] - p[3])
        + (1.0 - t) * u * (p[5] - p[4])
        + t * u * (p[6] - p[7]);
    let dt = (1.0 - s) * (1.0 - u) * (p[3] - p[0])
        + s * (1.0 - u) * (p[2] - p[1])
        + (1.0 - s) * u * (p[7] - p[4])
        + s * u * (p[6] - p[5]);
    let du = (1.0 - s) * (1.0 - t) * (p[4] - p[0])
        + s * (1.0 - t) * (p[5] - p[1])
        + s * t * (p[6] - p[2])
        + (1.0 - s) * t * (p[7] - p[3]);
    ds.cross(dt).dot(du)
}

/// The Jacobian determinant of the linear wedge map at `(s, t, u)`: `(s, t)` barycentric-style
/// in the base triangle (node 1 at `s = 1`, node 2 at `t = 1`), `u` from the bottom to the top.
fn wedge_jacobian(p: &[DVec3; 6], s: f64, t: f64, u: f64) -> f64 {
    let ds = (1.0 - u) * (p[1] - p[0]) + u * (p[4] - p[3]);
    let dt = (1.0 - u) * (p[2] - p[0]) + u * (p[5] - p[3]);
    let du = (1.0 - s - t) * (p[3] - p[0]) + s * (p[4] - p[1]) + t * (p[5] - p[2]);
    ds.cross(dt).dot(du)
}

/// The exact signed volume of the trilinear hex (the solid bounded by its bilinear faces).
///
/// Each column of the Jacobian matrix is constant in its own parameter and bilinear in the
/// other two, so the determinant has degree at most 2 in each parameter and the 2-point
/// Gauss-Legendre rule per axis integrates it exactly. For a hex with planar faces this is the
/// polyhedron's volume; for a warped one it does not depend on a choice of diagonals, which a
/// split into tets would.
fn hex_volume(p: &[DVec3; 8]) -> f64 {
    let g = gauss2();
    let mut v = 0.0;
    for s in g {
        for t in g {
            for u in g {
                v += hex_jacobian(p, s, t, u);
            }
        }
    }
    v / 8.0
}

/// The exact signed volume of the linear wedge. The Jacobian is linear in the base parameters
/// (only the vertical column depends on them) and quadratic in the height, so the triangle's
/// centroid rule (weight: the area 1/2) times 2-point Gauss in the height is exact.
fn wedge_volume(p: &[DVec3; 6]) -> f64 {
    let c = 1.0 / 3.0;
    let [u0, u1] = gauss2();
    0.25 * (wedge_jacobian(p, c, c, u0) + wedge_jacobian(p, c, c, u1))
}

/// The signed volume of one cell: exact for Tet4, Hex8 and Wedge6; for Tet10 the volume of the
/// straight-sided tet of its four corners (mid-edge nodes are ignored, so a curved quadratic
/// tet is measured as its linear parent, the same tet its shape measures describe).
fn cell_volume(kind: CellKind, p: &[DVec3]) -> f64 {
    match kind {
        CellKind::Tet4 | CellKind::Tet10 => aneumesh_core::volume::tet_volume([p[0], p[1], p[2], p[3]]),
        CellKind::Hex8 => hex_volume(&first::<8>(p)),
        CellKind::Wedge6 => wedge_volume(&first::<6>(p)),
    }
}

fn first<const N: usize>(p: &[DVec3]) -> [DVec3; N] {
    std::array::from_fn(|i| p[i])
}

/// Thresholds below which a cell counts as poor (strictly below; a NaN value counts as poor).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// Degrees, compared with each tet's smallest dihedral angle.
    pub min_dihedral_deg: f64,
    /// Compared with each tet's radius ratio `3 r / R`.
    pub min_radius_ratio: f64,
    /// Compared with each hex's and wedge's scaled Jacobian.
    pub min_scaled_jacobian: f64,
}

impl Default for Thresholds {
    /// 10 degrees, 0.05 and 0.2: common "needs attention" limits for finite-element tets and
    /// hexes; a tet under 10 degrees or a scaled Jacobian under 0.2 typically hurts a solver's
    /// conditioning long before it fails outright.
    fn default() -> Self {
        Thresholds { min_dihedral_deg: 10.0, min_radius_ratio: 0.05, min_scaled_jacobian: 0.2 }
    }
}

/// The quality summary of one region.
///
/// Tet statistics (`tets` and the dihedral and radius-ratio fields) cover Tet4 and Tet10 cells,
/// measured on their four corners. Quantiles use the nearest-rank definition: the `q`-quantile
/// of `n` sorted values is the value at 1-based rank `ceil(q n)` (at least 1), so it is always
/// one of the values, `q05` is the value that at least 5% of cells are at or below, and the
/// median of an even count is the lower middle value. Values are sorted with `f64::total_cmp`.
///
/// A field over tets is `f64::NAN` when the region has no tets (`tets == 0`), and likewise
/// `min_scaled_jacobian` when `hexes_wedges == 0`; the counts are then 0. No other field is
/// ever NaN unless a node coordinate is.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionQuality {
    /// `Region::id()`.
    pub region: u32,
    /// Cells of every kind.
    pub cells: usize,
    /// Sum of signed cell volumes (mm^3): exact for Tet4, Hex8 (trilinear) and Wedge6, the
    /// straight-sided corner tet for Tet10.
    pub volume: f64,
    /// The smallest signed cell volume; negative when some cell is inverted.
    pub min_volume: f64,
    /// Tet4 and Tet10 cells.
    pub tets: usize,
    /// Over the tets' smallest dihedral angles, in degrees.
    pub min_dihedral: f64,
    pub dihedral_q01: f64,
    pub dihedral_q05: f64,
    pub dihedral_median: f64,
    /// Over the tets' radius ratios.
    pub min_radius_ratio: f64,
    pub radius_ratio_q01: f64,
    pub radius_ratio_median: f64,
    /// Tets whose smallest dihedral angle is below `Thresholds::min_dihedral_deg`.
    pub below_dihedral: usize,
    /// Tets whose radius ratio is below `Thresholds::min_radius_ratio`.
    pub below_radius_ratio: usize,
    /// Hex8 and Wedge6 cells.
    pub hexes_wedges: usize,
    pub min_scaled_jacobian: f64,
    /// Hexes and wedges whose scaled Jacobian is below `Thresholds::min_scaled_jacobian`.
    pub below_scaled_jacobian: usize,
}

/// What one cell contributes to its region's summary.
#[derive(Clone, Copy, Debug)]
struct CellMeasure {
    volume: f64,
    shape: Shape,
}

#[derive(Clone, Copy, Debug)]
enum Shape {
    Tet { min_dihedral: f64, radius_ratio: f64 },
    HexWedge { scaled_jacobian: f64 },
}

fn measure(kind: CellKind, p: &[DVec3]) -> CellMeasure {
    let volume = cell_volume(kind, p);
    let shape = match kind {
        CellKind::Tet4 | CellKind::Tet10 => {
            let corners = first::<4>(p);
            Shape::Tet { min_dihedral: tet_min_dihedral(corners), radius_ratio: tet_radius_ratio(corners) }
        }
        CellKind::Hex8 => Shape::HexWedge { scaled_jacobian: hex_scaled_jacobian(first::<8>(p)) },
        CellKind::Wedge6 => Shape::HexWedge { scaled_jacobian: wedge_scaled_jacobian(first::<6>(p)) },
    };
    CellMeasure { volume, shape }
}

/// Applies `f` to every cell of `block` in parallel, returning the results in cell order.
/// Requires [`check_blocks`] to have passed.
fn per_cell<T: Send>(m: &VolumeMesh, block: &CellBlock, f: impl Fn(CellKind, &[DVec3]) -> T + Sync + Send) -> Vec<T> {
    let npc = block.kind.nodes();
    block
        .conn
        .par_chunks_exact(npc)
        .map(|cell| {
            // Tet10 is the largest kind; only the first `npc` entries are used.
            let mut p = [DVec3::ZERO; 10];
            for (slot, &node) in p.iter_mut().zip(cell) {
                *slot = m.nodes[node as usize];
            }
            f(block.kind, &p[..npc])
        })
        .collect()
}

/// A region's values while the cells are being gathered.
struct Accumulator {
    cells: usize,
    volume: f64,
    min_volume: f64,
    dihedrals: Vec<f64>,
    radius_ratios: Vec<f64>,
    below_dihedral: usize,
    below_radius_ratio: usize,
    hexes_wedges: usize,
    min_scaled_jacobian: f64,
    below_scaled_jacobian: usize,
}

impl Accumulator {
    fn new() -> Self {
        Accumulator {
            cells: 0,
            volume: 0.0,
            min_volume: f64::INFINITY,
            dihedrals: Vec::new(),
            radius_ratios: Vec::new(),
            below_dihedral: 0,
            below_radius_ratio: 0,
            hexes_wedges: 0,
            min_scaled_jacobian: f64::INFINITY,
            below_scaled_jacobian: 0,
        }
    }

    fn add(&mut self, c: &CellMeasure, t: &Thresholds) {
        self.cells += 1;
        self.volume += c.volume;
        self.min_volume = nan_min(self.min_volume, c.volume);
        match c.shape {
            Shape::Tet { min_dihedral, radius_ratio } => {
                self.dihedrals.push(min_dihedral);
                self.radius_ratios.push(radius_ratio);
                self.below_dihedral += usize::from(below(min_dihedral, t.min_dihedral_deg));
                self.below_radius_ratio += usize::from(below(radius_ratio, t.min_radius_ratio));
            }
            Shape::HexWedge { scaled_jacobian } => {
                self.hexes_wedges += 1;
                self.min_scaled_jacobian = nan_min(self.min_scaled_jacobian, scaled_jacobian);
                self.below_scaled_jacobian += usize::from(below(scaled_jacobian, t.min_scaled_jacobian));
            }
        }
    }

    fn finish(mut self, region: u32) -> RegionQuality {
        let min_dihedral = min_or_nan(&self.dihedrals);
        let min_radius_ratio = min_or_nan(&self.radius_ratios);
        self.dihedrals.sort_unstable_by(f64::total_cmp);
        self.radius_ratios.sort_unstable_by(f64::total_cmp);
        let tets = self.dihedrals.len();
        RegionQuality {
            region,
            cells: self.cells,
            volume: self.volume,
            min_volume: self.min_volume,
            tets,
            min_dihedral,
            dihedral_q01: nearest_rank(&self.dihedrals, 1),
            dihedral_q05: nearest_rank(&self.dihedrals, 5),
            dihedral_median: nearest_rank(&self.dihedrals, 50),
            min_radius_ratio,
            radius_ratio_q01: nearest_rank(&self.radius_ratios, 1),
            radius_ratio_median: nearest_rank(&self.radius_ratios, 50),
            below_dihedral: self.below_dihedral,
            below_radius_ratio: self.below_radius_ratio,
            hexes_wedges: self.hexes_wedges,
            min_scaled_jacobian: if self.hexes_wedges == 0 { f64::NAN } else { self.min_scaled_jacobian },
            below_scaled_jacobian: self.below_scaled_jacobian,
        }
    }
}

/// Strictly below the threshold, or NaN: a cell whose measure cannot be computed is poor.
fn below(value: f64, threshold: f64) -> bool {
    value.is_nan() || value < threshold
}

fn min_or_nan(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().copied().fold(f64::INFINITY, nan_min)
}

/// The nearest-rank `percent`-th percentile of sorted values: the value at 1-based rank
/// `ceil(percent * n / 100)`, at least 1; NaN for no values. Integer arithmetic keeps the rank
/// exact (`0.01 * n` in floating point can land just above an integer and skip a rank).
fn nearest_rank(sorted: &[f64], percent: usize) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (sorted.len() * percent).div_ceil(100).max(1);
    sorted[rank - 1]
}

/// Every cell block has `kind.nodes()` connectivity entries per cell and node ids in range: a
/// length mismatch would silently shift every later cell onto the wrong nodes.
fn check_blocks(m: &VolumeMesh) -> Result<(), MeshError> {
    for (i, block) in m.cells.iter().enumerate() {
        let npc = block.kind.nodes();
        if block.conn.len() != npc * block.region.len() {
            return Err(MeshError::InvalidMesh {
                reason: format!(
                    "cell block {i} ({:?}) has {} connectivity entries for {} cells; it needs {npc} per cell",
                    block.kind,
                    block.conn.len(),
                    block.region.len()
                ),
            });
        }
        if let Some(&v) = block.conn.iter().find(|&&v| v as usize >= m.nodes.len()) {
            return Err(MeshError::InvalidMesh {
                reason: format!("cell block {i} refers to node {v}, but the mesh has {} nodes", m.nodes.len()),
            });
        }
    }
    Ok(())
}

/// The quality summary of every region present in `m`, in ascending region id.
///
/// Tet10 cells are measured on their four corner nodes. Runs in parallel with rayon and gives
/// the same result, bit for bit, on any number of threads (see the module documentation).
///
/// Refuses (`MeshError::InvalidMesh`) a block whose connectivity length is not `kind.nodes()`
/// times its cell count, or a node id out of range.
pub fn quality(m: &VolumeMesh, t: &Thresholds) -> Result<Vec<RegionQuality>, MeshError> {
    check_blocks(m)?;
    let regions = m.region_ids();
    let mut acc: Vec<Accumulator> = regions.iter().map(|_| Accumulator::new()).collect();
    for block in &m.cells {
        let measures = per_cell(m, block, measure);
        // Sequential, in cell order: this is what makes sums independent of the thread count.
        for (c, r) in measures.iter().zip(&block.region) {
            let i = regions.binary_search(r).expect("region_ids lists every cell's region");
            acc[i].add(c, t);
        }
    }
    Ok(regions.iter().zip(acc).map(|(&r, a)| a.finish(r)).collect())
}

/// The sum of all signed cell volumes (mm^3), with the volume conventions of
/// `RegionQuality::volume`. Summed sequentially in block and cell order, so the result does
/// not depend on the thread count. Refuses what [`quality`] refuses.
pub fn total_volume(m: &VolumeMesh) -> Result<f64, MeshError> {
    check_blocks(m)?;
    let mut v = 0.0;
    for block in &m.cells {
        for c in per_cell(m, block, cell_volume) {
            v += c;
        }
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat3, DQuat};

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    macro_rules! assert_close {
        ($a:expr, $b:expr, $tol:expr) => {{
            let (a, b, tol): (f64, f64, f64) = ($a, $b, $tol);
            assert!(close(a, b, tol), "{} = {a}, expected {b} (tolerance {tol})", stringify!($a));
        }};
    }

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    /// A small deterministic generator (SplitMix64), so the tests need no `rand` dependency.
    struct Rng(u64);

    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        /// Uniform in [lo, hi).
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
        }
        fn vec(&mut self, r: f64) -> DVec3 {
            v(self.range(-r, r), self.range(-r, r), self.range(-r, r))
        }
    }

    fn tet_vol(p: [DVec3; 4]) -> f64 {
        aneumesh_core::volume::tet_volume(p)
    }

    /// Regular tet with edge 2 sqrt 2, positively oriented.
    fn regular_tet() -> [DVec3; 4] {
        [v(1.0, 1.0, 1.0), v(-1.0, 1.0, -1.0), v(1.0, -1.0, -1.0), v(-1.0, -1.0, 1.0)]
    }

    /// The corner of the unit cube at the origin.
    fn right_tet() -> [DVec3; 4] {
        [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]
    }

    /// The four corners of the unit square, alternately lifted by `h`: a sliver.
    fn sliver(h: f64) -> [DVec3; 4] {
        [v(0.0, 0.0, 0.0), v(1.0, 0.0, h), v(1.0, 1.0, 0.0), v(0.0, 1.0, h)]
    }

    /// The Kuhn (path) tet of the unit cube, one of the six of its split along the diagonal.
    fn kuhn_tet() -> [DVec3; 4] {
        [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, 1.0, 0.0), v(1.0, 1.0, 1.0)]
    }

    fn unit_cube() -> [DVec3; 8] {
        [
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(1.0, 1.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.0, 0.0, 1.0),
            v(1.0, 0.0, 1.0),
            v(1.0, 1.0, 1.0),
            v(0.0, 1.0, 1.0),
        ]
    }

    /// Right prism of height `h` over the equilateral triangle with unit edges.
    fn equilateral_wedge(h: f64) -> [DVec3; 6] {
        let s = 3f64.sqrt() / 2.0;
        [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.5, s, 0.0), v(0.0, 0.0, h), v(1.0, 0.0, h), v(0.5, s, h)]
    }

    fn acos_third_deg() -> f64 {
        (1.0f64 / 3.0).acos().to_degrees()
    }

    #[test]
    fn test_fixtures_are_positively_oriented() {
        assert!(tet_vol(regular_tet()) > 0.0);
        assert!(tet_vol(right_tet()) > 0.0);
        assert!(tet_vol(sliver(0.01)) > 0.0);
        assert!(tet_vol(kuhn_tet()) > 0.0);
    }

    #[test]
    fn regular_tet_has_all_dihedrals_acos_third_and_radius_ratio_one() {
        for a in tet_dihedral_angles(regular_tet()) {
            assert_close!(a, acos_third_deg(), 1e-12);
        }
        assert_close!(acos_third_deg(), 70.528_779_365_509_3, 1e-10);
        assert_close!(tet_min_dihedral(regular_tet()), acos_third_deg(), 1e-12);
        assert_close!(tet_radius_ratio(regular_tet()), 1.0, 1e-14);
    }

    #[test]
    fn right_corner_tet_has_three_right_angles_and_three_of_54_7() {
        let a = tet_dihedral_angles(right_tet());
        let slanted = (1.0 / 3f64.sqrt()).acos().to_degrees();
        assert_close!(slanted, 54.735_610_317_245_3, 1e-10);
        // Edges 01, 02, 03 meet at the right corner; 12, 13, 23 lie on the slanted face.
        let expected = [90.0, 90.0, 90.0, slanted, slanted, slanted];
        for (got, want) in a.iter().zip(expected) {
            assert_close!(*got, want, 1e-12);
        }
        assert_close!(tet_min_dihedral(right_tet()), slanted, 1e-12);
        // r = 1 / (3 + sqrt 3), R = sqrt(3) / 2, hence 3 r / R = sqrt(3) - 1.
        assert_close!(tet_radius_ratio(right_tet()), 3f64.sqrt() - 1.0, 1e-14);
    }

    #[test]
    fn kuhn_tet_has_angles_45_90_60_90_90_45() {
        let a = tet_dihedral_angles(kuhn_tet());
        for (got, want) in a.iter().zip([45.0, 90.0, 60.0, 90.0, 90.0, 45.0]) {
            assert_close!(*got, want, 1e-12);
        }
        // Faces 1/2, 1/2, sqrt(2)/2, sqrt(2)/2; V = 1/6; R = sqrt(3)/2 (the cube's circumsphere).
        assert_close!(tet_radius_ratio(kuhn_tet()), 3f64.sqrt() * (2f64.sqrt() - 1.0), 1e-14);
    }

    #[test]
    fn sliver_has_min_dihedral_and_radius_ratio_vanishing_linearly() {
        let (a1, a2) = (tet_min_dihedral(sliver(1e-3)), tet_min_dihedral(sliver(5e-4)));
        assert!(a1 > 0.0 && a1 < 0.5, "min dihedral {a1}");
        // Both measures are first order in the lift: halving it halves them.
        assert_close!(a1 / a2, 2.0, 1e-3);
        // The two diagonals are edges where the faces fold almost flat: near 180 degrees.
        let max = tet_dihedral_angles(sliver(1e-3)).into_iter().fold(0.0, f64::max);
        assert!(max > 179.5, "max dihedral {max}");
        let (r1, r2) = (tet_radius_ratio(sliver(1e-3)), tet_radius_ratio(sliver(5e-4)));
        assert!(r1 > 0.0 && r1 < 0.01, "radius ratio {r1}");
        assert_close!(r1 / r2, 2.0, 1e-3);
        // Exactly flat: both measures are exactly 0, not NaN.
        assert_eq!(tet_radius_ratio(sliver(0.0)), 0.0);
        assert_eq!(tet_min_dihedral(sliver(0.0)), 0.0);
    }

    #[test]
    fn fully_degenerate_tets_give_zero_not_nan() {
        assert_eq!(tet_radius_ratio([DVec3::ONE; 4]), 0.0);
        assert_eq!(tet_min_dihedral([DVec3::ONE; 4]), 0.0);
        let collinear = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(3.0, 0.0, 0.0)];
        assert_eq!(tet_radius_ratio(collinear), 0.0);
    }

    #[test]
    fn inverted_tet_has_the_same_shape_measures_and_negative_volume() {
        let p = right_tet();
        let inverted = [p[0], p[2], p[1], p[3]];
        assert!(tet_vol(inverted) < 0.0);
        let mut a = tet_dihedral_angles(p);
        let mut b = tet_dihedral_angles(inverted);
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        for (x, y) in a.iter().zip(b) {
            assert_close!(*x, y, 1e-12);
        }
        assert_close!(tet_radius_ratio(inverted), tet_radius_ratio(p), 1e-15);
    }

    /// Dihedral angles from outward unit face normals (`180 - angle between them`), and the
    /// radius ratio from the circumcentre solved as a linear system: independent routes to the
    /// same numbers.
    fn oracle(p: [DVec3; 4]) -> ([f64; 6], f64) {
        let outward = |m: usize| {
            let f: Vec<usize> = (0..4).filter(|&i| i != m).collect();
            let n = (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]).normalize();
            if n.dot(p[m] - p[f[0]]) > 0.0 {
                -n
            } else {
                n
            }
        };
        let angles = TET_EDGES.map(|[_, _, k, l]| {
            // The faces through edge i-j are the ones opposite l and opposite k.
            180.0 - outward(k).dot(outward(l)).clamp(-1.0, 1.0).acos().to_degrees()
        });
        let a = DMat3::from_cols(p[1] - p[0], p[2] - p[0], p[3] - p[0]).transpose();
        let rhs =
            0.5 * v((p[1] - p[0]).length_squared(), (p[2] - p[0]).length_squared(), (p[3] - p[0]).length_squared());
        let circumradius = (a.inverse() * rhs).length();
        let area: f64 = (0..4)
            .map(|m| {
                let f: Vec<usize> = (0..4).filter(|&i| i != m).collect();
                0.5 * (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]).length()
            })
            .sum();
        let inradius = 3.0 * tet_vol(p).abs() / area;
        (angles, 3.0 * inradius / circumradius)
    }

    #[test]
    fn random_tets_agree_with_an_independent_computation() {
        let mut rng = Rng(7);
        for _ in 0..500 {
            let p = [rng.vec(1.0), rng.vec(1.0), rng.vec(1.0), rng.vec(1.0)];
            // Skip near-flat draws, where the oracle's acos and inverse lose the digits.
            if tet_radius_ratio(p) < 0.05 {
                continue;
            }
            let (angles, ratio) = oracle(p);
            for (got, want) in tet_dihedral_angles(p).iter().zip(angles) {
                assert_close!(*got, want, 1e-7);
            }
            assert_close!(tet_radius_ratio(p), ratio, 1e-9);
            let r = tet_radius_ratio(p);
            assert!(r <= 1.0 + 1e-12, "radius ratio {r} above the regular tet's");
        }
    }

    #[test]
    fn tet_measures_are_invariant_under_similarity_and_even_permutation() {
        let mut rng = Rng(11);
        for _ in 0..100 {
            let p = [rng.vec(1.0), rng.vec(1.0), rng.vec(1.0), rng.vec(1.0)];
            let q = DQuat::from_axis_angle(rng.vec(1.0).normalize(), rng.range(0.0, 6.0));
            let (scale, shift) = (rng.range(0.1, 100.0), rng.vec(50.0));
            let moved = p.map(|x| q * x * scale + shift);
            // The even permutation (1 2 3) maps edges 01->02, 02->03, 03->01, 12->23, 13->12, 23->13.
            let permuted = [p[0], p[3], p[1], p[2]];
            let a = tet_dihedral_angles(p);
            let b = tet_dihedral_angles(moved);
            let c = tet_dihedral_angles(permuted);
            for e in 0..6 {
                assert_close!(a[e], b[e], 1e-8);
            }
            let map = [1, 2, 0, 5, 3, 4];
            for e in 0..6 {
                assert_close!(a[e], c[map[e]], 1e-9);
            }
            let r = tet_radius_ratio(p);
            assert_close!(tet_radius_ratio(moved), r, 1e-9 * r.max(1e-3));
            assert_close!(tet_radius_ratio(permuted), r, 1e-12);
        }
    }

    #[test]
    fn cube_and_boxes_have_scaled_jacobian_one() {
        assert_eq!(hex_scaled_jacobian(unit_cube()), 1.0);
        let boxed = unit_cube().map(|p| p * v(1.0, 2.0, 30.0) + v(5.0, -3.0, 2.0));
        assert_close!(hex_scaled_jacobian(boxed), 1.0, 1e-14);
        let q = DQuat::from_axis_angle(v(1.0, 2.0, 3.0).normalize(), 0.7);
        let rotated = boxed.map(|p| q * p);
        assert_close!(hex_scaled_jacobian(rotated), 1.0, 1e-12);
    }

    #[test]
    fn sheared_hex_scores_the_cosine_of_its_shear() {
        // Top shifted by 1/2 along x: the vertical edges become (1/2, 0, 1), so every corner
        // scores 1 / sqrt(1.25).
        let mut p = unit_cube();
        for q in &mut p[4..] {
            q.x += 0.5;
        }
        let sj = hex_scaled_jacobian(p);
        assert_close!(sj, 1.0 / 1.25f64.sqrt(), 1e-14);
        assert!(sj < 1.0);
        assert_close!(hex_volume(&p), 1.0, 1e-14);
    }

    #[test]
    fn inverted_hexes_score_negative() {
        let p = unit_cube();
        let mirrored = [p[4], p[5], p[6], p[7], p[0], p[1], p[2], p[3]];
        assert_close!(hex_scaled_jacobian(mirrored), -1.0, 1e-15);
        assert_close!(hex_volume(&mirrored), -1.0, 1e-14);
        // One corner pushed through the cell: only its own corner inverts, and the minimum
        // reports it.
        let mut dented = p;
        dented[6] = v(0.3, 0.3, 0.3);
        assert!(hex_scaled_jacobian(dented) < 0.0);
        assert!(corner_scaled_det(&dented, HEX_CORNERS[0]) > 0.0);
    }

    #[test]
    fn random_hexes_never_score_above_one() {
        let mut rng = Rng(3);
        for _ in 0..500 {
            // Large enough jitter to invert some corners: the bound holds for every hex.
            let sj = hex_scaled_jacobian(unit_cube().map(|x| x + rng.vec(0.3)));
            assert!(sj <= 1.0 + 1e-15, "scaled Jacobian {sj}");
            // Each edge then differs from a unit axis by at most 0.3 per component, so every
            // corner matrix is I + D with |D|_2 <= |D|_F <= 0.9 < 1: nonsingular, positive.
            let sj = hex_scaled_jacobian(unit_cube().map(|x| x + rng.vec(0.15)));
            assert!(sj <= 1.0 + 1e-15 && sj > 0.0, "scaled Jacobian {sj}");
        }
    }

    #[test]
    fn hex_volume_is_exact_for_planar_faces_and_affine_maps() {
        // A square frustum, 2 x 2 under 1 x 1 at height 1: its faces are planar, so the
        // trilinear solid is the frustum, V = h/3 (A1 + A2 + sqrt(A1 A2)) = 7/3.
        let mut p = unit_cube().map(|x| v(2.0 * x.x, 2.0 * x.y, x.z));
        for q in &mut p[4..] {
            q.x = 0.5 + 0.5 * q.x;
            q.y = 0.5 + 0.5 * q.y;
        }
        assert_close!(hex_volume(&p), 7.0 / 3.0, 1e-14);
        let a = DMat3::from_cols(v(1.0, 0.2, -0.3), v(0.4, 2.0, 0.1), v(-0.2, 0.5, 1.5));
        let affine = unit_cube().map(|x| a * x + v(3.0, 4.0, 5.0));
        assert_close!(hex_volume(&affine), a.determinant(), 1e-13);
    }

    /// The 3-point Gauss-Legendre rule on [0, 1], exact to degree 5: if the 2-point rule were
    /// not exact for the trilinear Jacobian, the two would disagree on a warped cell.
    fn gauss3() -> [(f64, f64); 3] {
        let h = 0.5 * 0.6f64.sqrt();
        [(0.5 - h, 5.0 / 18.0), (0.5, 8.0 / 18.0), (0.5 + h, 5.0 / 18.0)]
    }

    #[test]
    fn two_point_gauss_is_exact_for_warped_hexes_and_wedges() {
        let mut rng = Rng(5);
        for _ in 0..50 {
            let p = unit_cube().map(|x| x + rng.vec(0.3));
            let mut v3 = 0.0;
            for (s, ws) in gauss3() {
                for (t, wt) in gauss3() {
                    for (u, wu) in gauss3() {
                        v3 += ws * wt * wu * hex_jacobian(&p, s, t, u);
                    }
                }
            }
            assert_close!(hex_volume(&p), v3, 1e-13);

            let w = equilateral_wedge(1.0).map(|x| x + rng.vec(0.2));
            // Degree-2 exact triangle rule (edge midpoints, weight 1/6 each) times 3-point Gauss.
            let mut w3 = 0.0;
            for (s, t) in [(0.5, 0.0), (0.5, 0.5), (0.0, 0.5)] {
                for (u, wu) in gauss3() {
                    w3 += wu / 6.0 * wedge_jacobian(&w, s, t, u);
                }
            }
            assert_close!(wedge_volume(&w), w3, 1e-13);
        }
    }

    #[test]
    fn right_equilateral_wedge_has_scaled_jacobian_one() {
        for h in [0.1, 1.0, 7.0] {
            assert_close!(wedge_scaled_jacobian(equilateral_wedge(h)), 1.0, 1e-14);
        }
        let q = DQuat::from_axis_angle(v(-1.0, 0.5, 2.0).normalize(), 2.1);
        let moved = equilateral_wedge(2.0).map(|x| q * x * 3.0 + v(1.0, 2.0, 3.0));
        assert_close!(wedge_scaled_jacobian(moved), 1.0, 1e-12);
    }

    #[test]
    fn other_wedges_score_below_one_and_inverted_ones_negative() {
        // Right isosceles base: the 45-degree corners score sin 45 * 2/sqrt(3) = sqrt(2/3).
        let right = [
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.0, 0.0, 1.0),
            v(1.0, 0.0, 1.0),
            v(0.0, 1.0, 1.0),
        ];
        assert_close!(wedge_scaled_jacobian(right), (2.0f64 / 3.0).sqrt(), 1e-14);
        assert_close!(wedge_volume(&right), 0.5, 1e-15);
        let p = equilateral_wedge(1.0);
        let mirrored = [p[3], p[4], p[5], p[0], p[1], p[2]];
        assert_close!(wedge_scaled_jacobian(mirrored), -1.0, 1e-14);
        let mut rng = Rng(9);
        for _ in 0..500 {
            let w = p.map(|x| x + rng.vec(0.25));
            let sj = wedge_scaled_jacobian(w);
            assert!(sj <= 1.0 + 1e-14, "scaled Jacobian {sj}");
        }
    }

    #[test]
    fn wedge_volume_is_exact_for_a_frustum() {
        // Equilateral triangle of edge 2 under one of edge 1, centred, at height 1.
        let s = 3f64.sqrt() / 2.0;
        let (a1, a2) = (s * 2.0 * 2.0 / 2.0, s / 2.0);
        let c = v(1.0, s * 2.0 / 3.0, 0.0);
        let big = [v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(1.0, 2.0 * s, 0.0)];
        let top = big.map(|x| c + 0.5 * (x - c) + DVec3::Z);
        let p = [big[0], big[1], big[2], top[0], top[1], top[2]];
        assert_close!(wedge_volume(&p), (a1 + a2 + (a1 * a2).sqrt()) / 3.0, 1e-14);
    }

    #[test]
    fn nearest_rank_picks_ceil_q_n() {
        let v: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(nearest_rank(&v, 1), 2.0);
        assert_eq!(nearest_rank(&v, 5), 10.0);
        assert_eq!(nearest_rank(&v, 50), 100.0);
        assert_eq!(nearest_rank(&v[..3], 50), 2.0);
        assert_eq!(nearest_rank(&v[..4], 50), 2.0);
        assert_eq!(nearest_rank(&v[..1], 1), 1.0);
        assert_eq!(nearest_rank(&v[..101], 1), 2.0);
        assert!(nearest_rank(&[], 50).is_nan());
    }

    #[test]
    fn default_thresholds() {
        let t = Thresholds::default();
        assert_eq!((t.min_dihedral_deg, t.min_radius_ratio, t.min_scaled_jacobian), (10.0, 0.05, 0.2));
    }

    const SLIVER_H: f64 = 0.01;

    /// A unit cube split into its six Kuhn tets (three in region 1, three in region 6), a unit
    /// cube hex next to it and a shear-ruined hex (region 6), a right isosceles wedge and an
    /// inverted right-corner tet (region 2), and in region 7 a curved Tet10, a sliver and a
    /// regular tet.
    fn hand_mesh() -> VolumeMesh {
        let mut nodes: Vec<DVec3> = unit_cube().to_vec();
        let mut add = |pts: &[DVec3]| -> Vec<u32> {
            let first = nodes.len() as u32;
            nodes.extend_from_slice(pts);
            (first..first + pts.len() as u32).collect()
        };
        // Nodes 8..=13: the second cube's and the wedge's far nodes.
        add(&[
            v(2.0, 0.0, 0.0),
            v(2.0, 1.0, 0.0),
            v(2.0, 0.0, 1.0),
            v(2.0, 1.0, 1.0),
            v(3.0, 0.0, 0.0),
            v(3.0, 0.0, 1.0),
        ]);
        // The six paths from node 0 to node 6, odd permutations with their middle nodes swapped
        // to keep the volume positive.
        let mut tet_conn: Vec<u32> = vec![0, 1, 2, 6, 0, 5, 1, 6, 0, 2, 3, 6, 0, 3, 7, 6, 0, 4, 5, 6, 0, 7, 4, 6];
        let mut tet_region = vec![1, 1, 1, 6, 6, 6];
        let shift = |p: [DVec3; 4], x: f64| p.map(|q| q + v(x, 0.0, 0.0));
        tet_conn.extend(add(&shift(sliver(SLIVER_H), 20.0)));
        tet_conn.extend(add(&shift(regular_tet(), 30.0)));
        let r = shift(right_tet(), 40.0);
        tet_conn.extend(add(&[r[0], r[2], r[1], r[3]]));
        tet_region.extend([7, 7, 2]);

        let c = shift(right_tet(), 10.0);
        let mut tet10 = add(&c);
        // Mid-edge nodes (VTK order 01, 12, 02, 03, 13, 23), bulged: the corner volume must
        // not see them.
        let mid = [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)].map(|(i, j)| 0.5 * (c[i] + c[j]) + v(0.0, 0.0, 0.1));
        tet10.extend(add(&mid));

        let mut sheared = unit_cube();
        for q in &mut sheared[4..] {
            q.x += 5.0;
        }
        let mut hex_conn = vec![1, 8, 9, 2, 5, 10, 11, 6];
        hex_conn.extend(add(&sheared.map(|q| q + v(50.0, 0.0, 0.0))));

        VolumeMesh {
            nodes,
            cells: vec![
                CellBlock { kind: CellKind::Tet4, conn: tet_conn, region: tet_region },
                CellBlock { kind: CellKind::Tet10, conn: tet10, region: vec![7] },
                CellBlock { kind: CellKind::Hex8, conn: hex_conn, region: vec![6, 6] },
                CellBlock { kind: CellKind::Wedge6, conn: vec![8, 12, 9, 10, 13, 11], region: vec![2] },
            ],
            faces: vec![],
        }
    }

    #[test]
    fn quality_of_a_hand_built_mesh() {
        let m = hand_mesh();
        let q = quality(&m, &Thresholds::default()).unwrap();
        assert_eq!(q.iter().map(|r| r.region).collect::<Vec<_>>(), vec![1, 2, 6, 7]);
        let kuhn_rr = 3f64.sqrt() * (2f64.sqrt() - 1.0);
        let right_rr = 3f64.sqrt() - 1.0;
        let slanted = (1.0 / 3f64.sqrt()).acos().to_degrees();
        let tol = 1e-12;

        let r1 = &q[0];
        assert_eq!((r1.cells, r1.tets, r1.hexes_wedges), (3, 3, 0));
        assert_close!(r1.volume, 0.5, tol);
        assert_close!(r1.min_volume, 1.0 / 6.0, tol);
        for x in [r1.min_dihedral, r1.dihedral_q01, r1.dihedral_q05, r1.dihedral_median] {
            assert_close!(x, 45.0, tol);
        }
        for x in [r1.min_radius_ratio, r1.radius_ratio_q01, r1.radius_ratio_median] {
            assert_close!(x, kuhn_rr, tol);
        }
        assert_eq!((r1.below_dihedral, r1.below_radius_ratio, r1.below_scaled_jacobian), (0, 0, 0));
        assert!(r1.min_scaled_jacobian.is_nan());

        let r2 = &q[1];
        assert_eq!((r2.cells, r2.tets, r2.hexes_wedges), (2, 1, 1));
        assert_close!(r2.volume, 0.5 - 1.0 / 6.0, tol);
        assert_close!(r2.min_volume, -1.0 / 6.0, tol);
        for x in [r2.min_dihedral, r2.dihedral_q01, r2.dihedral_q05, r2.dihedral_median] {
            assert_close!(x, slanted, tol);
        }
        for x in [r2.min_radius_ratio, r2.radius_ratio_q01, r2.radius_ratio_median] {
            assert_close!(x, right_rr, tol);
        }
        assert_close!(r2.min_scaled_jacobian, (2.0f64 / 3.0).sqrt(), tol);
        assert_eq!((r2.below_dihedral, r2.below_radius_ratio, r2.below_scaled_jacobian), (0, 0, 0));

        let r6 = &q[2];
        assert_eq!((r6.cells, r6.tets, r6.hexes_wedges), (5, 3, 2));
        assert_close!(r6.volume, 0.5 + 1.0 + 1.0, tol);
        assert_close!(r6.min_volume, 1.0 / 6.0, tol);
        assert_close!(r6.min_dihedral, 45.0, tol);
        assert_close!(r6.min_radius_ratio, kuhn_rr, tol);
        // The sheared hex's vertical edges are (5, 0, 1): 1/sqrt(26) = 0.196, under 0.2.
        assert_close!(r6.min_scaled_jacobian, 1.0 / 26f64.sqrt(), tol);
        assert_eq!((r6.below_dihedral, r6.below_radius_ratio, r6.below_scaled_jacobian), (0, 0, 1));

        // Sorted minimum dihedrals: sliver, right-corner Tet10 (54.7), regular (70.5). With
        // three values, the 1% and 5% ranks are 1 and the median rank is 2.
        let r7 = &q[3];
        let s = sliver(SLIVER_H);
        assert_eq!((r7.cells, r7.tets, r7.hexes_wedges), (3, 3, 0));
        assert_close!(r7.volume, 1.0 / 6.0 + SLIVER_H / 3.0 + 8.0 / 3.0, tol);
        assert_close!(r7.min_volume, SLIVER_H / 3.0, tol);
        assert!(tet_min_dihedral(s) < 10.0 && tet_radius_ratio(s) < 0.05);
        for x in [r7.min_dihedral, r7.dihedral_q01, r7.dihedral_q05] {
            assert_close!(x, tet_min_dihedral(s), 1e-9);
        }
        assert_close!(r7.dihedral_median, slanted, tol);
        for x in [r7.min_radius_ratio, r7.radius_ratio_q01] {
            assert_close!(x, tet_radius_ratio(s), 1e-12);
        }
        assert_close!(r7.radius_ratio_median, right_rr, tol);
        assert_eq!((r7.below_dihedral, r7.below_radius_ratio, r7.below_scaled_jacobian), (1, 1, 0));
        assert!(r7.min_scaled_jacobian.is_nan());

        let sum: f64 = q.iter().map(|r| r.volume).sum();
        assert_close!(total_volume(&m).unwrap(), sum, 1e-12);
        assert_close!(total_volume(&m).unwrap(), 0.5 + 1.0 / 3.0 + 2.5 + 1.0 / 6.0 + SLIVER_H / 3.0 + 8.0 / 3.0, 1e-12);
    }

    #[test]
    fn thresholds_are_strict_and_configurable() {
        let m = hand_mesh();
        // The Kuhn tets' smallest angle is 45 degrees: a threshold just under it flags none of
        // the six in regions 1 and 6, one just over it flags all six.
        let under = Thresholds { min_dihedral_deg: 45.0 - 1e-9, ..Thresholds::default() };
        let over = Thresholds { min_dihedral_deg: 45.0 + 1e-9, ..Thresholds::default() };
        let count = |t: &Thresholds| -> usize {
            quality(&m, t).unwrap().iter().filter(|r| r.region == 1 || r.region == 6).map(|r| r.below_dihedral).sum()
        };
        assert_eq!(count(&under), 0);
        assert_eq!(count(&over), 6);
    }

    #[test]
    fn a_nan_node_shows_in_the_minimum_and_counts_as_poor() {
        let mut m = hand_mesh();
        // Node 28 is a corner of the Tet10 (region 7): corner nodes count even for Tet10.
        m.nodes[28] = DVec3::NAN;
        let q = quality(&m, &Thresholds::default()).unwrap();
        let r7 = q.iter().find(|r| r.region == 7).unwrap();
        assert!(r7.min_dihedral.is_nan() && r7.min_radius_ratio.is_nan() && r7.volume.is_nan());
        assert_eq!((r7.below_dihedral, r7.below_radius_ratio), (2, 2));
        // The other regions are untouched.
        assert!(q.iter().filter(|r| r.region != 7).all(|r| r.volume.is_finite()));
    }

    #[test]
    fn a_short_connectivity_or_a_missing_node_is_rejected() {
        let mut m = hand_mesh();
        m.cells[0].conn.pop();
        let e = quality(&m, &Thresholds::default()).unwrap_err();
        assert!(e.is_input() && e.to_string().contains("connectivity entries"), "{e}");
        assert!(matches!(total_volume(&m), Err(MeshError::InvalidMesh { .. })));
        let mut m = hand_mesh();
        m.cells[0].conn[0] = m.nodes.len() as u32;
        let e = quality(&m, &Thresholds::default()).unwrap_err();
        assert!(e.to_string().contains("refers to node"), "{e}");
    }

    /// Thousands of jittered tets (some inverted, some slivers), hexes and wedges, in three
    /// regions, each cell with its own nodes.
    fn random_mesh() -> VolumeMesh {
        let mut rng = Rng(2024);
        let mut m = VolumeMesh::default();
        let regions = [1, 2, 6];
        let mut blocks = [
            CellBlock { kind: CellKind::Tet4, conn: vec![], region: vec![] },
            CellBlock { kind: CellKind::Hex8, conn: vec![], region: vec![] },
            CellBlock { kind: CellKind::Wedge6, conn: vec![], region: vec![] },
        ];
        for i in 0..5000 {
            let centre = rng.vec(100.0);
            let (block, base): (usize, Vec<DVec3>) = match i % 10 {
                0 => (1, unit_cube().to_vec()),
                1 => (2, equilateral_wedge(1.0).to_vec()),
                2 => (0, sliver(rng.range(0.0, 0.05)).to_vec()),
                _ => (0, regular_tet().to_vec()),
            };
            let jitter = rng.range(0.0, 0.6);
            let first = m.nodes.len() as u32;
            let mut pts: Vec<DVec3> = base.iter().map(|&p| centre + p + rng.vec(jitter)).collect();
            if i % 17 == 0 {
                pts.swap(1, 2);
            }
            m.nodes.extend(pts);
            blocks[block].conn.extend(first..first + base.len() as u32);
            blocks[block].region.push(regions[(rng.next_u64() % 3) as usize]);
        }
        m.cells = blocks.into();
        m
    }

    #[test]
    fn quality_is_bit_identical_on_one_and_two_threads() {
        let m = random_mesh();
        assert!(m.cells[0].region.len() > 3000);
        let t = Thresholds::default();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| (quality(&m, &t).unwrap(), total_volume(&m).unwrap()))
        };
        let (q1, v1) = run(1);
        let (q2, v2) = run(2);
        assert_eq!(q1, q2);
        assert_eq!(v1.to_bits(), v2.to_bits());
        // PartialEq treats 0.0 and -0.0 as equal; Debug prints the shortest round-trip form of
        // every float, so equal strings mean equal bits.
        assert_eq!(format!("{q1:?}"), format!("{q2:?}"));
        // The mesh exercises what it is meant to: inverted cells and slivers in every region.
        for r in &q1 {
            assert!(r.min_volume < 0.0 && r.below_dihedral > 0 && r.hexes_wedges > 0, "{r:?}");
        }
    }
}
