"""Reference geometry of a ribbon: edge functions V±, striction coordinate V_c, tensor Q_r.

All formulas take an `ops` back-end (fem_ribbon.ops.UFL or .NUMPY) and work on both.
"""
from . import ops as _ops

__all__ = ["edge_functions", "inverse_striction", "striction_coordinate", "transverse_integral",
           "wunderlich_factor", "wunderlich_factor_of_slope", "natural_moment_tensor", "Qr_contract_K0", "K0_components",
           "SERIES_RADIUS"]

# Below this |A V±| the transverse integral is summed as a series: no 0/0 at a flat start, and
# no cancellation in its derivatives (truncation error < 0.25**24 / 24 ~ 1e-16).
SERIES_RADIUS = 0.25
SERIES_TERMS = 24


def edge_functions(eta, width, kappa_g, ops=_ops.NUMPY):
    """Edge functions (V-, V+) [m]: eq:rectangular-ribbon for kappa_g = 0, eq:Bounds otherwise.

    eq:Bounds is rewritten as ±W(1 ∓ W kg/4) / (1 + sqrt(1 ∓ b)), b = (1+eta²) W kg (1 ∓ W kg/4),
    which is the same number without the division by kappa_g.
    """
    if kappa_g == 0.0:
        return -0.5 * width, 0.5 * width
    out = []
    for sign in (-1.0, 1.0):
        c = 1.0 - sign * width * kappa_g / 4.0
        b = (1.0 + eta**2) * width * kappa_g * c
        out.append(sign * width * c / (1.0 + ops.sqrt(1.0 - sign * b)))
    return tuple(out)


def inverse_striction(eta, eta_prime, kappa_g):
    """A = 1/V_c = (1 + eta²) kappa_g − eta' [1/m], eq:Vcritical."""
    return (1.0 + eta**2) * kappa_g - eta_prime


def striction_coordinate(eta, eta_prime, kappa_g):
    """V_c [m], eq:Vcritical (infinite when A = 0: use inverse_striction in formulas)."""
    return 1.0 / inverse_striction(eta, eta_prime, kappa_g)


def transverse_integral(A, V_minus, V_plus, ops=_ops.NUMPY):
    """∫_{V-}^{V+} dV / (1 − A V) = −V_c ln((1 − V+/V_c)/(1 − V-/V_c)) [m], eq:Energy4.

    Exact at A = 0 through the series Σ A^(n−1) (V+^n − V-^n)/n; requires 1 − A V± > 0,
    i.e. the striction line outside the ribbon (eq:logArgumentPositive1).
    """
    z = ops.max(ops.abs(A * V_plus), ops.abs(A * V_minus))
    small = ops.lt(z, SERIES_RADIUS)
    series = 0.0
    for n in range(SERIES_TERMS, 0, -1):  # Horner in A
        series = series * A + (V_plus**n - V_minus**n) / n
    # where the series is taken, the closed form (then unused) is evaluated at a stand-in A with
    # |A V±| = 1/2, finite in every length unit (A = 1 is not: 1 − V+ < 0 for V+ = 4 mm); so
    # an invalid log below is a point truly outside the domain, 1 − A V± <= 0
    A_safe = ops.where(small, 0.5 / ops.max(ops.abs(V_plus), ops.abs(V_minus)), A)
    exact = -(ops.log(1.0 - A_safe * V_plus) - ops.log(1.0 - A_safe * V_minus)) / A_safe
    return ops.where(small, series, exact)


def wunderlich_factor(u, ops=_ops.NUMPY):
    """f(u) = (1/u) ln((1 + u/2)/(1 − u/2)), f(0) = 1, for u = eta' W in (−2, 2), eq:Energy5."""
    return transverse_integral(-u, -0.5, 0.5, ops)


def wunderlich_factor_of_slope(s, ops=_ops.NUMPY):
    """f(eta' W) at eta' W = 2 tanh(s): s / tanh(s), finite for every real s (f → |s| as |s| → ∞).

    With s as the unknown the striction line can never reach an edge (|eta' W| < 2 for any s).
    Below |s| = 0.1 the series 1 + s²/3 − s⁴/45 + 2s⁶/945 is exact to 1e-16.
    """
    s2 = s * s
    series = 1.0 + s2 * (1.0 / 3.0 + s2 * (-1.0 / 45.0 + s2 * (2.0 / 945.0 - s2 / 4725.0)))
    small = ops.lt(ops.abs(s), 0.1)
    s_safe = ops.where(small, 1.0, s)
    return ops.where(small, series, s_safe / ops.tanh(s_safe))


def natural_moment_tensor(K_r, nu):
    """Q_r = K_r + nu cof K_r, eq:MomentQ, as components (Q33, Q31, Q11) in (d3, d1).

    cof K_r = K11 d3⊗d3 − K13 (d3⊗d1 + d1⊗d3) + K33 d1⊗d1 (the paper's eq:cofactors has the
    diagonal unswapped; this is the cofactor that gives eq:MomentQEx).
    """
    K33, K13, K11 = K_r
    return (K33 + nu * K11, (1.0 - nu) * K13, K11 + nu * K33)


def K0_components(omega1, eta):
    """Curvature tensor on the centre-line (K33, K31, K11), eq:Curvature2FormMaterial0."""
    return (-omega1, omega1 * eta, -omega1 * eta**2)


def Qr_contract_K0(Q, omega1, eta):
    """Q_r : K_0 for Q = (Q33, Q31, Q11)."""
    K33, K31, K11 = K0_components(omega1, eta)
    return Q[0] * K33 + 2.0 * Q[1] * K31 + Q[2] * K11
