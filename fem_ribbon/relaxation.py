"""Relaxation of a far-from-equilibrium start: proximal-point (implicit viscous) descent.

Newton finds the stationary point nearest its start, which may be a saddle, or fails outright
from a rough guess.  Each relaxation step instead solves for the equilibrium of

    E(u) + (nu/2) |u − u_k|²      (Formulation._proximal_term, in units of stiffness/L²)

subject to every constraint, with u_k the previous step: an implicit Euler step of a viscous
flow, so E decreases from step to step and a saddle is left along its unstable direction.
nu is halved after easy steps and doubled after failures; when it is small the last solve at
nu = 0 must converge, and its result is an equilibrium of the scene itself.
"""
import dataclasses
import logging

from . import compat, logs

log = logging.getLogger(__name__)

__all__ = ["RelaxationResult", "escape_saddle", "relax"]


@dataclasses.dataclass
class RelaxationResult:
    """What the relaxation did: steps, final viscosity, energies and whether it converged."""
    converged: bool
    steps: int
    failed_steps: int
    energy_start: float
    energy_end: float
    message: str
    stopped: str = ""  # why the descent ended before its final solve (steps, viscosity, time)
    energy_first: float = None  # E after the first converged proximal step (None: none converged)


# Newton iterations allowed to an early final solve (relax's `done`): one that needs more is
# not yet in its basin, and the descent goes on
EARLY_NEWTON = 8
# Newton iterations of one proximal step: a step that needs more is retried at twice the
# viscosity, which is cheaper than a long Newton that rarely converges
STEP_NEWTON = 15
SYMMETRIC_SIDES = 1e-11  # relative energy difference of u0 ± a·mode below which they mirror
INVARIANT_CHANGE = 0.25  # of a topological number (Lk changes by whole or half units)
NU_ESCAPE = 1.0e2  # viscosity that starts a descent from a saddle (no eigenvalue known)


def relax(formulation, solver, energy, nu_start=1.0e4, nu_stop=1.0e-3, max_steps=600,
          done=None, nu_max=1.0e12):
    """Descend from the current state to an equilibrium; `energy()` returns E [J].

    `done`, if given, is a test of a state (e.g. "below the saddle we left"): once the
    descent's state passes it, the final solve at nu = 0 is tried early, and its result is
    kept if it converges and passes the test too; else the descent goes on from where it was.
    The descent gives up when its proximal steps need a viscosity above `nu_max`: its steps
    are then too short to arrive anywhere (a bounded-cost attempt, e.g. a snap).
    """
    fm = formulation
    nu_c = fm.c["relaxation.viscosity"]
    nu, steps, failed, stopped = nu_start, 0, 0, f"the cap of {max_steps} steps"
    e_first = None
    next_try, gap = 0, 1
    e0 = energy()
    nu_c.value = 0.0
    if solver.is_equilibrium():  # the viscous flow does not move an equilibrium (e.g. a
        msg = "the start is already an equilibrium"  # state taken from another run)
        log.info("fem_ribbon: " + msg)
        return RelaxationResult(True, 0, 0, e0, e0, msg)
    try:
        while steps < max_steps and nu > nu_stop:
            steps += 1
            fm.anchor.x.array[:] = fm.u.x.array
            nu_c.value = nu
            saved = fm.u.x.array.copy()
            ok, its, res, _ = solver.solve(max_it=STEP_NEWTON)
            if not ok:
                fm.u.x.array[:] = saved  # SNES left its last trial state in u
                failed += 1
                nu *= 2.0
                if nu > nu_max:
                    stopped = f"nu = {nu:.3g}, above {nu_max:.3g}: the proximal steps kept failing"
                    break
                continue
            if e_first is None:
                e_first = energy()
            if its <= 5:
                nu *= 0.5
            if done is not None and steps >= next_try and done():
                kept = fm.u.x.array.copy()
                nu_c.value = 0.0
                if solver.solve(max_it=EARLY_NEWTON)[0] and done():
                    stopped = "an early final solve"
                    break
                fm.u.x.array[:] = kept  # too early: wait twice as long for the next try
                gap *= 2
                next_try = steps + gap
            if steps % 20 == 0:
                log.info(f"  relaxation step {steps}: nu = {nu:.3g}, E = {energy():.10g}, "
                         f"Newton {its}, residual {res:.2e}")
        if nu <= nu_stop:
            stopped = f"the viscosity nu = {nu:.3g} (small: near an equilibrium)"
        nu_c.value = 0.0
        saved = fm.u.x.array.copy()
        ok, its, res, reason = solver.solve()
        if not ok:
            fm.u.x.array[:] = saved
        msg = (f"relaxed in {steps} steps ({failed} retried), E {e0:.10g} -> {energy():.10g}"
               + _rise_note(e0, e_first, energy())
               if ok else f"relaxation stopped after {steps} steps: the final solve at nu = 0 "
               f"did not converge (SNES reason {reason}, residual {res:.3e}); the descent ended "
               f"at {stopped}")
    finally:
        nu_c.value = 0.0
    log.info("fem_ribbon: " + msg)
    return RelaxationResult(bool(ok), steps, failed, e0, energy(), msg, stopped, e_first)


# a rise of E by more than this (relative) is no round-off of a descent
RISE = 1e-12


def _rise_note(e0, e_first, e_end):
    """Why a relaxation can end above its start: a proximal step from a state that meets every
    constraint cannot raise E (that state competes in its minimisation), so a rise says the
    start did not meet them (a closure, a support, developability) and the first converged
    solve, which meets them, paid for it."""
    if not e_end > e0 + RISE * abs(e0):
        return ""
    first = "" if e_first is None else f"; E = {e_first:.10g} after the first converged step"
    if e_first is not None and e_end <= e_first + RISE * abs(e_first):
        first += ", descending from there"
    return (" (E rose: the start does not meet the constraints, and the first converged "
            f"solve, which meets them, raised E{first})")


def proximal_curvature(formulation, mode):
    """p = d²/da² of the proximal term (nu = 1) along `mode` (local array aligned with u):
    the viscosity's stiffness in the metric of the mode."""
    import dolfinx.fem as fem
    from mpi4py import MPI
    fm = formulation
    nu_c = fm.c["relaxation.viscosity"]
    u0, anchor0, nu0 = fm.u.x.array.copy(), fm.anchor.x.array.copy(), nu_c.value.copy()
    if getattr(fm, "_proximal_form", None) is None:
        # the formulation's own term (lagrangian.proximal, or the planar reduction's)
        fm._proximal_form = compat.form(fm.terms["proximal"])
    try:
        fm.anchor.x.array[:] = u0
        fm.u.x.array[:] = u0 + mode
        nu_c.value = 1.0
        half_p = fm.comm.allreduce(fem.assemble_scalar(fm._proximal_form), op=MPI.SUM)
    finally:
        fm.u.x.array[:], fm.anchor.x.array[:], nu_c.value = u0, anchor0, nu0
    return 2.0 * half_p  # the term is quadratic: its value at a = 1 is p/2


def _two_sided(fm, energy, u0, step):
    """Whether u0 ± step differ in energy beyond round-off.  At a saddle with a symmetry that
    maps the mode to its opposite (a band whose flat point sits on a vertex) they do not, and
    the two descents end on mirror images (up to the mesh's own slight asymmetry about the
    saddle): one stands for both.  At a generic saddle the cubic term of E along the mode
    tells the sides apart."""
    e = []
    for sign in (1.0, -1.0):
        fm.u.x.array[:] = u0 + sign * step
        e.append(energy())
    fm.u.x.array[:] = u0
    return abs(e[0] - e[1]) > SYMMETRIC_SIDES * max(abs(e[0]), abs(e[1]))


def escape_saddle(formulation, solver, energy, mode, amplitudes=(0.1, 1.0), eigenvalue=None,
                  invariant=None):
    """From a saddle, relax from u ± a·mode (a negative mode of the constrained Hessian, unit
    norm over the dofs) and keep the lower of the converged ends, for each amplitude a in turn
    until one ends below the saddle.

    Given the mode's `eigenvalue` λ < 0 in the dofs metric (H v = λ v, |v| = 1), the descent
    starts at the viscosity nu = 4|λ|/p (p: proximal_curvature), at which a proximal step
    multiplies the mode's amplitude by 1/(1 − |λ|/(nu p)) = 4/3: a weak saddle is then left in
    a few steps, where nu = 1e2 would first need many halvings down to about |λ|/p.

    An end whose `invariant()` (optional, e.g. the linking number) differs from the saddle's
    by INVARIANT_CHANGE or more is not kept: it is another topology, not a lower state.

    When E(u0 + a·mode) = E(u0 − a·mode) to round-off, only the + side is descended
    (_two_sided).  A symmetric start keeps a descent symmetric, so it can end on a saddle whose unstable
    mode breaks the symmetry; this leaves along that mode.  Returns the energies and
    whether E fell (by more than 1e-9 relative: a relaxation that comes back to the saddle
    has not left it); the state is the saddle again if it did not.
    """
    fm = formulation
    u0 = fm.u.x.array.copy()
    e_saddle = energy()
    best = None
    nu_start = NU_ESCAPE
    inv_saddle = invariant() if invariant is not None else None
    if eigenvalue is not None and eigenvalue < 0.0:
        p = proximal_curvature(fm, mode)
        if p > 0.0:
            nu_start = min(NU_ESCAPE, 4.0 * abs(eigenvalue) / p)
    for amplitude in amplitudes:
        for sign in (1.0, -1.0) if _two_sided(fm, energy, u0, amplitude * mode) else (1.0,):
            fm.u.x.array[:] = u0 + sign * amplitude * mode
            with logs.quiet():
                result = relax(fm, solver, energy, nu_start=nu_start,
                               done=lambda: energy() < e_saddle - 1e-9 * abs(e_saddle))
            # the + side unless the - side is lower beyond round-off: a symmetric pair of
            # branches must not be chosen by the last digit
            same = invariant is None or abs(invariant() - inv_saddle) < INVARIANT_CHANGE
            if result.converged and same and (best is None or
                                              result.energy_end < best[0] - 1e-9 * abs(best[0])):
                best = (result.energy_end, sign, amplitude, fm.u.x.array.copy())
        if best is not None and best[0] < e_saddle - 1e-9 * abs(e_saddle):
            fm.u.x.array[:] = best[3]
            log.info(f"fem_ribbon: left the saddle along its unstable mode: potential "
                     f"E {e_saddle:.10g} -> {best[0]:.10g}")
            return {"escaped": True, "energy_saddle": e_saddle, "energy": best[0],
                    "side": best[1], "amplitude": best[2]}
    fm.u.x.array[:] = u0
    log.info("fem_ribbon: the relaxations along the unstable mode came back to the saddle "
             "or did not converge; the saddle is kept (and reported)")
    return {"escaped": False, "energy_saddle": e_saddle}
