//! Denoised gyros on real recordings (../shared/data; skipped when absent), through
//! the library as a user would call it: each gyro axis denoised over the whole
//! record by `iemd_core::denoise`, then the attitude integrated from the gyros alone
//! (`iemd_core::ins::attitude_step`, coning-corrected, on the recorded time stamps).
//! `cargo test -p iemd-tests --test real_recordings -- --nocapture` prints the figures.

mod common;

use std::path::Path;

use iemd_core::ins::{UnitQuaternion, attitude_step};
use iemd_core::{Config, Scheme, denoise};

const SCHEMES: [(&str, Option<Scheme>); 5] = [
    ("raw", None),
    ("ar", Some(Scheme::Ar)),
    ("emd", Some(Scheme::Emd)),
    ("paper", Some(Scheme::Paper)),
    ("iemd", Some(Scheme::Iemd)),
];

/// (header, rows) of a numeric CSV.
fn read(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|f| f.trim().parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    (head, rows)
}

fn denoised(x: &[f64], fs: f64, scheme: Option<Scheme>) -> Vec<f64> {
    match scheme {
        None => x.to_vec(),
        Some(s) => {
            let mut cfg = Config::default();
            cfg.denoise.scheme = s;
            denoise(x, fs, &cfg).unwrap().denoised
        }
    }
}

/// Rotation angle (deg) between the first and the last attitude integrated from
/// the gyros (deg/s) on the time stamps `t`.
fn attitude_drift_deg(t: &[f64], g: &[Vec<f64>; 3]) -> f64 {
    let mut q = UnitQuaternion::identity();
    for k in 1..t.len() {
        let w = |i: usize| [g[0][i], g[1][i], g[2][i]].map(f64::to_radians);
        q = attitude_step(q, w(k - 1), w(k), t[k] - t[k - 1]);
    }
    q.angle().to_degrees()
}

fn median_dt(t: &[f64]) -> f64 {
    let mut d: Vec<f64> = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

#[test]
fn gait_tracking_attitude_drift_over_each_walk() {
    for name in ["short_walk.csv", "long_walk.csv"] {
        let Some(path) = common::data(&format!("Gait-Tracking/{name}")) else {
            return;
        };
        let (head, rows) = read(&path);
        assert!(head[1].starts_with("Gyroscope X"), "{head:?}");
        let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        let fs = 1.0 / median_dt(&t);
        let raw: [Vec<f64>; 3] = std::array::from_fn(|a| rows.iter().map(|r| r[1 + a]).collect());
        let mut drift = Vec::new();
        for (label, scheme) in SCHEMES {
            let g: [Vec<f64>; 3] = std::array::from_fn(|a| denoised(&raw[a], fs, scheme));
            let d = attitude_drift_deg(&t, &g);
            println!(
                "Gait-Tracking {name}: {:.1} s at {fs:.0} Hz, {label}: attitude drift {d:.3} deg",
                t[t.len() - 1] - t[0]
            );
            assert!(d.is_finite());
            drift.push(d);
        }
        // Denoising removes noise, not the rotation: the integrated attitude of the
        // default stays within 1 degree of the raw one over the walk.
        assert!((drift[4] - drift[0]).abs() < 1.0, "{name}: {drift:?}");
    }
}

#[test]
fn imucal_turns_stay_as_close_to_360_degrees_as_raw() {
    let (Some(csv), Some(list)) = (
        common::data("imucal/example_ferraris_session.csv"),
        common::data("imucal/example_ferraris_session_list.json"),
    ) else {
        return;
    };
    let (head, rows) = read(&csv);
    assert_eq!(&head[1..4], ["gyr_x", "gyr_y", "gyr_z"]);
    let fs = 102.4;
    let sections: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(list).unwrap()).unwrap();
    let raw: [Vec<f64>; 3] = std::array::from_fn(|a| rows.iter().map(|r| r[1 + a]).collect());
    let per_scheme: Vec<[Vec<f64>; 3]> = SCHEMES
        .iter()
        .map(|(_, s)| std::array::from_fn(|a| denoised(&raw[a], fs, *s)))
        .collect();
    for (axis, turn) in ["x_rot", "y_rot", "z_rot"].iter().enumerate() {
        let start = sections[turn]["start"].as_u64().unwrap() as usize;
        let end = sections[turn]["end"].as_u64().unwrap() as usize;
        // The angle about the turn's axis, by the trapezoid rule over the section.
        let angle = |g: &[f64]| -> f64 {
            (start + 1..=end)
                .map(|k| 0.5 * (g[k - 1] + g[k]) / fs)
                .sum::<f64>()
        };
        let raw_angle = angle(&per_scheme[0][axis]);
        let raw_off = (raw_angle.abs() - 360.0).abs();
        for (i, (label, _)) in SCHEMES.iter().enumerate() {
            let a = angle(&per_scheme[i][axis]);
            let off = (a.abs() - 360.0).abs();
            println!(
                "imucal {turn} (samples {start}..{end}), {label}: {a:.4} deg, {off:.4} deg from 360, \
                 {:+.2e} deg against raw",
                off - raw_off
            );
            assert!(a.is_finite());
        }
        // Not further from 360 than raw, up to 1e-3 deg: a tenth of the spread that
        // the record's own noise gives the integral over a turn (sigma sqrt(n) / fs,
        // about 0.05 deg/s x 18 / 102.4 = 9e-3 deg), so a denoiser that moved the
        // turn's angle by its noise would fail. Measured: 6.4e-6 deg further on
        // x_rot.
        let default_off = (angle(&per_scheme[4][axis]).abs() - 360.0).abs();
        assert!(
            default_off <= raw_off + 1e-3,
            "{turn}: iemd {default_off} deg from 360, raw {raw_off}"
        );
    }
}
