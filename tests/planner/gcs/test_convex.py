"""planner.gcs.convex: cvxpy without importing scipy.stats, and scipy.stats still whole afterwards."""

import subprocess
import sys

PROBE = """
import sys
from planner.gcs.convex import cvxpy
cp = cvxpy()
print('scipy.stats' in sys.modules)
x = cp.Variable(2)
prob = cp.Problem(cp.Minimize(cp.sum_squares(x - 1)), [cp.sum(x) <= 1])
prob.solve(solver='CLARABEL')
print(round(float(prob.value), 6))
import importlib
qre = importlib.import_module('cvxpy.atoms.quantum_rel_entr')
import scipy.stats
# cvxpy <= 1.9.3 took entropy from scipy.stats at import (the placeholder's); 1.9.4 uses scipy.special instead
entropy = getattr(qre, 'entropy', scipy.stats.entropy)
print(type(scipy.stats).__name__, round(float(entropy([0.25, 0.75])), 9) == round(float(scipy.stats.entropy([0.25, 0.75])), 9))
print(hasattr(scipy.stats, 'norm'))
"""


def test_cvxpy_is_imported_without_scipy_stats_and_stays_whole():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "0.5", "module", "True", "True"]


def test_cvxpy_after_scipy_stats_is_the_ordinary_import():
    import scipy.stats

    from planner.gcs.convex import cvxpy

    cp = cvxpy()
    assert sys.modules["scipy.stats"] is scipy.stats
    assert cp.Variable(1).size == 1
