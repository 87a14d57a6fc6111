"""Scene validation: bad input fails before any solve, naming the parameter."""
import pytest

from conftest import ROOT
from fem_ribbon.scene import SceneError, scene_from_dict, load_scene, markdown_table

BASE = {"model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.1},
        "start": {"type": "clamped"}, "end": {"type": "free"}}


def with_(**changes):
    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    for path, value in changes.items():
        node = d
        keys = path.split("__")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    return d


@pytest.mark.parametrize("changes, key", [
    ({"ribbon__width": -0.1}, "ribbon.width"),
    ({"ribbon__width": 1.0}, "ribbon.width"),
    ({"ribbon__width": 2.0}, "ribbon.width"),
    ({"ribbon__length": -1.0}, "ribbon.length"),
    ({"ribbon__length": 0.0}, "ribbon.length"),
    ({"model": "kirchhoff"}, "model"),
    ({"ribbon__colour": "red"}, "ribbon.colour"),
    ({"bogus": 1}, "bogus"),
    ({"ribbon__poisson_ratio": 0.7}, "ribbon.poisson_ratio"),
    ({"start__type": "glued"}, "start.type"),
    ({"start__type": "free"}, "start.type"),
    ({"end__type": "clamped", "end__force": [1.0, 0, 0]}, "end.force"),
    ({"mesh": {"elements": 1}}, "mesh.elements"),
    ({"mesh": {"degree": 9}}, "mesh.degree"),
    ({"ribbon__geodesic_curvature": 30.0}, "ribbon.geodesic_curvature"),
    ({"load": {"ramp": [{"parameter": "end.displacement", "start": [0, 0, 0], "stop": [1, 0, 0]}]}},
     "load.ramp[0].parameter"),
    ({"solver": {"options": {"foo": 1}}}, "solver.options.foo"),
    ({"mesh": {"eta_slope": "sinh"}}, "mesh.eta_slope"),
    ({"model": "sadowsky", "mesh": {"eta_slope": "bounded"}}, "mesh.eta_slope"),
    ({"mesh": {"eta_slope": "tanh", "degree": 3}}, "mesh.eta_slope"),
    ({"mesh": {"eta_slope": "bounded", "degree": 3}}, "mesh.eta_slope"),
    ({"mesh": {"slope_bound": 1.0}}, "mesh.slope_bound"),
    ({"mesh": {"grading": 9.0}}, "mesh.grading"),
    ({"mesh": {"refine_at": 2.0}}, "mesh.refine_at"),
    ({"mesh": {"strain_penalty": -1.0}}, "mesh.strain_penalty"),
    ({"initial": {"shape": "mobius"}}, "initial.shape"),
    ({"initial": {"relax": "yes"}}, "initial.relax"),
    ({"output": {"snapshots": [0.5]}}, "output.snapshots"),
    ({"output": {"plots": [["energy"]]}}, "output.plots"),
    ({"load": {"ramp": [{"parameter": "ribbon.width", "start": 0.1, "stop": 0.2}]},
      "output": {"snapshots": [0.5]}}, "output.snapshots"),
])
def test_bad_scene_names_parameter(changes, key):
    with pytest.raises(SceneError) as e:
        scene_from_dict(with_(**changes))
    assert f"'{key}'" in str(e.value), str(e.value)


def test_defaults_resolved_and_units():
    s = scene_from_dict(BASE)
    d = s.as_dict()
    assert d["ribbon"]["bending_modulus"] == 1.0
    # a rectangular Wunderlich ribbon at degree 2: direct, its bounded fallback recorded
    assert d["mesh"] == {"elements": 64, "degree": 2, "eta_slope": "direct", "strain_penalty": 0.0,
                         "slope_bound": 0.999, "eta_variable": "slope",
                         "refine_at": None, "grading": 1.0, "end_grading": 1.0, "sequence": []}
    assert d["resolved_defaults"]["keys"] == ["mesh.eta_slope"]
    assert d["start"]["eta"] == 0.0 and d["end"]["eta"] == "natural"
    assert d["solver"]["prefix"] == "ribbon_"


def test_bending_modulus_from_youngs_modulus():
    s = scene_from_dict(with_(ribbon__youngs_modulus=2e9, ribbon__thickness=1e-3,
                              ribbon__poisson_ratio=0.3))
    assert abs(s.ribbon.bending_modulus - 2e9 * 1e-9 / (12 * (1 - 0.09))) < 1e-12


def test_overrides(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('model = "sadowsky"\n[ribbon]\nwidth = 0.1\n[end]\ntype = "free"\n')
    s = load_scene(p, ["mesh.elements=17", "model=rod"])
    assert s.mesh.elements == 17 and s.model == "rod"


def test_missing_and_invalid_files(tmp_path):
    with pytest.raises(SceneError, match="not found"):
        load_scene(tmp_path / "nope.toml")
    p = tmp_path / "bad.toml"
    p.write_text("model = \n")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(p)


@pytest.mark.parametrize("end, key, phrase", [
    ({"type": "clamped", "displacement": [0.01, 0.0, 0.0]}, "end.displacement", "reaches at most L"),
    ({"type": "pinned", "displacement": [0.0, 0.5, 0.0]}, "end.displacement", "reaches at most L"),
    ({"type": "clamped", "rotation_axis": [0.0, 1.0, 0.0], "rotation_angle": 0.3},
     "end.rotation_angle", "straight chord"),
    ({"type": "clamped", "rotation_axis": [1.0, 0.0, 0.0], "rotation_angle": 0.3},
     "end.rotation_angle", "pure twist"),
])
def test_ends_no_ribbon_can_reach_are_refused_before_the_solve(end, key, phrase):
    with pytest.raises(SceneError, match=rf"'{key}'.*{phrase}"):
        scene_from_dict(dict(BASE, end=end))


def test_a_ramp_that_reaches_past_L_is_refused_at_its_step():
    ramp = [{"parameter": "end.displacement", "start": [-0.1, 0, 0], "stop": [0.1, 0, 0]}]
    with pytest.raises(SceneError, match="at load fraction 0.75"):
        scene_from_dict(dict(BASE, end={"type": "clamped"}, load={"steps": 4, "ramp": ramp}))


def test_pure_twist_is_accepted_where_a_model_can_take_it():
    for model in ("rod", "sadowsky_corrected"):
        scene_from_dict(dict(BASE, model=model, end={"type": "clamped", "rotation_angle": 0.3}))


def test_readme_key_table_is_the_one_generated_from_the_schema():
    readme = (ROOT / "README.md").read_text()
    table = markdown_table()
    assert table in readme, "README.md's scene-key table is stale: paste `fem-ribbon keys`"
    rows = [line for line in readme.splitlines() if line.startswith("| `")]
    assert len(rows) == table.count("\n| `"), "README.md has scene-key rows the schema lacks"


def _annulus_ramp(**over):
    """A closed annulus whose kappa_g is ramped (demos/annulus), with overrides."""
    import math
    d = {"model": "wunderlich",
         "ribbon": {"length": 2 * math.pi, "width": 0.4, "geodesic_curvature": 1.0},
         "start": {"type": "clamped"}, "closure": {"closed": True},
         "load": {"ramp": [{"parameter": "ribbon.geodesic_curvature", "start": 1.0,
                            "stop": 0.5}]}}
    for key, value in over.items():
        table, k = key.split(".", 1)
        d.setdefault(table, {})[k] = value
    return d


def test_geodesic_curvature_ramp_accepted_on_an_annulus():
    s = scene_from_dict(_annulus_ramp())
    assert s.ramps[0].parameter == "ribbon.geodesic_curvature"


@pytest.mark.parametrize("over, match", [
    ({"ribbon.geodesic_curvature": 0.0}, "curvature of an annulus"),
    ({"load.ramp": [{"parameter": "ribbon.geodesic_curvature", "start": 1.0, "stop": -0.5}]},
     "keep the sign"),
    # inside at t = 0 and 1 (0.2, 0.6), outside at t_max = 3 of the arclength path (1.4)
    ({"load.ramp": [{"parameter": "ribbon.geodesic_curvature", "start": 1.0, "stop": 3.0}],
      "continuation.method": "arclength", "continuation.t_max": 3.0}, "must stay < 1"),
])
def test_geodesic_curvature_ramp_refused(over, match):
    with pytest.raises(SceneError, match=match):
        scene_from_dict(_annulus_ramp(**over))


def test_helix_start_of_an_annulus_needs_its_geodesic_curvature():
    d = _annulus_ramp(**{"initial.shape": "helix", "initial.helix_strains": [0.5, 0.9, 0.0]})
    with pytest.raises(SceneError, match="initial.helix_strains"):
        scene_from_dict(d)
    d["initial"]["helix_strains"] = [0.5, 1.0, 0.0]
    assert scene_from_dict(d).initial.shape == "helix"
