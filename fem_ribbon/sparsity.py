"""A Jacobian matrix that holds the entries that are nonzero, not dolfinx's cell-wise pattern.

dolfinx's pattern couples every dof of a cell with every other, but most pairs of fields never
meet in the Lagrangian (x only with R, R never with R or M, omega with M, eta and lam, ...): in
that pattern most entries of a ribbon's Jacobian are explicit zeros, which a sparse LU (MUMPS)
orders and eliminates like any other entry, so a 1D Jacobian factors with several times the
fill and the work its nonzeros need, and assembly searches rows several times as long.

The matrix starts with the nonzeros of sample assemblies (and the diagonal), and assembly into
it skips zero values (MAT_IGNORE_ZERO_ENTRIES) but inserts a nonzero anywhere (the pattern
grows, and PETSc then redoes the symbolic factorization): nothing assembled is ever dropped,
so the matrix is always the same operator as in the cell-wise pattern.
"""
import numpy as np
from petsc4py import PETSc

__all__ = ["nonzero_matrix", "accept_nonzeros"]


def _nonzero_keys(A, first, last, n_cols):
    """local row × n_cols + global column of every nonzero of A's local rows (NaN counts)."""
    ai, aj, av = A.getValuesCSR()
    nz = np.flatnonzero(av)
    rows = np.repeat(np.arange(last - first, dtype=np.int64), np.diff(np.searchsorted(nz, ai)))
    return rows * n_cols + aj[nz]


def accept_nonzeros(B):
    """Let assembly into B skip zeros and insert every nonzero (the pattern grows); returns B."""
    B.setOption(PETSc.Mat.Option.IGNORE_ZERO_ENTRIES, True)
    B.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, False)
    return B


def nonzero_matrix(*samples):
    """A new AIJ matrix (sizes and layout of the assembled `samples`) whose pattern is the
    union of their nonzeros and the diagonal, ready for assembly (accept_nonzeros)."""
    first, last = samples[0].getOwnershipRange()
    n_cols = samples[0].getSize()[1]
    diagonal = np.arange(last - first, dtype=np.int64) * n_cols + np.arange(first, last)
    # PETSc inserts a zero on the diagonal even when it ignores zeros: it is in from the start
    keys = np.unique(np.concatenate([diagonal] + [_nonzero_keys(A, first, last, n_cols)
                                                  for A in samples]))
    ptr = np.searchsorted(keys // n_cols, np.arange(last - first + 1)).astype(PETSc.IntType)
    cols = (keys % n_cols).astype(PETSc.IntType)
    B = PETSc.Mat().createAIJ(samples[0].getSizes(), csr=(ptr, cols, np.zeros(len(cols))),
                              comm=samples[0].getComm())
    # dolfinx assembles with local (ghosted) indices: the samples' local-to-global map
    B.setLGMap(*samples[0].getLGMap())
    B.assemble()
    return accept_nonzeros(B)
