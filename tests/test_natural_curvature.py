"""Naturally curved ribbons and rods, unloaded: their natural shape is a stress-free equilibrium.

For a cylindrical ribbon, K_r = -kappa_r d3⊗d3, so Q_r = -kappa_r (d3⊗d3 + nu d1⊗d1)
(eq:MomentQEx) and eq:Energy7 is least at omega1 = kappa_r, eta = 0, with the value
-(D W/2) kappa_r² L of eq:Energy8.
"""
import numpy as np
import pytest

from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run

L, W, D, NU = 1.0, 0.05, 1.0, 0.3


def cantilever(model, kappa_r, n=16):
    return scene_from_dict({
        "model": model,
        "ribbon": {"length": L, "width": W, "bending_modulus": D, "poisson_ratio": NU,
                   "natural_curvature": [-kappa_r, 0.0, 0.0]},
        "rod": {"bending_stiffness": [1.0, 2.0], "twisting_stiffness": 0.5,
                "natural_strains": [kappa_r, 0.0, 0.4]},
        "start": {"type": "clamped", "eta": "natural"} if model != "rod" else {"type": "clamped"},
        "end": {"type": "free"},
        "mesh": {"elements": n, "degree": 2},
        # a start 5% off the natural shape, slightly twisted
        "initial": {"shape": "helix", "helix_strains": [1.05 * kappa_r, 0.0, 0.05], "eta": 0.02},
        "output": {"observables": ["energy"]}})


@pytest.mark.parametrize("model", ["wunderlich", "sadowsky"])
def test_cylindrical_ribbon_is_stress_free(model):
    kappa_r = 2.0 * np.pi / L  # the natural shape closes into a ring
    sim = run(cantilever(model, kappa_r), None)
    v = sim.sampler.at(np.linspace(0, L, 21))
    assert np.max(np.abs(v["M"])) < 1e-9 and np.max(np.abs(v["R"])) < 1e-9
    assert np.max(np.abs(v["omega"][:, 0] - kappa_r)) < 1e-8 and np.max(np.abs(v["eta"])) < 1e-8
    E_natural = -0.5 * D * W * kappa_r**2 * L  # eq:Energy8
    assert abs(sim.summary["energy"] / E_natural - 1.0) < 1e-9
    # the natural shape of curvature 2 pi / L is a closed circle
    x = v["x"]
    assert np.linalg.norm(x[-1] - x[0]) < 1e-6


def test_rod_with_natural_strains_is_stress_free():
    sim = run(cantilever("rod", 3.0), None)
    v = sim.sampler.at(np.linspace(0, L, 21))
    assert np.max(np.abs(v["M"])) < 1e-9 and np.max(np.abs(v["R"])) < 1e-9
    assert np.allclose(v["omega"], [3.0, 0.0, 0.4], atol=1e-8)
    assert abs(sim.summary["energy"]) < 1e-14
