"""Uniform helices under their end wrench: constant strains, as the closed form says."""
import numpy as np
import pytest

from fem_ribbon import exact, kinematics as kin
from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run

L = 1.0


def helix_scene(model, omega, force, moment, n, eta=0.0):
    return scene_from_dict({
        "model": model, "ribbon": {"length": L, "width": 0.05, "bending_modulus": 1.0},
        "rod": {"bending_stiffness": [1.0, 2.0], "twisting_stiffness": 0.7},
        "start": {"type": "clamped", "eta": "natural"} if model != "rod" else {"type": "clamped"},
        "end": {"type": "free", "force": list(force), "moment": list(moment)},
        "mesh": {"elements": n, "degree": 2},
        # start 1% away from the answer, so Newton has to find it
        "initial": {"shape": "helix", "helix_strains": [1.01 * omega[0], 0.0, 0.99 * omega[2]],
                    "eta": 0.99 * eta},
        "output": {"observables": ["energy"]}})


def end_wrench(w):
    """Dead force and moment at S = L that the exact helix carries there."""
    x, d = exact.helix_frame(w["omega"], [0.0, L])
    Om = sum(c * np.asarray(e) for c, e in zip(w["omega"], kin.E))
    force = w["force"] * Om / np.linalg.norm(Om)
    moment = sum(w["M"][i] * d[i][:, 1] for i in range(3))
    return force, moment


def strain_error(model, n):
    if model == "rod":
        w = exact.rod_helix_wrench(3.0, 1.2, 1.0, 0.7)
        eta = 0.0
    else:
        eta = 0.5
        w = exact.ribbon_helix_wrench(3.0, eta, 1.0, 0.05)
    force, moment = end_wrench(w)
    sim = run(helix_scene(model, w["omega"], force, moment, n, eta), None)
    S = np.linspace(0.0, L, 41)
    v = sim.sampler.at(S)
    err = np.max(np.abs(v["omega"] - np.array(w["omega"])))
    if model != "rod":
        err = max(err, np.max(np.abs(v["eta"] - eta)))
        # the multipliers are the moment components: M2 = lambda_g, M3 = lambda_d
        assert np.allclose(v["lam"], v["M"][:, 1:], atol=1e-12)
    x_exact = exact.helix_frame(w["omega"], S)[0].T
    return err, np.max(np.abs(v["x"] - x_exact)), np.max(np.abs(v["M"] - np.array(w["M"])))


@pytest.mark.parametrize("model", ["wunderlich", "sadowsky", "rod"])
def test_helix_strains_constant_and_exact(model):
    errs = [strain_error(model, n) for n in (8, 16, 32)]
    strain, position, moment = np.array(errs).T
    assert strain[-1] < 1e-6 and position[-1] < 1e-5 and moment[-1] < 1e-6, errs
    rate = -np.polyfit(np.log([8, 16, 32]), np.log(position), 1)[0]
    assert rate > 2.5, f"centre-line error should converge at least like h^2.5, got {rate:.2f}"
