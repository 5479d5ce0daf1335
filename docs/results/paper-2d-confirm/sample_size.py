"""Sample size of the confirmation (PROTOCOL.md, step 3), from the tuning runs.

    python sample_size.py MEAN SD

MEAN, SD: DDPG's mean and SD over seeds of the primary outcome (final model, mean over the 10
generalization layouts x 5 episodes) at the chosen point. Prints, for a two-sided Welch test at
alpha = 0.05 with equal n and SDs (df = 2n - 2, noncentral t), the smallest n in [100, 200] with
power >= 0.8 for a difference of 10 % of MEAN, or 200 and the smallest difference detectable there.
Needs scipy (1.17.1 was used).
"""
import sys

from scipy import optimize, stats


def power(delta, sd, n, alpha=0.05):
    df = 2 * n - 2
    ncp = delta / (sd * (2.0 / n) ** 0.5)
    t = stats.t.ppf(1 - alpha / 2, df)
    # The lower tail vanishes (and scipy returns NaN for it) far from zero.
    lower = stats.nct.cdf(-t, df, ncp) if ncp < 6 else 0.0
    return stats.nct.sf(t, df, ncp) + lower


def main():
    mean, sd = float(sys.argv[1]), float(sys.argv[2])
    delta = 0.1 * mean
    for n in range(100, 201):
        if power(delta, sd, n) >= 0.8:
            print(f"n = {n} per arm: power {power(delta, sd, n):.3f} for a difference of {delta:.2f} (10 % of {mean:.2f}), SD {sd:.2f}")
            return
    d200 = optimize.brentq(lambda d: power(d, sd, 200) - 0.8, 1e-9, sd)
    print(f"n = 200 per arm: 10 % of {mean:.2f} ({delta:.2f}) has power {power(delta, sd, 200):.3f}; "
          f"the smallest difference detectable with power 0.8 at n = 200 is {d200:.2f} ({100 * d200 / mean:.1f} % of the mean), SD {sd:.2f}")


main()
