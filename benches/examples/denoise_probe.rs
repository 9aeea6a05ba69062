//! Times each scheme on a given synthetic input (diagnostic).
use iemd_core::{Config, Scheme, denoise};
use std::time::Instant;
fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    let x: Vec<f64> = match which.as_str() {
        "offset" => (0..500).map(|i| 1e6 + 1e-3 * (i as f64).sin()).collect(),
        "tiny" => vec![1e-12; 500],
        _ => vec![3.0; 500],
    };
    let t = Instant::now();
    let d = iemd_core::decompose(&x, &Config::default().emd).unwrap();
    println!(
        "decompose {:.3} s {} IMFs",
        t.elapsed().as_secs_f64(),
        d.imfs.len()
    );
    let t = Instant::now();
    let f = iemd_core::kalman::fit_ar_plus_noise(&x, 1, 10, 60000);
    println!(
        "ar fit {:.3} s {:?}",
        t.elapsed().as_secs_f64(),
        f.map(|f| (f.model.ar.order(), f.model.r))
    );
    for s in [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar] {
        let mut c = Config::default();
        c.denoise.scheme = s;
        let t = Instant::now();
        let d = denoise(&x, 100.0, &c).unwrap();
        println!(
            "{s:?}: {:.3} s, {} IMFs, chosen {:?}",
            t.elapsed().as_secs_f64(),
            d.imfs.len(),
            d.chosen
        );
    }
}
