//! Statistics over seeds: mean and t-based 95% CI, Welch's t-test and the CI of a difference of
//! means, Hedges' g, the Mann–Whitney U test, Holm–Bonferroni adjustment, the smallest difference
//! a Welch test detects with power 0.8, and a seeded percentile bootstrap CI of a mean.
//!
//! Every distribution function is our own ([`dist`]); the tests check them against closed forms,
//! published tables and scipy 1.17 outputs (`tests/data/make_reference.py`).

use serde::Serialize;

mod bootstrap;
mod compare;
pub mod dist;
#[cfg(test)]
mod tests;

pub use bootstrap::{BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED, bootstrap_mean_ci};
pub use compare::{
    MannWhitney, MannWhitneyMethod, WelchDifference, detectable_difference, hedges_g, holm, mann_whitney,
    welch_difference,
};
pub use dist::{t_cdf, t_quantile};

/// Mean, sample standard deviation and 95% CI half-width of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1); NaN for n < 2.
    pub sd: f64,
    /// Half-width of the 95% CI of the mean, t_{0.975, n−1}·sd/√n; NaN for n < 2.
    pub ci95: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// Summarises `xs` (empty → n = 0 and NaNs).
pub fn summary(xs: &[f64]) -> Summary {
    let n = xs.len();
    let mean = if n == 0 { f64::NAN } else { xs.iter().sum::<f64>() / n as f64 };
    let sd = if n < 2 {
        f64::NAN
    } else {
        (xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
    };
    let ci95 = if n < 2 { f64::NAN } else { t_quantile(0.975, (n - 1) as f64) * sd / (n as f64).sqrt() };
    let min = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let max = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Summary {
        n,
        mean,
        sd,
        ci95,
        min: if n == 0 { f64::NAN } else { min },
        max: if n == 0 { f64::NAN } else { max },
    }
}

/// Result of Welch's unequal-variances t-test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Welch {
    /// t statistic of mean(a) − mean(b).
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Welch's t-test of `a` against `b`; `None` with fewer than 2 values in either, or both variances 0.
pub fn welch(a: &[f64], b: &[f64]) -> Option<Welch> {
    let (sa, sb) = (summary(a), summary(b));
    if sa.n < 2 || sb.n < 2 {
        return None;
    }
    let (va, vb) = (sa.sd * sa.sd / sa.n as f64, sb.sd * sb.sd / sb.n as f64);
    if va + vb == 0.0 {
        return None;
    }
    let t = (sa.mean - sb.mean) / (va + vb).sqrt();
    let df = (va + vb).powi(2) / (va * va / (sa.n - 1) as f64 + vb * vb / (sb.n - 1) as f64);
    let p = 2.0 * (1.0 - t_cdf(t.abs(), df));
    Some(Welch { t, df, p: p.clamp(0.0, 1.0) })
}
