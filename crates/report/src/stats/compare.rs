//! Two-sample comparisons: the Welch CI of a difference of means, Hedges' g, the Mann–Whitney U
//! test, Holm–Bonferroni adjustment, and the smallest difference a Welch test detects.

use serde::Serialize;

use super::dist::{ln_gamma, noncentral_t_cdf, normal_cdf, t_quantile};
use super::{Welch, summary, welch};

/// The difference of means a − b with its Welch 95% CI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct WelchDifference {
    /// mean(a) − mean(b).
    pub difference: f64,
    /// Lower end of the 95% CI, difference − t_{0.975, df}·se.
    pub low: f64,
    /// Upper end.
    pub high: f64,
    /// The Welch test (t, Welch–Satterthwaite df, two-sided p).
    pub test: Welch,
}

/// Welch's test of `a` against `b` with the 95% CI of mean(a) − mean(b) (unequal variances,
/// Welch–Satterthwaite df); `None` where [`welch`] is.
pub fn welch_difference(a: &[f64], b: &[f64]) -> Option<WelchDifference> {
    let test = welch(a, b)?;
    let (sa, sb) = (summary(a), summary(b));
    let difference = sa.mean - sb.mean;
    let se = (sa.sd * sa.sd / sa.n as f64 + sb.sd * sb.sd / sb.n as f64).sqrt();
    let h = t_quantile(0.975, test.df) * se;
    Some(WelchDifference { difference, low: difference - h, high: difference + h, test })
}

/// Hedges' g of `a` against `b`: (mean(a) − mean(b)) / pooled SD, times the exact small-sample
/// correction J(ν) = Γ(ν/2) / (√(ν/2)·Γ((ν − 1)/2)), ν = n_a + n_b − 2. `None` with ν < 2 or a
/// pooled SD of 0.
pub fn hedges_g(a: &[f64], b: &[f64]) -> Option<f64> {
    let (sa, sb) = (summary(a), summary(b));
    if sa.n < 2 || sb.n < 2 || sa.n + sb.n < 4 {
        return None;
    }
    let nu = (sa.n + sb.n - 2) as f64;
    let pooled = (((sa.n - 1) as f64 * sa.sd * sa.sd + (sb.n - 1) as f64 * sb.sd * sb.sd) / nu).sqrt();
    if pooled == 0.0 || !pooled.is_finite() {
        return None;
    }
    let j = (ln_gamma(nu / 2.0) - ln_gamma((nu - 1.0) / 2.0)).exp() / (nu / 2.0).sqrt();
    Some(j * (sa.mean - sb.mean) / pooled)
}

/// How a Mann–Whitney p-value was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MannWhitneyMethod {
    /// The exact null distribution of U (no ties, n_a·n_b ≤ 2,500).
    Exact,
    /// The normal approximation with tie correction and continuity correction.
    Normal,
}

/// Result of a two-sided Mann–Whitney U test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MannWhitney {
    /// U of `a`: the number of pairs (x from a, y from b) with x > y, ties counting 1/2.
    pub u: f64,
    /// Two-sided p-value.
    pub p: f64,
    /// How `p` was computed.
    pub method: MannWhitneyMethod,
}

/// Largest n_a·n_b for which the exact distribution is used.
const EXACT_MAX_CELLS: usize = 2_500;

/// The two-sided Mann–Whitney U test of `a` against `b`: exact when there are no ties and
/// n_a·n_b ≤ 2,500 (p = min(1, 2·P(U ≥ max(U_a, U_b)))), otherwise the normal approximation with
/// the tie-corrected variance and a continuity correction of 1/2 (as scipy's `asymptotic`
/// method). `None` when either sample is empty or every value is tied.
pub fn mann_whitney(a: &[f64], b: &[f64]) -> Option<MannWhitney> {
    let (na, nb) = (a.len(), b.len());
    if na == 0 || nb == 0 || a.iter().chain(b).any(|x| !x.is_finite()) {
        return None;
    }
    // Midranks of the pooled sample.
    let mut all: Vec<(f64, bool)> =
        a.iter().map(|&x| (x, true)).chain(b.iter().map(|&x| (x, false))).collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    let n = all.len();
    let (mut rank_a, mut tie_term, mut ties) = (0.0, 0.0, false);
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && all[j].0 == all[i].0 {
            j += 1;
        }
        let t = (j - i) as f64;
        let mid = (i + j + 1) as f64 / 2.0; // ranks i+1 ..= j
        rank_a += mid * all[i..j].iter().filter(|v| v.1).count() as f64;
        if j - i > 1 {
            ties = true;
            tie_term += t * t * t - t;
        }
        i = j;
    }
    let (naf, nbf) = (na as f64, nb as f64);
    let u = rank_a - naf * (naf + 1.0) / 2.0;
    let u_max = u.max(naf * nbf - u);
    if !ties && na * nb <= EXACT_MAX_CELLS {
        let p = (2.0 * exact_upper_tail(na, nb, u_max.round() as usize)).min(1.0);
        return Some(MannWhitney { u, p, method: MannWhitneyMethod::Exact });
    }
    let nf = n as f64;
    let var = naf * nbf / 12.0 * ((nf + 1.0) - tie_term / (nf * (nf - 1.0)));
    if var <= 0.0 {
        return None;
    }
    let z = (u_max - naf * nbf / 2.0 - 0.5) / var.sqrt();
    let p = (2.0 * normal_cdf(-z)).clamp(0.0, 1.0);
    Some(MannWhitney { u, p, method: MannWhitneyMethod::Normal })
}

/// P(U ≥ k) under the null for sample sizes (m, n), no ties: the recurrence
/// p_{m,n}(u) = m/(m+n)·p_{m−1,n}(u − n) + n/(m+n)·p_{m,n−1}(u) on probabilities.
fn exact_upper_tail(m: usize, n: usize, k: usize) -> f64 {
    // dist[j] for the current (i, j) row holds p_{i,j}(·) as a vector over u.
    let mut prev: Vec<Vec<f64>> = (0..=n).map(|_| vec![1.0]).collect(); // i = 0: U = 0 surely
    for i in 1..=m {
        let mut cur: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
        cur.push(vec![1.0]); // j = 0
        for j in 1..=n {
            let size = i * j + 1;
            let mut v = vec![0.0; size];
            let (wi, wj) = (i as f64 / (i + j) as f64, j as f64 / (i + j) as f64);
            for (u, p) in prev[j].iter().enumerate() {
                // The largest value is from a (sample of size i): it exceeds all j of b.
                v[u + j] += wi * p;
            }
            for (u, p) in cur[j - 1].iter().enumerate() {
                v[u] += wj * p;
            }
            cur.push(v);
        }
        prev = cur;
    }
    prev[n].iter().skip(k).sum::<f64>().min(1.0)
}

/// Holm–Bonferroni adjusted p-values of a family of tests (`None` entries are not tests and stay
/// `None`): sorted ascending, p_(i) ↦ max_{j ≤ i} min(1, (m − j + 1)·p_(j)), m = the number of tests.
pub fn holm(p: &[Option<f64>]) -> Vec<Option<f64>> {
    let mut idx: Vec<(usize, f64)> = p.iter().enumerate().filter_map(|(i, p)| p.map(|p| (i, p))).collect();
    idx.sort_by(|x, y| x.1.total_cmp(&y.1));
    let m = idx.len();
    let mut out = vec![None; p.len()];
    let mut running: f64 = 0.0;
    for (rank, (i, p)) in idx.into_iter().enumerate() {
        running = running.max(((m - rank) as f64 * p).min(1.0));
        out[i] = Some(running);
    }
    out
}

/// Power of the two-sided level-α Welch test for a true difference `d`, standard error `se` and
/// Welch df `df`: P(|T'| > t_{1−α/2, df}) with T' noncentral t (df, d/se).
fn welch_power(d: f64, se: f64, df: f64, alpha: f64) -> f64 {
    let tc = t_quantile(1.0 - alpha / 2.0, df);
    let ncp = d / se;
    1.0 - noncentral_t_cdf(tc, df, ncp) + noncentral_t_cdf(-tc, df, ncp)
}

/// The smallest difference of means a two-sided Welch test at level `alpha` detects with
/// probability `power`, given the observed SDs and sizes of `a` and `b`: the d > 0 where the
/// noncentral-t power (df = the Welch–Satterthwaite df of the observed SDs, noncentrality
/// d/se) equals `power`, found by bisection to 1e-9 relative. `None` where [`welch`] is.
pub fn detectable_difference(a: &[f64], b: &[f64], alpha: f64, power: f64) -> Option<f64> {
    let w = welch(a, b)?;
    let (sa, sb) = (summary(a), summary(b));
    let se = (sa.sd * sa.sd / sa.n as f64 + sb.sd * sb.sd / sb.n as f64).sqrt();
    if !(alpha > 0.0 && alpha < 1.0 && power > alpha && power < 1.0) {
        return None;
    }
    let (mut lo, mut hi) = (0.0, se);
    while welch_power(hi, se, w.df, alpha) < power {
        hi *= 2.0;
        if hi > 1e6 * se {
            return None;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if welch_power(mid, se, w.df, alpha) < power {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-9 * hi {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}
