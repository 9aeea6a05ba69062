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
//! [`decompose`] returns the IMFs in memory; [`decompose_stored`] hands them
//! to an [`ImfStore`], which writes those past a byte budget to an anonymous
//! temporary file ([`store`]), for records whose IMFs would not fit.
//!
//! Cost: one sifting is O(n) (extrema, two splines, the stop rule) with all
//! buffers reused; a decomposition is O(n * total siftings), with the number of
//! IMFs about log2(n). A sifting streams over memory three times: the
//! envelopes are evaluated a tile of 4096 samples at a time and h - m formed
//! there, with the stop rule's sums (one read of h, one write of h - m),
//! then h - m is scanned for extrema. These per-sample loops are compiled
//! for the baseline x86-64 and for AVX2, chosen at run time, with the same
//! bits (see `cauchy_pass`). Beside the residue and the IMFs a
//! decomposition holds two series of n values (h and h - m). Axes of a
//! recording are decomposed in parallel ([`decompose_axes`]), each by the
//! same sequential code, so the result does not depend on the number of
//! threads.

pub mod extrema;
pub mod spline;
pub mod store;

use serde::{Deserialize, Serialize};

use crate::config::{EmdConfig, StopRule};
use crate::error::{Error, check_finite};
use extrema::Extrema;
use spline::SplineScratch;
use store::{ImfStore, StoredDecomposition};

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
    /// Sifting returned an IMF within 64 ulp of the residue's level (what is
    /// left oscillates at rounding level, as on a 1e6 offset), or
    /// the hard limit of 2 log2(N) + 16 IMFs was reached; the residue is kept.
    Stalled,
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
    let mut imfs = Vec::new();
    let (residue, diagnostics, stop) = Sifter::new(x.len(), cfg).decompose(x, |imf| {
        imfs.push(imf.to_vec());
        Ok(())
    })?;
    Ok(Decomposition {
        imfs,
        residue,
        diagnostics,
        stop,
    })
}

/// [`decompose`] with the IMFs in an [`ImfStore`] that keeps at most `budget`
/// bytes of them in memory and the rest in a temporary file; the values are
/// those of [`decompose`].
pub fn decompose_stored(
    x: &[f64],
    cfg: &EmdConfig,
    budget: usize,
) -> Result<StoredDecomposition, Error> {
    cfg.validate()?;
    if x.is_empty() {
        return Err(Error::EmptyInput);
    }
    check_finite(x, None)?;
    let mut imfs = ImfStore::new(x.len(), budget);
    let (residue, diagnostics, stop) =
        Sifter::new(x.len(), cfg).decompose(x, |imf| imfs.push(imf))?;
    Ok(StoredDecomposition {
        imfs,
        residue,
        diagnostics,
        stop,
    })
}

/// Decomposes each axis, in parallel across axes. All axes must have the same
/// length; the result is identical to calling [`decompose`] on each.
pub fn decompose_axes(axes: &[&[f64]], cfg: &EmdConfig) -> Result<Vec<Decomposition>, Error> {
    cfg.validate()?;
    check_axes(axes)?;
    Ok(crate::parallel::map(axes, |x| {
        decompose(x, cfg).expect("input checked")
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
    /// Samples of the record.
    n: usize,
    /// The proto-IMF being sifted, and the next one h - m (they trade
    /// places after each sifting).
    h: Vec<f64>,
    h_next: Vec<f64>,
    /// The upper envelope and the lower (knots and splines).
    upper: Envelope,
    lower: Envelope,
    /// One tile of the upper envelope's values, and of the envelope mean
    /// (of the lower envelope for Rilling's rule), `TILE + PAD` values each.
    tile_u: Vec<f64>,
    tile_m: Vec<f64>,
    /// Extrema of `h` (or of the residue between IMFs).
    ext: Extrema,
    /// Extrema of the next proto-IMF.
    next: Extrema,
}

/// Samples per tile of the envelopes' evaluation: the two tiles (64 KiB)
/// stay in cache beside the streams of h and h - m.
const TILE: usize = 4096;

/// One envelope: its knots and spline.
#[derive(Default)]
struct Envelope {
    knot_t: Vec<i64>,
    knot_y: Vec<f64>,
    spline: SplineScratch,
}

impl Envelope {
    /// The knots: the extrema `ext` of `h` and their mirror images.
    fn knots(&mut self, h: &[f64], ext: &[i64], left: (i64, &Few), right: (i64, &Few)) {
        build_knots(h, ext, left, right, &mut self.knot_t, &mut self.knot_y);
    }
}

/// Fits the splines of both envelopes through their knots, side by side
/// ([`SplineScratch::fit_pair`]).
fn fit_envelopes(u: &mut Envelope, l: &mut Envelope) {
    SplineScratch::fit_pair(
        &mut u.spline,
        (&u.knot_t, &u.knot_y),
        &mut l.spline,
        (&l.knot_t, &l.knot_y),
    );
}

/// What one pass over the envelopes measures, for every stop rule at once.
#[derive(Default)]
struct EnvelopeStats {
    /// Samples with |m| > theta1 a, and with |m| > theta2 a (Rilling).
    above1: usize,
    above2: usize,
    /// sum m^2 and sum h^2 (Cauchy SD).
    mean_energy: f64,
    energy: f64,
}

impl<'a> Sifter<'a> {
    fn new(n: usize, cfg: &'a EmdConfig) -> Self {
        Sifter {
            cfg,
            n,
            h: vec![0.0; n],
            h_next: vec![0.0; n],
            upper: Envelope::default(),
            lower: Envelope::default(),
            tile_u: vec![0.0; TILE + spline::PAD],
            tile_m: vec![0.0; TILE + spline::PAD],
            ext: Extrema::default(),
            next: Extrema::default(),
        }
    }

    /// Decomposes `x`, handing each IMF to `keep` as it is extracted; returns
    /// the residue, the diagnostics and why it stopped.
    fn decompose(
        &mut self,
        x: &[f64],
        mut keep: impl FnMut(&[f64]) -> Result<(), Error>,
    ) -> Result<(Vec<f64>, Vec<ImfDiagnostics>, DecompositionStop), Error> {
        let mut residue = x.to_vec();
        let mut diagnostics = Vec::new();
        self.ext.scan(&residue);
        // EMD halves the frequency per IMF, so log2(N) IMFs is the natural
        // count; this limit only guards against a decomposition that stalls.
        let hard_limit = 2 * (usize::BITS - x.len().leading_zeros()) as usize + 16;
        let stop = loop {
            if self.cfg.max_imfs.is_some_and(|m| diagnostics.len() >= m) {
                break DecompositionStop::MaxImfs;
            }
            if diagnostics.len() >= hard_limit {
                break DecompositionStop::Stalled;
            }
            match self.ext.count() {
                0 => break DecompositionStop::Monotonic,
                1 | 2 => break DecompositionStop::FewExtrema,
                _ => {}
            }
            // `self.ext` holds the extrema of the residue, which is where h starts.
            self.h.copy_from_slice(&residue);
            let diag = self.sift();
            let level = residue.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let amplitude = self.h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if amplitude <= 64.0 * f64::EPSILON * level {
                break DecompositionStop::Stalled;
            }
            diagnostics.push(diag);
            // r <- r - IMF, and the extrema of the new residue, in one pass.
            self.ext.subtract_and_scan(&mut residue, &self.h);
            keep(&self.h)?;
        };
        Ok((residue, diagnostics, stop))
    }

    /// Sifts `self.h` into an IMF; `self.ext` holds the extrema of `self.h`
    /// on entry and on exit.
    ///
    /// The rules that look at extrema counts alone (the S-number, fixed
    /// counts) are tested before the envelopes are built, so the accepted
    /// proto-IMF costs no envelope; Rilling's and Cauchy's need the envelope
    /// mean, which [`Self::step`] measures while it forms the next proto-IMF.
    fn sift(&mut self) -> ImfDiagnostics {
        let mut siftings = 0usize;
        // S-number state: the counts of the previous sifting and how long they held.
        let mut prev: Option<(usize, usize)> = None;
        let mut steady = 0usize;
        let stop = loop {
            let (n_ext, n_zc) = (self.ext.count(), self.ext.zero_crossings);
            if n_ext < 3 || self.ext.maxima().is_empty() || self.ext.minima().is_empty() {
                break SiftStop::FewExtrema;
            }
            let proper = n_ext.abs_diff(n_zc) <= 1;
            let by_counts = match self.cfg.stop {
                StopRule::SNumber { s } => {
                    steady = if proper && prev == Some((n_ext, n_zc)) {
                        steady + 1
                    } else {
                        0
                    };
                    prev = Some((n_ext, n_zc));
                    Some(steady >= s)
                }
                StopRule::Fixed { siftings: n } => Some(siftings >= n),
                StopRule::Rilling { .. } | StopRule::Cauchy { .. } => None,
            };
            if by_counts == Some(true) {
                break SiftStop::Criterion;
            }
            if by_counts.is_some() && siftings >= self.cfg.max_siftings {
                break SiftStop::Cap;
            }
            self.envelopes();
            // The next proto-IMF h - m and its extrema, and what the rules need.
            let st = self.step();
            let done = match self.cfg.stop {
                StopRule::Rilling { alpha, .. } => {
                    proper && st.above2 == 0 && st.above1 as f64 <= alpha * self.n as f64
                }
                StopRule::Cauchy { sd } => {
                    siftings > 0 && (st.energy == 0.0 || st.mean_energy / st.energy < sd)
                }
                StopRule::SNumber { .. } | StopRule::Fixed { .. } => false,
            };
            if done {
                break SiftStop::Criterion;
            }
            if siftings >= self.cfg.max_siftings {
                break SiftStop::Cap;
            }
            // h <- h - m: the buffers trade places.
            std::mem::swap(&mut self.h, &mut self.h_next);
            std::mem::swap(&mut self.ext, &mut self.next);
            siftings += 1;
        };
        ImfDiagnostics {
            siftings,
            stop,
            extrema: self.ext.count(),
            zero_crossings: self.ext.zero_crossings,
        }
    }

    /// Builds both envelopes of `self.h`: end mirroring, knots, splines.
    fn envelopes(&mut self) {
        let k = self.cfg.mirror_extrema;
        let (maxima, minima) = (self.ext.maxima(), self.ext.minima());
        let h = &self.h[..];
        let (lsym, lmax, lmin) = mirror_plan(h, maxima, minima, k, End::Left);
        let (rsym, rmax, rmin) = mirror_plan(h, maxima, minima, k, End::Right);
        // The two envelopes are built on one thread, their fits side by side:
        // built on two threads (rayon::join) they measured slower on a 2-core
        // machine (2.2 s against 1.63 s for the benchmark EMD of 360,000
        // samples: the envelopes then cross between the cores' caches).
        self.upper.knots(h, maxima, (lsym, &lmax), (rsym, &rmax));
        self.lower.knots(h, minima, (lsym, &lmin), (rsym, &rmin));
        fit_envelopes(&mut self.upper, &mut self.lower);
    }

    /// One pass over h and the envelopes, tile by tile: the upper envelope U
    /// and the envelope mean m = (U + L)/2 (or L, for Rilling's rule) are
    /// evaluated on a tile of [`TILE`] samples, then the next proto-IMF
    /// h - m is formed there, with whether it has plateaus or exact zeros
    /// and what the stop rule measures (Rilling's counts, or Cauchy's
    /// energies as four partial sums by sample index mod 4, each in sample
    /// order: it vectorises, and the tiling leaves the bits as they are);
    /// then the extrema of h - m go into `self.next`. The loops over a tile
    /// ([`cauchy_pass`], [`difference_pass`], [`rilling_pass`]), the
    /// spline's evaluation and the extrema scan are each compiled twice,
    /// for the baseline x86-64 (SSE2) and for AVX2, and the processor's
    /// features choose at run time (`multiversion`).
    fn step(&mut self) -> EnvelopeStats {
        let n = self.n;
        let (up, lo) = (&self.upper, &self.lower);
        let (tu, tm) = (&mut self.tile_u, &mut self.tile_m);
        let mut st = EnvelopeStats::default();
        let (mut me, mut en) = ([0.0f64; 4], [0.0f64; 4]);
        let mut ties = Ties {
            any: false,
            prev: f64::NAN,
        };
        let (mut seg_u, mut seg_l) = (0usize, 0usize);
        let rilling = matches!(self.cfg.stop, StopRule::Rilling { .. });
        for a in (0..n).step_by(TILE) {
            let r = a..(a + TILE).min(n);
            let len = r.len();
            up.spline
                .eval_range(&up.knot_t, &up.knot_y, n, &mut seg_u, r.clone(), tu);
            if rilling {
                lo.spline
                    .eval_range(&lo.knot_t, &lo.knot_y, n, &mut seg_l, r.clone(), tm);
            } else {
                lo.spline
                    .eval_range_mean(&lo.knot_t, &lo.knot_y, n, &mut seg_l, r.clone(), tu, tm);
            }
            let (h, out) = (&self.h[r.clone()], &mut self.h_next[r]);
            let (tu, tm) = (&tu[..len], &mut tm[..len]);
            match self.cfg.stop {
                StopRule::Rilling { theta1, theta2, .. } => {
                    let (a1, a2) = rilling_pass(tu, tm, theta1, theta2);
                    st.above1 += a1;
                    st.above2 += a2;
                    difference_pass(out, h, tm, &mut ties);
                }
                StopRule::Cauchy { .. } => {
                    // Tiles start at multiples of 4, so a sample's lane is
                    // its place in a block of four.
                    cauchy_pass(out, h, tm, &mut me, &mut en, &mut ties);
                }
                StopRule::SNumber { .. } | StopRule::Fixed { .. } => {
                    difference_pass(out, h, tm, &mut ties);
                }
            }
        }
        st.mean_energy = me.iter().sum();
        st.energy = en.iter().sum();
        self.next.scan_with(&self.h_next, ties.any);
        st
    }
}

/// Whether a series written in order has two equal successive values or an
/// exact zero (the extrema scan then takes its general path).
struct Ties {
    any: bool,
    /// The last value written.
    prev: f64,
}

// The passes over a tile below, the spline's evaluations and the extrema
// scan are compiled twice, for the baseline x86-64 (SSE2) and for AVX2, the
// processor's features choosing at run time (`multiversion`), so the AVX2
// clone's loops run at four lanes where SSE2 has two. Rust neither contracts
// a * b + c into a fused multiply-add nor reorders floating-point sums, so
// both clones give the same bits (the tests named
// `the_*_compiled_for_this_processor_*`). Each stays its own function:
// inlining the whole sifting into one clone vectorised the spline's blocks
// worse (callgrind, `emd_profile`'s default EMD: 1.07e9 instructions before
// the clones, 0.71e9 with these, 0.81e9 with one clone of the whole
// sifting). The Thomas solves (`fit_pair`), a chain of divisions, stay at
// the baseline: their AVX2 clone took more instructions (128M against
// 101M).

/// h - m into `out` for one tile, with Cauchy's energies: `me[j]` and `en[j]`
/// take m^2 and h^2 of the tile's samples k with k % 4 = j, each lane in
/// sample order (the bits of one loop over k), and `ties` notes what h - m
/// holds.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn cauchy_pass(
    out: &mut [f64],
    h: &[f64],
    m: &[f64],
    me: &mut [f64; 4],
    en: &mut [f64; 4],
    ties: &mut Ties,
) {
    let (mut sm, mut sh) = (*me, *en);
    difference_blocks(out, h, m, ties, |j, hv, mv| {
        sm[j] += mv * mv;
        sh[j] += hv * hv;
    });
    (*me, *en) = (sm, sh);
}

/// Rilling's counts for one tile of the envelopes U (`u`) and L (`l`): the
/// samples with |m| > theta1 a and with |m| > theta2 a, m = (U + L)/2 and a =
/// |U - L|/2; `l` is overwritten with m.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn rilling_pass(u: &[f64], l: &mut [f64], theta1: f64, theta2: f64) -> (usize, usize) {
    rilling_counts(u, l, theta1, theta2)
}

/// The body of [`rilling_pass`].
#[inline(always)]
fn rilling_counts(u: &[f64], l: &mut [f64], theta1: f64, theta2: f64) -> (usize, usize) {
    let (mut above1, mut above2) = (0usize, 0usize);
    for (&uv, lv) in u.iter().zip(l.iter_mut()) {
        let m = 0.5 * (uv + *lv);
        let a = 0.5 * (uv - *lv).abs();
        // |m| > theta a is sigma = |m|/a > theta without the division; a = 0
        // with m != 0 counts as above (sigma = inf), 0/0 does not.
        above1 += (m.abs() > theta1 * a) as usize;
        above2 += (m.abs() > theta2 * a) as usize;
        *lv = m;
    }
    (above1, above2)
}

/// h - m into `out` for one tile, and `ties` notes what it holds.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn difference_pass(out: &mut [f64], h: &[f64], m: &[f64], ties: &mut Ties) {
    difference_blocks(out, h, m, ties, |_, _, _| {});
}

/// h - m into `out`, in blocks of four samples and then one by one, handing
/// each sample's lane (its index mod 4) and values to `lane`; `ties` notes
/// what h - m holds. A block keeps its lanes' sums in registers and tests
/// its four samples' ties at once: in one loop over k the sums indexed by
/// k % 4 went through memory, a store and a load per sample, and each tie
/// test waited on the last.
#[inline(always)]
fn difference_blocks(
    out: &mut [f64],
    h: &[f64],
    m: &[f64],
    ties: &mut Ties,
    mut lane: impl FnMut(usize, f64, f64),
) {
    let mut last = ties.prev;
    let mut tie = false;
    let blocks = out.len() / 4 * 4;
    for ((o, hb), mb) in out[..blocks]
        .chunks_exact_mut(4)
        .zip(h.chunks_exact(4))
        .zip(m.chunks_exact(4))
    {
        let mut v = [0.0f64; 4];
        for j in 0..4 {
            lane(j, hb[j], mb[j]);
            v[j] = hb[j] - mb[j];
        }
        let before = [last, v[0], v[1], v[2]];
        for j in 0..4 {
            tie |= (v[j] == before[j]) | (v[j] == 0.0);
        }
        o.copy_from_slice(&v);
        last = v[3];
    }
    for k in blocks..out.len() {
        lane(k % 4, h[k], m[k]);
        let v = h[k] - m[k];
        out[k] = v;
        tie |= (v == last) | (v == 0.0);
        last = v;
    }
    ties.prev = last;
    ties.any |= tie;
}

/// Knots of one envelope: the reflected extrema at the left end, the extrema,
/// the reflected extrema at the right end, strictly increasing.
fn build_knots(
    h: &[f64],
    ext: &[i64],
    left: (i64, &Few),
    right: (i64, &Few),
    kt: &mut Vec<i64>,
    ky: &mut Vec<f64>,
) {
    kt.clear();
    ky.clear();
    push_mirrored(h, left.0, left.1, kt, ky);
    for &i in ext {
        push_knot(i, h[i as usize], kt, ky);
    }
    push_mirrored(h, right.0, right.1, kt, ky);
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
pub(crate) mod tests;
