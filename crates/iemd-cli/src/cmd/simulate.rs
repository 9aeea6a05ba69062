//! `iemd simulate`: a seeded gyro (and, for the vehicle, accelerometer) recording
//! with its truth, written as CSV.

use clap::{Args as ClapArgs, ValueEnum};
use iemd_core::simulate::{self, Profile, SimOutput, Simulation};
use serde_json::json;

use crate::error::{CliError, Result};
use crate::io::{self, Place};

#[derive(Debug, Clone, Copy, PartialEq, ValueEnum)]
enum ProfileName {
    Static,
    Rotation,
    Swing,
    Sweep,
    Vehicle,
}

/// Simulate a gyro recording with known truth (error model and presets: see the docs of iemd_core::simulate).
#[derive(Debug, ClapArgs)]
#[command(after_help = "\
Columns: time (s), truth_x.. and gyro_x.. (deg/s); for the vehicle also truth_accel_x..z and
accel_x..z (specific force, m/s^2, body frame forward-right-down), and the truth trajectory
pos_n, pos_e, pos_d (m), vel_n, vel_e, vel_d (m/s), roll, pitch, yaw (deg) in a flat-earth
north-east-down frame. Presets: 3dm-10a (paper Table 2, 100 Hz), imu-200a (300 Hz, assumed
values), tactical (200 Hz), consumer (100 Hz, a noisy phone-class gyro). Same seed, same
output, on every machine.

Examples:
  iemd simulate --profile static --preset 3dm-10a --duration 3600 -o static.csv
  iemd simulate --profile vehicle --preset imu-200a --duration 600 --seed 7 -o drive.csv")]
pub struct Args {
    /// Motion: static, rotation (10 deg/s), swing (10 deg/s, --swing-hz), sweep (0.01-5 Hz chirp), vehicle (3-axis drive).
    #[arg(long, value_enum, default_value = "static")]
    profile: ProfileName,
    /// Sensor error model: 3dm-10a, imu-200a, tactical or consumer.
    #[arg(long, default_value = "3dm-10a", value_name = "NAME")]
    preset: String,
    /// Length in seconds.
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS")]
    duration: f64,
    /// Sampling rate in Hz. Default: the preset's (100, 300 or 200 Hz).
    #[arg(long, value_name = "HZ")]
    fs: Option<f64>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Number of gyro axes, 1-3. Default: 1, and 3 for the vehicle (which needs 3).
    #[arg(long, value_name = "1..3")]
    axes: Option<usize>,
    /// Swing frequency in Hz.
    #[arg(long, default_value_t = 0.4, value_name = "HZ")]
    swing_hz: f64,
    /// Rate of the rotation profile and amplitude of swing and sweep, deg/s.
    #[arg(long, default_value_t = 10.0, value_name = "DEG_S")]
    amplitude: f64,
    /// Output CSV (`-` for standard output).
    #[arg(short, long, value_name = "OUT.csv")]
    output: String,
    /// Write the simulation settings (profile, error models, fs, seed) as JSON to FILE (`-`: standard output).
    #[arg(long, value_name = "SETTINGS.json")]
    json: Option<String>,
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn profile(args: &Args) -> Profile {
    match args.profile {
        ProfileName::Static => Profile::Static,
        ProfileName::Rotation => Profile::Rotation {
            rate_deg_per_s: args.amplitude,
        },
        ProfileName::Swing => Profile::Swing {
            amplitude_deg_per_s: args.amplitude,
            frequency_hz: args.swing_hz,
        },
        ProfileName::Sweep => Profile::Sweep {
            amplitude_deg_per_s: args.amplitude,
            f0_hz: 0.01,
            f1_hz: 5.0,
        },
        ProfileName::Vehicle => Profile::Vehicle,
    }
}

pub fn run(args: Args) -> Result<()> {
    let output = Place::parse(&args.output);
    let report = args.json.as_deref().map(Place::parse);
    if report.as_ref() == Some(&output) {
        return Err(CliError::input(
            "-o and --json name the same place; give them different files",
        ));
    }
    io::check_dir(&output, "-o")?;
    if let Some(r) = &report {
        io::check_dir(r, "--json")?;
    }
    let preset = simulate::preset(&args.preset)?;
    let is_vehicle = args.profile == ProfileName::Vehicle;
    let sim = Simulation {
        profile: profile(&args),
        gyro: preset.gyro.clone(),
        accel: preset.accel.clone(),
        fs: args.fs.unwrap_or(preset.fs_hz),
        duration_s: args.duration,
        axes: args.axes.unwrap_or(if is_vehicle { 3 } else { 1 }),
        seed: args.seed,
    };
    let out = simulate::simulate(&sim)?;
    let (header, cols) = columns(&out);
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    io::write_atomic(&output, |w| io::write_csv(w, &header, &cols))?;
    if let Some(r) = &report {
        let value = json!({
            "schema": "iemd.simulate/1",
            "preset": preset.name,
            "preset_description": preset.description,
            "samples": out.time.len(),
            "columns": header,
            "simulation": sim,
        });
        io::write_atomic(r, |w| io::write_json(w, &value))?;
    }
    Ok(())
}

/// Header names and columns in output order.
fn columns(out: &SimOutput) -> (Vec<String>, Vec<&[f64]>) {
    let mut names = vec!["time".to_string()];
    let mut cols: Vec<&[f64]> = vec![&out.time];
    let axes = out.gyro.len();
    for (a, c) in out.truth_gyro.iter().enumerate().take(axes) {
        names.push(format!("truth_{}", AXES[a]));
        cols.push(c);
    }
    for (a, c) in out.gyro.iter().enumerate() {
        names.push(format!("gyro_{}", AXES[a]));
        cols.push(c);
    }
    if let (Some(ta), Some(acc)) = (&out.truth_accel, &out.accel) {
        for (a, c) in ta.iter().enumerate() {
            names.push(format!("truth_accel_{}", AXES[a]));
            cols.push(c);
        }
        for (a, c) in acc.iter().enumerate() {
            names.push(format!("accel_{}", AXES[a]));
            cols.push(c);
        }
    }
    if let Some(nav) = &out.nav {
        let groups = [
            (&nav.position_m, ["pos_n", "pos_e", "pos_d"]),
            (&nav.velocity_m_per_s, ["vel_n", "vel_e", "vel_d"]),
            (&nav.attitude_deg, ["roll", "pitch", "yaw"]),
        ];
        for (vals, labels) in groups {
            for (c, l) in vals.iter().zip(labels) {
                names.push(l.to_string());
                cols.push(c);
            }
        }
    }
    (names, cols)
}
