//! The statistics against scipy 1.17 (tests/data/reference.json, written by
//! tests/data/make_reference.py), hand calculations and exact enumeration.

use report::stats::dist::{noncentral_t_cdf, normal_cdf};
use report::stats::{
    BOOTSTRAP_RESAMPLES, MannWhitneyMethod, bootstrap_mean_ci, detectable_difference, hedges_g, holm,
    mann_whitney, t_cdf, welch_difference,
};
use serde_json::Value;

fn reference() -> Value {
    let text = include_str!("data/reference.json");
    serde_json::from_str(text).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    let tol = rel * want.abs().max(1e-300);
    assert!((got - want).abs() <= tol, "{what}: got {got}, scipy {want} (rel tol {rel})");
}

#[test]
fn comparisons_match_scipy() {
    let r = reference();
    for (name, c) in r["comparisons"].as_object().unwrap() {
        let (a, b) = (floats(&c["a"]), floats(&c["b"]));
        let w = welch_difference(&a, &b).unwrap();
        close(w.test.t, f(&c["welch_t"]), 1e-12, &format!("{name} t"));
        close(w.test.df, f(&c["welch_df"]), 1e-12, &format!("{name} df"));
        close(w.test.p, f(&c["welch_p"]), 1e-9, &format!("{name} Welch p"));
        close(w.low, f(&c["diff_low"]), 1e-9, &format!("{name} CI low"));
        close(w.high, f(&c["diff_high"]), 1e-9, &format!("{name} CI high"));
        close(hedges_g(&a, &b).unwrap(), f(&c["hedges_g"]), 1e-12, &format!("{name} Hedges g"));
        let mw = mann_whitney(&a, &b).unwrap();
        close(mw.u, f(&c["mw_u"]), 1e-15, &format!("{name} U"));
        close(mw.p, f(&c["mw_p"]), 1e-9, &format!("{name} Mann-Whitney p"));
        let method =
            if c["mw_method"] == "exact" { MannWhitneyMethod::Exact } else { MannWhitneyMethod::Normal };
        assert_eq!(mw.method, method, "{name}");
        let d = detectable_difference(&a, &b, 0.05, 0.8).unwrap();
        close(d, f(&c["detectable_difference"]), 1e-7, &format!("{name} detectable difference"));
    }
}

#[test]
fn exact_mann_whitney_matches_scipy_and_combinatorics() {
    for case in reference()["mw_exact"].as_array().unwrap() {
        let (a, b) = (floats(&case[0]), floats(&case[1]));
        let mw = mann_whitney(&a, &b).unwrap();
        assert_eq!(mw.method, MannWhitneyMethod::Exact);
        close(mw.p, f(&case[2]), 1e-12, &format!("{a:?} vs {b:?}"));
    }
    // Completely separated 3 vs 4: U = 0, p = 2 / C(7, 3) = 2/35.
    let mw = mann_whitney(&[0.0, 1.0, 2.0], &[3.0, 4.0, 5.0, 6.0]).unwrap();
    assert_eq!(mw.u, 0.0);
    assert!((mw.p - 2.0 / 35.0).abs() < 1e-15);
}

#[test]
fn distribution_functions_match_scipy() {
    let r = reference();
    for v in r["normal_cdf"].as_array().unwrap() {
        close(normal_cdf(f(&v[0])), f(&v[1]), 1e-12, &format!("Phi({})", v[0]));
    }
    for v in r["t_cdf"].as_array().unwrap() {
        close(t_cdf(f(&v[0]), f(&v[1])), f(&v[2]), 1e-10, &format!("t cdf {v:?}"));
    }
    for v in r["noncentral_t_cdf"].as_array().unwrap() {
        let got = noncentral_t_cdf(f(&v[0]), f(&v[1]), f(&v[2]));
        let want = f(&v[3]);
        assert!((got - want).abs() < 1e-11 + 1e-9 * want, "nct {v:?}: {got}");
    }
    // Noncentrality 0 is the central t.
    assert!((noncentral_t_cdf(1.3, 7.0, 0.0) - t_cdf(1.3, 7.0)).abs() < 1e-12);
}

#[test]
fn holm_by_hand() {
    // Sorted: 0.005·4 = 0.02, 0.01·3 = 0.03, 0.03·2 = 0.06, max(0.06, 0.04·1) = 0.06.
    let p = [Some(0.01), Some(0.04), None, Some(0.03), Some(0.005)];
    let adj = holm(&p);
    let want = [Some(0.03), Some(0.06), None, Some(0.06), Some(0.02)];
    for (g, w) in adj.iter().zip(want) {
        match (g, w) {
            (Some(g), Some(w)) => assert!((g - w).abs() < 1e-15, "{adj:?}"),
            (None, None) => {}
            _ => panic!("{adj:?}"),
        }
    }
    // Capped at 1.
    assert_eq!(holm(&[Some(0.6), Some(0.7)]), [Some(1.0), Some(1.0)]);
}

#[test]
fn degenerate_samples_give_none() {
    assert!(hedges_g(&[1.0], &[2.0, 3.0]).is_none());
    assert!(hedges_g(&[1.0, 1.0], &[1.0, 1.0]).is_none());
    assert!(mann_whitney(&[], &[1.0]).is_none());
    assert!(mann_whitney(&[2.0, 2.0], &[2.0]).is_none(), "every value tied");
    assert!(detectable_difference(&[1.0, 1.0], &[2.0, 2.0], 0.05, 0.8).is_none());
    assert!(welch_difference(&[1.0], &[1.0, 2.0]).is_none());
}

/// The exact bootstrap distribution of the mean of a resample of `xs` (all nⁿ draws).
fn exact_bootstrap_means(xs: &[f64]) -> Vec<f64> {
    let n = xs.len();
    let mut out = Vec::new();
    for code in 0..n.pow(n as u32) {
        let (mut c, mut s) = (code, 0.0);
        for _ in 0..n {
            s += xs[c % n];
            c /= n;
        }
        out.push(s / n as f64);
    }
    out.sort_by(f64::total_cmp);
    out
}

#[test]
fn bootstrap_ci_is_seeded_within_range_and_near_the_exact_percentiles() {
    let xs = [12.0, 0.0, 3.0, 40.0, 7.0];
    let (lo, hi) = bootstrap_mean_ci(&xs, "test").unwrap();
    assert_eq!(bootstrap_mean_ci(&xs, "test"), Some((lo, hi)), "same stream, same interval");
    assert_ne!(bootstrap_mean_ci(&xs, "other"), Some((lo, hi)));
    assert!(lo >= 0.0 && hi <= 40.0, "within the sample's range: {lo} {hi}");
    // Against the exact bootstrap distribution (5⁵ = 3,125 equally likely resamples): with
    // 10,000 resamples the 2.5% quantile lies between the exact 1.5% and 3.5% quantiles (the
    // binomial SD of the empirical 2.5% level is 0.16%).
    let exact = exact_bootstrap_means(&xs);
    let q = |p: f64| exact[((p * (exact.len() - 1) as f64).round()) as usize];
    assert!(q(0.015) <= lo && lo <= q(0.035), "{} <= {lo} <= {}", q(0.015), q(0.035));
    assert!(q(0.965) <= hi && hi <= q(0.985), "{} <= {hi} <= {}", q(0.965), q(0.985));
    assert_eq!(BOOTSTRAP_RESAMPLES, 10_000);
    // A t interval would go below 0 here: mean 12.4, sd 16.07, 12.4 − 2.776·16.07/√5 = −7.6.
    let t = report::stats::summary(&xs);
    assert!((t.mean - t.ci95 + 7.555).abs() < 0.01, "{t:?}");
    assert_eq!(bootstrap_mean_ci(&[5.0], "one"), Some((5.0, 5.0)));
    assert_eq!(bootstrap_mean_ci(&[], "none"), None);
}
