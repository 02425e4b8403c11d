//! Diagnostics shared by the TOML input files (source models, 2-D models): errors that name
//! the file, the 1-based line and the key, and checks of spanned values.

use toml::Spanned;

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

/// 1-based line of byte offset `pos` in `text`.
pub(crate) fn line_of(text: &str, pos: usize) -> usize {
    1 + text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
}

/// Read a TOML file as text.
pub(crate) fn read_text(path: &std::path::Path) -> Result<String, TomlError> {
    std::fs::read_to_string(path).map_err(|source| TomlError::Io {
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
        message: e.message().trim().to_string(),
    })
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

    /// The value, if finite and > 0.
    pub fn positive(&self, key: String, v: &Spanned<f64>) -> Result<f64, TomlError> {
        let x = self.finite(key.clone(), v)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.invalid(key, v.span(), format!("must be > 0 (got {x})")))
        }
    }
}
