//! Autoregressive models of a (mixed) IMF: order by BIC, least-squares and
//! Yule-Walker estimates, residual whiteness, and the ACF/PACF identification of
//! the paper's Table 1.
//!
//! Convention (the one this API exposes): an AR(p) model is
//!
//!   x_t = phi_1 x_{t-1} + ... + phi_p x_{t-p} + a_t,   a_t ~ N(0, sigma_a^2),
//!
//! the phi of the paper's equation (12). The paper's Table 3 lists the
//! coefficients of the polynomial 1 + c_1 z^-1 + ... + c_p z^-p with c_i = -phi_i;
//! [`ArModel::polynomial`] returns those.
//!
//! * Least squares (the paper): regress x_t on x_{t-1..t-p} over the common
//!   sample t = p_max..N-1 for every order, so the BIC values compare like with
//!   like; the p_max x p_max normal equations are formed once (O(N p_max^2)) and
//!   each order solved by Cholesky (nalgebra, O(p^3); why Cholesky of the normal
//!   equations rather than QR: the comment in [`least_squares`]).
//! * Yule-Walker: biased autocovariances gamma_0..gamma_pmax (O(N p_max)), then
//!   Levinson-Durbin, which yields phi and sigma_a^2 for every order 1..p_max in
//!   one O(p_max^2) pass, and the partial autocorrelations as reflection
//!   coefficients.
//! * BIC(p) = N ln sigma_a^2 + p ln N (the paper's equation (13)).
//! * Whiteness of the residual: the paper's criterion (equation (14)),
//!   sqrt(N) |rho_k| / sqrt(1 + 2 sum_{i<k} rho_i^2) <= 1.96 for each lag k, and
//!   the Ljung-Box statistic Q = N (N+2) sum_k rho_k^2 / (N-k) against
//!   chi^2(lags) (the p-value from statrs).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// A fitted AR(p) model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArModel {
    /// phi_1..phi_p, with x_t = sum phi_i x_{t-i} + a_t.
    pub phi: Vec<f64>,
    /// Innovation variance sigma_a^2.
    pub sigma2: f64,
}

impl ArModel {
    /// Order p.
    pub fn order(&self) -> usize {
        self.phi.len()
    }
    /// Coefficients 1, -phi_1, ..., -phi_p of the AR polynomial (paper Table 3).
    pub fn polynomial(&self) -> Vec<f64> {
        std::iter::once(1.0)
            .chain(self.phi.iter().map(|p| -p))
            .collect()
    }
    /// Whether every root of the AR polynomial lies inside the unit circle,
    /// tested by the Schur-Cohn (step-down) recursion: all reflection
    /// coefficients |k| < 1. O(p^2).
    pub fn is_stable(&self) -> bool {
        let mut a = self.phi.clone();
        while let Some(&k) = a.last() {
            if !(k.abs() < 1.0) {
                return false;
            }
            let p = a.len();
            let d = 1.0 - k * k;
            let prev: Vec<f64> = (0..p - 1).map(|i| (a[i] + k * a[p - 2 - i]) / d).collect();
            a = prev;
        }
        true
    }
}

/// Mean of `x`.
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// Biased autocovariances gamma_0..gamma_maxlag of `x` about its mean,
/// gamma_k = (1/N) sum_{t} (x_t - m)(x_{t+k} - m). O(N maxlag).
pub fn autocovariance(x: &[f64], maxlag: usize) -> Vec<f64> {
    let n = x.len();
    let m = mean(x);
    let c: Vec<f64> = x.iter().map(|v| v - m).collect();
    (0..=maxlag)
        .map(|k| {
            if k >= n {
                0.0
            } else {
                c[..n - k]
                    .iter()
                    .zip(&c[k..])
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    / n as f64
            }
        })
        .collect()
}

/// Levinson-Durbin recursion on autocovariances gamma_0..gamma_P. Returns, for
/// p = 1..=P, the Yule-Walker model of order p, and the reflection coefficients
/// (the partial autocorrelations at lags 1..=P). Stops early (shorter result)
/// when the prediction error variance reaches 0.
pub fn levinson_durbin(gamma: &[f64]) -> (Vec<ArModel>, Vec<f64>) {
    let pmax = gamma.len().saturating_sub(1);
    let mut models = Vec::with_capacity(pmax);
    let mut pacf = Vec::with_capacity(pmax);
    let mut buf = vec![0.0; 2 * pmax];
    levinson_in_place(gamma, &mut buf, |phi, err, k| {
        pacf.push(k);
        models.push(ArModel {
            phi: phi.to_vec(),
            sigma2: err.max(0.0),
        });
    });
    (models, pacf)
}

/// The recursion of [`levinson_durbin`] without allocating: `buf` (at least
/// 2 P values) holds the coefficients, and after each order p that runs,
/// `each(phi_1..phi_p, prediction error, reflection coefficient)` is
/// called. Returns the number of orders run and the last prediction error
/// (gamma_0 if none ran). O(P^2). The bisections of the noise bound call it
/// 60 times per order and grid point; with a model allocated per order, the
/// allocator had taken a tenth of a stream's refits.
pub(crate) fn levinson_in_place(
    gamma: &[f64],
    buf: &mut [f64],
    mut each: impl FnMut(&[f64], f64, f64),
) -> (usize, f64) {
    let pmax = gamma.len().saturating_sub(1);
    let (mut phi, mut next) = buf[..2 * pmax].split_at_mut(pmax);
    let mut err = gamma.first().copied().unwrap_or(0.0);
    for p in 1..=pmax {
        if !(err > 0.0) {
            return (p - 1, err);
        }
        let acc: f64 = (0..p - 1).map(|i| phi[i] * gamma[p - 1 - i]).sum();
        let k = (gamma[p] - acc) / err;
        for i in 0..p - 1 {
            next[i] = phi[i] - k * phi[p - 2 - i];
        }
        next[p - 1] = k;
        std::mem::swap(&mut phi, &mut next);
        err *= 1.0 - k * k;
        each(&phi[..p], err, k);
    }
    (pmax, err)
}

/// Yule-Walker models of orders 1..=pmax for `x` (mean removed).
pub fn yule_walker(x: &[f64], pmax: usize) -> Vec<ArModel> {
    levinson_durbin(&autocovariance(x, pmax)).0
}

/// Least-squares AR fits of orders 1..=pmax over the common sample t >= pmax,
/// mean removed. Orders whose normal equations are singular are left out.
/// Returns (order, model) pairs and the number of equations N = len - pmax.
pub fn least_squares(x: &[f64], pmax: usize) -> (Vec<(usize, ArModel)>, usize) {
    let n = x.len();
    if n <= 2 * pmax + 1 || pmax == 0 {
        return (Vec::new(), 0);
    }
    let m = mean(x);
    let c: Vec<f64> = x.iter().map(|v| v - m).collect();
    let neq = n - pmax;
    // G[i][j] = sum_t x_{t-1-i} x_{t-1-j}, b[i] = sum_t x_t x_{t-1-i}, yy = sum x_t^2.
    let mut g = vec![vec![0.0; pmax]; pmax];
    let mut b = vec![0.0; pmax];
    let mut yy = 0.0;
    for t in pmax..n {
        let yt = c[t];
        yy += yt * yt;
        // lags[pmax - 1 - i] = x_{t-1-i}; row i of G takes x_{t-1-j}, j = i..pmax.
        let lags = &c[t - pmax..t];
        for (i, gi) in g.iter_mut().enumerate() {
            let xi = lags[pmax - 1 - i];
            b[i] += yt * xi;
            for (gij, &xj) in gi[i..].iter_mut().zip(lags[..pmax - i].iter().rev()) {
                *gij += xi * xj;
            }
        }
    }
    for i in 0..pmax {
        for j in 0..i {
            g[i][j] = g[j][i];
        }
    }
    // Cholesky of the normal equations (nalgebra), each order's system being the leading
    // p x p block of G. Why not QR of the N x p design, which would keep cond(X) where
    // the normal equations square it: G is formed once in O(N p_max^2) and shared by
    // every order, where a QR costs about four times the flops and N p_max values of
    // memory (115 MB for an hour at 100 Hz and p_max = 40); G is a (windowed)
    // autocovariance matrix, whose condition is the spread of the IMF's spectrum over
    // its band, and an order whose pivot falls below 1e-13 of the largest diagonal
    // (a condition number near 1/eps, where the fit would be noise) is left out rather
    // than solved; the orders kept are compared by BIC, which needs sigma^2 to a few
    // digits, not phi to full precision.
    let g = DMatrix::from_fn(pmax, pmax, |i, j| g[i][j]);
    let mut out = Vec::new();
    for p in 1..=pmax {
        let sub = g.view((0, 0), (p, p));
        let rhs = DVector::from_column_slice(&b[..p]);
        if let Some(phi) = spd_solve(sub.clone_owned(), &rhs) {
            // Residual sum of squares: yy - 2 phi.b + phi' G phi.
            let rss = yy - 2.0 * phi.dot(&rhs) + phi.dot(&(sub * &phi));
            out.push((
                p,
                ArModel {
                    phi: phi.as_slice().to_vec(),
                    sigma2: (rss / neq as f64).max(0.0),
                },
            ));
        }
    }
    (out, neq)
}

/// Solves the symmetric positive definite system A x = b by Cholesky (nalgebra); `None`
/// when A is not numerically positive definite (a pivot at or below 1e-13 of the
/// largest diagonal of A) or the solution is not finite.
fn spd_solve(a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let scale = a.diagonal().iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let chol = a.cholesky()?;
    let l = chol.l_dirty();
    if !(0..b.len()).all(|i| l[(i, i)] * l[(i, i)] > 1e-13 * scale) {
        return None;
    }
    let x = chol.solve(b);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// BIC(p) = N ln sigma^2 + p ln N.
pub fn bic(n: usize, sigma2: f64, p: usize) -> f64 {
    let n = n as f64;
    n * sigma2.max(f64::MIN_POSITIVE).ln() + p as f64 * n.ln()
}

/// Residuals a_t = x_t - sum phi_i x_{t-i} for t >= p (mean removed).
pub fn residuals(x: &[f64], model: &ArModel) -> Vec<f64> {
    let m = mean(x);
    let p = model.order();
    (p..x.len())
        .map(|t| {
            let pred: f64 = (0..p).map(|i| model.phi[i] * (x[t - 1 - i] - m)).sum();
            x[t] - m - pred
        })
        .collect()
}

/// Whiteness of a residual series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Whiteness {
    /// Lags tested.
    pub lags: usize,
    /// Lags passing the paper's criterion (equation (14)) at 1.96.
    pub paper_lags_passed: usize,
    /// Ljung-Box statistic and its p-value against chi^2(lags).
    pub ljung_box_q: f64,
    pub ljung_box_p: f64,
}

/// Tests a residual series for whiteness over lags 1..=lags.
pub fn whiteness(r: &[f64], lags: usize) -> Whiteness {
    let n = r.len() as f64;
    let g = autocovariance(r, lags);
    let rho: Vec<f64> = if g[0] > 0.0 {
        g[1..].iter().map(|v| v / g[0]).collect()
    } else {
        vec![0.0; lags]
    };
    let mut cum = 0.0f64;
    let mut passed = 0;
    let mut q = 0.0;
    for (k, &rk) in rho.iter().enumerate() {
        let stat = n.sqrt() * rk.abs() / (1.0 + 2.0 * cum).sqrt();
        passed += (stat <= 1.96) as usize;
        cum += rk * rk;
        q += rk * rk / (n - (k + 1) as f64);
    }
    q *= n * (n + 2.0);
    Whiteness {
        lags,
        paper_lags_passed: passed,
        ljung_box_q: q,
        ljung_box_p: chi2_sf(q, lags as f64),
    }
}

/// Upper tail P(X > x) of chi^2(k) (statrs' regularised incomplete gamma); 1
/// for x <= 0 or an invalid k.
pub fn chi2_sf(x: f64, k: f64) -> f64 {
    if !(x > 0.0) {
        return 1.0;
    }
    ChiSquared::new(k).map_or(1.0, |d| d.sf(x))
}

/// Which model family the ACF/PACF cut-offs point to (paper Table 1): AR when
/// the PACF cuts off and the ACF tails off, MA when the ACF cuts off and the
/// PACF tails off, ARMA when both tail off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    Ar,
    Ma,
    Arma,
}

/// Lag after which a correlation sequence stays inside the 95% band
/// +-1.96/sqrt(N) (the "cut-off"), or `None` when it does not within the lags.
fn cutoff(r: &[f64], n: usize) -> Option<usize> {
    let band = 1.96 / (n as f64).sqrt();
    let last_out = r.iter().rposition(|v| v.abs() > band);
    match last_out {
        None => Some(0),
        Some(i) if i + 1 < r.len() / 2 => Some(i + 1),
        _ => None,
    }
}

/// Identifies the family from the ACF (lags 1..) and PACF (lags 1..).
pub fn identify(acf: &[f64], pacf: &[f64], n: usize) -> Family {
    match (cutoff(acf, n), cutoff(pacf, n)) {
        (_, Some(_)) if cutoff(acf, n).is_none() => Family::Ar,
        (Some(_), None) => Family::Ma,
        (Some(a), Some(p)) => {
            if p <= a {
                Family::Ar
            } else {
                Family::Ma
            }
        }
        _ => Family::Arma,
    }
}

/// Zero-mean and normality checks of a series (reported, never gating).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checks {
    /// Mean, and the t statistic mean / (sd / sqrt(N)) (|t| < 1.96: zero mean).
    pub mean: f64,
    pub mean_t: f64,
    /// Skewness, excess kurtosis and the Jarque-Bera p-value (chi^2(2)).
    pub skewness: f64,
    pub excess_kurtosis: f64,
    pub jarque_bera_p: f64,
}

/// Zero-mean t test and Jarque-Bera normality test. O(N).
pub fn checks(x: &[f64]) -> Checks {
    let n = x.len() as f64;
    let m = mean(x);
    let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
    for v in x {
        let d = v - m;
        m2 += d * d;
        m3 += d * d * d;
        m4 += d * d * d * d;
    }
    m2 /= n;
    m3 /= n;
    m4 /= n;
    let sd = m2.sqrt();
    let skew = if m2 > 0.0 { m3 / m2.powf(1.5) } else { 0.0 };
    let kurt = if m2 > 0.0 { m4 / (m2 * m2) - 3.0 } else { 0.0 };
    let jb = n / 6.0 * (skew * skew + kurt * kurt / 4.0);
    Checks {
        mean: m,
        mean_t: if sd > 0.0 { m / (sd / n.sqrt()) } else { 0.0 },
        skewness: skew,
        excess_kurtosis: kurt,
        jarque_bera_p: (-jb / 2.0).exp(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ar2(n: usize) -> Vec<f64> {
        // x_t = 1.5 x_{t-1} - 0.7 x_{t-2} + a_t, a_t from a fixed LCG.
        let mut s = 12345u64;
        let mut x = vec![0.0; n];
        for t in 2..n {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let a = ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
            x[t] = 1.5 * x[t - 1] - 0.7 * x[t - 2] + a;
        }
        x
    }

    #[test]
    fn ls_and_yw_recover_an_ar2() {
        let x = ar2(20000);
        let (ls, neq) = least_squares(&x, 6);
        assert_eq!(neq, 20000 - 6);
        let best = ls
            .iter()
            .min_by(|a, b| bic(neq, a.1.sigma2, a.0).total_cmp(&bic(neq, b.1.sigma2, b.0)))
            .unwrap();
        assert_eq!(best.0, 2);
        assert!((best.1.phi[0] - 1.5).abs() < 0.02 && (best.1.phi[1] + 0.7).abs() < 0.02);
        let yw = yule_walker(&x, 6);
        assert!((yw[1].phi[0] - 1.5).abs() < 0.02 && (yw[1].phi[1] + 0.7).abs() < 0.02);
        assert!((yw[1].sigma2 - 1.0 / 12.0).abs() < 0.005);
        assert!(yw[1].is_stable());
        assert_eq!(best.1.polynomial().len(), 3);
        let w = whiteness(&residuals(&x, &best.1), 20);
        assert!(w.ljung_box_p > 0.001, "{w:?}");
    }

    #[test]
    fn stability_test() {
        assert!(
            ArModel {
                phi: vec![0.5],
                sigma2: 1.0
            }
            .is_stable()
        );
        assert!(
            !ArModel {
                phi: vec![1.0],
                sigma2: 1.0
            }
            .is_stable()
        );
        assert!(
            !ArModel {
                phi: vec![2.0, -0.5],
                sigma2: 1.0
            }
            .is_stable()
        );
        // The paper's IMF_6 polynomial 1 - 3.4799 z^-1 + 4.4906 z^-2 - 2.5336 z^-3 + 0.5232 z^-4
        // read with Table 3 as polynomial coefficients: phi = (3.4799, -4.4906, 2.5336, -0.5232).
        assert!(
            ArModel {
                phi: vec![3.4799, -4.4906, 2.5336, -0.5232],
                sigma2: 1.0
            }
            .is_stable()
        );
    }

    #[test]
    fn chi2_tail_is_close() {
        // chi2.sf(31.41, 20) = 0.0500 (scipy).
        assert!((chi2_sf(31.4104, 20.0) - 0.05).abs() < 2e-3);
    }
}
