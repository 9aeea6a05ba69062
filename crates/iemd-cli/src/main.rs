//! `iemd`: the command line of iemd. Parses arguments, runs one subcommand and
//! turns its error into a one-line message and an exit code: 0 success, 2 bad
//! input or usage, 1 internal failure.

mod cmd;

use iemd_cli::{error, io};

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Denoise, decompose and analyse MEMS gyroscope logs by (interval) empirical mode decomposition.
#[derive(Debug, Parser)]
#[command(name = "iemd", version, propagate_version = true)]
#[command(
    after_help = "Exit codes: 0 success, 2 bad input or usage, 1 internal failure.\n\nExamples:\n  iemd demo\n  iemd denoise gyro.csv --columns gyr_x,gyr_y,gyr_z -o clean.csv --json report.json\n  iemd decompose gyro.csv --column gyr_x -o imfs.csv --json report.json"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Denoise(cmd::denoise::Args),
    Decompose(cmd::decompose::Args),
    Demo(cmd::demo::Args),
    Config(cmd::config::Args),
    Simulate(cmd::simulate::Args),
    Allan(cmd::allan::Args),
}

fn run(cli: Cli) -> error::Result<()> {
    match cli.command {
        Command::Denoise(a) => cmd::denoise::run(a),
        Command::Decompose(a) => cmd::decompose::run(a),
        Command::Demo(a) => cmd::demo::run(a),
        Command::Config(a) => cmd::config::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Allan(a) => cmd::allan::run(a),
    }
}

fn main() -> ExitCode {
    // A panic is a bug: report it on one line and exit 1, without a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!("error: internal failure{at}: {msg}");
    }));
    let cli = Cli::parse();
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
        Err(_) => ExitCode::from(1),
    }
}
