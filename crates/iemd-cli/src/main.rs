//! `iemd`: the command line of iemd. Parses arguments, runs one subcommand and
//! turns its error into a one-line message and an exit code: 0 success, 2 bad
//! input or usage, 1 internal failure.

mod cmd;
mod plot;

use iemd_cli::{error, io, progress};

use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

/// Denoise, decompose and analyse MEMS gyroscope logs by (interval) empirical mode decomposition.
#[derive(Debug, Parser)]
#[command(name = "iemd", version, propagate_version = true)]
#[command(after_help = "\
Units: rates in the input's unit (deg/s for gyro logs), time in seconds, rates of sampling
in Hz; each subcommand's --help gives its units, defaults and examples.

Threads: --threads N sets the number of worker threads (axes run in parallel); without it
RAYON_NUM_THREADS, else one per core. IEMD_PARALLELISM=off runs everything on one thread
whatever --threads says. Results are the same for any number of threads.

Exit codes: 0 success, 2 bad input or usage, 1 internal failure.

Examples:
  iemd demo
  iemd denoise gyro.csv --columns gyr_x,gyr_y,gyr_z -o clean.csv --json report.json
  sensor_logger | iemd stream --columns gx,gy,gz --fs 200 --lag 0.2 | nav_app
  iemd decompose gyro.csv --column gyr_x -o imfs.csv --plot imfs.svg
  iemd allan static.csv --columns gyr_x,gyr_y,gyr_z --plot allan.png
  iemd completions bash > ~/.local/share/bash-completion/completions/iemd")]
struct Cli {
    /// No progress bar and no warnings on standard error (errors are still printed).
    #[arg(
        short,
        long,
        global = true,
        help_heading = "Global options",
        display_order = 100
    )]
    quiet: bool,
    /// Worker threads (at least 1). Default: RAYON_NUM_THREADS, else one per core.
    #[arg(
        long,
        global = true,
        value_name = "N",
        value_parser = clap::value_parser!(u16).range(1..),
        help_heading = "Global options",
        display_order = 101
    )]
    threads: Option<u16>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Denoise(cmd::denoise::Args),
    Stream(cmd::stream::Args),
    Decompose(cmd::decompose::Args),
    Demo(cmd::demo::Args),
    Evaluate(cmd::evaluate::Args),
    Config(cmd::config::Args),
    Simulate(cmd::simulate::Args),
    Allan(cmd::allan::Args),
    Completions(cmd::completions::Args),
}

fn run(cli: Cli) -> error::Result<()> {
    progress::set_quiet(cli.quiet);
    io::clean_up_on_signals();
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
            .map_err(|e| error::CliError::internal(format!("--threads {n}: {e}")))?;
    }
    match cli.command {
        Command::Denoise(a) => cmd::denoise::run(a),
        Command::Stream(a) => cmd::stream::run(a),
        Command::Decompose(a) => cmd::decompose::run(a),
        Command::Demo(a) => cmd::demo::run(a),
        Command::Evaluate(a) => cmd::evaluate::run(a),
        Command::Config(a) => cmd::config::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Allan(a) => cmd::allan::run(a),
        Command::Completions(a) => cmd::completions::run(a, Cli::command()),
    }
}

/// clap's usage error on one line: its message (with the offending value and,
/// for a choice, the possible values), without the usage and the hint that
/// follow the first blank line.
fn one_line_usage_error(rendered: &str) -> String {
    let parts: Vec<&str> = rendered
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim)
        .collect();
    let msg = parts.join(" ");
    if msg.starts_with("error:") {
        format!("{msg} (see --help)")
    } else {
        format!("error: {msg} (see --help)")
    }
}

/// Keeps freed memory in the process for reuse (glibc's allocator on Linux).
///
/// By default glibc maps every allocation above 128 KiB-32 MiB afresh and
/// returns freed memory at the heap's top to the system, so each record-length
/// buffer of a long record (80 MB per value at 1e7 samples) costs a fresh
/// `mmap`, a page fault per 4 KiB and a `munmap`. Measured on
/// `benches/memory.sh` at 1e7 x 3: 227.8 s of denoising and 94 s of the run
/// in the kernel; with freed memory kept, 140.9 s, and the peak 1,782 MiB
/// against 1,654. A process that ends after one job loses nothing by holding
/// its peak; the library leaves the allocator as its host set it.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets two allocator parameters; it is called before
    // any thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 1 << 30);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}

fn main() -> ExitCode {
    keep_freed_memory();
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
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: clap's own output, exit 0.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // `iemd` alone: the help, as a usage error.
            let _ = e.print();
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("{}", one_line_usage_error(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
        Err(_) => ExitCode::from(1),
    }
}
