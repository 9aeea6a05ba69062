use super::*;
use std::f64::consts::PI;

/// Deterministic standard normal samples (splitmix64 + Box-Muller), test-only.
pub(crate) fn gauss(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    let mut next = || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (u1, u2) = (next().max(1e-300), next());
            (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
        })
        .collect()
}

fn rel_reconstruction_error(x: &[f64], d: &Decomposition) -> f64 {
    let y = d.reconstruct();
    let num: f64 = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    let den: f64 = x.iter().map(|a| a * a).sum::<f64>().sqrt();
    num / den.max(f64::MIN_POSITIVE)
}

fn test_signals() -> Vec<(&'static str, Vec<f64>)> {
    let n = 6000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 100.0).collect();
    vec![
        ("random", gauss(n, 1)),
        (
            "tonal",
            t.iter()
                .map(|&t| (2.0 * PI * 3.0 * t).sin() + 0.3 * (2.0 * PI * 0.2 * t).cos())
                .collect(),
        ),
        (
            "chirp",
            t.iter()
                .map(|&t| (2.0 * PI * (0.1 * t + 0.04 * t * t)).sin())
                .collect(),
        ),
        (
            "step",
            t.iter()
                .zip(gauss(n, 2))
                .map(|(&t, e)| if t > 30.0 { 5.0 } else { -1.0 } + 0.1 * e)
                .collect(),
        ),
    ]
}

#[test]
fn reconstruction_is_exact_for_every_stop_rule() {
    let rules = [
        StopRule::default(),
        StopRule::Cauchy { sd: 0.2 },
        StopRule::SNumber { s: 4 },
        StopRule::Fixed { siftings: 10 },
    ];
    for (name, x) in test_signals() {
        for stop in rules {
            let cfg = EmdConfig {
                stop,
                ..EmdConfig::default()
            };
            let d = decompose(&x, &cfg).unwrap();
            assert!(d.n_imfs() >= 1, "{name} {stop:?}: {} IMFs", d.n_imfs());
            let e = rel_reconstruction_error(&x, &d);
            assert!(e < 1e-12, "{name} {stop:?}: relative error {e:e}");
            assert_eq!(d.diagnostics.len(), d.n_imfs());
        }
    }
}

#[test]
fn criterion_stopped_imfs_are_proper() {
    for (name, x) in test_signals() {
        // The rules that include the proper-IMF condition (Cauchy's does not).
        let rilling = StopRule::Rilling {
            theta1: 0.05,
            theta2: 0.5,
            alpha: 0.05,
        };
        for stop in [rilling, StopRule::SNumber { s: 4 }] {
            let cfg = EmdConfig {
                stop,
                ..EmdConfig::default()
            };
            let d = decompose(&x, &cfg).unwrap();
            for (i, diag) in d.diagnostics.iter().enumerate() {
                if diag.stop == SiftStop::Criterion {
                    assert!(
                        diag.extrema.abs_diff(diag.zero_crossings) <= 1,
                        "{name} {stop:?} IMF {}: {diag:?}",
                        i + 1
                    );
                }
            }
        }
    }
}

#[test]
fn fixed_rule_sifts_exactly_that_often() {
    let x = gauss(3000, 9);
    let cfg = EmdConfig {
        stop: StopRule::Fixed { siftings: 7 },
        ..EmdConfig::default()
    };
    let d = decompose(&x, &cfg).unwrap();
    for diag in &d.diagnostics {
        if diag.stop == SiftStop::Criterion {
            assert_eq!(diag.siftings, 7);
        }
    }
}

#[test]
fn cap_is_recorded_not_an_error() {
    let x = gauss(4000, 3);
    let cfg = EmdConfig {
        stop: StopRule::Rilling {
            theta1: 1e-9,
            theta2: 1e-9,
            alpha: 0.0,
        },
        max_siftings: 3,
        ..EmdConfig::default()
    };
    let d = decompose(&x, &cfg).unwrap();
    assert!(d.diagnostics.iter().any(|g| g.stop == SiftStop::Cap));
    assert!(d.diagnostics.iter().all(|g| g.siftings <= 3));
    assert!(rel_reconstruction_error(&x, &d) < 1e-12);
}

fn corr(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

#[test]
fn separates_two_tones() {
    let fs = 100.0;
    let n = 6000;
    let fast: Vec<f64> = (0..n)
        .map(|i| (2.0 * PI * 5.0 * i as f64 / fs).sin())
        .collect();
    let slow: Vec<f64> = (0..n)
        .map(|i| 0.5 * (2.0 * PI * 0.5 * i as f64 / fs).sin())
        .collect();
    let x: Vec<f64> = fast.iter().zip(&slow).map(|(a, b)| a + b).collect();
    let d = decompose(&x, &EmdConfig::default()).unwrap();
    // Away from the ends (5 s each side).
    let core = 500..n - 500;
    let best = |target: &[f64]| -> (usize, f64) {
        d.imfs
            .iter()
            .enumerate()
            .map(|(i, imf)| (i, corr(&imf[core.clone()], &target[core.clone()])))
            .fold((0, f64::MIN), |acc, v| if v.1 > acc.1 { v } else { acc })
    };
    let (i_fast, c_fast) = best(&fast);
    let (i_slow, c_slow) = best(&slow);
    assert_ne!(i_fast, i_slow);
    assert!(c_fast >= 0.99, "fast tone correlation {c_fast}");
    assert!(c_slow >= 0.99, "slow tone correlation {c_slow}");
}

#[test]
fn edge_inputs_give_documented_results() {
    assert_eq!(
        decompose(&[], &EmdConfig::default()),
        Err(Error::EmptyInput)
    );
    let cases: Vec<Vec<f64>> = vec![
        vec![1.0],
        vec![1.0, 2.0],
        vec![1.0, 3.0, 2.0],
        vec![4.0; 100],
        (0..100).map(|i| i as f64 * 0.5).collect(),
        vec![0.0, 1.0, 1.0, 1.0, 0.0],
    ];
    for x in cases {
        let d = decompose(&x, &EmdConfig::default()).unwrap();
        assert_eq!(d.n_imfs(), 0, "{x:?}");
        assert_eq!(d.residue, x);
    }
    // Plateaus throughout: still decomposes and reconstructs.
    let x: Vec<f64> = (0..2000)
        .map(|i| ((i / 7) % 5) as f64 - ((i / 30) % 3) as f64)
        .collect();
    let d = decompose(&x, &EmdConfig::default()).unwrap();
    assert!(d.n_imfs() >= 1);
    assert!(rel_reconstruction_error(&x, &d) < 1e-12);
    // Non-finite input is an error naming the index.
    let mut y = vec![0.0, 1.0, -1.0, 2.0];
    y[2] = f64::NAN;
    assert!(matches!(
        decompose(&y, &EmdConfig::default()),
        Err(Error::NonFinite { index: 2, .. })
    ));
}

#[test]
fn short_signals_never_panic() {
    for n in 0..40 {
        for seed in 0..5 {
            let x = gauss(n, seed);
            let _ = decompose(&x, &EmdConfig::default());
        }
    }
}

#[test]
fn max_imfs_is_respected() {
    let x = gauss(5000, 4);
    let cfg = EmdConfig {
        max_imfs: Some(3),
        ..EmdConfig::default()
    };
    let d = decompose(&x, &cfg).unwrap();
    assert_eq!(d.n_imfs(), 3);
    assert_eq!(d.stop, DecompositionStop::MaxImfs);
    assert!(rel_reconstruction_error(&x, &d) < 1e-12);
}

#[test]
fn axes_match_single_calls() {
    let axes: Vec<Vec<f64>> = (0..3).map(|s| gauss(5000, 10 + s)).collect();
    let refs: Vec<&[f64]> = axes.iter().map(|v| v.as_slice()).collect();
    let multi = decompose_axes(&refs, &EmdConfig::default()).unwrap();
    for (x, d) in axes.iter().zip(&multi) {
        assert_eq!(&decompose(x, &EmdConfig::default()).unwrap(), d);
    }
    let short = [0.0; 3];
    let bad: Vec<&[f64]> = vec![&axes[0], &short];
    assert!(matches!(
        decompose_axes(&bad, &EmdConfig::default()),
        Err(Error::AxisLength { axis: 1, .. })
    ));
}

#[test]
fn tiny_oscillation_on_a_huge_offset_terminates() {
    let x: Vec<f64> = (0..500).map(|i| 1e6 + 1e-3 * (i as f64).sin()).collect();
    let d = decompose(&x, &EmdConfig::default()).unwrap();
    assert!(d.n_imfs() < 12, "{} IMFs, stop {:?}", d.n_imfs(), d.stop);
    assert!(rel_reconstruction_error(&x, &d) < 1e-12);
}

#[test]
fn stored_decomposition_spills_and_matches() {
    let x: Vec<f64> = (0..5000)
        .map(|i| ((i * 7919 % 1013) as f64 / 1013.0 - 0.5) + (i as f64 * 0.01).sin())
        .collect();
    let cfg = EmdConfig::default();
    let d = decompose(&x, &cfg).unwrap();
    // One IMF's worth of budget: IMF_1 in memory, the rest in the file.
    let s = decompose_stored(&x, &cfg, 8 * x.len()).unwrap();
    assert!(s.imfs.spilled() && d.n_imfs() > 3);
    assert_eq!(s.diagnostics, d.diagnostics);
    assert_eq!(s.residue, d.residue);
    assert_eq!(s.imfs.into_vecs().unwrap(), d.imfs);
}

#[test]
fn the_tile_passes_compiled_for_this_processor_match_the_baseline_build() {
    // The passes run the clone the processor's features choose (AVX2 where
    // it has it); their bodies called here are this test's baseline build.
    // Tiles of 4096 and of 4093 samples (a remainder past the blocks of 4),
    // with and without ties.
    let (h, u) = (gauss(8189, 5), gauss(8189, 6));
    let l: Vec<f64> = u.iter().map(|v| v - 0.3).collect();
    let coarse: Vec<f64> = h.iter().map(|v| (v * 2.0).round() / 2.0).collect();
    for h in [&h, &coarse] {
        for r in [0..4096, 4096..8189] {
            let (h, m) = (&h[r.clone()], &l[r.clone()]);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let fresh = || Ties {
                any: false,
                prev: f64::NAN,
            };
            let (mut out, mut out0) = (vec![0.0; h.len()], vec![0.0; h.len()]);
            let (mut me, mut en, mut ties) = ([0.1; 4], [0.2; 4], fresh());
            cauchy_pass(&mut out, h, m, &mut me, &mut en, &mut ties);
            let (mut me0, mut en0, mut ties0) = ([0.1; 4], [0.2; 4], fresh());
            difference_blocks(&mut out0, h, m, &mut ties0, |j, hv, mv| {
                me0[j] += mv * mv;
                en0[j] += hv * hv;
            });
            assert_eq!(bits(&out), bits(&out0));
            assert_eq!((bits(&me), bits(&en)), (bits(&me0), bits(&en0)));
            assert_eq!(
                (ties.any, ties.prev.to_bits()),
                (ties0.any, ties0.prev.to_bits())
            );
            // And the sums are those of one loop over the samples by lane.
            let (mut me1, mut en1) = ([0.1f64; 4], [0.2f64; 4]);
            for k in 0..h.len() {
                me1[k % 4] += m[k] * m[k];
                en1[k % 4] += h[k] * h[k];
            }
            assert_eq!((bits(&me), bits(&en)), (bits(&me1), bits(&en1)));
            let (mut out, mut out0) = (vec![0.0; h.len()], vec![0.0; h.len()]);
            let (mut ties, mut ties0) = (fresh(), fresh());
            difference_pass(&mut out, h, m, &mut ties);
            difference_blocks(&mut out0, h, m, &mut ties0, |_, _, _| {});
            assert_eq!(bits(&out), bits(&out0));
            assert_eq!(ties.any, ties0.any);
            let (mut lm, mut lm0) = (u[r.clone()].to_vec(), u[r.clone()].to_vec());
            let uu: Vec<f64> = lm.iter().map(|v| v + 0.5).collect();
            let a = rilling_pass(&uu, &mut lm, 0.05, 0.5);
            let a0 = rilling_counts(&uu, &mut lm0, 0.05, 0.5);
            assert_eq!(a, a0);
            assert_eq!(bits(&lm), bits(&lm0));
        }
    }
}
