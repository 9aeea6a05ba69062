//! Candidate `wavelet`: a translation-invariant wavelet Wiener filter on the
//! whole signal, for slow motion in coloured noise (ramps, slow sweeps, a
//! still record's wander) and hand-turned rotations, where a gate's fixed
//! frequency resolution either smears the slow part or passes the fast noise.
//!
//! Transform: the undecimated (stationary, a trous) wavelet transform with
//! Daubechies' least-asymmetric filters of 8 taps (`sym4`, [`SYM4`]) scaled
//! by 1/sqrt(2), so that |H|^2 + |G|^2 = 1 (a Parseval frame; g_k =
//! (-1)^k h_{7-k}). With a_0 = e and, at level j = 1..J, step s = 2^(j-1):
//!
//!   `a_j[n] = sum_k h_k a_{j-1}[n + k s]`,   `d_j[n] = sum_k g_k a_{j-1}[n + k s]`,
//!
//! indices modulo M; the adjoint, `a_{j-1}[n] = sum_k h_k a_j[n - k s] +
//! g_k d_j[n - k s]`, inverts it exactly. e is the record followed by its
//! mirror image (M = 2N, the half-sample symmetric periodic extension of
//! [`super::spectral`]), so the circular transform sees no jump at the ends.
//! J = floor(log2 N) - 2, between 1 and [`MAX_LEVELS`]: the approximation
//! a_J holds periods above about N / 2 samples. Without a noise model J is
//! at most [`BLIND_MAX_LEVELS`] = 12: the white noise's share at level j is
//! 2^-j, so the approximation then passes at most 2^-12 of its variance
//! whole, and the coarser levels' gains are near 1 wherever the record has
//! any motion or wander at their scales; with a model their drift is the
//! noise and every level is kept. Measured on `benches/quality.py` (blind):
//! 12 levels against 16 changed no case ratio at three decimals and took a
//! quarter of the cost off an hour's record; 10 levels cost the ramps
//! 0.988 -> 0.995 (3dm-10a). The transform
//! is the decimated one averaged over all M circular shifts (Coifman and
//! Donoho's cycle spinning, every shift at once).
//!
//! Noise per level: white noise of variance sigma^2 gives details of
//! variance sigma_j^2 = sigma^2 2^-j (the energy of a level-j frame vector);
//! a noise model's drift and lines add (1/pi) int_0^pi (N(w) - sigma^2)
//! |G_j(w)|^2 dw, G_j(w) = G(2^(j-1) w) prod_{i<j} H(2^(i-1) w) and N the
//! candidate's density ([`Noise::density`]), summed over a log-spaced grid
//! (64 points per octave, down to 12 octaves below the coarsest level; the
//! filters' 4 vanishing moments make |G_j|^2 fall as w^8, faster than the
//! drift density rises).
//!
//! Estimate, two passes (the wavelet-domain empirical Wiener filter of Ghael,
//! Sayeed and Baraniuk, 1997):
//! 1. pilot p: each d_j soft-thresholded at BayesShrink's T_j = sigma_j^2 /
//!    sigma_x, sigma_x^2 = max(mean(d_j^2) - sigma_j^2, 0) (no T_j when it is
//!    0: the level is dropped); a_J kept; inverted;
//! 2. p transformed the same way (details q_j), each d_j scaled by the gain
//!    q_j^2 / (q_j^2 + sigma_j^2), inverted; the first N samples. a_J is kept
//!    whole, except with a noise model: then its part about the record's mean
//!    is scaled by the global gain max(0, 1 - D_A / var(a_J - mean)), D_A the
//!    variance the model's drift and lines put into a_J's band ((1/pi) int
//!    (N(w) - sigma^2) |L_J(w)|^2 dw from the record's lowest frequency 2 pi /
//!    N up, L_J = prod_{i<J} H(2^i w)). So the drift is noise at every scale:
//!    a still record's approximation is all drift and comes out near its
//!    mean, a ramp's is far above it and passes (the choice counts the
//!    candidate as drift-rejecting, [`super::choice`]).
//!
//! Degrees of freedom: Stein's divergence of the map, sum_i dy_i/dx_i, the
//! thresholds T_j held fixed. With y = W^T (g . d), d = W e, gains g_c =
//! q_c^2 / (q_c^2 + sigma_j^2), q = W p and p = W^T soft(d):
//!
//!   div = sum_c ||w_c||^2 g_c + sum_c d_c g'_c sum_c' P_cc'^2 [|d_c'| > T],
//!
//! g'_c = 2 q_c sigma_j^2 / (q_c^2 + sigma_j^2)^2 and P = W W^T the frame's
//! Gram matrix, whose row c has squared sum ||w_c||^2 = 2^-j. The inner sum is
//! taken as 2^-j times the share of level j's coefficients above T_j within
//! 2^j samples of c (P's rows are concentrated there); the whole is halved
//! (the record is half the extension; the terms coupling a sample to its
//! mirror image, near the ends only, are left out) and the approximation adds
//! N 2^-J (with the model's gain c on a_J, 1 + c (N 2^-J - 1): the mean
//! passes whole). Measured against the Monte-Carlo divergence b . (f(x + eps b) -
//! f(x)) / eps on `benches/quality.py` records: within 1% on rate steps,
//! sweeps, bursts and a still record, 5-10% low on ramps, slow sweeps and a
//! drive; the first term alone (the gains held fixed) is a half to a third of
//! it, and with it Stein's estimate took the wavelet on rate steps at twice
//! the error of interval thresholding.
//!
//! Cost: four passes (the record's analysis, whose details are held; the
//! pilot's synthesis; the pilot's analysis, which scales each held level in
//! place; the estimate's synthesis), each 16 multiply-adds per extended
//! sample and level: at most 128 J N. The last pass writes at level j only
//! the circular window -7 (2^j - 1)..N that the first N samples need (level
//! j's taps reach 7 2^j samples back), about N values instead of M = 2N at
//! the fine levels. The pilot's analysis scales each level and sums its
//! share of the degrees of freedom in one sweep, which holds no array of the
//! extension's size beyond the level itself (a bit per coefficient for the
//! passed share): about a third more instructions than four separate passes
//! over four such arrays (callgrind, a default denoise of an hour: 1.09e9
//! against 0.84e9 for the filter) for the same bits, and no measurable change
//! in wall time. An hour at 100 Hz, best of 5 (the `wavelet_time` bench
//! example): 0.15-0.29 s blind (J = 12), 0.22-0.42 s with a model (J = 16),
//! on a 2-core machine whose speed moved that much from run to run (its EMD
//! of the hour: 0.11-0.17 s). The two kernels are compiled for the baseline and for
//! AVX2. Memory: J M values in an [`ImfStore`] (past `budget` bytes in a
//! temporary file), and at most five arrays of M at a time (the
//! approximation, the pilot or the estimate, a level's two outputs, a held
//! level read back from the file) plus M bits; each is dropped when its pass
//! is done (at 1e7 samples an array is 160 MB).

use crate::emd::store::ImfStore;
use crate::error::Error;

use super::level::Noise;

/// Daubechies' least-asymmetric scaling filter of 8 taps (`sym4`; sum sqrt(2),
/// unit energy), as tabulated by PyWavelets (`pywt.Wavelet("sym4").dec_lo`).
pub const SYM4: [f64; TAPS] = [
    -0.075_765_714_789_273_33,
    -0.029_635_527_645_998_51,
    0.497_618_667_632_015_45,
    0.803_738_751_805_916_1,
    0.297_857_795_605_277_36,
    -0.099_219_543_576_847_22,
    -0.012_603_967_262_037_833,
    0.032_223_100_604_042_7,
];

const TAPS: usize = 8;

/// Most levels of the transform.
pub const MAX_LEVELS: usize = 16;

/// Most levels without a noise model (module doc).
pub const BLIND_MAX_LEVELS: usize = 12;

/// The analysis filters h (low) and g (high), scaled so |H|^2 + |G|^2 = 1.
fn filters() -> ([f64; TAPS], [f64; TAPS]) {
    let h = SYM4.map(|v| v * std::f64::consts::FRAC_1_SQRT_2);
    let g = std::array::from_fn(|k| if k % 2 == 0 { 1.0 } else { -1.0 } * h[TAPS - 1 - k]);
    (h, g)
}

/// Levels for a record of `n` samples: floor(log2 n) - 2, within 1..=16.
pub fn levels(n: usize) -> usize {
    let log2 = (usize::BITS - 1 - n.max(1).leading_zeros()) as usize;
    log2.saturating_sub(2).clamp(1, MAX_LEVELS)
}

/// `lo[i] = sum_k h_k src[i + k s]` and `hi[i]` likewise with g, for `i` in
/// `0..lo.len()`, the taps added in order k = 0..7 from 0; `src` holds at
/// least `lo.len() + 7 s` values. Compiled for the baseline and for AVX2,
/// chosen at run time (`multiversion`; the same sums in the same order, so
/// the same bits).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn analyse_run(
    src: &[f64],
    s: usize,
    h: &[f64; TAPS],
    g: &[f64; TAPS],
    lo: &mut [f64],
    hi: &mut [f64],
) {
    let m = lo.len().min(hi.len());
    let t: [&[f64]; TAPS] = std::array::from_fn(|k| &src[k * s..k * s + m]);
    for (n, (l, d)) in lo[..m].iter_mut().zip(&mut hi[..m]).enumerate() {
        let (mut sl, mut sd) = (0.0, 0.0);
        for k in 0..TAPS {
            let v = t[k][n];
            sl += h[k] * v;
            sd += g[k] * v;
        }
        *l = sl;
        *d = sd;
    }
}

/// `out[i] = sum_k h_k lo[i + (7 - k) s] + g_k hi[i + (7 - k) s]` for `i` in
/// `0..out.len()`, the taps added in order k = 0..7 from 0; `lo` and `hi`
/// hold at least `out.len() + 7 s` values. Compiled as [`analyse_run`] is.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn synthesise_run(
    lo: &[f64],
    hi: &[f64],
    s: usize,
    h: &[f64; TAPS],
    g: &[f64; TAPS],
    out: &mut [f64],
) {
    let m = out.len();
    let e = (TAPS - 1) * s;
    let tl: [&[f64]; TAPS] = std::array::from_fn(|k| &lo[e - k * s..e - k * s + m]);
    let th: [&[f64]; TAPS] = std::array::from_fn(|k| &hi[e - k * s..e - k * s + m]);
    for (n, o) in out.iter_mut().enumerate() {
        let mut acc = 0.0;
        for k in 0..TAPS {
            acc += h[k] * tl[k][n] + g[k] * th[k][n];
        }
        *o = acc;
    }
}

/// The values of `v` at the circular indices `from`, `from + 1`, .. (`len`
/// of them), into `out`.
fn circular(v: &[f64], from: i64, len: usize, out: &mut Vec<f64>) {
    let m = v.len();
    out.clear();
    let mut at = from.rem_euclid(m as i64) as usize;
    while out.len() < len {
        let take = (len - out.len()).min(m - at);
        out.extend_from_slice(&v[at..at + take]);
        at = 0;
    }
}

/// Sum of `f(i)` over `0..n` in four interleaved lanes (lane i % 4), added
/// at the end: the loop runs at the adds' throughput, not their latency.
fn lane_sum(n: usize, mut f: impl FnMut(usize) -> f64) -> f64 {
    let mut lanes = [0.0; 4];
    let whole = n - n % 4;
    for i in (0..whole).step_by(4) {
        for (l, lane) in lanes.iter_mut().enumerate() {
            *lane += f(i + l);
        }
    }
    for i in whole..n {
        lanes[i % 4] += f(i);
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

/// One analysis level at step `s`: `lo[n] = sum_k h_k a[n + k s]`, `hi`
/// likewise with g, indices modulo `a.len()`. The samples whose taps stay
/// inside `a` are read in place; the last 7 s through a circular copy of 14 s
/// values.
fn analyse(
    a: &[f64],
    s: usize,
    (h, g): (&[f64; TAPS], &[f64; TAPS]),
    wrap: &mut Vec<f64>,
    lo: &mut [f64],
    hi: &mut [f64],
) {
    let m = a.len();
    let e = (TAPS - 1) * s;
    let inside = m.saturating_sub(e);
    if inside > 0 {
        analyse_run(a, s, h, g, &mut lo[..inside], &mut hi[..inside]);
    }
    circular(a, inside as i64, m - inside + e, wrap);
    analyse_run(wrap, s, h, g, &mut lo[inside..m], &mut hi[inside..m]);
}

/// One synthesis level at step `s`, the adjoint of [`analyse`]:
/// `out[n] = sum_k h_k lo[n - k s] + g_k hi[n - k s]`, modulo the length;
/// the first 7 s samples through circular copies. With `keep` = Some((n,
/// margin)) only the circular window -margin..n is written (what the
/// estimate's first n samples need of this level: module doc, "Cost"), the
/// rest of `out` left as it was; the same values there, bit for bit.
fn synthesise(
    lo: &[f64],
    hi: &[f64],
    s: usize,
    (h, g): (&[f64; TAPS], &[f64; TAPS]),
    wraps: &mut (Vec<f64>, Vec<f64>),
    out: &mut [f64],
    keep: Option<(usize, usize)>,
) {
    let m = lo.len();
    let e = (TAPS - 1) * s;
    let head = e.min(m);
    // The window, when it is a part of the circle the in-place runs can
    // reach: from -margin (reading from -margin - e) to n, past the head.
    let (upto, tail) = match keep {
        Some((n, margin)) if n >= head && n + margin + e <= m => (n, margin),
        _ => (m, 0),
    };
    if head < upto {
        synthesise_run(lo, hi, s, h, g, &mut out[head..upto]);
    }
    if tail > 0 {
        let from = m - tail - e;
        synthesise_run(&lo[from..], &hi[from..], s, h, g, &mut out[m - tail..]);
    }
    circular(lo, -(e as i64), head + e, &mut wraps.0);
    circular(hi, -(e as i64), head + e, &mut wraps.1);
    synthesise_run(&wraps.0, &wraps.1, s, h, g, &mut out[..head]);
}

/// Points per octave of the log-spaced frequency sums.
const PER_OCTAVE: usize = 64;

/// |F(w)|^2 for the filter `f`.
fn resp2(f: &[f64; TAPS], w: f64) -> f64 {
    let (re, im) = f.iter().enumerate().fold((0.0, 0.0), |(re, im), (k, c)| {
        let ph = w * k as f64;
        (re + c * ph.cos(), im - c * ph.sin())
    });
    re * re + im * im
}

/// With a noise model, the variance its drift and lines put into the
/// approximation a_J of a record of `n` samples about the record's mean:
/// (1/pi) int (N(w) - sigma^2) |L_J(w)|^2 dw from the record's lowest
/// frequency, w = 2 pi / n, to pi, L_J(w) = prod_{i<J} H(2^i w) (module doc);
/// `None` without a model.
pub(crate) fn approx_drift_variance(noise: &Noise, j_max: usize, n: usize) -> Option<f64> {
    noise.model?;
    let (h, _) = filters();
    let mut var = 0.0;
    for_each_excess(
        noise,
        2.0 * std::f64::consts::PI / n as f64,
        |w, dw, excess| {
            let low: f64 = (0..j_max)
                .map(|j| resp2(&h, w * (1u64 << j) as f64))
                .product();
            var += excess * low * dw / std::f64::consts::PI;
        },
    );
    Some(var)
}

/// Calls `f(w, dw, excess)` at the points w = pi e^-((i + 1/2) ln2 / 64),
/// i = 0, 1, .., down to `lowest` (rad/sample), dw their spacing, `excess`
/// the candidate's density less its white part where that is finite and
/// positive (a model's drift and lines).
fn for_each_excess(noise: &Noise, lowest: f64, mut f: impl FnMut(f64, f64, f64)) {
    let pi = std::f64::consts::PI;
    let white = noise.sigma * noise.sigma;
    let step = std::f64::consts::LN_2 / PER_OCTAVE as f64;
    for i in 0.. {
        let w = pi * (-(i as f64 + 0.5) * step).exp();
        if w < lowest {
            break;
        }
        let dw = w * step;
        let (fr, width) = (w * noise.fs / (2.0 * pi), dw * noise.fs / (2.0 * pi));
        let excess = noise.density(fr, width) - white;
        if excess > 0.0 && excess.is_finite() {
            f(w, dw, excess);
        }
    }
}

/// Variance of the noise in the details of each level 1..=`j_max` of a
/// transform at `noise` (module doc): sigma^2 2^-j plus the model's coloured
/// part.
pub(crate) fn level_variances(noise: &Noise, j_max: usize) -> Vec<f64> {
    let white = noise.sigma * noise.sigma;
    let mut var: Vec<f64> = (1..=j_max).map(|j| white * 0.5f64.powi(j as i32)).collect();
    if noise.model.is_none() {
        return var;
    }
    let (h, g) = filters();
    let pi = std::f64::consts::PI;
    // Down to 12 octaves below the coarsest level.
    let lowest = pi * 0.5f64.powi(j_max as i32 + 12);
    for_each_excess(noise, lowest, |w, dw, excess| {
        // |G_j|^2 = |G(2^(j-1) w)|^2 prod_{i<j-1} |H(2^i w)|^2.
        let mut low = 1.0;
        for (j, v) in var.iter_mut().enumerate() {
            let wj = w * (1u64 << j) as f64;
            *v += excess * low * resp2(&g, wj) * dw / pi;
            low *= resp2(&h, wj);
        }
    });
    var
}

/// The wavelet Wiener estimate of `x` at `noise` (module doc) and its degrees
/// of freedom; `x` itself when it has fewer than 16 samples. `budget`: bytes
/// of levels kept in memory, the rest in a temporary file (the output is the
/// same); errors only when that file cannot be written or read.
pub fn filter(x: &[f64], noise: &Noise, budget: usize) -> Result<(Vec<f64>, f64), Error> {
    let n = x.len();
    if n < 2 * TAPS {
        return Ok((x.to_vec(), n as f64));
    }
    let (h, g) = filters();
    let hg = (&h, &g);
    let j_max = match noise.model {
        Some(_) => levels(n),
        None => levels(n).min(BLIND_MAX_LEVELS),
    };
    let var = level_variances(noise, j_max);
    let m = 2 * n;
    let mut wrap = Vec::new();
    let mut wraps = (Vec::new(), Vec::new());
    let (mut lo, mut hi) = (vec![0.0; m], vec![0.0; m]);

    // Pass 1: the record's details, held, and the pilot's thresholds.
    let mut store = ImfStore::new(m, budget);
    let mut a: Vec<f64> = x.iter().chain(x.iter().rev()).copied().collect();
    let mut thresholds = Vec::with_capacity(j_max);
    for (j, &v) in var.iter().enumerate() {
        analyse(&a, 1 << j, hg, &mut wrap, &mut lo, &mut hi);
        let power = lane_sum(m, |i| hi[i] * hi[i]) / m as f64;
        let signal = power - v;
        thresholds.push(if signal > 0.0 {
            v / signal.sqrt()
        } else {
            f64::INFINITY
        });
        store.push(&hi)?;
        std::mem::swap(&mut a, &mut lo);
    }
    let approx = a;
    // Synthesis from the coarsest level down, from the held details or, with
    // `map`, from map(j, held) written into `hi`; with `first`, only what the
    // first `first` samples of the result need (level j's output on the
    // circular window -7 (2^j - 1)..first: its taps reach 7 2^j back).
    type Map<'a> = Option<&'a dyn Fn(usize, &[f64], &mut [f64])>;
    let invert = |approx: Vec<f64>,
                  store: &ImfStore,
                  wraps: &mut (Vec<f64>, Vec<f64>),
                  (out, mapped): (&mut Vec<f64>, &mut Vec<f64>),
                  map: Map,
                  first: Option<usize>| {
        let mut cur = approx;
        for j in (0..j_max).rev() {
            let held = store.get(j)?;
            let d: &[f64] = match map {
                Some(f) => {
                    f(j, &held, mapped);
                    mapped
                }
                None => &held,
            };
            let keep = first.map(|n| (n, (TAPS - 1) * ((1 << j) - 1)));
            synthesise(&cur, d, 1 << j, hg, wraps, out, keep);
            std::mem::swap(&mut cur, out);
        }
        Ok::<_, Error>(cur)
    };
    // Pass 2: the pilot, from the soft-thresholded details.
    let soft = |j: usize, held: &[f64], out: &mut [f64]| {
        let t = thresholds[j];
        out.iter_mut()
            .zip(held)
            .for_each(|(o, d)| *o = d.signum() * (d.abs() - t).max(0.0));
    };
    // Only what a pass needs is held (at most five arrays of M at a time):
    // in the low-memory way each is twice the record's size.
    drop(lo);
    let mut next = vec![0.0; m];
    let mut b = invert(
        approx.clone(),
        &store,
        &mut wraps,
        (&mut next, &mut hi),
        Some(&soft),
        None,
    )?;
    drop(hi);
    let mut lo = vec![0.0; m];
    // Pass 3: the pilot analysed; each level's details replaced by their
    // Wiener-scaled values, in one sweep that also sums the trace: the gains,
    // and the divergence term's factors d g'(q) times the share of passed
    // coefficients within 2^j samples (the circular window of 2^(j+1)
    // samples, -2^j..2^j - 1, counted as it slides; the whole mean where it
    // covers the circle), each sum in four interleaved lanes ([`lane_sum`]'s
    // order).
    let mut df = 0.0;
    let mut passed = vec![0u64; m.div_ceil(64)];
    for (j, (&v, &t)) in var.iter().zip(&thresholds).enumerate() {
        analyse(&b, 1 << j, hg, &mut wrap, &mut lo, &mut next);
        let w = 2usize << j;
        // The held details, scaled where they are held.
        let trace = store.modify(j, |held| {
            passed.iter_mut().for_each(|f| *f = 0);
            let mut total = 0usize;
            for (i, d) in held.iter().enumerate() {
                if d.abs() > t {
                    passed[i >> 6] |= 1 << (i & 63);
                    total += 1;
                }
            }
            if v <= 0.0 {
                // No noise at this level: every gain is 1.
                return m as f64;
            }
            let flag = |i: usize| ((passed[i >> 6] >> (i & 63)) & 1) as u32;
            let whole = (w >= m).then(|| total as f64 / m as f64);
            let (inv, half) = (1.0 / w as f64, w / 2);
            // The window of sample 0, and the samples that enter and leave it
            // as it moves on by one.
            let (mut count, mut enter, mut leave) = (0u32, (w - half) % m, m.saturating_sub(half));
            if whole.is_none() {
                count = (0..w).map(|k| flag((k + m - half) % m)).sum();
            }
            let (mut gains, mut slopes) = ([0.0; 4], [0.0; 4]);
            for (i, (d, &q)) in held.iter_mut().zip(next.iter()).enumerate() {
                let share = whole.unwrap_or(count as f64 * inv);
                // Products grouped so that no partial result exceeds the
                // squares' scale (records of 1e150 stay finite).
                let r = 1.0 / (q * q + v);
                let (qr, vr) = (q * r, v * r);
                let p = qr * q;
                gains[i % 4] += p;
                slopes[i % 4] += 2.0 * *d * qr * vr * share;
                *d *= p;
                if whole.is_none() {
                    count = count + flag(enter) - flag(leave);
                    enter = if enter + 1 == m { 0 } else { enter + 1 };
                    leave = if leave + 1 == m { 0 } else { leave + 1 };
                }
            }
            ((gains[0] + gains[1]) + (gains[2] + gains[3]))
                + ((slopes[0] + slopes[1]) + (slopes[2] + slopes[3]))
        })?;
        df += trace * 0.5f64.powi(j as i32 + 1) / 2.0;
        std::mem::swap(&mut b, &mut lo);
    }
    drop((b, lo, passed));
    // The approximation: kept whole, or, with a model, its part about the
    // record's mean scaled by the global gain 1 - D_A / var(a_J - mean) (at
    // least 0), D_A the model's drift variance in its band: on a still record
    // the drift is all it holds.
    let scale = approx_drift_variance(noise, j_max, n).map(|drift| {
        let mean = lane_sum(m, |i| approx[i]) / m as f64;
        let spread = lane_sum(m, |i| (approx[i] - mean) * (approx[i] - mean)) / m as f64;
        let gain = if spread > 0.0 {
            (1.0 - drift / spread).max(0.0)
        } else {
            0.0
        };
        (gain, mean)
    });
    let kept = n as f64 * 0.5f64.powi(j_max as i32);
    let approx = match scale {
        Some((gain, mean)) if gain != 1.0 => {
            // The mean passes whole (trace 1), the rest at the gain.
            df += 1.0 + gain * (kept - 1.0);
            let scaled = approx.iter().map(|a| mean + gain * (a - mean)).collect();
            drop(approx);
            scaled
        }
        _ => {
            df += kept;
            approx
        }
    };
    // Pass 4: the estimate.
    let mut y = invert(
        approx,
        &store,
        &mut wraps,
        (&mut next, &mut Vec::new()),
        None,
        Some(n),
    )?;
    y.truncate(n);
    Ok((y, df))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn white(sigma: f64) -> Noise<'static> {
        Noise {
            sigma,
            model: None,
            fs: 100.0,
        }
    }

    /// Noise of unit variance, reproducible.
    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                (0..12)
                    .map(|_| {
                        state = state
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        (state >> 11) as f64 / (1u64 << 53) as f64
                    })
                    .sum::<f64>()
                    - 6.0
            })
            .collect()
    }

    #[test]
    fn the_filters_are_a_parseval_pair() {
        let (h, g) = filters();
        assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(g.iter().sum::<f64>().abs() < 1e-12);
        for i in 0..50 {
            let w = std::f64::consts::PI * i as f64 / 49.0;
            // PyWavelets' table is orthonormal to about 1e-12.
            assert!((resp2(&h, w) + resp2(&g, w) - 1.0).abs() < 1e-11, "w {w}");
        }
    }

    /// Analysis then synthesis returns the input at every level's step, also
    /// where the wrap is longer than the series.
    #[test]
    fn a_level_inverts_exactly() {
        let (h, g) = filters();
        let a: Vec<f64> = (0..37).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
        let (mut lo, mut hi, mut out) = (vec![0.0; 37], vec![0.0; 37], vec![0.0; 37]);
        let (mut wrap, mut wraps) = (Vec::new(), (Vec::new(), Vec::new()));
        for s in [1, 2, 8, 64] {
            analyse(&a, s, (&h, &g), &mut wrap, &mut lo, &mut hi);
            synthesise(&lo, &hi, s, (&h, &g), &mut wraps, &mut out, None);
            let err = a
                .iter()
                .zip(&out)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-10, "step {s}: {err}");
        }
    }

    /// A windowed synthesis writes the whole one's values on its window, bit
    /// for bit, and leaves the rest as it was.
    #[test]
    fn a_windowed_synthesis_is_the_whole_on_its_window() {
        let (h, g) = filters();
        let m = 101;
        let lo: Vec<f64> = (0..m).map(|i| ((i * 7919) % 103) as f64 - 51.0).collect();
        let hi: Vec<f64> = (0..m).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut wraps = (Vec::new(), Vec::new());
        for s in [1, 2, 4, 8] {
            let mut whole = vec![0.0; m];
            synthesise(&lo, &hi, s, (&h, &g), &mut wraps, &mut whole, None);
            for (n, margin) in [(40, 0), (40, 7 * (s - 1)), (60, 20), (m, 5)] {
                let mut part = vec![f64::NAN; m];
                synthesise(
                    &lo,
                    &hi,
                    s,
                    (&h, &g),
                    &mut wraps,
                    &mut part,
                    Some((n, margin)),
                );
                for i in 0..m {
                    let inside = i < n || i >= m - margin;
                    if inside {
                        assert_eq!(part[i].to_bits(), whole[i].to_bits(), "s {s} n {n} at {i}");
                    } else if n >= 7 * s && n + margin + 7 * s <= m {
                        assert!(part[i].is_nan(), "s {s} n {n}: {i} written");
                    }
                }
            }
        }
    }

    /// A level is the direct circular sum, index by index.
    #[test]
    fn a_level_is_the_circular_correlation() {
        let (h, g) = filters();
        let m = 23;
        let a: Vec<f64> = (0..m)
            .map(|i| (i as f64 * 0.7).sin() + i as f64 * 0.1)
            .collect();
        let (mut lo, mut hi) = (vec![0.0; m], vec![0.0; m]);
        let mut wrap = Vec::new();
        let s = 4;
        analyse(&a, s, (&h, &g), &mut wrap, &mut lo, &mut hi);
        for n in 0..m {
            let l: f64 = (0..TAPS).map(|k| h[k] * a[(n + k * s) % m]).sum();
            let d: f64 = (0..TAPS).map(|k| g[k] * a[(n + k * s) % m]).sum();
            assert!(
                (l - lo[n]).abs() < 1e-12 && (d - hi[n]).abs() < 1e-12,
                "n {n}"
            );
        }
    }

    /// White noise's details have the variance the module doc gives, level
    /// by level, within their sampling error.
    #[test]
    fn white_noise_details_have_variance_sigma2_over_2_to_the_j() {
        let (h, g) = filters();
        let m = 1 << 16;
        let mut a = noise(m, 12345);
        let var = level_variances(&white(1.0), 8);
        let (mut lo, mut hi) = (vec![0.0; m], vec![0.0; m]);
        let mut wrap = Vec::new();
        for (j, v) in var.iter().enumerate() {
            analyse(&a, 1 << j, (&h, &g), &mut wrap, &mut lo, &mut hi);
            let got = hi.iter().map(|d| d * d).sum::<f64>() / m as f64;
            // The level's effective sample count is about m / 2^j.
            let tol = 5.0 * (2.0 * (1 << j) as f64 / m as f64).sqrt();
            assert!((got / v - 1.0).abs() < tol, "level {}: {got} vs {v}", j + 1);
            std::mem::swap(&mut a, &mut lo);
        }
    }

    /// A noise model's drift raises the coarse levels' noise far more than the
    /// fine ones' (the finest by under 1%).
    #[test]
    fn a_models_drift_adds_to_the_coarse_levels() {
        let model = crate::noise_model::NoiseModel {
            n_deg_per_sqrt_h: 1.8,
            b_deg_per_h: 100.0,
            k_deg_per_h_1p5: 400.0,
            lines: Vec::new(),
        };
        let fs = 100.0;
        let sigma = model.white_sigma(fs);
        let coloured = level_variances(
            &Noise {
                sigma,
                model: Some(&model),
                fs,
            },
            14,
        );
        let plain = level_variances(&white(sigma), 14);
        assert!(
            (coloured[0] / plain[0] - 1.0) < 1e-2,
            "{} {}",
            coloured[0],
            plain[0]
        );
        assert!(
            coloured[13] / plain[13] > 10.0,
            "{} {}",
            coloured[13],
            plain[13]
        );
        for j in 1..14 {
            assert!(coloured[j] / plain[j] >= coloured[j - 1] / plain[j - 1]);
        }
    }

    /// With a model, a still record's drift is noise at every scale: the
    /// output about its mean is smaller than blind (0.14 against 0.18 when
    /// written: a random walk's realised variance at the record's scale can
    /// be several times its expectation, which the gain allows for), while a
    /// ramp well above the drift passes.
    #[test]
    fn with_a_model_the_drift_goes_and_a_ramp_stays() {
        let model = crate::noise_model::NoiseModel {
            n_deg_per_sqrt_h: 1.8,
            b_deg_per_h: 0.0,
            k_deg_per_h_1p5: 4000.0,
            lines: Vec::new(),
        };
        let fs = 100.0;
        let n = 60_000;
        let sigma = model.white_sigma(fs);
        // Rate random walk: increments of K sqrt(dt) per sample, K in deg/s^1.5.
        let step = 4000.0 / 3600f64.powf(1.5) / fs.sqrt();
        let mut walk = 0.0;
        let still: Vec<f64> = noise(n, 5)
            .iter()
            .zip(noise(n, 6))
            .map(|(w, e)| {
                walk += step * e;
                sigma * w + walk
            })
            .collect();
        let with = Noise {
            sigma,
            model: Some(&model),
            fs,
        };
        let spread = |y: &[f64]| {
            let m = y.iter().sum::<f64>() / y.len() as f64;
            (y.iter().map(|v| (v - m).powi(2)).sum::<f64>() / y.len() as f64).sqrt()
        };
        let (modelled, _) = filter(&still, &with, usize::MAX).unwrap();
        let (blind, _) = filter(&still, &white(sigma), usize::MAX).unwrap();
        assert!(
            spread(&modelled) < 0.85 * spread(&blind),
            "{} vs {}",
            spread(&modelled),
            spread(&blind)
        );
        assert!(approx_drift_variance(&white(sigma), 10, n).is_none());
        let ramp: Vec<f64> = (0..n).map(|i| 30.0 * i as f64 / n as f64).collect();
        let x: Vec<f64> = ramp.iter().zip(&still).map(|(r, e)| r + e).collect();
        let (y, _) = filter(&x, &with, usize::MAX).unwrap();
        // Least-squares slope per sample against the ramp's, 30 / n.
        let tm = (n as f64 - 1.0) / 2.0;
        let ym = y.iter().sum::<f64>() / n as f64;
        let (sxy, sxx) = y.iter().enumerate().fold((0.0, 0.0), |(a, b), (i, v)| {
            (a + (i as f64 - tm) * (v - ym), b + (i as f64 - tm).powi(2))
        });
        let slope = sxy / sxx * n as f64 / 30.0;
        assert!(
            (slope - 1.0).abs() < 0.03,
            "ramp slope {slope} of the truth's"
        );
    }

    /// Blind, the transform stops at [`BLIND_MAX_LEVELS`]: on white noise of
    /// 2^16 samples (14 levels by length) the approximation's N 2^-12 passes
    /// whole, and the details' gains add little to it.
    #[test]
    fn blind_the_approximation_is_that_of_twelve_levels() {
        let n = 1 << 16;
        assert_eq!(levels(n), 14);
        let x = noise(n, 5);
        let (_, df) = filter(&x, &white(1.0), usize::MAX).unwrap();
        let kept = n as f64 * 0.5f64.powi(BLIND_MAX_LEVELS as i32);
        assert!(
            df >= kept && df < 4.0 * kept,
            "df {df}, approximation {kept}"
        );
    }

    /// The degrees of freedom are Stein's divergence: they agree with a
    /// finite-difference divergence, b . (f(x + eps b) - f(x)) / eps averaged
    /// over random sign vectors b, on steps and on a slow sine in noise (1%
    /// apart when written).
    #[test]
    fn the_degrees_of_freedom_are_the_divergence() {
        let n = 8192;
        let e = noise(n, 7);
        let steps: Vec<f64> = (0..n)
            .map(|i| [0.0, 3.0, -2.0, 1.0][(i / 1500) % 4] + 0.5 * e[i])
            .collect();
        let sine: Vec<f64> = (0..n)
            .map(|i| 2.0 * (i as f64 * 0.003).sin() + 0.5 * e[i])
            .collect();
        let nz = white(0.5);
        for (what, x) in [("steps", &steps), ("sine", &sine)] {
            let (y, df) = filter(x, &nz, usize::MAX).unwrap();
            let eps = 1e-3;
            let probes = 4;
            let mut div = 0.0;
            for p in 0..probes {
                let b: Vec<f64> = noise(n, 100 + p)
                    .iter()
                    .map(|v| if *v > 0.0 { 1.0 } else { -1.0 })
                    .collect();
                let xb: Vec<f64> = x.iter().zip(&b).map(|(a, s)| a + eps * s).collect();
                let (yb, _) = filter(&xb, &nz, usize::MAX).unwrap();
                div += b
                    .iter()
                    .zip(yb.iter().zip(&y))
                    .map(|(s, (p, q))| s * (p - q) / eps)
                    .sum::<f64>()
                    / probes as f64;
            }
            assert!(
                (df / div - 1.0).abs() < 0.05,
                "{what}: df {df}, divergence {div}"
            );
        }
    }

    /// The estimate removes most of white noise from a slow sine, keeps the
    /// sine, is the input unchanged at sigma = 0, and its degrees of freedom
    /// lie between the approximation's and n.
    #[test]
    fn it_denoises_a_slow_sine_and_is_the_identity_without_noise() {
        let n = 6000;
        let truth: Vec<f64> = (0..n).map(|i| 5.0 * (i as f64 * 0.004).sin()).collect();
        let x: Vec<f64> = truth
            .iter()
            .zip(noise(n, 99))
            .map(|(t, e)| t + 0.5 * e)
            .collect();
        let rmse = |y: &[f64]| {
            (y.iter()
                .zip(&truth)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt()
        };
        let (y, df) = filter(&x, &white(0.5), usize::MAX).unwrap();
        assert!(rmse(&y) < 0.1, "rmse {}", rmse(&y));
        assert!(df > 1.0 && df < n as f64 / 20.0, "df {df}");
        let (same, df0) = filter(&x, &white(0.0), usize::MAX).unwrap();
        let err = same
            .iter()
            .zip(&x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "{err}");
        assert!((df0 - n as f64).abs() < 1e-6 * n as f64, "df {df0}");
        // Through a temporary file, the same bits.
        let (spilled, df1) = filter(&x, &white(0.5), 0).unwrap();
        assert_eq!(
            y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            spilled.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(df.to_bits(), df1.to_bits());
    }
}
