"""The rules of a scene that tie several keys together (each key alone is checked by its Spec).

Each rule takes a Scene whose keys passed their own checks and returns it, with any derived
value filled in (dataclasses.replace); a violated rule raises SceneError naming a key and
saying what to change.  `apply` runs them in order.
"""
import math
from dataclasses import replace

import numpy as np

from .schema import ROOM, fail, number, ramp_value, scale, specs_of
from .scene_tables import NO_ETA_MODELS, RAMPABLE, ROD_MODELS, Closure, End, Ramp, ResolvedDefaults

__all__ = ["apply", "held_taut", "CLOSED_END", "BAND_DEFAULTS", "band_default",
           "is_closed_band"]

# A ribbon.bending_modulus given beside youngs_modulus and thickness must agree with the D they
# give to this relative tolerance (a resolved scene written with 12 or more digits does)
D_AGREES = 1e-12
# the helical start of an annulus: its omega2 must be kappa_g to this relative tolerance
HELIX_GEODESIC = 1e-9

def _ratio(key, values, scale, what):
    """Refuse `values` (numbers) whose largest magnitude over `scale` exceeds ROOM."""
    r = max((abs(v) for v in values), default=0.0) / scale
    if not r <= ROOM:
        fail(key, f"{what} = {r:g} must be at most {ROOM:g}; reduce this value")


LAB_AXES = "[1, 0, 0], [0, 1, 0] or [0, 0, 1] (either sign)"


def _check_slide(name, e):
    """A slide axis that is a lab axis (or zero), on a held end."""
    a = e.slide_axis
    if not any(a):
        return
    nonzero = [c for c in a if c != 0.0]
    if len(nonzero) != 1 or abs(nonzero[0]) != 1.0:
        fail(f"{name}.slide_axis", f"must be a lab axis, {LAB_AXES}, or [0, 0, 0] (no "
                                   f"sliding), got {list(a)!r}")
    if e.type == "free":
        fail(f"{name}.slide_axis", f"only a held end slides (a free end moves in every "
                                   f"direction): set {name}.type to 'pinned' or 'clamped', or "
                                   "slide_axis to [0, 0, 0]")


def _off_slide(e, value):
    """The components of a vector off the slide axis of end e (all of them if it does not slide)."""
    return [c for i, c in enumerate(value) if i != e.slide_index]


def _check_slide_values(name, e, key, value, where=None):
    """A force on a held end only along its slide axis; no displacement along that axis."""
    where = where or f"{name}.{key}"
    if key == "force" and e.type != "free" and any(_off_slide(e, value)):
        fail(where, f"a {e.type} end ({name}.type) takes its reaction; a dead force goes on a "
                    "free end, or along the slide_axis of a held end that slides "
                    f"({name}.slide_axis = {list(e.slide_axis)!r}), got {list(value)!r}")
    if key == "displacement" and e.slide_index is not None and value[e.slide_index] != 0.0:
        fail(where, f"the end slides along {name}.slide_axis = {list(e.slide_axis)!r}, so its "
                    "position along that axis is free, not prescribed: that component must be "
                    f"0, got {list(value)!r}")


def _check_ends(s):
    """Loads go on free ends (a force also along a held end's slide axis), prescribed motions
    on held ones; eta's boundary value resolved."""
    ends = {}
    for name, e in s.ends.items():
        supported = e.type != "free"
        _check_slide(name, e)
        _check_slide_values(name, e, "force", e.force)
        _check_slide_values(name, e, "displacement", e.displacement)
        if supported and any(e.moment):
            fail(f"{name}.moment", f"a {e.type} end ({name}.type) takes its reaction; "
                                   "moments go on a free end")
        for key, moved in (("displacement", any(e.displacement)),
                           ("rotation_angle", e.rotation_angle != 0.0)):
            if not supported and moved:
                fail(f"{name}.{key}", f"a free end ({name}.type) cannot have a prescribed "
                                      "displacement or rotation; clamp or pin it")
        eta = e.eta
        # the angle formulation (mesh.eta_variable) holds theta(0) of a closed band: the gauge
        # of its slide along itself (theta winds, so every value is met)
        phase = s.has_angle and name == "start"
        if s.closure.closed and eta not in (None, "natural") and not phase:
            fail(f"{name}.eta", "a closed ribbon has no end edge: eta is continuous across the seam")
        if eta is None:
            # a held end edge is straight, so it is a generatrix: eta = 0 (Wunderlich).  Sadowsky's
            # energy has no eta', so eta is algebraic there and takes no boundary condition.
            wunderlich_edge = supported and s.model == "wunderlich" and not s.closure.closed
            eta = 0.0 if wunderlich_edge else "natural"
        ends[name] = replace(e, eta=eta)
    return replace(s, **ends)


def _check_ribbon(s):
    """D resolved (from Y and h, or 1); W inside (0, L); kappa_g W / 2 < 1; the corrected
    Sadowsky model on naturally flat rectangular ribbons only."""
    r = s.ribbon
    D = r.bending_modulus
    Y, h = r.youngs_modulus, r.thickness
    if D is not None and (Y is None) != (h is None):
        fail("ribbon.bending_modulus", "give either bending_modulus or youngs_modulus+thickness")
    if (Y, h) != (None, None):
        for key, other in (("youngs_modulus", "thickness"), ("thickness", "youngs_modulus")):
            if getattr(r, key) is None:
                fail(f"ribbon.{key}", f"needed with ribbon.{other} (D = Y h^3 / (12 (1 - "
                                      "nu^2))); give both, or ribbon.bending_modulus alone")
        derived = scale("ribbon.thickness", Y * h * h * h / (12.0 * (1.0 - r.poisson_ratio ** 2)),
                        f"with ribbon.youngs_modulus = {Y:g}, D = Y h^3 / (12 (1 - nu^2))")
        # a resolved scene writes the D that Y and h give beside them: that one is accepted
        if D is not None and not math.isclose(D, derived, rel_tol=D_AGREES, abs_tol=0.0):
            fail("ribbon.bending_modulus", "give either bending_modulus or youngs_modulus+"
                 f"thickness (or the D they give, Y h^3 / (12 (1 - nu^2)) = {derived!r}), "
                 f"got {D!r}")
        D = derived
    elif D is None:
        D = 1.0
    r = replace(r, bending_modulus=D)
    if s.is_ribbon:
        _width("ribbon.width", r.width, r)
        if not isinstance(r.geodesic_curvature, tuple) and s.edge_offsets() == (r.width / 2,) * 2:
            if abs(r.geodesic_curvature) * r.width / 2.0 >= 1.0:
                fail("ribbon.geodesic_curvature", "|kappa_g| W / 2 must be < 1 (inner edge "
                     f"radius > 0), got {abs(r.geodesic_curvature) * r.width / 2:g}")
        _check_edges(replace(s, ribbon=r))
    if s.model == "sadowsky_corrected":
        # the corrected energy is derived for naturally flat, rectangular ribbons
        if not s.is_rectangular:
            fail("ribbon.geodesic_curvature", "model 'sadowsky_corrected' is for rectangular "
                 f"ribbons: must be 0 with no edge offsets, got {r.geodesic_curvature!r}")
        if any(r.natural_curvature):
            fail("ribbon.natural_curvature", "model 'sadowsky_corrected' is for naturally flat "
                 f"ribbons: must be [0, 0, 0], got {list(r.natural_curvature)!r}")
    return replace(s, ribbon=r)


def _piece_minima(f, pts):
    """min over [pts[0], pts[-1]] of f, a quadratic on each [pts[i], pts[i+1]]: at the ends or
    at the vertex of each piece (from three samples)."""
    a, b = pts[:-1], pts[1:]
    fa, fm, fb = f(a), f(0.5 * (a + b)), f(b)
    curv = fa - 2.0 * fm + fb  # 2 × the quadratic's coefficient × (h/2)²
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(curv > 0.0, 0.5 * (a + b) + 0.25 * (b - a) * (fa - fb) / curv, a)
    x = np.clip(x, a, b)
    S = np.concatenate([pts, x])
    values = f(S)
    i = int(np.argmin(values))
    return float(values[i]), float(S[i])


def _check_edges(s):
    """Tables cover [0, L]; the width w+ + w- > 0 and each edge inside its radius of curvature,
    1 − kappa_g w+ > 0 and 1 + kappa_g w- > 0 (eq:logArgumentPositive1 at eta = eta' = 0, and the
    edge circles of eq:Bounds real), at every S: checked where these piecewise-quadratic
    functions of S take their minima."""
    from .profile import break_points, check_cover, values
    r, L = s.ribbon, s.length
    keys = {"geodesic_curvature": r.geodesic_curvature, "edge_offset_plus": r.edge_offset_plus,
            "edge_offset_minus": r.edge_offset_minus}
    for name, p in keys.items():
        check_cover(f"ribbon.{name}", p, L)
    kg = r.geodesic_curvature
    wp, wm = s.edge_offsets()
    pts = break_points(kg, wp, wm, length=L)
    width, S = _piece_minima(lambda x: values(wp, x) + values(wm, x), pts)
    if not width > 0.0:
        fail("ribbon.edge_offset_plus", f"the width w+ + w- must be > 0 at every S, got {width:g} "
             f"at S = {S:g} (with ribbon.edge_offset_minus)")
    for name, sign, w in (("edge_offset_plus", 1.0, wp), ("edge_offset_minus", -1.0, wm)):
        gap, S = _piece_minima(lambda x: 1.0 - sign * values(kg, x) * values(w, x), pts)
        if not gap > 0.0:
            fail("ribbon.geodesic_curvature", f"the {'+' if sign > 0 else '−'} edge must lie "
                 f"inside its centre of curvature: 1 {'−' if sign > 0 else '+'} kappa_g w"
                 f"{'+' if sign > 0 else '-'} must be > 0 at every S (|kappa_g| w < 1 for an "
                 f"inner edge, |kappa_g| W / 2 < 1 for w± = W/2), got {gap:g} at S = {S:g} "
                 f"(ribbon.{name})")
    if s.is_general_ribbon and (r.edge_offset_plus, r.edge_offset_minus) != (None, None):
        for i, ramp in enumerate(s.ramps):
            name = ramp.get("parameter") if isinstance(ramp, dict) else ramp.parameter
            if name == "ribbon.width":
                given = "edge_offset_plus" if r.edge_offset_plus is not None else "edge_offset_minus"
                fail(f"ribbon.{given}", f"with edge offsets, W is only the stiffness scale: "
                     f"load.ramp[{i}] cannot ramp ribbon.width; ramp a ribbon without "
                     "ribbon.edge_offset_plus and edge_offset_minus")


def _width(key, W, r):
    """A width W in (0, L) whose W/L and D W are in floating-point range, else a SceneError."""
    if not 0.0 < W < r.length:
        fail(key, f"must lie in (0, {r.length:g}) (0 < W < ribbon.length), got {W!r}")
    scale(key, W / r.length, "W / L")
    scale(key, r.bending_modulus * W, "the stiffness D W")


# The end of a closed ribbon: nothing held, nothing loaded, no eta (the closure sets it).
CLOSED_END = End(eta="natural")


def _check_closure(s, end_given):
    """A closed ribbon: the start clamped, no [end] table (or one that only repeats the end the
    closure implies, CLOSED_END, as a resolved scene writes it); its linking number observed."""
    c = s.closure
    if not c.closed:
        if c.twist != 0.0:
            fail("closure.twist", "twists the closure of a closed rod: needs closure.closed = "
                                  f"true, got closure.closed = false and twist = {c.twist!r}")
        return s
    if c.twist != 0.0 and s.model != "rod":
        fail("closure.twist", f"must be 0 for model = {s.model!r}: a ribbon's surface closes "
             "only after whole half-turns (closure.half_turns); a continuous closure twist "
             f"is for model = 'rod', got {c.twist!r}")
    if s.start.type != "clamped":
        fail("start.type", "a closed ribbon (closure.closed = true) needs start.type = "
                           "'clamped': it fixes the rigid motion")
    for name in ("start", "end"):
        if any(s.ends[name].slide_axis):
            fail(f"{name}.slide_axis", "a closed ribbon's ends (closure.closed = true) are "
                 "joined by the closure, and "
                 "its clamped start fixes the rigid motion: neither end slides; set it to "
                 "[0, 0, 0]")
    other = [f"end.{k}" for k in end_given if getattr(s.end, k) != getattr(CLOSED_END, k)]
    if s.end.type != CLOSED_END.type or other:
        fail("end.type", "a closed ribbon's end is set by the closure (closure.closed = true): "
                         "leave the [end] table out (it may only repeat that end, free, unmoved, "
                         "unloaded, eta natural, as a resolved scene writes it); here "
                         f"{', '.join(other or ['end.type'])} differ")
    s = replace(s, end=CLOSED_END)
    if "linking" in s.output.observables:
        return s
    return replace(s, output=replace(s.output, observables=s.output.observables + ("linking",)))


# The dependent defaults of a closed band with one half-turn (_band_defaults), as in
# fem_ribbon/scenes/mobius_band.toml: the Ritz start of Sadowsky's band, relaxed, its frame
# rotation charged by the strain penalty, and (Wunderlich only) the descent kept inside the
# edges by the bounded slope on a mesh graded at the flat point S = L/2, where the Ritz start
# puts it (HALF_LENGTH: the value is ribbon.length / 2).  Measured without the slope and the
# penalty, the relaxation fails in any units; the bounded slope graded there converges at
# order 4 where tanh on a uniform mesh converges at order 2 (benchmarks/results/mobius_speed.md).
# The start is relaxed on BAND_COARSE elements and carried to mesh.elements by Newton
# (mesh.sequence) when there are more: the relaxation's many solves are cheap there.
HALF_LENGTH, BAND_COARSE = "ribbon.length / 2", 32
BAND_DEFAULTS = {"initial.shape": "mobius", "initial.relax": True, "mesh.eta_slope": "bounded",
                 "mesh.slope_bound": 0.999999, "mesh.refine_at": HALF_LENGTH,
                 "mesh.grading": 2.0, "mesh.sequence": (BAND_COARSE,),
                 "mesh.strain_penalty": 10.0}
# the keys of the slope's route: Wunderlich's at degree <= 2, with the bounded slope only
SLOPE_ROUTE = ("mesh.eta_slope", "mesh.slope_bound", "mesh.refine_at", "mesh.grading",
               "mesh.sequence")
_WHY = {"initial.shape": "the default straight start, which the closure holds end to end, "
                         "is no band Newton can bend round: the Ritz approximation of Sadowsky's "
                         "band is",
        "initial.relax": "that start is no equilibrium: it is relaxed by viscous descent",
        "mesh.eta_slope": "the descent crosses states where the striction line would reach an "
                          "edge: the bounded slope keeps it inside",
        "mesh.slope_bound": "the box binds only at the flat point, where |eta' W| -> 2",
        "mesh.refine_at": "the Ritz start puts the flat point at S = L/2",
        "mesh.grading": "the mesh is graded towards the flat point, where the energy "
                        "concentrates",
        "mesh.sequence": f"the start is relaxed on {BAND_COARSE} elements, where each descent "
                         "step is cheap, and carried to mesh.elements by Newton",
        "mesh.strain_penalty": "the descent turns the frame inside elements, which the DG "
                               "strains do not see: the penalty charges it"}


def band_default(key, length):
    """The dependent default of `key` (BAND_DEFAULTS) for a band of this ribbon.length."""
    value = BAND_DEFAULTS[key]
    return 0.5 * length if value == HALF_LENGTH else value


def _has_band_sequence(s, given):
    """Whether the band's start is sequenced: relaxed, on more than BAND_COARSE elements."""
    relax = s.initial.relax if "initial.relax" in given else BAND_DEFAULTS["initial.relax"]
    return relax and s.mesh.elements > BAND_COARSE


def is_closed_band(s):
    """Whether `s` is a closed, naturally flat rectangular ribbon with one half-turn: the band
    a straight start cannot reach, and the one band with a start of its own (initial.shape =
    'mobius').  Other closed ribbons get no dependent default: even half-turns and rods close
    from a helical start (tests/hard_cases/ring_*), and no start exists yet for 3 or more."""
    c = s.closure
    return (c.closed and c.half_turns == 1 and s.is_rectangular
            and not any(s.ribbon.natural_curvature))


def _band_defaults(s, given):
    """The start keys of a closed band (is_closed_band) that the user did not set (`given`:
    the dotted keys of the scene file): BAND_DEFAULTS, the shape when unset and the others
    when the start is the Ritz band, the slope's route (SLOPE_ROUTE) for Wunderlich only;
    recorded with the reason as s.resolved_defaults.  A key the user set is never changed."""
    if not is_closed_band(s):
        return s
    keys = [k for k in BAND_DEFAULTS if k not in given]
    if "initial.shape" not in keys and s.initial.shape != "mobius":
        return s  # the user's own start: its keys are the user's too
    if (s.model != "wunderlich" or s.mesh.degree > 2
            or ("mesh.eta_slope" in given and s.mesh.eta_slope != "bounded")):
        # the bounded slope is Wunderlich's, and it holds |eta' W| < 2 inside an element only
        # up to degree 2 (_check_mesh); the user's own slope keeps its mesh too
        keys = [k for k in keys if k not in SLOPE_ROUTE]
    if s.mesh.end_grading != 1.0:  # a grading towards the ends excludes one at refine_at
        keys = [k for k in keys if k not in ("mesh.refine_at", "mesh.grading")]
    if not _has_band_sequence(s, given):
        keys = [k for k in keys if k != "mesh.sequence"]
    if not keys:
        return s
    tables = {}
    for key in keys:
        table, name = key.split(".")
        tables.setdefault(table, {})[name] = band_default(key, s.ribbon.length)
    s = replace(s, **{t: replace(getattr(s, t), **v) for t, v in tables.items()})
    values = ", ".join(f"{k} = {band_default(k, s.ribbon.length)!r}".replace("True", "true")
                       for k in keys)
    reason = (f"a closed band with one half-turn (closure.closed, closure.half_turns = 1) on a "
              f"naturally flat rectangular ribbon: {values} (unset in the scene; as in "
              "fem_ribbon/scenes/mobius_band.toml): " + "; ".join(_WHY[k] for k in keys))
    return replace(s, resolved_defaults=ResolvedDefaults(tuple(keys), reason))


# The slope of a rectangular Wunderlich ribbon at degree <= 2 whose scene leaves mesh.eta_slope
# unset (_slope_default): eta' itself ("direct"), the more accurate discretisation where
# |eta' W| nears 2, and "bounded" (SLOPE_FALLBACK) when the striction line stops the direct
# path (fem_ribbon.simulation re-solves from the scene's start): a Newton step or the descent
# off a saddle can cross the line, where the direct energy is infinite, and the box of
# "bounded" keeps every iterate off it.  "bounded" rather than "tanh": at degree 2 its u is
# eta' W / 2 itself (the direct discretisation wherever the box is not active), where tanh's
# collocated slope converges at second order only (benchmarks/results/eta_slope_default.json,
# mobius_speed.md)
SLOPE_DEFAULT, SLOPE_FALLBACK = "direct", "bounded"
SLOPE_WHY = ("mesh.eta_slope = 'direct' (unset in the scene; a rectangular Wunderlich ribbon "
             "at mesh.degree <= 2), and 'bounded' if the striction line stops the path: the box "
             "|eta' W| <= 2 mesh.slope_bound keeps the line off the edges at every Newton "
             "iterate and along the descent off a saddle, where the direct energy is infinite; "
             "set mesh.eta_slope to keep one")


def _slope_default(s, given):
    """The pending slope fallback of a rectangular Wunderlich ribbon at degree <= 2 whose
    mesh.eta_slope the user did not set (`given`): the key recorded in s.resolved_defaults
    (joined to a band's) with SLOPE_WHY, its value SLOPE_DEFAULT (has_slope_fallback reads it).
    Above degree 2 the strategies are refused (_check_mesh): 'direct' stays, unrecorded."""
    if ("mesh.eta_slope" in given or s.model != "wunderlich" or not s.is_rectangular
            or s.mesh.degree > 2 or s.mesh.eta_slope != SLOPE_DEFAULT):
        return s
    old = s.resolved_defaults
    keys = (old.keys if old else ()) + ("mesh.eta_slope",)
    reason = (old.reason + "; " if old else "") + SLOPE_WHY
    return replace(s, resolved_defaults=ResolvedDefaults(keys, reason))


def has_slope_fallback(s):
    """Whether `s` is solved again with SLOPE_FALLBACK when the striction line stops its path."""
    return (s.resolved_defaults is not None and "mesh.eta_slope" in s.resolved_defaults.keys
            and s.mesh.eta_slope == SLOPE_DEFAULT)


def slope_fallback_scene(s, why):
    """`s` with mesh.eta_slope = SLOPE_FALLBACK, its record saying why (`why`: the stop)."""
    reason = s.resolved_defaults.reason.replace(
        SLOPE_WHY, f"mesh.eta_slope = '{SLOPE_FALLBACK}' (unset in the scene; a rectangular "
        f"Wunderlich ribbon at mesh.degree <= 2): with 'direct' {why}; the box |eta' W| <= 2 "
        "mesh.slope_bound keeps the striction line off the edges at every Newton iterate: "
        "solved again from the scene's start")
    return replace(s, mesh=replace(s.mesh, eta_slope=SLOPE_FALLBACK),
                   resolved_defaults=ResolvedDefaults(s.resolved_defaults.keys, reason))


def _check_supports(s):
    """The rigid motion is fixed; models without eta hold no eta at their ends."""
    types = (s.start.type, s.end.type)
    if not s.closure.closed and types == ("free", "free"):
        fail("start.type", "both ends free: the rigid motion is undetermined; clamp or pin one end")
    if not s.closure.closed and "pinned" in types and "free" in types:
        # a rod pinned at one end and free at the other can spin about the pin axis
        fail("end.type", "pinned + free leaves a rigid rotation about the pin; clamp one end")
    axes = [(n, e.slide_index) for n, e in s.ends.items() if e.type != "free"]
    sliding = [i for _, i in axes if i is not None]
    if sliding and (len(axes) == 1 or sliding.count(sliding[0]) == 2):
        # nothing holds the position along that axis: a rigid translation
        name = [n for n, i in axes if i is not None][-1]
        fail(f"{name}.slide_axis", "no held end keeps the position along "
             f"e_{'xyz'[sliding[0]]}: the rigid translation along it is undetermined; hold "
             "one end there (slide_axis = [0, 0, 0]) or slide the ends along different axes")
    if s.model not in NO_ETA_MODELS:
        return s
    for name, e in s.ends.items():
        if e.eta not in ("natural", 0.0):
            fail(f"{name}.eta", f"the {s.model} model has no eta")
    if s.model in ROD_MODELS:
        return s  # 0 is accepted, and kept
    return replace(s, start=replace(s.start, eta="natural"), end=replace(s.end, eta="natural"))


def _check_ramps(s):
    """Each load.ramp entry: a rampable parameter of this scene, numbers of its size."""
    ramps = []
    for i, r in enumerate(s.load.ramp):
        key = f"load.ramp[{i}]"
        if not isinstance(r, dict) or set(r) != {"parameter", "start", "stop"}:
            fail(key, "must be a table with exactly: parameter, start, stop")
        p = r["parameter"]
        if not isinstance(p, str) or p not in RAMPABLE:
            fail(f"{key}.parameter", f"must be one of {', '.join(RAMPABLE)}, got {p!r}")
        _check_ramp_target(s, f"{key}.parameter", p)
        values = [ramp_value(f"{key}.{k}", r[k], RAMPABLE[p]) for k in ("start", "stop")]
        section, kind = p.split(".")
        for k, v in zip(("start", "stop"), values):
            if p == "ribbon.width":
                _width(f"{key}.{k}", v[0], s.ribbon)
            if p == "closure.twist":
                spec = specs_of(Closure)["twist"]
                number(f"{key}.{k}", v[0], spec.low, spec.high)
            if section in ("start", "end") and kind in ("force", "displacement"):
                # a force ramp on a held end: like its value, along its slide axis only
                _check_slide_values(section, s.ends[section], kind, v, f"{key}.{k}")
        ramps.append(Ramp(p, *values))
    return replace(s, load=replace(s.load, ramp=tuple(ramps)))


def _check_ramp_target(s, key, p):
    """A ramped parameter that this scene has and may change along the path."""
    section, kind = p.split(".")
    if section == "end" and s.closure.closed:
        fail(key, f"{p}: a closed ribbon (closure.closed = true) has no end to load or move")
    if section == "closure" and (s.model != "rod" or not s.closure.closed):
        fail(key, f"{p} turns the closure of a closed rod (model = 'rod', closure.closed = "
                  f"true); here model = {s.model!r}, closure.closed = {s.closure.closed}")
    if section in ("ribbon", "rod") and (section == "rod") != (s.model in ROD_MODELS):
        fail(key, f"{p} is not a parameter of model = {s.model!r}")
    if s.model == "sadowsky_corrected" and (kind == "eta" or p == "ribbon.natural_curvature"):
        fail(key, f"{p}: model 'sadowsky_corrected' has no eta and no natural curvature")
    if section not in ("start", "end"):
        return
    e = s.ends[section]
    if kind == "moment" and e.type != "free":
        fail(key, f"{p} needs a free end, '{section}' is {e.type}")
    if kind == "force" and e.type != "free" and e.slide_index is None:
        fail(key, f"{p} needs a free end, or a held end that slides ({section}.slide_axis); "
                  f"'{section}' is {e.type} and does not slide")
    if kind in ("displacement", "rotation_angle") and e.type == "free":
        fail(key, f"{p} needs a clamped or pinned end, '{section}' is free")
    if kind == "eta" and e.eta == "natural":
        fail(key, f"{p}: set {section}.eta to a value to ramp it")
    if kind == "rotation_angle" and e.type == "pinned":
        fail(key, f"{p}: a pinned end turns freely; clamp it to prescribe a rotation")


def _stiffness(s):
    """D W (ribbon) or B1 (rod) [N m^2]: the stiffness the loads are measured by."""
    return (s.rod.bending_stiffness[0] if s.model in ROD_MODELS
            else s.ribbon.bending_modulus * s.ribbon.width)


def _check_scales(s):
    """The force and moment scales, and the dimensionless loads, natural strains and ramped
    values: F L^2/stiffness, M L/stiffness, u/L, K L."""
    L, B = s.length, _stiffness(s)
    label = "B1" if s.model in ROD_MODELS else "D W"
    scale("ribbon.length", B / L / L, f"the force scale {label} / L^2")
    scale("ribbon.length", B / L, f"the moment scale {label} / L")
    scales = {"displacement": (L, "|u| / L"), "force": (B / L / L, "|F| L^2 / stiffness"),
              "moment": (B / L, "|M| L / stiffness"), "natural_curvature": (1.0 / L, "|K^r| L"),
              "natural_strains": (1.0 / L, "|omega^r| L")}
    for name, e in s.ends.items():
        for key in ("displacement", "force", "moment"):
            _ratio(f"{name}.{key}", getattr(e, key), *scales[key])
    _ratio("ribbon.natural_curvature", s.ribbon.natural_curvature, *scales["natural_curvature"])
    _ratio("rod.natural_strains", s.rod.natural_strains, *scales["natural_strains"])
    for i, r in enumerate(s.ramps):
        kind = r.parameter.split(".")[1]
        for key in ("start", "stop"):
            if kind in scales:
                _ratio(f"load.ramp[{i}].{key}", getattr(r, key), *scales[kind])
    return s


# |kappa_g| W up to which the angle formulation's I = W stands for eq:Bounds' V+ − V-: they
# differ by the relative (1 + eta²)(kappa_g W)²/8, 0.5% at eta = 0 and this bound
ANGLE_MAX_KAPPA_G_WIDTH = 0.2


def _check_angle(s):
    """mesh.eta_variable = 'angle' only where it is derived: Sadowsky's limit, naturally flat,
    a constant kappa_g of a narrow annulus (or 0); a held end eta is held as theta, not ramped."""
    r = s.ribbon
    if s.model != "sadowsky":
        fail("mesh.eta_variable", f"'angle' is Sadowsky's limit written on the generatrix "
             f"angle: needs model = 'sadowsky', got {s.model!r}")
    if s.is_general_ribbon:
        fail("mesh.eta_variable", "'angle' needs a constant ribbon.geodesic_curvature and no "
             "edge offsets (the narrow limit of eq:Bounds)")
    if abs(r.geodesic_curvature) * r.width > ANGLE_MAX_KAPPA_G_WIDTH:
        fail("mesh.eta_variable", f"'angle' takes V+ − V- = W, the narrow limit of eq:Bounds: "
             f"needs |kappa_g| W <= {ANGLE_MAX_KAPPA_G_WIDTH}, got "
             f"{abs(r.geodesic_curvature) * r.width:g} (ribbon.width, ribbon.geodesic_curvature)")
    for i, ramp in enumerate(s.ramps):
        if ramp.parameter not in ("ribbon.geodesic_curvature", "ribbon.width"):
            continue
        for key in ("start", "stop"):
            v = getattr(ramp, key)[0]
            kw = abs(v * (r.width if ramp.parameter.endswith("curvature")
                          else r.geodesic_curvature))
            if kw > ANGLE_MAX_KAPPA_G_WIDTH:
                fail(f"load.ramp[{i}].{key}", "mesh.eta_variable = 'angle' needs |kappa_g| W "
                     f"<= {ANGLE_MAX_KAPPA_G_WIDTH} over the path, got {kw:g}")
    if any(r.natural_curvature):
        fail("ribbon.natural_curvature", "mesh.eta_variable = 'angle' is for naturally flat "
             f"ribbons: must be [0, 0, 0], got {list(r.natural_curvature)!r}")
    for i, ramp in enumerate(s.ramps):
        if ramp.parameter in ("start.eta", "end.eta"):
            fail(f"load.ramp[{i}].parameter", "mesh.eta_variable = 'angle' holds an end's "
                 f"theta = arctan(eta) at its scene value: {ramp.parameter} cannot be ramped")


def _check_mesh(s):
    """The strain penalty in range; the slope strategies only where they are derived."""
    _ratio("mesh.strain_penalty", [s.mesh.strain_penalty], 1.0, "beta / stiffness")
    m = s.mesh
    if m.eta_slope != "direct" and (s.model != "wunderlich" or not s.is_rectangular):
        fail("mesh.eta_slope", f"{m.eta_slope!r} is for rectangular Wunderlich ribbons: "
                               "ribbon.geodesic_curvature = 0 and no edge offsets")
    if m.eta_slope != "direct" and m.degree > 2:
        # the slope is collocated at k points, eta' is P_{k-1}: for k = 2 eta' is linear
        # between two values inside (-2/W, 2/W), for k >= 3 it can leave that range between
        # them, where the energy (which sees the collocated slope) misses the striction line
        # on the ribbon: a Möbius band then drops below the P2 limit (benchmarks/results/mobius_p3.md)
        fail("mesh.eta_slope", f"{m.eta_slope!r} needs mesh.degree <= 2 (got {m.degree}): at "
                               "higher degree eta' can cross |eta' W| = 2 between the "
                               "collocation points unseen; use mesh.degree = 2 or 'direct'")
    if m.eta_variable == "angle":
        _check_angle(s)
    if m.end_grading != 1.0 and m.refine_at is not None and m.grading != 1.0:
        fail("mesh.end_grading", "grades towards the ends: not with a grading towards "
                                 "mesh.refine_at (set one of mesh.grading, mesh.end_grading to 1)")
    centres = 1 if isinstance(m.refine_at, float) else len(m.refine_at or ())
    if m.grading != 1.0 and m.elements <= centres:
        fail("mesh.refine_at", f"grades towards {centres} points: needs mesh.elements > "
                               f"{centres} (one element at least between two of 0, the points "
                               f"and ribbon.length), got mesh.elements = {m.elements}")
    _check_sequence(s)
    return s


def _check_sequence(s):
    """mesh.sequence: increasing element counts >= 2 below mesh.elements, for a relaxed start."""
    seq = s.mesh.sequence
    if not seq:
        return
    counts = list(seq) + [s.mesh.elements]
    if seq[0] < 2 or any(b <= a for a, b in zip(counts, counts[1:])):
        fail("mesh.sequence", f"must be increasing element counts >= 2, each below "
                              f"mesh.elements = {s.mesh.elements}, got {list(seq)}; with "
                              "fewer elements, lower its counts or set mesh.sequence = [] (the "
                              "start relaxed on mesh.elements itself)")
    if not s.initial.relax:
        fail("mesh.sequence", "carries a relaxed start up to mesh.elements: it needs "
                              "initial.relax = true")


def _check_initial(s):
    """The starting shape fits the scene; helix strains in range."""
    i, kg = s.initial, (0.0 if s.is_straight else 1.0)
    if i.shape == "mobius" and (s.model in ROD_MODELS or not s.closure.closed
                                or s.closure.half_turns != 1 or kg != 0.0):
        fail("initial.shape", "'mobius' is the start of a closed (closure.closed = true), straight "
             "ribbon with closure.half_turns = 1")
    _ratio("initial.helix_strains", i.helix_strains, 1.0 / s.length, "|omega| L")
    if i.shape == "helix" and not any(i.helix_strains):
        fail("initial.helix_strains", "a helix needs non-zero strains")
    if i.shape == "helix" and s.model not in ROD_MODELS and kg != 0.0:
        # an annulus (a number kappa_g) starts on a helix of its own geodesic curvature: with
        # omega3 = 0, a cone's circle (demos/annulus); a table has no constant strains to give
        k = s.ribbon.geodesic_curvature
        if isinstance(k, tuple) or s.is_general_ribbon:
            fail("initial.shape", "a helical start needs a straight reference or an annulus "
                 "(geodesic_curvature a number, no edge offsets)")
        if not math.isclose(i.helix_strains[1], k, rel_tol=HELIX_GEODESIC, abs_tol=0.0):
            fail("initial.helix_strains", "omega2 (the second) must be the annulus's "
                 f"ribbon.geodesic_curvature = {k!r} (the geodesic constraint), got "
                 f"{i.helix_strains[1]!r}")
    if s.model == "sadowsky_corrected" and i.eta != 0.0:
        fail("initial.eta", f"model 'sadowsky_corrected' has no eta, got {i.eta!r}")
    return s


def _check_output(s):
    """PETSc options of our kinds; snapshots on the path of the scalar ramp; plots are pairs."""
    for k, v in s.solver.options.items():
        key = f"solver.options.{k}"
        if not str(k).split("_")[0] in ("snes", "ksp", "pc", "mat"):
            fail(key, "PETSc options here start with snes_, ksp_, pc_ or mat_")
        if isinstance(v, (str, bool)):
            continue
        if not isinstance(v, (int, float)):
            fail(key, f"must be a string, a number or true/false, got {v!r}")
        number(key, v)
    o = s.output
    if o.snapshots:
        if len(s.ramps) == 0 or len(s.ramps[0].start) != 1:
            fail("output.snapshots", "needs a scalar ramp: the values are of load.ramp[0].parameter")
        lo, hi = sorted((s.ramps[0].start[0], s.ramps[0].stop[0]))
        for v in o.snapshots:
            if not lo <= v <= hi:
                fail("output.snapshots", f"{v:g} is not on the path of load.ramp[0]: keep it "
                                         f"between its start and stop, [{lo:g}, {hi:g}]")
    for pair in o.plots:
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(k, str) for k in pair)):
            fail("output.plots", f"each plot is [x, y] with two observable names, got {pair!r}")
    return replace(s, output=replace(o, plots=tuple(tuple(p) for p in o.plots)))


def held_taut(s, tol=1e-12):
    """Whether a load step holds the two ends exactly L apart: the centre-line is then the
    straight chord and its axial tension is undetermined (no compliance takes it), a null pivot
    of every Newton matrix there."""
    held = [n for n, e in s.ends.items() if e.type != "free"]
    if s.closure.closed or (s.is_ribbon and s.ribbon.geodesic_curvature != 0.0) or len(held) < 2:
        return False
    from .scene import ramp_values
    for t in np.linspace(0.0, 1.0, (s.load.steps if s.ramps else 1) + 1)[1:]:
        reach = np.linalg.norm(_held_chord(s, ramp_values(s, t)))
        if abs(reach - s.length) <= tol * s.length:
            return True
    return False


def _held_chord(s, values):
    """The shortest chord between two held ends under ramp values `values`: the prescribed
    end-to-end vector without its components along slide axes (there the position is free,
    so the ends can come as close as the other components allow)."""
    disp = {n: np.asarray(values.get(f"{n}.displacement", e.displacement), float)
            for n, e in s.ends.items()}
    chord = np.array([s.length, 0.0, 0.0]) + disp["end"] - disp["start"]
    for e in s.ends.values():
        if e.slide_index is not None:
            chord[e.slide_index] = 0.0
    return chord


def _check_reach(s, tol=1e-12):
    """Refuse end positions no inextensible ribbon reaches, at every load step of the path.

    Held ends farther apart than L: no configuration at all.  Exactly L apart: the centre-line
    is the straight chord, so a clamped end must point along it, and a developable ribbon
    (sadowsky, wunderlich) cannot twist about it: omega1 = 0 forces omega3 = eta omega1 = 0.
    Either is a scene without an equilibrium, which Newton would only fail to find.
    """
    held = [n for n, e in s.ends.items() if e.type != "free"]
    if s.closure.closed or (s.is_ribbon and s.ribbon.geodesic_curvature != 0.0) or len(held) < 2:
        return s
    from .scene import path_scene, ramp_values
    L = s.length
    # constant end loads and turns are followed from rest (implicit ramps): their path's steps
    # too, so an end turned by whole turns (the same frame at t = 1) is seen turning
    path = path_scene(s)
    for t in np.linspace(0.0, 1.0, (s.load.steps if path.ramps else 1) + 1):
        values = ramp_values(path, t)
        chord = _held_chord(s, values)
        reach = float(np.linalg.norm(chord))
        where = f"at load fraction {t:.4g}" if path.ramps else "as given"
        if reach > L * (1.0 + tol):
            fail("end.displacement", f"the held ends are {reach / L:.6g} L apart {where}; an "
                 "inextensible ribbon of length L reaches at most L: bring them closer")
        if reach >= L * (1.0 - tol) and all(s.ends[n].type == "clamped" for n in held):
            _check_straight(s, values, chord / reach, where)
    return s


def _check_straight(s, values, tangent, where):
    """Ends exactly L apart: both tangents along the chord, and no twist of a developable ribbon."""
    from . import kinematics as kin
    frames = {}
    for n, e in s.ends.items():
        angle = float(np.ravel(values.get(f"{n}.rotation_angle", e.rotation_angle))[0])
        frames[n] = kin.rotation_quaternion(e.rotation_axis, angle)
        d3 = np.array(kin.rotate(np.asarray(frames[n], float), kin.E[2]))
        if np.linalg.norm(d3 - tangent) > 1e-9:
            fail(f"{n}.rotation_angle", f"the ends are exactly L apart {where}, so the "
                 "centre-line is the straight chord, but this end's tangent is turned off "
                 "it: no configuration fits; bring the ends closer or turn the end about "
                 "the chord")
    relative = kin.qmul(frames["end"], kin.qconj(frames["start"]))
    twist = 2.0 * math.atan2(float(np.linalg.norm(relative[1:])), abs(float(relative[0])))
    # the frames tell the angle modulo 2 pi; turns about the chord itself are counted whole
    turns = [float(np.ravel(values.get(f"{n}.rotation_angle", e.rotation_angle))[0])
             * float(np.dot(e.rotation_axis, tangent)) for n, e in s.ends.items()]
    if all(abs(abs(np.dot(e.rotation_axis, tangent)) - 1.0) < 1e-9 or a == 0.0
           for e, a in zip(s.ends.values(), turns)):
        twist = max(twist, abs(turns[1] - turns[0]))
    if s.model in ("sadowsky", "wunderlich") and twist > 1e-9:
        fail("end.rotation_angle", f"the ends are exactly L apart {where}, so the "
             f"centre-line is straight, and the ends are turned by {twist:.4g} rad about it: "
             f"pure twist, which a developable ribbon (model '{s.model}') cannot take "
             "(omega1 = 0 forces omega3 = eta omega1 = 0): no equilibrium exists.  Bring the "
             "ends closer (end.displacement), or use model = 'sadowsky_corrected' (finite "
             "for pure twist) or 'rod'")


def _check_continuation(s):
    """Arclength needs a ramp (its line is the parameter); steps and the t range are ordered."""
    c = s.continuation
    if c.method != "arclength":
        return s
    if not s.ramps:
        fail("continuation.method", "'arclength' follows the ramp line: give load.ramp at least "
                                    "one {parameter, start, stop}")
    if not c.ds_min <= c.ds <= c.ds_max:
        fail("continuation.ds", f"must lie in [ds_min, ds_max] = [{c.ds_min:g}, {c.ds_max:g}], "
                                f"got {c.ds:g}")
    if not c.t_min < c.t_max:
        fail("continuation.t_max", f"must exceed t_min = {c.t_min:g}, got {c.t_max:g}")
    if c.direction == 0:
        fail("continuation.direction", "must be 1 or -1, got 0")
    if any(n < 1 for n in c.follow):
        fail("continuation.follow", f"bifurcations are numbered from 1, got {list(c.follow)}")
    return s


def _path_range(s):
    """The load fractions the path visits: [0, 1], or [t_min, t_max] by arclength."""
    c = s.continuation
    return (c.t_min, c.t_max) if c.method == "arclength" else (0.0, 1.0)


def _check_curvature_ramp(s):
    """A ramped kappa_g: an annulus (a non-zero number, no edge offsets) whose kappa_g keeps its
    sign (eq:Bounds is singular at kappa_g = 0, where the edges switch to the rectangle's)
    and |kappa_g| W / 2 < 1 at every load fraction of the path (with a ramped width too)."""
    ramps = {r.parameter: (i, r) for i, r in enumerate(s.ramps)}
    if "ribbon.geodesic_curvature" not in ramps:
        return s
    i, ramp = ramps["ribbon.geodesic_curvature"]
    r = s.ribbon
    if s.is_general_ribbon or r.geodesic_curvature == 0.0:
        fail(f"load.ramp[{i}].parameter", "ramps the curvature of an annulus: needs "
             "ribbon.geodesic_curvature a non-zero number and no edge offsets, got "
             f"geodesic_curvature = {r.geodesic_curvature!r}"
             + (" with edge offsets" if s.is_general_ribbon and not isinstance(
                 r.geodesic_curvature, tuple) else ""))
    line = lambda rp: (lambda t: rp.start[0] + t * (rp.stop[0] - rp.start[0]))
    kappa = line(ramp)
    width = line(ramps["ribbon.width"][1]) if "ribbon.width" in ramps else (lambda t: r.width)
    t0, t1 = _path_range(s)
    for t in (t0, t1):
        if not np.sign(kappa(t)) == np.sign(r.geodesic_curvature):
            fail(f"load.ramp[{i}].stop", f"kappa_g must keep the sign of ribbon."
                 f"geodesic_curvature = {r.geodesic_curvature:g} over the path (t in "
                 f"[{t0:g}, {t1:g}]), got {kappa(t):g} at t = {t:g}")
    # |kappa_g| W is a quadratic in t: its largest value on [t0, t1] is at an end or the vertex
    a = (ramp.stop[0] - ramp.start[0]) * (width(1.0) - width(0.0))
    ts = [t0, t1] + ([] if a == 0.0 else [-(kappa(0.0) * (width(1.0) - width(0.0)) + width(0.0)
                                            * (ramp.stop[0] - ramp.start[0])) / (2.0 * a)])
    for t in ts:
        if t0 <= t <= t1 and not abs(kappa(t)) * width(t) / 2.0 < 1.0:
            fail(f"load.ramp[{i}].stop", "|kappa_g| W / 2 must stay < 1 (inner edge radius > 0) "
                 f"over the path (t in [{t0:g}, {t1:g}]), got "
                 f"{abs(kappa(t)) * width(t) / 2.0:g} at t = {t:g}")
    return s


def _check_planar(s):
    """model = "planar": the scene stays in the plane (x, z) (fem_ribbon.plane) and asks for
    nothing the in-plane model cannot give."""
    if s.model != "planar":
        return s
    from .plane import out_of_plane
    why = out_of_plane(s)
    if why:
        key, reason = why
        fail(key, f"{reason}; model = 'planar' is the elastica in the plane (x, z), bent about "
                  "d1 = e_y: use model = 'rod' (or 'auto') for this scene")
    if s.output.stability or s.continuation.method == "arclength":
        key = "output.stability" if s.output.stability else "continuation.method"
        fail(key, "model = 'planar' has only the in-plane Hessian, which misses every "
                  "out-of-plane mode (lateral buckling, twist): use model = 'rod' or 'wunderlich' "
                  "for a stability computation")
    return s


def apply(s, end_given=(), given=None):
    """Every rule in order; `end_given` is the keys of the scene file's [end] table, `given`
    the dotted keys the scene file sets (None: every key, so no dependent default)."""
    s = _check_ends(s)
    s = _check_ribbon(s)
    s = _check_closure(s, end_given)
    if given is not None:
        s = _slope_default(_band_defaults(s, set(given)), set(given))
    for rule in (_check_supports, _check_ramps, _check_scales, _check_mesh, _check_initial,
                 _check_output, _check_continuation, _check_curvature_ramp, _check_reach,
                 _check_planar):
        s = rule(s)
    return s
