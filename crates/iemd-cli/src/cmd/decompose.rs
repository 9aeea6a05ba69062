//! `iemd decompose`: the EMD of one column, written as a CSV of IMFs.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args as ClapArgs;
use iemd_core::emd::decompose_stored;
use iemd_core::emd::store::StoredDecomposition;
use iemd_core::low_memory;
use serde_json::json;

use crate::error::{CliError, Result};
use crate::io::{self, ColumnSpec, Place, Request, Table};
use crate::plot::{self, COLOURS, Panel, Stack};
use crate::progress::Progress;

/// Decompose one column into intrinsic mode functions (IMF_1 the fastest) and a residue.
#[derive(Debug, ClapArgs)]
#[command(after_help = "\
The output CSV has the input's time column (when it has one), then imf_1 .. imf_n and
residue; the columns add up to the input column. Input: CSV, TSV or whitespace-separated
text, with or without a header, optionally .gz; a single line of numbers is one column.
Units: IMFs and residue are in the input's unit (deg/s for gyro rates); time in seconds; fs in
Hz (it only sets the report's mean frequencies). Defaults: Cauchy's SD stop rule (SD < 0.2),
at most 50 siftings per IMF, IMFs until the residue is monotonic (see `iemd config
--print-default`). A column of more than `denoise.low_memory_above` samples (default
2,097,152) keeps its IMFs but the first in an anonymous file in the temporary directory
(TMPDIR) while they are written; the output is the same. The JSON schema is in the README.

Examples:
  iemd decompose walk.csv --column 'Gyroscope X (deg/s)' -o imfs.csv --json report.json
  iemd decompose gyro2_x.txt -o imfs.csv --json - --config emd.toml
  iemd decompose walk.csv --column 2 -o imfs.csv --plot imfs.png")]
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
    /// Plot the input, the IMF stack and the residue; SVG or PNG by the extension.
    #[arg(long, value_name = "FILE.svg|FILE.png")]
    plot: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let input = Place::parse(&args.input);
    let output = Place::parse(&args.output);
    let report = args.json.as_deref().map(Place::parse);
    io::check_outputs(&input, &output, report.as_ref())?;
    if let Some(p) = &args.plot {
        plot::check(p, &input, &[Some(&output), report.as_ref()])?;
    }
    // The outputs' temporary files are made now: an unwritable place fails before the work.
    let out_file = io::Pending::reserve(&output)?;
    let report_file = report.as_ref().map(io::Pending::reserve).transpose()?;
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
    let progress = Progress::new(0, "", "reading");
    let table = io::read_table(&input, &req)?;
    io::warn_about_time(&table);
    let x = &table.columns[0].values;
    progress.stage("decomposing");
    let t0 = Instant::now();
    // A long record (as `iemd denoise` decides it, `denoise.low_memory_above`)
    // keeps IMF_1 in memory and the other IMFs in an anonymous temporary file,
    // read back a block of rows at a time as the CSV is written.
    let budget = if low_memory(x.len(), &cfg) {
        8 * x.len()
    } else {
        usize::MAX
    };
    let in_input = |e| CliError::input(format!("{}: {e}", table.source));
    let d = decompose_stored(x, &cfg.emd, budget).map_err(in_input)?;
    let elapsed = t0.elapsed().as_secs_f64();
    progress.stage("writing");

    let names: Vec<String> = (1..=d.n_imfs()).map(|i| format!("imf_{i}")).collect();
    let mut header: Vec<&str> = Vec::new();
    let time = table.time.as_ref();
    if let Some(t) = time {
        header.push(&t.name);
    }
    header.extend(names.iter().map(String::as_str));
    header.push("residue");
    let first_imf = usize::from(time.is_some());
    out_file.commit(|w| {
        io::write_csv_blocks(w, &header, x.len(), &mut |k, start, buf| {
            // Column k: the time, an IMF (from the store), or the residue.
            let held: Option<&[f64]> = match (time, k.checked_sub(first_imf)) {
                (Some(t), None) => Some(&t.values),
                (_, Some(i)) if i < d.n_imfs() => None,
                _ => Some(&d.residue),
            };
            match held {
                Some(v) => buf.copy_from_slice(&v[start..start + buf.len()]),
                None => d
                    .imfs
                    .read(k - first_imf, start, buf)
                    .map_err(std::io::Error::other)?,
            }
            Ok(())
        })
    })?;

    if let Some(r) = report_file {
        let value = report_json(&table, &d, &cfg, elapsed).map_err(in_input)?;
        r.commit(|w| io::write_json(w, &value))?;
    }
    if let Some(p) = &args.plot {
        progress.stage("plotting");
        plot::write(p, &figure(&table, &d).map_err(in_input)?)?;
    }
    progress.finish();
    Ok(())
}

/// The input, IMF_1 (fastest) .. IMF_n and the residue, one strip each.
fn figure(table: &Table, d: &StoredDecomposition) -> std::result::Result<Stack, iemd_core::Error> {
    let x = &table.columns[0].values;
    let t = plot::times(
        table.time.as_ref().map(|c| c.values.as_slice()),
        x.len(),
        table.fs,
    );
    let reduce = |y: &[f64]| plot::reduce(&t, y, plot::BUCKETS);
    let grey = plotters::style::RGBColor(90, 90, 90);
    let mut panels = vec![Panel {
        label: "input".to_string(),
        series: vec![(reduce(x), grey)],
        tall: true,
    }];
    d.imfs.for_each(|i, imf| {
        panels.push(Panel {
            label: format!("IMF {}", i + 1),
            series: vec![(reduce(imf), COLOURS[0])],
            tall: false,
        });
    })?;
    panels.push(Panel {
        label: "residue".to_string(),
        series: vec![(reduce(&d.residue), grey)],
        tall: false,
    });
    Ok(Stack {
        title: format!("iemd decompose: {}", table.source),
        legend: format!(
            "{} IMFs (IMF 1 the fastest) and the residue; they add up to the input",
            d.n_imfs()
        ),
        columns: vec![(table.columns[0].name.clone(), panels)],
        t_range: (
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(1.0),
        ),
    })
}

/// The report: input, rate, stop reason and one entry per IMF. Units are in
/// the key names; amplitudes are in the input's unit.
fn report_json(
    table: &Table,
    d: &StoredDecomposition,
    cfg: &iemd_core::Config,
    elapsed: f64,
) -> std::result::Result<serde_json::Value, iemd_core::Error> {
    let n = table.columns[0].values.len();
    let duration = n as f64 / table.fs;
    let mut rms_of = Vec::with_capacity(d.n_imfs());
    d.imfs.for_each(|_, imf| rms_of.push(rms(imf)))?;
    let imfs: Vec<_> = rms_of
        .iter()
        .zip(&d.diagnostics)
        .enumerate()
        .map(|(i, (&imf_rms, g))| {
            json!({
                "imf": i + 1,
                "siftings": g.siftings,
                "stop": g.stop,
                "extrema": g.extrema,
                "zero_crossings": g.zero_crossings,
                // Half a period per zero crossing.
                "mean_frequency_hz": g.zero_crossings as f64 / (2.0 * duration),
                "rms": imf_rms,
            })
        })
        .collect();
    Ok(json!({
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
        "units": { "rms": "input unit", "mean": "input unit", "mean_frequency_hz": "Hz" },
        "imfs": imfs,
        "residue": { "rms": rms(&d.residue), "mean": mean(&d.residue) },
    }))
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
