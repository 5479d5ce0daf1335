"""artpilot.FuzzyART: hand-worked numbers, artlib's reference runs, a plain reimplementation, errors,
parameters and pickling."""

import os
import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import ARTLIB_CASES, ARTLIB_DATA, CRATES, TINY_CSV, artlib_case, bits, reference_fuzzy_art
from sklearn.base import clone

from artpilot import FuzzyART


def test_tiny_example_worked_by_hand():
    # crates/fuzzy-art/README.md, "The cluster example": rho 0.75, alpha 0.001, beta 1; every value
    # is dyadic, so each row's outcome was worked out exactly by hand there (row 4 and 7 match at
    # exactly rho, row 8 breaks a choice tie towards the lower index, row 9 is a reset).
    X = np.loadtxt(TINY_CSV, delimiter=",")
    m = FuzzyART(rho=0.75, alpha=0.001, beta=1.0)
    labels = m.fit_predict(X)
    assert labels.tolist() == [0, 1, 0, 0, 2, 1, 0, 1, 2, 3]
    assert labels.dtype == np.int64
    assert m.labels_.tolist() == labels.tolist()
    assert m.n_categories_ == 4
    assert m.weights_.shape == (4, 4)
    assert m.weights_.tolist() == [
        [0.25, 0.25, 0.5, 0.5],
        [0.75, 0.375, 0.125, 0.25],
        [0.875, 0.0, 0.0, 0.75],
        [0.5, 0.875, 0.5, 0.125],
    ]


@pytest.mark.parametrize("k", range(len(ARTLIB_CASES)))
def test_float64_equals_committed_artlib_reference(k):
    # Reference files made once with artlib 0.1.12's compiled FuzzyART (bounds pinned to [0, 1]).
    rho, alpha, beta, d = ARTLIB_CASES[k]
    X, labels, W = artlib_case(k)
    m = FuzzyART(rho=rho, alpha=alpha, beta=beta).fit(X)
    first = np.flatnonzero(m.labels_ != labels)
    assert first.size == 0, f"case {k}: first label difference at row {first[:1]}"
    assert m.weights_.shape == W.shape == (W.shape[0], 2 * d)
    assert np.array_equal(bits(m.weights_), bits(W))


@pytest.mark.parametrize(
    "rho, alpha, beta, max_categories, epochs",
    [
        (0.9, 0.001, 1.0, None, 1),
        (0.7, 0.01, 0.5, None, 3),
        (0.8, 0.001, 0.25, 6, 2),
        (0.0, 1.0, 1.0, None, 1),
        (1.0, 0.001, 0.1, None, 1),
    ],
)
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_equals_plain_reimplementation(rng, rho, alpha, beta, max_categories, epochs, dtype):
    # Grid values (multiples of 1/4) give exact ties in choice and match; uniform rows the rest.
    X = np.where(rng.random((150, 3)) < 0.5, rng.integers(0, 5, (150, 3)) / 4.0, rng.random((150, 3)))
    t = np.float64 if dtype == "float64" else np.float32
    X = X.astype(t)
    want_labels, want_w, predict = reference_fuzzy_art(X, rho, alpha, beta, max_categories, epochs, t)
    m = FuzzyART(rho=rho, alpha=alpha, beta=beta, max_categories=max_categories, epochs=epochs, dtype=dtype)
    m.fit(X)
    assert m.labels_.tolist() == want_labels.tolist()
    assert m.weights_.dtype == t
    assert np.array_equal(bits(m.weights_), bits(np.array(want_w, dtype=t).reshape(-1, 6)))
    if max_categories is not None:
        assert m.n_categories_ == max_categories
    Y = rng.random((60, 3)).astype(t)
    assert m.predict(Y).tolist() == [predict(y) for y in Y]


def test_labels_are_as_presented_not_final(rng):
    # labels_ = the category at presentation (the cluster example's output), which can differ from
    # predict after training: category boxes grow after a row was labelled.
    X = rng.random((400, 2))
    m = FuzzyART(rho=0.6).fit(X)
    want, _, _ = reference_fuzzy_art(X, 0.6, 0.001, 1.0)
    assert m.labels_.tolist() == want.tolist()
    assert m.fit_predict(X).tolist() == want.tolist()
    assert (m.predict(X) != m.labels_).any()


def test_epochs_labels_are_the_last_pass(rng):
    X = rng.random((200, 4))
    two = FuzzyART(rho=0.8, beta=0.5, epochs=2).fit(X)
    one = FuzzyART(rho=0.8, beta=0.5).fit(X)
    again = one.partial_fit(X)  # the second pass, continuing the same network
    assert two.labels_.tolist() == again.labels_.tolist()
    assert np.array_equal(bits(two.weights_), bits(again.weights_))


def test_partial_fit_continues_like_one_pass(rng):
    X = rng.random((300, 3))
    whole = FuzzyART(rho=0.85).fit(X)
    parts = FuzzyART(rho=0.85)
    labels = []
    for chunk in np.array_split(X, 7):
        labels.extend(parts.partial_fit(chunk).labels_.tolist())
    assert labels == whole.labels_.tolist()
    assert np.array_equal(bits(parts.weights_), bits(whole.weights_))
    # fit starts again from an empty network
    assert parts.fit(X[:10]).n_categories_ == FuzzyART(rho=0.85).fit(X[:10]).n_categories_


def test_layouts_and_dtypes_of_x(rng):
    X = rng.random((120, 3))
    want = FuzzyART().fit(X).labels_
    assert FuzzyART().fit(np.asfortranarray(X)).labels_.tolist() == want.tolist()
    assert FuzzyART().fit(X.tolist()).labels_.tolist() == want.tolist()
    ro = X.copy()
    ro.flags.writeable = False
    assert FuzzyART().fit(ro).labels_.tolist() == want.tolist()
    assert FuzzyART().fit(X[:, ::-1].copy()[:, ::-1]).labels_.tolist() == want.tolist()  # strided view


def nearest_f32(decimal):
    """The float32 nearest the decimal literal, found exactly with fractions."""
    from fractions import Fraction

    c = np.float32(float(decimal))
    candidates = [np.nextafter(c, np.float32(0)), c, np.nextafter(c, np.float32(1))]
    return min(candidates, key=lambda v: abs(Fraction(float(v)) - Fraction(decimal)))


@pytest.mark.parametrize("literal", ["0.9", "0.66043820977211"])
def test_float32_parameters_are_read_as_decimals(literal):
    # In float32, rho is the f32 nearest the decimal literal (as a config file is read), not the
    # f64 nearest it rounded again: for 0.66043820977211 the two differ by one ulp
    # (crates/fuzzy-art/README.md). With d = 1, a row x against the box of (1) matches at M = x,
    # so x = rho resonates and the next float32 below does not.
    rho32 = nearest_f32(literal)
    if literal != "0.9":
        assert rho32 != np.float32(float(literal))  # the case where double rounding is wrong
    below = np.nextafter(rho32, np.float32(0))
    for x, want in ((rho32, [0, 0]), (below, [0, 1])):
        m = FuzzyART(rho=float(literal), dtype="float32").fit(np.array([[1.0], [x]], dtype=np.float32))
        assert m.labels_.tolist() == want, (literal, x)


@pytest.mark.parametrize(
    "value, shown",
    [(np.nan, "NaN"), (np.inf, "inf"), (-np.inf, "-inf"), (1.5, "1.5"), (-0.25, "-0.25")],
)
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_bad_values_name_row_column_and_value(value, shown, dtype):
    X = np.full((5, 3), 0.5)
    X[3, 2] = value
    m = FuzzyART(dtype=dtype)
    with pytest.raises(ValueError, match=rf"row 3, column 2") as e:
        m.fit(X)
    assert f"X[3, 2] = {shown}:" in str(e.value)
    assert "[0, 1]" in str(e.value)
    if value < 0:
        assert "Negative values in data" in str(e.value)


def test_a_bad_row_learns_nothing(rng):
    m = FuzzyART(rho=0.9).fit(rng.random((50, 2)))
    w, n = m.weights_.copy(), m.n_categories_
    X = rng.random((20, 2))
    X[19, 0] = 1.0000001
    with pytest.raises(ValueError, match=r"row 19, column 0"):
        m.partial_fit(X)
    assert m.n_categories_ == n
    assert np.array_equal(bits(m._core.weights()), bits(w))
    with pytest.raises(ValueError, match=r"row 19, column 0"):
        m.predict(X)


def test_wrong_number_of_columns(rng):
    m = FuzzyART().fit(rng.random((10, 3)))
    for method in (m.predict, m.partial_fit):
        with pytest.raises(ValueError, match="X has 2 features, but FuzzyART is expecting 3 features"):
            method(rng.random((4, 2)))
    with pytest.raises(ValueError, match="Expected 2D array"):
        m.predict(rng.random(3))


@pytest.mark.parametrize(
    "params, message",
    [
        ({"rho": 1.5}, r"rho \(vigilance\) must be in \[0, 1\], got 1.5"),
        ({"rho": -0.1}, r"rho \(vigilance\) must be in \[0, 1\], got -0.1"),
        ({"rho": float("nan")}, r"rho \(vigilance\) must be a number, got NaN"),
        ({"alpha": 0.0}, r"alpha \(choice\) must be finite and > 0, got 0.0"),
        ({"alpha": float("inf")}, r"alpha \(choice\) must be finite and > 0, got inf"),
        ({"beta": 0.0}, r"beta \(learning rate\) must be in \(0, 1\], got 0.0"),
        ({"beta": 1.01}, r"beta \(learning rate\) must be in \(0, 1\], got 1.01"),
        ({"rho": "high"}, r"rho must be a real number, got 'high'"),
        ({"max_categories": 0}, r"max_categories must be None or an integer >= 1, got 0"),
        ({"max_categories": 2.5}, r"max_categories must be None or an integer >= 1, got 2.5"),
        ({"epochs": 0}, r"epochs must be an integer >= 1, got 0"),
        ({"dtype": "float16"}, r"dtype must be 'float64' or 'float32', got 'float16'"),
    ],
)
def test_bad_parameters_raise_at_fit(params, message):
    m = FuzzyART(**params)  # scikit-learn convention: __init__ only stores
    with pytest.raises(ValueError, match=message):
        m.fit(np.full((3, 2), 0.5))


@pytest.mark.parametrize(
    "alpha, message", [(1e300, r"got 1e300 \(inf in float32\)"), (1e-50, r"got 1e-50 \(0.0 in float32\)")]
)
def test_alpha_beyond_float32_range_is_an_error(alpha, message):
    with pytest.raises(ValueError, match=r"alpha \(choice\) must be finite and > 0, " + message):
        FuzzyART(alpha=alpha, dtype="float32").fit(np.full((3, 2), 0.5, dtype=np.float32))
    FuzzyART(alpha=alpha).fit(np.full((3, 2), 0.5))  # fine in float64


def test_get_params_set_params_clone():
    m = FuzzyART(rho=0.7, max_categories=10)
    assert m.get_params() == {
        "rho": 0.7,
        "alpha": 0.001,
        "beta": 1.0,
        "max_categories": 10,
        "epochs": 1,
        "dtype": "float64",
    }
    m.set_params(beta=0.5, dtype="float32")
    c = clone(m)
    assert c.get_params()["beta"] == 0.5 and c.get_params()["dtype"] == "float32"
    assert not hasattr(c, "labels_")


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_pickle_round_trip_continues_identically(rng, dtype):
    X = rng.random((300, 4)).astype(dtype)
    m = FuzzyART(rho=0.8, beta=0.5, dtype=dtype).fit(X[:200])
    blob = pickle.dumps(m)
    assert b'"format_version":2' in blob  # the fuzzy-art crate's serde format inside
    r = pickle.loads(blob)
    assert r.get_params() == m.get_params()
    assert np.array_equal(bits(r.weights_), bits(m.weights_)) and r.weights_.dtype == np.dtype(dtype)
    assert r.labels_.tolist() == m.labels_.tolist()
    assert r.predict(X).tolist() == m.predict(X).tolist()
    r.partial_fit(X[200:])
    m.partial_fit(X[200:])
    assert r.labels_.tolist() == m.labels_.tolist()
    assert np.array_equal(bits(r.weights_), bits(m.weights_))


def test_unfitted_predict_raises():
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        FuzzyART().predict(np.full((2, 2), 0.5))


def cluster_binary():
    """The root package's `cluster` example, if built (`cargo test --workspace --release` builds it)."""
    dirs = [os.environ.get("CARGO_TARGET_DIR"), str(CRATES.parent / "target")]
    for d in filter(None, dirs):
        p = Path(d) / "release" / "examples" / "cluster"
        if p.is_file() and os.access(p, os.X_OK):
            return p
    return None


@pytest.mark.parametrize("k, epochs", [(0, 2), (3, 1), (5, 3)])
def test_labels_and_weights_equal_the_cluster_example(tmp_path, k, epochs):
    # The CLI's output itself: E x rows labels (epoch after epoch) and the final weights.
    exe = cluster_binary()
    if exe is None:
        pytest.skip("the cluster example is not built (cargo build --release --example cluster)")
    rho, alpha, beta, _ = ARTLIB_CASES[k]
    data = ARTLIB_DATA / f"case_{k}.data.csv"
    weights = tmp_path / "w.csv"
    out = subprocess.run(
        [exe, "--rho", repr(rho), "--alpha", repr(alpha), "--beta", repr(beta), "--epochs", str(epochs),
         "--weights", weights, data],
        check=True, capture_output=True, text=True,
    ).stdout.split()
    X = np.loadtxt(data, delimiter=",", ndmin=2)
    printed = np.array(out, dtype=np.int64).reshape(epochs, len(X))
    for e in range(epochs):
        m = FuzzyART(rho=rho, alpha=alpha, beta=beta, epochs=e + 1).fit(X)
        assert m.labels_.tolist() == printed[e].tolist(), f"epoch {e + 1}"
    W = np.loadtxt(weights, delimiter=",", ndmin=2)
    assert np.array_equal(bits(m.weights_), bits(W))
