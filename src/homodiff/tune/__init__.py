"""Gains from the data (issue 11): :func:`tune` and the package's default.

``homodiff.tune(y, h)`` searches the scale-free form of the gains of a
method (``omega``, ``alpha``, ``theta``: :mod:`.search`) for the lowest value
of an objective (:mod:`.objectives`: without ground truth the RMSE against a
zero-phase smoother's derivative chosen by the van Breugel-Kutz-Brunton loss,
that loss itself, or the one-step prediction error; with a reference the
RMSE against it), evaluating
each population of parameter sets in native calls on both cores
(:mod:`._population`). ``differentiate`` without gains, the streaming
classes' ``from_data`` and ``homodiff tune`` (:mod:`.cli`) all go through
:func:`default_params`. See docs/tuning.md.
"""

from ._population import evaluate, evaluate_losses
from ._tune import (AUTO_FAMILY, AUTO_METHODS, AUTO_ORDERS, DEFAULT_METHOD, MIN_SAMPLES, TuneResult,
                    default_params, tune)

__all__ = ["tune", "TuneResult", "default_params", "evaluate", "evaluate_losses",
           "AUTO_METHODS", "AUTO_FAMILY", "AUTO_ORDERS", "DEFAULT_METHOD", "MIN_SAMPLES"]


# ``homodiff.tune`` is both this package (``homodiff.tune.objectives``, ...)
# and the function (``homodiff.tune(y, h)``): the module object is callable.
import inspect as _inspect
import sys as _sys
import types as _types


class _CallableModule(_types.ModuleType):
    def __call__(self, *args, **kwargs):
        return tune(*args, **kwargs)


_sys.modules[__name__].__class__ = _CallableModule
__signature__ = _inspect.signature(tune)
del _inspect, _sys, _types
