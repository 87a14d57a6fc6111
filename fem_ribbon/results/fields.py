"""Output fields over S, interpolated to P1 for XDMF and for sampling pictures."""
import numpy as np
import ufl

import dolfinx.fem as fem

from .. import compat
from ..units import FIELD_DIMENSIONS, ONE

__all__ = ["OutputFields"]


class OutputFields:
    """P1 fields of the current state in the user's units: x, displacement, d1 d2 d3, eta, eta', omega,
    R, M, M2, M3, e (the formulation is dimensionless: fem_ribbon.units).

    Every field is one slice of a single stacked UFL vector, compiled as one Expression: each
    JIT module costs a C compilation of its own (most of it fixed overhead), so one module
    for all fields instead of one per field is most of a cold start's output cost.
    """

    def __init__(self, formulation):
        fm = self.fm = formulation
        mesh = fm.mesh
        V3 = compat.function_space(mesh, ufl.VectorElement("Lagrange", mesh.ufl_cell(), 1, dim=3))
        V1 = compat.function_space(mesh, ("Lagrange", 1))
        f = fm.f
        d1, d2, d3 = fm.directors()
        M = f["M"]
        X = ufl.SpatialCoordinate(mesh)
        exprs = {
            "x": (V3, f["x"]),
            "displacement": (V3, f["x"] - X),  # ParaView: Warp By Vector shows the centre-line
            "d1": (V3, d1), "d2": (V3, d2), "d3": (V3, d3),
            "omega": (V3, f["omega"]),
            "R": (V3, f["R"]),
            "M": (V3, M[0] * d1 + M[1] * d2 + M[2] * d3),
            "M2": (V1, M[1]), "M3": (V1, M[2]),
            "energy_density": (V1, fm.energy_density),
        }
        if fm.has_eta:  # not sadowsky_corrected, which has no eta (nor the rod)
            exprs["eta"] = (V1, f["eta"])
            # eta' as the energy sees it (2 tanh(s)/W with mesh.eta_slope = "tanh"): the
            # surface energy density of the picture needs it
            exprs["eta_prime"] = (V1, fm.slope.eta_prime(fm))
        self.functions, self._slices, components = {}, {}, []
        for name, (V, e) in exprs.items():
            self.functions[name] = fem.Function(V, name=name)
            size = V.dofmap.index_map_bs
            self._slices[name] = slice(len(components), len(components) + size)
            components += [e[i] for i in range(size)] if e.ufl_shape else [e]
        points = compat.interpolation_points(V1)
        # P1 on an interval: the interpolation points are the vertices, in the order of a
        # cell's dofs, and interpolation is point evaluation (both spaces alike)
        assert np.array_equal(points, compat.interpolation_points(V3))
        self._n_points = points.shape[0]
        # compiled on the first update: a run that writes no XDMF and no picture never needs it
        self._source, self._points, self._expr = ufl.as_vector(components), points, None
        cells = mesh.topology.index_map(mesh.topology.dim)
        self._cells = np.arange(cells.size_local + cells.num_ghosts, dtype=np.int32)

    def update(self):
        """Re-interpolate every field from the current state, in the user's units."""
        if self._expr is None:
            self._expr = compat.expression(self._source, self._points)
        values = self._expr.eval(self._cells).reshape(len(self._cells), self._n_points, -1)
        for name, f in self.functions.items():
            dofmap = f.function_space.dofmap
            dofs = dofmap.list.array.reshape(len(self._cells), -1)
            blocks = f.x.array.reshape(-1, dofmap.index_map_bs)
            # the unit factor scales the dofs, not the expression: a number in the expression
            # would compile it again for every length or width
            blocks[dofs] = values[:, :, self._slices[name]] * self.fm.scales.factor(
                FIELD_DIMENSIONS.get(name, ONE))

    def sample(self, S, names):
        """Dict name -> array at stations S [m] (identical on all ranks)."""
        if self._expr is None:  # never updated: the current state
            self.update()
        pts = np.zeros((len(S), 3))
        pts[:, 0] = np.clip(np.asarray(S) / self.fm.scales.length, 0.0, self.fm.length)
        return {n: compat.eval_at_points(self.functions[n], pts).squeeze() for n in names}
