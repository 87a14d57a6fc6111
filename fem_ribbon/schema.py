"""The building blocks of the scene schema: a parameter with its default, range, unit and doc,
and the one checker that validates a value against them.

A scene table is a frozen dataclass whose fields are made by `param`; the field's metadata
holds a `Spec`.  `resolve` checks a TOML table against its dataclass (unknown keys, types,
ranges, choices, vectors) and returns the checked values; `plain` turns a table back into
TOML-like dicts and lists; `markdown_rows` writes the rows of the README's key table.
"""
import dataclasses
import math

__all__ = ["SceneError", "Spec", "param", "table", "specs_of", "tables_of", "resolve", "check",
           "plain", "markdown_rows", "fail", "number", "vector", "ramp_value", "scale", "ROOM",
           "UNIT_POWERS"]

SPEC, TABLE = "fem_ribbon.spec", "fem_ribbon.table"  # keys of a field's metadata

# A unit's dimension (a, b): the value in the user's units is the dimensionless one times
# L^a B^b, with L the ribbon length [m] and B the bending stiffness [N m²] (fem_ribbon.units).
UNIT_POWERS = {"-": (0, 0), "rad": (0, 0), "m": (1, 0), "1/m": (-1, 0), "N": (-2, 1),
               "N m": (-1, 1), "N m^2": (0, 1), "Pa": (-4, 1)}


# Derived scales (L, D W or B1, stiffness/L^2, stiffness/L, W/L) must lie in [1/ROOM, ROOM] and
# dimensionless loads (F L^2/stiffness, M L/stiffness, K L, ...) below ROOM: the solve forms
# their squares and products, which must stay finite and non-zero.  Every physical scene is
# decades inside (L from 1e-6 to 1e3 m and D from 1e-12 to 1e9 N m give scales of 1e-30..1e30).
ROOM = 1e150
EPS = 2.0 ** -52  # the spacing of floats at 1


class SceneError(ValueError):
    """A scene that cannot be solved; the message names the parameter and the valid range."""


def fail(key, msg):
    """Raise the SceneError of parameter `key`."""
    raise SceneError(f"scene parameter '{key}': {msg}")


@dataclasses.dataclass(frozen=True)
class Spec:
    """What a scene parameter may hold: its kind, default, range or choices, unit and doc."""
    kind: str         # number, integer, bool, choice, vector, list, table, identifier, profile,
                      # points (a number, or a strictly increasing list of them, in the range)
    default: object
    doc: str
    unit: str = "-"
    low: object = -math.inf   # a number, or the key of a parameter checked before
    high: object = math.inf
    low_open: bool = False
    high_open: bool = False
    choices: tuple = ()       # choice: the values; list: the values its entries may take
    n: int = 0                # vector: its length
    unit_vector: bool = False  # vector: normalized (must be non-zero)
    entries: str = ""         # list: "number" (finite numbers) or "integer" (integers >= 0)
    also: tuple = ()          # strings accepted besides the kind, e.g. "natural"
    optional: bool = False    # None (not set) accepted
    ramp: bool = False        # may be ramped along the load path (load.ramp)
    scale: str = ""           # a scale of the solve, named so in messages: kept in [1/ROOM, ROOM]
    shown_default: str = ""   # the README's default, where the default is derived
    shown_range: str = ""     # the README's range, where a rule sets it

    @property
    def dimension(self):
        """(a, b) of the unit: L^a B^b."""
        return UNIT_POWERS[self.unit]

    @property
    def size(self):
        """Number of components of a rampable value (1 for a scalar)."""
        return self.n or 1


def _kind_of(default):
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "integer"
    if isinstance(default, float):
        return "number"
    if isinstance(default, dict):
        return "table"
    if isinstance(default, tuple) and default and all(isinstance(c, float) for c in default):
        return "vector"
    if isinstance(default, tuple):
        return "list"
    raise TypeError(f"give the kind of a parameter with default {default!r}")


def param(default, doc, unit="-", kind=None, **rules):
    """A dataclass field that is a scene parameter (see Spec for the rules)."""
    if isinstance(default, list):
        default = tuple(default)
    kind = kind or ("choice" if "choices" in rules and not isinstance(default, tuple)
                    else _kind_of(default))
    if kind == "vector":
        rules.setdefault("n", len(default))
    spec = Spec(kind, default, doc, unit, **rules)
    if isinstance(default, dict):
        return dataclasses.field(default_factory=dict, metadata={SPEC: spec})
    return dataclasses.field(default=default, metadata={SPEC: spec})


def table(cls, doc, **defaults):
    """A dataclass field that is a table of parameters (a dataclass made of `param` fields)."""
    return dataclasses.field(default_factory=lambda: cls(**defaults),
                             metadata={TABLE: cls, SPEC: doc, "defaults": defaults})


def specs_of(cls):
    """{name: Spec} of a table's parameters, in order."""
    return {f.name: f.metadata[SPEC] for f in dataclasses.fields(cls) if SPEC in f.metadata
            and TABLE not in f.metadata}


def tables_of(cls):
    """{name: (table class, default overrides)} of the tables of a dataclass, in order."""
    return {f.name: (f.metadata[TABLE], f.metadata["defaults"]) for f in dataclasses.fields(cls)
            if TABLE in f.metadata}


# -- the checker ------------------------------------------------------------------------------

def number(key, value, low=-math.inf, high=math.inf, low_open=False, high_open=False, bound=""):
    """`value` as a float if it is a finite number in the interval, else a SceneError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        fail(key, f"must be a finite number, got {value!r}")
    bad_low = value <= low if low_open else value < low
    bad_high = value >= high if high_open else value > high
    if bad_low or bad_high:
        lo = ("(" if low_open or low == -math.inf else "[") + f"{low:g}"
        hi = f"{high:g}" + (")" if high_open or high == math.inf else "]")
        fail(key, f"must lie in {lo}, {hi}{f' ({bound})' if bound else ''}, got {value!r}")
    return float(value)


def scale(key, value, what):
    """`value`, a positive scale of the solve, if it lies in [1/ROOM, ROOM], else a SceneError."""
    if not 1.0 / ROOM <= value <= ROOM:  # nan fails too
        fail(key, f"{what} = {value:g} must lie in [{1 / ROOM:g}, {ROOM:g}] for the solve "
                  "to stay in floating-point range; change this value (or rescale the units)")
    return value


def _bounds(key, spec, bound_of):
    """(low, high, text) of a spec whose bounds may name other parameters."""
    named = [b for b in (spec.low, spec.high) if isinstance(b, str)]
    if not named:
        return spec.low, spec.high, ""
    lo, hi = (bound_of(b) if isinstance(b, str) else b for b in (spec.low, spec.high))
    name = lambda b: b if isinstance(b, str) else f"{b:g}"
    less = lambda is_open: "<" if is_open else "<="
    return lo, hi, (f"{name(spec.low)} {less(spec.low_open)} {key} "
                    f"{less(spec.high_open)} {name(spec.high)}")


def _check_number(key, spec, value, bound_of):
    lo, hi, text = _bounds(key, spec, bound_of)
    v = number(key, value, lo, hi, spec.low_open, spec.high_open, bound=text)
    return scale(key, v, spec.scale) if spec.scale else v


def _check_points(key, spec, value, bound_of):
    """A number in the range (kept a float), or a non-empty, strictly increasing list of them
    (a tuple of floats)."""
    if not isinstance(value, (list, tuple)):
        return _check_number(key, spec, value, bound_of)
    if not value:
        fail(key, "must be a number or a non-empty list of numbers, got []")
    lo, hi, text = _bounds(key, spec, bound_of)
    v = tuple(number(f"{key}[{j}]", c, lo, hi, spec.low_open, spec.high_open, bound=text)
              for j, c in enumerate(value))
    for j in range(1, len(v)):
        if v[j] <= v[j - 1]:
            fail(key, f"must be strictly increasing, got {key}[{j - 1}] = {v[j - 1]!r} >= "
                      f"{key}[{j}] = {v[j]!r}")
    return v


def _check_integer(key, spec, value, bound_of):
    v = number(key, value, spec.low, spec.high)
    if v != int(v):
        fail(key, f"must be a whole number in [{spec.low:g}, {spec.high:g}], got {value!r}")
    return int(v)


def _check_bool(key, spec, value, bound_of):
    if not isinstance(value, bool):
        fail(key, f"must be true or false, got {value!r}")
    return value


def _check_choice(key, spec, value, bound_of):
    if not isinstance(value, str) or value not in spec.choices:
        fail(key, f"must be one of {', '.join(spec.choices)}, got {value!r}")
    return value


def _check_vector(key, spec, value, bound_of):
    if not isinstance(value, (list, tuple)) or len(value) != spec.n:
        fail(key, f"must be a list of {spec.n} numbers, got {value!r}")
    v = [number(f"{key}[{i}]", c, spec.low, spec.high, spec.low_open, spec.high_open)
         for i, c in enumerate(value)]
    if spec.unit_vector:
        v = _unit(key, v)
    for i, c in enumerate(v if spec.scale else ()):
        scale(f"{key}[{i}]", c, f"{spec.scale}{i + 1}")
    return tuple(v)


def _unit(key, v):
    """`v` normalized, idempotently: a vector that is a unit vector to 2 ulps is kept as it is,
    and any other is scaled by its largest component first (no overflow of the squares, no
    precision lost in subnormal ones), so that its normalized form is a unit vector to 1 ulp,
    which a second normalization keeps (a resolved scene validates to itself)."""
    if abs(math.hypot(*v) - 1.0) <= 2.0 * EPS:
        return v
    largest = max(abs(c) for c in v)
    if largest == 0.0:
        fail(key, "must be a non-zero vector")
    v = [c / largest for c in v]
    norm = math.hypot(*v)
    return [c / norm for c in v]


def _check_list(key, spec, value, bound_of):
    if not isinstance(value, (list, tuple)):
        fail(key, f"must be a list, got {value!r}")
    for j, entry in enumerate(value):
        if spec.choices and (not isinstance(entry, str) or entry not in spec.choices):
            fail(key, f"unknown entry {entry!r}; valid: {', '.join(spec.choices)}")
    if spec.entries == "number":
        return tuple(number(f"{key}[{j}]", v) for j, v in enumerate(value))
    if spec.entries == "integer":
        for j, v in enumerate(value):
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                fail(f"{key}[{j}]", f"must be an integer >= 0, got {v!r}")
        return tuple(value)
    return tuple(value)


def _check_table(key, spec, value, bound_of):
    if not isinstance(value, dict):
        fail(key, f"must be a table: {spec.doc}")
    return dict(value)


def _check_profile(key, spec, value, bound_of):
    from .profile import check_profile  # profile builds on this module's checkers
    return check_profile(key, value)


def _check_identifier(key, spec, value, bound_of):
    if not isinstance(value, str) or not value.replace("_", "").isalnum():
        fail(key, f"must be letters, digits and underscores, e.g. {spec.default!r}")
    return value


def vector(key, value, n):
    """`value` as a tuple of n finite floats, else a SceneError."""
    return _check_vector(key, Spec("vector", (), "", n=n), value, None)


def ramp_value(key, value, n):
    """A ramp's start or stop as a tuple of n finite floats: a list of n numbers, or for a
    scalar parameter (n = 1) a number, or a list of that one number."""
    if n != 1:
        return vector(key, value, n)
    if isinstance(value, (list, tuple)):
        if len(value) != 1 or isinstance(value[0], bool) or not isinstance(value[0], (int, float)):
            fail(key, f"must be a number (or a list of that one number), got {value!r}")
        value = value[0]
    return (number(key, value),)


CHECKS = {"number": _check_number, "integer": _check_integer, "bool": _check_bool,
          "choice": _check_choice, "vector": _check_vector, "list": _check_list,
          "table": _check_table, "identifier": _check_identifier, "profile": _check_profile,
          "points": _check_points}


def check(key, spec, value, bound_of=None):
    """`value` checked against `spec` and converted (floats, ints, tuples), else a SceneError."""
    if value is None and spec.optional:
        return None
    if isinstance(value, str) and value in spec.also:
        return value
    return CHECKS[spec.kind](key, spec, value, bound_of)


def resolve(cls, given, where, bound_of=None, defaults=None):
    """The checked values {name: value} of table `cls` given as the dict `given`."""
    specs = specs_of(cls)
    if not isinstance(given, dict):
        fail(where, f"must be a table of keys ({', '.join(specs)}), got {given!r}")
    for key in given:
        if key not in specs:
            fail(f"{where}.{key}", f"unknown key; valid keys here: {', '.join(sorted(specs))}")
    defaults = defaults or {}
    return {name: check(f"{where}.{name}", spec, given.get(name, defaults.get(name, spec.default)),
                        bound_of)
            for name, spec in specs.items()}


def plain(value):
    """A table (or any value in one) as TOML-like dicts, lists and scalars: what a scene file
    would say (a dataclass with a `plain` method writes itself)."""
    if callable(getattr(value, "plain", None)):
        return value.plain()
    if dataclasses.is_dataclass(value):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    return value


# -- the README table -------------------------------------------------------------------------

def _toml(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'`"{value}"`'
    if isinstance(value, (int, float)):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v).strip("`") for v in value) + "]"
    if isinstance(value, dict):
        return "{}"
    return "none"


def _interval(spec):
    show = lambda b: (b if isinstance(b, str) else str(b) if isinstance(b, int)
                      else f"{b:g}".replace("inf", "∞"))
    lo, hi = show(spec.low), show(spec.high)
    return (("(" if spec.low_open or spec.low == -math.inf else "[") + f"{lo}, {hi}"
            + (")" if spec.high_open or spec.high == math.inf else "]"))


def _range(spec):
    if spec.shown_range:
        text = spec.shown_range
    elif spec.kind in ("number", "integer"):
        text = "any" if (spec.low, spec.high) == (-math.inf, math.inf) else _interval(spec)
        text = text if spec.kind == "number" else f"whole, {text}"
    elif spec.kind == "points":
        text = f"{_interval(spec)}, or a strictly increasing list of such"
    elif spec.kind == "vector":
        text = f"unit {spec.n}-vector" if spec.unit_vector else f"{spec.n} numbers"
        if (spec.low, spec.high) != (-math.inf, math.inf):
            text += f", each in {_interval(spec)}"
    elif spec.kind == "list" and spec.entries:
        text = f"list of {spec.entries}s"
    elif spec.kind in ("choice", "list") and spec.choices:
        text = ", ".join(f"`{c}`" for c in spec.choices)
        text = text if spec.kind == "choice" else f"list of {text}"
    else:
        text = {"bool": "true, false", "list": "list", "table": "table",
                "identifier": "letters, digits, _",
                "profile": "number, or table `[[S, value], ...]`"}[spec.kind]
    if spec.also:
        text += ", or " + ", ".join(f'`"{a}"`' for a in spec.also)
    return text


def markdown_rows(names, cls, defaults=()):
    """Rows `| key | default | range | unit | meaning |` of table `cls`, shared by `names`
    (e.g. start and end), with their default overrides."""
    rows = []
    for key, spec in specs_of(cls).items():
        keys = ", ".join(f"`{n}.{key}`" if n else f"`{key}`" for n in names)
        values = [d.get(key, spec.default) for d in defaults] or [spec.default]
        shown = spec.shown_default or ", ".join(dict.fromkeys(_toml(v) for v in values))
        unit = "" if spec.unit == "-" else spec.unit.replace("^2", "²")
        cells = [keys, shown, _range(spec), unit, spec.doc]
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return rows
