//! `iemd denoise`: denoise gyro rate columns and write them under their own
//! names beside the time column, with an optional JSON report per axis.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args as ClapArgs;
use iemd_core::screen::Class;
use iemd_core::{Denoised, Error, Scheme, denoise_with, low_memory};
use plotters::style::RGBColor;
use serde_json::json;

use crate::error::{CliError, Result};
use crate::io::{self, Place, Table};
use crate::plot::{self, Panel, Stack};
use crate::progress::Progress;

/// Denoise gyro rate columns (deg/s or any unit) by interval empirical mode decomposition.
#[derive(Debug, ClapArgs)]
#[command(after_help = "\
Schemes: iemd (default; per-record choice by even/odd cross-validation, within a band of Stein
unbiased risks on the whole record, among gated Wiener estimators on the whole signal and in
short-time Fourier frames, EMD interval thresholding, a whole-signal AR + RTS smoother, EMD
partial reconstruction, the mean and the raw input, with the noise level from the record's
first IMF or from --noise), paper (the paper's scheme 3 followed literally), emd (scheme 2:
drop the leading noise IMFs), ar (scheme 1: AR model + Kalman smoother on the whole signal).

The output CSV has the input's time column (when it has one) and the denoised columns under
their input names. The JSON report gives per axis: scheme, n_imfs, j, k, bhattacharyya,
acf_variance, classes, per-IMF diagnostics, the fitted models (AR phi in the convention
x_t = sum phi_i x_(t-i) + a_t, innovation variance sigma2 and measurement noise r in the
input's unit squared), noise_sigma and noise_level (input unit, and its source), the white
levels estimated, the iemd candidates with their cross-validated and Stein risks and
the one chosen.

Units: the output is in the input's unit (deg/s for gyro rates); time in seconds; --fs in Hz.
Defaults: scheme iemd, RTS smoother, the first column that is not the time column, fs from
the time column (1 / median step), else 100 Hz. The JSON schema is in the README.

Examples:
  iemd denoise walk.csv --columns 2,3,4 -o clean.csv --json report.json
  iemd denoise log.csv --columns gyro_x,gyro_y,gyro_z --scheme paper -o paper.csv
  iemd denoise walk.csv --columns 2 -o clean.csv --plot denoise.svg
  iemd allan static.csv --columns 2,3,4 --json static_allan.json
  iemd denoise drive.csv --columns 2,3,4 --noise static_allan.json -o clean.csv
  zcat log.csv.gz | iemd denoise - --columns gyro_z -o - > clean.csv")]
pub struct Args {
    #[command(flatten)]
    src: super::InputColumns,
    /// Output CSV (`-` for standard output).
    #[arg(short, long, value_name = "OUT.csv")]
    output: String,
    /// Denoising scheme: iemd, paper, emd or ar. Default: the configuration's (iemd).
    #[arg(long, value_name = "SCHEME")]
    scheme: Option<String>,
    /// Causal Kalman filter instead of the RTS smoother (real-time use).
    #[arg(long)]
    causal: bool,
    /// Write the JSON report; `-`: standard output.
    #[arg(long, value_name = "REPORT.json")]
    json: Option<String>,
    /// Configuration file, JSON or TOML (see `iemd config --print-default`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Plot per axis the input and the denoised series, and the IMFs coloured by
    /// class (noise red, mixed orange, signal blue); SVG or PNG by the extension.
    #[arg(long, value_name = "FILE.svg|FILE.png")]
    plot: Option<PathBuf>,
    /// Fill runs of up to N missing samples (empty fields, nan, inf) by linear
    /// interpolation; longer runs are an error. Default: the configuration's
    /// `denoise.fill_gaps` (none: any missing sample is an error).
    #[arg(long, value_name = "N")]
    fill_gaps: Option<usize>,
    /// The sensor's noise model: the JSON report of `iemd allan --json` on a
    /// static recording of the same sensor (one axis for all, or one per
    /// denoised column), or a JSON object with n_deg_per_sqrt_h, b_deg_per_h,
    /// k_deg_per_h_1p5. With it the white level and the bias drift come from
    /// the model; a malformed file, or one the record contradicts, is an error.
    #[arg(long, value_name = "FILE")]
    noise: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    let input = args.src.place();
    let output = Place::parse(&args.output);
    let report = args.json.as_deref().map(Place::parse);
    io::check_outputs(&input, &output, report.as_ref())?;
    if let Some(p) = &args.plot {
        plot::check(p, &input, &[Some(&output), report.as_ref()])?;
    }
    // The outputs' temporary files are made now: an unwritable place fails before the work.
    let out_file = io::Pending::reserve(&output)?;
    let report_file = report.as_ref().map(io::Pending::reserve).transpose()?;
    let mut cfg = super::load_config(args.config.as_deref())?;
    if let Some(s) = &args.scheme {
        cfg.denoise.scheme = s
            .parse::<Scheme>()
            .map_err(|e| CliError::input(format!("--scheme: {e}")))?;
    }
    if args.causal {
        cfg.denoise.smoother = false;
    }
    if let Some(n) = args.fill_gaps {
        cfg.denoise.fill_gaps = Some(n);
    }
    let mut req = args.src.request();
    req.allow_missing = cfg.denoise.fill_gaps.is_some();
    let progress = Progress::new(req.columns.len().max(1), "axes", "reading");
    let table = io::read_table(&input, &req)?;
    io::warn_about_time(&table);
    let axes: Vec<&[f64]> = table.columns.iter().map(|c| c.values.as_slice()).collect();
    let configs = per_axis_configs(&cfg, args.noise.as_deref(), axes.len())?;
    progress.stage("denoising");
    let t0 = Instant::now();
    // `denoise` per axis through `parallel::map_with_progress` is what
    // `denoise_axes` does (the axes of a long record one at a time), with each
    // axis counted on the bar as it finishes. Unless they are plotted, the
    // IMFs (n_imfs x N samples, 1.8 GB for 1e7 samples) are not returned: only
    // the series and the report are written.
    let keep_imfs = args.plot.is_some();
    let indexed: Vec<(usize, &[f64])> = axes.iter().copied().enumerate().collect();
    let n = axes.first().map_or(0, |x| x.len());
    let results = iemd_core::parallel::map_with_progress(
        !low_memory(n, &cfg),
        &indexed,
        |&(a, x)| denoise_with(x, table.fs, &configs[a], keep_imfs).map_err(|e| on_axis(e, a)),
        &progress.callback(),
    )
    .into_iter()
    .collect::<std::result::Result<Vec<Denoised>, _>>()
    .map_err(|e| {
        // Name the column of a gap, not only its axis number.
        let column = match &e {
            Error::Gap { axis: Some(a), .. } | Error::NonFinite { axis: Some(a), .. } => table
                .columns
                .get(*a)
                .map(|c| format!(" (column {:?})", c.name)),
            _ => None,
        };
        CliError::input(format!(
            "{}: {e}{}",
            table.source,
            column.unwrap_or_default()
        ))
    })?;
    let elapsed = t0.elapsed().as_secs_f64();
    progress.stage("writing");

    let mut header: Vec<&str> = Vec::new();
    let mut cols: Vec<&[f64]> = Vec::new();
    if let Some(t) = &table.time {
        header.push(&t.name);
        cols.push(&t.values);
    }
    for (c, r) in table.columns.iter().zip(&results) {
        header.push(&c.name);
        cols.push(&r.denoised);
    }
    out_file.commit(|w| io::write_csv(w, &header, &cols))?;

    if let Some(r) = report_file {
        let axes: Vec<serde_json::Value> = table
            .columns
            .iter()
            .zip(&results)
            .map(|(c, d)| json!({"column": c.name, "report": d.report}))
            .collect();
        let value = json!({
            "schema": "iemd.denoise/1",
            "input": table.source,
            "time_column": table.time.as_ref().map(|t| &t.name),
            "samples": table.columns[0].values.len(),
            "fs_hz": table.fs,
            "fs_source": table.fs_source.as_str(),
            "scheme": cfg.denoise.scheme,
            "smoother": cfg.denoise.smoother,
            "elapsed_s": elapsed,
            "units": {
                "series": "input unit (deg/s for gyro rates)",
                "noise_sigma": "input unit",
                "cv_risk": "input unit^2",
                "sure_risk": "input unit^2",
                "sigma2": "input unit^2 (AR innovation variance)",
                "r": "input unit^2 (measurement noise variance)",
                "phi": "1 (x_t = sum phi_i x_(t-i) + a_t)",
            },
            "fill_gaps": cfg.denoise.fill_gaps,
            "noise_file": args.noise.as_ref().map(|p| p.display().to_string()),
            "low_memory": low_memory(n, &cfg),
            "axes": axes,
        });
        r.commit(|w| io::write_json(w, &value))?;
    }
    if let Some(p) = &args.plot {
        progress.stage("plotting");
        plot::write(p, &figure(&table, &results))?;
    }
    progress.finish();
    for (c, r) in table.columns.iter().zip(&results) {
        for w in &r.report.warnings {
            crate::progress::warn(&format!("{}: column {}: {w}", table.source, c.name));
        }
    }
    Ok(())
}

const RAW: RGBColor = RGBColor(160, 160, 160);
const DENOISED: RGBColor = RGBColor(0, 0, 0);
const RESIDUE: RGBColor = RGBColor(90, 90, 90);

/// The colour of an IMF of each class.
fn class_colour(c: Class) -> RGBColor {
    match c {
        Class::Noise => RGBColor(214, 39, 40),
        Class::Mixed => RGBColor(255, 127, 14),
        Class::Signal => RGBColor(31, 119, 180),
    }
}

/// Per axis: the input and the denoised series, then each IMF in the colour of
/// its class, then the residue.
fn figure(table: &Table, results: &[Denoised]) -> Stack {
    let n = table.columns[0].values.len();
    let t = plot::times(
        table.time.as_ref().map(|c| c.values.as_slice()),
        n,
        table.fs,
    );
    let reduce = |x: &[f64]| plot::reduce(&t, x, plot::BUCKETS);
    let columns = table
        .columns
        .iter()
        .zip(results)
        .map(|(c, d)| {
            let mut panels = vec![Panel {
                label: "input, denoised".to_string(),
                series: vec![(reduce(&c.values), RAW), (reduce(&d.denoised), DENOISED)],
                tall: true,
            }];
            for (i, imf) in d.imfs.iter().enumerate() {
                let class = d.report.classes.get(i).copied().unwrap_or(Class::Signal);
                panels.push(Panel {
                    label: format!("IMF {}", i + 1),
                    series: vec![(reduce(imf), class_colour(class))],
                    tall: false,
                });
            }
            panels.push(Panel {
                label: "residue".to_string(),
                series: vec![(reduce(&d.residue), RESIDUE)],
                tall: false,
            });
            (c.name.clone(), panels)
        })
        .collect();
    Stack {
        title: format!(
            "iemd denoise ({}): {}",
            results
                .first()
                .map_or("-".to_string(), |d| format!("{:?}", d.report.scheme)
                    .to_lowercase()),
            table.source
        ),
        legend: "top: input (grey) and denoised (black); IMFs by class: noise red, mixed orange, \
                 signal blue; residue dark grey"
            .to_string(),
        columns,
        t_range: (
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(1.0),
        ),
    }
}

/// The error of one axis's `denoise`, naming the axis as `denoise_axes` does.
/// One configuration per axis: the noise model of `--noise FILE` (one for
/// every axis, or one per axis) in each, or `cfg` itself.
fn per_axis_configs(
    cfg: &iemd_core::Config,
    noise: Option<&std::path::Path>,
    n_axes: usize,
) -> Result<Vec<iemd_core::Config>> {
    let Some(path) = noise else {
        return Ok(vec![cfg.clone(); n_axes]);
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("--noise {}: {e}", path.display())))?;
    let models = iemd_core::noise_model::parse(&text)
        .and_then(|m| iemd_core::noise_model::per_axis(&m, n_axes))
        .map_err(|e| CliError::input(format!("--noise {}: {e}", path.display())))?;
    Ok(models
        .into_iter()
        .map(|m| {
            let mut c = cfg.clone();
            c.denoise.noise = Some(vec![m]);
            c
        })
        .collect())
}

fn on_axis(e: Error, a: usize) -> Error {
    match e {
        Error::NoiseMismatch {
            model,
            record,
            relation,
            reason,
            ..
        } => Error::NoiseMismatch {
            axis: Some(a),
            model,
            record,
            relation,
            reason,
        },
        Error::Gap {
            start, len, max, ..
        } => Error::Gap {
            start,
            len,
            axis: Some(a),
            max,
        },
        Error::NonFinite { index, value, .. } => Error::NonFinite {
            index,
            axis: Some(a),
            value,
        },
        e => e,
    }
}
