"""A flat, straight ribbon loaded from rest: no perturbation, no hand-made start.

Where omega1 = 0 the ribbon energy does not depend on eta, so every Newton matrix at a flat
state is singular; the solver's eta shift (Formulation._eta_shift) makes the step well posed
without touching the equilibrium.  Under a dead end force normal to its plane the ribbon stays
a generalized cylinder (eta = 0) and is the planar elastica of bending stiffness D W:
fem_ribbon.exact.elastica_cantilever is the independent closed form.
"""
import numpy as np
import pytest

from fem_ribbon.exact import elastica_cantilever
from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run

L, W, D = 0.2, 0.01, 3e-4   # [m], [m], [N m]: a strip of stiff paper
LOAD = 8.0                  # P L² / (D W): the tip turns by about 80 degrees


def cantilever(model, n=24, degree=3):
    B = D * W if model != "rod" else 1e-3
    P = LOAD * B / L**2
    return scene_from_dict({
        "model": model,
        "ribbon": {"length": L, "width": W, "bending_modulus": D},
        "rod": {"bending_stiffness": [B, B], "twisting_stiffness": B},
        "end": {"type": "free"},
        "load": {"steps": 4, "ramp": [{"parameter": "end.force", "start": [0, 0, 0],
                                       "stop": [0, 0, P]}]},
        "mesh": {"elements": n, "degree": degree},
        "output": {"xdmf": False, "picture": False,
                   "observables": ["energy", "end_position", "end_rotation"]},
    }), B


@pytest.mark.parametrize("model", ["sadowsky", "wunderlich", "rod"])
def test_flat_cantilever_from_rest_is_the_elastica(model):
    scene, B = cantilever(model)
    sim = run(scene, None)
    assert sim.summary["converged"]
    last = sim.summary["observables"][-1]
    ref = elastica_cantilever(LOAD)
    tip = np.array(last["end_position"]) / L
    errors = {"tip_x": abs(tip[0] - ref["tip_x_over_L"]), "tip_z": abs(tip[2] - ref["tip_z_over_L"]),
              "tip_y": abs(tip[1]), "angle": abs(last["end_rotation_angle"] - ref["tip_angle"]),
              "energy": abs(last["energy"] * L / B / ref["energy_normalized"] - 1.0)}
    assert max(errors.values()) < 1e-6, errors
    if model != "rod":
        eta = sim.sampler.at(np.linspace(0.0, L, 41), names=("x", "q", "eta"))["eta"]
        assert np.max(np.abs(eta)) < 1e-8, "a planar cantilever keeps its generatrices along d1"


def test_flat_start_converges_quadratically():
    """The eta shift mu = |F| keeps Newton's rate: the last step ends in few iterations."""
    sim = run(cantilever("sadowsky")[0], None)
    assert sim.steps[-1].iterations <= 6, [s.iterations for s in sim.steps]


def clamped_elastica_force(shortening):
    """P L²/(π² B) of the clamped–clamped elastica at end shortening Δ/L: four quarter waves of
    the pinned–pinned one, P = 4 (2K(k)/π)² π² B/L² with Δ/L = 2(1 − E(k)/K(k))."""
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipk
    m = brentq(lambda m: 2.0 * (1.0 - ellipe(m) / ellipk(m)) - shortening, 1e-14, 0.999)
    return 4.0 * (2.0 * ellipk(m) / np.pi) ** 2


@pytest.mark.parametrize("model", ["sadowsky", "wunderlich"])
def test_compression_from_rest_breaks_the_symmetry_and_is_the_clamped_elastica(model):
    """A flat strip clamped at both ends and shortened: no straight state exists, Newton's matrix
    at the flat state is singular, and the load path must break the symmetry itself."""
    scene = scene_from_dict({
        "model": model, "ribbon": {"length": L, "width": W, "bending_modulus": D},
        "end": {"type": "clamped"},
        "load": {"steps": 4, "ramp": [{"parameter": "end.displacement", "start": [0, 0, 0],
                                       "stop": [-0.2 * L, 0, 0]}]},
        "mesh": {"elements": 32, "degree": 3},
        "output": {"xdmf": False, "picture": False, "observables": ["energy", "end_force"]},
    })
    sim = run(scene, None)
    assert sim.summary["converged"]
    obs = sim.summary["observables"]
    broken = obs[0].get("symmetry_broken")
    assert broken is not None and broken["eigenvalue"] > 0, "the first step reports the break"
    assert all("symmetry_broken" not in o for o in obs[1:])
    P_E = np.pi**2 * D * W / L**2
    for o in obs:
        shortening = -o["end.displacement"][0] / L
        err = abs(-o["start_force"][0] / P_E / clamped_elastica_force(shortening) - 1.0)
        assert err < 1e-6, f"Δ/L = {shortening:.3f}: P off the closed form by {err:.2e}"


@pytest.mark.parametrize("model", ["sadowsky", "wunderlich"])
def test_column_above_euler_load_leaves_the_straight_saddle(model):
    """A cantilever column under a dead axial force: the straight state stays an equilibrium for
    every load, and Newton converges to it; above P_c = π² B/(4 L²) it is a saddle, which the
    run detects and leaves for the buckled elastica, P/P_c = (2K(k)/π)², tip angle 2 arcsin k."""
    from scipy.optimize import brentq
    from scipy.special import ellipk
    B = D * W
    P_c = np.pi**2 * B / (4.0 * L**2)
    scene = scene_from_dict({
        "model": model, "ribbon": {"length": L, "width": W, "bending_modulus": D},
        "end": {"type": "free"},
        "load": {"steps": 3, "ramp": [{"parameter": "end.force", "start": [-0.6 * P_c, 0, 0],
                                       "stop": [-1.5 * P_c, 0, 0]}]},
        "mesh": {"elements": 24, "degree": 3},
        "output": {"xdmf": False, "picture": False, "observables": ["energy", "end_rotation"]},
    })
    sim = run(scene, None)
    assert sim.summary["converged"]
    below, crossing, above = sim.summary["observables"]  # P/P_c = 0.9, 1.2, 1.5
    assert below["end_rotation_angle"] < 1e-12 and "saddles_left" not in below, "stable below P_c"
    assert crossing["saddles_left"][0]["escaped"], "above P_c the straight column is left"
    m = brentq(lambda m: (2.0 * ellipk(m) / np.pi) ** 2 - 1.5, 1e-15, 1.0 - 1e-12)
    err = abs(above["end_rotation_angle"] - 2.0 * np.arcsin(np.sqrt(m)))
    assert err < 1e-7, f"tip angle off the elastica by {err:.2e} rad"
