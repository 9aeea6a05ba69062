//! The streaming denoiser's memory: no allocation in a push other than the
//! pushes that fit a model or hand over to one, and a heap that does not grow
//! with the stream's length.
//!
//! A counting global allocator (around `std::alloc::System`) counts the
//! allocations and the live bytes of each thread: the test harness runs tests
//! and prints from other threads, and with `refit = inline` a stream does all
//! its work in the thread that pushes. The allocator serves the whole test
//! binary, hence a file of its own.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::Instant;

use iemd_core::config::RefitMode;
use iemd_core::simulate::{Profile, Simulation, simulate};
use iemd_core::{Config, Stream};

struct Counting;

thread_local! {
    /// (allocations, live bytes) of this thread. Const-initialised and without
    /// a destructor, so reading it never allocates.
    static COUNTS: Cell<(u64, i64)> = const { Cell::new((0, 0)) };
}

fn count(allocs: u64, bytes: i64) {
    // try_with: a thread being torn down may still free memory.
    let _ = COUNTS.try_with(|c| {
        let (a, b) = c.get();
        c.set((a + allocs, b + bytes));
    });
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(1, layout.size() as i64);
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count(1, layout.size() as i64);
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        count(0, -(layout.size() as i64));
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(1, new_size as i64 - layout.size() as i64);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// (allocations, live bytes) of this thread so far.
fn counts() -> (u64, i64) {
    COUNTS.with(|c| c.get())
}

/// Sample counts at which a stream fits a model (module doc of
/// `iemd_core::stream`): the warm-up, then doubling until the step is
/// `refit_every`, then every `refit_every`; up to `upto`.
fn fit_counts(warmup: u64, every: u64, upto: u64) -> Vec<u64> {
    let mut out = Vec::new();
    let mut next = warmup;
    while next <= upto {
        out.push(next);
        next += next.min(every);
    }
    out
}

fn config(lag: f64, window: f64, refit_every: f64, mode: RefitMode) -> Config {
    let mut c = Config::default();
    c.stream.lag = lag;
    c.stream.window = window;
    c.stream.refit_every = refit_every;
    c.stream.warmup = 1.0;
    c.stream.handover = 0.5;
    c.stream.blend = 0.25;
    c.stream.refit = mode;
    c
}

/// Every push of a 3-axis swing allocates nothing, from the first, except
/// the pushes that start a fit and those where a model takes over, which do
/// (so the counter is seen to work); `push_block` between them neither.
#[test]
fn no_allocation_between_refits() {
    let fs = 1000.0;
    let seconds = 30.0;
    let sim = Simulation::from_preset(
        Profile::named("swing").unwrap(),
        "3dm-10a",
        fs,
        seconds,
        3,
        5,
    )
    .unwrap();
    let g = simulate(&sim).unwrap().gyro;
    let rows: Vec<[f64; 3]> = (0..g[0].len())
        .map(|k| [g[0][k], g[1][k], g[2][k]])
        .collect();
    for mode in [RefitMode::Inline, RefitMode::Thread] {
        for lag in [0.0, 0.1] {
            let cfg = config(lag, 5.0, 5.0, mode);
            let handover = (cfg.stream.handover * fs) as u64;
            let fits = fit_counts(1000, 5000, rows.len() as u64);
            // 1, 2, 4, 8, 13, 18, 23, 28 s.
            assert_eq!(fits.len(), 8);
            let takeovers: Vec<u64> = fits.iter().map(|c| c - 1 + handover).collect();
            let mut s = Stream::new(3, fs, &cfg).unwrap();
            let mut quiet = 0;
            for (t, row) in rows.iter().enumerate() {
                let t = t as u64;
                let refits = s.refits(0);
                let (a0, _) = counts();
                let out = s.push(row).unwrap();
                let (a1, _) = counts();
                assert_eq!(out.is_some(), t >= s.lag() as u64);
                let allocs = a1 - a0;
                let fit = fits.contains(&(t + 1));
                let takeover = takeovers.contains(&t);
                assert_eq!(
                    s.refits(0) > refits,
                    takeover,
                    "{mode:?} lag {lag}: a model takes over at push {t} exactly when the schedule says"
                );
                if fit || takeover {
                    assert!(
                        allocs > 0,
                        "{mode:?} lag {lag}: push {t} fits or takes over"
                    );
                } else {
                    assert_eq!(allocs, 0, "{mode:?} lag {lag}: push {t} allocated");
                    quiet += 1;
                }
            }
            assert!(quiet > rows.len() - 20);

            // A block of rows between two fits: no allocation either.
            let flat: Vec<f64> = rows[13_600..15_600].iter().flatten().copied().collect();
            let mut out = vec![0.0; flat.len()];
            let mut s = Stream::new(3, fs, &cfg).unwrap();
            for row in &rows[..13_600] {
                s.push(row).unwrap();
            }
            let (a0, _) = counts();
            // Rows 13,600..15,599: after the take-over at 13,499 and its
            // blend, before the fit at 18,000.
            let n = s.push_block(&flat, &mut out).unwrap();
            let (a1, _) = counts();
            assert_eq!(n, 2000);
            assert_eq!(a1 - a0, 0, "{mode:?} lag {lag}: push_block allocated");
        }
    }
}

/// Gaussian-ish noise plus a swing, made on the fly (no buffer).
struct Source {
    state: u64,
    k: u64,
    fs: f64,
}

impl Source {
    fn uniform(&mut self) -> f64 {
        self.state = self
            .state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        let t = self.k as f64 / self.fs;
        self.k += 1;
        let g =
            (-2.0 * self.uniform().ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos();
        0.4 * g + 10.0 * (std::f64::consts::TAU * 0.4 * t).sin()
    }
}

/// A long stream (1 axis, 1 kHz, 5 s window, a refit every 5 s) ends with the
/// live heap of its first minute, within the size of one model, however many
/// models came and went; and the stream holds at least its window.
#[test]
fn memory_does_not_grow_with_the_stream() {
    let fs = 1000.0;
    let samples: u64 = 10_000_000;
    let lag = 0.1;
    let mut cfg = config(lag, 5.0, 5.0, RefitMode::Inline);
    // Cheaper fits (the test profile is barely optimised); the memory a model
    // holds does not depend on the fit's length.
    cfg.stream.fit_samples = 1024;
    let fits = fit_counts(1000, 5000, samples);
    // Live bytes just before each fit: one model in use, none pending or fading.
    let mut at_fits: Vec<i64> = Vec::with_capacity(fits.len());
    let started = Instant::now();
    let (_, before) = counts();
    let mut s = Stream::new(1, fs, &cfg).unwrap();
    let (_, built) = counts();
    let window_bytes = 2 * 5000 * std::mem::size_of::<f64>() as i64;
    assert!(
        built - before >= window_bytes,
        "the window is allocated up front"
    );

    let mut src = Source {
        state: 99,
        k: 0,
        fs,
    };
    let mut acc = 0.0;
    let mut next = 0;
    for t in 0..samples {
        if next < fits.len() && t + 1 == fits[next] {
            at_fits.push(counts().1 - before);
            next += 1;
        }
        if let Some(out) = s.push(&[src.next()]).unwrap() {
            acc += out[0];
        }
    }
    assert!(acc.is_finite());
    let end = counts().1 - before;
    let refits = s.refits(0);
    drop(s);
    let dropped = counts().1 - before;

    // A model with its fixed-lag rings (4 x (L + 1) values), weights and
    // state; 8 KiB covers it at L = 100 and order 10.
    let one_model: i64 = 8 * 1024;
    // The first minute's level: after the first fits on a full window.
    let first_minute = at_fits[fits.iter().position(|&c| c >= 60_000).unwrap()];
    let most = *at_fits.iter().max().unwrap();
    eprintln!(
        "{samples} samples, {refits} models, {:.1} s: live {} B after construction, \
         {first_minute} B at 1 min, at most {most} B before a fit, {end} B at the end, \
         {dropped} B after drop",
        started.elapsed().as_secs_f64(),
        built - before,
    );
    assert!(refits as usize >= fits.len() - 1);
    assert!(
        end <= first_minute + one_model,
        "live heap grew from {first_minute} B to {end} B"
    );
    assert!(
        most <= first_minute + one_model,
        "live heap reached {most} B (from {first_minute} B)"
    );
    assert!(
        dropped <= 0,
        "{dropped} B still live after the stream is dropped"
    );
}
