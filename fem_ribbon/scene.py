"""Scene files: read a TOML scene, resolve every default, validate before any solve.

A scene is the whole user input: the ribbon (or rod), the model, the two ends, the loading
path, the mesh, the solver options and the outputs.  `load_scene` returns a typed `Scene`
(fem_ribbon.scene_tables: one frozen dataclass per table, each key with its default, range,
unit and doc) whose `as_dict()` is the fully resolved scene written into summary.json.  Each
key is checked by its own Spec (fem_ribbon.schema), then the rules that tie keys together
(fem_ribbon.scene_rules) run, so every error names a key before any solve.
"""
import copy
from dataclasses import replace
import tomllib
from pathlib import Path

import numpy as np

from . import scene_rules
from .scene_rules import held_taut
from .schema import SceneError, check, fail, resolve, specs_of
from .scene_tables import (AUTO, DEFAULTS, END_DEFAULTS, END_TYPES, MODELS, OBSERVABLES, RAMPABLE,
                           TABLES, End, Ramp, Scene, markdown_table)

__all__ = ["SceneError", "held_taut", "Scene", "End", "Ramp", "load_scene", "read_scene_file",
           "scene_from_dict", "parse_override", "apply_overrides", "ramp_values", "snapshot_fractions",
           "implicit_ramps", "path_scene",
           "markdown_table", "DEFAULTS", "END_DEFAULTS", "RAMPABLE", "MODELS", "END_TYPES",
           "OBSERVABLES"]


def scene_from_dict(given, source="<dict>"):
    """Validate a scene given as a dict (as read from TOML) and resolve its defaults."""
    if not isinstance(given, dict):
        raise SceneError("a scene must be a table")
    if given.get("model") == AUTO or "model_choice" in given:
        # the simplest model valid for the scene, with its reason (fem_ribbon.model_choice)
        from .model_choice import resolve_auto
        return resolve_auto(given, lambda d: scene_from_dict(d, source))
    if given.get("model") == "planar" and "rod" not in given:
        # a ribbon scene run on the planar reduction: its [rod] table from the ribbon, B1 = D W
        from .model_choice import planar_rod_dict
        given = planar_rod_dict(given, lambda d: scene_from_dict(d, source))
    given = _read_resolved_defaults(given)
    known = ["model", *TABLES]
    for key in given:
        if key not in known:
            fail(key, f"unknown key; valid keys here: {', '.join(sorted(known))}")
    model = check("model", specs_of(Scene)["model"], given.get("model", DEFAULTS["model"]))
    values = {}
    bound_of = lambda key: values[key.split(".")[0]][key.split(".")[1]]  # e.g. ribbon.length
    for name, (cls, defaults) in TABLES.items():
        values[name] = resolve(cls, copy.deepcopy(given.get(name, {})), name, bound_of, defaults)
    scene = Scene(model=model, source=source,
                  **{name: TABLES[name][0](**v) for name, v in values.items()})
    end_given = given.get("end", {})
    dotted = {f"{t}.{k}" for t in TABLES if isinstance(given.get(t), dict) for k in given[t]}
    return scene_rules.apply(scene, list(end_given), dotted)


def _read_resolved_defaults(given):
    """`given` without a resolved scene's `resolved_defaults` record and without the keys it
    names that still hold their dependent default (scene_rules.BAND_DEFAULTS, or the slope's
    SLOPE_DEFAULT): the rule resolves those again, with the record, so a resolved scene
    validates to itself (a slope fallback taken by a run reads back as the pending one); a key
    changed since is the user's own."""
    if "resolved_defaults" not in given:
        return given
    given = copy.deepcopy(given)
    record = given.pop("resolved_defaults")
    keys = record.get("keys") if isinstance(record, dict) else None
    if (not isinstance(keys, list) or not set(record) <= {"keys", "reason"}
            or not all(k in scene_rules.BAND_DEFAULTS for k in keys)):
        fail("resolved_defaults", "is the record a resolved scene writes: a table of keys "
             f"(of {', '.join(scene_rules.BAND_DEFAULTS)}) and reason; leave it out, got "
             f"{record!r}")
    ribbon = given.get("ribbon")
    length = (ribbon if isinstance(ribbon, dict) else {}).get("length",
                                                               DEFAULTS["ribbon"]["length"])
    for key in keys:
        table, name = key.split(".")
        section = given.get(table)
        resolved = {scene_rules.band_default(key, length)} if isinstance(length, (int, float)) \
            else {scene_rules.BAND_DEFAULTS[key]}
        if key == "mesh.eta_slope":  # a pending slope fallback (scene_rules._slope_default)
            resolved |= {scene_rules.SLOPE_DEFAULT, scene_rules.SLOPE_FALLBACK}
        value = section.get(name) if isinstance(section, dict) else None
        if isinstance(value, list):  # mesh.sequence, written as a list
            value = tuple(value)
        if isinstance(section, dict) and name in section and value in resolved:
            del section[name]
    return given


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


def read_scene_file(path):
    """The raw table of a TOML scene file; SceneError if it is missing or not TOML."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SceneError(f"scene file not found: {path}") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"scene file {path}: not valid TOML: {e}") from None


def load_scene(path, overrides=()):
    """Read, override and validate a TOML scene file."""
    given = read_scene_file(path)
    return scene_from_dict(apply_overrides(given, overrides), source=str(Path(path)))


def snapshot_fractions(scene):
    """Load fractions t at which output.snapshots asks for XDMF and PNG."""
    snaps = scene.output.snapshots
    if not snaps:
        return []
    r = scene.ramps[0]
    a, b = r.start[0], r.stop[0]
    return [0.0 if a == b else (v - a) / (b - a) for v in snaps]


# the end values a scene without load.ramp applies all at once; they are the ones a path from
# rest can ramp (RAMPABLE), every other key stays what the scene says
END_LOADS = ("force", "moment", "displacement", "rotation_angle")


def implicit_ramps(scene):
    """Ramps from rest (0) to the scene's value of every non-zero end load, for a scene
    without load.ramp: the load path the solver falls back to when Newton cannot take the
    whole load in one step (fem_ribbon.solver.run_load_path)."""
    ramps = []
    for name, e in scene.ends.items():
        for key in END_LOADS:
            value = tuple(float(v) for v in np.atleast_1d(getattr(e, key)))
            if any(value):
                ramps.append(Ramp(f"{name}.{key}", (0.0,) * len(value), value))
    return tuple(ramps)


def path_scene(scene):
    """The scene whose ramps a load path follows: the scene itself if it has ramps, else the
    scene with implicit_ramps (the same scene when it has no end load either)."""
    if scene.ramps:
        return scene
    ramps = implicit_ramps(scene)
    return replace(scene, load=replace(scene.load, ramp=ramps)) if ramps else scene


def ramp_values(scene, t):
    """Values of every ramped parameter at load fraction t in [0, 1]."""
    return {r.parameter: np.asarray(r.start) + t * (np.asarray(r.stop) - np.asarray(r.start))
            for r in scene.ramps}
