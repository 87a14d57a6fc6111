"""Kirigami strips (demos/kirigami): the spiral pulled out of its plane from rest, checked
against the work of its dead end force, and the zig-zag clamped at both ends and pulled apart,
which does not solve yet and says so, naming the scene that does."""

import numpy as np
import pytest
from scipy.integrate import simpson

from conftest import ROOT
from fem_ribbon.reference_curve import ReferenceCurve
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure, held_curved_start_note

DEMO = ROOT / "demos" / "kirigami"
QUIET = ["output.picture=false", "output.xdmf=false"]


def _end_work(sim, scene):
    """∫ F·dx(L) along the steps of a dead force ramped linearly in t from 0 (by parts: F is
    linear in t, ∫ x dt by Simpson's rule)."""
    t = np.array([0.0] + [s.t for s in sim.steps])
    rest = np.ravel(ReferenceCurve(scene.ribbon.geodesic_curvature, scene.length)
                    .position(scene.length))
    x = np.array([rest] + [o["end_position"] for o in sim.summary["observables"]]) - rest
    F1 = np.asarray(sim.summary["observables"][-1]["end_force"], float)
    assert sim.steps[-1].t == 1.0
    return float(F1 @ x[-1] - F1 @ simpson(x, x=t, axis=0))


def test_spiral_pulled_out_of_its_plane_stores_the_work_of_its_end_force():
    """The spiral (kappa_g from 0.675 to 4.05 /m) clamped at its outer end, its inner end pulled
    by F e_z from rest: every step converges, the end rises along the force at every step, the
    striction line stays off the paper, and the energy equals the dead force's work along the
    path (an estimate from the end's path alone), to Simpson's error on 16 steps."""
    scene = load_scene(DEMO / "kirigami_spiral.toml", QUIET + ["load.steps=16"])
    sim = run(scene, None)
    assert sim.summary["converged"] and len(sim.steps) == 16
    obs = sim.summary["observables"]
    z = np.array([o["end_position"][2] for o in obs])
    assert z[0] > 0.0 and np.all(np.diff(z) > 0.0)
    assert min(o["striction_margin"] for o in obs) > 0.0
    E, W = sim.summary["energy"], _end_work(sim, scene)
    print(f"energy {E!r}, work of the end force {W!r}, relative {W / E - 1:.3e}, z(L) {z[-1]:.4f}")
    assert abs(W / E - 1.0) < 1e-3
    # the flat spiral rises by a good part of its length: a 3D shape, not a small deflection
    assert z[-1] > 0.5 * scene.length


def test_clamped_clamped_curved_pull_fails_and_names_the_scene_that_solves():
    """The zig-zag clamped at both ends, pulled apart from rest: no first step (one step and
    one retry here), and the failure explains why and names end.type and end.force."""
    scene = load_scene(DEMO / "kirigami_clamped.toml", QUIET + ["load.steps=1",
                                                                 "load.max_retries=1"])
    with pytest.raises(SolveFailure) as info:
        run(scene, None)
    message = str(info.value)
    assert "held at both ends" in message and "rigid in its plane" in message
    assert "end.type = 'free'" in message and "end.force" in message
    assert "continuation.method = 'arclength'" not in message  # no fold to follow here


def test_the_held_curved_note_is_for_curved_ribbons_held_at_both_ends_only():
    """Not for a free end, a straight strip, a rod, a start off the flat reference, or once a
    step has converged."""
    curved = load_scene(DEMO / "kirigami_clamped.toml")
    assert held_curved_start_note(curved, []) and not held_curved_start_note(curved, [object()])
    free = load_scene(DEMO / "kirigami.toml")
    push = ["load.ramp=[{parameter='end.displacement', start=[0, 0, 0], stop=[-0.1, 0, 0]}]"]
    straight = load_scene(DEMO / "kirigami_clamped.toml", ["ribbon.geodesic_curvature=0.0"] + push)
    rod = load_scene(DEMO / "kirigami_clamped.toml", ["model=rod"] + push)  # a straight rod
    perturbed = load_scene(DEMO / "kirigami_clamped.toml", ["initial.perturbation=0.1"])
    for s in (free, straight, rod, perturbed):
        assert held_curved_start_note(s, []) == ""
