//! The pieces every VTK writer shares: how a value prints and lays out in bytes, ASCII rows,
//! and the XML `<DataArray>` element (ASCII or inline base64 binary).

use crate::base64;
use crate::num::{push_f64, push_int, Sink};

/// Scalars per line in ASCII arrays: short enough to read, long enough to keep files compact.
pub(crate) const ROW: usize = 10;

/// A value of a VTK data array: text, little-endian (XML) and big-endian (legacy) bytes.
pub(crate) trait Value: Copy {
    fn push_text(self, out: &mut impl Sink);
    fn push_le(self, out: &mut Vec<u8>);
    fn push_be(self, out: &mut Vec<u8>);
}

macro_rules! value {
    ($t:ty, $text:ident) => {
        impl Value for $t {
            fn push_text(self, out: &mut impl Sink) {
                $text(out, self);
            }
            fn push_le(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn push_be(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_be_bytes());
            }
        }
    };
}
value!(f64, push_f64);
value!(i64, push_int);
value!(i32, push_int);
value!(u8, push_int);

pub(crate) fn push_row<T: Value>(out: &mut impl Sink, row: &[T]) {
    for (i, &x) in row.iter().enumerate() {
        if i > 0 {
            out.put(" ");
        }
        x.push_text(out);
    }
    out.put("\n");
}

/// How an ASCII array is broken into lines.
#[derive(Clone, Copy)]
pub(crate) enum Rows<'a> {
    /// `n` values per line: one point (3), or [`ROW`] scalars.
    Every(usize),
    /// Lines end at these offsets: one cell's connectivity per line.
    Ends(&'a [i64]),
}

pub(crate) fn for_each_row<T>(v: &[T], rows: Rows, mut f: impl FnMut(&[T])) {
    match rows {
        Rows::Every(n) => v.chunks(n).for_each(f),
        Rows::Ends(ends) => {
            let mut start = 0;
            for &end in ends {
                f(&v[start..end as usize]);
                start = end as usize;
            }
        }
    }
}

/// One `<DataArray>` element, ASCII or inline base64 binary (an 8-byte little-endian byte
/// count, the `UInt64` header, then the little-endian values, in one base64 stream).
#[allow(clippy::too_many_arguments)]
pub(crate) fn data_array<T: Value>(
    out: &mut String,
    binary: bool,
    ty: &str,
    name: &str,
    comps: usize,
    rows: Rows,
    v: &[T],
) {
    const INDENT: &str = "        ";
    out.push_str(INDENT);
    out.push_str("<DataArray type=\"");
    out.push_str(ty);
    out.push_str("\" Name=\"");
    out.push_str(name);
    out.push('"');
    if comps > 1 {
        out.push_str(" NumberOfComponents=\"");
        push_int(out, comps);
        out.push('"');
    }
    out.push_str(if binary { " format=\"binary\">\n" } else { " format=\"ascii\">\n" });
    if binary {
        let data_len = std::mem::size_of_val(v);
        let mut bytes = Vec::with_capacity(8 + data_len);
        bytes.extend_from_slice(&(data_len as u64).to_le_bytes());
        for &x in v {
            x.push_le(&mut bytes);
        }
        out.push_str(INDENT);
        out.push_str("  ");
        base64::encode_into(out, &bytes);
        out.push('\n');
    } else {
        for_each_row(v, rows, |row| {
            out.push_str(INDENT);
            out.push_str("  ");
            push_row(out, row);
        });
    }
    out.push_str(INDENT);
    out.push_str("</DataArray>\n");
}

const XML_HEADER: &str = "<?xml version=\"1.0\"?>\n";

pub(crate) fn vtk_file_open(out: &mut String, ty: &str) {
    out.push_str(XML_HEADER);
    out.push_str("<VTKFile type=\"");
    out.push_str(ty);
    out.push_str("\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
}
