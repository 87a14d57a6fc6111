"""Unit invariance: one scene in several systems of units gives the same dimensionless solve."""
import numpy as np
import pytest

from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.units import Scales, dimensional, nondimensional

# a flat Wunderlich cantilever under a dead end force normal to its plane, from rest: in units
# of L and B = D W, the load is P L²/B = 6, the width W/L = 0.05
TWIN = nondimensional(scene_from_dict({
    "model": "wunderlich",
    "ribbon": {"length": 1.0, "width": 0.05, "bending_modulus": 20.0},
    "end": {"type": "free"},
    "load": {"steps": 3, "ramp": [{"parameter": "end.force", "start": [0, 0, 0], "stop": [0, 0, 6.0]}]},
    "mesh": {"elements": 12, "degree": 2},
    "output": {"xdmf": False, "picture": False,
               "observables": ["energy", "end_force", "end_moment", "end_position"]},
}))

# (L [m], D [N m]): L from 1 um to 1 km, D from 1e-12 to 1e9 N m
UNITS = [(1.0, 20.0), (5e-2, 1e-5), (1e-6, 1e-12), (1e-3, 1e-9), (1e3, 1e9), (1.0, 1e4)]


def dimensionless_run(L, D):
    """Solve the twin expressed with length L and modulus D; return results in units of L, B."""
    W = TWIN.ribbon.width * L
    scales = Scales(L, D * W)
    scene = scene_from_dict(dimensional(TWIN, scales).as_dict())  # validated like a user's file
    sim = run(scene, None)
    assert sim.summary["converged"], (L, D)
    last = sim.summary["observables"][-1]
    return {"iterations": [s.iterations for s in sim.steps],
            "energy": last["energy"] / scales.energy,
            "end_position": np.array(last["end_position"]) / L,
            "start_force": np.array(last["start_force"]) / scales.force,
            "start_moment": np.array(last["start_moment"]) / scales.energy}


@pytest.fixture(scope="module")
def runs():
    return {u: dimensionless_run(*u) for u in UNITS}


def test_same_newton_iterations_in_every_system_of_units(runs):
    counts = {u: r["iterations"] for u, r in runs.items()}
    assert len({tuple(c) for c in counts.values()}) == 1, counts


@pytest.mark.parametrize("key", ["energy", "end_position", "start_force", "start_moment"])
def test_same_dimensionless_results_to_1e10(runs, key):
    ref = runs[UNITS[0]][key]
    for u, r in runs.items():
        err = np.max(np.abs(np.asarray(r[key]) - ref)) / max(np.max(np.abs(ref)), 1.0)
        assert err < 1e-10, f"{key} in units L, D = {u}: relative difference {err:.2e}"


def test_twin_of_a_twin_is_itself():
    again = nondimensional(TWIN)
    assert again.ribbon.length == 1.0
    assert abs(again.ribbon.bending_modulus * again.ribbon.width - 1.0) < 4 * np.finfo(float).eps


@pytest.mark.parametrize("ribbon", [{"length": 1e300}, {"length": 1e-300, "width": 1e-301}])
def test_scales_outside_floating_point_are_refused_naming_the_keys(ribbon):
    with pytest.raises(SceneError, match="ribbon.length"):
        scene_from_dict({"model": "wunderlich", "ribbon": dict({"width": 0.05}, **ribbon)})


def test_a_load_out_of_proportion_with_the_scale_is_refused_naming_it():
    with pytest.raises(SceneError, match="end.force"):
        scene_from_dict({"model": "wunderlich", "ribbon": {"width": 0.05, "bending_modulus": 1e-12},
                         "end": {"force": [0.0, 0.0, 1e300]}})


def test_a_resolved_scene_validates_again_unchanged():
    """summary.json's scene is a scene file: validating it again changes nothing."""
    again = scene_from_dict(TWIN.as_dict())
    assert again.as_dict() == TWIN.as_dict()
