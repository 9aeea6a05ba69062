//! Short gaps in a record: runs of non-finite samples (NaN, +-inf, as loggers
//! write for a dropped sample), filled before denoising when
//! `denoise.fill_gaps` allows it.
//!
//! A gap is a maximal run x_a..x_{b-1} of non-finite samples. With the finite
//! neighbours x_{a-1} and x_b, its samples are filled by linear interpolation,
//! x_i = x_{a-1} (1 - w) + x_b w with w = (i - a + 1) / (b - a + 1); a gap at either end
//! of the record takes the nearest finite sample. A gap longer than the limit
//! is an error naming it; a record with no finite sample is an error too. Without a limit
//! (`None`, the default) the first non-finite sample is an error. Cost O(N);
//! the input is copied only when it has a gap.

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

use crate::error::{Error, check_finite};

/// One filled gap: `len` samples from index `start` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Gap {
    pub start: usize,
    pub len: usize,
}

/// The gaps of `x` (maximal runs of non-finite samples), in order. O(N).
pub fn find(x: &[f64]) -> Vec<Gap> {
    let mut gaps = Vec::new();
    let mut i = 0;
    while i < x.len() {
        if x[i].is_finite() {
            i += 1;
            continue;
        }
        let start = i;
        while i < x.len() && !x[i].is_finite() {
            i += 1;
        }
        gaps.push(Gap {
            start,
            len: i - start,
        });
    }
    gaps
}

/// `x` with its gaps filled (module doc), and the gaps; `x` itself, borrowed,
/// when it has none. `max_gap` None: any non-finite sample is an error.
/// `axis` is named in errors.
pub fn fill(
    x: &[f64],
    max_gap: Option<usize>,
    axis: Option<usize>,
) -> Result<(Cow<'_, [f64]>, Vec<Gap>), Error> {
    let Some(max) = max_gap else {
        check_finite(x, axis)?;
        return Ok((Cow::Borrowed(x), Vec::new()));
    };
    let gaps = find(x);
    if gaps.is_empty() {
        return Ok((Cow::Borrowed(x), gaps));
    }
    if gaps[0].len == x.len() {
        // Nothing to interpolate from.
        check_finite(x, axis)?;
    }
    if let Some(g) = gaps.iter().find(|g| g.len > max) {
        return Err(Error::Gap {
            start: g.start,
            len: g.len,
            axis,
            max,
        });
    }
    let mut y = x.to_vec();
    for g in &gaps {
        let (a, b) = (g.start, g.start + g.len);
        let left = a.checked_sub(1).map(|i| y[i]);
        let right = x.get(b).copied();
        match (left, right) {
            (Some(l), Some(r)) => {
                let steps = (g.len + 1) as f64;
                for (k, v) in y[a..b].iter_mut().enumerate() {
                    // l (1 - w) + r w, not l + (r - l) w: r - l overflows
                    // for neighbours of opposite sign near f64::MAX.
                    let w = (k + 1) as f64 / steps;
                    *v = l * (1.0 - w) + r * w;
                }
            }
            (Some(v), None) | (None, Some(v)) => y[a..b].iter_mut().for_each(|s| *s = v),
            (None, None) => unreachable!("a gap as long as the record is refused above"),
        }
    }
    Ok((Cow::Owned(y), gaps))
}

/// Per axis, [`fill`] after checking the axes: at least one, none empty, all
/// of one length.
#[allow(clippy::type_complexity)]
pub fn fill_axes<'a>(
    axes: &[&'a [f64]],
    max_gap: Option<usize>,
) -> Result<Vec<(Cow<'a, [f64]>, Vec<Gap>)>, Error> {
    let first = axes.first().ok_or(Error::EmptyInput)?.len();
    if first == 0 {
        return Err(Error::EmptyInput);
    }
    if let Some((axis, x)) = axes.iter().enumerate().find(|(_, x)| x.len() != first) {
        return Err(Error::AxisLength {
            first,
            axis,
            len: x.len(),
        });
    }
    axes.iter()
        .enumerate()
        .map(|(a, x)| fill(x, max_gap, Some(a)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_inside_and_holds_at_the_ends() {
        let n = f64::NAN;
        let x = [n, 1.0, n, n, 4.0, f64::INFINITY, 6.0, n];
        let (y, gaps) = fill(&x, Some(2), Some(1)).unwrap();
        assert_eq!(&*y, &[1.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.0]);
        let g = |start, len| Gap { start, len };
        assert_eq!(gaps, vec![g(0, 1), g(2, 2), g(5, 1), g(7, 1)]);
    }

    #[test]
    fn interpolation_between_extremes_stays_finite() {
        // Found by fuzzing: x_b - x_{a-1} overflowed to inf.
        let x = [-1.7e308, f64::NAN, f64::NAN, 1.7e308];
        let (y, _) = fill(&x, Some(2), None).unwrap();
        assert!(y.iter().all(|v| v.is_finite()), "{y:?}");
        assert!((y[1] + 0.5667e308).abs() < 1e305 && (y[2] - 0.5667e308).abs() < 1e305);
    }

    #[test]
    fn no_gap_borrows_and_no_limit_refuses() {
        let x = [1.0, 2.0, 3.0];
        let (y, gaps) = fill(&x, Some(1), None).unwrap();
        assert!(matches!(y, Cow::Borrowed(_)) && gaps.is_empty());
        let e = fill(&[1.0, f64::NAN], None, Some(2)).unwrap_err();
        assert_eq!(e.to_string(), "non-finite value NaN at index 1 of axis 2");
    }

    #[test]
    fn a_long_gap_is_named() {
        let mut x = vec![0.0; 20];
        x[3] = f64::NAN;
        x[10..14].iter_mut().for_each(|v| *v = f64::NAN);
        let e = fill(&x, Some(3), Some(0)).unwrap_err();
        assert_eq!(
            e,
            Error::Gap {
                start: 10,
                len: 4,
                axis: Some(0),
                max: 3
            }
        );
        assert_eq!(
            e.to_string(),
            "a gap of 4 non-finite samples at index 10 of axis 0 is longer than \
             denoise.fill_gaps = 3"
        );
        let all_nan = [f64::NAN; 3];
        let e = fill(&all_nan, Some(5), None).unwrap_err();
        assert!(matches!(e, Error::NonFinite { index: 0, .. }));
    }
}
