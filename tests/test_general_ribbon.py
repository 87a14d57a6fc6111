"""The general ribbon (kappa_g and edge offsets as tables): scene validation, and its
reduction to Wunderlich's rectangular strip."""
import copy
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run

ROOT = Path(__file__).resolve().parents[1]
BASE = {"model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.1}}


def _ribbon(**keys):
    d = copy.deepcopy(BASE)
    d["ribbon"].update(keys)
    return d


@pytest.mark.parametrize("keys, key, text", [
    ({"geodesic_curvature": [[0.0, 1.0], [1.0, 25.0]]}, "ribbon.geodesic_curvature",
     "1 − kappa_g w+ must be > 0"),
    ({"geodesic_curvature": [[0.0, -1.0], [1.0, -25.0]]}, "ribbon.geodesic_curvature",
     "1 + kappa_g w- must be > 0"),
    ({"geodesic_curvature": 20.0}, "ribbon.geodesic_curvature", "|kappa_g| W / 2 must be < 1"),
    ({"edge_offset_plus": -0.05}, "ribbon.edge_offset_plus", "w+ + w- must be > 0"),
    ({"edge_offset_plus": [[0.0, 0.05], [1.0, -0.06]]}, "ribbon.edge_offset_plus", "at S = 1"),
    # a product of two linear pieces peaks inside: 1 − kg w+ = 1 − (10 + 20 S)(0.08 − 0.08 S)
    # is 0.91 at both ends' neighbours yet < 0 at S = 0.25 (kg w+ = 1.125)
    ({"geodesic_curvature": [[0.0, 10.0], [1.0, 40.0]], "edge_offset_plus": [[0.0, 0.1], [1.0, 0.0]]},
     "ribbon.geodesic_curvature", "at S = 0.3"),
    ({"geodesic_curvature": [[0.2, 1.0], [1.0, 2.0]]}, "ribbon.geodesic_curvature", "cover"),
    ({"geodesic_curvature": [[0.0, 1.0], [0.0, 2.0], [1.0, 2.0]]}, "ribbon.geodesic_curvature[1][0]",
     "increase strictly"),
    ({"edge_offset_minus": [[0.0, 0.05]]}, "ribbon.edge_offset_minus", "at least 2 rows"),
    ({"edge_offset_minus": [[0.0, "a"], [1.0, 0.05]]}, "ribbon.edge_offset_minus[0][1]", "finite number"),
])
def test_bad_general_ribbons_are_refused_before_any_solve(keys, key, text):
    with pytest.raises(SceneError, match=re.escape(f"'{key}'")) as err:
        scene_from_dict(_ribbon(**keys))
    assert text in str(err.value), str(err.value)


def test_general_ribbon_refuses_width_ramp_slope_and_corrected_model():
    ramp = {"ramp": [{"parameter": "ribbon.width", "start": 0.05, "stop": 0.1}]}
    with pytest.raises(SceneError, match="'ribbon.edge_offset_plus'.*load.ramp\\[0\\]"):
        scene_from_dict(dict(_ribbon(edge_offset_plus=0.04), load=ramp))
    with pytest.raises(SceneError, match="'mesh.eta_slope'"):
        scene_from_dict(dict(_ribbon(edge_offset_plus=0.04), mesh={"eta_slope": "tanh"}))
    with pytest.raises(SceneError, match="'ribbon.geodesic_curvature'"):
        scene_from_dict(dict(_ribbon(geodesic_curvature=[[0, 0], [1, 0]]),
                             model="sadowsky_corrected"))


def test_tables_scale_to_the_twin_and_round_trip():
    from fem_ribbon.units import nondimensional
    d = _ribbon(length=2.0, geodesic_curvature=[[0.0, 1.0], [2.0, 3.0]],
                edge_offset_minus=[[0.0, 0.04], [1.0, 0.06], [2.0, 0.05]])
    s = scene_from_dict(d)
    assert scene_from_dict(s.as_dict()) == s
    t = nondimensional(s)
    assert t.ribbon.geodesic_curvature == ((0.0, 2.0), (1.0, 6.0))
    assert t.ribbon.edge_offset_minus == ((0.0, 0.02), (0.5, 0.03), (1.0, 0.025))
    assert t.edge_offsets()[0] == pytest.approx(0.025)


def _twisted_strip(general):
    d = tomllib.loads((ROOT / "demos/twisted_strip/twisted_strip.toml").read_text())
    d["mesh"] = {"elements": 12, "degree": 2}
    d["load"]["steps"] = 4
    d["output"] = {"xdmf": False, "picture": False, "observables": ["energy", "end_force", "end_moment"]}
    if general:
        L, W = d["ribbon"]["length"], d["ribbon"]["width"]
        d["ribbon"]["geodesic_curvature"] = [[0.0, 0.0], [L, 0.0]]
        d["ribbon"]["edge_offset_plus"] = [[0.0, W / 2], [0.5 * L, W / 2], [L, W / 2]]
        d["ribbon"]["edge_offset_minus"] = W / 2
    return scene_from_dict(d)


def test_general_model_reduces_to_wunderlich_on_the_twisted_strip():
    rect = run(_twisted_strip(False), None)
    gen = run(_twisted_strip(True), None)
    assert gen.formulation.general and not rect.formulation.general
    E0, E1 = rect.summary["energy"], gen.summary["energy"]
    print(f"energy rectangular {E0!r}, general {E1!r}, relative {abs(E1 / E0 - 1):.3e}")
    assert abs(E1 / E0 - 1.0) < 1e-10
    S = np.linspace(0.0, 1.0, 41)
    a, b = rect.sampler.at(S), gen.sampler.at(S)
    for name in ("x", "eta", "omega", "M", "R"):
        scale = max(np.max(np.abs(a[name])), 1e-300)
        diff = np.max(np.abs(a[name] - b[name])) / scale
        print(f"{name}: relative max difference {diff:.3e}")
        assert diff < 1e-9, name
