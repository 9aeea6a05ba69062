//! `iemd demo`: the EMD of a built-in, seeded gyro-like recording; needs no file.
//!
//! The signal is white noise plus tones and a bias, a stand-in until the gyro
//! simulator exists. Same seed, same signal, on every machine.

use std::f64::consts::TAU;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args as ClapArgs;
use iemd_core::decompose;

use crate::error::{CliError, Result};

/// Decompose a built-in simulated gyro recording and print a summary.
#[derive(Debug, ClapArgs)]
#[command(after_help = "Example:\n  cargo run --release -p iemd-cli -- demo --duration 3600")]
pub struct Args {
    /// Length of the recording in seconds (at 100 Hz).
    #[arg(long, default_value_t = 600.0, value_name = "SECONDS")]
    duration: f64,
    /// Seed of the noise; the same seed gives the same recording.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Configuration file, JSON or TOML (see `iemd config --print-default`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

const FS: f64 = 100.0;
const NOISE: f64 = 0.5; // deg/s, white
const SWING: (f64, f64) = (8.0, 0.4); // deg/s amplitude, Hz
const TONE: (f64, f64) = (1.0, 5.0); // deg/s amplitude, Hz
const BIAS: f64 = 0.2; // deg/s

/// White Gaussian noise from a 64-bit LCG and Box-Muller: no dependency, and
/// the same numbers everywhere.
fn gyro_like(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(1);
    let mut uniform = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|i| {
            let t = i as f64 / FS;
            let g = (-2.0 * uniform().ln()).sqrt() * (TAU * uniform()).cos();
            BIAS + NOISE * g
                + SWING.0 * (TAU * SWING.1 * t).sin()
                + TONE.0 * (TAU * TONE.1 * t).sin()
        })
        .collect()
}

pub fn run(args: Args) -> Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0 && args.duration <= 86_400.0) {
        return Err(CliError::input(format!(
            "--duration {}: must be between 0 and 86400 seconds",
            args.duration
        )));
    }
    let cfg = super::load_config(args.config.as_deref())?;
    let n = (args.duration * FS).round().max(1.0) as usize;
    let x = gyro_like(n, args.seed);
    let t0 = Instant::now();
    let d = decompose(&x, &cfg.emd)?;
    let elapsed = t0.elapsed().as_secs_f64();

    let y = d.reconstruct();
    let err = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let scale = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
    println!(
        "iemd demo: simulated gyro, {n} samples ({} s at {FS} Hz, seed {}): white noise {NOISE} deg/s,",
        args.duration, args.seed
    );
    println!(
        "  {} deg/s swing at {} Hz, {} deg/s tone at {} Hz, bias {BIAS} deg/s",
        SWING.0, SWING.1, TONE.0, TONE.1
    );
    println!(
        "EMD: {} IMFs in {:.3} s, decomposition stopped: {}",
        d.n_imfs(),
        elapsed,
        serde_json::to_value(d.stop).map_or_else(
            |_| format!("{:?}", d.stop),
            |v| v.as_str().unwrap_or("").to_string()
        )
    );
    println!(" IMF  siftings  stop         extrema  zero-crossings  mean freq (Hz)  rms (deg/s)");
    for (i, (imf, g)) in d.imfs.iter().zip(&d.diagnostics).enumerate() {
        let stop = serde_json::to_value(g.stop)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        let rms = (imf.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        println!(
            "{:4}  {:8}  {:<11}  {:7}  {:14}  {:14.4}  {:11.4}",
            i + 1,
            g.siftings,
            stop,
            g.extrema,
            g.zero_crossings,
            g.zero_crossings as f64 / (2.0 * args.duration),
            rms
        );
    }
    println!(
        "reconstruction: max |x - (sum IMFs + residue)| = {err:.2e} ({:.1e} relative)",
        err / scale
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn signal_is_deterministic_and_seed_dependent() {
        let a = super::gyro_like(1000, 1);
        assert_eq!(a, super::gyro_like(1000, 1));
        assert_ne!(a, super::gyro_like(1000, 2));
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        assert!((mean - super::BIAS).abs() < 0.2, "mean {mean}");
    }
}
