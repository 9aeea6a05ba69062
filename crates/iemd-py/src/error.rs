//! The one mapping of Rust errors to Python exceptions.

use pyo3::PyErr;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};

/// An error on its way to Python.
pub struct Error(PyErr);

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        e.0
    }
}

/// Every `iemd_core` error but two is about a value the caller gave (the
/// samples, an option, a push after `finish`): `ValueError`, with the core's
/// message; a failing temporary file is an `OSError`, and a stream's output
/// block too small is the binding's own fault (it sizes that block), a
/// `RuntimeError`. Listed one by one so that a new variant has to be placed
/// here.
impl From<iemd_core::Error> for Error {
    fn from(e: iemd_core::Error) -> Self {
        use iemd_core::Error as E;
        let msg = e.to_string();
        Error(match e {
            E::EmptyInput
            | E::TooShort { .. }
            | E::FlatAllan { .. }
            | E::NonFinite { .. }
            | E::Gap { .. }
            | E::SampleRate(_)
            | E::AxisLength { .. }
            | E::Config { .. }
            | E::NoiseModel { .. }
            | E::NoiseMismatch { .. }
            | E::SampleWidth { .. }
            | E::StreamFinished => PyValueError::new_err(msg),
            E::OutputTooSmall { .. } => PyRuntimeError::new_err(format!("internal failure: {msg}")),
            // The temporary IMF file of a long record: the system's fault
            // (a full disk), as Python reports such failures.
            E::TempFile(_) => PyOSError::new_err(msg),
        })
    }
}

/// serde_json's message without the position in the JSON (" at line 1 column
/// 274"): the JSON is the binding's own, the caller never saw it.
fn message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    let at = format!(" at line {} column {}", e.line(), e.column());
    s.strip_suffix(&at).unwrap_or(&s).to_string()
}

/// `unknown variant `x`, expected one of `a`, `b`` as the value and the
/// choices in Python's quotes: (`'x'`, `'a', 'b'`).
fn unknown_variant(msg: &str) -> Option<(String, String)> {
    let rest = msg.strip_prefix("unknown variant `")?;
    let (value, rest) = rest.split_once('`')?;
    let choices = rest
        .strip_prefix(", expected one of ")
        .or_else(|| rest.strip_prefix(", expected "))?;
    Some((format!("'{value}'"), choices.replace('`', "'")))
}

/// TypeError for a value of the wrong type or an unknown field (as a wrong
/// keyword argument is), ValueError for any other bad value.
fn config_error(msg: String, kind: &str) -> Error {
    Error(
        if kind.starts_with("invalid type") || kind.starts_with("unknown field") {
            PyTypeError::new_err(msg)
        } else {
            PyValueError::new_err(msg)
        },
    )
}

/// A JSON the binding built (a simulation profile, a report) that does not
/// parse: its message without the position.
impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Self {
        let m = message(&e);
        config_error(format!("invalid options: {m}"), &m)
    }
}

/// A configuration that does not map onto `Config`, told in terms of the
/// keyword option: the path `denoise.scheme` is the option `scheme`, the path
/// `emd.stop.rule` the option `stop` (the section is not named: the keywords
/// are the fields; deeper paths, where serde keeps them, as `option['key']`;
/// within a tagged option such as `stop` serde does not, so a bad `sd` there
/// is told as the option `stop`).
/// An unknown name reads
/// `scheme='wavelet' is not one of 'iemd', 'paper', 'emd', 'ar'`.
impl From<serde_path_to_error::Error<serde_json::Error>> for Error {
    fn from(e: serde_path_to_error::Error<serde_json::Error>) -> Self {
        use serde_path_to_error::Segment;
        let mut option = String::new();
        for (i, seg) in e.path().iter().enumerate() {
            match seg {
                // The first segment is the section.
                Segment::Map { key } | Segment::Enum { variant: key } if i > 0 => {
                    if option.is_empty() {
                        option.push_str(key);
                    } else {
                        option.push_str(&format!("['{key}']"));
                    }
                }
                Segment::Seq { index } => option.push_str(&format!("[{index}]")),
                _ => {}
            }
        }
        let m = message(e.inner());
        let variant = unknown_variant(&m);
        // A tagged option's rule is named by the option itself (`stop="cauchy"`,
        // or `stop={"rule": "cauchy", ...}`): an unknown rule is the option's value.
        if variant.is_some()
            && let Some(tagged) = option.strip_suffix("['rule']")
        {
            option.truncate(tagged.len());
        }
        let msg = match (option.is_empty(), variant) {
            (false, Some((value, choices))) if choices.contains(',') => {
                format!("{option}={value} is not one of {choices}")
            }
            (false, Some((value, choices))) => format!("{option}={value} is not {choices}"),
            (false, None) => format!("option {option}: {m}"),
            (true, _) => format!("invalid options: {m}"),
        };
        config_error(msg, &m)
    }
}
