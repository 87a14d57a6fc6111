"""Pseudo-arclength continuation (fem_ribbon.continuation): folds passed and located, bifurcations
located and their branches followed, checked against closed forms and a scipy BVP.  The
stability check is sparse (fem_ribbon.eigen), so these run on any number of ranks."""
import csv
import json

import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.stepsize import Stepsize

P_E = np.pi**2 * 1.0 * 0.02  # Euler's load pi² D W / L² of the column below [N]


def _scene(d):
    d = dict(d)
    d["output"] = {"xdmf": False, "picture": False,
                   "observables": ["energy", "midspan_deflection"], **d.get("output", {})}
    return scene_from_dict(d)


def pinned_column(n=24, follow=(1, 2)):
    """Euler's column: a flat Wunderlich strip (L = 1, W = 0.02, D = 1) pinned about e_y at both
    ends, the end sliding along e_x under a dead compressive force ramped from 0 to 4.5 P_E.
    Its straight state buckles at P_k = k² P_E."""
    return _scene({
        "model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.02, "bending_modulus": 1.0},
        "start": {"type": "pinned", "pin_axis": [0, 1, 0]},
        "end": {"type": "pinned", "pin_axis": [0, 1, 0], "slide_axis": [1, 0, 0]},
        "load": {"ramp": [{"parameter": "end.force", "start": [0, 0, 0],
                           "stop": [-4.5 * P_E, 0, 0]}]},
        "mesh": {"elements": n, "degree": 3},
        "continuation": {"method": "arclength", "ds": 0.05, "ds_max": 0.1, "max_points": 18,
                         "follow": list(follow)}})


def test_euler_buckling_loads_and_branches(tmp_path):
    """Euler's first two loads P/P_E = 1 and 4 located to 1e-8; the branch followed from the
    first is stable where it starts (the buckled column), the one from the second has one
    negative eigenvalue (the first mode); both leave the straight state; the branch files and
    the diagram are written."""
    sim = run(pinned_column(), tmp_path)
    c = sim.summary["continuation"]
    bif = [sp for sp in c["specials"] if sp["kind"] == "bifurcation" and sp["branch"] == 1]
    assert len(bif) == 2, c["specials"]
    for sp, k in zip(bif, (1, 2)):
        ratio = -sp["parameter"] / P_E
        assert abs(ratio / k**2 - 1.0) < 1e-8, (ratio, k)
    assert [(sp["negative_before"], sp["negative_after"]) for sp in bif] == [(0, 1), (1, 2)]
    branches = {b["number"]: b for b in c["branches"]}
    assert branches[2]["from_bifurcation"] == c["specials"].index(bif[0]) + 1
    if MPI.COMM_WORLD.rank != 0:
        return
    data = json.loads((tmp_path / "branch.json").read_text())
    by_branch = {}
    for p in data["points"]:
        by_branch.setdefault(p["branch"], []).append(p)
    assert set(by_branch) == {1, 2, 3}
    assert all(p["negative"] == 0 for p in by_branch[2][:4]), [p["negative"] for p in by_branch[2]]
    assert all(p["negative"] == 1 for p in by_branch[3]), [p["negative"] for p in by_branch[3]]
    for b in (2, 3):  # bent: the straight column has no energy (mode 2 keeps its midspan)
        assert by_branch[b][-1]["energy"] > 1e-3 * P_E, by_branch[b][-1]["energy"]
    with open(tmp_path / "branch.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(data["points"]) and {"kind", "stable", "parameter", "t"} <= set(rows[0])
    assert (tmp_path / "bifurcation_diagram.png").stat().st_size > 10000


def turned_arch(n=16, max_points=24, output=None, xdmf_points=()):
    """A clamped–clamped strip (rod, stiff sideways and in twist), shortened by Δ = 0.1 L into
    an arch, its end clamp turned about e_y: the arch snaps at a fold of the end angle."""
    return _scene({
        "model": "rod", "ribbon": {"length": 1.0},
        "rod": {"bending_stiffness": [1.0, 10.0], "twisting_stiffness": 10.0},
        "end": {"type": "clamped", "rotation_axis": [0.0, 1.0, 0.0]},
        "initial": {"perturbation": 0.8, "perturbation_axis": [0.0, 1.0, 0.0],
                    "perturbation_shape": "sin", "perturbation_mode": 2},
        "load": {"ramp": [{"parameter": "end.rotation_angle", "start": 0.0, "stop": 1.0},
                          {"parameter": "end.displacement", "start": [-0.1, 0, 0],
                           "stop": [-0.1, 0, 0]}]},
        "mesh": {"elements": n, "degree": 3},
        "continuation": {"method": "arclength", "ds": 0.05, "ds_max": 0.4,
                         "max_points": max_points, "xdmf_points": list(xdmf_points)},
        "output": output or {}})



def test_fold_of_a_turned_arch_against_a_bvp():
    """The path goes round the fold; the fold's end angle equals the planar elastica's, from
    scipy's solve_bvp (fem_ribbon.reference.planar_elastica), and the stability changes there."""
    from fem_ribbon.reference.planar_elastica import end_rotation_fold
    sim = run(turned_arch(), None)
    c = sim.summary["continuation"]
    folds = [sp for sp in c["specials"] if sp["kind"] == "fold"]
    assert len(folds) == 1 and folds[0]["located"], c["specials"]
    fold = folds[0]
    alpha_bvp, _ = end_rotation_fold(0.1, direction=1.0)
    # the FE rotation about +e_y turns the tangent from e_x towards −e_z: theta = −alpha
    assert abs(abs(fold["parameter"]) - abs(alpha_bvp)) < 1e-6, (fold["parameter"], alpha_bvp)
    assert (fold["negative_before"], fold["negative_after"]) == (0, 1)
    obs = sim.summary["observables"]
    t = np.array([o["t"] for o in obs])
    assert t.max() <= fold["t"] + 1e-12 and t[-1] < t.max() - 0.05  # went round it


def test_pictures_of_chosen_points_and_folds(tmp_path):
    """With output.picture (and no XDMF), the chosen branch points and the located fold are
    rendered as PNGs named like their XDMF would be, and listed among the files."""
    sim = run(turned_arch(max_points=12, output={"picture": True}, xdmf_points=(0, 3)), tmp_path)
    files = sim.summary["files"]
    names = ["branch_point_0", "branch_point_3", "fold_1"]
    assert [n for n in files if n.endswith("_picture")] == [f"{n}_picture" for n in names], files
    assert "picture_errors" not in sim.summary, sim.summary.get("picture_errors")
    assert not any((tmp_path / f"{n}.xdmf").exists() for n in names)
    if MPI.COMM_WORLD.rank == 0:
        assert all((tmp_path / f"{n}.png").stat().st_size > 10000 for n in names)


def test_stepsize_grows_cuts_and_stops():
    s = Stepsize(0.1, 0.01, 0.4)
    assert s.grow(2) == pytest.approx(0.15) and s.grow(6) == pytest.approx(0.15)
    assert s.grow(20) == pytest.approx(0.075)
    while s.cut() is not None:
        pass
    assert s.failed and s.value == 0.01
    with pytest.raises(ValueError, match="minimum <= initial <= maximum"):
        Stepsize(1.0, 0.01, 0.4)


@pytest.mark.parametrize("table, key", [({"ds": 1.0}, "continuation.ds"),
                                        ({"t_max": -1.0}, "continuation.t_max"),
                                        ({"direction": 0}, "continuation.direction"),
                                        ({"follow": [0]}, "continuation.follow")])
def test_continuation_keys_are_checked_before_any_solve(table, key):
    d = {"load": {"ramp": [{"parameter": "end.force", "start": [0, 0, 0], "stop": [1, 0, 0]}]},
         "end": {"type": "free"}, "continuation": {"method": "arclength", **table}}
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        scene_from_dict(d)
    with pytest.raises(SceneError, match="continuation.method"):
        scene_from_dict({"continuation": {"method": "arclength"}})
