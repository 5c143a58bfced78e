//! Real numbers as the exchange formats spell them: the shortest text that reads back to the
//! same f64 (so identical geometry gives identical text), with a decimal point always and an
//! `E` exponent where needed.

/// `x` in STEP's and IGES's real syntax: `1.`, `-0.25`, `1.5E-7`. Non-finite values are the
/// caller's to refuse; they are written as `0.`.
pub fn real(x: f64) -> String {
    let mut s = String::with_capacity(24);
    push_real(&mut s, x);
    s
}

/// [`real`], appended to `out` without an allocation of its own (the writers format hundreds
/// of thousands of coordinates).
pub fn push_real(out: &mut String, x: f64) {
    use std::fmt::Write;
    if !x.is_finite() {
        out.push_str("0.");
        return;
    }
    let start = out.len();
    // Writing to a String cannot fail.
    let _ = write!(out, "{x:?}");
    let e = out[start..].find('e').map(|i| start + i);
    let mantissa_end = e.unwrap_or(out.len());
    let mantissa = &out[start..mantissa_end];
    if mantissa.ends_with(".0") {
        // `1.0` -> `1.`, `1.0e-7` -> `1.e-7`.
        out.remove(mantissa_end - 1);
    } else if !mantissa.contains('.') {
        out.insert(mantissa_end, '.');
    }
    if let Some(i) = out[start..].find('e') {
        out.replace_range(start + i..start + i + 1, "E");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_read_back_exactly() {
        for (x, text) in
            [(1.0, "1."), (-0.25, "-0.25"), (1.5e-7, "1.5E-7"), (0.0, "0."), (1e21, "1.E21"), (123.456, "123.456")]
        {
            assert_eq!(real(x), text);
        }
        for x in [std::f64::consts::PI, 1.0 / 3.0, -7.123456789012345e-12, 9.87654321e8] {
            let t = real(x).replace('E', "e");
            assert_eq!(t.parse::<f64>().unwrap(), x);
        }
    }
}
