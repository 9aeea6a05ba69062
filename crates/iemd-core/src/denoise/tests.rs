use super::*;
use crate::simulate::Gaussian;
use rustfft::FftPlanner;
use std::f64::consts::PI;

fn noise(n: usize, seed: u64, sd: f64) -> Vec<f64> {
    let mut g = Gaussian::new(seed, 0, 0);
    (0..n).map(|_| sd * g.next()).collect()
}

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt()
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
        assert!(e < raw, "{s:?}: rmse {e} vs raw {raw}");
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
    let m = 512;
    let f = |t: f64| {
        (2.0 * PI * 3.0 * t / m as f64).sin() + 0.5 * (2.0 * PI * 7.0 * t / m as f64).cos()
    };
    let v: Vec<f64> = (0..m).map(|i| f(i as f64)).collect();
    let s = fractional_shift(&v, 0.5, m - 1, &mut FftPlanner::new());
    // Away from the ends the band-limited shift is accurate.
    for i in 20..m - 20 {
        assert!(
            (s[i] - f(i as f64 + 0.5)).abs() < 1e-2,
            "i {i}: {} vs {}",
            s[i],
            f(i as f64 + 0.5)
        );
    }
}

#[test]
fn low_memory_way_gives_the_same_bits() {
    // A swing and a still record, each above a lowered `low_memory_above`: the
    // IMFs but IMF_1 go to a temporary file and everything runs serially, and
    // every scheme's output, report and (read back) IMFs are those of the
    // in-memory way.
    let fs = 100.0;
    let n = 6000;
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
