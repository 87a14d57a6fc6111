"""The discrete problem F(u, t) = 0 along a scene's ramp line, for continuation.

t is the load fraction of the scene's ramps (fem_ribbon.scene.ramp_values), extended to every
real t: the ramps are a straight line in parameter space, so one scalar t moves a load, an
end displacement or rotation, the width, a natural curvature or the closure twist, alone or
together.  The problem gives what a continuation method needs, on dolfinx's PETSc objects
(so it runs in parallel as it stands):

- F(u, t): the residual of the Lagrangian's stationarity (eq:classicalKirchhoffEquilibrium,
  the constitutive law eq:constit-final, the eta equation eq:equilibrium-repeat and the
  kinematic constraints), Dirichlet rows as u − g(t);
- J(u, t) = ∂F/∂u, optionally shifted along eta and the multipliers for Newton
  (Formulation._eta_shift, _multiplier_shift: flat states make both blocks singular);
- ∂F/∂t, by a central difference in t (F is smooth in t: it enters through Dirichlet values
  and load constants only; an exact form derivative would need one per kind of parameter);
- the lowest eigenvalues and modes of the constrained Hessian (fem_ribbon.stability).

A box on some dofs (mesh.eta_slope = "bounded": |u| <= slope_bound, Formulation.variable_bounds)
makes F = 0 a variational inequality: a dof at its bound whose residual pushes it outwards
(F_i > 0 at the lower bound, F_i < 0 at the upper one: a Newton step would leave the box) is
active.  The problem then works in the reduced space, as PETSc's vinewtonrsls does: every
state it is given is projected into the box, the residual is zero on the active dofs (the
stationarity left there is the bound's multiplier, of the sign the inequality asks), J has
identity rows and columns and ∂F/∂t zero rows there.  So a continuation's bordered Newton,
its tangent and its solves at fixed t hold the active dofs at their bound and let the others
leave it, and a step is converged when the reduced residual is: the KKT conditions of the box.
The active set is that of the last call of `residual` (at the current state).
"""
import numpy as np
from petsc4py import PETSc

from . import compat
from .scene import ramp_values
from .sparsity import accept_nonzeros

__all__ = ["Problem", "LinearSolveError", "BOUND_TOLERANCE"]

# a dof within this (relative to the bound) of its bound is at it: the projection puts it there
# exactly, Newton's updates within round-off
BOUND_TOLERANCE = 1e-12

# central-difference step of dF/dt, in the load fraction: its error is O(h²) F''' ≈ 1e-12,
# its round-off eps |F| / h ≈ 1e-10 |F| (F is O(1) in the dimensionless units)
DT_DIFFERENCE = 1e-5


# relative size of a pivot MUMPS treats as null in the continuation's solves (Problem._null_pivots)
NULL_PIVOT = 1e-12


class LinearSolveError(RuntimeError):
    """The factorization of J failed (a singular matrix)."""


class Problem:
    """F(u, t), J(u, t) and ∂F/∂t of a Formulation, on the vectors of its NonlinearSolver."""

    def __init__(self, formulation, solver):
        self.fm, self.solver = formulation, solver
        self.scene = formulation.scene  # dimensionless: fem_ribbon.units
        self.t = 0.0
        self.A = accept_nonzeros(solver.A.duplicate())  # the nonzeros only: fem_ribbon.sparsity
        self.ksp = PETSc.KSP().create(formulation.comm)
        # the Newton solve's linear-solver options (-ribbon_ksp_*, -ribbon_pc_*) apply here too
        self.ksp.setOptionsPrefix(solver.prefix)
        self.ksp.setOperators(self.A)
        self.ksp.setFromOptions()
        self._scratch = [solver.b.duplicate() for _ in range(2)]
        n = formulation.W.dofmap.index_map.size_global * formulation.W.dofmap.index_map_bs
        self.size = n
        self.null_pivot = NULL_PIVOT  # relative; raised while a bifurcation is located
        self.box = self._owned_box(formulation)  # (lower, upper) on the owned dofs, or None
        self.active = np.zeros(0, dtype=np.int32)  # owned local dofs held at their bound

    def _owned_box(self, formulation):
        bounds = formulation.variable_bounds()
        if bounds is None:
            return None
        n = self.u.getLocalSize()
        return tuple(np.array(b.x.array[:n]) for b in bounds)

    @property
    def u(self):
        """The state vector (the formulation's own PETSc vector)."""
        return self.fm.u.vector

    def set_parameter(self, t):
        """Move the ramps to load fraction t (any real): Dirichlet values and load constants."""
        self.t = float(t)
        self.fm.set_boundary_values(ramp_values(self.scene, self.t))

    def values(self, t=None):
        """The ramp values at t (default: the current t), dimensionless."""
        return ramp_values(self.scene, self.t if t is None else t)

    def residual(self, F, x=None):
        """F(x, t) into F (x defaults to the state); inf entries where x left the domain.  With
        a box: the active set at x is updated, and F is zero on it (the reduced residual)."""
        x = self.u if x is None else x
        self.solver._F(None, x, F)
        if self.box is not None:
            self.active = self.active_set(x, F)
            F.array[self.active] = 0.0
        return F

    def active_set(self, x, F):
        """Owned local dofs of x at a bound that the residual F pushes outwards."""
        lower, upper = self.box
        a, f = x.array_r, F.array_r
        tol = BOUND_TOLERANCE * np.maximum(1.0, np.minimum(np.abs(lower), np.abs(upper)))
        out = ((a <= lower + tol) & (f > 0.0)) | ((a >= upper - tol) & (f < 0.0))
        return np.flatnonzero(out).astype(np.int32)

    def active_count(self):
        """The number of active dofs over all ranks (of the last residual)."""
        return self.fm.comm.allreduce(len(self.active))

    def residual_norm(self, x=None):
        """|F(x, t)|, inf outside the striction domain."""
        F = self.residual(self._scratch[0], x)
        return F.norm()

    def dF_dt(self, out, x=None):
        """∂F/∂t at (x, t) into out, by a central difference in t."""
        t, h = self.t, DT_DIFFERENCE
        x = self.u if x is None else x
        saved = x.copy()
        self.set_parameter(t + h)
        self.solver._F(None, saved, out)  # not residual(): the active set is that at t
        self.set_parameter(t - h)
        back = self._scratch[1]
        self.solver._F(None, saved, back)
        out.axpy(-1.0, back)
        out.scale(0.5 / h)
        out.array[self.active] = 0.0  # an active dof stays at its bound whatever t does
        self.set_parameter(t)
        saved.copy(self.u)
        self.fm.u.x.scatter_forward()
        saved.destroy()
        return out

    def jacobian(self, shift=0.0):
        """Assemble J(u, t), shifted by `shift` along eta and the multipliers lam
        (Formulation._eta_shift, _multiplier_shift), and factor it."""
        self.fm.c["solver.eta_shift"].value = shift
        self.fm.c["solver.multiplier_shift"].value = shift
        self.A.zeroEntries()
        compat.assemble_matrix(self.A, self.solver.J_form, bcs=self.fm.bcs)
        self.A.assemble()
        if self.box is not None and self.fm.comm.allreduce(len(self.active)):
            # the active dofs are held: identity rows and columns (the reduced space)
            start = self.A.getOwnershipRange()[0]
            self.A.zeroRowsColumns((self.active + start).astype(PETSc.IntType), diag=1.0)
        self.fm.c["solver.eta_shift"].value = 0.0
        self.fm.c["solver.multiplier_shift"].value = 0.0
        self.ksp.setOperators(self.A)
        self._null_pivots()
        try:
            self.ksp.setUp()
        except PETSc.Error as err:
            self.ksp.reset()
            raise LinearSolveError(f"the factorization of J failed (PETSc error {err.ierr})") from None
        return self.A

    def _null_pivots(self):
        """MUMPS: pivots below null_pivot ‖J‖∞ are null (ICNTL(24)), their components 0.

        A continuous symmetry that the gauge leaves (an isotropic ring slides along itself
        with a spin) makes J exactly singular along the whole branch; the solves along it
        would otherwise put a round-off-sized ratio, amplified without bound, into that
        direction, and the tangent would point along the family of equal equilibria instead
        of along the branch.  Near a fold J is singular only at the fold itself, far above
        this threshold, and the bordered system goes round it."""
        pc = self.ksp.getPC()
        if self.null_pivot <= 0.0:
            return
        if pc.getType() not in ("lu", "cholesky") or pc.getFactorSolverType() != "mumps":
            return
        pc.setFactorSetUpSolverType()
        F = pc.getFactorMatrix()
        F.setMumpsIcntl(24, 1)
        F.setMumpsCntl(3, self.null_pivot * self.A.norm(PETSc.NormType.INFINITY))

    def solve(self, rhs, out):
        """out = J⁻¹ rhs with the last factored J."""
        try:
            self.ksp.solve(rhs, out)
        except PETSc.Error as err:
            self.ksp.reset()
            raise LinearSolveError(f"the linear solve failed (PETSc error {err.ierr})") from None
        if self.ksp.getConvergedReason() < 0 or not np.isfinite(out.norm()):
            self.ksp.reset()
            raise LinearSolveError(f"the linear solve failed (KSP reason "
                                   f"{self.ksp.getConvergedReason()})")
        return out

    def constrained_hessian(self, count, vectors=False, hold=()):
        """The `count` lowest eigenvalues of the Hessian on the constraints' tangent space at
        the current state (fem_ribbon.stability), with the modes as Vecs if `vectors`."""
        from .stability import constrained_hessian_modes
        out = constrained_hessian_modes(self.solver, count, vectors=vectors, hold=hold)
        if not vectors:
            return np.asarray(out[0]), None
        values, _, modes = out
        vecs = []
        for m in np.asarray(modes).T:  # local entries (owned, then ghosts) of each mode
            v = self.u.duplicate()
            v.array[:] = m[:v.getLocalSize()]
            vecs.append(v)
        return np.asarray(values), vecs

    def state(self):
        """A copy of the state vector."""
        return self.u.copy()

    def set_state(self, x):
        """Put x into the state (and its ghosts), projected into the box if there is one."""
        x.copy(self.u)
        if self.box is not None:
            self.u.array[:] = np.clip(self.u.array_r, *self.box)
        self.fm.u.x.scatter_forward()

    def destroy(self):
        """Free the PETSc objects this problem made."""
        for v in self._scratch:
            v.destroy()
        self.ksp.destroy()
        self.A.destroy()
