"""float64 FuzzyART against a live artlib 0.1.12 (``pip install artlib==0.1.12``), bit for bit.

The committed reference files (test_fuzzy_art.py) cover the same claim without artlib; here artlib
itself runs, on those cases and on fresh seeded data, both its compiled FuzzyART
(``artlib.optimized.backends.cpp.FuzzyART``) and its Python one (``artlib.FuzzyART``). Data bounds
are pinned to [0, 1], so artlib rescales nothing. In CI (CI=true) a missing artlib is a failure,
elsewhere a skip.
"""

import warnings

import numpy as np
import pytest
from conftest import ARTLIB_CASES, IN_CI, artlib_case, artlib_data, bits

from artpilot import FuzzyART

try:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import artlib
        from artlib.optimized.backends.cpp.FuzzyART import FuzzyART as ArtlibCompiled
except ImportError:  # pragma: no cover - depends on the environment
    if IN_CI:
        raise
    pytest.skip("artlib is not installed (pip install artlib==0.1.12)", allow_module_level=True)


def run_artlib(cls, X, rho, alpha, beta):
    m = cls(rho=rho, alpha=alpha, beta=beta)
    d = X.shape[1]
    m.set_data_bounds(np.zeros(d), np.ones(d))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m.fit(m.prepare_data(X))
    return np.asarray(m.labels_, dtype=np.int64), np.array(m.W, dtype=np.float64)


def assert_same(X, rho, alpha, beta, cls):
    want_labels, want_w = run_artlib(cls, X, rho, alpha, beta)
    m = FuzzyART(rho=rho, alpha=alpha, beta=beta).fit(X)
    first = np.flatnonzero(m.labels_ != want_labels)
    assert first.size == 0, f"first label difference at row {first[:1]}"
    assert m.weights_.shape == want_w.shape
    assert np.array_equal(bits(m.weights_), bits(want_w))
    return m.n_categories_


def test_artlib_version():
    assert artlib.__version__ == "0.1.12"


@pytest.mark.parametrize("k", range(len(ARTLIB_CASES)))
def test_compiled_artlib_on_the_reference_cases(k):
    rho, alpha, beta, _ = ARTLIB_CASES[k]
    X, labels, _ = artlib_case(k)
    assert_same(X, rho, alpha, beta, ArtlibCompiled)


@pytest.mark.parametrize(
    "rho, alpha, beta, d, n, seed",
    [
        (0.9, 0.001, 1.0, 5, 4000, 101),
        (0.8, 0.001, 0.5, 3, 3000, 102),
        (0.97, 0.0001, 1.0, 2, 3000, 103),
        (0.7, 0.05, 0.2, 6, 2000, 104),
    ],
)
def test_compiled_artlib_on_fresh_seeded_data(rho, alpha, beta, d, n, seed):
    X = artlib_data(np.random.default_rng(seed), n, d)
    assert assert_same(X, rho, alpha, beta, ArtlibCompiled) > 1


@pytest.mark.parametrize("k", [1, 2, 5])  # the small cases: artlib's Python path is slow
def test_python_artlib_on_the_reference_cases(k):
    rho, alpha, beta, _ = ARTLIB_CASES[k]
    X, _, _ = artlib_case(k)
    assert_same(X, rho, alpha, beta, artlib.FuzzyART)
