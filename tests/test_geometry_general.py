"""General edge functions (fem_ribbon.edges) against a direct intersection of the generatrix
with the edge curves in the reference plane (numpy/scipy only)."""
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from fem_ribbon import edges as E
from fem_ribbon import geometry as g
from fem_ribbon import profile as prof
from fem_ribbon.reference_curve import ReferenceCurve

EPS = np.finfo(float).eps
# the reference curve's integrals are asked for round-off accuracy, and quad says when round-off
# stops it short of that: the asserted tolerances (1e-12 W and above) absorb it
pytestmark = pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
ETAS = np.linspace(-1.5, 1.5, 13)


class Ribbon:
    """A reference ribbon from callables kappa(S), theta(S) = ∫kappa, w±(S) and their slopes."""

    def __init__(self, kappa, theta, w_plus, w_minus, dkappa=None, dw_plus=None, dw_minus=None):
        self.kappa, self.theta, self.w_plus, self.w_minus = kappa, theta, w_plus, w_minus
        zero = lambda S: 0.0
        self.dkappa, self.dw_plus, self.dw_minus = dkappa or zero, dw_plus or zero, dw_minus or zero

    def X(self, S0, S):
        """X(S) − X(S0) by adaptive quadrature of D3 = (cos theta, sin theta)."""
        c = quad(lambda s: np.cos(self.theta(s)), S0, S, epsabs=1e-15, epsrel=1e-14)[0]
        s = quad(lambda s: np.sin(self.theta(s)), S0, S, epsabs=1e-15, epsrel=1e-14)[0]
        return np.array([c, s])

    def frame(self, S):
        th = self.theta(S)
        return np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])

    def exact_V(self, eta, S, sign, reach):
        """V where X(S) + V (eta D3 + D1) meets the edge X(t) + sign w(t) D1(t), by brentq in t:
        the root of the right sign nearest to the centre-line."""
        D3, D1 = self.frame(S)
        Q = eta * D3 + D1
        w = self.w_plus if sign > 0 else self.w_minus

        def edge(t):
            return self.X(S, t) + sign * w(t) * self.frame(t)[1]

        def cross(t):
            p = edge(t)
            return Q[0] * p[1] - Q[1] * p[0]

        ts = np.linspace(S - reach, S + reach, 121)
        f = np.array([cross(t) for t in ts])
        best = None
        for a, b, fa, fb in zip(ts[:-1], ts[1:], f[:-1], f[1:]):
            if fa * fb <= 0.0:
                t = brentq(cross, a, b, xtol=1e-15, rtol=4 * EPS)
                V = edge(t) @ Q / (Q @ Q)
                if np.sign(V) == sign and (best is None or abs(V) < abs(best)):
                    best = V
        assert best is not None
        return best

    def model_V(self, eta, S, frozen=False):
        k = 0.0 if frozen else 1.0
        slopes = (k * self.dw_plus(S), k * self.dw_minus(S), k * self.dkappa(S))
        return E.general_edge_functions(eta, self.w_plus(S), self.w_minus(S), self.kappa(S),
                                        slopes)


def const(v):
    return lambda S: v


def test_rectangular_edges_are_exact():
    W = 0.1
    r = Ribbon(const(0.0), const(0.0), const(W / 2), const(W / 2))
    for eta in ETAS:
        Vm, Vp = r.model_V(eta, 0.3)
        assert Vm == -W / 2 and Vp == W / 2
        assert abs(r.exact_V(eta, 0.3, 1, 3 * W) - W / 2) < 10 * EPS * W
        assert abs(r.exact_V(eta, 0.3, -1, 3 * W) + W / 2) < 10 * EPS * W


@pytest.mark.parametrize("kW", [0.3, 1.0, 1.6])
def test_annular_edges_are_eq_Bounds_and_exact(kW):
    W = 0.1
    kg = kW / W
    r = Ribbon(const(kg), lambda S: kg * S, const(W / 2), const(W / 2))
    # the generatrix must reach the inner edge: 1 − a c > 0
    fine = np.linspace(-1.5, 1.5, 61)
    etas = fine[E.edge_discriminant(fine, W / 2, kg) > 0.01]
    assert len(etas) >= 3
    for eta in etas:
        Vm, Vp = r.model_V(eta, 0.2)
        Bm, Bp = g.edge_functions(eta, W, kg)
        assert abs(Vm - Bm) < 20 * EPS * W and abs(Vp - Bp) < 20 * EPS * W
        for sign, V in ((1, Vp), (-1, Vm)):
            assert abs(r.exact_V(eta, 0.2, sign, 4 * W) - V) < 1e-12 * W


def test_unequal_constant_offsets_on_an_annulus_are_exact():
    # a centre-line off the middle of the annulus: circles of radii 1/kg - w+ and 1/kg + w-
    kg, wp, wm = 6.0, 0.04, 0.09
    r = Ribbon(const(kg), lambda S: kg * S, const(wp), const(wm))
    for eta in ETAS[E.edge_discriminant(ETAS, wp, kg) > 0.01]:
        Vm, Vp = r.model_V(eta, 0.5)
        assert abs(r.exact_V(eta, 0.5, 1, 0.5) - Vp) < 1e-12 * wp
        assert abs(r.exact_V(eta, 0.5, -1, 0.5) - Vm) < 1e-12 * wm


def _variable_family(W, strong):
    """Smooth variable width and curvature on L = 1; strong: kappa_g W = O(1)."""
    L, a = 1.0, 2.0 * np.pi
    k0, k1 = ((0.5 / W, 0.2 / W) if strong else (1.0, 0.5))
    kappa = lambda S: k0 + k1 * np.sin(a * S / L)
    theta = lambda S: k0 * S + k1 * L / a * (1.0 - np.cos(a * S / L))
    dkappa = lambda S: k1 * a / L * np.cos(a * S / L)
    wp = lambda S: W * (0.5 + 0.2 * np.sin(a * S / L))
    dwp = lambda S: W * 0.2 * a / L * np.cos(a * S / L)
    wm = lambda S: W * (0.45 - 0.15 * np.cos(a * S / L))
    dwm = lambda S: W * 0.15 * a / L * np.sin(a * S / L)
    return Ribbon(kappa, theta, wp, wm, dkappa, dwp, dwm)


def _errors(W, strong, frozen, S=0.37, etas=ETAS):
    r = _variable_family(W, strong)
    err = 0.0
    reach = lambda eta: min(E.edge_discriminant(eta, r.w_plus(S), r.kappa(S)),
                            E.edge_discriminant(eta, -r.w_minus(S), r.kappa(S)))
    for eta in [e for e in etas if reach(e) > 0.05]:
        Vm, Vp = r.model_V(eta, S, frozen)
        for sign, V in ((1, Vp), (-1, Vm)):
            err = max(err, abs(r.exact_V(eta, S, sign, 6 * W) - V))
    return err / W


@pytest.mark.parametrize("strong", [False, True])
def test_variable_edges_converge_at_second_order_in_W_over_L(strong):
    Ws = np.array([0.02, 0.01, 0.005, 0.0025])
    etas = ETAS[np.abs(ETAS) <= (0.8 if strong else 1.5)]
    err = np.array([_errors(W, strong, False, etas=etas) for W in Ws])
    frozen = np.array([_errors(W, strong, True, etas=etas) for W in Ws])
    rate = np.polyfit(np.log(Ws), np.log(err), 1)[0]
    frozen_rate = np.polyfit(np.log(Ws), np.log(frozen), 1)[0]
    print(f"strong={strong}: |dV|/W = {err}, rate {rate:.3f}; frozen {frozen}, rate {frozen_rate:.3f}")
    assert 1.8 < rate < 2.3, f"first-order corrected edges: error/W ~ (W/L)^2, got rate {rate}"
    assert 0.8 < frozen_rate < 1.3, f"frozen data: error/W ~ W/L, got rate {frozen_rate}"
    # the stated bound: |dV| <= C W (W/L)^2 with a modest C
    assert np.all(err <= 5.0 * Ws**2), err / Ws**2


def test_piecewise_linear_tables_away_from_rows():
    # a variable-width strip from a table: away from the rows w'' = 0 and kg' = 0, so the
    # first-order correction leaves only the w'^2 term
    W, L = 0.05, 1.0
    wp_tab = ((0.0, 0.02), (0.5, 0.03), (1.0, 0.025))
    wm_tab = ((0.0, 0.025), (1.0, 0.03))
    kg_tab = ((0.0, 2.0), (1.0, 2.0))
    curve = ReferenceCurve(kg_tab, L)
    r = Ribbon(lambda S: float(prof.values(kg_tab, S)), lambda S: float(curve.theta(S)),
               lambda S: float(prof.values(wp_tab, S)), lambda S: float(prof.values(wm_tab, S)),
               None, lambda S: float(prof.slopes(wp_tab, S)),
               lambda S: float(prof.slopes(wm_tab, S)))
    S = 0.25  # |S − 0.5| far beyond |sigma0| ~ eta W
    for eta in ETAS:
        Vm, Vp = r.model_V(eta, S)
        for sign, V in ((1, Vp), (-1, Vm)):
            exact = r.exact_V(eta, S, sign, 4 * W)
            slope = float(prof.slopes(wp_tab if sign > 0 else wm_tab, S))
            assert abs(exact - V) <= 2.0 * W * slope**2 * (1 + eta**2) + 1e-14, (eta, sign)


def test_reference_curve_integrates_kappa_g():
    L = 2.0
    tab = ((0.0, 0.5), (0.7, -1.0), (2.0, 1.5))
    curve = ReferenceCurve(tab, L)
    S = np.linspace(0.0, L, 9)
    # theta by quadrature of the table
    th = [quad(lambda s: float(prof.values(tab, s)), 0, x, points=[0.7], epsabs=1e-15)[0] for x in S]
    assert np.allclose(curve.theta(S), th, rtol=0, atol=1e-14)
    X = curve.position(S)
    for x, Xi, Yi in zip(S, X[0], X[1]):
        c = quad(lambda s: np.cos(curve.theta(s)), 0, x, points=[0.7], epsabs=1e-15)[0]
        s = quad(lambda s: np.sin(curve.theta(s)), 0, x, points=[0.7], epsabs=1e-15)[0]
        assert abs(Xi - c) < 1e-13 and abs(Yi - s) < 1e-13
    # a constant table is the circle of the constant number
    circle = ReferenceCurve(1.3, L).position(S)
    table = ReferenceCurve(((0.0, 1.3), (L, 1.3)), L).position(S)
    assert np.allclose(circle, table, rtol=0, atol=1e-14)


def test_edge_discriminant_is_the_root_of_the_quadratic():
    # r² = 1 − a c and 1 − a V0 = r: the no-division root solves a V² − 2 V + c = 0
    rng = np.random.default_rng(3)
    eta, kg, n = rng.uniform(-1, 1, 50), rng.uniform(-5, 5, 50), rng.uniform(-0.1, 0.1, 50)
    keep = E.edge_discriminant(eta, n, kg) > 0.0
    eta, kg, n = eta[keep], kg[keep], n[keep]
    V0 = E.osculating_edge(eta, n, kg)
    a, c = (1 + eta**2) * kg, n * (2 - kg * n)
    assert np.allclose(a * V0**2 - 2 * V0 + c, 0.0, atol=20 * EPS)
    assert np.allclose(1 - a * V0, np.sqrt(E.edge_discriminant(eta, n, kg)), atol=20 * EPS)
