"""Independent reference: the pinned–pinned planar elastica under end shortening, by solve_bvp.

The strip of stiffness B and length L, pinned at S = 0 and S = L, the pins brought Δ closer.
In units of L and B, with θ the tangent's angle and m = B θ' the bending moment,

    x' = cos θ,  z' = sin θ,  θ' = m,  m' = −p sin θ − r cos θ

(p the compressive end force along the chord, r its transverse part, both unknown
parameters), with x(0) = z(0) = 0, m(0) = m(1) = 0, x(1) = 1 − Δ/L, z(1) = 0.  A path of
shortenings is solved in order, each from the last solution; the first from the first Euler
mode θ = α cos(π S) with α = 2 √(Δ/L) (its small-amplitude shortening).  This file imports
nothing of the finite-element code and not the closed form (fem_ribbon.exact), which it is
compared with.
"""
import numpy as np
from scipy.integrate import solve_bvp

__all__ = ["pinned_path"]


def _rhs(S, y, params):
    x, z, theta, m = y
    p, r = params
    return np.vstack([np.cos(theta), np.sin(theta), m, -p * np.sin(theta) - r * np.cos(theta)])


def _euler_mode(S, shortening):
    """The first buckling mode, its amplitude from Δ/L ≈ α²/4, and p = π² (P = P_E)."""
    a = 2.0 * np.sqrt(shortening)
    y = np.vstack([S * (1.0 - shortening), a / np.pi * np.sin(np.pi * S), a * np.cos(np.pi * S),
                   -a * np.pi * np.sin(np.pi * S)])
    return y, np.array([np.pi**2, 0.0])


def pinned_path(shortenings, tol=1e-8, n_guess=41, max_nodes=100000):
    """Solve at each Δ/L of `shortenings` (increasing, > 0): a list of dicts with alpha [rad]
    (the rotation of the pin at S = 0), P_over_PE = p/π², Delta_over_L, deflection_over_L
    (|z| at S = L/2) and the mesh size; raises RuntimeError if a solve fails."""
    S = np.linspace(0.0, 1.0, n_guess)
    guess, params = _euler_mode(S, shortenings[0])
    out = []
    for d in shortenings:
        def bc(ya, yb, prm, d=d):
            return np.array([ya[0], ya[1], ya[3], yb[3], yb[0] - (1.0 - d), yb[1]])

        sol = solve_bvp(_rhs, bc, S, guess, p=params, tol=tol, bc_tol=tol, max_nodes=max_nodes)
        if not sol.success:
            raise RuntimeError(f"solve_bvp failed at Delta/L = {d}: {sol.message}")
        S, guess, params = sol.x, sol.y, sol.p
        out.append({"alpha": float(abs(sol.y[2, 0])), "P_over_PE": float(sol.p[0] / np.pi**2),
                    "Delta_over_L": float(d),
                    "deflection_over_L": float(abs(sol.sol(0.5)[1])), "nodes": int(len(sol.x))})
    return out
