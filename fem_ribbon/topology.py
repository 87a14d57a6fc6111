"""Topology of closed framed curves (ribbons, rods): Călugăreanu–White–Fuller, Lk = Tw + Wr.

Input convention, shared by every function:

* ``x`` (n, 3) [m]: centre-line samples over one period, closed: ``x[-1] == x[0]``.
* ``S`` (n,) [m]: strictly increasing stations (arc length; any parameter gives the same
  numbers because Tw, Wr and Lk are invariant under reparametrisation). ``None`` means
  cumulative chord length.
* ``d1`` (n, 3) [-]: director, roughly normal to the tangent (it is projected onto the normal
  plane and normalised). It must close up to sign: ``d1[-1] = +d1[0]`` (orientable ribbon,
  integer Lk) or ``d1[-1] = -d1[0]`` (Möbius-type ribbon, half-integer Lk).

Frame convention: d3 = t (unit tangent), d1, d2 = d3 × d1, so that
Tw = (1/2π) ∮ (t × d1)·d1' ds = (1/2π) ∮ ω3 ds is positive when d1 turns right-handedly
about t.

Methods (h = spacing between samples):

* Writhe, ``quadrature="polygon"`` (default): the Gauss double integral of the closed polygon
  through the samples, evaluated exactly segment pair by segment pair as a signed solid angle
  (Levitt 1983; Klenin & Langowski 2000), here with the Van Oosterom–Strackee atan2 form,
  which stays accurate for nearly coplanar pairs. The polygon's writhe differs from the smooth
  curve's by O(h²).
* Writhe, ``quadrature="spline"``: trapezoid rule on a periodic cubic spline resampled at
  ``resample`` points, diagonal set to its limit 0. The integrand has a |s − s'| kink on the
  diagonal, so this is also O(h²); it is an independent cross-check.
* Twist: tangents from a periodic cubic spline, d1 carried from one station to the next by the
  minimal rotation t_i → t_{i+1} (discrete parallel transport) and the signed angle to the next
  d1 accumulated. Only local increments are summed, so the sign at closure is irrelevant; the
  error is O(h²).
* ``extrapolate=True`` (writhe polygon, twist, linking_number): one Richardson step
  (4 f_h − f_2h)/3 with every other sample. Both errors expand in even powers of h for
  smoothly graded samples, so this is O(h⁴); it needs an even number of segments (odd n).
* Gauss linking number: exact Gauss integral of two closed polygons (the same pair formula),
  an integer up to round-off whenever the polygons are disjoint.

Measured (tests/test_topology.py) on the chiral curve x(s) = (r cos s, r sin s,
sin 2s + 0.3 cos 3s), r = 1 + 0.6 cos 3s, Wr = −0.1859988 by Fuller's formula, 256 segments:
writhe error 6.1e-4 (polygon), 2.5e-6 (extrapolated); twist error 4.1e-4, 2.9e-7; Tw + Wr
within 2.0e-4, 2.8e-6 of the exact half-integer; Gauss linking number within 2e-16.
"""
import numpy as np
from scipy.interpolate import CubicSpline

__all__ = ["writhe", "twist", "linking_number", "linking_number_gauss"]

# Closure |x[-1] - x[0]| is compared with this times the curve's size: generous enough for
# samples computed as cos(2π), tight enough to reject a curve that is genuinely open.
_CLOSE_RTOL = 1e-8
# d1 is normalised before its closure test, so this tolerance is absolute [-].
_D1_CLOSE_TOL = 1e-6
# Pair blocks are evaluated in chunks of about this many pairs to bound memory (~50 MB).
_CHUNK_PAIRS = 200_000
_QUADRATURES = ("polygon", "spline")


# --------------------------------------------------------------------------- validation
def _as_curve(x):
    """Validated closed centre-line x (n, 3) [m] as a float array."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] < 5:
        raise ValueError(f"x must have shape (n, 3) with n >= 5, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x must be finite")
    size = np.ptp(x, axis=0).max()
    if size == 0.0 or np.linalg.norm(x[-1] - x[0]) > _CLOSE_RTOL * size:
        raise ValueError("x must be a closed curve with x[-1] == x[0]")
    if np.any(np.linalg.norm(np.diff(x[:-1], axis=0), axis=1) == 0.0):
        raise ValueError("x has repeated consecutive samples (zero-length segment)")
    return x


def _as_stations(S, x):
    """Validated stations S (n,) [m]; cumulative chord length when S is None."""
    if S is None:
        return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=1))])
    S = np.asarray(S, dtype=float)
    if S.shape != (x.shape[0],):
        raise ValueError(f"S must have shape ({x.shape[0]},) to match x, got {S.shape}")
    if not np.all(np.isfinite(S)) or np.any(np.diff(S) <= 0.0):
        raise ValueError("S must be finite and strictly increasing")
    return S


def _as_director(d1, x):
    """Validated director d1 (n, 3) as a float array (not yet projected)."""
    d1 = np.asarray(d1, dtype=float)
    if d1.shape != x.shape:
        raise ValueError(f"d1 must have shape {x.shape} to match x, got {d1.shape}")
    if not np.all(np.isfinite(d1)):
        raise ValueError("d1 must be finite")
    return d1


def _as_eps(eps, x):
    """Validated push-off distance eps [m]; a quarter of the shortest segment when None."""
    if eps is None:
        # Far below the curve's reach for any sampling that resolves the curve.
        return 0.25 * np.linalg.norm(np.diff(x, axis=0), axis=1).min()
    eps = float(eps)
    if not np.isfinite(eps) or eps <= 0.0:
        raise ValueError(f"eps must be a positive finite length, got {eps}")
    return eps


def _check_halvable(x):
    """Raise unless every other sample of x still gives a closed curve of >= 5 points."""
    if (len(x) - 1) % 2 or len(x) < 9:
        raise ValueError("extrapolate needs x with an even number of segments (odd n >= 9)")


def _richardson(fine, coarse):
    """Richardson step for an O(h²) error from results at spacings h and 2h."""
    return (4.0 * fine - coarse) / 3.0


# --------------------------------------------------------------------------- geometry
def _unit(v):
    """Rows of v scaled to unit length."""
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _spline(x, S):
    """Periodic cubic spline through the closed samples x(S)."""
    return CubicSpline(S, x, axis=0, bc_type="periodic")


def _tangents(x, S):
    """Unit tangents (n, 3) at the stations, from the periodic spline."""
    return _unit(_spline(x, S)(S, 1))


def _normal_director(d1, t):
    """d1 projected onto the normal plane of t and normalised (n, 3)."""
    d = d1 - np.sum(d1 * t, axis=1, keepdims=True) * t
    norm = np.linalg.norm(d, axis=1)
    # A director (almost) along the tangent defines no frame.
    if np.any(norm <= 1e-8 * np.linalg.norm(d1, axis=1)) or np.any(norm == 0.0):
        raise ValueError("d1 must not be parallel to the tangent")
    return d / norm[:, None]


def _closure_sign(d):
    """+1 if the unit director closes (d[-1] = d[0]), −1 if it closes up to sign."""
    if np.linalg.norm(d[-1] - d[0]) <= _D1_CLOSE_TOL:
        return 1
    if np.linalg.norm(d[-1] + d[0]) <= _D1_CLOSE_TOL:
        return -1
    raise ValueError("d1 must close up to sign: d1[-1] = ±d1[0] (after projection)")


def _frame(x, d1, S):
    """Validated (x, S, t, unit normal d1, closure sign) for the framed-curve functions."""
    x = _as_curve(x)
    S = _as_stations(S, x)
    t = _tangents(x, S)
    d = _normal_director(_as_director(d1, x), t)
    return x, S, t, d, _closure_sign(d)


# --------------------------------------------------------------------------- Gauss kernel
def _triangle_solid_angle(a, b, c):
    """Signed solid angle [sr] of the triangle (a, b, c) seen from the origin.

    Van Oosterom & Strackee (1983); atan2 keeps nearly flat triangles accurate, where the
    arcsin form of Klenin & Langowski loses half the digits.
    """
    la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (a, b, c))
    num = np.einsum("...i,...i->...", a, np.cross(b, c))
    den = (la * lb * lc + np.einsum("...i,...i->...", a, b) * lc
           + np.einsum("...i,...i->...", a, c) * lb + np.einsum("...i,...i->...", b, c) * la)
    return 2.0 * np.arctan2(num, den)


def _segment_pair_gauss(p1, p2, p3, p4):
    """Exact ∫∫ (t×t')·(x−x')/|x−x'|³ ds ds' / 4π over segments p1→p2 and p3→p4 [-].

    It is the solid angle of the parallelogram {x' − x} (vertices r13, r23, r24, r14, in the
    orientation of the parametrisation) over 4π; split into two triangles.
    """
    r13, r14, r23, r24 = p3 - p1, p4 - p1, p3 - p2, p4 - p2
    omega = _triangle_solid_angle(r13, r23, r24) + _triangle_solid_angle(r13, r24, r14)
    return omega / (4.0 * np.pi)


def _polygon_gauss(a, b, skip_near=False):
    """Σ over segment pairs of two closed polygons (vertex rows, last vertex ≠ first) [-].

    With skip_near the two polygons are the same one and the self and adjacent pairs, whose
    contribution is 0 (coplanar), are dropped so that no 0/0 occurs.
    """
    a0, a1 = a, np.roll(a, -1, axis=0)
    b0, b1 = b, np.roll(b, -1, axis=0)
    m, k = len(a), len(b)
    j = np.arange(k)
    chunk = max(1, _CHUNK_PAIRS // k)
    total = 0.0
    for start in range(0, m, chunk):
        i = np.arange(start, min(start + chunk, m))
        g = _segment_pair_gauss(a0[i, None], a1[i, None], b0[None, :], b1[None, :])
        if skip_near:
            gap = (j[None, :] - i[:, None]) % k
            g = np.where((gap == 0) | (gap == 1) | (gap == k - 1), 0.0, g)
        total += g.sum()
    return float(total)


# --------------------------------------------------------------------------- writhe
def _writhe_polygon(v):
    """Writhe of the closed polygon with distinct vertices v (m, 3) [-], exact."""
    return _polygon_gauss(v, v, skip_near=True)


def _writhe_trapezoid(spline, s):
    """Trapezoid-rule writhe on the uniform periodic grid s (no end point) [-]."""
    p, dp = spline(s), spline(s, 1)
    h = s[1] - s[0]
    total = 0.0
    chunk = max(1, _CHUNK_PAIRS // len(s))
    for start in range(0, len(s), chunk):
        i = slice(start, start + chunk)
        r = p[i, None] - p[None, :]
        dist = np.linalg.norm(r, axis=-1)
        num = np.einsum("...i,...i->...", np.cross(dp[i, None], dp[None, :]), r)
        with np.errstate(divide="ignore", invalid="ignore"):
            f = num / dist**3
        total += np.where(dist == 0.0, 0.0, f).sum()  # diagonal limit is 0
    return float(total * h * h / (4.0 * np.pi))


def _writhe_once(x, S, quadrature, resample):
    """Writhe [-] of validated samples by one quadrature, without extrapolation."""
    if quadrature == "polygon" and resample is None:
        return _writhe_polygon(x[:-1])
    m = 2 * (len(x) - 1) if resample is None else int(resample)
    s = S[0] + (S[-1] - S[0]) * np.arange(m) / m
    spline = _spline(x, S)
    if quadrature == "polygon":
        return _writhe_polygon(spline(s))
    return _writhe_trapezoid(spline, s)


def writhe(x, S=None, quadrature="polygon", resample=None, extrapolate=False):
    """Writhe Wr [-] of the closed curve x (n, 3) [m] (Gauss double integral).

    quadrature="polygon": exact writhe of the polygon through the samples (or through
    `resample` points of the periodic spline x(S) when given), O(h²) from the smooth curve.
    quadrature="spline": trapezoid rule on `resample` (default 2(n − 1)) points of the
    periodic spline, diagonal limit 0, O(h²).
    extrapolate=True (polygon only): Richardson step (4 Wr_h − Wr_2h)/3 with every other
    sample, O(h⁴) for smoothly graded samples; needs an even number of segments.
    """
    if quadrature not in _QUADRATURES:
        raise ValueError(f"quadrature must be one of {_QUADRATURES}, got {quadrature!r}")
    if extrapolate and quadrature != "polygon":
        # The spline rule's error has no clean even-power expansion (diagonal kink).
        raise ValueError("extrapolate requires quadrature='polygon'")
    x = _as_curve(x)
    S = _as_stations(S, x)
    if resample is not None and (int(resample) != resample or resample < 8
                                 or (extrapolate and resample % 2)):
        raise ValueError(f"resample must be an (even, if extrapolating) integer >= 8, "
                         f"got {resample!r}")
    if not extrapolate:
        return _writhe_once(x, S, quadrature, resample)
    if resample is None:
        _check_halvable(x)
        return _richardson(_writhe_once(x, S, quadrature, None),
                           _writhe_once(x[::2], S[::2], quadrature, None))
    return _richardson(_writhe_once(x, S, quadrature, resample),
                       _writhe_once(x, S, quadrature, resample // 2))


# --------------------------------------------------------------------------- twist
def _transport(v, a, c):
    """Rows of v (⊥ a) carried by the minimal rotation taking unit a to unit c."""
    k = np.cross(a, c)
    kv = np.cross(k, v)
    # Rodrigues with unnormalised axis: R = I + [k]x + [k]x² / (1 + a·c); fine unless a = −c.
    return v + kv + np.cross(k, kv) / (1.0 + np.sum(a * c, axis=1))[:, None]


def _twist_increments(t, d):
    """Angles [rad] by which d turns about t between consecutive stations (n − 1,)."""
    p = _transport(d[:-1], t[:-1], t[1:])
    sin = np.sum(np.cross(p, d[1:]) * t[1:], axis=1)
    return np.arctan2(sin, np.sum(p * d[1:], axis=1))


def _twist_once(d1, x, S):
    """Twist [-] by discrete parallel transport, without extrapolation."""
    _, _, t, d, _ = _frame(x, d1, S)
    if np.any(np.sum(t[:-1] * t[1:], axis=1) <= 0.0):
        # Beyond a quarter turn of the tangent per step the transport is meaningless.
        raise ValueError("x is under-resolved: the tangent turns by > 90° between samples")
    return float(_twist_increments(t, d).sum() / (2.0 * np.pi))


def twist(d1, x, S=None, extrapolate=False):
    """Twist Tw = (1/2π) ∮ (t × d1)·d1' ds [-] of the frame (t, d1, t × d1) on x (n, 3) [m].

    Half-integer total turns are allowed (d1[-1] = −d1[0]); O(h²) accurate, O(h⁴) with
    extrapolate=True (Richardson with every other sample; needs an even number of segments).
    """
    fine = _twist_once(d1, x, S)
    if not extrapolate:
        return fine
    _check_halvable(np.asarray(x))
    S = _as_stations(S, _as_curve(x))
    return _richardson(fine, _twist_once(np.asarray(d1)[::2], np.asarray(x)[::2], S[::2]))


# --------------------------------------------------------------------------- linking
def linking_number(x, d1, S=None, extrapolate=False):
    """Linking number Lk = Tw + Wr [-] of the ribbon (x, d1); half-integer for a Möbius band.

    Both terms O(h²) (polygon writhe, transported twist), O(h⁴) with extrapolate=True.
    """
    return (twist(d1, x, S, extrapolate=extrapolate)
            + writhe(x, S, quadrature="polygon", extrapolate=extrapolate))


def linking_number_gauss(x, d1, S=None, eps=None):
    """Lk [-] from the Gauss linking integral of x and its push-off x + eps d1 [m].

    Orientable framing: Lk = Lk_Gauss(x, x + eps d1). Möbius framing (d1[-1] = −d1[0]):
    x + eps d1 is not closed, but following it around twice (x + eps d1 on the first lap,
    x − eps d1 on the second) gives the band's single closed edge; by bilinearity of Lk it
    links the centre-line 2 Lk times (each lap contributes Tw + Wr as eps → 0), hence the
    division by 2. Exact for the polygons (round-off only); equal to the smooth ribbon's Lk
    when eps is below the ribbon's reach and d1 turns by much less than π per sample.
    """
    x, _, _, d, sign = _frame(x, d1, S)
    eps = _as_eps(eps, x)
    centre = x[:-1]
    edge = centre + eps * d[:-1]
    laps = 1
    if sign < 0:
        edge = np.concatenate([edge, centre - eps * d[:-1]])
        laps = 2
    return _polygon_gauss(centre, edge) / laps
