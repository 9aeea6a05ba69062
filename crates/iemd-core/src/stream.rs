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
//! Why this estimator: it is the one candidate of the offline choice whose
//! exact fixed-lag form costs O(1) in the record's length per sample and that
//! needs no look-ahead beyond L: its model is fitted on the past window and
//! its error at every lag follows from that model. The gated spectral and STFT
//! candidates need their whole window (or record) before they give an output,
//! so their lag is fixed at a window length and their gate needs the spectrum
//! of samples not yet seen; interval thresholding needs a decomposition of
//! the record around each sample. `benches/stream_quality.py` prints the
//! resulting RMSE for each lag beside the causal peers and the offline default.
//!
//! # The model follows the signal
//! The stream keeps the last `window` samples of each axis. The first model is
//! fitted when `warmup` samples have arrived, then at twice, four times, ...
//! that count (each fit on all the samples so far while they fit in the
//! window), the step growing until it is `refit_every`, and every
//! `refit_every` from there: a short warm-up, and models that soon rest on
//! the whole window. A fit is [`crate::kalman::fit_ar_plus_noise`] on the window
//! (orders 1..=`denoise.ar_max_order` by BIC, R by maximum likelihood, the
//! likelihood on the oldest `fit_samples` of it), or with a noise model
//! (`denoise.noise`) [`crate::kalman::fit_ar_given_noise`] with R the model's
//! white level N^2 fs. The fitted model takes over `handover` samples after
//! the last sample it was fitted on: it is first run over the whole window
//! (up to the current sample) so that its state and its last L + 1
//! innovations are those of a filter that had always run, and the output then
//! fades linearly from the old model's estimate to the new one's over `blend`
//! samples (both run meanwhile), so a change of model is no step in the
//! output.
//!
//! Until the first model takes over (`warmup + handover` samples), the output
//! is the input, delayed by L: never worse than raw, and it fades into the
//! model's output like any change of model.
//!
//! # Refit cost and where it runs
//! A fit costs one FFT of the window, a Whittle evaluation per order and grid
//! point (O(fit_samples p)) and two exact profiles (O(fit_samples p^2) per
//! likelihood pass); taking over costs O(window p). With `refit = inline` the
//! fit runs inside the push that ends the fitted window and that push takes
//! its time (bounded by the window and `fit_samples`, never by the stream's
//! length); with `refit = thread` it runs on a `std` thread started at that
//! push, and the push `handover` later joins it (waiting only if it has not
//! finished). Both give the same bits: the model and the sample at which it
//! takes over depend on the data alone.
//!
//! # Conventions
//! Samples are rows of `axes` values (one per axis); blocks are rows one after
//! another. Memory per axis: the window (2 x `window` values), and per model
//! 2 x 2 (L + 1) values for the rings plus the weights; it never grows with
//! the stream. A non-finite value is an error naming the axis and the
//! sample's index, and leaves the stream as it was (the caller may push a
//! substitute, e.g. the previous sample); a block is checked whole before any
//! of it is used.

use std::thread::JoinHandle;

use crate::config::{Config, RefitMode, StreamConfig};
use crate::error::Error;
use crate::kalman::{NoiseFit, StateSpace, SteadyState, fit_ar_given_noise, fit_ar_plus_noise};
use crate::noise_model::{NoiseModel, per_axis};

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

/// A fitted model running on one axis: the filter's state, its last L + 1
/// predictions and innovations, the fixed-lag weights.
#[derive(Debug)]
struct Estimator {
    fit: NoiseFit,
    ss: SteadyState,
    weights: Vec<f64>,
    xp: Vec<f64>,
    xf: Vec<f64>,
    pred: Recent,
    innov: Recent,
}

impl Estimator {
    fn new(fit: NoiseFit, lag: usize) -> Self {
        let ss = fit.model.steady_state();
        let weights = ss.lag_weights(lag);
        let p = ss.order();
        Estimator {
            fit,
            ss,
            weights,
            xp: vec![0.0; p],
            xf: vec![0.0; p],
            pred: Recent::new(lag + 1),
            innov: Recent::new(lag + 1),
        }
    }

    #[inline]
    fn step(&mut self, y: f64) {
        let x0 = self.xp[0];
        let e = self.ss.step(y - self.fit.mean, &mut self.xp, &mut self.xf);
        self.pred.push(x0);
        self.innov.push(e);
    }

    /// The estimate of the sample `back` steps before the newest, from every
    /// innovation up to the newest (back <= L, back < samples stepped).
    #[inline]
    fn estimate(&self, back: usize) -> f64 {
        let x0 = self.pred.last(back + 1)[0];
        let e = self.innov.last(back + 1);
        let m = self.weights.len().min(back + 1);
        let s: f64 = self.weights[..m]
            .iter()
            .zip(&e[..m])
            .map(|(w, e)| w * e)
            .sum();
        self.fit.mean + x0 + s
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

/// One axis of the stream.
#[derive(Debug)]
struct Axis {
    window: Recent,
    /// The model in use (None: the input passes through).
    current: Option<Estimator>,
    /// The model being faded out (its own None: the pass-through), and how
    /// many of the blend's samples have been given.
    fading: Option<(Option<Estimator>, usize)>,
    /// The next model, and the sample index at which it takes over.
    pending: Option<(u64, Job)>,
    /// White noise variance of the axis's noise model, if any.
    white: Option<f64>,
    refits: u64,
}

/// Sizes in samples, from [`StreamConfig`] and the rate.
#[derive(Debug, Clone, Copy)]
struct Sizes {
    lag: usize,
    refit_every: usize,
    warmup: usize,
    handover: usize,
    blend: usize,
    fit_samples: usize,
    max_order: usize,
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
            fit_samples: sc.fit_samples,
            max_order,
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
                current: None,
                fading: None,
                pending: None,
                white,
                refits: 0,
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
        if values.len() % n != 0 {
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
        for (a, axis) in self.axes.iter().enumerate() {
            for r in 0..rows {
                let back = rows - 1 - r;
                out[r * n + a] = axis.output(back, self.sizes.blend);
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
                self.out[a] = axis.output(sizes.lag, sizes.blend);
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

impl Axis {
    fn start_fit(&mut self, at: u64, sizes: Sizes, mode: RefitMode) {
        let len = self.window.len;
        let white = self.white;
        let fit = move |y: &[f64]| match white {
            Some(r) => fit_ar_given_noise(y, 1, sizes.max_order, r, sizes.fit_samples),
            None => fit_ar_plus_noise(y, 1, sizes.max_order, sizes.fit_samples),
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
        let mut est = Estimator::new(fit, sizes.lag);
        for &y in self.window.last(self.window.len) {
            est.step(y);
        }
        let old = self.current.replace(est);
        self.fading = (sizes.blend > 0).then_some((old, 0));
        self.refits += 1;
    }

    /// The output for the sample `back` before the newest.
    fn output(&self, back: usize, blend: usize) -> f64 {
        let raw = || self.window.last(back + 1)[0];
        let new = self.current.as_ref().map_or_else(raw, |e| e.estimate(back));
        match &self.fading {
            Some((old, done)) => {
                let old = old.as_ref().map_or_else(raw, |e| e.estimate(back));
                let w = (*done + 1) as f64 / (blend + 1) as f64;
                old + w * (new - old)
            }
            None => new,
        }
    }
}

#[cfg(test)]
mod tests;
