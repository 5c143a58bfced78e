//! Number formatting shared by the text formats.

use std::fmt::Write;

/// Appends `x` in the shorter of Rust's two shortest-round-trip forms, `{}` and `{:e}`.
///
/// Both forms print the fewest digits that parse back to the identical `f64`, and both are
/// produced by Rust itself rather than the C library, so they are the same on every platform
/// and in every locale. `{}` alone never uses an exponent, which turns `1e-7` into
/// `0.0000001` and `1e300` into 301 digits; taking the shorter form keeps files compact without
/// losing a bit. Ties go to `{}`, the form people read more easily.
pub(crate) fn push_f64(out: &mut String, x: f64) {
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
    // (9.99..e-5 becoming 1.0..e-4), which the loop checks by measuring each text.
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

/// Appends an integer; kept beside [`push_f64`] so writers have one way to print numbers.
pub(crate) fn push_int(out: &mut String, x: impl std::fmt::Display) {
    write!(out, "{x}").expect("writing to a String cannot fail");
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
