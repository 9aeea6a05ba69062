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

/// Scratch space reused across spline fits.
#[derive(Debug, Default, Clone)]
pub struct SplineScratch {
    slope: Vec<f64>,
    secant: Vec<f64>,
    diag: Vec<f64>,
    upper: Vec<f64>,
    rhs: Vec<f64>,
}

impl SplineScratch {
    /// Fits the not-a-knot spline through `(t, y)` and writes it at samples
    /// `0..out.len()`. `t` must be strictly increasing and `t.len() == y.len() >= 1`.
    pub fn interpolate(&mut self, t: &[i64], y: &[f64], out: &mut [f64]) {
        let m = t.len();
        debug_assert!(m >= 1 && y.len() == m);
        debug_assert!(t.windows(2).all(|w| w[0] < w[1]));
        if m == 1 {
            out.fill(y[0]);
            return;
        }
        self.secant.clear();
        self.secant
            .extend((0..m - 1).map(|i| (y[i + 1] - y[i]) / (t[i + 1] - t[i]) as f64));
        self.slope.clear();
        self.slope.resize(m, 0.0);
        match m {
            2 => {
                self.slope[0] = self.secant[0];
                self.slope[1] = self.secant[0];
            }
            3 => self.parabola_slopes(t),
            _ => self.not_a_knot_slopes(t),
        }
        self.evaluate(t, y, out);
    }

    /// Slopes of the parabola through three knots.
    fn parabola_slopes(&mut self, t: &[i64]) {
        let h0 = (t[1] - t[0]) as f64;
        let h1 = (t[2] - t[1]) as f64;
        let (d0, d1) = (self.secant[0], self.secant[1]);
        // Second derivative of the parabola, constant: 2 (d1 - d0) / (h0 + h1).
        let c = (d1 - d0) / (h0 + h1);
        self.slope[0] = d0 - c * h0;
        self.slope[1] = d0 + c * h0;
        self.slope[2] = d1 + c * h1;
    }

    /// Assembles and solves the not-a-knot tridiagonal system (m >= 4).
    fn not_a_knot_slopes(&mut self, t: &[i64]) {
        let m = t.len();
        let h = |i: usize| (t[i + 1] - t[i]) as f64;
        let d = &self.secant;
        self.diag.clear();
        self.upper.clear();
        self.rhs.clear();
        // lower[i] is the coefficient of s_{i-1} in row i; kept implicit below.
        let mut lower = 0.0;
        // Row 0 (not-a-knot left).
        let (h0, h1) = (h(0), h(1));
        self.diag.push(h1);
        self.upper.push(h0 + h1);
        self.rhs
            .push(((h0 + 2.0 * (h0 + h1)) * h1 * d[0] + h0 * h0 * d[1]) / (h0 + h1));
        // Forward elimination, row by row (Thomas algorithm).
        for i in 1..m {
            let (l, di, ui, ri) = if i < m - 1 {
                let (hp, hi) = (h(i - 1), h(i));
                (hi, 2.0 * (hp + hi), hp, 3.0 * (hi * d[i - 1] + hp * d[i]))
            } else {
                let (hp, hl) = (h(m - 3), h(m - 2));
                (
                    hp + hl,
                    hp,
                    0.0,
                    (hl * hl * d[m - 3] + (2.0 * (hp + hl) + hl) * hp * d[m - 2]) / (hp + hl),
                )
            };
            lower = l;
            let w = lower / self.diag[i - 1];
            self.diag.push(di - w * self.upper[i - 1]);
            self.upper.push(ui);
            let r = ri - w * self.rhs[i - 1];
            self.rhs.push(r);
        }
        let _ = lower;
        // Back substitution.
        self.slope[m - 1] = self.rhs[m - 1] / self.diag[m - 1];
        for i in (0..m - 1).rev() {
            self.slope[i] = (self.rhs[i] - self.upper[i] * self.slope[i + 1]) / self.diag[i];
        }
    }

    /// Horner evaluation of each segment's cubic on its samples.
    fn evaluate(&self, t: &[i64], y: &[f64], out: &mut [f64]) {
        let n = out.len() as i64;
        let segs = t.len() - 1;
        for i in 0..segs {
            let lo = if i == 0 { 0 } else { t[i].clamp(0, n) };
            let hi = if i == segs - 1 {
                n
            } else {
                t[i + 1].clamp(0, n)
            };
            if lo >= hi {
                continue;
            }
            let hseg = (t[i + 1] - t[i]) as f64;
            let (s0, s1, di) = (self.slope[i], self.slope[i + 1], self.secant[i]);
            let c2 = (3.0 * di - 2.0 * s0 - s1) / hseg;
            let c3 = (s0 + s1 - 2.0 * di) / (hseg * hseg);
            let y0 = y[i];
            let mut u = (lo - t[i]) as f64;
            for o in &mut out[lo as usize..hi as usize] {
                *o = y0 + u * (s0 + u * (c2 + u * c3));
                u += 1.0;
            }
        }
    }
}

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
    fn small_knot_counts() {
        assert_eq!(fit(&[3], &[2.5], 4), vec![2.5; 4]);
        let line = fit(&[0, 4], &[0.0, 2.0], 5);
        assert!((line[3] - 1.5).abs() < 1e-15);
        let par = fit(&[0, 2, 4], &[0.0, 4.0, 16.0], 5); // y = x^2
        assert!((par[3] - 9.0).abs() < 1e-12 && (par[1] - 1.0).abs() < 1e-12);
    }
}
