//! The error of the command line: bad input (exit code 2) or an internal
//! failure (exit code 1). Messages are one line and name the file, and where
//! it applies the line, column and offending value.

use std::fmt;

/// What ended a subcommand early.
#[derive(Debug)]
pub enum CliError {
    /// The input, an option or a configuration file is wrong: exit code 2.
    Input(String),
    /// Something failed that the input does not explain: exit code 1.
    Internal(String),
}

impl CliError {
    pub fn input(msg: impl Into<String>) -> Self {
        CliError::Input(msg.into())
    }

    pub fn internal(msg: impl Into<String>) -> Self {
        CliError::Internal(msg.into())
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let msg = match self {
            CliError::Input(m) | CliError::Internal(m) => m,
        };
        // One line, whatever a library put in its message.
        let mut first = true;
        for part in msg.lines().map(str::trim).filter(|l| !l.is_empty()) {
            if !first {
                f.write_str(" ")?;
            }
            f.write_str(part)?;
            first = false;
        }
        Ok(())
    }
}

/// Every error of `iemd_core` is about the data or the options given to it.
impl From<iemd_core::Error> for CliError {
    fn from(e: iemd_core::Error) -> Self {
        CliError::Input(e.to_string())
    }
}

pub type Result<T> = std::result::Result<T, CliError>;
