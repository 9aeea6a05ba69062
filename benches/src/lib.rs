//! Signals shared by the benchmarks in `benches/` and the profiling examples
//! in `examples/`.

/// Uniform numbers in (0, 1) from a 64-bit LCG (Knuth's MMIX constants), the
/// top 53 bits of each state: the same sequence on every platform.
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
}

/// Deterministic gyro-like test signal at 100 Hz: white noise of 0.5 (Box-Muller
/// on [`uniform`]), an 8 deg/s swing at 0.4 Hz and a drift of 1e-4 per s.
pub fn gyro_like(n: usize, seed: u64) -> Vec<f64> {
    let mut u = uniform(seed);
    (0..n)
        .map(|i| {
            let t = i as f64 / 100.0;
            let g = (-2.0 * u().ln()).sqrt() * (std::f64::consts::TAU * u()).cos();
            0.5 * g + 8.0 * (std::f64::consts::TAU * 0.4 * t).sin() + 1e-4 * t
        })
        .collect()
}

/// The simulated swing the stream bench and `stream_profile` push: `axes`
/// gyros of the `3dm-10a` preset (seed 3) at `fs` Hz over `seconds`, one
/// vector per axis.
pub fn swing_gyros(fs: f64, seconds: f64, axes: usize) -> Vec<Vec<f64>> {
    swing_gyros_seeded(fs, seconds, axes, 3)
}

/// [`swing_gyros`] with the noise's `seed` (the swinging table of 10 deg/s
/// at 0.4 Hz, `3dm-10a` noise).
pub fn swing_gyros_seeded(fs: f64, seconds: f64, axes: usize, seed: u64) -> Vec<Vec<f64>> {
    use iemd_core::simulate::{Profile, Simulation, simulate};
    let profile = Profile::named("swing").expect("a built-in profile");
    let sim = Simulation::from_preset(profile, "3dm-10a", fs, seconds, axes, seed)
        .expect("valid simulation settings");
    simulate(&sim).expect("the simulation runs").gyro
}
