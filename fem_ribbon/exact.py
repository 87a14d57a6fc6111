"""Closed-form solutions used as independent truth: the planar elastica and uniform helices."""
import numpy as np
from scipy.special import ellipe, ellipk

from . import kinematics as kin

__all__ = ["elastica_pinned", "helix_frame", "ribbon_helix_wrench", "rod_helix_wrench"]


def elastica_pinned(alpha):
    """Pinned–pinned Euler elastica with end rotation alpha [rad]: P/P_E, Δ/L, deflection/L.

    With k = sin(alpha/2): P/P_E = (2K(k)/π)², Δ/L = 2(1 − E(k)/K(k)), w_mid/L = k/K(k).
    """
    k = np.sin(0.5 * np.abs(alpha))
    m = k**2  # scipy's parameter m = k²
    K, E = ellipk(m), ellipe(m)
    return {"P_over_PE": (2.0 * K / np.pi) ** 2, "Delta_over_L": 2.0 * (1.0 - E / K),
            "deflection_over_L": k / K}


def helix_frame(omega, S):
    """Centre-line and directors of the uniform-strain curve with material strains omega.

    q(S) = exp(S Ω/2) with Ω = Σ omega_i E_i, q(0) = 1, x(0) = 0: a helix about Ω.
    Returns x (3, n) and (d1, d2, d3) each (3, n).
    """
    S = np.asarray(S, dtype=float)
    Omega = sum(w * np.asarray(e) for w, e in zip(omega, kin.E))
    rate = np.linalg.norm(Omega)
    n = Omega / rate
    q = kin.rotation_quaternion(n, rate * S, np.cos, np.sin)
    d = [np.array(kin.rotate(q, e)) for e in kin.E]
    t = np.asarray(kin.E[2])
    t_par = np.dot(t, n) * n
    t_perp = t - t_par
    c = np.cross(n, t_perp)
    x = (np.outer(t_par, S) + np.outer(t_perp, np.sin(rate * S) / rate)
         + np.outer(c, (1.0 - np.cos(rate * S)) / rate))
    return x, tuple(d)


def _helix_force(omega, M):
    """Axial force f: R = f Ω/|Ω| balances M' + d3 × R = 0 for constant material strains."""
    omega = np.asarray(omega, float)
    r1 = omega[0] * M[2] - omega[2] * M[0]  # d1-component of R from ω × M + e3 × r = 0
    return r1 * np.linalg.norm(omega) / omega[0]


def ribbon_helix_wrench(omega1, eta, D, width):
    """Naturally flat ribbon helix with eta' = 0: material strains, moment and axial force.

    eq:equilibrium-repeat with eta' = 0 gives M3 = ∂e/∂eta / omega1 = 2 D W omega1 eta (1+eta²);
    eq:constit-final gives M1 = D W omega1 (1+eta²)² − eta M3; moment balance gives M2 = 0.
    """
    B = D * width
    M3 = 2.0 * B * omega1 * eta * (1.0 + eta**2)
    M1 = B * omega1 * (1.0 + eta**2) ** 2 - eta * M3
    omega = (omega1, 0.0, eta * omega1)
    M = (M1, 0.0, M3)
    return {"omega": omega, "M": M, "force": _helix_force(omega, M)}


def rod_helix_wrench(omega1, omega3, B1, C):
    """Naturally straight rod helix with omega2 = 0: M = (B1 omega1, 0, C omega3)."""
    omega = (omega1, 0.0, omega3)
    M = (B1 * omega1, 0.0, C * omega3)
    return {"omega": omega, "M": M, "force": _helix_force(omega, M)}
