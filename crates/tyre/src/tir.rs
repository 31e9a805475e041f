//! Reading tyre property files (`.tir`, the MF-Tyre / Adams / PAC2002 format).
//!
//! A `.tir` file is a list of `[SECTION]`s of `KEY = VALUE` lines. What real files hold, and this
//! reader handles: CRLF or LF line endings; `$` and `!` comment lines and `$` inline comments
//! (a comment may hold `=` or an unbalanced quote); quoted strings with padding (`'radians'`,
//! `= 'LEFT'`); numbers with Fortran-style exponents (`-3.7604e-005`, `1.0D-3`); blank values
//! (`KEY =` — read as absent); a `[SHAPE]` section of bare number rows under a `{…}` header; the
//! same key in two sections (`MASS` in `[UNITS]` and `[INERTIA]`). The same key twice in one
//! section is an error (which value a tool takes is not defined).
//!
//! No crate on crates.io reads the format (it has no formal grammar), so it is written here.

use std::collections::BTreeMap;

/// A value of a `.tir` file.
#[derive(Debug, Clone, PartialEq)]
pub enum TirValue {
    /// A number.
    Num(f64),
    /// A quoted string, without its quotes and padding.
    Str(String),
}

/// One `KEY = VALUE` entry with its line (1-based).
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The value.
    pub value: TirValue,
    /// Line in the file.
    pub line: usize,
}

/// A parsed `.tir` file: sections of entries (names upper-cased), the `[SHAPE]` rows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TirFile {
    /// `section → key → entry`; keys before any section are in section `""`.
    pub sections: BTreeMap<String, BTreeMap<String, Entry>>,
    /// Rows of the `[SHAPE]` table (radial, width).
    pub shape: Vec<Vec<f64>>,
}

/// A `.tir` file that cannot be read, with the line that says why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TirError {
    /// A line that is not a section, a comment, a shape row or `KEY = VALUE`.
    #[error("line {line}: expected `[SECTION]`, `KEY = VALUE` or a comment, found `{text}`")]
    Syntax {
        /// Line (1-based).
        line: usize,
        /// The line, cut.
        text: String,
    },
    /// A value that is neither a number nor a quoted string.
    #[error("line {line}: `{key}` = `{text}`: expected a number or a quoted string")]
    Value {
        /// Line.
        line: usize,
        /// Key.
        key: String,
        /// The value text, cut.
        text: String,
    },
    /// A quoted string without its closing quote.
    #[error("line {line}: `{key}`: the quoted string is not closed")]
    Unclosed {
        /// Line.
        line: usize,
        /// Key.
        key: String,
    },
    /// The same key twice in one section.
    #[error("line {line}: `{key}` appears twice in [{section}] (first on line {first})")]
    Duplicate {
        /// Line of the second.
        line: usize,
        /// First line.
        first: usize,
        /// Key.
        key: String,
        /// Section.
        section: String,
    },
    /// A number row of `[SHAPE]` that does not parse.
    #[error("line {line}: [SHAPE] row `{text}`: expected numbers")]
    Shape {
        /// Line.
        line: usize,
        /// The row, cut.
        text: String,
    },
    /// A required key is missing.
    #[error("`{key}` (section [{section}]) is missing: {why}")]
    Missing {
        /// Section.
        section: String,
        /// Key.
        key: String,
        /// What it is needed for.
        why: String,
    },
    /// A key has a value the model cannot use.
    #[error("line {line}: `{key}` = {value}: {expected}")]
    Invalid {
        /// Line.
        line: usize,
        /// Key.
        key: String,
        /// Value as written.
        value: String,
        /// What is expected.
        expected: String,
    },
}

fn cut(s: &str) -> String {
    let mut t: String = s.chars().take(80).collect();
    if s.chars().count() > 80 {
        t.push('…');
    }
    t
}

/// Parses a number as written in `.tir` files (Fortran `D` exponents accepted).
fn number(s: &str) -> Option<f64> {
    let t = s.trim();
    let v = t
        .parse::<f64>()
        .ok()
        .or_else(|| t.replace(['D', 'd'], "E").parse::<f64>().ok())?;
    v.is_finite().then_some(v)
}

impl TirFile {
    /// Parses the text of a `.tir` file.
    pub fn parse(text: &str) -> Result<TirFile, TirError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut out = TirFile::default();
        let mut section = String::new();
        for (i, raw) in text.split('\n').enumerate() {
            let line = i + 1;
            let t = raw.trim_end_matches('\r').trim();
            if t.is_empty() || t.starts_with('$') || t.starts_with('!') {
                continue;
            }
            if let Some(rest) = t.strip_prefix('[') {
                let Some(end) = rest.find(']') else {
                    return Err(TirError::Syntax { line, text: cut(t) });
                };
                section = rest[..end].trim().to_ascii_uppercase();
                out.sections.entry(section.clone()).or_default();
                continue;
            }
            if section == "SHAPE" {
                if t.starts_with('{') {
                    continue; // column header, e.g. `{radial width}`
                }
                let body = t.split(['$', '!']).next().unwrap_or("");
                let row: Option<Vec<f64>> = body.split_whitespace().map(number).collect();
                match row {
                    Some(r) if !r.is_empty() => {
                        out.shape.push(r);
                        continue;
                    }
                    _ => return Err(TirError::Shape { line, text: cut(t) }),
                }
            }
            let Some(eq) = t.find('=') else {
                return Err(TirError::Syntax { line, text: cut(t) });
            };
            let key = t[..eq].trim().to_ascii_uppercase();
            if key.is_empty() || key.contains(char::is_whitespace) {
                return Err(TirError::Syntax { line, text: cut(t) });
            }
            let v = t[eq + 1..].trim_start();
            let value = if let Some(q) = v.chars().next().filter(|c| *c == '\'' || *c == '"') {
                let body = &v[1..];
                let Some(end) = body.find(q) else {
                    return Err(TirError::Unclosed { line, key });
                };
                Some(TirValue::Str(body[..end].trim().to_string()))
            } else {
                let body = v.split(['$', '!']).next().unwrap_or("").trim();
                if body.is_empty() {
                    None // a blank value: the key is absent
                } else {
                    Some(TirValue::Num(number(body).ok_or_else(|| {
                        TirError::Value {
                            line,
                            key: key.clone(),
                            text: cut(body),
                        }
                    })?))
                }
            };
            let entries = out.sections.entry(section.clone()).or_default();
            if let Some(first) = entries.get(&key) {
                return Err(TirError::Duplicate {
                    line,
                    first: first.line,
                    key,
                    section: section.clone(),
                });
            }
            if let Some(value) = value {
                entries.insert(key, Entry { value, line });
            }
        }
        Ok(out)
    }

    /// The entry `key` of `section`.
    pub fn entry(&self, section: &str, key: &str) -> Option<&Entry> {
        self.sections.get(section).and_then(|s| s.get(key))
    }

    /// The number `key` of `section`: `Ok(None)` when absent, an error when it is a string.
    pub fn num(&self, section: &str, key: &str) -> Result<Option<f64>, TirError> {
        match self.entry(section, key) {
            None => Ok(None),
            Some(Entry {
                value: TirValue::Num(v),
                ..
            }) => Ok(Some(*v)),
            Some(Entry {
                value: TirValue::Str(s),
                line,
            }) => Err(TirError::Invalid {
                line: *line,
                key: key.into(),
                value: format!("'{s}'"),
                expected: "expected a number".into(),
            }),
        }
    }

    /// The string `key` of `section`, when present as a string.
    pub fn string(&self, section: &str, key: &str) -> Option<&str> {
        match self.entry(section, key) {
            Some(Entry {
                value: TirValue::Str(s),
                ..
            }) => Some(s),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_real_files_hold() {
        let text = "[MDI_HEADER]\r\nFILE_TYPE ='tir'\r\n! comment = with equals\r\n$---units\r\n[UNITS]\nANGLE = 'radians'   $ angle\nMASS ='kg'\n[INERTIA]\nMASS = 9.3 $Tyre Mass\n[SHAPE]\n{radial width}\n 1.0 0.0\n 0.9 1.0\n[LATERAL_COEFFICIENTS]\nPHY2 = 8.9094e-005 $ shift\nQDZ1 = 0.09 $Peak trail Dpt\" = Dpt*(Fz/F\nPKY9 =\nXD = 1.5D-3\n";
        let f = TirFile::parse(text).unwrap();
        assert_eq!(f.string("UNITS", "ANGLE"), Some("radians"));
        assert_eq!(f.string("UNITS", "MASS"), Some("kg"));
        assert_eq!(f.num("INERTIA", "MASS").unwrap(), Some(9.3));
        assert_eq!(
            f.num("LATERAL_COEFFICIENTS", "PHY2").unwrap(),
            Some(8.9094e-5)
        );
        assert_eq!(f.num("LATERAL_COEFFICIENTS", "QDZ1").unwrap(), Some(0.09));
        assert_eq!(f.num("LATERAL_COEFFICIENTS", "PKY9").unwrap(), None);
        assert_eq!(f.num("LATERAL_COEFFICIENTS", "XD").unwrap(), Some(1.5e-3));
        assert_eq!(f.shape, vec![vec![1.0, 0.0], vec![0.9, 1.0]]);
        assert!(f.num("UNITS", "ANGLE").is_err());
    }

    #[test]
    fn bad_lines_are_errors_with_their_line() {
        let e = TirFile::parse("[A]\nX = 1\nX = 2\n").unwrap_err();
        assert!(
            matches!(
                e,
                TirError::Duplicate {
                    line: 3,
                    first: 2,
                    ..
                }
            ),
            "{e}"
        );
        let e = TirFile::parse("[A]\nX = abc\n").unwrap_err();
        assert!(e.to_string().starts_with("line 2: `X`"), "{e}");
        let e = TirFile::parse("[A]\nX = 'open\n").unwrap_err();
        assert!(matches!(e, TirError::Unclosed { line: 2, .. }), "{e}");
        let e = TirFile::parse("[A\n").unwrap_err();
        assert!(matches!(e, TirError::Syntax { line: 1, .. }), "{e}");
        let e = TirFile::parse("[SHAPE]\n1.0 x\n").unwrap_err();
        assert!(matches!(e, TirError::Shape { line: 2, .. }), "{e}");
        let e = TirFile::parse("[A]\njust words\n").unwrap_err();
        assert!(matches!(e, TirError::Syntax { line: 2, .. }), "{e}");
        let e = TirFile::parse("[A]\nX = 1e999\n").unwrap_err();
        assert!(matches!(e, TirError::Value { .. }), "{e}");
    }
}
