use super::*;
use crate::kalman::run;
use crate::model::ArModel;
use crate::simulate::{Profile, Simulation, simulate};

/// A simulated 3dm-10a record of `profile`: (measured axes, truth axes).
fn record(profile: &str, seconds: f64, axes: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let sim = Simulation::from_preset(
        Profile::named(profile).unwrap(),
        "3dm-10a",
        100.0,
        seconds,
        axes,
        seed,
    )
    .unwrap();
    let out = simulate(&sim).unwrap();
    (out.gyro, out.truth_gyro)
}

fn rows(axes: &[Vec<f64>]) -> Vec<f64> {
    (0..axes[0].len())
        .flat_map(|t| axes.iter().map(move |a| a[t]))
        .collect()
}

fn cfg(lag: f64, window: f64, refit_every: f64, warmup: f64) -> Config {
    let mut c = Config::default();
    c.stream.lag = lag;
    c.stream.window = window;
    c.stream.refit_every = refit_every;
    c.stream.warmup = warmup;
    c.stream.handover = 1.0;
    c
}

/// Everything a stream gives for `input` pushed one row at a time, then finish.
fn per_sample(s: &mut Stream, input: &[f64]) -> Vec<f64> {
    let n = s.axes();
    let mut out = Vec::new();
    for row in input.chunks_exact(n) {
        if let Some(r) = s.push(row).unwrap() {
            out.extend_from_slice(r);
        }
    }
    out.extend(s.finish());
    out
}

/// A fitted model: the AR(2) x_t = 1.6 x_{t-1} - 0.7 x_{t-2} + a_t (variance
/// `sigma2`) in white noise of variance `r`, mean 0.
fn ar2_fit(sigma2: f64, r: f64) -> NoiseFit {
    let ar = ArModel {
        phi: vec![1.6, -0.7],
        sigma2,
    };
    NoiseFit {
        model: StateSpace { ar, r },
        mean: 0.0,
        loglik: 0.0,
        bic: vec![],
    }
}

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt()
}

#[test]
fn recent_keeps_the_newest_values_contiguous() {
    let mut r = Recent::new(5);
    for v in 0..13 {
        r.push(v as f64);
        let m = r.len;
        let want: Vec<f64> = ((v + 1 - m as i32)..=v).map(|x| x as f64).collect();
        assert_eq!(r.last(m), &want[..], "after pushing {v}");
    }
}

/// The fixed-lag weights give the causal filter at L = 0 and the RTS smoother
/// as L grows, on a fixed model: checked against `kalman::run` away from its
/// (time-varying) start.
#[test]
fn fixed_lag_estimates_match_the_filter_and_the_smoother() {
    let fit = ar2_fit(0.01, 0.25);
    let (y, _) = record("swing", 60.0, 1, 3);
    let y = &y[0];
    let ss = fit.model.steady_state();
    let reference = run(&ss, y, true);
    let smoothed = reference.smoothed.unwrap();
    for lag in [0usize, 3, 40, 400] {
        let mut e = Filter::new(&fit.model, fit.mean, lag);
        let mut got = Vec::new();
        for &v in y {
            e.step(v);
            got.push(e.estimate(lag.min(got.len())));
        }
        // got[t] is the estimate of sample t - lag.
        let mid = 2000..4000;
        let err = mid
            .clone()
            .map(|t| {
                let want = if lag == 0 {
                    reference.filtered[t]
                } else if lag == 400 {
                    smoothed[t]
                } else {
                    return 0.0;
                };
                (got[t + lag] - want).abs()
            })
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "lag {lag}: max difference {err}");
        if lag == 3 || lag == 40 {
            // Between the two: closer to the smoother than the filter is.
            let d_f = rmse(&reference.filtered[mid.clone()], &smoothed[mid.clone()]);
            let d_l = rmse(&got[mid.start + lag..mid.end + lag], &smoothed[mid.clone()]);
            assert!(d_l < d_f, "lag {lag}: {d_l} vs filter {d_f}");
        }
    }
}

#[test]
fn blocks_of_any_size_and_threaded_refits_give_the_same_bits() {
    let (y, _) = record("swing", 40.0, 3, 5);
    let input = rows(&y);
    let c = cfg(0.25, 8.0, 4.0, 3.0);
    let mut one = Stream::new(3, 100.0, &c).unwrap();
    let want = per_sample(&mut one, &input);
    assert_eq!(want.len(), input.len());
    assert!(one.refits(0) >= 8, "refits: {}", one.refits(0));
    let mut ct = c.clone();
    ct.stream.refit = RefitMode::Thread;
    for (sizes, cc) in [
        (vec![1usize, 7, 100, 3], &c),
        (vec![977], &c),
        (vec![5, 64], &ct),
    ] {
        let mut s = Stream::new(3, 100.0, cc).unwrap();
        let mut got = Vec::new();
        let mut buf = vec![0.0; 3 * 1000];
        let mut at = 0;
        let mut i = 0;
        while at < input.len() / 3 {
            let rows_in = sizes[i % sizes.len()].min(input.len() / 3 - at);
            i += 1;
            let block = &input[3 * at..3 * (at + rows_in)];
            let k = s.push_block(block, &mut buf[..block.len()]).unwrap();
            got.extend_from_slice(&buf[..3 * k]);
            at += rows_in;
        }
        got.extend(s.finish());
        assert!(
            got.iter()
                .zip(&want)
                .all(|(a, b)| a.to_bits() == b.to_bits())
                && got.len() == want.len(),
            "block sizes {sizes:?}, {:?}",
            cc.stream.refit
        );
    }
}

/// The output for sample t depends on samples up to t + L only.
#[test]
fn no_output_depends_on_samples_beyond_its_lag() {
    let (y, _) = record("swing", 30.0, 1, 8);
    let input = rows(&y);
    let lag = 0.1;
    let c = cfg(lag, 6.0, 3.0, 2.0);
    let mut s = Stream::new(1, 100.0, &c).unwrap();
    let base = per_sample(&mut s, &input);
    let l = 10;
    for cut in [0usize, 150, 201, 599, 1500, 2999] {
        let mut changed = input.clone();
        for (k, v) in changed[cut..].iter_mut().enumerate() {
            *v += 5.0 * (k as f64 * 0.37).sin() + 1.0;
        }
        let mut s = Stream::new(1, 100.0, &c).unwrap();
        let out = per_sample(&mut s, &changed);
        // Outputs for t < cut - L saw no changed sample...
        let keep = cut.saturating_sub(l);
        assert!(
            out[..keep]
                .iter()
                .zip(&base)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "a change from sample {cut} moved an earlier output"
        );
        // ...and the output for cut - L did, once a model is in (before, the
        // output is the input delayed: sample cut - L alone).
        if cut >= 300 + l {
            assert_ne!(
                out[cut - l],
                base[cut - l],
                "sample {cut} not used by its lag"
            );
        }
    }
}

#[test]
fn the_warm_up_passes_the_input_through_and_the_model_fades_in() {
    let (y, truth) = record("swing", 30.0, 1, 11);
    let c = cfg(0.05, 10.0, 5.0, 4.0);
    let mut s = Stream::new(1, 100.0, &c).unwrap();
    let out = per_sample(&mut s, &y[0]);
    // Model fitted on samples 0..400, takes over at 400 + 100 - 1.
    let takeover = 400 + 100 - 1;
    let lag = 5;
    for t in 0..takeover - lag {
        assert_eq!(out[t], y[0][t], "warm-up sample {t}");
    }
    assert_ne!(out[takeover - lag], y[0][takeover - lag]);
    // No step at the change: the largest move from one output to the next
    // over the fade is within that of the input.
    let fade = takeover - lag..takeover - lag + 60;
    let step = |v: &[f64]| {
        v.windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max)
    };
    assert!(step(&out[fade.clone()]) < step(&y[0][fade.clone()]));
    // And it denoises: after the warm-up, well below raw.
    let tail = 1000..y[0].len();
    let raw = rmse(&y[0][tail.clone()], &truth[0][tail.clone()]);
    let got = rmse(&out[tail.clone()], &truth[0][tail.clone()]);
    assert!(got < 0.5 * raw, "stream {got} vs raw {raw}");
}

#[test]
fn a_longer_lag_is_closer_to_the_truth() {
    let (y, truth) = record("swing", 120.0, 1, 21);
    let mut last = f64::INFINITY;
    for lag in [0.0, 0.05, 0.5] {
        let mut s = Stream::new(1, 100.0, &cfg(lag, 30.0, 30.0, 10.0)).unwrap();
        let out = per_sample(&mut s, &y[0]);
        let tail = 2000..y[0].len();
        let e = rmse(&out[tail.clone()], &truth[0][tail]);
        assert!(e < last, "lag {lag}: {e} not below {last}");
        last = e;
    }
}

#[test]
fn a_noise_model_sets_the_white_level() {
    let (y, _) = record("static", 40.0, 1, 2);
    let mut c = cfg(0.0, 20.0, 10.0, 5.0);
    // 3dm-10a: N = 1.8 deg/sqrt(h).
    let model = crate::noise_model::NoiseModel {
        n_deg_per_sqrt_h: 1.8,
        b_deg_per_h: 0.0,
        k_deg_per_h_1p5: 0.0,
        lines: Vec::new(),
    };
    c.denoise.noise = Some(vec![model.clone()]);
    let mut s = Stream::new(1, 100.0, &c).unwrap();
    per_sample(&mut s, &y[0][..1200]);
    let (_, m) = s.model(0).expect("a model after the warm-up");
    let want = model.white_sigma(100.0).powi(2);
    assert!(
        m.r <= want && m.r > 0.5 * want,
        "R {} vs the model's {want}",
        m.r
    );
}

#[test]
fn bad_samples_are_refused_and_leave_the_stream_as_it_was() {
    let (y, _) = record("swing", 20.0, 2, 4);
    let input = rows(&y);
    let c = cfg(0.1, 5.0, 3.0, 2.0);
    let mut clean = Stream::new(2, 100.0, &c).unwrap();
    let want = per_sample(&mut clean, &input);
    let mut s = Stream::new(2, 100.0, &c).unwrap();
    let mut got = Vec::new();
    for (t, row) in input.chunks_exact(2).enumerate() {
        if t == 700 {
            match s.push(&[row[0], f64::NAN]) {
                Err(Error::NonFinite { index, axis, .. }) => {
                    assert_eq!((index, axis), (700, Some(1)));
                }
                other => panic!("NaN accepted: {other:?}"),
            }
            assert!(matches!(
                s.push(&row[..1]),
                Err(Error::SampleWidth { axes: 2, got: 1 })
            ));
            let mut out = [0.0; 4];
            assert!(
                s.push_block(&[row[0], row[1], f64::INFINITY, 0.0], &mut out)
                    .is_err()
            );
        }
        if let Some(r) = s.push(row).unwrap() {
            got.extend_from_slice(r);
        }
    }
    got.extend(s.finish());
    assert_eq!(got, want);
    assert!(matches!(s.push(&[0.0, 0.0]), Err(Error::StreamFinished)));
}

#[test]
fn settings_too_short_for_the_rate_are_errors() {
    let mut c = cfg(1.0, 0.5, 30.0, 0.5);
    c.stream.handover = 0.1;
    c.stream.blend = 0.1;
    assert!(matches!(
        Stream::new(1, 100.0, &c),
        Err(Error::Config {
            field: "stream.window",
            ..
        })
    ));
    c.stream.window = 30.0;
    c.stream.warmup = 0.5;
    assert!(matches!(
        Stream::new(1, 100.0, &c),
        Err(Error::Config {
            field: "stream.warmup",
            ..
        })
    ));
    assert!(Stream::new(1, 0.0, &Config::default()).is_err());
    assert!(Stream::new(0, 100.0, &Config::default()).is_err());
    c = cfg(0.0, 30.0, 1.0, 10.0);
    assert!(
        Stream::new(1, 100.0, &c).is_err(),
        "handover + blend >= refit_every"
    );
}

#[test]
fn a_constant_input_passes_through() {
    let c = cfg(0.1, 5.0, 2.0, 2.0);
    let mut s = Stream::new(1, 50.0, &c).unwrap();
    let out = per_sample(&mut s, &[3.25; 1000]);
    assert!(out.iter().all(|&v| v == 3.25));
    assert_eq!(out.len(), 1000);
}

#[test]
fn the_least_of_a_window_matches_a_scan() {
    let mut m = MinWindow::new(7);
    let mut all = Vec::new();
    let mut x = 0.3f64;
    for i in 0..500 {
        x = (x * 3.7 + 0.11).fract();
        let v = if i % 50 < 3 { 0.0 } else { x };
        m.push(v);
        all.push(v);
        let from = all.len().saturating_sub(7);
        let want = all[from..].iter().fold(f64::INFINITY, |a, &b| a.min(b));
        assert_eq!(m.min(), want, "after {i} pushes");
    }
}

#[test]
fn a_stream_is_send() {
    fn send<T: Send>() {}
    send::<Stream>();
}

/// White noise plus `motion`, 100 Hz, the motion zero for the first 20 s.
fn still_then(motion: impl Fn(f64) -> f64, seconds: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let (noise, truth) = record("static", seconds, 1, seed);
    let m: Vec<f64> = (0..noise[0].len())
        .map(|k| {
            let t = k as f64 / 100.0;
            if t < 20.0 { 0.0 } else { motion(t - 20.0) }
        })
        .collect();
    let y = noise[0]
        .iter()
        .zip(&truth[0])
        .zip(&m)
        .map(|((n, t), m)| n - t + m)
        .collect();
    (y, m)
}

/// A model fitted on a still start meets a step, a turn and a fast
/// broadband motion: the ladder follows each, so no output is a slow ramp
/// (each came out at 10-35x the raw error without it), and the still parts
/// are smoothed.
#[test]
fn motion_after_a_still_start_is_followed() {
    type Motion = Box<dyn Fn(f64) -> f64>;
    let cases: [(&str, Motion); 3] = [
        ("step", Box::new(|t| if t < 30.0 { 30.0 } else { -10.0 })),
        (
            "turn",
            Box::new(|t| {
                if t < 3.0 {
                    120.0 * (std::f64::consts::PI * t / 3.0).sin()
                } else {
                    0.0
                }
            }),
        ),
        (
            "walk",
            Box::new(|t| 150.0 * (t * 11.0).sin() * (t * 2.3).cos() + 80.0 * (t * 29.0).sin()),
        ),
    ];
    for (name, motion) in cases {
        let (y, truth) = still_then(motion, 80.0, 31);
        for lag in [0.0, 0.5] {
            let mut s = Stream::new(1, 100.0, &cfg(lag, 30.0, 10.0, 2.0)).unwrap();
            let out = per_sample(&mut s, &y);
            let raw = rmse(&y, &truth);
            let got = rmse(&out, &truth);
            assert!(got < raw, "{name} at lag {lag}: {got} vs raw {raw}");
            let still = rmse(&out[300..2000], &truth[300..2000]);
            assert!(still < 0.5 * raw, "{name}: still part {still} vs raw {raw}");
        }
    }
}

/// A still record whose noise the likelihood cannot split from a white AR
/// part: the smoothest model the data do not reject is taken, so the
/// output is far below the raw error (R -> 0 would return the input).
#[test]
fn a_still_record_is_smoothed() {
    let (y, truth) = record("static", 300.0, 1, 41);
    let mut s = Stream::new(1, 100.0, &Config::default()).unwrap();
    let out = per_sample(&mut s, &y[0]);
    let tail = 6000..y[0].len();
    let raw = rmse(&y[0][tail.clone()], &truth[0][tail.clone()]);
    let got = rmse(&out[tail.clone()], &truth[0][tail]);
    assert!(got < 0.3 * raw, "still: {got} vs raw {raw}");
}

/// A warm-up's samples before its last L + 1 step the estimator without its
/// shares (`step_unread`): the filters, evidence and restarts, and so every
/// estimate over the lag after the last L + 1 full steps, are those of full
/// steps throughout, bit for bit. The input switches between still noise and
/// steps of 30 deg/s, so the fitted (slow) model loses the signal and the
/// filters restart, many times; it ends on 100 still samples, after which
/// an earlier restart still shows in the evidence.
#[test]
fn steps_without_shares_restart_and_estimate_as_full_steps() {
    let fit = ar2_fit(1e-3, 0.1);
    let (noise, _) = record("static", 40.0, 1, 7);
    let y: Vec<f64> = noise[0]
        .iter()
        .enumerate()
        .map(|(t, v)| v + if (t / 500) % 2 == 1 { 30.0 } else { 0.0 })
        .take(3100)
        .collect();
    for lag in [0usize, 5, 60] {
        let (mut full, mut quiet) = (
            Estimator::new(fit.clone(), lag, 50, true),
            Estimator::new(fit.clone(), lag, 50, true),
        );
        let mut restarts = 0;
        let unread = y.len() - (lag + 1);
        for (t, &v) in y.iter().enumerate() {
            full.step(v);
            // A restart leaves the fitted filter's share at exactly 0.
            if full.w[full.fitted] == 0.0 {
                restarts += 1;
            }
            if t < unread {
                quiet.step_unread(v);
            } else {
                quiet.step(v);
            }
        }
        // Restarts at the steps, none in most of the still stretches.
        assert!(
            (5..y.len() / 2).contains(&restarts),
            "lag {lag}: {restarts} restarts"
        );
        assert_eq!(full.ll, quiet.ll, "lag {lag}");
        for back in 0..=lag {
            let (a, b) = (full.estimate(back), quiet.estimate(back));
            assert_eq!(
                (a.0.to_bits(), a.1.to_bits()),
                (b.0.to_bits(), b.1.to_bits()),
                "lag {lag}, back {back}"
            );
        }
    }
}

#[test]
fn the_ladders_bisection_finds_the_stepping_search_s_process_noise() {
    // Stepping q_0, 2 q_0, 4 q_0, .. until the gain reaches the target (or
    // the cap) solves k + 1 steady states; the bisection must land on the
    // same k, so on the same bits. Models: a swing's AR(8) at 100 Hz, one of
    // 1 kHz (near unit root), an AR(2), and one with q ~ 0 (a still fit).
    let models: [(&[f64], f64, f64); 4] = [
        (
            &[
                1.48421146,
                -0.50246878,
                -0.48930943,
                1.01234998,
                -0.47922261,
                -0.51362525,
                1.47426631,
                -0.98944565,
            ],
            3.927e-5,
            0.08854,
        ),
        (
            &[
                0.5267017655410482,
                0.14847302961695683,
                0.1777963903659024,
                -0.5122095704386506,
                1.318923026157341,
                -0.5133360701630164,
                0.17842562155847108,
                0.14851476788919338,
                0.5247674858589,
                -0.9981861582352682,
            ],
            2.064e-5,
            0.8978,
        ),
        (&[0.9, -0.2], 0.01, 0.09),
        (&[0.5], 1e-9, 0.09),
    ];
    for (phi, q, r) in models {
        let fitted = StateSpace {
            ar: ArModel {
                phi: phi.to_vec(),
                sigma2: q,
            },
            r,
        };
        let (mut stepped, mut bisected) = (fitted.clone(), fitted.clone());
        let mut gain = fitted.steady_state().gain();
        for target in LADDER {
            if gain >= target {
                continue;
            }
            let from = stepped.ar.sigma2.max(1e-6 * r);
            let short = from == stepped.ar.sigma2;
            stepped.ar.sigma2 = from;
            let mut ss = stepped.steady_state();
            while ss.gain() < target && stepped.ar.sigma2 < 1e12 * r {
                stepped.ar.sigma2 *= 2.0;
                ss = stepped.steady_state();
            }
            bisected.ar.sigma2 = from;
            let found = raise_to_gain(&mut bisected, target, 1e12 * r, short);
            assert_eq!(
                bisected.ar.sigma2.to_bits(),
                stepped.ar.sigma2.to_bits(),
                "AR({}) target {target}: q {} against {}",
                phi.len(),
                bisected.ar.sigma2,
                stepped.ar.sigma2
            );
            assert_eq!(found.gain().to_bits(), ss.gain().to_bits());
            assert!(found.gain() >= target);
            gain = ss.gain();
        }
    }
}

#[test]
fn a_warm_up_forgets_its_start_to_the_tolerance_in_half_the_span_of_1e_12() {
    // The warm-up span of a near-unit-root model (a swing's at 100 Hz) is cut
    // where its closed loop has decayed to WARM_TOLERANCE: about half the
    // span of the smoother's 1e-12 cut (the decay is geometric), and a
    // filter started from 0 that far back agrees with one that always ran to
    // within the tolerance of the signal.
    let (x, _) = record("swing", 120.0, 1, 3);
    let fit = crate::kalman::fit_ar_plus_noise(&x[0], 1, 10, 8192).unwrap();
    let ss = fit.model.steady_state();
    let full = ss.lag_weights(usize::MAX >> 1).len();
    let warm = ss.lag_weight_count(usize::MAX >> 1, WARM_TOLERANCE);
    assert_eq!(ss.lag_weight_count(usize::MAX >> 1, 1e-12), full);
    assert!(
        warm < full && (warm as f64) < 0.6 * full as f64 + 10.0,
        "{warm} of {full}"
    );
    let y: Vec<f64> = x[0].iter().map(|v| v - fit.mean).collect();
    let n = y.len();
    let start = n.saturating_sub(warm);
    let (mut always, mut late) = (Slide::new(ss.order()), Slide::new(ss.order()));
    let (mut a, mut b) = (0.0, 0.0);
    for (t, &v) in y.iter().enumerate() {
        a = always.state()[0];
        always.step(ss.phi(), ss.k(), v);
        if t >= start {
            b = late.state()[0];
            late.step(ss.phi(), ss.k(), v);
        }
    }
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        (a - b).abs() <= 10.0 * WARM_TOLERANCE * scale,
        "{a} against {b} (scale {scale})"
    );
}

/// Where the model holds, the mean square of an estimate's difference from
/// the input is [`expected_d2`]'s R - P_s (the guard's reference): AR(2)
/// plus white noise simulated from the model itself, 200,000 samples, at
/// three lags; at lag 0 it is R^2 / S exactly.
#[test]
fn the_difference_from_the_input_has_the_mean_square_the_model_predicts() {
    use crate::simulate::Gaussian;
    let fit = ar2_fit(0.01, 0.25);
    let (mut a, mut v) = (Gaussian::new(5, 0, 0), Gaussian::new(5, 0, 1));
    let (mut x1, mut x2) = (0.0, 0.0);
    let y: Vec<f64> = (0..200_000)
        .map(|_| {
            let x = 1.6 * x1 - 0.7 * x2 + 0.1 * a.next();
            (x2, x1) = (x1, x);
            x + 0.5 * v.next()
        })
        .collect();
    for lag in [0usize, 3, 40] {
        let mut f = Filter::new(&fit.model, 0.0, lag);
        let (mut sum, mut n) = (0.0, 0);
        for (t, &v) in y.iter().enumerate() {
            f.step(v);
            if t >= 1000 + lag {
                let d = f.estimate(lag) - y[t - lag];
                sum += d * d;
                n += 1;
            }
        }
        let got = sum / n as f64;
        let want = f.expected_d2(lag);
        assert!(want < fit.model.r, "lag {lag}: {want}");
        assert!(
            (got / want - 1.0).abs() < 0.02,
            "lag {lag}: mean square {got}, model {want}"
        );
        if lag == 0 {
            let s = f.ss.innovation_variance();
            let exact = fit.model.r * fit.model.r / s;
            assert!((want - exact).abs() < 1e-12 * exact, "{want} vs {exact}");
        }
    }
}

/// Rate steps held 20 s after a still start: between the steps the slower
/// variants take over, so the holds come out smoothed as a still record is
/// (the fit's q is that of a record with steps in it).
#[test]
fn the_holds_between_steps_are_smoothed() {
    let rates = [20.0, -15.0, 5.0, 30.0, -25.0, 10.0, 0.0, -5.0, 15.0];
    let (y, truth) = still_then(
        |t| rates[((t / 20.0) as usize).min(rates.len() - 1)],
        200.0,
        43,
    );
    for lag in [0.0, 1.0] {
        let mut s = Stream::new(1, 100.0, &cfg(lag, 60.0, 20.0, 2.0)).unwrap();
        let out = per_sample(&mut s, &y);
        // Each hold but its first 2 s (the steps at 20, 40, .. s).
        let holds: Vec<usize> = (4000..y.len()).filter(|&k| k % 2000 >= 200).collect();
        let pick = |v: &[f64]| holds.iter().map(|&k| v[k]).collect::<Vec<_>>();
        let raw = rmse(&pick(&y), &pick(&truth));
        let got = rmse(&pick(&out), &pick(&truth));
        // Measured: 0.48x and 0.43x raw; 0.89x and 0.81x without the
        // slower variants.
        assert!(got < 0.6 * raw, "lag {lag}: holds {got} vs raw {raw}");
    }
}

/// A 500 deg/s turn of a few seconds after a still start, with a hand's
/// jerks in it: no filter's model holds there, and the guard keeps the
/// output from coming out worse than the input.
#[test]
fn a_turn_no_model_follows_is_not_worse_than_the_input() {
    let (y, truth) = still_then(
        |t| {
            if t < 3.0 {
                let s = (std::f64::consts::PI * t / 3.0).sin();
                500.0 * s * s + 40.0 * s * (2.0 * std::f64::consts::PI * 2.7 * t).sin()
            } else {
                0.0
            }
        },
        25.0,
        47,
    );
    // The record from 18 s: 2 s still, the turn, 2 s still.
    let (y, truth) = (&y[1800..], &truth[1800..]);
    for lag in [0.0, 0.1, 0.25, 1.0] {
        let mut c = Config::default();
        c.stream.lag = lag;
        let mut s = Stream::new(1, 100.0, &c).unwrap();
        let out = per_sample(&mut s, y);
        let (got, raw) = (rmse(&out, truth), rmse(y, truth));
        // Measured: 0.975x raw at lag 0 (1.015x without the guard), 0.97x
        // at the others.
        assert!(got < raw, "lag {lag}: {got} vs raw {raw}");
    }
}

/// A ramp from a still start, at lag 0: the causal filter lags the ramp by a
/// steady offset, which the guard's local mean takes out.
#[test]
fn a_causal_output_does_not_lag_a_ramp() {
    let (y, truth) = still_then(|t| (0.5 * t).min(30.0), 140.0, 53);
    let mut s = Stream::new(1, 100.0, &Config::default()).unwrap();
    let out = per_sample(&mut s, &y);
    // The ramp from 30 s to 80 s.
    let ramp = 3000..8000;
    let got = rmse(&out[ramp.clone()], &truth[ramp.clone()]);
    let raw = rmse(&y[ramp.clone()], &truth[ramp.clone()]);
    let lagged: f64 = ramp.clone().map(|k| out[k] - truth[k]).sum::<f64>() / ramp.len() as f64;
    // Measured: RMSE 0.169 (0.55x raw), mean error -0.093; without the
    // local mean 0.193 and -0.132.
    assert!(got < 0.18 && got < raw, "ramp: {got} vs raw {raw}");
    assert!(lagged.abs() < 0.11, "ramp: mean error {lagged}");
}

/// A swing of 300 deg/s (a hand-turned gyro, or one near saturation): the
/// long memory's autocovariances carry an error of the swing's power over
/// the memory that is no valid autocovariance sequence, and the first
/// fit after a block had put R at 0.6% of the sensor's white level (the
/// output 1.05x the raw error, the R cap keeping it there). The fit takes
/// the average periodogram's autocovariances where the two noise bounds
/// disagree, so R stays near the white level and the output well under raw.
#[test]
fn a_large_swing_keeps_the_white_level() {
    let (noise, truth) = record("static", 200.0, 1, 5);
    let swing: Vec<f64> = (0..noise[0].len())
        .map(|k| 300.0 * (2.0 * std::f64::consts::PI * 0.2 * k as f64 / 100.0).sin())
        .collect();
    let y: Vec<f64> = noise[0]
        .iter()
        .zip(&truth[0])
        .zip(&swing)
        .map(|((n, t), m)| n - t + m)
        .collect();
    let mut s = Stream::new(1, 100.0, &Config::default()).unwrap();
    let out = per_sample(&mut s, &y);
    let (_, model) = s.model(0).unwrap();
    assert!(
        model.r > 0.04 && model.r < 0.2,
        "R {} (white 0.088)",
        model.r
    );
    let tail = 10_000..y.len();
    let raw = rmse(&y[tail.clone()], &swing[tail.clone()]);
    let got = rmse(&out[tail.clone()], &swing[tail]);
    assert!(got < 0.8 * raw, "swing at lag 0: {got} vs raw {raw}");
}

/// 3dm-10a static noise (200 s at 100 Hz, truth removed) through a
/// 2nd-order Butterworth low-pass at 20 Hz (bilinear transform, K = tan(pi
/// fc / fs)), as a gyro's on-chip filter gives it, plus a 10 deg/s swing
/// at 0.4 Hz: (record, swing).
fn low_passed_swing(seed: u64) -> (Vec<f64>, Vec<f64>) {
    let (noise, truth) = record("static", 200.0, 1, seed);
    let k = (std::f64::consts::PI * 20.0 / 100.0).tan();
    let norm = 1.0 / (1.0 + std::f64::consts::SQRT_2 * k + k * k);
    let (b0, a1, a2) = (
        k * k * norm,
        2.0 * (k * k - 1.0) * norm,
        (1.0 - std::f64::consts::SQRT_2 * k + k * k) * norm,
    );
    let e: Vec<f64> = noise[0].iter().zip(&truth[0]).map(|(n, t)| n - t).collect();
    let mut low = vec![0.0; e.len()];
    for t in 0..e.len() {
        let x = |j: usize| if t >= j { e[t - j] } else { 0.0 };
        let y = |j: usize| if t >= j { low[t - j] } else { 0.0 };
        low[t] = b0 * (x(0) + 2.0 * x(1) + x(2)) - a1 * y(1) - a2 * y(2);
    }
    let swing: Vec<f64> = (0..e.len())
        .map(|k| 10.0 * (2.0 * std::f64::consts::PI * 0.4 * k as f64 / 100.0).sin())
        .collect();
    let y = low.iter().zip(&swing).map(|(n, m)| n + m).collect();
    (y, swing)
}

/// 3dm-10a: N = 1.8 deg/sqrt(h), white variance 0.09 (deg/s)^2 at 100 Hz.
fn white_only(n_deg_per_sqrt_h: f64) -> crate::noise_model::NoiseModel {
    crate::noise_model::NoiseModel {
        n_deg_per_sqrt_h,
        b_deg_per_h: 0.0,
        k_deg_per_h_1p5: 0.0,
        lines: Vec::new(),
    }
}

/// The band-limited swing of [`low_passed_swing`] with the sensor's noise
/// model: the noise density is the model's below the corner and falls
/// under it above, so the spectrum's least value, R_max, is far below the
/// model's R. The fit keeps R at the model's level with the AR part fitted
/// to the spectrum less R (before: R lowered to R_max, and the output
/// within 10% of the input).
#[test]
fn a_band_limited_noise_keeps_the_models_white_level() {
    let (y, swing) = low_passed_swing(3);
    let mut c = Config::default();
    c.stream.lag = 1.0;
    let model = white_only(1.8);
    c.denoise.noise = Some(vec![model.clone()]);
    let mut s = Stream::new(1, 100.0, &c).unwrap();
    let out = per_sample(&mut s, &y);
    let (_, m) = s.model(0).unwrap();
    let want = model.white_sigma(100.0).powi(2);
    assert_eq!(m.r, want, "R {} vs the model's {want}", m.r);
    let tail = 10_000..y.len();
    let raw = rmse(&y[tail.clone()], &swing[tail.clone()]);
    let got = rmse(&out[tail.clone()], &swing[tail]);
    assert!(got < 0.6 * raw, "lag 1 s: {got} vs raw {raw}");
}

/// Blind, the same record: the window's stillest stretches read a
/// band-limited noise and its band's level, near the model's 0.09 (the
/// third least of 7 bins' means over 16 windows reads about a tenth low:
/// the safe side), and the
/// output is well under the input (before: the fit's R near the upper
/// band's level, the output within 1% of the input). White noise and a
/// fast motion read no band level.
#[test]
fn a_band_limited_noise_is_read_without_a_model() {
    let (y, swing) = low_passed_swing(4);
    let r = band_level(&y[..9000]).expect("band-limited");
    assert!((0.07..0.1).contains(&r), "band level {r} (white 0.09)");
    let (white, _) = record("swing", 90.0, 1, 4);
    assert_eq!(band_level(&white[0]), None);
    // Fast motion in every window takes the finest scale's whiteness down
    // as a filter does, but its band is far from flat.
    let walk = |t: f64| 150.0 * (t * 11.0).sin() * (t * 2.3).cos() + 80.0 * (t * 29.0).sin();
    let (w, _) = still_then(walk, 130.0, 31);
    assert_eq!(band_level(&w[4000..13_000]), None);
    let mut c = Config::default();
    c.stream.lag = 1.0;
    let mut s = Stream::new(1, 100.0, &c).unwrap();
    let out = per_sample(&mut s, &y);
    let tail = 10_000..y.len();
    let raw = rmse(&y[tail.clone()], &swing[tail.clone()]);
    let got = rmse(&out[tail.clone()], &swing[tail]);
    assert!(got < 0.6 * raw, "lag 1 s: {got} vs raw {raw}");
}
