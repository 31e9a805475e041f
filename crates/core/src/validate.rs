//! Checks of input numbers that name the field and say what was expected.

/// A number outside what a field accepts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}` = {value}: expected {expected}")]
pub struct InvalidValue {
    /// The field (`speed`, `vehicle.mass`, `t_end`, ...).
    pub field: String,
    /// The value given.
    pub value: f64,
    /// What is accepted (`a finite positive number`, ...).
    pub expected: &'static str,
}

impl InvalidValue {
    /// An error for `field` = `value`.
    pub fn new(field: impl Into<String>, value: f64, expected: &'static str) -> Self {
        Self {
            field: field.into(),
            value,
            expected,
        }
    }
}

/// `x` rounded to 7 significant digits and printed in its shortest form, for messages:
/// `0.006201797387083176` → `0.006201797`, `-0.06` → `-0.06`, `1e300` → `1e300`.
pub fn short(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let rounded: f64 = format!("{x:.6e}").parse().unwrap_or(x);
    let plain = format!("{rounded}");
    let sci = format!("{rounded:e}");
    if plain.len() <= sci.len() + 2 {
        plain
    } else {
        sci
    }
}

/// `text` with every line longer than `max` characters cut to its first `max` and a note of
/// how many were left out: input echoed in a message (a TOML line, a CSV row) stays readable
/// whatever the input.
pub fn cut_lines(text: &str, max: usize) -> String {
    text.split('\n')
        .map(|line| {
            let n = line.chars().count();
            if n <= max {
                line.to_string()
            } else {
                let head: String = line.chars().take(max).collect();
                format!("{head}… ({} more characters)", n - max)
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `value` must be finite and `> 0`.
pub fn finite_positive(field: &str, value: f64) -> Result<f64, InvalidValue> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(InvalidValue::new(field, value, "a finite positive number"))
    }
}

/// `value` must be finite and `≥ 0`.
pub fn finite_non_negative(field: &str, value: f64) -> Result<f64, InvalidValue> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(InvalidValue::new(field, value, "a finite number ≥ 0"))
    }
}

/// `value` must be finite.
pub fn finite(field: &str, value: f64) -> Result<f64, InvalidValue> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(InvalidValue::new(field, value, "a finite number"))
    }
}

/// `(lo, hi)` must be finite with `lo < hi`.
pub fn window(field: &str, (lo, hi): (f64, f64)) -> Result<(f64, f64), InvalidValue> {
    finite(field, lo)?;
    finite(field, hi)?;
    if lo < hi {
        Ok((lo, hi))
    } else {
        Err(InvalidValue::new(
            field,
            hi,
            "an upper end above the lower end",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_are_cut() {
        let long = "x".repeat(1000);
        let cut = cut_lines(&format!("a\n{long}\nb"), 10);
        assert_eq!(cut, "a\nxxxxxxxxxx… (990 more characters)\nb");
        assert_eq!(cut_lines("short", 10), "short");
    }

    #[test]
    fn short_numbers_for_messages() {
        assert_eq!(short(0.006201797387083176), "0.006201797");
        assert_eq!(short(-0.06), "-0.06");
        assert_eq!(short(60.0), "60");
        assert_eq!(short(1e300), "1e300");
        assert_eq!(short(-1.543000386028369), "-1.543");
        assert_eq!(short(f64::NAN), "NaN");
    }

    #[test]
    fn messages_name_the_field_and_the_expectation() {
        assert_eq!(finite_positive("speed", 3.0), Ok(3.0));
        let e = finite_positive("speed", -1.0).unwrap_err().to_string();
        assert_eq!(e, "`speed` = -1: expected a finite positive number");
        assert!(finite_positive("mu", f64::NAN).is_err());
        assert!(finite_non_negative("sigma", 0.0).is_ok());
        assert!(finite_non_negative("sigma", -0.0).is_ok());
        assert!(finite_non_negative("sigma", -1e-300).is_err());
        assert!(window("window", (1.0, 1.0)).is_err());
        assert!(window("window", (0.0, f64::INFINITY)).is_err());
        assert_eq!(window("window", (-1.0, 1.0)), Ok((-1.0, 1.0)));
    }
}
