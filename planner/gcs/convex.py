"""cvxpy for the refinement's convex steps, imported on first use without the scipy.stats it does not need.

cvxpy 1.x imports scipy.stats at import time only for ``scipy.stats.entropy``, the numeric value of its
quantum relative entropy atoms (which the refinement never builds). Importing scipy.stats costs about 0.4 s
of CPU (its distributions generate their docstrings at import), a tenth of a whole ``gcs plan`` of the bundled
example. So while cvxpy is imported, a placeholder module stands in for scipy.stats: its ``entropy`` imports
the real function when called, and any other attribute loads the real scipy.stats. The placeholder leaves
``sys.modules`` as soon as cvxpy's import ends, so every later ``import scipy.stats`` gets the real module.
cvxpy 1.9.4 no longer imports scipy.stats (its atoms take ``entr`` from scipy.special); there the placeholder is
simply never asked for anything, and the import is the ordinary one.
"""

from __future__ import annotations

import importlib
import sys
import types

__all__ = ["cvxpy"]

_STATS = "scipy.stats"


def _real_stats():
    if isinstance(sys.modules.get(_STATS), _Placeholder):
        del sys.modules[_STATS]
    return importlib.import_module(_STATS)


def _entropy(*args, **kwargs):
    return _real_stats().entropy(*args, **kwargs)


class _Placeholder(types.ModuleType):
    def __getattr__(self, name):  # anything but entropy: the real module (correct, only slower)
        if name.startswith("__"):  # the import system probing (e.g. __path__ for a package): not a package
            raise AttributeError(name)
        return getattr(_real_stats(), name)


def cvxpy():
    """The cvxpy module (imported once; the placeholder above stands in for scipy.stats meanwhile)."""
    if "cvxpy" in sys.modules or _STATS in sys.modules:
        return importlib.import_module("cvxpy")
    placeholder = _Placeholder(_STATS)
    placeholder.entropy = _entropy
    sys.modules[_STATS] = placeholder
    try:
        return importlib.import_module("cvxpy")
    finally:
        if sys.modules.get(_STATS) is placeholder:
            del sys.modules[_STATS]
