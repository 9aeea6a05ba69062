//! Times the steady-state Riccati solve (`StateSpace::steady_state`) of four
//! AR + white noise models: an AR(8) and an AR(10) fitted to a 0.4 Hz swing
//! (a stream's and the offline `ar` scheme's; nearly unit-root, the slow
//! case), an AR(2), and an AR(10) of a stream of that swing at 1 kHz. A
//! stream's refit solves a few tens of them (the ladder's search for each
//! faster filter's process noise).
//! `cargo run --release -p iemd-benches --example ss_time`

use iemd_core::kalman::StateSpace;
use iemd_core::model::ArModel;
use std::time::Instant;

fn main() {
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
                1.2085946784363788,
                -0.24604268254621048,
                -0.059896240035086146,
                0.015821886761910098,
                0.1581070868885286,
                0.015759507562449857,
                -0.05991999753688526,
                -0.246262577353631,
                1.2084912137240305,
                -0.999762509925869,
            ],
            1.14e-6,
            0.0881,
        ),
        (&[0.9, -0.2], 0.01, 0.09),
        // A stream's model of the swing at 1 kHz.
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
            2.064115118338373e-05,
            0.8978316161127051,
        ),
    ];
    let mut checksum = 0.0;
    for (phi, q, r) in models {
        let reps = 2000;
        let t0 = Instant::now();
        for k in 0..reps {
            // q moved a little each time, as the ladder's search moves it.
            let ar = ArModel {
                phi: phi.to_vec(),
                sigma2: q * (1.0 + k as f64 * 1e-3),
            };
            checksum += StateSpace { ar, r }.steady_state().gain();
        }
        println!(
            "AR({:2}): {:.1} us per steady state",
            phi.len(),
            t0.elapsed().as_secs_f64() / reps as f64 * 1e6
        );
    }
    println!("checksum {checksum:e}");
}
