"""A user's first scenes, written from the README alone (tests/hard_cases/first_scene_*.toml
run them against closed forms): what they need of the package beyond the hard-case harness."""
import tomllib
from pathlib import Path

import numpy as np

from fem_ribbon.scene import implicit_ramps, path_scene, ramp_values, scene_from_dict
from fem_ribbon.simulation import run

PET = Path(__file__).resolve().parent / "hard_cases" / "first_scene_pet_cantilever_si.toml"


def _pet(scale):
    """The PET cantilever with lengths in units of 1/scale m (scale = 1000: mm, N, N mm)."""
    raw = tomllib.loads(PET.read_text())
    raw.pop("expect")
    r = raw["ribbon"]
    for key in ("length", "width", "thickness"):
        r[key] *= scale
    r["youngs_modulus"] /= scale**2  # N/m^2 -> N/mm^2
    return raw


def test_implicit_ramps_take_every_end_load_from_rest():
    """A scene without load.ramp: every non-zero end load, and nothing else, ramped from 0."""
    scene = scene_from_dict({"start": {"type": "clamped", "rotation_angle": 0.5},
                             "end": {"type": "free", "force": [0.0, 0.0, 2.0],
                                     "moment": [0.0, 1.0, 0.0]}})
    ramps = {r.parameter: r for r in implicit_ramps(scene)}
    assert set(ramps) == {"start.rotation_angle", "end.force", "end.moment"}
    half = ramp_values(path_scene(scene), 0.5)
    assert np.array_equal(half["end.force"], [0.0, 0.0, 1.0])
    assert np.array_equal(half["start.rotation_angle"], [0.25])
    unloaded = scene_from_dict({})
    assert path_scene(unloaded) is unloaded  # nothing to ramp: the scene itself
    ramped = scene_from_dict({"load": {"ramp": [{"parameter": "end.force", "start": [0, 0, 0],
                                                  "stop": [0, 0, 1]}]}})
    assert path_scene(ramped) is ramped  # the scene's own ramps are the path


def test_first_scene_in_si_and_mm_gives_the_same_answer_scaled():
    """The PET strip in SI (m, N) and in mm (mm, N, N/mm^2): the same tip position (x 1000)
    and energy (N m -> N mm, x 1000), along the same path (the one-step failure and the
    halving too: the solve is dimensionless, fem_ribbon.units).  Both runs stop at the same
    dimensionless residual (snes_atol), so they agree to the solver's tolerance, not exactly."""
    si, mm = (run(scene_from_dict(_pet(k)), None) for k in (1.0, 1000.0))
    a, b = si.summary["observables"], mm.summary["observables"]
    assert [r["t"] for r in a] == [r["t"] for r in b] and len(a) > 1, "the same (halved) path"
    tol = 1e-9  # well above snes_atol = 1e-10 (dimensionless), far below the discretisation
    for ra, rb in zip(a, b):
        L = si.formulation.user_scene.length
        assert np.abs(np.array(rb["end_position"]) / 1000.0 - ra["end_position"]).max() / L < tol
        assert abs(rb["energy"] / 1000.0 / ra["energy"] - 1.0) < tol
        assert np.allclose(rb["end.force"], ra["end.force"], rtol=0, atol=tol * 3e-3)


def test_closed_band_from_the_straight_start_says_which_start_it_needs():
    """A paper Moebius band in mm (L = 200, W = 20, Y = 4000 N/mm^2, h = 0.1) with only the
    closure keys: from the default straight start Newton cannot close it.  The failure names
    the start to use, and does not suggest arclength continuation (there is no load to follow)."""
    import pytest
    from fem_ribbon.solver import SolveFailure
    scene = scene_from_dict({
        "ribbon": {"length": 200.0, "width": 20.0, "youngs_modulus": 4000.0, "thickness": 0.1},
        "closure": {"closed": True, "half_turns": 1}, "mesh": {"elements": 8},
        "output": {"xdmf": False, "picture": False, "observables": ["energy"]}})
    with pytest.raises(SolveFailure) as err:
        run(scene, None)
    text = str(err.value)
    assert "initial.shape = 'mobius'" in text and "mobius_band.toml" in text, text
    assert "arclength" not in text, text
