//! The problems of a scene file: each names the key, the value and what is allowed.
//! `Check` collects every problem while the tables are resolved, so one report lists
//! them all; [`SceneError`] is what reading a scene returns.

use std::fmt;

/// One problem found in a scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    pub key: String,
    pub value: String,
    pub allowed: String,
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.key, self.value, self.allowed)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read scene file {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("scene file {path} is not a valid scene: {message}")]
    Parse { path: String, message: String },
    #[error("scene file {path} has {} invalid value(s):\n{}", problems.len(), problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        path: String,
        problems: Vec<Problem>,
    },
}

impl SceneError {
    /// The problems of an invalid scene (empty for I/O and parse errors).
    pub fn problems(&self) -> &[Problem] {
        match self {
            SceneError::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

/// A number as a problem quotes it: exactly (shortest round trip), in exponent form when
/// the plain form would be long (1e300 is not 301 digits).
pub(crate) fn shown(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-5..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Collects problems while resolving.
pub(crate) struct Check {
    pub(crate) problems: Vec<Problem>,
}

impl Check {
    pub(crate) fn fail(&mut self, key: &str, value: impl fmt::Display, allowed: impl Into<String>) {
        self.problems.push(Problem {
            key: key.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        });
    }

    /// A finite number within `ok`, or the default.
    pub(crate) fn num(
        &mut self,
        key: &str,
        v: Option<f64>,
        default: f64,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> f64 {
        match v {
            None => default,
            Some(x) if x.is_finite() && ok(x) => x,
            Some(x) => {
                self.fail(key, shown(x), allowed);
                default
            }
        }
    }

    pub(crate) fn opt(
        &mut self,
        key: &str,
        v: Option<f64>,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Option<f64> {
        match v {
            Some(x) if !(x.is_finite() && ok(x)) => {
                self.fail(key, shown(x), allowed);
                None
            }
            other => other,
        }
    }

    pub(crate) fn required(
        &mut self,
        key: &str,
        v: Option<f64>,
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> f64 {
        match v {
            None => {
                self.fail(key, "(missing)", format!("required; {allowed}"));
                f64::NAN
            }
            Some(_) => self.opt(key, v, ok, allowed).unwrap_or(f64::NAN),
        }
    }

    pub(crate) fn int(&mut self, key: &str, v: Option<i64>, default: i64, lo: i64, hi: i64) -> i64 {
        match v {
            None => default,
            Some(x) if (lo..=hi).contains(&x) => x,
            Some(x) => {
                self.fail(key, x, format!("an integer from {lo} to {hi}"));
                default
            }
        }
    }

    pub(crate) fn choice<'a>(
        &mut self,
        key: &str,
        v: &Option<String>,
        default: &'a str,
        allowed: &[&'a str],
    ) -> &'a str {
        match v {
            None => default,
            Some(s) => match allowed.iter().find(|a| **a == s.as_str()) {
                Some(a) => a,
                None => {
                    let list = allowed
                        .iter()
                        .map(|a| format!("\"{a}\""))
                        .collect::<Vec<_>>();
                    self.fail(
                        key,
                        format!("\"{s}\""),
                        format!("one of {}", list.join(", ")),
                    );
                    default
                }
            },
        }
    }

    pub(crate) fn exclusive(&mut self, a: (&str, bool), b: (&str, bool)) {
        if a.1 && b.1 {
            self.fail(
                a.0,
                "(set)",
                format!("give either {} or {}, not both", a.0, b.0),
            );
        }
    }
}
