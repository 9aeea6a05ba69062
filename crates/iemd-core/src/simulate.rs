//! A gyro (and, for the vehicle drive, accelerometer) simulator with known truth.
//!
//! # Error model (per axis, sample k at t_k = k / fs, dt = 1 / fs)
//!
//! ```text
//! y_k = Quant( (1 + s) w_k + b0 + R t_k + n_k + sum_i g_i,k + r_k )
//! ```
//!
//! | term | meaning | discrete form | Allan signature |
//! |---|---|---|---|
//! | `w_k` | true rate, deg/s | from the motion profile | |
//! | `s` | scale-factor error | `scale_factor_ppm * 1e-6` | |
//! | `b0` | constant bias, deg/s | | none (removed) |
//! | `n_k` | white rate noise, angle random walk N (deg/s^0.5 = deg/s/sqrt(Hz); x 60 = deg/h^0.5) | `N sqrt(fs) z_k` | N / sqrt(tau) |
//! | `g_i,k` | bias instability B: a bank of first-order Gauss-Markov processes | `g_k = a g_{k-1} + sigma_i sqrt(1 - a^2) z_k`, `a = exp(-dt / T_i)`, `g_0 ~ N(0, sigma_i^2)` | 0.6643 B, flat |
//! | `r_k` | rate random walk K (deg/s^1.5; x 216000 = deg/h^1.5) | `r_k = r_{k-1} + K sqrt(dt) z_k`, `r_0 = 0` | K sqrt(tau / 3) |
//! | `R t_k` | rate ramp R (deg/s^2; x 3600^2 = deg/h^2) | | R tau / sqrt(2) |
//! | `Quant` | rate quantisation to the LSB, deg/s | `LSB * round(v / LSB)` | white: LSB / sqrt(12 fs) on the N line |
//!
//! `z_k` are independent standard normals. The discretisations are exact for the
//! continuous processes sampled at t_k (the GM recursion is the exact sampled
//! Ornstein-Uhlenbeck process, started in its stationary law).
//!
//! ## How the Gauss-Markov bank gives a flat 0.6643 B floor
//!
//! Flicker rate noise has the two-sided PSD S(f) = B^2 / (2 pi f) and Allan deviation
//! sqrt(2 ln 2 / pi) B = 0.6643 B (IEEE Std 952). A GM process of variance sigma^2 and
//! correlation time T has two-sided PSD 2 sigma^2 T / (1 + (2 pi f T)^2). Correlation
//! times spaced geometrically, T_i = T_min r^i (r = 10^(1/per_decade), T_min..T_max
//! inclusive), approximate an integral over ln T with step ln r:
//!
//! ```text
//! sum_i S_i(f) ~ (sigma^2 / ln r) * integral_0^inf 2 T / (1 + (2 pi f T)^2) dT / T = sigma^2 / (2 f ln r)
//! ```
//!
//! Equating with B^2 / (2 pi f): every component gets the same variance
//!
//! ```text
//! sigma_i^2 = B^2 ln(r) / pi
//! ```
//!
//! The band must reach down to the sample period, or the 5-term model
//! sigma^2 = sum C_n tau^n (flat C_0) does not hold at the short taus that carry the
//! most weight in a fit. The default band is T_min = half a sample period to
//! T_max = 1e5 s, 3 processes per decade (23 processes at 100 Hz). The
//! analytic ADEV of the *sampled* bank ([`gauss_markov_bank_avar`]) is then within
//! 10 % of 0.6643 B at tau = 1/fs, within 2.5 % from tau = 2/fs to T_max / 10 and
//! within 5 % up to T_max / 3; above the band it falls as -1/2. Cost:
//! O(N * #processes) per axis.
//!
//! # Motion profiles and frames
//!
//! `static`, `rotation`, `swing` and `sweep` are rate-table tests: every simulated
//! axis is driven by the same rate profile (as if each sat on its own table), so any
//! axis can be used to judge a denoiser. Earth rate is not simulated (below the noise
//! of the sensors modelled). The sweep is a logarithmic chirp (equal time per octave),
//! `w(t) = A sin(2 pi f0 T (k^(t/T) - 1) / ln k)`, `k = f1 / f0`.
//!
//! `vehicle` is a 3-axis drive on flat ground in a flat-earth, non-rotating
//! local-level frame: navigation frame NED (x north, y east, z down, gravity
//! +9.80665 m/s^2 along z), body frame FRD (forward, right, down), attitude as
//! ZYX Euler angles (yaw psi, pitch theta, roll phi), C_nb = Rz(psi) Ry(theta) Rx(phi).
//! The route repeats: stop, speed-ups, cruises, 90-degree turns, slow-downs. Speed and
//! yaw change by raised-cosine pulses (continuous acceleration and yaw rate). The body
//! tilts on its suspension: roll = -0.5 deg per m/s^2 of lateral acceleration, pitch =
//! +0.3 deg per m/s^2 of forward acceleration. The velocity is horizontal along the
//! heading. Truth:
//!
//! ```text
//! a_n   = (dv cos psi - v dpsi sin psi, dv sin psi + v dpsi cos psi, 0)
//! f_b   = C_nb^T (a_n - g_n),  g_n = (0, 0, g)                       (specific force)
//! w_b   = (dphi - dpsi sin theta,
//!          dtheta cos phi + dpsi sin phi cos theta,
//!          -dtheta sin phi + dpsi cos phi cos theta)                  (body rate)
//! ```
//!
//! all from closed-form expressions, and the position by Simpson's rule on each sample
//! interval (error O(dt^5) per step), so a strapdown integration of the truth rates and
//! specific forces reproduces the truth trajectory.
//!
//! # Determinism
//!
//! Every noise term of every sensor axis draws from its own ChaCha20 stream (key from
//! the seed, stream number = 8 x sensor axis + term), so the output does not depend on
//! the number of threads, on the order axes are computed in, or on which other terms are
//! switched on. The normals come from ChaCha20 (specified bit for bit) by the
//! Box-Muller transform evaluated with the pure-Rust `libm` crate, as are all other
//! transcendental functions here, so a seed gives the same bits on every platform.
//! (rand_distr's ziggurat is not used: it calls exp/ln through num-traits, which
//! Cargo's feature unification routes to the platform's libm as soon as any crate
//! in the build enables num-traits/std, and rustfft does.)

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;
use serde::{Deserialize, Serialize};

use crate::allan::FLICKER_FLOOR;
use crate::error::Error;

/// Standard gravity, m/s^2.
pub const GRAVITY: f64 = 9.80665;

const S_PER_H: f64 = 3600.0;

/// Gyro error model of one axis (see the module doc for the formulas).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GyroErrorModel {
    /// Angle random walk N, deg/s^0.5 (= deg/s/sqrt(Hz)). deg/h^0.5 = 60 x this.
    pub arw_deg_per_sqrt_s: f64,
    /// Bias instability B, deg/h (Allan floor 0.6643 B).
    pub bias_instability_deg_per_h: f64,
    /// Rate random walk K, deg/h^1.5.
    pub rrw_deg_per_h_1p5: f64,
    /// Rate ramp R, deg/h^2.
    pub rate_ramp_deg_per_h2: f64,
    /// Output resolution (rate LSB), deg/s; 0 = no quantisation.
    pub lsb_deg_per_s: f64,
    /// Constant bias, deg/s.
    pub bias_deg_per_s: f64,
    /// Scale-factor error, ppm.
    pub scale_factor_ppm: f64,
    /// Bias-instability model: shortest Gauss-Markov correlation time, s;
    /// `None` (default) = half a sample period.
    pub bias_instability_min_corr_s: Option<f64>,
    /// Bias-instability model: longest Gauss-Markov correlation time, s (default 1e5).
    pub bias_instability_max_corr_s: f64,
    /// Bias-instability model: Gauss-Markov processes per decade of correlation time.
    pub gauss_markov_per_decade: usize,
}

impl Default for GyroErrorModel {
    /// No error at all (a perfect gyro); presets give realistic values.
    fn default() -> Self {
        GyroErrorModel {
            arw_deg_per_sqrt_s: 0.0,
            bias_instability_deg_per_h: 0.0,
            rrw_deg_per_h_1p5: 0.0,
            rate_ramp_deg_per_h2: 0.0,
            lsb_deg_per_s: 0.0,
            bias_deg_per_s: 0.0,
            scale_factor_ppm: 0.0,
            bias_instability_min_corr_s: None,
            bias_instability_max_corr_s: 1e5,
            gauss_markov_per_decade: 3,
        }
    }
}

impl GyroErrorModel {
    /// N in deg/h^0.5.
    pub fn arw_deg_per_sqrt_h(&self) -> f64 {
        self.arw_deg_per_sqrt_s * 60.0
    }

    /// Sets N from deg/h^0.5.
    pub fn with_arw_deg_per_sqrt_h(mut self, n: f64) -> Self {
        self.arw_deg_per_sqrt_s = n / 60.0;
        self
    }

    fn terms(&self) -> ErrorTerms {
        ErrorTerms {
            white_density: self.arw_deg_per_sqrt_s,
            flicker_b: self.bias_instability_deg_per_h / S_PER_H,
            band: (
                self.bias_instability_min_corr_s,
                self.bias_instability_max_corr_s,
            ),
            per_decade: self.gauss_markov_per_decade,
            rrw: self.rrw_deg_per_h_1p5 / (S_PER_H * 60.0),
            ramp: self.rate_ramp_deg_per_h2 / (S_PER_H * S_PER_H),
            lsb: self.lsb_deg_per_s,
            bias: self.bias_deg_per_s,
            scale: self.scale_factor_ppm * 1e-6,
        }
    }
}

/// Accelerometer error model of one axis (vehicle profile only), SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AccelErrorModel {
    /// Velocity random walk, m/s/s^0.5 (= m/s^2/sqrt(Hz)).
    pub vrw_m_per_s_per_sqrt_s: f64,
    /// Bias instability B, m/s^2 (same Gauss-Markov bank as the gyro).
    pub bias_instability_m_per_s2: f64,
    /// Output resolution, m/s^2; 0 = none.
    pub lsb_m_per_s2: f64,
    /// Constant bias, m/s^2.
    pub bias_m_per_s2: f64,
    /// Scale-factor error, ppm.
    pub scale_factor_ppm: f64,
    /// Shortest Gauss-Markov correlation time, s; `None` = half a sample period.
    pub bias_instability_min_corr_s: Option<f64>,
    /// Longest Gauss-Markov correlation time, s.
    pub bias_instability_max_corr_s: f64,
    /// Gauss-Markov processes per decade.
    pub gauss_markov_per_decade: usize,
}

impl Default for AccelErrorModel {
    /// A perfect accelerometer.
    fn default() -> Self {
        AccelErrorModel {
            vrw_m_per_s_per_sqrt_s: 0.0,
            bias_instability_m_per_s2: 0.0,
            lsb_m_per_s2: 0.0,
            bias_m_per_s2: 0.0,
            scale_factor_ppm: 0.0,
            bias_instability_min_corr_s: None,
            bias_instability_max_corr_s: 1e5,
            gauss_markov_per_decade: 3,
        }
    }
}

impl AccelErrorModel {
    fn terms(&self) -> ErrorTerms {
        ErrorTerms {
            white_density: self.vrw_m_per_s_per_sqrt_s,
            flicker_b: self.bias_instability_m_per_s2,
            band: (
                self.bias_instability_min_corr_s,
                self.bias_instability_max_corr_s,
            ),
            per_decade: self.gauss_markov_per_decade,
            rrw: 0.0,
            ramp: 0.0,
            lsb: self.lsb_m_per_s2,
            bias: self.bias_m_per_s2,
            scale: self.scale_factor_ppm * 1e-6,
        }
    }
}

/// A named sensor: error models and its usual sampling rate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Preset {
    pub name: &'static str,
    pub description: &'static str,
    /// The sensor's usual output rate, Hz (a default, any fs can be simulated).
    pub fs_hz: f64,
    pub gyro: GyroErrorModel,
    pub accel: AccelErrorModel,
}

/// Names accepted by [`preset`].
pub const PRESET_NAMES: [&str; 4] = ["3dm-10a", "imu-200a", "tactical", "consumer"];

/// The named presets.
///
/// - `3dm-10a`: the paper's Table 2 (MicroStrain 3DM-10A class): bias stability
///   0.03 deg/s, taken as B = 0.03 deg/s = 108 deg/h; random walk 0.03 deg/s^0.5
///   (1.8 deg/h^0.5); resolution 0.01 deg/s as the LSB; 100 Hz as in the paper's static
///   run. K, R, bias and scale factor are not in the table: zero.
/// - `imu-200a`: the paper's Table 8 sensor at 300 Hz. The paper's table is not
///   available here, so the values are *assumed*, typical of an industrial MEMS IMU:
///   N = 0.25 deg/h^0.5, B = 6 deg/h, K = 30 deg/h^1.5, LSB 0.005 deg/s, bias 0.2 deg/s,
///   scale factor 500 ppm.
/// - `tactical`: a tactical-grade IMU (assumed, HG1700 class): N = 0.1 deg/h^0.5,
///   B = 1 deg/h, K = 1 deg/h^1.5, no quantisation, bias 1 deg/h, 100 ppm, 200 Hz.
/// - `consumer`: a noisy consumer MEMS gyro (assumed, phone / hobby IMU class, ±2000 deg/s
///   range): N = 0.07 deg/s^0.5 (4.2 deg/h^0.5, 0.7 deg/s per sample at 100 Hz), B = 40 deg/h,
///   K = 20 deg/h^1.5, LSB 0.061 deg/s (16 bits over ±2000 deg/s), bias 0.5 deg/s,
///   scale factor 1000 ppm, 100 Hz.
///
/// Accelerometer values are assumed for all three (MEMS / tactical typical).
pub fn preset(name: &str) -> Result<Preset, Error> {
    let key = name.trim().to_ascii_lowercase();
    let p = match key.as_str() {
        "3dm-10a" => Preset {
            name: "3dm-10a",
            description: "paper Table 2: bias stability 0.03 deg/s, random walk 0.03 deg/s^0.5, resolution 0.01 deg/s",
            fs_hz: 100.0,
            gyro: GyroErrorModel {
                arw_deg_per_sqrt_s: 0.03,
                bias_instability_deg_per_h: 0.03 * S_PER_H,
                lsb_deg_per_s: 0.01,
                ..GyroErrorModel::default()
            },
            accel: AccelErrorModel {
                vrw_m_per_s_per_sqrt_s: 0.004,
                bias_instability_m_per_s2: 0.01,
                bias_m_per_s2: 0.05,
                lsb_m_per_s2: 0.002,
                ..AccelErrorModel::default()
            },
        },
        "imu-200a" => Preset {
            name: "imu-200a",
            description: "paper Table 8 sensor at 300 Hz; values assumed (industrial MEMS IMU)",
            fs_hz: 300.0,
            gyro: GyroErrorModel {
                bias_instability_deg_per_h: 6.0,
                rrw_deg_per_h_1p5: 30.0,
                lsb_deg_per_s: 0.005,
                bias_deg_per_s: 0.2,
                scale_factor_ppm: 500.0,
                ..GyroErrorModel::default()
            }
            .with_arw_deg_per_sqrt_h(0.25),
            accel: AccelErrorModel {
                vrw_m_per_s_per_sqrt_s: 0.0015,
                bias_instability_m_per_s2: 0.0005,
                bias_m_per_s2: 0.02,
                lsb_m_per_s2: 0.0005,
                scale_factor_ppm: 500.0,
                ..AccelErrorModel::default()
            },
        },
        "tactical" => Preset {
            name: "tactical",
            description: "tactical-grade IMU (assumed, HG1700 class)",
            fs_hz: 200.0,
            gyro: GyroErrorModel {
                bias_instability_deg_per_h: 1.0,
                rrw_deg_per_h_1p5: 1.0,
                bias_deg_per_s: 1.0 / S_PER_H,
                scale_factor_ppm: 100.0,
                ..GyroErrorModel::default()
            }
            .with_arw_deg_per_sqrt_h(0.1),
            accel: AccelErrorModel {
                vrw_m_per_s_per_sqrt_s: 0.0005,
                bias_instability_m_per_s2: 0.0001,
                bias_m_per_s2: 0.001,
                scale_factor_ppm: 300.0,
                ..AccelErrorModel::default()
            },
        },
        "consumer" => Preset {
            name: "consumer",
            description: "noisy consumer MEMS gyro (assumed): N 0.07 deg/s^0.5, B 40 deg/h, K 20 deg/h^1.5, LSB 0.061 deg/s",
            fs_hz: 100.0,
            gyro: GyroErrorModel {
                arw_deg_per_sqrt_s: 0.07,
                bias_instability_deg_per_h: 40.0,
                rrw_deg_per_h_1p5: 20.0,
                lsb_deg_per_s: 0.061,
                bias_deg_per_s: 0.5,
                scale_factor_ppm: 1000.0,
                ..GyroErrorModel::default()
            },
            accel: AccelErrorModel {
                vrw_m_per_s_per_sqrt_s: 0.006,
                bias_instability_m_per_s2: 0.02,
                bias_m_per_s2: 0.1,
                lsb_m_per_s2: 0.005,
                scale_factor_ppm: 2000.0,
                ..AccelErrorModel::default()
            },
        },
        _ => {
            return Err(Error::Config {
                field: "preset",
                value: name.to_string(),
                reason: "unknown preset; expected 3dm-10a, imu-200a, tactical or consumer",
            });
        }
    };
    Ok(p)
}

/// Motion profile (true angular rate, and for `Vehicle` specific force and trajectory).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "profile", rename_all = "snake_case", deny_unknown_fields)]
pub enum Profile {
    /// Zero rate.
    Static,
    /// Constant rate, deg/s.
    Rotation { rate_deg_per_s: f64 },
    /// w(t) = A sin(2 pi f t).
    Swing {
        amplitude_deg_per_s: f64,
        frequency_hz: f64,
    },
    /// Logarithmic chirp of amplitude A from f0 to f1 over the whole record.
    Sweep {
        amplitude_deg_per_s: f64,
        f0_hz: f64,
        f1_hz: f64,
    },
    /// 3-axis drive on flat ground (module doc).
    Vehicle,
}

impl Profile {
    /// The profile with its default parameters: `static`, `rotation` (10 deg/s),
    /// `swing` (10 deg/s, 0.4 Hz), `sweep` (10 deg/s, 0.01-5 Hz), `vehicle`.
    pub fn named(name: &str) -> Result<Profile, Error> {
        match name.trim().to_ascii_lowercase().as_str() {
            "static" => Ok(Profile::Static),
            "rotation" => Ok(Profile::Rotation {
                rate_deg_per_s: 10.0,
            }),
            "swing" => Ok(Profile::Swing {
                amplitude_deg_per_s: 10.0,
                frequency_hz: 0.4,
            }),
            "sweep" => Ok(Profile::Sweep {
                amplitude_deg_per_s: 10.0,
                f0_hz: 0.01,
                f1_hz: 5.0,
            }),
            "vehicle" => Ok(Profile::Vehicle),
            _ => Err(Error::Config {
                field: "profile",
                value: name.to_string(),
                reason: "expected static, rotation, swing, sweep or vehicle",
            }),
        }
    }
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    pub profile: Profile,
    pub gyro: GyroErrorModel,
    /// Used by the vehicle profile only.
    #[serde(default)]
    pub accel: AccelErrorModel,
    /// Sampling rate, Hz.
    pub fs: f64,
    /// Record length, s; round(duration * fs) samples.
    pub duration_s: f64,
    /// Number of gyro axes, 1-3 (the vehicle profile needs 3).
    pub axes: usize,
    pub seed: u64,
}

impl Simulation {
    /// A simulation of `profile` with the error models of a named preset.
    pub fn from_preset(
        profile: Profile,
        preset_name: &str,
        fs: f64,
        duration_s: f64,
        axes: usize,
        seed: u64,
    ) -> Result<Self, Error> {
        let p = preset(preset_name)?;
        Ok(Simulation {
            profile,
            gyro: p.gyro,
            accel: p.accel,
            fs,
            duration_s,
            axes,
            seed,
        })
    }

    fn validate(&self) -> Result<usize, Error> {
        if !(self.fs.is_finite() && self.fs > 0.0) {
            return Err(Error::SampleRate(self.fs));
        }
        let bad = |field, value: f64, reason| Error::Config {
            field,
            value: value.to_string(),
            reason,
        };
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(bad(
                "duration_s",
                self.duration_s,
                "must be finite and positive",
            ));
        }
        let n = (self.duration_s * self.fs).round();
        if !(1.0..=1e9).contains(&n) {
            return Err(bad(
                "duration_s",
                self.duration_s,
                "gives fewer than 1 or more than 1e9 samples at this fs",
            ));
        }
        if !(1..=3).contains(&self.axes) {
            return Err(bad("axes", self.axes as f64, "must be 1, 2 or 3"));
        }
        if matches!(self.profile, Profile::Vehicle) && self.axes != 3 {
            return Err(bad(
                "axes",
                self.axes as f64,
                "the vehicle profile is 3-axis: use 3",
            ));
        }
        match self.profile {
            Profile::Sweep { f0_hz, f1_hz, .. } => {
                if !(f0_hz > 0.0 && f1_hz > f0_hz && f1_hz.is_finite()) {
                    return Err(bad("f1_hz", f1_hz, "sweep needs 0 < f0 < f1"));
                }
                if 2.0 * f1_hz >= self.fs {
                    return Err(bad(
                        "fs",
                        self.fs,
                        "sweep top frequency must be below the Nyquist frequency fs / 2",
                    ));
                }
            }
            Profile::Swing { frequency_hz, .. }
                if !(frequency_hz >= 0.0 && 2.0 * frequency_hz < self.fs) =>
            {
                return Err(bad("frequency_hz", frequency_hz, "must be in [0, fs / 2)"));
            }
            _ => {}
        }
        self.gyro.terms().validate()?;
        self.accel.terms().validate()?;
        Ok(n as usize)
    }
}

/// Truth trajectory of the vehicle profile (NED, flat earth). Columns of length N.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NavTruth {
    /// Position north, east, down, m (start at the origin).
    pub position_m: [Vec<f64>; 3],
    /// Velocity north, east, down, m/s.
    pub velocity_m_per_s: [Vec<f64>; 3],
    /// Roll, pitch, yaw (ZYX Euler), deg; yaw 0 = north, unwrapped.
    pub attitude_deg: [Vec<f64>; 3],
}

/// Simulated record: truth and measurement per axis (columns of length N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimOutput {
    pub fs: f64,
    /// t_k = k / fs, s.
    pub time: Vec<f64>,
    /// True angular rate per axis, deg/s (body frame FRD for the vehicle).
    pub truth_gyro: Vec<Vec<f64>>,
    /// Measured angular rate per axis, deg/s.
    pub gyro: Vec<Vec<f64>>,
    /// True specific force per axis, m/s^2 (vehicle only).
    pub truth_accel: Option<Vec<Vec<f64>>>,
    /// Measured specific force per axis, m/s^2 (vehicle only).
    pub accel: Option<Vec<Vec<f64>>>,
    /// Truth trajectory (vehicle only).
    pub nav: Option<NavTruth>,
}

/// Runs a simulation. Cost O(N * axes * (1 + #Gauss-Markov processes)); axes in
/// parallel, with results independent of the thread count.
pub fn simulate(sim: &Simulation) -> Result<SimOutput, Error> {
    let n = sim.validate()?;
    let fs = sim.fs;
    let time: Vec<f64> = (0..n).map(|k| k as f64 / fs).collect();
    let (truth_gyro, truth_accel, nav) = match &sim.profile {
        Profile::Vehicle => {
            let v = vehicle_truth(&time);
            (v.rate_deg_s, Some(v.specific_force), Some(v.nav))
        }
        other => {
            let w: Vec<f64> = time
                .iter()
                .map(|&t| table_rate(other, t, sim.duration_s))
                .collect();
            (vec![w; sim.axes], None, None)
        }
    };
    let gyro_terms = sim.gyro.terms();
    let gyro_axes: Vec<usize> = (0..sim.axes).collect();
    let gyro = crate::parallel::map(&gyro_axes, |&a| {
        gyro_terms.apply(&truth_gyro[a], fs, sim.seed, a as u64)
    });
    let accel = truth_accel.as_ref().map(|ta| {
        let terms = sim.accel.terms();
        let axes: Vec<usize> = (0..3).collect();
        crate::parallel::map(&axes, |&a| terms.apply(&ta[a], fs, sim.seed, 3 + a as u64))
    });
    Ok(SimOutput {
        fs,
        time,
        truth_gyro,
        gyro,
        truth_accel,
        accel,
        nav,
    })
}

fn table_rate(profile: &Profile, t: f64, duration: f64) -> f64 {
    use std::f64::consts::PI;
    match *profile {
        Profile::Static | Profile::Vehicle => 0.0,
        Profile::Rotation { rate_deg_per_s } => rate_deg_per_s,
        Profile::Swing {
            amplitude_deg_per_s,
            frequency_hz,
        } => amplitude_deg_per_s * libm::sin(2.0 * PI * frequency_hz * t),
        Profile::Sweep {
            amplitude_deg_per_s,
            f0_hz,
            f1_hz,
        } => {
            let k = f1_hz / f0_hz;
            let lnk = libm::log(k);
            let phase = 2.0 * PI * f0_hz * duration * (libm::exp(lnk * t / duration) - 1.0) / lnk;
            amplitude_deg_per_s * libm::sin(phase)
        }
    }
}

/// Error terms in the units of the sensor (rate unit u: deg/s or m/s^2).
#[derive(Debug, Clone, Copy)]
struct ErrorTerms {
    /// White-noise density, u / sqrt(Hz).
    white_density: f64,
    /// Flicker B, u.
    flicker_b: f64,
    /// (shortest, longest) correlation time, s; shortest `None` = dt / 2.
    band: (Option<f64>, f64),
    per_decade: usize,
    /// Random-walk K, u / s^0.5.
    rrw: f64,
    /// Ramp R, u / s.
    ramp: f64,
    lsb: f64,
    bias: f64,
    scale: f64,
}

const TERM_WHITE: u64 = 0;
const TERM_GAUSS_MARKOV: u64 = 1;
const TERM_RANDOM_WALK: u64 = 2;

/// Standard normal draws from one ChaCha20 stream: Box-Muller on two 53-bit
/// uniforms, u1 in (0, 1], u2 in [0, 1): z = sqrt(-2 ln u1) (cos, sin)(2 pi u2),
/// both values used. O(1) per draw.
pub(crate) struct Gaussian {
    rng: ChaCha20Rng,
    spare: Option<f64>,
}

impl Gaussian {
    /// The stream of one noise term of one sensor axis (see the module doc).
    pub(crate) fn new(seed: u64, sensor_axis: u64, term: u64) -> Self {
        let mut rng = ChaCha20Rng::seed_from_u64(seed);
        rng.set_stream(8 * sensor_axis + term);
        Gaussian { rng, spare: None }
    }

    pub(crate) fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        let u1 = ((self.rng.next_u64() >> 11) as f64 + 1.0) * SCALE;
        let u2 = (self.rng.next_u64() >> 11) as f64 * SCALE;
        let r = libm::sqrt(-2.0 * libm::log(u1));
        let (sin, cos) = libm::sincos(2.0 * std::f64::consts::PI * u2);
        self.spare = Some(r * sin);
        r * cos
    }
}

impl ErrorTerms {
    fn validate(&self) -> Result<(), Error> {
        let checks: [(&'static str, f64); 7] = [
            ("white noise density", self.white_density),
            ("bias instability", self.flicker_b),
            ("rate random walk", self.rrw),
            ("lsb", self.lsb),
            ("bias_instability_min_corr_s", self.band.0.unwrap_or(1.0)),
            ("bias_instability_max_corr_s", self.band.1),
            ("rate ramp", self.ramp.abs()),
        ];
        for (field, v) in checks {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Config {
                    field,
                    value: v.to_string(),
                    reason: "must be finite and non-negative",
                });
            }
        }
        if !(self.bias.is_finite() && self.scale.is_finite()) {
            return Err(Error::Config {
                field: "bias / scale factor",
                value: format!("{} / {}", self.bias, self.scale),
                reason: "must be finite",
            });
        }
        if self.flicker_b > 0.0
            && (self.band.0 == Some(0.0) || self.band.1 <= 0.0 || self.per_decade == 0)
        {
            return Err(Error::Config {
                field: "bias_instability_min_corr_s",
                value: format!(
                    "{:?} .. {} with {} per decade",
                    self.band.0, self.band.1, self.per_decade
                ),
                reason: "needs positive correlation times and at least 1 process per decade",
            });
        }
        Ok(())
    }

    /// Measured series for one sensor axis; O(N (1 + #GM)).
    fn apply(&self, truth: &[f64], fs: f64, seed: u64, sensor_axis: u64) -> Vec<f64> {
        let dt = 1.0 / fs;
        let mut y: Vec<f64> = truth
            .iter()
            .enumerate()
            .map(|(k, &w)| (1.0 + self.scale) * w + self.bias + self.ramp * (k as f64 * dt))
            .collect();
        if self.white_density > 0.0 {
            let sd = self.white_density * fs.sqrt();
            let mut rng = Gaussian::new(seed, sensor_axis, TERM_WHITE);
            for v in y.iter_mut() {
                *v += sd * rng.next();
            }
        }
        if self.flicker_b > 0.0 {
            let t_min = self.band.0.unwrap_or(0.5 * dt);
            let bank = gauss_markov_bank(
                self.flicker_b,
                [t_min, self.band.1.max(t_min)],
                self.per_decade,
            );
            let coef: Vec<(f64, f64)> = bank
                .iter()
                .map(|&(t, var)| {
                    let a = libm::exp(-dt / t);
                    (a, (var * (1.0 - a * a)).sqrt())
                })
                .collect();
            let mut rng = Gaussian::new(seed, sensor_axis, TERM_GAUSS_MARKOV);
            let mut state: Vec<f64> = bank
                .iter()
                .map(|&(_, var)| var.sqrt() * rng.next())
                .collect();
            for v in y.iter_mut() {
                let mut sum = 0.0;
                for (g, &(a, q)) in state.iter_mut().zip(&coef) {
                    sum += *g;
                    *g = a * *g + q * rng.next();
                }
                *v += sum;
            }
        }
        if self.rrw > 0.0 {
            let step = self.rrw * dt.sqrt();
            let mut rng = Gaussian::new(seed, sensor_axis, TERM_RANDOM_WALK);
            let mut r = 0.0;
            for v in y.iter_mut() {
                *v += r;
                r += step * rng.next();
            }
        }
        if self.lsb > 0.0 {
            for v in y.iter_mut() {
                *v = self.lsb * (*v / self.lsb).round();
            }
        }
        y
    }
}

/// The Gauss-Markov bank that models bias instability `b` (module doc): pairs of
/// (correlation time T_i in s, variance sigma_i^2 = b^2 ln(r) / pi) with T_i =
/// `band[0] r^i`, r = 10^(1/per_decade), i = 0..=round(per_decade log10(`band[1] / band[0]`)),
/// so the last lies within half a step of `band[1]`.
pub fn gauss_markov_bank(b: f64, band: [f64; 2], per_decade: usize) -> Vec<(f64, f64)> {
    let per_decade = per_decade.max(1) as f64;
    let count = (per_decade * libm::log10(band[1] / band[0]))
        .round()
        .max(0.0) as usize
        + 1;
    let ln_r = std::f64::consts::LN_10 / per_decade;
    let var = b * b * ln_r / std::f64::consts::PI;
    (0..count)
        .map(|i| (band[0] * libm::exp(ln_r * i as f64), var))
        .collect()
}

/// Allan variance of a continuous first-order Gauss-Markov process of variance
/// `var` and correlation time `t`, at averaging time `tau`:
/// `2 var T / tau * (1 - T / (2 tau) (1 - e^{-x}) (3 - e^{-x}))`, x = tau / T.
pub fn gauss_markov_avar(var: f64, t: f64, tau: f64) -> f64 {
    let x = tau / t;
    if x < 1e-3 {
        // Series of the bracket, x^2/3 - x^3/4: the closed form cancels here.
        2.0 * var * t / tau * (x * x / 3.0 - x * x * x / 4.0)
    } else {
        let e = libm::exp(-x);
        2.0 * var * t / tau * (1.0 - (1.0 - e) * (3.0 - e) / (2.0 * x))
    }
}

/// Allan variance of the same process *sampled* every `dt` (an AR(1) with
/// a = exp(-dt / T)), at m samples, from its autocovariance var a^|j|:
/// `var / m^2 (m + 2 F - a (1 - a^m)^2 / (1 - a)^2)`,
/// `F = a (m (1 - a) - (1 - a^m)) / (1 - a)^2`. For T > 100 dt sampling no longer
/// matters and the continuous form is used (the discrete one cancels as a -> 1).
pub fn gauss_markov_avar_sampled(var: f64, t: f64, dt: f64, m: usize) -> f64 {
    if t > 100.0 * dt {
        return gauss_markov_avar(var, t, m as f64 * dt);
    }
    let a = libm::exp(-dt / t);
    let mf = m as f64;
    let am = libm::pow(a, mf);
    let d = (1.0 - a) * (1.0 - a);
    let f = a * (mf * (1.0 - a) - (1.0 - am)) / d;
    var / (mf * mf) * (mf + 2.0 * f - a * (1.0 - am) * (1.0 - am) / d)
}

/// Analytic Allan variance at tau = m dt of the default bank that models B at
/// sample period `dt` (correlation times dt / 2 to `t_max`, `per_decade`).
pub fn gauss_markov_bank_avar(b: f64, dt: f64, t_max: f64, per_decade: usize, m: usize) -> f64 {
    gauss_markov_bank(b, [0.5 * dt, t_max], per_decade)
        .iter()
        .map(|&(t, var)| gauss_markov_avar_sampled(var, t, dt, m))
        .sum()
}

/// The Allan deviation floor the bank is tuned to: 0.6643 B.
pub fn flicker_floor(b: f64) -> f64 {
    FLICKER_FLOOR * b
}

// ---------------------------------------------------------------- vehicle

/// One piece of the route: speed change or turn by a raised-cosine pulse.
#[derive(Debug, Clone, Copy)]
enum Leg {
    /// Hold speed and heading for the duration.
    Hold,
    /// Change speed by dv m/s.
    Speed(f64),
    /// Change heading by dpsi deg (positive = right, clockwise from above).
    Turn(f64),
}

/// The route, repeated: (leg, duration s). It starts and ends at rest, heading north,
/// and its turns add up to 0 so laps do not drift in heading.
const ROUTE: [(Leg, f64); 14] = [
    (Leg::Hold, 10.0),
    (Leg::Speed(15.0), 12.0),
    (Leg::Hold, 30.0),
    (Leg::Turn(90.0), 15.0),
    (Leg::Hold, 20.0),
    (Leg::Speed(-7.0), 8.0),
    (Leg::Turn(-90.0), 10.0),
    (Leg::Speed(12.0), 12.0),
    (Leg::Hold, 40.0),
    (Leg::Speed(-10.0), 10.0),
    (Leg::Turn(-90.0), 15.0),
    (Leg::Turn(90.0), 15.0),
    (Leg::Speed(-10.0), 15.0),
    (Leg::Hold, 8.0),
];

/// Roll per lateral acceleration, rad per m/s^2 (0.5 deg), and pitch per forward one (0.3 deg).
const ROLL_PER_LATERAL: f64 = -0.5 * std::f64::consts::PI / 180.0;
const PITCH_PER_FORWARD: f64 = 0.3 * std::f64::consts::PI / 180.0;

/// Kinematic state at time t: speed v and its two derivatives; heading psi (rad)
/// and its two derivatives.
#[derive(Debug, Clone, Copy)]
struct Kinematics {
    v: f64,
    dv: f64,
    ddv: f64,
    psi: f64,
    dpsi: f64,
    ddpsi: f64,
}

/// Raised-cosine pulse shape on s in [0, 1]: (g, g', g'') with g = s - sin(2 pi s) / (2 pi),
/// derivatives with respect to s; g(0) = 0, g(1) = 1, g'(0) = g'(1) = 0.
fn pulse(s: f64) -> (f64, f64, f64) {
    use std::f64::consts::PI;
    let w = 2.0 * PI * s;
    (
        s - libm::sin(w) / (2.0 * PI),
        1.0 - libm::cos(w),
        2.0 * PI * libm::sin(w),
    )
}

fn kinematics(t: f64) -> Kinematics {
    let lap: f64 = ROUTE.iter().map(|(_, d)| d).sum();
    let mut v = 0.0;
    let mut psi = 0.0;
    // Whole laps: speed back to 0, heading back to its start (turns sum to 0).
    let mut rest = t - (t / lap).floor() * lap;
    for &(leg, dur) in &ROUTE {
        if rest <= dur {
            let s = rest / dur;
            let (g, g1, g2) = pulse(s);
            let mut k = Kinematics {
                v,
                dv: 0.0,
                ddv: 0.0,
                psi,
                dpsi: 0.0,
                ddpsi: 0.0,
            };
            match leg {
                Leg::Hold => {}
                Leg::Speed(dv) => {
                    k.v = v + dv * g;
                    k.dv = dv * g1 / dur;
                    k.ddv = dv * g2 / (dur * dur);
                }
                Leg::Turn(deg) => {
                    let d = deg.to_radians();
                    k.psi = psi + d * g;
                    k.dpsi = d * g1 / dur;
                    k.ddpsi = d * g2 / (dur * dur);
                }
            }
            return k;
        }
        rest -= dur;
        match leg {
            Leg::Hold => {}
            Leg::Speed(dv) => v += dv,
            Leg::Turn(deg) => psi += deg.to_radians(),
        }
    }
    unreachable!("rest is below the lap length")
}

/// Horizontal NED velocity at time t.
fn velocity_ned(t: f64) -> (f64, f64) {
    let k = kinematics(t);
    (k.v * libm::cos(k.psi), k.v * libm::sin(k.psi))
}

struct VehicleTruth {
    rate_deg_s: Vec<Vec<f64>>,
    specific_force: Vec<Vec<f64>>,
    nav: NavTruth,
}

fn vehicle_truth(time: &[f64]) -> VehicleTruth {
    let n = time.len();
    let mut rate = vec![
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    let mut force = vec![
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    let mut pos: [Vec<f64>; 3] = [Vec::with_capacity(n), Vec::with_capacity(n), vec![0.0; n]];
    let mut vel: [Vec<f64>; 3] = [Vec::with_capacity(n), Vec::with_capacity(n), vec![0.0; n]];
    let mut att: [Vec<f64>; 3] = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    let (mut pn, mut pe) = (0.0, 0.0);
    for (idx, &t) in time.iter().enumerate() {
        if idx > 0 {
            // Simpson's rule on [t_prev, t] for the position.
            let t0 = time[idx - 1];
            let (a, b, c) = (
                velocity_ned(t0),
                velocity_ned(0.5 * (t0 + t)),
                velocity_ned(t),
            );
            let h = (t - t0) / 6.0;
            pn += h * (a.0 + 4.0 * b.0 + c.0);
            pe += h * (a.1 + 4.0 * b.1 + c.1);
        }
        let k = kinematics(t);
        let a_lat = k.v * k.dpsi;
        let phi = ROLL_PER_LATERAL * a_lat;
        let dphi = ROLL_PER_LATERAL * (k.dv * k.dpsi + k.v * k.ddpsi);
        let theta = PITCH_PER_FORWARD * k.dv;
        let dtheta = PITCH_PER_FORWARD * k.ddv;
        let (sf, cf) = (libm::sin(phi), libm::cos(phi));
        let (st, ct) = (libm::sin(theta), libm::cos(theta));
        let (sp, cp) = (libm::sin(k.psi), libm::cos(k.psi));
        let w = [
            dphi - k.dpsi * st,
            dtheta * cf + k.dpsi * sf * ct,
            -dtheta * sf + k.dpsi * cf * ct,
        ];
        // a_n - g_n in NED.
        let an = [k.dv * cp - a_lat * sp, k.dv * sp + a_lat * cp, -GRAVITY];
        // C_nb = Rz(psi) Ry(theta) Rx(phi); f_b = C_nb^T (a_n - g_n).
        let c_nb = [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ];
        for i in 0..3 {
            rate[i].push(w[i].to_degrees());
            force[i].push((0..3).map(|j| c_nb[j][i] * an[j]).sum());
        }
        pos[0].push(pn);
        pos[1].push(pe);
        vel[0].push(k.v * cp);
        vel[1].push(k.v * sp);
        att[0].push(phi.to_degrees());
        att[1].push(theta.to_degrees());
        att[2].push(k.psi.to_degrees());
    }
    VehicleTruth {
        rate_deg_s: rate,
        specific_force: force,
        nav: NavTruth {
            position_m: pos,
            velocity_m_per_s: vel,
            attitude_deg: att,
        },
    }
}

#[cfg(test)]
mod tests;
