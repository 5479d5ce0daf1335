#!/usr/bin/env python3
"""Reference values for crates/report/tests/stats.rs, computed once with scipy.

Run from this directory: python3 make_reference.py > reference.json
(Written with Python 3.11.7, numpy 2.4.6, scipy 1.17.1.)

Every number here comes from scipy, or from a direct formula in numpy/scipy.special where scipy
has no function for it (Hedges' g); the Rust code is a separate implementation.
"""
import json
import math

import numpy as np
import scipy
from scipy import optimize, special, stats

SAMPLES = {
    # Wikipedia "Welch's t-test", example 1 (ties in a: 19.0 twice).
    "wiki_welch": (
        [27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1, 21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4],
        [27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0, 24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4],
    ),
    # paper-2d, final model, per-seed means over the generalization family
    # (docs/results/paper-2d/summary.json): curiosity-FARTDDPG and FARTDDPG against DDPG, 10 seeds
    # each (DDPG has a tie: 39.14 twice).
    "paper2d_curious_vs_ddpg": (
        [250.92, 304.44, 216.68, 182.46, 235.24, 325.88, 180.36, 290.22, 192.44, 239.26],
        [39.14, 247.88, 267.46, 293.08, 76.38, 197.26, 39.14, 357.42, 92.24, 125.56],
    ),
    # The same two arms without ties: exact Mann-Whitney.
    "paper2d_curious_vs_fart": (
        [250.92, 304.44, 216.68, 182.46, 235.24, 325.88, 180.36, 290.22, 192.44, 239.26],
        [133.3, 197.26, 391.5, 214.5, 175.6, 80.6, 250.62, 252.38, 245.14, 272.62],
    ),
    # Unequal sizes, no ties.
    "unequal_no_ties": ([3.1, 4.7, 2.2, 5.9, 4.1], [6.3, 5.2, 7.7, 6.9, 4.4, 8.1, 5.5, 7.0]),
    # Small samples with ties across and within groups.
    "ties": ([1.0, 2.0, 2.0, 3.0, 5.0, 5.0], [2.0, 3.0, 3.0, 4.0, 6.0, 7.0, 7.0]),
    # Identical means, different spreads.
    "equal_means": ([10.0, 12.0, 8.0, 11.0, 9.0], [5.0, 15.0, 10.0, 20.0, 0.0]),
}

EXACT_MAX_CELLS = 2500


def hedges_g(a, b):
    a, b = np.asarray(a), np.asarray(b)
    nu = len(a) + len(b) - 2
    sp = math.sqrt(((len(a) - 1) * a.var(ddof=1) + (len(b) - 1) * b.var(ddof=1)) / nu)
    j = special.gamma(nu / 2) / (math.sqrt(nu / 2) * special.gamma((nu - 1) / 2))
    return j * (a.mean() - b.mean()) / sp


def detectable(a, b, alpha=0.05, power=0.8):
    a, b = np.asarray(a), np.asarray(b)
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se = math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    tc = stats.t.ppf(1 - alpha / 2, df)

    def pw(d):
        nc = d / se
        # scipy's nct.cdf returns NaN far in the lower tail (there it is < 1e-20): count it as 0.
        lower = float(np.nan_to_num(stats.nct.cdf(-tc, df, nc), nan=0.0))
        return stats.nct.sf(tc, df, nc) + lower - power

    return optimize.brentq(pw, 1e-9 * se, 10 * se, xtol=1e-12 * se, rtol=1e-14)


def comparison(a, b):
    w = stats.ttest_ind(a, b, equal_var=False)
    ci = w.confidence_interval(0.95)
    ties = len(set(a) | set(b)) < len(a) + len(b)
    method = "asymptotic" if ties or len(a) * len(b) > EXACT_MAX_CELLS else "exact"
    mw = stats.mannwhitneyu(a, b, alternative="two-sided", method=method, use_continuity=True)
    return {
        "a": a,
        "b": b,
        "welch_t": float(w.statistic),
        "welch_df": float(w.df),
        "welch_p": float(w.pvalue),
        "diff_low": float(ci.low),
        "diff_high": float(ci.high),
        "hedges_g": float(hedges_g(a, b)),
        "mw_u": float(mw.statistic),
        "mw_p": float(mw.pvalue),
        "mw_method": "exact" if method == "exact" else "normal",
        "detectable_difference": float(detectable(a, b)),
    }


def main():
    out = {
        "source": f"scipy {scipy.__version__}, numpy {np.__version__} (make_reference.py)",
        "comparisons": {k: comparison(*v) for k, v in SAMPLES.items()},
        "normal_cdf": [[x, float(stats.norm.cdf(x))] for x in [-8.0, -3.5, -1.96, -0.3, 0.0, 0.7, 2.5, 6.0]],
        "t_cdf": [
            [t, df, float(stats.t.cdf(t, df))]
            for t, df in [(-2.5, 3.0), (0.4, 7.5), (1.8, 12.0), (4.0, 30.0), (-0.9, 1.5)]
        ],
        "noncentral_t_cdf": [
            [t, df, nc, float(stats.nct.cdf(t, df, nc))]
            for t, df, nc in [
                (2.1, 9.0, 1.0),
                (2.1, 9.0, 3.0),
                (-2.1, 9.0, 3.0),
                (-1.0, 5.0, -0.5),
                (2.26, 17.3, 2.8),
                (0.5, 30.0, 0.0),
                (1.5, 4.0, 6.0),
                (3.0, 60.0, 2.5),
            ]
        ],
        # Two-sided exact p of completely separated samples a = 0..m, b = m..m+n (= 2 / C(m+n, m)),
        # and of interleaved ones.
        "mw_exact": [
            [a, b, float(stats.mannwhitneyu(a, b, method="exact").pvalue)]
            for a, b in [
                (list(range(3)), list(range(3, 7))),
                (list(range(5)), list(range(5, 10))),
                (list(range(10)), list(range(10, 20))),
                ([1, 4, 5, 9, 12], [2, 3, 6, 7, 8, 10, 11]),
                ([0.5, 2.5, 3.5], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
            ]
        ],
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
