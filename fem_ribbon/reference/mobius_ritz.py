"""Ritz approximation of the elastic Möbius band in Sadowsky's model (narrow, naturally flat).

Unknowns: omega1(S) and eta(S) on 0 <= S <= L = 2 pi, each a sum of the anti-periodic modes
cos(k_m S), sin(k_m S), k_m = (2m+1) pi / L, m < M, plus eta0 sgn(sin(pi S / L)) in eta: a jump
of eta by 2 eta0 at the flat point S = 0 (U has no eta' term; the M-sequence without it shows
the 1/k coefficient decay of such a jump).  Coefficient layout: [a_cos, a_sin, b_cos, b_sin,
eta0], 4M + 1 numbers.  With omega2 = 0 and omega3 = eta omega1
the frame (d1, d2, d3) = R(q) (E1, E2, E3), E1 = e_y, E2 = e_z, E3 = e_x, obeys
q' = q (0, Omega)/2, Omega = omega3 E3 + omega1 E1, integrated from q(0) = 1 on a uniform grid
of n steps by the 4th-order two-point Gauss Magnus method (each step an exact rotation; the
product of the n step quaternions is a log-depth prefix scan, vectorised over a batch);
x(S) = int d3 by the end-corrected trapezoid rule (d3' = -omega1 d2), also 4th order.
Minimised: U = int omega1^2 (1 + eta^2)^2 dS (the project's energy is D W U / 2), subject to
closure, by SLSQP with constraint Jacobians from the complex step (exact for the discrete map).
Closure "full": x(L) = 0 and the vector part of q_t^* q(L), q_t = (0, 1, 0, 0) the half-turn
about e_x, vanishes; that vanishes only when R(L) = R_t exactly (a frame off by a half-turn
gives norm 1).  Symmetric ansatz (default): omega1 and eta odd in S (sine modes only), which
makes the band invariant under the half-turn about the axis through x(0) along d1(0) = e_y
(omega3 even, as a torsion must be); closure then reduces to x(L/2) and d2(L/2) being
parallel to e_y (4 conditions on the half band).  In both cases the reported residual is
the max of the 12 entries of R(L) - R_t and x(L) over the whole loop; the general ansatz
adds omega1(0) = 0, so S = 0 is the flat point in both.  Lk = Tw + Wr, Tw = int omega3 / 2 pi,
Wr by the Gauss double sum over the nodes of x.
Found (n = 2000): U = 18.917 (M = 4), 18.659 (6), 18.571 (8), 18.477 (12), 18.429 (16), Lk = 1/2,
eta(0-/+) = -/+ 1.5; general starts (M = 4) reach the same symmetric state.  The slow 1/k decay of
the coefficients (|eta| > 1 there, where Sadowsky's integrand is not convex) limits the accuracy.
"""
import logging
import math
import time

import numpy as np
from scipy.interpolate import CubicHermiteSpline
from scipy.optimize import brentq, minimize

log = logging.getLogger(__name__)

__all__ = ["solve", "assemble", "shift_to_flat_point", "writhe"]

L = 2.0 * np.pi
_P = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # columns E1, E2, E3
_GAUSS = 0.5 + np.array([-1.0, 1.0]) * np.sqrt(3.0) / 6.0


def _basis(S, M):
    """Anti-periodic modes (cos_0..cos_{M-1}, sin_0..sin_{M-1}) at S, shape (2M, len(S))."""
    kS = np.outer((2 * np.arange(M) + 1) * np.pi / L, np.asarray(S, float))
    return np.vstack([np.cos(kS), np.sin(kS)])


def _fields(c, S):
    """omega1, eta at S for coefficient rows c = [a_cos, a_sin, b_cos, b_sin, eta0] (..., 4M+1)."""
    B = _basis(S, c.shape[-1] // 4)
    m = B.shape[0]
    jump = np.sign(np.sin(np.pi * np.asarray(S, float) / L))   # +1 on (0, L), anti-periodic
    return c[..., :m] @ B, c[..., m:2 * m] @ B + c[..., -1:] * jump


def _qmul(p, q):
    """Hamilton product of quaternion arrays with the component (w, x, y, z) FIRST: (4, ...)."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.stack([pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw])


def _rot(q, v):
    """Rotate the fixed vector v (3,) by quaternions q (4, ...) -> (3, ...)."""
    w, u = q[0], q[1:]
    v = np.asarray(v, float).reshape((3,) + (1,) * (q.ndim - 1))
    t = 2.0 * _cross(u, v)
    return v + w * t + _cross(u, t)


def _cross(a, b):
    """Cross product along the leading axis."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _omega_body(c, S):
    """Body angular velocity Omega = omega3 E3 + omega1 E1 in E-coordinates (3, ..., len(S))."""
    w1, eta = _fields(c, S)
    return np.stack([eta * w1, w1, np.zeros_like(w1)])


def _prefix(e):
    """Prefix products Q_k = e_0 ... e_{k-1}, k = 0..n, of step quaternions e (4, ..., n)."""
    n = e.shape[-1]
    b = int(np.ceil(np.sqrt(n)))
    nb = -(-n // b)
    pad = np.zeros(e.shape[:-1] + (nb * b - n,), e.dtype)
    pad[0] = 1.0
    loc = np.concatenate([e, pad], -1).reshape(e.shape[:-1] + (nb, b))
    for j in range(1, b):                                # within blocks, all blocks at once
        loc[..., j] = _qmul(loc[..., j - 1], loc[..., j])
    pre = np.zeros_like(loc[..., 0])
    pre[0, ..., 0] = 1.0
    for k in range(1, nb):                               # across block totals
        pre[..., k] = _qmul(pre[..., k - 1], loc[..., k - 1, -1])
    q = _qmul(pre[..., None], loc).reshape(e.shape[:-1] + (nb * b,))[..., :n]
    one = np.zeros(e.shape[:-1] + (1,), e.dtype)
    one[0] = 1.0
    return np.concatenate([one, q], -1)


def _integrate(c, T, n):
    """Nodes S, quaternions q (4, ..., n+1) and positions x (3, ..., n+1) on [0, T], batch c."""
    h = T / n
    S = np.linspace(0.0, T, n + 1)
    O1, O2 = (_omega_body(c, S[:-1] + g * h) for g in _GAUSS)
    th = 0.5 * h * (O1 + O2) + np.sqrt(3.0) / 12.0 * h * h * _cross(O1, O2)
    t2 = np.sum(th * th, 0) / 4.0                        # (|theta|/2)^2, analytic for complex step
    cs, sn, term = np.zeros_like(t2), np.zeros_like(t2), np.ones_like(t2)
    for j in range(10):                                  # cos(t), sin(t)/t: series for |t| < 1/2
        cs, sn = cs + term / float(math.factorial(2 * j)), sn + term / float(math.factorial(2 * j + 1))
        term = -term * t2
    big = np.abs(t2) > 0.25
    if np.any(big):
        t = np.sqrt(t2[big])
        cs[big], sn[big] = np.cos(t), np.sin(t) / t
    q = _prefix(np.concatenate([cs[None], 0.5 * sn[None] * th]))
    w1 = _fields(c, S)[0]
    d3, d2 = _rot(q, _P[:, 2]), _rot(q, _P[:, 1])
    dd3 = -w1 * d2
    dx = 0.5 * h * (d3[..., :-1] + d3[..., 1:]) + h * h / 12.0 * (dd3[..., :-1] - dd3[..., 1:])
    x = np.concatenate([np.zeros_like(dx[..., :1]), np.cumsum(dx, -1)], -1)
    return S, q, x


def _closure(c, n, symmetric):
    """Closure residuals: 4 on the half band (symmetric) or omega1(0) and 6 on the full loop."""
    if symmetric:
        _, q, x = _integrate(c, L / 2, n // 2)
        d2 = _rot(q[..., -1], _P[:, 1])
        return np.stack([x[0, ..., -1], x[2, ..., -1], d2[0], d2[2]], -1)
    _, q, x = _integrate(c, L, n)
    qr = _qmul(np.array([0.0, -1.0, 0.0, 0.0]).reshape((4,) + (1,) * (q.ndim - 2)), q[..., -1])
    M = c.shape[-1] // 4
    return np.moveaxis(np.concatenate([qr[1:], x[..., -1], np.sum(c[..., :M], -1)[None]]), 0, -1)


def _energy(c, n):
    """U and its gradient by two-point Gauss quadrature on n cells of (0, L) (eta jumps at 0)."""
    S = (np.arange(n)[:, None] + _GAUSS).ravel() * L / n
    B = _basis(S, len(c) // 4)
    w1, eta = _fields(c, S)
    f = 1.0 + eta**2
    ge = 4 * w1**2 * f * eta
    g = L / (2 * n) * np.concatenate([B @ (2 * w1 * f**2), B @ ge, [np.sum(ge)]])
    return L / (2 * n) * np.sum(w1**2 * f**2), g


def writhe(x, t, h):
    """Gauss double sum (1/4 pi) sum_{i != j} (t_i x t_j).(x_i - x_j)/|x_i - x_j|^3 h^2."""
    wr = 0.0
    for i in range(0, len(x), 256):
        r = x[i:i + 256, None, :] - x[None, :, :]
        d = np.linalg.norm(r, axis=-1)
        np.fill_diagonal(d[:, i:], np.inf)
        wr += np.sum(np.einsum("ijk,ijk->ij", np.cross(t[i:i + 256, None, :], t[None, :, :]), r) / d**3)
    return wr * h * h / (4.0 * np.pi)


def assemble(c, n=2000):
    """Result dict (energy, closure, Tw, Wr, flat points, callables) for coefficients c."""
    c = np.asarray(c, float)
    S, q, x = _integrate(c, L, n)
    D = np.stack([_rot(q[:, -1], _P[:, i]) for i in range(3)], 1)
    res = np.max(np.abs(np.concatenate([(D - np.array([[0.0, 0, 1], [-1, 0, 0], [0, -1, 0]])).ravel(),
                                        x[:, -1]])))
    w1g, etag = _fields(c, (np.arange(n)[:, None] + _GAUSS).ravel() * L / n)
    tw = np.sum(w1g * etag) * L / (2 * n) / (2 * np.pi)
    d3 = _rot(q, _P[:, 2])
    wr = writhe(x[:, :-1].T, d3[:, :-1].T, L / n)
    qd = 0.5 * _qmul(q, np.concatenate([np.zeros_like(S)[None], _omega_body(c, S)]))
    qs, xs = CubicHermiteSpline(S, q, qd, axis=1), CubicHermiteSpline(S, x, d3, axis=1)
    fine = np.linspace(0.0, L, 20 * n + 1)
    w1f, w1 = _fields(c, fine)[0], lambda s: _fields(c, np.array([s]))[0][0]
    w1f[np.abs(w1f) < 1e-12] = 0.0
    flats = [a if w1f[k] == 0 else brentq(w1, a, fine[k + 1]) for k, a in enumerate(fine[:-1])
             if w1f[k] == 0 or w1f[k] * w1f[k + 1] < 0]
    return {"U": _energy(c, n)[0], "coefficients": c, "M": len(c) // 4, "n": n,
            "closure_residual": res, "Tw": tw, "Wr": wr, "Lk": tw + wr, "flat_points": flats,
            "eta_at_flat_points": [tuple(_fields(c, np.array([s - 1e-9, s + 1e-9]))[1]) for s in flats],
            "omega1": lambda s: _fields(c, np.atleast_1d(s))[0],
            "eta": lambda s: _fields(c, np.atleast_1d(s))[1],
            "quaternion": lambda s: (lambda v: v / np.linalg.norm(v, axis=0))(qs(np.atleast_1d(s))),
            "x": lambda s: xs(np.atleast_1d(s))}


def shift_to_flat_point(result, which=0):
    """Re-expand about the flat point S0 (omega1 = 0) and re-pose x(0) = 0, d = (e_y, e_z, e_x)."""
    c, M = result["coefficients"], result["M"]
    s0 = result["flat_points"][which]
    if abs(s0) < 1e-12:                                  # already there (always, with the jump term)
        return result
    if c[-1] != 0.0:
        raise ValueError("the eta jump is tied to S = 0; shift only a result with eta0 = 0")
    k = (2 * np.arange(M) + 1) * np.pi / L
    co, si = np.cos(k * s0), np.sin(k * s0)
    out = []
    for A, B in (c[:M], c[M:2 * M]), (c[2 * M:3 * M], c[3 * M:4 * M]):
        out += [A * co + B * si, B * co - A * si]        # f(S + S0) in the same modes
    return assemble(np.concatenate(out + [[0.0]]), result["n"])


def _put(c0, free, z):
    """Copy of c0 with entries at free replaced by z."""
    c = c0.copy()
    c[free] = z
    return c


def _local_solve(c0, free, n, symmetric, maxiter=500):
    """SLSQP from c0 over the free coefficients; returns (coefficients, success)."""
    c0, eps = np.asarray(c0, float), 1e-30
    full = lambda z: _put(c0, free, z)

    def cjac(z):
        cz = np.tile(full(z).astype(complex), (len(free), 1))
        cz[np.arange(len(free)), free] += 1j * eps
        return _closure(cz, n, symmetric).imag.T / eps

    with np.errstate(all="ignore"):
        r = minimize(lambda z: (lambda u, g: (u, g[free]))(*_energy(full(z), n)), c0[free], jac=True,
                     method="SLSQP", options={"maxiter": maxiter, "ftol": 1e-14},
                     constraints=[{"type": "eq", "fun": lambda z: _closure(full(z), n, symmetric),
                                   "jac": cjac}])
    return full(r.x), r.success


def solve(M=6, n=2000, starts=12, seed=0, symmetric=True, jump=True, verbose=False):
    """Multi-start Ritz/SLSQP minimisation of U under Möbius closure; lowest feasible result."""
    rng = np.random.default_rng(seed)
    free = np.r_[M:2 * M, 3 * M:4 * M] if symmetric else np.arange(4 * M)
    free = np.r_[free, 4 * M] if jump else free
    inits = []
    for k in range(starts):                              # structured first, then random
        c = np.zeros(4 * M + 1)
        if k < 4:                                        # omega1 ~ a sin(S/2) + ..., eta ~ eta0 + ...
            c[[M, M + 1 if M > 1 else M, 3 * M + 1 if M > 1 else 3 * M, 4 * M]] = \
                [(1.5, 1.0, -0.8, 0.6), (1.5, 1.0, 0.8, -0.6), (2.0, 0.5, -0.5, 1.0), (1.0, 1.5, 0.0, 0.5)][k]
        else:
            decay = np.tile(1.0 / (1.0 + np.arange(M)) ** 2, 4) * np.repeat([2.0, 2.0, 1.0, 1.0], M)
            c = np.r_[rng.normal(size=4 * M) * decay, rng.normal()]
        inits.append(_put(np.zeros(4 * M + 1), free, c[free]))
    best = None
    for k, c0 in enumerate(inits):
        c, ok = _local_solve(c0, free, n, symmetric)
        res, U = np.max(np.abs(_closure(c, n, symmetric))), _energy(c, n)[0]
        if verbose:
            log.info(f"start {k:2d}: U = {U:.8f}, closure = {res:.1e}, success = {ok}, eta0 = {c[-1]:+.4f}")
        if res < 1e-8 and U > 2 * np.pi - 1e-9 and (best is None or U < best[0]):
            best = (U, c)
    if best is None:
        raise RuntimeError("no feasible start converged")
    return assemble(best[1], n)


if __name__ == "__main__":
    from fem_ribbon import logs
    logs.configure()
    t0 = time.time()
    r = solve(M=6, verbose=True)
    print(f"M = {r['M']}, n = {r['n']}: U = {r['U']:.10f} (>= 2 pi = {2 * np.pi:.6f})")
    print(f"closure residual (max of 9 rotation + 3 position entries) = {r['closure_residual']:.2e}")
    print(f"Tw = {r['Tw']:.8f}, Wr = {r['Wr']:.8f}, Lk = {r['Lk']:.8f}")
    print(f"flat points S = {r['flat_points']}, eta(S -/+) there = {r['eta_at_flat_points']}")
    print(f"runtime {time.time() - t0:.1f} s")
