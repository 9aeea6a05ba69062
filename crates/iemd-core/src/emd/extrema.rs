//! Local extrema and zero crossings.
//!
//! A sample is a maximum when it is strictly greater than its neighbours; a flat
//! run (plateau) that rises on one side and falls on the other counts once, at
//! its middle sample (floor of the midpoint). Minima likewise. The first and last
//! samples are never extrema (the envelopes get their ends from mirroring).
//! A zero crossing is a change of sign between successive non-zero samples, so
//! a run of exact zeros between opposite signs counts once. Cost: O(n), one pass.

/// Writes the indices of the maxima and minima of `x` (cleared first).
pub fn find_extrema(x: &[f64], maxima: &mut Vec<i64>, minima: &mut Vec<i64>) {
    maxima.clear();
    minima.clear();
    // Sign of the last non-zero first difference, and where the current level began.
    let mut last = 0i8;
    let mut run_start = 0usize;
    for i in 0..x.len().saturating_sub(1) {
        let d = x[i + 1] - x[i];
        let s = (d > 0.0) as i8 - (d < 0.0) as i8;
        if s == 0 {
            continue;
        }
        if s != last && last != 0 {
            let mid = ((run_start + i) / 2) as i64;
            if last > 0 {
                maxima.push(mid);
            } else {
                minima.push(mid);
            }
        }
        last = s;
        run_start = i + 1;
    }
}

/// Number of sign changes between successive non-zero samples.
pub fn zero_crossings(x: &[f64]) -> usize {
    let mut count = 0usize;
    let mut last = 0i8;
    for &v in x {
        let s = (v > 0.0) as i8 - (v < 0.0) as i8;
        if s != 0 {
            count += (s != last && last != 0) as usize;
            last = s;
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ext(x: &[f64]) -> (Vec<i64>, Vec<i64>) {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        find_extrema(x, &mut a, &mut b);
        (a, b)
    }

    #[test]
    fn strict_extrema() {
        let (mx, mn) = ext(&[0.0, 1.0, 0.0, -1.0, 0.5, 0.2]);
        assert_eq!(mx, vec![1, 4]);
        assert_eq!(mn, vec![3]);
    }

    #[test]
    fn plateaus_count_once_at_middle() {
        // Plateau max over 1..=3 -> 2; plateau min over 5..=6 -> 5; a step (no extremum).
        let (mx, mn) = ext(&[0.0, 2.0, 2.0, 2.0, 1.0, 0.0, 0.0, 1.0, 1.0, 3.0]);
        assert_eq!(mx, vec![2]);
        assert_eq!(mn, vec![5]);
        let (mx, mn) = ext(&[1.0, 1.0, 1.0]);
        assert!(mx.is_empty() && mn.is_empty());
    }

    #[test]
    fn ends_are_not_extrema() {
        let (mx, mn) = ext(&[5.0, 0.0, 5.0]);
        assert!(mx.is_empty());
        assert_eq!(mn, vec![1]);
        assert_eq!(ext(&[]), (vec![], vec![]));
        assert_eq!(ext(&[1.0]), (vec![], vec![]));
    }

    #[test]
    fn zero_crossings_skip_exact_zeros() {
        assert_eq!(zero_crossings(&[1.0, -1.0, 1.0]), 2);
        assert_eq!(zero_crossings(&[1.0, 0.0, 0.0, -1.0]), 1);
        assert_eq!(zero_crossings(&[1.0, 0.0, 1.0]), 0);
        assert_eq!(zero_crossings(&[0.0, 0.0]), 0);
    }
}
