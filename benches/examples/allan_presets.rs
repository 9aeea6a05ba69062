//! The noise coefficients recovered from a 3-hour static simulation of each preset
//! against those that went in (least-squares fit and slope readings), over seeds.
//! `cargo run --release -p iemd-benches --example allan_presets [SEEDS]`

use iemd_core::allan::{TauSet, noise_coefficients};
use iemd_core::simulate::{PRESET_NAMES, Profile, Simulation, preset, simulate};

fn show(v: Option<f64>) -> String {
    v.map_or("n/i".to_string(), |v| format!("{v:.4}"))
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    println!(
        "preset    fs_Hz seed | fit N deg/h^0.5, B deg/h, K deg/h^1.5 (Q deg, R deg/h^2) | slope N, B, K"
    );
    for name in PRESET_NAMES {
        let p = preset(name).unwrap();
        let g = &p.gyro;
        println!(
            "{name:9} in: N {:.4} B {:.4} K {:.4} R {:.4} LSB {} deg/s",
            g.arw_deg_per_sqrt_h(),
            g.bias_instability_deg_per_h,
            g.rrw_deg_per_h_1p5,
            g.rate_ramp_deg_per_h2,
            g.lsb_deg_per_s
        );
        for seed in 1..=seeds {
            let sim =
                Simulation::from_preset(Profile::Static, name, p.fs_hz, 3.0 * 3600.0, 1, seed)
                    .unwrap();
            let y = simulate(&sim).unwrap().gyro.remove(0);
            let r = noise_coefficients(&y, p.fs_hz, &TauSet::Octave).unwrap();
            let (c, s) = (&r.coefficients, &r.readings);
            println!(
                "{name:9} {:5} {seed:4} | N {} B {} K {} (Q {} R {}) | N {} B {} K {}",
                p.fs_hz,
                show(c.n_deg_per_sqrt_h),
                show(c.b_deg_per_h),
                show(c.k_deg_per_h_1p5),
                show(c.q_deg),
                show(c.r_deg_per_h2),
                show(s.n_deg_per_sqrt_h),
                if s.b_floor_reached {
                    show(s.b_deg_per_h)
                } else {
                    format!("<={}", show(s.b_deg_per_h))
                },
                show(s.k_deg_per_h_1p5)
            );
        }
    }
}
