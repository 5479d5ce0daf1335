"""Benchmarks of the Python package against its peers; prints markdown tables.

1. ``artpilot.FuzzyART`` (float64 and float32) against artlib 0.1.12's FuzzyART, compiled
   (``artlib.optimized.backends.cpp.FuzzyART``) and Python (``artlib.FuzzyART``), on the same data:
   one online pass over seeded clustered 5-d data in [0, 1] (30 Gaussian blobs, sigma 0.03) at
   rho 0.9, alpha 0.001, beta 1; samples/s and whether the labels are identical to artpilot's
   float64 labels.
2. ``Sim2dEnv.step`` against gymnasium's MountainCarContinuous-v0 (a pure-Python step), both
   unwrapped and through ``gymnasium.make``'s wrappers, with random actions drawn beforehand and a
   reset whenever an episode ends; plus the same world stepped by a plain Rust loop
   (``artpilot._native.sim2d_rollout``), which is the floor the Python call overhead sits on.

Each figure is the best of ``--repeats`` runs (a preempted run can only be slower). Needs
``pip install artlib==0.1.12`` for the artlib rows (skipped without it)::

    python python/bench.py [--samples 20000] [--python-samples 2000] [--steps 200000] [--repeats 3]
"""

import argparse
import json
import os
import platform
import time
import warnings

import gymnasium as gym
import numpy as np

import artpilot
from artpilot import FuzzyART
from artpilot._native import sim2d_rollout
from artpilot._sim2d import sim2d_config


def clustered(n, d=5, centres=30, sigma=0.03, seed=0):
    rng = np.random.default_rng(seed)
    c = rng.uniform(0.1, 0.9, (centres, d))
    X = c[rng.integers(0, centres, n)] + sigma * rng.standard_normal((n, d))
    return np.clip(X, 0.0, 1.0)


def best_time(fn, repeats):
    best, out = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def same_labels(a, b):
    if np.array_equal(a, b):
        return "identical"
    return f"no: {np.mean(a != b):.1%} of rows differ"


def artlib_fit(cls, X, repeats=1):
    """Best time of ``repeats`` fits from scratch (complement coding outside the timed region)."""
    best = float("inf")
    for _ in range(repeats):
        m = cls(rho=0.9, alpha=0.001, beta=1.0)
        m.set_data_bounds(np.zeros(X.shape[1]), np.ones(X.shape[1]))
        prepared = m.prepare_data(X)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t = time.perf_counter()
            m.fit(prepared)
            best = min(best, time.perf_counter() - t)
    return best, np.asarray(m.labels_), len(m.W)


def bench_fuzzy_art(n, n_python, repeats):
    X = clustered(n)
    rows = []
    reference = {}
    for dtype in ("float64", "float32"):
        Xd = X.astype(dtype)
        secs, m = best_time(lambda: FuzzyART(rho=0.9, dtype=dtype).fit(Xd), repeats)
        reference[dtype] = m.labels_
        if dtype == "float64":
            same = "(the reference)"
        else:  # float32 rounds differently at near-ties, and one different label changes later ones
            same = same_labels(m.labels_, reference["float64"])
        rows.append((f"artpilot.FuzzyART ({dtype})", n, m.n_categories_, n / secs, same))
        secs, _ = best_time(lambda: m.predict(Xd), repeats)
        rows.append((f"artpilot.FuzzyART.predict ({dtype})", n, m.n_categories_, n / secs, "-"))
    try:
        import artlib
        from artlib.optimized.backends.cpp.FuzzyART import FuzzyART as Compiled
    except ImportError:
        rows.append(("artlib (not installed)", 0, 0, float("nan"), "-"))
        return rows
    secs, labels, k = artlib_fit(Compiled, X, repeats)
    rows.append((f"artlib {artlib.__version__} FuzzyART, compiled", n, k, n / secs,
                 same_labels(labels, reference["float64"])))
    Xs = X[:n_python]
    secs, labels, k = artlib_fit(artlib.FuzzyART, Xs)
    want = FuzzyART(rho=0.9).fit(Xs).labels_
    rows.append((f"artlib {artlib.__version__} FuzzyART, Python (first {n_python:,} rows)", n_python, k,
                 n_python / secs, same_labels(labels, want)))
    return rows


def step_loop(env, actions):
    env.reset(seed=0)
    step, reset = env.step, env.reset
    t = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            reset()
    return time.perf_counter() - t


def bench_step(steps, repeats):
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, 1)).astype(np.float32)
    action_list = list(acts)
    rows = []
    for name, make in (
        ("artpilot Sim2dEnv, unwrapped", lambda: artpilot.Sim2dEnv()),
        ("artpilot Sim2dEnv, gymnasium.make", lambda: gym.make("artpilot/Sim2d-v0")),
        ("MountainCarContinuous-v0, unwrapped", lambda: gym.make("MountainCarContinuous-v0").unwrapped),
        ("MountainCarContinuous-v0, gymnasium.make", lambda: gym.make("MountainCarContinuous-v0")),
    ):
        env = make()
        secs, _ = best_time(lambda: step_loop(env, action_list), repeats)
        rows.append((name, steps, secs / steps * 1e6, steps / secs))
    cfg = json.dumps(sim2d_config())
    secs, _ = best_time(lambda: sim2d_rollout(cfg, 0, acts[:, 0]), repeats)
    rows.append(("sim2d in a Rust loop (sim2d_rollout)", steps, secs / steps * 1e6, steps / secs))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20_000)
    ap.add_argument("--python-samples", type=int, default=2_000)
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average {load}; Python {platform.python_version()}, "
          f"numpy {np.__version__}, gymnasium {gym.__version__}, artpilot {artpilot.__version__}")
    print("\n| Fuzzy ART, one online pass (rho 0.9, 5-d, 30 blobs) | samples | categories | samples/s | labels vs artpilot float64 |")
    print("| --- | ---: | ---: | ---: | --- |")
    for name, n, k, rate, same in bench_fuzzy_art(args.samples, args.python_samples, args.repeats):
        print(f"| {name} | {n:,} | {k:,} | {rate:,.0f} | {same} |")
    print("\n| env step (random actions, resets included) | steps | µs/step | steps/s |")
    print("| --- | ---: | ---: | ---: |")
    for name, n, us, rate in bench_step(args.steps, args.repeats):
        print(f"| {name} | {n:,} | {us:.2f} | {rate:,.0f} |")


if __name__ == "__main__":
    main()
