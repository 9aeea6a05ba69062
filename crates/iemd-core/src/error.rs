//! The one error type of the library. Every fallible public function returns
//! `Result<_, Error>`; the CLI prints the message as it is and the Python
//! bindings map each variant to one exception type.

use thiserror::Error;

/// Everything that can go wrong in `iemd-core`, each variant naming the problem.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// The input series has no samples.
    #[error("input is empty: at least one sample is needed")]
    EmptyInput,
    /// The input is shorter than the operation needs.
    #[error("input too short: {len} samples, {what} needs at least {min}")]
    TooShort {
        len: usize,
        min: usize,
        what: &'static str,
    },
    /// The Allan deviation is zero at all but fewer than two averaging times
    /// (a constant series, or one that steps so rarely that its clusters'
    /// means agree), so there is nothing to fit the noise coefficients to.
    #[error(
        "the Allan deviation is zero at {zero} of {taus} averaging times (is the series constant?): the noise-coefficient fit needs a positive deviation at 2 or more"
    )]
    FlatAllan { zero: usize, taus: usize },
    /// A NaN or infinite sample.
    #[error("non-finite value {value} at index {index}{}", axis.map(|a| format!(" of axis {a}")).unwrap_or_default())]
    NonFinite {
        index: usize,
        axis: Option<usize>,
        value: f64,
    },
    /// A run of non-finite samples longer than `denoise.fill_gaps` allows (or
    /// the whole record).
    #[error("a gap of {len} non-finite samples at index {start}{} is longer than denoise.fill_gaps = {max}", axis.map(|a| format!(" of axis {a}")).unwrap_or_default())]
    Gap {
        start: usize,
        len: usize,
        axis: Option<usize>,
        max: usize,
    },
    /// The sampling rate is not a finite positive number.
    #[error("invalid sampling rate {0} Hz: it must be finite and greater than 0")]
    SampleRate(f64),
    /// The axes of a multi-axis input differ in length.
    #[error("axes differ in length: axis 0 has {first} samples, axis {axis} has {len}")]
    AxisLength {
        first: usize,
        axis: usize,
        len: usize,
    },
    /// The temporary file that holds the IMFs of a long record could not be
    /// made, written or read (a full disk, say); the message names the cause.
    #[error(
        "{0} (the IMFs of a long record are kept in the system's temporary directory; set TMPDIR to another place)"
    )]
    TempFile(String),
    /// A configuration value is out of its range.
    #[error("invalid configuration: {field} = {value}: {reason}")]
    Config {
        field: &'static str,
        value: String,
        reason: &'static str,
    },
    /// A noise model (`--noise FILE`, Python `noise=`) is malformed.
    #[error("invalid noise model: {field} = {value}: {reason}")]
    NoiseModel {
        field: String,
        value: String,
        reason: &'static str,
    },
    /// A noise model does not fit the record it is applied to.
    #[error(
        "the noise model does not fit the record{}: its white level {model:.4} per sample at this rate is {relation} the record's own estimate {record:.4} ({reason})",
        axis.map(|a| format!(" (axis {a})")).unwrap_or_default()
    )]
    NoiseMismatch {
        axis: Option<usize>,
        model: f64,
        record: f64,
        relation: &'static str,
        reason: &'static str,
    },
    /// A stream sample (or block) whose width is not the stream's number of axes.
    #[error("a stream sample has {got} values but the stream has {axes} axes")]
    SampleWidth { axes: usize, got: usize },
    /// The output block given to a stream cannot hold the rows it may return.
    #[error("the output block holds {got} values, {need} are needed")]
    OutputTooSmall { need: usize, got: usize },
    /// A sample was pushed after `finish`.
    #[error("the stream is finished: no sample can be pushed after finish()")]
    StreamFinished,
}

/// Checks that every sample is finite; names the first one that is not.
pub fn check_finite(x: &[f64], axis: Option<usize>) -> Result<(), Error> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFinite {
            index,
            axis,
            value: x[index],
        }),
        None => Ok(()),
    }
}
