"""Scene files: read a TOML scene, resolve every default, validate before any solve.

A scene is the whole user input: the ribbon (or rod), the model, the two ends, the loading
path, the mesh, the solver options and the outputs.  `load_scene` returns a `Scene` whose
`as_dict()` is the fully resolved scene written into summary.json.  Units are SI-consistent:
any consistent set works (lengths [m], moduli [N m], forces [N], moments [N m], angles [rad]).

Models (the `model` key): 'wunderlich' (eq:Energy4/eq:Energy5, eta and eta'), 'sadowsky' (its
narrow limit eq:Energy6, eta algebraic), 'sadowsky_corrected' (Freddi, Hornung, Mora and
Paroni's corrected Sadowsky energy, a function of omega1 and omega3 only: a Kirchhoff rod with
omega2 = 0, no eta and no developability constraint; naturally flat rectangular ribbons only,
so ribbon.geodesic_curvature = 0 and ribbon.natural_curvature = 0), and 'rod' (quadratic
Kirchhoff rod).  The three ribbon models take the [ribbon] table; 'rod' takes [rod].
"""
import copy
import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np

__all__ = ["SceneError", "held_taut", "Scene", "End", "Ramp", "load_scene", "scene_from_dict",
           "parse_override", "apply_overrides", "ramp_values", "snapshot_fractions", "DEFAULTS", "MODELS", "END_TYPES", "OBSERVABLES"]

MODELS = ("sadowsky", "wunderlich", "sadowsky_corrected", "rod")
NO_ETA_MODELS = ("sadowsky_corrected", "rod")  # models without the generatrix slope eta
END_TYPES = ("clamped", "pinned", "free")
OBSERVABLES = ("energy", "end_force", "end_moment", "end_position", "end_rotation",
               "midspan_deflection", "elastica", "linking", "symmetry", "unresolved_rotation")

# Every key a scene may hold, with its default; None means "derived" or "not set".
DEFAULTS = {
    "model": "wunderlich",
    "ribbon": {
        "length": 1.0,                 # L [m]
        "width": 0.05,                 # W [m], full width (ribbon models)
        "bending_modulus": None,       # D [N m]; default 1, or Y h^3 / (12 (1 - nu^2))
        "youngs_modulus": None,        # Y [Pa]
        "thickness": None,             # h [m]
        "poisson_ratio": 0.0,          # nu [-]
        "geodesic_curvature": 0.0,     # kappa_g [1/m]: 0 rectangular, else annular (eq:Bounds)
        "natural_curvature": [0.0, 0.0, 0.0],  # (K^r_33, K^r_13, K^r_11) [1/m], eq:MomentQ
    },
    "rod": {
        "bending_stiffness": [1.0, 1.0],   # (B1, B2) [N m^2]
        "twisting_stiffness": 1.0,         # C [N m^2]
        "natural_strains": [0.0, 0.0, 0.0],  # (omega1^r, omega2^r, omega3^r) [1/m]
    },
    "start": {},
    "end": {},
    "load": {
        "steps": 1,            # number of equal load increments
        "adaptive": False,     # grow the increment after easy steps, shrink after failures
        "max_retries": 8,      # halvings of a failed increment before the run stops
        "relax": False,        # a step Newton cannot take is tried by viscous relaxation
        "ramp": [],            # [{parameter, start, stop}]
    },
    "mesh": {"elements": 64, "degree": 2,
             "eta_slope": "direct",      # "tanh": eta' W = 2 tanh(s); "bounded": eta' W = 2u, |u| <= slope_bound
             "slope_bound": 0.999,       # "bounded" only: the box on u (Wunderlich, kappa_g = 0)
             "strain_penalty": 0.0,      # beta/stiffness: 2 beta |q' - q omega / 2|^2, see formulation
             "refine_at": None,   # S [m] where the mesh is graded (e.g. a Mobius flat point)
             "grading": 1.0},     # power of the grading (1: uniform)
    "closure": {
        "closed": False,   # close the centre-line: x(L) = x(0), frame(L) = frame(0) turned
        "half_turns": 0,   # ... by half_turns half-turns about d3 (1: a Mobius band)
    },
    "initial": {
        "shape": "reference",             # "reference" (planar), "helix", or "mobius" (Ritz guess)
        "helix_strains": [0.0, 0.0, 0.0], # helix: constant (omega1, omega2, omega3) [1/m]
        "eta": 0.0,                       # starting eta (constant) [-]
        "perturbation": 0.0,              # amplitude [rad] of a rotation added to the start
        "perturbation_axis": [0.0, 1.0, 0.0],  # lab axis of that rotation
        "perturbation_mode": 1,           # angle = amplitude shape(mode pi S / L)
        "perturbation_shape": "cos",      # "cos" or "sin"
        "relax": False,                   # viscous (proximal-point) descent before the path
    },
    "solver": {"prefix": "ribbon_", "options": {}},
    "output": {
        "xdmf": True,
        "picture": True,
        "stability": False,   # lowest eigenvalues of the constrained Hessian at every step (serial)
        "snapshots": [],      # values of the (scalar) ramped parameter where XDMF + PNG are kept
        "plots": [],          # [[x, y], ...] observables (or the ramped parameter) plotted to PNG
        "observables": ["energy", "end_force", "end_moment", "end_rotation",
                        "midspan_deflection"],
    },
}

END_DEFAULTS = {
    "type": "free",
    "displacement": [0.0, 0.0, 0.0],   # prescribed displacement of the end [m]
    "rotation_axis": [1.0, 0.0, 0.0],  # axis of the prescribed end rotation (lab frame)
    "rotation_angle": 0.0,             # prescribed end rotation [rad]
    "pin_axis": [0.0, 1.0, 0.0],       # pinned: the end turns freely about this lab axis
    "force": [0.0, 0.0, 0.0],          # free end: dead force [N]
    "moment": [0.0, 0.0, 0.0],         # free end: dead moment [N m]
    "eta": None,                       # "natural" or a value; default 0 at held Wunderlich ends
}
START_DEFAULT_TYPE = "clamped"

RAMPABLE = {
    "start.displacement": 3, "end.displacement": 3,
    "start.rotation_angle": 1, "end.rotation_angle": 1,
    "start.force": 3, "end.force": 3, "start.moment": 3, "end.moment": 3,
    "start.eta": 1, "end.eta": 1,
    "ribbon.width": 1, "ribbon.natural_curvature": 3, "rod.natural_strains": 3,
}


class SceneError(ValueError):
    """A scene that cannot be solved; the message names the parameter and the valid range."""


@dataclasses.dataclass(frozen=True)
class End:
    """One end of the ribbon: its support and its loads."""
    name: str
    type: str
    displacement: tuple
    rotation_axis: tuple
    rotation_angle: float
    pin_axis: tuple
    force: tuple
    moment: tuple
    eta: object  # "natural" or float


@dataclasses.dataclass(frozen=True)
class Ramp:
    """One parameter ramped linearly from start to stop along the load path."""
    parameter: str
    start: tuple
    stop: tuple


@dataclasses.dataclass(frozen=True)
class Scene:
    """A validated scene: every default resolved."""
    data: dict
    source: str

    @property
    def model(self):
        return self.data["model"]

    @property
    def is_ribbon(self):
        return self.data["model"] != "rod"

    @property
    def has_eta(self):
        """True for the models with the unknown eta (and the developability constraint)."""
        return self.data["model"] not in NO_ETA_MODELS

    @property
    def ribbon(self):
        return self.data["ribbon"]

    @property
    def rod(self):
        return self.data["rod"]

    @property
    def length(self):
        return self.data["ribbon"]["length"]

    def end(self, name):
        """The End named 'start' or 'end'."""
        d = self.data[name]
        return End(name=name, **{k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()})

    @property
    def ramps(self):
        return [Ramp(r["parameter"], tuple(r["start"]), tuple(r["stop"]))
                for r in self.data["load"]["ramp"]]

    def as_dict(self):
        """The resolved scene, ready for JSON."""
        return copy.deepcopy(self.data)


def _err(key, msg):
    raise SceneError(f"scene parameter '{key}': {msg}")


def _merge(defaults, given, where):
    """Overlay `given` on `defaults`; unknown keys are an error."""
    out = copy.deepcopy(defaults)
    for key, value in given.items():
        path = f"{where}.{key}" if where else key
        if key not in defaults:
            valid = ", ".join(sorted(defaults)) or "(none)"
            _err(path, f"unknown key; valid keys here: {valid}")
        if isinstance(defaults[key], dict) and defaults[key] and key not in ("options",):
            if not isinstance(value, dict):
                _err(path, f"must be a table of keys ({', '.join(defaults[key])}), got {value!r}")
            out[key] = _merge(defaults[key], value, path)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _number(key, value, low=-math.inf, high=math.inf, low_open=False, high_open=False, bound=""):
    """`value` as a float if it is a finite number in the interval, else a SceneError.

    `bound` names the key a bound comes from, e.g. 'ribbon.length', for the message."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _err(key, f"must be a finite number, got {value!r}")
    bad_low = value <= low if low_open else value < low
    bad_high = value >= high if high_open else value > high
    if bad_low or bad_high:
        lo = ("(" if low_open or low == -math.inf else "[") + f"{low:g}"
        hi = f"{high:g}" + (")" if high_open or high == math.inf else "]")
        _err(key, f"must lie in {lo}, {hi}{f' ({bound})' if bound else ''}, got {value!r}")
    return float(value)


def _integer(key, value, low, high):
    """`value` as an int if it is a whole number in [low, high], else a SceneError."""
    v = _number(key, value, low, high)
    if v != int(v):
        _err(key, f"must be a whole number in [{low:g}, {high:g}], got {value!r}")
    return int(v)


def _vector(key, value, n=3, unit=False):
    """`value` as a list of n finite floats (normalized if `unit`), else a SceneError."""
    if not isinstance(value, (list, tuple)) or len(value) != n:
        _err(key, f"must be a list of {n} numbers, got {value!r}")
    v = [_number(f"{key}[{i}]", c) for i, c in enumerate(value)]
    if unit:
        norm = math.hypot(*v)  # no overflow of the squares
        if norm == 0.0:
            _err(key, "must be a non-zero vector")
        v = [c / norm for c in v]
    return v


def _list(key, value):
    """`value` if it is a list (a TOML array), else a SceneError."""
    if not isinstance(value, (list, tuple)):
        _err(key, f"must be a list, got {value!r}")
    return list(value)


def _bool(key, value):
    """`value` if it is true or false, else a SceneError."""
    if not isinstance(value, bool):
        _err(key, f"must be true or false, got {value!r}")
    return value


# Derived scales (L, D W or B1, stiffness/L^2, stiffness/L, W/L) must lie in [1/ROOM, ROOM] and
# dimensionless loads (F L^2/stiffness, M L/stiffness, K L, ...) below ROOM: the solve forms
# their squares and products, which must stay finite and non-zero.  Every physical scene is
# decades inside (L from 1e-6 to 1e3 m and D from 1e-12 to 1e9 N m give scales of 1e-30..1e30).
ROOM = 1e150


def _scale(key, value, what):
    """`value`, a positive derived scale, if it lies in [1/ROOM, ROOM], else a SceneError."""
    if not 1.0 / ROOM <= value <= ROOM:  # nan fails too
        _err(key, f"{what} = {value:g} must lie in [{1 / ROOM:g}, {ROOM:g}] for the solve "
                  "to stay in floating-point range; change this value (or rescale the units)")
    return value


def _ratio(key, values, scale, what):
    """Refuse `values` (numbers) whose largest magnitude over `scale` exceeds ROOM."""
    r = max((abs(v) for v in values), default=0.0) / scale
    if not r <= ROOM:
        _err(key, f"{what} = {r:g} must be at most {ROOM:g}; reduce this value")


def _resolve_end(name, given, model, closed=False):
    d = _merge(END_DEFAULTS, given, name)
    if "type" not in given and name == "start":
        d["type"] = START_DEFAULT_TYPE
    if d["type"] not in END_TYPES:
        _err(f"{name}.type", f"must be one of {', '.join(END_TYPES)}, got {d['type']!r}")
    for key in ("displacement", "force", "moment"):
        d[key] = _vector(f"{name}.{key}", d[key])
    for key in ("rotation_axis", "pin_axis"):
        d[key] = _vector(f"{name}.{key}", d[key], unit=True)
    d["rotation_angle"] = _number(f"{name}.rotation_angle", d["rotation_angle"])
    supported = d["type"] != "free"
    for key in ("force", "moment"):
        if supported and any(d[key]):
            _err(f"{name}.{key}", f"a {d['type']} end ({name}.type) takes its reaction; "
                                  f"loads go on a free end")
    for key in ("displacement", "rotation_angle"):
        if not supported and (d[key] != 0.0 if key == "rotation_angle" else any(d[key])):
            _err(f"{name}.{key}", f"a free end ({name}.type) cannot have a prescribed displacement "
                                  "or rotation; clamp or pin it")
    if closed and d["eta"] is not None and "eta" in given and given["eta"] != "natural":
        _err(f"{name}.eta", "a closed ribbon has no end edge: eta is continuous across the seam")
    if d["eta"] is None and closed:
        d["eta"] = "natural"
    if d["eta"] is None:
        # a held end edge is straight, so it is a generatrix: eta = 0 (Wunderlich).  Sadowsky's
        # energy has no eta', so eta is algebraic there and takes no boundary condition.
        d["eta"] = 0.0 if supported and model == "wunderlich" else "natural"
    elif d["eta"] != "natural":
        d["eta"] = _number(f"{name}.eta", d["eta"])
    return d


def _check_ribbon(d):
    r = d["ribbon"]
    r["length"] = L = _scale("ribbon.length", _number("ribbon.length", r["length"], 0.0,
                                                      low_open=True), "L")
    r["poisson_ratio"] = _number("ribbon.poisson_ratio", r["poisson_ratio"], -1.0, 0.5, True)
    if r["bending_modulus"] is None:
        if r["youngs_modulus"] is not None or r["thickness"] is not None:
            Y, h = (r[k] if r[k] is None else _number(f"ribbon.{k}", r[k], 0.0, low_open=True)
                    for k in ("youngs_modulus", "thickness"))
            for key, value, other in (("youngs_modulus", Y, "thickness"),
                                      ("thickness", h, "youngs_modulus")):
                if value is None:
                    _err(f"ribbon.{key}", f"needed with ribbon.{other} (D = Y h^3 / (12 (1 - "
                                          "nu^2))); give both, or ribbon.bending_modulus alone")
            r["bending_modulus"] = _scale("ribbon.thickness", Y * h * h * h / (
                12.0 * (1.0 - r["poisson_ratio"] ** 2)), f"with ribbon.youngs_modulus = {Y:g}, "
                                                        "D = Y h^3 / (12 (1 - nu^2))")
        else:
            r["bending_modulus"] = 1.0
    elif r["youngs_modulus"] is not None or r["thickness"] is not None:
        _err("ribbon.bending_modulus", "give either bending_modulus or youngs_modulus+thickness")
    r["bending_modulus"] = _scale("ribbon.bending_modulus", _number(
        "ribbon.bending_modulus", r["bending_modulus"], 0.0, low_open=True), "D")
    r["natural_curvature"] = _vector("ribbon.natural_curvature", r["natural_curvature"])
    if d["model"] != "rod":
        r["width"] = _width("ribbon.width", r["width"], r)
        kg = _number("ribbon.geodesic_curvature", r["geodesic_curvature"])
        if abs(kg) * r["width"] / 2.0 >= 1.0:
            _err("ribbon.geodesic_curvature",
                 f"|kappa_g| W / 2 must be < 1 (inner edge radius > 0), got {abs(kg) * r['width'] / 2:g}")
        r["geodesic_curvature"] = kg
    else:  # unused by the rod model, kept in the resolved scene
        r["width"] = _number("ribbon.width", r["width"])
        r["geodesic_curvature"] = _number("ribbon.geodesic_curvature", r["geodesic_curvature"])
    if d["model"] == "sadowsky_corrected":
        # the corrected energy is derived for naturally flat, rectangular ribbons
        if r["geodesic_curvature"] != 0.0:
            _err("ribbon.geodesic_curvature", "model 'sadowsky_corrected' is for rectangular "
                 f"ribbons: must be 0, got {r['geodesic_curvature']!r}")
        if any(r["natural_curvature"]):
            _err("ribbon.natural_curvature", "model 'sadowsky_corrected' is for naturally flat "
                 f"ribbons: must be [0, 0, 0], got {r['natural_curvature']!r}")
    rod = d["rod"]
    rod["bending_stiffness"] = [_number(f"rod.bending_stiffness[{i}]", b, 0.0, low_open=True)
                                for i, b in enumerate(_vector("rod.bending_stiffness",
                                                              rod["bending_stiffness"], 2))]
    rod["twisting_stiffness"] = _number("rod.twisting_stiffness", rod["twisting_stiffness"], 0.0,
                                        low_open=True)
    for i, b in enumerate(rod["bending_stiffness"]):
        _scale(f"rod.bending_stiffness[{i}]", b, f"B{i + 1}")
    _scale("rod.twisting_stiffness", rod["twisting_stiffness"], "C")
    rod["natural_strains"] = _vector("rod.natural_strains", rod["natural_strains"])


def _width(key, W, r):
    """A width W in (0, L) whose W/L and D W are in floating-point range, else a SceneError."""
    L = r["length"]
    W = _number(key, W, 0.0, L, True, True, bound="0 < W < ribbon.length")
    _scale(key, W / L, "W / L")
    _scale(key, r["bending_modulus"] * W, "the stiffness D W")
    return W


def _stiffness(d):
    """D W (ribbon) or B1 (rod) [N m^2]: the stiffness the loads are measured by."""
    if d["model"] == "rod":
        return d["rod"]["bending_stiffness"][0]
    return d["ribbon"]["bending_modulus"] * d["ribbon"]["width"]


def _check_scales(d):
    """The force and moment scales, and the dimensionless loads, natural strains and ramped
    values: F L^2/stiffness, M L/stiffness, u/L, K L."""
    L, S = d["ribbon"]["length"], _stiffness(d)
    label = "B1" if d["model"] == "rod" else "D W"
    _scale("ribbon.length", S / L / L, f"the force scale {label} / L^2")
    _scale("ribbon.length", S / L, f"the moment scale {label} / L")
    scales = {"displacement": (L, "|u| / L"), "force": (S / L / L, "|F| L^2 / stiffness"),
              "moment": (S / L, "|M| L / stiffness"), "natural_curvature": (1.0 / L, "|K^r| L"),
              "natural_strains": (1.0 / L, "|omega^r| L")}
    for name in ("start", "end"):
        for key in ("displacement", "force", "moment"):
            _ratio(f"{name}.{key}", d[name][key], *scales[key])
    for section, key in (("ribbon", "natural_curvature"), ("rod", "natural_strains")):
        _ratio(f"{section}.{key}", d[section][key], *scales[key])
    for i, r in enumerate(d["load"]["ramp"]):
        kind = r["parameter"].split(".")[1]
        for key in ("start", "stop"):
            if kind in scales:
                _ratio(f"load.ramp[{i}].{key}", r[key], *scales[kind])


def _check_load(d):
    load = d["load"]
    load["steps"] = _integer("load.steps", load["steps"], 1, 100000)
    load["max_retries"] = _integer("load.max_retries", load["max_retries"], 0, 50)
    for key in ("adaptive", "relax"):
        _bool(f"load.{key}", load[key])
    ramps = []
    for i, r in enumerate(_list("load.ramp", load["ramp"])):
        key = f"load.ramp[{i}]"
        if not isinstance(r, dict) or set(r) != {"parameter", "start", "stop"}:
            _err(key, "must be a table with exactly: parameter, start, stop")
        p = r["parameter"]
        if not isinstance(p, str) or p not in RAMPABLE:
            _err(f"{key}.parameter", f"must be one of {', '.join(RAMPABLE)}, got {p!r}")
        section = p.split(".")[0]
        if section == "end" and d["closure"]["closed"]:
            _err(f"{key}.parameter", f"{p}: a closed ribbon (closure.closed = true) has no end "
                                     "to load or move")
        if section in ("ribbon", "rod") and (section == "rod") != (d["model"] == "rod"):
            _err(f"{key}.parameter", f"{p} is not a parameter of model = {d['model']!r}")
        if d["model"] == "sadowsky_corrected" and (p.endswith(".eta")
                                                   or p == "ribbon.natural_curvature"):
            _err(f"{key}.parameter",
                 f"{p}: model 'sadowsky_corrected' has no eta and no natural curvature")
        n = RAMPABLE[p]
        start, stop = ([_number(f"{key}.{k}", r[k])] if n == 1 else _vector(f"{key}.{k}", r[k], n)
                       for k in ("start", "stop"))
        end_name = section
        if end_name in ("start", "end"):
            etype = d[end_name]["type"]
            kind = p.split(".")[1]
            if kind in ("force", "moment") and etype != "free":
                _err(f"{key}.parameter", f"{p} needs a free end, '{end_name}' is {etype}")
            if kind in ("displacement", "rotation_angle") and etype == "free":
                _err(f"{key}.parameter", f"{p} needs a clamped or pinned end, '{end_name}' is free")
            if kind == "eta" and d[end_name]["eta"] == "natural":
                _err(f"{key}.parameter", f"{p}: set {end_name}.eta to a value to ramp it")
            if kind == "rotation_angle" and etype == "pinned":
                _err(f"{key}.parameter", f"{p}: a pinned end turns freely; clamp it to prescribe a rotation")
        if p == "ribbon.width":
            for k, v in (("start", start[0]), ("stop", stop[0])):
                _width(f"{key}.{k}", v, d["ribbon"])
        ramps.append({"parameter": p, "start": start, "stop": stop})
    load["ramp"] = ramps


def _check_closure(d, ends_given):
    c = d["closure"]
    _bool("closure.closed", c["closed"])
    c["half_turns"] = _integer("closure.half_turns", c["half_turns"], 0, 20)
    if not c["closed"]:
        return
    if d["start"]["type"] != "clamped":
        _err("start.type", "a closed ribbon needs start.type = 'clamped': it fixes the rigid motion")
    if d["end"]["type"] != "free" or ends_given["end"]:
        given = ", ".join(f"end.{k}" for k in ends_given["end"])
        _err("end.type", f"a closed ribbon's end is set by the closure (closure.closed = true): "
                         f"leave the [end] table ({given}) out")
    observables = _list("output.observables", d["output"]["observables"])
    if "linking" not in observables:
        d["output"]["observables"] = observables + ["linking"]


def _check_supports(d):
    if d["closure"]["closed"]:
        return
    types = (d["start"]["type"], d["end"]["type"])
    if types == ("free", "free"):
        _err("start.type", "both ends free: the rigid motion is undetermined; clamp or pin one end")
    if types.count("pinned") == 2 or ("pinned" in types and "free" in types):
        # a rod pinned at one end and free at the other can spin about the pin axis
        if "free" in types:
            _err("end.type", "pinned + free leaves a rigid rotation about the pin; clamp one end")
    if d["model"] in NO_ETA_MODELS:
        for name in ("start", "end"):
            if d[name]["eta"] not in ("natural", 0.0):
                _err(f"{name}.eta", f"the {d['model']} model has no eta")
            if d["model"] != "rod":
                d[name]["eta"] = "natural"  # no eta field to hold (0 is accepted, as for the rod)


def _check_mesh(d):
    m = d["mesh"]
    m["elements"] = _integer("mesh.elements", m["elements"], 2, 10**6)
    m["degree"] = _integer("mesh.degree", m["degree"], 1, 4)
    m["strain_penalty"] = _number("mesh.strain_penalty", m["strain_penalty"], 0.0)
    _ratio("mesh.strain_penalty", [m["strain_penalty"]], 1.0, "beta / stiffness")
    m["grading"] = _number("mesh.grading", m["grading"], 1.0, 4.0)
    if m["refine_at"] is not None:
        m["refine_at"] = _number("mesh.refine_at", m["refine_at"], 0.0, d["ribbon"]["length"],
                                 True, True, bound="inside the ribbon: 0 < S < ribbon.length")
    if m["eta_slope"] not in ("direct", "tanh", "bounded"):
        _err("mesh.eta_slope", f"must be 'direct', 'tanh' or 'bounded', got {m['eta_slope']!r}")
    if m["eta_slope"] != "direct" and (d["model"] != "wunderlich"
                                       or d["ribbon"]["geodesic_curvature"] != 0.0):
        _err("mesh.eta_slope", f"{m['eta_slope']!r} is for Wunderlich ribbons with "
                               "ribbon.geodesic_curvature = 0")
    m["slope_bound"] = _number("mesh.slope_bound", m["slope_bound"], 0.0, 1.0, True, True)
    i = d["initial"]
    i["perturbation"] = _number("initial.perturbation", i["perturbation"], -math.pi, math.pi)
    i["perturbation_axis"] = _vector("initial.perturbation_axis", i["perturbation_axis"], unit=True)
    if i["shape"] not in ("reference", "helix", "mobius"):
        _err("initial.shape", f"must be 'reference', 'helix' or 'mobius', got {i['shape']!r}")
    if i["shape"] == "mobius" and (d["model"] == "rod" or not d["closure"]["closed"]
                                   or d["closure"]["half_turns"] != 1
                                   or d["ribbon"]["geodesic_curvature"] != 0.0):
        _err("initial.shape", "'mobius' is the start of a closed (closure.closed = true), straight "
             "ribbon with closure.half_turns = 1")
    i["helix_strains"] = _vector("initial.helix_strains", i["helix_strains"])
    _ratio("initial.helix_strains", i["helix_strains"], 1.0 / d["ribbon"]["length"], "|omega| L")
    if i["shape"] == "helix" and not any(i["helix_strains"]):
        _err("initial.helix_strains", "a helix needs non-zero strains")
    if i["shape"] == "helix" and d["model"] != "rod" and d["ribbon"]["geodesic_curvature"] != 0.0:
        _err("initial.shape", "a helical start needs a straight reference (geodesic_curvature = 0)")
    i["eta"] = _number("initial.eta", i["eta"])
    if d["model"] == "sadowsky_corrected" and i["eta"] != 0.0:
        _err("initial.eta", f"model 'sadowsky_corrected' has no eta, got {i['eta']!r}")
    _bool("initial.relax", i["relax"])
    if i["perturbation_shape"] not in ("cos", "sin"):
        _err("initial.perturbation_shape", f"must be 'cos' or 'sin', got {i['perturbation_shape']!r}")
    i["perturbation_mode"] = _integer("initial.perturbation_mode", i["perturbation_mode"], 0, 100)


def _check_output(d):
    s = d["solver"]
    if not isinstance(s["prefix"], str) or not s["prefix"].replace("_", "").isalnum():
        _err("solver.prefix", "must be letters, digits and underscores, e.g. 'ribbon_'")
    if not isinstance(s["options"], dict):
        _err("solver.options", "must be a table of PETSc options without the leading dash")
    for k, v in s["options"].items():
        key = f"solver.options.{k}"
        if not str(k).split("_")[0] in ("snes", "ksp", "pc", "mat"):
            _err(key, "PETSc options here start with snes_, ksp_, pc_ or mat_")
        if not isinstance(v, (str, bool)):
            if not isinstance(v, (int, float)):
                _err(key, f"must be a string, a number or true/false, got {v!r}")
            _number(key, v)
    o = d["output"]
    for k in ("xdmf", "picture", "stability"):
        _bool(f"output.{k}", o[k])
    for name in _list("output.observables", o["observables"]):
        if name not in OBSERVABLES:
            _err("output.observables", f"unknown observable {name!r}; valid: {', '.join(OBSERVABLES)}")
    ramps = d["load"]["ramp"]
    if _list("output.snapshots", o["snapshots"]):
        if len(ramps) == 0 or len(ramps[0]["start"]) != 1:
            _err("output.snapshots", "needs a scalar ramp: the values are of load.ramp[0].parameter")
        a, b = ramps[0]["start"][0], ramps[0]["stop"][0]
        lo, hi = min(a, b), max(a, b)
        o["snapshots"] = [_number(f"output.snapshots[{j}]", v) for j, v in enumerate(o["snapshots"])]
        for v in o["snapshots"]:
            if not lo <= v <= hi:
                _err("output.snapshots", f"{v:g} is not on the path of load.ramp[0]: keep it "
                                         f"between its start and stop, [{lo:g}, {hi:g}]")
    for pair in _list("output.plots", o["plots"]):
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(k, str) for k in pair)):
            _err("output.plots", f"each plot is [x, y] with two observable names, got {pair!r}")


def scene_from_dict(given, source="<dict>"):
    """Validate a scene given as a dict (as read from TOML) and resolve its defaults."""
    if not isinstance(given, dict):
        raise SceneError("a scene must be a table")
    given = copy.deepcopy(given)
    ends = {k: given.pop(k, {}) for k in ("start", "end")}
    d = _merge(DEFAULTS, given, "")
    if d["model"] not in MODELS:
        _err("model", f"must be one of {', '.join(MODELS)}, got {d['model']!r}")
    for name in ("start", "end"):
        if not isinstance(ends[name], dict):
            _err(name, "must be a table")
        closed = bool(d["closure"]["closed"]) if isinstance(d["closure"], dict) else False
        d[name] = _resolve_end(name, ends[name], d["model"], closed)
    _check_ribbon(d)
    _check_closure(d, ends)
    _check_supports(d)
    _check_load(d)
    _check_scales(d)
    _check_mesh(d)
    _check_output(d)
    scene = Scene(data=d, source=source)
    _check_reach(scene)
    return scene


def _chords(scene):
    """(t, ramp values, chord [m], |chord|) at every load step of a straight scene whose two ends
    are held (clamped or pinned); nothing otherwise."""
    d = scene.data
    if d["closure"]["closed"] or (scene.is_ribbon and d["ribbon"]["geodesic_curvature"] != 0.0):
        return
    if "free" in (d["start"]["type"], d["end"]["type"]):
        return
    steps = d["load"]["steps"] if d["load"]["ramp"] else 1
    for t in np.linspace(0.0, 1.0, steps + 1):
        values = ramp_values(scene, t)
        disp = {n: np.asarray(values.get(f"{n}.displacement", d[n]["displacement"]))
                for n in ("start", "end")}
        chord = np.array([scene.length, 0.0, 0.0]) + disp["end"] - disp["start"]
        yield t, values, chord, float(np.linalg.norm(chord))


def held_taut(scene, tol=1e-12):
    """Whether a load step holds the ends exactly L apart: the centre-line is then the straight
    chord and its axial tension is undetermined (no compliance takes it), a null pivot of every
    Newton matrix there."""
    return any(t > 0.0 and abs(reach - scene.length) <= tol * scene.length
               for t, _, _, reach in _chords(scene))


def _check_reach(scene, tol=1e-12):
    """Refuse end positions no inextensible ribbon reaches, at every load step of the path.

    Held ends farther apart than L: no configuration at all.  Exactly L apart: the centre-line
    is the straight chord, so a clamped end must point along it, and a developable ribbon
    (sadowsky, wunderlich) cannot twist about it: omega1 = 0 forces omega3 = eta omega1 = 0.
    Either is a scene without an equilibrium, which Newton would only fail to find.
    """
    d = scene.data
    from . import kinematics as kin
    L = scene.length
    held = ("start", "end")
    for t, values, chord, reach in _chords(scene):
        where = f"at load fraction {t:.4g}" if d["load"]["ramp"] else "as given"
        if reach > L * (1.0 + tol):
            _err("end.displacement", f"the held ends are {reach / L:.6g} L apart {where}; an "
                 "inextensible ribbon of length L reaches at most L: bring them closer")
        if reach < L * (1.0 - tol) or any(d[n]["type"] != "clamped" for n in held):
            continue
        frames = {}
        for n in held:
            angle = float(np.ravel(values.get(f"{n}.rotation_angle", d[n]["rotation_angle"]))[0])
            frames[n] = kin.rotation_quaternion(d[n]["rotation_axis"], angle)
            d3 = np.array(kin.rotate(np.asarray(frames[n], float), kin.E[2]))
            if np.linalg.norm(d3 - chord / reach) > 1e-9:
                _err(f"{n}.rotation_angle", f"the ends are exactly L apart {where}, so the "
                     "centre-line is the straight chord, but this end's tangent is turned off "
                     "it: no configuration fits; bring the ends closer or turn the end about "
                     "the chord")
        relative = kin.qmul(frames["end"], kin.qconj(frames["start"]))
        twist = 2.0 * math.atan2(float(np.linalg.norm(relative[1:])), abs(float(relative[0])))
        if scene.model in ("sadowsky", "wunderlich") and twist > 1e-9:
            _err("end.rotation_angle", f"the ends are exactly L apart {where}, so the "
                 f"centre-line is straight, and the ends are turned by {twist:.4g} rad about it: "
                 f"pure twist, which a developable ribbon (model '{scene.model}') cannot take "
                 "(omega1 = 0 forces omega3 = eta omega1 = 0): no equilibrium exists.  Bring the "
                 "ends closer (end.displacement), or use model = 'sadowsky_corrected' (finite "
                 "for pure twist) or 'rod'")


def parse_override(text):
    """Parse one --set 'section.key=value' (value in TOML syntax) into (path list, value)."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected section.key=value")
    key, value = text.split("=", 1)
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()  # a bare word such as wunderlich
    return key.strip().split("."), parsed


def apply_overrides(given, overrides):
    """Apply --set overrides to a raw scene dict (before validation)."""
    given = copy.deepcopy(given)
    for text in overrides:
        path, value = parse_override(text)
        node = given
        for p in path[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise SceneError(f"--set {text!r}: '{p}' is not a table")
        node[path[-1]] = value
    return given


def load_scene(path, overrides=()):
    """Read, override and validate a TOML scene file."""
    path = Path(path)
    try:
        given = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SceneError(f"scene file not found: {path}") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"scene file {path}: not valid TOML: {e}") from None
    return scene_from_dict(apply_overrides(given, overrides), source=str(path))


def snapshot_fractions(scene):
    """Load fractions t at which output.snapshots asks for XDMF and PNG."""
    snaps = scene.data["output"]["snapshots"]
    if not snaps:
        return []
    r = scene.ramps[0]
    a, b = r.start[0], r.stop[0]
    return [0.0 if a == b else (v - a) / (b - a) for v in snaps]


def ramp_values(scene, t):
    """Values of every ramped parameter at load fraction t in [0, 1]."""
    return {r.parameter: np.asarray(r.start) + t * (np.asarray(r.stop) - np.asarray(r.start))
            for r in scene.ramps}
