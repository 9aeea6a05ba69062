//! One module per subcommand; each has an `Args` (clap) and a `run`.

pub mod allan;
pub mod completions;
pub mod config;
pub mod decompose;
pub mod demo;
pub mod denoise;
pub mod evaluate;
pub mod simulate;
pub mod stream;

use std::path::Path;

use iemd_core::Config;

use crate::error::{CliError, Result};
use crate::io::{ColumnSpec, Place, Request};

/// The input of a subcommand that reads rate columns (`allan`, `denoise`).
#[derive(Debug, clap::Args)]
pub struct InputColumns {
    /// Input table (`-` for standard input).
    #[arg(value_name = "INPUT")]
    pub input: String,
    /// Columns to use, comma-separated header names or 1-based indexes.
    /// Default: the first column that is not the time column.
    #[arg(short, long, value_name = "NAMES", value_delimiter = ',')]
    pub columns: Vec<String>,
    /// Sampling rate in Hz. Default: from the time column, else 100 Hz.
    #[arg(long, value_name = "HZ")]
    pub fs: Option<f64>,
    /// The time column (seconds), when its name is not `time*`, `t` or `timestamp`.
    #[arg(long, value_name = "NAME|INDEX")]
    pub time_column: Option<String>,
}

impl InputColumns {
    /// Where the input is read from.
    pub fn place(&self) -> Place {
        Place::parse(&self.input)
    }

    /// What to read from it.
    pub fn request(&self) -> Request {
        Request {
            columns: self.columns.iter().map(|c| ColumnSpec::parse(c)).collect(),
            fs: self.fs,
            time: self.time_column.as_deref().map(ColumnSpec::parse),
            allow_missing: false,
        }
    }
}

/// Reads a configuration file, JSON or TOML (by extension; otherwise JSON is
/// tried first), onto [`Config`]: missing fields keep their defaults, unknown
/// fields are an error. The result is validated.
pub fn load_config(path: Option<&Path>) -> Result<Config> {
    let Some(path) = path else {
        return Ok(Config::default());
    };
    let name = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("{name}: cannot read: {e}")))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let cfg = match ext.as_deref() {
        Some("toml") => from_toml(&text).map_err(|e| CliError::input(format!("{name}: {e}")))?,
        Some("json") => from_json(&text).map_err(|e| CliError::input(format!("{name}: {e}")))?,
        _ => match from_json(&text) {
            Ok(c) => c,
            Err(je) => from_toml(&text).map_err(|te| {
                CliError::input(format!("{name}: neither JSON ({je}) nor TOML ({te})"))
            })?,
        },
    };
    cfg.validate()
        .map_err(|e| CliError::input(format!("{name}: {e}")))?;
    Ok(cfg)
}

fn from_json(text: &str) -> std::result::Result<Config, String> {
    serde_json::from_str(text).map_err(|e| e.to_string())
}

fn from_toml(text: &str) -> std::result::Result<Config, String> {
    toml::from_str(text).map_err(|e| {
        // toml's Display spans several lines with a source excerpt; keep one.
        let line = e
            .span()
            .map(|s| 1 + text[..s.start.min(text.len())].matches('\n').count());
        match line {
            Some(l) => format!("line {l}: {}", e.message()),
            None => e.message().to_string(),
        }
    })
}
