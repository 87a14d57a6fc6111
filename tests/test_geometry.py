"""Geometry and energy densities: eq:Energy4 reduces to eq:Energy5 and eq:Energy6."""
import numpy as np
import pytest

from fem_ribbon import geometry as g
from fem_ribbon.energy import ribbon_energy_density

EPS = np.finfo(float).eps


def closed_form_factor(u):
    return np.log((1 + u / 2) / (1 - u / 2)) / u


def test_wunderlich_factor_series_matches_closed_form():
    u = np.concatenate([np.linspace(-1.99, -0.05, 200), np.linspace(0.05, 1.99, 200)])
    f = g.wunderlich_factor(u)
    assert np.allclose(f, closed_form_factor(u), rtol=50 * EPS, atol=0)


def test_wunderlich_factor_exact_at_zero():
    assert g.wunderlich_factor(np.array([0.0]))[0] == 1.0
    u = np.array([1e-8, 1e-4])
    assert np.allclose(g.wunderlich_factor(u), 1 + u**2 / 12, rtol=10 * EPS)


def test_series_and_closed_form_agree_at_switch():
    r = g.SERIES_RADIUS
    A = np.array([2 * r * (1 - 1e-9), 2 * r * (1 + 1e-9)])  # |A W/2| on both sides, W = 1
    I = g.transverse_integral(A, -0.5, 0.5)
    # the two sides differ by the slope times 2e-9 (~1e-10); a branch mismatch would be far larger
    assert abs(I[0] - I[1]) < 1e-9


def test_energy4_reduces_to_energy5():
    rng = np.random.default_rng(1)
    w1, eta, etap = rng.normal(size=(3, 50))
    W, D = 0.3, 2.0
    e = ribbon_energy_density("wunderlich", w1, eta, etap, D, W, 0.0, (0, 0, 0), 0.3)
    expected = 0.5 * D * W * w1**2 * (1 + eta**2) ** 2 * closed_form_factor(etap * W)
    assert np.allclose(e, expected, rtol=100 * EPS)


def test_energy5_tends_to_energy6_as_width_vanishes():
    w1, eta, etap, D = 1.3, 0.7, 2.0, 1.0
    ratios = []
    for W in (1e-1, 1e-2, 1e-3):
        eW = ribbon_energy_density("wunderlich", w1, eta, etap, D, W, 0.0, (0, 0, 0), 0.0)
        eS = ribbon_energy_density("sadowsky", w1, eta, etap, D, W, 0.0, (0, 0, 0), 0.0)
        ratios.append(eW / eS - 1.0)
    rate = np.polyfit(np.log([1e-1, 1e-2, 1e-3]), np.log(ratios), 1)[0]
    assert abs(rate - 2.0) < 0.01, f"Wunderlich/Sadowsky - 1 should vanish like W², rate {rate}"


def test_K0_is_singular():
    w1, eta = 1.7, -0.4
    K33, K31, K11 = g.K0_components(w1, eta)
    assert abs(K33 * K11 - K31**2) < 10 * EPS


def test_cylindrical_natural_moment_is_eq_MomentQEx():
    kr, nu = 2.0, 0.3
    Q = g.natural_moment_tensor((-kr, 0.0, 0.0), nu)
    assert np.allclose(Q, (-kr, 0.0, -nu * kr))


def test_energy4_cylindrical_is_energy7():
    w1, eta, etap, W, D, kr, nu = 1.1, 0.4, 0.8, 0.2, 1.5, 0.7, 0.3
    e = ribbon_energy_density("wunderlich", w1, eta, etap, D, W, 0.0, (-kr, 0, 0), nu)
    expected = 0.5 * D * W * (w1**2 * (1 + eta**2) ** 2 * closed_form_factor(etap * W)
                              - 2 * kr * w1 * (1 + nu * eta**2))
    assert np.isclose(e, expected, rtol=100 * EPS)


def test_annular_edges_tend_to_rectangular():
    eta = np.array([0.0, 0.5, 2.0])
    for kg in (1e-3, 1e-6):
        Vm, Vp = g.edge_functions(eta, 0.2, kg)
        tol = (1 + eta**2) * 0.2**2 * kg  # the first correction is O(kappa_g W²)
        assert np.all(abs(Vm + 0.1) <= tol) and np.all(abs(Vp - 0.1) <= tol)


def test_annular_edges_solve_their_quadratic():
    eta, W, kg = 0.6, 0.3, 1.5
    Vm, Vp = g.edge_functions(eta, W, kg)
    for V, sign in ((Vp, 1), (Vm, -1)):
        lhs = (V - 1 / kg) ** 2 + (eta * V) ** 2
        assert np.isclose(lhs, (1 / kg - sign * W / 2) ** 2, rtol=100 * EPS)


def test_wunderlich_factor_of_slope_is_f_at_two_tanh():
    """f(eta' W) at eta' W = 2 tanh(s) is s / tanh(s), series branch included."""
    from fem_ribbon.geometry import wunderlich_factor, wunderlich_factor_of_slope
    s = np.concatenate([np.linspace(-3.0, 3.0, 61), [1e-9, 0.0999, 0.1001, -0.05]])
    got = wunderlich_factor_of_slope(s)
    want = wunderlich_factor(2.0 * np.tanh(s))
    assert np.allclose(got, want, rtol=200 * np.finfo(float).eps, atol=0.0), np.max(abs(got - want))
    assert wunderlich_factor_of_slope(np.array([0.0]))[0] == 1.0


def test_graded_vertices_crowd_at_centre():
    from fem_ribbon.formulation import graded_vertices
    v = graded_vertices(40, 2.0, 1.0, 2.0)
    h = np.diff(v)
    assert len(v) == 41 and v[0] == 0.0 and np.isclose(v[-1], 2.0) and np.all(h > 0)
    assert h[19] < h[0] / 10 and np.isclose(v[20], 1.0)
    assert graded_vertices(40, 2.0, 1.0, 1.0) is None


def test_series_branch_is_quiet_in_any_length_unit():
    """The closed form is not evaluated outside the domain where the series is used: a flat
    strip 8 mm wide (V± = ±4) gives no numpy warning; a point truly outside still warns."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        I = g.transverse_integral(np.array([0.0, 1e-3]), -4.0, 4.0)
    assert I[0] == 8.0 and abs(I[1] / 8.0 - 1.0) < 1e-5
    with pytest.warns(RuntimeWarning):
        assert np.isnan(g.transverse_integral(np.array([1.0]), -4.0, 4.0)[0])
