//! Elements through a wall layer, from its thickness against the edges along it.
//!
//! A wall layer is extruded from ring to ring with its sublayer rows as the template's
//! quads, so its tetrahedra are as thick as one sublayer (t / m) and as long as the grid's
//! edges along the layer (L, around and along). Their smallest dihedral angle falls roughly
//! as atan(t / (m L)): AneuPy's sample media (0.3 mm in two sublayers of 0.15 mm against
//! 0.91 mm edges on the sac's shoulder) reached 6.6 degrees. No split of a prism that flat
//! does better, so the count itself is adapted: a layer gets at most `wall_layers` elements,
//! and no more than keep each at least [`MIN_SUBLAYER_RATIO`] times the longest edge along
//! it (never fewer than one). The count is one per layer, so every row still runs all the
//! way round and along (hexahedra need that).

use aneumesh_core::Region;
use sweep::Model;

/// The least ratio of a sublayer's thickness to the longest grid edge along its layer. At
/// 0.4 the default 1 mm layers keep their two elements (0.5 mm against 0.92 mm edges, 16
/// degrees), while thinner layers drop to one element rather than split into slivers.
pub const MIN_SUBLAYER_RATIO: f64 = 0.4;

/// Elements through the wall layer between selected boundaries `b - 1` and `b` (`b` >= 1):
/// `wall_layers`, fewer where its smallest thickness is less than `wall_layers` times
/// [`MIN_SUBLAYER_RATIO`] times its longest edge, at least one.
pub fn wall_sublayers(model: &Model, b: usize, wall_layers: usize) -> usize {
    sublayers(min_thickness(model, b), longest_edge(model, b), wall_layers)
}

/// [`wall_sublayers`] of a layer of smallest thickness `t` and longest edge `l`.
fn sublayers(t: f64, l: f64, wall_layers: usize) -> usize {
    if !(t.is_finite() && l > 0.0) {
        return wall_layers;
    }
    let fit = (t / (MIN_SUBLAYER_RATIO * l)).floor();
    // `fit` is non-negative here; the comparison keeps a huge value from overflowing.
    if fit >= wall_layers as f64 {
        wall_layers
    } else {
        (fit as usize).max(1)
    }
}

/// A wall layer's element count through its thickness, and what decided it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallLayerCount {
    /// The layer.
    pub region: Region,
    /// `wall_layers`, the most it may get.
    pub asked: usize,
    /// What [`wall_sublayers`] gives it, which the mesh has.
    pub used: usize,
    /// Its smallest thickness where present, in mm; infinite where it is absent everywhere.
    pub min_thickness: f64,
    /// The longest grid edge on its boundaries, in mm.
    pub longest_edge: f64,
}

/// [`WallLayerCount`] of every wall layer of `model` (every layer but the lumen and the
/// thrombus), from the inside out, as [`crate::mesh_volume`] counts them.
pub fn wall_layer_counts(model: &Model, wall_layers: usize) -> Vec<WallLayerCount> {
    let regions = model.stack().regions();
    (1..regions.len())
        .filter(|&b| regions[b] != Region::Ilt)
        .map(|b| {
            let (t, l) = (min_thickness(model, b), longest_edge(model, b));
            WallLayerCount {
                region: regions[b],
                asked: wall_layers,
                used: sublayers(t, l, wall_layers),
                min_thickness: t,
                longest_edge: l,
            }
        })
        .collect()
}

/// The smallest thickness of the layer inside boundary `b` where it is present (not merged
/// into the boundary inside); infinite where it is absent everywhere.
fn min_thickness(model: &Model, b: usize) -> f64 {
    let (n, nr) = (model.segments(), model.rings().len());
    (0..nr)
        .flat_map(|k| (0..n).map(move |j| (k, j)))
        .filter(|&(k, j)| !model.merged(k, b, j))
        .map(|(k, j)| model.radius(k, b, j) - model.radius(k, b - 1, j))
        .fold(f64::INFINITY, f64::min)
}

/// The longest grid edge, around or along, on the layer's inner and outer boundary: the
/// length the layer's elements have along it (on a sloping shoulder the edge along is longer
/// than the ring spacing, which the positions include).
fn longest_edge(model: &Model, b: usize) -> f64 {
    let (n, nr) = (model.segments(), model.rings().len());
    let p = |k: usize, bb: usize, j: usize| model.positions()[model.vid(k, bb, j) as usize];
    let mut longest: f64 = 0.0;
    for bb in [b - 1, b] {
        for k in 0..nr {
            for j in 0..n {
                longest = longest.max(p(k, bb, j).distance(p(k, bb, j + 1)));
                if k + 1 < nr {
                    longest = longest.max(p(k, bb, j).distance(p(k + 1, bb, j)));
                }
            }
        }
    }
    longest
}
