//! The swept, structured volume mesher.
//!
//! The layered sweep is sampled on one (arc length, angle) grid, so every cross-section of the
//! model has the same topology: rings of `segments` vertices for each layer boundary (plus
//! sublayer rows inside wall layers and boundary-layer rows inside the lumen) and a disk of
//! interior vertices at the lumen's core. We triangulate that cross-section once, as a
//! template, and extrude it from ring to ring:
//!
//! 1. **Template.** Rows from the lumen's core outwards; between neighbouring rows, quads; inside
//!    the innermost row, spade's constrained Delaunay disk of the unit circle (the same
//!    triangulation the surface caps use), scaled to each ring. Template vertices are numbered
//!    row by row, angle by angle, core last.
//! 2. **Nodes.** One per template vertex per ring, placed with exactly the formula the surface
//!    pipeline uses, so boundary nodes are bit-for-bit the surface vertices. Where a layer has
//!    zero thickness at a ring (the thrombus where it ends) its rows coincide with the row
//!    inside and are merged into the same nodes.
//! 3. **Elements.** Each template triangle extruded over a ring interval is a prism. A prism's
//!    three side quads are split by one rule: the diagonal joins the lower template index on
//!    ring k to the higher on ring k + 1. The rule depends only on the quad, so neighbouring
//!    prisms split their shared quad alike (the mesh conforms), it is the rule the surface
//!    pipeline uses for its tube quads (the boundary faces are the surface triangles), and as
//!    it comes from a total order it never produces the cyclic diagonals that would stop a prism
//!    splitting into three tetrahedra. With the template vertices of a triangle sorted
//!    u < v < w the tets are (u v w w'), (u v v' w'), (u u' v' w'), primes on ring k + 1.
//! 4. **Collapse.** Merged nodes make some of those tets repeat a node; they have zero volume and
//!    are dropped. What remains of a prism whose bottom collapsed is the wedge or tet it has
//!    really become, so the thrombus ends in thin but valid elements, never zero-volume or
//!    inverted ones (a tet with four distinct nodes and non-positive volume is an error).
//! 5. **Hexahedra.** In `Hex8` mode the quads between rows are extruded into hexahedra and the
//!    core's triangles into wedges (the grid closes there); a hexahedron whose bottom or top
//!    collapsed becomes a wedge, and one collapsed at both rings is dropped.
//! 6. **Quadratic tets.** Mid-edge nodes are shared through an edge map; an edge that lies on a
//!    layer boundary (both ends on it, neighbours on the grid) gets its node on the exact swept
//!    surface at the middle of its (arc length, angle) span, others at the straight midpoint.

use crate::error::MeshError;
use aneumesh_core::volume::tet_volume;
use aneumesh_core::{CellBlock, CellKind, FaceBlock, FaceKind, FaceTag, Region, VolumeMesh};
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use sweep::caps::{triangulate_cap, CapInput};
use sweep::{Loft, Model};

/// Which elements to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Element {
    #[default]
    Tet4,
    Tet10,
    Hex8,
}

/// Boundary-layer grading inside the lumen wall (wall shear stress depends on it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryLayer {
    /// Height of the first layer at the wall, mm.
    pub first_height: f64,
    /// Ratio of each layer's height to the previous one's (at least 1).
    pub growth: f64,
    /// Number of layers.
    pub count: usize,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeOptions {
    pub element: Element,
    /// Elements through the thickness of each wall layer, at most: a layer too thin for them
    /// against the edges along it gets fewer, at least one (`layers::wall_sublayers`).
    pub wall_layers: usize,
    /// Elements through the thrombus; `None` grades the count with its largest thickness (one
    /// per edge length, at least 2). Element heights follow the local thickness, so they thin
    /// out with it towards where it ends.
    pub ilt_layers: Option<usize>,
    pub boundary_layer: Option<BoundaryLayer>,
    /// The target edge length, mm (for the thrombus layer count).
    pub edge_length: f64,
}

impl Default for VolumeOptions {
    fn default() -> Self {
        VolumeOptions {
            element: Element::Tet4,
            wall_layers: 2,
            ilt_layers: None,
            boundary_layer: None,
            edge_length: 1.0,
        }
    }
}

/// What a template row is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Row {
    /// Boundary-layer row inside the lumen wall, at this depth from it.
    Bl(f64),
    /// Selected layer boundary b.
    Boundary(usize),
    /// Row inside the layer between boundaries b - 1 and b, at this fraction of its thickness.
    Sub(usize, f64),
}

fn row_radius(row: Row, radii: &[f64]) -> f64 {
    match row {
        Row::Bl(d) => radii[0] - d,
        Row::Boundary(b) => radii[b],
        // Exactly the boundary's radius at f = 1, so a row that reaches it merges with it.
        Row::Sub(b, f) if f >= 1.0 => radii[b],
        Row::Sub(b, f) => radii[b - 1] + f * (radii[b] - radii[b - 1]),
    }
}

/// Sublayer row i of m in a layer of local thickness t, graded with it: where the layer is
/// thinner than m target edges only ceil(t / h) sublayers stay, and the rows beyond reach the
/// outer boundary and merge with it. So the thrombus keeps its element count where it is
/// thick and thins to a single element where it ends, instead of stacking m slivers there.
fn graded_fraction(i: usize, m: usize, t: f64, h: f64) -> f64 {
    let active = ((t / h).ceil() as usize).clamp(1, m);
    (i as f64 / active as f64).min(1.0)
}

/// Region of the cells between row r and r + 1 (or inside row 0 for the core).
fn row_region(rows: &[Row], r: usize, regions: &[Region]) -> Region {
    match rows[r + 1] {
        Row::Bl(_) | Row::Boundary(0) => Region::Lumen,
        Row::Boundary(b) | Row::Sub(b, _) => regions[b],
    }
}

/// The most elements through one layer (and boundary layers in all) `mesh_volume` accepts.
pub const MAX_LAYERS: usize = 1000;

/// The most nodes (before quadratic mid-edge nodes) a volume mesh may have: node ids are `u32`
/// and Tet10 adds about seven mid-edge nodes per node; a mesh this size is already tens of GB.
/// `mesh_volume` estimates the count from the model and the options before it allocates
/// anything and refuses a larger one, naming the option (or the model's segments) that asks for
/// it.
pub const MAX_NODES: usize = 100_000_000;

fn validate(opts: &VolumeOptions, model: &Model) -> Result<(), MeshError> {
    validate_counts(opts)?;
    if let Some(bl) = opts.boundary_layer {
        let total: f64 = (0..bl.count).map(|i| bl.first_height * bl.growth.powi(i as i32)).sum();
        let r_min = (0..model.rings().len())
            .flat_map(|k| (0..model.segments()).map(move |j| (k, j)))
            .map(|(k, j)| model.radius(k, 0, j))
            .fold(f64::INFINITY, f64::min);
        // Leave at least a fifth of the radius for the core, or its elements get squeezed.
        if total >= 0.8 * r_min {
            return Err(MeshError::input(
                "bl_first_height",
                bl.first_height,
                format!(
                    "the {} boundary layers (growth {}) are {total:.4} mm thick in all, but the lumen radius goes down to {r_min:.4} mm; they must fit in 80% of it. Lower the first height, the growth or the count",
                    bl.count, bl.growth
                ),
            ));
        }
    }
    Ok(())
}

/// The options on their own: layer counts in range, lengths positive.
fn validate_counts(opts: &VolumeOptions) -> Result<(), MeshError> {
    if opts.wall_layers == 0 {
        return Err(MeshError::input("wall_layers", 0, "give at least 1 element through each wall layer"));
    }
    if opts.wall_layers > MAX_LAYERS {
        return Err(MeshError::input("wall_layers", opts.wall_layers, format!("must be at most {MAX_LAYERS}")));
    }
    if opts.ilt_layers == Some(0) {
        return Err(MeshError::input("ilt_layers", 0, "give at least 1 element through the thrombus"));
    }
    if let Some(m) = opts.ilt_layers.filter(|&m| m > MAX_LAYERS) {
        return Err(MeshError::input("ilt_layers", m, format!("must be at most {MAX_LAYERS}")));
    }
    if !(opts.edge_length.is_finite() && opts.edge_length > 0.0) {
        return Err(MeshError::input("edge_length", opts.edge_length, "must be a positive length in mm"));
    }
    if let Some(bl) = opts.boundary_layer {
        if !(bl.first_height.is_finite() && bl.first_height > 0.0) {
            return Err(MeshError::input("bl_first_height", bl.first_height, "must be a positive height in mm"));
        }
        if !(bl.growth.is_finite() && bl.growth >= 1.0) {
            return Err(MeshError::input("bl_growth", bl.growth, "the growth ratio must be at least 1"));
        }
        if bl.count == 0 {
            return Err(MeshError::input(
                "bl_count",
                0,
                "give at least 1 boundary layer, or leave the boundary layer out",
            ));
        }
        if bl.count > MAX_LAYERS {
            return Err(MeshError::input("bl_count", bl.count, format!("must be at most {MAX_LAYERS}")));
        }
    }
    Ok(())
}

/// Refuses a mesh of more than `MAX_NODES` nodes, estimated as the rings times the template:
/// `nrow` rows of `segments` nodes and the core disk (about segments^2 / 10.9 points, counted
/// as segments^2 / 5). The error names what asks for most of it: the segments (the core, or
/// many rings) or the layer counts (the rows).
fn check_size(opts: &VolumeOptions, model: &Model, nrow: usize, ilt_count: usize) -> Result<(), MeshError> {
    let (n, nr) = (model.segments() as f64, model.rings().len() as f64);
    let core = n * n / 5.0;
    let total = nr * (nrow as f64 * n + core);
    if total <= MAX_NODES as f64 {
        return Ok(());
    }
    let ilt = model.stack().regions().contains(&Region::Ilt);
    let walls = model.stack().regions().len() - 1 - usize::from(ilt);
    // Rows each option adds, against the core's share in rows of `segments` nodes.
    let bl = opts.boundary_layer.map_or(0, |b| b.count);
    let rows = [
        ("wall_layers", opts.wall_layers.to_string(), opts.wall_layers * walls, "fewer wall_layers"),
        ("ilt_layers", ilt_count.to_string(), if ilt { ilt_count } else { 0 }, "fewer ilt_layers"),
        ("bl_count", bl.to_string(), bl, "fewer boundary layers"),
    ];
    let (field, value, fix) = match rows.iter().max_by_key(|r| r.2) {
        Some((f, v, r, fix)) if *r as f64 > core / n => (*f, v.clone(), *fix),
        _ => ("segments", model.segments().to_string(), "a model with fewer segments or rings (a larger edge length)"),
    };
    Err(MeshError::input(
        field,
        value,
        format!(
            "the volume mesh would have about {total:.3e} nodes ({} rings of {nrow} rows of {} nodes and a core disk), more than the limit of {MAX_NODES}; use {fix}",
            model.rings().len(),
            model.segments()
        ),
    ))
}

/// Meshes the whole model (every region of its stack) into one conforming volume mesh.
///
/// The steps of the module docs, each a function below: the template's rows and its
/// triangulation (1), the nodes ring by ring (2), the elements (3 to 5), the tagged faces, and
/// the quadratic nodes (6).
pub fn mesh_volume(loft: &Loft, model: &Model, opts: &VolumeOptions) -> Result<VolumeMesh, MeshError> {
    validate(opts, model)?;
    // 1.
    let (rows, ilt_count) = template_rows(opts, model)?;
    check_size(opts, model, rows.len(), ilt_count)?;
    let template = Template::new(model, rows)?;
    // 2.
    let (nodes, positions) = place_nodes(model, opts, &template, ilt_count);
    // 3-5.
    let mut mesh = VolumeMesh { nodes: positions, cells: Vec::new(), faces: Vec::new() };
    let bad = match opts.element {
        Element::Tet4 | Element::Tet10 => tet_cells(&mut mesh, &template, &nodes, model.rings().len()),
        Element::Hex8 => hex_cells(&mut mesh, &template, &nodes, model.rings().len())?,
    };
    if bad > 0 {
        return Err(MeshError::Inverted { count: bad });
    }
    // Tagged faces: tube surfaces of every boundary (interfaces included), then caps.
    let mut tri_faces = FaceBlock { kind: FaceKind::Tri3, conn: Vec::new(), face_id: Vec::new() };
    let mut quad_faces = FaceBlock { kind: FaceKind::Quad4, conn: Vec::new(), face_id: Vec::new() };
    tube_faces(loft, model, opts.element, &template, &nodes, &mut tri_faces, &mut quad_faces)?;
    cap_faces(model.rings().len(), opts.element, &template, &nodes, &mut tri_faces, &mut quad_faces);
    for b in [tri_faces, quad_faces] {
        if !b.face_id.is_empty() {
            mesh.faces.push(b);
        }
    }
    // 6.
    if opts.element == Element::Tet10 {
        make_quadratic(&mut mesh, &nodes.info, loft, model)?;
    }
    Ok(mesh)
}

/// Step 1: the template's rows from the core outwards (boundary-layer rows, then each layer's
/// sublayer rows and its outer boundary), and the thrombus's sublayer count (1 without one).
fn template_rows(opts: &VolumeOptions, model: &Model) -> Result<(Vec<Row>, usize), MeshError> {
    let regions = model.stack().regions();
    let mut rows: Vec<Row> = Vec::new();
    if let Some(bl) = opts.boundary_layer {
        let heights: Vec<f64> = (0..bl.count).map(|i| bl.first_height * bl.growth.powi(i as i32)).collect();
        let mut depth: f64 = heights.iter().sum();
        for h in heights.iter().rev() {
            rows.push(Row::Bl(depth));
            depth -= h;
        }
    }
    rows.push(Row::Boundary(0));
    let mut ilt_count = 1;
    for (b, &region) in regions.iter().enumerate().skip(1) {
        let m = if region == Region::Ilt {
            ilt_count = match opts.ilt_layers {
                Some(m) => m,
                None => {
                    // Graded with the largest thickness: one element per edge length, at least 2.
                    let t_max = layer_thickness(model, b);
                    let m = (t_max / opts.edge_length).ceil();
                    if m > MAX_LAYERS as f64 {
                        return Err(MeshError::input(
                            "edge_length",
                            opts.edge_length,
                            format!(
                                "asks for {m:.3e} elements through the {t_max} mm thick thrombus, more than the limit of {MAX_LAYERS}; give ilt_layers or a larger edge_length"
                            ),
                        ));
                    }
                    (m as usize).max(2)
                }
            };
            ilt_count
        } else {
            // Fewer in a layer too thin for them against its edges (`layers`).
            crate::layers::wall_sublayers(model, b, opts.wall_layers)
        };
        for i in 1..m {
            rows.push(Row::Sub(b, i as f64 / m as f64));
        }
        rows.push(Row::Boundary(b));
    }
    Ok((rows, ilt_count))
}

/// The largest thickness of the layer inside selected boundary `b` (`b` >= 1) on the grid.
fn layer_thickness(model: &Model, b: usize) -> f64 {
    let (n, nr) = (model.segments(), model.rings().len());
    (0..nr)
        .flat_map(|k| (0..n).map(move |j| (k, j)))
        .map(|(k, j)| model.radius(k, b, j) - model.radius(k, b - 1, j))
        .fold(0.0, f64::max)
}

/// The thrombus's largest thickness on the model's grid, when its stack has one.
///
/// Its sublayers are graded with the local thickness t, ceil(t / edge_length) of them where
/// that is fewer than asked for (the rows beyond merge into its outer boundary), so more than
/// ceil(t_max / edge_length) elements through the thrombus build the very mesh that count
/// builds, only with more rows allocated first.
pub fn ilt_thickness(model: &Model) -> Option<f64> {
    let b = model.stack().regions().iter().position(|&r| r == Region::Ilt)?;
    Some(layer_thickness(model, b))
}

/// The size of the mesh [`mesh_volume`] would build, counted before the model is sampled: no
/// element where a layer has zero thickness is dropped, so it is an upper bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshSize {
    /// Template rows (boundary-layer rows, every layer boundary, the sublayer rows).
    pub rows: usize,
    /// Rows the options add: the wall layers' sublayers, the thrombus's, the boundary layers.
    pub wall_rows: usize,
    pub ilt_rows: usize,
    pub bl_rows: usize,
    /// Nodes before quadratic mid-edge nodes, and cells.
    pub nodes: f64,
    pub cells: f64,
}

/// [`MeshSize`] of a model of `rings` rings of `segments` around with these regions (lumen
/// first) and `ilt_layers` elements through the thrombus, checking the layer counts first.
pub fn estimate_size(
    opts: &VolumeOptions,
    regions: &[Region],
    ilt_layers: usize,
    rings: usize,
    segments: usize,
) -> Result<MeshSize, MeshError> {
    validate_counts(opts)?;
    let bl_rows = opts.boundary_layer.map_or(0, |b| b.count);
    let ilt = regions.contains(&Region::Ilt);
    let walls = regions.len().saturating_sub(1 + usize::from(ilt));
    let (wall_rows, ilt_rows) = (walls * opts.wall_layers, if ilt { ilt_layers } else { 0 });
    let rows = bl_rows + 1 + wall_rows + ilt_rows;
    let n = segments as f64;
    // The core disk: about n^2 / 10.9 interior points (see `sweep::caps`), 2 P + n - 2
    // triangles; two triangles per quad between rows.
    let core_points = n * n / 10.0;
    let core_tris = 2.0 * core_points + n;
    let per_ring = match opts.element {
        Element::Tet4 | Element::Tet10 => 3.0 * (core_tris + 2.0 * n * (rows - 1) as f64),
        Element::Hex8 => core_tris + n * (rows - 1) as f64,
    };
    Ok(MeshSize {
        rows,
        wall_rows,
        ilt_rows,
        bl_rows,
        nodes: rings as f64 * (rows as f64 * n + core_points),
        cells: rings.saturating_sub(1) as f64 * per_ring,
    })
}

/// The cross-section triangulated once (step 1): `n` vertices per row numbered angle-major,
/// the core disk's interior points after them.
struct Template {
    n: usize,
    rows: Vec<Row>,
    /// Triangles with their region, counter-clockwise about the tangent: the core's first
    /// (`core_tris` of them, referring to row 0), then two per quad between rows.
    tri: Vec<([u32; 3], Region)>,
    core_tris: usize,
    /// Quads between rows in row order (inner j, inner j + 1, outer j + 1, outer j), which
    /// the collapse logic of hexahedra relies on, and whether that order is clockwise (for caps).
    quads: Vec<([u32; 4], Region)>,
    quad_cw: Vec<bool>,
    /// The core's interior points on the unit disk, and each one's place between the rays (the
    /// ray before it and the fraction of the way to the next), the same on every ring.
    core_points: Vec<DVec2>,
    core_rays: Vec<(usize, f64)>,
    cos_sin: Vec<DVec2>,
}

impl Template {
    fn new(model: &Model, rows: Vec<Row>) -> Result<Template, MeshError> {
        let n = model.segments();
        let nrow = rows.len();
        let cos_sin: Vec<DVec2> = (0..n)
            .map(|j| {
                let a = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
                DVec2::new(a.cos(), a.sin())
            })
            .collect();
        let tv = |r: usize, j: usize| ((j % n) * nrow + r) as u32;
        let core_ids: Vec<u32> = (0..n).map(|j| tv(0, j)).collect();
        let core = triangulate_cap(
            &CapInput { center: DVec2::ZERO, outer: (&cos_sin, &core_ids), inner: None },
            (nrow * n) as u32,
        )
        .map_err(MeshError::Core)?;
        let mut tri: Vec<([u32; 3], Region)> = Vec::new();
        let mut quads: Vec<([u32; 4], Region)> = Vec::new();
        for t in &core.triangles {
            // The cap's ring ids are row 0's vertices; its new points follow the rows.
            tri.push(([t[0], t[1], t[2]], Region::Lumen));
        }
        for r in 0..nrow - 1 {
            let region = row_region(&rows, r, model.stack().regions());
            for j in 0..n {
                let q = [tv(r, j), tv(r, j + 1), tv(r + 1, j + 1), tv(r + 1, j)];
                quads.push((q, region));
                tri.push(([q[0], q[1], q[2]], region));
                tri.push(([q[0], q[2], q[3]], region));
            }
        }
        // Orient every template polygon counter-clockwise about the tangent, measured on a
        // reference cross-section with distinct rows (radius 2 + row) so no area is zero.
        let ref_pos = |t: u32| -> DVec2 {
            let t = t as usize;
            if t < nrow * n {
                (2.0 + (t % nrow) as f64) * cos_sin[t / nrow]
            } else {
                2.0 * core.new_points[t - nrow * n]
            }
        };
        for (t, _) in tri.iter_mut() {
            let (a, b, c) = (ref_pos(t[0]), ref_pos(t[1]), ref_pos(t[2]));
            if (b - a).perp_dot(c - a) < 0.0 {
                t.swap(1, 2);
            }
        }
        let quad_cw: Vec<bool> = quads
            .iter()
            .map(|(q, _)| {
                let (a, b, c) = (ref_pos(q[0]), ref_pos(q[1]), ref_pos(q[2]));
                (b - a).perp_dot(c - a) < 0.0
            })
            .collect();
        let core_rays: Vec<(usize, f64)> = core
            .new_points
            .iter()
            .map(|p| {
                let x = p.y.atan2(p.x).rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * n as f64;
                let j = (x.floor() as usize).min(n - 1);
                (j, x - j as f64)
            })
            .collect();
        Ok(Template {
            n,
            rows,
            tri,
            core_tris: core.triangles.len(),
            quads,
            quad_cw,
            core_points: core.new_points,
            core_rays,
            cos_sin,
        })
    }

    /// Template vertices are numbered angle-major (j * rows + r). Rows merge only with their
    /// radial neighbour at the same angle, so in every template triangle the two vertices that
    /// can merge are neighbours in the index order; then the prism split, after dropping the
    /// tets that repeat a node, still covers the collapsed prism exactly. (Row-major numbering
    /// breaks this at the angular seam and leaves flat tets there.)
    fn tv(&self, r: usize, j: usize) -> u32 {
        ((j % self.n) * self.rows.len() + r) as u32
    }

    /// Template vertices per ring: the rows' and the core's.
    fn len(&self) -> usize {
        self.rows.len() * self.n + self.core_points.len()
    }
}

/// The nodes of every ring (step 2), without their positions.
struct Nodes {
    /// Node of template vertex t on ring k at `k * template.len() + t`.
    ids: Vec<u32>,
    per_ring: usize,
    /// Per node: ring, angle index (u32::MAX for core), bitmask of layer boundaries it lies on.
    info: Vec<(u32, u32, u32)>,
}

impl Nodes {
    fn node(&self, k: usize, t: u32) -> u32 {
        self.ids[k * self.per_ring + t as usize]
    }
}

/// Step 2: one node per template vertex per ring, placed with the surface pipeline's formula,
/// with rows that coincide at a ring merged into the row inside them. Returns the nodes' ids and
/// their positions.
fn place_nodes(model: &Model, opts: &VolumeOptions, template: &Template, ilt_count: usize) -> (Nodes, Vec<DVec3>) {
    let (n, nb, nr) = (model.segments(), model.stack().boundaries().len(), model.rings().len());
    let regions = model.stack().regions();
    let nrow = template.rows.len();
    let ntemplate = template.len();
    let mut ids = vec![0u32; nr * ntemplate];
    let mut nodes: Vec<DVec3> = Vec::new();
    let mut info: Vec<(u32, u32, u32)> = Vec::new();
    for k in 0..nr {
        let base = k * ntemplate;
        let mut prev_radius = vec![f64::NAN; n];
        // Row 0's radius on each ray, for the core's interior points.
        let mut core_radius = vec![0.0; n];
        let ring: Vec<f64> =
            (0..n).flat_map(|j| (0..nb).map(move |b| (j, b))).map(|(j, b)| model.radius(k, b, j)).collect();
        for (r, row) in template.rows.iter().enumerate() {
            let bit = if let Row::Boundary(b) = *row { 1u32 << b } else { 0 };
            for j in 0..n {
                let radii = &ring[j * nb..(j + 1) * nb];
                // Where the surface model merged a layer's two boundaries (zero thickness, or a
                // thrombus under the cut-off) every row of the layer merges into the row inside,
                // so the volume mesh has exactly the surface model's vertices. Merging is per
                // ray: an eccentric thrombus is absent on some rays of a ring only.
                let layer = match *row {
                    Row::Sub(b, _) | Row::Boundary(b) if b > 0 => Some(b),
                    _ => None,
                };
                let collapsed = layer.is_some_and(|b| model.merged(k, b, j));
                let row = match *row {
                    Row::Sub(b, f) if regions[b] == Region::Ilt => {
                        let i = (f * ilt_count as f64).round() as usize;
                        Row::Sub(b, graded_fraction(i, ilt_count, radii[b] - radii[b - 1], opts.edge_length))
                    }
                    other => other,
                };
                let rad = row_radius(row, radii);
                if r == 0 {
                    core_radius[j] = rad;
                }
                // Graded thrombus rows that reach the outer boundary coincide with it exactly.
                let merge = collapsed || (r > 0 && rad == prev_radius[j] && !matches!(row, Row::Bl(_)));
                if merge {
                    let id = ids[base + template.tv(r - 1, j) as usize];
                    ids[base + template.tv(r, j) as usize] = id;
                    info[id as usize].2 |= bit;
                } else {
                    ids[base + template.tv(r, j) as usize] = nodes.len() as u32;
                    let p = model.ring_centers()[k] + rad * template.cos_sin[j];
                    nodes.push(Loft::to_space(&model.frames()[k], p));
                    info.push((k as u32, j as u32, bit));
                    prev_radius[j] = rad;
                }
            }
        }
        // The core's template is the unit disk; each ring maps it onto row 0's polygon along
        // the rays (radius linear in angle between the polygon's points), which is the identity
        // scaling for a circle and keeps every triangle positive for a star-shaped section.
        for (i, (p, &(j, f))) in template.core_points.iter().zip(&template.core_rays).enumerate() {
            let r_core = (1.0 - f) * core_radius[j] + f * core_radius[(j + 1) % n];
            ids[base + nrow * n + i] = nodes.len() as u32;
            nodes.push(Loft::to_space(&model.frames()[k], model.ring_centers()[k] + r_core * *p));
            info.push((k as u32, u32::MAX, 0));
        }
    }
    (Nodes { ids, per_ring: ntemplate, info }, nodes)
}

/// Steps 3 and 4 for tetrahedra: every template triangle over every ring interval is a prism,
/// split by the one rule (with the vertices sorted u < v < w: (u v w w'), (u v v' w'),
/// (u u' v' w')); tets that repeat a node are dropped, and so are prisms flat on both rings.
/// Returns the count of tets with zero volume.
fn tet_cells(mesh: &mut VolumeMesh, template: &Template, nodes: &Nodes, nr: usize) -> usize {
    let node = |k: usize, t: u32| nodes.node(k, t);
    let mut bad = 0;
    let mut conn = Vec::new();
    let mut region_of = Vec::new();
    for k in 0..nr - 1 {
        for (t, region) in &template.tri {
            let mut s = *t;
            s.sort_unstable();
            let [u, v, w] = s;
            let (u0, v0, w0, u1, v1, w1) =
                (node(k, u), node(k, v), node(k, w), node(k + 1, u), node(k + 1, v), node(k + 1, w));
            // Collapsed on both rings, the prism is a flat quad: its split would give
            // tets of four distinct but coplanar nodes, so it is dropped whole.
            if has_repeat(&[u0, v0, w0]) && has_repeat(&[u1, v1, w1]) {
                continue;
            }
            for tet in [[u0, v0, w0, w1], [u0, v0, v1, w1], [u0, u1, v1, w1]] {
                if has_repeat(&tet) {
                    continue;
                }
                let mut tet = tet;
                let vol = tet_volume(tet.map(|i| mesh.nodes[i as usize]));
                if vol < 0.0 {
                    tet.swap(1, 2);
                } else if vol == 0.0 {
                    bad += 1;
                }
                conn.extend_from_slice(&tet);
                region_of.push(region.id());
            }
        }
    }
    mesh.cells.push(CellBlock { kind: CellKind::Tet4, conn, region: region_of });
    bad
}

/// Step 5: the quads between rows extruded into hexahedra and the core's triangles into
/// wedges; a hexahedron collapsed on one ring is a wedge, on both it is dropped. Refuses a
/// layer that ends part of the way round (a quad collapsed on one side only). Returns the
/// count of cells with no positive volume.
fn hex_cells(mesh: &mut VolumeMesh, template: &Template, nodes: &Nodes, nr: usize) -> Result<usize, MeshError> {
    let node = |k: usize, t: u32| nodes.node(k, t);
    let mut bad = 0;
    let mut hex = CellBlock { kind: CellKind::Hex8, conn: Vec::new(), region: Vec::new() };
    let mut wedge = CellBlock { kind: CellKind::Wedge6, conn: Vec::new(), region: Vec::new() };
    for k in 0..nr - 1 {
        for (t, region) in template.tri.iter().take(template.core_tris) {
            let w =
                [node(k, t[0]), node(k, t[1]), node(k, t[2]), node(k + 1, t[0]), node(k + 1, t[1]), node(k + 1, t[2])];
            push_wedge(&mut wedge, &mesh.nodes, w, region.id(), &mut bad);
        }
        for (q, region) in &template.quads {
            let b = q.map(|t| node(k, t));
            let top = q.map(|t| node(k + 1, t));
            let collapsed = |f: [u32; 4]| f[0] == f[3] && f[1] == f[2];
            if [b, top].iter().any(|f| (f[0] == f[3]) != (f[1] == f[2])) {
                return Err(MeshError::input(
                    "volume",
                    "hex8",
                    "a layer that ends part of the way round (an eccentric thrombus) needs tetrahedra at its edge; use --volume tet4 or tet10",
                ));
            }
            match (collapsed(b), collapsed(top)) {
                (true, true) => {}
                // The inner and outer rows coincide on one ring: the hex is a wedge
                // whose triangles are the two angular sides.
                (true, false) => push_wedge(
                    &mut wedge,
                    &mesh.nodes,
                    [b[0], top[0], top[3], b[1], top[1], top[2]],
                    region.id(),
                    &mut bad,
                ),
                (false, true) => {
                    push_wedge(&mut wedge, &mesh.nodes, [top[0], b[0], b[3], top[1], b[1], b[2]], region.id(), &mut bad)
                }
                (false, false) => {
                    let mut h = [b[0], b[1], b[2], b[3], top[0], top[1], top[2], top[3]];
                    if hex_volume(&mesh.nodes, &h) < 0.0 {
                        h = [b[0], b[3], b[2], b[1], top[0], top[3], top[2], top[1]];
                    }
                    if hex_volume(&mesh.nodes, &h) <= 0.0 {
                        bad += 1;
                    }
                    hex.conn.extend_from_slice(&h);
                    hex.region.push(region.id());
                }
            }
        }
    }
    for b in [hex, wedge] {
        if !b.region.is_empty() {
            mesh.cells.push(b);
        }
    }
    Ok(bad)
}

/// The tube faces of every layer boundary on every ring interval, tagged as the surface
/// pipeline tags them: split into the surface's two triangles (quads for Hex8), and left out
/// where they coincide with the boundary inside, which already has them under its own tag.
fn tube_faces(
    loft: &Loft,
    model: &Model,
    element: Element,
    template: &Template,
    nodes: &Nodes,
    tri_faces: &mut FaceBlock,
    quad_faces: &mut FaceBlock,
) -> Result<(), MeshError> {
    let (n, nb, nr) = (model.segments(), model.stack().boundaries().len(), model.rings().len());
    let node = |k: usize, t: u32| nodes.node(k, t);
    let tags: Vec<FaceTag> = (0..nb).map(|b| model.stack().boundary_tag(b)).collect::<Result<_, _>>()?;
    let boundary_row: Vec<usize> =
        (0..nb).map(|b| template.rows.iter().position(|r| *r == Row::Boundary(b)).unwrap()).collect();
    for b in 0..nb {
        let r = boundary_row[b];
        let rp = if b > 0 { Some(boundary_row[b - 1]) } else { None };
        for k in 0..nr - 1 {
            let tag = sweep::model::extension_tag(loft, tags[b], model.rings()[k], model.rings()[k + 1]).id();
            let quad = |r: usize, j: usize| {
                let tv = |r, j| template.tv(r, j);
                [node(k, tv(r, j)), node(k, tv(r, j + 1)), node(k + 1, tv(r, j + 1)), node(k + 1, tv(r, j))]
            };
            for j in 0..n {
                let [a, bb, c, d] = quad(r, j);
                // A face coincident with the boundary inside is already there, under the inner
                // boundary's tag (the rule the surface pipeline uses).
                let inner = rp.map(|rp| quad(rp, j));
                if element == Element::Hex8 {
                    if inner != Some([a, bb, c, d]) {
                        push_quad_face(quad_faces, tri_faces, [a, bb, c, d], tag);
                    }
                } else {
                    let split = |q: [u32; 4]| {
                        let [a, bb, c, d] = q;
                        if j + 1 == n {
                            [[a, bb, d], [bb, c, d]]
                        } else {
                            [[a, bb, c], [a, c, d]]
                        }
                    };
                    let own = split([a, bb, c, d]);
                    let below = inner.map(split);
                    for (i, t) in own.into_iter().enumerate() {
                        if !has_repeat(&t) && below.is_none_or(|bl| bl[i] != t) {
                            tri_faces.conn.extend_from_slice(&t);
                            tri_faces.face_id.push(tag);
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// The inlet and outlet faces: the template's polygons on the first and last ring (the core's
/// triangles and the quads for Hex8, every triangle otherwise), tagged by region.
fn cap_faces(
    nr: usize,
    element: Element,
    template: &Template,
    nodes: &Nodes,
    tri_faces: &mut FaceBlock,
    quad_faces: &mut FaceBlock,
) {
    for (k, outlet) in [(0usize, false), (nr - 1, true)] {
        let polys: Vec<(Vec<u32>, Region)> = if element == Element::Hex8 {
            template
                .tri
                .iter()
                .take(template.core_tris)
                .map(|(t, r)| (t.to_vec(), *r))
                .chain(
                    template
                        .quads
                        .iter()
                        .zip(&template.quad_cw)
                        .map(|((q, r), &cw)| (if cw { vec![q[0], q[3], q[2], q[1]] } else { q.to_vec() }, *r)),
                )
                .collect()
        } else {
            template.tri.iter().map(|(t, r)| (t.to_vec(), *r)).collect()
        };
        for (p, region) in polys {
            let tag = if outlet { FaceTag::Outlet(region) } else { FaceTag::Inlet(region) }.id();
            let mut f: Vec<u32> = p.iter().map(|&t| nodes.node(k, t)).collect();
            // Template polygons are counter-clockwise about the tangent: right for the outlet,
            // reversed for the inlet, whose outward normal is -tangent.
            if !outlet {
                f.reverse();
            }
            if f.len() == 4 {
                push_quad_face(quad_faces, tri_faces, [f[0], f[1], f[2], f[3]], tag);
            } else if !has_repeat(&f) {
                tri_faces.conn.extend_from_slice(&f);
                tri_faces.face_id.push(tag);
            }
        }
    }
}

fn has_repeat(v: &[u32]) -> bool {
    (0..v.len()).any(|i| (i + 1..v.len()).any(|j| v[i] == v[j]))
}

/// A quad face whose two nodes merged (a tube face where a layer ends) is a triangle.
fn push_quad_face(quads: &mut FaceBlock, tris: &mut FaceBlock, q: [u32; 4], tag: u32) {
    let mut uniq: Vec<u32> = Vec::with_capacity(4);
    for i in 0..4 {
        if q[i] != q[(i + 1) % 4] {
            uniq.push(q[i]);
        }
    }
    match uniq.len() {
        4 => {
            quads.conn.extend_from_slice(&q);
            quads.face_id.push(tag);
        }
        3 => {
            tris.conn.extend_from_slice(&uniq);
            tris.face_id.push(tag);
        }
        _ => {}
    }
}

fn push_wedge(block: &mut CellBlock, nodes: &[DVec3], w: [u32; 6], region: u32, bad: &mut usize) {
    let mut w = w;
    // Gmsh order: bottom 0-1-2 counter-clockwise seen from the top 3-4-5.
    let p = |i: usize| nodes[w[i] as usize];
    let n = (p(1) - p(0)).cross(p(2) - p(0));
    let up = (p(3) + p(4) + p(5) - p(0) - p(1) - p(2)) / 3.0;
    if n.dot(up) < 0.0 {
        w = [w[0], w[2], w[1], w[3], w[5], w[4]];
    }
    if has_repeat(&w) {
        *bad += 1;
    }
    block.conn.extend_from_slice(&w);
    block.region.push(region);
}

/// Volume of a hexahedron split into 6 tets about the 0-6 diagonal (signed, exact for planar
/// faces).
fn hex_volume(nodes: &[DVec3], h: &[u32; 8]) -> f64 {
    let p = |i: usize| nodes[h[i] as usize];
    [[0, 1, 2, 6], [0, 2, 3, 6], [0, 3, 7, 6], [0, 7, 4, 6], [0, 4, 5, 6], [0, 5, 1, 6]]
        .iter()
        .map(|t| tet_volume([p(t[0]), p(t[1]), p(t[2]), p(t[3])]))
        .sum()
}

/// Adds mid-edge nodes (VTK Tet10 order: 01, 12, 02, 03, 13, 23) and turns faces into Tri6.
fn make_quadratic(
    mesh: &mut VolumeMesh,
    info: &[(u32, u32, u32)],
    loft: &Loft,
    model: &Model,
) -> Result<(), MeshError> {
    let n = model.segments() as i64;
    let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
    // Mid-edge nodes moved onto a curved surface, with their straight midpoints.
    let mut curved: Vec<(u32, DVec3)> = Vec::new();
    // Frames at ring midpoints, for edges between neighbouring rings.
    let mid_s: Vec<f64> = model.rings().windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let mid_frames = loft.frames(&mid_s).map_err(MeshError::Frames)?;
    let mut midpoint = |a: u32, b: u32, nodes: &mut Vec<DVec3>| -> u32 {
        let key = (a.min(b), a.max(b));
        if let Some(&m) = mid.get(&key) {
            return m;
        }
        let (ka, ja, ma) = info[a as usize];
        let (kb, jb, mb) = info[b as usize];
        let common = ma & mb;
        let mut p = 0.5 * (nodes[a as usize] + nodes[b as usize]);
        if common != 0 && ja != u32::MAX && jb != u32::MAX && (ka as i64 - kb as i64).abs() <= 1 {
            let mut dj = jb as i64 - ja as i64;
            if dj > n / 2 {
                dj -= n;
            } else if dj < -n / 2 {
                dj += n;
            }
            if dj.abs() <= 1 {
                // The edge lies on boundary `bsel`: put its middle on the exact swept surface.
                let bsel = common.trailing_zeros() as usize;
                let theta = 2.0 * std::f64::consts::PI * (ja as f64 + 0.5 * dj as f64) / n as f64;
                let (s, frame) = if ka == kb {
                    (model.rings()[ka as usize], model.frames()[ka as usize])
                } else {
                    let k = ka.min(kb) as usize;
                    (mid_s[k], mid_frames[k])
                };
                let radius = model.table().radii(s, (2 * ja as i64 + dj).rem_euclid(2 * n) as usize)
                    [model.stack().boundaries()[bsel]];
                p = Loft::to_space(&frame, loft.center(s) + radius * DVec2::new(theta.cos(), theta.sin()));
            }
        }
        let id = nodes.len() as u32;
        if p != 0.5 * (nodes[a as usize] + nodes[b as usize]) {
            curved.push((id, 0.5 * (nodes[a as usize] + nodes[b as usize])));
        }
        nodes.push(p);
        mid.insert(key, id);
        id
    };
    let mut nodes = std::mem::take(&mut mesh.nodes);
    for block in &mut mesh.cells {
        if block.kind != CellKind::Tet4 {
            continue;
        }
        let mut conn = Vec::with_capacity(block.conn.len() / 4 * 10);
        for t in block.conn.chunks_exact(4) {
            conn.extend_from_slice(t);
            for (a, b) in [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)] {
                conn.push(midpoint(t[a], t[b], &mut nodes));
            }
        }
        block.conn = conn;
        block.kind = CellKind::Tet10;
    }
    for block in &mut mesh.faces {
        if block.kind != FaceKind::Tri3 {
            continue;
        }
        let mut conn = Vec::with_capacity(block.conn.len() * 2);
        for t in block.conn.chunks_exact(3) {
            conn.extend_from_slice(t);
            for (a, b) in [(0, 1), (1, 2), (2, 0)] {
                conn.push(midpoint(t[a], t[b], &mut nodes));
            }
        }
        block.conn = conn;
        block.kind = FaceKind::Tri6;
    }
    straighten_invalid(mesh, &mut nodes, &curved);
    mesh.nodes = nodes;
    Ok(())
}

/// A curved mid-edge node bows its edge by up to the surface's sagitta; on an element thinner
/// than that bow (a thrombus thinning out, a thin layer on a coarse ring) the quadratic map
/// folds and the element is invalid even though its corners are not. Such elements get their
/// curved nodes put back on the straight midpoints, repeated until every element that still has
/// a curved node is valid; all-straight quadratic tets are their valid linear corners, so this
/// ends. Validity is a positive Jacobian determinant at the 35 points of the barycentric lattice
/// of spacing 1/4 (corners, edges, faces, interior), with a margin of a tenth of the straight
/// tet's, so a fold between samples is not missed.
fn straighten_invalid(mesh: &VolumeMesh, nodes: &mut [DVec3], curved: &[(u32, DVec3)]) -> usize {
    let mut straight: HashMap<u32, DVec3> = curved.iter().copied().collect();
    let mut fixed = 0;
    loop {
        let mut changed = false;
        for block in mesh.cells.iter().filter(|b| b.kind == CellKind::Tet10) {
            for c in block.conn.chunks_exact(10) {
                if !c[4..].iter().any(|m| straight.contains_key(m)) {
                    continue;
                }
                let x: [DVec3; 10] = std::array::from_fn(|i| nodes[c[i] as usize]);
                if tet10_valid(&x) {
                    continue;
                }
                for m in &c[4..] {
                    if let Some(p) = straight.remove(m) {
                        nodes[*m as usize] = p;
                    }
                }
                fixed += 1;
                changed = true;
            }
        }
        if !changed {
            return fixed;
        }
    }
}

/// Jacobian determinant of the quadratic tet (VTK node order) positive, with margin, on the
/// barycentric lattice of spacing 1/4.
pub fn tet10_valid(x: &[DVec3; 10]) -> bool {
    // Mid-edge node of corners (a, b).
    const EDGES: [(usize, usize, usize); 6] = [(0, 1, 4), (1, 2, 5), (0, 2, 6), (0, 3, 7), (1, 3, 8), (2, 3, 9)];
    let linear = (x[1] - x[0]).cross(x[2] - x[0]).dot(x[3] - x[0]);
    for i in 0..=4 {
        for j in 0..=4 - i {
            for k in 0..=4 - i - j {
                let l = [(4 - i - j - k) as f64 / 4.0, i as f64 / 4.0, j as f64 / 4.0, k as f64 / 4.0];
                // d x / d lambda_c, treating the four barycentric coordinates as independent.
                let mut g = [DVec3::ZERO; 4];
                for c in 0..4 {
                    g[c] = (4.0 * l[c] - 1.0) * x[c];
                }
                for &(a, b, m) in &EDGES {
                    g[a] += 4.0 * l[b] * x[m];
                    g[b] += 4.0 * l[a] * x[m];
                }
                let det = (g[1] - g[0]).cross(g[2] - g[0]).dot(g[3] - g[0]);
                if det <= 0.1 * linear {
                    return false;
                }
            }
        }
    }
    true
}
