//! A streaming denoiser for a navigation loop: one push per sample, a fixed
//! lag, no allocation per sample, the model refitted on a recent window.
//!
//! # The estimator
//! Each axis is modelled as in scheme `ar` ([`crate::kalman`]): an AR(p)
//! signal around a mean mu plus white noise of variance R, y_t = mu + x_t +
//! v_t. Per sample the steady-state Kalman filter (companion form, gain K)
//! gives the predicted state s_{t|t-1} and the innovation e_t = y_t - mu -
//! x_{t|t-1}. The output for sample tau = t - L is the fixed-lag smoother
//!
//!   x_{tau|t} = mu + x_{tau|tau-1} + sum_{k=0..L} c_k e_{tau+k},
//!   c_k = (A^k P e_1)_0 / S,  A = F (I - K H),
//!
//! P the steady-state prediction covariance and S = P_00 + R
//! ([`crate::kalman::SteadyState::lag_weights`]). It is exact: the
//! innovations are white, and e_{tau+k} correlates with x_tau by e_1' P A'^k
//! e_1. At L = 0 it is the causal filter x_{t|t} (c_0 = K_0); as L grows it
//! tends to the RTS smoother of scheme `ar`, and the weights decay at the rate
//! of the closed loop's poles, so they are cut where they fall below 1e-12 of
//! the first: a sample costs O(p + min(L, that length)), from rings that keep
//! the last L + 1 predictions and innovations contiguous (each value written
//! twice), with no division and no allocation.
//!
//! # Following the motion: a ladder of slower and faster models
//! A model fitted on the past knows only the motion it has seen: one fitted on
//! a still stretch smooths the first turn, step or burst that follows into a
//! slow ramp (measured before this ladder: 10-35x the raw error on walks,
//! steps and turns). So each fitted model runs beside up to four faster
//! variants of itself: the same AR part, the process noise q raised (by factors
//! of 2) until the filter's gain on the observation reaches 0.5, 0.9, 0.99 and
//! 0.999 (the last two are nearly the input: on a hand-turned rotation of 300
//! deg/s, 0.99 still left 2-4 deg/s of lag, 0.999 0.4-0.6). A fit's q is also
//! too large wherever the signal is smoother than the window's average: the
//! window holds the record's steps and turns, and a short window's fit of a
//! line is broad (on a swing the fit's q was 20-50x the whole record's). So
//! two slower variants run too, q / 16 and q / 256 (`SLOW_RUNGS`): a
//! constant stretch between steps, a hold of a ramp, the still parts of a
//! record with bursts are then smoothed as a still record is. Measured on
//! the records of `benches/stream_quality.py` (3dm-10a, 3 seeds, without
//! the guard below), against the ladder without them: rate steps at lag 1 s
//! 0.51x the error, bursts 0.78x, the 1 h static record 0.90x, swings
//! 0.87x, drives 0.90x; over the whole benchmark (the guard in both) at lag
//! 0 ramps, sweeps and two tones 4-8% worse, where the slower variant's lag
//! costs more than its smoothing gives. Each filter i keeps
//! the evidence of its recent innovations, Lambda_i = sum_s lambda^(t-s)
//! l_i(s), l the Gaussian log-likelihood of the innovation and lambda = 1 - 1/M
//! (M = 0.5 s, at least 16 samples), and has the share w_i ~ exp(Lambda_i +
//! pi_i), with a prior pi of ln 100 in favour of the fitted model against each
//! faster one (measured: ln 1e4 followed turns later) and none against the
//! slower ones (ln 10 against them: lag 1 s 2% worse over the benchmark,
//! lag 0 the same).
//! When the fitted
//! model's share falls below 1e-3, it and every filter slower than the
//! likeliest restart from that one's state (same AR part, so the states are
//! interchangeable) with its evidence; a slower variant whose own share falls
//! below 1e-3 restarts so alone. The output for tau is the filters'
//! fixed-lag estimates weighted by each one's least share over [tau, t]: a
//! filter's smoothing sum is only as good as its model over every
//! innovation it adds up, so one that lost the evidence (or restarted)
//! anywhere after tau drops out (a monotone queue keeps that minimum in
//! O(1) per sample). Cost: up to 7 filters per sample.
//!
//! # The guard: never far worse than the input
//! Where no filter's model holds (a hand-turned rotation of 500 deg/s in a
//! 7 s record), the mixture can lag the motion and come out worse than the
//! raw input (measured: 55 of the benchmark's record-lags, up to 1.47x raw).
//! Stein's unbiased risk estimate tells it without the truth. With white
//! noise of variance R and d = x^ - y the output's difference from the
//! input, the output y + w d has the risk w^2 E d^2 - 2 w R (1 - h) + R (h
//! its weight on y_tau), least at w = R (1 - h) / E d^2, and R (1 - h) is
//! E d^2 where the model holds (`expected_d2`). So the stream keeps
//! exponentially weighted means over M_g = 16 samples of d^2 and of its
//! expectation under the filters' mixture (each filter's weighted by its
//! share in the output), and where the first exceeds 2x the second (a
//! margin for the chance excess of a short mean) it gives y + w d with w =
//! 2 x the expectation / the mean of d^2. Where the models hold, the output
//! is theirs. Measured on the benchmark before the slower variants:
//! record-lags worse than raw 55 -> 14 blind, 56 -> 10 with a noise model
//! (every one a hand-turned turn), no other case worse by more than 0.1%.
//! Margin 1 over 8 samples left none worse on the turns but gave the 1 h
//! still record 1.7x its error (the chance excess shrinks a good
//! estimate); margin 3 over 8 samples left 15 and 7; margin 2 over 8
//! samples cost swings, drives and ramps 0.5-1.7%. With the slower
//! variants: 6 and 1 left, all at lag 0 on the turns, by 0.5-4.3%.
//! A steeper shrink past the margin, w = (2 x the expectation / the mean
//! of d^2)^2, measured and not kept (before the band-limited fit below):
//! the geometric mean over the cases 0.3-0.4% better at lag 0 and 0.07%
//! worse at every longer lag, record-lags worse than raw 4 -> 4 blind and
//! 10 -> 7 with a model. Nor w = E / (mean d^2 - E) (E the expectation:
//! 1 at the margin, Stein's optimum E / mean d^2 far above it), after the
//! band-limited fit: 0.3% better at lag 0, 0.05% worse at every longer
//! lag, the same record-lags worse than raw (4 blind, 1 with a model; the
//! imucal turns' excess comes while the turn lasts, 1.09-1.13x raw per
//! second, not from the shrink).
//!
//! A lag the mean square misses: a causal filter follows a ramp, a slow
//! sweep or the hold after a turn with a steady offset well under the
//! noise, so d is small but of one sign. Where a model holds, d's spectrum
//! is at most R at every frequency (|1 - H|^2 (S_x + R) for the smoother H
//! = S_x / (S_x + R)), so an exponentially weighted mean of d over M_b =
//! 128 samples has a standard error of at most sqrt(R / (2 M_b - 1)). The
//! guard keeps that mean (of the difference after the shrinking above) and
//! takes from the output what of it exceeds 3 standard errors (a soft
//! threshold: the output's local mean is that of the input, to within
//! chance). Measured on the whole benchmark: at lag 0 the error 0.979x
//! blind and 0.975x with a noise model (geometric mean over the cases;
//! slow sweeps 0.83x, drives, ramps and steps 0.94-0.95x, no case worse by
//! more than 0.9%), at 0.25 s and beyond no case worse by more than 0.5%;
//! record-lags worse than raw 6 -> 4 blind. Margin 2 cost the still
//! records 2.7% at lag 0; over 64 samples the simulated slow sweeps came
//! out 0.90x instead of 0.84x. With `ladder` off neither the variants nor
//! the guard run.
//!
//! Why this estimator: it is the one candidate of the offline choice whose
//! exact fixed-lag form costs O(1) in the record's length per sample and that
//! needs no look-ahead beyond L: its model is fitted on the past and its
//! error at every lag follows from that model. The gated spectral and STFT
//! candidates need their whole window (or record) before they give an output,
//! so their lag is fixed at a window length and their gate needs the spectrum
//! of samples not yet seen; interval thresholding needs a decomposition of
//! the record around each sample. `benches/stream_quality.py` prints the
//! resulting RMSE for each lag beside the causal peers and the offline default.
//!
//! # The model follows the signal
//! The stream keeps the last `window` samples of each axis, an exponentially
//! weighted mean and autocovariances (lags 0..=`denoise.ar_max_order`) of
//! every sample so far (time constant `memory`, O(p) per sample), and the
//! exponentially weighted average of the periodograms of consecutive blocks
//! of B = min(`fit_samples`, `window`) samples (each block's mean removed,
//! Hann-tapered; one FFT per block, O(log B) per sample). The first model is
//! fitted when `warmup` samples have arrived, then at twice, four times, ...
//! that count, the step growing until it is `refit_every`, and every
//! `refit_every` from there. A fit ([`crate::kalman::fit_spectrum`]) ranks
//! the orders 1..=`denoise.ar_max_order` by BIC with Whittle's likelihood of
//! the average periodogram (before the first block: of the window), the AR
//! part of each order and R by noise-compensated Yule-Walker on the
//! long-memory autocovariances (before the first block: the window's), R
//! searched over (0, R_max). Three rules make it safe on real records:
//! - where the likelihood cannot tell white noise from a white AR part (a
//!   still record: R -> 0 returns the input, R -> R_max a constant, almost
//!   equally likely), the largest R within 1 nat of the best is taken;
//!   measured on the static part of a real MEMS record (fast-foav) the fits
//!   otherwise flip between the two, RMSE 0.40 against 0.045 deg/s;
//! - the white level of a sensor does not change with the motion, so a fit's
//!   R may exceed the least R fitted before by 2x at most: on a walk the
//!   motion fills the finest scale and a window of it looks like white noise
//!   of 50x the sensor's (RMSE 0.90 against 0.30 raw before this rule);
//! - the long memory's autocovariances are sums of products x_t x_{t-k},
//!   each weighted by its own time, so under a large slow motion (a swing of
//!   amplitude A at w rad/sample, memory M samples, or the samples so far)
//!   each lag's sum is off by about (A^2 / 2) / (2 w M) in a way no
//!   spectrum gives: their Toeplitz matrix's least eigenvalue, R_max, can
//!   fall far below the noise (on a 300 deg/s swing at 0.2 Hz in 3dm-10a
//!   noise, white 0.088 (deg/s)^2, the first fit after a block gave R
//!   0.0005 and the cap above held it there: 1.05-1.09x the raw error at
//!   lag 0, clipped at 250 too). The average periodogram's own
//!   autocovariances ([`Whittle::autocovariance`]) are those of a spectrum
//!   (Hann-tapered, so little of a line leaks far from it), so where the long
//!   memory's R_max is below half of theirs the fit takes them: that swing
//!   then 0.64x raw at lag 0 and 0.35x at 0.25 s (R 0.088). They miss the
//!   motion slower than a block and the samples since the last one; taken
//!   always, `benches/stream_quality.py` (blind) had rate steps and sweeps
//!   3-15% worse at every lag. Taken only so: the geometric mean over its
//!   cases within 0.1% blind and 0.4-0.6% better with the model at every
//!   lag; the ramps (3dm-10a) up to 4% worse, the slow sweeps 1-18% better.
//!
//! With a noise model (`denoise.noise`) R is its white level N^2 fs; its
//! drift terms and spectral lines are not used (an AR model has no place
//! for a line it should not follow: a spur in the noise is followed like
//! the motion).
//!
//! A noise behind an on-chip low-pass (a gyro's digital low-pass filter,
//! set below fs/2) has the model's density below the filter's corner and
//! far less above it, so the spectrum's least value, R_max, is far below
//! the model's R, and R lowered to R_max (below) left the output within
//! 1-10% of the input. So where the average periodogram's mean over the
//! upper half of the band (fs/4 to fs/2, where a gyro's motion rarely is)
//! is below [`crate::kalman::BAND_LIMITED`] = 0.5 of the model's R, and R
//! exceeds an order's R_max, R stays the model's and that order's AR part
//! is the Yule-Walker fit of the periodogram less R (each bin at least R /
//! 100, [`Whittle::clipped_autocovariance`]): the smoother keeps the motion
//! where the spectrum stands above R and removes the rest. Measured
//! (`benches/stream_quality.py --noise-model model`, 3 seeds, noise
//! through a 2nd-order low-pass at 20 Hz at 100 Hz): the dlpf static
//! records 0.31-0.36x the former error (3dm-10a) and 0.82-0.86x
//! (consumer), swings 0.43-0.61x and 0.80-0.86x, drives 0.40-0.45x and
//! 0.86-0.89x at every lag; record-lags worse than raw 10 -> 1; no other
//! case moved (no other record's upper band is that far below its R).
//! Without a model the fit puts R near the upper band's level, and the
//! output was within 1% of the input. So blind, each fit first reads the
//! window as the offline default reads a record (`band_level`): where
//! both the finest scale and the stillest windows' differences are less
//! white than [`crate::noise::BAND_LIMITED_WHITENESS`] (a low-pass took
//! noise off the finest scale), and the densities of those windows'
//! middle band, fs/32 to fs/8 ([`crate::noise::still_band_densities`]),
//! are flat (the largest at most `BAND_FLATNESS` = 4 times the least) and
//! the third least of the 7 stands above the spectrum's upper half by 1 /
//! [`crate::kalman::BAND_LIMITED`], R is that third least, taken as a
//! model's (the rule above): a tone raises at most 4 of the bins (the
//! taper's main lobe), and over 16 windows the least of 7 read a third
//! low (the test's noise through the filter, 8 seeds, white level 0.09:
//! least 0.040-0.072, third least 0.073-0.088, median 0.076-0.103).
//! Motion that fills every window (a fast broadband walk) takes the
//! whiteness down as a filter does, but its band is not flat, nor is its
//! upper band (its noise) below the middle band's level (the test
//! `a_band_limited_noise_is_read_without_a_model`; without both rules a
//! model fitted so had made such a walk 1.6x the raw error). The windows:
//! 64 samples, the 10% (at least 16) whose neighbours' first differences
//! are least (the offline default takes IMF_1's, which the stream has no
//! EMD for); none below 32 windows (2,048 samples). The windows are read
//! only where the spectrum's upper half is below half its middle band's
//! mean ([`Whittle::band_mean`]). Cost: at 100 Hz
//! `stream_profile 100 0` (a swing) under callgrind, 1,066.59M
//! instructions before the band level and 1,066.82M with it.
//! Measured (`benches/stream_quality.py`, blind, 3 seeds), as a share of
//! the former error (the raw one): the dlpf static records 0.34 (3dm-10a)
//! and 0.76 (consumer) at every lag, swings 0.43-0.64 and 0.80-0.88,
//! drives 0.43-0.51 and 0.78-0.79; every other record the same bits (none
//! reads as band-limited), and so are the real recordings of `../shared/data`
//! through the stream (the Gait-Tracking walks at 400 Hz, Fusion, imucal,
//! fast-foav; lags 0 and 1 s). Lag 0 ahead of the causal peers on 13 of 36
//! cases (11), lag 1 s within 1.15x of the offline default on 23 of 43
//! (18). With the least of the 7 bins instead of the third least, the dlpf
//! records came out 1-15% worse than this (lag 1 s: 22 of 43).
//!
//! The fitted model takes over `handover` samples after the last sample it
//! was fitted on: it is first run over the end of the window (up to the
//! current sample) so that its state, evidence and last L + 1 innovations are
//! those of a filter that had always run, to [`WARM_TOLERANCE`] = 1e-6 of
//! their scale: over the span in which a start from state 0 decays to that
//! (its closed loop's, measured as the lag weights are, or 14 evidence
//! memories, e^-14 < 1e-6, the longer; plus L + 1), the whole window when
//! that is longer (measured: warming over the whole 90 s window at each 30 s
//! refit tripled the per-sample cost). The output of such a model differs
//! from an always-run one's by 1e-6 of the motion at the handover, and less
//! after it (measured against 1e-12: at most 3e-5 deg/s on 10-minute
//! simulated swings, drives and sweeps, against noise of 0.3). At 1e-12 the
//! warm-up was twice as long, and at 1 kHz it was most of the stream's
//! work: the closed loop of a swing's model there decays to 1e-12 in
//! 35,000-83,000 samples, stepped by each of the ladder's five filters at
//! each refit, one every 30,000 samples pushed. The output then fades
//! linearly from the old model's estimate to the new one's over `blend`
//! samples (both run meanwhile), so a change of model is no step in the
//! output.
//!
//! Until the first model takes over (`warmup + handover` samples), the output
//! is the input, delayed by L: never worse than raw, and it fades into the
//! model's output like any change of model.
//!
//! # Refit cost and where it runs
//! A fit costs a Whittle evaluation per order and grid point on the
//! periodogram pooled to about B / 6 bins (the lowest 128 whole:
//! [`crate::kalman::fit_spectrum`]), one on every bin (O(B p)) per order at
//! its coarse optimum, and a golden-section refinement of the two best
//! orders (O(B p) per step); taking over costs O(p) per sample of the span it is warmed over
//! (each filter's step and evidence; the shares, an `exp` per filter, only
//! over the last L + 1 samples and where a restart's decision needs them:
//! `Estimator::step_unread`, the same bits; at 1 kHz that took
//! `stream_profile` from 8.1e5 to 1.08e6 samples/s on one machine).
//! With `refit = inline` the fit runs inside the push that starts it and
//! that push takes its time (bounded by B and the window, never by the
//! stream's length); with `refit = thread` it runs on a `std` thread started
//! at that push, and the push `handover` later joins it (waiting only if it
//! has not finished). Both give the same bits: the model and the sample at
//! which it takes over depend on the data alone.
//!
//! At 100 Hz a fit every 30 s is most of the stream's cost past the
//! filters (a block of B = 8192 samples is 82 s there, so most fits see the
//! periodogram of the fit before, with newer autocovariances). Three ways to
//! spend less were measured against this schedule (`stream_profile 100 0`
//! under callgrind, and `benches/stream_quality.py`, 3 seeds, both runs),
//! and left out:
//! - fitting only where the average periodogram has a block the last fit
//!   did not have (at 100 Hz one fit per block): 785M -> 492M instructions,
//!   5.2-5.5e5 -> 7.6-8.8e5 samples/s on one machine, but the 3dm-10a
//!   sweeps 3-11% worse at every lag and the geometric mean over the cases
//!   0.3-0.9% worse;
//! - between blocks, refitting only the order in use (its R and AR part
//!   from the newer autocovariances): 660M, but the slow sweeps 8-42% worse,
//!   the geometric mean 1.7-3.1% (the order and the AR part go together);
//! - the exact fits' longer grid of alpha (17 points, [`crate::kalman`]) in
//!   the scan: the blind geometric mean 0.4-0.5% better at lags of 0.1 s and
//!   more, the same at lag 0, real-noise swings 2.6% worse at lag 0, at a
//!   third more of the scan's cost.
//!
//! With a noise model whose white level exceeds R_max of an order (and
//! a noise not band-limited, above), R is lowered to 1 - 10^-4.1 of
//! R_max. On a swing the whole record's exact
//! fit sits at 1 - 2.6e-6 (AR(10), q = 1.2e-6 (deg/s)^2: its causal filter 0.054
//! deg/s against the stream's 0.10), but lowering R only to 1 - 10^-6.1 of
//! R_max made the stream worse on that swing (lag 0 17%) and on the whole
//! model run (geometric mean 2.6-3.3%, ramps 22-35%): a window's
//! autocovariances do not carry a line's sharpness as the whole record's do.
//! Fitting the last 16,384 samples of the window by the exact likelihood
//! instead ([`crate::kalman::fit_ar_plus_noise`], blind, the R cap kept)
//! was 10x slower and worse on nearly every case, the swing too (lag 0
//! 29%, still records 4-6x): without the smoothness rule the still fits
//! flip to R -> 0. With that rule (the largest R on the exact fits' grid
//! within 1 nat, by the exact likelihood) it was mixed, and as slow: the
//! sweeps 3-25% and the real-noise two tones 5-27% better at every lag
//! (lag 0 beat the causal peers on 13 cases instead of 9); swings, drives,
//! ramps, steps and the real still records 2-34% worse at lag 0; the
//! geometric mean 3.3% worse at lag 0 and within 0.2% at 1-2 s.
//!
//! Compiling for the machine's own processor (`-C target-cpu=native`, AVX2)
//! did not change the stream's time.
//!
//! # Conventions
//! Samples are rows of `axes` values (one per axis); blocks are rows one after
//! another. Memory per axis: the window (2 x `window` values), one block's
//! FFT buffers and average periodogram (about 2.5 B values), and per filter
//! 6 (L + 1) values for the rings plus the weights; it never grows with the
//! stream. A non-finite value is an error naming the axis and the
//! sample's index, and leaves the stream as it was (the caller may push a
//! substitute, e.g. the previous sample); a block is checked whole before any
//! of it is used.

use std::thread::JoinHandle;

use crate::config::{Config, RefitMode, StreamConfig};
use crate::error::Error;
use crate::kalman::{NoiseFit, StateSpace, SteadyState, Whittle, fit_spectrum, noise_bound};
use crate::model::autocovariance;
use crate::noise_model::{NoiseModel, per_axis};

/// Blind, the white level (variance) of a band-limited noise from the
/// window `y` (module doc, "band-limited noise"): the third least of the
/// densities of the middle band of its stillest windows
/// ([`crate::noise::still_band_densities`]) where they are flat,
/// where both the whiteness of those windows and that of the finest scale
/// are below [`crate::noise::BAND_LIMITED_WHITENESS`]; None elsewhere, or
/// with fewer than [`BAND_WINDOWS`] windows. The windows are chosen by their
/// neighbours' first differences (the stream has no IMF_1): 10% of them, at
/// least [`crate::noise::MIN_STILL_WINDOWS`]. O(len y).
fn band_level(y: &[f64]) -> Option<f64> {
    use crate::noise::{
        BAND_LIMITED_WHITENESS, MIN_STILL_WINDOWS, QUANTILE, WINDOW, finest_scale,
        still_band_densities, still_whiteness, stillest_of, window_levels,
    };
    let m = y.len() / WINDOW;
    if m < BAND_WINDOWS {
        return None;
    }
    if finest_scale(y).is_none_or(|f| f.whiteness >= BAND_LIMITED_WHITENESS) {
        return None;
    }
    // First differences, one per sample (the first window's first is 0).
    let d: Vec<f64> = std::iter::once(0.0)
        .chain(y.windows(2).map(|w| w[1] - w[0]))
        .collect();
    let k = ((m as f64 * QUANTILE) as usize).max(MIN_STILL_WINDOWS);
    let windows = stillest_of(&window_levels(&d), k);
    if still_whiteness(y, &windows).is_none_or(|w| w >= BAND_LIMITED_WHITENESS) {
        return None;
    }
    // A noise's density is flat below the filter's corner; a motion that
    // fills every window (a walk) is not. Of the flat bins, the third
    // least: a tone raises up to 4 of the 7 (the taper's main lobe), and
    // the least of 7 means over 16 windows reads a third low.
    let mut bins = still_band_densities(y, &windows);
    bins.sort_by(f64::total_cmp);
    let (least, most) = (*bins.first()?, *bins.last()?);
    (least > 0.0 && most <= BAND_FLATNESS * least).then(|| bins[(bins.len() - 1) / 3])
}

/// How far the densities of [`band_level`]'s bins may spread (largest over
/// least) for a band-limited noise: 16 windows' means scatter by about
/// +-25% each, and a corner at fs/10, below the band's top bin (fs/8),
/// takes that bin down by (fs/8 / fs/10)^4 = 2.4 for a 2nd-order filter.
const BAND_FLATNESS: f64 = 4.0;

/// Fewest windows of [`crate::noise::WINDOW`] samples from which
/// [`band_level`] reads a level: twice the stillest it takes.
const BAND_WINDOWS: usize = 2 * crate::noise::MIN_STILL_WINDOWS;

/// The last `cap` values of a series, each written twice so that any run of
/// the newest m <= cap values is one contiguous slice, oldest first.
#[derive(Debug, Clone)]
struct Recent {
    buf: Vec<f64>,
    cap: usize,
    head: usize,
    len: usize,
}

impl Recent {
    fn new(cap: usize) -> Self {
        Recent {
            buf: vec![0.0; 2 * cap],
            cap,
            head: 0,
            len: 0,
        }
    }

    #[inline]
    fn push(&mut self, v: f64) {
        self.buf[self.head] = v;
        self.buf[self.head + self.cap] = v;
        self.head += 1;
        if self.head == self.cap {
            self.head = 0;
        }
        if self.len < self.cap {
            self.len += 1;
        }
    }

    /// The newest `m` values (m <= len), oldest first.
    #[inline]
    fn last(&self, m: usize) -> &[f64] {
        let end = self.head + self.cap;
        &self.buf[end - m..end]
    }
}

/// The least of the last `cap` values pushed, in O(1) amortised per push
/// (a monotone queue in a fixed ring: no allocation after construction).
#[derive(Debug, Clone)]
struct MinWindow {
    /// (push number, value), increasing in both from front to back.
    ring: Vec<(u64, f64)>,
    front: usize,
    len: usize,
    pushed: u64,
}

impl MinWindow {
    fn new(cap: usize) -> Self {
        MinWindow {
            ring: vec![(0, 0.0); cap],
            front: 0,
            len: 0,
            pushed: 0,
        }
    }

    #[inline]
    fn push(&mut self, v: f64) {
        let cap = self.ring.len();
        // Indices below 2 cap wrap by one subtraction (no division per sample).
        let at = |i: usize| if i >= cap { i - cap } else { i };
        while self.len > 0 && self.ring[at(self.front + self.len - 1)].1 >= v {
            self.len -= 1;
        }
        if self.len > 0 && self.ring[self.front].0 + cap as u64 <= self.pushed {
            self.front = at(self.front + 1);
            self.len -= 1;
        }
        self.ring[at(self.front + self.len)] = (self.pushed, v);
        self.len += 1;
        self.pushed += 1;
    }

    /// The least of the last `cap` values (of all, if fewer).
    #[inline]
    fn min(&self) -> f64 {
        self.ring[self.front].1
    }
}

/// A filter's state vector (x_t, .., x_{t-p+1}) at an offset into a longer
/// buffer: the companion form's shift of the state by one place is one step
/// of the offset back, and only every [`SLIDE`] steps a copy of p - 1 values
/// to the buffer's end, where a shift of p values per sample was a call to
/// `memcpy` per filter and sample.
#[derive(Debug, Clone)]
struct Slide {
    buf: Vec<f64>,
    off: usize,
    p: usize,
}

/// Steps of a [`Slide`] between two copies.
const SLIDE: usize = 64;

impl Slide {
    fn new(p: usize) -> Self {
        Slide {
            buf: vec![0.0; SLIDE + p],
            off: SLIDE,
            p,
        }
    }

    #[inline]
    fn state(&self) -> &[f64] {
        &self.buf[self.off..self.off + self.p]
    }

    fn set(&mut self, v: &[f64]) {
        let off = self.off;
        self.buf[off..off + self.p].copy_from_slice(v);
    }

    /// The steady-state filter step (the arithmetic of the offline filter's
    /// steady part, in the same order, so the same bits) on the mean-removed
    /// observation `y`: the state becomes s_{t+1|t}; returns the innovation.
    #[inline]
    fn step(&mut self, phi: &[f64], k: &[f64], y: f64) -> f64 {
        let p = self.p;
        let s = &mut self.buf[self.off..self.off + p];
        let e = y - s[0];
        // s_{t|t} = s_{t|t-1} + K e, in place.
        for (v, &g) in s.iter_mut().zip(&k[..p]) {
            *v += g * e;
        }
        let x0: f64 = phi[..p].iter().zip(s.iter()).map(|(a, b)| a * b).sum();
        if self.off == 0 {
            self.buf.copy_within(0..p - 1, SLIDE + 1);
            self.off = SLIDE;
        } else {
            self.off -= 1;
        }
        self.buf[self.off] = x0;
        e
    }
}

/// One model running on one axis: the filter's state, its last L + 1
/// predictions and innovations, the fixed-lag weights.
#[derive(Debug)]
struct Filter {
    mean: f64,
    ss: SteadyState,
    weights: Vec<f64>,
    /// The weights a sample L back uses, and [`expected_d2`] for them.
    lag_terms: usize,
    d2_lag: f64,
    /// -ln S / 2: the constant part of each innovation's log-likelihood.
    half_log_s: f64,
    inv_s: f64,
    /// The prediction s_{t|t-1}.
    xp: Slide,
    pred: Recent,
    innov: Recent,
}

impl Filter {
    fn new(model: &StateSpace, mean: f64, lag: usize) -> Self {
        Self::of(model.steady_state(), mean, lag)
    }

    /// The filter of a steady state already solved.
    fn of(ss: SteadyState, mean: f64, lag: usize) -> Self {
        let weights = ss.lag_weights(lag);
        let p = ss.order();
        let s = ss.innovation_variance();
        let lag_terms = weights.len().min(lag + 1);
        let d2_lag = expected_d2(&ss, &weights[..lag_terms]);
        Filter {
            mean,
            lag_terms,
            d2_lag,
            half_log_s: -0.5 * s.ln(),
            inv_s: 1.0 / s,
            ss,
            weights,
            xp: Slide::new(p),
            pred: Recent::new(lag + 1),
            innov: Recent::new(lag + 1),
        }
    }

    /// One sample; returns the innovation's log-likelihood (without the
    /// constant -ln(2 pi) / 2).
    #[inline]
    fn step(&mut self, y: f64) -> f64 {
        let x0 = self.xp.state()[0];
        let e = self.xp.step(self.ss.phi(), self.ss.k(), y - self.mean);
        self.pred.push(x0);
        self.innov.push(e);
        self.half_log_s - 0.5 * e * e * self.inv_s
    }

    /// [`expected_d2`] of the estimate of the sample `back` steps before
    /// the newest (O(1) at back = L, where the stream reads it per sample).
    #[inline]
    fn expected_d2(&self, back: usize) -> f64 {
        let m = self.weights.len().min(back + 1);
        if m == self.lag_terms {
            self.d2_lag
        } else {
            expected_d2(&self.ss, &self.weights[..m])
        }
    }

    /// The estimate of the sample `back` steps before the newest, from every
    /// innovation up to the newest (back <= L, back < samples stepped).
    #[inline]
    fn estimate(&self, back: usize) -> f64 {
        let x0 = self.pred.last(back + 1)[0];
        let e = self.innov.last(back + 1);
        let m = self.weights.len().min(back + 1);
        self.mean + x0 + dot(&self.weights[..m], &e[..m])
    }
}

/// The mean square of a fixed-lag estimate's difference from the input,
/// E (x_{tau|tau+m-1} - y_tau)^2 = R - P_s, where a model holds. P_s is the
/// estimate's error variance, P_00 less S sum_{k<m} c_k^2 (`weights` are
/// c_0..c_{m-1}; each innovation e_{tau+k}, of variance S, explains
/// (c_k S)^2 / S of P_00); and E (x^ - x) v = P_s for the minimum-variance
/// linear estimate, so E (x^ - x - v)^2 = P_s - 2 P_s + R. It is also
/// R (1 - h), h the estimate's weight on y_tau itself: the guard of
/// [`Axis::guarded`] rests on both readings.
fn expected_d2(ss: &SteadyState, weights: &[f64]) -> f64 {
    let s = ss.innovation_variance();
    let r = ss.r();
    let c2: f64 = weights.iter().map(|c| c * c).sum();
    r - (s - r) + s * c2
}

/// sum_k a_k b_k in four partial sums (k mod 4), added in a fixed order: a
/// single running sum is a chain of dependent additions (at a lag of 250
/// samples, 250 of them per filter and sample), the four chains run side by
/// side. Deterministic, like every sum here.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Gains on the observation of the fitted model's faster variants (the same
/// AR part, the process noise raised until the gain is reached).
const LADDER: [f64; 4] = [0.5, 0.9, 0.99, 0.999];
/// The slower variants' process noise, as a share of the fitted model's.
const SLOW_RUNGS: &[f64] = &[1.0 / 256.0, 1.0 / 16.0];
/// Memory (samples) and margin of the guard ([`Axis::guarded`]).
const GUARD_MEMORY: f64 = 16.0;
const GUARD_MARGIN: f64 = 2.0;
/// Memory (samples) and margin (standard errors) of the guard's local mean.
const BIAS_MEMORY: f64 = 128.0;
const BIAS_MARGIN: f64 = 3.0;
/// Prior log-odds of the fitted model against each faster variant.
const PRIOR_LOG_ODDS: f64 = 4.6; // ln 100
/// A fit's white level may exceed the least one fitted before by this
/// factor at most (module doc).
const R_CAP: f64 = 2.0;
/// The long memory's noise bound may fall to this share of the average
/// periodogram's before the fit takes the periodogram's autocovariances
/// ([`consistent_autocovariances`]).
const SPECTRUM_AGREEMENT: f64 = 0.5;
/// Below this share the fitted filter is restarted from the likeliest one.
const RESTART_SHARE: f64 = 1e-3;
/// Relative error to which a new model's warm-up forgets its start (module
/// doc, "The model follows the signal").
pub const WARM_TOLERANCE: f64 = 1e-6;

/// A fitted model and its faster variants ([`LADDER`]), each weighted by the
/// evidence of its recent innovations (module doc).
#[derive(Debug)]
struct Estimator {
    fit: NoiseFit,
    /// Index of the fitted model's filter (slower variants before it).
    fitted: usize,
    /// The slower variants (slowest first), the fitted filter, the faster
    /// ones.
    filters: Vec<Filter>,
    /// Exponentially forgotten log-likelihood of each filter, and its prior.
    ll: Vec<f64>,
    prior: Vec<f64>,
    forget: f64,
    /// The bound on d of [`Estimator::step_unread`] above which no share
    /// restarts a filter: ln(k RESTART_SHARE) and its margin.
    no_restart_above: f64,
    /// Each filter's share at each of the last L + 1 samples, and the least
    /// of them.
    shares: Vec<Recent>,
    least: Vec<MinWindow>,
    /// Scratch: the shares of this sample.
    w: Vec<f64>,
}

/// Raises `model`'s process noise from q_0 (its own) to q_k = q_0 2^k, k the
/// least with gain(q_k) >= `target` or q_k >= `q_cap`, and returns that
/// steady state; `short` when gain(q_0) is known to fall short already. The
/// same k as stepping k = 0, 1, 2, .. (one steady state each), found by
/// bisection: the gain grows with q, and it is at least q / (q + R), the
/// prediction variance being at least q, so k lies at or below the least h
/// with q_h / (q_h + R) >= target, or q_h >= `q_cap`; about log2 h steady
/// states instead of k + 1 (`stream_profile 1000 0.25` under callgrind: 834
/// steady states over its 34 refits stepping, 363 so, the fitted models'
/// own included). A bound the solver's rounding breaks is caught: then the
/// steps go on from h. q_0 2^k is computed as q_0 times an exact power of 2,
/// the bits of k doublings.
fn raise_to_gain(model: &mut StateSpace, target: f64, q_cap: f64, short: bool) -> SteadyState {
    let (q0, r) = (model.ar.sigma2, model.r);
    let q = |k: usize| q0 * 2f64.powi(k as i32);
    let mut solve = |k: usize| {
        model.ar.sigma2 = q(k);
        model.steady_state()
    };
    let reached = |k: usize, ss: &SteadyState| ss.gain() >= target || q(k) >= q_cap;
    let mut h = 0;
    while !(q(h) >= q_cap || q(h) / (q(h) + r) >= target) && h < 2100 {
        h += 1;
    }
    let (mut lo, mut hi) = (usize::from(short), h);
    let mut at_hi = solve(hi);
    if lo > hi || !reached(hi, &at_hi) {
        // The bound failed to the solver's rounding: step on from h.
        while !reached(hi, &at_hi) {
            hi += 1;
            at_hi = solve(hi);
        }
        model.ar.sigma2 = q(hi);
        return at_hi;
    }
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        let ss = solve(mid);
        if reached(mid, &ss) {
            (hi, at_hi) = (mid, ss);
        } else {
            lo = mid + 1;
        }
    }
    model.ar.sigma2 = q(hi);
    at_hi
}

impl Estimator {
    fn new(fit: NoiseFit, lag: usize, memory: usize, ladder: bool) -> Self {
        let slow = Filter::new(&fit.model, fit.mean, lag);
        let mut filters = vec![];
        // The slower variants first, slowest first (module doc).
        for &f in SLOW_RUNGS.iter().filter(|_| ladder) {
            let mut m = fit.model.clone();
            m.ar.sigma2 *= f;
            filters.push(Filter::new(&m, fit.mean, lag));
        }
        let fitted = filters.len();
        let mut model = fit.model.clone();
        let mut gain = slow.ss.gain();
        filters.push(slow);
        for &target in LADDER.iter().filter(|_| ladder) {
            if gain >= target {
                continue;
            }
            // The process noise raised by factors of 2 until the gain is
            // reached, from at least 1e-6 R: a model fitted on a still
            // stretch may have q ~ 0, from which a bound relative to q alone
            // would never get there.
            // Only the steady state is solved in the search; the filter
            // (lag weights, rings) is built once at the end, from the
            // steady state found.
            let r = fit.model.r.max(f64::MIN_POSITIVE);
            let from = model.ar.sigma2.max(1e-6 * r);
            // The gain at `from` is known to fall short when it is the last
            // model's (the fitted one, or the previous rung).
            let short = from == model.ar.sigma2;
            model.ar.sigma2 = from;
            let ss = raise_to_gain(&mut model, target, 1e12 * r, short);
            gain = ss.gain();
            filters.push(Filter::of(ss, fit.mean, lag));
        }
        let k = filters.len();
        let mut prior = vec![-PRIOR_LOG_ODDS; k];
        // The slower variants start level with the fitted model.
        for p in &mut prior[..=fitted] {
            *p = 0.0;
        }
        Estimator {
            fit,
            fitted,
            filters,
            ll: vec![0.0; k],
            prior,
            forget: 1.0 - 1.0 / memory as f64,
            no_restart_above: (k as f64 * RESTART_SHARE).ln() + 1e-6,
            shares: (0..k).map(|_| Recent::new(lag + 1)).collect(),
            least: (0..k).map(|_| MinWindow::new(lag + 1)).collect(),
            w: vec![0.0; k],
        }
    }

    /// Steps every filter and its evidence: leaves Lambda_i + pi_i in `w`
    /// and returns the likeliest filter.
    #[inline]
    fn evidence(&mut self, y: f64) -> usize {
        let mut best = 0;
        for i in 0..self.filters.len() {
            let l = self.filters[i].step(y);
            self.ll[i] = self.forget * self.ll[i] + l;
            self.w[i] = self.ll[i] + self.prior[i];
            if self.w[i] > self.w[best] {
                best = i;
            }
        }
        best
    }

    /// The shares w_i from the evidence in `w` (the likeliest `best`).
    #[inline]
    fn normalise(&mut self, best: usize) {
        let top = self.w[best];
        let mut total = 0.0;
        for v in self.w.iter_mut() {
            // exp(-700) is 0 in f64 terms beside the best's 1: no call.
            *v = if *v - top > -700.0 {
                (*v - top).exp()
            } else {
                0.0
            };
            total += *v;
        }
        for v in self.w.iter_mut() {
            *v /= total;
        }
    }

    /// Restarts from the shares in `w` (normalised; the likeliest `best`),
    /// each restarted filter taking `best`'s state and evidence and giving
    /// its share to it. When the fitted model has lost the signal (a step, a
    /// burst, motion after a still warm-up), it and every filter slower than
    /// `best` restart; otherwise a slower variant slower than `best` whose
    /// own share fell below [`RESTART_SHARE`] restarts alone.
    #[inline]
    fn decide(&mut self, best: usize) {
        let f = self.fitted;
        let lost = self.w[f] < RESTART_SHARE && best > f;
        if !lost && f == 0 {
            return;
        }
        let (slower, rest) = self.filters.split_at_mut(best);
        for (i, filter) in slower.iter_mut().enumerate() {
            if lost || (i < f && self.w[i] < RESTART_SHARE) {
                filter.xp.set(rest[0].xp.state());
                self.ll[i] = self.ll[best];
                self.w[best] += self.w[i];
                self.w[i] = 0.0;
            }
        }
    }

    #[inline]
    fn step(&mut self, y: f64) {
        let best = self.evidence(y);
        self.normalise(best);
        self.decide(best);
        for ((r, m), &v) in self.shares.iter_mut().zip(&mut self.least).zip(&self.w) {
            r.push(v);
            m.push(v);
        }
    }

    /// [`step`](Self::step) for a sample whose shares are never read (a
    /// warm-up's samples before its last L + 1, [`Axis::adopt`]): the same
    /// filters, evidence and restarts, the shares computed only where a
    /// restart's decision needs them. With d_i = Lambda_i + pi_i less the
    /// likeliest's and k filters, w_i = e^d_i / total, 1 <= total <= k (the
    /// likeliest's term is e^0 = 1, each other one at most 1): w_i is not
    /// below [`RESTART_SHARE`] when e^d_i >= k RESTART_SHARE. So where that
    /// holds, with a margin of 1e-6 in d far above the rounding of `exp`
    /// and of the sum, for every filter whose share can restart one (the
    /// fitted one and the slower variants, those slower than the likeliest),
    /// nothing restarts, as in `step`; elsewhere the shares are computed
    /// and decided as there. (Warming a new model is most of a refit's cost
    /// at 1 kHz; the shares' `exp` calls were about a third of a step.)
    fn step_unread(&mut self, y: f64) {
        let best = self.evidence(y);
        let top = self.w[best];
        if self.w[..best.min(self.fitted + 1)]
            .iter()
            .any(|&v| v - top <= self.no_restart_above)
        {
            self.normalise(best);
            self.decide(best);
        }
    }

    /// Samples (at most `cap`) after which a start from state 0 and no
    /// evidence is forgotten to [`WARM_TOLERANCE`]: the fitted filter's
    /// closed-loop decay (the span of its lag weights, cut there; the faster
    /// ones decay sooner, and a slower variant whose start is not yet
    /// forgotten loses the evidence and restarts from the likeliest, so it
    /// is not waited for: its span took `stream_profile 1000 0.25` from
    /// 1.0-1.1e6 to 0.54-0.84e6 samples/s), or the evidence memories that take e^-m below it (m = 14 for
    /// 1e-6), whichever is longer, plus the L + 1 samples the shares are kept
    /// over.
    fn settling(&self, cap: usize, lag: usize, memory: usize) -> usize {
        let decay = self.filters[self.fitted]
            .ss
            .lag_weight_count(cap, WARM_TOLERANCE);
        let memories = (-WARM_TOLERANCE.ln()).ceil() as usize;
        (decay.max(memories * memory) + lag + 1).min(cap)
    }

    /// The estimate of the sample `back` steps before the newest: the
    /// filters' fixed-lag estimates weighted by each one's least share from
    /// that sample to the newest. A filter's smoothing sum is only as good as
    /// its model over all the innovations it adds up: one that lost the
    /// evidence (or restarted: share 0) anywhere after the sample drops out.
    #[inline]
    fn estimate(&self, back: usize) -> (f64, f64) {
        let (mut sum, mut d2, mut total) = (0.0, 0.0, 0.0);
        for (i, f) in self.filters.iter().enumerate() {
            let w = if back + 1 == self.shares[i].cap {
                self.least[i].min()
            } else {
                self.shares[i]
                    .last(back + 1)
                    .iter()
                    .fold(1.0f64, |m, &v| m.min(v))
            };
            if w > 1e-12 {
                sum += w * f.estimate(back);
                d2 += w * f.expected_d2(back);
                total += w;
            }
        }
        if total > 0.0 {
            (sum / total, d2 / total)
        } else {
            let last = self.filters.len() - 1;
            let f = &self.filters[last];
            (f.estimate(back), f.expected_d2(back))
        }
    }
}

/// A fit on its way: done already (inline), or on a thread.
#[derive(Debug)]
enum Job {
    Done(Option<NoiseFit>),
    Thread(JoinHandle<Option<NoiseFit>>),
}

impl Job {
    fn result(self) -> Option<NoiseFit> {
        match self {
            Job::Done(f) => f,
            // A panicking fit is a lost refit: the old model stays.
            Job::Thread(h) => h.join().ok().flatten(),
        }
    }
}

/// Exponentially weighted mean and autocovariances (lags 0..=pmax) of all
/// the samples so far, with memory `1 / (1 - lambda)` samples: O(pmax) per
/// sample. Samples are taken about the first one, so that a large mean does
/// not cancel the variance.
#[derive(Debug, Clone)]
struct History {
    lambda: f64,
    origin: Option<f64>,
    /// Weights of the mean and of each lag's products.
    w: Vec<f64>,
    sum: f64,
    products: Vec<f64>,
    lagged: Recent,
}

impl History {
    fn new(max_lag: usize, lambda: f64) -> Self {
        History {
            lambda,
            origin: None,
            w: vec![0.0; max_lag + 1],
            sum: 0.0,
            products: vec![0.0; max_lag + 1],
            lagged: Recent::new(max_lag + 1),
        }
    }

    #[inline]
    fn push(&mut self, y: f64) {
        let c = *self.origin.get_or_insert(y);
        let v = y - c;
        self.lagged.push(v);
        let l = self.lambda;
        self.sum = l * self.sum + v;
        let m = self.lagged.len;
        let recent = self.lagged.last(m);
        for k in 0..m {
            self.w[k] = l * self.w[k] + 1.0;
            self.products[k] = l * self.products[k] + v * recent[m - 1 - k];
        }
    }

    /// (mean, autocovariances at lags 0..=max_lag).
    fn moments(&self) -> (f64, Vec<f64>) {
        let mean = self.sum / self.w[0];
        let gamma = self
            .products
            .iter()
            .zip(&self.w)
            .map(|(p, w)| if *w > 0.0 { p / w - mean * mean } else { 0.0 })
            .collect();
        (mean + self.origin.unwrap_or(0.0), gamma)
    }
}

/// The average periodogram of the blocks, with the FFT plan and buffers of
/// one block.
struct Blocks {
    average: Whittle,
    /// The Hann window w_k = sin^2(pi k / n) of a block.
    taper: Vec<f64>,
    fft: std::sync::Arc<dyn realfft::RealToComplex<f64>>,
    input: Vec<f64>,
    output: Vec<rustfft::num_complex::Complex<f64>>,
    scratch: Vec<rustfft::num_complex::Complex<f64>>,
}

impl Blocks {
    fn new(n: usize) -> Self {
        let fft = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(n);
        Blocks {
            average: Whittle::empty(n),
            taper: (0..n)
                .map(|k| (std::f64::consts::PI * k as f64 / n as f64).sin().powi(2))
                .collect(),
            input: fft.make_input_vec(),
            output: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            fft,
        }
    }
}

impl std::fmt::Debug for Blocks {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Blocks")
            .field("len", &self.input.len())
            .field("weight", &self.average.weight())
            .finish()
    }
}

/// One axis of the stream.
#[derive(Debug)]
struct Axis {
    window: Recent,
    history: History,
    /// Average periodogram of the blocks so far (exponential memory).
    blocks: Blocks,
    /// The model in use (None: the input passes through).
    current: Option<Estimator>,
    /// The model being faded out (its own None: the pass-through), and how
    /// many of the blend's samples have been given.
    fading: Option<(Option<Estimator>, usize)>,
    /// The next model, and the sample index at which it takes over.
    pending: Option<(u64, Job)>,
    /// White noise variance of the axis's noise model, if any.
    white: Option<f64>,
    /// The least white level fitted so far (module doc).
    r_floor: Option<f64>,
    refits: u64,
    /// The guard's exponentially weighted means of (output - input)^2 and
    /// of its expectation under the models.
    guard_d2: f64,
    guard_expected: f64,
    /// The guard's exponentially weighted mean of (output - input).
    bias: f64,
}

/// Sizes in samples, from [`StreamConfig`] and the rate.
#[derive(Debug, Clone, Copy)]
struct Sizes {
    lag: usize,
    refit_every: usize,
    warmup: usize,
    handover: usize,
    blend: usize,
    max_order: usize,
    lambda: f64,
    /// Length of the blocks of the average periodogram.
    block: usize,
    /// Memory of the evidence for each filter of a model.
    evidence: usize,
    ladder: bool,
}

/// A streaming denoiser for `axes` axes at a fixed rate (module doc).
#[derive(Debug)]
pub struct Stream {
    fs: f64,
    sizes: Sizes,
    mode: RefitMode,
    axes: Vec<Axis>,
    /// Samples pushed so far.
    seen: u64,
    /// The number of samples at which the next fit starts.
    next_fit: u64,
    out: Vec<f64>,
    finished: bool,
}

fn samples(field: &'static str, seconds: f64, fs: f64, min: usize) -> Result<usize, Error> {
    let n = (seconds * fs).round();
    if !(n >= min as f64) || n > (1u64 << 40) as f64 {
        return Err(Error::Config {
            field,
            value: seconds.to_string(),
            reason: if n > (1u64 << 40) as f64 {
                "is more samples than a stream can hold at this rate"
            } else {
                "is too short at this rate (see the stream module doc for the least lengths)"
            },
        });
    }
    Ok(n as usize)
}

impl Stream {
    /// A stream of `axes` axes at `fs` Hz with the settings of `cfg.stream`,
    /// the AR orders of `cfg.denoise.ar_max_order` and, when given, the white
    /// level of `cfg.denoise.noise` (one model for all axes or one per axis).
    /// Least lengths at this rate: the window holds at least L + 1 and 64
    /// samples, the warm-up at least 8 x the largest order and 64 samples.
    pub fn new(axes: usize, fs: f64, cfg: &Config) -> Result<Self, Error> {
        if !(fs.is_finite() && fs > 0.0) {
            return Err(Error::SampleRate(fs));
        }
        if axes == 0 {
            return Err(Error::Config {
                field: "axes",
                value: "0".into(),
                reason: "a stream needs at least one axis",
            });
        }
        cfg.validate()?;
        let sc: &StreamConfig = &cfg.stream;
        let max_order = cfg.denoise.ar_max_order;
        let lag = samples("stream.lag", sc.lag, fs, 0)?;
        let window = samples("stream.window", sc.window, fs, 64.max(lag + 1))?;
        let sizes = Sizes {
            lag,
            refit_every: samples("stream.refit_every", sc.refit_every, fs, 1)?,
            warmup: samples("stream.warmup", sc.warmup, fs, 64.max(8 * max_order))?.min(window),
            handover: samples("stream.handover", sc.handover, fs, 0)?,
            blend: samples("stream.blend", sc.blend, fs, 0)?,
            max_order,
            lambda: (-1.0 / samples("stream.memory", sc.memory, fs, 1)? as f64).exp(),
            block: sc.fit_samples.min(window),
            evidence: ((0.5 * fs).round() as usize).max(16),
            ladder: sc.ladder,
        };
        let white: Vec<Option<f64>> = match &cfg.denoise.noise {
            Some(models) => per_axis(models, axes)?
                .iter()
                .map(|m: &NoiseModel| {
                    let s = m.white_sigma(fs);
                    Some(s * s)
                })
                .collect(),
            None => vec![None; axes],
        };
        let axes = white
            .into_iter()
            .map(|white| Axis {
                window: Recent::new(window),
                history: History::new(max_order, sizes.lambda),
                blocks: Blocks::new(sizes.block),
                current: None,
                fading: None,
                pending: None,
                white,
                r_floor: None,
                refits: 0,
                guard_d2: 0.0,
                guard_expected: 0.0,
                bias: 0.0,
            })
            .collect::<Vec<_>>();
        let n = axes.len();
        Ok(Stream {
            fs,
            sizes,
            mode: sc.refit,
            axes,
            seen: 0,
            next_fit: sizes.warmup as u64,
            out: vec![0.0; n],
            finished: false,
        })
    }

    /// Number of axes.
    pub fn axes(&self) -> usize {
        self.axes.len()
    }

    /// Sampling rate, Hz.
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// The lag L in samples: the output for sample t comes with the push of
    /// sample t + L.
    pub fn lag(&self) -> usize {
        self.sizes.lag
    }

    /// Samples pushed so far.
    pub fn pushed(&self) -> u64 {
        self.seen
    }

    /// The model in use on `axis` (None during the warm-up), with the mean it
    /// runs around.
    pub fn model(&self, axis: usize) -> Option<(f64, &StateSpace)> {
        let e = self.axes.get(axis)?.current.as_ref()?;
        Some((e.fit.mean, &e.fit.model))
    }

    /// Models that have taken over on `axis` so far.
    pub fn refits(&self, axis: usize) -> u64 {
        self.axes.get(axis).map_or(0, |a| a.refits)
    }

    fn check(&self, values: &[f64], first_index: u64) -> Result<(), Error> {
        if self.finished {
            return Err(Error::StreamFinished);
        }
        let n = self.axes.len();
        if !values.len().is_multiple_of(n) {
            return Err(Error::SampleWidth {
                axes: n,
                got: values.len() % n,
            });
        }
        match values.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(Error::NonFinite {
                index: (first_index + (i / n) as u64) as usize,
                axis: Some(i % n),
                value: values[i],
            }),
            None => Ok(()),
        }
    }

    /// Pushes one sample (one value per axis). Returns the denoised sample L
    /// pushes ago, or `None` during the first L pushes.
    pub fn push(&mut self, sample: &[f64]) -> Result<Option<&[f64]>, Error> {
        if sample.len() != self.axes.len() {
            return Err(Error::SampleWidth {
                axes: self.axes.len(),
                got: sample.len(),
            });
        }
        self.check(sample, self.seen)?;
        let ready = self.advance(sample);
        Ok(ready.then_some(&self.out[..]))
    }

    /// Pushes whole rows from `input` (rows one after another) and writes the
    /// rows that become ready into `output`, which must hold as many values as
    /// `input`. Returns the number of rows written. The same bits as pushing
    /// the rows one at a time; a block with a non-finite value is refused
    /// whole.
    pub fn push_block(&mut self, input: &[f64], output: &mut [f64]) -> Result<usize, Error> {
        self.check(input, self.seen)?;
        if output.len() < input.len() {
            return Err(Error::OutputTooSmall {
                need: input.len(),
                got: output.len(),
            });
        }
        let n = self.axes.len();
        let mut rows = 0;
        for sample in input.chunks_exact(n) {
            if self.advance(sample) {
                output[rows * n..(rows + 1) * n].copy_from_slice(&self.out);
                rows += 1;
            }
        }
        Ok(rows)
    }

    /// Ends the stream: returns the last min(L, pushed) samples (rows one
    /// after another), each smoothed with every sample that came after it.
    /// Later pushes are an error.
    pub fn finish(&mut self) -> Vec<f64> {
        if self.finished {
            return Vec::new();
        }
        self.finished = true;
        let n = self.axes.len();
        let rows = (self.sizes.lag as u64).min(self.seen) as usize;
        let mut out = vec![0.0; rows * n];
        for (a, axis) in self.axes.iter_mut().enumerate() {
            for r in 0..rows {
                let back = rows - 1 - r;
                out[r * n + a] = axis.guarded(back, self.sizes);
            }
        }
        out
    }

    /// One sample through every axis; true when `out` holds a ready row.
    fn advance(&mut self, sample: &[f64]) -> bool {
        let t = self.seen;
        let sizes = self.sizes;
        for (a, axis) in self.axes.iter_mut().enumerate() {
            axis.window.push(sample[a]);
            axis.history.push(sample[a]);
            if (t + 1).is_multiple_of(sizes.block as u64) {
                axis.add_block(sizes);
            }
            if let Some(e) = axis.current.as_mut() {
                e.step(sample[a]);
            }
            if let Some((Some(e), _)) = axis.fading.as_mut() {
                e.step(sample[a]);
            }
            // A refit at the end of the warm-up and on the schedule after it;
            // the model takes over handover samples later.
            if t + 1 == self.next_fit {
                axis.start_fit(t + sizes.handover as u64, sizes, self.mode);
            }
            if axis.pending.as_ref().is_some_and(|(at, _)| *at == t) {
                let (_, job) = axis.pending.take().expect("checked above");
                axis.adopt(job.result(), sizes);
            }
            if t >= sizes.lag as u64 {
                self.out[a] = axis.guarded(sizes.lag, sizes);
                if let Some((_, done)) = axis.fading.as_mut() {
                    *done += 1;
                    if *done >= sizes.blend {
                        axis.fading = None;
                    }
                }
            }
        }
        if t + 1 == self.next_fit {
            self.next_fit += self.next_fit.min(sizes.refit_every as u64);
        }
        self.seen += 1;
        t >= sizes.lag as u64
    }
}

/// The long memory's autocovariances, unless their noise bound (the least
/// eigenvalue of their Toeplitz matrix, R_max of the fit) is below
/// [`SPECTRUM_AGREEMENT`] times the bound of the average periodogram's own
/// autocovariances ([`Whittle::autocovariance`]); then those (module doc,
/// "The model follows the signal").
fn consistent_autocovariances(spectrum: &Whittle, gamma: Vec<f64>) -> Vec<f64> {
    let from_spectrum = spectrum.autocovariance(gamma.len() - 1);
    if noise_bound(&gamma) < SPECTRUM_AGREEMENT * noise_bound(&from_spectrum) {
        from_spectrum
    } else {
        gamma
    }
}

impl Axis {
    /// The newest block's periodogram joins the average: its own mean
    /// removed, Hann-tapered (scaled by sqrt(8/3) to keep the power), so
    /// that a strong line (a swing) leaks less into the bins beside it
    /// (measured on a swing: RMSE 0.099 against 0.147 deg/s untapered). No
    /// allocation: the plan and buffers are the axis's own.
    fn add_block(&mut self, sizes: Sizes) {
        let y = self.window.last(sizes.block);
        let n = y.len();
        let m = y.iter().sum::<f64>() / n as f64;
        let scale = (8.0f64 / 3.0).sqrt();
        let b = &mut self.blocks;
        for ((dst, v), w) in b.input.iter_mut().zip(y).zip(&b.taper) {
            *dst = (v - m) * w * scale;
        }
        b.fft
            .process_with_scratch(&mut b.input, &mut b.output, &mut b.scratch)
            .expect("buffer lengths match the plan");
        b.average
            .add_spectrum(&b.output, sizes.lambda.powi(sizes.block as i32));
    }

    fn start_fit(&mut self, at: u64, sizes: Sizes, mode: RefitMode) {
        let len = self.window.len;
        let white = self.white;
        let p = sizes.max_order;
        // After the first block: the average periodogram and the long
        // memory's autocovariances; before it, the window's own.
        let history = (self.blocks.average.weight() > 0.0)
            .then(|| (self.blocks.average.clone(), self.history.moments()));
        let r_cap = self.r_floor.map(|r| R_CAP * r);
        let fit = move |y: &[f64]| {
            let (spectrum, (mu, gamma)) = match history {
                Some((spectrum, (mu, gamma))) => {
                    let gamma = consistent_autocovariances(&spectrum, gamma);
                    (spectrum, (mu, gamma))
                }
                None => {
                    let mu = y.iter().sum::<f64>() / y.len() as f64;
                    let yc: Vec<f64> = y.iter().map(|v| v - mu).collect();
                    (Whittle::new(&yc), (mu, autocovariance(&yc, p)))
                }
            };
            // Blind, a band level only where the spectrum's upper half is
            // below it as a low-pass leaves it (module doc); the windows are
            // read only where the spectrum's upper half is so below its
            // middle band.
            let white = white.or_else(|| {
                let high = spectrum.high_band_mean();
                let limit = crate::kalman::BAND_LIMITED;
                (high < limit * spectrum.band_mean(1.0 / 32.0, 1.0 / 8.0))
                    .then(|| band_level(y))
                    .flatten()
                    .filter(|&r| high < limit * r)
            });
            fit_spectrum(&spectrum, &gamma, mu, 1, p, white, r_cap)
        };
        let job = match mode {
            RefitMode::Inline => Job::Done(fit(self.window.last(len))),
            RefitMode::Thread => {
                let y = self.window.last(len).to_vec();
                Job::Thread(std::thread::spawn(move || fit(&y)))
            }
        };
        self.pending = Some((at, job));
    }

    /// The new model takes over: run over the window (the newest sample
    /// included, which every model in use has seen already), then faded in
    /// from the model in use; a model still fading from an earlier change
    /// leaves. Without a valid fit (e.g. a constant window) nothing changes.
    fn adopt(&mut self, fit: Option<NoiseFit>, sizes: Sizes) {
        let Some(fit) = fit else {
            return;
        };
        if fit.model.r > 0.0 {
            self.r_floor = Some(self.r_floor.map_or(fit.model.r, |f| f.min(fit.model.r)));
        }
        let mut est = Estimator::new(fit, sizes.lag, sizes.evidence, sizes.ladder);
        let warm = est.settling(self.window.len, sizes.lag, sizes.evidence);
        // Only the last L + 1 samples' shares are ever read (the output's
        // weights over the lag).
        let (unread, read) = self
            .window
            .last(warm)
            .split_at(warm.saturating_sub(sizes.lag + 1));
        for &y in unread {
            est.step_unread(y);
        }
        for &y in read {
            est.step(y);
        }
        let old = self.current.replace(est);
        self.fading = (sizes.blend > 0).then_some((old, 0));
        self.refits += 1;
    }

    /// The output for the sample `back` before the newest, its correction
    /// to the input shrunk where it is larger than the models explain
    /// (module doc, "The guard"). With `ladder` off, the models' output.
    fn guarded(&mut self, back: usize, sizes: Sizes) -> f64 {
        let (out, d2) = self.output(back, sizes.blend);
        if !sizes.ladder {
            return out;
        }
        let y = self.window.last(back + 1)[0];
        let d = out - y;
        let keep = 1.0 - 1.0 / GUARD_MEMORY;
        self.guard_d2 = keep * self.guard_d2 + (1.0 - keep) * d * d;
        self.guard_expected = keep * self.guard_expected + (1.0 - keep) * d2;
        let bound = GUARD_MARGIN * self.guard_expected;
        let mut o = if self.guard_d2 > bound {
            y + bound / self.guard_d2 * d
        } else {
            out
        };
        // The local mean of the difference (module doc, "The guard").
        let keep = 1.0 - 1.0 / BIAS_MEMORY;
        self.bias = keep * self.bias + (1.0 - keep) * (o - y);
        let r = self.current.as_ref().map_or(0.0, |e| e.fit.model.r);
        let excess = self.bias.abs() - BIAS_MARGIN * (r / (2.0 * BIAS_MEMORY - 1.0)).sqrt();
        if excess > 0.0 {
            o -= excess.copysign(self.bias);
        }
        o
    }

    /// The output for the sample `back` before the newest, and the
    /// expected square of its difference from the input under the models.
    fn output(&self, back: usize, blend: usize) -> (f64, f64) {
        let raw = || (self.window.last(back + 1)[0], 0.0);
        let new = self.current.as_ref().map_or_else(raw, |e| e.estimate(back));
        match &self.fading {
            Some((old, done)) => {
                let old = old.as_ref().map_or_else(raw, |e| e.estimate(back));
                let w = (*done + 1) as f64 / (blend + 1) as f64;
                (old.0 + w * (new.0 - old.0), old.1 + w * (new.1 - old.1))
            }
            None => new,
        }
    }
}

#[cfg(test)]
mod tests;
