"""Bridge: solve a finite-element clamped-strip scene again with the independent solve_bvp.

Only the starting guess and the problem data come from the finite-element run; the equations,
discretization and solver are those of fem_ribbon.reference.wunderlich_bvp.
"""
import numpy as np

from .. import kinematics as kin
from .wunderlich_bvp import ClampedEnds, factor, solve_clamped_wunderlich

__all__ = ["bvp_from_simulation"]


def bvp_from_simulation(sim, tol=1e-8, n_guess=401):
    """solve_bvp for the scene of a converged clamped–clamped Wunderlich Simulation."""
    scene = sim.formulation.user_scene  # the sampler answers in its units
    r, end = scene.ribbon, scene.end
    # a ramped end pose is the last step's (its values are recorded in the user's units)
    last = sim.summary["observables"][-1] if sim.summary.get("observables") else {}
    displacement = np.ravel(last.get("end.displacement", end.displacement))
    angle = float(np.ravel(last.get("end.rotation_angle", end.rotation_angle))[0])
    prm = ClampedEnds(r.length, r.width, r.bending_modulus,
                      tuple(np.array([r.length, 0.0, 0.0]) + displacement),
                      kin.rotation_quaternion(end.rotation_axis, angle))
    S = np.linspace(0.0, r.length, n_guess)
    v = sim.sampler.at(S)
    q = v["q"] / np.linalg.norm(v["q"], axis=1)[:, None]
    eta, W, D = v["eta"], r.width, r.bending_modulus
    u = np.gradient(eta, S) * W  # only a guess for p = ∂e/∂eta'
    p = 0.5 * D * W * W * (1 + eta**2) ** 2 * v["omega"][:, 0] ** 2 * factor(u)[1]
    guess = np.vstack([v["x"].T, q.T, v["M_spatial"].T, v["R"].T, eta, p])
    return solve_clamped_wunderlich(prm, S, guess, tol=tol), v
