//! Sections mode with named solids, AneuPy's MakeCut workflow: every solid of the `solids`
//! object is lofted alone into a closed surface, and every entry of `regions` combines them by
//! an expression (`"wall": "outer - lumen"`) evaluated with the `csg` crate's booleans.
//!
//! The steps, in the order of `run`:
//!
//! 1. Parse every expression (`+` union, `-` difference, `&` intersection, one precedence,
//!    left-associative, parentheses) against the solid names, before anything is built.
//! 2. Loft each solid (the sweep's one-region stack) on a shared segment count, and give each of
//!    its triangles a face id that is its index among all solids' triangles. The booleans carry
//!    face ids through, so every output triangle names the input triangle it is a piece of,
//!    however many booleans it went through. Each lofted solid is searched once for
//!    self-intersections (refused, naming it), so the booleans after can trust their inputs.
//! 3. Make touching regions conform (`conforming_expressions`): a boolean cuts both of its
//!    operands along their intersection curves (and, where end caps are coplanar, along each
//!    other's cap edges), so the lumen solid's surface inside `outer - lumen` is not the lumen
//!    solid's own surface at the caps. A region whose surface is subtracted elsewhere is
//!    therefore evaluated through the same boolean (`lumen` as `outer & lumen`), and kept so
//!    only if that leaves its volume unchanged (and the booleans can evaluate it at all).
//! 4. Evaluate the regions (each distinct subexpression once), refuse empty ones, check each
//!    result closed and oriented, and refuse two regions that overlap (their intersection has
//!    volume), naming both.
//! 5. Remove the vertices the booleans added on straight rims (`remove_rim_splits`): where caps
//!    are coplanar, a boolean splits the lumen's rim wherever the other solid's cap edges cross
//!    it, and the cap cannot be well shaped while its boundary keeps those splits.
//! 6. Tag every triangle from its source and its neighbour region (`tag_regions`), and check the
//!    interfaces for exact twins.
//! 7. Re-triangulate every planar cap patch inside its boundary (`retriangulate_caps`), checking
//!    after steps 5 and 7 that every region stays closed, oriented and free of
//!    self-intersections with its volume and cap area (`check_rewrite`), and write the surfaces
//!    and report.json.

use crate::budget;
use crate::names::Named;
use crate::pipeline::{add_surface, face_name, resolution, Build, RegionSurface};
use crate::report::{
    self, FaceReport, InterfaceReport, RegionReport, Report, ResolutionReport, SolidProfile, SolidReport,
};
use crate::request::Options;
use crate::{Error, Result};
use aneumesh_core::intersect::find_self_intersections;
use aneumesh_core::{check_closed_oriented, FaceTag, Region, Tolerances, TriMesh};
use aneumesh_io::OutputSet;
use centerline::FrameMode;
use csg::cleanup::triangle_quality;
use csg::expr::{is_name_char, Expr};
use csg::{CsgError, Op};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use serde_json::{json, Value};
use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::time::Instant;
use sweep::cases::SectionInput;
use sweep::{Interp, Resolution};

/// A region rewritten for conformity must keep its volume to this relative tolerance; the
/// rewrite is the same solid evaluated through another boolean, so only the rounding of
/// constructed points on coplanar caps may differ.
const SAME_SOLID_VOLUME: f64 = 1e-9;

/// The `solids` and `regions` of a sections file, parsed by `config`.
pub struct SolidsInput {
    pub config: String,
    pub frame: FrameMode,
    pub interp: Interp,
    /// Name and stations of each solid, in name order.
    pub solids: Vec<(String, Vec<SectionInput>)>,
    /// Output region and its expression text, in name order.
    pub regions: Vec<(Region, String)>,
}

/// One lofted solid: its closed surface (face ids = global triangle ids), and what each of its
/// triangles was in the loft.
struct Solid {
    name: String,
    mesh: TriMesh,
    /// The loft's face tag of each triangle: lumen wall (the tube), lumen inlet or outlet.
    kind: Vec<FaceTag>,
    /// The first global triangle id of this solid.
    first: u32,
    loft_volume: f64,
    rings: Vec<f64>,
    radii: Vec<f64>,
    segments: usize,
    stations: usize,
}

/// Refuses a sections run with solids whose memory estimate exceeds the budget (`budget`),
/// before any solid is sampled: every solid's grid (`sweep::model::grid_estimate`) at the bytes
/// per lofted vertex the booleans and their checks need (`budget::SOLIDS_BYTES_PER_VERTEX`).
fn check_memory(
    built: &[(String, usize, sweep::Loft, sweep::LayerStack)],
    res: &Resolution,
    segments_given: bool,
) -> Result<(), Error> {
    let mut vertices = 0.0;
    for (name, _, loft, stack) in built {
        vertices += sweep::model::grid_estimate(loft, stack, res).map_err(|e| prefix_input(e.into(), name))?.vertices();
    }
    let (field, value, fix) = match res.segments {
        Some(n) if segments_given => ("segments", n.to_string(), "give fewer segments"),
        _ => ("edge_length", crate::short(res.edge_length), "give a larger edge_length (or fewer, smaller solids)"),
    };
    let estimate = budget::Estimate {
        bytes: vertices * budget::SOLIDS_BYTES_PER_VERTEX * budget::SLACK + budget::FIXED_BYTES,
        what: format!("{} lofted vertices in {} solids", sweep::model::count(vertices.round()), built.len()),
        field,
        value,
        fix,
    };
    budget::check(&estimate, &budget::Budget::system())
}

/// Lofts every solid. All solids share one segment count around (the largest any of them asks
/// for, unless --segments fixes it), as the layered pipeline samples every boundary with the
/// outer wall's count; then a wall built as `outer - lumen` is the same polyhedron as the
/// layered wall of the same stations wherever their rings coincide (they do whenever the edge
/// length, not the profile's curvature, sets the ring spacing).
fn loft_solids(input: &SolidsInput, res: &Resolution, tol: &Tolerances) -> Result<Vec<Solid>, Error> {
    let built = input
        .solids
        .iter()
        .map(|(name, stations)| {
            // A solid is the loft of each station's last (outermost) boundary; the boundaries
            // before it only serve as the bases of offsets ({"offset": t}).
            let outer: Vec<SectionInput> = stations
                .iter()
                .map(|s| SectionInput { shapes: s.shapes.last().into_iter().cloned().collect(), ..s.clone() })
                .collect();
            let (loft, stack) = sweep::cases::sections(&outer, &[Region::Lumen], input.frame, input.interp)
                .map_err(|e| prefix_input(e.into(), name))?;
            Ok((name.clone(), stations.len(), loft, stack))
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let mut res = *res;
    let given = res.segments.is_some();
    if !given {
        let mut n = None;
        for (name, _, loft, stack) in &built {
            let (segments, _, _) =
                sweep::model::grid_size(loft, stack, &res).map_err(|e| prefix_input(e.into(), name))?;
            n = n.max(Some(segments));
        }
        res.segments = n;
    }
    check_memory(&built, &res, given)?;
    let models = built
        .par_iter()
        .map(|(name, _, loft, stack)| {
            sweep::build_model(loft, stack, &res, tol).map_err(|e| prefix_input(e.into(), name))
        })
        .collect::<Vec<_>>();
    let mut solids = Vec::new();
    let mut first = 0u32;
    for ((name, stations, _, _), model) in built.into_iter().zip(models) {
        let model = model?;
        let (mut mesh, _) = model.region_mesh(0);
        let kind =
            mesh.face_ids.iter().map(|&f| FaceTag::from_id(f).expect("the sweep writes known face tags")).collect();
        let count = mesh.triangles.len() as u32;
        for (t, f) in mesh.face_ids.iter_mut().enumerate() {
            *f = first + t as u32;
        }
        let radii = (0..model.rings().len()).map(|k| model.equivalent_radius(k, 0)).collect();
        solids.push(Solid {
            name,
            mesh,
            kind,
            first,
            loft_volume: model.regions()[0].loft_volume,
            rings: model.rings().to_vec(),
            radii,
            segments: model.segments(),
            stations,
        });
        first = first.checked_add(count).ok_or_else(|| Error::Input("solids: too many triangles".into()))?;
    }
    Ok(solids)
}

/// What the rim clean-up needs of the solids: every triangle's corners and cap kind (its face
/// tag id, for a cap), by global triangle id, and every input vertex.
fn sources_of(solids: &[Solid]) -> csg::cleanup::Sources {
    let mut src = csg::cleanup::Sources::default();
    for s in solids {
        for (t, kind) in s.mesh.triangles.iter().zip(&s.kind) {
            src.corners.push(t.map(|u| s.mesh.positions[u as usize]));
            src.cap.push(matches!(kind, FaceTag::Inlet(_) | FaceTag::Outlet(_)).then(|| kind.id()));
        }
        src.points.extend_from_slice(&s.mesh.positions);
    }
    src
}

/// Names the solid in a sweep error, which names only the station.
fn prefix_input(f: Error, solid: &str) -> Error {
    f.prefixed(&format!("solids.{solid}"))
}

/// Evaluates expressions, each distinct subexpression once.
struct Evaluator<'a> {
    solids: &'a [Solid],
    names: Vec<String>,
    cache: BTreeMap<String, TriMesh>,
}

impl Evaluator<'_> {
    /// The solid of `e`. A run of unions or of intersections (`a + b + c + ...`) is one
    /// multi-way step (`csg::nary`), its operands evaluated once each (a repeated one is
    /// dropped: a + a is a); two operands are one boolean. The lofted solids were checked for
    /// self-intersections and booleans keep that, so none of them searches again.
    fn eval(&mut self, e: &Expr, field: &str) -> Result<TriMesh, Error> {
        let key = e.text(&self.names);
        if let Some(m) = self.cache.get(&key) {
            return Ok(m.clone());
        }
        let mesh = match e {
            Expr::Solid(i) => self.solids[*i].mesh.clone(),
            Expr::Apply(_, op @ (Op::Union | Op::Intersection), _) if e.operands(*op).len() > 2 => {
                let mut seen = BTreeSet::new();
                let operands: Vec<&Expr> =
                    e.operands(*op).into_iter().filter(|o| seen.insert(o.text(&self.names))).collect();
                let meshes = operands.iter().map(|o| self.eval(o, field)).collect::<Result<Vec<_>, _>>()?;
                let all =
                    if *op == Op::Union { csg::nary::union_all(meshes) } else { csg::nary::intersect_all(meshes) };
                all.map_err(|err| Error::Geometry(format!("{field}: {key}: {err}")))?
            }
            Expr::Apply(a, op, b) => {
                let (ma, mb) = (self.eval(a, field)?, self.eval(b, field)?);
                csg::boolean_trusted(&ma, &mb, *op)
                    .map_err(|err| match err {
                        CsgError::Invalid { input, problem } => {
                            let side = if input == "A" { a.text(&self.names) } else { b.text(&self.names) };
                            Error::Geometry(format!("{field}: {side} is not a closed solid: {problem}"))
                        }
                        e => Error::Geometry(format!("{field}: {key}: {e}")),
                    })?
                    .mesh
            }
        };
        self.cache.insert(key, mesh.clone());
        Ok(mesh)
    }
}

/// Step 2, end: every lofted solid is checked for self-intersections once (exact predicates),
/// so the booleans after it need not search their operands again (`csg::boolean_trusted`): a
/// boolean's result is free of them when its inputs are.
fn check_solids(solids: &[Solid]) -> Result<(), Error> {
    let found: Vec<Option<(u32, u32)>> = solids.par_iter().map(|s| csg::self_intersection(&s.mesh, None)).collect();
    match solids.iter().zip(found).find_map(|(s, f)| f.map(|p| (s, p))) {
        Some((s, (i, j))) => Err(Error::Geometry(format!(
            "solids.{}: the loft intersects itself (its triangles {i} and {j} cross); no boolean of it is a solid: space the stations so the solid does not fold back onto itself",
            s.name
        ))),
        None => Ok(()),
    }
}

/// Two regions whose intersection has more than this fraction of the smaller one's volume
/// overlap (an interface the booleans built from both sides has none at all; this only
/// absorbs the rounding of constructed points).
const OVERLAP_VOLUME: f64 = 1e-9;

/// Step 4, end: regions must not overlap (`lumen: inner`, `wall: outer` would count the lumen
/// twice). Each pair whose boxes meet is intersected exactly; one whose intersection has volume
/// is refused, naming both regions. A pair the boolean cannot decide (a robustness failure)
/// gives a warning instead.
fn check_overlaps(meshes: &[TriMesh], fields: &[String], warnings: &mut Vec<String>) -> Result<(), Error> {
    let boxes: Vec<_> = meshes.iter().map(|m| m.bounds()).collect();
    let meet = |i: usize, j: usize| match (boxes[i], boxes[j]) {
        (Some(a), Some(b)) => a.0.cmple(b.1).all() && b.0.cmple(a.1).all(),
        _ => false,
    };
    let pairs: Vec<(usize, usize)> = (0..meshes.len())
        .flat_map(|i| (i + 1..meshes.len()).map(move |j| (i, j)))
        .filter(|&(i, j)| meet(i, j))
        .collect();
    let results: Vec<_> = pairs
        .par_iter()
        .map(|&(i, j)| csg::boolean_trusted(&meshes[i], &meshes[j], Op::Intersection).map(|b| b.mesh.signed_volume()))
        .collect();
    for (&(i, j), r) in pairs.iter().zip(results) {
        match r {
            Ok(v) => {
                let smaller = meshes[i].signed_volume().min(meshes[j].signed_volume());
                if v > OVERLAP_VOLUME * smaller {
                    return Err(Error::Input(format!(
                        "{} and {} overlap: their intersection has volume {v:.6} mm^3 ({:.3}% of the smaller); regions must not share volume, so subtract one from the other (wall = outer - lumen, lumen = lumen)",
                        fields[i],
                        fields[j],
                        100.0 * v / smaller
                    )));
                }
            }
            Err(e) => {
                warnings.push(format!("{} and {}: could not check that they do not overlap: {e}", fields[i], fields[j]))
            }
        }
    }
    Ok(())
}

/// Step 3 of the module doc: the expressions to evaluate. Where region X is `P - Q` and Q is
/// the base of region Y (Y = Q - r1 - ..., or Y = Q), Y's base becomes `P' & Q`, with P' the
/// left side of X as rewritten itself. `P & Q` is Q wherever Q lies inside P, and it is cut by
/// the very boolean that cut X, so X's inner surface and Y's outer surface are the same
/// triangles. Returns, per region, the expression and whether it was rewritten.
fn conforming_expressions(exprs: &[Expr], eval: &mut Evaluator, fields: &[String]) -> Result<Vec<(Expr, bool)>, Error> {
    let mut done: Vec<Option<(Expr, bool)>> = vec![None; exprs.len()];
    for y in 0..exprs.len() {
        let mut visiting = vec![false; exprs.len()];
        resolve(y, exprs, eval, fields, &mut done, &mut visiting)?;
    }
    Ok(done.into_iter().map(|d| d.expect("every region resolved")).collect())
}

fn resolve(
    y: usize,
    exprs: &[Expr],
    eval: &mut Evaluator,
    fields: &[String],
    done: &mut Vec<Option<(Expr, bool)>>,
    visiting: &mut Vec<bool>,
) -> Result<Expr, Error> {
    if let Some((e, _)) = &done[y] {
        return Ok(e.clone());
    }
    // A cycle (a = p - q, q's region = a - ...) has no outside to conform to; it stays as given.
    if visiting[y] {
        return Ok(exprs[y].clone());
    }
    visiting[y] = true;
    let base = exprs[y].base();
    let outside =
        (0..exprs.len()).find(|&x| x != y && matches!(&exprs[x], Expr::Apply(_, Op::Difference, q) if **q == *base));
    let mut result = (exprs[y].clone(), false);
    if let Some(x) = outside {
        if let Expr::Apply(left, _, _) = resolve(x, exprs, eval, fields, done, visiting)? {
            let candidate = exprs[y].with_base(Expr::Apply(left, Op::Intersection, Box::new(base.clone())));
            let want = eval.eval(&exprs[y], &fields[y])?.signed_volume();
            // A rewrite the booleans refuse (a robustness failure on its nearly coincident
            // surfaces) is only a conformity that cannot be had: the region stays as written,
            // and an interface that then does not conform is reported by `tag_regions`.
            let got = eval.eval(&candidate, &fields[y]).map(|m| m.signed_volume());
            // Only where Q lies inside P is the rewrite the same solid; elsewhere (a lumen that
            // pokes out of its wall) the region stays as the user wrote it.
            if got.is_ok_and(|got| (got - want).abs() <= SAME_SOLID_VOLUME * want.abs()) {
                result = (candidate, true);
            }
        }
    }
    visiting[y] = false;
    done[y] = Some(result.clone());
    Ok(result.0)
}

/// A triangle's corners as exact bits, sorted.
type TriKey = [[u64; 3]; 3];

/// A triangle's corners as exact bits, sorted, and whether its cyclic order is the sorted one:
/// two triangles are twins (the same triangle seen from its two sides) when the corners are
/// equal and the parities differ.
fn tri_key(m: &TriMesh, t: usize) -> (TriKey, bool) {
    // Adding 0.0 turns -0.0 into 0.0, so the two zeros are one coordinate.
    let bits = |p: DVec3| [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()];
    let c = m.triangles[t].map(|v| bits(m.positions[v as usize]));
    let first = (0..3).min_by_key(|&i| c[i]).unwrap();
    let (b, d) = (c[(first + 1) % 3], c[(first + 2) % 3]);
    let mut sorted = c;
    sorted.sort();
    (sorted, b < d)
}

/// The face tag of an interface between two regions, in either order: anything against the
/// lumen is the lumen wall; the others are the layered pipeline's interfaces.
fn interface_tag(a: Region, b: Region) -> Option<FaceTag> {
    use Region::*;
    if a == Lumen || b == Lumen {
        return Some(FaceTag::LumenWall);
    }
    let (lo, hi) = if a.id() <= b.id() { (a, b) } else { (b, a) };
    match (lo, hi) {
        (Ilt, Intima) => Some(FaceTag::IltIntima),
        (Ilt, Wall) => Some(FaceTag::IltWall),
        (Intima, Media) | (Media, IltIntima) => Some(FaceTag::IntimaMedia),
        (Media, Adventitia) => Some(FaceTag::MediaAdventitia),
        _ => None,
    }
}

/// One interface between two regions, for the report.
struct Interface {
    regions: (usize, usize),
    tag: FaceTag,
    twins: usize,
    unmatched: usize,
}

/// Step 6: the face tag of every triangle of every region, from provenance.
///
/// A piece of source triangle g lies on g's solid S. It keeps S's outward orientation when the
/// region lies inside S there (S bounds it from outside), and is reversed when S was subtracted
/// (S bounds a cavity). The rule:
/// - a triangle with a twin in another region (or lying on that region's piece of the same
///   source triangle, facing the other way) is on the interface between the two:
///   `interface_tag`;
/// - otherwise a piece in S's orientation is the region's own boundary: a cap of S is the
///   region's inlet or outlet, the tube is the outer wall (the lumen wall for the lumen);
/// - otherwise (a reversed piece with nothing written inside it) it is the lumen wall: the
///   cavity of a vessel region is its lumen.
fn tag_regions(
    regions: &[Region],
    meshes: &mut [TriMesh],
    solids: &[Solid],
) -> Result<(Vec<Interface>, Vec<String>), Error> {
    let source = |g: u32| {
        let s = solids.partition_point(|s| s.first <= g) - 1;
        (s, (g - solids[s].first) as usize)
    };
    let same = orientations(meshes, solids);
    let pieces = Pieces::index(meshes);
    let mut pairs: BTreeMap<(usize, usize), (usize, usize)> = BTreeMap::new();
    let mut tags: Vec<Vec<FaceTag>> = Vec::new();
    let mut errors = Vec::new();
    for (r, m) in meshes.iter().enumerate() {
        let mut out = Vec::with_capacity(m.triangles.len());
        for (t, &kept_side) in same[r].iter().enumerate() {
            let (key, parity) = tri_key(m, t);
            let twin = pieces.by_key[&key].iter().find(|&&(q, _, p)| q != r && p != parity).map(|&(q, _, _)| q);
            let partner = twin.or_else(|| pieces.overlapping(meshes, &same, r, t));
            let (s, i) = source(m.face_ids[t]);
            let tag = match partner {
                Some(q) => {
                    let e = pairs.entry((r.min(q), r.max(q))).or_default();
                    if twin.is_some() {
                        e.0 += 1;
                    } else {
                        e.1 += 1;
                    }
                    match interface_tag(regions[r], regions[q]) {
                        Some(tag) => tag,
                        None => {
                            errors.push((regions[r], regions[q]));
                            FaceTag::OuterWall
                        }
                    }
                }
                None if kept_side => match solids[s].kind[i] {
                    FaceTag::Inlet(_) => FaceTag::Inlet(regions[r]),
                    FaceTag::Outlet(_) => FaceTag::Outlet(regions[r]),
                    _ if regions[r] == Region::Lumen => FaceTag::LumenWall,
                    _ => FaceTag::OuterWall,
                },
                None => FaceTag::LumenWall,
            };
            out.push(tag);
        }
        tags.push(out);
    }
    if let Some((a, b)) = errors.first() {
        return Err(Error::Input(format!(
            "regions: {} and {} touch, and no face tag names that interface; regions meet as lumen | anything, ilt | intima, ilt | wall, intima | media, media | adventitia (from the lumen outwards)",
            a.name(),
            b.name()
        )));
    }
    for (m, t) in meshes.iter_mut().zip(tags) {
        m.face_ids = t.iter().map(|t| t.id()).collect();
    }
    Ok(interfaces_of(&pairs, regions))
}

/// Whether each piece of each region faces the way of its source triangle. They are coplanar,
/// so the sign of the dot product of their normals is decided far from zero.
fn orientations(meshes: &[TriMesh], solids: &[Solid]) -> Vec<Vec<bool>> {
    let normal = |m: &TriMesh, t: usize| {
        let [a, b, c] = m.triangles[t].map(|v| m.positions[v as usize]);
        (b - a).cross(c - a)
    };
    meshes
        .iter()
        .map(|m| {
            (0..m.triangles.len())
                .map(|t| {
                    let g = m.face_ids[t];
                    let s = solids.partition_point(|s| s.first <= g) - 1;
                    normal(m, t).dot(normal(&solids[s].mesh, (g - solids[s].first) as usize)) > 0.0
                })
                .collect()
        })
        .collect()
}

/// Every region's pieces, by exact corners (region, triangle, parity) and by source triangle.
struct Pieces {
    by_key: BTreeMap<TriKey, Vec<(usize, usize, bool)>>,
    by_source: BTreeMap<u32, Vec<(usize, usize)>>,
}

impl Pieces {
    fn index(meshes: &[TriMesh]) -> Pieces {
        let mut p = Pieces { by_key: BTreeMap::new(), by_source: BTreeMap::new() };
        for (r, m) in meshes.iter().enumerate() {
            for t in 0..m.triangles.len() {
                let (key, parity) = tri_key(m, t);
                p.by_key.entry(key).or_default().push((r, t, parity));
                p.by_source.entry(m.face_ids[t]).or_default().push((r, t));
            }
        }
        p
    }

    /// The region whose piece of the same source triangle, facing the other way, contains the
    /// centroid of piece t of region r: the two regions touch there but their triangles differ
    /// (a non-conforming interface). This only tags and reports such pieces, so a plain
    /// floating-point test is enough.
    fn overlapping(&self, meshes: &[TriMesh], same: &[Vec<bool>], r: usize, t: usize) -> Option<usize> {
        let m = &meshes[r];
        let [a, b, c] = m.triangles[t].map(|v| m.positions[v as usize]);
        let centroid = (a + b + c) / 3.0;
        self.by_source[&m.face_ids[t]].iter().find_map(|&(q, u)| {
            if q == r || same[q][u] == same[r][t] {
                return None;
            }
            let [p0, p1, p2] = meshes[q].triangles[u].map(|v| meshes[q].positions[v as usize]);
            let n = (p1 - p0).cross(p2 - p0);
            let inside = [(p0, p1), (p1, p2), (p2, p0)].iter().all(|&(x, y)| (y - x).cross(centroid - x).dot(n) > 0.0);
            inside.then_some(q)
        })
    }
}

/// The interfaces from the per-pair counts of (twin, unmatched) triangles, with a warning for
/// each one that does not conform.
fn interfaces_of(
    pairs: &BTreeMap<(usize, usize), (usize, usize)>,
    regions: &[Region],
) -> (Vec<Interface>, Vec<String>) {
    let mut interfaces = Vec::new();
    let mut warnings = Vec::new();
    for (&(a, b), &(twins, unmatched)) in pairs {
        // Both sides counted their twins; report the interface's triangles once. Every pair has
        // a tag: tag_regions refused the others.
        let Some(tag) = interface_tag(regions[a], regions[b]) else { continue };
        if unmatched > 0 {
            warnings.push(format!(
                "regions {} and {} share a surface ({}) that is not conforming: {unmatched} triangles have no identical triangle on the other side. Write the inner region's solid as the same expression that is subtracted from the outer one (README, Sections)",
                regions[a].name(),
                regions[b].name(),
                tag.name()
            ));
        }
        interfaces.push(Interface { regions: (a, b), tag, twins: twins / 2, unmatched });
    }
    (interfaces, warnings)
}

/// A cap patch's vertices must lie within this fraction of its size (the largest of its extent
/// and its distance from the origin) of their fitted plane, or the patch is left as it is: the
/// sweep's and the booleans' cap points are in their plane to round-off (about 1e-16 of that
/// size), so 1e-10 separates planar caps from anything bent by a wide margin.
const CAP_PLANE_FIT: f64 = 1e-10;

/// Two consecutive boundary edges of a cap whose directions differ by less than this angle
/// (radians) are one side of the polygon split by a boolean, not two sides: the sweep's rings
/// turn by 2 pi / segments (0.06 at 112 segments) at every vertex, a split point by round-off.
const CAP_SPLIT_ANGLE: f64 = 1e-9;

/// What step 7 did to one cap patch, for the report.
struct CapPatch {
    tag: FaceTag,
    /// The solid caps the patch's triangles are pieces of (solid name, "inlet" / "outlet").
    sources: BTreeSet<(String, &'static str)>,
    before: (usize, f64, f64),
    after: (usize, f64, f64),
    /// Why the patch was left as it is, if it was.
    kept: Option<&'static str>,
}

impl CapPatch {
    fn json(&self) -> Value {
        let stats = |(n, area, q): (usize, f64, f64)| json!({"triangles": n, "area": area, "min_quality": q});
        json!({
            "face": self.tag.name(),
            "id": self.tag.id(),
            "sources": self.sources.iter().map(|(s, c)| json!({"solid": s, "cap": c})).collect::<Vec<_>>(),
            "retriangulated": self.kept.is_none(),
            "kept_because": self.kept,
            "before": stats(self.before),
            "after": stats(self.after),
        })
    }
}

/// Step 7: re-triangulates every planar cap patch (an edge-connected set of triangles carrying
/// one inlet or outlet tag) of a region. Where solids share coplanar end caps the booleans cut
/// each cap by the other's triangles and retriangulate the pieces, which leaves thousands of
/// slivers; a cap is planar, so the patch can be triangulated afresh inside its boundary.
///
/// The boundary loops (the patch's edges used by one patch triangle) are kept vertex for vertex
/// and edge for edge: the tube and the neighbouring region's cap share them, so conformity is
/// untouched. Interior vertices that nothing outside the patch uses are dropped; the region
/// inside the loops is triangulated in the plane's own 2D frame by `sweep::caps::
/// triangulate_region` (constrained Delaunay, faces selected by topology, a lattice spaced like
/// the polygon's sides plus graded refinement toward short split edges), and new points are
/// mapped back as origin + u e1 + v e2, so they lie in the plane to round-off (exactly, for a
/// plane normal to an axis). The new triangles keep the patch's tag and its outward side; their
/// provenance is the patch's, which the report names (`caps`: the solid caps the patch's pieces
/// came from), since no single source triangle holds one of them.
///
/// `sources` is each triangle's source id (the face ids before tagging). A patch that is not
/// planar, is not a manifold disk or annulus of its own (an edge used twice in one direction),
/// or whose triangulation fails a check (a triangle facing the wrong way, a changed area) is
/// left as it is, and the report says why.
fn retriangulate_caps(m: &mut TriMesh, sources: &[u32], solids: &[Solid]) -> Vec<CapPatch> {
    let mut uses = vec![0usize; m.positions.len()];
    for &v in m.triangles.iter().flatten() {
        uses[v as usize] += 1;
    }
    let patches = cap_patches(m);
    let mut reports = Vec::new();
    let mut replaced = vec![false; m.triangles.len()];
    let mut new_triangles: Vec<([u32; 3], u32)> = Vec::new();
    for tris in &patches {
        let Some(tag) = FaceTag::from_id(m.face_ids[tris[0]]) else { continue };
        let pos = |v: u32| m.positions[v as usize];
        let corners = |t: &[u32; 3]| t.map(pos);
        let stats = |list: &mut dyn Iterator<Item = [DVec3; 3]>| {
            list.fold((0, 0.0, f64::INFINITY), |(n, a, q), p| {
                (n + 1, a + 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length(), f64::min(q, triangle_quality(p)))
            })
        };
        let before = stats(&mut tris.iter().map(|&t| corners(&m.triangles[t])));
        let mut report =
            CapPatch { tag, sources: cap_sources(tris, sources, solids), before, after: before, kept: None };
        match retriangulate_patch(m, tris, &uses) {
            Ok((points, triangles)) => {
                let first = m.positions.len() as u32;
                let at = |v: u32| if v >= first { points[(v - first) as usize] } else { m.positions[v as usize] };
                report.after = stats(&mut triangles.iter().map(|t| t.map(at)));
                for &t in tris {
                    replaced[t] = true;
                }
                m.positions.extend(points);
                new_triangles.extend(triangles.into_iter().map(|t| (t, tag.id())));
            }
            Err(why) => report.kept = Some(why),
        }
        reports.push(report);
    }
    if !new_triangles.is_empty() {
        replace_triangles(m, &replaced, new_triangles);
    }
    reports
}

/// The solid caps (solid name, "inlet" / "outlet") a patch's triangles are pieces of.
fn cap_sources(tris: &[usize], sources: &[u32], solids: &[Solid]) -> BTreeSet<(String, &'static str)> {
    let mut out = BTreeSet::new();
    for &t in tris {
        let g = sources[t];
        let s = solids.partition_point(|s| s.first <= g) - 1;
        let cap = match solids[s].kind[(g - solids[s].first) as usize] {
            FaceTag::Inlet(_) => "inlet",
            FaceTag::Outlet(_) => "outlet",
            _ => "tube",
        };
        out.insert((solids[s].name.clone(), cap));
    }
    out
}

/// The region's other triangles in their order, then the new caps in patch order; vertices no
/// triangle uses any more (the dropped interior points) go with the renumbering.
fn replace_triangles(m: &mut TriMesh, replaced: &[bool], new_triangles: Vec<([u32; 3], u32)>) {
    let mut triangles = Vec::with_capacity(m.triangles.len());
    let mut face_ids = Vec::with_capacity(m.triangles.len());
    for (t, tri) in m.triangles.iter().enumerate() {
        if !replaced[t] {
            triangles.push(*tri);
            face_ids.push(m.face_ids[t]);
        }
    }
    for (t, f) in new_triangles {
        triangles.push(t);
        face_ids.push(f);
    }
    *m = TriMesh::from_pool(&m.positions, &triangles, &face_ids);
}

/// The cap patches of a region: edge-connected triangles of one inlet or outlet tag, found in
/// triangle order, each sorted.
fn cap_patches(m: &TriMesh) -> Vec<Vec<usize>> {
    let is_cap = |f: u32| matches!(FaceTag::from_id(f), Some(FaceTag::Inlet(_) | FaceTag::Outlet(_)));
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (t, tri) in m.triangles.iter().enumerate() {
        if is_cap(m.face_ids[t]) {
            for k in 0..3 {
                by_edge.entry(key(tri[k], tri[(k + 1) % 3])).or_default().push(t);
            }
        }
    }
    let mut patch_of = vec![usize::MAX; m.triangles.len()];
    let mut patches: Vec<Vec<usize>> = Vec::new();
    for seed in 0..m.triangles.len() {
        if patch_of[seed] != usize::MAX || !is_cap(m.face_ids[seed]) {
            continue;
        }
        let id = patches.len();
        patch_of[seed] = id;
        let mut members = vec![seed];
        let mut next = 0;
        while next < members.len() {
            let t = members[next];
            next += 1;
            let tri = m.triangles[t];
            for k in 0..3 {
                for &u in &by_edge[&key(tri[k], tri[(k + 1) % 3])] {
                    if patch_of[u] == usize::MAX && m.face_ids[u] == m.face_ids[seed] {
                        patch_of[u] = id;
                        members.push(u);
                    }
                }
            }
        }
        members.sort_unstable();
        patches.push(members);
    }
    patches
}

/// A cap patch's boundary edges (directed as its triangles run), its vertices with their use
/// counts inside the patch, and the vertices a new triangulation must keep.
struct PatchOutline {
    boundary: Vec<(u32, u32)>,
    in_patch: BTreeMap<u32, usize>,
    kept: Vec<u32>,
}

/// The outline of a patch, or why it is not a manifold patch of its own.
fn patch_outline(m: &TriMesh, tris: &[usize], uses: &[usize]) -> Result<PatchOutline, &'static str> {
    let mut directed: HashSet<(u32, u32)> = HashSet::new();
    for &t in tris {
        let tri = m.triangles[t];
        for k in 0..3 {
            if !directed.insert((tri[k], tri[(k + 1) % 3])) {
                return Err("an edge is used twice in one direction (not a manifold patch)");
            }
        }
    }
    let boundary: Vec<(u32, u32)> = tris
        .iter()
        .flat_map(|&t| {
            let tri = m.triangles[t];
            (0..3).map(move |k| (tri[k], tri[(k + 1) % 3]))
        })
        .filter(|&(a, b)| !directed.contains(&(b, a)))
        .collect();
    let mut in_patch: BTreeMap<u32, usize> = BTreeMap::new();
    for &t in tris {
        for v in m.triangles[t] {
            *in_patch.entry(v).or_insert(0) += 1;
        }
    }
    let on_boundary: BTreeSet<u32> = boundary.iter().flat_map(|&(a, b)| [a, b]).collect();
    // Kept: the boundary, and interior vertices that a triangle outside the patch also uses.
    let kept: Vec<u32> =
        in_patch.iter().filter(|&(v, &n)| on_boundary.contains(v) || uses[*v as usize] > n).map(|(&v, _)| v).collect();
    Ok(PatchOutline { boundary, in_patch, kept })
}

/// The new points (ids from `m.positions.len()` on) and triangles of one cap patch, or why it
/// is left as it is.
fn retriangulate_patch(
    m: &TriMesh,
    tris: &[usize],
    uses: &[usize],
) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), &'static str> {
    let PatchOutline { boundary, in_patch, kept } = patch_outline(m, tris, uses)?;
    let pos = |v: u32| m.positions[v as usize];

    // The plane: Newell's normal (the patch's area vector) through a patch vertex.
    let area_vector: DVec3 = tris
        .iter()
        .map(|&t| {
            let [a, b, c] = m.triangles[t].map(pos);
            (b - a).cross(c - a)
        })
        .sum();
    let normal = area_vector.normalize_or_zero();
    if normal == DVec3::ZERO {
        return Err("the patch has no area");
    }
    let origin = pos(*kept.first().ok_or("the patch has no boundary")?);
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &v in in_patch.keys() {
        lo = lo.min(pos(v));
        hi = hi.max(pos(v));
    }
    let size = (hi - lo).length().max(lo.abs().max(hi.abs()).max_element());
    if in_patch.keys().any(|&v| normal.dot(pos(v) - origin).abs() > CAP_PLANE_FIT * size) {
        return Err("the patch is not planar");
    }
    // The plane's 2D frame; counter-clockwise in it is counter-clockwise seen from outside.
    let (e1, e2) = csg::cleanup::plane_frame(normal);
    let local: BTreeMap<u32, usize> = kept.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let points: Vec<DVec2> = kept
        .iter()
        .map(|&v| {
            let d = pos(v) - origin;
            DVec2::new(d.dot(e1), d.dot(e2))
        })
        .collect();
    let edges: Vec<[usize; 2]> = boundary.iter().map(|&(a, b)| [local[&a], local[&b]]).collect();

    // Spacing: the polygon's sides, not its edges. A boolean splits a boundary edge where another
    // solid's edges cross it, into pieces far shorter than the tube's edges; counting only the
    // vertices where the boundary turns gives the tube's own edge length back.
    let mut next: BTreeMap<usize, usize> = BTreeMap::new();
    let mut prev: BTreeMap<usize, usize> = BTreeMap::new();
    for &[a, b] in &edges {
        next.insert(a, b);
        prev.insert(b, a);
    }
    let length: f64 = edges.iter().map(|&[a, b]| points[a].distance(points[b])).sum();
    let splits = next
        .iter()
        .filter(|&(&v, &w)| {
            prev.get(&v).is_some_and(|&u| {
                let (d0, d1) = (points[v] - points[u], points[w] - points[v]);
                d0.dot(d1) > 0.0 && d0.perp_dot(d1).abs() <= CAP_SPLIT_ANGLE * d0.length() * d1.length()
            })
        })
        .count();
    let sides = (edges.len() - splits).max(3);
    let region =
        sweep::caps::RegionInput { points: &points, ids: &kept, edges: &edges, spacing: length / sides as f64 };
    let first = m.positions.len() as u32;
    let out = sweep::caps::triangulate_region(&region, first).ok_or("its boundary cannot be kept in the plane")?;
    let new: Vec<DVec3> = out.new_points.iter().map(|p| origin + p.x * e1 + p.y * e2).collect();
    let at = |v: u32| if v >= first { new[(v - first) as usize] } else { pos(v) };
    // Checks in 3D: every triangle faces the patch's way, and the area is the patch's.
    let mut area = 0.0;
    for t in &out.triangles {
        let [a, b, c] = t.map(at);
        let n = (b - a).cross(c - a);
        if n.dot(normal) <= 0.0 {
            return Err("a new triangle would face the wrong way");
        }
        area += 0.5 * n.length();
    }
    let area_before: f64 =
        tris.iter().map(|&t| m.triangles[t].map(pos)).map(|[a, b, c]| 0.5 * (b - a).cross(c - a).length()).sum();
    if (area - area_before).abs() > 1e-12 * area_before {
        return Err("the new triangles would not cover the patch exactly");
    }
    Ok((new, out.triangles))
}

/// A step that rewrites triangles (removing rim splits, re-triangulating caps) must keep each
/// region's volume and each cap's area to this relative tolerance: the rewrite covers the same
/// polygons, so only the rounding of the points the booleans constructed may differ.
const SAME_SURFACE: f64 = 1e-12;

/// The checks after a step that rewrites a region's triangles (5, 7): still closed, oriented
/// and free of self-intersections, with its volume and cap area (`before` and `after`, as
/// (volume, cap area)) unchanged. The steps keep these by construction; checking keeps a bug
/// from reaching a file.
fn check_rewrite(
    m: &TriMesh,
    before: (f64, f64, usize),
    after: (f64, f64, usize),
    field: &str,
    step: &str,
) -> Result<(), Error> {
    check_closed_oriented(m).map_err(|e| Error::Geometry(format!("{field}: not a closed solid after {step}: {e}")))?;
    if let Some(&(a, b)) = find_self_intersections(m, 1).first() {
        return Err(Error::Geometry(format!("{field}: triangles {a} and {b} intersect after {step}")));
    }
    let changed = |x: f64, y: f64, scale: f64| (x - y).abs() > SAME_SURFACE * scale;
    // A cap point rounded in its plane moves the volume by its area times its distance from
    // the origin, so far from the origin (many solids side by side) the volume's allowance
    // grows with the cap area times the mesh's size, not with the volume alone.
    let size = m.bounds().map_or(0.0, |(lo, hi)| lo.abs().max(hi.abs()).max_element());
    // A sum of n positive areas is exact to n eps of itself (each area to a few eps), which
    // passes the 1e-12 of SAME_SURFACE at some 10^4 cap triangles (edge length 0.2).
    let area_scale = before.1.abs() * (1.0 + (before.2 + after.2) as f64 * f64::EPSILON / SAME_SURFACE);
    if changed(after.0, before.0, before.0.abs() + before.1 * size) || changed(after.1, before.1, area_scale) {
        return Err(Error::Geometry(format!(
            "{field}: volume {} and cap area {} became {} and {} after {step} (changes of {:.1e} and {:.1e}, relative)",
            before.0,
            before.1,
            after.0,
            after.1,
            (after.0 - before.0) / before.0,
            (after.1 - before.1) / before.1
        )));
    }
    Ok(())
}

/// Global node ids over all region files: one id per position (its k-th copy within a region,
/// where a boolean split a touching point, gets the k-th id), so an interface vertex has the
/// same id in both region files.
fn global_ids(meshes: &[TriMesh]) -> (Vec<Vec<u32>>, usize) {
    let mut pool: BTreeMap<[u64; 3], Vec<u32>> = BTreeMap::new();
    let mut next = 1u32;
    let ids = meshes
        .iter()
        .map(|m| {
            let mut used: BTreeMap<[u64; 3], usize> = BTreeMap::new();
            m.positions
                .iter()
                .map(|p| {
                    let key = [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()];
                    let k = used.entry(key).or_insert(0);
                    let ids = pool.entry(key).or_default();
                    if ids.len() == *k {
                        ids.push(next);
                        next += 1;
                    }
                    *k += 1;
                    ids[*k - 1]
                })
                .collect()
        })
        .collect();
    (ids, next as usize - 1)
}

/// The options that mean nothing for boolean-built regions are refused, not ignored.
fn check_options(o: &Options) -> Result<()> {
    if let Some(v) = o.volume {
        let kind = v.name();
        return Err(Error::Input(format!(
            "volume = {kind}: a volume mesh cannot be built for regions made by booleans: aneumesh's mesher extrudes one cross-section template along a single loft (swept, structured), which regions combined from separate solids do not have. Write the surfaces and mesh them with a Delaunay mesher (TetGen, Gmsh), or give the layers as one loft (\"stations\" with several radii)"
        )));
    }
    if o.extend_inlet != 0.0 || o.extend_outlet != 0.0 {
        return Err(Error::Input(format!(
            "extend_inlet = {}, extend_outlet = {}: flow extensions are sized by each loft's own lumen diameter, so the solids' ends would no longer line up; add the extension as stations of every solid instead",
            o.extend_inlet, o.extend_outlet
        )));
    }
    if let Some(c) = o.ilt_cutoff.filter(|&c| c != 0.0) {
        return Err(Error::Input(format!(
            "ilt_cutoff = {c}: solids have no thrombus layer to cut off; shape the thrombus solid instead"
        )));
    }
    if let Some(f) = o.formats.iter().flatten().find(|f| f.is_volume_only()) {
        return Err(Error::Input(format!(
            "formats = {f}: regions made by booleans are written as surfaces only (stl, obj, vtk, vtp)"
        )));
    }
    Ok(())
}

/// Builds and checks a sections case with solids (the steps of the module doc).
pub fn build(input: &SolidsInput, o: &Options, tol: &Tolerances, t0: Instant) -> Result<Build> {
    check_options(o)?;
    let names: Vec<String> = input.solids.iter().map(|(n, _)| n.clone()).collect();
    if let Some(n) = names.iter().find(|n| n.is_empty() || !n.chars().all(is_name_char)) {
        return Err(Error::Input(format!(
            "solids.{n}: a solid's name is letters, digits and underscores, so that expressions can name it"
        )));
    }
    // Regions in id order (lumen first, then outwards), as the layered pipeline writes them.
    let mut regions = input.regions.clone();
    regions.sort_by_key(|(r, _)| r.id());
    let fields: Vec<String> = regions.iter().map(|(r, _)| format!("regions.{}", r.name())).collect();
    let exprs = regions
        .iter()
        .zip(&fields)
        .map(|((_, text), field)| csg::expr::parse(text, &names, field).map_err(|e| Error::Input(e.to_string())))
        .collect::<Result<Vec<_>>>()?;
    let res = resolution(o);
    let solids = loft_solids(input, &res, tol)?;
    check_solids(&solids)?;
    let t_loft = t0.elapsed();
    let built = combine(&solids, &names, &regions, &fields, &exprs, tol)?;
    let t_caps = t0.elapsed();
    let mut out = encode(input, o, &res, &solids, &names, &regions, &built)?;
    let t_encode = t0.elapsed();
    out.report.timings_ms = BTreeMap::from([
        ("inputs_and_loft".to_string(), report::ms(t_loft)),
        ("booleans".to_string(), report::ms(built.t_bool)),
        ("caps".to_string(), report::ms(t_caps - t_loft - built.t_bool)),
        ("encoding".to_string(), report::ms(t_encode - t_caps)),
    ]);
    if o.preview {
        let title = o.preview_title.clone().unwrap_or_default();
        let png = crate::preview::render(&title, &out.report, &out.surfaces, crate::preview::DEFAULT_SIZE);
        out.files.add("preview.png", png);
        out.report.preview = Some("preview.png".into());
    }
    out.files.add("report.json", out.report.to_json().into_bytes());
    Ok(Build::new(out.report, out.surfaces, None, out.files))
}

/// The regions after steps 3 to 7, with what the report says about them.
struct Combined {
    meshes: Vec<TriMesh>,
    chosen: Vec<(Expr, bool)>,
    interfaces: Vec<Interface>,
    warnings: Vec<String>,
    caps: Vec<Vec<CapPatch>>,
    removed: Vec<usize>,
    /// Elapsed when the booleans were done (the rest is cap clean-up).
    t_bool: std::time::Duration,
}

/// Steps 3 to 7: conforming expressions, booleans, rim clean-up, tags, caps.
fn combine(
    solids: &[Solid],
    names: &[String],
    regions: &[(Region, String)],
    fields: &[String],
    exprs: &[Expr],
    tol: &Tolerances,
) -> Result<Combined> {
    let t0 = Instant::now();
    let mut eval = Evaluator { solids, names: names.to_vec(), cache: BTreeMap::new() };
    let chosen = conforming_expressions(exprs, &mut eval, fields)?;
    let mut meshes = Vec::with_capacity(regions.len());
    for (i, (e, _)) in chosen.iter().enumerate() {
        let m = eval.eval(e, &fields[i])?;
        if m.triangles.is_empty() {
            return Err(Error::Input(format!(
                "{} = {:?}: the region is empty (the solids do not overlap as the expression needs)",
                fields[i], regions[i].1
            )));
        }
        // The booleans guarantee this; checking here keeps a bug from reaching a file.
        check_closed_oriented(&m).map_err(|e| Error::Geometry(format!("{}: not a closed solid: {e}", fields[i])))?;
        meshes.push(m);
    }
    let mut overlap_warnings = Vec::new();
    check_overlaps(&meshes, fields, &mut overlap_warnings)?;
    let t_bool = t0.elapsed();
    let region_ids: Vec<Region> = regions.iter().map(|(r, _)| *r).collect();
    // Steps 5 and 7 rewrite triangles but never the surface: what each must keep.
    let measure = |m: &TriMesh, cap: &dyn Fn(u32) -> bool| {
        let caps: Vec<f64> =
            m.triangles.iter().zip(&m.face_ids).filter(|(_, &f)| cap(f)).map(|(t, _)| m.triangle_area(t)).collect();
        (m.signed_volume(), caps.iter().sum::<f64>(), caps.len())
    };
    let source_is_cap = |g: u32| {
        let s = solids.partition_point(|s| s.first <= g) - 1;
        matches!(solids[s].kind[(g - solids[s].first) as usize], FaceTag::Inlet(_) | FaceTag::Outlet(_))
    };
    let tag_is_cap = |f: u32| matches!(FaceTag::from_id(f), Some(FaceTag::Inlet(_) | FaceTag::Outlet(_)));
    let before: Vec<(f64, f64, usize)> = meshes.iter().map(|m| measure(m, &source_is_cap)).collect();
    let removed = csg::cleanup::remove_rim_splits(&mut meshes, &sources_of(solids), tol);
    for (i, m) in meshes.iter().enumerate() {
        check_rewrite(m, before[i], measure(m, &source_is_cap), &fields[i], "its rim splits were removed")?;
    }
    let sources: Vec<Vec<u32>> = meshes.iter().map(|m| m.face_ids.clone()).collect();
    let (interfaces, mut warnings) = tag_regions(&region_ids, &mut meshes, solids)?;
    warnings.extend(overlap_warnings);
    let mut caps = Vec::with_capacity(meshes.len());
    for (i, m) in meshes.iter_mut().enumerate() {
        let before = measure(m, &tag_is_cap);
        caps.push(retriangulate_caps(m, &sources[i], solids));
        check_rewrite(m, before, measure(m, &tag_is_cap), &fields[i], "its caps were retriangulated")?;
    }
    Ok(Combined { meshes, chosen, interfaces, warnings, caps, removed, t_bool })
}

/// The files, surfaces and report of the combined regions (timings and preview left to the
/// caller).
struct Encoded {
    report: Report,
    surfaces: Vec<RegionSurface>,
    files: OutputSet,
}

fn encode(
    input: &SolidsInput,
    o: &Options,
    res: &Resolution,
    solids: &[Solid],
    names: &[String],
    regions: &[(Region, String)],
    c: &Combined,
) -> Result<Encoded> {
    let (gids, pool_size) = global_ids(&c.meshes);
    let formats = o.formats();
    let mut files = OutputSet::new();
    let mut region_reports = Vec::new();
    let mut surfaces = Vec::new();
    for (i, m) in c.meshes.iter().enumerate() {
        let r = regions[i].0;
        let written = add_surface(&mut files, (r.name(), m, &gids[i]), &formats, o, false)?;
        region_reports.push(RegionReport {
            name: r.name().into(),
            region: r.name().into(),
            id: r.id(),
            volume: m.signed_volume(),
            loft_volume: None,
            volume_error_relative: None,
            area: m.area(),
            triangles: m.triangles.len(),
            vertices: m.positions.len(),
            faces: FaceReport::all(m, &|id| Some(face_name(id))),
            files: written,
            expression: Some(regions[i].1.clone()),
            evaluated_as: Some(c.chosen[i].0.text(names)),
            rewritten_for_conformity: Some(c.chosen[i].1),
            caps: Some(c.caps[i].iter().map(CapPatch::json).collect()),
            rim_splits_removed: Some(c.removed[i]),
            cad_kind: None,
            cad_max_deviation_mm: None,
        });
        surfaces.push(RegionSurface {
            name: r.name().into(),
            region: r.name().into(),
            mesh: m.clone(),
            global_node_ids: gids[i].clone(),
        });
    }
    let report = Report {
        tool: "aneumesh".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        units: "mm".into(),
        mode: "sections".into(),
        inputs: json!({
            "config": input.config,
            "frame": if input.frame == FrameMode::FixedZ { "z" } else { "tangent" },
            "solids": names,
            "regions": regions.iter().map(|(r, e)| (r.name().to_string(), json!(e))).collect::<serde_json::Map<_, _>>(),
        }),
        resolution: ResolutionReport {
            edge_length: res.edge_length,
            segments: solids.first().map(|s| s.segments),
            rings: None,
            chord_tol: res.chord_tol,
            interpolation: format!("{:?}", input.interp).to_lowercase(),
            formats: formats.iter().map(|f| f.to_string()).collect(),
        },
        regions: region_reports,
        total_volume: c.meshes.iter().map(|m| m.signed_volume()).sum(),
        vertices_shared_pool: pool_size,
        descriptors: None,
        layers: None,
        profile: None,
        loft: None,
        flow_extensions: None,
        volume_mesh: None,
        solids: Some(solids.iter().map(solid_report).collect()),
        interfaces: Some(
            c.interfaces
                .iter()
                .map(|f| InterfaceReport {
                    regions: [regions[f.regions.0].0.name().into(), regions[f.regions.1].0.name().into()],
                    face: f.tag.name(),
                    id: f.tag.id(),
                    triangles: f.twins,
                    unmatched_triangles: f.unmatched,
                    conforming: f.unmatched == 0,
                })
                .collect(),
        ),
        bifurcation: None,
        warnings: c.warnings.clone(),
        preview: None,
        timings_ms: BTreeMap::new(),
    };
    Ok(Encoded { report, surfaces, files })
}

fn solid_report(s: &Solid) -> SolidReport {
    let v = s.mesh.signed_volume();
    SolidReport {
        name: s.name.clone(),
        stations: s.stations,
        volume: v,
        loft_volume: s.loft_volume,
        volume_error_relative: (v - s.loft_volume) / s.loft_volume,
        triangles: s.mesh.triangles.len(),
        segments: s.segments,
        rings: s.rings.len(),
        profile: SolidProfile { arc_length: s.rings.clone(), radii: s.radii.clone() },
    }
}
