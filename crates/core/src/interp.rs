//! Where a sampled curve crosses a value, for reading a curve at a parameter.

/// The segments of `samples` on which `key` crosses `at`: for each `(i, s)`, the crossing lies
/// at the fraction `s ∈ [0, 1]` of the way from sample `i` to sample `i + 1` (linear
/// interpolation). Segments of zero length in `key` are skipped.
pub fn crossings<'a, T>(
    samples: &'a [T],
    key: impl Fn(&T) -> f64 + 'a,
    at: f64,
) -> impl Iterator<Item = (usize, f64)> + 'a {
    samples.windows(2).enumerate().filter_map(move |(i, w)| {
        let (a, b) = (key(&w[0]), key(&w[1]));
        ((a - at) * (b - at) <= 0.0 && a != b).then(|| (i, (at - a) / (b - a)))
    })
}

/// `value` linearly interpolated at the first crossing of `key` with `at`, if any.
pub fn first_at<T>(
    samples: &[T],
    key: impl Fn(&T) -> f64,
    value: impl Fn(&T) -> f64,
    at: f64,
) -> Option<f64> {
    let (i, s) = crossings(samples, key, at).next()?;
    let (a, b) = (value(&samples[i]), value(&samples[i + 1]));
    Some(a + s * (b - a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_folded_curve_at_every_crossing() {
        // x goes 0 → 2 → 0 (a fold at x = 2); y = 10 x on the way out, 5 x on the way back.
        let pts = [(0.0, 0.0), (2.0, 20.0), (0.0, 0.0)];
        let c: Vec<_> = crossings(&pts, |p| p.0, 1.0).collect();
        assert_eq!(c, vec![(0, 0.5), (1, 0.5)]);
        assert_eq!(first_at(&pts, |p| p.0, |p| p.1, 1.5), Some(15.0));
        assert_eq!(first_at(&pts, |p| p.0, |p| p.1, 3.0), None);
        let flat = [(1.0, 0.0), (1.0, 5.0)];
        assert_eq!(crossings(&flat, |p| p.0, 1.0).count(), 0);
    }
}
