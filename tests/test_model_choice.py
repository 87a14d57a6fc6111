"""model = "auto" (fem_ribbon.model_choice): what it picks, that its result is the chosen
model's, the warning of an out-of-validity Sadowsky, and the first-order energy estimate
against the two models solved separately.  Coarse meshes."""
import copy
import functools
import logging
import tomllib

import numpy as np
import pytest

from conftest import ROOT
from fem_ribbon import model_choice as mc
from fem_ribbon.scene import SceneError, load_scene, scene_from_dict
from fem_ribbon.simulation import run

QUIET = {"picture": False, "xdmf": False}


def _file(path, **tables):
    d = tomllib.loads((ROOT / path).read_text())
    for k, v in tables.items():
        d[k] = dict(d.get(k, {}), **v) if isinstance(v, dict) else v
    return d


def _without_choice(scene):
    d = scene.as_dict()
    d.pop("model_choice", None)
    return d


def _solve(d):
    return run(scene_from_dict(copy.deepcopy(d)), None).summary


def _strip(model, W, n=12):
    """The twisted strip's helix pose with eta free at both clamps, the end then turned back
    by 0.354 rad: displacement control (no dead loads, so the potential is the energy) and a
    state with eta' != 0 whose max |eta' W| grows like W."""
    d = _file("demos/twisted_strip/twisted_strip.toml")
    d.update(model=model, load={"steps": 2, "ramp": [
        {"parameter": "end.rotation_angle", "start": 3.3541019662496847, "stop": 3.0}]},
        mesh={"elements": n, "degree": 2}, output=dict(QUIET, observables=["energy"]))
    d["ribbon"]["width"] = W
    d["start"]["eta"] = d["end"]["eta"] = "natural"
    return d


@functools.lru_cache(maxsize=None)
def _strip_summary(model, W):
    return _solve(_strip(model, W))


def _rel(a, b):
    return abs(a - b) / abs(b)


# Newton stops at |F| <= snes_atol ~ 1e-10 (units B/L²) or rtol 1e-10: the energies of two
# solves of one discrete equilibrium then agree far below this
SAME_EQUILIBRIUM = 1e-8


def test_elastica_is_planar_and_agrees_with_wunderlich():
    d = _file("demos/elastica/elastica.toml", mesh={"elements": 8}, output=QUIET)
    d["load"] = {"steps": 8, "ramp": [{"parameter": "end.displacement", "start": [0.0, 0.0, 0.0],
                                       "stop": [-0.8, 0.0, 0.0]}]}  # 8 elements: short of the pins' meeting
    scene = scene_from_dict(dict(d, model="auto"))
    c = scene.model_choice
    assert (scene.model, c.used, c.requested) == ("planar", "planar", "auto")
    assert scene.rod.bending_stiffness[0] == pytest.approx(scene.ribbon.bending_modulus * 0.02)
    auto, wund, rod = _solve(dict(d, model="auto")), _solve(d), _solve(_without_choice(
        scene) | {"model": "rod"})
    assert auto["model"]["used"] == "planar" and wund["model"]["used"] == "wunderlich"
    assert auto["converged"] and wund["converged"] and rod["converged"]
    # the ribbon and its rod are one discrete equilibrium; the planar reduction is another
    # discretisation of the same elastica: they agree to discretisation error (8 elements of
    # degree 3, where tests/test_elastica allows the other models 1e-4; test_planar fits the rate)
    assert _rel(rod["energy"], wund["energy"]) < SAME_EQUILIBRIUM
    assert SAME_EQUILIBRIUM < _rel(auto["energy"], wund["energy"]) < 1e-4
    fa, fw = (np.array(s["observables"][-1]["end_force"]) for s in (auto, wund))
    assert np.linalg.norm(fa - fw) < 1e-4 * np.linalg.norm(fw)
    assert auto["model"]["estimate"] is None  # nothing is out of the plane to estimate


def test_helix_is_sadowsky_kept_and_agrees_with_wunderlich():
    d = _file("fem_ribbon/scenes/helical_ribbon.toml", mesh={"elements": 8}, output=QUIET)
    auto, wund = _solve(dict(d, model="auto")), _solve(d)
    rec = auto["model"]
    assert (rec["requested"], rec["used"]) == ("auto", "sadowsky") and "kept" in rec["reason"]
    # the uniform helix has eta' = 0: within the accepted error, and in fact the same state
    assert rec["estimate"]["max_abs_eta_prime_w"] < mc.SLOPE_LIMIT
    assert _rel(auto["energy"], wund["energy"]) < mc.ENERGY_TOLERANCE
    assert _rel(auto["energy"], wund["energy"]) < SAME_EQUILIBRIUM


@pytest.mark.parametrize("path, table", [
    ("demos/twisted_strip/twisted_strip.toml", "start.eta = 0.0 is prescribed"),
    ("fem_ribbon/scenes/mobius_band.toml", "Möbius band"),
    ("demos/mobius/mobius.toml", "ribbon.width is ramped"),
    ("demos/buckling/buckling.toml", "computes stability"),
])
def test_wunderlich_scenes_resolve_to_the_explicit_wunderlich_scene(path, table):
    """Auto picks Wunderlich before any solve, so its scene (and so its result) is the
    explicitly chosen one's."""
    auto = load_scene(ROOT / path, ['model="auto"'])
    assert auto.model_choice.used == auto.model == "wunderlich"
    assert table in auto.model_choice.reason
    assert _without_choice(auto) == load_scene(ROOT / path).as_dict()


def test_annulus_is_the_general_ribbon():
    d = {"ribbon": {"width": 0.1, "geodesic_curvature": 2.0}, "end": {"force": [0, 0, 0.01]},
         "mesh": {"elements": 8}, "output": QUIET}
    auto = scene_from_dict(dict(d, model="auto"))
    assert auto.model == "wunderlich" and "geodesic curvature" in auto.model_choice.reason
    assert _without_choice(auto) == scene_from_dict(dict(d, model="wunderlich")).as_dict()
    s = _solve(dict(d, model="auto"))
    assert s["converged"] and s["model"]["used"] == "wunderlich"
    assert _rel(s["energy"], _solve(dict(d, model="wunderlich"))["energy"]) < SAME_EQUILIBRIUM


def test_auto_scene_round_trips_and_refuses_a_bad_record():
    for path in ("demos/elastica/elastica.toml", "fem_ribbon/scenes/helical_ribbon.toml"):
        first = load_scene(ROOT / path, ['model="auto"'])
        d = first.as_dict()
        assert d["model_choice"]["requested"] == "auto"
        assert scene_from_dict(copy.deepcopy(d)).as_dict() == d
        assert scene_from_dict(copy.deepcopy(d)).model_choice.check_after == (d["model"] == "sadowsky")
    d["model_choice"]["used"] = "rod"
    with pytest.raises(SceneError, match="model_choice.used"):
        scene_from_dict(d)


def test_auto_resolves_sadowsky_again_as_wunderlich_when_eta_prime_w_is_large():
    """At W = 0.1 Sadowsky's max |eta' W| exceeds the limit: the run is Wunderlich's."""
    auto = _solve(_strip("auto", 0.1))
    assert auto["model"]["used"] == "wunderlich" and "re-solved" in auto["model"]["reason"]
    assert _rel(auto["energy"], _strip_summary("wunderlich", 0.1)["energy"]) < SAME_EQUILIBRIUM


def test_sadowsky_by_name_outside_its_validity_warns(caplog):
    with caplog.at_level(logging.WARNING, logger="fem_ribbon.model_choice"):
        s = _strip_summary("sadowsky", 0.1)
        _solve(_strip("sadowsky", 0.1))  # the cache may have run it before caplog was set
    slope = s["model"]["estimate"]["max_abs_eta_prime_w"]
    assert slope > mc.SLOPE_LIMIT
    messages = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert any(f"max |eta' W| = {slope:.4g}" in m and "would change the energy by" in m
               for m in messages), messages
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="fem_ribbon.model_choice"):
        small = _solve(_strip("sadowsky", 0.0125))
    assert small["model"]["estimate"]["max_abs_eta_prime_w"] < mc.SLOPE_LIMIT
    assert not [r for r in caplog.records if "outside its validity" in r.getMessage()]


def test_energy_estimate_is_first_order():
    """E_W − E_S of the two solves (the potential: displacement control) is O(W²) relative, and
    the estimate E_W(u_S) − E_S(u_S) misses it by O(W⁴): its relative error falls like W²."""
    widths = np.array([0.05, 0.025, 0.0125])
    actual, estimate = [], []
    for W in widths:
        s, w = _strip_summary("sadowsky", W), _strip_summary("wunderlich", W)
        actual.append((w["energy"] - s["energy"]) / s["energy"])
        estimate.append(s["model"]["estimate"]["relative_energy_change"])
    actual, estimate = np.array(actual), np.array(estimate)
    assert np.all(actual > 0.0)  # Wunderlich's f(eta' W) >= 1
    rate_difference = np.polyfit(np.log(widths), np.log(actual), 1)[0]
    rate_error = np.polyfit(np.log(widths), np.log(np.abs(estimate - actual) / actual), 1)[0]
    assert rate_difference == pytest.approx(2.0, abs=0.3)
    assert rate_error > 1.5  # O(W²) relative error: the estimate is first order
    assert abs(estimate[-1] - actual[-1]) < 0.05 * actual[-1]
