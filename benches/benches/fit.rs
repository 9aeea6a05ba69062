//! The dense solves: the least-squares AR fits of orders 1..=p_max (normal equations and
//! one solve per order) on one hour of 100 Hz gyro-like data, and the weighted
//! least-squares Allan noise-coefficient fit (reweighting passes, 5x5 solves) on an
//! octave Allan curve of 1e6 simulated samples (computed once, outside the timing).

use criterion::{Criterion, criterion_group, criterion_main};
use iemd_core::allan::{TauSet, fit_coefficients, oadev};
use iemd_core::model::least_squares;
use iemd_core::simulate::{Profile, Simulation, simulate};

use iemd_benches::gyro_like as signal;

fn bench(c: &mut Criterion) {
    let x = signal(360_000, 3);
    let mut g = c.benchmark_group("fit");
    g.sample_size(20);
    for pmax in [10, 40] {
        g.bench_function(format!("ar_least_squares_1h_p{pmax}"), |b| {
            b.iter(|| least_squares(&x, pmax))
        });
    }
    let fs = 100.0;
    let sim = Simulation::from_preset(Profile::Static, "3dm-10a", fs, 1e6 / fs, 1, 1).unwrap();
    let y = simulate(&sim).unwrap().gyro.remove(0);
    let av = oadev(&y, fs, &TauSet::Octave).unwrap();
    g.bench_function("allan_fit_coefficients_octave", |b| {
        b.iter(|| fit_coefficients(&av).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
