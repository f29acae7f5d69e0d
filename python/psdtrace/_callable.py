"""Modules that can be called like their main function: ``psdtrace.simulate(config)`` runs
``psdtrace.simulate.simulate`` and ``psdtrace.metrics(contour, truth)`` runs
``psdtrace.metrics.contour_metrics``, while ``psdtrace.simulate.Progress`` and
``from psdtrace import metrics`` keep working."""

from __future__ import annotations

import sys
import types


def make_callable(module_name: str, function_name: str) -> None:
    """Calling the module ``module_name`` calls its attribute ``function_name`` (looked up at
    each call); ``help(module)`` shows the module and that function."""
    module = sys.modules[module_name]

    class CallableModule(types.ModuleType):
        def __call__(self, *args, **kwargs):
            return getattr(self, function_name)(*args, **kwargs)

    CallableModule.__name__ = f"callable module {module_name}"
    CallableModule.__call__.__doc__ = getattr(module, function_name).__doc__
    module.__class__ = CallableModule
