//! Local extrema and zero crossings, found in one streaming pass.
//!
//! A sample is a maximum when it is strictly greater than its neighbours; a flat
//! run (plateau) that rises on one side and falls on the other counts once, at
//! its middle sample (floor of the midpoint). Minima likewise. The first and last
//! samples are never extrema (the envelopes get their ends from mirroring).
//! A zero crossing is a change of sign between successive non-zero samples, so
//! a run of exact zeros between opposite signs counts once.
//!
//! The scan is branch-free (selects and unconditional stores into buffers sized
//! for the worst case), since on noise-like IMFs about every other sample is an
//! extremum and a branch would be mispredicted half of the time. Cost: O(n).

/// Extrema of one series: indices of maxima and minima, and the zero crossings.
#[derive(Debug, Default, Clone)]
pub struct Extrema {
    max_buf: Vec<i64>,
    min_buf: Vec<i64>,
    n_max: usize,
    n_min: usize,
    /// Number of zero crossings.
    pub zero_crossings: usize,
}

impl Extrema {
    /// Indices of the maxima, increasing.
    pub fn maxima(&self) -> &[i64] {
        &self.max_buf[..self.n_max]
    }
    /// Indices of the minima, increasing.
    pub fn minima(&self) -> &[i64] {
        &self.min_buf[..self.n_min]
    }
    /// Maxima plus minima.
    pub fn count(&self) -> usize {
        self.n_max + self.n_min
    }

    /// Scans `x`.
    pub fn scan(&mut self, x: &[f64]) {
        let has_ties = x.windows(2).any(|w| w[0] == w[1]) || x.contains(&0.0);
        self.scan_with(x, has_ties);
    }

    /// `x[i] -= m[i]` for every i, then scans the result.
    pub fn subtract_and_scan(&mut self, x: &mut [f64], m: &[f64]) {
        debug_assert_eq!(x.len(), m.len());
        // The subtraction vectorises; it also tells whether the result has
        // plateaus or exact zeros, which only the general scan handles.
        let mut ties = false;
        let mut prev = f64::NAN;
        for (a, b) in x.iter_mut().zip(m) {
            let v = *a - b;
            *a = v;
            ties |= (v == prev) | (v == 0.0);
            prev = v;
        }
        self.scan_with(x, ties);
    }

    /// Scans `x`, told whether two successive samples are equal or one is
    /// zero (`has_ties`; false when it is not so gives wrong extrema).
    pub(crate) fn scan_with(&mut self, x: &[f64], has_ties: bool) {
        scan_with(self, x, has_ties)
    }

    #[inline(always)]
    fn scan_with_inline(&mut self, x: &[f64], has_ties: bool) {
        let cap = x.len() / 2 + 2;
        if self.max_buf.len() < cap {
            self.max_buf.resize(cap, 0);
            self.min_buf.resize(cap, 0);
        }
        if has_ties || x.len() < 3 {
            let mut s = Scanner::start(self, x.first().copied().unwrap_or(0.0));
            for (i, &v) in x.iter().enumerate().skip(1) {
                s.push(i, v);
            }
            (self.n_max, self.n_min, self.zero_crossings) = s.finish();
        } else {
            self.scan_strict(x);
        }
    }

    /// The scan when no two successive samples are equal and none is zero:
    /// every extremum is strict and every sign change a crossing.
    ///
    /// Then no difference x[i+1] - x[i] is zero (the difference of two
    /// distinct floats never is) and neither is any sample, so "rises" and
    /// "positive" are the sign bits alone. The scan packs them 64 samples to
    /// a word: D holds the sign bits of the differences d_i = x[i+1] - x[i],
    /// Z those of the samples. Sample i is a maximum when d_{i-1} > 0 and
    /// d_i < 0, a bit of !(D << 1) & D; a minimum when (D << 1) & !D; a
    /// crossing lies between i and i+1 where Z and Z >> 1 differ. The indices
    /// are then read off the set bits. About four instructions per sample
    /// and per extremum instead of some thirty.
    #[inline(always)]
    fn scan_strict(&mut self, x: &[f64]) {
        let n = x.len();
        let (mut n_max, mut n_min, mut zc) = (0usize, 0usize, 0usize);
        let (maxb, minb) = (&mut self.max_buf[..], &mut self.min_buf[..]);
        let neg = |v: f64| v.to_bits() >> 63;
        // Words cover samples base..base+64; the carried bits are those of
        // the sample (and difference) just before the word.
        let mut d_carry = neg(x[1] - x[0]);
        let mut z_carry = neg(x[0]);
        let mut base = 1usize;
        // Samples 1..n-1 can be extrema; crossings lie between 0..n-1 and
        // their successors, the first (between 0 and 1) counted here.
        while base < n - 1 {
            let len = (n - 1 - base).min(64);
            let (mut dw, mut zw) = (0u64, 0u64);
            for k in 0..len {
                let i = base + k;
                dw |= neg(x[i + 1] - x[i]) << k;
                zw |= neg(x[i]) << k;
            }
            let valid = if len == 64 {
                u64::MAX
            } else {
                (1u64 << len) - 1
            };
            let dprev = (dw << 1) | d_carry;
            let zprev = (zw << 1) | z_carry;
            let mut maxw = !dprev & dw & valid;
            let mut minw = dprev & !dw & valid;
            // Crossing between i-1 and i for each sample i of the word.
            zc += ((zw ^ zprev) & valid).count_ones() as usize;
            while maxw != 0 {
                maxb[n_max] = (base + maxw.trailing_zeros() as usize) as i64;
                n_max += 1;
                maxw &= maxw - 1;
            }
            while minw != 0 {
                minb[n_min] = (base + minw.trailing_zeros() as usize) as i64;
                n_min += 1;
                minw &= minw - 1;
            }
            d_carry = (dw >> (len - 1)) & 1;
            z_carry = (zw >> (len - 1)) & 1;
            base += len;
        }
        // The crossing between the last two samples.
        zc += (z_carry != neg(x[n - 1])) as usize;
        (self.n_max, self.n_min, self.zero_crossings) = (n_max, n_min, zc);
    }
}

/// [`Extrema::scan_with`], compiled twice, for the baseline x86-64 (SSE2)
/// and for AVX2, the processor's features choosing at run time
/// (`multiversion`): the strict scan's sign bits are gathered four lanes at
/// a time. Integer and comparison work only, so the same result either way.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn scan_with(e: &mut Extrema, x: &[f64], has_ties: bool) {
    e.scan_with_inline(x, has_ties)
}

/// State of a scan in progress; `push` takes the samples in order.
struct Scanner<'a> {
    max_buf: &'a mut [i64],
    min_buf: &'a mut [i64],
    n_max: usize,
    n_min: usize,
    prev: f64,
    /// Sign of the last non-zero first difference (0 before the first).
    last: i64,
    /// Index where the current level began.
    run_start: usize,
    /// Sign of the last non-zero sample, and the crossings so far.
    zsign: i64,
    zc: usize,
}

#[inline(always)]
fn sign(v: f64) -> i64 {
    (v > 0.0) as i64 - (v < 0.0) as i64
}

impl<'a> Scanner<'a> {
    /// Starts a scan; the buffers must hold n/2 + 2 entries (extrema
    /// alternate, so there are at most n/2 + 1 of each kind, and one more slot
    /// takes the unconditional store after the last).
    #[inline(always)]
    fn start(e: &'a mut Extrema, first: f64) -> Self {
        Scanner {
            max_buf: &mut e.max_buf,
            min_buf: &mut e.min_buf,
            n_max: 0,
            n_min: 0,
            prev: first,
            last: 0,
            run_start: 0,
            zsign: sign(first),
            zc: 0,
        }
    }

    /// Takes sample `i` (value `v`); the previous call took sample `i - 1`.
    #[inline(always)]
    fn push(&mut self, i: usize, v: f64) {
        let s = sign(v - self.prev);
        self.prev = v;
        let nz = s != 0;
        let turn = nz & (s != self.last) & (self.last != 0);
        let mid = ((self.run_start + i - 1) / 2) as i64;
        self.max_buf[self.n_max] = mid;
        self.n_max += (turn & (self.last > 0)) as usize;
        self.min_buf[self.n_min] = mid;
        self.n_min += (turn & (self.last < 0)) as usize;
        self.last = if nz { s } else { self.last };
        self.run_start = if nz { i } else { self.run_start };
        let z = sign(v);
        self.zc += ((z != 0) & (z != self.zsign) & (self.zsign != 0)) as usize;
        self.zsign = if z != 0 { z } else { self.zsign };
    }

    /// The counts: (maxima, minima, zero crossings).
    #[inline(always)]
    fn finish(self) -> (usize, usize, usize) {
        (self.n_max, self.n_min, self.zc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ext(x: &[f64]) -> (Vec<i64>, Vec<i64>, usize) {
        let mut e = Extrema::default();
        e.scan(x);
        (e.maxima().to_vec(), e.minima().to_vec(), e.zero_crossings)
    }

    #[test]
    fn the_scan_compiled_for_this_processor_matches_the_baseline_build() {
        // `scan_with` runs the clone the processor's features choose (AVX2
        // where it has it); its body called here is this test's baseline
        // build. Noise, and the same noise on a coarse grid (plateaus and
        // exact zeros: the general scan).
        let noise = crate::emd::tests::gauss(10_001, 4);
        let coarse: Vec<f64> = noise.iter().map(|v| (v * 2.0).round() / 2.0).collect();
        for x in [noise, coarse] {
            let ties = x.windows(2).any(|w| w[0] == w[1]) || x.contains(&0.0);
            let (mut a, mut b) = (Extrema::default(), Extrema::default());
            a.scan_with(&x, ties);
            b.scan_with_inline(&x, ties);
            assert!(a.count() > 1000);
            assert_eq!(a.maxima(), b.maxima());
            assert_eq!(a.minima(), b.minima());
            assert_eq!(a.zero_crossings, b.zero_crossings);
        }
    }

    #[test]
    fn strict_extrema() {
        let (mx, mn, _) = ext(&[0.0, 1.0, 0.0, -1.0, 0.5, 0.2]);
        assert_eq!(mx, vec![1, 4]);
        assert_eq!(mn, vec![3]);
    }

    #[test]
    fn plateaus_count_once_at_middle() {
        // Plateau max over 1..=3 -> 2; plateau min over 5..=6 -> 5; a step (no extremum).
        let (mx, mn, _) = ext(&[0.0, 2.0, 2.0, 2.0, 1.0, 0.0, 0.0, 1.0, 1.0, 3.0]);
        assert_eq!(mx, vec![2]);
        assert_eq!(mn, vec![5]);
        let (mx, mn, _) = ext(&[1.0, 1.0, 1.0]);
        assert!(mx.is_empty() && mn.is_empty());
    }

    #[test]
    fn ends_are_not_extrema() {
        let (mx, mn, _) = ext(&[5.0, 0.0, 5.0]);
        assert!(mx.is_empty());
        assert_eq!(mn, vec![1]);
        assert_eq!(ext(&[]), (vec![], vec![], 0));
        assert_eq!(ext(&[1.0]), (vec![], vec![], 0));
    }

    #[test]
    fn alternating_worst_case_fits() {
        let x: Vec<f64> = (0..101)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let (mx, mn, zc) = ext(&x);
        assert_eq!(mx.len() + mn.len(), 99);
        assert_eq!(zc, 100);
    }

    #[test]
    fn strict_and_general_scans_agree() {
        let x: Vec<f64> = (0..2000)
            .map(|i| ((i * 7919 % 1009) as f64 - 504.5).sin())
            .collect();
        let mut a = Extrema::default();
        a.scan_with(&x, false);
        let mut b = Extrema::default();
        b.scan_with(&x, true);
        assert_eq!(a.maxima(), b.maxima());
        assert_eq!(a.minima(), b.minima());
        assert_eq!(a.zero_crossings, b.zero_crossings);
        assert!(a.count() > 500);
    }

    #[test]
    fn word_scan_agrees_at_every_length_around_its_words() {
        // The strict scan packs 64 samples to a word; lengths from 3 up to
        // past two words put the record's end at every position in a word.
        let x: Vec<f64> = (0..200)
            .map(|i| ((i * 7919 % 1009) as f64 - 504.5).sin() + 0.01)
            .collect();
        for n in 3..200 {
            let (mut a, mut b) = (Extrema::default(), Extrema::default());
            a.scan_with(&x[..n], false);
            b.scan_with(&x[..n], true);
            assert_eq!(a.maxima(), b.maxima(), "n = {n}");
            assert_eq!(a.minima(), b.minima(), "n = {n}");
            assert_eq!(a.zero_crossings, b.zero_crossings, "n = {n}");
        }
    }

    #[test]
    fn zero_crossings_skip_exact_zeros() {
        assert_eq!(ext(&[1.0, -1.0, 1.0]).2, 2);
        assert_eq!(ext(&[1.0, 0.0, 0.0, -1.0]).2, 1);
        assert_eq!(ext(&[1.0, 0.0, 1.0]).2, 0);
        assert_eq!(ext(&[0.0, 0.0]).2, 0);
    }

    #[test]
    fn fused_subtraction_matches_two_steps() {
        let x: Vec<f64> = (0..500).map(|i| ((i * 37 % 101) as f64).sin()).collect();
        let m: Vec<f64> = (0..500).map(|i| 0.1 * (i as f64 * 0.01).cos()).collect();
        let mut a = x.clone();
        let mut e1 = Extrema::default();
        e1.subtract_and_scan(&mut a, &m);
        let b: Vec<f64> = x.iter().zip(&m).map(|(x, m)| x - m).collect();
        assert_eq!(a, b);
        let mut e2 = Extrema::default();
        e2.scan(&b);
        assert_eq!(e1.maxima(), e2.maxima());
        assert_eq!(e1.minima(), e2.minima());
        assert_eq!(e1.zero_crossings, e2.zero_crossings);
    }
}
