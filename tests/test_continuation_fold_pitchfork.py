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

from fem_ribbon.continuation import Continuation, ContinuationSettings, Special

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



C_SIDE = 0.5  # the pitchfork at (x, t) = (c, c²) with the emanating branch below it in t


class PitchforkFromItsSide(FoldAndPitchfork):
    """The system above with c = 1/2: the emanating branch, t = c² − y²/2 + y⁴, stable and
    below c² in t, goes through y = 0 at the pitchfork, its fold; the branch y = 0, x² = t,
    is stable above c² (count 0) and has one negative eigenvalue (x − c) below it."""

    def _gradient(self, x, y):
        return np.array([x * x - self.t + 0.5 * y * y, (x - C_SIDE) * y + y**3])

    def _hessian(self):
        x, y = self.u.array
        return np.array([[2.0 * x, y], [y, x - C_SIDE + 3.0 * y * y]])

    def solve(self, rhs, out):
        # as MUMPS's null pivots in fem_ribbon.problem: components along singular values
        # below null_pivot ‖J‖ are dropped (the branch y = 0 crosses the exact pitchfork)
        out.array[:] = np.linalg.lstsq(self.J, rhs.array, rcond=self.null_pivot or None)[0]
        return out


def side_continuation(y0=0.4, ds=0.01):
    """The emanating branch followed from y = y0 > 0 through the pitchfork at y = 0."""
    x0 = C_SIDE - y0 * y0
    problem = PitchforkFromItsSide(x0, x0 * x0 + 0.5 * y0 * y0)
    problem.u.array[1] = y0
    settings = ContinuationSettings(ds=ds, ds_min=1e-6, ds_max=ds, max_points=14, t_min=0.1,
                                    t_max=0.5, direction=1, eigenvalues=2, metric="dofs")
    cont = Continuation(problem, settings)
    cont.run()
    return cont


def check_symmetric(cont, branch, sign):
    """Every point of `branch` past its first is on y = 0, x² = t, on the side `sign` of the
    pitchfork in t, with the count of that side."""
    assert len(branch.points) > 3, branch.stop_reason
    for p, u in zip(branch.points[1:], branch.states[1:]):
        x, y = u.array
        assert abs(y) < 1e-10 and abs(x * x - p.t) < 1e-10, (p.t, x, y)
        if sign * (x - C_SIDE) > 1e-12:
            assert p.negative == (0 if x > C_SIDE else 1), (p.t, x, p.negative)


def test_the_emanating_branch_folds_at_the_pitchfork():
    """The case under test: the fold at y = 0 between two points, with no count change."""
    cont = side_continuation()
    ys = [u.array[1] for u in cont.branches[0].states]
    assert ys[0] > 0.0 > min(ys)
    folds = [sp for sp in cont.specials if sp.kind == "fold"]
    assert len(folds) == 1 and abs(folds[0].t - C_SIDE**2) < 0.01
    assert folds[0].negative_before == folds[0].negative_after == 0


def test_the_symmetric_branch_is_followed_from_past_an_unlocated_fold():
    """switch_to_symmetric from the fold (located or not) by the equilibrium past it: upwards,
    the stable y = 0; downwards, through the pitchfork, located as a bifurcation at c² to
    1e-9 with the count 0 -> 1, then the unstable y = 0."""
    cont = side_continuation()
    fold = next(sp for sp in cont.specials if sp.kind == "fold")
    up = cont.switch_to_symmetric(fold, 1, beyond=True)
    check_symmetric(cont, up, 1.0)
    assert all(p.t > C_SIDE**2 for p in up.points) and up.points[-1].t > 0.3
    down = cont.switch_to_symmetric(fold, -1, beyond=True)
    check_symmetric(cont, down, -1.0)
    assert down.points[-1].t < C_SIDE**2
    crossing = [sp for sp in cont.specials if sp.branch == down.number]
    assert len(crossing) == 1 and crossing[0].kind == "bifurcation"
    assert abs(crossing[0].t - C_SIDE**2) < 1e-9
    assert (crossing[0].negative_before, crossing[0].negative_after) == (0, 1)


def test_the_symmetric_tangent_at_the_pitchfork_and_the_switch_from_it():
    """At a state 1e-7 off the pitchfork (J nearly singular along y) the tangent of x² = t,
    dx/dt = 1/(2c) and no y, to 1e-6; switch_to_symmetric from that state in both directions."""
    cont = side_continuation()
    state = cont.p.u.duplicate()
    state.array[:] = (C_SIDE, 1e-7)
    at = Special("fold", 1, (0, 1), C_SIDE**2, 0.0, 0, 0, state=state)
    v, v_t = cont.symmetric_tangent(at)
    assert v_t > 0.0
    assert abs(v.array[0] / v_t - 0.5 / C_SIDE) < 1e-6 and abs(v.array[1]) < 1e-6 * v_t
    check_symmetric(cont, cont.switch_to_symmetric(at, 1), 1.0)
    check_symmetric(cont, cont.switch_to_symmetric(at, -1), -1.0)


def test_switch_to_symmetric_refuses_bad_input():
    cont = side_continuation()
    unlocated = Special("bifurcation", 1, (0, 1), 0.2, 1e-3, 0, 1)
    with pytest.raises(ValueError, match="not located"):
        cont.switch_to_symmetric(unlocated)
    with pytest.raises(ValueError, match="direction"):
        cont.switch_to_symmetric(cont.specials[0], 0)
