//! Time of the `wavelet` candidate's filter (`iemd_core::denoise::wavelet`)
//! on one axis of a 1 h, 100 Hz swinging-table record (`3dm-10a` noise,
//! seed 1) at a white level of 0.02, best of 5 runs, and a checksum of its
//! output (the same bits before and after a change that claims them).
//! `cargo run --release -p iemd-benches --example wavelet_time [SECONDS]`

use iemd_core::denoise::level::Noise;
use iemd_core::denoise::wavelet;
use iemd_core::{Profile, Simulation, preset, simulate};
use std::time::Instant;

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map_or(3600.0, |s| s.parse().expect("SECONDS"));
    let p = preset("3dm-10a").unwrap();
    let sim = Simulation {
        profile: Profile::Swing {
            amplitude_deg_per_s: 10.0,
            frequency_hz: 0.4,
        },
        gyro: p.gyro,
        accel: p.accel,
        fs: 100.0,
        duration_s: seconds,
        axes: 1,
        seed: 1,
    };
    let x = simulate(&sim).unwrap().gyro.remove(0);
    let noise = Noise {
        sigma: 0.02,
        model: None,
        fs: 100.0,
    };
    let mut best = f64::INFINITY;
    let mut check = 0.0;
    for _ in 0..5 {
        let t = Instant::now();
        let (y, df) = wavelet::filter(&x, &noise, usize::MAX).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        // Position-weighted, so that a reordering would show.
        check = y
            .iter()
            .enumerate()
            .map(|(i, v)| v * (1.0 + (i % 7) as f64))
            .sum::<f64>()
            + df;
    }
    println!(
        "{} samples: wavelet::filter best of 5 {best:.3} s, checksum {check:.17e}",
        x.len()
    );
}
