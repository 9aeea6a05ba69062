//! `iemd demo`: the main job on a built-in simulated recording; needs no file.
//!
//! A seeded 3-axis swinging-table recording with the `3dm-10a` gyro error model
//! (the paper's Table 2 sensor) is simulated, denoised by every scheme, and the
//! RMSE and SNR of each against the known truth are printed. Same seed, same
//! numbers, on every machine.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args as ClapArgs;
use iemd_core::{Profile, Scheme, Simulation, denoise_axes, simulate};
use serde_json::json;

use crate::error::{CliError, Result};
use crate::io::{self, Place};
use crate::progress::Progress;

/// Simulate a gyro recording with known truth, denoise it by each scheme and print the accuracy.
#[derive(Debug, ClapArgs)]
#[command(after_help = "\
Prints per scheme the RMSE (deg/s) and SNR (dB) against the simulated truth on the x axis
(y and z beside), and the time taken (s). Defaults: 300 s at 100 Hz, seed 1, the default
configuration. The JSON schema is in the README.

Examples:
  iemd demo
  cargo run --release -p iemd-cli -- demo --duration 600 --seed 1 --json demo.json")]
pub struct Args {
    /// Length of the recording in seconds (at 100 Hz).
    #[arg(long, default_value_t = 300.0, value_name = "SECONDS")]
    duration: f64,
    /// Seed of the simulation; the same seed gives the same recording.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Configuration file, JSON or TOML (see `iemd config --print-default`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Write the results as JSON to FILE (`-`: standard output, replacing the table).
    #[arg(long, value_name = "REPORT.json")]
    json: Option<String>,
}

const FS: f64 = 100.0;

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt()
}

fn snr_db(truth: &[f64], est: &[f64]) -> f64 {
    let s: f64 = truth.iter().map(|v| v * v).sum();
    let e: f64 = truth.iter().zip(est).map(|(a, b)| (a - b) * (a - b)).sum();
    10.0 * (s / e).log10()
}

pub fn run(args: Args) -> Result<()> {
    if !(args.duration.is_finite() && args.duration >= 10.0 && args.duration <= 86_400.0) {
        return Err(CliError::input(format!(
            "--duration {}: must be between 10 and 86400 seconds",
            args.duration
        )));
    }
    if let Some(r) = &args.json {
        io::check_dir(&Place::parse(r), "--json")?;
    }
    let base = super::load_config(args.config.as_deref())?;
    let profile = Profile::named("swing").map_err(|e| CliError::internal(e.to_string()))?;
    let sim = Simulation::from_preset(profile, "3dm-10a", FS, args.duration, 3, args.seed)
        .map_err(|e| CliError::input(e.to_string()))?;
    let out = simulate(&sim).map_err(|e| CliError::internal(e.to_string()))?;
    let n = out.time.len();
    let report = args.json.as_deref().map(Place::parse);
    let table = report != Some(Place::Std);
    let say = |line: String| {
        if table {
            println!("{line}");
        }
    };
    say(format!(
        "iemd demo: {n} samples ({:.0} s at {FS} Hz) x 3 axes, swinging table (10 deg/s, 0.4 Hz), \
         3dm-10a gyro noise, seed {}",
        args.duration, args.seed
    ));
    let axes: Vec<&[f64]> = out.gyro.iter().map(|v| v.as_slice()).collect();
    say(format!(
        "{:<8} {:>10} {:>10} {:>9}  notes",
        "scheme", "RMSE deg/s", "SNR dB", "time s"
    ));
    let raw: Vec<f64> = (0..3)
        .map(|a| rmse(&out.gyro[a], &out.truth_gyro[a]))
        .collect();
    let raw_snr: Vec<f64> = (0..3)
        .map(|a| snr_db(&out.truth_gyro[a], &out.gyro[a]))
        .collect();
    say(format!(
        "{:<8} {:>10.4} {:>10.2} {:>9}  (x axis; y, z: {:.4}, {:.4})",
        "raw", raw[0], raw_snr[0], "-", raw[1], raw[2]
    ));
    let schemes = [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar];
    let progress = Progress::new(schemes.len(), "schemes", "denoising");
    let mut rows = Vec::new();
    for (done, scheme) in schemes.into_iter().enumerate() {
        let mut cfg = base.clone();
        cfg.denoise.scheme = scheme;
        let t0 = Instant::now();
        let res = denoise_axes(&axes, FS, &cfg).map_err(|e| CliError::internal(e.to_string()))?;
        let dt = t0.elapsed().as_secs_f64();
        let e: Vec<f64> = (0..3)
            .map(|a| rmse(&res[a].denoised, &out.truth_gyro[a]))
            .collect();
        let snr: Vec<f64> = (0..3)
            .map(|a| snr_db(&out.truth_gyro[a], &res[a].denoised))
            .collect();
        let r = &res[0].report;
        rows.push(json!({
            "scheme": scheme,
            "rmse_deg_per_s": e,
            "snr_db": snr,
            "elapsed_s": dt,
            "chosen": res.iter().map(|d| d.report.chosen.clone()).collect::<Vec<_>>(),
            "j": res.iter().map(|d| d.report.j).collect::<Vec<_>>(),
            "k": res.iter().map(|d| d.report.k).collect::<Vec<_>>(),
            "n_imfs": res.iter().map(|d| d.report.n_imfs).collect::<Vec<_>>(),
        }));
        progress.set(done + 1);
        let note = match scheme {
            Scheme::Iemd => format!("chose {}", r.chosen.as_deref().unwrap_or("-")),
            _ => format!("j {} k {} of {} IMFs", r.j, r.k, r.n_imfs),
        };
        say(format!(
            "{:<8} {:>10.4} {:>10.2} {:>9.2}  {note}; y, z: {:.4}, {:.4}",
            format!("{scheme:?}").to_lowercase(),
            e[0],
            snr[0],
            dt,
            e[1],
            e[2]
        ));
    }
    progress.finish();
    if let Some(r) = &report {
        let value = json!({
            "schema": "iemd.demo/1",
            "samples": n,
            "fs_hz": FS,
            "duration_s": args.duration,
            "seed": args.seed,
            "profile": "swing",
            "preset": "3dm-10a",
            "axes": ["x", "y", "z"],
            "raw": { "rmse_deg_per_s": raw, "snr_db": raw_snr },
            "schemes": rows,
        });
        io::write_atomic(r, |w| io::write_json(w, &value))?;
    }
    Ok(())
}
