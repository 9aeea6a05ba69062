//! The fuzz targets without libFuzzer, for a stable toolchain: seeded random
//! inputs for a bounded time, or replay of saved inputs.
//!
//!   cargo run --release --example stable_driver -- csv_reader 60 [SEED]
//!   cargo run --release --example stable_driver -- denoise 60 [SEED]
//!   cargo run --release --example stable_driver -- csv_reader --replay FILE...
//!
//! Not coverage-guided: inputs come from generators that aim at the edge
//! cases (table text from a small alphabet of digits, separators, signs,
//! `nan`, `inf`, comments and quotes; series of constants, steps, tiny, huge
//! and subnormal values with NaN and inf sprinkled in), and half of them are
//! raw random bytes. A panic is caught, the input written to
//! `artifacts/<target>/crash-<n>` (bytes for raw inputs, the decoded input's
//! Debug form otherwise), and the driver exits 1 at the end.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use iemd_fuzz::{DenoiseInput, MAX_SAMPLES};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn below(rng: &mut ChaCha8Rng, n: u64) -> u64 {
    rng.next_u64() % n.max(1)
}

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn raw_bytes(rng: &mut ChaCha8Rng, max: u64) -> Vec<u8> {
    let n = below(rng, max);
    (0..n).map(|_| rng.next_u64() as u8).collect()
}

/// Table-like text: a selector byte (file name and request), then lines of
/// fields from a small alphabet.
fn table_bytes(rng: &mut ChaCha8Rng) -> Vec<u8> {
    const FIELDS: &[&str] = &[
        "0",
        "1",
        "-2.5",
        "1e3",
        "3.25",
        "nan",
        "NaN",
        "inf",
        "-inf",
        "",
        " ",
        "x",
        "gx",
        "b",
        "time",
        "t",
        "Time (s)",
        "timestamp",
        "\"1,5\"",
        "\"",
        "1e400",
        "-0",
        "0.01",
        "#c",
        "\u{feff}",
        "\u{e9}",
        "1_0",
        "+4",
        ".5",
        "5.",
    ];
    const SEPS: &[&str] = &[",", "\t", " ", "  ", ";", ", "];
    let mut out = vec![rng.next_u64() as u8];
    if below(rng, 8) == 0 {
        out.extend_from_slice(b"\xEF\xBB\xBF");
    }
    let rows = below(rng, 40);
    let width = 1 + below(rng, 5);
    let sep = SEPS[below(rng, SEPS.len() as u64) as usize];
    for r in 0..rows {
        let w = if below(rng, 10) == 0 {
            1 + below(rng, 6)
        } else {
            width
        };
        for c in 0..w {
            if c > 0 {
                out.extend_from_slice(sep.as_bytes());
            }
            // Mostly numbers, so that some tables get past the header.
            if r > 0 && below(rng, 4) != 0 {
                let v = (unit(rng) - 0.5) * 10f64.powi(below(rng, 8) as i32 - 3);
                out.extend_from_slice(
                    format!("{}", if c == 0 { r as f64 / 100.0 } else { v }).as_bytes(),
                );
            } else {
                out.extend_from_slice(FIELDS[below(rng, FIELDS.len() as u64) as usize].as_bytes());
            }
        }
        out.extend_from_slice(if below(rng, 6) == 0 { b"\r\n" } else { b"\n" });
        if below(rng, 15) == 0 {
            out.push(rng.next_u64() as u8);
        }
    }
    out
}

/// A series aimed at the numerical edge cases.
fn series(rng: &mut ChaCha8Rng) -> Vec<f64> {
    let n = if below(rng, 4) == 0 {
        below(rng, 80)
    } else {
        64 + below(rng, MAX_SAMPLES as u64 - 64)
    } as usize;
    let scale = [1.0, 1e-12, 1e-300, 1e-310, 1e6, 1e150, 5e-324][below(rng, 7) as usize];
    let offset = [0.0, 0.0, 1e6, -3.0, 1e-3][below(rng, 5) as usize];
    let kind = below(rng, 6);
    let f = 0.5 * unit(rng);
    let mut x: Vec<f64> = (0..n)
        .map(|i| {
            let e = unit(rng) - 0.5;
            offset
                + scale
                    * match kind {
                        0 => e,
                        1 => 1.0,
                        2 => {
                            if i >= n / 2 {
                                1.0
                            } else {
                                0.0
                            }
                        }
                        3 => (f * i as f64).sin() + 0.1 * e,
                        4 => (e * 4.0).round(),
                        _ => {
                            if i % 2 == 0 {
                                1.0
                            } else {
                                -1.0
                            }
                        }
                    }
        })
        .collect();
    // Gaps: single samples and runs.
    for _ in 0..below(rng, 4) {
        if n == 0 {
            break;
        }
        let at = below(rng, n as u64) as usize;
        let len = 1 + below(rng, 6) as usize;
        let v = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][below(rng, 3) as usize];
        x[at..(at + len).min(n)].iter_mut().for_each(|s| *s = v);
    }
    x
}

fn denoise_input(rng: &mut ChaCha8Rng) -> DenoiseInput {
    DenoiseInput {
        samples: series(rng),
        scheme: rng.next_u64() as u8,
        smoother: below(rng, 2) == 0,
        ar_max_order: rng.next_u64() as u8,
        fill_gaps: (below(rng, 2) == 0).then(|| below(rng, 8) as u8),
        max_siftings: rng.next_u64() as u8,
        fs: [100.0, 1e-3, 1e300, 300.0][below(rng, 4) as usize],
    }
}

enum Input {
    Bytes(Vec<u8>),
    Decoded(DenoiseInput),
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: stable_driver csv_reader|denoise SECONDS [SEED] | TARGET --replay FILE...";
    let target = args.first().expect(usage).clone();
    let run: fn(&[u8]) = match target.as_str() {
        "csv_reader" => iemd_fuzz::csv_reader,
        "denoise" => iemd_fuzz::denoise,
        _ => panic!("{usage}"),
    };
    // Quiet panics: each is reported once, below.
    std::panic::set_hook(Box::new(|_| {}));
    if args.get(1).map(String::as_str) == Some("--replay") {
        let mut failed = 0;
        for f in &args[2..] {
            let data = std::fs::read(f).expect("readable input");
            let ok = catch_unwind(|| run(&data)).is_ok();
            println!("{f}: {}", if ok { "ok" } else { "PANIC" });
            failed += (!ok) as usize;
        }
        std::process::exit((failed > 0) as i32);
    }
    let secs: u64 = args.get(1).and_then(|s| s.parse().ok()).expect(usage);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dir = PathBuf::from("artifacts").join(&target);
    let (t0, limit) = (Instant::now(), Duration::from_secs(secs));
    let (mut runs, mut crashes) = (0u64, 0u64);
    while t0.elapsed() < limit {
        let input = match (target.as_str(), below(&mut rng, 2)) {
            ("csv_reader", 0) => Input::Bytes(table_bytes(&mut rng)),
            ("denoise", 0) => Input::Decoded(denoise_input(&mut rng)),
            _ => Input::Bytes(raw_bytes(&mut rng, 4096)),
        };
        let (ok, saved) = match input {
            Input::Bytes(b) => (catch_unwind(|| run(&b)).is_ok(), b),
            Input::Decoded(d) => {
                let text = format!("{d:?}").into_bytes();
                (
                    catch_unwind(AssertUnwindSafe(|| iemd_fuzz::denoise_input(d))).is_ok(),
                    text,
                )
            }
        };
        runs += 1;
        if !ok {
            crashes += 1;
            std::fs::create_dir_all(&dir).expect("artifacts directory");
            let path = dir.join(format!("crash-{seed}-{runs}"));
            std::fs::write(&path, saved).expect("artifact written");
            println!("PANIC: input saved to {}", path.display());
        }
    }
    println!(
        "{target}: {runs} inputs in {:.0} s (seed {seed}), {crashes} panics",
        t0.elapsed().as_secs_f64()
    );
    std::process::exit((crashes > 0) as i32);
}
