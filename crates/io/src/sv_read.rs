//! Reading SimVascular's XML project files: paths (`Paths/*.pth`) and segmentations
//! (`Segmentations/*.ctgr`), as SimVascular 2022 and later (tinyxml2) and the older
//! TinyXML-based releases write them.
//!
//! A `.pth` holds `<path>` → `<timestep>` → `<path_element>` → `<path_points>` →
//! `<path_point id>` with `<pos>`, `<tangent>` and `<rotation>` children (each with `x`, `y`,
//! `z` attributes); a `.ctgr` holds `<contourgroup>` → `<timestep>` → `<contour id closed>`, each
//! with one `<path_point>` (the frame the contour was drawn in) and `<contour_points>` →
//! `<point x y z>`, the 3D points of the curve. Only the first `<timestep>` is read, as for a
//! rigid model. Control points, lofting parameters and GUI attributes are skipped, as is any
//! element or attribute not named here, wherever it appears; attribute order, whitespace and
//! self-closing versus open/close tags do not matter. A leading `<format version="1.0"/>`
//! element is accepted but not required.
//!
//! Numbers are returned exactly as written, in the file's units: the project works in
//! millimetres, and a caller reading a centimetre project scales them (`--units cm`). No input makes the reader panic:
//! malformed XML, a missing or non-finite coordinate, a duplicate path point id, a contour
//! without a path point or with fewer than 3 points, an empty file or the wrong kind of file are
//! refused with an [`SvError`] that gives the line, the element and the offending value. At
//! most [`MAX_POINTS`] points are read, and memory grows only with what the file contains.

use glam::DVec3;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::HashMap;
use std::fmt;

/// The most points (path points plus contour points) a file may hold.
pub const MAX_POINTS: usize = 10_000_000;

/// One sample of a path: its position and the frame SimVascular reslices the image in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// The `id` attribute: the point's index along the path as SimVascular numbered it.
    pub id: u32,
    pub pos: DVec3,
    /// The unit tangent of the path at `pos` (as written; not renormalised).
    pub tangent: DVec3,
    /// The in-plane reference direction, perpendicular to `tangent` (as written).
    pub rotation: DVec3,
}

/// A path read by [`read_pth`].
#[derive(Clone, Debug, PartialEq)]
pub struct SvPath {
    /// The `name` attribute of `<path>`, if present. SimVascular itself does not write one: a
    /// path is named by its file name (as the project's `.svproj` lists it).
    pub name: Option<String>,
    /// The `id` attribute of `<path>` (which a `.ctgr`'s `path_id` refers to), if present.
    pub id: Option<u32>,
    /// The `<path_points>` of the first timestep, in file order; never empty, ids distinct.
    pub points: Vec<PathPoint>,
}

/// One segmentation contour of a [`ContourGroup`].
#[derive(Clone, Debug, PartialEq)]
pub struct SvContour {
    pub id: u32,
    /// The `closed` attribute; `true` when absent, as SimVascular reads it.
    pub closed: bool,
    /// The path point the contour was drawn at: its plane passes through `pos` with normal
    /// `tangent`.
    pub path_point: PathPoint,
    /// The `<contour_points>`, in file order; at least 3.
    pub points: Vec<DVec3>,
}

/// A segmentation read by [`read_ctgr`].
#[derive(Clone, Debug, PartialEq)]
pub struct ContourGroup {
    /// The `path_name` attribute: the path the contours were drawn along.
    pub path_name: Option<String>,
    /// The `path_id` attribute; `None` when absent or negative (SimVascular's "no path").
    pub path_id: Option<u32>,
    /// The `<contour>`s of the first timestep, in file order; never empty.
    pub contours: Vec<SvContour>,
}

/// Why a `.pth` or `.ctgr` file cannot be read. Displayed as
/// `line L: <element>: <problem> (<value>)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SvError {
    /// 1-based line of the element concerned (or of the XML error).
    pub line: usize,
    /// E.g. `<pos> in <path_point id="3">`, `<contour id="2">`, `XML`.
    pub element: String,
    pub problem: String,
    /// The offending value as written (quoted), if there is one.
    pub value: Option<String>,
}

impl fmt::Display for SvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}: {}", self.line, self.element, self.problem)?;
        if let Some(v) = &self.value {
            write!(f, " ({v})")?;
        }
        Ok(())
    }
}

impl std::error::Error for SvError {}

/// Reads a SimVascular path (`.pth`); see the [module documentation](self).
pub fn read_pth(bytes: &[u8]) -> Result<SvPath, SvError> {
    pth_limited(bytes, MAX_POINTS)
}

fn pth_limited(bytes: &[u8], limit: usize) -> Result<SvPath, SvError> {
    let mut p = Parser::new(bytes, Kind::Pth, limit);
    p.run()?;
    let root = p.root_line;
    if p.path_points.is_empty() {
        return Err(p.err_at_line(root, "<path>", "no <path_point> in the first timestep's <path_points>", None));
    }
    Ok(SvPath { name: p.name, id: p.id, points: p.path_points })
}

/// Reads a SimVascular segmentation (`.ctgr`); see the [module documentation](self).
pub fn read_ctgr(bytes: &[u8]) -> Result<ContourGroup, SvError> {
    ctgr_limited(bytes, MAX_POINTS)
}

fn ctgr_limited(bytes: &[u8], limit: usize) -> Result<ContourGroup, SvError> {
    let mut p = Parser::new(bytes, Kind::Ctgr, limit);
    p.run()?;
    let root = p.root_line;
    if p.contours.is_empty() {
        return Err(p.err_at_line(root, "<contourgroup>", "no <contour> in the first timestep", None));
    }
    Ok(ContourGroup { path_name: p.name, path_id: p.id, contours: p.contours })
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Pth,
    Ctgr,
}

impl Kind {
    fn root(self) -> &'static str {
        match self {
            Kind::Pth => "path",
            Kind::Ctgr => "contourgroup",
        }
    }

    fn ext(self) -> &'static str {
        match self {
            Kind::Pth => ".pth",
            Kind::Ctgr => ".ctgr",
        }
    }
}

/// What an open element is, for deciding what its children mean.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Ctx {
    /// Unknown, skipped, or already read (a coordinate element): its content is ignored.
    Skip,
    Root,
    Timestep,
    PathElement,
    PathPoints,
    PathPoint,
    Contour,
    ContourPoints,
}

/// A `<path_point>` being read.
struct PartialPoint {
    id: u32,
    at: usize,
    pos: Option<DVec3>,
    tangent: Option<DVec3>,
    rotation: Option<DVec3>,
}

/// A `<contour>` being read.
struct PartialContour {
    id: u32,
    at: usize,
    closed: bool,
    path_point: Option<PathPoint>,
    path_point_seen: bool,
    contour_points_seen: bool,
    points: Vec<DVec3>,
}

struct Parser<'a> {
    bytes: &'a [u8],
    kind: Kind,
    /// The most points to read ([`MAX_POINTS`] but in tests).
    limit: usize,
    /// Byte position where the event being handled starts.
    at: usize,
    root_seen: bool,
    root_line: usize,
    timesteps: usize,
    path_elements: usize,
    name: Option<String>,
    id: Option<u32>,
    points_read: usize,
    point: Option<PartialPoint>,
    /// Path point id -> byte position of its element, for reporting duplicates.
    ids: HashMap<u32, usize>,
    path_points: Vec<PathPoint>,
    contour: Option<PartialContour>,
    contours: Vec<SvContour>,
}

fn tag_name(e: &BytesStart) -> String {
    String::from_utf8_lossy(e.name().as_ref()).into_owned()
}

impl<'a> Parser<'a> {
    fn new(bytes: &'a [u8], kind: Kind, limit: usize) -> Self {
        Parser {
            bytes,
            kind,
            limit,
            at: 0,
            root_seen: false,
            root_line: 1,
            timesteps: 0,
            path_elements: 0,
            name: None,
            id: None,
            points_read: 0,
            point: None,
            ids: HashMap::new(),
            path_points: Vec::new(),
            contour: None,
            contours: Vec::new(),
        }
    }

    fn line_of(&self, pos: usize) -> usize {
        let end = pos.min(self.bytes.len());
        1 + self.bytes[..end].iter().filter(|&&c| c == b'\n').count()
    }

    fn err_at_line(&self, line: usize, element: &str, problem: &str, value: Option<&str>) -> SvError {
        SvError {
            line,
            element: element.to_string(),
            problem: problem.to_string(),
            value: value.map(|v| format!("{v:?}")),
        }
    }

    fn err_at(&self, pos: usize, element: &str, problem: &str, value: Option<&str>) -> SvError {
        self.err_at_line(self.line_of(pos), element, problem, value)
    }

    /// An error about the element starting at the current event.
    fn err(&self, element: &str, problem: &str, value: Option<&str>) -> SvError {
        self.err_at(self.at, element, problem, value)
    }

    /// Attribute `key` of `e`, unescaped; `el` names `e` in errors.
    fn attr(&self, e: &BytesStart, key: &str, el: &str) -> Result<Option<String>, SvError> {
        for a in e.attributes() {
            let a = a.map_err(|x| self.err(el, &format!("malformed attribute: {x}"), None))?;
            if a.key.as_ref() == key.as_bytes() {
                let v = a.unescape_value().map_err(|x| {
                    let raw = String::from_utf8_lossy(&a.value).into_owned();
                    self.err(el, &format!("attribute {key} cannot be decoded: {x}"), Some(&raw))
                })?;
                return Ok(Some(v.into_owned()));
            }
        }
        Ok(None)
    }

    /// A required non-negative integer attribute.
    fn id_attr(&self, e: &BytesStart, key: &str, el: &str) -> Result<u32, SvError> {
        match self.attr(e, key, el)? {
            Some(v) => v
                .trim()
                .parse::<u32>()
                .map_err(|_| self.err(el, &format!("attribute {key} is not a non-negative integer"), Some(&v))),
            None => Err(self.err(el, &format!("the {key} attribute is missing"), None)),
        }
    }

    /// The `x`, `y`, `z` attributes of `e`, all required and finite.
    fn xyz(&self, e: &BytesStart, el: &str) -> Result<DVec3, SvError> {
        let mut c = [0.0; 3];
        for (k, key) in ["x", "y", "z"].into_iter().enumerate() {
            let Some(v) = self.attr(e, key, el)? else {
                return Err(self.err(el, &format!("the {key} attribute is missing"), None));
            };
            match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() => c[k] = x,
                _ => return Err(self.err(el, &format!("attribute {key} is not a finite number"), Some(&v))),
            }
        }
        Ok(DVec3::from_array(c))
    }

    fn count_point(&mut self, el: &str) -> Result<(), SvError> {
        if self.points_read >= self.limit {
            return Err(self.err(el, &format!("more than {} points; refusing so large a file", self.limit), None));
        }
        self.points_read += 1;
        Ok(())
    }

    fn point_name(&self) -> String {
        match &self.point {
            Some(p) => format!("<path_point id=\"{}\">", p.id),
            None => "<path_point>".to_string(),
        }
    }

    /// Handles an opening (or self-closing) tag under `parent`; returns what it is.
    fn open(&mut self, e: &BytesStart, parent: Option<Ctx>) -> Result<Ctx, SvError> {
        let name = e.name();
        let name = name.as_ref();
        Ok(match (parent, name) {
            (None, _) => self.open_top(e)?,
            (Some(Ctx::Root), b"timestep") => {
                self.timesteps += 1;
                if self.timesteps == 1 {
                    Ctx::Timestep
                } else {
                    Ctx::Skip
                }
            }
            (Some(Ctx::Timestep), b"path_element") if self.kind == Kind::Pth => {
                self.path_elements += 1;
                if self.path_elements == 1 {
                    Ctx::PathElement
                } else {
                    Ctx::Skip
                }
            }
            (Some(Ctx::PathElement), b"path_points") => Ctx::PathPoints,
            (Some(Ctx::PathPoints), b"path_point") => self.open_point(e)?,
            (Some(Ctx::Timestep), b"contour") if self.kind == Kind::Ctgr => self.open_contour(e)?,
            (Some(Ctx::Contour), b"path_point") => match self.contour.as_mut() {
                // SimVascular reads the first one only.
                Some(c) if !c.path_point_seen => {
                    c.path_point_seen = true;
                    self.open_point(e)?
                }
                _ => Ctx::Skip,
            },
            (Some(Ctx::Contour), b"contour_points") => match self.contour.as_mut() {
                Some(c) if !c.contour_points_seen => {
                    c.contour_points_seen = true;
                    Ctx::ContourPoints
                }
                _ => Ctx::Skip,
            },
            (Some(Ctx::ContourPoints), b"point") => {
                let el = match &self.contour {
                    Some(c) => format!("<point> in <contour id=\"{}\">", c.id),
                    None => "<point>".to_string(),
                };
                let v = self.xyz(e, &el)?;
                self.count_point(&el)?;
                if let Some(c) = self.contour.as_mut() {
                    c.points.push(v);
                }
                Ctx::Skip
            }
            (Some(Ctx::PathPoint), b"pos" | b"tangent" | b"rotation") => {
                let tag = tag_name(e);
                let el = format!("<{tag}> in {}", self.point_name());
                let v = self.xyz(e, &el)?;
                let Some(p) = self.point.as_mut() else { return Ok(Ctx::Skip) };
                let slot = match name {
                    b"pos" => &mut p.pos,
                    b"tangent" => &mut p.tangent,
                    _ => &mut p.rotation,
                };
                if slot.is_some() {
                    return Err(self.err(&el, &format!("a second <{tag}> element"), None));
                }
                *slot = Some(v);
                Ctx::Skip
            }
            _ => Ctx::Skip,
        })
    }

    /// A top-level element: `<format>` and the like are skipped, the first other one must be
    /// the root this kind of file has.
    fn open_top(&mut self, e: &BytesStart) -> Result<Ctx, SvError> {
        let name = e.name();
        let root = self.kind.root();
        if self.root_seen || name.as_ref() == b"format" {
            return Ok(Ctx::Skip);
        }
        let ext = self.kind.ext();
        if name.as_ref() != root.as_bytes() {
            let tag = tag_name(e);
            return Err(self.err(
                &format!("<{tag}>"),
                &format!("the root element is <{tag}>, not <{root}>: this is not a SimVascular {ext} file"),
                None,
            ));
        }
        self.root_seen = true;
        self.root_line = self.line_of(self.at);
        let el = format!("<{root}>");
        let (name_key, id_key) = match self.kind {
            Kind::Pth => ("name", "id"),
            Kind::Ctgr => ("path_name", "path_id"),
        };
        self.name = self.attr(e, name_key, &el)?;
        self.id = match self.attr(e, id_key, &el)? {
            None => None,
            Some(v) => match v.trim().parse::<i64>() {
                Ok(i) if i < 0 => None,
                Ok(i) => Some(
                    u32::try_from(i)
                        .map_err(|_| self.err(&el, &format!("attribute {id_key} is out of range"), Some(&v)))?,
                ),
                Err(_) => return Err(self.err(&el, &format!("attribute {id_key} is not an integer"), Some(&v))),
            },
        };
        Ok(Ctx::Root)
    }

    fn open_point(&mut self, e: &BytesStart) -> Result<Ctx, SvError> {
        let el = match &self.contour {
            Some(c) if self.kind == Kind::Ctgr => format!("<path_point> in <contour id=\"{}\">", c.id),
            _ => "<path_point>".to_string(),
        };
        let id = self.id_attr(e, "id", &el)?;
        self.point = Some(PartialPoint { id, at: self.at, pos: None, tangent: None, rotation: None });
        Ok(Ctx::PathPoint)
    }

    fn open_contour(&mut self, e: &BytesStart) -> Result<Ctx, SvError> {
        let id = self.id_attr(e, "id", "<contour>")?;
        let el = format!("<contour id=\"{id}\">");
        let closed = match self.attr(e, "closed", &el)? {
            None => true,
            Some(v) => match v.trim() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(self.err(&el, "attribute closed is neither true nor false", Some(&v))),
            },
        };
        self.contour = Some(PartialContour {
            id,
            at: self.at,
            closed,
            path_point: None,
            path_point_seen: false,
            contour_points_seen: false,
            points: Vec::new(),
        });
        Ok(Ctx::Contour)
    }

    /// Handles the end of an element of kind `ctx` whose parent is `parent`.
    fn close(&mut self, ctx: Ctx, parent: Option<Ctx>) -> Result<(), SvError> {
        match ctx {
            Ctx::PathPoint => {
                let Some(p) = self.point.take() else { return Ok(()) };
                let el = format!("<path_point id=\"{}\">", p.id);
                let (Some(pos), Some(tangent), Some(rotation)) = (p.pos, p.tangent, p.rotation) else {
                    let missing = [("pos", p.pos), ("tangent", p.tangent), ("rotation", p.rotation)]
                        .into_iter()
                        .filter(|(_, v)| v.is_none())
                        .map(|(n, _)| format!("<{n}>"))
                        .collect::<Vec<_>>()
                        .join(", ");
                    return Err(self.err_at(p.at, &el, &format!("missing {missing}"), None));
                };
                let point = PathPoint { id: p.id, pos, tangent, rotation };
                if parent == Some(Ctx::Contour) {
                    if let Some(c) = self.contour.as_mut() {
                        c.path_point = Some(point);
                    }
                } else {
                    self.count_point(&el)?;
                    if let Some(&first) = self.ids.get(&p.id) {
                        let problem = format!("duplicate path point id; the first is at line {}", self.line_of(first));
                        return Err(self.err_at(p.at, &el, &problem, Some(&p.id.to_string())));
                    }
                    self.ids.insert(p.id, p.at);
                    self.path_points.push(point);
                }
            }
            Ctx::Contour => {
                let Some(c) = self.contour.take() else { return Ok(()) };
                let el = format!("<contour id=\"{}\">", c.id);
                let Some(path_point) = c.path_point else {
                    return Err(self.err_at(c.at, &el, "no <path_point> child", None));
                };
                if c.points.len() < 3 {
                    return Err(self.err_at(
                        c.at,
                        &el,
                        "fewer than 3 <point>s in <contour_points>",
                        Some(&c.points.len().to_string()),
                    ));
                }
                self.contours.push(SvContour { id: c.id, closed: c.closed, path_point, points: c.points });
            }
            _ => {}
        }
        Ok(())
    }

    fn run(&mut self) -> Result<(), SvError> {
        let mut reader = Reader::from_reader(self.bytes);
        let mut stack: Vec<Ctx> = Vec::new();
        loop {
            self.at = reader.buffer_position() as usize;
            let ev = reader.read_event().map_err(|e| {
                let pos = reader.error_position() as usize;
                self.err_at(pos, "XML", &format!("not well-formed: {e}"), None)
            })?;
            match ev {
                Event::Start(e) => {
                    // Inside a skipped element nothing is interpreted.
                    let ctx = match stack.last() {
                        Some(Ctx::Skip) => Ctx::Skip,
                        parent => self.open(&e, parent.copied())?,
                    };
                    stack.push(ctx);
                }
                Event::Empty(e) => {
                    let parent = stack.last().copied();
                    if parent != Some(Ctx::Skip) {
                        let ctx = self.open(&e, parent)?;
                        self.close(ctx, parent)?;
                    }
                }
                Event::End(_) => {
                    if let Some(ctx) = stack.pop() {
                        self.close(ctx, stack.last().copied())?;
                    }
                }
                Event::Eof => break,
                _ => {}
            }
        }
        if !stack.is_empty() {
            let what = "the file ends before every element is closed (is it truncated?)";
            return Err(self.err_at(self.bytes.len(), "XML", what, None));
        }
        if !self.root_seen {
            let root = self.kind.root();
            return Err(self.err_at(
                self.bytes.len(),
                &format!("<{root}>"),
                &format!("no <{root}> element: this is not a SimVascular {} file", self.kind.ext()),
                None,
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pth(n: usize) -> String {
        let mut s = String::from("<path><timestep><path_element><path_points>\n");
        for i in 0..n {
            s += &format!(
                "<path_point id=\"{i}\"><pos x=\"{i}\" y=\"0\" z=\"0\"/><tangent x=\"1\" y=\"0\" z=\"0\"/><rotation x=\"0\" y=\"1\" z=\"0\"/></path_point>\n"
            );
        }
        s + "</path_points></path_element></timestep></path>"
    }

    #[test]
    fn the_point_limit_is_enforced() {
        assert_eq!(pth_limited(pth(5).as_bytes(), 5).map(|p| p.points.len()), Ok(5));
        let e = pth_limited(pth(6).as_bytes(), 5).unwrap_err();
        assert_eq!(e.line, 7, "{e}");
        assert!(e.problem.contains("more than 5 points"), "{e}");

        let mut c = String::from("<contourgroup><timestep><contour id=\"0\"><path_point id=\"0\">");
        c += "<pos x=\"0\" y=\"0\" z=\"0\"/><tangent x=\"0\" y=\"0\" z=\"1\"/><rotation x=\"1\" y=\"0\" z=\"0\"/></path_point><contour_points>";
        for i in 0..4 {
            c += &format!("<point id=\"{i}\" x=\"{i}\" y=\"1\" z=\"0\"/>");
        }
        c += "</contour_points></contour></timestep></contourgroup>";
        assert!(ctgr_limited(c.as_bytes(), 4).is_ok());
        let e = ctgr_limited(c.as_bytes(), 3).unwrap_err();
        assert!(e.element.contains("<point>") && e.problem.contains("more than 3 points"), "{e}");
        assert_eq!(MAX_POINTS, 10_000_000);
    }
}
