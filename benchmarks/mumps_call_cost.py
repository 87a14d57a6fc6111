"""What one MUMPS factorization and solve costs on this machine, serially and on 2 ranks, for a
system of the elastica's size (675 unknowns) with next to no arithmetic: a tridiagonal matrix.

The time of the factorization + solve of a Newton iteration that no formulation can change:
under `mpirun -n 2` it is MUMPS's own per-call cost (its collectives and set-up), which the
2 shared cores make large.  Prints one line per run:

    python benchmarks/mumps_call_cost.py; mpirun -n 2 python benchmarks/mumps_call_cost.py
"""
import sys
import time

import petsc4py

petsc4py.init(sys.argv[1:])
from petsc4py import PETSc  # noqa: E402

N = 675
CALLS = 40


def main():
    A = PETSc.Mat().createAIJ([N, N], nnz=3)
    A.setUp()
    lo, hi = A.getOwnershipRange()
    for i in range(lo, hi):
        A[i, i] = 4.0
        if i > 0:
            A[i, i - 1] = -1.0
        if i < N - 1:
            A[i, i + 1] = -1.0
    A.assemble()
    b = A.createVecLeft()
    b.set(1.0)
    x = b.duplicate()
    ksp = PETSc.KSP().create()
    ksp.setOperators(A)
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")
    ksp.setFromOptions()
    ksp.solve(b, x)  # the analysis, once, as in a Newton solve
    t0 = time.perf_counter()
    for _ in range(CALLS):
        A.assemble()
        ksp.setOperators(A)  # a new Jacobian: numeric factorization again
        ksp.solve(b, x)
    per_call = (time.perf_counter() - t0) / CALLS
    if PETSc.COMM_WORLD.rank == 0:
        print(f"ranks {PETSc.COMM_WORLD.size}: MUMPS factorization + solve of {N} unknowns "
              f"(tridiagonal) {1e3 * per_call:.2f} ms per call")


if __name__ == "__main__":
    main()
