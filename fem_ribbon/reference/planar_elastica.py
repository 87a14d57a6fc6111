"""Independent reference: the fold of a clamped–clamped planar elastica whose end clamp turns.

A strip of bending stiffness B and length L, clamped at S = 0 and at S = L, the ends brought
Δ closer, is buckled into an arch; turning the end clamp by α about the normal of the plane of
the arch makes the arch snap at a fold α*(Δ/L).  The planar elastica, with θ the angle of the
tangent and m = B θ' the bending moment, in units of L and B,

    x' = cos θ,  z' = sin θ,  θ' = m,  m' = p sin θ − r cos θ

(p, r the components of the constant internal force, −R·e_x and R·e_z), is solved by scipy's
solve_bvp with θ(0) = 0, x(0) = z(0) = 0, x(1) = 1 − Δ/L, z(1) = 0, and the clamp moment m(0)
prescribed: α = θ(1) is then an output, and m(0) is a parameter that is monotonic through the
fold, where α(m(0)) has its extremum.  This file imports nothing of the finite-element code.
"""
import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import minimize_scalar

__all__ = ["arch", "end_rotation_fold"]


def _rhs(S, y, params):
    x, z, theta, m = y
    p, r = params
    return np.vstack([np.cos(theta), np.sin(theta), m, p * np.sin(theta) - r * np.cos(theta)])


def arch(m0, shortening, guess=None, tol=1e-10):
    """The arch with clamp moment m(0) = m0 [B/L] at end shortening Δ/L: (α, solution)."""
    def bc(ya, yb, params):
        return np.array([ya[0], ya[1], ya[2], ya[3] - m0, yb[0] - (1.0 - shortening), yb[1]])

    S = np.linspace(0.0, 1.0, 201)
    if guess is None:  # the first Euler mode of the clamped–clamped strip, upwards
        a = 2.0 * np.sqrt(shortening) / np.pi
        theta = a * np.pi * np.sin(2 * np.pi * S)
        y = np.vstack([S * (1.0 - shortening), a * (1 - np.cos(2 * np.pi * S)) / 2, theta,
                       np.gradient(theta, S)])
        params = np.array([4 * np.pi**2, 0.0])
    else:
        y, params = guess.sol(S), guess.p
    sol = solve_bvp(_rhs, bc, S, y, p=params, tol=tol, max_nodes=200000)
    if not sol.success:
        raise RuntimeError(f"solve_bvp failed at m0 = {m0}: {sol.message}")
    return float(sol.sol(1.0)[2]), sol


def end_rotation_fold(shortening, direction=1.0, step=0.1):
    """α* of the fold [rad] and the clamp moment m(0) there [B/L], for an arch shortened by
    Δ/L = shortening and its end clamp turned by α of the sign `direction`: m(0) is stepped
    from the symmetric arch (each solve starting from the last) until α stops growing, then
    the extremum is refined by a bounded Brent search."""
    m = _moment_at_rest(shortening)
    alpha, sol = arch(m, shortening)
    history = [(m, direction * alpha, sol)]
    while True:
        m += direction * step
        alpha, sol = arch(m, shortening, history[-1][2])
        history.append((m, direction * alpha, sol))
        if history[-1][1] < history[-2][1]:
            break
    (lo, _, sol_lo), (hi, _, _) = history[-3], history[-1]
    cache = {"sol": sol_lo}

    def minus_alpha(m0):
        a, s = arch(m0, shortening, cache["sol"])
        cache["sol"] = s
        return -direction * a

    res = minimize_scalar(minus_alpha, bounds=sorted((lo, hi)), method="bounded",
                          options={"xatol": 1e-9})
    return -direction * res.fun, float(res.x)


def _moment_at_rest(shortening):
    """m(0) of the symmetric arch (α = 0), from a solve with θ(1) = 0 imposed."""
    def bc(ya, yb, params):
        return np.array([ya[0], ya[1], ya[2], yb[2], yb[0] - (1.0 - shortening), yb[1]])

    S = np.linspace(0.0, 1.0, 201)
    a = 2.0 * np.sqrt(shortening) / np.pi
    theta = a * np.pi * np.sin(2 * np.pi * S)
    y = np.vstack([S * (1.0 - shortening), a * (1 - np.cos(2 * np.pi * S)) / 2, theta,
                   np.gradient(theta, S)])
    sol = solve_bvp(_rhs, bc, S, y, p=np.array([4 * np.pi**2, 0.0]), tol=1e-10, max_nodes=200000)
    if not sol.success:
        raise RuntimeError(f"solve_bvp failed for the symmetric arch: {sol.message}")
    return float(sol.sol(0.0)[3])
