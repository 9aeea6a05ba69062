//! Numerical edge cases through the public API: every scheme of `denoise`, and
//! `decompose`, on inputs that stress the arithmetic. Each either succeeds with
//! finite output of the input's length, or fails with a named error; none
//! panics, none returns NaN or inf.

use iemd_core::{Config, Error, Scheme, decompose, denoise};

/// A small seeded normal generator (splitmix64 + Box-Muller), enough for test
/// inputs and independent of the library's simulator.
struct Normal(u64);

impl Normal {
    fn next_u(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self) -> f64 {
        let (u, v) = (self.next_u(), self.next_u());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn noise(n: usize, seed: u64, sd: f64) -> Vec<f64> {
    let mut g = Normal(seed);
    (0..n).map(|_| sd * g.next()).collect()
}

const SCHEMES: [Scheme; 4] = [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar];

fn cfg(s: Scheme) -> Config {
    let mut c = Config::default();
    c.denoise.scheme = s;
    c
}

/// Runs every scheme and `decompose` on `x`; asserts finite output of the right
/// length and exact-enough reconstruction. Returns the denoised series per scheme.
fn all_schemes_finite(name: &str, x: &[f64]) -> Vec<Vec<f64>> {
    let d = decompose(x, &Config::default().emd).unwrap_or_else(|e| panic!("{name}: {e}"));
    let rec = d.reconstruct();
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (a, b)) in rec.iter().zip(x).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE) || a == b,
            "{name}: reconstruction differs at {i}: {a} vs {b}"
        );
    }
    for imf in d.imfs.iter().chain(std::iter::once(&d.residue)) {
        assert!(imf.iter().all(|v| v.is_finite()), "{name}: non-finite IMF");
    }
    SCHEMES
        .iter()
        .map(|&s| {
            let r = denoise(x, 100.0, &cfg(s)).unwrap_or_else(|e| panic!("{name} {s:?}: {e}"));
            assert_eq!(r.denoised.len(), x.len(), "{name} {s:?}");
            if let Some(i) = r.denoised.iter().position(|v| !v.is_finite()) {
                panic!("{name} {s:?}: output {} at {i}", r.denoised[i]);
            }
            report_finite(name, s, &r.report);
            r.denoised
        })
        .collect()
}

/// The report's statistics are finite (serde_json would write NaN as null).
fn report_finite(name: &str, s: Scheme, r: &iemd_core::Report) {
    let mut vals: Vec<(&str, f64)> = Vec::new();
    vals.extend(r.bhattacharyya.iter().map(|&v| ("bhattacharyya", v)));
    vals.extend(r.acf_variance.iter().map(|&v| ("acf_variance", v)));
    vals.extend(r.noise_sigma.map(|v| ("noise_sigma", v)));
    vals.extend(r.drift_variance.map(|v| ("drift_variance", v)));
    vals.extend(
        r.candidates
            .iter()
            .filter_map(|c| c.cv_risk.map(|v| ("cv_risk", v))),
    );
    vals.extend(
        r.candidates
            .iter()
            .filter_map(|c| c.sure_risk.map(|v| ("sure_risk", v))),
    );
    if let Some(m) = &r.signal_model {
        vals.push(("signal_model.r", m.model.r));
        vals.push(("signal_model.sigma2", m.model.ar.sigma2));
        vals.extend(m.model.ar.phi.iter().map(|&v| ("signal_model.phi", v)));
    }
    for m in &r.models {
        vals.push(("models.least_squares.sigma2", m.least_squares.sigma2));
        vals.extend(
            m.least_squares
                .phi
                .iter()
                .map(|&v| ("models.least_squares.phi", v)),
        );
        vals.push(("models.yule_walker.sigma2", m.yule_walker.sigma2));
        if let Some(k) = &m.kalman {
            vals.push(("models.kalman.r", k.model.r));
        }
    }
    for (what, v) in vals {
        assert!(v.is_finite(), "{name} {s:?}: report {what} = {v}");
    }
}

#[test]
fn constant_signal_gives_the_constant() {
    let x = vec![3.25; 2000];
    for (s, y) in SCHEMES.iter().zip(all_schemes_finite("constant", &x)) {
        assert!(y.iter().all(|&v| v == 3.25), "{s:?}: {:?}", &y[..4]);
    }
    let d = decompose(&x, &Config::default().emd).unwrap();
    assert_eq!(d.n_imfs(), 0);
    let zeros = vec![0.0; 500];
    for y in all_schemes_finite("zeros", &zeros) {
        assert!(y.iter().all(|&v| v == 0.0));
    }
}

#[test]
fn huge_offset_with_small_noise() {
    // 1e6 deg/s mean, 1e-3 deg/s noise: the noise sits 30 bits below the mean.
    let x: Vec<f64> = noise(4000, 11, 1e-3).iter().map(|v| 1e6 + v).collect();
    for (s, y) in SCHEMES.iter().zip(all_schemes_finite("offset", &x)) {
        let err = y.iter().map(|v| (v - 1e6).abs()).fold(0.0, f64::max);
        assert!(err < 0.01, "{s:?}: max |y - 1e6| = {err}");
    }
}

#[test]
fn tiny_signals_keep_their_scale() {
    let t: Vec<f64> = (0..3000)
        .map(|i| (2.0 * std::f64::consts::PI * 0.5 * i as f64 / 100.0).sin())
        .collect();
    for scale in [1e-12, 1e-200] {
        let x: Vec<f64> = t
            .iter()
            .zip(noise(3000, 5, 0.1))
            .map(|(a, b)| scale * (a + b))
            .collect();
        for (s, y) in SCHEMES.iter().zip(all_schemes_finite("tiny", &x)) {
            let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(peak < 2.0 * scale, "{s:?} at {scale}: peak {peak}");
        }
    }
}

#[test]
fn subnormal_input() {
    // Every sample subnormal (below 2.2e-308): squares underflow to zero.
    let x: Vec<f64> = noise(1000, 7, 1.0).iter().map(|v| v * 1e-310).collect();
    assert!(x.iter().any(|v| v.is_subnormal()));
    all_schemes_finite("subnormal", &x);
    // A single subnormal spike on zeros.
    let mut x = vec![0.0; 400];
    x[200] = 5e-324;
    all_schemes_finite("subnormal spike", &x);
}

#[test]
fn huge_magnitudes_do_not_overflow() {
    all_schemes_finite("1e150", &noise(1000, 9, 1e150));
    // Beyond 1e154 squares overflow f64: the series stay finite (screening
    // statistics are scaled), the cross-validated risks, sums of squares in
    // the input's unit squared, may read inf.
    for sd in [1e200, 1e300] {
        let x = noise(1000, 9, sd);
        for s in SCHEMES {
            let r = denoise(&x, 100.0, &cfg(s)).unwrap();
            assert!(r.denoised.iter().all(|v| v.is_finite()), "{sd} {s:?}");
            assert!(r.report.bhattacharyya.iter().all(|v| v.is_finite()));
            assert!(r.report.acf_variance.iter().all(|v| v.is_finite()));
        }
    }
}

#[test]
fn shortest_input_and_orders_above_it() {
    // 64 samples is the denoiser's minimum; AR order 40 and a KDE grid of 4096
    // exceed what 64 samples can carry.
    let x = noise(64, 3, 1.0);
    all_schemes_finite("n=64", &x);
    for s in SCHEMES {
        let mut c = cfg(s);
        c.denoise.ar_max_order = 40;
        c.screen.kde_grid = 4096;
        let y = denoise(&x, 100.0, &c).unwrap().denoised;
        assert!(y.iter().all(|v| v.is_finite()), "{s:?}");
    }
    for n in [0usize, 1, 63] {
        let e = denoise(&vec![1.0; n], 100.0, &Config::default()).unwrap_err();
        if n == 0 {
            assert_eq!(e, Error::EmptyInput);
        } else {
            assert!(
                matches!(e, Error::TooShort { len, min: 64, .. } if len == n),
                "{e}"
            );
        }
    }
    // decompose accepts any non-empty length.
    for n in 1..8 {
        let d = decompose(&noise(n, 1, 1.0), &Config::default().emd).unwrap();
        assert_eq!(d.residue.len(), n);
    }
}

#[test]
fn imfs_that_never_meet_the_stop_rule_hit_the_cap() {
    // A tight Cauchy threshold on noise: the cap ends every sifting.
    let x = noise(3000, 21, 1.0);
    let mut c = Config::default();
    c.emd.stop = iemd_core::StopRule::Cauchy { sd: 1e-300 };
    c.emd.max_siftings = 7;
    let d = decompose(&x, &c.emd).unwrap();
    assert!(d.n_imfs() > 0);
    assert!(
        d.diagnostics
            .iter()
            .filter(|g| g.stop == iemd_core::SiftStop::Cap)
            .all(|g| g.siftings == 7)
    );
    assert!(
        d.diagnostics
            .iter()
            .any(|g| g.stop == iemd_core::SiftStop::Cap)
    );
    for s in SCHEMES {
        c.denoise.scheme = s;
        let y = denoise(&x, 100.0, &c).unwrap().denoised;
        assert!(y.iter().all(|v| v.is_finite()), "{s:?}");
    }
}

#[test]
fn singular_toeplitz_systems() {
    // A pure tone is exactly AR(2): its autocovariance Toeplitz matrix of
    // order 3 and up is singular, and its one IMF has (near) zero measurement
    // noise. A period-2 alternation is the extreme (rank one).
    let tone: Vec<f64> = (0..2048).map(|i| (0.3 * i as f64).sin()).collect();
    all_schemes_finite("tone", &tone);
    let alt: Vec<f64> = (0..1024)
        .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
        .collect();
    all_schemes_finite("alternating", &alt);
    let ramp: Vec<f64> = (0..1000).map(|i| i as f64 * 0.01).collect();
    for y in all_schemes_finite("ramp", &ramp) {
        let err = y
            .iter()
            .zip(&ramp)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 6.0, "ramp: {err}");
    }
    // AR fits on the singular systems: a model or nothing, never NaN.
    for x in [&tone, &alt, &ramp] {
        for m in iemd_core::model::yule_walker(x, 8) {
            assert!(m.phi.iter().all(|v| v.is_finite()) && m.sigma2.is_finite());
        }
        for (_, m) in iemd_core::model::least_squares(x, 8).0 {
            assert!(m.phi.iter().all(|v| v.is_finite()) && m.sigma2.is_finite());
        }
    }
}

#[test]
fn a_step_and_sparse_spikes() {
    let mut x = vec![0.0; 1500];
    x[750..].iter_mut().for_each(|v| *v = 10.0);
    all_schemes_finite("step", &x);
    let mut x = vec![0.0; 1500];
    for i in (0..1500).step_by(301) {
        x[i] = 1.0;
    }
    all_schemes_finite("spikes", &x);
}

#[test]
fn zero_imfs_and_a_zero_mixed_imf() {
    // A signal whose mixed IMFs can vanish: a long exact zero stretch between
    // two bursts gives IMFs that are zero on most of their support; one with
    // zero variance reaches the AR fit and the Kalman step.
    let mut x = vec![0.0; 4096];
    for (i, v) in noise(500, 13, 1.0).into_iter().enumerate() {
        x[i] = v;
        x[4095 - i] = -v;
    }
    all_schemes_finite("bursts", &x);
    let mut c = Config::default();
    c.denoise.scheme = Scheme::Paper;
    let r = denoise(&x, 100.0, &c).unwrap();
    for m in &r.report.models {
        assert!(m.least_squares.sigma2.is_finite());
        assert!(m.least_squares.phi.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn non_finite_input_is_named() {
    let mut x = noise(200, 1, 1.0);
    x[17] = f64::NAN;
    x[40] = f64::INFINITY;
    for s in SCHEMES {
        let e = denoise(&x, 100.0, &cfg(s)).unwrap_err();
        assert_eq!(e.to_string(), "non-finite value NaN at index 17");
    }
    let mut y = noise(200, 2, 1.0);
    y[3] = f64::NEG_INFINITY;
    let ok = noise(200, 3, 1.0);
    let e = iemd_core::denoise_axes(&[&ok, &y], 100.0, &Config::default()).unwrap_err();
    assert_eq!(e.to_string(), "non-finite value -inf at index 3 of axis 1");
    let e = decompose(&x, &Config::default().emd).unwrap_err();
    assert!(matches!(e, Error::NonFinite { index: 17, .. }));
}

#[test]
fn bad_sampling_rates() {
    let x = noise(200, 1, 1.0);
    for fs in [0.0, -100.0, f64::NAN, f64::INFINITY] {
        let e = denoise(&x, fs, &Config::default()).unwrap_err();
        assert!(matches!(e, Error::SampleRate(_)), "{fs}: {e}");
    }
    // A huge but finite rate is accepted (it only scales reported times).
    let y = denoise(&x, 1e300, &Config::default()).unwrap().denoised;
    assert!(y.iter().all(|v| v.is_finite()));
}

#[test]
fn short_gaps_are_filled_when_allowed_and_reported() {
    let clean: Vec<f64> = (0..3000)
        .map(|i| 5.0 * (2.0 * std::f64::consts::PI * 0.5 * i as f64 / 100.0).sin())
        .zip(noise(3000, 31, 0.2))
        .map(|(a, b)| a + b)
        .collect();
    let mut x = clean.clone();
    x[0] = f64::NAN;
    x[1000..1003].iter_mut().for_each(|v| *v = f64::NAN);
    x[2999] = f64::INFINITY;
    // Default: refused, naming the first bad sample.
    let e = denoise(&x, 100.0, &Config::default()).unwrap_err();
    assert!(matches!(e, Error::NonFinite { index: 0, axis: None, value } if value.is_nan()));
    let mut c = Config::default();
    c.denoise.fill_gaps = Some(3);
    assert!(
        denoise(&clean, 100.0, &c)
            .unwrap()
            .report
            .gaps_filled
            .is_empty()
    );
    for s in SCHEMES {
        c.denoise.scheme = s;
        let r = denoise(&x, 100.0, &c).unwrap();
        assert!(r.denoised.iter().all(|v| v.is_finite()), "{s:?}");
        let g: Vec<(usize, usize)> = r
            .report
            .gaps_filled
            .iter()
            .map(|g| (g.start, g.len))
            .collect();
        assert_eq!(g, vec![(0, 1), (1000, 3), (2999, 1)]);
    }
    // One gap too long: the error names it, and the axis in the multi-axis form.
    c.denoise.fill_gaps = Some(2);
    c.denoise.scheme = Scheme::Iemd;
    let e = denoise(&x, 100.0, &c).unwrap_err();
    assert_eq!(
        e,
        Error::Gap {
            start: 1000,
            len: 3,
            axis: None,
            max: 2
        }
    );
    let e = iemd_core::denoise_axes(&[&clean, &x], 100.0, &c).unwrap_err();
    assert_eq!(
        e.to_string(),
        "a gap of 3 non-finite samples at index 1000 of axis 1 is longer than denoise.fill_gaps = 2"
    );
    c.denoise.fill_gaps = Some(3);
    let r = iemd_core::denoise_axes(&[&clean, &x], 100.0, &c).unwrap();
    assert!(r[0].report.gaps_filled.is_empty());
    assert_eq!(r[1].report.gaps_filled.len(), 3);
    // A record of nothing but gaps has nothing to interpolate from.
    let e = denoise(&[f64::NAN; 100], 100.0, &c).unwrap_err();
    assert!(matches!(e, Error::NonFinite { index: 0, .. }), "{e}");
}
