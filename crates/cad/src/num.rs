//! Real numbers as the exchange formats spell them: the shortest text that reads back to the
//! same f64 (so identical geometry gives identical text), with a decimal point always and an
//! `E` exponent where needed.

/// `x` in STEP's and IGES's real syntax: `1.`, `-0.25`, `1.5E-7`. Non-finite values are the
/// caller's to refuse; they are written as `0.`.
pub fn real(x: f64) -> String {
    if !x.is_finite() {
        return "0.".into();
    }
    let s = format!("{x:?}");
    let (mantissa, exponent) = match s.find('e') {
        Some(i) => (&s[..i], Some(&s[i + 1..])),
        None => (s.as_str(), None),
    };
    let mut m = mantissa.to_string();
    if !m.contains('.') {
        m.push('.');
    }
    if m.ends_with(".0") {
        m.pop();
    }
    match exponent {
        Some(e) => format!("{m}E{e}"),
        None => m,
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
