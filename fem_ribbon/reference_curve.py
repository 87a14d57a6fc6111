"""The planar reference centre-line of a ribbon from its geodesic curvature kappa_g(S).

theta(S) = ∫_0^S kappa_g is the angle of D3 from E3 = e_x about E2 = e_z, X(S) = ∫_0^S D3:
closed forms for a constant kappa_g (a line or a circular arc, as before), and for a
piecewise-linear table theta exactly (piecewise quadratic) and X by 8-point Gauss–Legendre
on a grid refined at the table's rows (smooth pieces: error far below round-off).
"""
import numpy as np

from . import kinematics as kin
from . import profile as prof

__all__ = ["ReferenceCurve"]

_GAUSS = np.polynomial.legendre.leggauss(8)
_PIECES = 256  # grid intervals over [0, L], refined at the table's rows


class ReferenceCurve:
    """X(S), theta(S) and the frame quaternion of the reference centre-line."""

    def __init__(self, kappa_g, length):
        self.kappa_g, self.length = kappa_g, float(length)
        self.constant = not prof.is_table(kappa_g)
        if not self.constant:
            grid = np.union1d(np.linspace(0.0, self.length, _PIECES + 1),
                              prof.break_points(kappa_g, length=self.length))
            self._grid = grid
            steps = np.array([self._segment(a, b) for a, b in zip(grid[:-1], grid[1:])])
            self._nodes = np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])

    def theta(self, S):
        """∫_0^S kappa_g [rad]."""
        S = np.asarray(S, dtype=float)
        if self.constant:
            return self.kappa_g * S
        s, v = np.asarray(self.kappa_g, dtype=float).T
        # extend the table to cover [0, S] (np.interp holds the end values outside)
        pts = np.union1d(np.clip(s, 0.0, None), [0.0])
        vals = np.interp(pts, s, v)
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (vals[1:] + vals[:-1]) * np.diff(pts))])
        i = np.clip(np.searchsorted(pts, S, side="right") - 1, 0, len(pts) - 1)
        k0 = vals[i]
        k1 = np.interp(S, s, v)
        return cum[i] + 0.5 * (k0 + k1) * (S - pts[i])

    def _segment(self, a, b):
        """∫_a^b (cos theta, sin theta) dS by Gauss–Legendre."""
        x, w = _GAUSS
        S = 0.5 * (b - a) * x + 0.5 * (a + b)
        th = self.theta(S)
        return 0.5 * (b - a) * np.array([w @ np.cos(th), w @ np.sin(th)])

    def position(self, S):
        """X(S) [m] as an array of shape (3,) + S.shape."""
        S = np.asarray(S, dtype=float)
        kg = self.kappa_g
        if self.constant:
            if kg == 0.0:
                return np.stack([S, 0 * S, 0 * S])
            return np.stack([np.sin(kg * S) / kg, (1 - np.cos(kg * S)) / kg, 0 * S])
        flat = S.ravel()
        i = np.clip(np.searchsorted(self._grid, flat, side="right") - 1, 0, len(self._grid) - 2)
        xy = np.array([self._nodes[j] + self._segment(self._grid[j], s) for j, s in zip(i, flat)])
        xy = xy.T.reshape((2,) + S.shape)
        return np.concatenate([xy, np.zeros((1,) + S.shape)])

    def quaternion(self, S):
        """Quaternion of the reference frame at S: D3 turned about E2 = e_z by theta(S)."""
        return kin.rotation_quaternion((0.0, 0.0, 1.0), self.theta(S), np.cos, np.sin)
