"""Closed-form solutions used as independent truth: the planar elastica, uniform helices and
the out-of-plane buckling threshold of a naturally curved ring."""
import numpy as np

from . import kinematics as kin

__all__ = ["elastica_cantilever", "elastica_pinned", "helix_frame", "ribbon_helix_wrench", "rod_helix_wrench",
           "rod_ring_threshold", "ribbon_ring_threshold"]


def elastica_pinned(alpha):
    """Pinned–pinned Euler elastica with end rotation alpha [rad]: P/P_E, Δ/L, deflection/L.

    With k = sin(alpha/2): P/P_E = (2K(k)/π)², Δ/L = 2(1 − E(k)/K(k)), w_mid/L = k/K(k).
    """
    from scipy.special import ellipe, ellipk  # here: only runs that use it import scipy
    k = np.sin(0.5 * np.abs(alpha))
    m = k**2  # scipy's parameter m = k²
    K, E = ellipk(m), ellipe(m)
    return {"P_over_PE": (2.0 * K / np.pi) ** 2, "Delta_over_L": 2.0 * (1.0 - E / K),
            "deflection_over_L": k / K}


def _cantilever_moduli(alpha):
    """sin α, ρ = 1 − sin α (without cancellation), t = ρ/(1 + sin α), s = sin ψ1 for tip angle α."""
    sigma = np.sin(alpha)
    rho = 2.0 * np.sin(0.25 * np.pi - 0.5 * alpha) ** 2
    return sigma, rho, rho / (1.0 + sigma), np.sqrt(sigma / (1.0 + sigma))


def _cantilever_tip_angle(load):
    """θ(L) in (0, π/2) from load = 2 s² R_F(t, 1, ρ)² by brentq."""
    from scipy.optimize import brentq  # here: importing scipy.optimize costs every run
    from scipy.special import elliprf

    def residual(alpha):
        _, rho, t, s = _cantilever_moduli(alpha)
        return 2.0 * s**2 * elliprf(t, 1.0, rho) ** 2 - load

    top = np.nextafter(0.5 * np.pi, 0.0)
    if residual(top) < 0.0:
        raise ValueError(f"load {load} too large: θ(L) is π/2 to double precision (load ≲ 1386)")
    return brentq(residual, 0.0, top, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=200)


def elastica_cantilever(load):
    """Cantilever elastica, clamped at S=0, dead tip force P ⟂ the undeformed axis: tip, angle, energy.

    load = P L²/B ≥ 0 (P [N], L [m], B [N m²]); B θ'' + P cos θ = 0, θ(0) = 0, θ'(L) = 0. Returns the
    tip (x, z)/L from the clamp, tip_angle α = θ(L) [rad], E L/B with E = ∫ B θ'²/2 dS [J], M(0)/(P L).
    θ'² = 2(P/B)(sin α − sin θ); 1 + sin θ = 2k² sin²φ, k² = (1 + sin α)/2, sin φ0 = 1/√(1 + sin α):
    √load = K(k) − F(φ0, k); x/L = √(2 sin α/load) = B θ'(0)/(P L) = M(0)/(P L);
    z/L = 1 − 2[E(k) − E(φ0, k)]/√load; E L/B = 2 load (k² − 1) + 2 √load [E(k) − E(φ0, k)].
    Those differences cancel at small load, so they are evaluated over ψ = π/2 − φ ∈ [0, ψ1],
    tan²ψ1 = sin α, in Carlson form: with ρ = 1 − sin α, t = ρ/(1 + sin α), s = sin ψ1,
    √load = √2 s R_F(t, 1, ρ) (α by brentq), G = ∫₀^ψ1 sin²ψ/√(1 − k² cos²ψ) dψ = (√2/3) s³ ρ R_D(t, 1, ρ),
    z/L = sin α − (1 + sin α) G/√load, E L/B = (1 + sin α) √load G.
    """
    load = float(load)
    if load < 0.0:
        raise ValueError(f"load must be >= 0, got {load}")
    if load == 0.0:
        return {"tip_x_over_L": 1.0, "tip_z_over_L": 0.0, "tip_angle": 0.0,
                "energy_normalized": 0.0, "root_moment_normalized": 1.0}
    from scipy.special import elliprd
    alpha = _cantilever_tip_angle(load)
    sigma, rho, t, s = _cantilever_moduli(alpha)
    root = np.sqrt(load)
    G = np.sqrt(2.0) / 3.0 * s**3 * rho * elliprd(t, 1.0, rho)
    x = np.sqrt(2.0 * sigma) / root
    return {"tip_x_over_L": float(x), "tip_z_over_L": float(sigma - (1.0 + sigma) * G / root),
            "tip_angle": float(alpha), "energy_normalized": float((1.0 + sigma) * root * G),
            "root_moment_normalized": float(x)}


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


def rod_ring_threshold(B1, B2, C, n=2):
    """rho_c = kappa_r L / 2π where a closed, naturally curved rod ring's circle loses
    stability to the out-of-plane mode n (n >= 2 lobes), natural curvature about d1 (B1).

    The circle's moment is m = B1 (κ0 − κr) d1, κ0 = 2π/L; the second variation of
    ½ ∫ B·(ω − ω^r)² over rotations (φ2, φ3) = (a cos, b sin)(n κ0 S) is singular when
    μ = −m/κ0 solves μ² + (B2 + C) μ = B2 C (n² − 1): μ > 0, rho_c = 1 + μ/B1, which tends to
    1 + (C/B1)(n² − 1) as B2 → ∞ (the ribbon's ω2 = 0).
    """
    s, p = B2 + C, B2 * C * (n * n - 1)
    mu = 2.0 * p / (s + np.sqrt(s * s + 4.0 * p))  # the positive root, without cancellation
    return 1.0 + mu / B1


def ribbon_ring_threshold(nu, width_over_length=0.0, n=2):
    """rho_c = kappa_r L / 2π of the cylindrical ribbon ring (K_r = −κr d3⊗d3, eq:MomentQEx)
    for the mode n: Wunderlich's, or Sadowsky's for width_over_length = 0.

    About the circle (ω1 = κ0, η = 0) eq:Energy7 is, to second order, the rod energy with
    B1 = D W, B2 = ∞ and the twisting stiffness C = 2 D W (1 − ν κr/κ0) + D W³ (n κ0)²/12 for
    the mode n (Q_r gives −2 ν κr ω3²/ω1; Wunderlich's (η' W)²/12 a twist-gradient term), so
    rho_c = 1 + (C/B1)(n² − 1) with C depending on rho itself: solved for rho.
    """
    n2 = n * n - 1
    k_w2 = (2.0 * np.pi * width_over_length) ** 2
    return (1.0 + n2 * (2.0 + (n * n) * k_w2 / 12.0)) / (1.0 + 2.0 * nu * n2)
