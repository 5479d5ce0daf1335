//! Percentile bootstrap confidence interval of a mean, seeded (the figures' bands and whiskers).

use rand::RngExt;
use rl_core::rng::{RlRng, stream};

/// Resamples per bootstrap interval.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;
/// Experiment seed of every bootstrap stream (`rl_core::rng::stream(BOOTSTRAP_SEED, what)`).
pub const BOOTSTRAP_SEED: u64 = 20_240_601;

/// The 95% percentile bootstrap CI of the mean of `xs`: `BOOTSTRAP_RESAMPLES` resamples of
/// `xs.len()` values drawn with replacement from the stream `stream(BOOTSTRAP_SEED, what)`, then
/// the 2.5% and 97.5% quantiles of the resampled means (linear interpolation between order
/// statistics, numpy's default). The interval lies within [min, max] of `xs`, so it respects
/// the range of the metric. `None` for an empty sample; a single value gives (x, x).
pub fn bootstrap_mean_ci(xs: &[f64], what: &str) -> Option<(f64, f64)> {
    let xs: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    match xs.len() {
        0 => None,
        1 => Some((xs[0], xs[0])),
        n => {
            let mut rng: RlRng = stream(BOOTSTRAP_SEED, what);
            let mut means: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
                .map(|_| (0..n).map(|_| xs[rng.random_range(0..n)]).sum::<f64>() / n as f64)
                .collect();
            means.sort_by(f64::total_cmp);
            Some((quantile(&means, 0.025), quantile(&means, 0.975)))
        }
    }
}

/// Quantile `q` of sorted `v` (numpy's linear method: position q·(n − 1)).
pub(crate) fn quantile(v: &[f64], q: f64) -> f64 {
    let pos = q * (v.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < v.len() { v[i] + frac * (v[i + 1] - v[i]) } else { v[i] }
}
