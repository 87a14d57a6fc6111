"""Independent reference: scipy's solve_bvp on the Wunderlich ribbon equations, clamped ends.

A second discretization of the same equilibrium as the finite elements, written from the
strong form: eq:classicalKirchhoffEquilibrium (R' = 0, M' + d3 × R = 0, x' = d3), the
constitutive law eq:constit-final and the eta equation eq:equilibrium-repeat, as a first-order
system in y = (x[3], q[4], M[3] spatial, R[3], eta, p = ∂e/∂eta').  It imports nothing of the
finite-element code; a finite-element state may serve as the starting guess only.
Energy density e = (D W/2) omega1² (1+eta²)² f(u), u = eta' W, eq:Energy5.
"""
import dataclasses

import numpy as np
from scipy.integrate import solve_bvp

__all__ = ["factor", "ClampedEnds", "BVPSolution", "solve_clamped_wunderlich"]

_X, _Q, _M, _R, _ETA, _P = slice(0, 3), slice(3, 7), slice(7, 10), slice(10, 13), 13, 14
_E = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])  # reference E1, E2, E3
_SERIES = 0.5


def factor(u):
    """f(u) = ln((1+u/2)/(1-u/2))/u and its first two derivatives (series for |u| < 0.5)."""
    u = np.asarray(u, dtype=float)
    small = np.abs(u) < _SERIES
    n = np.arange(20)[:, None]
    a = (0.5 * u[small])[None, :]
    c = 1.0 / (2 * n + 1)
    f_s = np.sum(c * a ** (2 * n), axis=0)
    f1_s = np.sum(c * n * a ** np.maximum(2 * n - 1, 0), axis=0)          # d/du: 2n a^(2n-1)/2
    f2_s = np.sum(c * n * (2 * n - 1) * a ** np.maximum(2 * n - 2, 0), axis=0) / 2.0
    ub = np.where(small, 1.0, u)
    A = 2.0 * np.arctanh(0.5 * ub)
    A1 = 1.0 / (1.0 - 0.25 * ub**2)
    A2 = 0.5 * ub * A1**2
    f, f1, f2 = A / ub, A1 / ub - A / ub**2, A2 / ub - 2 * A1 / ub**2 + 2 * A / ub**3
    f[small], f1[small], f2[small] = f_s, f1_s, f2_s
    return f, f1, f2


def _qmul(a, b):
    a0, av, b0, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[a0 * b0 - np.sum(av * bv, axis=0)],
                           a0 * bv + b0 * av + np.cross(av, bv, axis=0)])


def _directors(q):
    q = q / np.linalg.norm(q, axis=0)
    w, v = q[0], q[1:]
    out = []
    for e in _E:
        e = e[:, None]
        out.append((w**2 - np.sum(v * v, axis=0)) * e + 2 * np.sum(v * e, axis=0) * v
                   + 2 * w * np.cross(v, e, axis=0))
    return out


@dataclasses.dataclass(frozen=True)
class ClampedEnds:
    """Data [SI]: length L, width W, bending modulus D, end position x_L, end quaternion q_L."""
    length: float
    width: float
    D: float
    x_end: tuple
    q_end: tuple


def _strains(y, prm):
    """omega1 and u from (a, p): a = ∂e/∂omega1 = M1 + eta M3 (eq:constit-final), p = ∂e/∂eta'."""
    d = _directors(y[_Q])
    m = [np.sum(y[_M] * di, axis=0) for di in d]
    eta, p = y[_ETA], y[_P]
    g = (1.0 + eta**2) ** 2
    a = m[0] + eta * m[2]
    target = 2.0 * prm.D * g * p / a**2  # = f'(u)/f(u)², increasing in u
    u = np.zeros_like(eta)
    for _ in range(60):  # safeguarded Newton; omega1 stays away from 0 in the cases used
        f, f1, f2 = factor(u)
        phi, dphi = f1 / f**2, f2 / f**2 - 2 * f1**2 / f**3
        step = (phi - target) / dphi
        u = np.clip(u - step, -1.999999, 1.999999)
        if np.max(np.abs(step)) < 1e-15:
            break
    f, f1, _ = factor(u)
    omega1 = a / (prm.D * prm.width * g * f)
    return d, m, omega1, u, f


def _rhs(S, y, prm):
    d, m, omega1, u, f = _strains(y, prm)
    eta = y[_ETA]
    dy = np.zeros_like(y)
    dy[_X] = d[2]
    body = np.array([np.zeros_like(eta), eta * omega1, omega1, np.zeros_like(eta)])  # ω3 e_x + ω1 e_y
    dy[_Q] = 0.5 * _qmul(y[_Q], body)
    dy[_M] = np.cross(y[_R], d[2], axis=0)
    dy[_ETA] = u / prm.width
    e = 0.5 * prm.D * prm.width * (1 + eta**2) ** 2 * omega1**2 * f
    dy[_P] = e * 4.0 * eta / (1.0 + eta**2) - m[2] * omega1
    return dy


def _bc(ya, yb, prm):
    qL = np.asarray(prm.q_end, float)
    rel = _qmul((qL * [1, -1, -1, -1])[:, None], yb[_Q][:, None])[:, 0]
    return np.concatenate([ya[_X], ya[_Q] - [1.0, 0.0, 0.0, 0.0], [ya[_ETA]],
                           yb[_X] - np.asarray(prm.x_end), rel[1:], [yb[_ETA]]])


@dataclasses.dataclass
class BVPSolution:
    """solve_bvp result: energy E [J], end force R [N], and the sol object."""
    energy: float
    R: np.ndarray
    max_abs_u: float
    n_nodes: int
    message: str
    sol: object


def solve_clamped_wunderlich(prm, S, guess, tol=1e-9, max_nodes=200000):
    """Solve from a starting guess y (15, len(S)); raises RuntimeError if solve_bvp fails."""
    res = solve_bvp(lambda s, y: _rhs(s, y, prm), lambda a, b: _bc(a, b, prm), S, guess,
                    tol=tol, bc_tol=tol, max_nodes=max_nodes)
    if res.status != 0:
        raise RuntimeError(f"solve_bvp failed (status {res.status}): {res.message}")
    x, w = np.polynomial.legendre.leggauss(8)
    nodes = res.x
    h = np.diff(nodes)
    Sq = (nodes[:-1, None] + 0.5 * h[:, None] * (x[None, :] + 1)).ravel()
    wq = (0.5 * h[:, None] * w[None, :]).ravel()
    y = res.sol(Sq)
    _, _, omega1, u, f = _strains(y, prm)
    e = 0.5 * prm.D * prm.width * (1 + y[_ETA] ** 2) ** 2 * omega1**2 * f
    return BVPSolution(float(np.sum(wq * e)), res.y[_R][:, 0], float(np.max(np.abs(u))),
                       len(nodes), res.message, res)
