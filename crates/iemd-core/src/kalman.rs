//! Kalman filter and fixed-interval smoother for an AR(p) signal observed
//! in white noise, in companion form.
//!
//! State s_t = (x_t, x_{t-1}, ..., x_{t-p+1}); s_{t+1} = F s_t + (a_t, 0, .., 0),
//! F the companion matrix (first row phi, ones below the diagonal), process
//! noise Q = q e_1 e_1'; observation y_t = H s_t + v_t, H = e_1', v_t ~ N(0, R).
//!
//! * The steady-state prediction covariance P solves the Riccati equation
//!   P = F (P - P H' H P / (H P H' + R)) F' + Q, found by doubling and
//!   confirmed by iterating it (each iteration O(p^2) thanks to the
//!   companion structure: (F M F')_{ij} needs only shifts and one row
//!   product). Gain K = P H' / (P_00 + R).
//! * Filter: s_{t|t} = s_{t|t-1} + K (y_t - s_{t|t-1,0}), s_{t+1|t} = F s_{t|t}
//!   (O(p) per sample), started exact from the stationary covariance with
//!   time-varying gains by the Chandrasekhar recursions (O(p) per sample)
//!   until they reach the steady state ([`run`]).
//! * Smoother: de Jong's backward recursion on r_t (Durbin and Koopman,
//!   sec. 4.4), of which only the first smoothed component is formed: O(p)
//!   per sample, transient included; memory N values plus p + 1 per
//!   transient sample ([`run`]).
//! * Log-likelihood over the innovations e_t with variance S = P_00 + R:
//!   ll = -1/2 sum (ln 2 pi S + e_t^2 / S).
//! * R by maximum likelihood ([`fit_ar_plus_noise`]): for each R the AR part
//!   comes from noise-compensated Yule-Walker (gamma_0 - R on the diagonal), and
//!   alpha = R/R_max, R_max the smallest eigenvalue of the (p+1) x (p+1)
//!   autocovariance Toeplitz matrix (beyond it no valid AR part exists), is
//!   searched on a grid dense in log(1 - alpha) and refined by golden section;
//!   the order p by the state-space BIC -2 ll + (p + 2) ln N.

use crate::model::{ArModel, autocovariance, levinson_in_place, mean};
use nalgebra::DMatrix;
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
    /// Innovation variance S = P_00 + R.
    s: f64,
    /// Steady-state prediction covariance P (p x p, row-major).
    pm: Vec<f64>,
    /// Process and measurement noise variances.
    q: f64,
    r: f64,
    /// Whether the Riccati iteration converged.
    pub converged: bool,
}

impl SteadyState {
    /// The steady-state Kalman gain on the observed component, K_0: how much
    /// the filtered estimate moves per unit of the current observation.
    pub fn gain(&self) -> f64 {
        self.k[0]
    }

    /// Weights of the steady-state fixed-lag smoother: x_{t|t+m} =
    /// x_{t|t-1} + sum_{k=0..m} c_k e_{t+k}, with c_k = (A^k P e_1)_0 / S and
    /// A = F (I - K H) the closed-loop transition. (The innovation e_{t+k} is
    /// uncorrelated with the data before it, and Cov(x_t, e_{t+k}) = e_1' P
    /// A'^k e_1.) Returns c_0 (= K_0) .. c_m for m <= `max_lag`, cut where
    /// the vector A^k P e_1 has fallen below 1e-12 of its start (A is stable,
    /// so every later weight is smaller still). O(m p).
    pub fn lag_weights(&self, max_lag: usize) -> Vec<f64> {
        let mut w = Vec::with_capacity(max_lag.min(1 << 16) + 1);
        self.each_lag_weight(max_lag, 1e-12, |c| w.push(c));
        w
    }

    /// How many weights [`Self::lag_weights`] would return were they cut
    /// where A^k P e_1 falls below `tol` (instead of 1e-12) of its start,
    /// without storing them: the span in which a start from state 0 is
    /// forgotten to `tol` (a stream's warm-up of a new model).
    pub fn lag_weight_count(&self, max_lag: usize, tol: f64) -> usize {
        let mut count = 0;
        self.each_lag_weight(max_lag, tol, |_| count += 1);
        count
    }

    /// Hands the weights of [`Self::lag_weights`], cut at `tol`, to `put` in
    /// order.
    fn each_lag_weight(&self, max_lag: usize, tol: f64, mut put: impl FnMut(f64)) {
        let p = self.p;
        let mut v: Vec<f64> = (0..p).map(|i| self.pm[i * p]).collect();
        let norm = |v: &[f64]| v.iter().map(|x| x.abs()).sum::<f64>();
        let start = norm(&v);
        let mut u = vec![0.0; p];
        for k in 0..=max_lag {
            if !(self.s > 0.0) || (k > 0 && !(norm(&v) > tol * start)) {
                break;
            }
            put(v[0] / self.s);
            // v <- F (v - K v_0)
            for i in 0..p {
                u[i] = v[i] - self.k[i] * v[0];
            }
            v[0] = (0..p).map(|i| self.phi[i] * u[i]).sum();
            v[1..p].copy_from_slice(&u[..p - 1]);
        }
    }

    /// The AR coefficients phi (the companion form's first row).
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// The steady-state Kalman gain K (p values).
    pub fn k(&self) -> &[f64] {
        &self.k
    }

    /// The state dimension p.
    pub fn order(&self) -> usize {
        self.p
    }

    /// The measurement noise variance R.
    pub fn r(&self) -> f64 {
        self.r
    }

    /// The steady-state innovation variance S = P_00 + R.
    pub fn innovation_variance(&self) -> f64 {
        self.s
    }
}

/// F M F' for the companion F with first row `phi` and a symmetric M, in
/// O(p^2) without allocation: with v = M phi, (F M F')_00 = phi' v, the rest of
/// row and column 0 is v shifted down by one, and the lower-right block is M
/// shifted by one row and one column.
fn companion_sandwich(phi: &[f64], m: &[f64], out: &mut [f64]) {
    let p = phi.len();
    let mut v = [0.0f64; 64];
    for i in 0..p {
        v[i] = (0..p).map(|k| m[i * p + k] * phi[k]).sum();
    }
    out[0] = (0..p).map(|k| phi[k] * v[k]).sum();
    for j in 1..p {
        out[j] = v[j - 1];
        out[j * p] = v[j - 1];
    }
    for i in 1..p {
        out[i * p + 1..i * p + p].copy_from_slice(&m[(i - 1) * p..(i - 1) * p + p - 1]);
    }
}

/// Stationary covariance of the AR state, P = F P F' + Q, by doubling:
/// S_{k+1} = S_k + A_k S_k A_k', A_{k+1} = A_k^2 from S_0 = Q, A_0 = F (the sum
/// of F^i Q F'^i over 2^k terms). O(p^3) per step, about log2 of the
/// correlation time in steps. A model that is not stable (the sum diverges)
/// gets q I, an uninformative but finite start.
fn stationary_covariance(ar: &ArModel) -> Vec<f64> {
    let p = ar.order();
    let mut a = vec![0.0; p * p];
    a[..p].copy_from_slice(&ar.phi);
    for i in 1..p {
        a[i * p + i - 1] = 1.0;
    }
    let mut sum = vec![0.0; p * p];
    sum[0] = ar.sigma2;
    for _ in 0..64 {
        let add = matmul(&matmul(&a, &sum, p), &transpose(&a, p), p);
        let scale = sum[0].abs().max(f64::MIN_POSITIVE);
        let delta = add.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        sum.iter_mut().zip(&add).for_each(|(s, d)| *s += d);
        a = matmul(&a, &a, p);
        if !sum.iter().all(|v| v.is_finite()) {
            break;
        }
        if delta <= 1e-15 * scale {
            return sum;
        }
    }
    let mut eye = vec![0.0; p * p];
    (0..p).for_each(|i| eye[i * p + i] = ar.sigma2.max(f64::MIN_POSITIVE));
    eye
}

// The inverse below is nalgebra's (LU with partial pivoting); the Riccati
// code keeps row-major slices, converted at that call. The p x p products
// and the transpose are written out instead: through nalgebra (a DMatrix
// per operand and per result, and matrixmultiply's packing for a 10 x 10
// product) one steady state of an AR(10) model took 225 us, of which the
// arithmetic is a small part (`benches/examples/ss_time.rs`), and a stream's
// refit solves a few tens of them (its ladder of faster filters).
fn mat(a: &[f64], p: usize) -> DMatrix<f64> {
    DMatrix::from_row_slice(p, p, a)
}

fn flat(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

/// The product of two row-major p x p matrices: row i of the result is the
/// sum over k of a_ik times row k of b, k in order.
fn matmul(a: &[f64], b: &[f64], p: usize) -> Vec<f64> {
    let mut c = vec![0.0; p * p];
    for (row, ai) in c.chunks_exact_mut(p).zip(a.chunks_exact(p)) {
        for (&aik, bk) in ai.iter().zip(b.chunks_exact(p)) {
            for (cj, &bkj) in row.iter_mut().zip(bk) {
                *cj += aik * bkj;
            }
        }
    }
    c
}

fn transpose(a: &[f64], p: usize) -> Vec<f64> {
    (0..p * p).map(|ij| a[(ij % p) * p + ij / p]).collect()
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

/// Inverts a small matrix by LU with partial pivoting (nalgebra); `None` when
/// a pivot is below 1e-14 of the largest diagonal entry (numerically singular).
fn invert(m: &[f64], p: usize) -> Option<Vec<f64>> {
    let a = mat(m, p);
    let scale = a.diagonal().iter().fold(0.0f64, |x, v| x.max(v.abs()));
    let lu = a.lu();
    if !lu.u().diagonal().iter().all(|u| u.abs() > 1e-14 * scale) {
        return None;
    }
    lu.try_inverse().map(|i| flat(&i))
}

impl StateSpace {
    /// Solves the steady-state Riccati equation: by doubling (`doubling`,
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
        SteadyState {
            p,
            phi,
            k,
            s,
            pm,
            q: self.ar.sigma2,
            r,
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

/// Longest exact (time-varying) start of [`run`], in samples. Slowly
/// converging models (a swing's nearly deterministic AR part) reach it: their
/// gains are then within about 1e-8 of the steady state's relative to the
/// data, so the steady-state pass after it changes the filter and smoother by
/// as little (tested). At 50,000 the likelihood passes of a default denoise
/// of one hour spent 40,000 of every 60,000 samples in the time-varying
/// recursions; at 10,000 its instructions fell by 7.6% and
/// `benches/quality.py` printed the same RMSE table.
pub const TRANSIENT_CAP: usize = 10_000;

/// One steady-state filter step from the prediction `xp` = s_{t|t-1}: the
/// innovation e, s_{t|t} into `xf`, and s_{t+1|t} back into `xp`. [`run`]'s
/// transient (with its time-varying gain) and steady part share it; the
/// stream's filters do the same arithmetic on a sliding state.
#[inline(always)]
fn filter_step(phi: &[f64], k: &[f64], yt: f64, xp: &mut [f64], xf: &mut [f64]) -> f64 {
    let p = phi.len();
    let e = yt - xp[0];
    for i in 0..p {
        xf[i] = xp[i] + k[i] * e;
    }
    xp[0] = (0..p).map(|i| phi[i] * xf[i]).sum();
    xp[1..p].copy_from_slice(&xf[..p - 1]);
    e
}

/// A state-sized vector of [`run`]: a fixed-size array for the orders up to
/// 16, whose length is then a constant (the loops unrolled, the state kept
/// in registers, the state's shift a few moves where a slice's shift is a
/// call to `memcpy` per sample), else a `Vec`. The arithmetic is the same
/// code in the same order either way, so the same bits.
trait State: AsRef<[f64]> + AsMut<[f64]> {
    fn of(v: &[f64]) -> Self;
}

impl<const P: usize> State for [f64; P] {
    #[inline(always)]
    fn of(v: &[f64]) -> Self {
        v.try_into().expect("a vector of the state's size")
    }
}

impl State for Vec<f64> {
    fn of(v: &[f64]) -> Self {
        v.to_vec()
    }
}

/// sum ln v_k for positive v_k, as the logarithm of their product where that
/// is a normal number (one `ln` for up to [`LN_CHUNK`] values), else term by
/// term.
#[inline]
fn sum_ln(v: &[f64]) -> f64 {
    let prod: f64 = v.iter().product();
    if prod.is_normal() {
        prod.ln()
    } else {
        v.iter().map(|x| x.ln()).sum()
    }
}

/// ln v over positive values v taken one at a time, [`sum_ln`] of each
/// [`LN_CHUNK`] of them: `push` returns a full chunk's sum, `rest` that of the
/// values left over.
struct LnChunks {
    terms: [f64; LN_CHUNK],
    len: usize,
}

impl LnChunks {
    fn new() -> Self {
        LnChunks {
            terms: [1.0; LN_CHUNK],
            len: 0,
        }
    }

    #[inline]
    fn push(&mut self, v: f64) -> Option<f64> {
        self.terms[self.len] = v;
        self.len += 1;
        (self.len == LN_CHUNK).then(|| {
            self.len = 0;
            sum_ln(&self.terms)
        })
    }

    fn rest(&self) -> f64 {
        sum_ln(&self.terms[..self.len])
    }
}

/// The exact filter's transient, for the likelihood and (with `trace`) the
/// smoother, by the
/// Chandrasekhar recursions (Morf, Sidhu and Kailath 1974): from the
/// stationary start P_1 = Pi the increments P_{t+1} - P_t = L_t M_t L_t' stay
/// of rank one, since for any P and D the Riccati map obeys Phi(P + D) -
/// Phi(P) = A_P (D - D H' (S + H D H')^-1 H D) A_P', A_P = F - F P H' S^-1 H
/// its closed loop; with g_t = P_t H' (P_t's first column), S_t = g_t,0 + R and
/// the filter gain k_t = g_t / S_t, h = L_t,0:
///
///   g_{t+1} = g_t + M_t h L_t,  S_{t+1} = S_t + M_t h^2,
///   M_{t+1} = M_t - M_t^2 h^2 / S_{t+1},  L_{t+1} = F (L_t - k_t h),
///
/// from L_1 = F k_1 and M_1 = -S_1 (Pi - Phi(Pi) = F Pi H' S_1^-1 H Pi F').
/// O(p) per sample against O(p^2) for the covariance; the same values to
/// rounding (tested against the covariance form). Runs the filter over `y`
/// until the gain is within 1e-9 of the steady state's or
/// [`TRANSIENT_CAP`] samples, adding each innovation's log-likelihood to
/// `ll`, the filtered values to `filtered` and, with `trace`, what the
/// smoother needs of each sample ([`Trace`]); returns the samples done.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn chandrasekhar_transient<V: State>(
    ss: &SteadyState,
    phi: &[f64],
    k_ss: &[f64],
    pi: &[f64],
    y: &[f64],
    kmax: f64,
    xp: &mut [f64],
    xf: &mut [f64],
    filtered: &mut Vec<f64>,
    ll: &mut f64,
    mut trace: Option<&mut Trace>,
) -> usize {
    let p = phi.len();
    let two_pi = 2.0 * std::f64::consts::PI;
    let zeros = vec![0.0; p];
    let column: Vec<f64> = (0..p).map(|i| pi[i * p]).collect();
    let (mut g, mut k, mut l, mut u) =
        (V::of(&column), V::of(&zeros), V::of(&zeros), V::of(&zeros));
    let (g, k, l, u) = (g.as_mut(), k.as_mut(), l.as_mut(), u.as_mut());
    // F v for the companion F: (phi . v, v_0, .., v_{p-2}).
    let companion = |phi: &[f64], v: &[f64], out: &mut [f64]| {
        out[0] = phi.iter().zip(v).map(|(a, b)| a * b).sum();
        out[1..].copy_from_slice(&v[..v.len() - 1]);
    };
    let s1 = g[0] + ss.r;
    let mut m = 0.0;
    if s1 > 0.0 {
        for i in 0..p {
            u[i] = g[i] / s1;
        }
        companion(phi, u, l);
        m = -s1;
    }
    let mut log_s = LnChunks::new();
    let mut done = 0;
    for (t, &yt) in y.iter().enumerate() {
        let s = g[0] + ss.r;
        for i in 0..p {
            k[i] = if s > 0.0 { g[i] / s } else { 0.0 };
        }
        if let Some(tr) = trace.as_deref_mut() {
            tr.predicted.push(xp[0]);
            tr.column.extend_from_slice(g);
            tr.column.push(s);
        }
        let e = filter_step(phi, k, yt, xp, xf);
        if s > 0.0 {
            if let Some(v) = log_s.push(two_pi * s) {
                *ll -= 0.5 * v;
            }
            *ll -= 0.5 * (e * e / s);
        }
        filtered.push(xf[0]);
        done = t + 1;
        // To t + 1.
        let h = l[0];
        let s_next = s + m * h * h;
        for i in 0..p {
            g[i] += m * h * l[i];
            u[i] = l[i] - k[i] * h;
        }
        m = if s_next > 0.0 {
            // m (m h^2 / S) rather than m^2 h^2 / S: m is of the order of S,
            // whose square overflows once S passes 1e154 (rates above 1e77).
            m - m * (m * h * h / s_next)
        } else {
            0.0
        };
        companion(phi, u, l);
        let inv = if s_next > 0.0 { 1.0 / s_next } else { 0.0 };
        let dk = (0..p)
            .map(|i| (g[i] * inv - k_ss[i]).abs())
            .fold(0.0f64, f64::max);
        if dk <= 1e-9 * kmax.max(f64::MIN_POSITIVE) || t + 1 >= TRANSIENT_CAP {
            break;
        }
    }
    *ll -= 0.5 * log_s.rest();
    done
}

/// What the smoother of [`run`] keeps of the forward pass: the predicted
/// observation s_{t|t-1,0} at every sample, and for each sample of the exact
/// transient the first column g_t = P_t H' of its prediction covariance and
/// its innovation variance S_t (p + 1 values).
struct Trace {
    predicted: Vec<f64>,
    column: Vec<f64>,
}

/// Runs the Kalman filter (and, with `smooth`, the fixed-interval smoother)
/// on `y` (mean removed by the caller).
///
/// The filter starts exact, from the stationary covariance, with
/// time-varying gains by the Chandrasekhar recursions
/// (`chandrasekhar_transient`, O(p) per sample) until its gain is within
/// 1e-9 of the steady-state gain or [`TRANSIENT_CAP`] samples have passed,
/// and goes on with the steady-state gains: O(N p).
///
/// The smoother is de Jong's backward recursion (Durbin and Koopman, "Time
/// Series Analysis by State Space Methods", 2nd ed., sec. 4.4): with the
/// innovation v_t, its variance S_t, the gain k_t = P_t H' / S_t and the
/// closed loop L_t = F (I - k_t H),
///
///   r_{t-1} = H' v_t / S_t + L_t' r_t,  r_{N-1} = 0,
///   s_{t|N} = s_{t|t-1} + P_t r_{t-1},
///
/// the same smoothed states as Rauch-Tung-Striebel's. Only the first
/// component is output, s_{t|N,0} = s_{t|t-1,0} + g_t' r_{t-1} with g_t =
/// P_t H' the first column, which the Chandrasekhar recursions carry (and
/// the steady state's P gives after the transient); and L_t' r = u - H' (k_t'
/// u) with u = F' r, (F' r)_i = phi_i r_0 + r_{i+1}. So the backward pass is
/// O(p) per sample, the transient included, with no matrix inverted and no
/// covariance matrix kept: memory N predicted values plus (p + 1) per
/// transient sample. (The Rauch-Tung-Striebel form this replaced needed the
/// state vector backwards, O(p^2) per sample, and a p x p solve per
/// transient sample for its gain: under callgrind the three smoothing passes
/// of a default denoise of one hour, the record's and its halves', took
/// 3.3e9 instructions, now 0.42e9.)
pub fn run(ss: &SteadyState, y: &[f64], smooth: bool) -> Filtered {
    macro_rules! fixed {
        ($($p:literal)*) => {
            match ss.p {
                $($p => run_with::<[f64; $p]>(ss, y, smooth),)*
                _ => run_with::<Vec<f64>>(ss, y, smooth),
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
}

/// [`run`] with state-sized vectors of type `V` ([`State`]).
fn run_with<V: State>(ss: &SteadyState, y: &[f64], smooth: bool) -> Filtered {
    let (phi_v, k_v) = (V::of(&ss.phi), V::of(&ss.k));
    let (phi, k_ss) = (phi_v.as_ref(), k_v.as_ref());
    let p = phi.len();
    let n = y.len();
    let zeros = vec![0.0; p];
    let (mut xp_v, mut xf_v) = (V::of(&zeros), V::of(&zeros));
    let (xp, xf) = (xp_v.as_mut(), xf_v.as_mut()); // s_{t|t-1}, s_{t|t}
    let mut filtered = Vec::with_capacity(n);
    let mut ll = 0.0;
    let two_pi = 2.0 * std::f64::consts::PI;
    let pi = stationary_covariance(&ArModel {
        phi: ss.phi.clone(),
        sigma2: ss.q,
    });
    let kmax = k_ss.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut trace = smooth.then(|| Trace {
        predicted: Vec::with_capacity(n),
        column: Vec::new(),
    });
    let t_exact = chandrasekhar_transient::<V>(
        ss,
        phi,
        k_ss,
        &pi,
        y,
        kmax,
        xp,
        xf,
        &mut filtered,
        &mut ll,
        trace.as_mut(),
    );
    // Steady state: constant gain and innovation variance, whose log term is
    // added once.
    let (mut ss_e2, mut ss_count) = (0.0f64, 0usize);
    for &yt in &y[t_exact..] {
        if let Some(tr) = trace.as_mut() {
            tr.predicted.push(xp[0]);
        }
        let e = filter_step(phi, k_ss, yt, xp, xf);
        ss_e2 += e * e;
        ss_count += 1;
        filtered.push(xf[0]);
    }
    if ss_count > 0 && ss.s > 0.0 {
        ll -= 0.5 * (ss_count as f64 * (two_pi * ss.s).ln() + ss_e2 / ss.s);
    }
    let smoothed = trace.map(|tr| {
        let mut out = vec![0.0; n];
        let column: Vec<f64> = (0..p).map(|i| ss.pm[i * p]).collect();
        let (g_v, mut r_v, mut k_t_v) = (V::of(&column), V::of(&zeros), V::of(&zeros));
        let (g_ss, r, k_t) = (g_v.as_ref(), r_v.as_mut(), k_t_v.as_mut());
        for t in (0..n).rev() {
            let (g, s) = if t < t_exact {
                let c = &tr.column[t * (p + 1)..(t + 1) * (p + 1)];
                (&c[..p], c[p])
            } else {
                (g_ss, ss.s)
            };
            // The forward pass's gain at t, by the same arithmetic.
            let k: &[f64] = if t < t_exact {
                for i in 0..p {
                    k_t[i] = if s > 0.0 { g[i] / s } else { 0.0 };
                }
                k_t
            } else {
                k_ss
            };
            let v = y[t] - tr.predicted[t];
            // r <- L_t' r + H' v / S: u = F' r, then u - H' (k . u).
            let r0 = r[0];
            for i in 0..p {
                r[i] = phi[i] * r0 + if i + 1 < p { r[i + 1] } else { 0.0 };
            }
            let ku: f64 = k.iter().zip(r.iter()).map(|(a, b)| a * b).sum();
            r[0] -= ku;
            if s > 0.0 {
                r[0] += v / s;
            }
            out[t] = tr.predicted[t] + g.iter().zip(r.iter()).map(|(a, b)| a * b).sum::<f64>();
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

/// The largest R for which the autocovariances gamma_0 - R, gamma_1..gamma_p
/// stay positive definite (the smallest eigenvalue of their Toeplitz matrix),
/// by bisection on the Levinson-Durbin prediction errors (all positive exactly
/// when the matrix is positive definite). O(p^2) per step, 60 steps.
pub(crate) fn noise_bound(gamma: &[f64]) -> f64 {
    let p = gamma.len() - 1;
    let (mut g, mut buf) = (gamma.to_vec(), vec![0.0; 2 * p]);
    // Every order's prediction error positive: the recursion ran all p
    // orders (it stops at the first error <= 0) and the last error is > 0.
    let mut pd = |r: f64| {
        g[0] = gamma[0] - r;
        let (orders, err) = levinson_in_place(&g, &mut buf, |_, _, _| {});
        g[0] > 0.0 && orders == p && err > 0.0
    };
    let (mut lo, mut hi) = (0.0, gamma[0]);
    if !pd(0.0) {
        return 0.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if pd(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// AR part for a given R by noise-compensated Yule-Walker; `None` when R leaves
/// no valid AR model.
fn nc_yule_walker(gamma: &[f64], r: f64, p: usize) -> Option<ArModel> {
    let mut g = gamma[..=p].to_vec();
    g[0] -= r;
    let (mut buf, mut phi) = (vec![0.0; 2 * p], vec![0.0; p]);
    let (orders, err) = levinson_in_place(&g, &mut buf, |c, _, _| {
        if c.len() == p {
            phi.copy_from_slice(c);
        }
    });
    if orders < p {
        return None;
    }
    let m = ArModel {
        phi,
        sigma2: err.max(0.0),
    };
    (m.sigma2 > 0.0 && m.phi.iter().all(|v| v.is_finite()) && m.is_stable()).then_some(m)
}

fn loglik_at(y: &[f64], gamma: &[f64], r: f64, p: usize) -> Option<(f64, ArModel)> {
    let ar = nc_yule_walker(gamma, r, p)?;
    let ss = StateSpace { ar: ar.clone(), r }.steady_state();
    let f = run(&ss, y, false);
    f.loglik.is_finite().then_some((f.loglik, ar))
}

/// Whittle's approximation to the Gaussian log-likelihood of an AR(p) +
/// white(R) series from its periodogram: -sum_k [ln S(w_k) + I_k / S(w_k)]
/// over the Fourier frequencies 0 < w_k < pi, S(w) = q / |1 - sum phi_j
/// e^{-i w j}|^2 + R, I_k = |FFT(y)_k|^2 / n (same scale as the exact
/// log-likelihood up to a constant: the sum over all n frequencies is twice
/// that over half). Cost O(n p) per evaluation after one O(n log n) FFT,
/// against O(n p^2) for an exact pass.
///
/// A periodogram may also be the weighted average of the periodograms of
/// several blocks of the same length ([`Whittle::add_spectrum`], Bartlett's
/// estimate); its likelihood is then that of `weight` blocks.
#[derive(Debug, Clone)]
pub struct Whittle {
    /// (cos w_k, sin w_k, I_k), k = 1..n/2 - 1.
    bins: Vec<(f64, f64, f64)>,
    /// Block length n.
    len: usize,
    /// The number of blocks the periodogram stands for.
    weight: f64,
}

impl Whittle {
    /// The periodogram of `y` (its mean removed by the caller).
    pub fn new(y: &[f64]) -> Self {
        let n = y.len();
        let mut planner = realfft::RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(n);
        let mut input = y.to_vec();
        let mut spec = fft.make_output_vec();
        fft.process(&mut input, &mut spec)
            .expect("buffer lengths match the plan");
        let bins = (1..n.div_ceil(2))
            .map(|k| {
                let w = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                (w.cos(), w.sin(), spec[k].norm_sqr() / n as f64)
            })
            .collect();
        Whittle {
            bins,
            len: n,
            weight: 1.0,
        }
    }

    /// An empty average for blocks of `n` samples (weight 0).
    pub fn empty(n: usize) -> Self {
        let bins = (1..n.div_ceil(2))
            .map(|k| {
                let w = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                (w.cos(), w.sin(), 0.0)
            })
            .collect();
        Whittle {
            bins,
            len: n,
            weight: 0.0,
        }
    }

    /// The autocovariances at lags 0..=`max_lag` whose spectrum is this
    /// periodogram: gamma_k = (2 / n) sum_j I_j cos(w_j k) over the bins
    /// held (the block mean and the Nyquist bin left out). Their spectrum
    /// is the periodogram, never negative, so the Toeplitz matrix of any
    /// section of them is positive semi-definite. O(n max_lag).
    pub fn autocovariance(&self, max_lag: usize) -> Vec<f64> {
        self.cosine_sums(max_lag, |i| i)
    }

    /// gamma_k = (2 / n) sum_j f(I_j) cos(w_j k), k = 0..=`max_lag`: the
    /// autocovariances of the spectrum f(I).
    fn cosine_sums(&self, max_lag: usize, f: impl Fn(f64) -> f64) -> Vec<f64> {
        let n = self.len as f64;
        let mut gamma = vec![0.0; max_lag + 1];
        for &(c, s, i) in &self.bins {
            let v = f(i);
            // cos(k w) by the rotation (cos, sin) of w.
            let (mut ck, mut sk) = (1.0, 0.0);
            for g in gamma.iter_mut() {
                *g += v * ck;
                (ck, sk) = (ck * c - sk * s, sk * c + ck * s);
            }
        }
        gamma.iter_mut().for_each(|g| *g *= 2.0 / n);
        gamma
    }

    /// The mean of the periodogram over the upper half of the band (w >=
    /// pi / 2), where a gyro's noise falls below its white level behind an
    /// on-chip low-pass; infinite without such bins.
    pub fn high_band_mean(&self) -> f64 {
        self.band_mean(0.25, 0.5)
    }

    /// The mean of the periodogram over the frequencies from `lo` to `hi`
    /// cycles per sample (bins k with lo <= k / n < hi); infinite without
    /// such bins. O(bins).
    pub fn band_mean(&self, lo: f64, hi: f64) -> f64 {
        let n = self.len as f64;
        // Bin i stands for k = i + 1 (k = 1..n/2 - 1).
        let from = ((lo * n).ceil() as usize).max(1) - 1;
        let to = (((hi * n).ceil() as usize).max(1) - 1).min(self.bins.len());
        if from >= to {
            return f64::INFINITY;
        }
        self.bins[from..to].iter().map(|b| b.2).sum::<f64>() / (to - from) as f64
    }

    /// The autocovariances (lags 0..=`max_lag`) of the periodogram less a
    /// white level `r`, each bin at least `floor` r: the signal part's
    /// spectrum where the noise's is below `r` in places (a band-limited
    /// noise), as [`Whittle::autocovariance`] gives the whole spectrum's.
    pub fn clipped_autocovariance(&self, r: f64, floor: f64, max_lag: usize) -> Vec<f64> {
        self.cosine_sums(max_lag, |i| (i - r).max(floor * r))
    }

    /// Folds in one block of `n` samples given by its real FFT `spec`
    /// (n / 2 + 1 bins), the weight of the older ones multiplied by `keep`.
    /// No allocation.
    pub fn add_spectrum(&mut self, spec: &[rustfft::num_complex::Complex<f64>], keep: f64) {
        let old = keep * self.weight;
        let total = old + 1.0;
        let n = self.len as f64;
        for (k, a) in self.bins.iter_mut().enumerate() {
            a.2 = (old * a.2 + spec[k + 1].norm_sqr() / n) / total;
        }
        self.weight = total;
    }

    /// The periodogram with its first `keep` bins as they are and the rest
    /// pooled over groups of `m` neighbouring bins: each group's mean, at the
    /// group's middle frequency, standing for its m bins (the bins past the
    /// last whole group are left out). Two spectra whose likelihoods add up:
    /// (the first `keep` bins, the pooled rest). The lowest bins stay whole
    /// because a slow wander's spectrum falls steeply there, so a group's
    /// mean at its middle frequency would misstate it. O(n).
    pub fn pooled(&self, keep: usize, m: usize) -> (Whittle, Whittle) {
        let m = m.max(1);
        let keep = keep.min(self.bins.len());
        let n = self.len as f64;
        let high = self.bins[keep..]
            .chunks_exact(m)
            .enumerate()
            .map(|(g, c)| {
                let k = (keep + g * m) as f64 + (m as f64 - 1.0) / 2.0 + 1.0;
                let w = 2.0 * std::f64::consts::PI * k / n;
                let i = c.iter().map(|b| b.2).sum::<f64>() / m as f64;
                (w.cos(), w.sin(), i)
            })
            .collect();
        (
            Whittle {
                bins: self.bins[..keep].to_vec(),
                len: self.len,
                weight: self.weight,
            },
            Whittle {
                bins: high,
                len: self.len,
                weight: self.weight * m as f64,
            },
        )
    }

    /// The number of blocks the average stands for.
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// The samples the likelihood stands for: weight x block length.
    pub fn samples(&self) -> f64 {
        self.weight * self.len as f64
    }

    /// The bins are taken [`LN_CHUNK`] at a time, side by side (independent
    /// chains the processor overlaps, where one bin at a time waited on each
    /// multiplication). |A(e^{-iw})|^2, A = 1 - sum phi_j e^{-i w j}, is the
    /// cosine series c_0 + 2 sum_{j=1..p} c_j cos(j w), c_j the
    /// autocorrelation of (1, -phi_1, .., -phi_p), a Chebyshev series in x =
    /// cos w: Clenshaw's recurrence b_j = d_j + 2 x b_{j+1} - b_{j+2} (d_0 =
    /// c_0, d_j = 2 c_j), |A|^2 = d_0 + x b_1 - b_2, one real multiply-add
    /// per power where the powers of e^{-iw} by rotation took four
    /// multiplications and two sums (under callgrind, the 510 evaluations of
    /// a default denoise of a 1 h record: 0.94e9 instructions by rotation,
    /// 0.66e9 so; the divisions and the sums per bin stay; in wall time the
    /// stream at 100 Hz, mostly fits, did not move measurably, 2.2-2.5e5
    /// samples/s either way on one machine). The series
    /// cancels to a small difference next to a pole on the unit circle, so a
    /// bin where it falls below [`CANCELLATION`] c_0 is evaluated again by
    /// rotation. The sum of ln S(w_k) is the logarithm of the chunk's product
    /// (one `ln` per chunk: per bin, `ln` took more than half of an
    /// evaluation under `perf`), one `ln` per bin where the product leaves
    /// the normal range. (The chunks and the one `ln` took a stream at 100
    /// Hz, whose time is mostly fits, from 2.2e5 to 4.1e5 samples/s.)
    fn loglik(&self, ar: &ArModel, r: f64) -> f64 {
        let p = ar.phi.len();
        let a = |j: usize| if j == 0 { 1.0 } else { -ar.phi[j - 1] };
        let d: Vec<f64> = (0..=p)
            .map(|j| {
                let c: f64 = (0..=p - j).map(|i| a(i) * a(i + j)).sum();
                if j == 0 { c } else { 2.0 * c }
            })
            .collect();
        let floor = CANCELLATION * d[0];
        let (mut sum, mut fit) = (0.0, 0.0);
        for chunk in self.bins.chunks(LN_CHUNK) {
            let (mut x, mut i) = ([0.0; LN_CHUNK], [0.0; LN_CHUNK]);
            for (m, &(cm, _, im)) in chunk.iter().enumerate() {
                (x[m], i[m]) = (cm, im);
            }
            let (mut b1, mut b2) = ([0.0; LN_CHUNK], [0.0; LN_CHUNK]);
            for &dj in d[1..].iter().rev() {
                for m in 0..LN_CHUNK {
                    let b0 = dj + 2.0 * x[m] * b1[m] - b2[m];
                    (b2[m], b1[m]) = (b1[m], b0);
                }
            }
            let mut spec = [1.0; LN_CHUNK];
            for (m, &(c, s, _)) in chunk.iter().enumerate() {
                let mut a2 = d[0] + x[m] * b1[m] - b2[m];
                if !(a2 > floor) {
                    a2 = by_rotation(&ar.phi, c, s);
                }
                spec[m] = ar.sigma2 / a2 + r;
                fit += i[m] / spec[m];
            }
            sum += sum_ln(&spec);
        }
        -self.weight * (sum + fit)
    }
}

/// Below this share of c_0 the cosine series of |A|^2 in [`Whittle::loglik`]
/// has lost too many digits to cancellation, and the bin is evaluated by
/// rotation ([`by_rotation`]).
const CANCELLATION: f64 = 1e-6;

/// |1 - sum_j phi_j e^{-i w j}|^2 from the powers of e^{-iw} = c - i s by
/// rotation.
fn by_rotation(phi: &[f64], c: f64, s: f64) -> f64 {
    let (mut zr, mut zi) = (1.0, 0.0);
    let (mut re, mut im) = (1.0, 0.0);
    for &ph in phi {
        (zr, zi) = (zr * c + zi * s, zi * c - zr * s);
        re -= ph * zr;
        im -= ph * zi;
    }
    re * re + im * im
}

/// Bins per `ln` call in [`Whittle::loglik`]: a product of 8 spectral values
/// stays in f64's normal range for values between 1e-38 and 1e38.
const LN_CHUNK: usize = 8;

/// Grid of alpha = R / R_max of the order scan: dense in log(1 - alpha) near
/// 1, where the likelihood peak is sharp (a nearly deterministic signal
/// part: q falls steeply as R approaches the true noise variance); points
/// half a decade apart near 1, up to 1 - 10^-4.1 (13 points) for the
/// spectrum fits of the stream, up to 1 - 10^-6.1 (17 points) with
/// [`EXACT_GRID`] for the exact fits of a record: on a real MEMS record with
/// almost no signal part (fast-foav, static) the exact likelihood peaks at
/// alpha = 1 - 1e-6, and a grid that stopped at 1 - 10^-4.1 left that order
/// out of the refinement (p = 10 kept, RMSE 0.061 deg/s, against p = 2 and
/// 0.044 with the longer grid, as the exact profile of every order gives).
fn alpha_grid(exact: bool) -> Vec<f64> {
    let mut g = vec![1e-3, 0.1, 0.3, 0.5, 0.7];
    let top = if exact { EXACT_GRID } else { 7 };
    g.extend((0..=top).map(|i| 1.0 - 10f64.powf(-(0.6 + 0.5 * i as f64))));
    g
}

/// Index of the last point of the grid of the exact fits.
const EXACT_GRID: usize = 11;

/// Golden-section steps of the refinement: the bracket (the coarse optimum's
/// two grid intervals in u = -log10(1 - alpha)) shrinks to 0.618^8 = 2% of
/// itself, about 0.016 in u, 4% in 1 - alpha. The likelihood is flat there:
/// 8 steps instead of 14 moved scheme `ar` in `benches/quality.py` by at
/// most 1e-4 deg/s on a case and the default's RMSE not at all at the
/// printed precision, and take 12 of the 42 likelihood passes of an exact
/// fit away.
const GOLDEN_STEPS: usize = 8;

/// Fits y = AR(p) + white(R) by maximum likelihood for p = pmin..=pmax and keeps
/// the order with the smallest state-space BIC, -2 ll + (p + 2) ln N. Every
/// order is profiled over R on a coarse grid of alpha = R / R_max with
/// Whittle's likelihood ([`Whittle`]; the BIC is not unimodal in p: a swing
/// in real noise measured p = 3 best over 4..6 and p = 10 best overall, RMSE
/// 0.060 against 0.038 deg/s, so no early stop); each order's exact
/// likelihood at its coarse optimum ranks the orders (Whittle's ranking on
/// the untapered periodogram of a record with a strong slow wander favours
/// high orders: real-noise slow sweeps, RMSE 0.065 and 0.075 deg/s against
/// 0.060 and 0.071 with this ranking), and the two best are profiled with
/// the exact likelihood by golden-section search between the coarse
/// optimum's grid neighbours, the better of those two kept. The likelihood
/// is evaluated on at most `fit_len` samples (the start of the record), the
/// autocovariances on all of it. `bic` holds each order's coarse (Whittle)
/// value, the exact one for the two refined. Cost: one FFT, 17 Whittle
/// evaluations of O(fit_len p) and one exact pass of O(fit_len p) per
/// order, and 2 x (2 + `GOLDEN_STEPS`) = 20 exact passes.
pub fn fit_ar_plus_noise(y: &[f64], pmin: usize, pmax: usize, fit_len: usize) -> Option<NoiseFit> {
    let mu = mean(y);
    let yc: Vec<f64> = y.iter().map(|v| v - mu).collect();
    let gamma = autocovariance(&yc, pmax);
    fit_with_autocovariance(&yc, mu, &gamma, pmin, pmax, fit_len)
}

/// [`fit_ar_plus_noise`] with the AR parts taken from `gamma` (autocovariances
/// at lags 0..=pmax from any source, e.g. a stream's long memory) and the
/// likelihood on `yc` (a series with `mu` removed).
fn fit_with_autocovariance(
    yc: &[f64],
    mu: f64,
    gamma: &[f64],
    pmin: usize,
    pmax: usize,
    fit_len: usize,
) -> Option<NoiseFit> {
    let gamma = &gamma[..=pmax];
    if !(gamma[0] > 0.0) {
        return None;
    }
    let yfit = &yc[..yc.len().min(fit_len.max(1))];
    let pmax = pmax.min(yc.len().saturating_sub(1) / 4).max(1);
    let whittle = Whittle::new(yfit);
    let exact = |p: usize, r: f64| loglik_at(yfit, gamma, r, p).map_or(f64::NEG_INFINITY, |v| v.0);
    profile_orders(
        gamma,
        mu,
        pmin,
        pmax,
        |ar: &ArModel, r: f64| whittle.loglik(ar, r),
        yfit.len() as f64,
        exact,
        true,
        false,
    )
}

/// y = AR(p) + white(R) fitted to a spectrum alone: Whittle's likelihood of
/// `whittle` (one block, or the average of many:
/// [`Whittle::add_spectrum`]) ranks the orders and sets R, as in
/// [`fit_ar_plus_noise`] with Whittle's
/// likelihood in place of the exact one in the golden-section refinement;
/// the AR parts come from `gamma` (lags 0..=pmax). With `white` = Some(R),
/// R is that, lowered to an order's R_max where it exceeds it, except for a
/// band-limited noise (the periodogram's mean over fs/4 to fs/2 below
/// [`BAND_LIMITED`] R), where R stays and that order's AR part comes from
/// the spectrum less R ([`Whittle::clipped_autocovariance`]); a fitted R
/// above `r_cap` is lowered to it (the AR part refitted there). The coarse profile of every order
/// runs on the periodogram pooled to at least 512 bins above its lowest 128
/// ([`Whittle::pooled`]); each order's likelihood at its coarse optimum,
/// which ranks the orders, and the refinement use every bin. Cost O(n p)
/// per full evaluation, n the block length, whatever the number of blocks.
pub fn fit_spectrum(
    whittle: &Whittle,
    gamma: &[f64],
    mu: f64,
    pmin: usize,
    pmax: usize,
    white: Option<f64>,
    r_cap: Option<f64>,
) -> Option<NoiseFit> {
    let pmax = pmax.min(whittle.len.saturating_sub(1) / 4).max(1);
    let gamma = &gamma[..=pmax];
    if !(gamma[0] > 0.0) {
        return None;
    }
    if let Some(r) = white {
        let band_limited = whittle.high_band_mean() < BAND_LIMITED * r;
        return given_noise(whittle, gamma, mu, pmin, pmax, r, band_limited);
    }
    let fine = |p: usize, r: f64| {
        nc_yule_walker(gamma, r, p).map_or(f64::NEG_INFINITY, |ar| whittle.loglik(&ar, r))
    };
    // The coarse scan on the periodogram pooled to at least POOLED_BINS
    // bins; the orders ranked, and the two best refined, on the full one.
    let pool = (whittle.bins.len().saturating_sub(WHOLE_BINS) / POOLED_BINS).max(1);
    let pooled = (pool > 1).then(|| whittle.pooled(WHOLE_BINS, pool));
    let mut fit = profile_orders(
        gamma,
        mu,
        pmin,
        pmax,
        |ar: &ArModel, r: f64| match &pooled {
            Some((low, high)) => low.loglik(ar, r) + high.loglik(ar, r),
            None => whittle.loglik(ar, r),
        },
        whittle.samples(),
        fine,
        false,
        pooled.is_some(),
    )?;
    // Where the likelihood cannot tell the white noise from a white AR part
    // (a still record: R -> 0 and "signal" = noise, or R -> R_max and a
    // constant signal fit almost equally), the largest R within
    // SMOOTH_TOLERANCE of the best is taken: the smoothest model the data
    // do not reject.
    let p = fit.model.ar.order();
    let rmax = noise_bound(&gamma[..=p]);
    for &a in alpha_grid(false).iter().rev() {
        let r = a * rmax;
        if r <= fit.model.r {
            break;
        }
        if fine(p, r) >= fit.loglik - SMOOTH_TOLERANCE
            && let Some(ar) = nc_yule_walker(gamma, r, p)
        {
            fit.loglik = whittle.loglik(&ar, r);
            fit.model = StateSpace { ar, r };
            break;
        }
    }
    match r_cap {
        Some(cap) if fit.model.r > cap => given_noise(whittle, gamma, mu, pmin, pmax, cap, false),
        _ => Some(fit),
    }
}

/// The least number of pooled bins of [`fit_spectrum`]'s order scan. The
/// scan's 13 grid points per order were most of a stream's cost at 100 Hz;
/// on a periodogram of 8192-sample blocks (4095 bins), the lowest 128 whole
/// and the rest pooled by 7, the stream's instructions at 100 Hz fell from
/// 1.39e9 to 0.85e9 (Whittle's from 0.90e9 to 0.35e9; `stream_profile 100
/// 0` under callgrind), 4.64e9 to 4.06e9 at 1 kHz. Pooling every bin by 8
/// left the stream 11% worse on the real-noise sweeps at lag 1 s (the
/// sensor's wander, steep in the lowest bins, misstated by a group's mean);
/// with the lowest bins whole, `benches/stream_quality.py` (blind) moved no
/// case's RMSE up at any lag, and the real-noise rotation 0.6% down. With a
/// noise model the scan is not run (R is given).
const POOLED_BINS: usize = 512;
/// The lowest bins [`fit_spectrum`]'s order scan takes whole
/// ([`Whittle::pooled`]).
const WHOLE_BINS: usize = 128;

/// A given white level R is taken as that of a band-limited noise (an
/// on-chip low-pass) when the periodogram's mean over the upper half of the
/// band (fs/4 to fs/2) is below this share of R ([`fit_spectrum`]).
pub const BAND_LIMITED: f64 = 0.5;

/// The least share of R that each bin of the periodogram less R keeps in
/// the band-limited fit ([`Whittle::clipped_autocovariance`]): the AR part's
/// spectrum is positive everywhere, and at a hundredth of R the smoother's
/// gain there is under 1%.
const CLIP_FLOOR: f64 = 0.01;

/// Log-likelihood (nats) a smoother model of [`fit_spectrum`] may give up.
const SMOOTH_TOLERANCE: f64 = 1.0;

/// The order scan of [`fit_ar_plus_noise`]: every order profiled over R on
/// the coarse grid with Whittle's likelihood, the two best refined by
/// golden-section search of `fine(p, R)` (a log-likelihood, -inf where R is
/// invalid); BIC with `nfit` samples. With `fine_is_exact` (`fine` the exact
/// likelihood), the longer grid of [`alpha_grid`], and the two to refine
/// are those of least BIC by `fine` at each order's coarse optimum.
// The scan's inputs are one set (autocovariances, mean, order range,
// spectrum, sample count, refinement); a struct would only rename them.
#[allow(clippy::too_many_arguments)]
fn profile_orders(
    gamma: &[f64],
    mu: f64,
    pmin: usize,
    pmax: usize,
    coarse_ll: impl Fn(&ArModel, f64) -> f64,
    nfit: f64,
    fine: impl Fn(usize, f64) -> f64,
    fine_is_exact: bool,
    rank_by_fine: bool,
) -> Option<NoiseFit> {
    let bic_of = |ll: f64, p: usize| -2.0 * ll + (p as f64 + 2.0) * nfit.ln();
    let grid = alpha_grid(fine_is_exact);
    // The coarse profile of order p with Whittle's likelihood: (ll, index of
    // the best alpha on the grid, R_max).
    let coarse = |p: usize| -> Option<(f64, usize, f64)> {
        let rmax = noise_bound(&gamma[..=p]);
        if !(rmax > 0.0) {
            return None;
        }
        grid.iter()
            .enumerate()
            .filter_map(|(i, &a)| {
                let ar = nc_yule_walker(gamma, a * rmax, p)?;
                let ll = coarse_ll(&ar, a * rmax);
                ll.is_finite().then_some((ll, i, rmax))
            })
            .max_by(|a, b| a.0.total_cmp(&b.0))
    };
    // The exact profile of order p: golden-section search of the exact
    // log-likelihood between the coarse optimum's grid neighbours, in u =
    // -log10(1 - alpha), which spreads the points near 1: (ll, alpha).
    // `at_ic` is fine's value at grid[ic], known already.
    let exact = |p: usize, ic: usize, rmax: f64, at_ic: f64| -> Option<(f64, f64)> {
        let eval = |a: f64| fine(p, a * rmax);
        let to_u = |a: f64| -(1.0 - a).max(1e-15).log10();
        let to_a = |u: f64| 1.0 - 10f64.powf(-u);
        let (mut lo, mut hi) = (
            to_u(if ic > 0 { grid[ic - 1] } else { 0.0 }),
            to_u(if ic + 1 < grid.len() {
                grid[ic + 1]
            } else {
                1.0 - 1e-6
            }),
        );
        let (mut ba, mut bl) = (grid[ic], at_ic);
        // Each step keeps one interior point (g^2 = 1 - g) and evaluates one new one.
        let g = 0.618_033_988_749_895;
        let ll = |u: f64| eval(to_a(u));
        let (mut c, mut d) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut fc, mut fd) = (ll(c), ll(d));
        for (u, f) in [(c, fc), (d, fd)] {
            if f > bl {
                (ba, bl) = (to_a(u), f);
            }
        }
        for _ in 0..GOLDEN_STEPS {
            let (u, f) = if fc > fd {
                (hi, d, fd) = (d, c, fc);
                c = hi - g * (hi - lo);
                fc = ll(c);
                (c, fc)
            } else {
                (lo, c, fc) = (c, d, fd);
                d = lo + g * (hi - lo);
                fd = ll(d);
                (d, fd)
            };
            if f > bl {
                (ba, bl) = (to_a(u), f);
            }
        }
        bl.is_finite().then_some((bl, ba))
    };
    let orders: Vec<usize> = (pmin.clamp(1, pmax)..=pmax).collect();
    let scans: Vec<Option<(f64, usize, f64)>> = orders.iter().map(|&p| coarse(p)).collect();
    let mut bics: Vec<f64> = orders
        .iter()
        .zip(&scans)
        .map(|(&p, sc)| sc.map_or(f64::NAN, |(ll, _, _)| bic_of(ll, p)))
        .collect();
    // `fine` at each order's coarse optimum: with the exact likelihood one
    // evaluation per order, else the coarse value itself (`fine` is then
    // Whittle's likelihood of the same spectrum, at the same R). The orders
    // are ranked by it: on coloured noise with a strong slow wander (a real
    // MEMS record) Whittle's untapered periodogram leaks that wander's power
    // into every frequency, and its ranking favoured high orders that fit
    // the leakage (real-noise slow sweeps, scheme ar: RMSE 0.065 and 0.075
    // deg/s, against 0.060 and 0.071 ranked exactly).
    let at_opt: Vec<f64> = orders
        .iter()
        .zip(&scans)
        .map(|(&p, sc)| {
            sc.map_or(f64::NAN, |(ll, ic, rmax)| {
                if fine_is_exact || rank_by_fine {
                    fine(p, grid[ic] * rmax)
                } else {
                    ll
                }
            })
        })
        .collect();
    let rank: Vec<f64> = orders
        .iter()
        .zip(&at_opt)
        .map(|(&p, &ll)| {
            if ll.is_finite() {
                bic_of(ll, p)
            } else {
                f64::NAN
            }
        })
        .collect();
    let mut ranked: Vec<usize> = (0..orders.len()).filter(|&i| rank[i].is_finite()).collect();
    ranked.sort_by(|&a, &b| rank[a].total_cmp(&rank[b]));
    let mut best: Option<(f64, f64, f64, ArModel)> = None;
    for &i in ranked.iter().take(2) {
        let p = orders[i];
        let Some((_, ic, rmax)) = scans[i] else {
            continue;
        };
        let Some((ll, alpha)) = exact(p, ic, rmax, at_opt[i]) else {
            continue;
        };
        // The AR part at the best R (the likelihood there is known already).
        let Some(ar) = nc_yule_walker(gamma, alpha * rmax, p) else {
            continue;
        };
        let bic = bic_of(ll, p);
        bics[i] = bic;
        if best.as_ref().is_none_or(|b| bic < b.0) {
            best = Some((bic, alpha * rmax, ll, ar));
        }
    }
    let (_, r, ll, ar) = best?;
    Some(NoiseFit {
        model: StateSpace { ar, r },
        mean: mu,
        loglik: ll,
        // Orders whose autocovariances leave no room for noise are not tried.
        bic: bics.into_iter().filter(|b| b.is_finite()).collect(),
    })
}

/// The order scan at a known R (the white level of a noise model) of
/// [`fit_spectrum`]: for p = pmin..=pmax the noise-compensated Yule-Walker
/// AR part at R (R lowered to just below R_max of that order where the
/// record holds less power than R allows), the order of least BIC,
/// -2 ll + (p + 1) ln N, ll Whittle's likelihood.
fn given_noise(
    whittle: &Whittle,
    gamma: &[f64],
    mu: f64,
    pmin: usize,
    pmax: usize,
    r: f64,
    band_limited: bool,
) -> Option<NoiseFit> {
    if !(r >= 0.0) {
        return None;
    }
    let nfit = whittle.samples();
    let top = *alpha_grid(false).last().expect("the grid is not empty");
    let mut best: Option<(f64, f64, f64, ArModel)> = None;
    let mut bics = Vec::new();
    // Band-limited noise (module doc of `crate::stream`): the AR parts
    // from the spectrum less R, computed once for every order.
    let mut clipped: Option<Vec<f64>> = None;
    for p in pmin.clamp(1, pmax)..=pmax {
        let rmax = noise_bound(&gamma[..=p]);
        let (rp, ar) = match band_limited {
            true if r > top * rmax => {
                let g = clipped
                    .get_or_insert_with(|| whittle.clipped_autocovariance(r, CLIP_FLOOR, pmax));
                (r, nc_yule_walker(g, 0.0, p))
            }
            _ => {
                let rp = r.min(top * rmax);
                (rp, nc_yule_walker(gamma, rp, p))
            }
        };
        let Some(ar) = ar else {
            continue;
        };
        let ll = whittle.loglik(&ar, rp);
        if !ll.is_finite() {
            continue;
        }
        let bic = -2.0 * ll + (p as f64 + 1.0) * nfit.ln();
        bics.push(bic);
        if best.as_ref().is_none_or(|b| bic < b.0) {
            best = Some((bic, rp, ll, ar));
        }
    }
    let (_, r, ll, ar) = best?;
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

    /// A sine of `w` rad per sample plus a deterministic sawtooth-like
    /// scramble of period `m` (uniform on [-0.5, 0.5)): a test series.
    fn wavy(n: usize, w: f64, m: usize) -> Vec<f64> {
        (0..n)
            .map(|k| (k as f64 * w).sin() + ((k * 7919) % m) as f64 / m as f64 - 0.5)
            .collect()
    }

    /// The noise bound is the smallest eigenvalue of the autocovariances'
    /// Toeplitz matrix, and noise-compensated Yule-Walker at R is the order-p
    /// model of the Levinson-Durbin recursion on gamma_0 - R, gamma_1.. (the
    /// allocation-free recursion both use, against nalgebra's eigenvalues and
    /// the allocating recursion); past the bound there is no model.
    #[test]
    fn the_noise_bound_is_the_least_eigenvalue_and_yule_walker_matches_levinson() {
        let y = wavy(5000, 0.3, 97);
        let mu = mean(&y);
        let yc: Vec<f64> = y.iter().map(|v| v - mu).collect();
        let gamma = autocovariance(&yc, 10);
        for p in [1, 2, 5, 10] {
            let t = DMatrix::from_fn(p + 1, p + 1, |i, j| gamma[i.abs_diff(j)]);
            let least = t.symmetric_eigen().eigenvalues.min();
            let bound = noise_bound(&gamma[..=p]);
            assert!(
                (bound - least).abs() <= 1e-9 * gamma[0],
                "p {p}: bound {bound}, least eigenvalue {least}"
            );
            let r = 0.5 * bound;
            let ar = nc_yule_walker(&gamma, r, p).expect("a model below the bound");
            let mut g = gamma[..=p].to_vec();
            g[0] -= r;
            let (models, _) = crate::model::levinson_durbin(&g);
            assert_eq!(ar.phi, models[p - 1].phi, "p {p}");
            assert_eq!(ar.sigma2, models[p - 1].sigma2, "p {p}");
            assert!(nc_yule_walker(&gamma, 1.01 * bound, p).is_none(), "p {p}");
        }
    }

    /// The chunked evaluation (one `ln` per chunk of bins, the cosine series
    /// of the bins side by side) is the plain per-bin sum, to rounding, for a
    /// smooth and a sharply peaked model, with a bin count that leaves a
    /// partial chunk, for a spectrum whose chunk products underflow (the
    /// per-bin fallback), and for a pole next to the unit circle on a bin
    /// (where the series cancels: those bins by rotation).
    #[test]
    fn chunked_whittle_is_the_per_bin_sum() {
        let y = wavy(1001, 0.37, 97);
        let w = Whittle::new(&y);
        let naive = |ar: &ArModel, r: f64| {
            -w.bins
                .iter()
                .map(|&(c, s, i)| {
                    let wk = s.atan2(c);
                    let (mut re, mut im) = (1.0, 0.0);
                    for (j, phi) in ar.phi.iter().enumerate() {
                        let a = wk * (j + 1) as f64;
                        re -= phi * a.cos();
                        im += phi * a.sin();
                    }
                    let spec = ar.sigma2 / (re * re + im * im) + r;
                    spec.ln() + i / spec
                })
                .sum::<f64>()
        };
        let models = [
            (
                ArModel {
                    phi: vec![0.5],
                    sigma2: 1.0,
                },
                0.3,
            ),
            (
                ArModel {
                    phi: vec![1.9 * 0.37f64.cos(), -0.9025],
                    sigma2: 1e-3,
                },
                0.1,
            ),
            (
                ArModel {
                    phi: vec![0.2, 0.1],
                    sigma2: 1e-80,
                },
                1e-60,
            ),
            // A pole 1e-6 inside the unit circle at bin 59's frequency: the
            // cosine series cancels there (the bins by rotation instead).
            (
                ArModel {
                    phi: vec![
                        2.0 * (1.0 - 1e-6) * (2.0 * std::f64::consts::PI * 59.0 / 1001.0).cos(),
                        -(1.0 - 1e-6) * (1.0 - 1e-6),
                    ],
                    sigma2: 1e-4,
                },
                0.5,
            ),
        ];
        for (ar, r) in &models {
            let (a, b) = (w.loglik(ar, *r), naive(ar, *r));
            assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} against {b}");
        }
        assert_eq!(w.bins.len() % LN_CHUNK, 500 % LN_CHUNK);
    }

    /// One block folded into an empty average is that block's periodogram;
    /// two blocks with keep = 1 are their mean, and the likelihood counts both.
    #[test]
    fn the_average_periodogram_is_the_mean_of_its_blocks() {
        let n = 256;
        let a: Vec<f64> = (0..n)
            .map(|k| ((k * 7919) % 97) as f64 / 97.0 - 0.5)
            .collect();
        let b: Vec<f64> = (0..n).map(|k| (k as f64 * 0.3).sin()).collect();
        let mut planner = realfft::RealFftPlanner::<f64>::new();
        let fft = planner.plan_fft_forward(n);
        let spec = |y: &[f64]| {
            let (mut i, mut o) = (y.to_vec(), fft.make_output_vec());
            fft.process(&mut i, &mut o).unwrap();
            o
        };
        let mut avg = Whittle::empty(n);
        avg.add_spectrum(&spec(&a), 1.0);
        let one = Whittle::new(&a);
        for (x, y) in avg.bins.iter().zip(&one.bins) {
            assert!((x.2 - y.2).abs() <= 1e-12 * y.2.max(1e-12), "{x:?} {y:?}");
        }
        avg.add_spectrum(&spec(&b), 1.0);
        let two = Whittle::new(&b);
        for ((m, x), y) in avg.bins.iter().zip(&one.bins).zip(&two.bins) {
            let want = 0.5 * (x.2 + y.2);
            assert!((m.2 - want).abs() <= 1e-12 * want.max(1e-12));
        }
        assert_eq!(avg.weight(), 2.0);
        assert_eq!(avg.samples(), 2.0 * n as f64);
        let ar = ArModel {
            phi: vec![0.5],
            sigma2: 1.0,
        };
        let ll = avg.loglik(&ar, 0.1);
        assert!((ll - (one.loglik(&ar, 0.1) + two.loglik(&ar, 0.1))).abs() < 1e-9 * ll.abs());
    }

    /// Dense reference: the textbook time-varying Kalman filter and RTS smoother
    /// with full matrices, from the stationary covariance (found by iterating
    /// the Lyapunov equation), storing every covariance.
    fn dense_reference(ssm: &StateSpace, y: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let p = ssm.ar.order();
        let n = y.len();
        let mut f = vec![0.0; p * p];
        f[..p].copy_from_slice(&ssm.ar.phi);
        for i in 1..p {
            f[i * p + i - 1] = 1.0;
        }
        let ft = transpose(&f, p);
        let mut q = vec![0.0; p * p];
        q[0] = ssm.ar.sigma2;
        // The stationary covariance, checked against its Lyapunov equation
        // P = F P F' + Q.
        let p0 = stationary_covariance(&ssm.ar);
        let mut lyap = matmul(&matmul(&f, &p0, p), &ft, p);
        lyap.iter_mut().zip(&q).for_each(|(a, b)| *a += b);
        for (a, b) in lyap.iter().zip(&p0) {
            assert!((a - b).abs() <= 1e-9 * p0[0].abs(), "stationary covariance");
        }
        let mut pp = p0;
        let mut xs = vec![vec![0.0; p]; n];
        let mut pfs = Vec::with_capacity(n);
        let mut pps = Vec::with_capacity(n);
        let mut xp = vec![0.0; p];
        for t in 0..n {
            let s = pp[0] + ssm.r;
            let k: Vec<f64> = (0..p).map(|i| pp[i * p] / s).collect();
            let e = y[t] - xp[0];
            let xf: Vec<f64> = (0..p).map(|i| xp[i] + k[i] * e).collect();
            let mut pf = pp.clone();
            for i in 0..p {
                for j in 0..p {
                    pf[i * p + j] -= k[i] * pp[j];
                }
            }
            xp = (0..p)
                .map(|i| (0..p).map(|c| f[i * p + c] * xf[c]).sum())
                .collect();
            let mut nx = matmul(&matmul(&f, &pf, p), &ft, p);
            nx.iter_mut().zip(&q).for_each(|(a, b)| *a += b);
            xs[t] = xf;
            pfs.push(pf);
            pps.push(nx.clone());
            pp = nx;
        }
        let filt: Vec<f64> = xs.iter().map(|v| v[0]).collect();
        let mut sm = xs.clone();
        for t in (0..n - 1).rev() {
            let j = matmul(&matmul(&pfs[t], &ft, p), &invert(&pps[t], p).unwrap(), p);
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

    /// An AR(2) resonator x (innovations uniform, variance 1/12) and y = x plus
    /// uniform noise of variance 4/12, from a fixed LCG.
    fn noisy_ar2(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut s = seed;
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
        let y = x.iter().map(|v| v + 2.0 * u()).collect();
        (x, y)
    }

    #[test]
    fn matches_dense_reference() {
        let (_, y) = noisy_ar2(400, 99);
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
    fn smoother_after_the_transient_matches_dense_reference() {
        // A record far longer than the exact transient: the steady-state part
        // of the backward recursion too.
        let (_, y) = noisy_ar2(12_411, 7);
        let m = StateSpace {
            ar: ArModel {
                phi: vec![1.6, -0.8],
                sigma2: 1.0 / 12.0,
            },
            r: 4.0 / 12.0,
        };
        let out = run(&m.steady_state(), &y, true);
        let (f, s) = dense_reference(&m, &y);
        let sm = out.smoothed.unwrap();
        for t in 0..y.len() {
            assert!((out.filtered[t] - f[t]).abs() < 1e-9, "filter t={t}");
            assert!(
                (sm[t] - s[t]).abs() < 1e-9,
                "smoother t={t}: {} vs {}",
                sm[t],
                s[t]
            );
        }
    }

    #[test]
    fn smoothing_reduces_error_and_ml_finds_the_noise() {
        let n = 20000;
        let (x, y) = noisy_ar2(n, 5);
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

    /// A real static MEMS record (../shared/data/fast-foav, the quality
    /// benchmark's real-noise static segment of seed 2; skipped when absent):
    /// white noise around a slow wander that is almost no signal part. The
    /// fit's exact BIC is within 2 nats of the least exact BIC of every order,
    /// each profiled on a fine grid of 60 points in -log10(1 - alpha) up to
    /// 1 - 1e-7, so neither the grid nor the ranking misses the order whose
    /// likelihood peaks next to R = R_max (with the grid up to 1 - 10^-4.1 the
    /// fit kept p = 10, 30 nats of BIC above p = 2).
    #[test]
    fn the_fit_finds_the_least_exact_bic_on_a_real_static_record() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/data/fast-foav/gyro2_x.txt");
        let Ok(text) = std::fs::read_to_string(&path) else {
            println!(
                "SKIP: {} not found (the shared recordings are not beside this clone)",
                path.display()
            );
            return;
        };
        let g: Vec<f64> = text
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let n = 60000;
        let y = &g[22741..22741 + n];
        let pmax = 10;
        let fit = fit_ar_plus_noise(y, 1, pmax, n).unwrap();
        let mu = mean(y);
        let yc: Vec<f64> = y.iter().map(|v| v - mu).collect();
        let gamma = autocovariance(&yc, pmax);
        let bic = |ll: f64, p: usize| -2.0 * ll + (p as f64 + 2.0) * (n as f64).ln();
        let mut least = f64::INFINITY;
        for p in 1..=pmax {
            let rmax = noise_bound(&gamma[..=p]);
            for k in 0..60 {
                let a = 1.0 - 10f64.powf(-(0.05 + 7.0 * k as f64 / 59.0));
                if let Some((ll, _)) = loglik_at(&yc, &gamma, a * rmax, p) {
                    least = least.min(bic(ll, p));
                }
            }
        }
        let got = bic(fit.loglik, fit.model.ar.order());
        assert!(
            got <= least + 2.0,
            "fit BIC {got} (p = {}), least {least}",
            fit.model.ar.order()
        );
    }

    /// Orders 1-10 and slowly converging near-unit-root models (a line-like
    /// AR(2) with its poles at radius 0.9995, a random-walk-like AR(1), tiny
    /// process noise), whose transients run long: the filter, the smoother
    /// and the likelihood against the dense covariance recursion, and the
    /// likelihood-only and smoothing passes the same bits.
    #[test]
    fn chandrasekhar_filter_and_de_jong_smoother_match_the_covariance_form() {
        let n = 3000;
        let y = wavy(n, 0.05, 101);
        let rho = 0.9995f64;
        let mut models = vec![
            (vec![0.5], 1.0, 0.1),
            (vec![2.0 * rho * 0.05f64.cos(), -rho * rho], 1e-6, 0.08),
            (vec![0.9999], 1e-7, 0.2),
        ];
        for p in 3..=10 {
            // A stable AR(p): alternating small coefficients.
            let phi: Vec<f64> = (0..p).map(|i| 0.3 * (-0.7f64).powi(i)).collect();
            models.push((phi, 0.01, 0.05));
        }
        for (phi, q, r) in models {
            let m = StateSpace {
                ar: ArModel {
                    phi: phi.clone(),
                    sigma2: q,
                },
                r,
            };
            let ss = m.steady_state();
            let fast = run(&ss, &y, false);
            let smoothed = run(&ss, &y, true);
            let (f, sm) = dense_reference(&m, &y);
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let got = smoothed.smoothed.as_ref().unwrap();
            for t in 0..n {
                let p = phi.len();
                assert!(
                    (fast.filtered[t] - f[t]).abs() <= 1e-9 * scale,
                    "filter p = {p}, t = {t}: {} against {}",
                    fast.filtered[t],
                    f[t]
                );
                assert_eq!(fast.filtered[t].to_bits(), smoothed.filtered[t].to_bits());
                assert!(
                    (got[t] - sm[t]).abs() <= 1e-8 * scale,
                    "smoother p = {p}, t = {t}: {} against {}",
                    got[t],
                    sm[t]
                );
            }
            // The likelihood: against the dense innovations.
            let (mut pp, mut xp) = (stationary_covariance(&m.ar), vec![0.0; phi.len()]);
            let mut ll = 0.0;
            let p = phi.len();
            for &yt in &y {
                let s = pp[0] + r;
                let e = yt - xp[0];
                ll -= 0.5 * ((2.0 * std::f64::consts::PI * s).ln() + e * e / s);
                let k: Vec<f64> = (0..p).map(|i| pp[i * p] / s).collect();
                let xf: Vec<f64> = (0..p).map(|i| xp[i] + k[i] * e).collect();
                let mut pf = pp.clone();
                for i in 0..p {
                    for j in 0..p {
                        pf[i * p + j] -= k[i] * pp[j];
                    }
                }
                let mut nx = vec![0.0; p * p];
                companion_sandwich(&phi, &pf, &mut nx);
                nx[0] += q;
                pp = nx;
                xp[0] = (0..p).map(|i| phi[i] * xf[i]).sum();
                xp[1..].copy_from_slice(&xf[..p - 1]);
            }
            assert!(
                (fast.loglik - ll).abs() <= 1e-9 * ll.abs(),
                "p = {p}: {} against {ll}",
                fast.loglik
            );
            assert_eq!(fast.loglik.to_bits(), smoothed.loglik.to_bits());
        }
    }

    #[test]
    fn past_the_transient_cap_the_filter_stays_near_the_exact_one() {
        // Slowly converging models (a nearly undamped oscillation, AR(2),
        // and a near random walk) on a series 2.5 times the cap: the exact
        // start ends at the cap, and the steady-state gains after it leave
        // the filter and the smoother close to the exact (dense covariance)
        // ones.
        let n = TRANSIENT_CAP * 5 / 2;
        let y = wavy(n, 0.05, 101);
        let rho = 0.9995f64;
        for (phi, q, r) in [
            (vec![2.0 * rho * 0.05f64.cos(), -rho * rho], 1e-6, 0.08),
            (vec![0.9999], 1e-7, 0.2),
        ] {
            let m = StateSpace {
                ar: ArModel {
                    phi: phi.clone(),
                    sigma2: q,
                },
                r,
            };
            let out = run(&m.steady_state(), &y, true);
            let (f, sm) = dense_reference(&m, &y);
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = |a: &[f64], b: &[f64]| {
                a.iter()
                    .zip(b)
                    .map(|(u, v)| (u - v).abs())
                    .fold(0.0f64, f64::max)
                    / scale
            };
            let (ef, es) = (
                worst(&out.filtered, &f),
                worst(out.smoothed.as_ref().unwrap(), &sm),
            );
            // Measured: 1e-11 (the oscillation) and 1e-8 (the random walk).
            assert!(
                ef <= 1e-7 && es <= 1e-7,
                "p = {}: filter {ef:e}, smoother {es:e}",
                phi.len()
            );
        }
    }

    #[test]
    fn whittle_ranks_like_the_exact_likelihood() {
        // Differences of Whittle's log-likelihood between models match those
        // of the exact one (the constants differ), for models near and far
        // from the truth, to within 2% plus 5 nats on 20000 samples.
        let n = 20000;
        let (_, y) = noisy_ar2(n, 9);
        let mu = mean(&y);
        let yc: Vec<f64> = y.iter().map(|v| v - mu).collect();
        let gamma = autocovariance(&yc, 4);
        let w = Whittle::new(&yc);
        let models = models_at(&gamma, &[(2, 0.3), (2, 0.5), (2, 0.9), (1, 0.5), (4, 0.7)]);
        let exact: Vec<f64> = models
            .iter()
            .map(|(ar, r)| loglik_at(&yc, &gamma, *r, ar.order()).unwrap().0)
            .collect();
        let whit: Vec<f64> = models.iter().map(|(ar, r)| w.loglik(ar, *r)).collect();
        assert_same_differences(&exact, &whit, "exact", "Whittle");
    }

    /// The AR part by noise-compensated Yule-Walker and R for each (order,
    /// alpha = R / R_max).
    fn models_at(gamma: &[f64], spec: &[(usize, f64)]) -> Vec<(ArModel, f64)> {
        spec.iter()
            .map(|&(p, alpha)| {
                let r = alpha * noise_bound(&gamma[..=p]);
                (nc_yule_walker(gamma, r, p).unwrap(), r)
            })
            .collect()
    }

    /// The differences of two likelihoods between models (each against the
    /// first) agree to 2% plus 5 nats.
    fn assert_same_differences(a: &[f64], b: &[f64], name_a: &str, name_b: &str) {
        for i in 1..a.len() {
            let (da, db) = (a[i] - a[0], b[i] - b[0]);
            assert!(
                (da - db).abs() <= 0.02 * da.abs() + 5.0,
                "model {i}: {name_a} difference {da}, {name_b} {db}"
            );
        }
    }

    /// The pooled periodogram of the stream's order scan
    /// ([`Whittle::pooled`]) orders models as the full one does: the
    /// differences of their log-likelihoods agree to 2% plus 5 nats on 16384
    /// samples pooled by 8 above the lowest 128 bins, for models near and
    /// far from the truth; pooled by 1 it is the same spectrum.
    #[test]
    fn pooled_whittle_ranks_like_the_full_one() {
        let (_, y) = noisy_ar2(16384, 11);
        let mu = mean(&y);
        let yc: Vec<f64> = y.iter().map(|v| v - mu).collect();
        let gamma = autocovariance(&yc, 6);
        let full = Whittle::new(&yc);
        let (low, high) = full.pooled(128, 1);
        assert_eq!([low.bins, high.bins].concat(), full.bins);
        let (low, high) = full.pooled(128, 8);
        assert_eq!(high.bins.len(), (full.bins.len() - 128) / 8);
        let models = models_at(&gamma, &[(2, 0.3), (2, 0.5), (2, 0.9), (1, 0.5), (6, 0.7)]);
        let f: Vec<f64> = models.iter().map(|(ar, r)| full.loglik(ar, *r)).collect();
        let p: Vec<f64> = models
            .iter()
            .map(|(ar, r)| low.loglik(ar, *r) + high.loglik(ar, *r))
            .collect();
        assert_same_differences(&f, &p, "full", "pooled");
    }

    /// Of a block of odd length (no Nyquist bin) with its mean removed, the
    /// periodogram's autocovariances are the circular ones, and their
    /// Toeplitz matrix is positive definite.
    #[test]
    fn a_periodogram_s_autocovariances_are_the_circular_ones() {
        let (_, y) = noisy_ar2(1023, 3);
        let mu = mean(&y);
        let yc: Vec<f64> = y.iter().map(|v| v - mu).collect();
        let n = yc.len();
        let w = Whittle::new(&yc);
        let got = w.autocovariance(8);
        for (k, g) in got.iter().enumerate() {
            let want = (0..n).map(|t| yc[t] * yc[(t + k) % n]).sum::<f64>() / n as f64;
            assert!((g - want).abs() < 1e-10 * got[0], "lag {k}: {g} vs {want}");
        }
        assert!(noise_bound(&got) > 0.0);
    }
}

#[cfg(test)]
mod properties;
