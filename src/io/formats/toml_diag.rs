//! Diagnostics shared by the TOML input files (source models, 2-D models): errors that name
//! the file, the 1-based line and the key, checks of spanned values against documented
//! ranges (`Limits`), and fixed-length arrays that refuse extra elements (`Exact`).

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};
use toml::Spanned;

use super::text_input::{MAX_TEXT_INPUT_BYTES, read_text_input};

/// An error in a TOML input file, with the place it was found.
#[derive(Debug, thiserror::Error)]
pub enum TomlError {
    /// The file could not be read.
    #[error("cannot read {origin}: {source}")]
    Io {
        /// File name.
        origin: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// TOML syntax or schema error (unknown key, missing key, wrong type).
    #[error("{origin}:{line}: {message}")]
    Syntax {
        /// File name (or `<built-in>`).
        origin: String,
        /// 1-based line (0 when the parser gave no position).
        line: usize,
        /// The parser's message, naming the key.
        message: String,
    },
    /// A well-formed value that makes no sense.
    #[error("{origin}:{line}: `{key}`: {message}")]
    Invalid {
        /// File name.
        origin: String,
        /// 1-based line of the offending value.
        line: usize,
        /// Dotted key, e.g. `solenoid[1].inner_radius`.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// A number for messages: plain when of moderate size, in exponent form otherwise (so
/// `1e308` is not printed as 309 digits).
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-3..1e5).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// 1-based line of byte offset `pos` in `text`.
pub(crate) fn line_of(text: &str, pos: usize) -> usize {
    1 + text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
}

/// Read a TOML file as text (at most [`MAX_TEXT_INPUT_BYTES`]).
pub(crate) fn read_text(path: &std::path::Path) -> Result<String, TomlError> {
    read_text_input(path, MAX_TEXT_INPUT_BYTES).map_err(|source| TomlError::Io {
        origin: path.display().to_string(),
        source,
    })
}

/// Deserialize `text`, turning the parser's error into a [`TomlError::Syntax`] with its line.
pub(crate) fn from_str<T: serde::de::DeserializeOwned>(
    text: &str,
    origin: &str,
) -> Result<T, TomlError> {
    toml::from_str(text).map_err(|e| TomlError::Syntax {
        origin: origin.to_string(),
        line: e.span().map_or(0, |s| line_of(text, s.start)),
        message: with_key(&e),
    })
}

/// The parser's message, prefixed with the dotted key it was deserializing when it knows
/// one and the message names no key itself (e.g. "`vehicle.cg_m`: invalid length 4, …";
/// "unknown field `colour`" stays as it is). toml keeps the key path private and prints it
/// (`in `a.b``) only when it has no input to quote, so print it that way.
fn with_key(e: &toml::de::Error) -> String {
    let message = e.message().trim();
    let mut bare = e.clone();
    bare.set_input(None);
    let shown = bare.to_string();
    match shown
        .lines()
        .last()
        .and_then(|l| l.strip_prefix("in `"))
        .and_then(|l| l.strip_suffix('`'))
    {
        Some(key) if !message.contains('`') => format!("`{key}`: {message}"),
        _ => message.to_string(),
    }
}

/// Checks of spanned values of one file.
pub(crate) struct Diag<'a> {
    /// The file's text (for line numbers).
    pub text: &'a str,
    /// The file's name in messages.
    pub origin: &'a str,
}

impl Diag<'_> {
    /// An [`TomlError::Invalid`] at `span`.
    pub fn invalid(
        &self,
        key: String,
        span: std::ops::Range<usize>,
        message: impl Into<String>,
    ) -> TomlError {
        TomlError::Invalid {
            origin: self.origin.to_string(),
            line: self.line(span),
            key,
            message: message.into(),
        }
    }

    /// 1-based line of `span`.
    pub fn line(&self, span: std::ops::Range<usize>) -> usize {
        line_of(self.text, span.start)
    }

    /// The value, if finite.
    pub fn finite(&self, key: String, v: &Spanned<f64>) -> Result<f64, TomlError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.invalid(key, v.span(), format!("{x} is not a finite number")))
        }
    }

    /// The value, if it lies in `lim` (non-finite values never do).
    pub fn within(&self, key: String, v: &Spanned<f64>, lim: Limits) -> Result<f64, TomlError> {
        self.within_at(key, v.span(), *v.get_ref(), lim)
    }

    /// `x` (found at `span`), if it lies in `lim`.
    pub fn within_at(
        &self,
        key: String,
        span: std::ops::Range<usize>,
        x: f64,
        lim: Limits,
    ) -> Result<f64, TomlError> {
        lim.check(x).map_err(|m| self.invalid(key, span, m))
    }
}

/// A documented valid range `lo ≤ x ≤ hi` (or `lo < x ≤ hi` when `lo_open`) of a numeric
/// key, with its unit for messages. Every range is finite, so a value inside it is finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Limits {
    lo: f64,
    lo_open: bool,
    hi: f64,
    unit: &'static str,
}

impl Limits {
    /// `lo ≤ x ≤ hi` (`unit` as printed after the interval, e.g. "m"; "" for none).
    pub const fn closed(lo: f64, hi: f64, unit: &'static str) -> Self {
        Self {
            lo,
            lo_open: false,
            hi,
            unit,
        }
    }

    /// `0 < x ≤ hi`.
    pub const fn positive(hi: f64, unit: &'static str) -> Self {
        Self {
            lo: 0.0,
            lo_open: true,
            hi,
            unit,
        }
    }

    /// `|x| ≤ hi`.
    pub const fn magnitude(hi: f64, unit: &'static str) -> Self {
        Self::closed(-hi, hi, unit)
    }

    /// `x` if it lies in the range, else the message naming the range and `x`.
    pub fn check(&self, x: f64) -> Result<f64, String> {
        let x_text = num(x);
        let above_lo = if self.lo_open {
            x > self.lo
        } else {
            x >= self.lo
        };
        if above_lo && x <= self.hi {
            return Ok(x);
        }
        if !x.is_finite() {
            return Err(format!(
                "must lie in {self} (got {x_text}, not a finite number)"
            ));
        }
        // A sign error reads better as a plain comparison.
        if x > self.hi {
            Err(format!("must lie in {self} (got {x_text})"))
        } else if self.lo > 0.0 && x <= 0.0 || self.lo == 0.0 && self.lo_open {
            Err(format!("must be > 0 (got {x_text}); valid range {self}"))
        } else if self.lo == 0.0 {
            Err(format!("must be >= 0 (got {x_text}); valid range {self}"))
        } else {
            Err(format!("must lie in {self} (got {x_text})"))
        }
    }
}

impl fmt::Display for Limits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let open = if self.lo_open { '(' } else { '[' };
        write!(f, "{open}{}, {}]", num(self.lo), num(self.hi))?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

/// A fixed-length array `[T; N]` that refuses both missing and extra elements.
///
/// serde's own `[T; N]` reads the first N elements and leaves the rest to the format, and
/// the toml crate does not check that nothing is left: `center = [0, 0, 1, 9]` would be
/// read as `[0, 0, 1]`. This type asks for one more element after the N-th and fails with
/// serde's `invalid length` error (the same as for a short array), which the toml parser
/// reports at the array's position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Exact<T, const N: usize>(pub [T; N]);

impl<T, const N: usize> std::ops::Deref for Exact<T, N> {
    type Target = [T; N];
    fn deref(&self) -> &[T; N] {
        &self.0
    }
}

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T, const N: usize>(PhantomData<T>);

        impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for V<T, N> {
            type Value = Exact<T, N>;

            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "an array of exactly {N} elements")
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut items = Vec::with_capacity(N);
                while items.len() < N {
                    match seq.next_element()? {
                        Some(x) => items.push(x),
                        None => return Err(de::Error::invalid_length(items.len(), &self)),
                    }
                }
                let mut len = N;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len > N {
                    return Err(de::Error::invalid_length(len, &self));
                }
                let array: [T; N] = items
                    .try_into()
                    .map_err(|_| de::Error::invalid_length(N, &self))?;
                Ok(Exact(array))
            }
        }

        d.deserialize_seq(V::<T, N>(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize, Debug)]
    struct T3 {
        #[allow(dead_code)]
        v: Spanned<Exact<f64, 3>>,
        #[allow(dead_code)]
        m: Option<Exact<Exact<Spanned<f64>, 2>, 2>>,
    }

    fn parse(text: &str) -> Result<T3, TomlError> {
        from_str(text, "t.toml")
    }

    #[test]
    fn exact_arrays_refuse_short_and_long() {
        let ok = parse("v = [1, 2.5, 3]\nm = [[1, 2], [3, 4]]\n").unwrap();
        assert_eq!(*ok.v.get_ref().0.last().unwrap(), 3.0);
        for (text, len) in [
            ("v = [1, 2]\n", "2"),
            ("v = [0, 0, 1, 9]\n", "4"),
            ("v = [0, 0, 1]\nm = [[1, 2], [3, 4, 5]]\n", "3"),
            ("v = [0, 0, 1]\nm = [[1, 2], [3, 4], [5, 6]]\n", "3"),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(
                e.contains("t.toml:") && e.contains(&format!("invalid length {len}")),
                "{text}: {e}"
            );
        }
        let e = parse("\n\nv = [0, 0, 1, 9]\n").unwrap_err().to_string();
        assert!(
            e.contains("t.toml:3") && e.contains("`v`") && e.contains("exactly 3"),
            "{e}"
        );
    }

    #[test]
    fn limits_name_the_range() {
        let d = Diag {
            text: "a = 1e308\n",
            origin: "t.toml",
        };
        let lim = Limits::positive(1e6, "m");
        assert_eq!(lim.check(2.0), Ok(2.0));
        assert!(lim.check(0.0).is_err() && lim.check(f64::NAN).is_err());
        let e = d
            .within_at("a".into(), 4..9, 1e308, lim)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.toml:1") && e.contains("`a`") && e.contains("(0, 1e6] m"),
            "{e}"
        );
    }
}
