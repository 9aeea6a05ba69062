//! `iemd config`: shows the configuration that `--config FILE` maps onto.

use clap::Args as ClapArgs;
use iemd_core::Config;

use crate::error::{CliError, Result};

/// Show the configuration (defaults, or a file's values after defaults are filled in).
#[derive(Debug, ClapArgs)]
#[command(
    after_help = "The sections are emd (sifting), screen (j and k boundaries), denoise (scheme,\nsmoother, models) and stream (iemd stream: lag, window, refits); units are given beside each field in the library docs.\n\nExamples:\n  iemd config --print-default > iemd.json\n  iemd config --check iemd.toml\n  iemd denoise log.csv -o clean.csv --config iemd.toml"
)]
pub struct Args {
    /// Print the default configuration as JSON (every field, with its default value).
    #[arg(long)]
    print_default: bool,
    /// Read FILE (JSON or TOML), check it and print the full configuration it gives, as JSON.
    #[arg(long, value_name = "FILE", conflicts_with = "print_default")]
    check: Option<std::path::PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let cfg = match (&args.check, args.print_default) {
        (Some(path), _) => super::load_config(Some(path))?,
        (None, true) => Config::default(),
        (None, false) => {
            return Err(CliError::input(
                "config: give --print-default or --check FILE",
            ));
        }
    };
    let text = serde_json::to_string_pretty(&cfg).map_err(|e| CliError::internal(e.to_string()))?;
    println!("{text}");
    Ok(())
}
