"""The sparse stability check (fem_ribbon.eigen) against the dense oracle, serially and on 2 ranks.

Agreement is relative to the largest |eigenvalue| returned: the dense reduction (a null space by
SVD, then eigh) and the sparse pencil (LDLᵀ shift-and-invert) round differently, and exact
zero modes come out as round-off of either sign.
"""
import functools
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from mpi4py import MPI

from conftest import ROOT
from eigen_cases import CASES, HOLD, sparse_eigenvalues
from fem_ribbon.eigen import negative_count
from fem_ribbon.stability import constrained_hessian_modes, critical_modes, stability_record

serial = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="the dense oracle is serial")
AGREE = 1e-8
EXPECTED_NEGATIVE = {"elastica": 0, "ring2": 0, "ring6": 2, "strip": 0, "column": 1}


@functools.lru_cache(maxsize=None)
def state(name):
    return CASES[name]()


def relative_gap(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(a))


@serial
@pytest.mark.parametrize("metric", ["dofs", "shape"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_sparse_eigenvalues_are_the_dense_ones(name, metric):
    solver, hold = state(name), HOLD.get(name, ())
    dense, dense_shares = constrained_hessian_modes(solver, 8, hold=hold, metric=metric,
                                                    method="dense")
    sparse, sparse_shares = constrained_hessian_modes(solver, 8, hold=hold, metric=metric)
    assert np.all(np.diff(sparse) >= 0.0)
    assert relative_gap(dense, sparse) < AGREE, (dense, sparse)
    assert stability_record(sparse)["negative"] == stability_record(dense)["negative"] \
        == EXPECTED_NEGATIVE[name]
    for a, b in zip(dense_shares, sparse_shares):
        assert np.isclose(sum(b.values()), 1.0) and a.keys() == b.keys()


@serial
@pytest.mark.parametrize("name", sorted(CASES))
def test_inertia_counts_the_negative_eigenvalues(name):
    solver, hold = state(name), HOLD.get(name, ())
    dense = constrained_hessian_modes(solver, 8, hold=hold, method="dense")[0]
    assert negative_count(solver, hold) == stability_record(dense)["negative"]
    # a threshold above the lowest eigenvalues counts them: the count is exact, not a sign test
    between = 0.5 * (dense[4] + dense[5])
    assert negative_count(solver, hold, threshold=between) == 5


def test_zero_mode_of_the_ring_is_near_zero_not_negative():
    """Michell's ring slides along S with a spin at no cost: one exact zero eigenvalue, which
    the shift (below 0, not on it) finds, and the record classifies as near zero."""
    values = constrained_hessian_modes(state("ring2"), 8)[0]
    record = stability_record(values)
    assert record["near_zero"] == 1 and record["negative"] == 0, values
    assert negative_count(state("ring2")) == 0


@serial
def test_modes_are_the_dense_modes():
    """Well separated eigenvalues: the same unit mode, with the same deterministic sign."""
    solver = state("column")
    for metric in ("dofs", "shape"):
        v_d, _, m_d = constrained_hessian_modes(solver, 3, vectors=True, hold=("eta",),
                                                metric=metric, method="dense")
        v_s, _, m_s = constrained_hessian_modes(solver, 3, vectors=True, hold=("eta",),
                                                metric=metric)
        assert m_s.shape == m_d.shape == (len(solver.fm.u.x.array), 3)
        for j in range(2):  # the column's two lowest are simple
            assert np.max(np.abs(m_s[:, j] - m_d[:, j])) < 1e-6 * np.max(np.abs(m_d[:, j]))


def test_critical_mode_of_the_column_is_its_buckling_mode():
    """The flat column above Euler's load: one negative mode, eta held, scaled to its amplitude."""
    solver = state("column")
    (value, shares, mode), *_ = critical_modes(solver, 1, amplitude=0.05)
    fm = solver.fm
    assert value < 0.0 and shares["eta"] == 0.0 and np.all(mode[fm.space.dofs("eta")] == 0.0)
    peak = fm.comm.allreduce(np.max(np.abs(mode[fm.space.dofs("x", "q")])), op=MPI.MAX)
    assert np.isclose(peak, 0.05)


@pytest.mark.mpi
@serial
def test_two_ranks_give_the_serial_eigenvalues():
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        pytest.skip("mpirun not installed")
    names = ["elastica", "ring2", "column"]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               PYTHONPATH=str(ROOT))
    r = subprocess.run([mpirun, "-n", "2", "--oversubscribe", sys.executable,
                        str(ROOT / "tests" / "eigen_cases.py")] + names,
                       env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    parallel = json.loads(r.stdout.strip().splitlines()[-1])
    here = sparse_eigenvalues(names)
    for name in names:
        assert parallel[name]["negative"] == here[name]["negative"] == EXPECTED_NEGATIVE[name]
        for metric in ("dofs", "shape"):
            assert relative_gap(np.array(here[name][metric]),
                                np.array(parallel[name][metric])) < AGREE, name


@pytest.mark.parametrize("elements,degree", [(2, 1), (2, 2), (3, 2)])
def test_tiny_meshes_give_the_dense_eigenvalues(elements, degree):
    """A cantilever rod of a few elements: the pencil has fewer finite eigenvalues than a
    default Krylov subspace holds; the sparse solve (and the "sparse" method, which goes dense
    there) must still give the dense ones, not the pencil's infinite eigenvalues as junk."""
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense oracle is serial")
    from fem_ribbon.eigen import sparse_modes
    from fem_ribbon.scene import scene_from_dict
    from fem_ribbon.simulation import run
    scene = scene_from_dict({
        "model": "rod", "ribbon": {"length": 1.0, "width": 0.01},
        "rod": {"bending_stiffness": [1.0, 1.0], "twisting_stiffness": 1.0},
        "start": {"type": "clamped"}, "end": {"type": "free"},
        "mesh": {"elements": elements, "degree": degree}})
    sim = run(scene, None)
    dense = constrained_hessian_modes(sim.solver, 4, method="dense")[0]
    assert np.all(dense > 0.0), dense  # a straight, unloaded cantilever is stable
    for values in (sparse_modes(sim.solver, 8)[0][:4],
                   constrained_hessian_modes(sim.solver, 4, method="sparse")[0]):
        assert relative_gap(values, dense) < 1e-8, (values, dense)


def test_factorizations_are_freed():
    """Inertia counts along a branch factor a new matrix each time: their MUMPS data must be
    freed (it was not, when the factor's Python reference outlived its KSP: gigabytes along a
    continuation).  Peak memory after a warm-up must not grow with 30 more factorizations."""
    import resource
    from fem_ribbon.eigen import KKTPencil
    solver = state("column")
    pencil = KKTPencil(solver)
    try:
        pencil._factor(-1.0)
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # [kB]
        for _ in range(30):
            pencil._factor(-1.0)
        grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024.0
    finally:
        pencil.destroy()
    assert grown < 10.0, f"peak memory grew by {grown:.1f} MB over 30 factorizations"
