//! Overlapping Allan deviation of 1e7 samples (about 28 h at 100 Hz) at octave taus
//! (23 taus) and at 100 log-spaced taus. Target: under 1 s for the octave set.

use criterion::{Criterion, criterion_group, criterion_main};
use iemd_core::allan::{TauSet, noise_coefficients, oadev};
use iemd_core::simulate::{Profile, Simulation, simulate};

fn bench(c: &mut Criterion) {
    let fs = 100.0;
    let sim = Simulation::from_preset(Profile::Static, "3dm-10a", fs, 1e7 / fs, 1, 1).unwrap();
    let y = simulate(&sim).unwrap().gyro.remove(0);
    assert_eq!(y.len(), 10_000_000);
    let mut g = c.benchmark_group("allan_1e7");
    g.sample_size(10);
    g.bench_function("oadev_octave", |b| {
        b.iter(|| oadev(&y, fs, &TauSet::Octave).unwrap())
    });
    g.bench_function("oadev_log100", |b| {
        b.iter(|| oadev(&y, fs, &TauSet::Log(100)).unwrap())
    });
    g.bench_function("noise_coefficients_octave", |b| {
        b.iter(|| noise_coefficients(&y, fs, &TauSet::Octave).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
