//! Results do not depend on the number of threads, nor on the run: the axes
//! of `denoise_axes` and `decompose_axes` in rayon pools of 1 and 2 threads
//! (on the calling thread without the `parallel` feature)
//! give the same bits as each axis alone on the calling thread, and a second
//! run gives the same bits again.

use iemd_core::{Config, Denoised, Scheme, decompose, decompose_axes, denoise, denoise_axes};

fn axes(n: usize) -> Vec<Vec<f64>> {
    let mut s = 7u64;
    (0..3)
        .map(|a| {
            (0..n)
                .map(|i| {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                    (a + 1) as f64 * (0.02 * i as f64).sin() + 0.5 * u
                })
                .collect()
        })
        .collect()
}

/// `f()` in a rayon pool of `threads` threads; built without the `parallel`
/// feature there is no pool and `f` runs on the calling thread.
fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    #[cfg(feature = "parallel")]
    return rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f);
    #[cfg(not(feature = "parallel"))]
    {
        let _ = threads;
        f()
    }
}

fn bits(d: &Denoised) -> Vec<u64> {
    d.denoised
        .iter()
        .chain(d.imfs.iter().flatten())
        .chain(&d.residue)
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn denoise_is_bit_identical_across_pools_and_runs() {
    let data = axes(2000);
    let refs: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
    for scheme in [Scheme::Iemd, Scheme::Paper] {
        let mut cfg = Config::default();
        cfg.denoise.scheme = scheme;
        let alone: Vec<Vec<u64>> = refs
            .iter()
            .map(|x| bits(&denoise(x, 100.0, &cfg).unwrap()))
            .collect();
        for threads in [1, 2, 2] {
            let out = in_pool(threads, || denoise_axes(&refs, 100.0, &cfg).unwrap());
            let got: Vec<Vec<u64>> = out.iter().map(bits).collect();
            assert!(got == alone, "{scheme:?} with {threads} threads differs");
            // The reports too (risks, models), through their JSON.
            for (d, x) in out.iter().zip(&refs) {
                let again = denoise(x, 100.0, &cfg).unwrap();
                assert_eq!(
                    serde_json::to_string(&d.report).unwrap(),
                    serde_json::to_string(&again.report).unwrap()
                );
            }
        }
    }
}

#[test]
fn decompose_is_bit_identical_across_pools() {
    let data = axes(20_000);
    let refs: Vec<&[f64]> = data.iter().map(Vec::as_slice).collect();
    let cfg = Config::default().emd;
    let alone: Vec<_> = refs.iter().map(|x| decompose(x, &cfg).unwrap()).collect();
    for threads in [1, 2] {
        let out = in_pool(threads, || decompose_axes(&refs, &cfg).unwrap());
        // PartialEq on f64 vectors: equal values; to_bits for -0.0 vs 0.0.
        for (a, b) in out.iter().zip(&alone) {
            assert_eq!(a.diagnostics, b.diagnostics);
            let ab: Vec<u64> = a.imfs.iter().flatten().map(|v| v.to_bits()).collect();
            let bb: Vec<u64> = b.imfs.iter().flatten().map(|v| v.to_bits()).collect();
            assert!(ab == bb, "{threads} threads");
        }
    }
}
