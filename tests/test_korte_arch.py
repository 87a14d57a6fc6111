"""The clamped twisted strip (benchmarks/korte_branch.py) at zero twist, and the end grading.

At the untwisted arch omega1 = 0 at the two inflection points, where Wunderlich's energy does
not see eta.  The constrained Hessian's lowest eigenvalues there fall like N^-3 in the dof
metric (a metric that weighs strain dofs, not shapes), but in the shape metric (the L² norm of
the centre-line and the frame) they converge: the discretisation is not singular at the
inflection points.  Independent truth: the convergence itself (a fitted rate of successive
differences), not a stored number.  And mesh.end_grading: the vertices of
fem_ribbon.formulation.end_graded_vertices against their closed form.
"""
import sys
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from korte_inflection import arch_modes  # noqa: E402

from fem_ribbon.formulation import Formulation, end_graded_vertices  # noqa: E402
from fem_ribbon.scene import SceneError, scene_from_dict  # noqa: E402

MESHES = (16, 24, 32)


@pytest.fixture(scope="module")
def arches():
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("serial: dense eigenvalues compared across meshes")
    return [arch_modes(2, n, 0.1, count=2) for n in MESHES]


def test_arch_lowest_shape_eigenvalues_converge(arches):
    ev = np.array([r["shape"]["lowest_eigenvalues"] for r in arches])  # (mesh, mode)
    assert np.all(ev > 0.0), ev  # the arch is stable at zero twist
    for mode in range(ev.shape[1]):
        diffs = np.abs(np.diff(ev[:, mode]))
        # successive differences over h, h*2/3, h/2 fall like h^p (measured p > 4 for k = 2)
        rate = -np.polyfit(np.log(MESHES[1:]), np.log(diffs), 1)[0]
        assert rate > 2.0, (mode, ev[:, mode], rate)
        assert diffs[-1] < 1e-2 * ev[-1, mode], ev[:, mode]


def test_arch_lowest_dof_eigenvalue_is_a_metric_effect(arches):
    """The dof metric's lowest eigenvalue shrinks with the mesh while the shape metric's does
    not: the N^-3 fall seen there says nothing about the discretisation's convergence."""
    dofs = [r["dofs"]["lowest_eigenvalues"][0] for r in arches]
    rate = -np.polyfit(np.log(MESHES), np.log(dofs), 1)[0]
    assert rate > 2.0, dofs


@pytest.mark.parametrize("n, p", [(8, 2.0), (9, 1.5), (64, 3.0)])
def test_end_graded_vertices_closed_form(n, p):
    L = 2.0
    v = end_graded_vertices(n, L, p)
    h = np.diff(v)
    assert v[0] == 0.0 and abs(v[-1] - L) <= 4 * np.finfo(float).eps * L
    assert np.all(h > 0.0)
    assert np.allclose(v, L - v[::-1], rtol=0.0, atol=1e-14 * L)  # symmetric about L/2
    # the end elements: (L/2)(2/n)^p, the smallest of the mesh
    assert np.isclose(h[0], 0.5 * L * (2.0 / n) ** p, rtol=1e-12)
    assert h[0] == pytest.approx(h.min(), rel=1e-12)
    assert end_graded_vertices(n, L, 1.0) is None


def test_end_grading_builds_the_mesh_and_refuses_two_gradings():
    scene = {"model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.05},
             "start": {"type": "clamped"}, "end": {"type": "clamped"},
             "mesh": {"elements": 6, "end_grading": 2.0}}
    fm = Formulation(scene_from_dict(scene), MPI.COMM_SELF)
    x = np.sort(fm.mesh.geometry.x[:, 0]) * fm.scales.length
    assert np.allclose(x, end_graded_vertices(6, 1.0, 2.0), atol=1e-14)
    with pytest.raises(SceneError, match="mesh.end_grading"):
        scene_from_dict(dict(scene, mesh={"elements": 6, "end_grading": 2.0, "refine_at": 0.5,
                                          "grading": 2.0}))
