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


@pytest.mark.parametrize("nu", [0.0, 0.5])
def test_cylindrical_ring_buckles_at_the_closed_form(nu):
    """The closed cylindrical ribbon (demos/cylindrical_ring) in Sadowsky's model: the circle's
    first located bifurcation in rho = kappa_r L / 2 pi is 7 / (1 + 6 nu) (exact.
    ribbon_ring_threshold), a double eigenvalue (the saddle's two orientations)."""
    from conftest import ROOT
    from fem_ribbon.exact import ribbon_ring_threshold
    from fem_ribbon.scene import load_scene
    rho_c = ribbon_ring_threshold(nu)
    t_c = (rho_c - 1.0) / 7.0  # the scene's ramp: rho = 1 + 7 t
    scene = load_scene(ROOT / "demos" / "cylindrical_ring" / "cylindrical_ring.toml", [
        "model=sadowsky", f"ribbon.poisson_ratio={nu}", "mesh.elements=16",
        "output.xdmf=false", f"continuation.ds={0.55 * t_c!r}",
        f"continuation.ds_max={0.55 * t_c!r}", f"continuation.t_max={1.05 * t_c!r}"])
    sim = run(scene, None)
    sp = [s for s in sim.summary["continuation"]["specials"] if s["kind"] == "bifurcation"]
    assert len(sp) == 1 and (sp[0]["negative_before"], sp[0]["negative_after"]) == (0, 2)
    assert abs((1.0 + 7.0 * sp[0]["t"]) / rho_c - 1.0) < 1e-3  # 16 P2 elements
