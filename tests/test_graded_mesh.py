"""mesh.refine_at: a mesh graded towards one point S, or towards each of several.

Independent truth: the closed form of the one-centre grading (written out here, as the code
had it before several centres), the closed-form size of the elements next to a centre, and
the fitted rate at which the smallest element shrinks with N (the power mesh.grading).
"""
import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon.formulation import Formulation, graded_vertices
from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.units import nondimensional

EPS = np.finfo(float).eps
ARCH = {"model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.05},
        "start": {"type": "clamped"}, "end": {"type": "clamped"}}


def one_centre(n, L, c, p):
    """The one-centre grading in closed form: each side maps xi to distance 1 − (1 − xi)^p."""
    n_left = max(1, min(n - 1, int(round(n * c / L))))
    left = c * (1.0 - (1.0 - np.linspace(0.0, 1.0, n_left + 1)) ** p)
    right = c + (L - c) * np.linspace(0.0, 1.0, n - n_left + 1) ** p
    return np.concatenate([left, right[1:]])


@pytest.mark.parametrize("n, L, c, p", [(40, 2.0, 1.0, 2.0), (17, 1.0, 0.3, 3.0),
                                        (5, 3.0, 0.01, 1.5), (9, 1.0, 0.97, 4.0)])
def test_one_centre_is_the_closed_form_exactly(n, L, c, p):
    want = one_centre(n, L, c, p)
    assert np.array_equal(graded_vertices(n, L, c, p), want)
    assert np.array_equal(graded_vertices(n, L, [c], p), want)
    assert np.array_equal(graded_vertices(n, L, (c,), p), want)


@pytest.mark.parametrize("n, centres, p", [(48, (0.25, 0.75), 2.0), (97, (0.24, 0.76), 3.0),
                                           (10, (0.1, 0.2, 0.9), 2.0), (4, (0.3, 0.4, 0.5), 1.5),
                                           (64, (0.5 - 1e-9, 0.5 + 1e-9), 2.0)])
def test_several_centres(n, centres, p):
    L = 1.0
    v = graded_vertices(n, L, centres, p)
    h = np.diff(v)
    assert len(v) == n + 1 and v[0] == 0.0 and abs(v[-1] - L) <= 2 * EPS * L
    assert np.all(h > 0.0)
    at = [int(np.flatnonzero(v == c)[0]) for c in centres]  # each centre is a vertex, exactly
    counts = np.diff([0, *at, n])
    lengths = np.diff([0.0, *centres, L])
    assert np.all(counts >= 1)
    assert np.all(np.abs(counts - n * lengths / L) <= 1.0 + 1e-9)  # in proportion to lengths
    # next to the first centre, on the end piece's side: c (1/n_left)^p (the closed form)
    assert h[at[0] - 1] == pytest.approx(centres[0] * (1.0 / at[0]) ** p, rel=1e-12)
    # the elements shrink towards each centre: the sizes fall, piece by piece, to each centre
    for a, b in zip([0, *at], [*at, n]):
        piece = h[a:b]
        if a > 0:  # graded towards its left centre: increasing from there ...
            k = (len(piece) + 1) // 2 if b < n else len(piece)
            assert np.all(np.diff(piece[:k]) >= -4 * EPS)
        if b < n:  # ... and decreasing to its right centre
            k = len(piece) // 2 if a > 0 else 0
            assert np.all(np.diff(piece[k:]) <= 4 * EPS)
    assert h.min() == min(h[i] for c in at for i in (c - 1, c))  # smallest: next to a centre


def test_several_centres_symmetric_and_the_smallest_element_falls_like_n_to_the_minus_p():
    p, meshes = 2.5, (24, 48, 96, 192)
    smallest = []
    for n in meshes:
        v = graded_vertices(n, 1.0, [0.25, 0.75], p)
        assert np.allclose(v, 1.0 - v[::-1], rtol=0.0, atol=8 * EPS)  # symmetric about 1/2
        smallest.append(np.diff(v).min())
    rate = np.polyfit(np.log(meshes), np.log(smallest), 1)[0]
    assert rate == pytest.approx(-p, abs=1e-9)  # 0.25 (4/n)^p, exactly a power


def test_uniform_when_not_graded():
    assert graded_vertices(8, 1.0, [0.25, 0.75], 1.0) is None
    assert graded_vertices(8, 1.0, None, 2.0) is None


def test_scene_keeps_a_number_a_float_and_a_list_a_tuple():
    s = scene_from_dict(dict(ARCH, mesh={"refine_at": 0.5, "grading": 2.0}))
    assert isinstance(s.mesh.refine_at, float) and s.mesh.refine_at == 0.5
    s = scene_from_dict(dict(ARCH, mesh={"refine_at": [0.25, 0.75], "grading": 2.0}))
    assert s.mesh.refine_at == (0.25, 0.75)
    assert s.as_dict()["mesh"]["refine_at"] == [0.25, 0.75]
    assert scene_from_dict(s.as_dict()).mesh.refine_at == (0.25, 0.75)  # validates to itself
    mm = scene_from_dict(dict(ARCH, ribbon={"length": 1000.0, "width": 50.0},
                              mesh={"refine_at": [250, 750], "grading": 2.0}))
    assert nondimensional(mm).mesh.refine_at == (0.25, 0.75)  # a length: divided by L


@pytest.mark.parametrize("mesh, key, words", [
    ({"refine_at": [0.75, 0.25]}, "mesh.refine_at", "strictly increasing"),
    ({"refine_at": [0.25, 0.25]}, "mesh.refine_at", "strictly increasing"),
    ({"refine_at": [0.0, 0.5]}, "mesh.refine_at[0]", "0 < mesh.refine_at < ribbon.length"),
    ({"refine_at": [0.5, 1.0]}, "mesh.refine_at[1]", "must lie in (0, 1)"),
    ({"refine_at": [0.5, "x"]}, "mesh.refine_at[1]", "finite number"),
    ({"refine_at": []}, "mesh.refine_at", "non-empty"),
    ({"refine_at": 1.5}, "mesh.refine_at", "must lie in (0, 1)"),
    ({"refine_at": [0.2, 0.4], "grading": 2.0, "elements": 2}, "mesh.refine_at",
     "mesh.elements > 2"),
    ({"refine_at": [0.2, 0.4], "grading": 2.0, "end_grading": 2.0}, "mesh.end_grading",
     "mesh.refine_at"),
])
def test_bad_refine_at_is_refused_by_name(mesh, key, words):
    with pytest.raises(SceneError) as e:
        scene_from_dict(dict(ARCH, mesh=mesh))
    assert f"'{key}'" in str(e.value) and words in str(e.value), str(e.value)


def test_the_formulation_builds_the_graded_mesh():
    scene = scene_from_dict(dict(ARCH, mesh={"elements": 6, "refine_at": [0.25, 0.75],
                                             "grading": 2.0}))
    fm = Formulation(scene, MPI.COMM_SELF)
    x = np.sort(fm.mesh.geometry.x[:, 0]) * fm.scales.length
    assert np.allclose(x, graded_vertices(6, 1.0, [0.25, 0.75], 2.0), rtol=0.0, atol=1e-14)
