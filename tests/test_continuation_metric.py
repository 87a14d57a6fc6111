"""The arclength metric of fem_ribbon.continuation: 'primal' weighs the shape's dofs only; the
scene's continuation.metric is checked before any solve and reaches the settings."""
import math

import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon import continuation
from fem_ribbon.continuation import Continuation, ContinuationSettings
from fem_ribbon.formulation import Formulation
from fem_ribbon.problem import Problem
from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.solver import NonlinearSolver
from fem_ribbon.stability import PRIMAL_FIELDS
from fem_ribbon.starts import set_start


def cantilever(**table):
    """A rod cantilever under an end force ramped to 2 B/L² (t = 1); `table`: [continuation]."""
    return scene_from_dict({
        "model": "rod", "rod": {"bending_stiffness": [1.0, 1.0], "twisting_stiffness": 1.0},
        "ribbon": {"length": 1.0, "width": 0.02, "bending_modulus": 1.0},
        "start": {"type": "clamped"}, "end": {"type": "free"},
        "mesh": {"elements": 8, "degree": 2},
        "load": {"steps": 1, "ramp": [{"parameter": "end.force", "start": [0, 0, 0],
                                       "stop": [0, 0, -2.0]}]},
        "output": {"xdmf": False, "picture": False, "observables": ["energy"]},
        **({"continuation": table} if table else {})})


@pytest.fixture(scope="module")
def problem():
    fm = Formulation(cantilever(), MPI.COMM_WORLD)
    set_start(fm)
    p = Problem(fm, NonlinearSolver(fm, "metric_", {}, {}))
    p.set_parameter(0.0)
    assert p.solver.solve()[0]
    return p


def test_primal_metric_ignores_the_multipliers(problem):
    fm = problem.fm
    c = Continuation(problem, ContinuationSettings(metric="primal"))
    primal = fm.space.dofs(*PRIMAL_FIELDS)
    others = np.setdiff1d(np.arange(problem.size), primal)
    assert len(others) > 0
    v = problem.u.duplicate()
    v.set(0.0)
    v.array[others] = 1.0
    assert c._dot(v, v) == 0.0
    v.array[primal] = 1.0
    assert math.isclose(c._dot(v, v), 1.0, rel_tol=1e-12)  # the mean square over primal dofs


def test_primal_step_has_its_arclength(problem):
    """A converged step lies on the hyperplane N = 0 in the primal metric: its arclength
    along the old tangent is ds, and the new tangent is a unit vector in that metric."""
    c = Continuation(problem, ContinuationSettings(metric="primal"))
    zero = problem.u.duplicate()
    zero.set(0.0)
    tau_u, tau_t = c.tangent(zero, 1.0)
    assert math.isclose(c._dot(tau_u, tau_u) + tau_t**2, 1.0, rel_tol=1e-10)
    u0, ds = problem.state(), 0.1
    ok, *_ = c.correct(u0, 0.0, tau_u, tau_t, ds)
    assert ok
    du = problem.state()
    du.axpy(-1.0, u0)
    assert math.isclose(c._dot(tau_u, du) + tau_t * problem.t, ds, rel_tol=1e-8)
    assert 0.0 < problem.t < ds  # the shape took part of the step
    with pytest.raises(ValueError, match="metric"):
        Continuation(problem, ContinuationSettings(metric="energy"))


def test_a_bad_scene_metric_is_refused_before_any_solve():
    with pytest.raises(SceneError, match=r"'continuation\.metric'.*primal, dofs.*'energy'"):
        cantilever(method="arclength", metric="energy")


@pytest.mark.parametrize("metric", ["primal", "dofs"])
def test_the_scene_metric_reaches_the_continuation(metric, monkeypatch):
    """simulation.run hands continuation.metric to ContinuationSettings (the run is stopped
    where the continuation would start)."""
    seen = {}

    class Stop(Exception):
        pass

    def stop(problem, settings, **kwargs):
        seen["settings"] = settings
        raise Stop

    monkeypatch.setattr(continuation, "Continuation", stop)
    with pytest.raises(Stop):
        run(cantilever(method="arclength", metric=metric), None)
    assert seen["settings"].metric == metric
    assert cantilever().continuation.metric == "primal"  # the default
