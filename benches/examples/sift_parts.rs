//! Times the parts of one sifting pass at 360,000 samples.
use iemd_core::emd::{
    extrema::Extrema,
    spline::{PAD, SplineScratch},
};
use std::time::Instant;

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .map_or(360_000, |a| a.parse().unwrap());
    let mut uniform = iemd_benches::uniform(7);
    for period in [3.0f64, 40.0, 1000.0] {
        let x: Vec<f64> = (0..n)
            .map(|i| (i as f64 * std::f64::consts::TAU / period).sin() + 0.3 * (uniform() - 0.5))
            .collect();
        let mut e = Extrema::default();
        let reps = 50;
        let t0 = Instant::now();
        for _ in 0..reps {
            e.scan(&x);
        }
        let t_scan = t0.elapsed().as_secs_f64() / reps as f64;
        let kt: Vec<i64> = e.maxima().to_vec();
        let ky: Vec<f64> = kt.iter().map(|&i| x[i as usize]).collect();
        let mut sp = SplineScratch::default();
        let t0 = Instant::now();
        for _ in 0..reps {
            sp.fit(&kt, &ky);
        }
        let t_fit = t0.elapsed().as_secs_f64() / reps as f64;
        let mut out = vec![0.0; n + PAD];
        let t0 = Instant::now();
        for _ in 0..reps {
            sp.eval_padded(&kt, &ky, &mut out, n);
        }
        let t_eval = t0.elapsed().as_secs_f64() / reps as f64;
        let mut h = x.clone();
        let m = vec![1e-9; n];
        let t0 = Instant::now();
        for _ in 0..reps {
            e.subtract_and_scan(&mut h, &m);
        }
        let t_ss = t0.elapsed().as_secs_f64() / reps as f64;
        println!(
            "period {period}: {} maxima; scan {:.3} ms, fit {:.3} ms, eval {:.3} ms, subtract+scan {:.3} ms",
            kt.len(),
            t_scan * 1e3,
            t_fit * 1e3,
            t_eval * 1e3,
            t_ss * 1e3
        );
    }
}
