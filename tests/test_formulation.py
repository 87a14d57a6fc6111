"""Formulation utilities: moving a state to a finer mesh."""
import numpy as np
from mpi4py import MPI

from fem_ribbon.formulation import Formulation

from test_closure import ring_scene


def test_interpolate_from_reproduces_nested_fields():
    """Degree-2 fields on N elements live exactly in the space on 2N: DG jumps included."""
    coarse = Formulation(ring_scene("wunderlich", half_turns=1, n=8), MPI.COMM_WORLD)
    coarse.set_reference_state()
    rng = np.random.default_rng(0)
    coarse.u.x.array[:] += 1e-2 * rng.standard_normal(coarse.u.x.array.size)  # DG fields jump
    coarse.u.x.scatter_forward()
    fine = Formulation(ring_scene("wunderlich", half_turns=1, n=16), MPI.COMM_WORLD)
    fine.interpolate_from(coarse)
    from fem_ribbon.observables import Sampler
    L = Sampler(coarse).length  # [m]: the sampler answers in the scene's units
    h = L / 8
    # just left and right of every coarse vertex, and inside the cells
    S = np.concatenate([np.arange(1, 8) * h - 1e-6, np.arange(1, 8) * h + 1e-6,
                        (np.arange(8) + 0.3) * h])
    a, b = Sampler(coarse).at(S), Sampler(fine).at(S)
    for name in ("x", "q", "omega", "M", "eta", "lam"):
        assert np.allclose(a[name], b[name], atol=1e-7), name
