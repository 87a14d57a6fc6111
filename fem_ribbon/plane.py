"""The plane of the planar reduction (model = "planar"): which scenes stay in it, and the map
between its coordinates and the lab's.

A straight rod or rectangular ribbon bent about d1 = e_y (its width direction) keeps its
centre-line in the lab plane (e_x, e_z) when the loads, supports and start are symmetric under
the reflection y -> −y.  The plane's basis is (a1, a2) = (e_x, −e_z), so that a1 × a2 = e_y = d1:
the in-plane angle theta of d3 = cos(theta) a1 + sin(theta) a2 is the rotation angle about
d1, and theta' is the rod's omega1 (bending about d1).  numpy only (scene validation imports
it): the finite elements are fem_ribbon.planar.
"""
import numpy as np

__all__ = ["PLANE_INDEX", "to_plane", "to_lab", "axis_sign", "out_of_plane", "mirror_symmetric"]

PLANE_INDEX = {0: 0, 2: 1}  # lab component -> in-plane component (a1 = e_x, a2 = −e_z)


def to_plane(v):
    """In-plane components (v·a1, v·a2) of lab vectors v (..., 3)."""
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 0], -v[..., 2]], axis=-1)


def to_lab(p):
    """Lab vectors (..., 3) of in-plane components p (..., 2): p0 a1 + p1 a2."""
    p = np.asarray(p, dtype=float)
    return np.stack([p[..., 0], np.zeros_like(p[..., 0]), -p[..., 1]], axis=-1)


def axis_sign(v):
    """+1 or −1 for a lab axis ±e_y (a rotation about it turns theta by ±angle), else 0."""
    return float(np.sign(v[1])) if v[0] == 0.0 and v[2] == 0.0 and v[1] != 0.0 else 0.0


def _end(name, e):
    """(key, why) if end `e` leaves the plane (x, z) under y -> −y, else None."""
    for key in ("force", "displacement", "slide_axis"):
        if getattr(e, key)[1] != 0.0:
            return f"{name}.{key}", "has a component along e_y, out of the plane (x, z)"
    if e.moment[0] != 0.0 or e.moment[2] != 0.0:
        return f"{name}.moment", "has components off e_y: it turns the rod out of the plane"
    if e.type == "pinned" and not axis_sign(e.pin_axis):
        return f"{name}.pin_axis", "is not ±e_y: the pin turns the end out of the plane"
    if e.type == "clamped" and e.rotation_angle != 0.0 and not axis_sign(e.rotation_axis):
        return f"{name}.rotation_axis", "is not ±e_y: the end is turned out of the plane"
    if e.eta not in ("natural", 0.0):
        return f"{name}.eta", f"= {e.eta!r} prescribes a generatrix off d1"
    return None


def _ramp(s, i, r):
    """(key, why) if ramp `r` leaves the plane, else None."""
    section, kind = r.parameter.split(".")
    key, values = f"load.ramp[{i}]", (r.start, r.stop)
    if kind in ("force", "displacement") and any(v[1] != 0.0 for v in values):
        return key, f"{r.parameter} has a component along e_y, out of the plane (x, z)"
    if kind == "moment" and any(v[0] != 0.0 or v[2] != 0.0 for v in values):
        return key, f"{r.parameter} has components off e_y"
    if kind == "rotation_angle" and not axis_sign(s.ends[section].rotation_axis):
        return key, f"{r.parameter} turns an end about an axis other than ±e_y"
    if kind == "natural_strains" and any(v[1] != 0.0 or v[2] != 0.0 for v in values):
        return key, f"{r.parameter} has omega2 or omega3 != 0: curvature out of the plane"
    if kind in ("eta", "width", "natural_curvature", "geodesic_curvature"):
        return key, f"{r.parameter} is not a parameter of the planar rod"
    return None


def out_of_plane(s):
    """(key, why) of the first datum of scene `s` that can take a straight rod out of the plane
    (x, z) or make its frame turn about anything but d1 = e_y, or None: the ends and their
    ramps, the start, the closure and the natural strains (rod.natural_strains)."""
    i = s.initial
    if s.closure.closed:
        return "closure.closed", "a closed centre-line is not a planar elastica of one angle"
    if i.shape != "reference":
        return "initial.shape", f"= {i.shape!r}: the planar start is the straight reference"
    if i.perturbation != 0.0 and not axis_sign(i.perturbation_axis):
        return "initial.perturbation_axis", "is not ±e_y: the start leaves the plane"
    if not s.is_ribbon and any(s.rod.natural_strains[1:]):
        return "rod.natural_strains", "has omega2 or omega3 != 0: curvature out of the plane"
    for name, e in s.ends.items():
        why = _end(name, e)
        if why:
            return why
    for n, ramp in enumerate(s.ramps):
        why = _ramp(s, n, ramp)
        if why:
            return why
    return None


def _bends(v, kind):
    """True if end datum `v` of `kind` acts across the straight rod in the plane (x, z)."""
    if kind in ("force", "displacement"):
        return v[2] != 0.0
    if kind == "moment":
        return v[1] != 0.0
    if kind == "natural_strains":
        return v[0] != 0.0
    return kind == "rotation_angle" and v != 0.0


def mirror_symmetric(s):
    """True if the straight start of planar scene `s` stays an equilibrium of its whole path:
    no perturbation, no natural curvature in the plane, and every end force, displacement,
    moment and rotation along the rod's axis (symmetric under z -> −z).  Such a path buckles
    only through a symmetry-breaking step, which the planar model does not take (it has no
    constrained Hessian to find the critical mode): the 3D rod does it."""
    if s.initial.perturbation != 0.0:
        return False
    if not s.is_ribbon and s.rod.natural_strains[0] != 0.0:
        return False
    for e in s.ends.values():
        if any(_bends(getattr(e, k), k) for k in ("force", "displacement", "moment",
                                                   "rotation_angle")):
            return False
    for r in s.ramps:
        kind = r.parameter.split(".")[1]
        if _bends(r.start, kind) or _bends(r.stop, kind):
            return False
    return True
