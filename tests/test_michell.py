"""Michell's threshold of the twisted isotropic ring, Θ_c = 2π√3 B/C, located on the mesh.

benchmarks/michell.py samples the writhing pair of the solved twisted circle on Θ_c (1 ± 2%)
and takes brentq's root of its interpolant; the closed form is the independent truth.
"""
import sys
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from michell import MichellRing  # noqa: E402

from fem_ribbon.eigen import negative_count  # noqa: E402

DEGREE = 3
EXPECTED_RATE = 2 * DEGREE  # an eigenvalue of a P_k / DG_{k−1} mixed form: O(h^2k)
# (C/B, half-turns k with kπ below Θ_c, P3 meshes): the coarsest with errors well above the
# interpolation's round-off (1e-13, measured), the finest below 1e-6
CASES = [(0.7, 4, (24, 32, 48)), (1.3, 2, (16, 24, 32))]


@pytest.mark.parametrize("c_over_b, half_turns, meshes", CASES)
def test_michell_threshold_converges(c_over_b, half_turns, meshes):
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("serial: the sampled eigenvalues are compared across meshes")
    errors = []
    for n in meshes:
        ring = MichellRing(c_over_b, half_turns, n, DEGREE)
        theta_h, info = ring.threshold()
        errors.append(abs(theta_h / ring.theta_c - 1.0))
        # the interpolant resolves the root far below the discretization error
        assert abs(info["lower_degree_root"] / theta_h - 1.0) < 1e-3 * errors[-1] + 1e-12, info
    # the finest mesh: Michell's threshold to 1e-6 (measured 3e-7 and 2e-7)
    assert errors[-1] < 1e-6, errors
    rate = -np.polyfit(np.log(meshes), np.log(errors), 1)[0]
    # half a unit of slack: the fit covers a factor 2 in h, where the h^2k term still has
    # its higher-order companions (measured 6.5 and 6.3)
    assert rate > EXPECTED_RATE - 0.5, f"|Θ_h/Θ_c − 1| should fall like h^{EXPECTED_RATE} " \
                                       f"for degree {DEGREE}, got {rate:.2f}: {errors}"
    # the writhing pair: none below zero just below Θ_h, both just above (2e-3 relative is
    # far beyond the finest mesh's error, and its eigenvalues, ~1e-5, far above the zero
    # threshold of negative_count, 1e-10 |H|)
    for factor, count in ((1.0 - 2e-3, 0), (1.0 + 2e-3, 2)):
        ring.solve(theta_h * factor)
        assert negative_count(ring.solver) == count, (factor, ring.pair(theta_h * factor))
