"""A scene value along the centre-line: a number (constant) or a table [[S, value], ...].

A table is piecewise linear in S between its points (np.interp), S strictly increasing and
covering [0, L].  Why tables: they are plain TOML, a kirigami strip patched from straight
pieces is exactly one, their scaling to the dimensionless twin is S / L and value / unit (an
expression of S would need its S rescaled inside it), and they are validated point by point
without an expression parser.  Derivatives are those of the pieces (d/dS of a piece; at a
break point the right one).
"""

import numpy as np

from .schema import fail, number

__all__ = ["is_table", "check_profile", "check_cover", "values", "slopes", "scaled", "break_points",
           "profile_range"]


def is_table(value):
    """True for a table [[S, value], ...], False for a number."""
    return isinstance(value, (list, tuple))


def check_profile(key, value):
    """A number, or a table of >= 2 rows [S, value] with S strictly increasing, as floats/tuples."""
    if not is_table(value):
        return number(key, value)
    if len(value) < 2:
        fail(key, f"a table needs at least 2 rows [S, value], got {value!r}")
    rows = []
    for i, row in enumerate(value):
        if not is_table(row) or len(row) != 2:
            fail(f"{key}[{i}]", f"must be a row [S, value] of 2 numbers, got {row!r}")
        rows.append((number(f"{key}[{i}][0]", row[0]), number(f"{key}[{i}][1]", row[1])))
        if i and rows[i][0] <= rows[i - 1][0]:
            fail(f"{key}[{i}][0]", f"S must increase strictly along the table, got {rows[i][0]!r} "
                                   f"after {rows[i - 1][0]!r}")
    return tuple(rows)


def check_cover(key, value, length):
    """A table's S covers [0, L] (to 4 ulps of L, the twin's rounding), else a SceneError."""
    if not is_table(value):
        return
    tol = 4.0 * np.finfo(float).eps * length
    if value[0][0] > tol or value[-1][0] < length - tol:
        fail(key, f"the table's S must cover [0, ribbon.length] = [0, {length:g}], got "
                  f"[{value[0][0]:g}, {value[-1][0]:g}]")


def values(profile, S):
    """The profile at S (numpy array)."""
    S = np.asarray(S, dtype=float)
    if not is_table(profile):
        return np.full_like(S, float(profile))
    s, v = np.asarray(profile, dtype=float).T
    return np.interp(S, s, v)


def slopes(profile, S):
    """d/dS of the profile at S: that of the piece holding S (0 for a number)."""
    S = np.asarray(S, dtype=float)
    if not is_table(profile):
        return np.zeros_like(S)
    s, v = np.asarray(profile, dtype=float).T
    piece = np.clip(np.searchsorted(s, S, side="right") - 1, 0, len(s) - 2)
    return (v[piece + 1] - v[piece]) / (s[piece + 1] - s[piece])


def break_points(*profiles, length):
    """The sorted S in [0, L] where any table has a row, with 0 and L."""
    pts = [0.0, length]
    for p in profiles:
        if is_table(p):
            pts += [s for s, _ in p if 0.0 < s < length]
    return np.unique(pts)


def scaled(profile, s_factor, v_factor):
    """The profile with S times s_factor and values times v_factor (the twin's units)."""
    if not is_table(profile):
        return float(profile) * v_factor
    return tuple((float(s) * s_factor, float(v) * v_factor) for s, v in profile)


def profile_range(profile):
    """(min, max) of the profile's values (a piecewise-linear table takes them at its rows)."""
    if not is_table(profile):
        return float(profile), float(profile)
    v = [r[1] for r in profile]
    return min(v), max(v)


