//! `iemd evaluate`: the paper's experiments on simulated data with a fixed seed,
//! every scheme (raw, ar, emd, paper, iemd), printed as the paper's tables with its
//! own figures beside ours where they are known, optionally as JSON and SVG plots.
//!
//! Experiments (full length; `--quick` in brackets):
//! - static (Tables 4 and 5): `3dm-10a`, 100 Hz, 1 axis, 3600 s [600 s]: RMSE and
//!   SNR against the truth (zero rate: SNR undefined), the paper's eqs. (20)-(21)
//!   (denoised against the original, not accuracy), the IEEE 952 coefficients of
//!   the least-squares Allan fit ([`iemd_core::allan::fit_coefficients`]).
//! - rotation (Table 6): 10 deg/s, `3dm-10a`, 100 Hz, 600 s [120 s].
//! - swing (Table 7): 10 deg/s amplitude at 0.4 Hz, `3dm-10a`, 100 Hz, 600 s [120 s].
//! - vehicle (Table 9): the simulator's drive, `imu-200a` gyros and accelerometers
//!   at 300 Hz, 660 s [220 s = one lap]. Each gyro axis is denoised over the whole
//!   record by [`iemd_core::denoise()`]. Every straight stretch of the drive at speed
//!   (truth yaw, pitch and roll rates zero, speed > 1 m/s) gives non-overlapping
//!   20 s outages of position aiding: free inertial navigation ([`iemd_core::ins`],
//!   flat-earth model of the simulator) starts from the true state at the start of
//!   the stretch and runs 20 s on the gyro record of the scheme and the simulated
//!   (noisy) accelerometers; the north and east errors against the truth, over
//!   every sample of every outage, give mean |e|, standard deviation of e and
//!   max |e|. The table is given twice: gyros as they are, and with the gyro bias
//!   of the standstill at the start of the drive (0.5-9.5 s) removed, as an
//!   alignment would.
//!
//! JSON schema (`--json`): `{ "seed", "quick", "schemes": [..], "static": Exp,
//! "rotation": Exp, "swing": Exp, "vehicle": Vehicle }`, with Exp = `{ "preset",
//! "profile", "fs_hz", "duration_s", "samples", "rows": [ { "scheme",
//! "rmse_deg_per_s", "snr_db" (null when the truth is zero), "paper_rmse_deg_per_s",
//! "paper_snr_db" (eqs. 20-21, null for raw), "seconds", "chosen" (iemd's candidate
//! or null), "allan" (static only: "q_deg", "n_deg_per_sqrt_h", "b_deg_per_h",
//! "k_deg_per_h_1p5", "r_deg_per_h2", each null when not identified, and the slope
//! readings "n_reading_deg_per_sqrt_h", "b_reading_deg_per_h",
//! "k_reading_deg_per_h_1p5", null where the curve has no such part) } ],
//! "paper_figures": {..} }` and Vehicle = `{ "preset", "fs_hz", "duration_s",
//! "outage_s", "outages": [ { "start_s" } ], "rows": [ { "scheme", "seconds",
//! "as_simulated": Err, "bias_aligned": Err } ], "paper_figures" }`, Err =
//! `{ "north_abs_mean_m", "north_std_m", "north_abs_max_m", "east_abs_mean_m",
//! "east_std_m", "east_abs_max_m" }`. Paper figures are the ones in the paper's
//! text as the design records them; anything else is null (printed `-`).

mod plot;

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args as ClapArgs;
use iemd_core::allan::{TauSet, noise_coefficients};
use iemd_core::ins::{Ins, InsConfig, RateUnit, State, UnitQuaternion};
use iemd_core::simulate::GRAVITY;
use iemd_core::{Config, Denoised, Profile, Scheme, SimOutput, Simulation, denoise_axes, simulate};
use serde::Serialize;

use crate::error::{CliError, Result};
use crate::io::{self, Place};

/// Run the paper's experiments on simulated data (fixed seed) for every scheme and print its tables.
#[derive(Debug, ClapArgs)]
#[command(after_help = "\
Experiments: static 1 h (paper Tables 4 and 5), rotation (Table 6), swing (Table 7) with
the 3dm-10a gyro at 100 Hz, and a simulated drive with imu-200a gyros and accelerometers
at 300 Hz with 20 s outages of position aiding in straight motion (Table 9). The paper's own
figures are printed beside ours where its text gives them, '-' elsewhere.

Examples:
  iemd evaluate --quick
  iemd evaluate --json report.json --plots plots/")]
pub struct Args {
    /// Write every figure as JSON to FILE (`-`: standard output, replacing the tables).
    #[arg(long, value_name = "OUT.json")]
    json: Option<String>,
    /// Write SVG plots into DIR (created if missing).
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Shorter records (static 10 min, rotation and swing 2 min, a 140 s drive).
    #[arg(long)]
    quick: bool,
    /// Still shorter records, for the end-to-end tests in unoptimised builds.
    #[arg(long, hide = true)]
    tiny: bool,
    /// Seed of the simulations.
    #[arg(long, default_value_t = 2020)]
    seed: u64,
    /// Configuration file, JSON or TOML (see `iemd config --print-default`).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

/// The schemes in table order; `None` = the raw record.
const SCHEMES: [(&str, Option<Scheme>); 5] = [
    ("raw", None),
    ("ar", Some(Scheme::Ar)),
    ("emd", Some(Scheme::Emd)),
    ("paper", Some(Scheme::Paper)),
    ("iemd", Some(Scheme::Iemd)),
];

const OUTAGE_S: f64 = 20.0;

struct Lengths {
    static_s: f64,
    table_s: f64,
    vehicle_s: f64,
}

fn lengths(a: &Args) -> Lengths {
    if a.tiny {
        Lengths {
            static_s: 120.0,
            table_s: 40.0,
            vehicle_s: 60.0,
        }
    } else if a.quick {
        Lengths {
            static_s: 600.0,
            table_s: 120.0,
            vehicle_s: 140.0,
        }
    } else {
        Lengths {
            static_s: 3600.0,
            table_s: 600.0,
            vehicle_s: 660.0,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Allan {
    pub q_deg: Option<f64>,
    pub n_deg_per_sqrt_h: Option<f64>,
    pub b_deg_per_h: Option<f64>,
    pub k_deg_per_h_1p5: Option<f64>,
    pub r_deg_per_h2: Option<f64>,
    /// Slope readings off the curve: N at tau = 1 s, B = minimum / 0.6643, K at tau = 3 s.
    pub n_reading_deg_per_sqrt_h: Option<f64>,
    pub b_reading_deg_per_h: Option<f64>,
    pub k_reading_deg_per_h_1p5: Option<f64>,
}

impl Allan {
    fn readings(&self) -> [Option<f64>; 3] {
        [
            self.n_reading_deg_per_sqrt_h,
            self.b_reading_deg_per_h,
            self.k_reading_deg_per_h_1p5,
        ]
    }

    fn values(&self) -> [Option<f64>; 5] {
        [
            self.q_deg,
            self.n_deg_per_sqrt_h,
            self.b_deg_per_h,
            self.k_deg_per_h_1p5,
            self.r_deg_per_h2,
        ]
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub scheme: &'static str,
    pub rmse_deg_per_s: f64,
    pub snr_db: Option<f64>,
    pub paper_rmse_deg_per_s: Option<f64>,
    pub paper_snr_db: Option<f64>,
    pub seconds: f64,
    pub chosen: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub allan: Option<Allan>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Experiment {
    pub preset: &'static str,
    pub profile: &'static str,
    pub fs_hz: f64,
    pub duration_s: f64,
    pub samples: usize,
    pub rows: Vec<Row>,
    pub paper_figures: serde_json::Value,
}

#[derive(Debug, Clone, Serialize)]
pub struct PosErr {
    pub north_abs_mean_m: f64,
    pub north_std_m: f64,
    pub north_abs_max_m: f64,
    pub east_abs_mean_m: f64,
    pub east_std_m: f64,
    pub east_abs_max_m: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct VehicleRow {
    pub scheme: &'static str,
    pub seconds: f64,
    pub as_simulated: PosErr,
    pub bias_aligned: PosErr,
}

#[derive(Debug, Clone, Serialize)]
pub struct Outage {
    pub start_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Vehicle {
    pub preset: &'static str,
    pub fs_hz: f64,
    pub duration_s: f64,
    pub outage_s: f64,
    pub outages: Vec<Outage>,
    pub rows: Vec<VehicleRow>,
    pub paper_figures: serde_json::Value,
}

#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    pub seed: u64,
    pub quick: bool,
    pub schemes: Vec<&'static str>,
    #[serde(rename = "static")]
    pub still: Experiment,
    pub rotation: Experiment,
    pub swing: Experiment,
    pub vehicle: Vehicle,
}

/// North and east position errors of one outage, per sample, m.
pub type NeErrors = (Vec<f64>, Vec<f64>);

/// One rate-table record for the before/after plot.
pub struct SignalPlot {
    pub name: &'static str,
    pub fs: f64,
    pub truth: Vec<f64>,
    pub raw: Vec<f64>,
    pub denoised: Vec<(&'static str, Vec<f64>)>,
}

/// What the plots need besides the tables.
pub struct PlotData {
    pub signals: Vec<SignalPlot>,
    /// (experiment, the `paper` scheme's result) for IMFs, distances, ACF variances.
    pub screening: Vec<(&'static str, Denoised)>,
    /// Static Allan deviations: (scheme, tau, adev).
    pub allan: Vec<(&'static str, Vec<f64>, Vec<f64>)>,
    /// First outage: time from its start, s, and per scheme the errors.
    pub outage_t: Vec<f64>,
    pub outage: Vec<(&'static str, NeErrors)>,
}

fn internal(e: impl std::fmt::Display) -> CliError {
    CliError::internal(e.to_string())
}

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt()
}

/// 10 log10(sum s^2 / sum (s - e)^2); `None` when s has no energy or e == s.
fn snr_db(s: &[f64], e: &[f64]) -> Option<f64> {
    let p: f64 = s.iter().map(|v| v * v).sum();
    let n: f64 = s.iter().zip(e).map(|(a, b)| (a - b) * (a - b)).sum();
    (p > 0.0 && n > 0.0).then(|| 10.0 * (p / n).log10())
}

fn scheme_cfg(base: &Config, s: Scheme) -> Config {
    let mut c = base.clone();
    c.denoise.scheme = s;
    c
}

/// Simulates and denoises one rate-table experiment by every scheme.
#[allow(clippy::too_many_arguments)]
fn table_experiment(
    name: &'static str,
    profile: Profile,
    duration: f64,
    seed: u64,
    base: &Config,
    with_allan: bool,
    plots: &mut PlotData,
    figures: serde_json::Value,
) -> Result<Experiment> {
    let fs = 100.0;
    let sim =
        Simulation::from_preset(profile, "3dm-10a", fs, duration, 1, seed).map_err(internal)?;
    let out = simulate(&sim).map_err(internal)?;
    let x = &out.gyro[0];
    let truth = &out.truth_gyro[0];
    let mut rows = Vec::new();
    let mut denoised_for_plot = Vec::new();
    for (label, scheme) in SCHEMES {
        let t0 = Instant::now();
        let (y, chosen, full) = match scheme {
            None => (x.clone(), None, None),
            Some(s) => {
                let mut r =
                    denoise_axes(&[x.as_slice()], fs, &scheme_cfg(base, s)).map_err(internal)?;
                let d = r.remove(0);
                (d.denoised.clone(), d.report.chosen.clone(), Some(d))
            }
        };
        let seconds = t0.elapsed().as_secs_f64();
        let allan = if with_allan {
            let coef = noise_coefficients(&y, fs, &TauSet::Octave).ok();
            if let Some(r) = &coef {
                let pts: (Vec<f64>, Vec<f64>) = r
                    .allan
                    .tau
                    .iter()
                    .zip(&r.allan.adev)
                    .filter(|(_, d)| **d > 0.0 && d.is_finite())
                    .map(|(t, d)| (*t, *d))
                    .unzip();
                plots.allan.push((label, pts.0, pts.1));
            }
            Some(match coef {
                Some(r) => Allan {
                    q_deg: r.coefficients.q_deg,
                    n_deg_per_sqrt_h: r.coefficients.n_deg_per_sqrt_h,
                    b_deg_per_h: r.coefficients.b_deg_per_h,
                    k_deg_per_h_1p5: r.coefficients.k_deg_per_h_1p5,
                    r_deg_per_h2: r.coefficients.r_deg_per_h2,
                    n_reading_deg_per_sqrt_h: r.readings.n_deg_per_sqrt_h,
                    b_reading_deg_per_h: r.readings.b_deg_per_h,
                    k_reading_deg_per_h_1p5: r.readings.k_deg_per_h_1p5,
                },
                None => Allan {
                    q_deg: None,
                    n_deg_per_sqrt_h: None,
                    b_deg_per_h: None,
                    k_deg_per_h_1p5: None,
                    r_deg_per_h2: None,
                    n_reading_deg_per_sqrt_h: None,
                    b_reading_deg_per_h: None,
                    k_reading_deg_per_h_1p5: None,
                },
            })
        } else {
            None
        };
        rows.push(Row {
            scheme: label,
            rmse_deg_per_s: rmse(&y, truth),
            snr_db: snr_db(truth, &y),
            paper_rmse_deg_per_s: scheme.map(|_| rmse(x, &y)),
            paper_snr_db: scheme.and_then(|_| snr_db(x, &y)),
            seconds,
            chosen,
            allan,
        });
        if scheme == Some(Scheme::Paper)
            && let Some(d) = full
        {
            plots.screening.push((name, d));
        }
        if scheme.is_some() {
            denoised_for_plot.push((label, y));
        }
    }
    plots.signals.push(SignalPlot {
        name,
        fs,
        truth: truth.clone(),
        raw: x.clone(),
        denoised: denoised_for_plot,
    });
    let profile_name = match sim.profile {
        Profile::Static => "static",
        Profile::Rotation { .. } => "rotation",
        Profile::Swing { .. } => "swing",
        Profile::Sweep { .. } => "sweep",
        Profile::Vehicle => "vehicle",
    };
    Ok(Experiment {
        preset: "3dm-10a",
        profile: profile_name,
        fs_hz: fs,
        duration_s: duration,
        samples: x.len(),
        rows,
        paper_figures: figures,
    })
}

/// Start indices of non-overlapping outages of `len` samples in straight motion
/// at speed, ending at least 2 s before the record's end.
fn straight_windows(out: &SimOutput, len: usize) -> Vec<usize> {
    let nav = out.nav.as_ref().expect("vehicle truth");
    let n = out.time.len();
    let bent: Vec<bool> = (0..n)
        .map(|k| {
            let w = (0..3)
                .map(|a| out.truth_gyro[a][k].abs())
                .fold(0.0, f64::max);
            let v = nav.velocity_m_per_s[0][k].hypot(nav.velocity_m_per_s[1][k]);
            w > 1e-9 || v < 1.0
        })
        .collect();
    let mut prefix = vec![0usize; n + 1];
    for k in 0..n {
        prefix[k + 1] = prefix[k] + bent[k] as usize;
    }
    let end = n.saturating_sub((2.0 * out.fs) as usize);
    let mut starts = Vec::new();
    let mut k = 0;
    // A window holds samples k..=k+len.
    while k + len < end {
        if prefix[k + len + 1] - prefix[k] == 0 {
            starts.push(k);
            k += len + 1;
        } else {
            k += 1;
        }
    }
    starts
}

/// North and east errors of free inertial navigation over each outage.
fn outage_errors(
    out: &SimOutput,
    gyro: &[Vec<f64>],
    starts: &[usize],
    len: usize,
) -> Result<Vec<NeErrors>> {
    let nav = out.nav.as_ref().expect("vehicle truth");
    let acc = out.accel.as_ref().expect("vehicle accelerometers");
    let ins = Ins::new(InsConfig {
        gyro_unit: RateUnit::DegPerS,
        ..InsConfig::flat(GRAVITY)
    })
    .map_err(internal)?;
    let dt = 1.0 / out.fs;
    let mut res = Vec::new();
    for &k0 in starts {
        let r = k0..k0 + len + 1;
        let att = [0, 1, 2].map(|i| nav.attitude_deg[i][k0].to_radians());
        let st = State::new(
            UnitQuaternion::from_euler_angles(att[0], att[1], att[2]),
            [0, 1, 2].map(|i| nav.velocity_m_per_s[i][k0]),
            [0, 1, 2].map(|i| nav.position_m[i][k0]),
        );
        let tr = ins
            .integrate(
                &st,
                [
                    &gyro[0][r.clone()],
                    &gyro[1][r.clone()],
                    &gyro[2][r.clone()],
                ],
                [&acc[0][r.clone()], &acc[1][r.clone()], &acc[2][r.clone()]],
                dt,
            )
            .map_err(internal)?;
        let e = |i: usize| -> Vec<f64> {
            tr.position[i]
                .iter()
                .zip(&nav.position_m[i][r.clone()])
                .map(|(a, b)| a - b)
                .collect()
        };
        res.push((e(0), e(1)));
    }
    Ok(res)
}

fn pos_err(errs: &[NeErrors]) -> PosErr {
    let stats = |north: bool| {
        let all: Vec<f64> = errs
            .iter()
            .flat_map(|e| if north { &e.0 } else { &e.1 }.iter().copied())
            .collect();
        let n = all.len().max(1) as f64;
        let mean_abs = all.iter().map(|v| v.abs()).sum::<f64>() / n;
        let mean = all.iter().sum::<f64>() / n;
        let std = (all.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
        let max = all.iter().map(|v| v.abs()).fold(0.0, f64::max);
        (mean_abs, std, max)
    };
    let (nm, ns, nx) = stats(true);
    let (em, es, ex) = stats(false);
    PosErr {
        north_abs_mean_m: nm,
        north_std_m: ns,
        north_abs_max_m: nx,
        east_abs_mean_m: em,
        east_std_m: es,
        east_abs_max_m: ex,
    }
}

fn vehicle_experiment(
    duration: f64,
    seed: u64,
    base: &Config,
    plots: &mut PlotData,
) -> Result<Vehicle> {
    let fs = 300.0;
    let sim = Simulation::from_preset(Profile::Vehicle, "imu-200a", fs, duration, 3, seed)
        .map_err(internal)?;
    let out = simulate(&sim).map_err(internal)?;
    let len = (OUTAGE_S * fs).round() as usize;
    let starts = straight_windows(&out, len);
    if starts.is_empty() {
        return Err(CliError::internal(format!(
            "no straight {OUTAGE_S} s stretch in a {duration} s drive"
        )));
    }
    // Standstill at the start of the route (0-10 s): the alignment's bias window.
    let still = (0.5 * fs) as usize..(9.5 * fs) as usize;
    let mut rows = Vec::new();
    let mut curves = Vec::new();
    for (label, scheme) in SCHEMES {
        let t0 = Instant::now();
        let gyro: Vec<Vec<f64>> = match scheme {
            None => out.gyro.clone(),
            Some(s) => {
                let axes: Vec<&[f64]> = out.gyro.iter().map(|v| v.as_slice()).collect();
                denoise_axes(&axes, fs, &scheme_cfg(base, s))
                    .map_err(internal)?
                    .into_iter()
                    .map(|d| d.denoised)
                    .collect()
            }
        };
        let seconds = t0.elapsed().as_secs_f64();
        let errs = outage_errors(&out, &gyro, &starts, len)?;
        let aligned: Vec<Vec<f64>> = gyro
            .iter()
            .map(|g| {
                let b = g[still.clone()].iter().sum::<f64>() / still.len() as f64;
                g.iter().map(|v| v - b).collect()
            })
            .collect();
        let errs_aligned = outage_errors(&out, &aligned, &starts, len)?;
        curves.push((label, errs[0].clone()));
        rows.push(VehicleRow {
            scheme: label,
            seconds,
            as_simulated: pos_err(&errs),
            bias_aligned: pos_err(&errs_aligned),
        });
    }
    let t: Vec<f64> = (0..=len).map(|k| k as f64 / fs).collect();
    plots.outage_t = t;
    plots.outage = curves;
    Ok(Vehicle {
        preset: "imu-200a",
        fs_hz: fs,
        duration_s: duration,
        outage_s: OUTAGE_S,
        outages: starts
            .iter()
            .map(|&k| Outage {
                start_s: out.time[k],
            })
            .collect(),
        rows,
        paper_figures: serde_json::json!({
            "raw": { "north_abs_mean_m": 5.36, "east_abs_mean_m": 9.25 },
            "paper": { "north_abs_mean_m": 2.07, "east_abs_mean_m": 1.38 },
            "note": "paper Table 9 mean errors as quoted in its text: latitude (north) and longitude (east); std and max not given here",
        }),
    })
}

pub fn run(args: Args) -> Result<()> {
    let report = args.json.as_deref().map(Place::parse);
    let base = super::load_config(args.config.as_deref())?;
    let len = lengths(&args);
    let mut plots = PlotData {
        signals: Vec::new(),
        screening: Vec::new(),
        allan: Vec::new(),
        outage_t: Vec::new(),
        outage: Vec::new(),
    };
    if let Some(dir) = &args.plots {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::input(format!("{}: cannot create: {e}", dir.display())))?;
    }
    let seed = args.seed;
    let t0 = Instant::now();
    let still = table_experiment(
        "static",
        Profile::Static,
        len.static_s,
        seed,
        &base,
        true,
        &mut plots,
        serde_json::json!({
            "raw": { "rmse_deg_per_s": 0.3497 },
            "paper": { "rmse_deg_per_s": 0.1001,
                       "allan_reduction_percent": { "q": 70, "n": 83, "b": 43, "k": 35, "r": 34 } },
            "note": "Table 5's values themselves are not given here, only the paper's reductions",
        }),
    )?;
    let rotation = table_experiment(
        "rotation",
        Profile::Rotation {
            rate_deg_per_s: 10.0,
        },
        len.table_s,
        seed + 1,
        &base,
        false,
        &mut plots,
        serde_json::json!({ "raw": { "snr_db": 10.94 }, "paper": { "snr_db": 32.46 } }),
    )?;
    let swing = table_experiment(
        "swing",
        Profile::Swing {
            amplitude_deg_per_s: 10.0,
            frequency_hz: 0.4,
        },
        len.table_s,
        seed + 2,
        &base,
        false,
        &mut plots,
        serde_json::json!({ "raw": { "snr_db": 13.27 }, "paper": { "snr_db": 25.49 } }),
    )?;
    let vehicle = vehicle_experiment(len.vehicle_s, seed + 3, &base, &mut plots)?;
    let eval = Evaluation {
        seed,
        quick: args.quick || args.tiny,
        schemes: SCHEMES.iter().map(|s| s.0).collect(),
        still,
        rotation,
        swing,
        vehicle,
    };
    if report != Some(Place::Std) {
        print!("{}", tables(&eval));
        println!("(all experiments in {:.1} s)", t0.elapsed().as_secs_f64());
    }
    if let Some(r) = &report {
        io::write_atomic(r, |w| io::write_json(w, &eval))?;
    }
    if let Some(dir) = &args.plots {
        write_plots(dir, &plots)?;
    }
    Ok(())
}

fn write_plots(dir: &Path, p: &PlotData) -> Result<()> {
    let files = plot::all(p).map_err(|e| CliError::internal(format!("plot: {e}")))?;
    for (name, svg) in files {
        io::write_atomic(&Place::File(dir.join(name)), |w| {
            w.write_all(svg.as_bytes())
        })?;
    }
    Ok(())
}

fn f(v: Option<f64>, prec: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.prec$}"),
        _ => "-".into(),
    }
}

fn pct(v: Option<f64>, base: Option<f64>) -> String {
    match (v, base) {
        (Some(a), Some(b)) if b > 0.0 => format!("{:+.0}%", 100.0 * (a - b) / b),
        _ => "-".into(),
    }
}

/// Table cells of one scheme's values: the value alone for `raw`, else the
/// value and its change against raw's (`base`).
fn change_cells(scheme: &str, v: &[Option<f64>], base: Option<&[Option<f64>]>) -> Vec<String> {
    v.iter()
        .enumerate()
        .map(|(i, &x)| {
            if scheme == "raw" {
                f(x, 4)
            } else {
                format!("{} ({})", f(x, 4), pct(x, base.and_then(|b| b[i])))
            }
        })
        .collect()
}

/// The printed tables, laid out like the paper's (one row per scheme).
fn tables(e: &Evaluation) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let paper_col = |scheme: &str, fig: &serde_json::Value, key: &str| -> Option<f64> {
        fig.get(scheme)
            .and_then(|v| v.get(key))
            .and_then(|v| v.as_f64())
    };
    let table = |s: &mut String, title: &str, x: &Experiment, key: &str| {
        let _ = writeln!(
            s,
            "\n{title}\n  {} gyro, {} Hz, {:.0} s ({} samples), seed as above",
            x.preset, x.fs_hz, x.duration_s, x.samples
        );
        let _ = writeln!(
            s,
            "  {:<6} {:>11} {:>9} {:>11} {:>9} {:>12} {:>7}  note",
            "scheme", "RMSE deg/s", "SNR dB", "eq20 RMSE", "eq21 SNR", "paper's fig.", "time s",
        );
        for r in &x.rows {
            let fig = paper_col(r.scheme, &x.paper_figures, key);
            let _ = writeln!(
                s,
                "  {:<6} {:>11.4} {:>9} {:>11} {:>9} {:>12} {:>7.2}  {}",
                r.scheme,
                r.rmse_deg_per_s,
                f(r.snr_db, 2),
                f(r.paper_rmse_deg_per_s, 4),
                f(r.paper_snr_db, 2),
                f(fig, if key == "snr_db" { 2 } else { 4 }),
                r.seconds,
                r.chosen
                    .as_deref()
                    .map(|c| format!("chose {c}"))
                    .unwrap_or_default()
            );
        }
    };
    let _ = writeln!(
        s,
        "iemd evaluate: seed {}{}; RMSE and SNR against the truth; eq20/eq21: the paper's \
         RMSE and SNR of the denoised against the original record (not accuracy); \
         paper's fig.: its own figure where its text gives it (its raw row beside ours, its \
         IEMD beside `paper`), '-' elsewhere",
        e.seed,
        if e.quick {
            ", quick (short records)"
        } else {
            ""
        }
    );
    table(
        &mut s,
        "Table 4. Static test: RMSE (truth: zero rate, so SNR is undefined)",
        &e.still,
        "rmse_deg_per_s",
    );
    let _ = writeln!(
        s,
        "\nTable 5. Static test: IEEE 952 coefficients of the least-squares Allan fit \
         (change against raw; '-' = not identified)"
    );
    let _ = writeln!(
        s,
        "  {:<6} {:>16} {:>16} {:>16} {:>16} {:>16}",
        "scheme", "Q deg", "N deg/h^0.5", "B deg/h", "K deg/h^1.5", "R deg/h^2"
    );
    let raw_allan = e.still.rows[0].allan.as_ref().map(|a| a.values());
    for r in &e.still.rows {
        let v = r.allan.as_ref().map(|a| a.values()).unwrap_or([None; 5]);
        let cells = change_cells(r.scheme, &v, raw_allan.as_ref().map(|b| &b[..]));
        let _ = writeln!(
            s,
            "  {:<6} {:>16} {:>16} {:>16} {:>16} {:>16}",
            r.scheme, cells[0], cells[1], cells[2], cells[3], cells[4]
        );
    }
    let _ = writeln!(
        s,
        "  {:<6} {:>16} {:>16} {:>16} {:>16} {:>16}",
        "paper's", "(-70%)", "(-83%)", "(-43%)", "(-35%)", "(-34%)"
    );
    let _ = writeln!(
        s,
        "  slope readings off the same curves: N at tau = 1 s, B = minimum / 0.6643, K at tau = 3 s"
    );
    let _ = writeln!(
        s,
        "  {:<6} {:>16} {:>16} {:>16}",
        "scheme", "N deg/h^0.5", "B deg/h", "K deg/h^1.5"
    );
    let raw_read = e.still.rows[0].allan.as_ref().map(|a| a.readings());
    for r in &e.still.rows {
        let v = r.allan.as_ref().map(|a| a.readings()).unwrap_or([None; 3]);
        let cells = change_cells(r.scheme, &v, raw_read.as_ref().map(|b| &b[..]));
        let _ = writeln!(
            s,
            "  {:<6} {:>16} {:>16} {:>16}",
            r.scheme, cells[0], cells[1], cells[2]
        );
    }
    table(
        &mut s,
        "Table 6. Rotation test (10 deg/s)",
        &e.rotation,
        "snr_db",
    );
    table(
        &mut s,
        "Table 7. Swinging test (10 deg/s amplitude, 0.4 Hz)",
        &e.swing,
        "snr_db",
    );
    let v = &e.vehicle;
    let starts: Vec<String> = v
        .outages
        .iter()
        .map(|o| format!("{:.0}", o.start_s))
        .collect();
    let _ = writeln!(
        s,
        "\nTable 9. Vehicle test: position error over {} outages of {:.0} s in straight motion \
         (start s: {}), {} gyros and accelerometers, {} Hz, {:.0} s drive; north = latitude, \
         east = longitude; mean |e|, std e, max |e| in m",
        v.outages.len(),
        v.outage_s,
        starts.join(", "),
        v.preset,
        v.fs_hz,
        v.duration_s
    );
    for (title, pick) in [
        (
            "gyros as simulated",
            (|r: &VehicleRow| &r.as_simulated) as fn(&VehicleRow) -> &PosErr,
        ),
        (
            "gyro bias of the standstill at the start removed (alignment)",
            |r: &VehicleRow| &r.bias_aligned,
        ),
    ] {
        let _ = writeln!(s, "  {title}");
        let _ = writeln!(
            s,
            "  {:<6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>15} {:>7}",
            "scheme",
            "N mean",
            "N std",
            "N max",
            "E mean",
            "E std",
            "E max",
            "paper N/E mean",
            "time s"
        );
        for r in &v.rows {
            let p = pick(r);
            let fig = match (
                paper_col(r.scheme, &v.paper_figures, "north_abs_mean_m"),
                paper_col(r.scheme, &v.paper_figures, "east_abs_mean_m"),
            ) {
                (Some(a), Some(b)) => format!("{a:.2}/{b:.2}"),
                _ => "-".into(),
            };
            let _ = writeln!(
                s,
                "  {:<6} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>15} {:>7.2}",
                r.scheme,
                p.north_abs_mean_m,
                p.north_std_m,
                p.north_abs_max_m,
                p.east_abs_mean_m,
                p.east_std_m,
                p.east_abs_max_m,
                fig,
                r.seconds
            );
        }
    }
    s
}
