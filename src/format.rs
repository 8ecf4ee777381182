//! How numbers are printed for people (the terminal, table5.md): one rule, significant
//! digits. A result is shown with `RESULT_DIGITS` significant digits whatever its size
//! (a rail acceleration of 2307 m/s², a tunnel acceleration of 0.02130 m/s²), and
//! numbers printed beside it (a spread, a range) to the same decimal place. An input
//! value (a mat stiffness of 0.06 N/mm³) is shown as written, without the digits that
//! a conversion of units adds (`0.060000000000000005`). Files for programs (CSV, JSON)
//! keep every digit.

/// Significant digits of a computed result.
pub const RESULT_DIGITS: usize = 4;

/// Decimal places that give `x` `digits` significant digits (0 for large numbers).
pub fn decimals(x: f64, digits: usize) -> usize {
    if x == 0.0 || !x.is_finite() {
        return digits.saturating_sub(1);
    }
    // Round first, so that 9.9996 with four digits counts as 10.00, not 9.9996.
    let e = x.abs().log10().floor() as i64;
    let rounded = round_to(x, (digits as i64 - 1 - e).max(0) as usize);
    let e = rounded.abs().log10().floor() as i64;
    (digits as i64 - 1 - e).max(0) as usize
}

fn round_to(x: f64, d: usize) -> f64 {
    format!("{x:.d$}").parse().unwrap_or(x)
}

/// `x` with `digits` significant digits, trailing zeros kept (they are significant);
/// large numbers are rounded to the unit (2306.51 with four digits is 2307), and an
/// exact zero is `0`.
pub fn significant(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        // No digit of an exact zero is significant.
        return "0".to_string();
    }
    let d = decimals(x, digits);
    if d == 0 {
        let p = 10f64.powi((x.abs().log10().floor() as i32 + 1 - digits as i32).max(0));
        return format!("{:.0}", (x / p).round() * p);
    }
    format!("{x:.d$}")
}

/// A result: `significant(x, RESULT_DIGITS)`.
pub fn result(x: f64) -> String {
    significant(x, RESULT_DIGITS)
}

/// `x` to `decimals` places: a number shown beside a result, to its decimal place.
pub fn to_places(x: f64, decimals: usize) -> String {
    format!("{x:.decimals$}")
}

/// An input value as written: twelve significant digits at most, trailing zeros (and
/// a trailing point) dropped.
pub fn input(x: f64) -> String {
    let s = significant(x, 12);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A value as an error message shows it: a number at or above 1e12 or below 1e-4 in
/// magnitude, which Rust's plain notation spells with runs of zeros (`1e300` as a 1
/// and 300 zeros, `1e-9` as `0.000000001`), in scientific notation, the shortest that
/// reads back the same; anything else as it is.
pub fn value_text(text: &str) -> std::borrow::Cow<'_, str> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x != 0.0 && (x.abs() >= 1e12 || x.abs() < 1e-4) => {
            format!("{x:e}").into()
        }
        _ => text.into(),
    }
}

/// A parameter value of any size in `digits` significant figures: in exponent form
/// below 1e-3 and from 1e6 on (3.150e-7, 3.500e4 stays 35000), else as `significant`.
pub fn value(x: f64, digits: usize) -> String {
    if x.is_finite() && x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{:.*e}", digits.saturating_sub(1), x)
    } else {
        significant(x, digits)
    }
}

/// An input value of any size as given: `input` from 1e-3 to 1e6, else the shortest
/// exponent form (1e-8, 3.15e-7).
pub fn input_any(x: f64) -> String {
    if x.is_finite() && x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{x:e}")
    } else {
        input(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits_at_every_size() {
        assert_eq!(result(2306.5089), "2307");
        assert_eq!(result(154.1579), "154.2");
        assert_eq!(result(74.9489), "74.95");
        assert_eq!(result(2.664), "2.664");
        assert_eq!(result(0.2524), "0.2524");
        assert_eq!(result(0.0213), "0.02130");
        assert_eq!(result(0.0406), "0.04060");
        assert_eq!(result(12345.6), "12350");
        assert_eq!(result(0.0), "0");
        assert_eq!(result(-4.44611), "-4.446");
        // Rounding that carries into the next decade.
        assert_eq!(result(9.99996), "10.00");
        assert_eq!(decimals(9.99996, 4), 2);
        assert_eq!(decimals(0.0213, 4), 5);
    }

    #[test]
    fn values_in_messages() {
        assert_eq!(value_text(&1e300f64.to_string()), "1e300");
        assert_eq!(value_text(&1e-9f64.to_string()), "1e-9");
        assert_eq!(
            value_text(&9.223372036854776e18f64.to_string()),
            "9.223372036854776e18"
        );
        assert_eq!(
            value_text(&0.0000953674771154f64.to_string()),
            "9.53674771154e-5"
        );
        for plain in [
            "0.04", "200", "0.00125", "-1", "NaN", "inf", "0", "\"fast\"", "1000000",
        ] {
            assert_eq!(value_text(plain), plain);
        }
        assert_eq!(value_text("0.00000025"), "2.5e-7");
    }

    #[test]
    fn inputs_as_written() {
        assert_eq!(input(0.060000000000000005), "0.06");
        assert_eq!(input(4.0), "4");
        assert_eq!(input(0.04), "0.04");
        assert_eq!(input(2.5e-7), "0.00000025");
        assert_eq!(input(17.375), "17.375");
    }
}
