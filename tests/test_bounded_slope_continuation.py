"""Pseudo-arclength continuation with mesh.eta_slope = "bounded": the corrector is an active-set
Newton in the box |u| <= slope_bound (fem_ribbon.problem), and the stability check holds the
active dofs.  A clamped Wunderlich strip, shortened, then twisted about its chord (Korte's
strip, coarse), with a bound the twist reaches within a few steps."""
import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon.continuation import Continuation, ContinuationSettings
from fem_ribbon.formulation import Formulation
from fem_ribbon.problem import Problem
from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.solver import NonlinearSolver
from fem_ribbon.stability import constrained_hessian_eigenvalues, stability_record

BOUND = 0.9  # |eta' W| <= 1.8: active from a twist of about 0.1 rad on this strip
EPS = np.finfo(float).eps


def _scene(ramp, displacement=None):
    end = {"type": "clamped", "rotation_axis": [1.0, 0.0, 0.0]}
    if displacement is not None:
        end["displacement"] = displacement
    return scene_from_dict({
        "model": "wunderlich",
        "ribbon": {"length": 1.0, "width": 0.05, "bending_modulus": 1.0},
        "start": {"type": "clamped"}, "end": end,
        "load": {"steps": 4, "max_retries": 6, "ramp": [ramp]},
        "mesh": {"elements": 16, "degree": 2, "eta_slope": "bounded", "slope_bound": BOUND},
        "output": {"xdmf": False, "picture": False, "stability": False,
                   "observables": ["energy"]}})


@pytest.fixture(scope="module")
def branch():
    """The arch (shortened by 0.1 L), then 8 arclength points of the end rotation."""
    arch = run(_scene({"parameter": "end.displacement", "start": [0.0, 0.0, 0.0],
                       "stop": [-0.1, 0.0, 0.0]}), None)
    assert arch.summary["converged"]
    twist = _scene({"parameter": "end.rotation_angle", "start": 0.0, "stop": 2.0 * np.pi},
                   displacement=[-0.1, 0.0, 0.0])
    fm = Formulation(twist, MPI.COMM_WORLD)
    fm.interpolate_from(arch.formulation)
    solver = NonlinearSolver(fm, twist.solver.prefix, twist.solver.options)
    problem = Problem(fm, solver)
    problem.set_parameter(0.0)
    assert solver.solve()[0]
    dofs = fm.space.dofs("u")
    dofs = dofs[dofs < problem.u.getLocalSize()]
    seen = []

    def observe():
        local = np.abs(fm.u.x.array[dofs]).max(initial=0.0)
        seen.append(fm.comm.allreduce(local, op=MPI.MAX))
        return {}

    settings = ContinuationSettings(ds=0.02, ds_max=0.05, max_points=8, t_min=-0.05, t_max=1.0,
                                    locate=False)
    cont = Continuation(problem, settings, observe=observe)
    points = cont.run()[0].points
    return fm, solver, problem, points, seen


def test_every_point_stays_in_the_box_and_the_bound_is_reached(branch):
    fm, solver, problem, points, seen = branch
    assert len(points) == 8 and points[-1].t > points[1].t > 0.0
    assert max(seen) <= BOUND * (1.0 + 10 * EPS)
    assert seen[-1] == pytest.approx(BOUND, rel=10 * EPS)  # the twist has pushed u to the box
    assert problem.active_count() > 0


def test_last_point_satisfies_the_box_kkt_conditions(branch):
    """Reduced residual zero; on the active dofs the raw residual pushes outwards (the bound's
    multiplier has the sign of an inequality constraint), and not at round-off."""
    fm, solver, problem, points, _ = branch
    F = problem.u.duplicate()
    assert problem.residual(F).norm() <= 1e3 * solver.snes.getTolerances()[1]
    active = problem.active.copy()
    solver._F(None, problem.u, F)  # the raw residual
    u, f = problem.u.array_r[active], F.array_r[active]
    assert np.all(np.abs(u) == pytest.approx(BOUND, rel=10 * EPS))
    assert np.all(np.sign(f) == -np.sign(u))
    assert np.abs(f).min() > 1e6 * solver.snes.getTolerances()[1]
    F.destroy()


def test_corrector_state_is_petsc_vinewtonrsls_solution(branch):
    """An independent variational-inequality solve (SNES vinewtonrsls at the last point's t,
    from a perturbed state) returns the corrector's state."""
    fm, solver, problem, points, _ = branch
    assert solver.snes.getType() == "vinewtonrsls"
    state = problem.state()
    rng = np.random.default_rng(1)
    problem.u.array[:] += 1e-4 * rng.standard_normal(problem.u.getLocalSize())
    problem.set_state(problem.u)
    ok, *_ = solver.solve()
    assert ok
    diff = problem.state()
    diff.axpy(-1.0, state)
    assert diff.norm() <= 1e-8 * state.norm()
    problem.set_state(state)
    for v in (diff, state):
        v.destroy()


def test_stability_holds_the_active_dofs_as_the_corrector_does(branch):
    """The stability check's fixed slope dofs (Formulation.active_bound_dofs, at the bound) are
    the corrector's active set; the sparse check equals the dense oracle there."""
    fm, solver, problem, points, _ = branch
    problem.residual_norm()
    held = fm.active_bound_dofs()
    held = held[held < problem.u.getLocalSize()]
    assert np.array_equal(np.sort(held), np.sort(problem.active))
    if fm.comm.size > 1:
        return  # the dense oracle runs on one rank
    sparse = constrained_hessian_eigenvalues(solver, 4, method="sparse")
    dense = constrained_hessian_eigenvalues(solver, 4, method="dense")
    assert np.allclose(sparse, dense, rtol=1e-8, atol=1e-10 * abs(dense).max())
    assert stability_record(dense)["negative"] == points[-1].negative
