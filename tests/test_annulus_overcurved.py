"""The overcurved narrow annulus in Sadowsky's limit on the generatrix angle
(mesh.eta_variable = "angle", fem_ribbon.overcurved): the formulation against the slope one,
its refusals, and the two-lobed ring against the first-order closure analysis."""
import numpy as np
import pytest

from fem_ribbon.overcurved import (covered_cone_strains, first_order, lobe_count, projected_turns,
                                   set_first_order_state)
from fem_ribbon.scene import read_scene_file, scene_from_dict
from fem_ribbon.schema import SceneError
from fem_ribbon.simulation import run

from conftest import ROOT

RING = ROOT / "demos" / "annulus" / "annulus_overcurved.toml"
STRIP = ROOT / "demos" / "twisted_strip" / "twisted_strip.toml"


def test_angle_matches_slope_on_a_twisted_strip():
    """Off the helix (end moved), eta in (0.3, 1.1): both formulations, one equilibrium; their
    energies differ far less than either's discretization error (h^4 measured)."""
    d = read_scene_file(STRIP)
    d["model"] = "sadowsky"
    d["start"]["eta"] = d["end"]["eta"] = "natural"
    u = np.array(d["end"]["displacement"])
    d["load"] = {"steps": 4, "ramp": [{"parameter": "end.displacement", "start": list(u),
                                       "stop": list(u + np.array([0.1, 0.05, 0.0]))}]}
    d["mesh"].update(degree=2, elements=32)
    E = {}
    for var in ("slope", "angle"):
        d["mesh"]["eta_variable"] = var
        sim = run(scene_from_dict(d), None)
        assert sim.summary["converged"]
        E[var] = sim.summary["energy"]
    assert abs(E["angle"] / E["slope"] - 1) < 1e-6, E


@pytest.mark.parametrize("change, key", [
    ({"model": "wunderlich", "start": {"eta": "natural"}}, "mesh.eta_variable"),
    ({"ribbon": {"width": 0.5}}, "mesh.eta_variable"),  # kappa_g W = 0.5 > 0.2
])
def test_angle_refused_outside_its_assumptions(change, key):
    d = read_scene_file(RING)
    for k, v in change.items():
        if isinstance(v, dict):
            d[k].update(v)
        else:
            d[k] = v
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        scene_from_dict(d)


def _ring(a):
    d = read_scene_file(RING)
    L, W, D = (d["ribbon"][k] for k in ("length", "width", "bending_modulus"))
    sol = first_order(2, amplitude=a)
    alpha = -sol["C"] * a ** 2
    d["ribbon"]["geodesic_curvature"] = (2 * np.pi - alpha) / L
    d.pop("load"), d.pop("continuation")
    sim = run(scene_from_dict(d), None, initial=lambda fm: set_first_order_state(fm, 2, a) and {})
    assert sim.summary["converged"]
    v = sim.sampler.at(np.linspace(0, L, 480, endpoint=False), names=("x", "q", "omega", "M"))
    return sim, v, sol, alpha, 2 * np.pi / L * D * W, L


def test_first_order_closure_and_energy_of_the_two_winding_ring():
    """At alpha = −C a² (a = 0.25) the solve stays on the smooth k = 2 ring: M2 = m =
    (−3 − 2 sqrt 3) kappa K, max omega1 L = a to O(a²), E = m alpha, two lobes, and the two
    negative eigenvalues of the flat annulus's n = 2 pair at that m."""
    a = 0.25
    sim, v, sol, alpha, kK, L = _ring(a)
    assert abs(sol["r"] - (-3 - 2 * np.sqrt(3))) < 1e-9
    assert abs(np.mean(v["M"][:, 1]) / kK - sol["r"]) < 1e-3 * abs(sol["r"])
    assert abs(np.max(np.abs(v["omega"][:, 0])) * L / a - 1) < 0.1  # O(a²): 3% measured
    assert abs(sim.summary["energy"] / (sol["r"] * kK * alpha) - 1) < 1e-3  # 8e-5 measured
    assert lobe_count(v["x"])[0] == 2
    assert sim.summary["stability"]["negative"] == 2


def test_first_order_windings_and_quadratic_closure():
    """theta winds k pi; the closure defect is quadratic in a (alpha/a² the same at a and 2a);
    k = 3 needs a larger |m| than k = 2."""
    two, two_b, three = first_order(2, amplitude=0.01), first_order(2, amplitude=0.02), \
        first_order(3, amplitude=0.01)
    assert abs(two["winding"] - 2) < 1e-9 and abs(three["winding"] - 3) < 1e-9
    assert abs(two_b["C"] / two["C"] - 1) < 1e-4 and two["C"] > 0 and three["C"] > 0
    assert three["r"] < two["r"] < -3


def test_covered_cone_strains_and_projected_turns():
    """The n-covered cone closes its circle of length L/n; projected turns of closed curves."""
    L, kg = 2 * np.pi, 2.5
    w1, w2, w3 = covered_cone_strains(3, kg, L)
    assert abs(np.hypot(w1, w2) - 6 * np.pi / L) < 1e-12 and w2 == kg and w3 == 0.0
    assert covered_cone_strains(3, 3.0, L)[0] == 0.0  # the stress-free triple ring
    with pytest.raises(ValueError, match=r"\|kappa_g\| L <= 2 pi n"):
        covered_cone_strains(3, 3.1, L)
    s = np.linspace(0.0, 1.0, 400, endpoint=False)
    ring = lambda k, h: np.stack([np.cos(2 * np.pi * k * s), np.sin(2 * np.pi * k * s),
                                  h * np.sin(2 * np.pi * s)], axis=1)
    turns = lambda x: round(abs(projected_turns(np.vstack([x, x[:1]]))), 9)  # closed; sign: the
    assert turns(ring(1, 0.2)) == 1.0 and turns(ring(-3, 0.2)) == 3.0       # plane's normal
    # two loops, the second shifted by dy: both around the centroid, then neither
    two = lambda dy: ring(2, 0.0) + np.where(s[:, None] < 0.5, 0.0, 1.0) * np.array([0, dy, 0])
    assert turns(two(0.5)) == 2.0 and turns(two(3.0)) == 0.0


def test_triple_cone_is_a_saddle_above_the_stable_folded_ring():
    """At Omega = 2.5 the triple-covered cone (E = (D W/2) omega1² L exactly) is a saddle with 2
    negative eigenvalues; left along its unstable mode it relaxes onto the stable branch of the
    overcurved annulus (benchmarks/annulus_overcurved_far.py): 0 negative, Lk = 0 (the flat
    annulus's), E 0.39 of the cone's (0.1676 J at 48 elements against 0.4320 J), with
    four sign changes of mu (the strain corners at eta = ±1)."""
    from fem_ribbon.observables import linking
    from fem_ribbon.relaxation import escape_saddle
    from fem_ribbon.stability import constrained_hessian_modes, stability_record
    d = read_scene_file(RING)
    L, W, D = (d["ribbon"][k] for k in ("length", "width", "bending_modulus"))
    kg = 2.5 * 2 * np.pi / L
    d["ribbon"]["geodesic_curvature"] = kg
    d["initial"] = {"shape": "helix", "helix_strains": list(covered_cone_strains(3, kg, L))}
    d["mesh"]["strain_penalty"] = 10.0  # without it the descent turns q through 0 in an element
    d["output"]["stability"] = False
    d.pop("load"), d.pop("continuation")
    sim = run(scene_from_dict(d), None)
    E_cone = 0.5 * D * W * ((6 * np.pi / L) ** 2 - kg ** 2) * L
    assert abs(sim.sampler.energy() / E_cone - 1) < 1e-9
    ev, _, modes = constrained_hessian_modes(sim.solver, 8, vectors=True)
    assert stability_record(ev)["negative"] == 2
    info = escape_saddle(sim.formulation, sim.solver, sim.sampler.potential, modes[:, 0],
                         eigenvalue=float(ev[0]))
    assert info["escaped"]
    assert stability_record(constrained_hessian_modes(sim.solver, 8)[0])["negative"] == 0
    E = sim.sampler.energy()
    assert 0.3 < E / E_cone < 0.45, E / E_cone
    assert abs(linking(sim.sampler, 241)["linking_number"]) < 1e-4
    mu = sim.sampler.at(np.linspace(0, L, 960, endpoint=False), names=("x", "q", "mu"))["mu"][:, 0]
    assert np.count_nonzero(np.diff(np.sign(np.append(mu, mu[0])))) == 4
