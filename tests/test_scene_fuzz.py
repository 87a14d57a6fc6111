"""Scene validation under every bad value: any key, any value, no traceback.

Every key of the schema (walked from DEFAULTS and END_DEFAULTS, plus the entries of load.ramp,
solver.options and the output lists) is replaced, one at a time, in each valid base scene of
BASES by each value of BAD_VALUES.  scene_from_dict must either accept the scene, with every number in it
finite, or raise SceneError naming the key.  Validation only: nothing is solved.
"""
import copy
import math

import pytest

from fem_ribbon.scene import DEFAULTS, END_DEFAULTS, SceneError, scene_from_dict

# A valid scene that uses every list of the schema: a scalar and a vector ramp, snapshots of
# the scalar ramp, a plot, a PETSc option.
RIBBON = {
    "model": "wunderlich",
    "ribbon": {"length": 1.0, "width": 0.1},
    "start": {"type": "clamped"},
    "end": {"type": "free"},
    "load": {"steps": 2, "ramp": [
        {"parameter": "ribbon.width", "start": 0.1, "stop": 0.2},
        {"parameter": "end.force", "start": [0.0, 0.0, 0.0], "stop": [0.0, 0.0, 1.0]},
    ]},
    "solver": {"options": {"snes_rtol": 1e-10}},
    "output": {"snapshots": [0.15], "plots": [["ribbon.width", "energy"]],
               "observables": ["energy", "end_force"]},
}
# a rod held at both ends, a graded mesh and a helical start
ROD = {
    "model": "rod", "ribbon": {"length": 2.0},
    "rod": {"bending_stiffness": [1.0, 2.0], "twisting_stiffness": 0.5},
    "start": {"type": "clamped"}, "end": {"type": "pinned", "pin_axis": [0.0, 1.0, 0.0]},
    "load": {"ramp": [
        {"parameter": "end.displacement", "start": [0.0, 0.0, 0.0], "stop": [-0.5, 0.0, 0.0]},
        {"parameter": "rod.natural_strains", "start": [0.0, 0.0, 0.0], "stop": [0.0, 0.0, 1.0]},
    ]},
    "mesh": {"refine_at": 1.0, "grading": 2.0},
    "initial": {"shape": "helix", "helix_strains": [1.0, 0.0, 0.5]},
}
# a closed Mobius band with the bounded slope, widened along the path
CLOSED = {
    "model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.1},
    "closure": {"closed": True, "half_turns": 1}, "initial": {"shape": "mobius"},
    "mesh": {"eta_slope": "bounded"},
    "load": {"ramp": [{"parameter": "ribbon.width", "start": 0.1, "stop": 0.3}]},
    "output": {"snapshots": [0.2]},
}
# a pinned-pinned strip whose end slides along e_x under a ramped dead force
SLIDING = {
    "model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.02},
    "start": {"type": "pinned"},
    "end": {"type": "pinned", "slide_axis": [1.0, 0.0, 0.0], "force": [-1.0, 0.0, 0.0]},
    "load": {"ramp": [{"parameter": "end.force", "start": [-1.0, 0.0, 0.0],
                       "stop": [-2.0, 0.0, 0.0]}]},
}
# a closed rod whose closure twist is ramped
TWISTED = {
    "model": "rod", "closure": {"closed": True, "half_turns": 2, "twist": 0.5},
    "load": {"steps": 2, "ramp": [{"parameter": "closure.twist", "start": 0.5, "stop": 3.0}]},
}
BASES = {"ribbon": RIBBON, "rod": ROD, "closed": CLOSED, "sliding": SLIDING, "twisted": TWISTED}

NAN, INF = float("nan"), float("inf")
BAD_VALUES = [
    -1, 0, 2.5, NAN, INF, -INF, 1e300, -1e300, 1e-300, "bogus", True, False, None, {}, [],
    [1.0, 2.0], [1.0, 2.0, 3.0, 4.0], ["a", "b", "c"], [[1.0]], [{}],
]
# right-length lists with bad entries, for keys whose value is a list of n numbers
BAD_ENTRIES = [NAN, INF, 1e300, -1e300, "a", True, None, [], {}]


def _walk(tree, prefix):
    """Paths (tuples of keys) of every key below `tree`, sections and leaves alike."""
    for key, value in tree.items():
        path = prefix + (key,)
        yield path
        if key in ("start", "end") and not prefix:
            yield from _walk(END_DEFAULTS, path)
        elif isinstance(value, dict) and value:
            yield from _walk(value, path)


def _paths(base):
    """Every key of the schema, and the entries of the lists and free tables of `base`."""
    paths = list(_walk(DEFAULTS, ()))
    for i, ramp in enumerate(base.get("load", {}).get("ramp", [])):
        paths.append(("load", "ramp", i))
        paths += [("load", "ramp", i, k) for k in ramp]
    paths += [("solver", "options", k) for k in base.get("solver", {}).get("options", {})]
    for k, entries in base.get("output", {}).items():
        if entries:
            paths.append(("output", k, 0))
            if isinstance(entries[0], list):
                paths.append(("output", k, 0, 0))
    return paths


def _name(path):
    """'load.ramp[0].stop' for ('load', 'ramp', 0, 'stop')."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _key(path):
    """The key a refusal must name: the path without trailing list indices."""
    while isinstance(path[-1], int) and len(path) > 1:
        path = path[:-1]
    return _name(path)


def _replaced(base, path, value):
    """`base` with the key at `path` set to `value` (tables on the way are created)."""
    d = copy.deepcopy(base)
    node = d
    for p in path[:-1]:
        node = node.setdefault(p, {}) if isinstance(p, str) else node[p]
    node[path[-1]] = copy.deepcopy(value)
    return d


def _default(path):
    """The default value at `path` (None for entries of lists and free tables)."""
    node = DEFAULTS
    for i, p in enumerate(path):
        if i == 1 and path[0] in ("start", "end"):
            node = END_DEFAULTS
        if not isinstance(node, dict) or p not in node:
            return None
        node = node[p]
    return node


def _cases():
    for base_name, base in BASES.items():
        yield from _cases_of(base_name, base)


def _cases_of(base_name, base):
    for path in _paths(base):
        values = list(BAD_VALUES)
        default = _default(path)
        if isinstance(default, list) and default and all(isinstance(c, float) for c in default):
            n = len(default)
            values += [[bad] + [0.5] * (n - 1) for bad in BAD_ENTRIES]
            values += [[bad] * n for bad in (1e300, -1e300, 1e-320)]
        for value in values:
            yield pytest.param(base_name, path, value, id=f"{base_name}:{_name(path)}={value!r}")


def _non_finite(tree, where=""):
    """Paths in `tree` of numbers that are nan or inf."""
    if isinstance(tree, dict):
        return [p for k, v in tree.items() for p in _non_finite(v, f"{where}.{k}")]
    if isinstance(tree, (list, tuple)):
        return [p for i, v in enumerate(tree) for p in _non_finite(v, f"{where}[{i}]")]
    if isinstance(tree, float) and not math.isfinite(tree):
        return [where]
    return []


@pytest.mark.parametrize("base", BASES)
def test_base_scene_is_valid(base):
    scene_from_dict(BASES[base])


def test_every_key_is_covered():
    names = {_name(p) for p in _paths(RIBBON)}
    assert {"ribbon.width", "start.force", "end.eta", "load.ramp[0].stop", "mesh.refine_at",
            "solver.options.snes_rtol", "output.plots[0]", "closure.half_turns"} <= names
    assert len(names) > 60


@pytest.mark.parametrize("base, path, value", list(_cases()))
def test_bad_value_is_refused_by_name_or_accepted(base, path, value):
    try:
        scene = scene_from_dict(_replaced(BASES[base], path, value))
    except SceneError as e:
        key = _key(path)
        # a conflict between two keys is refused by one and names the other in the text
        assert key in str(e), f"{_name(path)} = {value!r}: message does not name {key}: {e}"
    else:
        bad = _non_finite(scene.as_dict())
        assert not bad, f"{_name(path)} = {value!r} accepted with non-finite {bad}"


# -- values that pass one by one but not together: refused before the solve ---------------------

def _scene(model="wunderlich", ribbon=None, rod=None, end=None, **extra):
    d = {"model": model, "ribbon": {"length": 1.0, "width": 0.1, **(ribbon or {})},
         "start": {"type": "clamped"}, "end": {"type": "free", **(end or {})}, **extra}
    if rod is not None:
        d["rod"] = rod
    return d


@pytest.mark.parametrize("d, key", [
    (_scene(ribbon={"length": 1e300, "width": 1.0}), "ribbon.length"),
    (_scene(ribbon={"length": 1e200, "width": 1e199}), "ribbon.length"),
    (_scene(ribbon={"length": 1e-200, "width": 1e-201}), "ribbon.length"),
    (_scene(ribbon={"length": 1e100, "width": 1e-100}), "ribbon.width"),
    (_scene(ribbon={"length": 1e-100, "width": 1e-101, "bending_modulus": 1e100}), "ribbon.length"),
    (_scene(ribbon={"width": 1e-60, "bending_modulus": 1e-100}), "ribbon.width"),
    (_scene(ribbon={"youngs_modulus": 1e300, "thickness": 1e300}), "ribbon.thickness"),
    (_scene(ribbon={"youngs_modulus": 1e-300, "thickness": 1e-300}), "ribbon.thickness"),
    (_scene(ribbon={"bending_modulus": 1e-300}), "ribbon.bending_modulus"),
    (_scene(ribbon={"bending_modulus": 1e300}), "ribbon.bending_modulus"),
    (_scene(end={"force": [1e300, 0.0, 0.0]}), "end.force"),
    (_scene(end={"moment": [0.0, -1e300, 0.0]}), "end.moment"),
    (_scene(end={"type": "clamped", "displacement": [1e300, 0.0, 0.0]}), "end.displacement"),
    (_scene(ribbon={"natural_curvature": [1e300, 0.0, 0.0]}), "ribbon.natural_curvature"),
    (_scene(mesh={"strain_penalty": 1e300}), "mesh.strain_penalty"),
    (_scene("rod", rod={"bending_stiffness": [1e-300, 1.0]}), "rod.bending_stiffness"),
    (_scene("rod", rod={"bending_stiffness": [1.0, 1.0], "twisting_stiffness": 1e300}),
     "rod.twisting_stiffness"),
    (_scene("rod", rod={"natural_strains": [0.0, 0.0, 1e300]}), "rod.natural_strains"),
    (_scene(load={"ramp": [{"parameter": "end.force", "start": [0.0, 0.0, 0.0],
                            "stop": [0.0, 0.0, 1e300]}]}), "load.ramp[0].stop"),
])
def test_unphysical_combination_is_refused(d, key):
    with pytest.raises(SceneError) as e:
        scene_from_dict(d)
    assert f"'{key}" in str(e.value), str(e.value)


@pytest.mark.parametrize("L", [1e-6, 1.0, 1e3])
@pytest.mark.parametrize("D", [1e-12, 1.0, 1e9])
def test_physical_scales_pass(L, D):
    """A 1 µm strip and a 1 km one, D from 1e-12 to 1e9 N m, loaded at 10 force scales."""
    W = L / 20
    F, M = 10 * D * W / L**2, 10 * D * W / L
    scene_from_dict(_scene(ribbon={"length": L, "width": W, "bending_modulus": D,
                                   "natural_curvature": [3.0 / L, 0.0, 0.0]},
                           end={"force": [F, 0.0, 0.0], "moment": [0.0, M, 0.0]}))
    scene_from_dict(_scene("rod", ribbon={"length": L},
                           rod={"bending_stiffness": [D * W, D * W], "twisting_stiffness": D * W},
                           end={"force": [0.0, F, 0.0]}))


@pytest.mark.parametrize("key", ["load.steps", "load.max_retries", "mesh.elements", "mesh.degree",
                                 "closure.half_turns", "initial.perturbation_mode"])
def test_counts_are_whole_numbers(key):
    with pytest.raises(SceneError, match=f"'{key}': must be a whole number"):
        scene_from_dict(_replaced(RIBBON, tuple(key.split(".")), 2.5))
    assert scene_from_dict(_replaced(RIBBON, tuple(key.split(".")), 2.0)) is not None


@pytest.mark.parametrize("axis", [[1e300, 1e300, 0.0], [1e-320, 0.0, 0.0]])
def test_huge_and_tiny_axes_are_normalized(axis):
    s = scene_from_dict(_scene(initial={"perturbation_axis": axis}))
    assert abs(sum(c * c for c in s.initial.perturbation_axis) - 1.0) < 1e-12


def test_steel_strip_from_youngs_modulus():
    s = scene_from_dict(_scene(ribbon={"length": 1e-3, "width": 1e-4, "youngs_modulus": 2e11,
                                       "thickness": 1e-6, "poisson_ratio": 0.3}))
    assert 0 < s.ribbon.bending_modulus < 1e-7
