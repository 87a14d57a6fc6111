"""Held ends that slide along a lab axis (end.slide_axis): Euler buckling under a dead end load.

A pinned–pinned strip (pins about e_y, as tests/hard_cases/flat_pinned_compression_wunderlich)
whose end slides along e_x under a dead compressive force P: below P_E = π² B / L² it stays
straight; above, it is the buckled pinned elastica of fem_ribbon.exact.elastica_pinned, whose
end rotation alpha gives P/P_E (inverted here by brentq).
"""
import re

import numpy as np
import pytest
from scipy.optimize import brentq

from fem_ribbon import exact
from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run

L, W = 1.0, 0.02
STIFFNESS = {"wunderlich": 1.0 * W, "rod": 1.0}  # D W with D = 1, or B1
EPS = np.finfo(float).eps


def column(model, P, perturbation=0.0, displacement=(0.0, 0.0, 0.0), steps=None):
    """The pinned–pinned column, its end sliding along e_x under the dead force −P e_x
    (ramped from 0 in `steps` steps if given)."""
    force = [-P, 0.0, 0.0]
    d = {"model": model, "ribbon": {"length": L, "width": W, "bending_modulus": 1.0},
         "rod": {"bending_stiffness": [1.0, 1.0], "twisting_stiffness": 0.7},
         "start": {"type": "pinned", "pin_axis": [0.0, 1.0, 0.0]},
         "end": {"type": "pinned", "pin_axis": [0.0, 1.0, 0.0], "slide_axis": [1.0, 0.0, 0.0],
                 "force": force, "displacement": list(displacement)},
         "mesh": {"elements": 32, "degree": 3},
         "initial": {"perturbation": perturbation, "perturbation_axis": [0.0, 1.0, 0.0]},
         "output": {"xdmf": False, "picture": False,
                    "observables": ["energy", "end_force", "end_position", "midspan_deflection",
                                    "elastica"]}}
    if steps:
        d["load"] = {"steps": steps, "ramp": [{"parameter": "end.force", "start": [0.0, 0.0, 0.0],
                                               "stop": force}]}
    return scene_from_dict(d)


def euler_load(model):
    """P_E = π² B / L² [N]."""
    return np.pi**2 * STIFFNESS[model] / L**2


def alpha_of_load(ratio):
    """The end rotation of the first buckled mode at P/P_E = ratio > 1 (brentq)."""
    return brentq(lambda a: exact.elastica_pinned(a)["P_over_PE"] - ratio, 1e-6, np.pi - 1e-9,
                  xtol=4 * EPS, rtol=4 * EPS)


@pytest.mark.parametrize("offset", [0.0, 0.1])
def test_column_below_the_euler_load_stays_straight_and_keeps_its_length(offset):
    """P = 0.8 P_E ramped in 2 steps from a bent start: the straight strut at every step; its
    end slides so that it keeps its length L, the held components stay prescribed (an end
    lifted by `offset` along e_z gives the tilted strut, end at x = √(L² − offset²))."""
    P = 0.8 * euler_load("wunderlich")
    sim = run(column("wunderlich", P, perturbation=0.3, displacement=(0.0, 0.0, offset), steps=2),
              None)
    assert sim.summary["converged"]
    atol = 1e-10  # the solver's snes_atol in units of B/L² (fem_ribbon.solver)
    for row in sim.summary["observables"]:
        x_end = np.array(row["end_position"])
        assert abs(x_end[0] - np.sqrt(L**2 - offset**2)) < 1e2 * EPS * L, x_end
        assert abs(x_end[1]) < 1e2 * EPS * L and abs(x_end[2] - offset) < 1e2 * EPS * L, x_end
        assert row["midspan_deflection"] < 4.0 * np.sqrt(atol) * L
        # the axial reaction is the applied load: the x-component of R balances it
        P_step = row["t"] * P
        assert abs(-row["start_force"][0] - P_step) < 1e-9 * P


@pytest.mark.parametrize("model", ["wunderlich", "rod"])
@pytest.mark.parametrize("ratio", [1.5, 2.5])
def test_column_above_the_euler_load_is_the_buckled_pinned_elastica(model, ratio):
    """P/P_E = 1.5 and 2.5 from the first mode's cos perturbation, of amplitude the expected
    end rotation alpha (at 2.5, Newton does not find the elastica from 0.6 alpha): the pinned
    elastica whose end rotation alpha gives that P/P_E, with its end shortening and midspan
    deflection, to 1e-6."""
    P = ratio * euler_load(model)
    alpha = alpha_of_load(ratio)
    ref = exact.elastica_pinned(alpha)
    sim = run(column(model, P, perturbation=alpha), None)
    row = sim.summary["observables"][-1]
    errors = {
        "alpha": abs(np.radians(row["alpha_deg"]) - alpha) / alpha,
        "P/P_E": abs(row["P_over_PE"] - ratio) / ratio,  # the axial reaction at the start
        "Delta/L": abs(row["Delta_over_L"] - ref["Delta_over_L"]) / ref["Delta_over_L"],
        "deflection/L": (abs(row["deflection_over_L"] - ref["deflection_over_L"])
                         / ref["deflection_over_L"]),
        # and P_E of the closed form at the computed end rotation
        "P_exact(alpha)": abs(row["P_over_PE_exact"] - ratio) / ratio,
    }
    assert max(errors.values()) < 1e-6, errors
    x_end = row["end_position"]
    assert abs(x_end[1]) < 1e2 * EPS * L and abs(x_end[2]) < 1e2 * EPS * L, x_end


# -- validation, before any solve --------------------------------------------------------------

PINNED = {"model": "wunderlich", "ribbon": {"length": 1.0, "width": 0.02},
          "start": {"type": "pinned"}, "end": {"type": "pinned", "slide_axis": [1.0, 0.0, 0.0]}}


def _with_end(**end):
    return dict(PINNED, end={**PINNED["end"], **end})


@pytest.mark.parametrize("scene, key, phrase", [
    (_with_end(slide_axis=[1.0, 1.0, 0.0]), "end.slide_axis", "lab axis"),
    (_with_end(slide_axis=[0.5, 0.0, 0.0]), "end.slide_axis", "lab axis"),
    (_with_end(type="free", slide_axis=[1.0, 0.0, 0.0]), "end.slide_axis", "only a held end"),
    (_with_end(force=[-1.0, 0.0, 0.1]), "end.force", "along the slide_axis"),
    (_with_end(slide_axis=[0.0, 0.0, 0.0], force=[-1.0, 0.0, 0.0]), "end.force",
     "takes its reaction"),
    (_with_end(moment=[0.0, 1.0, 0.0]), "end.moment", "takes its reaction"),
    (_with_end(displacement=[-0.1, 0.0, 0.0]), "end.displacement", "free, not prescribed"),
    (dict(PINNED, start={"type": "pinned", "slide_axis": [-1.0, 0.0, 0.0]}), "end.slide_axis",
     "rigid translation"),
    ({"model": "rod", "start": {"type": "clamped", "slide_axis": [0.0, 0.0, 1.0]},
      "end": {"type": "free"}}, "start.slide_axis", "rigid translation"),
    ({"model": "rod", "start": {"type": "clamped", "slide_axis": [1.0, 0.0, 0.0]},
      "closure": {"closed": True}}, "start.slide_axis", "closure.closed"),
    (dict(PINNED, load={"ramp": [{"parameter": "end.force", "start": [0, 0, 0],
                                  "stop": [-1.0, 0.2, 0.0]}]}), "load.ramp[0].stop",
     "along the slide_axis"),
    (dict(PINNED, end={"type": "pinned"}, load={"ramp": [{"parameter": "end.force",
                                                         "start": [0, 0, 0], "stop": [-1, 0, 0]}]}),
     "load.ramp[0].parameter", "slide"),
    (dict(PINNED, load={"ramp": [{"parameter": "end.displacement", "start": [0, 0, 0],
                                  "stop": [-0.2, 0.0, 0.0]}]}), "load.ramp[0].stop",
     "free, not prescribed"),
    # the free component does not count in the reach, the other ones do
    (_with_end(displacement=[0.0, 0.0, 1.5]), "end.displacement", "reaches at most L"),
])
def test_bad_sliding_ends_are_refused_naming_the_key(scene, key, phrase):
    with pytest.raises(SceneError, match=rf"'{re.escape(key)}'.*{phrase}"):
        scene_from_dict(scene)


def test_good_sliding_ends_are_accepted():
    s = scene_from_dict(_with_end(slide_axis=[-1.0, 0.0, 0.0], force=[3.0, 0.0, 0.0],
                                  displacement=[0.0, 0.0, 0.9]))
    # that end lifted by 0.9 L puts the ends √(1 + 0.81) L apart as prescribed: the slide
    # along e_x brings them within L
    assert s.end.slide_index == 0 and s.start.slide_index is None
    scene_from_dict(_with_end(slide_axis=[0.0, 0.0, 1.0], displacement=[-0.5, 0.0, 0.0]))
    # a ramped force along the slide axis, and ends sliding along different axes
    scene_from_dict(dict(PINNED, start={"type": "pinned", "slide_axis": [0.0, 0.0, 1.0]},
                         load={"ramp": [{"parameter": "end.force", "start": [0, 0, 0],
                                         "stop": [-2.0, 0.0, 0.0]}]}))


@pytest.mark.parametrize("ratio, negative", [(0.5, 0), (0.99, 0), (1.01, 1), (4.5, 3)])
def test_straight_rod_column_loses_stability_at_the_euler_load(ratio, negative):
    """The straight rod column under P = ratio P_E (its end sliding: force control): the
    constrained Hessian has one negative eigenvalue per in-plane mode n with n² P_E < P, and
    one per out-of-plane mode below P (the pins hold the rotation about e_z, so out of plane
    the column is clamped: first mode at 4 P_E, B2 = B1): none below P_E, one just above, three
    at 4.5 P_E."""
    from mpi4py import MPI
    from fem_ribbon.formulation import Formulation
    from fem_ribbon.solver import NonlinearSolver
    from fem_ribbon.stability import constrained_hessian_eigenvalues
    if MPI.COMM_WORLD.size > 1:
        pytest.skip("dense check is serial")
    fm = Formulation(column("rod", ratio * euler_load("rod")), MPI.COMM_WORLD)
    fm.set_reference_state()
    solver = NonlinearSolver(fm)
    ok, *_ = solver.solve()  # Newton alone: the straight equilibrium, stable or not
    assert ok
    ev = constrained_hessian_eigenvalues(solver)
    tol = 1e-6 * np.abs(ev).max()
    assert int(np.sum(ev < -tol)) == negative and not np.any(np.abs(ev) <= tol), ev
