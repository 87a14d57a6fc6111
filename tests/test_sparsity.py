"""The nonzero-pattern Jacobian is the same operator as dolfinx's cell-wise one, at any state."""
import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from fem_ribbon import compat
from fem_ribbon.formulation import Formulation
from fem_ribbon.scene import load_scene
from fem_ribbon.solver import NonlinearSolver
from fem_ribbon.sparsity import nonzero_matrix

from conftest import ROOT

SCENE = ROOT / "demos" / "twisted_strip" / "twisted_strip.toml"


def _dense(A):
    return A.convert("dense", PETSc.Mat()).getDenseArray().copy()  # a copy: A stays AIJ


def test_pattern_grows_and_drops_nothing():
    """A nonzero outside the pattern is inserted (the pattern grows); zeros are not stored."""
    if MPI.COMM_WORLD.size > 1:
        return
    A = PETSc.Mat().createAIJ((4, 4), nnz=4)
    A.setValues(range(4), range(4), np.array([[1, 0, 2, 0], [0, 3, 0, 0],
                                              [0, 0, 4, 0], [5, 0, 0, 6]], float))
    A.assemble()
    B = nonzero_matrix(A)
    assert B.getInfo()["nz_used"] == 6  # the nonzeros (the diagonal is among them)
    B.zeroEntries()
    B.setValues([0, 1], [1, 3], np.array([[0.0, 7.0], [0.0, 0.0]]), addv=PETSc.InsertMode.ADD)
    B.assemble()
    dense = _dense(B)
    assert dense[0, 3] == 7.0 and np.count_nonzero(dense) == 1
    assert B.getInfo()["nz_used"] == 7  # (0, 3) inserted, the zeros at (0, 1), (1, 3) not


def test_newton_matrix_is_the_full_jacobian():
    """At a generic state, the solver's matrix equals the Jacobian in dolfinx's pattern, which
    stores several times as many entries; the LU's factor follows the solver's matrix."""
    fm = Formulation(load_scene(SCENE, ["mesh.elements=6", "mesh.degree=2"]), MPI.COMM_WORLD)
    fm.set_reference_state()
    solver = NonlinearSolver(fm)
    rng = np.random.default_rng(1)
    fm.u.x.array[:] += 0.05 * rng.standard_normal(fm.u.x.array.shape)
    full = compat.create_matrix(solver.J_form)
    solver._J(None, fm.u.vector, full, full)
    solver._J(None, fm.u.vector, solver.A, solver.A)
    assert solver.A.getInfo()["nz_used"] < 0.5 * full.getInfo()["nz_used"]
    if MPI.COMM_WORLD.size == 1:
        J, A = _dense(full), _dense(solver.A)
        assert np.count_nonzero(J) > 0
        assert np.array_equal(J, A)
    x, y = full.createVecRight(), full.createVecLeft()
    x.setRandom()
    z = y.duplicate()
    full.mult(x, y)
    solver.A.mult(x, z)
    z.axpy(-1.0, y)
    assert z.norm() <= 4 * np.finfo(float).eps * y.norm()
