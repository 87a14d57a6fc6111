"""Collocation (scipy solve_bvp) reference for a clamped Wunderlich ribbon twisted about its axis.

The strip is clamped at both ends, the far end brought to x(L) = (L − Delta, 0, 0) and turned by
`twist` about e_x, starting from the planar clamped elastica.  These solutions cross
omega1 = 0 four times with p = ∂e/∂eta' ≠ 0, so |eta' W| reaches 2 there (the generatrices fan
through a point of the edge, as in Korte, Starostin & van der Heijden 2011); the solver works
in s = artanh(eta' W / 2) and stretches the arc length near those points.  Measured:
E = 1.139470759692 (Delta = 0.1 L, twist = pi/4) and 3.927156420738 (0.3 L, pi/2), W = 0.1 L,
D = 1, to about 12 digits.  The finite elements do not yet reach these states (they keep
|eta' W| < 2 everywhere); this module is the reference for when they do.
`fem_ribbon.reference.wunderlich_bvp` is the general-end-pose reference used by the tests.
"""

import dataclasses
import logging
import time

import numpy as np
from scipy.integrate import solve_bvp
from scipy.special import j0, j1

_log = logging.getLogger(__name__)

__all__ = [
    "wunderlich_factor",
    "wunderlich_factor_d1",
    "wunderlich_factor_d2",
    "ClampedStripSolution",
    "solve_clamped_strip",
    "check_solution",
    "state_from_fields",
]

# Below this |u| the closed forms lose digits to cancellation; the series in
# t = u/2 converges like 0.25**n there, so 40 terms reach round-off.
_SERIES_SWITCH = 1.0
_SERIES_TERMS = 40
# s = artanh(u/2) -> infinity where a -> 0 at an inflection with p != 0 (the
# fan point, u -> +-2). Work with s, never with u, and cap it at 300
# (sinh(600) is finite): the cap then acts only where |a| < 1e-120, so the
# right-hand side stays smooth on every resolvable scale.
_S_MAX = 300.0
_S_SERIES = 0.5
_NEWTON_ITER = 40

# State layout: x(3), q(4), M(3), R(3), eta, p.
_X, _Q, _M, _R, _ETA, _P = slice(0, 3), slice(3, 7), slice(7, 10), slice(10, 13), 13, 14
_NSTATE = 15


# ----------------------------------------------------------------------------
# Wunderlich factor f(u) = (1/u) ln((1+u/2)/(1-u/2)) = artanh(t)/t, t = u/2
# ----------------------------------------------------------------------------

def _series(t2, coef):
    """Evaluate sum_n coef[n] * t2**n by Horner's rule."""
    out = np.zeros_like(t2)
    for c in coef[::-1]:
        out = out * t2 + c
    return out


def _n():
    """Series indices n = 0 .. _SERIES_TERMS-1."""
    return np.arange(_SERIES_TERMS, dtype=float)


def _split(u):
    """Return u as a float array, t = u/2 and the mask where the series is used."""
    u = np.asarray(u, dtype=float)
    if np.any(np.abs(u) >= 2.0):
        raise ValueError("Wunderlich factor needs |u| < 2 (|eta' W| < 2)")
    return u, 0.5 * u, np.abs(u) < _SERIES_SWITCH


def wunderlich_factor(u):
    """f(u) = ln((1+u/2)/(1-u/2))/u, dimensionless, f(0) = 1, |u| < 2."""
    u, t, small = _split(u)
    n = _n()
    out = np.empty_like(u)
    out[small] = _series(t[small] ** 2, 1.0 / (2 * n + 1))
    tb = t[~small]
    out[~small] = np.arctanh(tb) / tb
    return out


def wunderlich_factor_d1(u):
    """f'(u), exact at u = 0 (odd series), |u| < 2."""
    u, t, small = _split(u)
    n = _n()[1:]
    out = np.empty_like(u)
    ts = t[small]
    # f'(u) = (1/2) sum_n 2n t^(2n-1)/(2n+1)
    out[small] = 0.5 * ts * _series(ts ** 2, 2 * n / (2 * n + 1))
    tb = t[~small]
    out[~small] = 0.5 * (1.0 / (tb * (1 - tb ** 2)) - np.arctanh(tb) / tb ** 2)
    return out


def wunderlich_factor_d2(u):
    """f''(u), exact at u = 0 (f''(0) = 1/6), |u| < 2."""
    u, t, small = _split(u)
    n = _n()[1:]
    out = np.empty_like(u)
    # f''(u) = (1/4) sum_n 2n(2n-1) t^(2n-2)/(2n+1)
    out[small] = 0.25 * _series(t[small] ** 2, 2 * n * (2 * n - 1) / (2 * n + 1))
    tb = t[~small]
    w = 1 - tb ** 2
    out[~small] = 0.25 * (2 * np.arctanh(tb) / tb ** 3
                          - 2 * (1 - 2 * tb ** 2) / (tb ** 2 * w ** 2))
    return out


# ----------------------------------------------------------------------------
# Legendre inversion (a, p) -> (omega1, u)
# ----------------------------------------------------------------------------
# With s = artanh(u/2): f = s coth(s), u = 2 tanh(s), and
#   h(u) = f'(u)/f(u)^2 = -(1/f)'(u) = (sinh 2s - 2s)/(4 s^2)
#        = sum_{k>=1} 2^(2k-1) s^(2k-1)/(2k+1)!
# has only positive odd-power coefficients: h is odd and strictly increasing
# in s, and s -> u is increasing, so h is strictly monotone on u in (-2, 2)
# and p/a^2 = (W / (2 c)) h(u), c = D W (1+eta^2)^2, has one root u.

def _h_series_coef():
    """Coefficients of h(s)/s and of h'(s) in powers of s^2."""
    k = np.arange(1, 16, dtype=float)
    fact = np.array([float(np.prod(np.arange(1, 2 * kk + 2))) for kk in k])
    c_h = 2.0 ** (2 * k - 1) / fact
    return c_h, c_h * (2 * k - 1)


_H_COEF, _DH_COEF = _h_series_coef()


def _h_and_dh(s):
    """h(s) = (sinh 2s - 2s)/(4 s^2) and dh/ds for s >= 0."""
    small = s < _S_SERIES
    h = np.empty_like(s)
    dh = np.empty_like(s)
    ss = s[small]
    h[small] = ss * _series(ss ** 2, _H_COEF)
    dh[small] = _series(ss ** 2, _DH_COEF)
    sb = s[~small]
    h[~small] = (np.sinh(2 * sb) - 2 * sb) / (4 * sb ** 2)
    dh[~small] = ((np.cosh(2 * sb) - 1) * sb - (np.sinh(2 * sb) - 2 * sb)) / (2 * sb ** 3)
    return h, dh


_RHO_MAX = float(_h_and_dh(np.array([_S_MAX]))[0][0])


def _solve_h(rho):
    """Solve h(s) = rho for s (odd in rho, |s| <= _S_MAX) by Newton in ln s."""
    r = np.minimum(np.abs(rho), _RHO_MAX)
    pos = r > 0
    rp = r[pos]
    target = np.log(rp)
    # h(e^sigma) = sum_k c_k exp((2k-1) sigma), c_k > 0, is log-convex, so
    # Newton on ln h(e^sigma) = ln rho lands right of the root after one step
    # and then decreases monotonically to it. h(s) >= s/3 puts 3 rho right of
    # the root; for rho > 1 start from the asymptote h ~ exp(2s)/(8 s^2).
    s0 = np.where(rp < 1.0, 3 * rp, 0.5 * np.log(8 * rp) + np.log1p(np.log1p(rp)))
    sigma = np.log(np.minimum(s0, _S_MAX))
    sigma_max = np.log(_S_MAX)
    polish = False
    for _ in range(_NEWTON_ITER):
        s = np.exp(sigma)
        h, dh = _h_and_dh(s)
        step = (np.log(h) - target) * h / (s * dh)
        sigma = np.minimum(sigma - step, sigma_max)
        if polish:
            break
        # quadratic convergence: one more step after 1e-9 reaches round-off
        polish = bool(np.all(np.abs(step) < 1e-9))
    out = np.zeros_like(r)
    out[pos] = np.exp(sigma)
    return np.sign(rho) * out


def _invert(a, p, eta, width, D):
    """(a = de/domega1, p = de/deta') -> (omega1 [1/length], s = artanh(eta' W / 2))."""
    c = D * width * (1 + eta ** 2) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = 2 * c * p / (width * a ** 2)
    # a = p = 0 (an inflection point hit exactly) leaves u free: take u = 0;
    # a = 0 alone means u -> +-2 and omega1 -> 0, which the clip reproduces.
    rho = np.where(np.isnan(rho), 0.0, rho)
    rho = np.clip(rho, -_RHO_MAX, _RHO_MAX)
    s = _solve_h(rho)
    f = _f_of_s(s)
    return a / (c * f), s


def _f_of_s(s):
    """f = s coth s, the Wunderlich factor written with s = artanh(u/2)."""
    small = np.abs(s) < 1e-4
    out = np.empty_like(s)
    # s/tanh(s) has no cancellation, only 0/0 at s = 0: 1 + s^2/3 covers it.
    out[small] = 1 + s[small] ** 2 / 3
    sb = s[~small]
    out[~small] = sb / np.tanh(sb)
    return out


# ----------------------------------------------------------------------------
# Quaternions (scalar first), arrays of shape (4, n)
# ----------------------------------------------------------------------------

def _qmul(q, r):
    """Hamilton product q * r."""
    w1, x1, y1, z1 = q
    w2, x2, y2, z2 = r
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _directors(q):
    """Directors d1 = R(q) e_y, d2 = R(q) e_z, d3 = R(q) e_x of a (normalised) q."""
    w, x, y, z = q / np.sqrt(np.sum(q ** 2, axis=0))
    d3 = np.array([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)])
    d1 = np.array([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)])
    d2 = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    return d1, d2, d3


def _twist_quaternion(twist):
    """Quaternion of a rotation by `twist` [rad] about e_x."""
    return np.array([np.cos(0.5 * twist), np.sin(0.5 * twist), 0.0, 0.0])


# ----------------------------------------------------------------------------
# The first-order system
# ----------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _Params:
    """Problem data: length, width [length], D [energy], end shortening, twist [rad]."""

    length: float
    width: float
    D: float
    end_shortening: float
    twist: float


def _local(y, prm):
    """Pointwise strains and stresses from the state: dict of arrays."""
    d1, d2, d3 = _directors(y[_Q])
    M = y[_M]
    eta, p = y[_ETA], y[_P]
    m1, m2, m3 = (np.sum(M * d, axis=0) for d in (d1, d2, d3))
    a = m1 + eta * m3  # a = de/domega1 (eq:constit-final)
    omega1, s = _invert(a, p, eta, prm.width, prm.D)
    c = prm.D * prm.width * (1 + eta ** 2) ** 2
    e = 0.5 * c * omega1 ** 2 * _f_of_s(s)
    return dict(d1=d1, d2=d2, d3=d3, m1=m1, m2=m2, m3=m3, a=a, omega1=omega1,
                u=2 * np.tanh(s), s=s, e=e, eta=eta, p=p)


def _rhs(y, prm):
    """dy/dS for the Kirchhoff + Wunderlich system (no distributed loads)."""
    loc = _local(y, prm)
    eta, omega1, m3 = loc["eta"], loc["omega1"], loc["m3"]
    R = y[_R]
    dy = np.empty_like(y)
    dy[_X] = loc["d3"]
    # body angular velocity in (e_x, e_y, e_z): omega3 e_x + omega1 e_y + omega2 e_z
    wb = np.array([np.zeros_like(eta), eta * omega1, omega1, np.zeros_like(eta)])
    dy[_Q] = 0.5 * _qmul(y[_Q], wb)
    dy[_M] = np.cross(R, loc["d3"], axis=0)  # M' + d3 x R = 0
    dy[_R] = 0.0
    dy[_ETA] = loc["u"] / prm.width
    # p' = de/deta - M3 omega1, with de/deta = e * 4 eta/(1+eta^2)
    dy[_P] = loc["e"] * 4 * eta / (1 + eta ** 2) - m3 * omega1
    return dy


def _bc(ya, yb, prm):
    """Clamped-clamped conditions (15)."""
    qL = _twist_quaternion(prm.twist)
    qL_conj = qL * np.array([1, -1, -1, -1])
    rel = _qmul(qL_conj[:, None], yb[_Q][:, None])[:, 0]
    xL = np.array([prm.length - prm.end_shortening, 0.0, 0.0])
    return np.concatenate([ya[_X], ya[_Q] - np.array([1.0, 0, 0, 0]), [ya[_ETA]],
                           yb[_X] - xL, rel[1:], [yb[_ETA]]])


# ----------------------------------------------------------------------------
# Starting state: planar clamped-clamped elastica (eta = 0, twist = 0)
# ----------------------------------------------------------------------------

def _amplitude_for_shortening(delta_over_length):
    """Amplitude b of theta = b sin(2 pi S/L) with 1 - J0(b) = Delta/L (Newton)."""
    b = 2 * np.sqrt(delta_over_length)
    for _ in range(50):
        b -= (1 - j0(b) - delta_over_length) / j1(b)
    return b


def _elastica_guess(prm, S):
    """Approximate planar buckled state theta = b sin(2 pi S/L) in the x-z plane."""
    L = prm.length
    k = 2 * np.pi / L
    b = _amplitude_for_shortening(prm.end_shortening / L)
    theta = b * np.sin(k * S)
    # d3 = (cos theta, 0, sin theta): rotation by phi = -theta about e_y
    Y = np.zeros((_NSTATE, S.size))
    fine = np.linspace(0.0, L, 20001)
    th_f = b * np.sin(k * fine)
    xs = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(fine) * (np.cos(th_f[1:]) + np.cos(th_f[:-1])))])
    zs = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(fine) * (np.sin(th_f[1:]) + np.sin(th_f[:-1])))])
    # the guess need not close exactly; scale x so that x(L) = L - Delta
    Y[0] = np.interp(S, fine, xs) * (L - prm.end_shortening) / xs[-1]
    Y[2] = np.interp(S, fine, zs)
    Y[3] = np.cos(-0.5 * theta)
    Y[5] = np.sin(-0.5 * theta)
    B = prm.D * prm.width
    # omega1 = -theta', M = m1 d1 = B omega1 e_y
    Y[8] = -B * b * k * np.cos(k * S)
    # Galerkin estimate of the compressive load of the mode
    Y[10] = -B * k ** 2 * b / (2 * j1(b))
    return Y


# ----------------------------------------------------------------------------
# Starting from given fields (e.g. a finite-element solution)
# ----------------------------------------------------------------------------

def _quaternion_from_frames(d1, d2, d3):
    """Unit quaternions (4, n) of frames d_i = R(q) E_i, (n, 3) arrays, sign kept continuous."""
    # R(q) = [d1 d2 d3] P^T, P = [e_y e_z e_x]: the columns of R are d3, d1, d2
    Rm = np.stack([d3, d1, d2], axis=-1)
    r = lambda i, j: Rm[:, i, j]  # noqa: E731 (matrix entry shorthand)
    tr = r(0, 0) + r(1, 1) + r(2, 2)
    # Shepperd: four algebraically equal formulas, use the best-conditioned one
    cand = np.stack([
        [1 + tr, r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1)],
        [r(2, 1) - r(1, 2), 1 + 2 * r(0, 0) - tr, r(0, 1) + r(1, 0), r(0, 2) + r(2, 0)],
        [r(0, 2) - r(2, 0), r(0, 1) + r(1, 0), 1 + 2 * r(1, 1) - tr, r(1, 2) + r(2, 1)],
        [r(1, 0) - r(0, 1), r(0, 2) + r(2, 0), r(1, 2) + r(2, 1), 1 + 2 * r(2, 2) - tr],
    ])  # (4 formulas, 4 components, n)
    best = np.argmax(np.stack([cand[k, k] for k in range(4)]), axis=0)
    q = cand[best, :, np.arange(best.size)]  # (n, 4)
    q /= np.linalg.norm(q, axis=1)[:, None]
    # q and -q are the same frame: keep the branch continuous from q(0) ~ (1,0,0,0)
    sign = np.ones(q.shape[0])
    for i in range(1, q.shape[0]):
        sign[i] = sign[i - 1] * (1.0 if q[i] @ q[i - 1] >= 0 else -1.0)
    q *= sign[:, None]
    if q[0, 0] < 0:
        q = -q
    return q.T


def state_from_fields(S, x, d1, d2, d3, eta, width, D, R=None, M=None):
    """Collocation state (15, n) from sampled fields: S (n,), x, d_i (n, 3), eta (n,), M (n, 3)."""
    S = np.asarray(S, dtype=float)
    x, d1, d2, d3 = (np.asarray(v, dtype=float) for v in (x, d1, d2, d3))
    eta = np.asarray(eta, dtype=float)
    Y = np.zeros((_NSTATE, S.size))
    Y[_X] = x.T
    Y[_Q] = _quaternion_from_frames(d1, d2, d3)
    Y[_ETA] = eta
    # strains by finite differences of the sampled fields: d3' = -omega1 d2
    omega1 = -np.sum(np.gradient(d3, S, axis=0) * d2, axis=1)
    u = np.clip(width * np.gradient(eta, S), -1.999, 1.999)
    c = D * width * (1 + eta ** 2) ** 2
    Y[_P] = 0.5 * width * c * omega1 ** 2 * wunderlich_factor_d1(u)
    if R is None or M is None:
        # the wrench is not a kinematic field: fit it to the constitutive law
        a = c * omega1 * wunderlich_factor(u)
        R, M0 = _fit_wrench(x, d1, d3, eta, a)
        M = M0[None, :] + np.cross(R, x - x[0])
    Y[_R] = np.asarray(R, dtype=float)[:, None]
    Y[_M] = np.asarray(M, dtype=float).T
    return Y


def _fit_wrench(x, d1, d3, eta, a):
    """Least-squares (R, M(0)) from M(S) = M0 + R x (x - x0) and M.(d1 + eta d3) = a."""
    g = d1 + eta[:, None] * d3
    # (R x dx).g = R.(dx x g): linear in the six unknowns (M0, R)
    A = np.hstack([g, np.cross(x - x[0], g)])
    sol, *_ = np.linalg.lstsq(A, a, rcond=None)
    return sol[3:], sol[:3]


# ----------------------------------------------------------------------------
# Arc-length stretching about the inflection (fan) points
# ----------------------------------------------------------------------------
# Where omega1 changes sign with p != 0 the generators fan through an edge
# point: u -> +-2 and omega1 ~ (S - S0)/ln|S - S0|. A polynomial collocation
# residual there decays only like h/ln(h)^2 and drowns in round-off (~eps/h)
# before reaching 1e-9. Solving in tau with S = S(tau), dS/dtau ~ (tau - S0)^2
# at each inflection, makes the solution smooth in tau (y ~ xi^3/ln xi); the
# knots must be mesh nodes because d2S/dtau2 jumps there.

class _ArcMap:
    """Monotone map S(tau) on [0, L], tau = S at the knots, dS/dtau = 0 at inner knots."""

    def __init__(self, length, inflections=()):
        """Knots at 0, the inflection arc-lengths [length] and L."""
        inner = np.unique(np.asarray(inflections, dtype=float))
        # knots closer than 1e-9 L to an end or to each other would be degenerate
        inner = inner[(inner > 1e-9 * length) & (inner < (1 - 1e-9) * length)]
        if inner.size:
            inner = inner[np.concatenate([[True], np.diff(inner) > 1e-9 * length])]
        self.knots = np.concatenate([[0.0], inner, [length]])
        n_seg = self.knots.size - 1
        # kind 0: identity, 1: flat at the right end, 2: flat at the left, 3: both
        self.kinds = np.full(n_seg, 3)
        self.kinds[0], self.kinds[-1] = 1, 2
        if n_seg == 1:
            self.kinds[0] = 0

    @staticmethod
    def _g(xi, kind):
        """Segment shape g(xi) on [0, 1], g(0) = 0, g(1) = 1, and g'(xi)."""
        if kind == 0:
            return xi, np.ones_like(xi)
        if kind == 1:
            return xi + np.sin(np.pi * xi) / np.pi, 1 + np.cos(np.pi * xi)
        if kind == 2:
            return xi - np.sin(np.pi * xi) / np.pi, 1 - np.cos(np.pi * xi)
        return xi - np.sin(2 * np.pi * xi) / (2 * np.pi), 1 - np.cos(2 * np.pi * xi)

    def _segments(self, t):
        """Segment index, start and length for points t (tau and S share the knots)."""
        k = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, self.knots.size - 2)
        return k, self.knots[k], np.diff(self.knots)[k]

    def _shape(self, k, xi):
        """g and g' of the segments k at local coordinates xi."""
        g, dg = np.empty_like(xi), np.empty_like(xi)
        for kind in range(4):
            m = self.kinds[k] == kind
            g[m], dg[m] = self._g(xi[m], kind)
        return g, dg

    def S_of_tau(self, tau):
        """S(tau) [length] and dS/dtau."""
        tau = np.asarray(tau, dtype=float)
        k, t0, dt = self._segments(tau)
        g, dg = self._shape(k, (tau - t0) / dt)
        return t0 + dt * g, dg

    def tau_of_S(self, S):
        """Inverse map by bisection (each g is increasing)."""
        S = np.asarray(S, dtype=float)
        k, t0, dt = self._segments(S)
        target = (S - t0) / dt
        lo, hi = np.zeros_like(S), np.ones_like(S)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            below = self._shape(k, mid)[0] < target
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        return t0 + dt * 0.5 * (lo + hi)


class _ArcLengthInterpolant:
    """Collocation interpolant in tau, evaluated at arc-lengths S: state (15, n)."""

    def __init__(self, tau_sol, arcmap):
        """Wrap scipy's interpolant in tau and the map S(tau)."""
        self.tau_sol, self.arcmap = tau_sol, arcmap

    def __call__(self, S):
        """State at arc-lengths S [length]."""
        return self.tau_sol(self.arcmap.tau_of_S(np.atleast_1d(S)))


# ----------------------------------------------------------------------------
# Solution object, energy and checks
# ----------------------------------------------------------------------------

@dataclasses.dataclass
class ClampedStripSolution:
    """Clamped ribbon equilibrium at the collocation nodes (arrays (n,), (n, 3)); units of L, D."""

    S: np.ndarray
    x: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    d3: np.ndarray
    eta: np.ndarray
    omega1: np.ndarray
    omega3: np.ndarray
    u: np.ndarray
    R: np.ndarray
    M: np.ndarray
    M1: np.ndarray
    M2: np.ndarray
    M3: np.ndarray
    p: np.ndarray
    energy: float
    status: int
    message: str
    max_abs_u: float
    min_abs_omega1: float
    inflection_S: np.ndarray
    p_at_inflections: np.ndarray
    n_nodes: int
    niter: int
    max_rms_residual: float
    runtime: float
    length: float
    width: float
    D: float
    end_shortening: float
    twist: float
    tol: float
    bc_tol: float
    sol: object = dataclasses.field(repr=False, default=None)
    checks: dict = dataclasses.field(default_factory=dict)
    _tau_sol: object = dataclasses.field(repr=False, default=None)
    _arcmap: object = dataclasses.field(repr=False, default=None)

    def state(self, S):
        """Interpolated collocation state (15, n) at arc-lengths S [length]."""
        return self.sol(np.asarray(S, dtype=float))

    def fields(self, S):
        """Dict of strains, stresses (m1, m2, m3 = M.d_i), directors (3, n) at arc-lengths S."""
        return _local(self.state(S), self._params())

    def _params(self):
        """Problem data as _Params."""
        return _Params(self.length, self.width, self.D, self.end_shortening, self.twist)


def _gauss_points(mesh, order):
    """Gauss-Legendre points and weights on every interval of a mesh."""
    xi, wi = np.polynomial.legendre.leggauss(order)
    h = np.diff(mesh)
    mid = 0.5 * (mesh[1:] + mesh[:-1])
    return (mid[:, None] + 0.5 * h[:, None] * xi).ravel(), (0.5 * h[:, None] * wi).ravel()


def _energy(tau_sol, arcmap, prm, order=8, subdivide=2):
    """E = int e dS = int e dS/dtau dtau [units of D], Gauss quadrature of the interpolant."""
    mesh = tau_sol.x
    frac = np.arange(subdivide) / subdivide
    fine = np.append((mesh[:-1, None] + np.diff(mesh)[:, None] * frac).ravel(), mesh[-1])
    pts, wts = _gauss_points(fine, order)
    return float(np.sum(_local(tau_sol.sol(pts), prm)["e"] * arcmap.S_of_tau(pts)[1] * wts))


def _sign_changes(tau_sol, prm):
    """tau where a = de/domega1 (hence omega1) changes sign, by bisection on the interpolant."""
    a = _local(tau_sol.y, prm)["a"]
    idx = np.where(a[1:] * a[:-1] < 0)[0]
    lo, hi = tau_sol.x[idx], tau_sol.x[idx + 1]
    a_lo = a[idx]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        a_mid = _local(tau_sol.sol(mid), prm)["a"] if mid.size else mid
        left = a_lo * a_mid <= 0
        lo, hi = np.where(left, lo, mid), np.where(left, mid, hi)
        a_lo = np.where(left, a_lo, a_mid)
    return 0.5 * (lo + hi)


def check_solution(result, n_check=20001):
    """Residuals of constraints, kinematics, eta equation, |q| = 1, end wrench balance (floats)."""
    prm, arcmap, tau_sol = result._params(), result._arcmap, result._tau_sol
    tau = np.linspace(0.0, prm.length, n_check)
    y, dy = tau_sol(tau), tau_sol(tau, 1)
    w = arcmap.S_of_tau(tau)[1]
    loc = _local(y, prm)
    rhs = w * _rhs(y, prm)
    q = y[_Q]
    # w times the material Darboux vector of the interpolated frame: 2 conj(q) dq/dtau
    qc = q * np.array([1, -1, -1, -1])[:, None]
    wb = 2 * _qmul(qc, dy[_Q]) / np.sum(q ** 2, axis=0)
    w_omega1, w_omega2, w_omega3 = wb[2], wb[3], wb[1]
    scale = np.max(np.abs(w_omega1))

    def rel(res, ref):
        """Max residual relative to the size of the term it balances."""
        return float(np.max(np.abs(res)) / max(np.max(np.abs(ref)), 1e-300))

    ya, yb = tau_sol(np.array([0.0]))[:, 0], tau_sol(np.array([prm.length]))[:, 0]
    return {
        "omega2_over_max_omega1": float(np.max(np.abs(w_omega2)) / scale),
        "developability_omega3_minus_eta_omega1":
            float(np.max(np.abs(w_omega3 - y[_ETA] * w_omega1)) / scale),
        "omega1_frame_vs_constitutive": float(np.max(np.abs(w_omega1 - w * loc["omega1"])) / scale),
        "tangent_x_prime_minus_d3": rel(dy[_X] - w * loc["d3"], w * loc["d3"]),
        "q_norm_minus_1": float(np.max(np.abs(np.sqrt(np.sum(q ** 2, axis=0)) - 1))),
        "force_constancy": rel(y[_R] - result.R[:, None], result.R),
        "moment_balance_M(L)-M(0)+(x(L)-x(0))xR": rel(
            result.M[-1] - result.M[0] + np.cross(result.x[-1] - result.x[0], result.R), result.M),
        "eta_equation": rel(dy[_P] - rhs[_P], rhs[_P]),
        "moment_equation": rel(dy[_M] - rhs[_M], rhs[_M]),
        "boundary_conditions": float(np.max(np.abs(_bc(ya, yb, prm)))),
    }


def _package(tau_sol, arcmap, prm, tol, bc_tol, runtime):
    """Build a ClampedStripSolution from a converged solve_bvp result in tau."""
    S, _ = arcmap.S_of_tau(tau_sol.x)
    loc = _local(tau_sol.y, prm)
    dense = _local(tau_sol.sol(np.linspace(0.0, prm.length, 20001)), prm)
    roots = _sign_changes(tau_sol, prm)
    eta = loc["eta"]
    result = ClampedStripSolution(
        S=S, x=tau_sol.y[_X].T.copy(), d1=loc["d1"].T, d2=loc["d2"].T, d3=loc["d3"].T,
        eta=eta.copy(), omega1=loc["omega1"], omega3=eta * loc["omega1"], u=loc["u"],
        R=tau_sol.y[_R][:, 0].copy(), M=tau_sol.y[_M].T.copy(), M1=loc["m1"], M2=loc["m2"],
        M3=loc["m3"], p=tau_sol.y[_P].copy(), energy=_energy(tau_sol, arcmap, prm),
        status=int(tau_sol.status), message=tau_sol.message,
        max_abs_u=float(max(np.max(np.abs(loc["u"])), np.max(np.abs(dense["u"])))),
        min_abs_omega1=float(np.min(np.abs(loc["omega1"]))),
        inflection_S=arcmap.S_of_tau(roots)[0], p_at_inflections=tau_sol.sol(roots)[_P],
        n_nodes=int(tau_sol.x.size), niter=int(tau_sol.niter),
        max_rms_residual=float(np.max(tau_sol.rms_residuals)), runtime=runtime,
        length=prm.length, width=prm.width, D=prm.D, end_shortening=prm.end_shortening,
        twist=prm.twist, tol=tol, bc_tol=bc_tol,
        sol=_ArcLengthInterpolant(tau_sol.sol, arcmap), _tau_sol=tau_sol.sol, _arcmap=arcmap)
    if not np.all(np.isfinite(np.append(tau_sol.y.ravel(), result.energy))):
        raise RuntimeError("solve_bvp returned non-finite values")
    result.checks = check_solution(result)
    return result


# ----------------------------------------------------------------------------
# Solving and continuation
# ----------------------------------------------------------------------------

def _solve(prm, tau, Y, tol, bc_tol, max_nodes, arcmap):
    """One solve_bvp call in tau (S = S(tau)); RuntimeError on failure."""
    try:
        sol = solve_bvp(lambda t, y: arcmap.S_of_tau(t)[1] * _rhs(y, prm),
                        lambda ya, yb: _bc(ya, yb, prm), tau, Y, tol=tol, bc_tol=bc_tol,
                        max_nodes=max_nodes)
    except (MemoryError, SystemError) as err:
        # SuperLU runs out of memory when the mesh keeps growing
        raise RuntimeError(f"solve_bvp failed ({err!r}) at end_shortening={prm.end_shortening}, "
                           f"twist={prm.twist}, tol={tol}") from err
    if sol.status != 0 or not np.all(np.isfinite(sol.y)):
        raise RuntimeError(
            f"solve_bvp failed (status {sol.status}: {sol.message}) at end_shortening="
            f"{prm.end_shortening}, twist={prm.twist}, tol={tol}, nodes={sol.x.size}")
    return sol


def _uniform(prm, n_nodes):
    """Fresh uniform mesh: solve_bvp never removes nodes, so each solve starts anew."""
    return np.linspace(0.0, prm.length, n_nodes)


def _start_state(prm, initial, n_nodes):
    """Initial mesh and state from `initial`: solution, callable S -> (15, n), dict or (S, Y)."""
    S = _uniform(prm, n_nodes)
    if isinstance(initial, ClampedStripSolution):
        return S, initial.state(S)
    if callable(initial):
        return S, np.asarray(initial(S), dtype=float)
    if isinstance(initial, dict):
        f = dict(initial)
        Y = state_from_fields(f["S"], f["x"], f["d1"], f["d2"], f["d3"], f["eta"], prm.width,
                              prm.D, R=f.get("R"), M=f.get("M"))
        return np.asarray(f["S"], dtype=float), Y
    Si, Y = initial
    return np.asarray(Si, dtype=float), np.asarray(Y, dtype=float)


def _planar_start(prm, tol, n_nodes, max_nodes, log):
    """Planar clamped elastica (twist 0, eta = 0) at the target shortening."""
    planar = dataclasses.replace(prm, twist=0.0)
    identity = _ArcMap(prm.length)
    # ramp the shortening only if the one-mode guess is too far from the elastica
    for n_ramp in (1, 4, 16):
        try:
            S = _uniform(prm, n_nodes)
            Y = _elastica_guess(dataclasses.replace(planar, end_shortening=prm.end_shortening / n_ramp), S)
            for k in range(1, n_ramp + 1):
                stage = dataclasses.replace(planar, end_shortening=prm.end_shortening * k / n_ramp)
                sol = _solve(stage, S, Y, tol, tol, max_nodes, identity)
                S = _uniform(prm, n_nodes)
                Y = sol.sol(S)
            log(f"  planar elastica: R = {sol.y[_R][:, 0]}")
            return sol
        except RuntimeError as err:
            log(f"  planar start with {n_ramp} shortening steps failed: {err}")
    raise RuntimeError("could not compute the planar elastica start")


def _continue_twist(prm, sol, steps, tol, n_nodes, max_nodes, log):
    """Ramp the end twist from 0 to prm.twist, halving a step whenever it fails."""
    done, target = 0.0, prm.twist
    step = target / max(steps, 1)
    identity = _ArcMap(prm.length)
    while abs(target - done) > 1e-14 * (1 + abs(target)):
        trial = done + step if abs(step) < abs(target - done) else target
        S = _uniform(prm, n_nodes)
        try:
            new = _solve(dataclasses.replace(prm, twist=trial), S, sol.sol(S), tol, tol,
                         max_nodes, identity)
        except RuntimeError as err:
            step *= 0.5
            log(f"  twist {trial:.6f} failed, halving the step: {err}")
            if abs(step) < 1e-3 * abs(target):
                raise
            continue
        log(f"  twist {trial:.6f}: {new.x.size} nodes, {new.niter} iterations")
        done, sol = trial, new
    return sol


def solve_clamped_strip(length, width, D, end_shortening, twist, n_nodes=401, tol=1e-9,
                        initial=None, continuation_steps=8, bc_tol=None, continuation_tol=1e-6,
                        max_nodes=150000, stretch=True, verbose=False):
    """Clamped-clamped Wunderlich ribbon, x(L) = (L - end_shortening) e_x, end turned by twist [rad]."""
    # tol is solve_bvp's relative collocation residual. 1e-9 is the robust
    # floor: solve_bvp's Newton stops at 0.033 h tol, which for tol = 1e-10
    # is below round-off on the ~1e-5 clamp-layer intervals (it converges for
    # the default mesh, but the mesh can also run away and exhaust memory).
    t0 = time.perf_counter()
    log = _log.info if verbose else _log.debug  # shown once logging is configured
    prm = _Params(float(length), float(width), float(D), float(end_shortening), float(twist))
    bc_tol = tol if bc_tol is None else bc_tol
    identity = _ArcMap(prm.length)
    if initial is None:
        sol = _planar_start(prm, continuation_tol, n_nodes, max_nodes, log)
        sol = _continue_twist(prm, sol, continuation_steps, continuation_tol, n_nodes, max_nodes, log)
    else:
        S, Y = _start_state(prm, initial, n_nodes)
        sol = _solve(prm, S, Y, continuation_tol, continuation_tol, max_nodes, identity)
    # final solve in the stretched variable, knots at the inflections found so far
    arcmap = _ArcMap(prm.length, _sign_changes(sol, prm) if stretch else ())
    log(f"  inflection knots: {arcmap.knots[1:-1]}")
    tau = np.union1d(_uniform(prm, n_nodes), arcmap.knots)
    final = _solve(prm, tau, sol.sol(arcmap.S_of_tau(tau)[0]), tol, bc_tol, max_nodes, arcmap)
    log(f"  final: {final.x.size} nodes, {final.niter} iterations, max rms residual "
        f"{np.max(final.rms_residuals):.2e}")
    return _package(final, arcmap, prm, tol, bc_tol, time.perf_counter() - t0)


# ----------------------------------------------------------------------------
# Reference cases
# ----------------------------------------------------------------------------

def _report(name, res):
    """Print the main results and solve_bvp statistics of one case."""
    eta_q = res.fields(np.array([0.25, 0.5]) * res.length)["eta"]
    print(f"{name}: L={res.length}, W={res.width}, D={res.D}, "
          f"Delta={res.end_shortening}, twist={res.twist:.12g}")
    print(f"  E            = {res.energy:.13f}")
    print(f"  R            = {np.array2string(res.R, precision=10)}")
    print(f"  M(0)         = {np.array2string(res.M[0], precision=10)}")
    print(f"  M(L)         = {np.array2string(res.M[-1], precision=10)}")
    print(f"  eta(L/4), eta(L/2) = {eta_q[0]:.10f}, {eta_q[1]:.10f}")
    print(f"  max|u|       = {res.max_abs_u:.15f}  (u = eta' W)")
    print(f"  min|omega1|  = {res.min_abs_omega1:.3e} at the nodes; omega1 = 0 at S = "
          f"{np.array2string(res.inflection_S, precision=8)}")
    print(f"  p there      = {np.array2string(res.p_at_inflections, precision=6)}"
          "  (p != 0: generators fan through an edge point, u -> +-2)")
    print(f"  solve_bvp    : status {res.status} ({res.message}), {res.n_nodes} nodes, "
          f"{res.niter} iterations, max rms residual {res.max_rms_residual:.2e}, "
          f"tol {res.tol:g}, bc_tol {res.bc_tol:g}, {res.runtime:.1f} s")
    for key, value in res.checks.items():
        print(f"  check {key:45s} {value:.2e}")


if __name__ == "__main__":
    for label, delta, turn in (("mild", 0.1, np.pi / 4), ("target", 0.3, np.pi / 2)):
        _report(label, solve_clamped_strip(1.0, 0.1, 1.0, delta, turn))
