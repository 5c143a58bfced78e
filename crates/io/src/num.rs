//! Number formatting shared by the text formats.
//!
//! Every text writer spends most of its time here, so the hot paths use no `fmt` machinery:
//! `zmij` (the successor of `ryu`, by the same author, already a dependency of `serde_json`)
//! gives the shortest round-trip digits of an `f64`, `itoa` prints integers, and both of
//! Rust's own forms, `{}` and `{:e}`, are laid out from those digits here. The tests keep the
//! `format!` implementation as the oracle and prove the bytes equal.

use std::fmt::Write;

/// Where numbers are printed: a `String`, or the bytes of a file that mixes text and binary.
pub(crate) trait Sink {
    fn put(&mut self, s: &str);
}

impl Sink for String {
    fn put(&mut self, s: &str) {
        self.push_str(s);
    }
}

impl Sink for Vec<u8> {
    fn put(&mut self, s: &str) {
        self.extend_from_slice(s.as_bytes());
    }
}

/// The longest text [`push_f64`] produces: the exponent form is at most 24 characters
/// (`-d.dddddddddddddddde-308`), and the plain form is only taken when it is not longer.
const MAX_LEN: usize = 24;

/// Decimal digits of `|x|` as `0.d1 d2 ... dn x 10^point`: `n` <= 17 significant digits, no
/// leading or trailing zeros.
struct Digits {
    digits: [u8; 17],
    len: usize,
    point: i32,
}

/// The shortest round-trip digits of a finite, nonzero `x`, read off `zmij`'s text (whatever
/// layout it picks: `123.45`, `1e16`, `1.2e-7`), or `None` if that text is not as expected
/// (never seen; the caller then falls back to `format!`).
fn shortest_digits(x: f64) -> Option<Digits> {
    let mut buf = zmij::Buffer::new();
    let text = buf.format_finite(x.abs()).as_bytes();
    let (mantissa, exp) = match text.iter().position(|&c| c == b'e' || c == b'E') {
        Some(i) => (&text[..i], parse_exp(&text[i + 1..])?),
        None => (text, 0),
    };
    let mut d = Digits { digits: [0; 17], len: 0, point: 0 };
    let mut before_point = true;
    for &c in mantissa {
        match c {
            b'.' => before_point = false,
            // A leading zero: after the point it moves the point, before it it is nothing.
            b'0' if d.len == 0 => d.point -= i32::from(!before_point),
            b'0'..=b'9' => {
                // More digits than an f64 ever needs: not the text expected.
                if d.len >= d.digits.len() {
                    return None;
                }
                d.digits[d.len] = c;
                d.len += 1;
                d.point += i32::from(before_point);
            }
            _ => return None,
        }
    }
    // Trailing zeros of the integer part were counted as digits; they only move the point.
    while d.len > 0 && d.digits[d.len - 1] == b'0' {
        d.len -= 1;
    }
    d.point += exp;
    if d.len == 0 {
        return None;
    }
    // Both shortest candidates can be equally near: zmij then takes the even last digit,
    // Rust the larger one (its Dragon4 rounds a tie up), and the bytes must be Rust's.
    if halfway_above(x.abs(), &d) {
        round_up_last(&mut d);
    }
    Some(d)
}

/// Whether `x` (finite, positive) lies exactly halfway between `d` and the next number of
/// `d`'s length, so `2 x = (2 D + 1) 10^k` with `D` the digits as an integer and `k` the
/// place of the last one. With `x = odd * 2^p2` both sides' odd parts and powers of two must
/// agree; a product that overflows cannot equal the other side, which is below 2^64.
fn halfway_above(x: f64, d: &Digits) -> bool {
    let k = d.point - d.len as i32;
    if !tie_possible(x, k) {
        return false;
    }
    let odd = u128::from(odd_and_power(x).0);
    let digits = d.digits[..d.len].iter().fold(0u128, |v, &c| 10 * v + u128::from(c - b'0'));
    let five_pow = 5u128.checked_pow(k.unsigned_abs());
    if k >= 0 {
        five_pow.and_then(|f| f.checked_mul(2 * digits + 1)) == Some(odd)
    } else {
        five_pow.and_then(|f| f.checked_mul(odd)) == Some(2 * digits + 1)
    }
}

/// Adds one unit in the last place of `d` (carrying, `999` -> `1` one place up), then drops
/// the trailing zeros a carry leaves.
fn round_up_last(d: &mut Digits) {
    let mut i = d.len;
    while i > 0 && d.digits[i - 1] == b'9' {
        i -= 1;
    }
    if i == 0 {
        d.digits[0] = b'1';
        d.len = 1;
        d.point += 1;
        return;
    }
    d.digits[i - 1] += 1;
    d.len = i;
}

fn parse_exp(text: &[u8]) -> Option<i32> {
    let (neg, digits) = match text.split_first()? {
        (b'-', rest) => (true, rest),
        (b'+', rest) => (false, rest),
        _ => (false, text),
    };
    if digits.is_empty() || digits.len() > 4 || !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let v = digits.iter().fold(0i32, |v, &c| 10 * v + i32::from(c - b'0'));
    Some(if neg { -v } else { v })
}

/// A short ASCII text built on the stack.
struct Text {
    buf: [u8; MAX_LEN],
    len: usize,
}

impl Text {
    fn push(&mut self, bytes: &[u8]) {
        self.buf[self.len..self.len + bytes.len()].copy_from_slice(bytes);
        self.len += bytes.len();
    }

    fn zeros(&mut self, n: usize) {
        self.buf[self.len..self.len + n].fill(b'0');
        self.len += n;
    }
}

/// Characters of Rust's `{}` form of `d` (no sign): `0.000ddd`, `dd.ddd` or `ddd000`.
fn plain_len(d: &Digits) -> usize {
    let n = d.len as i64;
    let p = i64::from(d.point);
    (if p <= 0 {
        2 - p + n
    } else if p < n {
        n + 1
    } else {
        p
    }) as usize
}

/// Characters of Rust's `{:e}` form of `d` (no sign): `d.ddde-7`, `de5`.
fn sci_len(d: &Digits) -> usize {
    let e = d.point - 1;
    let exp_digits = match e.unsigned_abs() {
        0..=9 => 1,
        10..=99 => 2,
        _ => 3,
    };
    d.len + usize::from(d.len > 1) + 1 + usize::from(e < 0) + exp_digits
}

/// The shorter of the two forms of finite, nonzero `x`, ties to `{}`; `None` only if
/// [`shortest_digits`] fails.
fn shortest_text(x: f64) -> Option<Text> {
    let d = shortest_digits(x)?;
    let mut t = Text { buf: [0; MAX_LEN], len: 0 };
    if x.is_sign_negative() {
        t.push(b"-");
    }
    let digits = &d.digits[..d.len];
    let (plain, sci) = (plain_len(&d), sci_len(&d));
    if t.len + sci.min(plain) > MAX_LEN {
        return None;
    }
    if sci < plain {
        t.push(&digits[..1]);
        if d.len > 1 {
            t.push(b".");
            t.push(&digits[1..]);
        }
        t.push(b"e");
        t.push(itoa::Buffer::new().format(d.point - 1).as_bytes());
    } else if d.point <= 0 {
        t.push(b"0.");
        t.zeros(d.point.unsigned_abs() as usize);
        t.push(digits);
    } else if (d.point as usize) < d.len {
        let (int, frac) = digits.split_at(d.point as usize);
        t.push(int);
        t.push(b".");
        t.push(frac);
    } else {
        t.push(digits);
        t.zeros(d.point as usize - d.len);
    }
    Some(t)
}

/// Appends `x` in the shorter of Rust's two shortest-round-trip forms, `{}` and `{:e}`.
///
/// Both forms print the fewest digits that parse back to the identical `f64`, and both are
/// defined by Rust rather than the C library, so they are the same on every platform and in
/// every locale. `{}` alone never uses an exponent, which turns `1e-7` into `0.0000001` and
/// `1e300` into 301 digits; taking the shorter form keeps files compact without losing a bit.
/// Ties go to `{}`, the form people read more easily. The bytes equal
/// [`push_f64_with_fmt`]'s (the tests prove it); only the speed differs.
pub(crate) fn push_f64(out: &mut impl Sink, x: f64) {
    if x == 0.0 {
        out.put(if x.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    if !x.is_finite() {
        return push_by_fmt(out, x);
    }
    let mut buf = zmij::Buffer::new();
    match already_rust(x, buf.format_finite(x)) {
        Some(text) => out.put(text),
        None => push_laid_out(out, x),
    }
}

fn push_by_fmt(out: &mut impl Sink, x: f64) {
    let mut s = String::with_capacity(32);
    push_f64_with_fmt(&mut s, x);
    out.put(&s);
}

/// [`push_f64`] for the numbers whose text [`already_rust`] does not give: both forms laid
/// out from the digits.
fn push_laid_out(out: &mut impl Sink, x: f64) {
    match shortest_text(x) {
        Some(t) => match std::str::from_utf8(&t.buf[..t.len]) {
            Ok(s) => out.put(s),
            Err(_) => push_by_fmt(out, x),
        },
        None => push_by_fmt(out, x),
    }
}

/// `zmij`'s text when it is already Rust's answer: a plain `int.frac` where the exponent form
/// cannot be shorter and no tie can have been broken otherwise (see [`halfway_above`]). That
/// is every number with a nonzero integer and fraction part, an integer not ending in a zero
/// (without zmij's `.0`) and `0.ddd` or `0.0ddd`, unless its binary fraction is as short as
/// 18 bits; the hot path for mesh coordinates, decided without a scan for the point.
fn already_rust(x: f64, text: &str) -> Option<&str> {
    let bytes = text.as_bytes();
    let n = bytes.len();
    // An exponent ("e-7", "e+308") is always among the last five characters.
    if n < 3 || bytes[n.saturating_sub(5)..].iter().any(|&c| c == b'e' || c == b'E') {
        return None;
    }
    // A tie between two shortest candidates needs x = odd * 2^p2 with p2 = k - 1, the last
    // digit at 10^k (see `halfway_above`). The texts taken here have at most 18 fraction
    // digits (`0.0` and 17 digits), so -18 <= k <= 0 and only -19 <= p2 <= -1 can tie.
    if (-19..=-1).contains(&odd_and_power(x).1) {
        return None;
    }
    let unsigned = bytes.strip_prefix(b"-").unwrap_or(bytes);
    if bytes[n - 2..] == *b".0" {
        // An integer ending in a zero may be shorter as `de5`.
        return (bytes[n - 3] != b'0').then(|| &text[..n - 2]);
    }
    // `0.00d` is longer than `1e-3`; a trailing zero would not be shortest (never seen).
    if unsigned.starts_with(b"0.00") || bytes[n - 1] == b'0' {
        return None;
    }
    Some(text)
}

/// Whether `x` can lie halfway between two numbers whose last digit is at 10^k (see
/// [`halfway_above`]): its power of two must match. A cheap first test, false for almost all.
fn tie_possible(x: f64, k: i32) -> bool {
    let p2 = odd_and_power(x).1;
    if k >= 0 {
        p2 + 1 == k
    } else {
        p2 + 1 - k == 0
    }
}

/// `|x| = odd * 2^p2` for finite, nonzero `x`: the odd part of its mantissa and the power.
fn odd_and_power(x: f64) -> (u64, i32) {
    let bits = x.to_bits();
    let (biased, frac) = (((bits >> 52) & 0x7ff) as i32, bits & ((1 << 52) - 1));
    let (m, q) = if biased == 0 { (frac, -1074) } else { (frac | 1 << 52, biased - 1075) };
    let tz = m.trailing_zeros() as i32;
    (m >> tz, q + tz)
}

/// [`push_f64`] by `format!`: the definition, used for NaN and infinities (which writers
/// refuse before they print anything) and as the tests' oracle.
pub(crate) fn push_f64_with_fmt(out: &mut String, x: f64) {
    let start = out.len();
    write!(out, "{x}").expect("writing to a String cannot fail");
    let plain_len = out.len() - start;
    // The exponent form is at least three characters ("1e5"), so it can only win against a
    // longer plain form; the test skips a second formatting pass for short numbers.
    if plain_len > 3 {
        let mut sci = String::with_capacity(24);
        write!(sci, "{x:e}").expect("writing to a String cannot fail");
        if sci.len() < plain_len {
            out.truncate(start);
            out.push_str(&sci);
        }
    }
}

/// Appends `x` in at most `width` characters (`width` >= 7, the longest `{:.0e}`, say
/// `-1e-300`): [`push_f64`]'s shortest round-trip form when it fits, else `{:.*e}` with as
/// many fraction digits as fit. With `width` = 20 the shortest form always fits for
/// `0.1 <= |x| < 1e17` (sign, at most 17 digits and a point, `-0.` and 17 digits), so only
/// smaller magnitudes with many digits (`-9.184850993605148e-16`, rounding noise about zero)
/// and huge ones lose digits, where the exponent form keeps more than a fixed one could: at
/// least 13 significant digits (`-d.ddddddddddddde-300`).
///
/// The value is printed as it is, sign and noise included (`-0`, `-9.1848509936051e-16`):
/// no snapping, so the output depends on the bits of `x` alone and is deterministic.
/// Fixed-width readers such as CalculiX' `*NODE` (20 characters per real) need it.
pub(crate) fn push_f64_fit(out: &mut String, x: f64, width: usize) {
    let start = out.len();
    push_f64(out, x);
    if out.len() - start <= width {
        return;
    }
    // 17 significant digits always round-trip; fewer are tried until the text fits. The
    // length is not monotone in the digits only through an exponent that rounding carries
    // (9.99..e-5 becoming 1.0..e-4), which the loop checks by measuring each text. Rare
    // (tiny or huge magnitudes only), so `format!` is fast enough here.
    let mut buf = String::with_capacity(32);
    for digits in (0..=16).rev() {
        buf.clear();
        write!(buf, "{x:.digits$e}").expect("writing to a String cannot fail");
        if buf.len() <= width || digits == 0 {
            break;
        }
    }
    out.truncate(start);
    out.push_str(&buf);
}

/// Appends an integer in decimal (`itoa`: the bytes of `{}`, without `fmt`); kept beside
/// [`push_f64`] so writers have one way to print numbers.
pub(crate) fn push_int(out: &mut impl Sink, x: impl itoa::Integer) {
    out.put(itoa::Buffer::new().format(x));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(x: f64) -> String {
        let mut s = String::new();
        push_f64(&mut s, x);
        s
    }

    #[test]
    fn picks_the_shorter_form() {
        assert_eq!(f(123.456), "123.456");
        assert_eq!(f(0.1), "0.1");
        assert_eq!(f(1e-7), "1e-7");
        assert_eq!(f(-2.5e-12), "-2.5e-12");
        assert_eq!(f(1e21), "1e21");
        assert_eq!(f(0.0), "0");
        assert_eq!(f(100.0), "100");
        assert_eq!(f(100000.0), "1e5");
        assert_eq!(f(1234567.0), "1234567");
    }

    #[test]
    fn round_trips_bit_exactly() {
        let samples = [
            0.1,
            1e-7,
            123.456,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            1.0 / 3.0,
            -987654.3210987654,
            0.30000000000000004,
        ];
        for x in samples {
            let back: f64 = f(x).parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x:e} printed as {}", f(x));
        }
        // A deterministic sweep over many magnitudes and mantissas.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            if x.is_finite() {
                let back: f64 = f(x).parse().unwrap();
                assert_eq!(back.to_bits(), x.to_bits());
            }
        }
    }

    fn oracle(x: f64) -> String {
        let mut s = String::new();
        push_f64_with_fmt(&mut s, x);
        s
    }

    fn xorshift(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    /// Values where layouts change or digit algorithms disagree most easily.
    fn edge_cases() -> Vec<f64> {
        let mut v = vec![
            0.0,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            5e-324,
            0.1 + 0.2,
            1.0 / 3.0,
            2.0 / 3.0,
            1e23,
            9.007_199_254_740_992e15,
            123_456.789_012_345_67,
        ];
        // Subnormals, the smallest normals and their neighbours.
        for b in (1..2000u64).chain((1u64 << 52) - 1000..(1u64 << 52) + 1000) {
            v.push(f64::from_bits(b));
        }
        // Every power of ten, power of two and their neighbours, both signs.
        let mut anchors: Vec<f64> = (-324..=308).map(|e| format!("1e{e}").parse().unwrap()).collect();
        anchors.extend((-1074..=1023).map(|e| 2f64.powi(e)));
        for a in anchors {
            for k in -3i64..=3 {
                let x = f64::from_bits((a.to_bits() as i64 + k).max(0) as u64);
                v.extend([x, -x]);
            }
        }
        // Integers (small, and about 2^53, 1e16 and 1e17 where the plain form grows digits).
        v.extend((0..20_000).map(f64::from));
        for base in [9_007_199_254_740_992.0f64, 1e15, 1e16, 1e17, 1e21, 1e22] {
            for k in -300..300 {
                v.push(base + k as f64);
                v.push(f64::from_bits((base.to_bits() as i64 + k) as u64));
            }
        }
        // Decimal fractions k / 10^j, as typed parameters are.
        for j in 0..12 {
            for k in 0..2000 {
                v.push(k as f64 / 10f64.powi(j));
            }
        }
        v
    }

    #[test]
    fn equals_the_fmt_oracle() {
        let check = |x: f64| assert_eq!(f(x), oracle(x), "bits {:#018x}", x.to_bits());
        edge_cases().into_iter().for_each(check);
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..1_000_000 {
            // Any bit pattern, then millimetre-like coordinates with every digit count.
            check(f64::from_bits(xorshift(&mut state)));
            let unit = (xorshift(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
            let x = (unit - 0.5) * 400.0;
            check(x);
            let digits = (xorshift(&mut state) % 17) as i32;
            let scale = 10f64.powi(digits);
            check((x * scale).round() / scale);
            check(x * 1e-12);
            check(x * 1e12);
        }
        // Mantissas with few significant bits at every scale about 1: their exact decimals
        // are short, which is where two shortest candidates can tie.
        for q in -80..80 {
            for _ in 0..3000 {
                let bits = xorshift(&mut state);
                let m = (bits >> 11) >> (bits % 53);
                check(m as f64 * 2f64.powi(q));
            }
        }
    }

    #[test]
    fn ties_go_up_as_in_rust() {
        // 1e15 + 0.25 is exact and halfway between the 17-digit ...0.2 and ...0.3.
        assert_eq!(f(1e15 + 0.25), "1000000000000000.3");
        assert_eq!(f(-(1e15 + 0.25)), "-1000000000000000.3");
        assert_eq!(f(1e15 + 0.75), "1000000000000000.8");
        assert_eq!(oracle(1e15 + 0.25), "1000000000000000.3");
    }

    #[test]
    fn integers_equal_fmt() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..200_000 {
            let x = xorshift(&mut state);
            let mut s = String::new();
            push_int(&mut s, x);
            push_int(&mut s, x as i64);
            push_int(&mut s, x as i32);
            push_int(&mut s, (x % 1000) as usize);
            push_int(&mut s, x as u8);
            assert_eq!(s, format!("{x}{}{}{}{}", x as i64, x as i32, x % 1000, x as u8));
        }
        for x in [0i64, -1, i64::MIN, i64::MAX] {
            let mut s = String::new();
            push_int(&mut s, x);
            assert_eq!(s, x.to_string());
        }
    }

    fn fit(x: f64) -> String {
        let mut s = String::new();
        push_f64_fit(&mut s, x, 20);
        s
    }

    #[test]
    #[allow(clippy::excessive_precision)] // the literal the brief gives, as typed
    fn fits_twenty_characters() {
        // Shortest round trip where it fits, bit exact.
        for (x, text) in [
            (123456.789012345678, "123456.78901234567"),
            (-123456.789012345678, "-123456.78901234567"),
            (1e-300, "1e-300"),
            (-1e-300, "-1e-300"),
            (0.0, "0"),
            (-0.0, "-0"),
            (-12.5, "-12.5"),
        ] {
            assert_eq!(fit(x), text);
            assert_eq!(fit(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
        // Too long for its shortest form: as many digits as fit, the nearest such text.
        assert_eq!(fit(-9.184850993605148E-16), "-9.1848509936051e-16");
        assert_eq!(fit(9.184850993605148E-16), "9.18485099360515e-16");
        assert_eq!(fit(-1.2345678901234567e-300), "-1.234567890123e-300");
        assert_eq!(fit(f64::MAX), "1.79769313486232e308");
        assert_eq!(fit(-f64::MAX), "-1.7976931348623e308");
        assert_eq!(fit(5e-324), "5e-324");
        assert_eq!(fit(-f64::MIN_POSITIVE), "-2.225073858507e-308");
        // Rounding that carries into the exponent: the double just below 1e-16.
        let below = f64::from_bits(1e-16f64.to_bits() - 1);
        assert_eq!(fit(below), "1.00000000000000e-16");
        assert_eq!(fit(-below), "-1.0000000000000e-16");
    }

    #[test]
    fn fits_and_stays_close_on_a_sweep() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        for _ in 0..50_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f64::from_bits(state);
            if !x.is_finite() {
                continue;
            }
            let s = fit(x);
            assert!(s.len() <= 20, "{x:e} printed as {s}");
            let back: f64 = s.parse().unwrap();
            let mut shortest = String::new();
            push_f64(&mut shortest, x);
            if shortest.len() <= 20 {
                assert_eq!(s, shortest);
                assert_eq!(back.to_bits(), x.to_bits(), "{x:e} printed as {s}");
            }
            // At least 13 significant digits survive (the worst case, `-d.ddddddddddddde-300`).
            if x != 0.0 && back.is_normal() && x.is_normal() {
                assert!(((back - x) / x).abs() <= 5e-13, "{x:e} printed as {s}");
            }
        }
        // Millimetre coordinates of a mesh from 0.1 to 1e5 mm in magnitude always round-trip.
        for i in 0..100_000u64 {
            let x = (i as f64 * 0.123_456_789_012_345_67 - 6000.0) * 1.000_000_1;
            if x.abs() < 0.1 {
                continue;
            }
            let s = fit(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{x:e} printed as {s}");
        }
    }
}
