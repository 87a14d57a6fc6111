"""Elastic energy densities per unit length [N] of the ribbon models and of the Kirchhoff rod.

A ribbon density is e(omega1, eta, eta'; S), eq:Energy4; Wunderlich (eq:Energy5) and Sadowsky
(eq:Energy6) are its rectangular special cases.  The corrected Sadowsky density of Freddi,
Hornung, Mora and Paroni (J. Elasticity 2016) is a function of (omega1, omega3) only: a rod
energy, not quadratic.  The rod density is quadratic in the strains.
"""
from . import ops as _ops
from .geometry import (Qr_contract_K0, edge_functions, inverse_striction,
                       natural_moment_tensor, transverse_integral, wunderlich_factor_of_slope)

__all__ = ["ribbon_energy_density", "surface_energy_density", "across_width_weight", "rod_energy_density", "corrected_sadowsky_density",
           "trace_K0_squared", "FLAT_GUARD"]

# Below this kappa² [1/m²] the term tau⁴/kappa² of the corrected Sadowsky density is dropped
# (see corrected_sadowsky_density: the flat state)
FLAT_GUARD = 1e-200


def trace_K0_squared(omega1, eta):
    """tr(K0²) = omega1² (1 + eta²)² [1/m²]."""
    return omega1**2 * (1.0 + eta**2) ** 2


def ribbon_energy_density(model, omega1, eta, eta_prime, D, width, kappa_g, K_r, nu,
                          ops=_ops.NUMPY, slope=None, edges=None):
    """Energy per unit length, eq:Energy4: (D/2)[I tr K0² − 2 (V+ − V-) Q_r : K0].

    I = ∫ dV/(1 − V/V_c) is the full transverse integral for 'wunderlich' and its W → 0 limit
    V+ − V- for 'sadowsky' (eq:Energy6), where the energy no longer depends on eta'.  Given
    `slope` s (rectangular ribbons only), eta' W = 2 tanh(s) and I = W s / tanh(s), eq:Energy5.
    `edges` = (V-, V+) of a general ribbon (fem_ribbon.edges); else eq:Bounds with `width`.
    """
    V_minus, V_plus = edges if edges is not None else edge_functions(eta, width, kappa_g, ops)
    if model == "wunderlich" and slope is not None:
        if not (isinstance(kappa_g, float) and kappa_g == 0.0):
            raise ValueError("the slope variable s is for rectangular ribbons (kappa_g = 0)")
        I = width * wunderlich_factor_of_slope(slope, ops)
    elif model == "wunderlich":
        I = transverse_integral(inverse_striction(eta, eta_prime, kappa_g), V_minus, V_plus, ops)
    elif model == "sadowsky":
        I = V_plus - V_minus
    else:
        raise ValueError(f"model must be 'sadowsky' or 'wunderlich', got {model!r} "
                         "('sadowsky_corrected': corrected_sadowsky_density)")
    Q = natural_moment_tensor(K_r, nu)
    return 0.5 * D * (I * trace_K0_squared(omega1, eta)
                      - 2.0 * (V_plus - V_minus) * Qr_contract_K0(Q, omega1, eta))


def surface_energy_density(omega1, eta, eta_prime, v, D, kappa_g=0.0, K_r=(0.0, 0.0, 0.0),
                           nu=0.0):
    """Energy per unit area [J/m²] at generatrix coordinate v [m], eq:2Dplateenergy.

    On the generatrix y = x + v (eta d3 + d1), K = K0 / (1 − A v) (eq:Curvature2FormMaterial,
    A = 1/V_c), so the density is (D/2)[tr K0² / (1 − A v)² − 2 Q_r : K0 / (1 − A v)]: for
    Wunderlich's band (A = −eta') it grows towards the striction line.  With the area element
    da = (1 − A v) dS dv (eq:Element), its integral over v in [V-, V+] is
    ribbon_energy_density(model='wunderlich'); numpy arrays broadcast (e.g. v of shape (n, m)
    against (n, 1) strains).
    """
    stretch = 1.0 - inverse_striction(eta, eta_prime, kappa_g) * v  # da / (dS dv), > 0 off striction
    Q = natural_moment_tensor(K_r, nu)
    return 0.5 * D * (trace_K0_squared(omega1, eta) / stretch**2
                      - 2.0 * Qr_contract_K0(Q, omega1, eta) / stretch)


def across_width_weight(eta, eta_prime, kappa_g, v, V_minus, V_plus, ops=_ops.NUMPY):
    """w(v) = 1 / (I (1 − A v)²) [1/m]: a naturally flat ribbon's surface density is e(S) w(v).

    With Q_r = 0, surface_energy_density is (D/2) tr K0² / (1 − A v)² and e = (D/2) tr K0² I
    (eq:Energy4, I the transverse integral), so w spreads e over the width with ∫ w da/dS = 1:
    the picture colours by e(S) w(v), consistent with the 1D density however eta is sampled.
    """
    A = inverse_striction(eta, eta_prime, kappa_g)
    return 1.0 / (transverse_integral(A, V_minus, V_plus, ops) * (1.0 - A * v) ** 2)


def corrected_sadowsky_density(omega1, omega3, stiffness, ops=_ops.NUMPY):
    """Corrected Sadowsky energy per unit length [N] (Freddi, Hornung, Mora, Paroni 2016).

    With kappa = omega1 (normal curvature), tau = omega3 (geodesic torsion), B = D W:
      e = (B/2) (kappa² + tau²)² / kappa²   if |tau| <= |kappa|   (region 1)
      e = (B/2) 4 tau²                       if |tau| >  |kappa|   (region 2)
    for a naturally flat, rectangular ribbon.  Region 1 is Sadowsky's (B/2) kappa² (1 + eta²)²
    at eta = tau/kappa.  Both pieces equal 2 B kappa² on |tau| = |kappa| and so do their
    gradients ((B/2)(0, 8 tau)): e is C¹, not C² (on the boundary the Hessian in (kappa, tau)
    is B [[4, ∓4], [∓4, 8]] from region 1, B [[0, 0], [0, 4]] from region 2), and it is
    finite for pure twist (kappa = 0), where Sadowsky's is not.

    Region 1 is written (B/2)(kappa² + 2 tau² + tau² (tau²/kappa²)), the division guarded:
    kappa² is replaced by 1 where kappa² < FLAT_GUARD (there |tau| <= |kappa| < 1e-100, so the
    dropped term is below tau² < 1e-200 [1/m²], its gradient below 4e-100).  Why: a flat start
    has omega = 0 exactly, where e (homogeneous of degree 2, not quadratic) has no second
    derivative, yet Newton's first Jacobian is taken there.  The flat state belongs to region 1
    (region 2 is kappa² < tau², strict), and the guarded expression has there the Hessian
    (B/2) diag(2, 4) in (kappa, tau): Sadowsky's at eta = 0, the linear rod B1 = B, C = 2B,
    finite and positive definite.  Region 2 would give B diag(0, 4), singular in bending, and
    the unguarded tau⁴/kappa² is 0/0 (NaN in the Jacobian).  Away from 0 the guard also keeps
    the unused branch of `where` finite (numpy evaluates both branches), and tau²/kappa² <= 1
    in region 1, so nothing there overflows or underflows before tau² itself does.
    """
    k2, t2 = omega1 * omega1, omega3 * omega3
    twist_dominated = ops.lt(k2, t2)  # region 2
    denominator = ops.where(ops.lt(k2, ops.max(t2, FLAT_GUARD)), 1.0, k2)
    region1 = k2 + 2.0 * t2 + t2 * (t2 / denominator)
    return 0.5 * stiffness * ops.where(twist_dominated, 4.0 * t2, region1)


def rod_energy_density(omega, stiffness, natural_strains):
    """½ Σ B_i (omega_i − omega_i^r)² for stiffness (B1, B2, C) [N m²] and strains [1/m]."""
    return sum(0.5 * B * (w - wr) ** 2 for B, w, wr in zip(stiffness, omega, natural_strains))
