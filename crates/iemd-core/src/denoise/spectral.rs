//! Candidate `spectral`: a gated Wiener estimator on the whole signal, with
//! EMD (or the user's model) supplying the noise density N(f).
//!
//! The record x_0..x_{n-1} is extended half-sample symmetrically to 2n
//! samples (x, reversed x), so the ends join without a jump (a ramp or a
//! slow sweep leaks no 1/f tail over the spectrum), and transformed: its
//! bins X_k, k = 0..n, are 2 e^{i pi k / 2n} C_k with C_k the DCT-II of x.
//! For white noise of variance sigma^2 the C_k are independent, so
//! I_k = |X_k|^2 / 2n has mean sigma^2 and 1 degree of freedom.
//!
//! * Smoothed periodogram P_k = mean of I over the m = 2h + 1 bins
//!   k - h..k + h (fewer at the ends): under noise alone P_k / N(f_k) ~
//!   chi^2_m / m, f_k = k fs / 2n.
//! * Gate: a bin passes only when P_k > t N(f_k), t the upper alpha / M_k
//!   quantile of chi^2_m / m (alpha = [`ALPHA`]), M_k the number of bins in
//!   k's octave [2^j, 2^{j+1}): a Bonferroni bound per octave, so chance
//!   passes a bin of a given octave with probability about alpha. Per octave
//!   rather than over all n bins because a chance pass costs one bin's noise
//!   (sigma^2 / n) while a missed bin of motion costs its whole power: the
//!   few low-frequency bins, where slow motion lives, get a margin of a few
//!   times N instead of the ~8 times that n bins would need, and the many
//!   high-frequency bins, where chance peaks would be many, keep it.
//! * Gain g_k = 1 - N(f_k) / P_k on a passing bin (Wiener, on the smoothed
//!   power), 0 elsewhere; the mean (k = 0) is kept. y = inverse of g X,
//!   first n samples.
//!
//! With a noise model N(f) holds the drift PSD, which is infinite at f -> 0:
//! the slow wander a static record shows is then noise, not signal, and a
//! still record comes out near its mean. Why on the whole signal: a strong
//! tone is spread by EMD over several IMFs whose artefacts cancel in the sum;
//! per-IMF processing breaks the cancellation, a whole-signal gain does not.
//! Two widths h are candidates: narrow (tones, a few bins) and wide
//! (broadband motion, whose per-bin SNR is low but whose smoothed power is
//! steady). Cost: two real FFTs of 2n samples, O(n log n), and O(n) for the
//! gate.
//!
//! Ends, measured and not kept: the symmetric extension has no jump but a
//! kink wherever the motion has a slope at an end (a swing ends mid-cycle),
//! and the kink spreads the motion's power with amplitudes falling only as
//! 1/f^2: on a 10 deg/s 0.4 Hz swing of 60,000 samples its bins exceed the
//! white level up to 2 Hz, so they pass with their noise (0.063 deg/s left
//! in white noise of sd 0.3). Continuing each end first by the forecast of
//! a BIC-ordered AR model of its last samples, tapered to a level, removed
//! that (0.021), and on the 3dm-10a records of `benches/quality.py` (3
//! seeds, the true white level) took the gate's error on the swings from
//! 0.083 to 0.054 deg/s and on two tones from 0.085 to 0.074.
//! But the choice then took the gate over `ar_rts` on every swing: both
//! risks see the sensor's slow wander as motion, the continued gate follows
//! it, and `ar_rts` (whose AR model of the swing leaves the wander out) is
//! the closer to the motion alone. Blind, the swings went from 1.00 to 1.15
//! times the best peer and the real-noise swings from 0.97 to 1.39 (worst
//! record 1.74); with a noise model, the 3dm-10a swing from 1.00 to 0.89 and
//! the real-noise swing from 0.97 to 1.13. So the ends stay as they are.
//!
//! Lengths: where 2n is not a 5-smooth number (a record of 359,999 samples:
//! 2 x 599 x 601), the FFT of 2n samples falls back to Bluestein's
//! algorithm, several times slower and with twiddle tables of several times
//! its size (measured: a default denoise of 359,999 samples took 2.35 s of
//! CPU against 1.39 s for 360,000). So the record is first extended to n' =
//! `extended_len(n)` >= n samples, the least with 2n' 5-smooth (n' - n is
//! a fraction of a percent of n beyond a few thousand samples), by its
//! mirror image about its last sample (x_{n-2}, x_{n-3}, ..: no jump and no
//! kink in the slope), and everything above runs on the extended record,
//! the output cut back to its first n samples; the degrees of freedom, a
//! trace over the n' bins, are scaled by n / n'. Where 2n is 5-smooth
//! already nothing changes.

use crate::fft::Plans;
use rustfft::num_complex::Complex;

use super::level::Noise;

/// Family-wise probability that chance noise passes the gate anywhere.
pub const ALPHA: f64 = 0.05;

/// Upper `alpha / tests` quantile of chi^2_m / m.
pub(crate) fn gate_threshold(m: f64, tests: usize) -> f64 {
    let p = (ALPHA / tests.max(1) as f64).min(0.5);
    crate::allan::chi2_quantile(1.0 - p, m) / m
}

/// Bins in the octave [2^j, 2^{j+1}) that holds bin k >= 1.
pub(crate) fn octave_size(k: usize) -> usize {
    1 << k.max(1).ilog2()
}

/// [`gate_threshold`] for (dof, tests), computed once per pair in use. The
/// gates ask bin after bin, and neighbouring bins share the pair (an octave
/// shares its number of tests), so the last pair is answered before the map
/// is looked up: the hashing of a lookup per bin had been 38% of the
/// whole-signal gate's instructions.
#[derive(Default)]
pub(crate) struct Thresholds {
    known: std::collections::HashMap<(u64, usize), f64>,
    last: Option<((u64, usize), f64)>,
}

impl Thresholds {
    pub fn get(&mut self, m: usize, tests: usize) -> f64 {
        self.get_f(m as f64, tests)
    }

    pub fn get_f(&mut self, m: f64, tests: usize) -> f64 {
        let key = (m.to_bits(), tests);
        if let Some((k, v)) = self.last
            && k == key
        {
            return v;
        }
        let v = *self
            .known
            .entry(key)
            .or_insert_with(|| gate_threshold(m, tests));
        self.last = Some((key, v));
        v
    }
}

/// The length n' >= n to which a series of n samples is extended before the
/// transform of its symmetric extension: the least with 2n' 5-smooth
/// (module doc, "Lengths").
pub(crate) fn extended_len(n: usize) -> usize {
    crate::fft::fft_len(2 * n) / 2
}

/// The spectrum (bins 0..=n') of the half-sample symmetric extension (z,
/// reversed z) of z = `x` extended to n' = [`extended_len`](n) samples by its
/// mirror image about its last sample, by a real FFT of length 2n', and a
/// buffer of that length for the inverse transform.
pub(crate) fn symmetric_spectrum(x: &[f64], plans: &Plans) -> (Vec<f64>, Vec<Complex<f64>>) {
    let n = x.len();
    let ne = extended_len(n);
    let fwd = plans.forward(2 * ne);
    // n' - n < n - 1 for every n >= 2 (a 5-smooth number lies in [m, 2m)).
    let mirror = (0..ne - n).map(|j| x[n.saturating_sub(2 + j)]);
    // (z, reversed z) with z = (x, mirror), written once.
    let mut buf: Vec<f64> = x
        .iter()
        .copied()
        .chain(mirror.clone())
        .chain(mirror.rev())
        .chain(x.iter().rev().copied())
        .collect();
    let mut spec = fwd.make_output_vec();
    fwd.process(&mut buf, &mut spec)
        .expect("buffer lengths match the plan");
    (buf, spec)
}

/// The gated estimate of `x` (sampled at `noise.fs`) with smoothing
/// half-width `h` bins, and its degrees of freedom sum_k g_k over the DCT
/// bins k = 0..n-1 (the trace of the gain applied as fixed: the operator is
/// the DCT-II, the gains, the inverse DCT; for a record extended to n' > n
/// samples first, the sum over its n' bins times n / n': module doc,
/// "Lengths").
pub fn gate(x: &[f64], noise: &Noise, h: usize, plans: &Plans) -> (Vec<f64>, f64) {
    gate_levels(x, &[(h, *noise)], plans)
        .pop()
        .expect("one output per level")
}

/// [`gate`] at each of several (half-width, noise level) pairs, with one
/// forward transform and one running sum of the periodogram for all of them:
/// output i is what [`gate`] gives at `gates[i]`, bit for bit.
pub fn gate_levels(x: &[f64], gates: &[(usize, Noise)], plans: &Plans) -> Vec<(Vec<f64>, f64)> {
    let n_out = x.len();
    let (mut buf, spec) = symmetric_spectrum(x, plans);
    // The bins of the extended record (n' >= n samples: module doc).
    let l = buf.len();
    let n = l / 2;
    let inv = plans.inverse(l);
    // Bin n is exactly zero for the symmetric extension: the bins tested are 1..n-1.
    let mut thresholds = Thresholds::default();
    // Running sum of the periodogram |X_k|^2 / 2n, for means over the window
    // [k - h, k + h] within 1..=n-1.
    let mut prefix = vec![0.0; spec.len() + 1];
    for (i, c) in spec.iter().enumerate() {
        prefix[i + 1] = prefix[i] + c.norm_sqr() / l as f64;
    }
    let mut outs = Vec::with_capacity(gates.len());
    let mut spec = Some(spec);
    for (level, &(h, ref noise)) in gates.iter().enumerate() {
        // The last level gates the spectrum itself, the others a copy (the
        // inverse transform uses its input as scratch).
        let last_level = level + 1 == gates.len();
        let mut out = if last_level {
            spec.take().expect("taken at the last level only")
        } else {
            spec.clone().expect("taken at the last level only")
        };
        let mut df = 1.0;
        for k in 1..out.len() {
            let g = if k < n {
                let a = k.saturating_sub(h).max(1);
                let b = (k + h).min(n - 1);
                let m = b + 1 - a;
                let p = (prefix[b + 1] - prefix[a]) / m as f64;
                let nf = noise.density(k as f64 * noise.fs / l as f64, noise.fs / l as f64);
                if p > thresholds.get(m, octave_size(k)) * nf {
                    1.0 - nf / p
                } else {
                    0.0
                }
            } else {
                0.0
            };
            df += g;
            out[k] *= g;
        }
        // realfft's inverse needs real DC and Nyquist bins; the gain is real.
        out[0].im = 0.0;
        if let Some(last) = out.last_mut() {
            *last = Complex::new(last.re, 0.0);
        }
        let mut y = if last_level {
            std::mem::take(&mut buf)
        } else {
            vec![0.0; l]
        };
        inv.process(&mut out, &mut y)
            .expect("buffer lengths match the plan");
        let scale = 1.0 / l as f64;
        y.truncate(n_out);
        if n != n_out {
            df *= n_out as f64 / n as f64;
        }
        // The extension's half is not kept with the output.
        y.shrink_to_fit();
        y.iter_mut().for_each(|v| *v *= scale);
        outs.push((y, df));
    }
    outs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_are_extended_to_the_least_length_of_a_fast_transform() {
        for n in [2, 3, 7, 509, 512, 19_997, 30_000, 179_999, 359_999, 360_000] {
            let ne = extended_len(n);
            assert!(ne >= n && ne < 2 * n, "n {n}: {ne}");
            assert_eq!(crate::fft::fft_len(2 * ne), 2 * ne, "n {n}: {ne}");
            // No shorter extension is fast.
            assert!(
                (n..ne).all(|m| crate::fft::fft_len(2 * m) != 2 * m),
                "n {n}"
            );
        }
        assert_eq!(extended_len(360_000), 360_000);
        assert_eq!(extended_len(359_999), 360_000);
    }

    #[test]
    fn the_extension_is_the_mirror_image_about_the_last_sample() {
        let x: Vec<f64> = (0..509).map(|i| (i as f64 * 0.01).sin()).collect();
        let (buf, spec) = symmetric_spectrum(&x, &Plans::new());
        assert_eq!(buf.len(), 2 * extended_len(509));
        assert_eq!(spec.len(), extended_len(509) + 1);
        // The transform's input is consumed; the extension is checked on a
        // fresh copy of what was transformed: its inverse.
        let inv = Plans::new().inverse(buf.len());
        let (mut s, mut z) = (spec.clone(), vec![0.0; buf.len()]);
        inv.process(&mut s, &mut z).unwrap();
        let l = z.len() as f64;
        let z: Vec<f64> = z.iter().map(|v| v / l).collect();
        for (i, want) in x.iter().chain([x[507], x[506], x[505]].iter()).enumerate() {
            assert!((z[i] - want).abs() < 1e-12, "i {i}: {} vs {want}", z[i]);
            assert!((z[z.len() - 1 - i] - want).abs() < 1e-12, "mirror of {i}");
        }
    }
}
