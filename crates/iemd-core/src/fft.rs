//! FFT plans shared by the stages of one denoising call.
//!
//! A plan of length n (realfft over rustfft) holds its twiddle factors,
//! about n / 2 complex values computed by sine and cosine: planning a
//! record-length transform costs about as much as running it a few times.
//! The candidates of one call use a handful of lengths (the record's
//! symmetric extension 2N, its halves' N, the short-time windows), from two
//! threads, so one planner behind a lock serves them all: a length is
//! planned once per call (under callgrind, a default denoise of a 1 h
//! record spent 0.55e9 instructions, 7%, planning the same lengths in the
//! five planners it held). The lock is held only while a plan is looked up
//! or made; transforms run outside it. Plans live as long as the `Plans`
//! value, so a long-lived process keeps none between calls.

use std::sync::{Arc, Mutex};

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

/// A planner for real FFTs that threads share ([`Plans::forward`],
/// [`Plans::inverse`]).
#[derive(Default)]
pub struct Plans {
    planner: Mutex<RealFftPlanner<f64>>,
}

impl Plans {
    pub fn new() -> Self {
        Self::default()
    }

    fn planner(&self) -> std::sync::MutexGuard<'_, RealFftPlanner<f64>> {
        // A panic while planning leaves the planner's caches as they were.
        self.planner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The forward real FFT of length `n`.
    pub fn forward(&self, n: usize) -> Arc<dyn RealToComplex<f64>> {
        self.planner().plan_fft_forward(n)
    }

    /// The inverse real FFT of length `n` (unnormalised).
    pub fn inverse(&self, n: usize) -> Arc<dyn ComplexToReal<f64>> {
        self.planner().plan_fft_inverse(n)
    }
}

/// The smallest even 5-smooth number (2^a 3^b 5^c, a >= 1) >= `min`: a length
/// that the FFT handles at full speed.
pub(crate) fn fft_len(min: usize) -> usize {
    let mut l = min.max(2);
    l += l % 2;
    loop {
        let mut r = l / 2;
        for f in [2, 3, 5] {
            while r.is_multiple_of(f) {
                r /= f;
            }
        }
        if r == 1 {
            return l;
        }
        l += 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fft_lengths_are_even_and_5_smooth() {
        assert_eq!(fft_len(1), 2);
        assert_eq!(fft_len(7), 8);
        assert_eq!(fft_len(719_999), 720_000);
        assert_eq!(fft_len(23), 24);
        assert_eq!(fft_len(31), 32);
    }
}
