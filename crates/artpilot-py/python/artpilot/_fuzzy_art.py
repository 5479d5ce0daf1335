"""``artpilot.FuzzyART``: the ``fuzzy-art`` crate as a scikit-learn clustering estimator."""

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClusterMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from ._native import FuzzyArtCore

_DTYPES = {"float64": np.float64, "float32": np.float32}


class FuzzyART(ClusterMixin, BaseEstimator):
    """Fuzzy ART (Carpenter, Grossberg & Rosen 1991), online, exact and compiled.

    Inputs are complement-coded, I = (x, 1 - x). Choice (eq. 1) T_j = |I ^ w_j| / (alpha + |w_j|),
    categories are searched in decreasing T_j (ties: the lower index); match (eq. 3)
    M_j = |I ^ w_j| / d; the first category with M_j >= rho resonates and learns
    w_J <- beta (I ^ w_J) + (1 - beta) w_J; when none does, a new category w = I is committed
    (at ``max_categories`` the best-choice category learns instead).

    In float64 the labels and weights equal artlib 0.1.12's compiled FuzzyART (data bounds [0, 1])
    bit for bit.

    Parameters
    ----------
    rho : float, default=0.9
        Vigilance, in [0, 1].
    alpha : float, default=0.001
        Choice parameter, finite and > 0.
    beta : float, default=1.0
        Learning rate, in (0, 1]; 1 is fast learning.
    max_categories : int or None, default=None
        Most categories to commit; None is unbounded.
    epochs : int, default=1
        Passes over X in ``fit``, each in row order (online learning).
    dtype : {"float64", "float32"}, default="float64"
        The model's precision (X is converted to it; float32 may differ from float64 at near-ties).

    Attributes
    ----------
    labels_ : ndarray of shape (n_samples,), int64
        Each row's category at the moment it was presented (in the last epoch), as the ``cluster``
        example of the Rust workspace prints them; after ``partial_fit``, those of its batch.
    weights_ : ndarray of shape (n_categories, 2 * n_features_in_)
        The prototypes, complement-coded (w = (u, 1 - v) of each category's box), in order of
        creation, in the model's dtype.
    n_categories_ : int
        Number of categories.
    n_features_in_ : int
        Number of columns seen in ``fit``.

    Notes
    -----
    X must already lie in [0, 1]: nothing is rescaled. NaN, infinite or out-of-range values raise
    ``ValueError`` naming the row, column and value, and nothing is learnt from that call.
    ``predict`` returns, for each row, the first category passing vigilance in choice order, else the
    best-choice category, without learning (artlib's compiled ``predict`` returns the best-choice
    category regardless of vigilance).
    """

    def __init__(self, rho=0.9, alpha=0.001, beta=1.0, max_categories=None, epochs=1, dtype="float64"):
        self.rho = rho
        self.alpha = alpha
        self.beta = beta
        self.max_categories = max_categories
        self.epochs = epochs
        self.dtype = dtype

    def _check_params(self):
        def number(name, value):
            if isinstance(value, bool) or not isinstance(value, Real):
                raise ValueError(f"{name} must be a real number, got {value!r}")
            return float(value)

        rho, alpha, beta = number("rho", self.rho), number("alpha", self.alpha), number("beta", self.beta)
        m = self.max_categories
        if m is not None and (isinstance(m, bool) or not isinstance(m, Integral) or m < 1):
            raise ValueError(f"max_categories must be None or an integer >= 1, got {m!r}")
        e = self.epochs
        if isinstance(e, bool) or not isinstance(e, Integral) or e < 1:
            raise ValueError(f"epochs must be an integer >= 1, got {e!r}")
        if self.dtype not in _DTYPES:
            raise ValueError(f"dtype must be 'float64' or 'float32', got {self.dtype!r}")
        return rho, alpha, beta, (None if m is None else int(m)), int(e)

    def _validate(self, X, reset):
        # C-ordered in the model's dtype: no copy when X already is. Finiteness and the [0, 1] range
        # are checked in Rust, which names the row, column and value.
        return validate_data(
            self, X, reset=reset, dtype=_DTYPES[self.dtype], order="C", ensure_all_finite=False
        )

    def _new_core(self, n_features):
        rho, alpha, beta, max_categories, _ = self._check_params()
        return FuzzyArtCore(
            n_features, rho=rho, alpha=alpha, beta=beta, max_categories=max_categories, dtype=self.dtype
        )

    def _sync(self):
        self.weights_ = self._core.weights()
        self.n_categories_ = self._core.n_categories

    def fit(self, X, y=None):
        """Learns from X in ``epochs`` online passes in row order, from an empty network.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features), values in [0, 1]
        y : ignored

        Returns
        -------
        self
        """
        _, _, _, _, epochs = self._check_params()
        X = self._validate(X, reset=True)
        core = self._new_core(X.shape[1])
        self.labels_ = core.partial_fit(X, epochs)
        self._core = core
        self._sync()
        return self

    def partial_fit(self, X, y=None):
        """Learns from X in one online pass, continuing the network (a new one on the first call).

        ``labels_`` becomes the categories of this batch's rows as they were presented.
        """
        first = not hasattr(self, "_core")
        X = self._validate(X, reset=first)
        core = self._new_core(X.shape[1]) if first else self._core
        self.labels_ = core.partial_fit(X, 1)
        self._core = core
        self._sync()
        return self

    def predict(self, X):
        """The category of each row of X, without learning."""
        check_is_fitted(self)
        X = self._validate(X, reset=False)
        return self._core.predict(X)

    def fit_predict(self, X, y=None):
        """``fit(X)`` and return ``labels_``: each row's category at the moment it was presented."""
        return self.fit(X).labels_

    @property
    def match_clamped_(self):
        """Reported match values clamped from 1 + rounding to 1 (fuzzy-art's counted clamp)."""
        check_is_fitted(self)
        return self._core.match_clamped

    def __sklearn_is_fitted__(self):
        return hasattr(self, "_core")

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = False
        tags.input_tags.positive_only = True
        tags.non_deterministic = False
        return tags
