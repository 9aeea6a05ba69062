//! Prints the IMF count, siftings per IMF and the time of one EMD of 1 h at 100 Hz.
//! `cargo run --release -p iemd-benches --example emd_profile`

use iemd_core::{EmdConfig, decompose};
use std::time::Instant;

fn main() {
    let n = 360_000;
    let mut s = 7u64;
    let mut uniform = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / 100.0;
            let g = (-2.0 * uniform().ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos();
            0.5 * g + 8.0 * (std::f64::consts::TAU * 0.4 * t).sin() + 1e-4 * t
        })
        .collect();
    let cfg = EmdConfig::default();
    let t0 = Instant::now();
    let d = decompose(&x, &cfg).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let total: usize = d.diagnostics.iter().map(|g| g.siftings + 1).sum();
    println!(
        "{} IMFs, {} passes, {:.3} s, {:.2} ms/pass",
        d.n_imfs(),
        total,
        dt,
        1e3 * dt / total as f64
    );
    for (i, g) in d.diagnostics.iter().enumerate() {
        println!("IMF {:2}: {:?}", i + 1, g);
    }
}
