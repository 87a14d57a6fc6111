"""Closed centre-lines: x(L) = x(0), frame(L) = frame(0) turned by k half-turns about d3."""
import numpy as np
import pytest

from fem_ribbon import kinematics as kin
from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run

L = 1.0
KAPPA = 2.0 * np.pi / L


def ring_scene(model, half_turns=0, kappa_r=0.0, natural=(0.0, 0.0, 0.0), start=1.05, n=32,
               degree=2):
    return scene_from_dict({
        "model": model,
        "ribbon": {"length": L, "width": 0.05, "natural_curvature": [-kappa_r, 0.0, 0.0]},
        "rod": {"bending_stiffness": [1.0, 1.0], "twisting_stiffness": 0.7,
                "natural_strains": list(natural)},
        "start": {"type": "clamped"},
        "closure": {"closed": True, "half_turns": half_turns},
        "mesh": {"elements": n, "degree": degree},
        # a helix 5% off the circle: it does not close, Newton has to close it
        "initial": {"shape": "helix", "helix_strains": [start * KAPPA, 0.0, 0.0]},
        "output": {"observables": ["energy"]}})


def closure_error(sim, half_turns):
    """|x(L) − x(0)| and the distance of frame(L) from frame(0) turned by half_turns π about d3."""
    v = sim.sampler.at([0.0, L])
    d0 = [v[f"d{i}"][0] for i in (1, 2, 3)]
    dL = [v[f"d{i}"][1] for i in (1, 2, 3)]
    c, s = np.cos(np.pi * half_turns), np.sin(np.pi * half_turns)
    expected = [c * d0[0] + s * d0[1], -s * d0[0] + c * d0[1], d0[2]]
    return np.linalg.norm(v["x"][1] - v["x"][0]), max(np.linalg.norm(a - b) for a, b in zip(dL, expected))


@pytest.mark.parametrize("model", ["wunderlich", "sadowsky"])
def test_cylindrical_ribbon_ring_is_stress_free(model):
    sim = run(ring_scene(model, kappa_r=KAPPA), None)
    v = sim.sampler.at(np.linspace(0, L, 17))
    assert np.max(np.abs(v["M"])) < 1e-9 and np.max(np.abs(v["R"])) < 1e-9
    E_natural = -0.5 * 1.0 * 0.05 * KAPPA**2 * L  # eq:Energy8, D = 1, W = 0.05
    assert abs(sim.summary["energy"] / E_natural - 1.0) < 1e-9
    assert max(closure_error(sim, 0)) < 1e-10
    assert abs(sim.summary["observables"][-1]["linking_number"]) < 1e-6


def test_naturally_curved_rod_ring_is_stress_free():
    sim = run(ring_scene("rod", natural=(KAPPA, 0.0, 0.0)), None)
    v = sim.sampler.at(np.linspace(0, L, 17))
    assert np.max(np.abs(v["M"])) < 1e-9 and abs(sim.summary["energy"]) < 1e-12


def test_straight_rod_closed_into_a_ring():
    """Closing a straight rod gives the circle with M1 = B1 2π/L and E = 2π² B1 / L."""
    sim = run(ring_scene("rod"), None)
    v = sim.sampler.at(np.linspace(0, L, 17))
    assert np.allclose(v["M"][:, 0], KAPPA, rtol=1e-9, atol=0)
    assert abs(sim.summary["energy"] / (2 * np.pi**2) - 1) < 1e-9
    assert max(closure_error(sim, 0)) < 1e-10


def twisted_circle(tau):
    """Initial state: a planar circle whose frame twists at rate tau about d3."""
    def frame(S):
        q_circle = kin.rotation_quaternion((0.0, 0.0, 1.0), KAPPA * S, np.cos, np.sin)
        return kin.qmul(q_circle, kin.rotation_quaternion(kin.E[2], tau * S, np.cos, np.sin))

    def set_state(fm):
        fm.set_frame_state(frame)
    return set_state


@pytest.mark.parametrize("half_turns", [1, 2])
def test_twisted_isotropic_rod_ring(half_turns):
    """A circle with uniform twist k π / L is an equilibrium of an isotropic rod (Michell)."""
    tau = half_turns * np.pi / L
    E_exact = 0.5 * KAPPA**2 * L + 0.5 * 0.7 * tau**2 * L
    n, errors = np.array([16, 32, 64]), []
    for elements in n:
        sim = run(ring_scene("rod", half_turns=half_turns, n=int(elements), degree=3), None,
                  initial=twisted_circle(tau))
        v = sim.sampler.at(np.linspace(0, L, 17))
        errors.append(max(np.max(np.abs(v["omega"][:, 2] - tau)),
                          np.max(np.abs(np.hypot(v["omega"][:, 0], v["omega"][:, 1]) - KAPPA))))
        assert max(closure_error(sim, half_turns)) < 1e-12  # closure is exact (Dirichlet)
        # topology: Lk = Tw + Wr = k/2 (planar circle: Wr = 0)
        lk = sim.summary["observables"][-1]["linking_number"]
        assert abs(lk - half_turns / 2) < 1e-4, lk
    assert abs(sim.summary["energy"] / E_exact - 1) < 1e-10
    rate = -np.polyfit(np.log(n), np.log(errors), 1)[0]
    assert rate > 3.5, f"strain error should fall like h^4 for degree 3, got {rate:.2f}: {errors}"


def test_closure_scene_errors():
    base = {"model": "rod", "start": {"type": "clamped"}, "closure": {"closed": True}}
    with pytest.raises(SceneError, match="'start.type'"):
        scene_from_dict({**base, "start": {"type": "pinned"}})
    with pytest.raises(SceneError, match="'end.type'"):
        scene_from_dict({**base, "end": {"type": "free", "force": [1, 0, 0]}})
    with pytest.raises(SceneError, match="'closure.half_turns'"):
        scene_from_dict({**base, "closure": {"closed": True, "half_turns": 1.5}})


# -- a continuous closure twist (closure.twist, rods) -------------------------------------------

def twisted_ring_scene(half_turns, twist, n=32, degree=3, ramp_to=None, steps=4):
    """ring_scene's isotropic rod closed with the frame turned by half_turns π + twist; with
    ramp_to, closure.twist ramped from `twist` to it."""
    d = ring_scene("rod", half_turns=half_turns, n=n, degree=degree).as_dict()
    d["closure"]["twist"] = twist
    d["output"]["observables"] = ["energy", "linking"]
    if ramp_to is not None:
        d["load"].update(steps=steps, ramp=[{"parameter": "closure.twist", "start": twist,
                                             "stop": ramp_to}])
    return scene_from_dict(d)


def twisted_ring_energy(total):
    """(B κ² + C τ²) L / 2 with κ = 2π/L, τ = total/L: the circle twisted by `total` [rad]."""
    return 0.5 * (1.0 * KAPPA**2 + 0.7 * (total / L) ** 2) * L


@pytest.mark.parametrize("half_turns, twist", [(2, 0.7), (0, 3.3)])
def test_ring_with_a_continuous_closure_twist(half_turns, twist):
    """Total twist Θ = kπ + twist, not a multiple of π, from the scene's own (helical, open)
    start: the twisted circle, energy (B κ² + C τ²) L/2, τ = Θ/L, and Tw = Θ/2π; d1 does not
    close, so there is no linking number."""
    total = half_turns * np.pi + twist
    sim = run(twisted_ring_scene(half_turns, twist), None)
    last = sim.summary["observables"][-1]
    assert abs(sim.summary["energy"] / twisted_ring_energy(total) - 1.0) < 1e-8
    assert abs(last["twist"] - total / (2.0 * np.pi)) < 1e-8
    assert "linking_number" not in last and abs(last["writhe"]) < 1e-6  # a planar circle
    assert max(closure_error(sim, total / np.pi)) < 1e-12  # the frame turned by Θ: Dirichlet
    # pointwise, the DG strains carry the O(h^k) discretisation error (the energy is
    # superconvergent): 3e-6 relative at 32 P3 elements
    v = sim.sampler.at(np.linspace(0, L, 17))
    assert np.allclose(v["omega"][:, 2], total / L, rtol=1e-4, atol=0)


def test_ramped_closure_twist_follows_the_twisted_circles():
    """closure.twist ramped 0 -> 3.3 in 4 steps from the twisted circle (half_turns = 2): each
    step (and any halved one: the first increment turns the end frame by 0.8 rad in one
    element) is the twisted circle of its own Θ; the closure sign, fixed at the start, holds."""
    sim = run(twisted_ring_scene(2, 0.0, ramp_to=3.3), None,
              initial=twisted_circle(2 * np.pi / L))
    rows = sim.summary["observables"]
    assert sim.summary["converged"] and len(rows) >= 4 and rows[-1]["t"] == 1.0
    for row in rows:
        total = 2 * np.pi + float(np.ravel(row["closure.twist"])[0])
        assert abs(row["energy"] / twisted_ring_energy(total) - 1.0) < 1e-8, row
        assert abs(row["twist"] - total / (2.0 * np.pi)) < 1e-8, row
    assert max(closure_error(sim, (2 * np.pi + 3.3) / np.pi)) < 1e-12


@pytest.mark.parametrize("given, key, phrase", [
    ({"model": "wunderlich", "closure": {"closed": True, "half_turns": 1, "twist": 0.5}},
     "closure.twist", "whole half-turns"),
    ({"model": "rod", "closure": {"twist": 0.5}}, "closure.twist", "closure.closed"),
    ({"model": "rod", "closure": {"closed": True, "twist": 70.0}}, "closure.twist", "must lie"),
    ({"model": "sadowsky", "closure": {"closed": True, "half_turns": 1},
      "load": {"ramp": [{"parameter": "closure.twist", "start": 0.0, "stop": 1.0}]}},
     r"load.ramp\[0\].parameter", "closed rod"),
    ({"model": "rod", "closure": {"closed": True},
      "load": {"ramp": [{"parameter": "closure.twist", "start": 0.0, "stop": 100.0}]}},
     r"load.ramp\[0\].stop", "must lie"),
])
def test_closure_twist_errors(given, key, phrase):
    with pytest.raises(SceneError, match=rf"'{key}'.*{phrase}"):
        scene_from_dict(given)
