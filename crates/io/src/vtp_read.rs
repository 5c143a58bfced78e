//! Reading VTK XML PolyData (`.vtp`) centerlines as VMTK writes them: `vmtkcenterlines`
//! polylines with point arrays such as `MaximumInscribedSphereRadius`, and after
//! `vmtkbranchextractor` cell arrays such as `CenterlineIds`, `TractIds`, `GroupIds` and
//! `Blanking`.
//!
//! Every layout `vtkXMLPolyDataWriter` produces is read: `format="ascii"`, `"binary"` (inline
//! base64) and `"appended"` (`<AppendedData encoding="raw">` or `"base64"`), `header_type`
//! `UInt32` or `UInt64`, with or without `compressor="vtkZLibDataCompressor"`, either byte
//! order, and the types `Int8` to `UInt64`, `Float32` and `Float64`. One `<Piece>` with only
//! `<Lines>` cells is accepted; a file with vertices, strips or polygons is refused, since a
//! centerline has none. No input makes the reader panic, and sizes read from the file are
//! checked against the data present before they are used.

use crate::base64::Decoder;
use crate::vtp_data::{ascii, binary, Layout, Scalar, Source, Ty};
use glam::DVec3;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::fmt;

/// A polyline data set read by [`read_vtp`].
#[derive(Clone, Debug, PartialEq)]
pub struct PolyData {
    pub points: Vec<DVec3>,
    /// The `<Lines>` cells: each a list of point indices (all below `points.len()`).
    pub lines: Vec<Vec<u32>>,
    /// `<PointData>` arrays, in file order, one tuple per point.
    pub point_arrays: Vec<DataArray>,
    /// `<CellData>` arrays, in file order, one tuple per line.
    pub cell_arrays: Vec<DataArray>,
}

/// One named array; `values` holds `components` values per tuple, tuple after tuple. Integer
/// arrays are converted to `f64` (exact up to 2^53).
#[derive(Clone, Debug, PartialEq)]
pub struct DataArray {
    pub name: String,
    pub components: usize,
    pub values: Vec<f64>,
}

impl PolyData {
    /// The point array called `name`, if any.
    pub fn point_array(&self, name: &str) -> Option<&DataArray> {
        self.point_arrays.iter().find(|a| a.name == name)
    }

    /// The cell array called `name`, if any.
    pub fn cell_array(&self, name: &str) -> Option<&DataArray> {
        self.cell_arrays.iter().find(|a| a.name == name)
    }
}

/// Why a `.vtp` file cannot be read: the element (and array) concerned, and the problem.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VtpError {
    /// E.g. `<VTKFile>`, `<Piece>`, `<DataArray Name="GroupIds"> in <CellData>`.
    pub element: String,
    pub problem: String,
}

impl fmt::Display for VtpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.element, self.problem)
    }
}

impl std::error::Error for VtpError {}

fn err<T>(element: impl Into<String>, problem: impl Into<String>) -> Result<T, VtpError> {
    Err(VtpError { element: element.into(), problem: problem.into() })
}

/// Where a `<DataArray>`'s values are.
enum Format {
    Ascii,
    Binary,
    Appended(usize),
}

/// A `<DataArray>` as declared, before decoding.
struct Spec {
    section: String,
    name: String,
    ty: Ty,
    components: usize,
    format: Format,
    /// The array's own text (not that of nested `<InformationKey>` elements).
    text: Vec<u8>,
}

impl Spec {
    fn element(&self) -> String {
        format!("<DataArray Name={:?}> in <{}>", self.name, self.section)
    }
}

/// Attribute `key` of element `e`, unescaped.
fn attr(e: &BytesStart, key: &str) -> Result<Option<String>, VtpError> {
    let el = format!("<{}>", String::from_utf8_lossy(e.name().as_ref()));
    for a in e.attributes() {
        let a = a.map_err(|x| VtpError { element: el.clone(), problem: format!("malformed attribute: {x}") })?;
        if a.key.as_ref() == key.as_bytes() {
            let v =
                a.unescape_value().map_err(|x| VtpError { element: el, problem: format!("attribute {key}: {x}") })?;
            return Ok(Some(v.into_owned()));
        }
    }
    Ok(None)
}

fn count(e: &BytesStart, key: &str, el: &str, default: Option<usize>) -> Result<usize, VtpError> {
    match (attr(e, key)?, default) {
        (Some(v), _) => v.trim().parse().or_else(|_| err(el, format!("{key}={v:?} is not a non-negative integer"))),
        (None, Some(d)) => Ok(d),
        (None, None) => err(el, format!("the {key} attribute is missing")),
    }
}

fn spec(e: &BytesStart, section: &str) -> Result<Spec, VtpError> {
    let name = attr(e, "Name")?.unwrap_or_default();
    let el = format!("<DataArray Name={name:?}> in <{section}>");
    let ty = match attr(e, "type")? {
        Some(t) => Ty::parse(&t).map_or_else(|| err(&el, format!("type={t:?} is not a supported numeric type")), Ok)?,
        None => return err(&el, "the type attribute is missing"),
    };
    let components = count(e, "NumberOfComponents", &el, Some(1))?;
    if components == 0 {
        return err(&el, "NumberOfComponents=\"0\"");
    }
    let format = match attr(e, "format")?.as_deref() {
        Some("ascii") => Format::Ascii,
        Some("binary") => Format::Binary,
        Some("appended") => Format::Appended(count(e, "offset", &el, None)?),
        other => return err(&el, format!("format={other:?}; expected \"ascii\", \"binary\" or \"appended\"")),
    };
    Ok(Spec { section: section.to_string(), name, ty, components, format, text: Vec::new() })
}

/// What the XML part of the file declares.
#[derive(Default)]
struct Declared {
    vtkfile: bool,
    layout: Option<Layout>,
    pieces: usize,
    /// NumberOfPoints, NumberOfLines.
    counts: (usize, usize),
    arrays: Vec<Spec>,
    /// `encoding` and the byte position right after the `<AppendedData>` tag.
    appended: Option<(String, usize)>,
}

fn open_element(d: &mut Declared, e: &BytesStart, stack: &[Vec<u8>]) -> Result<Option<Spec>, VtpError> {
    let parent = stack.last().map(|p| p.as_slice());
    match (e.name().as_ref(), parent) {
        (b"VTKFile", None) => {
            d.vtkfile = true;
            let el = "<VTKFile>";
            match attr(e, "type")?.as_deref() {
                Some("PolyData") => {}
                t => return err(el, format!("type={t:?}; only PolyData (.vtp) files are read")),
            }
            let big_endian = match attr(e, "byte_order")?.as_deref() {
                Some("LittleEndian") | None => false,
                Some("BigEndian") => true,
                Some(o) => return err(el, format!("byte_order={o:?}; expected LittleEndian or BigEndian")),
            };
            let header_size = match attr(e, "header_type")?.as_deref() {
                Some("UInt32") | None => 4,
                Some("UInt64") => 8,
                Some(h) => return err(el, format!("header_type={h:?}; expected UInt32 or UInt64")),
            };
            let zlib = match attr(e, "compressor")?.as_deref() {
                None | Some("") => false,
                Some("vtkZLibDataCompressor") => true,
                Some(c) => return err(el, format!("compressor={c:?}; only vtkZLibDataCompressor is supported")),
            };
            d.layout = Some(Layout { big_endian, header_size, zlib });
        }
        (b"Piece", Some(b"PolyData")) => {
            d.pieces += 1;
            let el = "<Piece>";
            if d.pieces > 1 {
                return err(el, "more than one Piece; a centerline file has one");
            }
            for kind in ["Verts", "Strips", "Polys"] {
                let n = count(e, &format!("NumberOf{kind}"), el, Some(0))?;
                if n > 0 {
                    return err(
                        el,
                        format!("NumberOf{kind}=\"{n}\": this is not a centerline, which has only <Lines> cells"),
                    );
                }
            }
            d.counts = (count(e, "NumberOfPoints", el, None)?, count(e, "NumberOfLines", el, Some(0))?);
        }
        (b"DataArray", Some(sec)) if stack.len() == 4 && stack[2] == b"Piece" => {
            return spec(e, &String::from_utf8_lossy(sec)).map(Some);
        }
        _ => {}
    }
    Ok(None)
}

/// Walks the XML up to `<AppendedData>` (after which raw bytes may follow).
fn declared(bytes: &[u8]) -> Result<Declared, VtpError> {
    let mut reader = Reader::from_reader(bytes);
    let mut d = Declared::default();
    let mut stack: Vec<Vec<u8>> = Vec::new();
    // The array being read and how deep inside it we are (in `<InformationKey>`, ...).
    let mut current: Option<(Spec, usize)> = None;
    loop {
        let ev = reader.read_event().map_err(|e| VtpError {
            element: "XML".into(),
            problem: format!("at byte {}: {e}", reader.error_position()),
        })?;
        match ev {
            Event::Start(e) => {
                if let Some((_, depth)) = current.as_mut() {
                    *depth += 1;
                    stack.push(e.name().as_ref().to_vec());
                    continue;
                }
                if e.name().as_ref() == b"AppendedData" && stack.len() == 1 {
                    let enc = attr(&e, "encoding")?.unwrap_or_default();
                    d.appended = Some((enc, reader.buffer_position() as usize));
                    return Ok(d);
                }
                let s = open_element(&mut d, &e, &stack)?;
                stack.push(e.name().as_ref().to_vec());
                current = s.map(|s| (s, 0));
            }
            Event::Empty(_) if current.is_some() => {}
            Event::Empty(e) => {
                if let Some(s) = open_element(&mut d, &e, &stack)? {
                    d.arrays.push(s);
                }
            }
            Event::End(_) => {
                stack.pop();
                match current.take() {
                    Some((s, 0)) => d.arrays.push(s),
                    Some((s, depth)) => current = Some((s, depth - 1)),
                    None => {}
                }
            }
            Event::Text(t) => {
                if let Some((s, 0)) = current.as_mut() {
                    s.text.extend_from_slice(&t);
                }
            }
            Event::GeneralRef(_) if matches!(current, Some((_, 0))) => {
                let el = current.as_ref().map(|(s, _)| s.element()).unwrap_or_default();
                return err(el, "an entity reference (&...;) inside the data");
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return err(format!("<{}>", String::from_utf8_lossy(open)), "the file ends before this element is closed");
    }
    if !d.vtkfile {
        return err("<VTKFile>", "no VTKFile element; this is not a VTK XML file");
    }
    Ok(d)
}

/// The bytes after the `_` that starts `<AppendedData>`, up to `</AppendedData>`.
fn appended_bytes(bytes: &[u8], at: usize) -> Result<&[u8], VtpError> {
    let el = "<AppendedData>";
    let rest = bytes.get(at..).unwrap_or_default();
    let start = rest.iter().position(|c| !c.is_ascii_whitespace());
    let Some(start) = start.filter(|&i| rest[i] == b'_') else {
        return err(el, "the data does not start with the '_' marker");
    };
    let data = &rest[start + 1..];
    let closing = b"</AppendedData>";
    match data.windows(closing.len()).rposition(|w| w == closing) {
        Some(end) => Ok(&data[..end]),
        None => err(el, "no closing </AppendedData> (is the file truncated?)"),
    }
}

/// Decodes one array; `tuples` is the count the piece declares, if known.
fn values(
    s: &Spec,
    d: &Declared,
    appended: Option<(&str, &[u8])>,
    tuples: Option<usize>,
) -> Result<Vec<Scalar>, VtpError> {
    let el = s.element();
    let expected = match tuples {
        Some(t) => Some(t.checked_mul(s.components).map_or_else(|| err(&el, "value count overflows"), Ok)?),
        None => None,
    };
    let layout = d.layout.unwrap_or(Layout { big_endian: false, header_size: 4, zlib: false });
    let v = match s.format {
        Format::Ascii => ascii(&s.text, s.ty),
        Format::Binary => binary(Source::Base64(Decoder::new(&s.text)), s.ty, layout, expected),
        Format::Appended(offset) => {
            let Some((encoding, data)) = appended else {
                return err(el, "format=\"appended\" but the file has no <AppendedData>");
            };
            let Some(data) = data.get(offset..) else {
                return err(el, format!("offset={offset} is beyond the {} bytes of appended data", data.len()));
            };
            match encoding {
                "raw" => binary(Source::Raw(data), s.ty, layout, expected),
                "base64" => binary(Source::Base64(Decoder::new(data)), s.ty, layout, expected),
                e => return err("<AppendedData>", format!("encoding={e:?}; expected raw or base64")),
            }
        }
    }
    .or_else(|p| err(&el, p))?;
    match expected {
        Some(n) if v.len() != n => {
            err(&el, format!("{} values, but {n} expected ({} tuples of {})", v.len(), n / s.components, s.components))
        }
        _ => Ok(v),
    }
}

/// Reads a VTK XML PolyData file of polylines; see the [module documentation](self).
pub fn read_vtp(bytes: &[u8]) -> Result<PolyData, VtpError> {
    let d = declared(bytes)?;
    if d.pieces == 0 {
        return err("<PolyData>", "no <Piece> element");
    }
    let appended = match &d.appended {
        Some((enc, at)) => Some((enc.as_str(), appended_bytes(bytes, *at)?)),
        None => None,
    };
    let (n_points, n_lines) = d.counts;
    let in_section = |sec: &'static str| d.arrays.iter().filter(move |s| s.section == sec);

    let mut points = Vec::new();
    if n_points > 0 {
        let mut it = in_section("Points");
        let (Some(s), None) = (it.next(), it.next()) else {
            return err("<Points>", "expected exactly one DataArray of point coordinates");
        };
        if s.components != 3 {
            return err(s.element(), format!("NumberOfComponents=\"{}\"; points need 3", s.components));
        }
        let v = values(s, &d, appended, Some(n_points))?;
        points = v.chunks_exact(3).map(|c| DVec3::new(c[0].to_f64(), c[1].to_f64(), c[2].to_f64())).collect();
    }

    let mut lines = Vec::new();
    if n_lines > 0 {
        let find = |name: &str| in_section("Lines").find(|s| s.name == name);
        let (Some(conn), Some(offs)) = (find("connectivity"), find("offsets")) else {
            return err("<Lines>", "the connectivity and offsets DataArrays are both required");
        };
        let index = |s: &Spec, v: Vec<Scalar>, below: usize| -> Result<Vec<usize>, VtpError> {
            v.into_iter()
                .enumerate()
                .map(|(i, x)| match x {
                    Scalar::Int(k) if k >= 0 && (k as u128) < below as u128 => Ok(k as usize),
                    _ => err(s.element(), format!("value {i} ({x:?}) is not an integer in 0..{below}")),
                })
                .collect()
        };
        let ends = index(offs, values(offs, &d, appended, Some(n_lines))?, usize::MAX)?;
        let ids = index(conn, values(conn, &d, appended, None)?, n_points.min(u32::MAX as usize + 1))?;
        let mut start = 0;
        for (i, &end) in ends.iter().enumerate() {
            if end < start || end > ids.len() {
                return err(
                    offs.element(),
                    format!("offset {i} is {end}; offsets must rise and end at the {} connectivity entries", ids.len()),
                );
            }
            lines.push(ids[start..end].iter().map(|&k| k as u32).collect());
            start = end;
        }
        if start != ids.len() {
            return err(
                offs.element(),
                format!("the last offset is {start} but connectivity has {} entries", ids.len()),
            );
        }
    }

    let arrays = |sec: &'static str, tuples: usize| -> Result<Vec<DataArray>, VtpError> {
        in_section(sec)
            .map(|s| {
                let v = values(s, &d, appended, Some(tuples))?;
                Ok(DataArray {
                    name: s.name.clone(),
                    components: s.components,
                    values: v.into_iter().map(Scalar::to_f64).collect(),
                })
            })
            .collect()
    };
    Ok(PolyData {
        points,
        lines,
        point_arrays: arrays("PointData", n_points)?,
        cell_arrays: arrays("CellData", n_lines)?,
    })
}
