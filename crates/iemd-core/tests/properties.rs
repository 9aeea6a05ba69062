//! Property tests of the public API on random inputs (proptest, a few dozen
//! cases each on short series so that the suite stays fast):
//! * EMD never fails on finite input and sum IMFs + residue = x to 1e-12
//!   relative;
//! * screening boundaries lie in 0..=n_imfs and its statistics are finite;
//! * Yule-Walker AR fits are stable; least-squares fits are finite and say
//!   whether they are stable; the state-space fit is stable;
//! * the Allan deviation is non-negative and scale-equivariant:
//!   adev(c x) = |c| adev(x);
//! * the denoiser returns finite series of the input's length.

use iemd_core::allan::{TauSet, oadev};
use iemd_core::config::{Config, EmdConfig, ScreenConfig};
use iemd_core::{Scheme, decompose, denoise, model, screen};
use proptest::prelude::*;

/// Series of several kinds: raw values over many magnitudes, and a tone plus
/// noise plus a trend (what sifting meets on gyro data).
fn series(max_len: usize) -> impl Strategy<Value = Vec<f64>> {
    let raw = (
        proptest::collection::vec(-1.0f64..1.0, 1..max_len),
        -12i32..12,
    )
        .prop_map(|(v, e)| v.iter().map(|x| x * 10f64.powi(e)).collect::<Vec<_>>());
    let shaped = (
        16..max_len,
        0.01f64..0.45,
        0.0f64..5.0,
        proptest::collection::vec(-1.0f64..1.0, max_len),
        -1.0f64..1.0,
    )
        .prop_map(|(n, f, a, noise, slope)| {
            (0..n)
                .map(|i| {
                    a * (2.0 * std::f64::consts::PI * f * i as f64).sin()
                        + noise[i]
                        + slope * i as f64 / n as f64
                })
                .collect::<Vec<_>>()
        });
    // Quantised values: flat runs and repeated extrema.
    let steps = proptest::collection::vec(-3i32..=3, 1..max_len)
        .prop_map(|v| v.iter().map(|&k| k as f64 * 0.5).collect::<Vec<_>>());
    prop_oneof![raw, shaped, steps]
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn emd_reconstructs(x in series(600)) {
        let d = decompose(&x, &EmdConfig::default()).unwrap();
        prop_assert_eq!(d.residue.len(), x.len());
        prop_assert_eq!(d.diagnostics.len(), d.n_imfs());
        let tol = 1e-12 * max_abs(&x);
        for (i, (a, b)) in d.reconstruct().iter().zip(&x).enumerate() {
            prop_assert!((a - b).abs() <= tol, "sample {}: {} vs {}", i, a, b);
        }
        for imf in &d.imfs {
            prop_assert_eq!(imf.len(), x.len());
        }
    }

    #[test]
    fn screening_boundaries_in_range(x in series(600)) {
        let d = decompose(&x, &EmdConfig::default()).unwrap();
        let s = screen::screen(&x, &d.imfs, &ScreenConfig::default());
        let n = d.n_imfs();
        prop_assert!(s.j <= n && s.k <= n, "j {} k {} n {}", s.j, s.k, n);
        prop_assert_eq!(s.bhattacharyya.len(), n);
        prop_assert_eq!(s.acf_variance.len(), n);
        if x.len() >= 2 {
            prop_assert!(s.bhattacharyya.iter().all(|v| v.is_finite() && *v >= -1e-9));
        }
        prop_assert!(s.acf_variance.iter().all(|v| v.is_finite() && *v >= 0.0));
        prop_assert!(s.acf_lags < x.len().max(1));
    }

    #[test]
    fn ar_fits_are_stable_or_say_so(x in series(400), p in 1usize..8) {
        for m in model::yule_walker(&x, p) {
            prop_assert!(m.phi.iter().all(|v| v.is_finite()) && m.sigma2 >= 0.0);
            // Biased autocovariances are positive semi-definite, so every
            // Levinson-Durbin model is stable (|reflection| <= 1; = 1 only
            // when the prediction error reaches 0, where the recursion stops).
            prop_assert!(m.is_stable() || m.sigma2 == 0.0, "phi {:?}", m.phi);
        }
        if x.len() > 2 * p + 1 {
            for (_, m) in model::least_squares(&x, p).0 {
                prop_assert!(m.phi.iter().all(|v| v.is_finite()) && m.sigma2.is_finite());
                // Least squares may be unstable; the check answers either way.
                let _ = m.is_stable();
            }
        }
        if let Some(fit) = iemd_core::kalman::fit_ar_plus_noise(&x, 1, p, 60_000) {
            prop_assert!(fit.model.ar.is_stable());
            prop_assert!(fit.model.r >= 0.0 && fit.model.ar.sigma2 > 0.0);
        }
    }

    #[test]
    fn allan_is_nonnegative_and_scale_equivariant(
        x in series(800),
        c in prop_oneof![-1e6f64..-1e-6, 1e-6f64..1e6],
        fs in 0.1f64..1000.0,
    ) {
        prop_assume!(x.len() >= 3);
        let a = oadev(&x, fs, &TauSet::Octave).unwrap();
        let cx: Vec<f64> = x.iter().map(|v| c * v).collect();
        let b = oadev(&cx, fs, &TauSet::Octave).unwrap();
        prop_assert_eq!(&a.tau, &b.tau);
        let top = a.adev.iter().cloned().fold(0.0, f64::max);
        for (u, v) in a.adev.iter().zip(&b.adev) {
            prop_assert!(*u >= 0.0 && *v >= 0.0);
            // Cumulative-sum rounding is relative to the record's level.
            let tol = 1e-9 * (u.abs() + top + max_abs(&x));
            prop_assert!((v - c.abs() * u).abs() <= c.abs() * tol, "{} vs |c| {}", v, u);
        }
    }
}

proptest! {
    // The denoiser runs EMDs, calibrations and cross-validation: fewer cases.
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn denoise_is_finite_for_every_scheme(x in series(400).prop_filter("64+", |v| v.len() >= 64)) {
        for s in [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar] {
            let mut c = Config::default();
            c.denoise.scheme = s;
            let d = denoise(&x, 100.0, &c).unwrap();
            prop_assert_eq!(d.denoised.len(), x.len());
            prop_assert!(d.denoised.iter().all(|v| v.is_finite()), "{:?}", s);
            prop_assert!(d.report.j <= d.report.n_imfs && d.report.k <= d.report.n_imfs);
        }
    }
}
