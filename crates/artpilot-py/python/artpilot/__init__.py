"""artpilot for Python: a fast, exact Fuzzy ART and the paper's 2D obstacle world.

- :class:`artpilot.FuzzyART`: Fuzzy ART (Carpenter, Grossberg & Rosen 1991) as a scikit-learn
  estimator, compiled from the ``fuzzy-art`` crate (in float64 it reproduces artlib 0.1.12's
  compiled FuzzyART label for label and weight for weight). scikit-learn is imported on first use.
- :class:`artpilot.Sim2dEnv`: the 2D world of Ye & Zhou (the ``sim2d`` crate) as a
  ``gymnasium.Env``, registered as ``artpilot/Sim2d-v0`` by ``import artpilot``.
"""

from ._native import MODEL_FORMAT_VERSION, __version__
from ._sim2d import ENV_ID, Sim2dEnv, register

__all__ = ["ENV_ID", "FuzzyART", "MODEL_FORMAT_VERSION", "Sim2dEnv", "__version__"]

register()


def __getattr__(name):
    # FuzzyART subclasses scikit-learn's BaseEstimator: import sklearn only when it is asked for.
    if name == "FuzzyART":
        from ._fuzzy_art import FuzzyART

        return FuzzyART
    raise AttributeError(f"module 'artpilot' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | {"FuzzyART"})
