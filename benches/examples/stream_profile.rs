//! One stream run to profile: 11 minutes of a simulated swing (`3dm-10a`) at
//! `FS` Hz (default 1000), one axis, pushed one sample at a time at lag `LAG`
//! seconds (default 0), a refit every `REFIT_EVERY` seconds (default the
//! stream's, 30); prints the throughput of the last 10 minutes, the longest
//! single push (with `refit = inline`, a push that runs a fit) and the bits
//! of the outputs' sum (a change that claims the same outputs keeps them).
//! `cargo run --release -p iemd-benches --example stream_profile [FS] [LAG] [REFIT_EVERY]`

use iemd_core::{Config, Stream};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let fs: f64 = args
        .next()
        .map_or(1000.0, |a| a.parse().expect("FS: a number"));
    let lag: f64 = args
        .next()
        .map_or(0.0, |a| a.parse().expect("LAG: a number"));
    let g = iemd_benches::swing_gyros(fs, 660.0, 1).remove(0);
    let mut cfg = Config::default();
    cfg.stream.lag = lag;
    if let Some(r) = args.next() {
        cfg.stream.refit_every = r.parse().expect("REFIT_EVERY: seconds");
    }
    let mut s = Stream::new(1, fs, &cfg).unwrap();
    let warm = (60.0 * fs) as usize;
    for v in &g[..warm] {
        s.push(std::slice::from_ref(v)).unwrap();
    }
    let t0 = Instant::now();
    let mut acc = 0.0;
    let mut longest = 0.0f64;
    for v in &g[warm..] {
        let t = Instant::now();
        if let Some(out) = s.push(std::slice::from_ref(v)).unwrap() {
            acc += out[0];
        }
        longest = longest.max(t.elapsed().as_secs_f64());
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "{} samples in {dt:.3} s: {:.3e} samples/s (refits {}, longest push {:.1} ms, checksum {acc:.6e} bits {:x})",
        g.len() - warm,
        (g.len() - warm) as f64 / dt,
        s.refits(0),
        longest * 1e3,
        acc.to_bits()
    );
}
