"""Issue #10, benchmark 3 in CI: the lateral snap-through of a clamped–clamped strip buckled by
the end shortening Delta/L = 0.2, its far end then translated by d along e_y
(benchmarks/snap_through_bounded.py, the driver, on its coarse mesh).

Independent truth: the thresholds of the driver's runs on two meshes
(benchmarks/results/snap_through_bounded.json).  A threshold on the coarse mesh N is within
2 |d(N) − d(2N)| of the fine mesh's, the bound of the coarse mesh's error for any convergence
rate of at least 1 (e(N) = |d(N) − d(2N)| / (1 − 2^−p)); and it repeats the recorded d(N) to
the location's tolerance.  Beyond the records: the mirror-symmetric (S-shaped) family through
d* (Continuation.switch_to_symmetric) is exactly symmetric, and its crossing of d*, located as
a bifurcation of that family, is the emanating branch's fold there, located independently.
"""
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
from snap_through_bounded import run  # noqa: E402

RECORD = ROOT / "benchmarks" / "results" / "snap_through_bounded.json"
LOCATED = 1e-7  # d/L: a located threshold repeats on the same mesh (brentq to 1e-10 in s, t)

pytestmark = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="serial: the driver's runs")


def recorded(case, width=None):
    """{elements: thresholds} of the driver's recorded runs of one case."""
    runs = json.loads(RECORD.read_text())["runs"]
    return {r["elements"]: r["thresholds"] for r in runs
            if r["case"] == case and (width is None or r["width"] == width)}


def check_threshold(value, rows, key, coarse):
    """value (on the mesh `coarse`): the recorded coarse value to LOCATED, and the recorded
    fine one (2 coarse) to twice their difference."""
    d_coarse, d_fine = rows[coarse][key], rows[2 * coarse][key]
    assert abs(value - d_coarse) < LOCATED, (key, value, d_coarse)
    assert abs(value - d_fine) <= 2.0 * abs(d_coarse - d_fine), (key, value, d_fine)


def branch_points(rec, number):
    return [p for p in rec["points"] if p["branch"] == number]


@pytest.fixture(scope="module")
def rod():
    """The rod (B2/B1 = 100, C/B1 = 2) on 48 P2 elements: the main branch to 1 point past its
    first bifurcation, the emanating branch to 1 point past its mirror state, and 4 points of
    the S family each way from there; steps up to 0.1 in arclength (the located thresholds
    do not depend on the steps)."""
    return run("rod", 48, ds=0.04, ds_max=0.1, after=1, branch_points=40, symmetric_points=4)


def test_rod_main_branch_bifurcates_at_d_b(rod):
    main = branch_points(rod, 1)
    bif = [sp for sp in rod["specials"] if sp["branch"] == 1 and sp["kind"] == "bifurcation"]
    assert bif and bif[0]["located"] and bif[0]["error"] < 1e-10
    d_b = bif[0]["d_over_L"]
    check_threshold(d_b, recorded("rod"), "d_b", 48)
    assert all(p["negative"] == 0 for p in main if p["d_over_L"] < d_b)
    assert all(p["negative"] == 1 for p in main if p["d_over_L"] > d_b)


def test_rod_emanating_branch_is_stable_up_to_the_mirror_state(rod):
    """Count 0 all along; z_mid goes from the arch's sign through 0; the largest d is a located
    fold at the mirror state, d* (converged 0.33229)."""
    side = branch_points(rod, 2)
    assert all(p["negative"] == 0 for p in side), [p["negative"] for p in side]
    z = np.array([p["z_mid"] for p in side])
    assert z[0] < -0.1 and z[-1] > 0.0
    folds = [sp for sp in rod["specials"] if sp["branch"] == 2 and sp["kind"] == "fold"]
    assert len(folds) == 1 and folds[0]["located"]
    d_star = folds[0]["d_over_L"]
    assert d_star >= max(p["d_over_L"] for p in side) - 1e-12
    check_threshold(d_star, recorded("rod"), "d_star", 48)
    i, j = folds[0]["between"]
    assert z[i] * z[j] < 0.0  # the fold is the mirror state


def test_rod_symmetric_family_through_d_star(rod):
    """Branch 3 (up in d from d*) and 4 (down): S-shaped to round-off (z odd about midspan),
    stable above d*, one negative eigenvalue below it, where branch 4 crosses d* as a
    bifurcation located at the emanating branch's fold to 1e-6."""
    up, down = branch_points(rod, 3), branch_points(rod, 4)
    assert len(up) == 4 and len(down) == 4
    d_star = next(sp["d_over_L"] for sp in rod["specials"] if sp["branch"] == 2)
    for p in up + down:
        assert p["z_odd_defect"] < 1e-8 and p["z_even_defect"] > 0.05, p
        if abs(p["d_over_L"] - d_star) > 1e-6:  # a point at the pitchfork has a zero eigenvalue
            assert p["negative"] == (0 if p["d_over_L"] > d_star else 1), p
    assert all(p["d_over_L"] > d_star for p in up)
    assert min(p["d_over_L"] for p in down) < d_star
    crossing = [sp for sp in rod["specials"] if sp["branch"] == 4]
    assert len(crossing) == 1 and crossing[0]["kind"] == "bifurcation"
    assert (crossing[0]["negative_before"], crossing[0]["negative_after"]) == (0, 1)
    assert abs(crossing[0]["d_over_L"] - d_star) < 1e-6


def test_wunderlich_wide_strip_main_branch_bifurcates_at_d_b():
    """Wunderlich, W/L = 0.2, bounded slope (|eta' W| <= 2 x 0.999), 96 P2 elements: the main
    branch to 1 point past its first bifurcation, d_b (converged 0.1211), stable before it."""
    rec = run("wunderlich", 96, width=0.2, bound=0.999, ds=0.04, ds_max=0.1, after=1,
              branch_points=1)
    bif = [sp for sp in rec["specials"] if sp["branch"] == 1 and sp["kind"] == "bifurcation"]
    assert bif and bif[0]["located"] and bif[0]["error"] < 1e-10
    assert (bif[0]["negative_before"], bif[0]["negative_after"]) == (0, 1)
    check_threshold(bif[0]["d_over_L"], recorded("wunderlich", 0.2), "d_b", 96)
    main = branch_points(rec, 1)
    assert all(p["negative"] == 0 for p in main if p["d_over_L"] < bif[0]["d_over_L"])
    # the bound is active along the branch: the fan is held at |eta' W| = 2 x 0.999
    assert any(p["active"] > 0 for p in main)
    assert abs(max(p["max_abs_eta_prime_w"] for p in main) - 2.0 * 0.999) < 1e-9
