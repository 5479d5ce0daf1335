"""Shared test data: the fuzzy-art crate's artlib reference cases and a plain Fuzzy ART."""

import os
from pathlib import Path

import numpy as np
import pytest

CRATES = Path(__file__).resolve().parents[2]
#: artlib 0.1.12 reference runs, made once by crates/fuzzy-art/tests/data/gen_artlib.py.
ARTLIB_DATA = CRATES / "fuzzy-art" / "tests" / "data"
#: The hand-worked example of crates/fuzzy-art/README.md ("The cluster example").
TINY_CSV = CRATES.parent / "examples" / "data" / "tiny.csv"

#: (rho, alpha, beta, d) of each case, as in gen_artlib.py.
ARTLIB_CASES = [
    (0.9, 0.001, 1.0, 5),
    (0.75, 0.001, 1.0, 2),
    (0.5, 0.01, 0.5, 5),
    (0.95, 0.001, 0.1, 3),
    (0.9, 0.001, 1.0, 5),
    (0.625, 0.0001, 0.25, 4),
]

IN_CI = os.environ.get("CI", "").lower() == "true"


def artlib_case(k):
    """(X, labels, weights) of reference case k."""
    X = np.loadtxt(ARTLIB_DATA / f"case_{k}.data.csv", delimiter=",", ndmin=2)
    labels = np.loadtxt(ARTLIB_DATA / f"case_{k}.labels.txt", dtype=np.int64)
    W = np.loadtxt(ARTLIB_DATA / f"case_{k}.weights.csv", delimiter=",", ndmin=2)
    return X, labels, W


def artlib_data(rng, n, d):
    """gen_artlib.py's data generator: uniform rows, 1/8-grid rows (exact ties) and a tight cluster."""
    rows = []
    for _ in range(n):
        kind = rng.integers(0, 3)
        if kind == 0:
            rows.append(rng.random(d))
        elif kind == 1:
            rows.append(rng.integers(0, 9, d) / 8.0)
        else:
            rows.append(np.minimum(0.3 + 0.1 * rng.random(d), 1.0))
    return np.array(rows, dtype=np.float64)


def bits(a):
    """The IEEE bit patterns of a float array (so -0.0 != 0.0 and NaN == NaN)."""
    a = np.ascontiguousarray(a)
    return a.view(np.uint64 if a.dtype == np.float64 else np.uint32)


def reference_fuzzy_art(X, rho, alpha, beta, max_categories=None, epochs=1, dtype=np.float64):
    """A plain Fuzzy ART written from the equations (Carpenter, Grossberg & Rosen 1991), for tests.

    Every operation is one numpy scalar operation of ``dtype`` (so float32 rounds as float32), the
    sums run in index order over I = (x, 1 - x), the categories are searched in decreasing choice
    with ties to the lower index, and the first with M = |I ^ w| / d >= rho resonates. Returns
    (labels of the last epoch, weights as a list of category lists, predict function).
    """
    t = dtype
    rho, alpha, beta = t(rho), t(alpha), t(beta)
    one = t(1.0)
    d = X.shape[1]
    W = []

    def encode(x):
        return [t(v) for v in x] + [one - t(v) for v in x]

    def norm(v):
        s = t(0.0)
        for e in v:
            s = s + e
        return s

    def order(I):
        scored = []
        for j, w in enumerate(W):
            num = norm([min(a, b) for a, b in zip(I, w)])
            scored.append((-(num / (alpha + norm(w))), j, num))
        scored.sort(key=lambda s: (s[0], s[1]))
        return scored

    def learn(x):
        I = encode(x)
        scored = order(I)
        for _, j, num in scored:
            if num / t(d) >= rho:
                W[j] = [beta * min(a, b) + (one - beta) * b for a, b in zip(I, W[j])]
                return j
        if max_categories is not None and len(W) >= max_categories:
            j = scored[0][1]
            W[j] = [beta * min(a, b) + (one - beta) * b for a, b in zip(I, W[j])]
            return j
        W.append(I)
        return len(W) - 1

    def predict(x):
        scored = order(encode(x))
        for _, j, num in scored:
            if num / t(d) >= rho:
                return j
        return scored[0][1]

    labels = None
    for _ in range(epochs):
        labels = [learn(x) for x in X]
    return np.array(labels, dtype=np.int64), W, predict


@pytest.fixture
def rng():
    return np.random.default_rng(20240611)
