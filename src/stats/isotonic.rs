//! Weighted isotonic regression (pool-adjacent-violators).

/// Weighted isotonic (non-decreasing) regression by pool-adjacent-violators.
/// Returns the fitted values and whether any pooling was needed.
pub fn isotonic(values: &[f64], weights: &[f64]) -> (Vec<f64>, bool) {
    let mut blocks: Vec<(f64, f64, usize)> = Vec::new(); // (mean, weight, count)
    let mut pooled = false;
    for (v, w) in values.iter().zip(weights) {
        blocks.push((*v, *w, 1));
        while blocks.len() > 1 && blocks[blocks.len() - 2].0 > blocks[blocks.len() - 1].0 {
            let (m2, w2, c2) = blocks.pop().unwrap_or((0.0, 0.0, 0));
            let (m1, w1, c1) = blocks.pop().unwrap_or((0.0, 0.0, 0));
            let w = w1 + w2;
            let m = if w > 0.0 {
                (m1 * w1 + m2 * w2) / w
            } else {
                0.5 * (m1 + m2)
            };
            blocks.push((m, w, c1 + c2));
            pooled = true;
        }
    }
    (
        blocks
            .iter()
            .flat_map(|(m, _, c)| std::iter::repeat_n(*m, *c))
            .collect(),
        pooled,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isotonic_pools_violators() {
        let (fit, pooled) = isotonic(&[0.0, 0.4, 0.2, 0.9], &[1.0, 1.0, 1.0, 2.0]);
        assert!(pooled);
        for (a, b) in fit.iter().zip([0.0, 0.3, 0.3, 0.9]) {
            assert!((a - b).abs() < 1e-12, "{fit:?}");
        }
        let (fit, pooled) = isotonic(&[0.1, 0.2], &[5.0, 5.0]);
        assert!(!pooled && fit == vec![0.1, 0.2]);
    }
}
