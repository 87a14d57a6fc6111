"""Planar Euler buckling of a pinned–pinned ribbon against the elliptic-integral closed form."""
import numpy as np
import pytest

from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run

from conftest import ROOT

SCENE = ROOT / "demos" / "elastica" / "elastica.toml"
QUANTITIES = ("P_over_PE", "Delta_over_L", "deflection_over_L")


def path_error(n_elements, degree, model="wunderlich"):
    scene = load_scene(SCENE, [f"mesh.elements={n_elements}", f"mesh.degree={degree}",
                               f"model={model}"])
    sim = run(scene, None)
    obs = sim.summary["observables"]
    err = max(abs(s[q] / s[q + "_exact"] - 1.0) for s in obs for q in QUANTITIES)
    return err, obs


@pytest.fixture(scope="module")
def convergence():
    return {n: path_error(n, 3) for n in (16, 32, 64)}


def test_load_path_reaches_150_degrees(convergence):
    obs = convergence[32][1]
    assert obs[-1]["alpha_deg"] >= 150.0
    assert all(np.isfinite(s["P_over_PE"]) for s in obs)
    # the path is monotone in the end rotation, as the elastica is
    assert np.all(np.diff([s["alpha_deg"] for s in obs]) > 0)


def test_fine_mesh_error_below_1e6(convergence):
    err = convergence[32][0]
    assert err <= 1e-6, f"max relative error along the path {err:.3e} > 1e-6"


def test_convergence_rate(convergence):
    n = np.array(sorted(convergence))
    err = np.array([convergence[k][0] for k in n])
    rate = -np.polyfit(np.log(n), np.log(err), 1)[0]
    assert rate > 5.0, f"degree-3 elastica error should fall at least like h^5, fitted {rate:.2f}"


@pytest.mark.parametrize("model", ["rod", "sadowsky", "sadowsky_corrected"])
def test_other_models_give_the_same_elastica(model):
    err, _ = path_error(16, 3, model=model)
    assert err < 1e-4
