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


def relax(formulation, solver, energy, nu_start=1.0e4, nu_stop=1.0e-3, max_steps=600,
          report=print):
    """Descend from the current state to an equilibrium; `energy()` returns E [J]."""
    fm = formulation
    nu_c = fm.c["relaxation.viscosity"]
    nu, steps, failed = nu_start, 0, 0
    e0 = energy()
    try:
        while steps < max_steps and nu > nu_stop:
            steps += 1
            fm.anchor.x.array[:] = fm.u.x.array
            nu_c.value = nu
            saved = fm.u.x.array.copy()
            ok, its, res, _ = solver.solve()
            if not ok:
                fm.u.x.array[:] = saved  # SNES left its last trial state in u
                failed += 1
                nu *= 2.0
                if nu > 1e12:
                    break
                continue
            if its <= 5:
                nu *= 0.5
            if steps % 20 == 0:
                report(f"  relaxation step {steps}: nu = {nu:.3g}, E = {energy():.10g}, "
                       f"Newton {its}, residual {res:.2e}")
        nu_c.value = 0.0
        saved = fm.u.x.array.copy()
        ok, its, res, reason = solver.solve()
        if not ok:
            fm.u.x.array[:] = saved
        msg = (f"relaxed in {steps} steps ({failed} retried), E {e0:.10g} -> {energy():.10g}"
               if ok else f"relaxation stopped after {steps} steps: the final solve at nu = 0 "
               f"did not converge (SNES reason {reason}, residual {res:.3e})")
    finally:
        nu_c.value = 0.0
    report("fem_ribbon: " + msg)
    return RelaxationResult(bool(ok), steps, failed, e0, energy(), msg)


def escape_saddle(formulation, solver, energy, mode, amplitudes=(0.1, 1.0), report=print):
    """From a saddle, relax from u ± a·mode (a negative mode of the constrained Hessian, unit
    norm over the dofs) and keep the lower of the converged ends, for each amplitude a in turn
    until one ends below the saddle.

    A symmetric start keeps a descent symmetric, so it can end on a saddle whose unstable
    mode breaks the symmetry; this leaves along that mode both ways.  Returns the energies and
    whether E fell (by more than 1e-9 relative: a relaxation that comes back to the saddle
    has not left it); the state is the saddle again if it did not.
    """
    fm = formulation
    u0 = fm.u.x.array.copy()
    e_saddle = energy()
    best = None
    for amplitude in amplitudes:
        for sign in (1.0, -1.0):
            fm.u.x.array[:] = u0 + sign * amplitude * mode
            result = relax(fm, solver, energy, nu_start=1e2, report=lambda *a: None)
            # the + side unless the - side is lower beyond round-off: a symmetric pair of
            # branches must not be chosen by the last digit
            if result.converged and (best is None or
                                     result.energy_end < best[0] - 1e-9 * abs(best[0])):
                best = (result.energy_end, sign, amplitude, fm.u.x.array.copy())
        if best is not None and best[0] < e_saddle - 1e-9 * abs(e_saddle):
            fm.u.x.array[:] = best[3]
            report(f"fem_ribbon: left the saddle along its unstable mode: potential "
                   f"E {e_saddle:.10g} -> {best[0]:.10g}")
            return {"escaped": True, "energy_saddle": e_saddle, "energy": best[0],
                    "side": best[1], "amplitude": best[2]}
    fm.u.x.array[:] = u0
    report("fem_ribbon: the relaxations along the unstable mode came back to the saddle "
           "or did not converge; the saddle is kept (and reported)")
    return {"escaped": False, "energy_saddle": e_saddle}
