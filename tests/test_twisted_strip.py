"""A clamped Wunderlich strip with eta' != 0: mesh convergence of the energy, and the
independent scipy solve_bvp of the same equilibrium (fem_ribbon.reference.bvp)."""
import numpy as np
import pytest

from fem_ribbon import compat
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run

from conftest import ROOT

SCENE = ROOT / "demos" / "twisted_strip" / "twisted_strip.toml"


@pytest.fixture(scope="module")
def energies():
    out = {}
    for n in (16, 32, 64):
        sim = run(load_scene(SCENE, [f"mesh.elements={n}"]), None)
        assert sim.summary["converged"]
        out[n] = (sim.summary["energy"], sim)
    return out


def test_eta_prime_nonzero_and_striction_off_the_ribbon(energies):
    sim = energies[64][1]
    last = sim.summary["observables"][-1]
    assert 1.0 < last["max_abs_eta_prime_w"] < 2.0
    eta = sim.sampler.at(np.linspace(0, 1, 5), names=("x", "q", "eta"))["eta"]
    assert abs(eta[0]) < 1e-12 and abs(eta[-1]) < 1e-12 and eta[2] > 0.4


def test_energy_converges_with_fitted_rate(energies):
    n = np.array(sorted(energies))
    E = np.array([energies[k][0] for k in n])
    diffs = np.abs(np.diff(E))  # successive differences fall like h^p
    rate = np.log2(diffs[0] / diffs[1])
    assert rate > 3.0, f"energy differences should fall at least like h^3, got {rate:.2f}: {E}"


def test_energy_matches_independent_solve_bvp(energies):
    """Same equilibrium by scipy.solve_bvp on the strong form: energies agree to 1e-5 relative."""
    from fem_ribbon.reference.compare import bvp_from_simulation
    E_fe, sim = energies[64]
    ref, v = bvp_from_simulation(sim, tol=1e-8)  # 1e-9 changes E by < 1e-12
    rel = abs(E_fe / ref.energy - 1.0)
    assert rel < 1e-5, f"FE energy {E_fe:.10f} vs solve_bvp {ref.energy:.10f}: {rel:.2e}"
    assert np.allclose(ref.R, v["R"][0], rtol=1e-4, atol=1e-6)


def test_bounded_slope_matches_direct_and_holds_its_box(energies):
    """mesh.eta_slope = "bounded": with the box inactive it is the same equilibrium as eta'
    itself; with the box cutting the slope, |eta' W| stays within it and E can only rise."""
    # degree 2: above it the box on the dofs no longer bounds the slope between them (refused)
    # and eta' itself: unset, the slope of a rectangular Wunderlich ribbon at degree 2 is tanh
    p2 = ["mesh.elements=32", "mesh.degree=2", "mesh.eta_slope=direct"]
    direct = run(load_scene(SCENE, p2), None)
    E_direct = direct.summary["energy"]
    eps = np.finfo(float).eps
    sim = run(load_scene(SCENE, p2 + ["mesh.eta_slope=bounded"]), None)
    assert sim.summary["converged"]
    assert abs(sim.summary["energy"] - E_direct) < 1e6 * eps * abs(E_direct)
    u_max = 0.5 * direct.summary["observables"][-1]["max_abs_eta_prime_w"]
    bound = 0.9 * u_max
    boxed = run(load_scene(SCENE, p2 + ["mesh.eta_slope=bounded",
                                        f"mesh.slope_bound={bound}"]), None)
    assert boxed.summary["converged"]
    fm = boxed.formulation
    assert len(fm.active_bound_dofs()) > 0
    u = fm.u.x.array[np.asarray(compat.collapse(fm.W.sub(fm.index["u"]))[1])]
    assert np.abs(u).max() <= bound * (1 + 1e3 * eps)  # the box holds on the dofs (nodes) ...
    # ... and between them, at degree 2 (the observable samples quadrature points and nodes)
    assert boxed.summary["observables"][-1]["max_abs_eta_prime_w"] < 2.0 * bound * (1 + 1e3 * eps)
    assert boxed.summary["energy"] > E_direct
