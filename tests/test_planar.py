"""The planar reduction (model = "planar", fem_ribbon.planar) against independent truth: the
pinned elastica's and the cantilever's closed forms (fem_ribbon.exact), a fitted convergence
rate, the 3D rod on the same scene, and the scene rules that keep it to planar scenes."""
import copy
import tomllib

import numpy as np
import pytest

from conftest import ROOT
from fem_ribbon.exact import elastica_cantilever
from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run

QUIET = {"picture": False, "xdmf": False}
QUANTITIES = ("P_over_PE", "Delta_over_L", "deflection_over_L")


def _elastica(**over):
    d = tomllib.loads((ROOT / "demos/elastica/elastica.toml").read_text())
    d["output"] = dict(d["output"], **QUIET)
    for k, v in over.items():
        d[k] = dict(d.get(k, {}), **v) if isinstance(v, dict) else v
    return d


def _path_error(n, degree, model="planar"):
    """max relative error along the demo's path against the pinned closed form."""
    sim = run(scene_from_dict(_elastica(model=model, mesh={"elements": n, "degree": degree})))
    obs = sim.summary["observables"]
    assert sim.summary["converged"]
    return max(abs(s[q] / s[q + "_exact"] - 1.0) for s in obs for q in QUANTITIES), sim


def test_pinned_elastica_converges_at_a_fitted_rate():
    """Degree 2: the error along the whole path (to alpha > 150 degrees) falls like h^r."""
    n = np.array([8, 16, 32])
    err = np.array([_path_error(int(k), 2)[0] for k in n])
    rate = -np.polyfit(np.log(n), np.log(err), 1)[0]
    assert rate > 3.5, (err, rate)  # the rod's degree-2 rate, 2k, less a margin
    assert err[-1] < 1e-6, err


def test_elastica_demo_planar_is_the_closed_form_and_the_ribbon():
    """The demo itself (Wunderlich, 32 elements of degree 3) run with model = "planar": a
    ribbon scene without [rod] gets B = D W, and the summary is that of every model."""
    err, sim = _path_error(32, 3)
    assert err < 1e-7, err
    s = sim.summary
    assert s["model"]["used"] == s["model"]["requested"] == "planar"
    assert s["energy_normalization"] == "2E/B1"
    assert sim.formulation.stiffness * sim.formulation.scales.stiffness == pytest.approx(0.02)
    wund = run(scene_from_dict(_elastica(mesh={"elements": 16}))).summary
    # the ribbon at 16 elements is within its own discretisation error (test_elastica: 1e-4)
    assert abs(s["energy"] / wund["energy"] - 1.0) < 1e-5
    last = s["observables"][-1]
    assert last["alpha_deg"] > 150.0
    # results in 3D: the centre-line in the plane (x, z), d1 = e_y
    v = sim.sampler.at(np.linspace(0.0, 1.0, 9), names=("x", "q", "R", "M"))
    assert np.max(np.abs(v["x"][:, 1])) == 0.0 and np.allclose(v["d1"], [0.0, 1.0, 0.0])
    assert np.allclose(np.linalg.norm(v["d3"], axis=1), 1.0)
    sim.fields.update()  # the XDMF fields (compiled from the embedded UFL)
    x = sim.fields.functions["x"].x.array.reshape(-1, 3)
    assert np.max(np.abs(x[:, 1])) == 0.0 and np.max(np.abs(x[:, 2])) > 0.3


LOAD = 8.0  # P L^2 / B: the cantilever's tip turns by about 80 degrees


def _cantilever(model, n, degree=3, moment=0.0, rod=True):
    L, B = 0.2, 3e-6
    d = {"model": model, "ribbon": {"length": L, "width": 0.01, "bending_modulus": B / 0.01},
         "end": {"type": "free", "moment": [0.0, moment * B / L, 0.0]},
         "load": {"steps": 4, "ramp": [{"parameter": "end.force", "start": [0, 0, 0],
                                        "stop": [0, 0, LOAD * B / L**2]}]},
         "mesh": {"elements": n, "degree": degree},
         "output": dict(QUIET, observables=["energy", "end_position", "end_rotation",
                                            "end_force", "end_moment"])}
    if rod:
        d["rod"] = {"bending_stiffness": [B, B], "twisting_stiffness": B}
    return d, L, B


@pytest.mark.parametrize("rod", [True, False])
def test_cantilever_under_an_end_force_is_the_elastica(rod):
    d, L, B = _cantilever("planar", 16, rod=rod)
    s = run(scene_from_dict(d)).summary
    last, ref = s["observables"][-1], elastica_cantilever(LOAD)
    tip = np.array(last["end_position"]) / L
    errors = {"tip_x": abs(tip[0] - ref["tip_x_over_L"]), "tip_z": abs(tip[2] - ref["tip_z_over_L"]),
              "angle": abs(last["end_rotation_angle"] - ref["tip_angle"]),
              "energy": abs(last["energy"] * L / B / ref["energy_normalized"] - 1.0)}
    assert s["converged"] and max(errors.values()) < 1e-7, errors
    assert tip[1] == 0.0


def test_planar_and_rod_agree_to_discretisation_error():
    """A cantilever under an end force and a dead moment about e_y (which the planar model
    takes as the conservative −m theta): the rod's and the planar solution differ by less
    than their distance to the finest planar solution's, which falls as h refines."""
    def tip(model, n):
        d, L, B = _cantilever(model, n, degree=2, moment=-1.5)
        last = run(scene_from_dict(d)).summary["observables"][-1]
        return np.array(last["end_position"] + [last["energy"]]) / [L, L, L, B / L]
    fine = tip("planar", 64)
    for n in (8, 16):
        p, r = tip("planar", n), tip("rod", n)
        assert np.max(np.abs(p - r)) < 4.0 * np.max(np.abs(r - fine)), (n, p, r, fine)
    assert np.max(np.abs(tip("rod", 16) - fine)) < np.max(np.abs(tip("rod", 8) - fine)) / 8


def test_auto_picks_planar_without_stability_and_wunderlich_with_it():
    auto = scene_from_dict(_elastica(model="auto"))
    assert auto.model == auto.model_choice.used == "planar"
    assert "planar" in auto.model_choice.reason and "stability" in auto.model_choice.reason
    assert auto.rod.bending_stiffness[0] == pytest.approx(0.02)
    # a resolved scene reads back to itself
    assert scene_from_dict(copy.deepcopy(auto.as_dict())).as_dict() == auto.as_dict()
    stab = scene_from_dict(_elastica(model="auto", output=dict(QUIET, stability=True)))
    assert stab.model == "wunderlich" and "stability" in stab.model_choice.reason


def test_auto_takes_the_rod_for_a_straight_start_that_must_buckle():
    """An unperturbed straight column under end shortening stays an equilibrium of its whole
    path: auto gives it the 3D rod, whose symmetry-breaking step buckles it (the planar model
    has none), and the buckled path is the perturbed planar one."""
    d = _elastica(model="auto", mesh={"elements": 32, "degree": 2})
    d["initial"] = {}
    straight = scene_from_dict(d)
    assert straight.model == "rod" and "symmetry-breaking" in straight.model_choice.reason
    sim = run(straight)
    assert sim.summary["converged"]
    bent = run(scene_from_dict(_elastica(model="planar", mesh={"elements": 32, "degree": 2})))
    e_rod, e_planar = (s.summary["observables"][-1]["energy"] for s in (sim, bent))
    # the two discretisations differ by their errors at 32 P2 elements (the rod's is ~1e-4 at
    # the path's end, past the pins' meeting); a branch other than the first mode is O(1) away
    assert e_rod == pytest.approx(e_planar, rel=1e-3)


@pytest.mark.parametrize("over, key", [
    ({"end": {"type": "pinned", "pin_axis": [0.0, 0.0, 1.0]}}, "end.pin_axis"),
    ({"initial": {"perturbation": 0.05, "perturbation_axis": [1.0, 0.0, 0.0]}},
     "initial.perturbation_axis"),
    ({"output": dict(QUIET, stability=True)}, "output.stability"),
    ({"load": {"steps": 2, "ramp": [{"parameter": "end.displacement", "start": [0, 0, 0],
                                     "stop": [-0.5, 0.1, 0]}]}}, "load.ramp"),
    ({"rod": {"natural_strains": [1.0, 0.0, 0.5]}}, "rod.natural_strains"),
])
def test_planar_refuses_a_scene_that_leaves_the_plane(over, key):
    with pytest.raises(SceneError, match=key.replace(".", r"\.")):
        scene_from_dict(_elastica(model="planar", **over))


def test_planar_failure_from_a_symmetric_straight_start_says_what_leaves_it():
    """model = "planar" on the unperturbed compressed column: the first step fails (an
    inextensible straight column cannot shorten without bending: Newton's matrix is singular
    there) and the message names initial.perturbation and the models that break the symmetry."""
    from fem_ribbon.solver import SolveFailure
    d = _elastica(model="planar", mesh={"elements": 8, "degree": 2})
    d["initial"] = {}
    with pytest.raises(SolveFailure, match=r"initial\.perturbation.*model = 'rod'"):
        run(scene_from_dict(d))
