//! EMD of one hour of 100 Hz gyro-like data (360,000 samples), one axis and three.

use criterion::{Criterion, criterion_group, criterion_main};
use iemd_core::{EmdConfig, decompose, decompose_axes};

use iemd_benches::gyro_like as signal;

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
