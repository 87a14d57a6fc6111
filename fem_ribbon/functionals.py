"""Several scalar functionals of one state compiled and assembled as one form.

Each dolfinx form is a JIT module of its own, and on an empty cache a small module costs a C
compilation that is mostly fixed overhead.  Scalar functionals ∫ f_i sharing a mesh compile
into one linear form Σ_i ∫ f_i v_i on a DG0 vector space instead: v_i is 1 on every cell, so
the sum over the cells of component i of the assembled vector is ∫ f_i, each integral with its
own measure (quadrature degree, facets) as given.
"""
import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc


from . import compat

__all__ = ["Functionals"]


class Functionals:
    """Named scalar UFL forms {name: form} on one mesh, assembled together by `values()`."""

    def __init__(self, mesh, forms):
        self.names = list(forms)
        self.comm = mesh.comm
        k = len(self.names)
        if k == 0:
            raise ValueError("Functionals: give at least one form")
        V = compat.vector_function_space(mesh, ("DG", 0), k)
        v = ufl.TestFunction(V)
        integrals = []
        for i, name in enumerate(self.names):
            if not isinstance(forms[name], ufl.Form):  # e.g. 0: no dead loads
                continue
            integrals += [itg.reconstruct(integrand=itg.integrand() * v[i])
                          for itg in forms[name].integrals()]
        self._form = compat.form(ufl.Form(integrals))
        self._b = compat.create_vector(self._form)
        self._owned = V.dofmap.index_map.size_local

    def values(self):
        """{name: value} of every functional at the current state (identical on all ranks)."""
        b = self._b
        with b.localForm() as local:
            local.set(0.0)
        compat.assemble_vector(b, self._form)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        k = len(self.names)
        sums = np.asarray(b.array_r[:self._owned * k]).reshape(-1, k).sum(axis=0)
        sums = self.comm.allreduce(sums, op=MPI.SUM)
        return dict(zip(self.names, (float(s) for s in sums)))
