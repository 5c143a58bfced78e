//! Decoding one VTK XML `<DataArray>`: ASCII text, inline base64, or appended raw/base64
//! bytes, each optionally zlib-compressed in VTK's block format. Used by [`crate::vtp_read`].
//!
//! Nothing here trusts a size read from the file: every byte count is checked against the
//! bytes actually present before it is used, and decompression output grows only with the
//! data that really decompresses (bounded by the declared block size).

use crate::base64::Decoder;
use std::io::Read;

/// A VTK scalar type name (`type="Float64"`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Ty {
    pub(crate) fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "Int8" | "Char" => Ty::I8,
            "UInt8" | "UnsignedChar" => Ty::U8,
            "Int16" | "Short" => Ty::I16,
            "UInt16" | "UnsignedShort" => Ty::U16,
            "Int32" | "Int" => Ty::I32,
            "UInt32" | "UnsignedInt" => Ty::U32,
            "Int64" | "Long" => Ty::I64,
            "UInt64" | "UnsignedLong" => Ty::U64,
            "Float32" | "Float" => Ty::F32,
            "Float64" | "Double" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::I64 | Ty::U64 | Ty::F64 => 8,
        }
    }

    /// The inclusive range of an integer type, as i128 so that both i64 and u64 fit.
    fn int_range(self) -> Option<(i128, i128)> {
        let r = |lo: i128, hi: i128| Some((lo, hi));
        match self {
            Ty::I8 => r(i8::MIN.into(), i8::MAX.into()),
            Ty::U8 => r(0, u8::MAX.into()),
            Ty::I16 => r(i16::MIN.into(), i16::MAX.into()),
            Ty::U16 => r(0, u16::MAX.into()),
            Ty::I32 => r(i32::MIN.into(), i32::MAX.into()),
            Ty::U32 => r(0, u32::MAX.into()),
            Ty::I64 => r(i64::MIN.into(), i64::MAX.into()),
            Ty::U64 => r(0, u64::MAX.into()),
            Ty::F32 | Ty::F64 => None,
        }
    }
}

/// One value of an array: integers are kept exact (an `Int64` id above 2^53 is not an `f64`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Scalar {
    Int(i128),
    Float(f64),
}

impl Scalar {
    pub(crate) fn to_f64(self) -> f64 {
        match self {
            Scalar::Int(i) => i as f64,
            Scalar::Float(x) => x,
        }
    }
}

/// How the bytes of binary arrays are laid out, from the `<VTKFile>` attributes.
#[derive(Clone, Copy)]
pub(crate) struct Layout {
    pub big_endian: bool,
    /// 4 (`header_type="UInt32"`) or 8 (`UInt64`).
    pub header_size: usize,
    pub zlib: bool,
}

/// Where an array's binary bytes come from, read front to back.
pub(crate) enum Source<'a> {
    Raw(&'a [u8]),
    Base64(Decoder<'a>),
}

impl Source<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        match self {
            Source::Raw(data) => {
                if n > data.len() {
                    return Err(format!("needs {n} more bytes but only {} remain in the data", data.len()));
                }
                let (head, tail) = data.split_at(n);
                *data = tail;
                Ok(head)
            }
            Source::Base64(d) => d.take(n),
        }
    }
}

fn words(bytes: &[u8], layout: Layout) -> Vec<u64> {
    bytes
        .chunks_exact(layout.header_size)
        .map(|c| {
            let mut b = [0u8; 8];
            if layout.big_endian {
                b[8 - c.len()..].copy_from_slice(c);
                u64::from_be_bytes(b)
            } else {
                b[..c.len()].copy_from_slice(c);
                u64::from_le_bytes(b)
            }
        })
        .collect()
}

fn to_usize(n: u64, what: &str) -> Result<usize, String> {
    usize::try_from(n).map_err(|_| format!("{what} {n} does not fit in memory"))
}

/// The values of a binary array: the header, then the (decompressed) bytes. `expected` is the
/// number of scalars the piece declares, when known.
pub(crate) fn binary(mut src: Source, ty: Ty, layout: Layout, expected: Option<usize>) -> Result<Vec<Scalar>, String> {
    let h = layout.header_size;
    let check = |nbytes: usize| -> Result<(), String> {
        if nbytes % ty.size() != 0 {
            return Err(format!("{nbytes} bytes is not a whole number of {}-byte values", ty.size()));
        }
        match expected {
            Some(n) if n.checked_mul(ty.size()) != Some(nbytes) => {
                Err(format!("header declares {nbytes} bytes but {n} values of {} bytes are expected", ty.size()))
            }
            _ => Ok(()),
        }
    };
    let bytes: Vec<u8> = if !layout.zlib {
        let nbytes = to_usize(words(src.take(h)?, layout)[0], "byte count")?;
        check(nbytes)?;
        src.take(nbytes)?.to_vec()
    } else {
        let w = words(src.take(3 * h)?, layout);
        let (nb, bs, last) = (to_usize(w[0], "block count")?, w[1], w[2]);
        if last > bs {
            return Err(format!("last block size {last} exceeds the block size {bs}"));
        }
        let last = if last == 0 { bs } else { last };
        let total = match nb {
            0 => Some(0),
            _ => (nb as u64 - 1).checked_mul(bs).and_then(|t| t.checked_add(last)),
        }
        .ok_or("compressed-data header sizes overflow")?;
        check(to_usize(total, "uncompressed size")?)?;
        // `take` refuses a block count the data cannot hold before anything is allocated.
        let csizes = words(src.take(nb.checked_mul(h).ok_or("block count overflows")?)?, layout);
        let mut out = Vec::new();
        for (i, &c) in csizes.iter().enumerate() {
            let want = if i + 1 == nb { last } else { bs };
            let block = src.take(to_usize(c, "compressed block size")?)?;
            let before = out.len() as u64;
            flate2::read::ZlibDecoder::new(block)
                .take(want + 1)
                .read_to_end(&mut out)
                .map_err(|e| format!("zlib block {i} of {nb}: {e}"))?;
            let got = out.len() as u64 - before;
            if got != want {
                return Err(format!("zlib block {i} of {nb} decompresses to {got} bytes, not {want}"));
            }
        }
        out
    };
    Ok(bytes.chunks_exact(ty.size()).map(|c| scalar(c, ty, layout.big_endian)).collect())
}

fn scalar(c: &[u8], ty: Ty, big: bool) -> Scalar {
    macro_rules! get {
        ($t:ty) => {{
            let a = c.try_into().unwrap_or_default();
            if big {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            }
        }};
    }
    match ty {
        Ty::I8 => Scalar::Int(c[0] as i8 as i128),
        Ty::U8 => Scalar::Int(c[0] as i128),
        Ty::I16 => Scalar::Int(get!(i16) as i128),
        Ty::U16 => Scalar::Int(get!(u16) as i128),
        Ty::I32 => Scalar::Int(get!(i32) as i128),
        Ty::U32 => Scalar::Int(get!(u32) as i128),
        Ty::I64 => Scalar::Int(get!(i64) as i128),
        Ty::U64 => Scalar::Int(get!(u64) as i128),
        Ty::F32 => Scalar::Float(get!(f32) as f64),
        Ty::F64 => Scalar::Float(get!(f64)),
    }
}

/// The values of an ASCII array: whitespace-separated numbers of the array's type (a
/// `Float32` value is parsed as `f32`, so it equals the same value read in binary).
pub(crate) fn ascii(text: &[u8], ty: Ty) -> Result<Vec<Scalar>, String> {
    let text = std::str::from_utf8(text).map_err(|e| format!("ASCII data is not UTF-8: {e}"))?;
    text.split_ascii_whitespace()
        .enumerate()
        .map(|(i, tok)| {
            let bad = |e: &dyn std::fmt::Display| format!("value {i} {tok:?} is not a valid {ty:?}: {e}");
            match ty.int_range() {
                Some((lo, hi)) => {
                    let v: i128 = tok.parse().map_err(|e| bad(&e))?;
                    if v < lo || v > hi {
                        return Err(bad(&"out of range"));
                    }
                    Ok(Scalar::Int(v))
                }
                None if ty == Ty::F32 => Ok(Scalar::Float(tok.parse::<f32>().map_err(|e| bad(&e))? as f64)),
                None => Ok(Scalar::Float(tok.parse::<f64>().map_err(|e| bad(&e))?)),
            }
        })
        .collect()
}
