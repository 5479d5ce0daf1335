"""scikit-learn's ``check_estimator`` on FuzzyART: a stated, justified subset.

FuzzyART takes X already in [0, 1] and rescales nothing (values outside are a ValueError naming the
row, column and value). Many of scikit-learn's checks feed it Gaussian or shifted data outside
[0, 1], so they fail on the domain alone. The subset is pinned in two ways:

1. On FuzzyART itself every check passes except exactly those in ``DOMAIN_FAILURES``, and each of
   those fails with FuzzyART's own "not a finite value in [0, 1]" ValueError: no other cause.
2. The same checks all pass on ``UnitFuzzyART``, FuzzyART with X squashed into (0, 1) by the
   logistic function first (a test-only subclass: NaN and inf stay as they are, so the NaN/inf
   checks still see FuzzyART's own errors). So every check in (1)'s list works on FuzzyART's code
   paths when the data is in its domain.
"""

import warnings

import numpy as np
from sklearn.utils.estimator_checks import check_estimator

from artpilot import FuzzyART

# Checks whose generated X leaves [0, 1] (scikit-learn 1.6-1.9 names).
DOMAIN_FAILURES = {
    "check_estimators_dtypes",
    "check_estimators_fit_returns_self",
    "check_readonly_memmap_input",
    "check_pipeline_consistency",
    "check_estimators_overwrite_params",
    "check_estimators_pickle",
    "check_f_contiguous_array_estimator",
    "check_clustering",
    "check_estimators_partial_fit_n_features",
    "check_methods_sample_order_invariance",
    "check_methods_subset_invariance",
    "check_fit2d_1sample",
    "check_fit2d_1feature",
    "check_dict_unchanged",
    "check_dont_overwrite_parameters",
    "check_fit_idempotent",
    "check_fit_check_is_fitted",
    "check_n_features_in",
    "check_n_features_in_after_fitting",
    "check_fit2d_predict1d",
    # Negative input must fail with "Negative values in data" (FuzzyART's tag says positive_only,
    # truthfully): FuzzyART reports the first value outside [0, 1] in row order, here 1.6355 > 1
    # in row 0 of the shifted iris data, so the message names that value instead.
    "check_positive_only_tag_during_fit",
}
# Skipped by scikit-learn itself unless SCIPY_ARRAY_API=1 (FuzzyART takes numpy arrays only).
SKIPPED = {"check_array_api_input"}


class UnitFuzzyART(FuzzyART):
    """FuzzyART on logistic(X): scikit-learn's generated data mapped into (0, 1), for the checks."""

    def _validate(self, X, reset):
        X = super()._validate(X, reset)
        with np.errstate(over="ignore"):
            return np.where(np.isfinite(X), 1.0 / (1.0 + np.exp(-X)), X).astype(X.dtype)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.positive_only = False
        return tags


def run_checks(estimator):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return check_estimator(estimator, on_fail=None)


def outcome(results):
    failed = {r["check_name"]: r["exception"] for r in results if r["status"] == "failed"}
    skipped = {r["check_name"] for r in results if r["status"] == "skipped"}
    passed = {r["check_name"] for r in results if r["status"] == "passed"}
    return passed, failed, skipped


def test_check_estimator_fails_only_on_the_input_domain():
    results = run_checks(FuzzyART())
    passed, failed, skipped = outcome(results)
    assert skipped <= SKIPPED
    unexpected = {k: repr(v) for k, v in failed.items() if k not in DOMAIN_FAILURES}
    assert not unexpected
    # and every listed check does fail (a list that no longer matches scikit-learn is caught)
    ran = {r["check_name"] for r in results}
    assert set(failed) == DOMAIN_FAILURES & ran
    for name, exc in failed.items():
        # FuzzyART's own ValueError, or scikit-learn's AssertionError quoting it
        assert isinstance(exc, (ValueError, AssertionError)), (name, exc)
        assert "is not a finite value in [0, 1]" in str(exc), (name, exc)
    # the checks that must pass on FuzzyART's own input handling, among others
    for name in (
        "check_estimators_nan_inf",
        "check_estimators_empty_data_messages",
        "check_fit_non_negative",
        "check_fit1d",
        "check_complex_data",
        "check_dtype_object",
        "check_estimator_sparse_array",
        "check_get_params_invariance",
        "check_set_params",
        "check_no_attributes_set_in_init",
        "check_parameters_default_constructible",
        "check_estimators_unfitted",
        "check_do_not_raise_errors_in_init_or_set_params",
    ):
        assert name in passed, name
    assert len(passed) >= 20


def test_the_domain_failures_pass_with_data_in_the_domain():
    results = run_checks(UnitFuzzyART())
    passed, failed, skipped = outcome(results)
    assert {k: repr(v) for k, v in failed.items()} == {}
    assert skipped <= SKIPPED
    # every check that FuzzyART fails on the domain ran and passed here (those scikit-learn runs
    # for this version)
    ran_on_fuzzy_art = {r["check_name"] for r in run_checks(FuzzyART())}
    assert (DOMAIN_FAILURES & ran_on_fuzzy_art) <= passed
