//! The statistics every measurement in Parallax reduces to, defined once: medians (of
//! timings, latencies, disparity errors), minima, means, root-mean-squares (of model errors)
//! and the least-squares line of eq. 5 / eq. 8.

/// Median of `values` (the mean of the two middle values for an even count); NaN when empty.
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    median_of_sorted(&v)
}

/// [`median`] of values already sorted ascending.
pub fn median_of_sorted(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    }
}

/// Upper median: the middle value, or the upper of the two middle values for an even
/// count (always a sample, as robust-scale estimators such as the MAD use it); NaN when empty.
pub fn upper_median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Smallest of `values` (+inf when empty): the paper's "100-best" reduction.
pub fn min_of(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Arithmetic mean of `values`: their sum, in slice order, divided by the count. NaN when
/// empty (0 / 0) or when any value is NaN.
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Root mean square of `values` (residuals, errors): the square root of the mean of their
/// squares, summed in slice order. NaN when empty or when any value is NaN.
pub fn rms(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    (values.iter().map(|e| e * e).sum::<f64>() / values.len() as f64).sqrt()
}

/// A straight line fitted by least squares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    pub intercept: f64,
    /// Root-mean-square residual, in the units of y.
    pub residual_rms: f64,
    pub points: usize,
}

/// Least-squares line through `points` (x, y); `None` with fewer than two distinct x.
pub fn least_squares(points: &[(f64, f64)]) -> Option<LineFit> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let mean_x = points.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let mean_y = points.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let sxx: f64 = points.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    if sxx <= f64::EPSILON * mean_x.abs().max(1.0) {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = mean_y - slope * mean_x;
    let residuals: Vec<f64> = points
        .iter()
        .map(|p| p.1 - (slope * p.0 + intercept))
        .collect();
    Some(LineFit {
        slope,
        intercept,
        residual_rms: rms(&residuals),
        points: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(upper_median(&[4.0, 1.0, 2.0, 3.0]), 3.0);
        assert_eq!(upper_median(&[3.0, 1.0, 2.0]), 2.0);
        assert!(median(&[]).is_nan() && upper_median(&[]).is_nan());
        assert_eq!(min_of(&[2.0, -1.0, 5.0]), -1.0);
    }

    #[test]
    fn means_and_rms() {
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        assert_eq!(mean(&[-2.5]), -2.5);
        assert_eq!(rms(&[3.0, -4.0]), 12.5f64.sqrt());
        assert_eq!(rms(&[-2.0]), 2.0);
        assert!(mean(&[]).is_nan() && rms(&[]).is_nan());
        assert!(mean(&[1.0, f64::NAN]).is_nan() && rms(&[f64::NAN, 1.0]).is_nan());
        // Summed in order, then divided: the same bits as the hand-written form.
        let v = [0.1, 0.2, 0.3, 1e-17, 7.0];
        assert_eq!(
            mean(&v).to_bits(),
            (v.iter().sum::<f64>() / v.len() as f64).to_bits()
        );
        assert_eq!(
            rms(&v).to_bits(),
            (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64)
                .sqrt()
                .to_bits()
        );
    }

    #[test]
    fn least_squares_recovers_a_line_and_refuses_one_x() {
        let pts: Vec<(f64, f64)> = (0..5)
            .map(|i| (f64::from(i), 3.0 * f64::from(i) - 2.0))
            .collect();
        let fit = least_squares(&pts).unwrap();
        assert!((fit.slope - 3.0).abs() < 1e-12 && (fit.intercept + 2.0).abs() < 1e-12);
        assert!(fit.residual_rms < 1e-12);
        assert!(least_squares(&[(1.0, 2.0), (1.0, 3.0)]).is_none());
    }
}
