//! `wall_layers` is the most elements a wall layer gets through its thickness: the mesher
//! gives a layer fewer where that many would be flatter than 0.4 times its longest edge
//! (`tetmesh::layers`), rather than slivers. The report lists every wall layer's count, and
//! warns for each that got fewer than asked, with why.

use crate::report::WallLayerReport;
use sweep::cases::RegionSet;
use sweep::Model;
use tetmesh::layers::{wall_layer_counts, MIN_SUBLAYER_RATIO};

/// The report's count of every wall layer of `model`, and a warning for each given fewer
/// than `wall_layers` elements.
pub(crate) fn wall_layers(model: &Model, wall_layers: usize, names: RegionSet) -> (Vec<WallLayerReport>, Vec<String>) {
    let counts = wall_layer_counts(model, wall_layers);
    let warnings = counts
        .iter()
        .filter(|c| c.used < c.asked)
        .map(|c| {
            format!(
                "wall_layers = {}: the {} gets {} element{} through its thickness, not {}: it is {} mm thick at its thinnest against edges of up to {} mm along it, and each element is kept at least {MIN_SUBLAYER_RATIO} times that edge thick (fewer elements rather than slivers); a smaller edge_length keeps more",
                c.asked,
                names.file_name(c.region),
                c.used,
                if c.used == 1 { "" } else { "s" },
                c.asked,
                crate::short(c.min_thickness),
                crate::short(c.longest_edge),
            )
        })
        .collect();
    let report = counts
        .iter()
        .map(|c| WallLayerReport {
            name: names.file_name(c.region).to_string(),
            elements_asked: c.asked,
            elements: c.used,
            min_thickness: c.min_thickness.is_finite().then_some(c.min_thickness),
            longest_edge: c.longest_edge,
        })
        .collect();
    (report, warnings)
}
