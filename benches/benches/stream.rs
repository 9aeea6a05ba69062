//! Throughput of the streaming denoiser (`iemd_core::stream`) on one core,
//! refits included: default settings (a fit every 30 s after the first, inline),
//! 1 and 3 axes at 100 Hz and 1 kHz, lag 0 and 0.25 s. Each measurement pushes
//! 10 minutes of a simulated swing (`3dm-10a` gyros) one sample at a time into
//! a stream already past its first model (the first minute, untimed), so it
//! holds 20 refits per axis. Throughput is in axis-samples: rows x axes.
//! Target: at least 1e6 samples per second per axis.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use iemd_core::{Config, Stream};

const WARM_S: f64 = 60.0;
const MEASURED_S: f64 = 600.0;

/// Rows of `axes` values, row-major, WARM_S + MEASURED_S seconds at `fs`.
fn record(fs: f64, axes: usize) -> Vec<f64> {
    let g = iemd_benches::swing_gyros(fs, WARM_S + MEASURED_S, axes);
    (0..g[0].len())
        .flat_map(|k| g.iter().map(move |a| a[k]))
        .collect()
}

fn bench(c: &mut Criterion) {
    for fs in [100.0, 1000.0] {
        let data3 = record(fs, 3);
        let data1: Vec<f64> = data3.iter().step_by(3).copied().collect();
        let warm_rows = (WARM_S * fs) as usize;
        let mut g = c.benchmark_group(format!("stream_{}hz_10min", fs as u32));
        g.sample_size(10)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(5));
        for (axes, data) in [(1, &data1), (3, &data3)] {
            let (warm, measured) = data.split_at(warm_rows * axes);
            g.throughput(Throughput::Elements(measured.len() as u64));
            for lag in [0.0, 0.25] {
                let mut cfg = Config::default();
                cfg.stream.lag = lag;
                let warmed = || {
                    let mut s = Stream::new(axes, fs, &cfg).unwrap();
                    for row in warm.chunks_exact(axes) {
                        s.push(row).unwrap();
                    }
                    assert!(s.refits(0) > 0);
                    s
                };
                g.bench_function(format!("{axes}_axes_lag_{lag}s"), |b| {
                    b.iter_batched(
                        warmed,
                        |mut s| {
                            let mut acc = 0.0;
                            for row in measured.chunks_exact(axes) {
                                if let Some(out) = s.push(black_box(row)).unwrap() {
                                    acc += out[0];
                                }
                            }
                            black_box(acc);
                            s
                        },
                        BatchSize::PerIteration,
                    )
                });
            }
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
