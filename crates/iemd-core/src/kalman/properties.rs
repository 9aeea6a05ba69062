//! Property tests of the covariances behind the steady-state gains: for any
//! stable AR(p) model and any measurement noise R, the stationary covariance,
//! the Riccati solution P and the filtered covariance P - K H P are symmetric
//! and positive semi-definite, and the innovation variance S = P_00 + R >= R.

use super::*;
use proptest::prelude::*;

/// phi of the stable AR model with the given reflection coefficients (|k| < 1),
/// by the Levinson step-up recursion.
fn step_up(ks: &[f64]) -> Vec<f64> {
    let mut phi: Vec<f64> = Vec::new();
    for (p, &k) in ks.iter().enumerate() {
        let mut next = vec![0.0; p + 1];
        for i in 0..p {
            next[i] = phi[i] - k * phi[p - 1 - i];
        }
        next[p] = k;
        phi = next;
    }
    phi
}

fn symmetric(m: &[f64], p: usize) -> Result<(), String> {
    let scale = (0..p).map(|i| m[i * p + i].abs()).fold(0.0, f64::max);
    for i in 0..p {
        for j in 0..p {
            let d = (m[i * p + j] - m[j * p + i]).abs();
            if d > 1e-9 * scale.max(f64::MIN_POSITIVE) {
                return Err(format!("not symmetric at ({i}, {j}): {d}"));
            }
        }
    }
    Ok(())
}

/// Positive semi-definite up to rounding: the Cholesky factorisation of
/// M + eps tr(M) I succeeds (every pivot positive).
fn psd(m: &[f64], p: usize) -> Result<(), String> {
    let tr: f64 = (0..p).map(|i| m[i * p + i]).sum();
    if !(tr >= 0.0) {
        return Err(format!("negative trace {tr}"));
    }
    let eps = 1e-9 * tr.max(f64::MIN_POSITIVE);
    let mut l = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..=i {
            let a = 0.5 * (m[i * p + j] + m[j * p + i]) + if i == j { eps } else { 0.0 };
            let s = a - (0..j).map(|k| l[i * p + k] * l[j * p + k]).sum::<f64>();
            if i == j {
                if !(s > 0.0) {
                    return Err(format!("pivot {i} = {s} (trace {tr})"));
                }
                l[i * p + i] = s.sqrt();
            } else {
                l[i * p + j] = s / l[j * p + j];
            }
        }
    }
    Ok(())
}

fn model() -> impl Strategy<Value = (Vec<f64>, f64, f64)> {
    (
        proptest::collection::vec(-0.97f64..0.97, 1..=6),
        -3.0f64..3.0,
        -4.0f64..3.0,
    )
        .prop_map(|(ks, lq, lr)| (step_up(&ks), 10f64.powf(lq), 10f64.powf(lr)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn covariances_are_symmetric_psd((phi, q, r) in model()) {
        let p = phi.len();
        let ar = ArModel { phi: phi.clone(), sigma2: q };
        prop_assert!(ar.is_stable());
        let sc = stationary_covariance(&ar);
        symmetric(&sc, p).map_err(TestCaseError::fail)?;
        psd(&sc, p).map_err(TestCaseError::fail)?;
        // The Riccati solution by doubling (when it converges), and the
        // filtered covariance P - K H P from it.
        if let Some(pm) = doubling(&phi, q, r) {
            symmetric(&pm, p).map_err(TestCaseError::fail)?;
            psd(&pm, p).map_err(TestCaseError::fail)?;
            let s = pm[0] + r;
            let mut pf = vec![0.0; p * p];
            for i in 0..p {
                for j in 0..p {
                    pf[i * p + j] = pm[i * p + j] - pm[i * p] * pm[j] / s;
                }
            }
            symmetric(&pf, p).map_err(TestCaseError::fail)?;
            psd(&pf, p).map_err(TestCaseError::fail)?;
            // P_f <= P: the update only removes uncertainty.
            prop_assert!(pf[0] <= pm[0] * (1.0 + 1e-12));
        }
        let ss = StateSpace { ar, r }.steady_state();
        prop_assert!(ss.s.is_finite() && ss.s >= r * (1.0 - 1e-12), "S {} R {}", ss.s, r);
        prop_assert!(ss.k.iter().chain(&ss.pm).all(|v| v.is_finite()));
        // The filter's first gain component is a fraction: 0 <= K_0 = P_00 / S <= 1.
        prop_assert!((-1e-12..=1.0 + 1e-12).contains(&ss.k[0]), "K_0 {}", ss.k[0]);
    }

    #[test]
    fn filter_and_smoother_outputs_are_finite(
        (phi, q, r) in model(),
        y in proptest::collection::vec(-100.0f64..100.0, 1..300),
    ) {
        let ss = StateSpace { ar: ArModel { phi, sigma2: q }, r }.steady_state();
        let f = run(&ss, &y, true);
        prop_assert_eq!(f.filtered.len(), y.len());
        prop_assert!(f.filtered.iter().all(|v| v.is_finite()));
        let sm = f.smoothed.unwrap();
        prop_assert!(sm.iter().all(|v| v.is_finite()));
        prop_assert!(f.loglik.is_finite());
    }
}
