"""The lobed rings of an overcurved narrow annulus (kappa_g L > 2 pi) near the flat annulus.

Sadowsky's limit on the generatrix angle (mesh.eta_variable = "angle"), linearised about the
flat ring of curvature kappa = 2 pi / L under the in-plane moment M2 = m (B = D W, L = 1):
with omega1 = a mu cos²theta, omega3 = a mu sin theta cos theta, (M1, M3) = a B mu (cos 2theta,
sin 2theta) and the balance of moments,

    theta' = (kappa − (m/B) cos⁴theta) / 2,    mu = cos²theta exp(−∫ (m/B) cos³theta sin theta dS),

so theta winds monotonically and a closed band needs it to wind k pi over L:
(1/pi) ∫_0^pi dtheta / (1 − r cos⁴theta) = 1/k with r = m/(kappa B) (k = 2: r = −3 − 2 sqrt 3).
The frame of these strains misses closure at O(a²) by a rotation about the normal: the band
closes at kappa_g L = 2 pi − alpha with alpha = −C a².  `first_order` gives the solution and
C; `set_first_order_state` writes it into a formulation as a start.  Far from the flat ring,
`covered_cone_strains` gives the cone covered n times (an exact equilibrium, stress-free at
kappa_g L = 2 pi n) as helix strains, and `projected_turns` tells a saddle from three loops.
"""
import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from . import kinematics as kin

__all__ = ["winding_ratio", "first_order", "set_first_order_state", "lobe_count",
           "covered_cone_strains", "projected_turns"]


def winding_ratio(k):
    """r = m/(kappa B) for which theta winds k pi over L (k >= 2), from the integral above
    (k = 1 is r = 0: theta' = kappa/2, the flat ring turning its rulings, no moment)."""
    if k < 2:
        raise ValueError(f"k must be an integer >= 2 (windings of theta by pi), got {k!r}")
    return brentq(lambda r: quad(lambda t: 1.0 / (1.0 - r * np.cos(t) ** 4), 0.0, np.pi)[0]
                  - np.pi / k, -1e4, -1e-3, xtol=1e-13)


def _frame_ode(S, y, a, kappa, sol):
    """q' = ½ q (0, Σ omega_i E_i) with the first-order strains at S (dimensionless)."""
    th, lg = sol(S)
    mu = np.cos(th) ** 2 * np.exp(lg)
    omega = (a * mu * np.cos(th) ** 2, kappa, a * mu * np.sin(th) * np.cos(th))
    spin = (0.0,) + tuple(sum(omega[i] * kin.E[i][j] for i in range(3)) for j in range(3))
    return 0.5 * np.array(kin.qmul(tuple(y), spin))


def first_order(k, theta0=0.0, amplitude=1.0):
    """The k-winding solution (L = 1, kappa = 2 pi, max omega1 = a): {r, m, theta(S),
    log_factor(S), C, winding} with C from the closure defect of the frame at `amplitude`
    (alpha = −C a² at small a)."""
    kappa = 2.0 * np.pi
    r = winding_ratio(k)
    mh = r * kappa
    sol = solve_ivp(lambda S, y: [(kappa - mh * np.cos(y[0]) ** 4) / 2.0,
                                  -mh * np.cos(y[0]) ** 3 * np.sin(y[0])],
                    (0.0, 1.0), [theta0, 0.0], rtol=1e-12, atol=1e-12, dense_output=True)
    # normalised so that max omega1 = a: the amplitude is the largest bending strain [1/L]
    S = np.linspace(0.0, 1.0, 20001)
    th, lg = sol.sol(S)
    shift = -np.log(np.max(np.cos(th) ** 4 * np.exp(lg)))

    def profile(S):
        """(theta, log of omega1/(a cos⁴theta)) at S."""
        th, lg = sol.sol(S)
        return th, lg + shift
    q = solve_ivp(_frame_ode, (0.0, 1.0), [1.0, 0.0, 0.0, 0.0], rtol=1e-12, atol=1e-12,
                  args=(amplitude, kappa, profile)).y[:, -1]
    # the end frame is the start's turned about the normal E2 by 2 pi + delta (to O(a³)):
    # q(1) = −(cos delta/2, sin delta/2 E2); the band closes at alpha = delta
    delta = 2.0 * np.arctan2(-np.dot(q[1:], kin.E[1]), -q[0])
    return {"k": k, "r": r, "m": mh, "theta": lambda S: sol.sol(S)[0],
            "log_factor": lambda S: profile(S)[1], "C": float(-delta / amplitude ** 2),
            "winding": float(sol.sol(1.0)[0] - theta0) / np.pi}


def set_first_order_state(fm, k, a, theta0=0.0):
    """Write the k-winding first-order ring of amplitude a [1/L] into fm (a closed, clamped,
    dimensionless Sadowsky annulus with mesh.eta_variable = "angle"): frame, x, strains, theta,
    mu and the multipliers M, lam (R = 0, which is O(a²)).  theta(0) = theta0: a scene that
    holds start.eta (the slide gauge) should hold it at tan(theta0)."""
    from .starts import set_frame_state
    if not (fm.angle and fm.closed):
        raise ValueError("set_first_order_state needs a closed ribbon with mesh.eta_variable "
                         "= 'angle'")
    sol = first_order(k, theta0)
    kappa = fm.current_kappa_g()
    L = fm.length
    th = lambda S: sol["theta"](S / L)
    mu = lambda S: a * np.cos(th(S)) ** 2 * np.exp(sol["log_factor"](S / L))
    path = solve_ivp(_frame_ode, (0.0, L), np.asarray(fm.reference.quaternion(0.0), float),
                     rtol=1e-11, atol=1e-12, dense_output=True,
                     args=(a, kappa, lambda S: (th(S), sol["log_factor"](S / L))))
    set_frame_state(fm, lambda S: tuple(path.sol(np.asarray(S, float))), 0.0)
    B = fm.current_stiffness()
    m = sol["r"] * kappa * B
    fm.space.set(fm.u, "theta", lambda p: th(p[0]))
    fm.space.set(fm.u, "mu", lambda p: mu(p[0]))
    M = lambda p: np.array([B * mu(p[0]) * np.cos(2 * th(p[0])), m + 0 * p[0],
                            B * mu(p[0]) * np.sin(2 * th(p[0]))])
    fm.space.set(fm.u, "M", M)
    fm.space.set(fm.u, "lam", lambda p: M(p)[[1, 0, 2]])
    fm.u.x.scatter_forward()
    return sol


def lobe_count(x, n_max=8):
    """The dominant azimuthal Fourier number (1..n_max) of the centre-line's height above its
    best-fit plane, x (n, 3) sampled uniformly in S: 2 for a saddle, 3 for three loops."""
    c = x - x.mean(axis=0)
    normal = np.linalg.svd(c, full_matrices=False)[2][2]
    h = c @ normal
    inplane = c - np.outer(h, normal)
    e1 = inplane[0] / np.linalg.norm(inplane[0])
    e2 = np.cross(normal, e1)
    phi = np.arctan2(inplane @ e2, inplane @ e1)
    amps = [abs(np.mean(h * np.exp(-1j * n * phi))) for n in range(1, n_max + 1)]
    return int(np.argmax(amps)) + 1, amps


def covered_cone_strains(n, kappa_g, L):
    """Helix strains (omega1, kappa_g, 0) of the cone whose centre-line is a circle of length
    L / n covered n times (eta = 0): sqrt(omega1² + kappa_g²) = 2 pi n / L.  At kappa_g L =
    2 pi n it is the stress-free flat ring covered n times (n = 3: Mouthuy et al.'s three
    loops); it needs kappa_g L <= 2 pi n."""
    k = 2.0 * np.pi * n / L
    if not (n >= 1 and abs(kappa_g) <= k):
        raise ValueError(f"covered_cone_strains: needs n >= 1 and |kappa_g| L <= 2 pi n, got n = "
                         f"{n!r}, kappa_g L = {kappa_g * L!r}")
    return (float(np.sqrt(k * k - kappa_g * kappa_g)), float(kappa_g), 0.0)


def projected_turns(x):
    """Turns of the centre-line's projection on its best-fit plane about its centroid, x (n, 3)
    sampled along S with x[-1] = x[0] (closed): ±1 for a saddle, ±3 for three loops (the
    winding number about the centroid, its sign that of the fitted normal, which the SVD
    leaves to chance; a fold whose loops lie on both sides of the centroid gives 0)."""
    c = x - x[:-1].mean(axis=0)
    basis = np.linalg.svd(c[:-1], full_matrices=False)[2]
    phi = np.unwrap(np.arctan2(c @ basis[1], c @ basis[0]))
    return float((phi[-1] - phi[0]) / (2.0 * np.pi))
