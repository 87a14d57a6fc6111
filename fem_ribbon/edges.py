"""Edge functions V±(eta, S) of a general ribbon: centre-line geodesic curvature kappa_g(S) and
edges at signed normal distances n+ = +w+(S), n- = −w-(S) along D1 (edge curves
X(S) ± w±(S) D1(S) in the reference plane).

The generatrix Y = X(S) + V (eta D3 + D1) (eq:EmbedRibbon) meets an edge where the Fermi
coordinates (t, n) of Y relative to the centre-line (Y = X(t) + n D1(t)) satisfy n = n_edge(t).
For constant kappa_g and n this is the circle of eq:Bounds: (V − 1/kg)² + (eta V)² = (1/kg − n)²,
i.e. a V² − 2V + c = 0 with a = (1 + eta²) kg, c = n (2 − kg n), whose root through the
centre-line is V0 = c / (1 + sqrt(1 − a c)) (no division by kg: eq:rectangular-ribbon at kg = 0,
eq:Bounds for n = ±W/2).  For variable kappa_g and n, one Newton step on the true edge equation
from V0 (the osculating annulus at S) adds the first-order terms in n' and kappa_g':

    V = V0 + (n' sigma0 + kg' J / 2) (1 − kg n) / r,      r = sqrt(1 − a c) = 1 − a V0,
    sigma0 = atan(z) / kg,  z = kg eta V0 / (1 − kg V0)   (arc length from S to the foot point),
    J = ∫_0^sigma0 s² cos(kg (sigma0 − s)) ds = 2 (kg sigma0 − sin(kg sigma0)) / kg³,

where n' sigma0 is the edge's offset change between S and the foot point of Y, and −kg' J / 2
the change of Y's distance n when the centre-line's direction turns by kg' s² / 2 more than
the osculating circle's.  Error (slowly varying data: w' ~ W/L, W w'' ~ (W/L)², kg' ~ kg/L,
kg'' ~ kg/L²): the neglected terms are n'' sigma0² / 2, kg'' sigma0⁴ and the squares of the
first-order terms, so with |sigma0| <= C |eta| W

    |V − V_exact| <= C(eta, r) W [ w'² + W |w''| + W² |kg'| |w'| + W³ |kg''| + W⁴ kg'² ]
                  = O(W (W/L)²),

C growing as r → 0 (a generatrix grazing the edge).  Frozen data (V0 alone) is O(W (W/L)).
A piecewise-linear table has w'' (or kg') as Dirac masses at its rows: within |S − S_row| <=
|sigma0| of a row the error is first order, O(W |jump of w'|).  All formulas take an `ops`
back-end (fem_ribbon.ops.UFL or .NUMPY).
"""
import math

from . import ops as _ops

__all__ = ["osculating_edge", "edge_coordinate", "general_edge_functions", "edge_discriminant",
           "foot_arc_length"]

# Below these |z| (atan z / z) and |x| (2 (x − sin x) / x³) the functions are summed as series:
# no 0/0 at kg = 0 or eta = 0, truncation below 1e-16 relative
ATAN_SERIES_RADIUS = 0.01
SIN_SERIES_RADIUS = 0.5
# 2 (x − sin x) / x³ = Σ_k 2 (−1)^(k+1) x^(2k−2) / (2k+1)!, k = 1..7
_SIN_SERIES = tuple(2.0 * (-1.0) ** (k + 1) / math.factorial(2 * k + 1) for k in range(1, 8))


def edge_discriminant(eta, n, kappa_g):
    """1 − a c: positive where the generatrix meets the edge circle (its root is real)."""
    return 1.0 - (1.0 + eta**2) * kappa_g * n * (2.0 - kappa_g * n)


def osculating_edge(eta, n, kappa_g, ops=_ops.NUMPY):
    """V0 = c / (1 + sqrt(1 − a c)) [m]: the edge at constant distance n of a centre-line of
    constant curvature kappa_g (eq:Bounds for n = ±W/2; n at kappa_g = 0)."""
    c = n * (2.0 - kappa_g * n)
    return c / (1.0 + ops.sqrt(edge_discriminant(eta, n, kappa_g)))


def _atan_ratio(z, ops):
    """atan(z) / z, 1 at z = 0."""
    z2 = z * z
    small = ops.lt(ops.abs(z), ATAN_SERIES_RADIUS)
    z_safe = ops.where(small, 1.0, z)
    series = 1.0 + z2 * (-1.0 / 3.0 + z2 * (1.0 / 5.0 - z2 / 7.0))
    return ops.where(small, series, ops.atan(z_safe) / z_safe)


def _sin_defect(x, ops):
    """2 (x − sin x) / x³, 1/3 at x = 0."""
    x2 = x * x
    small = ops.lt(ops.abs(x), SIN_SERIES_RADIUS)
    x_safe = ops.where(small, 1.0, x)
    series = 0.0
    for coeff in reversed(_SIN_SERIES):
        series = series * x2 + coeff
    return ops.where(small, series, 2.0 * (x_safe - ops.sin(x_safe)) / x_safe**3)


def foot_arc_length(eta, V0, kappa_g, ops=_ops.NUMPY):
    """sigma0 = atan(z)/kg, z = kg eta V0/(1 − kg V0): S-offset of the foot point of Y(V0) on
    the osculating circle (eta V0 at kg = 0)."""
    t = eta * V0 / (1.0 - kappa_g * V0)
    return t * _atan_ratio(kappa_g * t, ops)


def edge_coordinate(eta, n, dn, kappa_g, dkappa_g, ops=_ops.NUMPY):
    """V of the edge at distance n(S) (slope dn) of a centre-line of curvature kappa_g(S)
    (slope dkappa_g): V0 plus the first-order Newton correction of the module docstring."""
    V0 = osculating_edge(eta, n, kappa_g, ops)
    r = 1.0 - (1.0 + eta**2) * kappa_g * V0  # sqrt(1 − a c), without a second sqrt
    sigma = foot_arc_length(eta, V0, kappa_g, ops)
    J = sigma**3 * _sin_defect(kappa_g * sigma, ops)
    return V0 + (dn * sigma + 0.5 * dkappa_g * J) * (1.0 - kappa_g * n) / r


def general_edge_functions(eta, w_plus, w_minus, kappa_g, slopes=(0.0, 0.0, 0.0),
                           ops=_ops.NUMPY):
    """(V-, V+) [m] for edges X ± w± D1; slopes = (w+', w-', kappa_g') (0: frozen data)."""
    dw_plus, dw_minus, dkappa = slopes
    V_minus = edge_coordinate(eta, -w_minus, -dw_minus, kappa_g, dkappa, ops)
    V_plus = edge_coordinate(eta, w_plus, dw_plus, kappa_g, dkappa, ops)
    return V_minus, V_plus
