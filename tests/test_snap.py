"""Snap-through at a fold of a natural-parameter load path (load.snap, SceneActions.snap).

The scene: a clamped–clamped arch (rod, stiff sideways and in twist, shortened by 0.1 L) whose
end clamp turns about e_y: the arch meets a fold of the end angle (test_continuation's
turned_arch) and, as under load control, snaps onto the inverted arch.  Independent truth: the
inverted arch reached without any snap, from the start perturbed the other way and stepped
straight to the same end angle, and the dense constrained Hessian of the end state."""
import pytest
from mpi4py import MPI

from fem_ribbon import path_actions
from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure
from fem_ribbon.stability import constrained_hessian_eigenvalues, stability_record


def turned_arch(stop=1.0, steps=10, perturbation=0.8, snap=True, n=8):
    """The arch, its end turned from 0 to `stop` rad in `steps` natural-parameter steps."""
    return scene_from_dict({
        "model": "rod", "ribbon": {"length": 1.0},
        "rod": {"bending_stiffness": [1.0, 10.0], "twisting_stiffness": 10.0},
        "end": {"type": "clamped", "rotation_axis": [0.0, 1.0, 0.0]},
        "initial": {"perturbation": perturbation, "perturbation_axis": [0.0, 1.0, 0.0],
                    "perturbation_shape": "sin", "perturbation_mode": 2},
        "load": {"steps": steps, "snap": snap,
                 "ramp": [{"parameter": "end.rotation_angle", "start": 0.0, "stop": stop},
                          {"parameter": "end.displacement", "start": [-0.1, 0, 0],
                           "stop": [-0.1, 0, 0]}]},
        "mesh": {"elements": n, "degree": 3},
        "output": {"xdmf": False, "picture": False,
                   "observables": ["energy", "midspan_deflection"]}})


@pytest.fixture(scope="module")
def snapped():
    return run(turned_arch(), None)


def test_a_fold_snaps_and_the_path_reaches_its_end(snapped):
    """One snap, recorded in the step and the summary, with a lower energy; the path goes on to
    t = 1, and the end state is a stable equilibrium (0 negative eigenvalues, dense oracle)."""
    s = snapped.summary
    assert s["converged"] and abs(s["observables"][-1]["t"] - 1.0) < 1e-12
    snaps = [o["snap"] for o in s["observables"] if "snap" in o]
    assert len(snaps) == 1 and s["snaps"][0]["t"] == snaps[0]["t"]
    snap = snaps[0]
    assert snap["snapped"] and snap["t_from"] < snap["t"]
    # a fold: the lowest eigenvalue of the last state is small against the next one
    lo, next_ = snap["mode_eigenvalues"]
    assert 0.0 < lo < 0.1 * next_, snap
    assert snap["energy"] < 0.5 * snap["energy_before"], snap  # the arch let go: a jump
    if MPI.COMM_WORLD.size == 1:
        ev = constrained_hessian_eigenvalues(snapped.solver, 8, method="dense")
        assert stability_record(ev)["negative"] == 0, ev


def test_the_snapped_state_is_the_other_branch(snapped):
    """At the load where it snapped, the state equals the inverted arch reached without a snap
    (start perturbed the other way, path straight to that end angle): same energy and midspan
    deflection to the solver's tolerance; and it is stable."""
    obs = snapped.summary["observables"]
    k = next(i for i, o in enumerate(obs) if "snap" in o)
    t_snap = obs[k]["t"]
    other = run(turned_arch(stop=t_snap, steps=6, perturbation=-0.8), None)
    o = other.summary["observables"][-1]
    assert "snap" not in o and "snaps" not in other.summary
    assert abs(o["energy"] - obs[k]["energy"]) <= 1e-9 * abs(o["energy"]), (o, obs[k])
    assert abs(o["midspan_deflection"] - obs[k]["midspan_deflection"]) <= 1e-7, (o, obs[k])
    if MPI.COMM_WORLD.size == 1:
        ev = constrained_hessian_eigenvalues(other.solver, 8, method="dense")
        assert stability_record(ev)["negative"] == 0, ev


def test_snap_off_keeps_the_old_failure():
    """load.snap = false: the path stops at the fold as before, the converged steps attached."""
    with pytest.raises(SolveFailure) as info:
        run(turned_arch(snap=False), None)
    err = info.value
    assert "snap" not in str(err) and "arclength" in str(err)
    assert err.steps and all("snap" not in st.observables for st in err.steps)
    assert err.steps[-1].t < err.t


def test_a_failing_snap_keeps_the_converged_steps(monkeypatch):
    """A snap whose descents are cut short (one proximal step) fails with what the descent
    reached in the message; the steps up to the fold are kept and the formulation holds the
    last of them."""
    monkeypatch.setattr(path_actions, "SNAP_STEPS", 1)
    with pytest.raises(SolveFailure) as info:
        run(turned_arch(), None)
    err = info.value
    msg = str(err)
    assert "a snap to another branch was tried" in msg and "proximal steps" in msg, msg
    assert "stopped at the cap of 1 steps" in msg, msg
    sim = err.simulation
    assert len(sim.summary["observables"]) == len(err.steps) > 3
    last = sim.summary["observables"][-1]
    assert abs(sim.sampler.energy() - last["energy"]) <= 1e-12 * abs(last["energy"])
    assert sim.solver.is_equilibrium()
