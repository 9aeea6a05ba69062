//! Not-a-knot cubic spline through knots at integer sample positions,
//! evaluated on the sample grid 0..n.
//!
//! Knots t_0 < t_1 < ... < t_{m-1} (integers, may lie outside [0, n) after end
//! mirroring) with values y_i. With h_i = t_{i+1} - t_i and secant slopes
//! d_i = (y_{i+1} - y_i) / h_i, the knot slopes s_i solve the tridiagonal system
//!
//!   h_i s_{i-1} + 2 (h_{i-1} + h_i) s_i + h_{i-1} s_{i+1} = 3 (h_i d_{i-1} + h_{i-1} d_i)
//!
//! for the interior knots, closed by the not-a-knot conditions (third derivative
//! continuous at t_1 and t_{m-2}), which after elimination stay tridiagonal
//! (de Boor, "A Practical Guide to Splines", ch. IV; the same system as
//! `scipy.interpolate.CubicSpline(bc_type="not-a-knot")`):
//!
//!   h_1 s_0 + (h_0 + h_1) s_1 = ((h_0 + 2 (h_0 + h_1)) h_1 d_0 + h_0^2 d_1) / (h_0 + h_1)
//!
//! and its mirror image at the right end. Solved by the Thomas algorithm in
//! O(m). Three knots give the interpolating parabola, two a line, one a
//! constant (as scipy does). On segment i, with u = t - t_i,
//!
//!   S(t) = y_i + u (s_i + u (c2_i + u c3_i)),
//!   c2_i = (3 d_i - 2 s_i - s_{i+1}) / h_i,  c3_i = (s_i + s_{i+1} - 2 d_i) / h_i^2,
//!
//! evaluated by Horner at every sample; samples before t_1 or after t_{m-2}
//! use the first or last segment's polynomial. Cost: O(m + n), no allocation
//! once the scratch buffers have grown to size.

/// Scratch space reused across spline fits: knot slopes (which hold the
/// eliminated right-hand side until the back substitution), secants, inverse
/// spacings and the eliminated diagonal's inverse; four values per knot.
#[derive(Debug, Default, Clone)]
pub struct SplineScratch {
    slope: Vec<f64>,
    secant: Vec<f64>,
    inv_h: Vec<f64>,
    inv_diag: Vec<f64>,
}

impl SplineScratch {
    /// Fits the not-a-knot spline through `(t, y)` and writes it at samples
    /// `0..out.len()` (a convenience that allocates; sifting evaluates a tile at a time, [`Self::eval_range`]). `t` must be strictly increasing and `t.len() == y.len() >= 1`.
    pub fn interpolate(&mut self, t: &[i64], y: &[f64], out: &mut [f64]) {
        self.fit(t, y);
        let n = out.len();
        let mut padded = vec![0.0; n + PAD];
        self.eval_padded(t, y, &mut padded, n);
        out.copy_from_slice(&padded[..n]);
    }

    /// Computes the knot slopes of the spline through `(t, y)`.
    pub fn fit(&mut self, t: &[i64], y: &[f64]) {
        if self.prepare(t, y) {
            self.forward_start(t);
            for i in 1..t.len() {
                self.forward_row(t, i);
            }
            self.back_start();
            for i in (0..t.len() - 1).rev() {
                self.back_row(t, i);
            }
        }
    }

    /// Fits two splines, `a` through `(ta, ya)` and `b` through `(tb, yb)`,
    /// with the same arithmetic as [`Self::fit`] on each. The Thomas
    /// algorithm is a chain of dependent divisions; running the two chains in
    /// one loop lets the processor overlap them, which halves the time of the
    /// long fits of the first IMFs (the envelopes' hundred thousand knots).
    pub fn fit_pair(
        a: &mut SplineScratch,
        (ta, ya): (&[i64], &[f64]),
        b: &mut SplineScratch,
        (tb, yb): (&[i64], &[f64]),
    ) {
        let (na, nb) = (a.prepare(ta, ya), b.prepare(tb, yb));
        if !(na && nb) {
            if na {
                a.fit(ta, ya);
            }
            if nb {
                b.fit(tb, yb);
            }
            return;
        }
        let (ma, mb) = (ta.len(), tb.len());
        let common = ma.min(mb);
        a.forward_start(ta);
        b.forward_start(tb);
        for i in 1..common {
            a.forward_row(ta, i);
            b.forward_row(tb, i);
        }
        (common..ma).for_each(|i| a.forward_row(ta, i));
        (common..mb).for_each(|i| b.forward_row(tb, i));
        a.back_start();
        b.back_start();
        // Rows from the last: a's row ma - 2 - k beside b's row mb - 2 - k.
        for k in 0..common - 1 {
            a.back_row(ta, ma - 2 - k);
            b.back_row(tb, mb - 2 - k);
        }
        (0..ma - common).rev().for_each(|i| a.back_row(ta, i));
        (0..mb - common).rev().for_each(|i| b.back_row(tb, i));
    }

    /// Secants and spacings of `(t, y)`, and the slopes of one to three knots.
    /// Returns whether the not-a-knot system (m >= 4) remains to be solved.
    fn prepare(&mut self, t: &[i64], y: &[f64]) -> bool {
        let m = t.len();
        debug_assert!(m >= 1 && y.len() == m);
        debug_assert!(t.windows(2).all(|w| w[0] < w[1]));
        self.inv_h.clear();
        self.secant.clear();
        for i in 0..m.saturating_sub(1) {
            let ih = 1.0 / (t[i + 1] - t[i]) as f64;
            self.inv_h.push(ih);
            self.secant.push((y[i + 1] - y[i]) * ih);
        }
        self.slope.clear();
        self.slope.resize(m, 0.0);
        match m {
            1 => {}
            2 => {
                self.slope[0] = self.secant[0];
                self.slope[1] = self.secant[0];
            }
            3 => self.parabola_slopes(t),
            _ => return true,
        }
        false
    }

    /// Slopes of the parabola through three knots.
    fn parabola_slopes(&mut self, t: &[i64]) {
        let h0 = (t[1] - t[0]) as f64;
        let h1 = (t[2] - t[1]) as f64;
        let (d0, d1) = (self.secant[0], self.secant[1]);
        // Half the (constant) second derivative: (d1 - d0) / (h0 + h1).
        let c = (d1 - d0) / (h0 + h1);
        self.slope[0] = d0 - c * h0;
        self.slope[1] = d0 + c * h0;
        self.slope[2] = d1 + c * h1;
    }

    // The not-a-knot tridiagonal system (m >= 4), solved by the Thomas
    // algorithm: row 0, then rows 1..m eliminated forward, then the back
    // substitution from row m - 1 down. No pivoting is needed, the system
    // being diagonally dominant apart from the two end rows, whose
    // elimination is stable for positive knot spacings (de Boor, ch. IV).

    /// The super-diagonal entry of row i (0..m-1): h_0 + h_1 in row 0, h_{i-1}
    /// in the interior rows (row m-1 has none).
    #[inline(always)]
    fn upper(t: &[i64], i: usize) -> f64 {
        if i == 0 {
            (t[2] - t[0]) as f64
        } else {
            (t[i] - t[i - 1]) as f64
        }
    }

    /// Row 0 (not-a-knot at t_1); its right-hand side goes into `slope[0]`.
    fn forward_start(&mut self, t: &[i64]) {
        let d = &self.secant;
        self.inv_diag.clear();
        let (h0, h1) = ((t[1] - t[0]) as f64, (t[2] - t[1]) as f64);
        self.inv_diag.push(1.0 / h1);
        self.slope[0] = ((h0 + 2.0 * (h0 + h1)) * h1 * d[0] + h0 * h0 * d[1]) / (h0 + h1);
    }

    /// Row i (1..m) as (lower, diagonal, right-hand side), eliminated; the
    /// right-hand side goes into `slope[i]`.
    #[inline(always)]
    fn forward_row(&mut self, t: &[i64], i: usize) {
        let m = t.len();
        let h = |i: usize| (t[i + 1] - t[i]) as f64;
        let d = &self.secant;
        let (lower, diag, r) = if i < m - 1 {
            let (hp, hi) = (h(i - 1), h(i));
            (hi, 2.0 * (hp + hi), 3.0 * (hi * d[i - 1] + hp * d[i]))
        } else {
            // Row m-1 (not-a-knot at t_{m-2}).
            let (hp, hl) = (h(m - 3), h(m - 2));
            let r = (hl * hl * d[m - 3] + (2.0 * (hp + hl) + hl) * hp * d[m - 2]) / (hp + hl);
            (hp + hl, hp, r)
        };
        let w = lower * self.inv_diag[i - 1];
        self.inv_diag.push(1.0 / (diag - w * Self::upper(t, i - 1)));
        self.slope[i] = r - w * self.slope[i - 1];
    }

    fn back_start(&mut self) {
        let m = self.slope.len();
        self.slope[m - 1] *= self.inv_diag[m - 1];
    }

    #[inline(always)]
    fn back_row(&mut self, t: &[i64], i: usize) {
        self.slope[i] = (self.slope[i] - Self::upper(t, i) * self.slope[i + 1]) * self.inv_diag[i];
    }

    /// Writes the spline last fitted through `(t, y)` at samples 0..n into
    /// `out[..n]`. `out` must hold at least `n + PAD` values: every segment
    /// writes its first `PAD` samples unconditionally (the next segment
    /// overwrites what lies beyond its end), so that the short segments of the
    /// first IMFs, 2 to 4 samples long, cost no mispredicted loop exit.
    pub fn eval_padded(&self, t: &[i64], y: &[f64], out: &mut [f64], n: usize) {
        self.eval_range(t, y, n, &mut 0, 0..n, out);
    }

    /// Writes the spline at samples `range` (of 0..n) into `out[k]` for
    /// sample `range.start + k`; `out` must hold `range.len() + PAD` values.
    /// `segment` is where the evaluation of consecutive ranges has got to:
    /// 0 before the first range, then left as this call leaves it for the
    /// next range. Ranges of any lengths give the bits of one range 0..n.
    pub fn eval_range(
        &self,
        t: &[i64],
        y: &[f64],
        n: usize,
        segment: &mut usize,
        range: std::ops::Range<usize>,
        out: &mut [f64],
    ) {
        eval_range(self, t, y, n, segment, range, out)
    }

    /// Writes the mean of `other` and the spline, 0.5 (other_k + S(i)), for
    /// the samples i = `range.start + k` of `range` into `out[k]`: the
    /// envelope mean without a pass over a second envelope's values. `other`
    /// and `out` must hold `range.len() + PAD` values; `segment` as in
    /// [`Self::eval_range`].
    #[allow(clippy::too_many_arguments)]
    pub fn eval_range_mean(
        &self,
        t: &[i64],
        y: &[f64],
        n: usize,
        segment: &mut usize,
        range: std::ops::Range<usize>,
        other: &[f64],
        out: &mut [f64],
    ) {
        eval_range_mean(self, t, y, n, segment, range, other, out)
    }

    /// The spline at the samples of `range`, handed to `put(at, values)` in
    /// blocks of `PAD` consecutive samples from sample `at`. Segment i
    /// covers the samples from t_i to t_{i+1} (the first from 0, the last to
    /// n). Each segment hands on its first block in the range whatever its
    /// length, then the rest in blocks, the last of which may run up to
    /// `PAD - 1` samples past the segment's end (or the range's): a later
    /// block, or the padding, takes what lies beyond. So the value left at
    /// each sample is the spline's, as long as `put` writes the block and
    /// reads nothing it wrote.
    #[inline(always)]
    fn eval_blocks(
        &self,
        t: &[i64],
        y: &[f64],
        n: usize,
        segment: &mut usize,
        range: std::ops::Range<usize>,
        mut put: impl FnMut(usize, [f64; PAD]),
    ) {
        let (a, b) = (range.start, range.end);
        debug_assert!(b <= n);
        if a >= b {
            return;
        }
        if t.len() == 1 {
            for at in (a..b).step_by(PAD) {
                put(at, [y[0]; PAD]);
            }
            return;
        }
        let segs = t.len() - 1;
        // Slices of the lengths the segments index, so that the loop's
        // indices need no bounds checks.
        let (t, y) = (&t[..=segs], &y[..segs]);
        let (slope, secant, inv_h) = (
            &self.slope[..=segs],
            &self.secant[..segs],
            &self.inv_h[..segs],
        );
        let clamp = |v: i64| v.clamp(0, n as i64) as usize;
        // Segments that end at or before `a` pass with nothing to write.
        let mut i = *segment;
        for j in *segment..segs {
            i = j;
            let lo = if j == 0 { 0 } else { clamp(t[j]) };
            let hi = if j == segs - 1 { n } else { clamp(t[j + 1]) };
            let (from, to) = (lo.max(a), hi.min(b));
            if from < to {
                let ih = inv_h[j];
                let (s0, s1, di) = (slope[j], slope[j + 1], secant[j]);
                let c2 = (3.0 * di - 2.0 * s0 - s1) * ih;
                let c3 = (s0 + s1 - 2.0 * di) * ih * ih;
                let y0 = y[j];
                // The offsets u of a block step by PAD from integer values,
                // exactly, so each sample gets the same u (and bits) as
                // `(at - t_j) as f64` would give; without integer-to-float
                // conversions the blocks vectorise.
                let mut u = [0.0f64; PAD];
                for (k, v) in u.iter_mut().enumerate() {
                    *v = (from as i64 - t[j]) as f64 + k as f64;
                }
                let mut at = from;
                while at < to {
                    let mut v = [0.0f64; PAD];
                    for k in 0..PAD {
                        v[k] = y0 + u[k] * (s0 + u[k] * (c2 + u[k] * c3));
                        u[k] += PAD as f64;
                    }
                    put(at, v);
                    at += PAD;
                }
            }
            if hi >= b {
                break;
            }
        }
        *segment = i;
    }
}

// The evaluations of the methods above, each compiled twice, for the
// baseline x86-64 (SSE2) and for AVX2, the processor's features choosing at
// run time (`multiversion`): the AVX2 clone's blocks run at four lanes where
// SSE2 has two, with the same bits (Rust neither fuses nor reorders
// floating-point operations; tested against a per-sample evaluation).

#[multiversion::multiversion(targets("x86_64+avx2"))]
fn eval_range(
    sp: &SplineScratch,
    t: &[i64],
    y: &[f64],
    n: usize,
    segment: &mut usize,
    range: std::ops::Range<usize>,
    out: &mut [f64],
) {
    let a = range.start;
    assert!(
        out.len() >= range.len() + PAD,
        "spline output needs {PAD} samples of padding"
    );
    sp.eval_blocks(t, y, n, segment, range, |at, v| {
        out[at - a..at - a + PAD].copy_from_slice(&v)
    });
}

#[allow(clippy::too_many_arguments)]
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn eval_range_mean(
    sp: &SplineScratch,
    t: &[i64],
    y: &[f64],
    n: usize,
    segment: &mut usize,
    range: std::ops::Range<usize>,
    other: &[f64],
    out: &mut [f64],
) {
    let a = range.start;
    assert!(
        out.len() >= range.len() + PAD && other.len() >= range.len() + PAD,
        "spline output needs {PAD} samples of padding"
    );
    sp.eval_blocks(t, y, n, segment, range, |at, v| {
        let k = at - a;
        let (o, w) = (&mut out[k..k + PAD], &other[k..k + PAD]);
        for j in 0..PAD {
            o[j] = 0.5 * (w[j] + v[j]);
        }
    });
}

/// Padding that [`SplineScratch::eval_padded`] needs past the last sample.
pub const PAD: usize = 4;

#[cfg(test)]
mod tests {
    use super::*;

    fn fit(t: &[i64], y: &[f64], n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n];
        SplineScratch::default().interpolate(t, y, &mut out);
        out
    }

    #[test]
    fn reproduces_cubics_exactly() {
        // A not-a-knot spline reproduces any cubic polynomial.
        let p = |x: f64| 0.3 - 1.2 * x + 0.05 * x * x - 0.002 * x * x * x;
        let t = [-7i64, -2, 0, 3, 4, 9, 15, 22, 30];
        let y: Vec<f64> = t.iter().map(|&v| p(v as f64)).collect();
        let out = fit(&t, &y, 28);
        for (i, o) in out.iter().enumerate() {
            assert!(
                (o - p(i as f64)).abs() < 1e-10,
                "sample {i}: {o} vs {}",
                p(i as f64)
            );
        }
    }

    #[test]
    fn interpolates_knots_and_matches_scipy() {
        // scipy.interpolate.CubicSpline([0,2,3,7,8], [1,-1,2,0.5,3]) at 1, 4, 5, 6
        // (not-a-knot, scipy 1.17.1).
        let t = [0i64, 2, 3, 7, 8];
        let y = [1.0, -1.0, 2.0, 0.5, 3.0];
        let out = fit(&t, &y, 9);
        for (k, &ti) in t.iter().enumerate() {
            assert!((out[ti as usize] - y[k]).abs() < 1e-12);
        }
        let expect = [
            (1usize, -2.795794392523364),
            (4, 2.7887850467289725),
            (5, 1.8387850467289715),
            (6, 0.5943925233644842),
        ];
        for (i, v) in expect {
            assert!((out[i] - v).abs() < 1e-9, "sample {i}: {} vs {v}", out[i]);
        }
    }

    #[test]
    fn fitting_in_pairs_gives_the_same_bits() {
        let knots = |m: usize, seed: i64| -> (Vec<i64>, Vec<f64>) {
            let t: Vec<i64> = (0..m as i64).map(|i| -3 + 3 * i + (i * seed) % 3).collect();
            let y = t
                .iter()
                .map(|&v| ((v * 37 + seed) as f64 * 0.7).sin())
                .collect();
            (t, y)
        };
        for (ma, mb) in [
            (1, 5),
            (2, 3),
            (4, 4),
            (5, 9),
            (9, 5),
            (300, 301),
            (1000, 4),
        ] {
            let (ta, ya) = knots(ma, 1);
            let (tb, yb) = knots(mb, 2);
            let (mut a, mut b) = (SplineScratch::default(), SplineScratch::default());
            SplineScratch::fit_pair(&mut a, (&ta, &ya), &mut b, (&tb, &yb));
            let (mut ra, mut rb) = (SplineScratch::default(), SplineScratch::default());
            ra.fit(&ta, &ya);
            rb.fit(&tb, &yb);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.slope), bits(&ra.slope), "{ma} {mb}");
            assert_eq!(bits(&b.slope), bits(&rb.slope), "{ma} {mb}");
        }
    }

    #[test]
    fn ranges_and_the_mean_with_another_envelope_give_the_same_bits() {
        // eval_range_mean writes 0.5 (U + S) where the two-step form
        // evaluates S and then averages: the same bits, on long segments
        // (blocks past the first) and short ones, knots beyond both ends.
        let (ta, tb) = (
            [-5i64, 1, 3, 4, 40, 47, 90, 107],
            [-2i64, 2, 9, 33, 60, 61, 99, 130],
        );
        let ya: Vec<f64> = ta.iter().map(|&v| (v as f64 * 0.37).sin()).collect();
        let yb: Vec<f64> = tb.iter().map(|&v| (v as f64 * 0.21).cos()).collect();
        let n = 100;
        let (mut a, mut b) = (SplineScratch::default(), SplineScratch::default());
        a.fit(&ta, &ya);
        b.fit(&tb, &yb);
        let (mut u, mut l) = (vec![0.0; n + PAD], vec![0.0; n + PAD]);
        a.eval_padded(&ta, &ya, &mut u, n);
        b.eval_padded(&tb, &yb, &mut l, n);
        // In ranges of several lengths (one sample, a segment's part, the
        // whole), plain and averaged, with the segment carried between them.
        for len in [1usize, 3, 4, 7, 16, 100] {
            let (mut sa, mut sb) = (0usize, 0usize);
            for start in (0..n).step_by(len) {
                let r = start..(start + len).min(n);
                let (mut ur, mut mr) = (vec![0.0; len + PAD], vec![0.0; len + PAD]);
                a.eval_range(&ta, &ya, n, &mut sa, r.clone(), &mut ur);
                b.eval_range_mean(&tb, &yb, n, &mut sb, r.clone(), &ur, &mut mr);
                for (k, i) in r.enumerate() {
                    assert_eq!(
                        ur[k].to_bits(),
                        u[i].to_bits(),
                        "ranges of {len}, sample {i}"
                    );
                    let m = 0.5 * (u[i] + l[i]);
                    assert_eq!(mr[k].to_bits(), m.to_bits(), "ranges of {len}, sample {i}");
                }
            }
        }
        // And the plain evaluation is the interpolating spline.
        for (k, &t) in ta.iter().enumerate() {
            if (0..n as i64).contains(&t) {
                assert!((u[t as usize] - ya[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_evaluations_compiled_for_this_processor_match_a_per_sample_evaluation() {
        // `eval_range` and `eval_range_mean` run the clone the processor's
        // features choose (AVX2 where it has it); each sample must have the
        // bits of the segment's polynomial evaluated here, one sample at a
        // time, by the same formula (the module doc's). Knots every 1 to 7
        // samples, beyond both ends, evaluated in tiles of 37 samples.
        let n = 2000usize;
        let knots = |seed: i64| -> (Vec<i64>, Vec<f64>) {
            let mut t = vec![-4i64];
            while *t.last().unwrap() < n as i64 + 4 {
                let last = *t.last().unwrap();
                t.push(last + 1 + (last * 7 + seed).rem_euclid(7));
            }
            let y = t
                .iter()
                .map(|&v| ((v + seed) as f64 * 0.37).sin())
                .collect();
            (t, y)
        };
        // S(i) on segment j (the first from 0, the last to n).
        let at = |sp: &SplineScratch, t: &[i64], y: &[f64], i: usize| -> f64 {
            let segs = t.len() - 1;
            let j = (0..segs)
                .find(|&j| j == segs - 1 || (i as i64) < t[j + 1])
                .unwrap();
            let (ih, s0, s1, d) = (sp.inv_h[j], sp.slope[j], sp.slope[j + 1], sp.secant[j]);
            let c2 = (3.0 * d - 2.0 * s0 - s1) * ih;
            let c3 = (s0 + s1 - 2.0 * d) * ih * ih;
            let u = (i as i64 - t[j]) as f64;
            y[j] + u * (s0 + u * (c2 + u * c3))
        };
        let ((ta, ya), (tb, yb)) = (knots(1), knots(2));
        let (mut a, mut b) = (SplineScratch::default(), SplineScratch::default());
        a.fit(&ta, &ya);
        b.fit(&tb, &yb);
        let (mut sa, mut sb) = (0usize, 0usize);
        for start in (0..n).step_by(37) {
            let r = start..(start + 37).min(n);
            let len = r.len() + PAD;
            let (mut u, mut m) = (vec![0.0; len], vec![0.0; len]);
            a.eval_range(&ta, &ya, n, &mut sa, r.clone(), &mut u);
            b.eval_range_mean(&tb, &yb, n, &mut sb, r.clone(), &u, &mut m);
            for (k, i) in r.enumerate() {
                let (ua, ub) = (at(&a, &ta, &ya, i), at(&b, &tb, &yb, i));
                assert_eq!(u[k].to_bits(), ua.to_bits(), "sample {i}");
                assert_eq!(m[k].to_bits(), (0.5 * (ua + ub)).to_bits(), "sample {i}");
            }
        }
    }

    #[test]
    fn small_knot_counts() {
        assert_eq!(fit(&[3], &[2.5], 4), vec![2.5; 4]);
        let line = fit(&[0, 4], &[0.0, 2.0], 5);
        assert!((line[3] - 1.5).abs() < 1e-15);
        let par = fit(&[0, 2, 4], &[0.0, 4.0, 16.0], 5); // y = x^2
        assert!((par[3] - 9.0).abs() < 1e-12 && (par[1] - 1.0).abs() < 1e-12);
    }
}
