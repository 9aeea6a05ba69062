//! The paper's three schemes: `paper` (scheme 3, literally), `ar` (scheme 1)
//! and `emd` (scheme 2). See the parent module for what each computes.
//!
//! Cost: `paper` one maximum-likelihood AR + noise fit per mixed IMF
//! (O(N_fit p_max) per likelihood pass, N_fit <= `ml_max_samples`) and an
//! O(p N) smoother pass; `ar` one such fit on the whole signal; `emd` O(N)
//! per IMF.

use crate::config::DenoiseConfig;
use crate::emd::store::StoredDecomposition;
use crate::error::Error;
use crate::kalman::{NoiseFit, fit_ar_plus_noise, run};
use crate::model::{self, ArModel};
use crate::noise::Calibration;
use crate::screen::{Class, Screening};

use super::MixedModel;

pub(crate) fn sum_into(y: &mut [f64], v: &[f64]) {
    y.iter_mut().zip(v).for_each(|(a, b)| *a += b);
}

/// Scheme 3, literally.
pub(crate) fn paper_scheme(
    d: &StoredDecomposition,
    s: &Screening,
    dc: &DenoiseConfig,
) -> Result<(Vec<f64>, Vec<MixedModel>), Error> {
    let mut y = d.residue.clone();
    let mut models = Vec::new();
    d.imfs.for_each(|i, imf| match s.class(i) {
        Class::Noise => {}
        Class::Signal => sum_into(&mut y, imf),
        Class::Mixed => {
            let (m, filtered) = model_mixed(i, imf, dc);
            sum_into(&mut y, &filtered);
            models.push(m);
        }
    })?;
    Ok((y, models))
}

/// Models and filters one mixed IMF (0-based index `i`).
fn model_mixed(i: usize, imf: &[f64], dc: &DenoiseConfig) -> (MixedModel, Vec<f64>) {
    let pmax = dc.ar_max_order.min(imf.len() / 4).max(1);
    let checks = model::checks(imf);
    let gamma = model::autocovariance(imf, 40.min(imf.len() - 1));
    let acf: Vec<f64> = if gamma[0] > 0.0 {
        gamma[1..].iter().map(|g| g / gamma[0]).collect()
    } else {
        vec![0.0; gamma.len() - 1]
    };
    let (_, pacf) = model::levinson_durbin(&gamma);
    let family = model::identify(&acf, &pacf, imf.len());
    let (ls, neq) = model::least_squares(imf, pmax);
    let bic: Vec<f64> = ls
        .iter()
        .map(|(p, m)| model::bic(neq, m.sigma2, *p))
        .collect();
    let best = (0..ls.len()).min_by(|&a, &b| bic[a].total_cmp(&bic[b]));
    let (p, least_squares) = match best {
        Some(b) => ls[b].clone(),
        None => (
            1,
            ArModel {
                phi: vec![0.0],
                sigma2: gamma[0],
            },
        ),
    };
    let yw = model::yule_walker(imf, p);
    let yule_walker = yw.last().cloned().unwrap_or(ArModel {
        phi: vec![0.0; p],
        sigma2: gamma[0],
    });
    let whiteness = model::whiteness(
        &model::residuals(imf, &least_squares),
        20.min(imf.len() / 4).max(1),
    );
    let kalman = fit_ar_plus_noise(imf, p, p, dc.ml_max_samples);
    let filtered = match &kalman {
        Some(fit) => filter_with(fit, imf, dc.smoother),
        None => imf.to_vec(),
    };
    (
        MixedModel {
            imf: i + 1,
            checks,
            family,
            least_squares,
            bic,
            yule_walker,
            whiteness,
            kalman,
        },
        filtered,
    )
}

fn filter_with(fit: &NoiseFit, y: &[f64], smoother: bool) -> Vec<f64> {
    let ss = fit.model.steady_state();
    let yc: Vec<f64> = y.iter().map(|v| v - fit.mean).collect();
    let f = run(&ss, &yc, smoother);
    let est = if smoother {
        f.smoothed.unwrap_or(f.filtered)
    } else {
        f.filtered
    };
    est.iter().map(|v| v + fit.mean).collect()
}

/// Scheme 1: the whole signal as AR + white noise.
pub(crate) fn ar_scheme(x: &[f64], dc: &DenoiseConfig) -> (Vec<f64>, Option<NoiseFit>) {
    match fit_ar_plus_noise(x, 1, dc.ar_max_order, dc.ml_max_samples) {
        Some(fit) => (filter_with(&fit, x, dc.smoother), Some(fit)),
        None => (x.to_vec(), None),
    }
}

/// Scheme 2: drop the leading IMFs not significantly above the noise energy
/// W_k sigma^2. Returns the estimate and the index of the first kept IMF.
pub(crate) fn emd_scheme(
    d: &StoredDecomposition,
    cal: &Calibration,
    sigma: f64,
) -> Result<(Vec<f64>, usize), Error> {
    let n = d.residue.len() as f64;
    let mut keep_from = None;
    d.imfs.for_each(|k, imf| {
        if keep_from.is_none() {
            let e = imf.iter().map(|v| v * v).sum::<f64>() / n;
            let nu = d.diagnostics[k].extrema.max(1) as f64;
            if e > cal.energy_of(k) * sigma * sigma * (1.0 + 2.5 * (2.0 / nu).sqrt()) {
                keep_from = Some(k);
            }
        }
    })?;
    let keep_from = keep_from.unwrap_or(d.n_imfs());
    let mut y = d.residue.clone();
    d.imfs.for_each(|k, imf| {
        if k >= keep_from {
            sum_into(&mut y, imf);
        }
    })?;
    Ok((y, keep_from))
}
