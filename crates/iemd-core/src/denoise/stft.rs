//! Candidate `stft`: the gate of [`super::spectral`] in a short-time Fourier
//! frame, for motion whose spectrum changes (drives, bursts, steps, walks).
//!
//! Frames of L samples (periodic Hann window w, sum w^2 = 3L/8), hop L/4
//! (75% overlap), over the record extended by L samples of half-sample
//! symmetric reflection at each end. Per frame t and bin k = 0..L/2:
//! X_{t,k} = FFT(w x)_k; for white noise E|X|^2 = sigma^2 sum w^2, and the
//! noise of bin k is E_k = sum w^2 N(f_k), f_k = k fs / L.
//!
//! * Smoothed power P_{t,k}: mean of |X|^2 over the 3 x 3 cells t-1..t+1,
//!   k-1..k+1 (those that exist). Neighbouring cells are correlated (the
//!   window's overlap in time and its leakage in frequency): the correlation
//!   of |X|^2 between cells (dt, dk) apart is rho^2 = |sum_j w_j w_{j+dt L/4}
//!   e^{-2 pi i dk j / L}|^2 / (sum w^2)^2, computed once per L, and the
//!   smoothed power has nu = 2 M^2 / sum_{a,b} rho^2_ab equivalent degrees of
//!   freedom (M cells; the variance of a mean of correlated exponentials).
//! * Gate: P > t E with t the upper alpha / M_k quantile of chi^2_nu / nu,
//!   M_k = frames x the bins of k's octave (per octave, as in
//!   [`super::spectral`]); gain 1 - E / P there, 0 elsewhere. Bin 0 (each frame's
//!   local mean) is kept: the slow part is the whole-signal candidates' and
//!   the residue's business.
//! * Overlap-add of the inverse transforms, divided by sum_t w(i - t L/4) = 2
//!   (exact for the periodic Hann window at hop L/4), so a gain of 1
//!   everywhere returns x to rounding.
//!
//! Window lengths are candidates of their own ([`WINDOWS`]); the
//! cross-validation picks. Cost: 4 n / L frames of an L-point real FFT each
//! way, O(n log L); memory three frames of spectra.

use crate::fft::Plans;
use rustfft::num_complex::Complex;

use super::level::Noise;
use super::spectral::{Thresholds, octave_size};

/// Window lengths (samples) offered as candidates.
pub const WINDOWS: [usize; 3] = [64, 256, 1024];

fn hann(l: usize) -> Vec<f64> {
    (0..l)
        .map(|j| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * j as f64 / l as f64).cos())
        .collect()
}

/// Equivalent degrees of freedom of the 3 x 3 smoothed power in the interior.
fn smoothed_dof(w: &[f64]) -> f64 {
    let l = w.len();
    let hop = l / 4;
    let s2: f64 = w.iter().map(|v| v * v).sum();
    let rho2 = |dt: usize, dk: i64| -> f64 {
        let mut c = Complex::new(0.0, 0.0);
        for j in 0..l.saturating_sub(dt * hop) {
            let ph = -2.0 * std::f64::consts::PI * dk as f64 * j as f64 / l as f64;
            c += Complex::new(ph.cos(), ph.sin()) * (w[j] * w[j + dt * hop]);
        }
        c.norm_sqr() / (s2 * s2)
    };
    let mut sum = 0.0;
    for dt in -2i64..=2 {
        for dk in -2i64..=2 {
            let pairs = ((3 - dt.abs()) * (3 - dk.abs())) as f64;
            sum += pairs * rho2(dt.unsigned_abs() as usize, dk);
        }
    }
    2.0 * 81.0 / sum
}

/// Index of sample `i` (possibly outside 0..n) in the half-sample symmetric
/// periodic extension of a record of `n` samples.
fn reflect(i: i64, n: i64) -> usize {
    let p = 2 * n;
    let r = i.rem_euclid(p);
    (if r < n { r } else { p - 1 - r }) as usize
}

/// The gated estimate of `x` (at `noise.fs`) with windows of `l` samples;
/// `x` itself when the record is shorter than two windows. Also its degrees
/// of freedom, the trace of the gains applied as fixed: frame t maps its
/// input by IFFT diag(g_t) FFT diag(w), whose diagonal is w_j mean_f g_{t,f}
/// (a circulant's diagonal is the mean of its spectrum, over all L bins), so
/// the trace over the record is sum_t mean_f g_{t,f} sum_j w_j / 2, j over
/// the frame's samples inside the record (the overlap-add divides by 2).
pub fn gate(x: &[f64], noise: &Noise, l: usize, plans: &Plans) -> (Vec<f64>, f64) {
    gate_levels(x, &[*noise], l, plans)
        .pop()
        .expect("one output per level")
}

/// [`gate`] at each of several noise levels, with one forward transform
/// per frame for all of them (the transform and the smoothed power do not
/// depend on the level): output i is what [`gate`] gives at `noises[i]`,
/// bit for bit.
pub fn gate_levels(x: &[f64], noises: &[Noise], l: usize, plans: &Plans) -> Vec<(Vec<f64>, f64)> {
    let n = x.len();
    if n < 2 * l || l < 8 {
        return noises.iter().map(|_| (x.to_vec(), n as f64)).collect();
    }
    let hop = l / 4;
    let pad = l;
    let frames = (n + 2 * pad - l).div_ceil(hop) + 1;
    let padded_len = (frames - 1) * hop + l;
    let xp: Vec<f64> = (0..padded_len)
        .map(|i| x[reflect(i as i64 - pad as i64, n as i64)])
        .collect();
    let w = hann(l);
    let s2: f64 = w.iter().map(|v| v * v).sum();
    let bins = l / 2 + 1;
    let nu = smoothed_dof(&w);
    let mut thresholds = Thresholds::default();
    let t: Vec<f64> = (0..bins)
        .map(|k| thresholds.get_f(nu, frames * octave_size(k)))
        .collect();
    let noise_bins: Vec<Vec<f64>> = noises
        .iter()
        .map(|noise| {
            (0..bins)
                .map(|k| s2 * noise.density(k as f64 * noise.fs / l as f64, noise.fs / l as f64))
                .collect()
        })
        .collect();
    let fwd = plans.forward(l);
    let inv = plans.inverse(l);
    let mut seg = fwd.make_input_vec();
    // Ring of three frames' spectra and band sums: t-1, t, t+1.
    let mut spec: Vec<Vec<Complex<f64>>> = (0..3).map(|_| fwd.make_output_vec()).collect();
    let mut band: Vec<Vec<f64>> = vec![vec![0.0; bins]; 3];
    // Each frame's power summed over the bins k-1..k+1 (those >= 1 that
    // exist), once per frame: the 3 x 3 mean below adds three of these.
    let mut transform = |f: usize, spec: &mut [Complex<f64>], band: &mut [f64]| {
        let s = f * hop;
        seg.iter_mut()
            .zip(&xp[s..s + l])
            .zip(&w)
            .for_each(|((o, &v), &wv)| *o = v * wv);
        fwd.process(&mut seg, spec)
            .expect("buffer lengths match the plan");
        let p = |k: usize| spec[k].norm_sqr();
        for (k, b) in band.iter_mut().enumerate().skip(1) {
            let (ka, kb) = ((k - 1).max(1), (k + 1).min(bins - 1));
            *b = (ka..=kb).map(p).sum();
        }
    };
    let mut outs = vec![vec![0.0; padded_len]; noises.len()];
    let mut frame_out = inv.make_output_vec();
    let mut gated = fwd.make_output_vec();
    transform(0, &mut spec[0], &mut band[0]);
    let mut gains = vec![0.0; bins];
    gains[0] = 1.0;
    // Window sum over the part of each frame inside the record [pad, pad + n).
    let inside = |s: usize| -> f64 {
        let a = pad.saturating_sub(s).min(l);
        let b = (pad + n).saturating_sub(s).min(l);
        w[a.min(b)..b].iter().sum()
    };
    let mut dfs = vec![0.0; noises.len()];
    let mut power = vec![0.0; bins];
    for f in 0..frames {
        if f + 1 < frames {
            let next = (f + 1) % 3;
            transform(f + 1, &mut spec[next], &mut band[next]);
        }
        let lo = f.saturating_sub(1);
        let hi = (f + 1).min(frames - 1);
        let rows = (hi - lo + 1) as f64;
        for (k, pk) in power.iter_mut().enumerate().skip(1) {
            let width = ((k + 1).min(bins - 1) - (k - 1).max(1) + 1) as f64;
            let sum: f64 = (lo..=hi).map(|g| band[g % 3][k]).sum();
            *pk = sum / (rows * width);
        }
        let frame_inside = inside(f * hop);
        for ((noise_bin, out), df) in noise_bins.iter().zip(&mut outs).zip(&mut dfs) {
            for k in 1..bins {
                let (pk, e) = (power[k], noise_bin[k]);
                gains[k] = if pk > t[k] * e { 1.0 - e / pk } else { 0.0 };
            }
            // Mean gain over all L bins: 0 and (L even) L/2 once, the others twice.
            let twice: f64 = gains[1..bins - 1 + (l % 2)].iter().sum();
            let last = if l.is_multiple_of(2) {
                gains[bins - 1]
            } else {
                0.0
            };
            *df += (gains[0] + 2.0 * twice + last) / l as f64 * frame_inside / 2.0;
            // Frame f's spectrum is read again only by the other levels (its
            // band sums are kept apart): gated into a copy and inverted.
            gated
                .iter_mut()
                .zip(&spec[f % 3])
                .zip(&gains)
                .for_each(|((o, c), g)| *o = c * g);
            gated[0].im = 0.0;
            if l.is_multiple_of(2) {
                gated[bins - 1].im = 0.0;
            }
            inv.process(&mut gated, &mut frame_out)
                .expect("buffer lengths match the plan");
            let s = f * hop;
            out[s..s + l]
                .iter_mut()
                .zip(&frame_out)
                .for_each(|(o, v)| *o += v);
        }
    }
    // Inverse FFT scale 1/L, window sum 2.
    let scale = 1.0 / (2.0 * l as f64);
    outs.into_iter()
        .zip(dfs)
        .map(|(out, df)| (out[pad..pad + n].iter().map(|v| v * scale).collect(), df))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Gates at several levels from one transform give, level by level,
    /// the bits of one gate each, in both whole-signal and short-time forms.
    #[test]
    fn gates_at_several_levels_are_the_single_gates() {
        let x: Vec<f64> = (0..5000)
            .map(|i| 3.0 * (0.05 * i as f64).sin() + ((i * 7919) % 101) as f64 / 50.0 - 1.0)
            .collect();
        let noises: Vec<Noise> = [0.3, 0.6, 1.2]
            .iter()
            .map(|&sigma| Noise {
                sigma,
                model: None,
                fs: 100.0,
            })
            .collect();
        let plans = Plans::new();
        let bits = |(y, df): &(Vec<f64>, f64)| {
            let mut b: Vec<u64> = y.iter().map(|v| v.to_bits()).collect();
            b.push(df.to_bits());
            b
        };
        for l in WINDOWS {
            let together = gate_levels(&x, &noises, l, &plans);
            for (noise, got) in noises.iter().zip(&together) {
                assert_eq!(bits(got), bits(&gate(&x, noise, l, &plans)), "window {l}");
            }
        }
        // Every half-width at every level, from one transform.
        let gates: Vec<(usize, Noise)> = super::super::choice::SPECTRAL_HALF_WIDTHS
            .iter()
            .flat_map(|&h| noises.iter().map(move |&n| (h, n)))
            .collect();
        let together = super::super::spectral::gate_levels(&x, &gates, &plans);
        for ((h, noise), got) in gates.iter().zip(&together) {
            let one = super::super::spectral::gate(&x, noise, *h, &plans);
            assert_eq!(bits(got), bits(&one), "half-width {h}");
        }
    }

    #[test]
    fn unit_gain_reconstructs_and_dof_is_sane() {
        // With sigma = 0 every bin with power passes at gain 1.
        let x: Vec<f64> = (0..3000).map(|i| ((i * 37) % 101) as f64 - 50.0).collect();
        let noise = Noise {
            sigma: 0.0,
            model: None,
            fs: 100.0,
        };
        let plans = Plans::new();
        for l in WINDOWS {
            let (y, df) = gate(&x, &noise, l, &plans);
            // Gain 1 everywhere: the identity, n degrees of freedom.
            assert!(
                (df - x.len() as f64).abs() < 1e-6 * x.len() as f64,
                "window {l}: df {df}"
            );
            let err = x
                .iter()
                .zip(&y)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-9, "window {l}: {err}");
            let nu = smoothed_dof(&hann(l));
            // Nine cells, strongly correlated: between 2 and 18 dof.
            assert!((2.0..18.0).contains(&nu), "dof {nu}");
        }
    }
}
