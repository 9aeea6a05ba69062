//! EMD of one hour of 100 Hz gyro-like data (360,000 samples), one axis and three.

use criterion::{Criterion, criterion_group, criterion_main};
use iemd_core::{EmdConfig, decompose, decompose_axes};

/// Deterministic gyro-like test signal: white noise, a slow swing and a drift.
fn signal(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    let mut uniform = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    (0..n)
        .map(|i| {
            let t = i as f64 / 100.0;
            let g = (-2.0 * uniform().ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos();
            0.5 * g + 8.0 * (std::f64::consts::TAU * 0.4 * t).sin() + 1e-4 * t
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let n = 360_000;
    let axes: Vec<Vec<f64>> = (0..3).map(|k| signal(n, 7 + k)).collect();
    let cfg = EmdConfig::default();
    let mut g = c.benchmark_group("emd_1h_100hz");
    g.sample_size(10);
    g.bench_function("one_axis", |b| {
        b.iter(|| decompose(&axes[0], &cfg).unwrap())
    });
    let refs: Vec<&[f64]> = axes.iter().map(|v| v.as_slice()).collect();
    g.bench_function("three_axes", |b| {
        b.iter(|| decompose_axes(&refs, &cfg).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
