"""Pseudo-arclength continuation of F(u, t) = 0, with folds and bifurcations located.

A branch is the curve (u(s), t(s)) of equilibria, s its arclength in the metric
‖(δu, δt)‖² = w ‖δu‖²_P + δt², with ‖δu‖²_P the mean square change of the dofs of the
fields that set the shape (stability.PRIMAL_FIELDS: x, q, omega, eta, s; metric = "primal") or
of all dofs (metric = "dofs"), and w = 1 / max(1, ‖∂u/∂t‖²_P) from the branch's rate at its first
point.  The multipliers (forces, moments) are left out by default: they scale with the stiffness,
and where it changes along the branch (a width ramp: B = D W) they would take almost all of the
step; w makes the first step's ds a step in t however fast the shape moves with t.
Each step is Keller's:
a predictor along the unit tangent τ = (τ_u, τ_t) from the last point (u0, t0), then Newton on

    F(u, t) = 0,    N(u, t) = τ_u·(u − u0)/n + τ_t (t − t0) − ds = 0,

solved by block elimination with the factored J (two solves per iteration:
J a = −F, J b = ∂F/∂t); the bordered system stays regular at a fold, where J is singular but
[[J, F_t], [τ_uᵀ/n, τ_t]] is not, so the path goes round folds in t.
With a box on some dofs (mesh.eta_slope = "bounded") F, J and ∂F/∂t are the Problem's reduced
ones (fem_ribbon.problem): the corrector is an active-set Newton that holds the dofs a bound
stops at it and lets the others leave it, and the stability check holds the active dofs too.

Along the branch each point's stability is the count of negative eigenvalues of the
constrained Hessian (fem_ribbon.stability).  Between two points
- a sign change of τ_t is a fold: it is located by the zero of τ_t along the arc (brentq in s);
- a change of the negative count with no fold between is a bifurcation: it is located by the
  zero of the eigenvalue that crosses, as a function of t (brentq, each value an equilibrium
  solved by Newton at that t);
- a fold moves one eigenvalue through 0, so a fold step whose count changes by 2 or more also
  holds bifurcations (a branch that snakes has a symmetry-breaking pitchfork beside each fold):
  each crossing eigenvalue's zero is located along the arc (brentq in s, t being no coordinate
  across a fold), and the zeros apart from the fold's are bifurcations.
At a located bifurcation the branch can be switched: the new branch starts along the critical
mode φ, with τ = (φ, 0) (exact for a pitchfork; for a transcritical point the hyperplane
orthogonal to φ still cuts the other branch).  A pitchfork met along its bifurcated branch is
that branch's fold (t − t* ∝ φ², with no lasting count change); the symmetric branch it comes
from is followed through it by switch_to_symmetric, from the located fold along the tangent
J v = −∂F/∂t, v ⊥ ker J, or from the one equilibrium just past the fold (beyond_fold), the
bordered system being singular at such a point.

A start the arclength cannot leave is degenerate: a flat, straight strip whose ends are moved
in a way no nearby flat state can follow has no smooth branch through it (the shape grows like
a root of t, and J is singular there along the symmetry-breaking modes).  When a first step
from a flat, straight start fails (from any other start: when every step down to ds_min
fails), the main branch takes an opening step given by the caller (the load path's
natural-parameter step, which breaks that symmetry: fem_ribbon.solver.run_load_path) and goes
on by arclength from the equilibrium it reached.  A branch that stops
short of its bounds for a failure keeps what it found and says why in `Branch.failure`.
"""
import dataclasses
import logging
import math

import numpy as np
from scipy.optimize import brentq

from . import logs
from .problem import NULL_PIVOT, LinearSolveError, Problem
from .stepsize import Stepsize
from .stability import EIGENVALUES, PRIMAL_FIELDS, is_flat_and_straight, stability_record

log = logging.getLogger(__name__)

__all__ = ["BranchPoint", "Branch", "Special", "Continuation", "ContinuationSettings"]

ETA_SHIFT_MAX = 1.0     # as the Newton solve's (fem_ribbon.solver)
ETA_SHIFT_FLOOR = 1e-10  # keeps J regular along eta at a flat state (where eta sets no shape)
# a corrector whose Newton step fell to 1e-12 of the state is converged at a residual up to this
# many times the absolute tolerance: the floor round-off puts under large internal moments
ROUND_OFF = 1e3
MIN_TANGENT_COSINE = 0.5  # a step that turns the tangent by more than 60° is cut: a jump
LOCATE_NULL_PIVOT = 1e-8  # relative null pivot of the solves that locate a bifurcation
# a crossing on a fold's step within this fraction of the step from the fold is the fold's own
FOLD_SEPARATION = 1e-6


@dataclasses.dataclass
class ContinuationSettings:
    """What a continuation does: step sizes (arclength), bounds on t, what it looks for."""
    ds: float = 0.05
    ds_min: float = 1e-6
    ds_max: float = 0.2
    max_points: int = 200
    t_min: float = 0.0
    t_max: float = 1.0
    direction: int = 1
    max_newton: int = 10
    locate: bool = True
    follow: tuple = ()  # indices (1, 2, ...) of located bifurcations whose branches are followed
    eigenvalues: int = EIGENVALUES
    metric: str = "primal"  # the arclength's mean square over "primal" (shape) fields or "dofs"


@dataclasses.dataclass
class BranchPoint:
    """One equilibrium of a branch."""
    branch: int
    index: int
    t: float
    energy: float
    iterations: int
    ds: float
    tangent_t: float
    negative: int
    eigenvalues: list
    near_zero: int = 0  # eigenvalues within round-off of 0: symmetries (e.g. a ring's sliding)
    kind: str = "regular"  # start, opening, regular, fold, bifurcation, switch
    observables: dict = dataclasses.field(default_factory=dict)

    @property
    def stable(self):
        """No negative eigenvalue of the constrained Hessian."""
        return self.negative == 0


@dataclasses.dataclass
class Special:
    """A located fold or bifurcation of a branch."""
    kind: str  # "fold" or "bifurcation"
    branch: int
    between: tuple  # indices of the two branch points it lies between
    t: float
    t_error: float  # bracket width of the location in t
    negative_before: int
    negative_after: int
    state: object = None  # PETSc Vec of the state there
    mode: object = None   # PETSc Vec of the critical mode (bifurcations)
    point: object = None  # the BranchPoint recorded there
    arc: float = None     # arclength from the first of the two points (folds, crossings on an arc)


@dataclasses.dataclass
class Branch:
    """The points of one branch and the specials found on it."""
    number: int
    points: list = dataclasses.field(default_factory=list)
    states: list = dataclasses.field(default_factory=list)  # PETSc Vec per point
    tangents: list = dataclasses.field(default_factory=list)  # (Vec, t-component) per point
    specials: list = dataclasses.field(default_factory=list)
    origin: object = None  # the Special it was switched from
    stop_reason: str = ""
    # why it stopped short of its bounds and max_points (None if it did not): reason, Newton
    # iterations and |F| of the last failed corrector, t and index of the point it started from
    failure: dict = None


class Continuation:
    """Follows branches of a Problem; `observe()` gives a point's observables, `to_user(t)` the
    parameter in the user's units; it logs on fem_ribbon.continuation."""

    def __init__(self, problem: Problem, settings: ContinuationSettings, observe=None,
                 energy=None, hold_eta_when_flat=True):
        self.p = problem
        self.s = settings
        self.observe = observe or (lambda: {})
        self.energy = energy or (lambda: 0.0)
        self.hold_eta_when_flat = hold_eta_when_flat
        self.w, self.weight = 1.0 / problem.size, None  # the scale (set in run) and the dofs
        if settings.metric == "primal":
            self.weight = self._primal_weight()
        elif settings.metric != "dofs":
            raise ValueError(f"continuation metric must be 'dofs' or 'primal', got "
                             f"{settings.metric!r}")
        if self.weight is not None:
            self.w = 1.0
        rtol, atol, _, _ = problem.solver.snes.getTolerances()
        self.atol, self.rtol = atol, rtol
        self.branches = []
        self.specials = []

    # -- linear algebra ---------------------------------------------------------------------
    def _primal_weight(self):
        """1/(number of primal dofs) on the primal dofs, 0 on the others, as a Vec."""
        fm, weight = self.p.fm, self.p.u.duplicate()
        weight.set(0.0)
        owned = weight.getLocalSize()
        dofs = fm.space.dofs(*PRIMAL_FIELDS)
        dofs = dofs[dofs < owned]
        count = fm.comm.allreduce(len(dofs))
        weight.array[dofs] = 1.0 / count
        self._weighted = weight.duplicate()
        return weight

    def _dot(self, a, b):
        if self.weight is None:
            return self.w * a.dot(b)
        self._weighted.pointwiseMult(self.weight, a)
        return self.w * self._weighted.dot(b)

    def _factor(self, norm):
        shift = min(norm, ETA_SHIFT_MAX) if np.isfinite(norm) else ETA_SHIFT_MAX
        fm = self.p.fm
        self.p.jacobian(max(shift, ETA_SHIFT_FLOOR) if fm.has_eta or fm.angle else 0.0)

    def tangent(self, tau_u, tau_t):
        """Unit tangent at the current state, oriented along the previous tangent (τ_u, τ_t)."""
        p = self.p
        if getattr(p, "box", None) is not None:  # a Problem-like object may have no box
            p.residual_norm()  # the active set of this state (a box: fem_ribbon.problem)
        self._factor(0.0)
        Ft = p.dF_dt(p.solver.b.duplicate())
        b = p.solve(Ft, Ft.duplicate())
        z_t = 1.0 / (tau_t - self._dot(tau_u, b))
        z = b.copy()
        z.scale(-z_t)
        norm = math.sqrt(self._dot(z, z) + z_t**2)
        z.scale(1.0 / norm)
        Ft.destroy()
        b.destroy()
        return z, z_t / norm

    # -- one step ---------------------------------------------------------------------------
    def correct(self, u0, t0, tau_u, tau_t, ds):
        """Predictor (u0, t0) + ds τ, then bordered Newton; returns (ok, iterations, |F|, why)."""
        p = self.p
        u = u0.copy()
        u.axpy(ds, tau_u)
        t = t0 + ds * tau_t
        p.set_parameter(t)
        p.set_state(u)
        F, Ft = p.solver.b.duplicate(), p.solver.b.duplicate()
        a, b, trial = F.duplicate(), F.duplicate(), F.duplicate()
        try:
            norm = p.residual(F).norm()  # F holds the residual of the current iterate
            norm0, why = norm, ""
            step_size, state_size = np.inf, 1.0
            for it in range(self.s.max_newton + 1):
                if not np.isfinite(norm):
                    return False, it, norm, "the predictor left the domain of the energy"
                if norm <= self.atol or (it > 0 and norm <= self.rtol * norm0):
                    return True, it, norm, ""
                if it > 1 and norm <= ROUND_OFF * self.atol and step_size <= 1e-12 * state_size:
                    return True, it, norm, ""  # at the residual's round-off floor
                if it == self.s.max_newton:
                    return False, it, norm, f"no convergence in {it} Newton iterations"
                self._factor(norm)
                p.dF_dt(Ft)
                F.scale(-1.0)
                p.solve(F, a)
                p.solve(Ft, b)
                offset = p.state()
                offset.axpy(-1.0, u0)
                N = self._dot(tau_u, offset) + tau_t * (p.t - t0) - ds
                offset.destroy()
                dt = (-N - self._dot(tau_u, a)) / (tau_t - self._dot(tau_u, b))
                a.axpy(-dt, b)  # a is now du
                base, t_base = p.state(), p.t
                alpha = 1.0
                for _ in range(8):  # backtracking on |F| (the hyperplane N is linear: kept)
                    base.copy(trial)
                    trial.axpy(alpha, a)
                    p.set_parameter(t_base + alpha * dt)
                    p.set_state(trial)
                    new = p.residual(F).norm()
                    if np.isfinite(new) and new <= (1.0 - 1e-4 * alpha) * norm:
                        break
                    alpha *= 0.5
                else:
                    base.copy(trial)
                    base.destroy()
                    p.set_parameter(t_base)
                    p.set_state(trial)
                    if norm <= ROUND_OFF * self.atol:
                        return True, it, norm, ""  # no step lowers |F|: its round-off floor
                    return False, it + 1, norm, "the line search found no decrease of |F|"
                base.destroy()
                norm = new
                step_size, state_size = alpha * a.norm(), trial.norm()
            return False, self.s.max_newton, norm, why
        except LinearSolveError as err:
            return False, 0, np.nan, str(err)
        finally:
            for v in (F, Ft, a, b, trial, u):
                v.destroy()

    # -- stability --------------------------------------------------------------------------
    def hold(self):
        """Fields held in the stability check: eta at a flat, straight state (it sets no shape)."""
        if self.hold_eta_when_flat and self.p.fm.has_eta and is_flat_and_straight(self.p.fm):
            return ("eta",)
        return ()

    def spectrum(self, count=None, vectors=False):
        """Lowest eigenvalues of the constrained Hessian here (and the modes, as Vecs)."""
        return self.p.constrained_hessian(count or self.s.eigenvalues, vectors, self.hold())

    def _record(self, branch, t_tan, iterations, ds, kind="regular"):
        values, _ = self.spectrum()
        rec = stability_record(values)
        point = BranchPoint(branch.number, len(branch.points), self.p.t, self.energy(), iterations,
                            ds, t_tan, rec["negative"], rec["lowest_eigenvalues"],
                            rec["near_zero"], kind, self.observe())
        return point

    def _append(self, branch, point, tau):
        branch.points.append(point)
        branch.states.append(self.p.state())
        branch.tangents.append((tau[0].copy(), tau[1]))
        log.info(f"  branch {branch.number} point {point.index:3d}  t = {point.t:.8g}  "
                 f"Newton {point.iterations:2d}  ds = {point.ds:.3g}  negative "
                 f"{point.negative}  E = {point.energy:.8g}"
                 + ("" if point.kind == "regular" else f"  [{point.kind}]"),
                 extra=logs.progress(point.index, self.s.max_points))

    # -- a branch ---------------------------------------------------------------------------
    def follow(self, branch, tau_u, tau_t, start_kind="start", iterations=0, opening=None):
        """From the current (converged) state, along τ: points until a bound or max_points.

        `opening`, if given, is tried once when no step leaves the start (see `open`)."""
        s = self.s
        step = Stepsize(s.ds, s.ds_min, s.ds_max)
        tau = self.tangent(tau_u, tau_t)
        self._append(branch, self._record(branch, tau[1], iterations, 0.0, start_kind), tau)
        opening_failed = ""
        while len(branch.points) < s.max_points:
            u0, t0 = branch.states[-1], branch.points[-1].t
            tau0 = branch.tangents[-1]
            ok, its, res, why = self.correct(u0, t0, tau0[0], tau0[1], step.value)
            if ok:
                try:
                    tau = self.tangent(*tau0)
                except LinearSolveError as err:
                    ok, why = False, str(err)
            if ok and self._dot(tau[0], tau0[0]) + tau[1] * tau0[1] < MIN_TANGENT_COSINE:
                ok, why = False, "the tangent turned by more than 60 degrees (a jump)"
            if not ok:
                log.info(f"  step ds = {step.value:.3g} failed: {why}")
                self.p.set_parameter(t0)  # the last point stays the state: nothing is lost
                self.p.set_state(u0)
                # a flat, straight start is left by the opening step at once: if a step fails
                # there, smaller ones fail alike (no smooth branch passes through it)
                if opening is not None and len(branch.points) == 1 and (
                        step.value <= s.ds_min or is_flat_and_straight(self.p.fm)):
                    opened, why_not = self.open(branch, opening)
                    opening = None
                    if opened:
                        step = Stepsize(s.ds, s.ds_min, s.ds_max)
                        continue
                    opening_failed = why_not
                if step.cut() is not None:
                    continue
                stop = (f"the step fell below ds_min = {s.ds_min:g} ({why}, {its} Newton "
                        f"iterations, |F| = {res:.3e}) at t = {t0:.8g}")
                if opening_failed:
                    stop += f"; the opening step (load path) failed too: {opening_failed}"
                branch.stop_reason = stop
                branch.failure = {"reason": why, "iterations": its, "residual": float(res),
                                  "t": t0, "point": len(branch.points) - 1, "ds": step.value}
                break
            point = self._record(branch, tau[1], its, step.value)
            self._append(branch, point, tau)
            self._inspect(branch)
            if not s.t_min - 1e-12 <= point.t <= s.t_max + 1e-12:
                branch.stop_reason = f"t = {point.t:.8g} left [{s.t_min:g}, {s.t_max:g}]"
                break
            step.grow(its)
        else:
            branch.stop_reason = f"max_points = {s.max_points} reached"
        log.info(f"  branch {branch.number}: {len(branch.points)} points; stopped: "
                 f"{branch.stop_reason}")
        return branch

    def open(self, branch, opening):
        """The main branch's opening step from a start no arclength step leaves: `opening()`
        moves the state to an equilibrium further along the load and returns (t, Newton
        iterations), or (None, why not).  The branch goes on from there, its metric scaled at
        the new point (the start's rate of change is singular); no fold or bifurcation is
        looked for between the two points, which no followed arc joins.
        Returns (whether a point was added, why not)."""
        u0, t0 = branch.states[-1], branch.points[-1].t
        log.info("  no arclength step leaves the start: the opening step (load path)")
        t_open, info = opening()
        if t_open is None:
            self.p.set_parameter(t0)
            self.p.set_state(u0)
            return False, info
        self.p.set_parameter(t_open)
        zero = u0.duplicate()
        zero.set(0.0)
        try:
            self._scale()
            tau = self.tangent(zero, float(self.s.direction))
        except LinearSolveError as err:
            self.p.set_parameter(t0)
            self.p.set_state(u0)
            return False, f"at its point t = {t_open:.8g}: {err}"
        finally:
            zero.destroy()
        # its ds is the step in t: no arc was followed
        point = self._record(branch, tau[1], info, abs(t_open - t0), "opening")
        self._append(branch, point, tau)
        return True, ""

    def _inspect(self, branch):
        """Classify what happened between the last two points: a fold, a bifurcation."""
        a, b = branch.points[-2], branch.points[-1]
        fold = a.tangent_t * b.tangent_t < 0.0
        if fold:
            located = self.locate_fold(branch)
            beside = []
            if abs(b.negative - a.negative) != 1 and self.s.locate:
                beside = self.locate_crossings_on_arc(branch, located)
            # the fold's own change of the count: between its nearest bifurcations
            before = [sp for sp in beside if sp.arc < located.arc]
            after = [sp for sp in beside if sp.arc > located.arc]
            if before:
                located.negative_before = before[-1].negative_after
            if after:
                located.negative_after = after[0].negative_before
            for special in before + [located] + after:
                self._add_special(branch, special)
        elif a.negative != b.negative and self.s.locate:
            self._add_special(branch, self.locate_bifurcation(branch))
        # the located special moved the state: put the branch's last point back
        self.p.set_parameter(b.t)
        self.p.set_state(branch.states[-1])

    def _add_special(self, branch, special):
        if special is None:
            return
        branch.specials.append(special)
        self.specials.append(special)
        log.info(f"  {special.kind} {len(self.specials)} at t = {special.t:.12g} "
                 f"(± {special.t_error:.1e}), negative eigenvalues {special.negative_before} "
                 f"-> {special.negative_after}")

    # -- folds ------------------------------------------------------------------------------
    def locate_fold(self, branch):
        """The fold between the last two points: where τ_t = 0 along the arc from the first."""
        i = len(branch.points) - 2
        a, b = branch.points[i], branch.points[i + 1]
        u0, (tau_u, tau_t) = branch.states[i], branch.tangents[i]

        def tangent_t(ds):
            ok, *_ = self.correct(u0, a.t, tau_u, tau_t, ds)
            if not ok:
                raise LinearSolveError("the corrector failed inside the fold's bracket")
            z, z_t = self.tangent(tau_u, tau_t)
            z.destroy()
            return z_t

        try:
            ds = brentq(tangent_t, 0.0, b.ds, xtol=1e-10 * b.ds, rtol=1e-12, maxiter=60,
                        full_output=False)
            tangent_t(ds)
        except (LinearSolveError, ValueError) as err:
            log.info(f"  fold between points {i} and {i + 1} not located: {err}")
            return Special("fold", branch.number, (i, i + 1), 0.5 * (a.t + b.t), abs(b.t - a.t),
                           a.negative, b.negative)
        sp = Special("fold", branch.number, (i, i + 1), self.p.t, 0.0, a.negative, b.negative,
                     state=self.p.state(), arc=ds)
        sp.point = self._record(branch, 0.0, 0, ds, "fold")
        return sp

    def locate_crossings_on_arc(self, branch, fold):
        """The bifurcations of a step that also holds the located `fold` (a Special): the zeros,
        in the arclength s from the first point, of each eigenvalue that changes sign over the
        step, those apart from the fold's own zero.

        The sorted eigenvalues lo, ..., hi − 1 (lo, hi the two counts) change sign between the
        points; t is no coordinate across a fold, so each state is the corrector's at s."""
        i = len(branch.points) - 2
        a, b = branch.points[i], branch.points[i + 1]
        u0, (tau_u, tau_t) = branch.states[i], branch.tangents[i]
        lo, hi = sorted((a.negative, b.negative))
        if lo == hi or fold.arc is None:
            why = ("the count does not change across the fold: two eigenvalues cross in this "
                   "step" if lo == hi else "the fold itself was not located")
            log.info(f"  bifurcation beside the fold between points {i} and {i + 1} not "
                     f"located: {why}")
            return []
        z = min(a.near_zero, b.near_zero)

        def spectrum_kept(vectors=False):
            values, modes = self.spectrum(hi + 1 + z, vectors)
            keep = np.sort(np.argsort(np.abs(values))[z:]) if z else np.arange(len(values))
            return values[keep], ([modes[k] for k in keep] if vectors else None), modes

        def value(ds, j):
            ok, *_, why = self.correct(u0, a.t, tau_u, tau_t, ds)
            if not ok:
                raise LinearSolveError(f"the corrector failed at s = {ds:.12g}: {why}")
            return float(spectrum_kept()[0][j])

        xtol = 1e-12 * b.ds
        found = []  # in the order of s
        for j in range(lo, hi):
            try:
                s_j = brentq(value, 0.0, b.ds, args=(j,), xtol=xtol, rtol=4 * np.finfo(float).eps,
                             maxiter=100)
                value(s_j, j)
            except (LinearSolveError, ValueError) as err:
                log.info(f"  bifurcation beside the fold between points {i} and {i + 1} "
                         f"not located: {err}")
                continue
            if abs(s_j - fold.arc) <= FOLD_SEPARATION * b.ds:
                continue  # the fold's own eigenvalue
            _, kept, modes = spectrum_kept(vectors=True)
            mode = kept[j].copy()
            for m in modes:
                m.destroy()
            # the j-th eigenvalue (from 0) is negative at the first point: the count falls there
            before, after = (j + 1, j) if j < a.negative else (j, j + 1)
            sp = Special("bifurcation", branch.number, (i, i + 1), self.p.t, xtol, before, after,
                         state=self.p.state(), mode=mode, arc=s_j)
            tangent, t_tan = self.tangent(tau_u, tau_t)
            tangent.destroy()
            sp.point = self._record(branch, t_tan, 0, s_j, "bifurcation")
            found.append(sp)
        return sorted(found, key=lambda sp: sp.arc)

    # -- bifurcations -----------------------------------------------------------------------
    def solve_at(self, t, guess):
        """The equilibrium at load fraction t by Newton from `guess` (the corrector with the
        hyperplane t = const); True if converged."""
        zero = guess.duplicate()
        zero.set(0.0)
        ok, its, res, why = self.correct(guess, t, zero, 1.0, 0.0)
        zero.destroy()
        self.last_failure = "" if ok else f"{why} (|F| = {res:.3e} after {its} iterations)"
        return ok

    def locate_bifurcation(self, branch):
        """The bifurcation between the last two points: the zero, in t, of the eigenvalue whose
        sign changes (the (n+1)-th lowest if the count n grows, the n-th if it falls).

        Eigenvalues at round-off from 0 at both points are a symmetry's (a ring slides along
        itself): the z of them closest to 0 are set aside before the crossing one is taken,
        and the critical mode is the one of the located point closest to the crossing
        eigenvalue's mode at the far point (where it is well apart from them)."""
        i = len(branch.points) - 2
        a, b = branch.points[i], branch.points[i + 1]
        k = min(a.negative, b.negative)  # index of the crossing eigenvalue, symmetries aside
        z = min(a.near_zero, b.near_zero)
        ua, ub = branch.states[i], branch.states[i + 1]

        def crossing(vectors=False):
            values, modes = self.spectrum(k + 1 + z, vectors)
            keep = np.sort(np.argsort(np.abs(values))[z:]) if z else np.arange(len(values))
            j = keep[k]
            return float(values[j]), (modes[j] if vectors else None), modes

        def eigenvalue(t):
            w = (t - a.t) / (b.t - a.t)
            guess = ua.copy()
            guess.scale(1.0 - w)
            guess.axpy(w, ub)
            ok = self.solve_at(t, guess)
            guess.destroy()
            if not ok:
                raise LinearSolveError(f"no equilibrium found at t = {t:.12g}: {self.last_failure}")
            return crossing()[0]

        # near the crossing J is singular along the critical modes, which the residual of the
        # branch (a symmetric state) does not excite: Newton drops those components
        # (Problem._null_pivots) rather than amplify round-off into them
        self.p.null_pivot = LOCATE_NULL_PIVOT
        try:
            far = b if b.negative > a.negative else a
            self.solve_at(far.t, ub if far is b else ua)
            _, far_mode, _ = crossing(vectors=True)
            xtol = 1e-12 * max(1.0, abs(a.t), abs(b.t))
            t_star, info = brentq(eigenvalue, a.t, b.t, xtol=xtol, rtol=4 * np.finfo(float).eps,
                                  maxiter=100, full_output=True)
            eigenvalue(t_star)
        except (LinearSolveError, ValueError) as err:
            log.info(f"  bifurcation between points {i} and {i + 1} not located: {err}")
            return Special("bifurcation", branch.number, (i, i + 1), 0.5 * (a.t + b.t),
                           abs(b.t - a.t), a.negative, b.negative)
        finally:
            self.p.null_pivot = NULL_PIVOT
        _, modes = self.spectrum(k + 1 + z, vectors=True)
        overlaps = [abs(m.dot(far_mode)) / m.norm() for m in modes]
        mode = modes.pop(int(np.argmax(overlaps)))
        for m in modes + [far_mode]:
            m.destroy()
        sp = Special("bifurcation", branch.number, (i, i + 1), t_star, xtol, a.negative,
                     b.negative, state=self.p.state(), mode=mode)
        sp.point = self._record(branch, branch.tangents[i][1], info.iterations, 0.0, "bifurcation")
        return sp

    def switch(self, special, sign=1.0):
        """A new branch from a located bifurcation, along its critical mode (times sign)."""
        branch = Branch(len(self.branches) + 1, origin=special)
        self.branches.append(branch)
        phi = special.mode.copy()
        phi.scale(sign / math.sqrt(self._dot(phi, phi)))
        return self._step_off(branch, special, phi, 0.0, "the bifurcation along its mode")

    def _step_off(self, branch, special, v, v_t, what):
        """Follow `branch` from the special point's state after a first step along (v, v_t),
        cut until it converges; the new branch's tangent points away from the special point."""
        u0, ds = special.state, self.s.ds
        for _ in range(20):
            ok, its, res, why = self.correct(u0, special.t, v, v_t, ds)
            if ok:
                break
            ds *= 0.5
        if not ok:
            branch.stop_reason = f"could not leave {what}: {why}"
            branch.failure = {"reason": why, "iterations": its, "residual": float(res),
                              "t": special.t, "point": None, "ds": ds}
            log.info(f"  branch {branch.number}: {branch.stop_reason}")
            return branch
        offset = self.p.state()
        offset.axpy(-1.0, u0)
        dt = self.p.t - special.t
        norm = math.sqrt(self._dot(offset, offset) + dt**2)
        offset.scale(1.0 / norm)
        self.follow(branch, offset, dt / norm, start_kind="switch", iterations=its)
        offset.destroy()
        return branch

    def symmetric_tangent(self, special):
        """At a located special (its state), the unit tangent (v, v_t), v_t > 0, of the branch
        that passes through it with a nonzero speed in t: v solves J v = −∂F/∂t orthogonally
        to the kernel n of J.

        A pitchfork reached along its bifurcated branch is that branch's fold (t − t* ∝ φ², φ
        the critical mode's amplitude); the symmetric branch crosses it, ∂F/∂t being
        symmetric and so in the range of J.  n is one inverse iteration J⁻¹φ from the critical
        mode φ (the constrained Hessian's mode of least |eigenvalue|, or the special's own),
        which adds the multipliers' part; J⁻¹(−∂F/∂t) is dominated by n next to the singular
        point, and the W-orthogonal projection off n keeps the rest (the bordered system
        [[J, n], [nᵀW, 0]] solved by block elimination)."""
        p = self.p
        p.set_parameter(special.t)
        p.set_state(special.state)
        if getattr(p, "box", None) is not None:
            p.residual_norm()  # the active set of this state
        if special.mode is not None:
            phi = special.mode.copy()
        else:
            values, modes = self.spectrum(vectors=True)
            k = int(np.argmin(np.abs(values)))
            phi = modes.pop(k)
            for m in modes:
                m.destroy()
        # no null pivots: n is the very component they would drop
        pivot, p.null_pivot = p.null_pivot, np.finfo(float).tiny
        try:
            self._factor(0.0)
            n = p.solve(phi, phi.duplicate())
            Ft = p.dF_dt(p.solver.b.duplicate())
            Ft.scale(-1.0)
            v = p.solve(Ft, Ft.duplicate())
        finally:
            p.null_pivot = pivot
        n.scale(1.0 / math.sqrt(self._dot(n, n)))
        v.axpy(-self._dot(n, v), n)
        norm = math.sqrt(self._dot(v, v) + 1.0)
        v.scale(1.0 / norm)
        for w in (phi, n, Ft):
            w.destroy()
        return v, 1.0 / norm

    def beyond_fold(self, special):
        """An equilibrium just past a fold (a Special between two points of a branch), on the
        side of t where the folded branch does not go: there, next to a pitchfork met as the
        fold of its bifurcated branch, the one equilibrium near is the symmetric branch's.

        The probe is t_ext + σ 2^k ds |τ_t| (k = 0, 1, 2, 3): t_ext the bracket's point nearest
        the fold in t, σ the sign of τ_t before the fold, ds the step's arclength; the t-rate
        falls to 0 at the fold, so the first probe is past it.  Newton (up to four times
        max_newton: the critical mode's amplitude decays only geometrically while J is nearly
        singular) starts from that point.  Returns True if it converged (the state is set)."""
        branch = self.branches[special.branch - 1]
        i, j = special.between
        a, b = branch.points[i], branch.points[j]
        sigma = 1.0 if a.tangent_t > 0.0 else -1.0
        near = max((i, j), key=lambda k: sigma * branch.points[k].t)
        rate = b.ds * max(abs(a.tangent_t), abs(b.tangent_t))
        newton = self.s.max_newton
        self.s.max_newton = 4 * newton
        try:
            for k in range(4):
                t = branch.points[near].t + sigma * 2.0**k * rate
                if self.solve_at(t, branch.states[near]):
                    return True
                log.info(f"  no equilibrium past the fold at t = {t:.8g}: {self.last_failure}")
        finally:
            self.s.max_newton = newton
        return False

    def switch_to_symmetric(self, special, direction=1, beyond=False):
        """A new branch through a fold that is a pitchfork met from its bifurcated side: the
        symmetric branch it bifurcates from, towards increasing t (direction 1) or decreasing
        t (−1).  From the located fold (its state) along symmetric_tangent; or, if the fold was
        not located (the bordered system is singular at such a point: the corrector stalls
        there) or `beyond`, from the equilibrium past it (beyond_fold), the branch then crossing
        the pitchfork as a located bifurcation if it goes back through it."""
        if direction not in (1, -1):
            raise ValueError(f"direction must be 1 or -1, not {direction!r}")
        if special.state is None and (special.kind != "fold" or special.branch > len(self.branches)):
            raise ValueError(f"the {special.kind} at t = {special.t:.8g} was not located and "
                             f"is no fold of a followed branch: no state to switch from")
        branch = Branch(len(self.branches) + 1, origin=special)
        if special.state is None or beyond:
            found = self.beyond_fold(special)
            self.branches.append(branch)
            if not found:
                branch.stop_reason = f"no equilibrium past the {special.kind}: {self.last_failure}"
                log.info(f"  branch {branch.number}: {branch.stop_reason}")
                return branch
            zero = self.p.u.duplicate()
            zero.set(0.0)
            self.follow(branch, zero, float(direction), start_kind="switch")
            zero.destroy()
            return branch
        self.branches.append(branch)
        try:
            v, v_t = self.symmetric_tangent(special)
        except LinearSolveError as err:
            branch.stop_reason = f"no symmetric tangent at the {special.kind}: {err}"
            log.info(f"  branch {branch.number}: {branch.stop_reason}")
            return branch
        v.scale(float(direction))
        self._step_off(branch, special, v, direction * v_t,
                       f"the {special.kind} along the symmetric branch")
        v.destroy()
        return branch

    # -- the whole run ----------------------------------------------------------------------
    def _scale(self):
        """w from the branch's rate ‖∂u/∂t‖² at the current state: a first step ds is one in t."""
        zero = self.p.u.duplicate()
        zero.set(0.0)
        self.w = 1.0 if self.weight is not None else 1.0 / self.p.size
        tau_u, tau_t = self.tangent(zero, float(self.s.direction))
        rate = self._dot(tau_u, tau_u) / tau_t**2  # ‖∂u/∂t‖²/n
        self.w /= max(1.0, rate)
        tau_u.destroy()
        zero.destroy()

    def run(self, opening=None):
        """Follow the main branch from the current state; then the branches asked for.

        `opening()`, if given, is the main branch's way off a start no arclength step leaves
        (Continuation.open): it moves the state to an equilibrium further along the load and
        returns (t, Newton iterations), or (None, why not)."""
        main = Branch(1)
        self.branches.append(main)
        zero = self.p.u.duplicate()
        zero.set(0.0)
        self._scale()
        self.follow(main, zero, float(self.s.direction), opening=opening)
        zero.destroy()
        bifurcations = [sp for sp in self.specials if sp.kind == "bifurcation" and sp.mode is not None]
        for number in self.s.follow:
            if number > len(bifurcations):
                log.info(f"  follow = {number}: only {len(bifurcations)} bifurcation(s) located")
                continue
            self.switch(bifurcations[number - 1])
        return self.branches
