"""Constrained-Hessian stability: Michell's twisted ring loses stability at Tw = √3 B / C."""
import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon.stability import constrained_hessian_eigenvalues

from test_closure import L, ring_scene, run, twisted_circle

C_OVER_B = 0.7  # ring_scene's rod: B1 = B2 = 1, C = 0.7
HALF_TURNS_CRITICAL = 2 * np.sqrt(3) / C_OVER_B  # Michell: twist turns * C/B = √3


@pytest.mark.parametrize("half_turns", [2, 4, 6])
def test_michell_twisted_ring(half_turns):
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense check is serial")
    sim = run(ring_scene("rod", half_turns=half_turns, n=32, degree=3), None,
              initial=twisted_circle(half_turns * np.pi / L))
    ev = constrained_hessian_eigenvalues(sim.solver)
    tol = 1e-6 * np.abs(ev).max()
    negative = int(np.sum(ev < -tol))
    # one zero mode: the ring's symmetry (shift along S with a spin about d3) survives the clamp
    assert np.sum(np.abs(ev) <= tol) >= 1
    if half_turns < HALF_TURNS_CRITICAL:
        assert negative == 0, ev
    else:
        assert negative >= 1, ev


def test_buckled_elastica_is_stable_and_reported():
    """Displacement-controlled buckled elastica: a minimum; summary.json carries the check."""
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense check is serial")
    from fem_ribbon.scene import load_scene
    from conftest import ROOT
    scene = load_scene(ROOT / "demos" / "elastica" / "elastica.toml",
                       ["mesh.elements=16", "load.steps=4", "output.stability=true",
                        "load.ramp=[{parameter='end.displacement', start=[0,0,0], stop=[-0.5,0,0]}]"])
    sim = run(scene, None)
    st = sim.summary["stability"]
    assert st["negative"] == 0 and len(st["lowest_eigenvalues"]) == 8


def test_modes_are_constrained_eigenvectors():
    """The modes returned with vectors=True satisfy the constraints and give their eigenvalue."""
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense check is serial")
    from fem_ribbon import compat
    from fem_ribbon.stability import constrained_hessian_modes
    sim = run(ring_scene("rod", half_turns=2, n=32, degree=3), None,
              initial=twisted_circle(2 * np.pi / L))
    values, shares, modes = constrained_hessian_modes(sim.solver, 3, vectors=True)
    A = compat.create_matrix(sim.solver.J_form)
    sim.solver._J(None, sim.formulation.u.vector, A, A)
    J = A.convert("dense").getDenseArray()
    eps = np.finfo(float).eps
    for value, share, m in zip(values, shares, modes.T):
        assert np.isclose(np.linalg.norm(m), 1.0) and np.isclose(sum(share.values()), 1.0)
        Jm = J @ m  # primal rows: H m (+ B^T of nothing); multiplier rows: B m = 0
        scale = np.abs(J).max()
        assert abs(m @ Jm - value) < 1e4 * eps * scale, (m @ Jm, value)
        primal = m != 0.0
        assert np.abs(Jm[~primal]).max() < 1e4 * eps * scale  # includes the constraint rows B m


def test_a_saddle_that_cannot_be_left_is_kept_and_reported():
    """Michell's ring past the critical twist: the descents along its unstable mode come back
    to the saddle or end on a ring whose centre-line passed through itself (Lk 3 -> 1: the
    model has no contact), which escape_saddle does not keep; so the load step keeps the
    saddle, says so, and counts its negative eigenvalues."""
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense check is serial")
    from fem_ribbon.scene import scene_from_dict
    from test_closure import KAPPA
    zero = [0.0, 0.0, 0.0]
    scene = scene_from_dict({
        "model": "rod", "ribbon": {"length": L, "width": 0.05},
        "rod": {"bending_stiffness": [1.0, 1.0], "twisting_stiffness": C_OVER_B},
        "start": {"type": "clamped"}, "closure": {"closed": True, "half_turns": 6},
        "mesh": {"elements": 32, "degree": 3},
        "initial": {"shape": "helix", "helix_strains": [1.05 * KAPPA, 0.0, 0.0]},
        "load": {"steps": 1, "ramp": [{"parameter": "rod.natural_strains", "start": zero,
                                       "stop": zero}]},
        "output": {"observables": ["energy"], "stability": True}})
    sim = run(scene, None, initial=twisted_circle(6 * np.pi / L))
    last = sim.summary["observables"][-1]
    assert last["negative"] >= 1, last["lowest_eigenvalues"]
    assert [d["escaped"] for d in last["saddles_left"]] == [False]
