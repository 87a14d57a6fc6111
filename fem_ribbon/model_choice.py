"""`model = "auto"`: the simplest model valid for a scene, and what a simpler model would change.

The choice, made on the validated scene before any solve (`resolve_auto`), most specific first:

- the general ribbon (Wunderlich's energy with eq:Bounds or fem_ribbon.edges) when the scene
  has geodesic curvature or edge offsets: no simpler model has those edges;
- the planar reduction (model 'planar', fem_ribbon.planar: x in the plane (x, z), one angle),
  B = D W, when the scene data guarantee planar bending about d1 = e_y (`planar`):
  then eta = 0 and omega3 = 0 along the whole path (the loads and supports are symmetric under
  the reflection y -> −y, the start is in the plane, nothing prescribes eta), Wunderlich's
  density is (D W/2) omega1², the elastica's, and omega2 = omega3 = 0 leave the rod's B2 and C
  out of the equilibrium.  Not when the run computes stability (output.stability, arclength
  continuation): the planar Hessian misses the out-of-plane modes and the 3D rod's B2 and C
  only stand for the ribbon's constraints there, so such a scene is Wunderlich's;
- Wunderlich when the width matters in a way the scene data show (a width ramp, a
  prescribed eta, a slope strategy, a Möbius band's flat point, a stability computation);
- otherwise Sadowsky, checked after the solve (`assess`): Wunderlich's density is Sadowsky's
  times f(eta' W) = 1 + (eta' W)²/12 + O((eta' W)⁴) (geometry.wunderlich_factor) in its
  tr K0² term, so where max |eta' W| <= SLOPE_LIMIT = √(12 ENERGY_TOLERANCE) the relative
  change of the energy density is at most ENERGY_TOLERANCE.  Above it (or where Sadowsky's
  eta at a held end, which Wunderlich holds at 0, is as large: the boundary layer of width ~W
  has |eta' W| ~ |eta|) the scene is solved again with Wunderlich, warm-started from the
  Sadowsky state (fem_ribbon.simulation).

The estimate of what the other model would change is first order: the other model's energy
evaluated on the computed fields, E_other(u) − E_used(u).  Both solutions are stationary for
the same loads, so the difference of their potential energies is this number up to terms of
second order in the difference of the models (O(W⁴) against O(W²) for Sadowsky/Wunderlich).
"""
import copy
import dataclasses
import logging
import math

import numpy as np
from mpi4py import MPI

import basix

from . import compat, ops
from .energy import ribbon_energy_density
from .plane import mirror_symmetric, out_of_plane
from .scene_tables import AUTO

__all__ = ["ModelChoice", "resolve_auto", "planar", "planar_rod_dict", "wunderlich_reasons", "assess",
           "needs_wunderlich", "model_record", "energy_change_density", "describe", "warn_outside_validity",
           "ENERGY_TOLERANCE", "SLOPE_LIMIT", "AUTO"]

log = logging.getLogger(__name__)

# The relative error of the energy density accepted from Sadowsky's model in place of
# Wunderlich's: f(u) − 1 = u²/12 + O(u⁴), so max |eta' W| <= √(12 ε)
ENERGY_TOLERANCE = 1e-3
SLOPE_LIMIT = math.sqrt(12.0 * ENERGY_TOLERANCE)


@dataclasses.dataclass(frozen=True)
class ModelChoice:
    """What `model = "auto"` resolved to and why; `check_after`: Sadowsky, to be assessed
    after the solve and re-solved with Wunderlich (`fallback`, the Wunderlich scene) if outside
    its validity."""
    requested: str
    used: str
    reason: str
    check_after: bool = False
    fallback_eta: tuple = ()  # (start, end) eta of the Wunderlich scene, for a resolved file
    fallback: object = dataclasses.field(default=None, compare=False, repr=False)

    def plain(self):
        """The record a resolved scene writes (model_choice): read back, it resolves again."""
        d = {"requested": self.requested, "used": self.used, "reason": self.reason,
             "check_after": self.check_after}
        if self.fallback_eta:
            d["fallback_eta"] = list(self.fallback_eta)
        return d


def planar(s):
    """None if the data of ribbon scene `s` guarantee planar bending about d1 = e_y with
    eta = 0 along the path and no stability computation, else the first reason why not."""
    r, i = s.ribbon, s.initial
    if not s.is_rectangular or any(r.natural_curvature):
        return "the ribbon is not naturally flat and rectangular"
    if i.eta != 0.0:
        return "the start is not the flat reference with eta = 0"
    resolved = s.resolved_defaults.keys if s.resolved_defaults is not None else ()
    if s.mesh.eta_slope != "direct" and "mesh.eta_slope" not in resolved:
        return f"mesh.eta_slope = {s.mesh.eta_slope!r} is a Wunderlich slope strategy"
    if s.output.stability or s.continuation.method == "arclength":
        return ("the run computes stability, and out of the plane the rod's B2 and C only stand "
                "for the ribbon's constraints")
    why = out_of_plane(s)  # the ends, ramps, start and closure (fem_ribbon.plane)
    return None if why is None else " ".join(why)


def _symmetric(s):
    """Why planar scene `s` goes to the 3D rod rather than the planar reduction, or None."""
    if mirror_symmetric(s):
        return ("the straight start stays an equilibrium of the whole path (no perturbation, "
                "every end load along the axis): leaving it when it buckles needs the 3D rod's "
                "symmetry-breaking step along its critical mode")
    return None


def wunderlich_reasons(s, given):
    """Why ribbon scene `s` (validated as Wunderlich; `given` its raw dict) needs Wunderlich's
    model before any solve: a list of reasons, empty when Sadowsky may be tried."""
    reasons = []
    if s.is_general_ribbon or not s.is_straight or s.ribbon.geodesic_curvature != 0.0:
        reasons.append("the ribbon has geodesic curvature or variable width (ribbon."
                       "geodesic_curvature, edge_offset_plus/minus): the general ribbon, "
                       "Wunderlich's energy with its edges")
    if any(r.parameter == "ribbon.width" for r in s.ramps):
        reasons.append("ribbon.width is ramped: only Wunderlich's energy depends on W beyond "
                       "the scale D W")
    for name in ("start", "end"):
        eta = (given.get(name) or {}).get("eta")
        if isinstance(eta, (int, float)) and not isinstance(eta, bool):
            reasons.append(f"{name}.eta = {eta!r} is prescribed: a boundary condition of "
                           "Wunderlich's eta' term (Sadowsky's eta is algebraic)")
    resolved = s.resolved_defaults.keys if s.resolved_defaults is not None else ()
    if s.mesh.eta_slope != "direct" and "mesh.eta_slope" not in resolved:
        reasons.append(f"mesh.eta_slope = {s.mesh.eta_slope!r} is a Wunderlich slope strategy")
    if s.closure.closed and s.closure.half_turns % 2 == 1:
        reasons.append("a Möbius band (odd closure.half_turns): Sadowsky's band has a flat "
                       "point where its eta jumps, so |eta' W| is not small there")
    if s.output.stability or s.continuation.method == "arclength":
        reasons.append("the run computes stability (output.stability or arclength "
                       "continuation), which a check of the final state does not cover and "
                       "where Sadowsky's Hessian lacks the eta' stiffness")
    return reasons


def _rod_dict(s, given):
    """The scene file of the rod that stands for planar ribbon scene `s`."""
    r = s.ribbon
    B = r.bending_modulus * r.width
    d = copy.deepcopy(given)
    d["model"] = "rod"
    # B1 = D W carries the planar bending; C = 2 D W is the ribbon's twisting stiffness at small
    # eta (Sadowsky's (D W/2) omega1² (1 + eta²)² with omega3 = eta omega1), and B2 = D W (L/W)²
    # stands for the constraint omega2 = 0: neither enters a planar equilibrium (omega2 = omega3
    # = 0), they only keep the rod's Newton matrix regular
    d["rod"] = {"bending_stiffness": [B, B * (r.length / r.width) ** 2],
                "twisting_stiffness": 2.0 * B, "natural_strains": [0.0, 0.0, 0.0]}
    d["ribbon"] = dict(d.get("ribbon") or {}, bending_modulus=r.bending_modulus)
    for key in ("youngs_modulus", "thickness"):
        d["ribbon"].pop(key, None)
    for name in ("start", "end"):
        if isinstance(d.get(name), dict):
            d[name].pop("eta", None)
    return d


def planar_rod_dict(given, validate):
    """The scene file, with model = "planar" and its [rod] table, of a ribbon scene file given
    model = "planar" without one: B1 = D W (as `auto` takes it), for a naturally flat
    rectangular ribbon."""
    from .schema import fail
    wund = validate(dict(given, model="wunderlich"))
    if not wund.is_rectangular or any(wund.ribbon.natural_curvature):
        fail("ribbon.natural_curvature", "model = 'planar' without a [rod] table takes B1 = D W "
             "from a naturally flat rectangular ribbon (natural_curvature = [0, 0, 0], no "
             "geodesic curvature or edge offsets); give a [rod] table otherwise")
    return dict(_rod_dict(wund, given), model="planar")


def resolve_auto(given, validate):
    """The scene of raw dict `given` (model = "auto", or a resolved scene's model_choice
    record with requested = "auto") with the simplest valid model, its ModelChoice attached;
    `validate` validates a raw dict with a concrete model (scene.scene_from_dict)."""
    given = copy.deepcopy(given)
    record = given.pop("model_choice", None)
    if record is not None:
        return _resolved(given, record, validate)
    wund = validate(dict(given, model="wunderlich"))
    reasons = wunderlich_reasons(wund, given)
    if reasons:
        return _chosen(wund, "wunderlich", "; ".join(reasons))
    why_not_rod = planar(wund)
    symmetric = _symmetric(wund) if why_not_rod is None else None
    if symmetric is not None:
        rod = validate(_rod_dict(wund, given))
        return _chosen(rod, "rod", "planar bending about d1 = e_y guaranteed by the scene "
                       "(loads, supports and start symmetric under y -> −y, eta not "
                       "prescribed): eta = 0, omega3 = 0, and Wunderlich's energy is the rod's "
                       f"with B1 = D W; not the planar reduction: {symmetric}")
    if why_not_rod is None:
        # the planar reduction, not the 3D rod: the same equilibria (omega2 = omega3 = 0 along
        # the path) for a fraction of the unknowns.  planar() has already refused a stability
        # computation, which then goes to Wunderlich (wunderlich_reasons): neither the planar
        # Hessian (no out-of-plane modes) nor the 3D rod's (B2, C stand-ins) is the ribbon's
        rod = validate(dict(_rod_dict(wund, given), model="planar"))
        return _chosen(rod, "planar", "planar bending about d1 = e_y guaranteed by the scene "
                       "(loads, supports and start symmetric under y -> −y, eta not "
                       "prescribed, no stability computation): eta = 0, omega2 = omega3 = 0, "
                       "and Wunderlich's energy is the elastica's (B/2) theta'^2 with B = D W, "
                       "solved in the plane (x, z) (fem_ribbon.planar)")
    sadowsky = validate(dict(given, model="sadowsky"))
    eta = tuple(wund.ends[n].eta for n in ("start", "end"))
    choice = ModelChoice(AUTO, "sadowsky", f"not planar ({why_not_rod}); Sadowsky, to be "
                         f"checked after the solve: max |eta' W| <= {SLOPE_LIMIT:.4g} "
                         f"(relative energy error {ENERGY_TOLERANCE:g}), else re-solved with "
                         "Wunderlich", check_after=True, fallback_eta=eta, fallback=wund)
    return dataclasses.replace(sadowsky, model_choice=choice)


_RECORD_KEYS = {"requested", "used", "reason", "check_after", "fallback_eta"}


def _resolved(given, record, validate):
    """A resolved auto scene read back: its model and reason as its model_choice record says
    (the choice is not made again: the resolved tables, e.g. the rod's, already follow it)."""
    from .schema import fail
    if (not isinstance(record, dict) or record.get("requested") != AUTO
            or not {"requested", "used", "reason"} <= set(record) <= _RECORD_KEYS):
        fail("model_choice", "is the record a resolved scene with model = \"auto\" writes: a "
             "table of requested = \"auto\", used, reason, check_after (and fallback_eta); "
             f"leave it out and set model = \"auto\" to choose again, got {record!r}")
    used, check_after = record["used"], bool(record.get("check_after", False))
    if given.get("model") != used:
        fail("model_choice.used", f"must be the scene's model {given.get('model')!r}, got "
             f"{used!r}; leave model_choice out to choose again")
    fallback, eta = None, tuple(record.get("fallback_eta", ()))
    if check_after:
        base = dict(given, model="wunderlich")
        for name, value in zip(("start", "end"), eta):
            base[name] = dict(base.get(name) or {}, eta=value)
        fallback = validate(base)
    return dataclasses.replace(validate(given), model_choice=ModelChoice(
        AUTO, used, str(record["reason"]), check_after, eta, fallback))


def _chosen(scene, used, reason):
    return dataclasses.replace(scene, model_choice=ModelChoice(AUTO, used, reason))


# -- after the solve ------------------------------------------------------------------------

def _points(fm):
    pts, _ = basix.make_quadrature(basix.CellType.interval, fm.quadrature_degree)
    return np.concatenate([pts, [[0.0], [1.0]]])


def _max_abs_slope(fm):
    """max over the quadrature points and nodes of |eta' W|, over every rank.  The compiled
    Expression is kept on the formulation: W is a Constant, so a retargeted formulation (a
    sweep's next case) evaluates it again without building it again."""
    expr = getattr(fm, "_slope_expression", None)
    if expr is None:
        expr = fm._slope_expression = compat.expression(
            fm.derivative(fm.f["eta"]) * fm.c["ribbon.width"], _points(fm))
    values = expr.eval(np.arange(fm.mesh.topology.index_map(1).size_local, dtype=np.int32))
    local = float(np.max(np.abs(values))) if values.size else 0.0
    return fm.comm.allreduce(local, op=MPI.MAX)


def energy_change_density(fm):
    """e_other − e at the current fields (dimensionless), e_other the density of the model
    `assess` compares with (the rod's energy out of the plane for a rod), or None for models
    without an estimate.

    observables.Sampler integrates it in its one form of scalar functionals (one JIT module
    less on a cold cache than a form of its own); `assess` reads it there, and only where it is
    finite (|eta' W| < 2): the other components of that form are separate entries, unharmed
    by a NaN in this one.
    """
    model = fm.scene.model
    if model == "rod":  # the rod's energy in omega2, omega3, which the ribbon has not
        w = fm.f["omega"]
        B2, C = fm.c["rod.bending_stiffness"][1], fm.c["rod.twisting_stiffness"]
        return -(0.5 * B2 * w[1] ** 2 + 0.5 * C * w[2] ** 2)
    if model not in ("sadowsky", "wunderlich") or fm.angle:
        return None  # the angle formulation: Wunderlich's eta' = theta'/cos²theta is unbounded
    other = "wunderlich" if model == "sadowsky" else "sadowsky"
    Kr = fm.c["ribbon.natural_curvature"]
    eta = fm.f["eta"]
    e_other = ribbon_energy_density(
        other, fm.f["omega"][0], eta, fm.derivative(eta), fm.c["ribbon.bending_modulus"],
        fm.c["ribbon.width"], fm.kappa_g_form, (Kr[0], Kr[1], Kr[2]),
        fm.c["ribbon.poisson_ratio"], ops.UFL, edges=fm.edges(eta))
    return e_other - fm.energy_density


def assess(fm, sampler):
    """What the other model would change at the current state: {other_model, max_abs_eta_
    prime_w, held_end_eta, energy_change, relative_energy_change, order}, or None for models
    without an estimate (sadowsky_corrected; a rod given by name)."""
    scene = fm.scene
    choice = fm.user_scene.model_choice
    if scene.model == "rod":
        if choice is None:
            return None
        out = {"other_model": "wunderlich", "energy_change": sampler.energy_change(),
               "order": "exact for a planar state: Wunderlich's energy at eta = 0 is the rod's "
                        "bending term; the change is minus the rod's energy out of the plane"}
    elif scene.model in ("sadowsky", "wunderlich") and not fm.angle:
        other = "wunderlich" if scene.model == "sadowsky" else "sadowsky"
        slope = _max_abs_slope(fm)
        ends = {}
        L = sampler.length
        values = sampler.at(np.array([0.0, L]), names=("q", "eta"))["eta"]
        for (name, e), v in zip(fm.scene.ends.items(), values):
            if e.type != "free" and not fm.closed:
                ends[name] = float(v)
        out = {"other_model": other, "max_abs_eta_prime_w": slope, "held_end_eta": ends,
               "energy_change": sampler.energy_change() if slope < 2.0 else None,
               "order": "first order: the other model's energy on these fields, not re-solved "
                        "(the re-solved potential differs from it at second order, O(W⁴) "
                        "against O(W²))"}
    else:
        return None
    E = sampler.energy()
    change = out["energy_change"]
    out["relative_energy_change"] = (change / abs(E) if change is not None and E != 0.0
                                     else None)
    return out


def needs_wunderlich(scene, estimate):
    """Why an auto scene solved with Sadowsky must be solved again with Wunderlich, or None."""
    choice = scene.model_choice
    if choice is None or not choice.check_after or estimate is None:
        return None
    slope = estimate["max_abs_eta_prime_w"]
    if slope > SLOPE_LIMIT:
        return (f"Sadowsky's max |eta' W| = {slope:.4g} > {SLOPE_LIMIT:.4g} (relative energy "
                f"error above {ENERGY_TOLERANCE:g})")
    held = {n: v for n, v in estimate["held_end_eta"].items()
            if choice.fallback.ends[n].eta == 0.0 and abs(v) > SLOPE_LIMIT}
    if held:
        name, v = next(iter(held.items()))
        return (f"Sadowsky's eta at the held {name} is {v:.4g}, Wunderlich's straight held "
                f"edge has eta = 0: a boundary layer of width ~W with |eta' W| ~ {abs(v):.4g} "
                f"> {SLOPE_LIMIT:.4g}")
    return None


def fallback_scene(scene, why):
    """The Wunderlich scene an auto Sadowsky scene is solved again with, its record saying why."""
    c = scene.model_choice
    return dataclasses.replace(c.fallback, model_choice=ModelChoice(
        AUTO, "wunderlich", f"{why}: re-solved with Wunderlich, warm-started from the Sadowsky "
        "state"))


def model_record(scene, estimate):
    """summary.json's `model`: requested, used, reason, estimate."""
    c = scene.model_choice
    requested, reason = (c.requested, c.reason) if c else (scene.model, "requested by name")
    if c and c.check_after and estimate is not None:
        reason += f"; checked: max |eta' W| = {estimate['max_abs_eta_prime_w']:.4g}, kept"
    return {"requested": requested, "used": scene.model, "reason": reason, "estimate": estimate}


def describe(record):
    """One console line for the model record."""
    est = record["estimate"]
    line = f"fem_ribbon: model {record['used']} (requested {record['requested']}: {record['reason']})"
    if est and est.get("energy_change") is not None:
        rel = est["relative_energy_change"]
        line += (f"; model {est['other_model']} would change the energy by "
                 f"{est['energy_change']:.4g} J" + (f" ({rel:.3g} relative)" if rel is not None
                                                    else "") + f" ({est['order'].split(':')[0]})")
    if est and "max_abs_eta_prime_w" in est:
        line += f"; max |eta' W| = {est['max_abs_eta_prime_w']:.4g}"
    return line


def warn_outside_validity(scene, estimate):
    """A logged warning when a Sadowsky model chosen by name is outside its validity."""
    if scene.model != "sadowsky" or scene.model_choice is not None or estimate is None:
        return
    slope = estimate["max_abs_eta_prime_w"]
    if slope <= SLOPE_LIMIT:
        return
    change = estimate["energy_change"]
    rel = estimate["relative_energy_change"]
    log.warning("model 'sadowsky' is outside its validity here: max |eta' W| = %.4g > %.4g "
                "(the bound for a relative energy error of %g); Wunderlich's model would change "
                "the energy by %s (first-order estimate%s): use model = 'wunderlich' or 'auto'",
                slope, SLOPE_LIMIT, ENERGY_TOLERANCE,
                f"{change:.4g} J" if change is not None else "an unbounded amount (|eta' W| >= 2)",
                f", {rel:.3g} relative" if rel is not None else "")
