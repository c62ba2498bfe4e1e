//! Statistics over a point's seeds: mean and spread, and the Wilson score interval of a
//! proportion (the sealing probability, the share of seeds that behave as the paper says).

/// z of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The 95 % Wilson score interval of `k` successes in `n` trials: (low, high). (0, 1) for
/// n = 0. Unlike the normal approximation it stays inside [0, 1] and is not empty at k = 0 or
/// k = n: 3 of 3 bounds the probability only to [0.439, 1].
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n, z2) = (k as f64, n as f64, Z95 * Z95);
    let p = k / n;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z95 / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Mean, sample standard deviation (n - 1; None below two values) and count.
pub fn mean_std(values: &[f64]) -> (Option<f64>, Option<f64>, usize) {
    let n = values.len();
    if n == 0 {
        return (None, None, 0);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    let std = (n > 1)
        .then(|| (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt());
    (Some(mean), std, n)
}

/// How a proportion with its interval decides a yes/no question: "yes" where the interval
/// lies above one half (most seeds do it, at 95 %), "no" where it lies below, "indicative"
/// otherwise.
pub fn call(k: usize, n: usize) -> Call {
    let (lo, hi) = wilson(k, n);
    if n == 0 {
        Call::Unknown
    } else if lo > 0.5 {
        Call::Yes
    } else if hi < 0.5 {
        Call::No
    } else {
        Call::Indicative
    }
}

/// The verdict of [`call`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    Yes,
    No,
    Indicative,
    /// No complete run.
    Unknown,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: (f64, f64), b: (f64, f64)) {
        assert!(
            (a.0 - b.0).abs() < 5e-4 && (a.1 - b.1).abs() < 5e-4,
            "{a:?} vs {b:?}"
        );
    }

    #[test]
    fn wilson_matches_hand_values() {
        // By hand: z^2 = 3.8415; 3/3: centre (1 + 0.6402) / 2.2805 = 0.7193, half 0.2807.
        close(wilson(3, 3), (0.4385, 1.0));
        close(wilson(0, 3), (0.0, 0.5615));
        // 0/8: centre 0.2401 / 1.4802 = 0.1622, half 0.1622.
        close(wilson(0, 8), (0.0, 0.3244));
        close(wilson(8, 8), (0.6756, 1.0));
        // 4/8: centre 0.5, half 1.3242 * sqrt(0.03125 + 0.015006) = 0.2848.
        close(wilson(4, 8), (0.2152, 0.7848));
        close(wilson(7, 8), (0.5291, 0.9776));
        close(wilson(1, 2), (0.0945, 0.9055));
        assert_eq!(wilson(0, 0), (0.0, 1.0));
    }

    #[test]
    fn a_call_needs_the_interval_on_one_side_of_one_half() {
        assert_eq!(call(3, 3), Call::Indicative);
        assert_eq!(call(8, 8), Call::Yes);
        assert_eq!(call(7, 8), Call::Yes);
        assert_eq!(call(6, 8), Call::Indicative);
        assert_eq!(call(0, 8), Call::No);
        assert_eq!(call(0, 0), Call::Unknown);
    }

    #[test]
    fn mean_and_sample_spread() {
        assert_eq!(mean_std(&[]), (None, None, 0));
        assert_eq!(mean_std(&[2.0]), (Some(2.0), None, 1));
        let (m, s, n) = mean_std(&[1.0, 2.0, 3.0]);
        assert_eq!((m, n), (Some(2.0), 3));
        assert!((s.unwrap() - 1.0).abs() < 1e-12);
    }
}
