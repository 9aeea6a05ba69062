//! Where the streaming denoiser's time goes, one axis, default settings: the
//! whole stream over 10 minutes (refits included), as in the `stream` bench,
//! beside its parts timed alone: the per-sample filter and fixed-lag sum (a
//! stretch of pushes with no fit or take-over in it), the fits
//! (`fit_ar_plus_noise` on each refit's window) and the take-overs (steady
//! state, lag weights and a filter run over the window). Simulated swing,
//! `3dm-10a` gyros.
//! `cargo run --release -p iemd-benches --example stream_parts [FS]` (100 and
//! 1000 Hz without FS).

use std::hint::black_box;
use std::time::Instant;

use iemd_core::kalman::fit_ar_plus_noise;
use iemd_core::simulate::{Profile, Simulation, simulate};
use iemd_core::{Config, Stream};

const WARM_S: f64 = 60.0;
const MEASURED_S: f64 = 600.0;

/// A stream pushed `warm`, then the seconds taken by pushing `rows`.
fn push_time(cfg: &Config, fs: f64, warm: &[f64], rows: &[f64]) -> (f64, u64) {
    let mut s = Stream::new(1, fs, cfg).unwrap();
    for v in warm {
        s.push(std::slice::from_ref(v)).unwrap();
    }
    let before = s.refits(0);
    let t0 = Instant::now();
    let mut acc = 0.0;
    for v in rows {
        if let Some(out) = s.push(black_box(std::slice::from_ref(v))).unwrap() {
            acc += out[0];
        }
    }
    black_box(acc);
    (t0.elapsed().as_secs_f64(), s.refits(0) - before)
}

fn main() {
    let rates: Vec<f64> = match std::env::args().nth(1) {
        Some(a) => vec![a.parse().expect("FS, Hz")],
        None => vec![100.0, 1000.0],
    };
    for fs in rates {
        let profile = Profile::named("swing").unwrap();
        let sim =
            Simulation::from_preset(profile, "3dm-10a", fs, WARM_S + MEASURED_S, 1, 3).unwrap();
        let y = simulate(&sim).unwrap().gyro.remove(0);
        let at = |s: f64| (s * fs) as usize;
        let (warm, rows) = y.split_at(at(WARM_S));
        let n = rows.len() as f64;
        for lag in [0.0, 0.25] {
            let mut cfg = Config::default();
            cfg.stream.lag = lag;
            let sc = cfg.stream.clone();
            let (total, refits) = push_time(&cfg, fs, warm, rows);

            // Per sample: warm-up = window and no refit_every step, so fits
            // at 30, 60, 120, 240 s; time the pushes of 125..235 s (best of 3).
            let mut alone = cfg.clone();
            alone.stream.warmup = sc.window;
            alone.stream.refit_every = 1e6;
            let stretch = &y[at(125.0)..at(235.0)];
            let per_sample = (0..3)
                .map(|_| {
                    let (t, k) = push_time(&alone, fs, &y[..at(125.0)], stretch);
                    assert_eq!(k, 0);
                    t / stretch.len() as f64
                })
                .fold(f64::INFINITY, f64::min);

            // Each fit of the measured part, on the stream's schedule: at
            // warmup, 2, 4, ... x warmup, then every refit_every.
            let (window, every) = (at(sc.window), at(sc.refit_every) as u64);
            let lag_n = (lag * fs).round() as usize;
            let (mut fit_s, mut take_s, mut fits) = (0.0, 0.0, 0);
            let mut orders = Vec::new();
            let mut next = at(sc.warmup) as u64;
            while next as usize <= y.len() {
                let end = next as usize;
                next += next.min(every);
                if end <= warm.len() {
                    continue;
                }
                let w = &y[end.saturating_sub(window)..end];
                let t0 = Instant::now();
                let fit = fit_ar_plus_noise(w, 1, cfg.denoise.ar_max_order, sc.fit_samples);
                fit_s += t0.elapsed().as_secs_f64();
                let fit = fit.unwrap();
                let t0 = Instant::now();
                let ss = fit.model.steady_state();
                let weights = ss.lag_weights(lag_n);
                let p = ss.order();
                let (mut xp, mut xf) = (vec![0.0; p], vec![0.0; p]);
                let mut e = 0.0;
                for &v in w {
                    e += ss.step(v - fit.mean, &mut xp, &mut xf);
                }
                black_box((e, weights.len()));
                take_s += t0.elapsed().as_secs_f64();
                fits += 1;
                orders.push(p);
            }
            let samples_s = per_sample * n;
            let rest = total - samples_s - fit_s - take_s;
            let pct = |s: f64| 100.0 * s / total;
            println!(
                "{fs} Hz, lag {lag} s: {n} samples in {total:.3} s = {:.3e} samples/s ({refits} refits)",
                n / total
            );
            println!(
                "  per sample {:.0} ns x {n} = {samples_s:.3} s ({:.0}%, alone {:.3e} samples/s)",
                1e9 * per_sample,
                pct(samples_s),
                1.0 / per_sample
            );
            println!(
                "  fits {fit_s:.3} s ({:.0}%, {:.2} ms each), take-overs {take_s:.3} s ({:.0}%, {:.3} ms each), \
                 rest {rest:.3} s ({:.0}%)",
                pct(fit_s),
                1e3 * fit_s / fits as f64,
                pct(take_s),
                1e3 * take_s / fits as f64,
                pct(rest)
            );
            println!("  {fits} fits timed alone, orders {orders:?}");
        }
    }
}
