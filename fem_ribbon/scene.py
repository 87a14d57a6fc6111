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

__all__ = ["SceneError", "Scene", "End", "Ramp", "load_scene", "scene_from_dict",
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
                _err(path, "must be a table")
            out[key] = _merge(defaults[key], value, path)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _number(key, value, low=-math.inf, high=math.inf, low_open=False, high_open=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _err(key, f"must be a finite number, got {value!r}")
    bad_low = value <= low if low_open else value < low
    bad_high = value >= high if high_open else value > high
    if bad_low or bad_high:
        lo = ("(" if low_open else "[") + f"{low:g}"
        hi = f"{high:g}" + (")" if high_open else "]")
        _err(key, f"must lie in {lo}, {hi}, got {value!r}")
    return float(value)


def _vector(key, value, n=3, unit=False):
    if not isinstance(value, (list, tuple)) or len(value) != n:
        _err(key, f"must be a list of {n} numbers, got {value!r}")
    v = [_number(f"{key}[{i}]", c) for i, c in enumerate(value)]
    if unit:
        norm = math.sqrt(sum(c * c for c in v))
        if norm == 0.0:
            _err(key, "must be a non-zero vector")
        v = [c / norm for c in v]
    return v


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
    if supported and (any(given.get("force", [0])) or any(given.get("moment", [0]))):
        _err(f"{name}.force", f"a {d['type']} end takes its reaction; loads go on a free end")
    if not supported and (any(given.get("displacement", [0])) or "rotation_angle" in given):
        _err(f"{name}.displacement", "a free end cannot have a prescribed displacement or rotation")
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
    r["length"] = _number("ribbon.length", r["length"], 0.0, low_open=True)
    L = r["length"]
    r["poisson_ratio"] = _number("ribbon.poisson_ratio", r["poisson_ratio"], -1.0, 0.5, True)
    if r["bending_modulus"] is None:
        if r["youngs_modulus"] is not None or r["thickness"] is not None:
            Y = _number("ribbon.youngs_modulus", r["youngs_modulus"] if r["youngs_modulus"] is not None
                        else -1.0, 0.0, low_open=True)
            h = _number("ribbon.thickness", r["thickness"] if r["thickness"] is not None else -1.0,
                        0.0, low_open=True)
            r["bending_modulus"] = Y * h**3 / (12.0 * (1.0 - r["poisson_ratio"] ** 2))
        else:
            r["bending_modulus"] = 1.0
    elif r["youngs_modulus"] is not None or r["thickness"] is not None:
        _err("ribbon.bending_modulus", "give either bending_modulus or youngs_modulus+thickness")
    r["bending_modulus"] = _number("ribbon.bending_modulus", r["bending_modulus"], 0.0,
                                   low_open=True)
    r["natural_curvature"] = _vector("ribbon.natural_curvature", r["natural_curvature"])
    if d["model"] != "rod":
        r["width"] = _number("ribbon.width", r["width"], 0.0, L, True, True)
        kg = _number("ribbon.geodesic_curvature", r["geodesic_curvature"])
        if abs(kg) * r["width"] / 2.0 >= 1.0:
            _err("ribbon.geodesic_curvature",
                 f"|kappa_g| W / 2 must be < 1 (inner edge radius > 0), got {abs(kg) * r['width'] / 2:g}")
        r["geodesic_curvature"] = kg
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
    rod["natural_strains"] = _vector("rod.natural_strains", rod["natural_strains"])


def _check_load(d):
    load = d["load"]
    load["steps"] = int(_number("load.steps", load["steps"], 1, 100000))
    load["max_retries"] = int(_number("load.max_retries", load["max_retries"], 0, 50))
    for key in ("adaptive", "relax"):
        if not isinstance(load[key], bool):
            _err(f"load.{key}", "must be true or false")
    ramps = []
    for i, r in enumerate(load["ramp"]):
        key = f"load.ramp[{i}]"
        if not isinstance(r, dict) or set(r) != {"parameter", "start", "stop"}:
            _err(key, "must be a table with exactly: parameter, start, stop")
        p = r["parameter"]
        if p not in RAMPABLE:
            _err(f"{key}.parameter", f"must be one of {', '.join(RAMPABLE)}, got {p!r}")
        if d["model"] == "sadowsky_corrected" and (p.endswith(".eta")
                                                   or p == "ribbon.natural_curvature"):
            _err(f"{key}.parameter",
                 f"{p}: model 'sadowsky_corrected' has no eta and no natural curvature")
        n = RAMPABLE[p]
        start = _vector(f"{key}.start", r["start"] if n > 1 else [r["start"]], n)
        stop = _vector(f"{key}.stop", r["stop"] if n > 1 else [r["stop"]], n)
        end_name = p.split(".")[0]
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
            for v in start + stop:
                _number(f"{key} (ribbon.width)", v, 0.0, d["ribbon"]["length"], True, True)
        ramps.append({"parameter": p, "start": start, "stop": stop})
    load["ramp"] = ramps


def _check_closure(d, ends_given):
    c = d["closure"]
    if not isinstance(c["closed"], bool):
        _err("closure.closed", "must be true or false")
    k = _number("closure.half_turns", c["half_turns"], 0, 20)
    if k != int(k):
        _err("closure.half_turns", f"must be a whole number, got {k:g}")
    c["half_turns"] = int(k)
    if not c["closed"]:
        return
    if d["start"]["type"] != "clamped":
        _err("start.type", "a closed ribbon needs start.type = 'clamped': it fixes the rigid motion")
    if d["end"]["type"] != "free" or ends_given["end"]:
        _err("end.type", "a closed ribbon's end is set by the closure: leave the [end] table out")
    if "linking" not in d["output"]["observables"]:
        d["output"]["observables"] = list(d["output"]["observables"]) + ["linking"]
    for r in d["load"]["ramp"]:
        if r["parameter"].startswith("end."):
            _err("load.ramp", f"{r['parameter']}: a closed ribbon has no free end to load")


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
    m["elements"] = int(_number("mesh.elements", m["elements"], 2, 10**6))
    m["degree"] = int(_number("mesh.degree", m["degree"], 1, 4))
    m["strain_penalty"] = _number("mesh.strain_penalty", m["strain_penalty"], 0.0)
    m["grading"] = _number("mesh.grading", m["grading"], 1.0, 4.0)
    if m["refine_at"] is not None:
        m["refine_at"] = _number("mesh.refine_at", m["refine_at"], 0.0, d["ribbon"]["length"],
                                 True, True)
    if m["eta_slope"] not in ("direct", "tanh", "bounded"):
        _err("mesh.eta_slope", f"must be 'direct', 'tanh' or 'bounded', got {m['eta_slope']!r}")
    if m["eta_slope"] != "direct" and (d["model"] != "wunderlich"
                                       or d["ribbon"]["geodesic_curvature"] != 0.0):
        _err("mesh.eta_slope", f"{m['eta_slope']!r} is for Wunderlich ribbons with geodesic_curvature = 0")
    m["slope_bound"] = _number("mesh.slope_bound", m["slope_bound"], 0.0, 1.0, True, True)
    i = d["initial"]
    i["perturbation"] = _number("initial.perturbation", i["perturbation"], -math.pi, math.pi)
    i["perturbation_axis"] = _vector("initial.perturbation_axis", i["perturbation_axis"], unit=True)
    if i["shape"] not in ("reference", "helix", "mobius"):
        _err("initial.shape", f"must be 'reference', 'helix' or 'mobius', got {i['shape']!r}")
    if i["shape"] == "mobius" and (d["model"] == "rod" or not d["closure"]["closed"]
                                   or d["closure"]["half_turns"] != 1
                                   or d["ribbon"]["geodesic_curvature"] != 0.0):
        _err("initial.shape", "'mobius' is the start of a closed, straight ribbon with "
             "closure.half_turns = 1")
    i["helix_strains"] = _vector("initial.helix_strains", i["helix_strains"])
    if i["shape"] == "helix" and not any(i["helix_strains"]):
        _err("initial.helix_strains", "a helix needs non-zero strains")
    if i["shape"] == "helix" and d["model"] != "rod" and d["ribbon"]["geodesic_curvature"] != 0.0:
        _err("initial.shape", "a helical start needs a straight reference (geodesic_curvature = 0)")
    i["eta"] = _number("initial.eta", i["eta"])
    if d["model"] == "sadowsky_corrected" and i["eta"] != 0.0:
        _err("initial.eta", f"model 'sadowsky_corrected' has no eta, got {i['eta']!r}")
    if not isinstance(i["relax"], bool):
        _err("initial.relax", "must be true or false")
    if i["perturbation_shape"] not in ("cos", "sin"):
        _err("initial.perturbation_shape", f"must be 'cos' or 'sin', got {i['perturbation_shape']!r}")
    i["perturbation_mode"] = int(_number("initial.perturbation_mode", i["perturbation_mode"], 0, 100))


def _check_output(d):
    s = d["solver"]
    if not isinstance(s["prefix"], str) or not s["prefix"].replace("_", "").isalnum():
        _err("solver.prefix", "must be letters, digits and underscores, e.g. 'ribbon_'")
    if not isinstance(s["options"], dict):
        _err("solver.options", "must be a table of PETSc options without the leading dash")
    for k in s["options"]:
        if not k.split("_")[0] in ("snes", "ksp", "pc", "mat"):
            _err(f"solver.options.{k}", "PETSc options here start with snes_, ksp_, pc_ or mat_")
    o = d["output"]
    for k in ("xdmf", "picture", "stability"):
        if not isinstance(o[k], bool):
            _err(f"output.{k}", "must be true or false")
    for name in o["observables"]:
        if name not in OBSERVABLES:
            _err("output.observables", f"unknown observable {name!r}; valid: {', '.join(OBSERVABLES)}")
    ramps = d["load"]["ramp"]
    if o["snapshots"]:
        if len(ramps) == 0 or len(ramps[0]["start"]) != 1:
            _err("output.snapshots", "needs a scalar ramp: the values are of load.ramp[0].parameter")
        a, b = ramps[0]["start"][0], ramps[0]["stop"][0]
        for v in o["snapshots"]:
            _number("output.snapshots", v, min(a, b), max(a, b))
        o["snapshots"] = [float(v) for v in o["snapshots"]]
    for pair in o["plots"]:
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
    _check_mesh(d)
    _check_output(d)
    return Scene(data=d, source=source)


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
