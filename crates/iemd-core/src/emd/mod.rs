//! Empirical mode decomposition (Huang et al. 1998), as in Rilling, Flandrin and
//! Goncalves (2003).
//!
//! x(t) = sum_{i=1..n} IMF_i(t) + r(t), IMF_1 the highest-frequency mode.
//!
//! Sifting of a proto-IMF h:
//! 1. extrema of h ([`extrema`]); fewer than three, or no maximum or no minimum,
//!    and h cannot be sifted further;
//! 2. the `mirror_extrema` (default 2) extrema nearest each end are mirrored
//!    about the end extremum, or about the end sample when that lies beyond the
//!    envelope (the end sample then joins the mirrored set), so that the mirrored
//!    points lie outside the record (Rilling et al. 2003, the rule of PyEMD's
//!    `nbsym` and of the `emd` package);
//! 3. upper and lower envelopes U, L: not-a-knot cubic splines through the maxima
//!    and minima ([`spline`]);
//! 4. the stop rule ([`StopRule`]) is tested on h and m = (U + L)/2; if it does
//!    not hold, h <- h - m and the sifting repeats, up to `max_siftings`, where
//!    the proto-IMF is accepted with [`SiftStop::Cap`].
//!
//! The decomposition stops when the residue has fewer than three extrema
//! ([`DecompositionStop::FewExtrema`]), none at all (monotonic), or `max_imfs`
//! is reached. The residue is updated as r <- r - IMF, so the sum of the IMFs
//! and the residue reproduces x to rounding (about n_imfs ulp).
//!
//! Cost: one sifting is O(n) (extrema, two splines, the stop rule) with all
//! buffers reused; a decomposition is O(n * total siftings), with the number of
//! IMFs about log2(n). Axes of a recording are decomposed in parallel
//! ([`decompose_axes`]), each by the same sequential code, so the result does
//! not depend on the number of threads.

pub mod extrema;
pub mod spline;

use serde::{Deserialize, Serialize};

use crate::config::{EmdConfig, StopRule};
use crate::error::{Error, check_finite};
use extrema::{find_extrema, zero_crossings};
use spline::SplineScratch;

/// Why the sifting of one IMF stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SiftStop {
    /// The configured stop rule held.
    Criterion,
    /// The sifting cap was reached; the proto-IMF was accepted as it was.
    Cap,
    /// The proto-IMF had too few extrema for envelopes.
    FewExtrema,
}

/// Why the decomposition stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DecompositionStop {
    /// The residue has no extremum (it is monotonic or constant).
    Monotonic,
    /// The residue has one or two extrema.
    FewExtrema,
    /// `max_imfs` IMFs were extracted.
    MaxImfs,
}

/// Diagnostics of one IMF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImfDiagnostics {
    /// Siftings applied (subtractions of the envelope mean).
    pub siftings: usize,
    /// Why the sifting stopped.
    pub stop: SiftStop,
    /// Local extrema (maxima + minima) of the IMF.
    pub extrema: usize,
    /// Zero crossings of the IMF.
    pub zero_crossings: usize,
}

/// The result of [`decompose`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decomposition {
    /// IMF_1 (highest frequency) first; each has the input's length.
    pub imfs: Vec<Vec<f64>>,
    /// What is left after the last IMF.
    pub residue: Vec<f64>,
    /// One entry per IMF.
    pub diagnostics: Vec<ImfDiagnostics>,
    /// Why the decomposition stopped.
    pub stop: DecompositionStop,
}

impl Decomposition {
    /// Number of IMFs.
    pub fn n_imfs(&self) -> usize {
        self.imfs.len()
    }

    /// Sum of the IMFs and the residue, sample by sample.
    pub fn reconstruct(&self) -> Vec<f64> {
        let mut y = self.residue.clone();
        for imf in &self.imfs {
            for (a, b) in y.iter_mut().zip(imf) {
                *a += b;
            }
        }
        y
    }
}

/// Decomposes `x` into IMFs and a residue.
///
/// Errors: an empty input, a non-finite sample, an invalid configuration. A
/// signal with fewer than three extrema (length 1 to 3, a constant, a ramp)
/// gives zero IMFs and residue = x.
pub fn decompose(x: &[f64], cfg: &EmdConfig) -> Result<Decomposition, Error> {
    cfg.validate()?;
    if x.is_empty() {
        return Err(Error::EmptyInput);
    }
    check_finite(x, None)?;
    Ok(Sifter::new(x.len(), cfg).decompose(x))
}

/// Decomposes each axis, in parallel across axes. All axes must have the same
/// length; the result is identical to calling [`decompose`] on each.
pub fn decompose_axes(axes: &[&[f64]], cfg: &EmdConfig) -> Result<Vec<Decomposition>, Error> {
    cfg.validate()?;
    check_axes(axes)?;
    Ok(crate::parallel::map(axes, |x| {
        Sifter::new(x.len(), cfg).decompose(x)
    }))
}

/// Checks a multi-axis input: at least one non-empty axis, equal lengths, finite.
pub fn check_axes(axes: &[&[f64]]) -> Result<(), Error> {
    let first = axes.first().ok_or(Error::EmptyInput)?.len();
    if first == 0 {
        return Err(Error::EmptyInput);
    }
    for (a, x) in axes.iter().enumerate() {
        if x.len() != first {
            return Err(Error::AxisLength {
                first,
                axis: a,
                len: x.len(),
            });
        }
        check_finite(x, Some(a))?;
    }
    Ok(())
}

/// All buffers of a decomposition, allocated once.
struct Sifter<'a> {
    cfg: &'a EmdConfig,
    h: Vec<f64>,
    upper: Vec<f64>,
    lower: Vec<f64>,
    maxima: Vec<i64>,
    minima: Vec<i64>,
    knot_t: Vec<i64>,
    knot_y: Vec<f64>,
    spline: SplineScratch,
}

/// Counts of the current proto-IMF.
#[derive(Clone, Copy)]
struct Counts {
    extrema: usize,
    zero_crossings: usize,
}

impl<'a> Sifter<'a> {
    fn new(n: usize, cfg: &'a EmdConfig) -> Self {
        Sifter {
            cfg,
            h: vec![0.0; n],
            upper: vec![0.0; n],
            lower: vec![0.0; n],
            maxima: Vec::new(),
            minima: Vec::new(),
            knot_t: Vec::new(),
            knot_y: Vec::new(),
            spline: SplineScratch::default(),
        }
    }

    fn decompose(&mut self, x: &[f64]) -> Decomposition {
        let mut residue = x.to_vec();
        let mut imfs = Vec::new();
        let mut diagnostics = Vec::new();
        let stop = loop {
            if self.cfg.max_imfs.is_some_and(|m| imfs.len() >= m) {
                break DecompositionStop::MaxImfs;
            }
            find_extrema(&residue, &mut self.maxima, &mut self.minima);
            let n_ext = self.maxima.len() + self.minima.len();
            if n_ext == 0 {
                break DecompositionStop::Monotonic;
            }
            if n_ext < 3 {
                break DecompositionStop::FewExtrema;
            }
            let diag = self.sift(&residue);
            for (r, h) in residue.iter_mut().zip(&self.h) {
                *r -= h;
            }
            imfs.push(self.h.clone());
            diagnostics.push(diag);
        };
        Decomposition {
            imfs,
            residue,
            diagnostics,
            stop,
        }
    }

    /// Sifts one IMF out of `r` into `self.h`.
    fn sift(&mut self, r: &[f64]) -> ImfDiagnostics {
        self.h.copy_from_slice(r);
        let mut siftings = 0usize;
        // S-number state: previous counts and how long they have held.
        let mut prev: Option<(usize, usize)> = None;
        let mut steady = 0usize;
        let stop = loop {
            find_extrema(&self.h, &mut self.maxima, &mut self.minima);
            let counts = Counts {
                extrema: self.maxima.len() + self.minima.len(),
                zero_crossings: zero_crossings(&self.h),
            };
            if counts.extrema < 3 || self.maxima.is_empty() || self.minima.is_empty() {
                break SiftStop::FewExtrema;
            }
            let proper = counts.extrema.abs_diff(counts.zero_crossings) <= 1;
            self.envelopes();
            let done = match self.cfg.stop {
                StopRule::Rilling {
                    theta1,
                    theta2,
                    alpha,
                } => proper && self.rilling_holds(theta1, theta2, alpha),
                StopRule::Cauchy { sd } => siftings > 0 && self.cauchy_sd() < sd,
                StopRule::SNumber { s } => {
                    let now = (counts.extrema, counts.zero_crossings);
                    steady = if proper && prev == Some(now) {
                        steady + 1
                    } else {
                        0
                    };
                    prev = Some(now);
                    steady >= s
                }
                StopRule::Fixed { siftings: n } => siftings >= n,
            };
            if done {
                break SiftStop::Criterion;
            }
            if siftings >= self.cfg.max_siftings {
                break SiftStop::Cap;
            }
            // h <- h - (U + L)/2, in place.
            for ((h, u), l) in self.h.iter_mut().zip(&self.upper).zip(&self.lower) {
                *h -= 0.5 * (u + l);
            }
            siftings += 1;
        };
        find_extrema(&self.h, &mut self.maxima, &mut self.minima);
        ImfDiagnostics {
            siftings,
            stop,
            extrema: self.maxima.len() + self.minima.len(),
            zero_crossings: zero_crossings(&self.h),
        }
    }

    /// Rilling's two-threshold test on the current envelopes.
    fn rilling_holds(&self, theta1: f64, theta2: f64, alpha: f64) -> bool {
        let mut above1 = 0usize;
        for (u, l) in self.upper.iter().zip(&self.lower) {
            let mean = 0.5 * (u + l).abs();
            let amp = 0.5 * (u - l).abs();
            // mean > theta * amp is sigma > theta without the division; amp = 0
            // with mean != 0 counts as above (sigma = inf), 0/0 does not.
            if mean > theta2 * amp {
                return false;
            }
            above1 += (mean > theta1 * amp) as usize;
        }
        (above1 as f64) <= alpha * self.h.len() as f64
    }

    /// SD of the coming sifting step: sum m^2 / sum h^2, with m the envelope mean.
    fn cauchy_sd(&self) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for ((h, u), l) in self.h.iter().zip(&self.upper).zip(&self.lower) {
            let m = 0.5 * (u + l);
            num += m * m;
            den += h * h;
        }
        if den > 0.0 { num / den } else { 0.0 }
    }

    /// Upper and lower envelopes of `self.h` from the extrema in
    /// `self.maxima` / `self.minima`, with end mirroring.
    fn envelopes(&mut self) {
        let (lsym, lmax, lmin) = mirror_plan(
            &self.h,
            &self.maxima,
            &self.minima,
            self.cfg.mirror_extrema,
            End::Left,
        );
        let (rsym, rmax, rmin) = mirror_plan(
            &self.h,
            &self.maxima,
            &self.minima,
            self.cfg.mirror_extrema,
            End::Right,
        );
        for (which, (lsel, rsel)) in [(true, (lmax, rmax)), (false, (lmin, rmin))] {
            let ext = if which { &self.maxima } else { &self.minima };
            self.knot_t.clear();
            self.knot_y.clear();
            push_mirrored(&self.h, lsym, &lsel, &mut self.knot_t, &mut self.knot_y);
            for &i in ext {
                push_knot(i, self.h[i as usize], &mut self.knot_t, &mut self.knot_y);
            }
            push_mirrored(&self.h, rsym, &rsel, &mut self.knot_t, &mut self.knot_y);
            let out = if which {
                &mut self.upper
            } else {
                &mut self.lower
            };
            self.spline.interpolate(&self.knot_t, &self.knot_y, out);
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum End {
    Left,
    Right,
}

/// Up to 18 sample indices (`mirror_extrema` is at most 16, and one more is
/// looked at), on the stack so that sifting does not allocate.
#[derive(Default, Clone, Copy)]
struct Few {
    idx: [i64; 18],
    len: usize,
}

impl Few {
    fn push(&mut self, i: i64) {
        if self.len < self.idx.len() {
            self.idx[self.len] = i;
            self.len += 1;
        }
    }
    fn as_slice(&self) -> &[i64] {
        &self.idx[..self.len]
    }
    /// `count` elements of `v` from `from` on.
    fn take(v: &[i64], from: usize, count: usize) -> Few {
        let mut f = Few::default();
        v.iter().skip(from).take(count).for_each(|&i| f.push(i));
        f
    }
    /// `i` followed by the elements of `self`.
    fn prepend(self, i: i64) -> Few {
        let mut f = Few::default();
        f.push(i);
        self.as_slice().iter().for_each(|&j| f.push(j));
        f
    }
}

/// Rilling's end rule for one end. Returns the symmetry centre and the maxima
/// and minima to reflect about it (t -> 2 sym - t), each listed so that the
/// reflected positions increase.
fn mirror_plan(h: &[f64], maxima: &[i64], minima: &[i64], k: usize, end: End) -> (i64, Few, Few) {
    let n = h.len() as i64;
    // The rule is written for the left end; the right end is the same rule in
    // reversed time, i -> n - 1 - i.
    let flip = |i: i64| if end == End::Left { i } else { n - 1 - i };
    let nearest = |v: &[i64]| -> Few {
        let mut f = Few::default();
        match end {
            End::Left => v.iter().take(k + 1).for_each(|&i| f.push(i)),
            End::Right => v.iter().rev().take(k + 1).for_each(|&i| f.push(flip(i))),
        }
        f
    };
    let (mx, mn) = (nearest(maxima), nearest(minima));
    let (mx, mn) = (mx.as_slice(), mn.as_slice());
    let val = |i: i64| h[flip(i) as usize];
    // (sym, maxima to reflect, minima to reflect), nearest the end first.
    let (mut sym, mut smax, mut smin);
    if mx[0] < mn[0] {
        if val(0) > val(mn[0]) {
            (sym, smax, smin) = (mx[0], Few::take(mx, 1, k), Few::take(mn, 0, k));
        } else {
            // The first sample lies below the first minimum: it becomes one.
            (sym, smax, smin) = (0, Few::take(mx, 0, k), Few::take(mn, 0, k - 1).prepend(0));
        }
    } else if val(0) < val(mx[0]) {
        (sym, smax, smin) = (mn[0], Few::take(mx, 0, k), Few::take(mn, 1, k));
    } else {
        (sym, smax, smin) = (0, Few::take(mx, 0, k - 1).prepend(0), Few::take(mn, 0, k));
    }
    if smax.len == 0 {
        smax = Few::take(mx, 0, k);
    }
    if smin.len == 0 {
        smin = Few::take(mn, 0, k);
    }
    // The reflected points must reach beyond the first sample; if they do not,
    // reflect about the first sample instead.
    let reach = |s: &Few, c: i64| {
        s.as_slice()
            .iter()
            .map(|&i| 2 * c - i)
            .min()
            .unwrap_or(i64::MAX)
    };
    if sym != 0 && (reach(&smax, sym) > 0 || reach(&smin, sym) > 0) {
        if sym == mx[0] {
            smax = Few::take(mx, 0, k);
        } else {
            smin = Few::take(mn, 0, k);
        }
        sym = 0;
    }
    // Back to real sample indices, ordered so that reflections increase: at the
    // left end the farthest extremum first, at the right end the nearest first.
    let order = |s: Few| -> Few {
        let mut f = Few::default();
        match end {
            End::Left => s.as_slice().iter().rev().for_each(|&i| f.push(i)),
            End::Right => s.as_slice().iter().for_each(|&i| f.push(flip(i))),
        }
        f
    };
    (flip(sym), order(smax), order(smin))
}

fn push_knot(t: i64, y: f64, kt: &mut Vec<i64>, ky: &mut Vec<f64>) {
    // Knots must increase strictly; a coincident or earlier knot (possible only
    // in degenerate end configurations) is dropped.
    if kt.last().is_none_or(|&last| t > last) {
        kt.push(t);
        ky.push(y);
    }
}

fn push_mirrored(h: &[f64], sym: i64, set: &Few, kt: &mut Vec<i64>, ky: &mut Vec<f64>) {
    for &i in set.as_slice() {
        push_knot(2 * sym - i, h[i as usize], kt, ky);
    }
}

#[cfg(test)]
mod tests;
