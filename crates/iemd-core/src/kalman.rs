//! Kalman filter and Rauch-Tung-Striebel smoother for an AR(p) signal observed
//! in white noise, in companion form, with steady-state gains.
//!
//! State s_t = (x_t, x_{t-1}, ..., x_{t-p+1}); s_{t+1} = F s_t + (a_t, 0, .., 0),
//! F the companion matrix (first row phi, ones below the diagonal), process
//! noise Q = q e_1 e_1'; observation y_t = H s_t + v_t, H = e_1', v_t ~ N(0, R).
//!
//! * The steady-state prediction covariance P solves the Riccati equation
//!   P = F (P - P H' H P / (H P H' + R)) F' + Q, found by iterating it from the
//!   stationary covariance of the AR model (a fixed point; each iteration is
//!   O(p^2) thanks to the companion structure: (F M F')_{ij} needs only shifts
//!   and one row product). Gain K = P H' / (P_00 + R); filtered covariance
//!   P_f = P - K H P; smoother gain J = P_f F' P^-1.
//! * Filter: s_{t|t} = s_{t|t-1} + K (y_t - s_{t|t-1,0}), s_{t+1|t} = F s_{t|t}
//!   (O(p) per sample). Smoother, backwards: s_{t|N} = s_{t|t} + J (s_{t+1|N} -
//!   F s_{t|t}) (O(p^2) per sample: one matrix-vector product, no matrix-matrix
//!   product and no covariance stored per sample; the filtered states, p per
//!   sample, are kept).
//! * Steady-state gains are used from the first sample on, with the state
//!   started at its mean 0; the exact filter differs only over the first few
//!   correlation times.
//! * Log-likelihood over the innovations e_t with variance S = P_00 + R:
//!   ll = -1/2 sum (ln 2 pi S + e_t^2 / S).
//! * R by maximum likelihood ([`fit_ar_plus_noise`]): for each R the AR part
//!   comes from noise-compensated Yule-Walker (gamma_0 - R on the diagonal), and
//!   R/R_max, with R_max the smallest eigenvalue bound (R < gamma_0 (1 - sum of
//!   squared reflection coefficients) keeps the AR part valid), is searched on a
//!   grid refined by golden section; the order p by the state-space BIC
//!   -2 ll + (p + 2) ln N.

use crate::model::{ArModel, autocovariance, levinson_durbin, mean};
use serde::{Deserialize, Serialize};

/// An AR(p) signal plus white noise, ready to filter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateSpace {
    /// The AR model of the signal part (x_t = sum phi_i x_{t-i} + a_t, var a = q).
    pub ar: ArModel,
    /// Measurement noise variance R.
    pub r: f64,
}

/// Steady-state quantities of a [`StateSpace`].
#[derive(Debug, Clone)]
pub struct SteadyState {
    p: usize,
    phi: Vec<f64>,
    /// Kalman gain K (p).
    k: Vec<f64>,
    /// Smoother gain J (p x p, row-major).
    j: Vec<f64>,
    /// Innovation variance S = P_00 + R.
    s: f64,
    /// Whether the Riccati iteration converged.
    pub converged: bool,
}

/// F M F' for the companion F with first row `phi`: O(p^2).
fn companion_sandwich(phi: &[f64], m: &[f64], out: &mut [f64]) {
    let p = phi.len();
    // A = F M: row 0 = phi' M, row i = M row i-1.
    let mut a = vec![0.0; p * p];
    for j in 0..p {
        a[j] = (0..p).map(|k| phi[k] * m[k * p + j]).sum();
    }
    for i in 1..p {
        for j in 0..p {
            a[i * p + j] = m[(i - 1) * p + j];
        }
    }
    // out = A F': column 0 = A phi, column j = A column j-1.
    for i in 0..p {
        out[i * p] = (0..p).map(|k| a[i * p + k] * phi[k]).sum();
        for j in 1..p {
            out[i * p + j] = a[i * p + j - 1];
        }
    }
}

/// Stationary covariance (Toeplitz of the autocovariances) of an AR model, by
/// the inverse Levinson recursion's companion: iterate P = F P F' + Q from Q;
/// falls back to q I scaled when the model is not stable.
fn stationary_covariance(ar: &ArModel) -> Vec<f64> {
    let p = ar.order();
    let mut pm = vec![0.0; p * p];
    pm[0] = ar.sigma2;
    let mut next = vec![0.0; p * p];
    for _ in 0..20000 {
        companion_sandwich(&ar.phi, &pm, &mut next);
        next[0] += ar.sigma2;
        let diff = next
            .iter()
            .zip(&pm)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let scale = next[0].abs().max(f64::MIN_POSITIVE);
        std::mem::swap(&mut pm, &mut next);
        if !pm[0].is_finite() {
            break;
        }
        if diff <= 1e-12 * scale {
            return pm;
        }
    }
    if pm.iter().all(|v| v.is_finite()) {
        pm
    } else {
        let mut eye = vec![0.0; p * p];
        (0..p).for_each(|i| eye[i * p + i] = ar.sigma2.max(f64::MIN_POSITIVE));
        eye
    }
}

fn matmul(a: &[f64], b: &[f64], p: usize) -> Vec<f64> {
    let mut c = vec![0.0; p * p];
    for i in 0..p {
        for k in 0..p {
            let aik = a[i * p + k];
            if aik != 0.0 {
                for j in 0..p {
                    c[i * p + j] += aik * b[k * p + j];
                }
            }
        }
    }
    c
}

fn transpose(a: &[f64], p: usize) -> Vec<f64> {
    let mut t = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..p {
            t[j * p + i] = a[i * p + j];
        }
    }
    t
}

/// Steady-state prediction covariance by the structure-preserving doubling
/// algorithm (Chu, Fan, Lin 2005): with A_0 = F', G_0 = H'H / R, H_0 = Q,
///   W = (I + G_k H_k)^-1, A_{k+1} = A_k W A_k, G_{k+1} = G_k + A_k W G_k A_k',
///   H_{k+1} = H_k + A_k' H_k W A_k,
/// H_k converges quadratically to P. O(p^3) per step, a few tens of steps even
/// for near-unit-root models (where the plain iteration needs thousands).
/// R is floored at 1e-12 q so that G_0 exists. `None` if it does not converge.
fn doubling(phi: &[f64], q: f64, r: f64) -> Option<Vec<f64>> {
    let p = phi.len();
    let mut f = vec![0.0; p * p];
    f[..p].copy_from_slice(phi);
    for i in 1..p {
        f[i * p + i - 1] = 1.0;
    }
    let mut a = transpose(&f, p);
    let mut g = vec![0.0; p * p];
    g[0] = 1.0 / r.max(1e-12 * q).max(f64::MIN_POSITIVE);
    let mut h = vec![0.0; p * p];
    h[0] = q;
    for _ in 0..64 {
        let mut ig = matmul(&g, &h, p);
        (0..p).for_each(|i| ig[i * p + i] += 1.0);
        let w = invert(&ig, p)?;
        let aw = matmul(&a, &w, p);
        let at = transpose(&a, p);
        let a_next = matmul(&aw, &a, p);
        let g_next: Vec<f64> = g
            .iter()
            .zip(matmul(&matmul(&aw, &g, p), &at, p))
            .map(|(x, y)| x + y)
            .collect();
        let h_next: Vec<f64> = h
            .iter()
            .zip(matmul(&matmul(&at, &h, p), &matmul(&w, &a, p), p))
            .map(|(x, y)| x + y)
            .collect();
        let diff = h_next
            .iter()
            .zip(&h)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let scale = h_next[0].abs().max(f64::MIN_POSITIVE);
        (a, g, h) = (a_next, g_next, h_next);
        if !h.iter().all(|v| v.is_finite()) {
            return None;
        }
        if diff <= 1e-14 * scale {
            // Symmetrise.
            let ht = transpose(&h, p);
            return Some(h.iter().zip(&ht).map(|(x, y)| 0.5 * (x + y)).collect());
        }
    }
    None
}

/// Inverts a small matrix (p <= ~20) by Gauss-Jordan with partial pivoting;
/// `None` when singular.
fn invert(m: &[f64], p: usize) -> Option<Vec<f64>> {
    let mut a = m.to_vec();
    let mut inv = vec![0.0; p * p];
    (0..p).for_each(|i| inv[i * p + i] = 1.0);
    let scale = (0..p).map(|i| a[i * p + i].abs()).fold(0.0, f64::max);
    for c in 0..p {
        let piv = (c..p).max_by(|&x, &y| a[x * p + c].abs().total_cmp(&a[y * p + c].abs()))?;
        if !(a[piv * p + c].abs() > 1e-14 * scale) {
            return None;
        }
        for k in 0..p {
            a.swap(c * p + k, piv * p + k);
            inv.swap(c * p + k, piv * p + k);
        }
        let d = a[c * p + c];
        for k in 0..p {
            a[c * p + k] /= d;
            inv[c * p + k] /= d;
        }
        for r in 0..p {
            if r != c {
                let f = a[r * p + c];
                if f != 0.0 {
                    for k in 0..p {
                        a[r * p + k] -= f * a[c * p + k];
                        inv[r * p + k] -= f * inv[c * p + k];
                    }
                }
            }
        }
    }
    Some(inv)
}

impl StateSpace {
    /// Solves the steady-state Riccati equation: by doubling ([`doubling`],
    /// O(p^3) per step), confirmed by a few Riccati iterations (O(p^2) each);
    /// by plain iteration (up to 20,000 steps) should doubling fail.
    /// Independent of N.
    pub fn steady_state(&self) -> SteadyState {
        let p = self.ar.order();
        let phi = self.ar.phi.clone();
        let r = self.r.max(0.0);
        let mut pf = vec![0.0; p * p];
        let (mut pm, mut converged) = match doubling(&phi, self.ar.sigma2, r) {
            Some(pm) => (pm, true),
            None => (stationary_covariance(&self.ar), false),
        };
        let mut next = vec![0.0; p * p];
        // Riccati iteration: the fallback when doubling fails, and otherwise a
        // few steps that confirm the fixed point (and polish it).
        for it in 0..20_000 {
            // P_f = P - P e1 e1' P / (P00 + R)
            let s = pm[0] + r;
            for i in 0..p {
                for j in 0..p {
                    pf[i * p + j] =
                        pm[i * p + j] - if s > 0.0 { pm[i * p] * pm[j] / s } else { 0.0 };
                }
            }
            companion_sandwich(&phi, &pf, &mut next);
            next[0] += self.ar.sigma2;
            // Keep exact symmetry.
            for i in 0..p {
                for j in i + 1..p {
                    let v = 0.5 * (next[i * p + j] + next[j * p + i]);
                    next[i * p + j] = v;
                    next[j * p + i] = v;
                }
            }
            let diff = next
                .iter()
                .zip(&pm)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let scale = next[0].abs().max(f64::MIN_POSITIVE);
            std::mem::swap(&mut pm, &mut next);
            if diff <= 1e-13 * scale {
                converged = true;
                break;
            }
            if converged && it >= 3 {
                break;
            }
        }
        let s = pm[0] + r;
        let k: Vec<f64> = (0..p)
            .map(|i| if s > 0.0 { pm[i * p] / s } else { 0.0 })
            .collect();
        for i in 0..p {
            for j in 0..p {
                pf[i * p + j] = pm[i * p + j] - k[i] * pm[j];
            }
        }
        // J = P_f F' P^-1. (P_f F')_{ij} = sum_k P_f[i,k] F[j,k]: column 0 uses phi,
        // column j >= 1 is P_f column j-1.
        let mut pff = vec![0.0; p * p];
        for i in 0..p {
            pff[i * p] = (0..p).map(|c| pf[i * p + c] * phi[c]).sum();
            for j in 1..p {
                pff[i * p + j] = pf[i * p + j - 1];
            }
        }
        let j = match invert(&pm, p) {
            Some(inv) => {
                let mut j = vec![0.0; p * p];
                for a in 0..p {
                    for b in 0..p {
                        j[a * p + b] = (0..p).map(|c| pff[a * p + c] * inv[c * p + b]).sum();
                    }
                }
                j
            }
            // A singular P (R = 0 and a deterministic model) makes the filter exact:
            // nothing is left for the smoother to add.
            None => vec![0.0; p * p],
        };
        SteadyState {
            p,
            phi,
            k,
            j,
            s,
            converged,
        }
    }
}

/// Output of [`run`].
#[derive(Debug, Clone)]
pub struct Filtered {
    /// Filtered signal x_{t|t}.
    pub filtered: Vec<f64>,
    /// Smoothed signal x_{t|N} (when asked for).
    pub smoothed: Option<Vec<f64>>,
    /// Innovation log-likelihood.
    pub loglik: f64,
}

/// Runs the steady-state filter (and, with `smooth`, the RTS smoother) on `y`
/// (mean removed by the caller). O(N p) for the filter, O(N p^2) for the smoother.
pub fn run(ss: &SteadyState, y: &[f64], smooth: bool) -> Filtered {
    let p = ss.p;
    let n = y.len();
    let mut xp = vec![0.0; p]; // s_{t|t-1}
    let mut states = if smooth { vec![0.0; n * p] } else { Vec::new() };
    let mut filtered = Vec::with_capacity(n);
    let mut ll = 0.0;
    let ln2pis = (2.0 * std::f64::consts::PI * ss.s).ln();
    let mut xf = vec![0.0; p];
    for (t, &yt) in y.iter().enumerate() {
        let e = yt - xp[0];
        if ss.s > 0.0 {
            ll -= 0.5 * (ln2pis + e * e / ss.s);
        }
        for i in 0..p {
            xf[i] = xp[i] + ss.k[i] * e;
        }
        filtered.push(xf[0]);
        if smooth {
            states[t * p..(t + 1) * p].copy_from_slice(&xf);
        }
        xp[0] = (0..p).map(|i| ss.phi[i] * xf[i]).sum();
        xp[1..p].copy_from_slice(&xf[..p - 1]);
    }
    let smoothed = smooth.then(|| {
        let mut out = vec![0.0; n];
        if n == 0 {
            return out;
        }
        let mut xs = states[(n - 1) * p..].to_vec();
        out[n - 1] = xs[0];
        let mut d = vec![0.0; p];
        for t in (0..n - 1).rev() {
            let xt = &states[t * p..(t + 1) * p];
            // d = s_{t+1|N} - F s_{t|t}
            d[0] = xs[0] - (0..p).map(|i| ss.phi[i] * xt[i]).sum::<f64>();
            for i in 1..p {
                d[i] = xs[i] - xt[i - 1];
            }
            for i in 0..p {
                xs[i] = xt[i] + (0..p).map(|c| ss.j[i * p + c] * d[c]).sum::<f64>();
            }
            out[t] = xs[0];
        }
        out
    });
    Filtered {
        filtered,
        smoothed,
        loglik: ll,
    }
}

/// An AR(p) + white(R) model fitted by maximum likelihood, with what was tried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseFit {
    pub model: StateSpace,
    /// Mean removed before fitting.
    pub mean: f64,
    /// Innovation log-likelihood at the optimum (on the fitting sample).
    pub loglik: f64,
    /// State-space BIC of each order tried, the lowest order first.
    pub bic: Vec<f64>,
}

/// AR part for a given R by noise-compensated Yule-Walker; `None` when R leaves
/// no valid AR model.
fn nc_yule_walker(gamma: &[f64], r: f64, p: usize) -> Option<ArModel> {
    let mut g = gamma[..=p].to_vec();
    g[0] -= r;
    let (models, _) = levinson_durbin(&g);
    let m = models.get(p - 1)?.clone();
    (m.sigma2 > 0.0 && m.phi.iter().all(|v| v.is_finite()) && m.is_stable()).then_some(m)
}

fn loglik_at(y: &[f64], gamma: &[f64], r: f64, p: usize) -> Option<(f64, ArModel)> {
    let ar = nc_yule_walker(gamma, r, p)?;
    let ss = StateSpace { ar: ar.clone(), r }.steady_state();
    let f = run(&ss, y, false);
    f.loglik.is_finite().then_some((f.loglik, ar))
}

/// Fits y = AR(p) + white(R) by maximum likelihood for p = pmin..=pmax and keeps
/// the order with the smallest state-space BIC. The likelihood is evaluated on
/// at most `fit_len` samples (the start of the record), the autocovariances on
/// all of it. Cost: O(pmax * grid * fit_len * p).
pub fn fit_ar_plus_noise(y: &[f64], pmin: usize, pmax: usize, fit_len: usize) -> Option<NoiseFit> {
    let mu = mean(y);
    let yc: Vec<f64> = y.iter().map(|v| v - mu).collect();
    let gamma = autocovariance(&yc, pmax);
    if !(gamma[0] > 0.0) {
        return None;
    }
    let yfit = &yc[..yc.len().min(fit_len.max(1))];
    let nfit = yfit.len() as f64;
    let mut best: Option<(f64, usize, f64, f64, ArModel)> = None;
    let mut bics = Vec::new();
    let pmax = pmax.min(yc.len().saturating_sub(1) / 4).max(1);
    for p in pmin.clamp(1, pmax)..=pmax {
        // Largest admissible R: gamma_0 times the product of (1 - k_i^2) bounds it
        // from above (the innovation variance of the order-p fit); search R/bound.
        let (m, _) = levinson_durbin(&gamma[..=p]);
        let Some(top) = m.last() else { break };
        let rmax = top.sigma2;
        let eval = |a: f64| loglik_at(yfit, &gamma, a * rmax, p);
        let grid = [
            0.0, 1e-3, 0.01, 0.03, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99,
            0.995, 0.999,
        ];
        let vals: Vec<Option<(f64, ArModel)>> = grid.iter().map(|&a| eval(a)).collect();
        let Some(ib) = (0..grid.len())
            .filter(|&i| vals[i].is_some())
            .max_by(|&a, &b| {
                vals[a]
                    .as_ref()
                    .unwrap()
                    .0
                    .total_cmp(&vals[b].as_ref().unwrap().0)
            })
        else {
            continue;
        };
        // Golden-section refinement between the grid neighbours.
        let (mut lo, mut hi) = (
            grid[ib.saturating_sub(1)],
            grid[(ib + 1).min(grid.len() - 1)],
        );
        let (mut ba, mut bl, mut bar) = (
            grid[ib],
            vals[ib].as_ref().unwrap().0,
            vals[ib].as_ref().unwrap().1.clone(),
        );
        let g = 0.618_033_988_749_895;
        for _ in 0..12 {
            let (c, d) = (hi - g * (hi - lo), lo + g * (hi - lo));
            let fc = eval(c).map(|v| v.0).unwrap_or(f64::NEG_INFINITY);
            let fd = eval(d).map(|v| v.0).unwrap_or(f64::NEG_INFINITY);
            if fc > fd {
                hi = d
            } else {
                lo = c
            }
            for (a, f) in [(c, fc), (d, fd)] {
                if f > bl {
                    if let Some((_, ar)) = eval(a) {
                        (ba, bl, bar) = (a, f, ar);
                    }
                }
            }
        }
        let bic = -2.0 * bl + (p as f64 + 2.0) * nfit.ln();
        bics.push(bic);
        if best.as_ref().is_none_or(|b| bic < b.0) {
            best = Some((bic, p, ba * rmax, bl, bar));
        }
    }
    let (_, _, r, ll, ar) = best?;
    Some(NoiseFit {
        model: StateSpace { ar, r },
        mean: mu,
        loglik: ll,
        bic: bics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense reference: the time-varying Kalman filter and RTS smoother with full
    /// matrices, started at the steady-state prediction covariance (so its gains
    /// equal the steady-state ones at every step).
    fn dense_reference(ssm: &StateSpace, y: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let p = ssm.ar.order();
        let ss = ssm.steady_state();
        let n = y.len();
        let mut f = vec![0.0; p * p];
        f[..p].copy_from_slice(&ssm.ar.phi);
        for i in 1..p {
            f[i * p + i - 1] = 1.0;
        }
        let mul = |a: &[f64], b: &[f64]| -> Vec<f64> {
            let mut c = vec![0.0; p * p];
            for i in 0..p {
                for j in 0..p {
                    c[i * p + j] = (0..p).map(|k| a[i * p + k] * b[k * p + j]).sum();
                }
            }
            c
        };
        let tr = |a: &[f64]| -> Vec<f64> {
            let mut c = vec![0.0; p * p];
            for i in 0..p {
                for j in 0..p {
                    c[j * p + i] = a[i * p + j];
                }
            }
            c
        };
        // Steady-state P from the implementation's gain: recompute by iterating densely.
        let mut pp = stationary_covariance(&ssm.ar);
        for _ in 0..5000 {
            let s = pp[0] + ssm.r;
            let mut pf = pp.clone();
            for i in 0..p {
                for j in 0..p {
                    pf[i * p + j] -= pp[i * p] * pp[j] / s;
                }
            }
            let mut nx = mul(&mul(&f, &pf), &tr(&f));
            nx[0] += ssm.ar.sigma2;
            pp = nx;
        }
        let s = pp[0] + ssm.r;
        let k: Vec<f64> = (0..p).map(|i| pp[i * p] / s).collect();
        for i in 0..p {
            assert!(
                (k[i] - ss.k[i]).abs() < 1e-9,
                "gain {i}: {} vs {}",
                k[i],
                ss.k[i]
            );
        }
        let mut pf = pp.clone();
        for i in 0..p {
            for j in 0..p {
                pf[i * p + j] -= k[i] * pp[j];
            }
        }
        let j = mul(&mul(&pf, &tr(&f)), &invert(&pp, p).unwrap());
        let mut xs = vec![vec![0.0; p]; n];
        let mut xp = vec![0.0; p];
        for t in 0..n {
            let e = y[t] - xp[0];
            let xf: Vec<f64> = (0..p).map(|i| xp[i] + k[i] * e).collect();
            xp = (0..p)
                .map(|i| (0..p).map(|c| f[i * p + c] * xf[c]).sum())
                .collect();
            xs[t] = xf;
        }
        let filt: Vec<f64> = xs.iter().map(|v| v[0]).collect();
        let mut sm = xs.clone();
        for t in (0..n - 1).rev() {
            let pred: Vec<f64> = (0..p)
                .map(|i| (0..p).map(|c| f[i * p + c] * xs[t][c]).sum())
                .collect();
            let d: Vec<f64> = (0..p).map(|i| sm[t + 1][i] - pred[i]).collect();
            sm[t] = (0..p)
                .map(|i| xs[t][i] + (0..p).map(|c| j[i * p + c] * d[c]).sum::<f64>())
                .collect();
        }
        (filt, sm.iter().map(|v| v[0]).collect())
    }

    fn noisy_ar2(n: usize) -> Vec<f64> {
        let mut s = 99u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut x = vec![0.0; n];
        for t in 2..n {
            x[t] = 1.6 * x[t - 1] - 0.8 * x[t - 2] + u();
        }
        x.iter().map(|v| v + 2.0 * u()).collect()
    }

    #[test]
    fn matches_dense_reference() {
        let y = noisy_ar2(400);
        let m = StateSpace {
            ar: ArModel {
                phi: vec![1.6, -0.8],
                sigma2: 1.0 / 12.0,
            },
            r: 4.0 / 12.0,
        };
        let ss = m.steady_state();
        assert!(ss.converged);
        let out = run(&ss, &y, true);
        let (f, s) = dense_reference(&m, &y);
        for t in 0..y.len() {
            assert!((out.filtered[t] - f[t]).abs() < 1e-9, "filter t={t}");
            assert!(
                (out.smoothed.as_ref().unwrap()[t] - s[t]).abs() < 1e-9,
                "smoother t={t}"
            );
        }
    }

    #[test]
    fn smoothing_reduces_error_and_ml_finds_the_noise() {
        let n = 20000;
        let mut s = 5u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut x = vec![0.0; n];
        for t in 2..n {
            x[t] = 1.6 * x[t - 1] - 0.8 * x[t - 2] + u();
        }
        let y: Vec<f64> = x.iter().map(|v| v + 2.0 * u()).collect();
        let fit = fit_ar_plus_noise(&y, 1, 6, 20000).unwrap();
        let r_true = 4.0 / 12.0;
        assert!(
            (fit.model.r - r_true).abs() < 0.15 * r_true,
            "R = {}",
            fit.model.r
        );
        let ss = fit.model.steady_state();
        let yc: Vec<f64> = y.iter().map(|v| v - fit.mean).collect();
        let out = run(&ss, &yc, true);
        let rmse = |e: &[f64]| {
            (e.iter()
                .zip(&x)
                .map(|(a, b)| (a + fit.mean - b).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt()
        };
        let raw = (y.iter().zip(&x).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / n as f64).sqrt();
        let (rf, rs) = (rmse(&out.filtered), rmse(out.smoothed.as_ref().unwrap()));
        assert!(rs < rf && rf < raw, "raw {raw} filter {rf} smoother {rs}");
    }
}
