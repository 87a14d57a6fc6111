"""Tests for fem_ribbon.topology: Lk = Tw + Wr on circles and a non-planar closed curve."""
import numpy as np
import pytest

from fem_ribbon.topology import linking_number, linking_number_gauss, twist, writhe

# Non-planar test curve: a graph z(s) over the planar star r(s) (polar angle s):
# x = (r cos s, r sin s, z), r = 1 + A cos 3s, z = B sin 2s + C cos 3s. Being a graph over a
# simple planar curve, (i) its vertical push-off never meets it, so the vertical framing has
# Lk = 0 exactly, and (ii) the straight deformation from the planar star (Wr = 0) keeps it
# embedded with tangents never antipodal, so Fuller's 1-D formula gives Wr independently.
A, B, C = 0.6, 1.0, 0.3


def _rotation():
    """A fixed generic rotation, so that 'planar' is not 'z = 0' (exercises round-off)."""
    q, _ = np.linalg.qr(np.array([[1.0, 2.0, 0.5], [-0.3, 1.0, 2.0], [0.7, -1.1, 1.0]]))
    return q


def _circle(n, radius=2.0, k=0):
    """Rotated circle: (x, S = arc length, d1 turned by k π S/L from the inward normal)."""
    s = 2.0 * np.pi * np.arange(n + 1) / n
    c, sn = np.cos(s), np.sin(s)
    x = radius * np.stack([c, sn, 0 * s], 1)
    normal = -np.stack([c, sn, 0 * s], 1)
    binormal = np.cross(np.stack([-sn, c, 0 * s], 1), normal)  # t × normal
    theta = k * s / 2.0  # k π S / L
    d1 = np.cos(theta)[:, None] * normal + np.sin(theta)[:, None] * binormal
    x[-1], d1[-1] = x[0], (-1) ** k * d1[0]  # exact closure, as a user would enforce it
    rot = _rotation()
    return x @ rot.T, radius * s, d1 @ rot.T


def _graph_derivatives(s, planar=False):
    """First and second s-derivatives of the test curve (or of its planar projection)."""
    r, r1, r2 = 1 + A * np.cos(3 * s), -3 * A * np.sin(3 * s), -9 * A * np.cos(3 * s)
    z1 = 0 * s if planar else 2 * B * np.cos(2 * s) - 3 * C * np.sin(3 * s)
    z2 = 0 * s if planar else -4 * B * np.sin(2 * s) - 9 * C * np.cos(3 * s)
    c, sn = np.cos(s), np.sin(s)
    x1 = np.stack([r1 * c - r * sn, r1 * sn + r * c, z1], 1)
    x2 = np.stack([r2 * c - 2 * r1 * sn - r * c, r2 * sn + 2 * r1 * c - r * sn, z2], 1)
    return x1, x2


def _unit_tangent(s, planar=False):
    """Unit tangent t and its s-derivative dt/ds (exact)."""
    x1, x2 = _graph_derivatives(s, planar)
    speed = np.linalg.norm(x1, axis=1)[:, None]
    t = x1 / speed
    return t, (x2 - t * np.sum(t * x2, 1)[:, None]) / speed


def _fuller_writhe(m=4096):
    """Wr of the test curve by Fuller (1978): planar star (Wr = 0) plus a 1-D integral.

    Wr1 − Wr0 = (1/2π) ∮ (t0 × t1)·(t0' + t1') / (1 + t0·t1) ds; the integrand is smooth and
    periodic, so the trapezoid rule is spectrally accurate (m = 2048 and 4096 agree to 1e-15).
    """
    s = 2.0 * np.pi * np.arange(m) / m
    (t0, dt0), (t1, dt1) = _unit_tangent(s, planar=True), _unit_tangent(s)
    f = np.sum(np.cross(t0, t1) * (dt0 + dt1), 1) / (1.0 + np.sum(t0 * t1, 1))
    return float(f.mean())  # (1/2π) · (2π/m) Σ f


WR_REF = _fuller_writhe()


def _graph_curve(n, k=0):
    """Test curve sampled at n segments (S = polar angle), d1 = vertical frame + k half-turns."""
    s = 2.0 * np.pi * np.arange(n + 1) / n
    r = 1 + A * np.cos(3 * s)
    x = np.stack([r * np.cos(s), r * np.sin(s), B * np.sin(2 * s) + C * np.cos(3 * s)], 1)
    t, _ = _unit_tangent(s)
    up = np.array([0.0, 0.0, 1.0]) - t[:, 2:3] * t
    up /= np.linalg.norm(up, axis=1, keepdims=True)
    theta = k * s / 2.0
    d1 = np.cos(theta)[:, None] * up + np.sin(theta)[:, None] * np.cross(t, up)
    x[-1] = x[0]
    return x, s, d1


def _fitted_rate(ns, errors):
    """Convergence order p from a log-log fit of |error| ~ n^(-p)."""
    return -np.polyfit(np.log(ns), np.log(np.abs(errors)), 1)[0]


def test_planar_circle_has_no_writhe_twist_or_linking():
    # Exact zeros in exact arithmetic; 1e-12 leaves room for ~1e-14 round-off summed over
    # n² = 4e4 pair terms of opposite signs.
    x, S, d1 = _circle(200)
    assert abs(writhe(x, S)) < 1e-12
    assert abs(writhe(x, S, extrapolate=True)) < 1e-12
    assert abs(twist(d1, x, S)) < 1e-12
    assert abs(linking_number(x, d1, S)) < 1e-12
    assert abs(linking_number_gauss(x, d1, S)) < 1e-12


@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_circle_with_k_half_turns(k):
    # The tangent indicatrix of a circle is a great circle, so discrete transport is exact
    # and the samples see d1 turn by exactly k π / n per step: Tw = k/2 up to round-off.
    x, S, d1 = _circle(120, k=k)
    assert twist(d1, x, S) == pytest.approx(k / 2, abs=1e-12)
    assert linking_number(x, d1, S) == pytest.approx(k / 2, abs=1e-12)
    # The Gauss route is an independent, exact count for polygons (k odd: Möbius doubling).
    assert linking_number_gauss(x, d1, S) == pytest.approx(k / 2, abs=1e-12)
    assert linking_number_gauss(x, d1, S, eps=0.3) == pytest.approx(k / 2, abs=1e-12)


def test_writhe_matches_fuller_reference():
    assert abs(WR_REF) > 0.1  # a genuinely chiral curve, not a symmetric Wr = 0 case
    x, S, _ = _graph_curve(512)
    # The computations are deterministic, so the tolerances are 2× the errors measured at
    # n = 512 (1.5e-4, 1.5e-7, 8.5e-6): far above round-off, far below the h² error of a
    # method one order worse (or of a sign slip, 0.37).
    assert writhe(x, S) == pytest.approx(WR_REF, abs=3e-4)
    assert writhe(x, S, extrapolate=True) == pytest.approx(WR_REF, abs=3e-7)
    assert writhe(x, S, quadrature="spline", resample=512) == pytest.approx(WR_REF, abs=2e-5)


def test_writhe_convergence_rates():
    ns = np.array([64, 128, 256, 512])
    plain = [writhe(*_graph_curve(n)[:2]) - WR_REF for n in ns]
    extrap = [writhe(*_graph_curve(n)[:2], extrapolate=True) - WR_REF for n in ns]
    # The polygon is exactly second order (error ratios 3.95, 3.99, 4.00 → 4 from below:
    # fitted 1.99), so a band around 2 checks the claim; Richardson must exceed order 2 by a
    # margin (fitted 3.8, ratios 10, 16, 16).
    assert 1.9 <= _fitted_rate(ns, plain) <= 2.1
    assert _fitted_rate(ns, extrap) >= 3.5


def test_twist_convergence_rates():
    # Vertical framing + 1 half-turn: Lk = 1/2 exactly, so Tw_ref = 1/2 − Wr_ref. From
    # n = 128 on (the extrapolated error changes sign near n = 64): fitted 2.00 and 4.1.
    ns = np.array([128, 256, 512])
    plain = [twist(c[2], c[0], c[1]) - (0.5 - WR_REF) for c in map(_graph_curve, ns, [1] * 3)]
    extrap = [twist(c[2], c[0], c[1], extrapolate=True) - (0.5 - WR_REF)
              for c in map(_graph_curve, ns, [1] * 3)]
    assert 1.9 <= _fitted_rate(ns, plain) <= 2.1
    assert _fitted_rate(ns, extrap) >= 3.5


@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_calugareanu_on_nonplanar_curve(k):
    x, S, d1 = _graph_curve(256, k=k)
    # Exact polygon linking count: must be k/2 to round-off, for two push-off distances.
    assert linking_number_gauss(x, d1, S) == pytest.approx(k / 2, abs=1e-12)
    assert linking_number_gauss(x, d1, S, eps=0.05) == pytest.approx(k / 2, abs=1e-12)
    # Tw + Wr is a quadrature: errors measured at n = 256 are 2.0e-4 (plain) and 2.8e-6
    # (extrapolated), for every k; tolerances 2× those, still far below a quarter.
    assert linking_number(x, d1, S) == pytest.approx(k / 2, abs=4e-4)
    assert linking_number(x, d1, S, extrapolate=True) == pytest.approx(k / 2, abs=6e-6)
    # Neither term alone is trivial: Wr ≈ −0.19, so Tw ≈ k/2 + 0.19.
    assert twist(d1, x, S, extrapolate=True) == pytest.approx(k / 2 - WR_REF, abs=1e-6)


def test_orientation_reversal_keeps_twist_and_writhe():
    x, S, d1 = _graph_curve(128, k=1)
    xr, Sr, dr = x[::-1], S[-1] - S[::-1], d1[::-1]
    assert writhe(xr, Sr) == pytest.approx(writhe(x, S), abs=1e-13)
    assert twist(dr, xr, Sr) == pytest.approx(twist(d1, x, S), abs=1e-12)


def _open_curve():
    """The circle with its last sample moved off the first one."""
    x, S, d1 = _circle(40)
    x[-1] += 1e-3
    return x, S, d1


@pytest.mark.parametrize("call, name", [
    (lambda x, S, d: writhe(x[:, :2], S), "x"),
    (lambda x, S, d: writhe(x, S[:-1]), "S"),
    (lambda x, S, d: twist(d[:-1], x, S), "d1"),
    (lambda x, S, d: twist(d, x, S[::-1]), "S"),
    (lambda x, S, d: linking_number(x, d[:, :2], S), "d1"),
    (lambda x, S, d: linking_number_gauss(x, d, S, eps=-1.0), "eps"),
    (lambda x, S, d: writhe(x, S, quadrature="simpson"), "quadrature"),
    (lambda x, S, d: writhe(*_circle(41)[:2], extrapolate=True), "extrapolate"),
])
def test_bad_shapes_and_arguments_raise(call, name):
    x, S, d1 = _circle(40)
    with pytest.raises(ValueError, match=name):
        call(x, S, d1)


@pytest.mark.parametrize("func", [
    lambda x, S, d: writhe(x, S),
    lambda x, S, d: twist(d, x, S),
    lambda x, S, d: linking_number(x, d, S),
    lambda x, S, d: linking_number_gauss(x, d, S),
])
def test_open_curve_raises(func):
    with pytest.raises(ValueError, match="x must be a closed curve"):
        func(*_open_curve())


def test_director_not_closing_up_to_sign_raises():
    x, S, d1 = _circle(40, k=1)
    d1[-1] = d1[20]  # a quarter turn away from ±d1[0]
    with pytest.raises(ValueError, match="d1 must close up to sign"):
        twist(d1, x, S)
