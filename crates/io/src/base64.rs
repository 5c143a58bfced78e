//! Standard base64 (RFC 4648, section 4: `+` and `/`, `=` padding), the encoding of inline
//! binary data in VTK XML files. Written here rather than taken from a crate because it is a
//! few lines. The decoder reads what VTK writes: whitespace anywhere is skipped, and padded
//! quanta may occur mid-stream, because VTK encodes a compressed array's header and its data
//! as two separate base64 strings written one after the other.

const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Appends the base64 encoding of `bytes` to `out`.
///
/// The text is built in blocks on the stack and appended a block at a time: pushing four
/// `char`s per quantum into the `String` costs more than the encoding itself.
pub(crate) fn encode_into(out: &mut String, bytes: &[u8]) {
    const QUANTA: usize = 1024;
    out.reserve(bytes.len().div_ceil(3) * 4);
    let sextet = |n: u32, shift: u32| ALPHABET[((n >> shift) & 0x3F) as usize];
    let mut block = [0u8; 4 * QUANTA];
    let mut chunks = bytes.chunks_exact(3 * QUANTA);
    let mut encode_block = |out: &mut String, input: &[u8]| {
        let mut len = 0;
        for c in input.chunks_exact(3) {
            let n = (c[0] as u32) << 16 | (c[1] as u32) << 8 | c[2] as u32;
            block[len..len + 4].copy_from_slice(&[sextet(n, 18), sextet(n, 12), sextet(n, 6), sextet(n, 0)]);
            len += 4;
        }
        // The alphabet is ASCII, so the block is always valid UTF-8.
        out.push_str(std::str::from_utf8(&block[..len]).unwrap_or_default());
    };
    for c in &mut chunks {
        encode_block(out, c);
    }
    let rest = chunks.remainder();
    let whole = rest.len() / 3 * 3;
    encode_block(out, &rest[..whole]);
    // One or two bytes left: encode them zero-extended and pad to a full quantum.
    let sextet = |n: u32, shift: u32| ALPHABET[((n >> shift) & 0x3F) as usize] as char;
    match rest[whole..] {
        [a] => {
            let n = (a as u32) << 16;
            out.extend([sextet(n, 18), sextet(n, 12), '=', '=']);
        }
        [a, b] => {
            let n = (a as u32) << 16 | (b as u32) << 8;
            out.extend([sextet(n, 18), sextet(n, 12), sextet(n, 6), '=']);
        }
        _ => {}
    }
}

/// The 6-bit value of a base64 character, or `None` for a character outside the alphabet.
fn sextet_of(c: u8) -> Option<u32> {
    match c {
        b'A'..=b'Z' => Some((c - b'A') as u32),
        b'a'..=b'z' => Some((c - b'a') as u32 + 26),
        b'0'..=b'9' => Some((c - b'0') as u32 + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    }
}

/// An incremental base64 decoder over `text`: [`Decoder::take`] hands out the next `n` decoded
/// bytes, decoding only as much of the text as needed (so an array's bytes can be read from a
/// position in a long appended section without knowing where its encoding ends).
pub(crate) struct Decoder<'a> {
    text: &'a [u8],
    /// Index of the next undecoded character of `text`.
    pos: usize,
    out: Vec<u8>,
    /// How many bytes of `out` were handed out already.
    taken: usize,
}

impl<'a> Decoder<'a> {
    pub(crate) fn new(text: &'a [u8]) -> Self {
        Decoder { text, pos: 0, out: Vec::new(), taken: 0 }
    }

    /// Decodes one 4-character quantum (whitespace skipped) into `out`; `Ok(false)` at the end.
    fn quantum(&mut self) -> Result<bool, String> {
        let mut q = [0u8; 4];
        let mut at = [0usize; 4];
        let mut k = 0;
        while k < 4 {
            match self.text.get(self.pos) {
                None if k == 0 => return Ok(false),
                None => return Err(format!("base64 text ends inside a 4-character group ({k} characters)")),
                Some(c) if c.is_ascii_whitespace() => {}
                Some(&c) => {
                    q[k] = c;
                    at[k] = self.pos;
                    k += 1;
                }
            }
            self.pos += 1;
        }
        let pad = match q {
            [_, _, b'=', b'='] => 2,
            [_, _, _, b'='] => 1,
            _ => 0,
        };
        let mut n = 0u32;
        for (i, &c) in q[..4 - pad].iter().enumerate() {
            let v =
                sextet_of(c).ok_or_else(|| format!("invalid base64 character {:?} at offset {}", c as char, at[i]))?;
            n = n << 6 | v;
        }
        n <<= 6 * pad as u32;
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        self.out.extend_from_slice(&bytes[..3 - pad]);
        Ok(true)
    }

    /// The next `n` decoded bytes, or an error saying how many the text holds.
    pub(crate) fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let need = self.taken.checked_add(n).ok_or("byte count overflows")?;
        while self.out.len() < need {
            if !self.quantum()? {
                return Err(format!(
                    "needs {n} more bytes but the base64 text holds only {}",
                    self.out.len() - self.taken
                ));
            }
        }
        let s = &self.out[self.taken..need];
        self.taken = need;
        Ok(s)
    }
}

/// Decodes all of `text` (see [`Decoder`] for what is accepted).
#[cfg(test)]
pub(crate) fn decode(text: &[u8]) -> Result<Vec<u8>, String> {
    let mut d = Decoder::new(text);
    while d.quantum()? {}
    Ok(d.out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encode(bytes: &[u8]) -> String {
        let mut s = String::new();
        encode_into(&mut s, bytes);
        s
    }

    #[test]
    fn rfc4648_test_vectors() {
        assert_eq!(encode(b""), "");
        assert_eq!(encode(b"f"), "Zg==");
        assert_eq!(encode(b"fo"), "Zm8=");
        assert_eq!(encode(b"foo"), "Zm9v");
        assert_eq!(encode(b"foob"), "Zm9vYg==");
        assert_eq!(encode(b"fooba"), "Zm9vYmE=");
        assert_eq!(encode(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn uses_the_whole_alphabet() {
        // 0x00 0x10 0x83 ... encodes to consecutive alphabet letters: every sextet value once.
        let bytes: Vec<u8> = (0..16u32)
            .flat_map(|i| {
                let n = (4 * i) << 18 | (4 * i + 1) << 12 | (4 * i + 2) << 6 | (4 * i + 3);
                [(n >> 16) as u8, (n >> 8) as u8, n as u8]
            })
            .collect();
        assert_eq!(encode(&bytes).as_bytes(), ALPHABET);
    }

    #[test]
    fn blocks_join_seamlessly() {
        // Lengths about the 3072-byte block: the text must equal the quantum-by-quantum one.
        for len in [3071usize, 3072, 3073, 3074, 6144, 6145, 10_000] {
            let bytes: Vec<u8> = (0..len).map(|i| (i * 131 + 7) as u8).collect();
            let text = encode(&bytes);
            assert_eq!(text.len(), len.div_ceil(3) * 4);
            let mut expected = String::new();
            for c in bytes.chunks(3) {
                expected.push_str(&encode(c));
            }
            assert_eq!(text, expected);
            assert_eq!(decode(text.as_bytes()).unwrap(), bytes);
        }
    }

    #[test]
    fn decodes_what_it_encodes() {
        for len in 0..40usize {
            let bytes: Vec<u8> = (0..len).map(|i| (i * 37 + 11) as u8).collect();
            assert_eq!(decode(encode(&bytes).as_bytes()).unwrap(), bytes);
        }
        assert_eq!(decode(b" Zm9v\nYmFy ").unwrap(), b"foobar");
        // Two padded strings back to back, as VTK writes a compressed header and its data.
        assert_eq!(decode(b"Zg==Zm8=Zm9v").unwrap(), b"ffofoo");
    }

    #[test]
    fn rejects_bad_text() {
        assert!(decode(b"Zm9").unwrap_err().contains("ends inside"));
        assert!(decode(b"Zm*v").unwrap_err().contains("'*' at offset 2"));
        assert!(decode(b"Z===").is_err());
        assert!(decode(b"Zm=v").is_err());
        let mut d = Decoder::new(b"Zm9v");
        assert_eq!(d.take(2).unwrap(), b"fo");
        assert!(d.take(2).unwrap_err().contains("holds only 1"));
        assert!(d.take(usize::MAX).is_err());
    }
}
