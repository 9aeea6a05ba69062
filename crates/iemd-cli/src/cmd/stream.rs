//! `iemd stream`: denoise rows as they arrive, each written once its lag has
//! passed ([`iemd_core::stream`]), for a pipe from a sensor logger to a
//! navigation program.

use std::io::{self as stdio, Write};
use std::path::PathBuf;

use clap::Args as ClapArgs;
use iemd_core::Stream;

use crate::error::{CliError, Result};
use crate::io::{self, ColumnSpec, Place, Request, RowReader};
use crate::progress;

/// Rows whose time stamps give the rate when neither --fs nor the
/// configuration does: the median of their 15 steps.
const RATE_ROWS: usize = 16;

/// Relative deviation of a time step from 1 / fs above which a warning is given.
const JITTER_WARNING: f64 = 0.05;

/// Denoise gyro rate columns as the rows arrive, with a fixed lag (real-time use).
#[derive(Debug, ClapArgs)]
#[command(after_help = "\
Each row is read as it arrives and its denoised values are written, and flushed, as soon as
the row LAG seconds later has arrived; at the end of the input the last rows are written too,
so the output has one row per input row. The estimator is a fixed-lag Kalman smoother on an
AR + white noise model per axis, refitted on a recent window (the [stream] section of
--config: window, refit_every, warmup, handover, blend, fit_samples, refit = inline|thread).
Until the first model takes over (warmup + handover), the output is the input. At the rate
of the input the window must hold at least the lag and 64 samples, and the warm-up at least
64 samples and 8 x denoise.ar_max_order (80 by default).

The output CSV has the input's time column (when it has one), copied as written, and the
denoised columns under their input names; each row carries the time of the input row it
belongs to. The input rules are those of `iemd denoise` (header, --columns, --time-column),
except that a line of numbers is always one row.

Rate: --fs, else the median time step of the first 16 rows (which are held until then, so the
first outputs come 16 rows late once), else 100 Hz. A time step more than 5% away from 1 / fs,
or a repeated time, is warned about once.

Errors: a bad row (not a number, nan, inf, a missing field, time going backwards) ends the
stream with a one-line error naming the line, column and value, exit code 2. On standard
output the rows before it have been written, and the last of them (smoothed with the rows
up to the bad one) are written before the error.

Output: standard output is flushed after every row. A file (-o FILE) is written to a
temporary file beside it and renamed over FILE when the input has ended without error; a
failed or interrupted run (Ctrl-C) leaves FILE as it was, so for a live stream that you will
interrupt, redirect standard output (`> FILE`), which keeps every row written.

Units: the output is in the input's unit (deg/s for gyro rates); time and --lag in seconds;
--fs in Hz. Defaults: lag 0 (causal filter), the first column that is not the time column.

Examples:
  sensor_logger | iemd stream --columns gx,gy,gz --fs 200 --lag 0.2 | nav_app
  iemd stream drive.csv --columns gx,gy,gz --lag 0.5 --noise static_allan.json -o clean.csv
  iemd stream log.csv --columns 2,3,4 --config stream.toml > clean.csv")]
pub struct Args {
    /// Input table (`-` for standard input).
    #[arg(value_name = "INPUT", default_value = "-")]
    input: String,
    /// Output CSV (`-` for standard output).
    #[arg(short, long, value_name = "OUT.csv", default_value = "-")]
    output: String,
    /// Columns to use, comma-separated header names or 1-based indexes.
    /// Default: the first column that is not the time column.
    #[arg(short, long, value_name = "NAMES", value_delimiter = ',')]
    columns: Vec<String>,
    /// Sampling rate in Hz. Default: from the first 16 time stamps, else 100 Hz.
    #[arg(long, value_name = "HZ")]
    fs: Option<f64>,
    /// The time column (seconds), when its name is not `time*`, `t` or `timestamp`.
    #[arg(long, value_name = "NAME|INDEX")]
    time_column: Option<String>,
    /// Fixed lag in seconds: each row is written when the row this much later
    /// has arrived. Default: the configuration's `stream.lag` (0, causal).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    lag: Option<f64>,
    /// Configuration file, JSON or TOML (see `iemd config --print-default`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// The sensor's noise model, as for `iemd denoise --noise`: the JSON
    /// report of `iemd allan --json` on a static recording of the same
    /// sensor (one axis for all, or one per column), or a JSON object with
    /// n_deg_per_sqrt_h (b_deg_per_h, k_deg_per_h_1p5). Its white level is
    /// the model's measurement noise.
    #[arg(long, value_name = "FILE")]
    noise: Option<PathBuf>,
}

/// A row read before the rate was known: its line, values and time.
struct Held {
    line: u64,
    values: Vec<f64>,
    time: Option<(f64, String)>,
}

pub fn run(args: Args) -> Result<()> {
    let input = Place::parse(&args.input);
    let output = Place::parse(&args.output);
    io::check_outputs(&input, &output, None)?;
    let out_file = io::Pending::reserve(&output)?;
    let mut cfg = super::load_config(args.config.as_deref())?;
    if let Some(lag) = args.lag {
        if !(lag.is_finite() && lag >= 0.0) {
            return Err(CliError::input(format!(
                "--lag {lag}: the lag must be a finite number of seconds, 0 or more"
            )));
        }
        cfg.stream.lag = lag;
    }
    if let Some(fs) = args.fs {
        // The same check as `denoise`, before any input is waited for.
        io::rate(Some(fs), None, "--fs")?;
    }
    let req = Request {
        columns: args.columns.iter().map(|c| ColumnSpec::parse(c)).collect(),
        fs: args.fs,
        time: args.time_column.as_deref().map(ColumnSpec::parse),
        allow_missing: false,
    };
    // The noise model is read before the input is waited for; whether it
    // has a model per column is known once the header has come.
    let noise_error = |e: &dyn std::fmt::Display| {
        let path = args.noise.as_deref().unwrap_or(std::path::Path::new(""));
        CliError::input(format!("--noise {}: {e}", path.display()))
    };
    if let Some(path) = &args.noise {
        let text = std::fs::read_to_string(path).map_err(|e| noise_error(&e))?;
        let models = iemd_core::noise_model::parse(&text).map_err(|e| noise_error(&e))?;
        cfg.denoise.noise = Some(models);
    }
    let mut reader = RowReader::open(&input, &req)?;
    let axes = reader.column_names().len();
    if let Some(models) = &cfg.denoise.noise {
        iemd_core::noise_model::per_axis(models, axes).map_err(|e| noise_error(&e))?;
    }

    // The rate must be known before the first push: hold the first rows
    // until their time stamps give it (or a bad row or the end comes).
    let mut held: Vec<Held> = Vec::new();
    let mut failure: Option<CliError> = None;
    let mut row = vec![0.0; axes];
    let needs_rate = args.fs.is_none() && reader.time_name().is_some();
    let mut ended = false;
    while held.len() < if needs_rate { RATE_ROWS } else { 1 } {
        match reader.next_row(&mut row) {
            Ok(Some(r)) => held.push(Held {
                line: r.line,
                values: row.clone(),
                time: r.time.map(|(t, s)| (t, s.to_string())),
            }),
            Ok(None) => {
                ended = true;
                break;
            }
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    let times = reader.time_name().map(|name| io::Column {
        name: name.to_string(),
        values: held
            .iter()
            .filter_map(|h| h.time.as_ref())
            .map(|t| t.0)
            .collect(),
    });
    let fs = match io::rate(args.fs, times.as_ref(), reader.source()) {
        Ok((fs, _)) => fs,
        // A bad row among the first is the first thing wrong with the input.
        Err(e) => return Err(failure.unwrap_or(e)),
    };
    let stream = Stream::new(axes, fs, &cfg).map_err(|e| {
        // The library's pointer is to its docs; a command line user has the help.
        let e = e.to_string().replace(
            "see the stream module doc for the least lengths",
            "the least lengths are in `iemd stream --help`",
        );
        CliError::input(format!("{} at {} Hz: {e}", reader.source(), shown(fs)))
    })?;

    let mut header: Vec<&str> = reader.time_name().into_iter().collect();
    header.extend(reader.column_names());
    let header: Vec<String> = header.into_iter().map(String::from).collect();
    let flush = output == Place::Std;
    let source = reader.source().to_string();
    let written = out_file.commit(|w| {
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        io::write_csv(w, &header, &[])?;
        if flush {
            w.flush()?;
        }
        let mut run = Runner::new(stream, reader.time_name().is_some(), w, flush);
        for h in &held {
            let time = h.time.as_ref().map(|(t, s)| (*t, s.as_str()));
            run.push(h.line, &h.values, time, &source)?;
        }
        while failure.is_none() && !ended {
            match reader.next_row(&mut row) {
                Ok(Some(r)) => run.push(r.line, &row, r.time, &source)?,
                Ok(None) => ended = true,
                Err(e) => failure = Some(e),
            }
        }
        run.finish()?;
        if failure.is_some() && !flush {
            // A failed run leaves the -o file as it was: no rename.
            return Err(stdio::Error::other("bad input"));
        }
        Ok(())
    });
    match failure {
        Some(e) => Err(e),
        None => written,
    }
}

/// The stream, the time stamps of the rows it has not given back yet, and
/// where its rows go.
struct Runner<'w> {
    stream: Stream,
    /// The time fields of the last L + 1 rows pushed (row k in slot k mod
    /// (L + 1)), when the input has a time column.
    times: Vec<String>,
    out: &'w mut dyn Write,
    flush: bool,
    line: String,
    watch: TimeWatch,
}

impl<'w> Runner<'w> {
    fn new(stream: Stream, timed: bool, out: &'w mut dyn Write, flush: bool) -> Self {
        let slots = if timed { stream.lag() + 1 } else { 0 };
        let watch = TimeWatch::new(stream.fs());
        Runner {
            stream,
            times: vec![String::new(); slots],
            out,
            flush,
            line: String::new(),
            watch,
        }
    }

    fn push(
        &mut self,
        line: u64,
        values: &[f64],
        time: Option<(f64, &str)>,
        source: &str,
    ) -> stdio::Result<()> {
        let k = self.stream.pushed();
        if let Some((t, s)) = time {
            self.watch.check(t, line, source);
            let n = self.times.len() as u64;
            let slot = &mut self.times[(k % n) as usize];
            slot.clear();
            slot.push_str(s);
        }
        let lag = self.stream.lag() as u64;
        // The reader refuses non-finite values and every row has one value
        // per axis, so a push cannot fail; an error here is a bug.
        match self.stream.push(values) {
            Ok(Some(out)) => format_row(&mut self.line, time_of(&self.times, k - lag), out),
            Ok(None) => return Ok(()),
            Err(e) => return Err(stdio::Error::other(format!("stream: {e}"))),
        }
        self.write_line()
    }

    /// Ends the stream and writes its remaining rows.
    fn finish(mut self) -> stdio::Result<()> {
        let rest = self.stream.finish();
        let axes = self.stream.axes();
        let pushed = self.stream.pushed();
        let rows = (rest.len() / axes) as u64;
        for (r, values) in rest.chunks_exact(axes).enumerate() {
            let k = pushed - rows + r as u64;
            format_row(&mut self.line, time_of(&self.times, k), values);
            self.write_line()?;
        }
        self.out.flush()
    }

    fn write_line(&mut self) -> stdio::Result<()> {
        self.out.write_all(self.line.as_bytes())?;
        if self.flush {
            self.out.flush()?;
        }
        Ok(())
    }
}

/// The time field of row `k` in the ring (k among the last L + 1 pushed).
fn time_of(times: &[String], k: u64) -> Option<&str> {
    let n = times.len() as u64;
    (n > 0).then(|| times[(k % n) as usize].as_str())
}

/// A rate or step in messages: 6 decimals at most, so that a rate estimated
/// from time stamps reads 100, not 99.99999999999991.
fn shown(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// One CSV line: the time field if any, then the values in the shortest form
/// that reads back to the same f64.
fn format_row(line: &mut String, time: Option<&str>, values: &[f64]) {
    use std::fmt::Write as _;
    line.clear();
    if let Some(t) = time {
        line.push_str(t);
        line.push(',');
    }
    for (i, v) in values.iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        let _ = write!(line, "{v}");
    }
    line.push('\n');
}

/// Warns once about a time step far from 1 / fs and once about a repeated
/// time, with the line where each was first seen.
struct TimeWatch {
    fs: f64,
    prev: Option<f64>,
    jitter_warned: bool,
    repeat_warned: bool,
}

impl TimeWatch {
    fn new(fs: f64) -> Self {
        TimeWatch {
            fs,
            prev: None,
            jitter_warned: false,
            repeat_warned: false,
        }
    }

    fn check(&mut self, t: f64, line: u64, source: &str) {
        if let Some(prev) = self.prev.replace(t) {
            let dt = t - prev;
            if dt == 0.0 {
                if !self.repeat_warned {
                    self.repeat_warned = true;
                    progress::warn(&format!(
                        "{source}: line {line}: the time {t} repeats the previous row's \
                         (warned once)"
                    ));
                }
            } else if !self.jitter_warned && (dt * self.fs - 1.0).abs() > JITTER_WARNING {
                self.jitter_warned = true;
                progress::warn(&format!(
                    "{source}: line {line}: a time step of {} s is {:.0}% away from \
                     1 / fs; using fs = {} Hz (warned once)",
                    shown(dt),
                    100.0 * (dt * self.fs - 1.0).abs(),
                    shown(self.fs)
                ));
            }
        }
    }
}
