"""Equilibria of general ribbons (kappa_g(S), w±(S) tables) solved from rest, against closed
forms and the reference curve, and the solver's cut-back at the edge of the model's domain."""

import numpy as np

from fem_ribbon import profile
from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure

L, D = 1.0, 1.0
QUIET_OUT = {"xdmf": False, "picture": False, "observables": ["energy", "end_force"]}


def _zigzag(ramp):
    """kappa_g = +6, -6, +6 /m joined by linear ramps of length 2 ramp; width W/2 -> W -> W/2."""
    k, W = 6.0, 0.06
    kg = [[0.0, k], [0.25 - ramp, k], [0.25 + ramp, -k], [0.75 - ramp, -k], [0.75 + ramp, k],
          [1.0, k]]
    w = [[0.0, W / 2], [0.5, W], [1.0, W / 2]]
    return {"model": "wunderlich", "ribbon": {"length": L, "width": W, "geodesic_curvature": kg,
                                              "edge_offset_plus": w, "edge_offset_minus": w},
            "start": {"type": "clamped"}, "end": {"type": "clamped"}, "output": dict(QUIET_OUT)}


def test_widening_strip_in_pure_bending_has_the_rod_energy_of_B_equal_D_W():
    """eta = 0 is the equilibrium of a symmetric strip under an end moment M about d1: omega1 =
    M / (D W(S)), E = (M²/2D) ∫ dS/W = (M²/2D) L ln(W1/W0)/(W1 − W0), the rod of B(S) = D W(S)."""
    W0, W1, M = 0.05, 0.1, 0.3
    w = [[0.0, W0 / 2], [L, W1 / 2]]
    d = {"model": "wunderlich", "ribbon": {"length": L, "width": W0, "bending_modulus": D,
                                           "edge_offset_plus": w, "edge_offset_minus": w},
         "start": {"type": "clamped"}, "end": {"type": "free"},
         "load": {"steps": 2, "ramp": [{"parameter": "end.moment", "start": [0, 0, 0],
                                        "stop": [0, M, 0]}]},
         "mesh": {"elements": 12, "degree": 2}, "output": dict(QUIET_OUT)}
    sim = run(scene_from_dict(d), None)
    exact = 0.5 * M**2 / D * L * np.log(W1 / W0) / (W1 - W0)
    E = sim.summary["energy"]
    print(f"energy {E!r}, closed form {exact!r}, relative {E / exact - 1:.3e}")
    assert abs(E / exact - 1.0) < 1e-6
    S = np.linspace(0.0, L, 7)[1:-1]
    a = sim.sampler.at(S)
    assert np.max(np.abs(a["eta"])) < 1e-10
    W = profile.values(w, S) * 2.0
    omega1 = a["omega"][0] if a["omega"].shape[0] == 3 else a["omega"][:, 0]
    assert np.max(np.abs(omega1 * D * W / M - 1.0)) < 1e-2  # DG_1 samples of M/(D W)


def test_zigzag_strip_held_at_both_ends_rests_in_its_reference_shape():
    """Clamped at both ends at the reference poses, no load: zero energy, and x converges to
    the integrated reference curve (fitted rate)."""
    errors, Ns = [], (8, 16, 32)
    for N in Ns:
        d = _zigzag(0.125)  # break points on the nodes of every mesh
        d["mesh"] = {"elements": N, "degree": 2}
        sim = run(scene_from_dict(d), None)
        assert sim.summary["converged"]
        assert abs(sim.summary["energy"]) < 1e3 * np.finfo(float).eps * D * 0.06 / L
        S = np.linspace(0.0, L, 201)
        x = sim.sampler.at(S, names=("x", "q"))["x"]
        x = x if x.shape[0] == 3 else x.T
        errors.append(np.max(np.abs(x - sim.formulation.reference.position(S))))
    rate = -np.polyfit(np.log(Ns), np.log(errors), 1)[0]
    print(f"max |x - X| {errors}, fitted rate {rate:.2f}")
    assert errors[-1] < 5e-5 * L and rate > 2.3


def test_sharp_zigzag_steps_are_cut_back_at_the_domain_never_nan():
    """A zig-zag with sharp ramps (W² |kappa_g'| ~ 0.7) lifted at its free end from rest:
    Newton steps that would leave the domain (striction line at an edge, discriminant, NaN)
    get an infinite residual and are cut back; the run either converges inside the domain or
    fails with a message that names the striction limit: no NaN state is ever accepted."""
    d = _zigzag(1.0 / 32.0)
    d["end"] = {"type": "free"}
    d["mesh"] = {"elements": 16, "degree": 2}
    d["load"] = {"steps": 1, "max_retries": 1,
                 "ramp": [{"parameter": "end.force", "start": [0, 0, 0], "stop": [0.1, 0, 0.1]}]}
    d["solver"] = {"options": {"snes_max_it": 15}}
    try:
        sim = run(scene_from_dict(d), None)
        failure = None
    except SolveFailure as err:
        failure, sim = err, err.simulation
    print("domain violations", sim.solver.domain_violations, "failure", failure)
    assert sim.solver.domain_violations > 0  # the cut-back happened
    assert np.all(np.isfinite(sim.formulation.u.x.array))
    if failure is None:
        assert sim.solver.domain_margin() > 0.0
    else:
        assert "striction line would reach an edge or a generatrix miss one" in str(failure)
