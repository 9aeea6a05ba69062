use super::*;
use crate::allan::{TauSet, fit_coefficients, oadev};

fn sim(
    profile: Profile,
    gyro: GyroErrorModel,
    fs: f64,
    duration_s: f64,
    axes: usize,
    seed: u64,
) -> Simulation {
    Simulation {
        profile,
        gyro,
        accel: AccelErrorModel::default(),
        fs,
        duration_s,
        axes,
        seed,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn same_seed_same_bits_whatever_the_threads_and_axes() {
    let s = Simulation::from_preset(
        Profile::named("swing").unwrap(),
        "imu-200a",
        100.0,
        60.0,
        3,
        42,
    )
    .unwrap();
    let a = simulate(&s).unwrap();
    let b = crate::parallel::in_pool(1, || simulate(&s).unwrap());
    assert_eq!(a, b);
    // Axis 0 of a 3-axis run is axis 0 of a 1-axis run.
    let single = simulate(&Simulation {
        axes: 1,
        ..s.clone()
    })
    .unwrap();
    assert_eq!(single.gyro[0], a.gyro[0]);
    // Axes differ from each other, and another seed differs.
    assert_ne!(a.gyro[0], a.gyro[1]);
    let c = simulate(&Simulation { seed: 43, ..s }).unwrap();
    assert_ne!(c.gyro[0], a.gyro[0]);
    assert_eq!(c.truth_gyro, a.truth_gyro);
}

#[test]
fn each_term_has_its_own_stream() {
    // The white noise does not change when the random walk is switched on.
    let n_only = GyroErrorModel {
        arw_deg_per_sqrt_s: 0.01,
        ..Default::default()
    };
    let k_only = GyroErrorModel {
        rrw_deg_per_h_1p5: 50.0,
        ..Default::default()
    };
    let both = GyroErrorModel {
        arw_deg_per_sqrt_s: 0.01,
        rrw_deg_per_h_1p5: 50.0,
        ..Default::default()
    };
    let run = |g| {
        simulate(&sim(Profile::Static, g, 50.0, 100.0, 1, 7))
            .unwrap()
            .gyro
            .remove(0)
    };
    let (n, k, nk) = (run(n_only), run(k_only), run(both));
    for i in 0..n.len() {
        assert!((nk[i] - (n[i] + k[i])).abs() < 1e-15, "sample {i}");
    }
    assert!(k.iter().any(|&v| v != 0.0));
}

#[test]
fn bias_scale_factor_and_quantisation() {
    let g = GyroErrorModel {
        bias_deg_per_s: 0.5,
        scale_factor_ppm: 2000.0,
        ..Default::default()
    };
    let out = simulate(&sim(Profile::named("swing").unwrap(), g, 100.0, 10.0, 1, 1)).unwrap();
    for (y, w) in out.gyro[0].iter().zip(&out.truth_gyro[0]) {
        assert!((y - (1.002 * w + 0.5)).abs() < 1e-12);
    }
    let q = GyroErrorModel {
        arw_deg_per_sqrt_s: 0.03,
        lsb_deg_per_s: 0.01,
        ..Default::default()
    };
    let out = simulate(&sim(Profile::Static, q, 100.0, 10.0, 1, 1)).unwrap();
    assert!(
        out.gyro[0]
            .iter()
            .all(|&v| ((v / 0.01) - (v / 0.01).round()).abs() < 1e-9)
    );
    assert!(out.gyro[0].iter().any(|&v| v != 0.0));
}

#[test]
fn ramp_is_linear_in_time() {
    let g = GyroErrorModel {
        rate_ramp_deg_per_h2: 3600.0 * 3600.0 * 1e-3,
        ..Default::default()
    };
    let out = simulate(&sim(Profile::Static, g, 10.0, 100.0, 1, 1)).unwrap();
    assert!((out.gyro[0][999] - 1e-3 * 99.9).abs() < 1e-12);
}

#[test]
fn gauss_markov_bank_is_flat_at_the_flicker_floor() {
    // The claims of the module doc, for the default band, at several sample rates.
    let b = 2.0;
    let t_max = 1e5;
    for fs in [1.0, 100.0, 1000.0] {
        let dt = 1.0 / fs;
        let floor = flicker_floor(b);
        let ratio = |m: usize| gauss_markov_bank_avar(b, dt, t_max, 3, m).sqrt() / floor;
        assert!(
            (ratio(1) - 1.0).abs() < 0.10,
            "fs {fs}, m = 1: {}",
            ratio(1)
        );
        let mut m = 2usize;
        while (m as f64) * dt <= t_max / 3.0 {
            let tol = if (m as f64) * dt <= t_max / 10.0 {
                0.025
            } else {
                0.05
            };
            assert!((ratio(m) - 1.0).abs() < tol, "fs {fs}, m {m}: {}", ratio(m));
            m = (m as f64 * 1.3).ceil() as usize;
        }
        // Far above the band the floor is left (slope -1/2).
        let far = (1e3 * t_max * fs) as usize;
        assert!(ratio(far) < 0.1, "{}", ratio(far));
    }
    // The bank of the module doc: 23 processes at 100 Hz, geometric, equal variances.
    let bank = gauss_markov_bank(b, [0.005, t_max], 3);
    assert_eq!(bank.len(), 23);
    // The top process lies within half a step (10^(1/6)) of T_max; equal variances.
    let top = bank[22].0 / t_max;
    assert!(
        top > 10f64.powf(-1.0 / 6.0) && top < 10f64.powf(1.0 / 6.0),
        "{top}"
    );
    assert!(bank.iter().all(|p| p.1 == bank[0].1));
    // The sampled and continuous forms agree where sampling does not matter.
    let (c, d) = (
        gauss_markov_avar(1.0, 5.0, 3.0),
        gauss_markov_avar_sampled(1.0, 5.0, 0.001, 3000),
    );
    assert!(rel(d, c) < 1e-3, "{d} vs {c}");
}

#[test]
fn simulated_gauss_markov_bank_matches_its_analytic_allan_variance() {
    // One long record with bias instability only: the OADEV at mid taus sits on 0.6643 B.
    let g = GyroErrorModel {
        bias_instability_deg_per_h: 36.0,
        ..Default::default()
    };
    let out = simulate(&sim(Profile::Static, g, 10.0, 3.0 * 3600.0, 1, 3)).unwrap();
    let o = oadev(&out.gyro[0], 10.0, &TauSet::Samples(vec![10, 100, 1000])).unwrap();
    let floor = flicker_floor(0.01);
    for (t, a) in o.tau.iter().zip(&o.adev) {
        assert!(rel(*a, floor) < 0.25, "tau {t}: {a} vs {floor}");
    }
}

struct Recovered {
    n: Option<f64>,
    b: Option<f64>,
    k: Option<f64>,
}

fn recover(g: &GyroErrorModel, fs: f64, seed: u64) -> Recovered {
    let out = simulate(&sim(Profile::Static, g.clone(), fs, 3.0 * 3600.0, 1, seed)).unwrap();
    let av = oadev(&out.gyro[0], fs, &TauSet::Octave).unwrap();
    let c = fit_coefficients(&av).unwrap();
    Recovered {
        n: c.n_deg_per_sqrt_h,
        b: c.b_deg_per_h,
        k: c.k_deg_per_h_1p5,
    }
}

fn check(name: &str, got: Option<f64>, want: f64, tol: f64) {
    let got = got.unwrap_or_else(|| panic!("{name}: not identified, {want} went in"));
    assert!(
        rel(got, want) < tol,
        "{name}: {got} vs {want} (tolerance {tol})"
    );
}

#[test]
fn allan_gives_back_n_b_k_of_a_three_hour_record() {
    // N, B and K all visible on a 3-hour record at 100 Hz: the N line meets the
    // 0.6643 B floor near 0.2 s and the K line leaves it near 8 s. The tolerances
    // are statistical, not a property of one seed: over seeds 1..20 the fitted N
    // stayed within 0.7 %, B within 1.8 %, and K ranged from -8.7 % to +6.7 %
    // (standard deviation about 4 %), so 10 % on K is about 2.5 standard deviations.
    let g = GyroErrorModel {
        bias_instability_deg_per_h: 20.0,
        rrw_deg_per_h_1p5: 500.0,
        ..Default::default()
    }
    .with_arw_deg_per_sqrt_h(0.1);
    for seed in [1, 2, 3] {
        let r = recover(&g, 100.0, seed);
        check("N", r.n, 0.1, 0.10);
        check("B", r.b, 20.0, 0.25);
        check("K", r.k, 500.0, 0.10);
    }
}

#[test]
fn presets_give_back_their_n_and_b() {
    for name in PRESET_NAMES {
        let p = preset(name).unwrap();
        let r = recover(&p.gyro, p.fs_hz.min(100.0), 11);
        check(name, r.n, p.gyro.arw_deg_per_sqrt_h(), 0.10);
        check(name, r.b, p.gyro.bias_instability_deg_per_h, 0.25);
    }
}

#[test]
fn rate_table_profiles() {
    let none = GyroErrorModel::default();
    let rot = simulate(&sim(
        Profile::named("rotation").unwrap(),
        none.clone(),
        50.0,
        10.0,
        2,
        0,
    ))
    .unwrap();
    assert!(rot.truth_gyro.iter().flatten().all(|&w| w == 10.0));
    assert_eq!(rot.time.len(), 500);
    assert_eq!(rot.gyro.len(), 2);
    assert!(rot.accel.is_none() && rot.nav.is_none());

    let sw = simulate(&sim(
        Profile::named("swing").unwrap(),
        none.clone(),
        100.0,
        50.0,
        1,
        0,
    ))
    .unwrap();
    let w = &sw.truth_gyro[0];
    let max = w.iter().cloned().fold(f64::MIN, f64::max);
    assert!(rel(max, 10.0) < 1e-3);
    let crossings = w.windows(2).filter(|p| p[0] < 0.0 && p[1] >= 0.0).count();
    assert_eq!(crossings, 19); // 0.4 Hz over 50 s: 20 periods, the first starts at t = 0

    // Log chirp: total phase 2 pi f0 T (k - 1) / ln k; count upward zero crossings.
    let dur = 200.0;
    let sweep = simulate(&sim(
        Profile::named("sweep").unwrap(),
        none,
        100.0,
        dur,
        1,
        0,
    ))
    .unwrap();
    let w = &sweep.truth_gyro[0];
    let k: f64 = 500.0;
    let cycles = 0.01 * dur * (k - 1.0) / k.ln();
    let up = w.windows(2).filter(|p| p[0] < 0.0 && p[1] >= 0.0).count() as f64;
    assert!((up - cycles).abs() <= 1.5, "{up} vs {cycles}");
    // The last second oscillates near 5 Hz: about 5 upward crossings.
    let last = &w[w.len() - 100..];
    let c = last
        .windows(2)
        .filter(|p| p[0] < 0.0 && p[1] >= 0.0)
        .count();
    assert!((4..=6).contains(&c), "{c}");
}

/// A plain strapdown integration of the truth rates and specific forces, in the
/// frames of the module doc: attitude by the rotation vector of the mean of the
/// rates at both ends of the interval, velocity and position by the trapezoid rule.
#[test]
fn vehicle_truth_is_consistent_with_a_strapdown_integration() {
    let fs = 200.0;
    let s = Simulation::from_preset(Profile::Vehicle, "tactical", fs, 400.0, 3, 5).unwrap();
    let out = simulate(&s).unwrap();
    let (w, f, nav) = (
        &out.truth_gyro,
        out.truth_accel.as_ref().unwrap(),
        out.nav.as_ref().unwrap(),
    );
    let dt = 1.0 / fs;
    let n = out.time.len();
    let euler = |k: usize| {
        [
            nav.attitude_deg[0][k].to_radians(),
            nav.attitude_deg[1][k].to_radians(),
            nav.attitude_deg[2][k].to_radians(),
        ]
    };
    let dcm = |e: [f64; 3]| {
        let (sf, cf, st, ct, sp, cp) = (
            e[0].sin(),
            e[0].cos(),
            e[1].sin(),
            e[1].cos(),
            e[2].sin(),
            e[2].cos(),
        );
        [
            [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf],
        ]
    };
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    };
    let rot = |phi: [f64; 3]| {
        // Rodrigues: exp([phi x]).
        let a = (phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]).sqrt();
        let k = if a > 0.0 {
            [phi[0] / a, phi[1] / a, phi[2] / a]
        } else {
            [0.0; 3]
        };
        let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
        let kx2 = mul(kx, kx);
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = if i == j { 1.0 } else { 0.0 }
                    + a.sin() * kx[i][j]
                    + (1.0 - a.cos()) * kx2[i][j];
            }
        }
        r
    };
    let mut c = dcm(euler(0));
    let mut v = [0.0; 3];
    let mut p = [0.0; 3];
    let mut max_turn: f64 = 0.0;
    for k in 1..n {
        let phi = [0, 1, 2].map(|i| 0.5 * (w[i][k - 1] + w[i][k]).to_radians() * dt);
        let fn0 = [0, 1, 2].map(|i| (0..3).map(|j| c[i][j] * f[j][k - 1]).sum::<f64>());
        c = mul(c, rot(phi));
        let fn1 = [0, 1, 2].map(|i| (0..3).map(|j| c[i][j] * f[j][k]).sum::<f64>());
        let g = [0.0, 0.0, GRAVITY];
        let v_new = [0, 1, 2].map(|i| v[i] + dt * (0.5 * (fn0[i] + fn1[i]) + g[i]));
        for i in 0..3 {
            p[i] += 0.5 * dt * (v[i] + v_new[i]);
        }
        v = v_new;
        max_turn = max_turn.max(w[2][k].abs());
    }
    let last = n - 1;
    let truth_c = dcm(euler(last));
    let mut err: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            err = err.max((c[i][j] - truth_c[i][j]).abs());
        }
    }
    assert!(err < 1e-4, "attitude error {err}");
    for i in 0..3 {
        assert!(
            (v[i] - nav.velocity_m_per_s[i][last]).abs() < 0.02,
            "velocity {i}: {} vs {}",
            v[i],
            nav.velocity_m_per_s[i][last]
        );
        assert!(
            (p[i] - nav.position_m[i][last]).abs() < 1.0,
            "position {i}: {} vs {}",
            p[i],
            nav.position_m[i][last]
        );
    }
    // It really drives and turns: hundreds of metres, yaw rates above 10 deg/s.
    let dist = (nav.position_m[0][last].powi(2) + nav.position_m[1][last].powi(2)).sqrt();
    assert!(
        dist > 100.0 && max_turn > 10.0,
        "{dist} m, {max_turn} deg/s"
    );
    assert!(out.gyro.len() == 3 && out.accel.as_ref().unwrap().len() == 3);
    // At rest the accelerometer truth is -g on the down axis.
    assert!((f[2][0] + GRAVITY).abs() < 1e-12 && f[0][0].abs() < 1e-12);
}

#[test]
fn invalid_simulations_are_errors() {
    let ok = Simulation::from_preset(Profile::Static, "3dm-10a", 100.0, 1.0, 1, 0).unwrap();
    assert!(simulate(&ok).is_ok());
    assert!(matches!(
        simulate(&Simulation {
            fs: 0.0,
            ..ok.clone()
        }),
        Err(Error::SampleRate(_))
    ));
    assert!(
        simulate(&Simulation {
            duration_s: -1.0,
            ..ok.clone()
        })
        .is_err()
    );
    assert!(
        simulate(&Simulation {
            axes: 4,
            ..ok.clone()
        })
        .is_err()
    );
    assert!(
        simulate(&Simulation {
            axes: 0,
            ..ok.clone()
        })
        .is_err()
    );
    assert!(
        simulate(&Simulation {
            profile: Profile::Vehicle,
            ..ok.clone()
        })
        .is_err()
    );
    assert!(
        simulate(&Simulation {
            profile: Profile::named("sweep").unwrap(),
            fs: 8.0,
            ..ok.clone()
        })
        .is_err()
    );
    let mut neg = ok.clone();
    neg.gyro.arw_deg_per_sqrt_s = -1.0;
    assert!(simulate(&neg).is_err());
    assert!(preset("mpu-6050").is_err());
    assert!(Profile::named("loop").is_err());
}
