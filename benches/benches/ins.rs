//! Per-step cost of the strapdown mechanisation: `Ins::step` with the full WGS-84 model
//! (Earth and transport rate, geodetic position) and with the flat-earth model, and the
//! gyro-only `attitude_step`, each over 1000 samples of a swinging, accelerating IMU at
//! 100 Hz (criterion reports the time per 1000 steps).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use iemd_core::ins::{Ins, InsConfig, State, UnitQuaternion, attitude_step};

const N: usize = 1000;
const DT: f64 = 0.01;

/// Rates (rad/s) and specific forces (m/s^2) of a swinging, accelerating IMU.
fn samples() -> Vec<([f64; 3], [f64; 3])> {
    (0..N)
        .map(|k| {
            let t = k as f64 * DT;
            let s = (std::f64::consts::TAU * 0.4 * t).sin();
            (
                [0.2 * s, -0.1 * s, 0.3 + 0.05 * s],
                [0.5 * s, 0.2, -9.8 + 0.1 * s],
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let xs = samples();
    let mut g = c.benchmark_group("ins_1000_steps");
    for (name, cfg, pos) in [
        ("step_wgs84", InsConfig::default(), [0.8, 0.2, 100.0]),
        ("step_flat", InsConfig::flat(9.80665), [0.0; 3]),
    ] {
        let ins = Ins::new(cfg).unwrap();
        let mut st0 = State::new(
            UnitQuaternion::from_euler_angles(0.05, -0.1, 1.2),
            [10.0, 1.0, 0.0],
            pos,
        );
        st0.prime(&ins, xs[0].0, xs[0].1);
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut st = st0;
                for &(w, f) in &xs {
                    ins.step(&mut st, black_box(w), black_box(f), DT);
                }
                st
            })
        });
    }
    g.bench_function("attitude_step", |b| {
        b.iter(|| {
            let mut q = UnitQuaternion::from_euler_angles(0.05, -0.1, 1.2);
            for k in 1..N {
                q = attitude_step(q, black_box(xs[k - 1].0), black_box(xs[k].0), DT);
            }
            q
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
