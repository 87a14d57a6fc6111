"""A fold and a pitchfork in one continuation step (fem_ribbon.continuation): both located.

The gradient system of E(x, y; t) = x³/3 − t x + (x − c) y²/2 + y⁴/4 has the branch y = 0,
x² = t, which folds at t = 0 (x = 0, the eigenvalue 2x crosses) and has a pitchfork at x = c,
t = c² (the eigenvalue x − c crosses); the emanating branch is y² = c − x,
t = x² + (c − x)/2.  With c small and steps long, one step holds both, and its negative count
changes by 2: a located fold alone would hide the pitchfork.
"""
from types import SimpleNamespace

import numpy as np
import pytest
from petsc4py import PETSc

from fem_ribbon.continuation import Continuation, ContinuationSettings

C = 0.02


class FoldAndPitchfork:
    """The Problem interface (fem_ribbon.problem) of the system above, dense on 2 dofs."""

    def __init__(self, x, t):
        self.t, self.size, self.null_pivot = t, 2, 0.0
        self.u = PETSc.Vec().createSeq(2, comm=PETSc.COMM_SELF)
        self.u.array[:] = (x, 0.0)
        snes = SimpleNamespace(getTolerances=lambda: (1e-13, 1e-13, 0.0, 50))
        self.solver = SimpleNamespace(snes=snes, b=self.u.duplicate())
        self.fm = SimpleNamespace(has_eta=False, angle=False)
        self.J = None

    def set_parameter(self, t):
        self.t = float(t)

    def _gradient(self, x, y):
        return np.array([x * x - self.t + 0.5 * y * y, (x - C) * y + y**3])

    def _hessian(self):
        x, y = self.u.array
        return np.array([[2.0 * x, y], [y, x - C + 3.0 * y * y]])

    def residual(self, F, x=None):
        F.array[:] = self._gradient(*(self.u if x is None else x).array)
        return F

    def dF_dt(self, out, x=None):
        out.array[:] = (-1.0, 0.0)
        return out

    def jacobian(self, shift=0.0):
        self.J = self._hessian()

    def solve(self, rhs, out):
        out.array[:] = np.linalg.solve(self.J, rhs.array)
        return out

    def constrained_hessian(self, count, vectors=False, hold=()):
        values, modes = np.linalg.eigh(self._hessian())
        if not vectors:
            return values[:count], None
        vecs = []
        for m in modes.T[:count]:
            v = self.u.duplicate()
            v.array[:] = m
            vecs.append(v)
        return values[:count], vecs

    def state(self):
        return self.u.copy()

    def set_state(self, x):
        x.copy(self.u)


def run(ds, follow=()):
    x0 = -0.3  # on the lower half of the branch, t = x² decreasing towards the fold
    problem = FoldAndPitchfork(x0, x0 * x0)
    settings = ContinuationSettings(ds=ds, ds_min=ds, ds_max=ds, max_points=8, t_min=-1.0,
                                    t_max=0.2, direction=-1, eigenvalues=2, metric="dofs",
                                    follow=follow)
    cont = Continuation(problem, settings)
    return cont, cont.run()


def test_fold_and_pitchfork_in_one_step_are_both_located():
    cont, branches = run(ds=0.12)
    main = branches[0]
    counts = [p.negative for p in main.points]
    jumps = [abs(b - a) for a, b in zip(counts, counts[1:])]
    assert 2 in jumps, f"no step holds both crossings: counts {counts}"  # the case under test
    folds = [sp for sp in cont.specials if sp.kind == "fold"]
    bifurcations = [sp for sp in cont.specials if sp.kind == "bifurcation"]
    assert len(folds) == 1 and abs(folds[0].t) < 1e-9
    assert (folds[0].negative_before, folds[0].negative_after) == (2, 1)  # its own crossing
    assert len(bifurcations) == 1
    sp = bifurcations[0]
    assert abs(sp.t - C * C) < 1e-9
    assert (sp.negative_before, sp.negative_after) == (1, 0)
    mode = sp.mode.array / np.linalg.norm(sp.mode.array)
    assert abs(abs(mode[1]) - 1.0) < 1e-8  # the critical mode is the symmetry-breaking y


def test_the_pitchfork_beside_a_fold_can_be_followed():
    cont, branches = run(ds=0.12, follow=(1,))
    assert len(branches) == 2
    side = branches[1]
    assert len(side.points) > 2
    for p, u in zip(side.points, side.states):
        x, y = u.array
        assert abs(y * y - (C - x)) < 1e-9
        assert p.t == pytest.approx(x * x + 0.5 * (C - x), abs=1e-9)
        assert abs(y) > 0.0 or p.kind == "switch"
