//! `iemd decompose`: the EMD of one column, written as a CSV of IMFs.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args as ClapArgs;
use iemd_core::{Decomposition, decompose};
use serde_json::json;

use crate::error::{CliError, Result};
use crate::io::{self, ColumnSpec, Place, Request, Table};

/// Decompose one column into intrinsic mode functions (IMF_1 the fastest) and a residue.
#[derive(Debug, ClapArgs)]
#[command(after_help = "\
The output CSV has the input's time column (when it has one), then imf_1 .. imf_n and
residue; the columns add up to the input column. Input: CSV, TSV or whitespace-separated
text, with or without a header, optionally .gz; a single line of numbers is one column.

Examples:
  iemd decompose walk.csv --column 'Gyroscope X (deg/s)' -o imfs.csv --json report.json
  iemd decompose gyro2_x.txt -o imfs.csv --json - --config emd.toml")]
pub struct Args {
    /// Input table (`-` for standard input).
    #[arg(value_name = "INPUT")]
    input: String,
    /// Output CSV of the IMFs and the residue (`-` for standard output).
    #[arg(short, long, value_name = "IMFS.csv")]
    output: String,
    /// Column to decompose: a header name, or a 1-based index (a number is
    /// always an index). Default: the first column that is not the time column.
    #[arg(short, long, value_name = "NAME|INDEX")]
    column: Option<String>,
    /// Sampling rate in Hz. Default: 1 / median time step of the time column
    /// (`time*`, `t`, `timestamp`, in seconds), else 100 Hz.
    #[arg(long, value_name = "HZ")]
    fs: Option<f64>,
    /// Time column (header name or 1-based index), in seconds, when it is not
    /// named `time*`, `t` or `timestamp`.
    #[arg(long, value_name = "NAME|INDEX")]
    time_column: Option<String>,
    /// Write a JSON report (number of IMFs, stop reasons, per-IMF diagnostics); `-`: standard output.
    #[arg(long, value_name = "REPORT.json")]
    json: Option<String>,
    /// Configuration file, JSON or TOML (see `iemd config --print-default`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let input = Place::parse(&args.input);
    let output = Place::parse(&args.output);
    let report = args.json.as_deref().map(Place::parse);
    io::check_outputs(&input, &output, report.as_ref())?;
    let cfg = super::load_config(args.config.as_deref())?;
    let req = Request {
        columns: args
            .column
            .as_deref()
            .map(ColumnSpec::parse)
            .into_iter()
            .collect(),
        fs: args.fs,
        time: args.time_column.as_deref().map(ColumnSpec::parse),
        allow_missing: false,
    };
    let table = io::read_table(&input, &req)?;
    io::warn_about_time(&table);
    let x = &table.columns[0].values;
    let t0 = Instant::now();
    let d =
        decompose(x, &cfg.emd).map_err(|e| CliError::input(format!("{}: {e}", table.source)))?;
    let elapsed = t0.elapsed().as_secs_f64();

    let names: Vec<String> = (1..=d.n_imfs()).map(|i| format!("imf_{i}")).collect();
    let mut header: Vec<&str> = Vec::new();
    let mut cols: Vec<&[f64]> = Vec::new();
    if let Some(t) = &table.time {
        header.push(&t.name);
        cols.push(&t.values);
    }
    for (name, imf) in names.iter().zip(&d.imfs) {
        header.push(name);
        cols.push(imf);
    }
    header.push("residue");
    cols.push(&d.residue);
    io::write_atomic(&output, |w| io::write_csv(w, &header, &cols))?;

    if let Some(r) = &report {
        let value = report_json(&table, &d, &cfg, elapsed);
        io::write_atomic(r, |w| {
            serde_json::to_writer_pretty(&mut *w, &value)?;
            writeln!(w)
        })?;
    }
    Ok(())
}

/// The report: input, rate, stop reason and one entry per IMF. Units are in
/// the key names; amplitudes are in the input's unit.
fn report_json(
    table: &Table,
    d: &Decomposition,
    cfg: &iemd_core::Config,
    elapsed: f64,
) -> serde_json::Value {
    let n = table.columns[0].values.len();
    let duration = n as f64 / table.fs;
    let imfs: Vec<_> = d
        .imfs
        .iter()
        .zip(&d.diagnostics)
        .enumerate()
        .map(|(i, (imf, g))| {
            json!({
                "imf": i + 1,
                "siftings": g.siftings,
                "stop": g.stop,
                "extrema": g.extrema,
                "zero_crossings": g.zero_crossings,
                // Half a period per zero crossing.
                "mean_frequency_hz": g.zero_crossings as f64 / (2.0 * duration),
                "rms": rms(imf),
            })
        })
        .collect();
    json!({
        "schema": "iemd.decompose/1",
        "input": table.source,
        "column": table.columns[0].name,
        "time_column": table.time.as_ref().map(|t| &t.name),
        "samples": n,
        "fs_hz": table.fs,
        "fs_source": table.fs_source.as_str(),
        "duration_s": duration,
        "n_imfs": d.n_imfs(),
        "stop": d.stop,
        "elapsed_s": elapsed,
        "config": cfg,
        "imfs": imfs,
        "residue": { "rms": rms(&d.residue), "mean": mean(&d.residue) },
    })
}

fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    x.iter().sum::<f64>() / x.len() as f64
}
