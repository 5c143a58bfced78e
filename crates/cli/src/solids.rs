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
//!    however many booleans it went through.
//! 3. Make touching regions conform (`conforming_expressions`): a boolean cuts both of its
//!    operands along their intersection curves (and, where end caps are coplanar, along each
//!    other's cap edges), so the lumen solid's surface inside `outer - lumen` is not the lumen
//!    solid's own surface at the caps. A region whose surface is subtracted elsewhere is
//!    therefore evaluated through the same boolean (`lumen` as `outer & lumen`), and kept so
//!    only if that leaves its volume unchanged.
//! 4. Evaluate the regions (each distinct subexpression once), refuse empty ones, check each
//!    result closed and oriented.
//! 5. Tag every triangle from its source and its neighbour region (`tag_regions`), check the
//!    interfaces for exact twins, and write the surfaces and report.json.

use crate::args::{Common, Format, VolumeArg};
use crate::{add_surface, resolution, Failure};
use aneumesh_core::{check_closed_oriented, FaceTag, Region, Tolerances, TriMesh};
use aneumesh_io::{OutputSet, Surface};
use centerline::FrameMode;
use csg::{CsgError, Op};
use glam::DVec3;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::collections::BTreeMap;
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

/// An expression over solids.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Expr {
    Solid(usize),
    Apply(Box<Expr>, Op, Box<Expr>),
}

impl Expr {
    /// Fully parenthesised text, the key of the evaluation cache and what the report shows.
    fn text(&self, names: &[String]) -> String {
        match self {
            Expr::Solid(i) => names[*i].clone(),
            Expr::Apply(a, op, b) => {
                let sym = match op {
                    Op::Union => "+",
                    Op::Difference => "-",
                    Op::Intersection => "&",
                };
                format!("({} {sym} {})", a.text(names), b.text(names))
            }
        }
    }

    /// The start of a chain of differences, `b` of `b - r1 - r2`: the solid that bounds the
    /// region from outside (the whole expression when it is not a difference).
    fn base(&self) -> &Expr {
        match self {
            Expr::Apply(a, Op::Difference, _) => a.base(),
            e => e,
        }
    }

    /// This expression with its `base` replaced by `by`.
    fn with_base(&self, by: Expr) -> Expr {
        match self {
            Expr::Apply(a, Op::Difference, b) => Expr::Apply(Box::new(a.with_base(by)), Op::Difference, b.clone()),
            _ => by,
        }
    }
}

/// Parses `text` (the value of the field `field`) over the solid names `solids`.
pub fn parse_expr(text: &str, solids: &[String], field: &str) -> Result<Expr, Failure> {
    let chars: Vec<char> = text.chars().collect();
    let mut p = Parser { chars: &chars, at: 0, solids, field, text };
    let e = p.expr()?;
    p.skip_space();
    match p.peek() {
        None => Ok(e),
        Some(')') => Err(p.fail("an unmatched \")\"")),
        Some(_) => Err(p.fail("an operator (+, -, &) or the end")),
    }
}

struct Parser<'a> {
    chars: &'a [char],
    at: usize,
    solids: &'a [String],
    field: &'a str,
    text: &'a str,
}

impl Parser<'_> {
    fn skip_space(&mut self) {
        while self.chars.get(self.at).is_some_and(|c| c.is_whitespace()) {
            self.at += 1;
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.at).copied()
    }

    /// A syntax error saying what was expected where.
    fn fail(&self, expected: &str) -> Failure {
        let place = match self.peek() {
            None => "at the end".to_string(),
            Some(c) => format!("at character {} ({c:?})", self.at + 1),
        };
        Failure::Input(format!(
            "{} = {:?}: expected {expected} {place}; expressions combine solid names with + (union), - (difference), & (intersection) and parentheses",
            self.field, self.text
        ))
    }

    /// expr := term (op term)*, left-associative, one precedence for all three operators.
    fn expr(&mut self) -> Result<Expr, Failure> {
        let mut e = self.term()?;
        loop {
            self.skip_space();
            let op = match self.peek() {
                Some('+') => Op::Union,
                Some('-') => Op::Difference,
                Some('&') => Op::Intersection,
                _ => return Ok(e),
            };
            self.at += 1;
            let rhs = self.term()?;
            e = Expr::Apply(Box::new(e), op, Box::new(rhs));
        }
    }

    /// term := name | "(" expr ")".
    fn term(&mut self) -> Result<Expr, Failure> {
        self.skip_space();
        match self.peek() {
            Some('(') => {
                self.at += 1;
                let e = self.expr()?;
                self.skip_space();
                if self.peek() != Some(')') {
                    return Err(self.fail("\")\""));
                }
                self.at += 1;
                Ok(e)
            }
            Some(c) if is_name_char(c) => {
                let start = self.at;
                while self.peek().is_some_and(is_name_char) {
                    self.at += 1;
                }
                let name: String = self.chars[start..self.at].iter().collect();
                match self.solids.iter().position(|s| *s == name) {
                    Some(i) => Ok(Expr::Solid(i)),
                    None => Err(Failure::Input(format!(
                        "{} = {:?}: unknown solid {name:?}; the solids are {}",
                        self.field,
                        self.text,
                        self.solids.join(", ")
                    ))),
                }
            }
            _ => Err(self.fail("a solid name or \"(\"")),
        }
    }
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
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

/// Lofts every solid. All solids share one segment count around (the largest any of them asks
/// for, unless --segments fixes it), as the layered pipeline samples every boundary with the
/// outer wall's count; then a wall built as `outer - lumen` is the same polyhedron as the
/// layered wall of the same stations wherever their rings coincide (they do whenever the edge
/// length, not the profile's curvature, sets the ring spacing).
fn loft_solids(input: &SolidsInput, res: &Resolution, tol: &Tolerances) -> Result<Vec<Solid>, Failure> {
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
        .collect::<Result<Vec<_>, Failure>>()?;
    let mut res = *res;
    if res.segments.is_none() {
        let n = built.iter().map(|(_, _, loft, stack)| sweep::model::grid_size(loft, stack, &res).0).max();
        res.segments = n;
    }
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
        let radii = (0..model.rings.len()).map(|k| model.equivalent_radius(k, 0)).collect();
        solids.push(Solid {
            name,
            mesh,
            kind,
            first,
            loft_volume: model.regions[0].loft_volume,
            rings: model.rings.clone(),
            radii,
            segments: model.segments,
            stations,
        });
        first = first.checked_add(count).ok_or_else(|| Failure::Input("solids: too many triangles".into()))?;
    }
    Ok(solids)
}

/// Names the solid in a sweep error, which names only the station.
fn prefix_input(f: Failure, solid: &str) -> Failure {
    match f {
        Failure::Input(m) => Failure::Input(format!("solids.{solid}: {m}")),
        Failure::Geometry(m) => Failure::Geometry(format!("solids.{solid}: {m}")),
    }
}

/// Evaluates expressions, each distinct subexpression once.
struct Evaluator<'a> {
    solids: &'a [Solid],
    names: Vec<String>,
    cache: BTreeMap<String, TriMesh>,
}

impl Evaluator<'_> {
    fn eval(&mut self, e: &Expr, field: &str) -> Result<TriMesh, Failure> {
        let key = e.text(&self.names);
        if let Some(m) = self.cache.get(&key) {
            return Ok(m.clone());
        }
        let mesh = match e {
            Expr::Solid(i) => self.solids[*i].mesh.clone(),
            Expr::Apply(a, op, b) => {
                let (ma, mb) = (self.eval(a, field)?, self.eval(b, field)?);
                csg::boolean(&ma, &mb, *op)
                    .map_err(|err| match err {
                        CsgError::Invalid { input, problem } => {
                            let side = if input == "A" { a.text(&self.names) } else { b.text(&self.names) };
                            Failure::Geometry(format!("{field}: {side} is not a closed solid: {problem}"))
                        }
                        e => Failure::Geometry(format!("{field}: {key}: {e}")),
                    })?
                    .mesh
            }
        };
        self.cache.insert(key, mesh.clone());
        Ok(mesh)
    }
}

/// Step 3 of the module doc: the expressions to evaluate. Where region X is `P - Q` and Q is
/// the base of region Y (Y = Q - r1 - ..., or Y = Q), Y's base becomes `P' & Q`, with P' the
/// left side of X as rewritten itself. `P & Q` is Q wherever Q lies inside P, and it is cut by
/// the very boolean that cut X, so X's inner surface and Y's outer surface are the same
/// triangles. Returns, per region, the expression and whether it was rewritten.
fn conforming_expressions(
    exprs: &[Expr],
    eval: &mut Evaluator,
    fields: &[String],
) -> Result<Vec<(Expr, bool)>, Failure> {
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
) -> Result<Expr, Failure> {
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
            let got = eval.eval(&candidate, &fields[y])?.signed_volume();
            // Only where Q lies inside P is the rewrite the same solid; elsewhere (a lumen that
            // pokes out of its wall) the region stays as the user wrote it.
            if (got - want).abs() <= SAME_SOLID_VOLUME * want.abs() {
                result = (candidate, true);
            }
        }
    }
    visiting[y] = false;
    done[y] = Some(result.clone());
    Ok(result.0)
}

/// A triangle's corners as exact bits, sorted, and whether its cyclic order is the sorted one:
/// two triangles are twins (the same triangle seen from its two sides) when the corners are
/// equal and the parities differ.
fn tri_key(m: &TriMesh, t: usize) -> ([[u64; 3]; 3], bool) {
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

/// Step 5: the face tag of every triangle of every region, from provenance.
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
) -> Result<(Vec<Interface>, Vec<String>), Failure> {
    let source = |g: u32| {
        let s = solids.partition_point(|s| s.first <= g) - 1;
        (s, (g - solids[s].first) as usize)
    };
    // Orientation of each piece against its source triangle: they are coplanar, so the sign of
    // the dot product of their normals is decided far from zero.
    let normal = |m: &TriMesh, t: usize| {
        let [a, b, c] = m.triangles[t].map(|v| m.positions[v as usize]);
        (b - a).cross(c - a)
    };
    let same: Vec<Vec<bool>> = meshes
        .iter()
        .map(|m| {
            (0..m.triangles.len())
                .map(|t| {
                    let (s, i) = source(m.face_ids[t]);
                    normal(m, t).dot(normal(&solids[s].mesh, i)) > 0.0
                })
                .collect()
        })
        .collect();
    let mut by_key: BTreeMap<[[u64; 3]; 3], Vec<(usize, usize, bool)>> = BTreeMap::new();
    let mut by_source: BTreeMap<u32, Vec<(usize, usize)>> = BTreeMap::new();
    for (r, m) in meshes.iter().enumerate() {
        for t in 0..m.triangles.len() {
            let (key, parity) = tri_key(m, t);
            by_key.entry(key).or_default().push((r, t, parity));
            by_source.entry(m.face_ids[t]).or_default().push((r, t));
        }
    }
    // A piece without a twin may still lie on another region's piece of the same source
    // triangle, facing the other way: the two regions touch there but their triangles differ
    // (a non-conforming interface). Its centroid inside that piece says so; this is only used
    // to tag and report such pieces, so a plain floating-point test is enough.
    let overlapping = |r: usize, t: usize| -> Option<usize> {
        let m = &meshes[r];
        let [a, b, c] = m.triangles[t].map(|v| m.positions[v as usize]);
        let centroid = (a + b + c) / 3.0;
        by_source[&m.face_ids[t]].iter().find_map(|&(q, u)| {
            if q == r || same[q][u] == same[r][t] {
                return None;
            }
            let [p0, p1, p2] = meshes[q].triangles[u].map(|v| meshes[q].positions[v as usize]);
            let n = (p1 - p0).cross(p2 - p0);
            let inside = [(p0, p1), (p1, p2), (p2, p0)].iter().all(|&(x, y)| (y - x).cross(centroid - x).dot(n) > 0.0);
            inside.then_some(q)
        })
    };
    let mut pairs: BTreeMap<(usize, usize), (usize, usize)> = BTreeMap::new();
    let mut tags: Vec<Vec<FaceTag>> = Vec::new();
    let mut errors = Vec::new();
    for (r, m) in meshes.iter().enumerate() {
        let mut out = Vec::with_capacity(m.triangles.len());
        for t in 0..m.triangles.len() {
            let (key, parity) = tri_key(m, t);
            let twin = by_key[&key].iter().find(|&&(q, _, p)| q != r && p != parity).map(|&(q, _, _)| q);
            let partner = twin.or_else(|| overlapping(r, t));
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
                None if same[r][t] => match solids[s].kind[i] {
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
        return Err(Failure::Input(format!(
            "regions: {} and {} touch, and no face tag names that interface; regions meet as lumen | anything, ilt | intima, ilt | wall, intima | media, media | adventitia (from the lumen outwards)",
            a.name(),
            b.name()
        )));
    }
    for (m, t) in meshes.iter_mut().zip(tags) {
        m.face_ids = t.iter().map(|t| t.id()).collect();
    }
    let mut interfaces = Vec::new();
    let mut warnings = Vec::new();
    for (&(a, b), &(twins, unmatched)) in &pairs {
        // Both sides counted their twins; report the interface's triangles once.
        let tag = interface_tag(regions[a], regions[b]).expect("checked above");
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
    Ok((interfaces, warnings))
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

/// The flags that mean nothing for boolean-built regions are refused, not ignored.
fn check_flags(c: &Common) -> Result<(), Failure> {
    if let Some(v) = c.volume {
        let kind = match v {
            VolumeArg::Tet4 => "tet4",
            VolumeArg::Tet10 => "tet10",
            VolumeArg::Hex8 => "hex8",
        };
        return Err(Failure::Input(format!(
            "volume = {kind}: a volume mesh cannot be built for regions made by booleans: aneumesh's mesher extrudes one cross-section template along a single loft (swept, structured), which regions combined from separate solids do not have. Write the surfaces and mesh them with a Delaunay mesher (TetGen, Gmsh), or give the layers as one loft (\"stations\" with several radii)"
        )));
    }
    if c.extend_inlet != 0.0 || c.extend_outlet != 0.0 {
        return Err(Failure::Input(format!(
            "extend_inlet = {}, extend_outlet = {}: flow extensions are sized by each loft's own lumen diameter, so the solids' ends would no longer line up; add the extension as stations of every solid instead",
            c.extend_inlet, c.extend_outlet
        )));
    }
    if c.ilt_cutoff != 0.0 {
        return Err(Failure::Input(format!(
            "ilt_cutoff = {}: solids have no thrombus layer to cut off; shape the thrombus solid instead",
            c.ilt_cutoff
        )));
    }
    if let Some(f) =
        c.formats.iter().flatten().find(|f| matches!(f, Format::Msh | Format::Msh22 | Format::Vtu | Format::Inp))
    {
        return Err(Failure::Input(format!(
            "formats = {f}: regions made by booleans are written as surfaces only (stl, obj, vtk, vtp)"
        )));
    }
    Ok(())
}

/// Builds, checks and writes a sections case with solids.
pub fn run(input: &SolidsInput, common: &Common, tol: &Tolerances) -> Result<(), Failure> {
    let t0 = Instant::now();
    check_flags(common)?;
    let names: Vec<String> = input.solids.iter().map(|(n, _)| n.clone()).collect();
    if let Some(n) = names.iter().find(|n| n.is_empty() || !n.chars().all(is_name_char)) {
        return Err(Failure::Input(format!(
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
        .map(|((_, text), field)| parse_expr(text, &names, field))
        .collect::<Result<Vec<_>, _>>()?;
    let pool = crate::thread_pool(common.threads)?;
    let res = resolution(common);
    let out = pool.install(|| build(input, common, &res, tol, &names, &regions, &fields, &exprs, t0))?;
    out.commit(&common.out).map_err(|e| Failure::Geometry(format!("writing {}: {e}", common.out.display())))?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn build(
    input: &SolidsInput,
    common: &Common,
    res: &Resolution,
    tol: &Tolerances,
    names: &[String],
    regions: &[(Region, String)],
    fields: &[String],
    exprs: &[Expr],
    t0: Instant,
) -> Result<OutputSet, Failure> {
    let solids = loft_solids(input, res, tol)?;
    let t_loft = t0.elapsed();
    let mut eval = Evaluator { solids: &solids, names: names.to_vec(), cache: BTreeMap::new() };
    let chosen = conforming_expressions(exprs, &mut eval, fields)?;
    let mut meshes = Vec::with_capacity(regions.len());
    for (i, (e, _)) in chosen.iter().enumerate() {
        let m = eval.eval(e, &fields[i])?;
        if m.triangles.is_empty() {
            return Err(Failure::Input(format!(
                "{} = {:?}: the region is empty (the solids do not overlap as the expression needs)",
                fields[i], regions[i].1
            )));
        }
        // The booleans guarantee this; checking here keeps a bug from reaching a file.
        check_closed_oriented(&m).map_err(|e| Failure::Geometry(format!("{}: not a closed solid: {e}", fields[i])))?;
        meshes.push(m);
    }
    let t_bool = t0.elapsed();
    let region_ids: Vec<Region> = regions.iter().map(|(r, _)| *r).collect();
    let (interfaces, warnings) = tag_regions(&region_ids, &mut meshes, &solids)?;
    let (gids, pool_size) = global_ids(&meshes);

    let formats: Vec<Format> =
        common.formats.clone().unwrap_or_else(|| vec![Format::Stl, Format::Obj, Format::Vtk, Format::Vtp]);
    let mut out = OutputSet::new();
    let face_name = |id: u32| FaceTag::from_id(id).map(|t| t.name()).unwrap_or_else(|| format!("face_{id}"));
    let mut region_json = Vec::new();
    for (i, m) in meshes.iter().enumerate() {
        let r = region_ids[i];
        let surface = Surface { name: r.name(), mesh: m, global_node_ids: &gids[i], face_name: &face_name };
        let files = add_surface(&mut out, &surface, &formats, common, false);
        let faces: Vec<Value> = m
            .face_id_set()
            .into_iter()
            .map(|id| {
                json!({
                    "id": id,
                    "name": face_name(id),
                    "area": m.area_of(id),
                    "triangles": m.face_ids.iter().filter(|&&f| f == id).count(),
                })
            })
            .collect();
        region_json.push(json!({
            "name": r.name(),
            "region": r.name(),
            "id": r.id(),
            "expression": regions[i].1,
            "evaluated_as": chosen[i].0.text(names),
            "rewritten_for_conformity": chosen[i].1,
            "volume": m.signed_volume(),
            "area": m.area(),
            "triangles": m.triangles.len(),
            "vertices": m.positions.len(),
            "faces": faces,
            "files": files,
        }));
    }
    let t_encode = t0.elapsed();
    let solids_json: Vec<Value> = solids
        .iter()
        .map(|s| {
            let v = s.mesh.signed_volume();
            json!({
                "name": s.name,
                "stations": s.stations,
                "volume": v,
                "loft_volume": s.loft_volume,
                "volume_error_relative": (v - s.loft_volume) / s.loft_volume,
                "triangles": s.mesh.triangles.len(),
                "segments": s.segments,
                "rings": s.rings.len(),
            })
        })
        .collect();
    let interfaces_json: Vec<Value> = interfaces
        .iter()
        .map(|f| {
            json!({
                "regions": [region_ids[f.regions.0].name(), region_ids[f.regions.1].name()],
                "face": f.tag.name(),
                "id": f.tag.id(),
                "triangles": f.twins,
                "unmatched_triangles": f.unmatched,
                "conforming": f.unmatched == 0,
            })
        })
        .collect();
    let ms = |d: std::time::Duration| (d.as_secs_f64() * 1e6).round() / 1e3;
    let mut report = json!({
        "tool": "aneumesh",
        "version": env!("CARGO_PKG_VERSION"),
        "units": "mm",
        "mode": "sections",
        "inputs": {
            "config": input.config,
            "frame": if input.frame == FrameMode::FixedZ { "z" } else { "tangent" },
            "solids": names,
            "regions": regions.iter().map(|(r, e)| (r.name().to_string(), json!(e))).collect::<serde_json::Map<_, _>>(),
        },
        "resolution": {
            "edge_length": res.edge_length,
            "segments": solids.first().map(|s| s.segments),
            "chord_tol": res.chord_tol,
            "interpolation": format!("{:?}", input.interp).to_lowercase(),
            "formats": formats.iter().map(|f| f.to_string()).collect::<Vec<_>>(),
        },
        "solids": solids_json,
        "regions": region_json,
        "total_volume": meshes.iter().map(|m| m.signed_volume()).sum::<f64>(),
        "vertices_shared_pool": pool_size,
        "interfaces": interfaces_json,
        "warnings": warnings,
        "timings_ms": {
            "inputs_and_loft": ms(t_loft),
            "booleans": ms(t_bool - t_loft),
            "encoding": ms(t_encode - t_bool),
        },
    });
    if common.preview {
        let title = common.preview_title.clone().unwrap_or_else(|| {
            std::fs::canonicalize(&common.out)
                .unwrap_or(common.out.clone())
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
        out.add("preview.png", preview(&title, &region_ids, &meshes, &solids));
        report["preview"] = json!("preview.png");
    }
    if common.verbose {
        eprintln!("aneumesh: sections mode with {} solids, wrote {}", solids.len(), common.out.display());
        for r in report["regions"].as_array().into_iter().flatten() {
            eprintln!(
                "  {:<12} = {:<28} volume {:>12.3} mm^3  {:>7} triangles",
                r["name"].as_str().unwrap_or(""),
                r["evaluated_as"].as_str().unwrap_or(""),
                r["volume"].as_f64().unwrap_or(0.0),
                r["triangles"].as_u64().unwrap_or(0)
            );
        }
        for w in &warnings {
            eprintln!("  warning: {w}");
        }
    }
    let text = serde_json::to_string_pretty(&report).expect("report serialises") + "\n";
    out.add("report.json", text.into_bytes());
    Ok(out)
}

/// The preview: the regions with the cutaway, and each solid's equivalent radius along its arc
/// length as the profile plot.
fn preview(title: &str, regions: &[Region], meshes: &[TriMesh], solids: &[Solid]) -> Vec<u8> {
    let layers: Vec<aneumesh_render::Layer> = regions
        .iter()
        .zip(meshes)
        .map(|(r, mesh)| aneumesh_render::Layer {
            name: r.name(),
            mesh,
            color: aneumesh_render::region_color(r.name()),
        })
        .collect();
    let n = solids.len().max(2) - 1;
    let profiles: Vec<aneumesh_render::Profile> = solids
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let t = i as f64 / n as f64;
            aneumesh_render::Profile {
                name: &s.name,
                color: [(220.0 * (1.0 - t) + 30.0 * t) as u8, 90, (40.0 * (1.0 - t) + 200.0 * t) as u8],
                s: &s.rings,
                r: &s.radii,
            }
        })
        .collect();
    let notes: Vec<String> =
        regions.iter().zip(meshes).map(|(r, m)| format!("{} {:.1} mm3", r.name(), m.signed_volume())).collect();
    let (w, h) = crate::preview::DEFAULT_SIZE;
    aneumesh_render::preview(title, &layers, &profiles, &notes, w, h).to_png()
}
