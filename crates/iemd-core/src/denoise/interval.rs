//! Candidate `interval_threshold`: EMD interval thresholding (Kopsinis and
//! McLaughlin 2009), hard, per zero-crossing interval.
//!
//! Each interval between two sign changes of IMF_k is kept whole when its
//! largest |value| exceeds T_k = C sqrt(2 W_k sigma^2 ln N) (W_k the
//! calibrated noise energy of IMF_k per unit variance, sigma the white level,
//! C = `threshold_c`, default 1: 0.7 measured clearly worse), else zeroed;
//! the residue is kept. It localises steps and bursts, which a whole-IMF gain
//! cannot. Cost O(N) per IMF.

use crate::emd::store::StoredDecomposition;
use crate::error::Error;
use crate::noise::Calibration;
use crate::screen::Class;

use super::schemes::sum_into;

/// What interval thresholding gives.
pub(crate) struct Thresholded {
    pub y: Vec<f64>,
    /// The class of each IMF as it was used: noise when no interval was kept,
    /// signal when all were, mixed otherwise.
    pub classes: Vec<Class>,
    /// The share of each IMF's samples that were kept.
    pub kept_share: Vec<f64>,
}

/// The estimate of the module doc.
pub(crate) fn interval_threshold(
    d: &StoredDecomposition,
    cal: &Calibration,
    sigma: f64,
    c: f64,
) -> Result<Thresholded, Error> {
    let n = d.residue.len();
    let ln_n = (n as f64).ln();
    let mut y = d.residue.clone();
    let mut classes = Vec::with_capacity(d.n_imfs());
    let mut kept_share = Vec::with_capacity(d.n_imfs());
    d.imfs.for_each(|k, imf| {
        let t = c * (2.0 * cal.energy_of(k) * sigma * sigma * ln_n).sqrt();
        let mut kept = 0usize;
        let mut kept_samples = 0usize;
        let mut intervals = 0usize;
        let mut start = 0usize;
        // Intervals run between sign changes; each is kept or zeroed whole.
        let mut flush = |a: usize, b: usize, y: &mut [f64]| {
            let peak = imf[a..b].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            intervals += 1;
            if peak > t {
                kept += 1;
                kept_samples += b - a;
                sum_into(&mut y[a..b], &imf[a..b]);
            }
        };
        for i in 1..n {
            if (imf[i] > 0.0) != (imf[i - 1] > 0.0) {
                flush(start, i, &mut y);
                start = i;
            }
        }
        flush(start, n, &mut y);
        kept_share.push(kept_samples as f64 / n as f64);
        classes.push(match kept {
            0 => Class::Noise,
            k if k == intervals => Class::Signal,
            _ => Class::Mixed,
        });
    })?;
    Ok(Thresholded {
        y,
        classes,
        kept_share,
    })
}
