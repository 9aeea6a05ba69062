//! Time of the `wavelet` candidate's filter (`iemd_core::denoise::wavelet`)
//! on one axis of a 1 h, 100 Hz swinging-table record (`3dm-10a` noise,
//! seed 1), blind at a white level of 0.3 and with the 3dm-10a noise model
//! (N 1.8 deg/sqrt(h), B 108 deg/h), best of 5 runs each, and a checksum of
//! each output (the same bits before and after a change that claims them).
//! `cargo run --release -p iemd-benches --example wavelet_time [SECONDS]`

use iemd_core::denoise::level::Noise;
use iemd_core::denoise::wavelet;
use iemd_core::noise_model::NoiseModel;
use std::time::Instant;

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map_or(3600.0, |s| s.parse().expect("SECONDS"));
    let x = iemd_benches::swing_gyros_seeded(100.0, seconds, 1, 1).remove(0);
    let model = NoiseModel {
        n_deg_per_sqrt_h: 1.8,
        b_deg_per_h: 108.0,
        k_deg_per_h_1p5: 0.0,
        lines: Vec::new(),
    };
    for (label, model) in [("blind", None), ("with the model", Some(&model))] {
        let noise = Noise {
            sigma: model.map_or(0.3, |m| m.white_sigma(100.0)),
            model,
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
            "{} samples, {label}: wavelet::filter best of 5 {best:.3} s, checksum {check:.17e}",
            x.len()
        );
    }
}
