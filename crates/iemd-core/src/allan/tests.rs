use super::*;
use crate::simulate::Gaussian;

fn white(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
    let mut g = Gaussian::new(seed, 0, 0);
    (0..n).map(|_| sigma * g.next()).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// The deviations at the octave averaging times of c y sampled at `fs` Hz.
fn adev_of_scaled(y: &[f64], c: f64, fs: f64) -> Vec<f64> {
    let scaled: Vec<f64> = y.iter().map(|v| c * v).collect();
    oadev(&scaled, fs, &TauSet::Octave).unwrap().adev
}

/// The NBS-14 data are 9 *frequency* values (the "10-point" name counts the 10
/// phase points of their cumulative sum); these reproduce the published values.
const NBS14: [f64; 9] = [
    892.0, 809.0, 823.0, 798.0, 671.0, 644.0, 883.0, 903.0, 677.0,
];

#[test]
fn nbs14_reference_values() {
    let a = adev(&NBS14, 1.0, &TauSet::Samples(vec![1, 2])).unwrap();
    assert!(rel(a.adev[0], 91.22945) < 1e-4, "ADEV(1) = {}", a.adev[0]);
    assert!(rel(a.adev[1], 115.8082) < 1e-4, "ADEV(2) = {}", a.adev[1]);
    let o = oadev(&NBS14, 1.0, &TauSet::Samples(vec![1, 2])).unwrap();
    assert!(rel(o.adev[0], 91.22945) < 1e-4, "OADEV(1) = {}", o.adev[0]);
    assert!(rel(o.adev[1], 85.95287) < 1e-4, "OADEV(2) = {}", o.adev[1]);
    assert_eq!(o.n_terms, vec![8, 6]);
    assert_eq!(a.n_terms, vec![8, 3]);
}

/// Straight from the definition: differences of overlapping m-sample averages.
fn oadev_by_definition(y: &[f64], m: usize) -> f64 {
    let avg: Vec<f64> = (0..=y.len() - m)
        .map(|k| y[k..k + m].iter().sum::<f64>() / m as f64)
        .collect();
    let terms: Vec<f64> = (0..avg.len() - m)
        .map(|k| (avg[k + m] - avg[k]).powi(2))
        .collect();
    (terms.iter().sum::<f64>() / (2.0 * terms.len() as f64)).sqrt()
}

#[test]
fn agrees_with_the_definition() {
    let y: Vec<f64> = white(501, 0.7, 3)
        .iter()
        .enumerate()
        .map(|(i, v)| v + 0.3 + 1e-3 * i as f64)
        .collect();
    let o = oadev(&y, 50.0, &TauSet::All).unwrap();
    for (&m, &d) in o.m.iter().zip(&o.adev) {
        let want = oadev_by_definition(&y, m);
        assert!(rel(d, want) < 1e-9, "m = {m}: {d} vs {want}");
    }
    assert_eq!(o.m.len(), 250);
    assert!((o.tau[9] - 10.0 / 50.0).abs() < 1e-15);
}

#[test]
fn white_noise_has_slope_minus_half_and_level_sigma() {
    let sigma = 0.3;
    let fs = 100.0;
    let y = white(400_000, sigma, 11);
    let o = oadev(&y, fs, &TauSet::Octave).unwrap();
    // Least-squares slope in log-log over m = 1..1024 (many terms each).
    let pts: Vec<(f64, f64)> =
        o.m.iter()
            .zip(o.tau.iter().zip(&o.adev))
            .filter(|(m, _)| **m <= 1024)
            .map(|(_, (t, a))| (t.ln(), a.ln()))
            .collect();
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let slope = pts.iter().map(|(x, y)| (x - mx) * (y - my)).sum::<f64>()
        / pts.iter().map(|(x, _)| (x - mx).powi(2)).sum::<f64>();
    assert!((slope + 0.5).abs() < 0.03, "slope {slope}");
    // ADEV(m = 1) of white noise is its standard deviation.
    assert!(rel(o.adev[0], sigma) < 0.01, "{}", o.adev[0]);
    // N read at tau = 1 s on the -1/2 line: sigma / sqrt(fs) deg/s^0.5, x 60 to deg/h^0.5.
    let r = slope_readings(&o);
    let n_true = sigma / fs.sqrt() * 60.0;
    assert!(
        rel(r.n_deg_per_sqrt_h.unwrap(), n_true) < 0.05,
        "{:?} vs {n_true}",
        r.n_deg_per_sqrt_h
    );
}

#[test]
fn scale_equivariant_and_offset_invariant() {
    let y = white(10_000, 1.0, 5);
    let base = oadev(&y, 10.0, &TauSet::Octave).unwrap();
    for c in [-3.5, 1e-3, 250.0] {
        for (a, b) in adev_of_scaled(&y, c, 10.0).iter().zip(&base.adev) {
            assert!(rel(*a, c.abs() * b) < 1e-12);
        }
    }
    let shifted: Vec<f64> = y.iter().map(|v| v + 1234.5).collect();
    let s = oadev(&shifted, 10.0, &TauSet::Octave).unwrap();
    for (a, b) in s.adev.iter().zip(&base.adev) {
        assert!(rel(*a, *b) < 1e-9);
    }
}

#[test]
fn tiny_and_huge_magnitudes_keep_their_precision() {
    // The case a property test found: values near 1e-160, whose squares fall
    // below the normal range, came out 2e-4 off scale equivariance. Scaled by
    // a power of two before squaring, every magnitude gives the same relative
    // deviation.
    let y = white(2_000, 1.0, 8);
    let base = oadev(&y, 1.0, &TauSet::Octave).unwrap();
    for c in [2.18e-160, 1e-300, 3.7e150, 1e300] {
        for (a, b) in adev_of_scaled(&y, c, 1.0).iter().zip(&base.adev) {
            assert!(
                a.is_finite() && rel(*a, c * b) < 1e-12,
                "c = {c:e}: {a:e} against {:e}",
                c * b
            );
        }
    }
    // Subnormal data (below 2.2e-308) come out finite and as close as their
    // own fewer digits allow (1e-312 keeps about 36 of the 53 bits).
    let c = 1e-312;
    for (a, b) in adev_of_scaled(&y, c, 1.0).iter().zip(&base.adev) {
        assert!(
            a.is_finite() && rel(*a, c * b) < 1e-6,
            "c = {c:e}: {a:e} against {:e}",
            c * b
        );
    }
    let short = [0.0, 2.18201499e-160, 2.18201499e-160];
    let a = adev_of_scaled(&short, 1.0, 1.0);
    let b = adev_of_scaled(&short, 0.5, 1.0);
    assert!(
        rel(b[0], 0.5 * a[0]) < 1e-12,
        "{:e} against {:e}",
        b[0],
        0.5 * a[0]
    );
    // A power-of-two factor comes out exactly, bit for bit.
    for k in [-700, -40, 7, 600] {
        let f = 2f64.powi(k);
        for (a, b) in adev_of_scaled(&y, f, 1.0).iter().zip(&base.adev) {
            assert_eq!(a.to_bits(), (f * b).to_bits(), "2^{k}");
        }
    }
}

#[test]
fn non_negative_and_bounds_bracket_the_estimate() {
    let mut y = white(5_000, 2.0, 9);
    y[100] = 1e6; // an outlier must not break anything
    let o = oadev(&y, 1.0, &TauSet::Log(40)).unwrap();
    for i in 0..o.m.len() {
        assert!(o.adev[i] >= 0.0);
        assert!(
            o.ci_low[i] <= o.adev[i] && o.adev[i] <= o.ci_high[i],
            "tau {}",
            o.tau[i]
        );
        assert!(o.edf[i] >= 1.0);
    }
    let constant = vec![4.0; 100];
    let c = oadev(&constant, 1.0, &TauSet::Octave).unwrap();
    assert!(c.adev.iter().all(|&a| a == 0.0));
}

#[test]
fn confidence_interval_covers_the_truth_at_its_level() {
    // 300 white-noise records; at m = 8 the true ADEV is sigma / sqrt(8). The
    // coverage of a 68.3 % interval is binomial with sd 0.027: allow 3.5 sd.
    let m = 8;
    let truth = 1.0 / (m as f64).sqrt();
    let covered = (0..300)
        .filter(|&s| {
            let o = oadev(&white(2_000, 1.0, 1000 + s), 1.0, &TauSet::Samples(vec![m])).unwrap();
            o.ci_low[0] <= truth && truth <= o.ci_high[0]
        })
        .count();
    let frac = covered as f64 / 300.0;
    assert!((frac - 0.683).abs() < 0.095, "coverage {frac}");
}

#[test]
fn chi_squared_quantiles() {
    assert!(rel(chi2_quantile(0.975, 10.0), 20.48318) < 1e-5);
    assert!(rel(chi2_quantile(0.025, 1.0), 0.000982069) < 1e-4);
    assert!(rel(chi2_quantile(0.5, 2.0), 2.0 * std::f64::consts::LN_2) < 1e-8);
    // The Wilson-Hilferty branch above 100 dof against statrs at 150 dof.
    for p in [0.1585, 0.8415, 0.025, 0.975] {
        let d = ChiSquared::new(150.0).unwrap();
        let exact = {
            // bisection on the CDF, independent of chi2_quantile
            let (mut lo, mut hi) = (1.0, 1000.0);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if d.cdf(mid) < p { lo = mid } else { hi = mid }
            }
            lo
        };
        assert!(rel(chi2_quantile(p, 150.0), exact) < 1e-4, "p = {p}");
    }
}

#[test]
fn tau_sets() {
    assert_eq!(
        TauSet::Octave.samples(100).unwrap(),
        vec![1, 2, 4, 8, 16, 32]
    );
    assert_eq!(TauSet::Decade.samples(100).unwrap(), vec![1, 2, 5, 10, 20]);
    assert_eq!(TauSet::All.samples(100).unwrap().len(), 49);
    let l = TauSet::Log(10).samples(100_000).unwrap();
    assert_eq!(l.len(), 10);
    assert_eq!((l[0], *l.last().unwrap()), (1, 49_999));
    assert!(l.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(TauSet::parse("octave").unwrap(), TauSet::Octave);
    assert_eq!(TauSet::parse("25").unwrap(), TauSet::Log(25));
    assert!(TauSet::parse("weekly").is_err());
    assert!(TauSet::Samples(vec![50]).samples(100).is_err());
}

#[test]
fn bad_input_is_an_error() {
    assert_eq!(oadev(&[], 1.0, &TauSet::Octave), Err(Error::EmptyInput));
    assert!(matches!(
        oadev(&[1.0, 2.0], 1.0, &TauSet::Octave),
        Err(Error::TooShort { .. })
    ));
    assert_eq!(
        oadev(&[1.0; 10], 0.0, &TauSet::Octave),
        Err(Error::SampleRate(0.0))
    );
    assert!(matches!(
        oadev(&[1.0, f64::NAN, 3.0], 1.0, &TauSet::Octave),
        Err(Error::NonFinite { index: 1, .. })
    ));
    let a = [1.0; 10];
    let b = [1.0; 9];
    assert!(matches!(
        oadev_axes(&[&a, &b], 1.0, &TauSet::Octave),
        Err(Error::AxisLength { axis: 1, .. })
    ));
}

#[test]
fn a_constant_series_has_no_noise_to_fit_and_says_so() {
    // Its deviation is zero at every tau: not "too short" (it is long).
    let e = noise_coefficients(&[0.25; 1000], 100.0, &TauSet::Octave).unwrap_err();
    assert_eq!(e, Error::FlatAllan { zero: 9, taus: 9 });
    assert!(
        e.to_string().contains("zero at 9 of 9 averaging times"),
        "{e}"
    );
    // One positive tau is still too few for the fit: a single step at the end.
    let mut y = vec![0.0; 1000];
    y[999] = 1.0;
    let a = oadev(&y, 100.0, &TauSet::Octave).unwrap();
    let positive = a.adev.iter().filter(|&&v| v > 0.0).count();
    assert!(positive >= 2, "a step shows at {positive} taus");
    assert!(noise_coefficients(&y, 100.0, &TauSet::Octave).is_ok());
    // Four samples give one octave tau: that is the record's length.
    assert!(matches!(
        noise_coefficients(&[1.0, 2.0, 0.5, 1.5], 1.0, &TauSet::Octave),
        Err(Error::TooShort { len: 4, min: 5, .. })
    ));
    assert!(noise_coefficients(&[1.0, 2.0, 0.5, 1.5, 0.7], 1.0, &TauSet::Octave).is_ok());
    // A long record given one tau: the taus are the problem, not the record.
    let e = noise_coefficients(&white(1000, 1.0, 3), 1.0, &TauSet::Samples(vec![10])).unwrap_err();
    assert!(matches!(e, Error::Config { field: "taus", .. }), "{e}");
}

/// y through a 2nd-order Butterworth low-pass at `fc` Hz (the bilinear
/// transform's biquad, Q = 1/sqrt 2), as a gyro's on-chip filter runs it.
pub(crate) fn low_pass(y: &[f64], fc: f64, fs: f64) -> Vec<f64> {
    let w = (std::f64::consts::PI * fc / fs).tan();
    let (k, q) = (w * w, std::f64::consts::SQRT_2);
    let a0 = 1.0 + q * w + k;
    let (b0, b1, b2) = (k / a0, 2.0 * k / a0, k / a0);
    let (a1, a2) = (2.0 * (k - 1.0) / a0, (1.0 - q * w + k) / a0);
    let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
    y.iter()
        .map(|&x0| {
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            y0
        })
        .collect()
}

#[test]
fn the_fit_starts_past_an_on_chip_low_pass_and_finds_the_white_noise_of_its_band() {
    let fs = 100.0;
    let y = white(200_000, 0.3, 11);
    let plain = noise_coefficients(&y, fs, &TauSet::Octave).unwrap();
    // White noise: nothing is left out, and N = 0.3 / sqrt(fs) deg/s^0.5.
    assert_eq!(plain.coefficients.from_tau_s, 0.01);
    assert_eq!(plain.coefficients.n_taus, plain.allan.tau.len());
    let n_true = 0.3 / fs.sqrt() * 60.0;
    let n_plain = plain.coefficients.n_deg_per_sqrt_h.unwrap();
    assert!(rel(n_plain, n_true) < 0.02, "{n_plain} vs {n_true}");
    // The same noise through a 20 Hz low-pass: the same density below 20 Hz,
    // so the same N; its curve rises from 0.01 to 0.02 s.
    let low = low_pass(&y, 20.0, fs);
    let a = oadev(&low, fs, &TauSet::Octave).unwrap();
    assert!(a.adev[1] > a.adev[0], "{:?}", &a.adev[..3]);
    let r = noise_coefficients(&low, fs, &TauSet::Octave).unwrap();
    let c = &r.coefficients;
    assert!(
        c.from_tau_s >= 0.04 && c.from_tau_s <= 0.16,
        "{}",
        c.from_tau_s
    );
    let n = c.n_deg_per_sqrt_h.unwrap();
    assert!(rel(n, n_true) < 0.06, "N {n} vs {n_true}");
    // No +1/2 line is read off the rise.
    assert!(
        r.readings.k_tau_s.is_none_or(|t| t >= c.from_tau_s),
        "{:?}",
        r.readings
    );
    // And the fit agrees with the N read off the -1/2 line.
    let read = r.readings.n_deg_per_sqrt_h.unwrap();
    assert!(rel(n, read) < 0.06, "fit {n}, reading {read}");
}

#[test]
fn band_start_leaves_out_a_rising_start_only() {
    let tau = [0.01, 0.02, 0.04, 0.08, 0.16, 0.32];
    // White (sigma^2 tau constant) and quantisation (halving): nothing.
    let white: Vec<f64> = tau.iter().map(|t| 1.0 / t).collect();
    let quant: Vec<f64> = tau.iter().map(|t| 1.0 / (t * t)).collect();
    assert_eq!(band_start(&tau, &white), 0);
    assert_eq!(band_start(&tau, &quant), 0);
    // A rise of 4x, then 1.6x, then white: two points and the knee.
    let mut low = white.clone();
    low[0] /= 6.4;
    low[1] /= 1.6;
    assert_eq!(band_start(&tau, &low), 3);
    // A 1.2x rise per octave is within the white line's range.
    let gentle: Vec<f64> = tau
        .iter()
        .map(|t| 1.2f64.powf((t / 0.01).log2()) / t)
        .collect();
    assert_eq!(band_start(&tau, &gentle), 0);
    // Never past 1 s, and two points always remain.
    let rising: Vec<f64> = tau.iter().map(|t| t * t).collect();
    assert_eq!(band_start(&tau, &rising), 4);
    assert_eq!(band_start(&tau[..2], &rising[..2]), 0);
}

fn curve(c: [f64; 5], taus: &[f64]) -> AllanDeviation {
    let adev: Vec<f64> = taus
        .iter()
        .map(|&t| {
            (0..5)
                .map(|i| c[i] * t.powi(i as i32 - 2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let k = taus.len();
    AllanDeviation {
        fs: 1.0,
        n_samples: 0,
        m: vec![1; k],
        tau: taus.to_vec(),
        adev: adev.clone(),
        n_terms: vec![100; k],
        edf: vec![100.0; k],
        ci_low: adev.clone(),
        ci_high: adev,
        confidence: DEFAULT_CONFIDENCE,
    }
}

#[test]
fn fit_recovers_an_exact_five_term_curve() {
    let taus: Vec<f64> = (0..40)
        .map(|i| 0.01 * 10f64.powf(i as f64 * 0.15))
        .collect();
    let c = [1e-6, 4e-4, 2.5e-5, 3e-8, 1e-12];
    let f = fit_coefficients(&curve(c, &taus)).unwrap();
    for (i, &ci) in c.iter().enumerate() {
        assert!(
            rel(f.c[i].unwrap(), ci) < 1e-6,
            "C_{} = {:?} vs {}",
            i as i32 - 2,
            f.c[i],
            ci
        );
    }
    assert!(rel(f.n_deg_per_sqrt_h.unwrap(), 0.02 * 60.0) < 1e-6);
    assert!(rel(f.b_deg_per_h.unwrap(), 5e-3 / 0.6643 * 3600.0) < 1e-6);
    assert!(rel(f.k_deg_per_h_1p5.unwrap(), (9e-8f64).sqrt() * 216_000.0) < 1e-6);
}

#[test]
fn a_negative_term_is_not_identified() {
    // sigma^2 = a / tau - c + b tau stays positive but its constant is negative.
    let taus: Vec<f64> = (0..30).map(|i| 0.1 * 10f64.powf(i as f64 * 0.15)).collect();
    let av = {
        let mut av = curve([0.0, 1e-2, 0.0, 1e-4, 0.0], &taus);
        for (a, &t) in av.adev.iter_mut().zip(&taus) {
            *a = (1e-2 / t - 5e-4 + 1e-4 * t).sqrt();
        }
        av
    };
    let f = fit_coefficients(&av).unwrap();
    assert_eq!(f.b_deg_per_h, None);
    assert_eq!(f.c[2], None);
    for v in [
        f.q_deg,
        f.n_deg_per_sqrt_h,
        f.k_deg_per_h_1p5,
        f.r_deg_per_h2,
    ]
    .into_iter()
    .flatten()
    {
        assert!(v > 0.0);
    }
    assert!(f.n_deg_per_sqrt_h.is_some() && f.k_deg_per_h_1p5.is_some());
}

#[test]
fn slope_readings_on_exact_lines() {
    let taus: Vec<f64> = (0..20).map(|i| 0.1 * 2f64.powi(i)).collect();
    // Pure white rate noise N = 0.01 deg/s^0.5: N reads exactly, no floor, no K.
    let r = slope_readings(&curve([0.0, 1e-4, 0.0, 0.0, 0.0], &taus));
    assert!(rel(r.n_deg_per_sqrt_h.unwrap(), 0.6) < 1e-12);
    assert_eq!(r.k_deg_per_h_1p5, None);
    // Still falling at the longest tau: the minimum is only an upper bound of B.
    assert!(!r.b_floor_reached);
    assert_eq!(r.b_tau_s, taus.last().copied());
    // Pure rate random walk: K reads exactly at tau = 3 s.
    let k = 1e-4; // deg/s^1.5
    let r = slope_readings(&curve([0.0, 0.0, 0.0, k * k / 3.0, 0.0], &taus));
    assert!(rel(r.k_deg_per_h_1p5.unwrap(), k * 216_000.0) < 1e-12);
    assert_eq!(r.n_deg_per_sqrt_h, None);
    // White noise, a floor and a random walk: the minimum bounds B from above,
    // and the readings sit near the values that went in.
    let b: f64 = 2e-3; // deg/s
    let r = slope_readings(&curve([0.0, 1e-6, (0.6643 * b).powi(2), 1e-10, 0.0], &taus));
    let b_read = r.b_deg_per_h.unwrap();
    assert!(r.b_floor_reached);
    assert!(
        b_read >= b * 3600.0 && b_read < 1.5 * b * 3600.0,
        "{b_read}"
    );
    assert!(r.b_tau_s.unwrap() > 0.1 && r.b_tau_s.unwrap() < *taus.last().unwrap());
}
