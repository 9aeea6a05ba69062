//! Attitude in real time from a denoised gyro stream.
//!
//! A simulated 3-axis drive (`vehicle` profile, `3dm-10a` gyros, 200 Hz, 5 min)
//! is fed sample by sample into a [`Stream`] and each sample it returns goes
//! straight into a quaternion update, as an AHRS loop would. The attitude is
//! compared with the truth rates integrated the same way, so the error is the
//! sensor's alone; the raw gyros integrated the same way are the baseline.
//!
//! `cargo run --release -p iemd-core --example realtime_attitude`

use iemd_core::ins::{UnitQuaternion, attitude_step};
use iemd_core::{Config, Error, Profile, Simulation, Stream, simulate};

const FS: f64 = 200.0;
const SECONDS: f64 = 300.0;
/// Times at which the attitude errors are printed, s (the last is the end).
const REPORT_AT: [f64; 4] = [30.0, 60.0, 120.0, SECONDS];

/// Integrates deg/s rows one at a time; keeps the attitude after every sample.
struct Attitude {
    q: UnitQuaternion<f64>,
    prev: Option<[f64; 3]>,
    history: Vec<UnitQuaternion<f64>>,
}

impl Attitude {
    fn new() -> Self {
        Attitude {
            q: UnitQuaternion::identity(),
            prev: None,
            history: Vec::new(),
        }
    }

    fn update(&mut self, gyro_deg_s: &[f64]) {
        let w = [0, 1, 2].map(|i| gyro_deg_s[i].to_radians());
        if let Some(w0) = self.prev {
            self.q = attitude_step(self.q, w0, w, 1.0 / FS);
        }
        self.prev = Some(w);
        self.history.push(self.q);
    }
}

/// The angle between two attitudes, deg.
fn error_deg(a: UnitQuaternion<f64>, b: UnitQuaternion<f64>) -> f64 {
    a.angle_to(&b).to_degrees()
}

/// The navigation loop: each gyro sample into the stream, the sample it returns
/// (L samples older) into the attitude; the last L at the end of the run.
/// Returns the attitude and the denoised rates it was integrated from.
fn denoised_attitude(gyro: &[[f64; 3]], lag_s: f64) -> Result<(Attitude, Vec<[f64; 3]>), Error> {
    let mut cfg = Config::default();
    cfg.stream.lag = lag_s;
    let mut stream = Stream::new(3, FS, &cfg)?;
    let mut att = Attitude::new();
    let mut rates = Vec::with_capacity(gyro.len());
    let mut use_sample = |w: &[f64]| {
        att.update(w);
        rates.push([w[0], w[1], w[2]]);
    };
    for sample in gyro {
        if let Some(denoised) = stream.push(sample)? {
            use_sample(denoised); // the sample of L pushes ago
        }
    }
    stream.finish().chunks_exact(3).for_each(&mut use_sample);
    Ok((att, rates))
}

fn rate_rmse(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let s: f64 = a
        .iter()
        .zip(b)
        .flat_map(|(x, y)| (0..3).map(move |i| (x[i] - y[i]).powi(2)))
        .sum();
    (s / (3 * a.len()) as f64).sqrt()
}

/// One simulated record through the loop, and its table of errors.
fn compare(profile: &str) -> Result<(), Error> {
    let sim = Simulation::from_preset(Profile::named(profile)?, "3dm-10a", FS, SECONDS, 3, 7)?;
    let out = simulate(&sim)?;
    let rows = |axes: &[Vec<f64>]| -> Vec<[f64; 3]> {
        (0..axes[0].len())
            .map(|k| [axes[0][k], axes[1][k], axes[2][k]])
            .collect()
    };
    let (truth, gyro) = (rows(&out.truth_gyro), rows(&out.gyro));

    let integrate = |rates: &[[f64; 3]]| {
        let mut att = Attitude::new();
        rates.iter().for_each(|w| att.update(w));
        att
    };
    let truth_att = integrate(&truth);

    println!("\n{profile}: attitude error against the truth, deg");
    print!("{:>20}", "");
    for t in REPORT_AT {
        print!("{:>9}", format!("{t} s"));
    }
    println!("   rate RMSE, deg/s");
    let report = |label: &str, att: &Attitude, rates: &[[f64; 3]]| {
        print!("{label:>20}");
        for t in REPORT_AT {
            let k = (t * FS) as usize - 1;
            print!("{:9.3}", error_deg(truth_att.history[k], att.history[k]));
        }
        println!("   {:.4}", rate_rmse(rates, &truth));
    };
    report("raw gyro", &integrate(&gyro), &gyro);
    for lag_s in [0.0, 0.1] {
        let (att, rates) = denoised_attitude(&gyro, lag_s)?;
        report(&format!("stream, lag {lag_s} s"), &att, &rates);
    }
    Ok(())
}

fn main() -> Result<(), Error> {
    println!("{SECONDS} s, 3 axes of 3dm-10a gyros at {FS} Hz, default stream settings");
    compare("swing")?;
    compare("vehicle")
}
