//! Unit tests of the distribution functions and summaries (closed forms, tables, quadrature).

use super::dist::*;
use super::*;

#[test]
fn ln_gamma_known_values() {
    // Γ(5) = 24, Γ(0.5) = √π, Γ(10) = 362880.
    assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
    assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
    assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-10);
}

#[test]
fn incomplete_beta_closed_forms() {
    // I_x(1, b) = 1 − (1 − x)^b; I_x(a, 1) = x^a; I_x(a, b) = 1 − I_{1−x}(b, a).
    for &x in &[0.1, 0.37, 0.5, 0.93] {
        assert!((reg_inc_beta(1.0, 3.5, x) - (1.0 - (1.0 - x).powf(3.5))).abs() < 1e-13);
        assert!((reg_inc_beta(2.5, 1.0, x) - x.powf(2.5)).abs() < 1e-13);
        assert!((reg_inc_beta(2.0, 7.0, x) + reg_inc_beta(7.0, 2.0, 1.0 - x) - 1.0).abs() < 1e-13);
    }
}

#[test]
fn t_cdf_closed_forms() {
    // df = 1 (Cauchy): F(t) = 1/2 + atan(t)/π. df = 2: F(t) = 1/2 + t / (2√(2 + t²)).
    for &t in &[-3.0, -0.5, 0.0, 1.0, 2.5, 10.0] {
        let cauchy = 0.5 + f64::atan(t) / std::f64::consts::PI;
        assert!((t_cdf(t, 1.0) - cauchy).abs() < 1e-13, "t = {t}");
        let two = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
        assert!((t_cdf(t, 2.0) - two).abs() < 1e-13, "t = {t}");
    }
}

#[test]
fn t_quantiles_match_tables() {
    // Standard tables of t_{0.975, ν}.
    for (df, q) in [(1.0, 12.706_204_736), (2.0, 4.302_652_730), (9.0, 2.262_157_163), (29.0, 2.045_229_642)]
    {
        assert!((t_quantile(0.975, df) - q).abs() < 1e-6, "df {df}: {}", t_quantile(0.975, df));
    }
    // Large ν → the normal quantile 1.959964.
    assert!((t_quantile(0.975, 1e7) - 1.959_963_985).abs() < 1e-5);
    assert!((t_quantile(0.025, 9.0) + 2.262_157_163).abs() < 1e-6);
}

/// Simpson's rule on the t density: an independent route to the same CDF.
fn t_cdf_by_quadrature(t: f64, df: f64) -> f64 {
    let c = (ln_gamma((df + 1.0) / 2.0) - ln_gamma(df / 2.0)).exp() / (df * std::f64::consts::PI).sqrt();
    let pdf = |x: f64| c * (1.0 + x * x / df).powf(-(df + 1.0) / 2.0);
    let n = 20_000;
    let h = t / n as f64;
    let mut s = pdf(0.0) + pdf(t);
    for i in 1..n {
        s += pdf(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    0.5 + s * h / 3.0
}

#[test]
fn t_cdf_matches_quadrature() {
    for &(t, df) in &[(0.7, 3.0), (2.0, 5.0), (1.3, 17.3), (3.1, 24.9)] {
        assert!((t_cdf(t, df) - t_cdf_by_quadrature(t, df)).abs() < 1e-9, "t {t} df {df}");
    }
    // Table value: F(2.0; 5) = 0.9490303.
    assert!((t_cdf(2.0, 5.0) - 0.949_030_3).abs() < 1e-7);
}

#[test]
fn welch_example() {
    // Wikipedia "Welch's t-test", example 1: t ≈ −2.46, ν ≈ 24.99, p ≈ 0.021.
    let a1 = [27.5, 21.0, 19.0, 23.6, 17.0, 17.9, 16.9, 20.1, 21.9, 22.6, 23.1, 19.6, 19.0, 21.7, 21.4];
    let a2 = [27.1, 22.0, 20.8, 23.4, 23.4, 23.5, 25.8, 22.0, 24.8, 20.2, 21.9, 22.1, 22.9, 20.5, 24.4];
    let w = welch(&a1, &a2).unwrap();
    assert!((w.t + 2.46).abs() < 0.005, "{w:?}");
    assert!((w.df - 24.99).abs() < 0.01, "{w:?}");
    assert!((w.p - 0.021).abs() < 0.0005, "{w:?}");
    // Two-sided p from the quadrature CDF.
    assert!((w.p - 2.0 * (1.0 - t_cdf_by_quadrature(w.t.abs(), w.df))).abs() < 1e-8);
}

#[test]
fn summary_by_hand() {
    // 1, 2, 3, 4: mean 2.5, sd √(5/3), CI = 3.182446·sd/2.
    let s = summary(&[1.0, 2.0, 3.0, 4.0]);
    assert_eq!(s.mean, 2.5);
    assert!((s.sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
    assert!((s.ci95 - 3.182_446_305 * (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-8);
    assert_eq!((s.min, s.max), (1.0, 4.0));
    assert!(summary(&[1.0]).ci95.is_nan());
    assert!(welch(&[1.0], &[1.0, 2.0]).is_none());
    assert!(welch(&[1.0, 1.0], &[2.0, 2.0]).is_none());
}
