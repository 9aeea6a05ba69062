//! Prints the IMF count, siftings per IMF and the time of one EMD of 1 h at 100 Hz,
//! by the default rule or, with an argument N, exactly N siftings per IMF.
//! `cargo run --release -p iemd-benches --example emd_profile [N]`

use iemd_core::{EmdConfig, decompose};
use std::time::Instant;

fn main() {
    let n = 360_000;
    let x = iemd_benches::gyro_like(n, 7);
    let mut cfg = EmdConfig::default();
    if let Some(k) = std::env::args().nth(1) {
        cfg.stop = iemd_core::StopRule::Fixed {
            siftings: k.parse().expect("N: a number of siftings"),
        };
    }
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
