"""A mixed function space of named fields: the space W, its sub-spaces and dofs by name.

The unknowns of a ribbon are several fields of different elements (fem_ribbon.formulation says
why each); dolfinx knows them by position in one MixedElement.  `MixedSpace` keeps the names:
the index of a field, its sub-space and collapsed space, its dofs in W, and the UFL split of a
function of W into a dict of fields.
"""
import numpy as np
import ufl

import dolfinx.fem as fem

from . import compat

__all__ = ["MixedSpace"]


class MixedSpace:
    """The mixed space W of the fields [(name, element), ...] on `mesh`, addressed by name."""

    def __init__(self, mesh, fields):
        self.names = [n for n, _ in fields]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.W = compat.function_space(mesh, ufl.MixedElement([e for _, e in fields]))
        self._collapsed = {}

    def split(self, u):
        """{name: UFL component} of a function (or test or trial function) of W."""
        return dict(zip(self.names, ufl.split(u)))

    def sub(self, name):
        """(sub-space of W, collapsed space) of one field."""
        return self.W.sub(self.index[name]), self.collapse(name)[0]

    def component(self, name, i):
        """(sub-space of W, collapsed space) of component i of a vector field."""
        key = (name, i)
        if key not in self._collapsed:
            sub = self.W.sub(self.index[name]).sub(i)
            V, dofs = compat.collapse(sub)
            self._collapsed[key] = V, np.asarray(dofs)
        return self.W.sub(self.index[name]).sub(i), self._collapsed[key][0]

    def collapse(self, name):
        """(collapsed space, indices in W of its dofs) of one field."""
        if name not in self._collapsed:
            V, dofs = compat.collapse(self.W.sub(self.index[name]))
            self._collapsed[name] = V, np.asarray(dofs)
        return self._collapsed[name]

    def dofs(self, *names):
        """Sorted indices in W of the dofs of the named fields (those W has)."""
        out = [self.collapse(n)[1] for n in names if n in self.index]
        return np.sort(np.concatenate(out)) if out else np.zeros(0, dtype=np.int32)

    def get(self, u, name, out=None):
        """A standalone copy of one field of the function u (into `out`, a Function on its
        collapsed space, when given)."""
        V, dofs = self.collapse(name)
        f = fem.Function(V) if out is None else out
        f.x.array[:] = u.x.array[dofs]
        return f

    def set(self, u, name, values):
        """Set one field of u from `values`: a callable of points, or a UFL expression."""
        V, dofs = self.collapse(name)
        tmp = fem.Function(V)
        if isinstance(values, ufl.core.expr.Expr):
            values = compat.expression(values, compat.interpolation_points(V))
        tmp.interpolate(values)
        u.x.array[dofs] = tmp.x.array
