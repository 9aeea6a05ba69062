use super::*;
use crate::model;
use crate::noise_model::NoiseModel;
use crate::simulate::Gaussian;
use std::f64::consts::PI;

fn noise(n: usize, seed: u64, sd: f64) -> Vec<f64> {
    let mut g = Gaussian::new(seed, 0, 0);
    (0..n).map(|_| sd * g.next()).collect()
}

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt()
}

/// `f` of the blind candidates' inputs for `x` at `fs`: its decomposition,
/// calibration and white levels, as the choice reads them.
fn with_blind_inputs<R>(
    x: &[f64],
    fs: f64,
    cfg: &Config,
    f: impl FnOnce(&choice::Inputs) -> R,
) -> R {
    let d = decompose_stored(x, &cfg.emd, usize::MAX).unwrap();
    let (cal, levels) = record_levels(x, &d, cfg, None, fs).unwrap();
    f(&choice::Inputs {
        x,
        fs,
        d: &d,
        cal: &cal,
        levels: &levels,
        model: None,
        ar: None,
    })
}

fn with_scheme(s: Scheme) -> Config {
    let mut c = Config::default();
    c.denoise.scheme = s;
    c
}

#[test]
fn every_scheme_denoises_a_swing() {
    let fs = 100.0;
    let n = 12000;
    let truth: Vec<f64> = (0..n)
        .map(|i| 8.0 * (2.0 * PI * 0.4 * i as f64 / fs).sin())
        .collect();
    let x: Vec<f64> = truth
        .iter()
        .zip(noise(n, 1, 0.45))
        .map(|(a, b)| a + b)
        .collect();
    let raw = rmse(&x, &truth);
    for s in [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar] {
        let d = denoise(&x, fs, &with_scheme(s)).unwrap();
        assert_eq!(d.denoised.len(), n);
        assert!(d.denoised.iter().all(|v| v.is_finite()));
        let e = rmse(&d.denoised, &truth);
        // The literal paper scheme stays as the paper describes it, whatever it
        // scores: with Cauchy sifting its screening removes the swing.
        if s != Scheme::Paper {
            assert!(e < raw, "{s:?}: rmse {e} vs raw {raw}");
        }
        assert_eq!(d.report.classes.len(), d.imfs.len());
    }
    let d = denoise(&x, fs, &Config::default()).unwrap();
    assert_eq!(d.report.candidates.len(), choice::candidates(false).len());
    assert!(d.report.chosen.is_some());
    assert!(rmse(&d.denoised, &truth) < 0.5 * raw);
}

#[test]
fn iemd_keeps_a_swept_sine() {
    // 0.01-5 Hz sweep over 60 s at 100 Hz in 0.3 deg/s noise.
    let fs = 100.0;
    let n = 6000;
    let (f0, f1, dur) = (0.01, 5.0, n as f64 / fs);
    let truth: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            10.0 * (2.0 * PI * (f0 * t + 0.5 * (f1 - f0) / dur * t * t)).sin()
        })
        .collect();
    let x: Vec<f64> = truth
        .iter()
        .zip(noise(n, 2, 0.3))
        .map(|(a, b)| a + b)
        .collect();
    let d = denoise(&x, fs, &Config::default()).unwrap();
    // The IMF with most energy is never classed as noise, and the output is
    // closer to the truth than the input.
    let energy: Vec<f64> = d
        .imfs
        .iter()
        .map(|v| v.iter().map(|a| a * a).sum())
        .collect();
    let top = (0..energy.len())
        .max_by(|&a, &b| energy[a].total_cmp(&energy[b]))
        .unwrap();
    assert_ne!(
        d.report.classes[top],
        Class::Noise,
        "{:?} chosen {:?}",
        d.report.classes,
        d.report.chosen
    );
    assert!(rmse(&d.denoised, &truth) < rmse(&x, &truth));
    let kept: f64 = d
        .denoised
        .iter()
        .zip(&truth)
        .map(|(a, b)| a * b)
        .sum::<f64>()
        / truth.iter().map(|b| b * b).sum::<f64>();
    assert!(kept > 0.95, "sweep kept {kept}");
}

#[test]
fn paper_screening_orders_noise_mixed_signal() {
    // White noise plus a slow, strong oscillation: the first IMFs are noise,
    // the slow one is signal, j <= k.
    let fs = 100.0;
    let n = 30000;
    let x: Vec<f64> = noise(n, 3, 0.5)
        .iter()
        .enumerate()
        .map(|(i, e)| e + 5.0 * (2.0 * PI * 0.05 * i as f64 / fs).sin())
        .collect();
    let d = denoise(&x, fs, &with_scheme(Scheme::Paper)).unwrap();
    let s = &d.report;
    assert!(s.j >= 1 && s.j <= s.k.max(s.j), "j {} k {}", s.j, s.k);
    assert_eq!(d.report.classes[0], Class::Noise);
    assert_eq!(*d.report.classes.last().unwrap(), Class::Signal);
    assert!(s.acf_variance[0] < 0.01, "{:?}", s.acf_variance);
    assert_eq!(d.report.models.len(), s.k.saturating_sub(s.j));
    for m in &d.report.models {
        assert!(m.least_squares.order() >= 1 && m.least_squares.order() <= 10);
    }
}

#[test]
fn axes_match_single_calls_and_errors_are_clear() {
    let axes: Vec<Vec<f64>> = (0..2).map(|s| noise(3000, 10 + s, 1.0)).collect();
    let refs: Vec<&[f64]> = axes.iter().map(|v| v.as_slice()).collect();
    let multi = denoise_axes(&refs, 100.0, &Config::default()).unwrap();
    for (x, d) in axes.iter().zip(&multi) {
        assert_eq!(&denoise(x, 100.0, &Config::default()).unwrap(), d);
    }
    assert!(matches!(
        denoise(&[1.0; 10], 100.0, &Config::default()),
        Err(Error::TooShort { .. })
    ));
    assert!(matches!(
        denoise(&axes[0], 0.0, &Config::default()),
        Err(Error::SampleRate(_))
    ));
    let mut bad = axes[0].clone();
    bad[7] = f64::INFINITY;
    assert!(matches!(
        denoise(&bad, 100.0, &Config::default()),
        Err(Error::NonFinite { index: 7, .. })
    ));
}

#[test]
fn constant_and_tiny_inputs_stay_finite() {
    for x in [
        vec![3.0; 500],
        vec![1e-12; 500],
        (0..500).map(|i| 1e6 + 1e-3 * (i as f64).sin()).collect(),
    ] {
        for s in [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar] {
            let d = denoise(&x, 100.0, &with_scheme(s)).unwrap();
            assert!(d.denoised.iter().all(|v| v.is_finite()), "{s:?}");
        }
    }
}

#[test]
fn half_sample_shift_of_a_smooth_signal() {
    // 512 samples, and 509 (2 x 509 is not 5-smooth: the series is extended
    // to 512 samples by its mirror image first).
    for m in [512, 509] {
        let f =
            |t: f64| (2.0 * PI * 3.0 * t / 512.0).sin() + 0.5 * (2.0 * PI * 7.0 * t / 512.0).cos();
        let v: Vec<f64> = (0..m).map(|i| f(i as f64)).collect();
        let s = fractional_shift(&v, 0.5, m - 1, &crate::fft::Plans::new());
        assert_eq!(s.len(), m - 1);
        // Away from the ends the band-limited shift is accurate.
        for i in 20..m - 20 {
            assert!(
                (s[i] - f(i as f64 + 0.5)).abs() < 1e-2,
                "m {m}, i {i}: {} vs {}",
                s[i],
                f(i as f64 + 0.5)
            );
        }
    }
}

#[test]
fn low_memory_way_gives_the_same_bits() {
    // A swing and a still record, each above a lowered `low_memory_above`: the
    // IMFs but IMF_1 go to a temporary file and everything runs serially, and
    // every scheme's output, report and (read back) IMFs are those of the
    // in-memory way. 5,999 samples: 2n is not 5-smooth, so the gates and the
    // shifts run on the extended record (`spectral::extended_len`) in both ways.
    let fs = 100.0;
    let n = 5999;
    assert!(spectral::extended_len(n) > n);
    let swing: Vec<f64> = (0..n)
        .map(|i| 8.0 * (2.0 * PI * 0.4 * i as f64 / fs).sin())
        .zip(noise(n, 3, 0.45))
        .map(|(a, b)| a + b)
        .collect();
    let still = noise(n, 4, 0.3);
    for x in [&swing, &still] {
        for s in [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar] {
            let cfg = with_scheme(s);
            let mut lean = cfg.clone();
            lean.denoise.low_memory_above = 1000;
            assert!(low_memory(n, &lean) && !low_memory(n, &cfg));
            let a = denoise(x, fs, &cfg).unwrap();
            let b = denoise(x, fs, &lean).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.denoised), bits(&b.denoised), "{s:?}");
            assert_eq!(a, b, "{s:?}");
            assert!(a.imfs.len() > 3);
            let c = denoise_with(x, fs, &lean, false).unwrap();
            assert_eq!(bits(&c.denoised), bits(&a.denoised), "{s:?}");
            assert!(c.imfs.is_empty() && c.residue.is_empty());
            assert_eq!(c.report, a.report);
        }
    }
}

/// 3dm-10a-like sensor noise (white 0.3 deg/s per sample at 100 Hz plus its
/// simulated bias instability) on `truth`.
fn sensor(truth: &[f64], seed: u64) -> Vec<f64> {
    use crate::simulate::{Profile, Simulation, simulate};
    let fs = 100.0;
    let sim = Simulation::from_preset(
        Profile::named("static").unwrap(),
        "3dm-10a",
        fs,
        truth.len() as f64 / fs,
        1,
        seed,
    )
    .unwrap();
    let out = simulate(&sim).unwrap();
    truth
        .iter()
        .zip(out.gyro[0].iter().zip(&out.truth_gyro[0]))
        .map(|(m, (g, t))| m + g - t)
        .collect()
}

fn model_3dm() -> NoiseModel {
    NoiseModel {
        n_deg_per_sqrt_h: 1.8,
        b_deg_per_h: 108.0,
        k_deg_per_h_1p5: 0.0,
        lines: Vec::new(),
    }
}

fn with_model(m: NoiseModel) -> Config {
    let mut c = Config::default();
    c.denoise.noise = Some(vec![m]);
    c
}

/// Motion the old still-record shortcut flattened: rate steps, a slow ramp up
/// and down, short bursts in a still record.
fn moving_records(n: usize) -> Vec<(&'static str, Vec<f64>)> {
    let fs = 100.0;
    let steps: Vec<f64> = (0..n)
        .map(|i| [0.0, 20.0, -15.0, 5.0, 30.0][(i / 2500) % 5])
        .collect();
    let ramp: Vec<f64> = (0..n)
        .map(|i| {
            let u = i as f64 / n as f64;
            30.0 * (1.0 - (2.0 * u - 1.0).abs())
        })
        .collect();
    let bursts: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            [40.0, 90.0, 130.0]
                .iter()
                .map(|&c: &f64| {
                    if (t - c).abs() < 1.5 {
                        30.0 * (2.0 * PI * 2.0 * (t - c)).sin()
                            * (0.5 + 0.5 * (PI * (t - c) / 1.5).cos())
                    } else {
                        0.0
                    }
                })
                .sum::<f64>()
        })
        .collect();
    vec![("steps", steps), ("ramp", ramp), ("bursts", bursts)]
}

#[test]
fn steps_ramps_and_bursts_never_come_out_constant() {
    let n = 15_000;
    for (name, truth) in moving_records(n) {
        let x = sensor(&truth, 11);
        let raw = rmse(&x, &truth);
        for (how, cfg) in [
            ("blind", Config::default()),
            ("model", with_model(model_3dm())),
        ] {
            let d = denoise(&x, 100.0, &cfg).unwrap();
            let e = rmse(&d.denoised, &truth);
            assert!(e < raw, "{name} {how}: rmse {e} vs raw {raw}");
            assert_ne!(d.report.chosen.as_deref(), Some("mean"), "{name} {how}");
            let spread = rmse(&d.denoised, &vec![model::mean(&d.denoised); n]);
            let motion = rmse(&truth, &vec![model::mean(&truth); n]);
            assert!(
                spread > 0.8 * motion,
                "{name} {how}: output spread {spread}, motion {motion}"
            );
        }
    }
}

#[test]
fn with_a_noise_model_a_still_record_comes_out_near_constant() {
    // The same decision as everywhere: the drift-rejecting candidates win
    // within the drift allowance; blind, the record's wander is kept.
    let n = 30_000;
    let x = sensor(&vec![0.0; n], 5);
    let d = denoise(&x, 100.0, &with_model(model_3dm())).unwrap();
    let chosen = d.report.chosen.clone().unwrap();
    assert!(
        chosen == "mean" || chosen.ends_with("@noise_model"),
        "{chosen}"
    );
    assert!(d.report.drift_variance.unwrap() > 0.0);
    let level = d.report.noise_level.as_ref().map(|l| l.source);
    assert!(chosen == "mean" || level == Some(Source::NoiseModel));
    let m = model::mean(&d.denoised);
    let wander = rmse(&d.denoised, &vec![m; n]);
    assert!(wander < 0.03, "wander {wander}");
    let blind = denoise(&x, 100.0, &Config::default()).unwrap();
    assert!(blind.report.drift_variance.is_none());
    assert!(rmse(&blind.denoised, &vec![m; n]) > wander);
}

#[test]
fn the_rule_ranks_by_cross_validation_within_the_band_of_stein_risks() {
    use choice::{Cand, Kind, Risks, decide};
    let c = |kind, source| Cand { kind, source };
    let cands = [
        c(Kind::Stft(256), Source::StillWindows),
        c(Kind::Spectral(2), Source::StillWindows),
        c(Kind::Spectral(16), Source::StillWindows),
        c(Kind::Raw, Source::Imf1Median),
    ];
    let rule = |sure: &[Option<f64>], ok: &[bool], cv: &[f64]| {
        decide(
            &cands,
            &Risks {
                sure,
                ok,
                cv,
                blocks: None,
                outputs: None,
                linear_band: false,
            },
            1.0,
            200,
            None,
            0.0,
        )
    };
    // sigma = 1, n = 200: the band is 4 sqrt(2 / 200) = 0.4 wide.
    let cv = [1.5, 1.3, 1.4, 1.1];
    let sure = [Some(0.2), Some(0.5), Some(0.61), Some(1.0)];
    let ok = [true; 4];
    // 0 and 1 are within 0.4 of the least (0.2); 1 has the lesser CV risk.
    assert_eq!(rule(&sure, &ok, &cv), Some(1));
    // Outside the band the CV risk does not count, however low (2, 3).
    let sure2 = [Some(0.2), Some(0.7), Some(0.61), Some(1.0)];
    assert_eq!(rule(&sure2, &ok, &cv), Some(0));
    // The guard removes a candidate; none left -> None (raw).
    assert_eq!(rule(&sure, &[false, false, true, true], &cv), None);
    // Never a candidate whose Stein risk exceeds raw's (sigma^2), even in the band.
    assert_eq!(rule(&[Some(0.9), Some(1.1), None, None], &ok, &cv), Some(0));
    // A NaN cross-validated risk never wins.
    assert_eq!(rule(&sure, &ok, &[1.5, f64::NAN, 1.4, 1.1]), Some(0));
}

#[test]
fn with_a_model_drift_rejection_wins_only_within_twice_d_on_both_risks() {
    use choice::{Cand, Kind, Risks, decide};
    let c = |kind, source| Cand { kind, source };
    let cands = [
        c(Kind::Stft(256), Source::NoiseModelWhite),
        c(Kind::Spectral(2), Source::NoiseModel),
        c(Kind::Mean, Source::Imf1Median),
        c(Kind::Raw, Source::Imf1Median),
    ];
    let cv = [1.0, 1.3, 1.2, 2.0];
    let sure = [Some(0.10), Some(0.25), Some(0.15), Some(1.0)];
    let ok = [true; 4];
    let rule = |d: Option<f64>, sure: &[Option<f64>]| {
        decide(
            &cands,
            &Risks {
                sure,
                ok: &ok,
                cv: &cv,
                blocks: None,
                outputs: None,
                linear_band: false,
            },
            1.0,
            200,
            d,
            0.0,
        )
    };
    // No allowance (blind, or D = 0): the band's least CV risk, even against a constant.
    assert_eq!(rule(None, &sure), Some(0));
    assert_eq!(rule(Some(0.0), &sure), Some(0));
    // Within 2 D of the chosen on both risks: the drift-rejecting candidate of
    // least CV risk (mean: CV 1.2 vs 1.0, Stein 0.15 vs 0.10).
    assert_eq!(rule(Some(0.1), &sure), Some(2));
    assert_eq!(rule(Some(0.099), &sure), Some(0));
    // Its Stein risk too far above (0.35 vs 0.10 with 2 D = 0.2): not taken.
    let far = [Some(0.10), Some(0.25), Some(0.35), Some(1.0)];
    assert_eq!(rule(Some(0.1), &far), Some(0));
}

#[test]
fn with_lines_a_gate_gives_way_to_its_counterpart_within_twice_their_variance() {
    use choice::{Cand, Kind, Risks, decide};
    let c = |kind, source| Cand { kind, source };
    let cands = [
        c(Kind::Stft(1024), Source::NoiseModelWhite),
        c(Kind::Stft(1024), Source::NoiseModel),
        c(Kind::ArRts, Source::Imf1Median),
        c(Kind::Raw, Source::Imf1Median),
    ];
    let ok = [true; 4];
    let rule = |cv: &[f64], lines: f64| {
        let sure = [Some(0.10), Some(0.11), Some(0.12), Some(1.0)];
        decide(
            &cands,
            &Risks {
                sure: &sure,
                ok: &ok,
                cv,
                blocks: None,
                outputs: None,
                linear_band: false,
            },
            1.0,
            200,
            Some(1e-6),
            lines,
        )
    };
    // The white-level gate (follows the lines) has the least risks; its
    // counterpart's exceed them by 0.01: within 2 L for L = 0.005.
    let cv = [1.0, 1.01, 1.05, 2.0];
    assert_eq!(rule(&cv, 0.0), Some(0));
    assert_eq!(rule(&cv, 0.005), Some(1));
    assert_eq!(rule(&cv, 0.0049), Some(0));
    // Not a gate at the white level (ar_rts, which has no counterpart): kept.
    let cv_ar = [1.05, 1.01, 1.0, 2.0];
    let sure_ar = [Some(0.12), Some(0.11), Some(0.10), Some(1.0)];
    let with_ar = decide(
        &cands,
        &Risks {
            sure: &sure_ar,
            ok: &ok,
            cv: &cv_ar,
            blocks: None,
            outputs: None,
            linear_band: false,
        },
        1.0,
        200,
        Some(1e-6),
        1.0,
    );
    assert_eq!(with_ar, Some(2));
}

#[test]
fn a_cross_validation_tie_goes_to_a_significantly_lower_stein_risk() {
    use choice::{CV_BLOCKS, Cand, Kind, MIN_BLOCK, MIN_GROUPS, Risks, decide};
    let c = |kind, source| Cand { kind, source };
    let cands = [
        c(Kind::Stft(1024), Source::StillWindows),
        c(Kind::ArRts, Source::Imf1Median),
        c(Kind::Raw, Source::Imf1Median),
    ];
    let n = 2 * CV_BLOCKS * MIN_BLOCK;
    let ok = [true; 3];
    // Block shares with a given total and a given scatter of the paired
    // difference against candidate 0 (alternating +-spread about the mean).
    let blocks = |total: f64, spread: f64| -> [f64; CV_BLOCKS] {
        std::array::from_fn(|k| {
            total / CV_BLOCKS as f64 + if k % 2 == 0 { spread } else { -spread }
        })
    };
    // Paired SE of alternating +-s over 32 blocks: sqrt(32 * 32 s^2 / 31).
    let se = |s: f64| (CV_BLOCKS as f64 * CV_BLOCKS as f64 * s * s / (CV_BLOCKS - 1) as f64).sqrt();
    let spread = 1e-4;
    let rule = |cv1: f64, sure1: f64, n: usize, with_blocks: bool| {
        let cv = [1.0, cv1, 2.0];
        let cvb = [blocks(1.0, 0.0), blocks(cv1, spread), blocks(2.0, 0.0)];
        let sure = [Some(0.010), Some(sure1), Some(1.0)];
        let sb = [
            blocks(0.5, 0.0),
            blocks(0.5 - (0.010 - sure1), spread),
            blocks(0.9, 0.0),
        ];
        let risks = Risks {
            sure: &sure,
            ok: &ok,
            cv: &cv,
            blocks: with_blocks.then_some((&cvb[..], &sb[..])),
            outputs: None,
            linear_band: false,
        };
        decide(&cands, &risks, 1.0, n, None, 0.0)
    };
    let (tie, apart) = (1.0 + 0.9 * se(spread), 1.0 + 1.1 * se(spread));
    let (far, near) = (0.010 - 2.1 * se(spread), 0.010 - 1.9 * se(spread));
    // Within one SE on the cross-validation, more than two lower on Stein's: 1.
    assert_eq!(rule(tie, far, n, true), Some(1));
    // Stein's lower, but not by two SE: the cross-validation's choice stays.
    assert_eq!(rule(tie, near, n, true), Some(0));
    // The cross-validation tells them apart: its choice stays.
    assert_eq!(rule(apart, far, n, true), Some(0));
    // Too short a record for MIN_GROUPS runs of blocks: the plain rule.
    assert_eq!(
        rule(tie, far, 2 * MIN_GROUPS * MIN_BLOCK - 1, true),
        Some(0)
    );
    // Without block shares: the plain rule.
    assert_eq!(rule(tie, far, n, false), Some(0));
}

#[test]
fn where_the_halves_miss_the_motion_the_band_ranks_by_stein_risk() {
    use choice::{CV_EXCESS, Cand, Kind, Risks, decide};
    let c = |kind, source| Cand { kind, source };
    let cands = [
        c(Kind::IntervalThreshold, Source::StillWindows),
        c(Kind::Wavelet, Source::StillWindows),
        c(Kind::Stft(64), Source::StillWindows),
        c(Kind::Raw, Source::Imf1Median),
    ];
    let sure = [Some(0.05), Some(0.10), Some(0.12), Some(1.0)];
    let ok = [true; 4];
    // sigma = 2 (sigma^2 = 4), n = 200: too short for the tie rule.
    let rule = |cv0: f64| {
        let cv = [cv0, cv0 + 0.2, cv0 + 0.1, f64::NAN];
        let risks = Risks {
            sure: &sure,
            ok: &ok,
            cv: &cv,
            blocks: None,
            outputs: None,
            linear_band: false,
        };
        decide(&cands, &risks, 2.0, 200, None, 0.0)
    };
    let at = |excess: f64| 4.0 + 0.05 + excess * 4.0;
    // The least cross-validated risk (interval thresholding) within
    // CV_EXCESS sigma^2 of sigma^2 plus its Stein risk: it stays.
    assert_eq!(rule(at(CV_EXCESS - 0.01)), Some(0));
    // Beyond it: the least Stein risk among the candidates that set the band
    // (the wavelet; interval thresholding's lower one does not count).
    assert_eq!(rule(at(CV_EXCESS + 0.01)), Some(1));
}

#[test]
fn on_a_short_record_a_tie_goes_by_the_noises_error_to_a_band_setter() {
    use choice::{CV_BLOCKS, Cand, Kind, Risks, decide, difference_se};
    let c = |kind, source| Cand { kind, source };
    let cands = [
        c(Kind::Stft(1024), Source::StillWindows),
        c(Kind::ArRts, Source::Imf1Median),
        c(Kind::IntervalThreshold, Source::StillWindows),
        c(Kind::Raw, Source::Imf1Median),
    ];
    // 1,024 samples: 8 runs of 4 blocks. Outputs 0 and 1 differ by 0.1
    // everywhere: the noise's standard error of their Stein risks'
    // difference is 2 sigma 0.1 sqrt(n) / n.
    let n = 1024;
    let y0 = vec![0.0; n];
    let y1 = vec![0.1; n];
    let y2 = vec![0.2; n];
    let se = difference_se(&y1, &y0, 1.0);
    assert!((se - 2.0 * 0.1 / (n as f64).sqrt()).abs() < 1e-15);
    let flat =
        |total: f64| -> [f64; CV_BLOCKS] { std::array::from_fn(|_| total / CV_BLOCKS as f64) };
    // The block shares of the Stein risks scatter a lot (a turn in one run):
    // by them no difference would be significant.
    let bumpy = |total: f64| -> [f64; CV_BLOCKS] {
        std::array::from_fn(|k| if k < 4 { total / 4.0 } else { 0.0 })
    };
    let ok = [true; 4];
    let outputs = [Some(&y0[..]), Some(&y1[..]), Some(&y2[..]), None];
    let rule = |sure1: f64, sure2: f64, with_outputs: bool| {
        let cv = [1.0, 1.0, 1.0, f64::NAN];
        let cvb = [flat(1.0), flat(1.0), flat(1.0), flat(2.0)];
        let sure = [Some(0.05), Some(sure1), Some(sure2), Some(1.0)];
        let sb = [bumpy(0.05), bumpy(0.02), bumpy(0.01), bumpy(1.0)];
        let risks = Risks {
            sure: &sure,
            ok: &ok,
            cv: &cv,
            blocks: Some((&cvb[..], &sb[..])),
            outputs: with_outputs.then_some(&outputs[..]),
            linear_band: false,
        };
        decide(&cands, &risks, 1.0, n, None, 0.0)
    };
    // Lower by more than 2 noise errors: taken; by less: not.
    assert_eq!(rule(0.05 - 2.1 * se, 0.9, true), Some(1));
    assert_eq!(rule(0.05 - 1.9 * se, 0.9, true), Some(0));
    // By the blocks' scatter alone the same difference is not significant.
    assert_eq!(rule(0.05 - 2.1 * se, 0.9, false), Some(0));
    // A hard decision's lower Stein risk does not take over a short record.
    assert_eq!(rule(0.9, 0.0, true), Some(0));
}

#[test]
fn paired_standard_error_is_that_of_the_block_differences() {
    use choice::{CV_BLOCKS, paired_se};
    let a: [f64; CV_BLOCKS] = std::array::from_fn(|k| ((k * 7919) % 13) as f64 * 0.1);
    let b: [f64; CV_BLOCKS] = std::array::from_fn(|k| ((k * 104729) % 11) as f64 * 0.05);
    let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
    let m = d.iter().sum::<f64>() / d.len() as f64;
    let var = d.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (d.len() - 1) as f64;
    let expect = (d.len() as f64 * var).sqrt();
    assert!((paired_se(&a, &b, CV_BLOCKS) - expect).abs() < 1e-12 * expect);
    // Shared noise cancels: a constant offset between the two has no scatter.
    let shifted: [f64; CV_BLOCKS] = std::array::from_fn(|k| a[k] + 0.3);
    assert!(paired_se(&a, &shifted, CV_BLOCKS) < 1e-12);
}

#[test]
fn stein_risks_track_the_true_error_of_the_smooth_candidates() {
    // A tone plus a slow swing in white noise: for the candidates whose
    // decisions barely move with the noise (raw, mean, gates, the AR
    // smoother) and for the wavelet (whose divergence counts its pilot), the
    // Stein estimate at the true level matches the error
    // against the truth within a few of its standard errors plus 15%.
    let fs = 100.0;
    let n = 20000;
    let sd = 0.3;
    let truth: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            4.0 * (2.0 * PI * 0.3 * t).sin() + 1.5 * (2.0 * PI * 3.1 * t).sin()
        })
        .collect();
    let x: Vec<f64> = truth
        .iter()
        .zip(noise(n, 21, sd))
        .map(|(a, b)| a + b)
        .collect();
    let cfg = Config::default();
    let outs = candidate_outputs(&x, fs, &cfg).unwrap();
    with_blind_inputs(&x, fs, &cfg, |inp| {
        let plans = crate::fft::Plans::new();
        let se = sd * sd * (2.0 / n as f64).sqrt();
        let mut checked = 0;
        for cand in choice::candidates(false) {
            let name = cand.name();
            if !(name.starts_with("spectral")
                || name.starts_with("stft")
                || name.starts_with("wavelet")
                || name == "ar_rts"
                || name == "raw"
                || name == "mean")
            {
                continue;
            }
            let r = choice::apply(cand, inp, &cfg, &plans).unwrap();
            let y = &outs.iter().find(|(k, _, _)| *k == name).unwrap().1;
            assert_eq!(
                &r.y, y,
                "{name}: candidate_outputs applies the same candidate"
            );
            let est = choice::sure(choice::removed_blocks(&x, &r.y).iter().sum(), r.df, sd, n);
            let truth_mse = rmse(&r.y, &truth).powi(2);
            assert!(
                (est - truth_mse).abs() <= 4.0 * se + 0.15 * truth_mse,
                "{name}: Stein {est} vs true {truth_mse} (df {})",
                r.df
            );
            checked += 1;
        }
        assert_eq!(checked, 2 * 2 + 2 * 3 + 1 + 3);
    });
}

#[test]
fn a_model_the_record_contradicts_is_an_error() {
    let n = 6000;
    let x = sensor(&vec![0.0; n], 2);
    let loud = NoiseModel {
        n_deg_per_sqrt_h: 18.0,
        ..model_3dm()
    };
    let e = denoise(&x, 100.0, &with_model(loud))
        .unwrap_err()
        .to_string();
    assert!(e.contains("more than twice"), "{e}");
    let quiet = NoiseModel {
        n_deg_per_sqrt_h: 0.05,
        ..model_3dm()
    };
    let e = denoise(&x, 100.0, &with_model(quiet))
        .unwrap_err()
        .to_string();
    assert!(e.contains("twentieth"), "{e}");
    // A sensor that low-passes its output on chip (15 Hz at 100 Hz) has lost
    // noise in IMF_1's band only: the model of its band's white noise, as the
    // Allan fit gives it, is its own and passes; ten times it does not.
    let low = crate::allan::tests::low_pass(&x, 15.0, 100.0);
    let own = crate::allan::noise_coefficients(&low, 100.0, &crate::allan::TauSet::Octave)
        .unwrap()
        .coefficients;
    let n_own = own.n_deg_per_sqrt_h.unwrap();
    assert!(n_own > 1.6 && n_own < 2.0, "N {n_own}");
    let sigma_imf1 = denoise(&low, 100.0, &Config::default())
        .unwrap()
        .report
        .noise_estimates
        .unwrap()
        .imf1_median;
    assert!(
        n_own / 60.0 * 10.0 > 2.0 * sigma_imf1,
        "IMF_1 alone would refuse the model: N {n_own}, sigma {sigma_imf1}"
    );
    let fitted = NoiseModel {
        n_deg_per_sqrt_h: n_own,
        ..model_3dm()
    };
    assert!(denoise(&low, 100.0, &with_model(fitted)).is_ok());
    let loud = NoiseModel {
        n_deg_per_sqrt_h: 10.0 * n_own,
        ..model_3dm()
    };
    let e = denoise(&low, 100.0, &with_model(loud))
        .unwrap_err()
        .to_string();
    assert!(e.contains("more than twice"), "{e}");
    let mut three = Config::default();
    three.denoise.noise = Some(vec![model_3dm(); 3]);
    assert!(denoise(&x, 100.0, &three).is_err());
    let axes = [&x[..], &x[..], &x[..]];
    assert_eq!(denoise_axes(&axes, 100.0, &three).unwrap().len(), 3);
}

#[test]
fn every_candidate_is_deterministic_across_thread_counts() {
    let n = 8000;
    let truth: Vec<f64> = (0..n)
        .map(|i| 8.0 * (2.0 * PI * 0.4 * i as f64 / 100.0).sin())
        .collect();
    let x = sensor(&truth, 3);
    let run = |threads: usize, cfg: &Config| {
        crate::parallel::in_pool(threads, || denoise(&x, 100.0, cfg).unwrap())
    };
    for cfg in [Config::default(), with_model(model_3dm())] {
        let a = run(1, &cfg);
        let b = run(2, &cfg);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.denoised), bits(&b.denoised));
        // Every candidate's risk, bit for bit.
        let risks = |d: &Denoised| {
            d.report
                .candidates
                .iter()
                .map(|c| c.cv_risk.map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(risks(&a), risks(&b));
        assert_eq!(
            a.report.candidates.len(),
            choice::candidates(cfg.denoise.noise.is_some()).len()
        );
    }
}

#[test]
fn the_spectral_gate_passes_a_tone_and_not_chance_peaks() {
    use level::Noise;
    let fs = 100.0;
    let noise_only = Noise {
        sigma: 1.0,
        model: None,
        fs,
    };
    let plans = crate::fft::Plans::new();
    // 20,000 samples (2n 5-smooth), and 19,997 (2n = 2 x 19,997, prime:
    // the record is extended to n' > n first).
    assert_eq!(spectral::extended_len(20_000), 20_000);
    assert!(spectral::extended_len(19_997) > 19_997);
    // The error over the last 200 samples, per width, at 20,000 samples.
    let mut tails = Vec::new();
    for n in [20_000, 19_997] {
        let white = noise(n, 9, 1.0);
        for h in choice::SPECTRAL_HALF_WIDTHS {
            // Pure noise: almost nothing passes (the output is about the mean).
            let (y, df) = spectral::gate(&white, &noise_only, h, &plans);
            assert_eq!(y.len(), n);
            let m = model::mean(&white);
            let left = rmse(&y, &vec![m; n]);
            assert!(left < 0.05, "n {n}, h {h}: {left}");
            assert!((0.5..50.0).contains(&df), "n {n}, h {h}: df {df}");
            // A tone 3 deg/s in unit noise comes through with most of its power;
            // near the end (where the symmetric extension turns the tone back)
            // the extended record fares as the exact one.
            let tone: Vec<f64> = (0..n)
                .map(|i| 3.0 * (2.0 * PI * 1.3 * i as f64 / fs).sin())
                .collect();
            let x: Vec<f64> = tone.iter().zip(&white).map(|(a, b)| a + b).collect();
            let (y, _) = spectral::gate(&x, &noise_only, h, &plans);
            assert_eq!(y.len(), n);
            assert!(rmse(&y, &tone) < 0.2, "n {n}, h {h}: {}", rmse(&y, &tone));
            let end = n - 200..n;
            let tail = rmse(&y[end.clone()], &tone[end]);
            if n == 20_000 {
                tails.push(tail);
            } else {
                let exact = tails.remove(0);
                assert!(
                    tail < 1.1 * exact + 0.05,
                    "h {h}: the last 200 samples {tail} against {exact}"
                );
            }
        }
    }
}

#[test]
fn a_spur_in_the_noise_model_is_removed_and_one_outside_it_is_kept() {
    // A static 3dm-10a-like record with a 5 Hz spur (variance 8e-4, about a
    // third of a bin's white power above the floor over a few bins). The
    // model from a separate static record of the same sensor holds the spur
    // as a spectral line: the default then counts it as noise. A model
    // without the line keeps it, as a blind estimate must (a spur and a real
    // vibration look alike).
    let (fs, n) = (100.0, 30_000);
    let spur = |i: usize| 0.04 * (2.0 * PI * 5.03 * i as f64 / fs).sin();
    let truth = vec![0.0; n];
    let x: Vec<f64> = sensor(&truth, 5)
        .iter()
        .enumerate()
        .map(|(i, v)| v + spur(i))
        .collect();
    let calib: Vec<f64> = sensor(&vec![0.0; 60_000], 6)
        .iter()
        .enumerate()
        .map(|(i, v)| v + spur(i + 777))
        .collect();
    let lines = crate::noise_model::spectral_lines(&calib, fs);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].f_lo_hz < 5.03 && 5.03 < lines[0].f_hi_hz,
        "{lines:?}"
    );
    let spur_left = |y: &[f64]| {
        // The output's projection on the spur, as a share of the spur's amplitude.
        let (mut c, mut s) = (0.0, 0.0);
        for (i, v) in y.iter().enumerate() {
            let w = 2.0 * PI * 5.03 * i as f64 / fs;
            c += v * w.cos();
            s += v * w.sin();
        }
        2.0 * (c * c + s * s).sqrt() / n as f64 / 0.04
    };
    let with_line = NoiseModel {
        lines,
        ..model_3dm()
    };
    let kept = denoise(&x, fs, &with_model(model_3dm())).unwrap();
    let removed = denoise(&x, fs, &with_model(with_line)).unwrap();
    let (k, r) = (spur_left(&kept.denoised), spur_left(&removed.denoised));
    assert!(k > 0.7, "without the line the spur is kept: {k}");
    assert!(r < 0.3, "with the line the spur is removed: {r}");
    assert!(rmse(&removed.denoised, &truth) < rmse(&kept.denoised, &truth));
}

#[test]
fn stein_jobs_take_every_candidate_once_the_wavelet_first_gates_by_transform() {
    for with_model in [false, true] {
        let cands = choice::candidates(with_model);
        let shared = choice::stein_jobs(&cands, true);
        assert_eq!(cands[shared[0][0]].kind, choice::Kind::Wavelet);
        let mut seen: Vec<usize> = shared.iter().flatten().copied().collect();
        seen.sort_unstable();
        assert_eq!(seen, (0..cands.len()).collect::<Vec<_>>());
        for job in &shared {
            // A job is the gates of one transform (every half-width of the
            // whole-signal gates at both levels, a window's two levels), or
            // one other candidate.
            let first = cands[job[0]].kind;
            assert!(job.iter().all(|&i| cands[i].kind.shares_transform(first)) || job.len() == 1);
            let size = match first {
                choice::Kind::Spectral(_) | choice::Kind::SlowSpectral(_) => 4,
                choice::Kind::Stft(_) => 2,
                _ => 1,
            };
            assert_eq!(job.len(), size, "{job:?}");
        }
        let alone = choice::stein_jobs(&cands, false);
        assert_eq!(alone, (0..cands.len()).map(|i| vec![i]).collect::<Vec<_>>());
    }
}

#[test]
fn gates_of_one_transform_give_each_its_own_output() {
    // The whole-signal gates and the slow-part gates of both levels, each
    // group from one transform, against each candidate applied alone: the
    // same outputs and degrees of freedom, bit for bit. A slow swing with a
    // strong last IMF, so that the slow part is not empty.
    let fs = 100.0;
    let n = 12000;
    let x: Vec<f64> = noise(n, 8, 0.4)
        .into_iter()
        .enumerate()
        .map(|(i, e)| {
            let t = i as f64 / fs;
            e + 20.0 * (2.0 * PI * 0.02 * t).sin() + 2.0 * (2.0 * PI * 1.3 * t).sin()
        })
        .collect();
    let cfg = Config::default();
    with_blind_inputs(&x, fs, &cfg, |inp| {
        let plans = crate::fft::Plans::new();
        let cands = choice::candidates(false);
        for job in choice::stein_jobs(&cands, true) {
            let group: Vec<choice::Cand> = job.iter().map(|&i| cands[i]).collect();
            if group.len() < 2 {
                continue;
            }
            let together = choice::apply_levels(&group, inp, &plans).unwrap();
            for (c, got) in group.iter().zip(&together) {
                let one = choice::apply(*c, inp, &cfg, &plans).unwrap();
                assert_eq!(got.df.to_bits(), one.df.to_bits(), "{}", c.name());
                assert!(
                    got.y
                        .iter()
                        .zip(&one.y)
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{}",
                    c.name()
                );
            }
        }
    });
}

#[test]
fn band_limited_noise_is_reported_and_warned_of_only_blind() {
    let (n, fs) = (60_000, 100.0);
    let swing: Vec<f64> = (0..n)
        .map(|t| 10.0 * (2.0 * PI * 0.4 * t as f64 / fs).sin())
        .collect();
    let white = noise(n + 200, 31, 0.3);
    let report = |x: &[f64], cfg: &Config| denoise(x, fs, cfg).unwrap().report;
    let plain: Vec<f64> = swing.iter().zip(&white).map(|(s, e)| s + e).collect();
    let r = report(&plain, &Config::default());
    let w = r.noise_whiteness.unwrap();
    assert!((0.92..1.05).contains(&w), "white noise: {w}");
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    // A 2nd-order low-pass at fs/5 on chip: reported, and warned of blind.
    let low = crate::allan::tests::low_pass(&white, 20.0, fs)[200..].to_vec();
    let filtered: Vec<f64> = swing.iter().zip(&low).map(|(s, e)| s + e).collect();
    let r = report(&filtered, &Config::default());
    let w = r.noise_whiteness.unwrap();
    assert!(w < 0.7, "low-passed noise: {w}");
    assert_eq!(r.warnings.len(), 1);
    assert!(
        r.warnings[0].contains("band-limited (whiteness"),
        "{}",
        r.warnings[0]
    );
    // Its level is read from the band below the filter (0.3 there), not from
    // IMF_1's (about half of it), and the estimate is the better for it.
    let levels = r.noise_estimates.as_ref().unwrap();
    let band = levels.still_band.unwrap();
    assert!((band / 0.3 - 1.0).abs() < 0.1, "band level {band}");
    assert!(levels.imf1_median >= band && levels.still_windows >= band);
    let y = denoise(&filtered, fs, &Config::default()).unwrap().denoised;
    let raw = rmse(&filtered, &swing);
    let got = rmse(&y, &swing);
    assert!(got < 0.5 * raw, "{got} against raw {raw}");
    // With the sensor's own model there is nothing to warn of.
    let own = crate::allan::noise_coefficients(&low, fs, &crate::allan::TauSet::Octave)
        .unwrap()
        .coefficients;
    let m = NoiseModel {
        n_deg_per_sqrt_h: own.n_deg_per_sqrt_h.unwrap(),
        ..model_3dm()
    };
    let r = report(&filtered, &with_model(m));
    assert!(r.noise_whiteness.unwrap() < 0.7);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    // Too few windows to tell: no figure, no warning.
    let r = report(&filtered[..6000], &Config::default());
    assert_eq!(r.noise_whiteness, None);
    assert!(r.warnings.is_empty());
}

#[test]
fn whiteness_is_read_where_the_record_is_still() {
    // A still third, then a 10 Hz oscillation that fills the fine scales
    // as a walk's heel strikes do: over the whole record the difference
    // ratio is far below white noise's, in the still windows it is not.
    let (n, fs) = (60_000, 100.0);
    let e = noise(n, 32, 0.3);
    let x: Vec<f64> = (0..n)
        .map(|t| {
            let moving = if t > n / 3 {
                10.0 * (2.0 * PI * 10.0 * t as f64 / fs).sin()
            } else {
                0.0
            };
            moving + e[t]
        })
        .collect();
    let d = |k: usize| -> f64 {
        let mut v = x.clone();
        for _ in 0..k {
            v = v.windows(2).map(|w| w[1] - w[0]).collect();
        }
        v.iter().map(|a| a * a).sum::<f64>()
    };
    let whole = d(3) / d(2) / (10.0 / 3.0);
    assert!(whole < 0.5, "whole record {whole}");
    let r = denoise(&x, fs, &Config::default()).unwrap().report;
    let w = r.noise_whiteness.unwrap();
    assert!((0.92..1.05).contains(&w), "still windows {w}");
    assert!(r.warnings.is_empty());
}

#[test]
fn a_vibration_in_every_window_is_motion_not_band_limited_noise() {
    // A 5 deg/s vibration at 6 Hz throughout a swing lowers the stillest
    // windows' whiteness below the band-limited mark; the band's level must
    // not take it for noise (its mean over the band's bins did, and the
    // record came out 2.6 times worse than raw).
    let (n, fs) = (60_000, 100.0);
    let truth: Vec<f64> = (0..n)
        .map(|t| {
            let s = t as f64 / fs;
            10.0 * (2.0 * PI * 0.4 * s).sin() + 5.0 * (2.0 * PI * 6.0 * s).sin()
        })
        .collect();
    let e = noise(n, 33, 0.3);
    let x: Vec<f64> = truth.iter().zip(&e).map(|(a, b)| a + b).collect();
    let r = denoise(&x, fs, &Config::default()).unwrap();
    assert!(r.report.noise_whiteness.unwrap() < crate::noise::BAND_LIMITED_WHITENESS);
    let band = r
        .report
        .noise_estimates
        .as_ref()
        .unwrap()
        .still_band
        .unwrap();
    assert!(band < 0.4, "band level {band}");
    let (got, raw) = (rmse(&r.denoised, &truth), rmse(&x, &truth));
    assert!(got < 0.6 * raw, "{got} against raw {raw}");
}

#[test]
fn jumps_and_clipped_stretches_do_not_raise_the_level() {
    // IMF_1's envelopes overshoot at a square wave's jumps and across a
    // clipped swing's flat tops: its levels read 20x and 400x the noise there,
    // and the gates at those levels came out 8x and 28x worse than raw. The
    // finest scale's level caps them (`level::cap_to_finest`).
    let n = 30_000;
    let t = |i: usize| i as f64 / 100.0;
    let e = noise(n, 23, 0.3);
    let square: Vec<f64> = (0..n)
        .map(|i| 20.0 * (2.0 * PI * t(i)).sin().signum())
        .collect();
    let swing: Vec<f64> = (0..n)
        .map(|i| 300.0 * (2.0 * PI * 0.2 * t(i)).sin())
        .collect();
    let clip = |v: f64| v.clamp(-250.0, 250.0);
    let cases = [
        (
            "square wave",
            square.clone(),
            square.iter().zip(&e).map(|(s, v)| s + v).collect(),
        ),
        (
            "clipped swing",
            swing.iter().map(|&s| clip(s)).collect(),
            swing
                .iter()
                .zip(&e)
                .map(|(s, v)| clip(s + v))
                .collect::<Vec<f64>>(),
        ),
    ];
    for (name, truth, x) in cases {
        let d = denoise(&x, 100.0, &Config::default()).unwrap();
        let levels = d.report.noise_estimates.as_ref().unwrap();
        let fine = levels.finest_scale.unwrap();
        assert!(
            (fine / 0.3 - 1.0).abs() < 0.2,
            "{name}: finest scale {fine}"
        );
        assert!(levels.finest_whiteness.unwrap() > 0.9, "{name}: {levels:?}");
        assert!(
            levels.imf1_median <= level::FINE_CAP * fine,
            "{name}: {levels:?}"
        );
        assert!(
            levels.still_windows <= level::FINE_CAP * fine,
            "{name}: {levels:?}"
        );
        assert_eq!(levels.still_band, None, "{name}: not band-limited");
        let (e, raw) = (rmse(&d.denoised, &truth), rmse(&x, &truth));
        assert!(e < 0.8 * raw, "{name}: rmse {e} vs raw {raw}");
    }
}

#[test]
fn a_persistent_tone_at_the_finest_scale_is_motion_not_noise() {
    // A quiet sensor (white noise of 0.0235 deg/s at 200 Hz) under a 2 deg/s
    // vibration at fs/4, or 3 deg/s at 0.45 fs: the tone fills IMF_1, whose
    // levels read 80-150 times the noise, and the gates at those levels
    // took the tone out (6.9x and 3.7x worse than raw). The middle band's
    // least density bounds them (`level::bound_by_band`).
    let (fs, n) = (200.0, 60_000);
    let e = noise(n, 29, 0.0235);
    let t = |i: usize| i as f64 / fs;
    for (name, hz, amp) in [("fs/4", 50.0, 2.0), ("0.45 fs", 90.0, 3.0)] {
        let truth: Vec<f64> = (0..n)
            .map(|i| 10.0 * (2.0 * PI * 0.4 * t(i)).sin() + amp * (2.0 * PI * hz * t(i)).sin())
            .collect();
        let x: Vec<f64> = truth.iter().zip(&e).map(|(a, b)| a + b).collect();
        let d = denoise(&x, fs, &Config::default()).unwrap();
        let levels = d.report.noise_estimates.as_ref().unwrap();
        let band = levels.mid_band.unwrap();
        assert!((band / 0.0235 - 1.0).abs() < 0.2, "{name}: band {band}");
        assert!(
            levels.still_windows <= level::FINE_CAP * band,
            "{name}: {levels:?}"
        );
        let (err, raw) = (rmse(&d.denoised, &truth), rmse(&x, &truth));
        assert!(err < 0.5 * raw, "{name}: rmse {err} vs raw {raw}");
    }
}

/// Deterministic uniform draws in [0, 1) for the tests' spikes and steps.
fn uniforms(n: usize, seed: u64) -> Vec<f64> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
        .collect()
}

/// White noise of 0.3 with 0.1% spikes of 20 (a glitching sensor), and
/// with its level tripled halfway (motors starting).
fn spiky_and_louder(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let e = noise(n, seed, 0.3);
    let u = uniforms(n, seed);
    let spiky = e
        .iter()
        .zip(&u)
        .map(|(v, &u)| {
            if u < 0.0005 {
                v - 20.0
            } else if u > 0.9995 {
                v + 20.0
            } else {
                *v
            }
        })
        .collect();
    let louder = e
        .iter()
        .enumerate()
        .map(|(i, v)| if i < n / 2 { *v } else { 3.0 * v })
        .collect();
    (spiky, louder)
}

#[test]
fn the_risk_level_is_the_power_where_the_robust_level_understates_it() {
    // The finest scale's power against a robust level of 0.3: white noise
    // and rate steps (jumps: their excess is 0.9 white) leave the level
    // alone; spikes and a level tripled halfway are a white excess.
    let n = 30_000;
    let level_of = |x: &[f64], model: Option<f64>| {
        let f = crate::noise::finest_scale(x).unwrap();
        let mut levels = NoiseEstimates {
            finest_scale: Some(f.level),
            finest_whiteness: Some(f.whiteness),
            finest_power: Some(f.power),
            finest_power_whiteness: Some(f.power_whiteness),
            ..NoiseEstimates::new(0.3, 0.3, model)
        };
        level::power_level(&mut levels, x.len());
        levels.risk_level
    };
    let white = noise(n, 3, 0.3);
    assert_eq!(level_of(&white, None), None);
    let (spiky, louder) = spiky_and_louder(n, 3);
    let p = level_of(&spiky, None).expect("spikes");
    assert!(p > 0.5, "spikes: {p}");
    let p = level_of(&louder, None).expect("a louder half");
    assert!((p / (0.3 * 5f64.sqrt()) - 1.0).abs() < 0.05, "louder: {p}");
    assert_eq!(level_of(&spiky, Some(0.3)), None, "with a model");
    // Rate steps: jumps every 20-200 samples, their power in the third
    // differences 0.5 and 4 times the noise's.
    let u = uniforms(n, 4);
    for share in [0.5, 4.0] {
        let (mut steps, mut i, mut k) = (vec![0.0; n], 0, 0);
        while i < n {
            let hold = 20 + (u[k] * 180.0) as usize;
            let level = u[k + 1] - 0.5;
            steps[i..(i + hold).min(n)].fill(level);
            (i, k) = (i + hold, k + 2);
        }
        let jumps = crate::noise::finest_scale(&steps).map_or(0.0, |f| f.power * f.power);
        let scale = (share * 0.09 / jumps).sqrt();
        let x: Vec<f64> = steps
            .iter()
            .zip(&white)
            .map(|(s, v)| s * scale + v)
            .collect();
        assert_eq!(level_of(&x, None), None, "steps at {share}");
    }
}

#[test]
fn spikes_and_a_louder_half_are_smoothed_as_noise() {
    // Stein's risks at the robust level took the spikes and the louder half
    // for motion: 0.91x and 0.76x raw, against 0.1x and 0.2x for an AR
    // smoother. At the finest scale's power, with the linear smoothers
    // setting the band, the cross-validation sees them as noise.
    let n = 30_000;
    let swing: Vec<f64> = (0..n)
        .map(|i| 10.0 * (2.0 * PI * 0.4 * i as f64 / 100.0).sin())
        .collect();
    let (spiky, louder) = spiky_and_louder(n, 5);
    for (name, e) in [("spikes", spiky), ("louder half", louder)] {
        let x: Vec<f64> = swing.iter().zip(&e).map(|(s, v)| s + v).collect();
        let d = denoise(&x, 100.0, &Config::default()).unwrap();
        assert!(
            d.report
                .noise_estimates
                .as_ref()
                .is_some_and(|l| l.risk_level.is_some()),
            "{name}"
        );
        let (got, raw) = (rmse(&d.denoised, &swing), rmse(&x, &swing));
        assert!(got < 0.35 * raw, "{name}: {got} against raw {raw}");
    }
}
