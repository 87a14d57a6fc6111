"""The assembled Jacobian is the derivative of the residual, and it is non-singular."""
import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon import compat
from fem_ribbon.formulation import Formulation
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
from fem_ribbon.solver import NonlinearSolver

from conftest import ROOT

SCENE = ROOT / "demos" / "elastica" / "elastica.toml"


def dense_jacobian(solver, fm):
    solver._J(None, fm.u.vector, solver.A, solver.A)
    return solver.A.convert("dense").getDenseArray()


def residual(solver, x):
    b = solver.b.duplicate()
    solver._F(None, x, b)
    return b.getArray().copy()


@pytest.mark.parametrize("model", ["wunderlich", "sadowsky", "sadowsky_corrected", "rod"])
def test_jacobian_matches_finite_differences(model):
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense check is serial")
    scene = load_scene(SCENE, ["mesh.elements=4", "mesh.degree=2", f"model={model}"])
    fm = Formulation(scene, MPI.COMM_WORLD)
    fm.set_reference_state()
    rng = np.random.default_rng(0)
    fm.u.x.array[:] += 0.05 * rng.standard_normal(fm.u.x.array.size)
    solver = NonlinearSolver(fm)
    x0 = fm.u.vector.copy()
    compat.set_bc(x0, fm.bcs)  # the lifting term vanishes only where the BCs hold
    x0.copy(fm.u.vector)
    J = dense_jacobian(solver, fm)
    h = 1e-6
    J_fd = np.empty_like(J)
    for j in range(J.shape[1]):
        xp, xm = x0.copy(), x0.copy()
        xp.getArray()[j] += h
        xm.getArray()[j] -= h
        J_fd[:, j] = (residual(solver, xp) - residual(solver, xm)) / (2 * h)
    # central differences: error O(h²) plus round-off eps/h
    tol = 1e-7 * np.abs(J).max()
    assert np.abs(J - J_fd).max() < tol


@pytest.mark.parametrize("model", ["wunderlich", "sadowsky", "rod"])
def test_jacobian_nonsingular_on_the_elastica_path(model):
    """No spurious multiplier modes: the smallest singular value stays well away from 0."""
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense check is serial")
    scene = load_scene(SCENE, ["mesh.elements=16", "mesh.degree=3", f"model={model}"])
    sim = run(scene, None)
    s = np.linalg.svd(dense_jacobian(sim.solver, sim.formulation), compute_uv=False)
    assert s[-1] / s[0] > 1e-9, f"condition number {s[0] / s[-1]:.3e}"


@pytest.mark.parametrize("scene_file", ["twisted_strip/twisted_strip.toml", "helix/helix.toml"])
def test_jacobian_nonsingular_on_ribbon_demos(scene_file):
    """The same check on the clamped strip with eta' != 0 and on the helix (free end)."""
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense check is serial")
    overrides = ["mesh.elements=12"]
    if scene_file.startswith("helix"):  # its wrench is set by the demo: use the flagship scene
        path = ROOT / "fem_ribbon" / "scenes" / "helical_ribbon.toml"
    else:
        path = ROOT / "demos" / scene_file
    sim = run(load_scene(path, overrides), None)
    s = np.linalg.svd(dense_jacobian(sim.solver, sim.formulation), compute_uv=False)
    assert s[-1] / s[0] > 1e-9, f"condition number {s[0] / s[-1]:.3e}"
