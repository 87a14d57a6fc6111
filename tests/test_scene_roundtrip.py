"""A resolved scene is a scene file: `scene_from_dict(s.as_dict())` accepts it and resolves it to
the same scene (summary.json's "scene" can be run again as it is).

Every scene file of the repository (demos, the hard cases with their [expect] popped, the
packaged scenes) and a few dict scenes that reach the corners of the schema (closed rods and
bands, pinned ends, Young's modulus and thickness, a ramp of each rampable key, snapshots,
PETSc options of every type) are resolved, written with as_dict, read back and written again.
Validation only: nothing is solved.
"""
import copy
import json
import tomllib
from pathlib import Path

import pytest

import test_scene_fuzz as fuzz
from conftest import ROOT
from fem_ribbon.scene import RAMPABLE, SceneError, scene_from_dict

FILES = sorted([*ROOT.glob("demos/*/*.toml"), *ROOT.glob("tests/hard_cases/*.toml"),
                *ROOT.glob("fem_ribbon/scenes/*.toml")])


def _raw(path):
    """(scene dict, expect table or None) of a scene file."""
    raw = tomllib.loads(Path(path).read_text())
    return raw, raw.pop("expect", None)


def assert_round_trip(given):
    """`given` is accepted; its resolved scene is accepted and resolves to itself, twice; the
    resolved scene survives JSON as summary.json writes it."""
    first = scene_from_dict(copy.deepcopy(given)).as_dict()
    assert json.loads(json.dumps(first)) == first, "as_dict() is not plain JSON"
    try:
        again = scene_from_dict(copy.deepcopy(first)).as_dict()
    except SceneError as e:
        pytest.fail(f"the resolved scene is refused: {e}\nresolved: {first}")
    assert again == first, _diff(first, again)
    third = scene_from_dict(json.loads(json.dumps(again))).as_dict()
    assert third == again, _diff(again, third)
    return first


def _diff(a, b, where=""):
    """The paths where two resolved scenes differ, for the failure message."""
    if isinstance(a, dict) and isinstance(b, dict):
        return "; ".join(d for k in {*a, *b} if (d := _diff(a.get(k), b.get(k), f"{where}.{k}")))
    return "" if a == b else f"{where.lstrip('.')}: {a!r} -> {b!r}"


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_scene_file_round_trips(path):
    given, expect = _raw(path)
    try:
        scene_from_dict(copy.deepcopy(given))
    except SceneError as e:
        # a hard case may be a scene refused on purpose: then that refusal is its expectation
        if expect and expect.get("stops") and expect["message"].lower() in str(e).lower():
            return
        raise
    assert_round_trip(given)


def test_every_scene_file_is_found():
    assert len(FILES) >= 30
    assert {"mobius.toml", "twisted_strip.toml", "helical_ribbon.toml",
            "ring_rod_2_half_turns.toml"} <= {p.name for p in FILES}


# -- dict scenes -------------------------------------------------------------------------------

RIBBON = {"model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.1},
          "start": {"type": "clamped"}, "end": {"type": "free"}}


def _with(base, **tables):
    d = copy.deepcopy(base)
    for name, value in tables.items():
        d[name] = {**d[name], **value} if isinstance(value, dict) and name in d else value
    return d


SCENES = {
    "closed_rod": {"model": "rod", "rod": {"twisting_stiffness": 0.7},
                   "closure": {"closed": True, "half_turns": 2},
                   "initial": {"shape": "helix", "helix_strains": [6.6, 0.0, 0.0]},
                   "output": {"observables": ["energy"]}},
    "closed_mobius_band": {"model": "wunderlich", "ribbon": {"width": 0.1},
                           "closure": {"closed": True, "half_turns": 1},
                           "initial": {"shape": "mobius"}, "mesh": {"eta_slope": "bounded"},
                           "load": {"ramp": [{"parameter": "ribbon.width", "start": 0.1,
                                              "stop": 0.3}]},
                           "output": {"snapshots": [0.2, 0.3]}},
    "closed_sadowsky_with_linking_given": {"model": "sadowsky", "ribbon": {"width": 0.05},
                                           "closure": {"closed": True, "half_turns": 3},
                                           "output": {"observables": ["linking", "energy"]}},
    "pinned_pinned": _with(RIBBON, start={"type": "pinned", "pin_axis": [0.0, 0.0, 2.0]},
                           end={"type": "pinned", "pin_axis": [0.0, 0.0, 1.0]},
                           load={"steps": 3, "ramp": [{"parameter": "end.displacement",
                                                       "start": [0, 0, 0], "stop": [-0.5, 0, 0]}]}),
    "clamped_pinned_rod": {"model": "rod", "ribbon": {"length": 2.0},
                           "rod": {"bending_stiffness": [1.0, 2.0]},
                           "end": {"type": "pinned", "displacement": [-0.4, 0.0, 0.0], "eta": 0.0}},
    "youngs_modulus_and_thickness": _with(RIBBON, ribbon={"length": 1e-3, "width": 1e-4,
                                                          "youngs_modulus": 2e11, "thickness": 1e-6,
                                                          "poisson_ratio": 0.3}),
    "sadowsky_corrected": _with(RIBBON, model="sadowsky_corrected",
                                end={"type": "clamped", "rotation_angle": 0.3, "eta": 0.0}),
    "graded_mesh_and_options": _with(RIBBON, mesh={"refine_at": 0.5, "grading": 2.0,
                                                   "elements": 10, "strain_penalty": 1.0},
                                     solver={"prefix": "r2_", "options": {
                                         "snes_rtol": 1e-10, "snes_max_it": 40,
                                         "snes_linesearch_type": "bt", "ksp_view": True}},
                                     initial={"perturbation": 0.1, "perturbation_shape": "sin",
                                              "eta": 0.2}),
    "plots_and_snapshots": _with(RIBBON, load={"steps": 4, "adaptive": True, "ramp": [
        {"parameter": "end.eta", "start": 0, "stop": 1},
        {"parameter": "end.force", "start": [0, 0, 0], "stop": [0, 0, 1.0]}]},
        end={"eta": 0.0},
        output={"snapshots": [0.25, 1], "plots": [["end.eta", "energy"]],
                "observables": ["energy", "end_position", "symmetry"]}),
    "scalar_ramp_as_a_one_element_list": _with(RIBBON, load={"ramp": [
        {"parameter": "ribbon.width", "start": [0.1], "stop": [0.2]}]},
        output={"snapshots": [0.15]}),
    # a roller: the end pinned, sliding along e_x under a dead force along it
    "pinned_sliding": _with(RIBBON, start={"type": "pinned"},
                            end={"type": "pinned", "slide_axis": [1.0, 0.0, 0.0],
                                 "force": [-2.0, 0.0, 0.0], "displacement": [0.0, 0.0, 0.1]},
                            load={"steps": 2, "ramp": [{"parameter": "end.force",
                                                        "start": [0, 0, 0], "stop": [-5, 0, 0]}]}),
    "closed_rod_twisted": {"model": "rod", "closure": {"closed": True, "half_turns": 2,
                                                       "twist": 0.7}},
    # axes that are not unit vectors: normalized once, and kept so by a second validation
    "axes_to_normalize": _with(RIBBON, start={"pin_axis": [0.0, 1.0, 1.0],
                                              "rotation_axis": [1.0, 1.0, 1.0]},
                               end={"pin_axis": [3.0, 1.0, 7.0], "rotation_axis": [1e300, 1e300, 0]},
                               initial={"perturbation": 0.1,
                                        "perturbation_axis": [1e-320, 0.0, 3e-320]}),
}


def _ramp_scene(parameter):
    """A valid scene ramping `parameter` (a key of RAMPABLE) away from its value."""
    section, key = parameter.split(".")
    n = RAMPABLE[parameter]
    model = "rod" if section == "rod" else "wunderlich"
    d = {"model": model, "ribbon": {"length": 1.0, "width": 0.1},
         "start": {"type": "clamped"}, "end": {"type": "free"}}
    start, stop = (0.0, 0.5) if n == 1 else ([0.0] * n, [0.0, 0.0, 0.5][-n:])
    if key in ("displacement", "rotation_angle"):
        # held, and brought closer than L so that a turn of the end has a configuration
        d["end"] = {"type": "clamped", "displacement": [-0.3, 0.0, 0.0]}
        if parameter == "end.displacement":
            start, stop = [-0.3, 0.0, 0.0], [-0.5, 0.1, 0.0]
    if key in ("force", "moment"):
        d[section] = {"type": "free"}
        d["end" if section == "start" else "start"] = {"type": "clamped"}
    if key == "eta":
        d[section]["eta"] = 0.0
    if parameter == "ribbon.width":
        start, stop = 0.1, 0.2
    if parameter == "ribbon.geodesic_curvature":  # an annulus, its curvature keeping its sign
        d["ribbon"]["geodesic_curvature"] = 1.0
        start, stop = 1.0, 1.5
    if section == "closure":  # closure.twist: a closed rod
        d.update(model="rod", closure={"closed": True, "half_turns": 2})
    d["load"] = {"steps": 2, "ramp": [{"parameter": parameter, "start": start, "stop": stop}]}
    if n == 1:
        d["output"] = {"snapshots": [stop]}
    return d


for _p in RAMPABLE:
    SCENES[f"ramp_{_p}"] = _ramp_scene(_p)


@pytest.mark.parametrize("name", SCENES)
def test_dict_scene_round_trips(name):
    assert_round_trip(SCENES[name])


@pytest.mark.parametrize("parameter", [p for p, n in RAMPABLE.items() if n == 1])
def test_a_scalar_ramp_is_written_as_numbers(parameter):
    ramp = assert_round_trip(_ramp_scene(parameter))["load"]["ramp"][0]
    assert isinstance(ramp["start"], float) and isinstance(ramp["stop"], float), ramp


def test_a_closed_scene_refuses_an_end_that_is_not_the_closure_s():
    closed = SCENES["closed_rod"]
    for end, key in [({"type": "clamped"}, "end.type"), ({"force": [1.0, 0.0, 0.0]}, "end.force"),
                     ({"eta": 0.5}, "end.eta")]:
        with pytest.raises(SceneError, match=key.replace(".", r"\.")):
            scene_from_dict(_with(closed, end=end))
    resolved = scene_from_dict(closed).as_dict()
    assert scene_from_dict(_with(closed, end=resolved["end"])).as_dict() == resolved


def test_a_bending_modulus_other_than_youngs_modulus_and_thickness_give_is_refused():
    d = SCENES["youngs_modulus_and_thickness"]
    resolved = scene_from_dict(d).as_dict()
    D = resolved["ribbon"]["bending_modulus"]
    with pytest.raises(SceneError, match="'ribbon.bending_modulus'"):
        scene_from_dict(_with(d, ribbon={"bending_modulus": 2 * D}))
    with pytest.raises(SceneError, match="'ribbon.bending_modulus'"):
        scene_from_dict(_with(d, ribbon={"bending_modulus": D, "thickness": None}))


@pytest.mark.parametrize("value", [[], [0.1, 0.2], [[0.1]], ["a"], [None], [True], "0.1"])
def test_a_scalar_ramp_refuses_anything_but_one_number(value):
    ramp = [{"parameter": "ribbon.width", "start": value, "stop": 0.2}]
    with pytest.raises(SceneError, match=r"'load\.ramp\[0\]\.start'"):
        scene_from_dict(_with(RIBBON, load={"ramp": ramp}))


@pytest.mark.parametrize("base", fuzz.BASES)
def test_every_scene_the_fuzz_accepts_round_trips(base):
    """The scenes of tests/test_scene_fuzz.py (one key replaced by an odd value) that are
    accepted are valid scenes too: each must round-trip."""
    accepted, failures = 0, []
    for case in fuzz._cases_of(base, fuzz.BASES[base]):
        _, path, value = case.values
        given = fuzz._replaced(fuzz.BASES[base], path, value)
        try:
            first = scene_from_dict(copy.deepcopy(given)).as_dict()
        except SceneError:
            continue
        accepted += 1
        try:
            again = scene_from_dict(copy.deepcopy(first)).as_dict()
        except SceneError as e:
            failures.append(f"{case.id}: refused: {e}")
            continue
        if again != first:
            failures.append(f"{case.id}: {_diff(first, again)}")
    assert accepted > 50, accepted
    assert not failures, "\n".join(failures[:20])
