//! Time of each stage of the `iemd` pipeline on one axis of a 1 h, 100 Hz
//! swinging-table record (`3dm-10a` noise, seed 1), and of each scheme.
//! `cargo run --release -p iemd-benches --example pipeline_stages [SECONDS] [RUNS]`
//!
//! With RUNS, only the default denoiser runs, that many times and untimed: a
//! target for profilers, e.g. `valgrind --tool=callgrind
//! target/release/examples/pipeline_stages 3600 1`.

use iemd_core::kalman::fit_ar_plus_noise;
use iemd_core::{Config, Scheme, decompose, denoise};
use std::time::Instant;

/// CPU time of the process (user + system), s, from /proc (Linux; 0 elsewhere):
/// on a busy machine it is steadier than the wall time for the single-threaded stages.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit_once(')')?.1.split_whitespace().collect::<Vec<_>>();
            let ticks: f64 =
                rest.get(11)?.parse::<f64>().ok()? + rest.get(12)?.parse::<f64>().ok()?;
            Some(ticks / 100.0)
        })
        .unwrap_or(0.0)
}

fn time<T>(label: &str, f: impl FnOnce() -> T) -> T {
    let (t0, c0) = (Instant::now(), cpu_seconds());
    let v = f();
    println!(
        "{label:32} {:8.3} s wall {:8.2} s CPU",
        t0.elapsed().as_secs_f64(),
        cpu_seconds() - c0
    );
    v
}

fn main() {
    let seconds: f64 = std::env::args()
        .nth(1)
        .map_or(3600.0, |s| s.parse().expect("SECONDS"));
    let x = iemd_benches::swing_gyros_seeded(100.0, seconds, 1, 1).remove(0);
    let even: Vec<f64> = x.iter().step_by(2).copied().collect();
    let cfg = Config::default();
    if let Some(runs) = std::env::args().nth(2) {
        for _ in 0..runs.parse::<usize>().expect("RUNS") {
            std::hint::black_box(denoise(&x, 100.0, &cfg).unwrap());
        }
        return;
    }
    println!("{} samples", x.len());
    let d = time("EMD, record", || decompose(&x, &cfg.emd).unwrap());
    let passes: usize = d.diagnostics.iter().map(|g| g.siftings + 1).sum();
    println!("  {} IMFs, {passes} passes", d.n_imfs());
    time("EMD, even half", || decompose(&even, &cfg.emd).unwrap());
    time("screening", || {
        iemd_core::screen::screen(&x, &d.imfs, &cfg.screen)
    });
    let ml = cfg.denoise.ml_max_samples;
    time("AR + noise ML fit, record", || {
        fit_ar_plus_noise(&x, 1, cfg.denoise.ar_max_order, ml)
    });
    time("AR + noise ML fit, even half", || {
        fit_ar_plus_noise(&even, 1, cfg.denoise.ar_max_order, ml)
    });
    for scheme in [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar] {
        let mut c = cfg.clone();
        c.denoise.scheme = scheme;
        let r = time(&format!("denoise, scheme {scheme:?}"), || {
            denoise(&x, 100.0, &c).unwrap()
        });
        if let Some(ch) = r.report.chosen {
            println!("  chose {ch}");
        }
    }
}
