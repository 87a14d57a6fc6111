"""The overcurved narrow annulus's stable branch from the flat ring (Omega = 1) to the
stress-free triple ring (Omega = 3), Sadowsky's limit on the generatrix angle (issue #12).

Start: the cone covered three times (fem_ribbon.overcurved.covered_cone_strains) at Omega = 2.5,
a saddle; left along its unstable modes (relaxation.escape_saddle, with the strain penalty that
charges frame turns inside elements: without it the descent ends on a state whose quaternion
passes near 0 in an element, E = 0 and not closed in fact).  The minimum found is continued
(arclength in kappa_g, segment by segment so that every segment's end is a recorded shape) down
to Omega -> 1 and up to Omega -> 3, on 48 and 96 elements.
benchmarks/results/annulus_overcurved.md (section 5) says what it shows.
    PYTHONPATH=$PWD:$PWD/benchmarks /work/main/.venv/bin/python benchmarks/annulus_overcurved_far.py [48 96]
`... annulus_overcurved_far.py flat`: section 4's branches A and B from the flat side, with and
without the strain penalty (where they stop, and min |q|² between nodes along them).
"""
import sys
import time
from pathlib import Path

import numpy as np

from common import write_results
from fem_ribbon import logs
from fem_ribbon.observables import linking
from fem_ribbon.overcurved import (covered_cone_strains, first_order, lobe_count,
                                   projected_turns, set_first_order_state)
from fem_ribbon.relaxation import escape_saddle
from fem_ribbon.scene import read_scene_file, scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure
from fem_ribbon.stability import constrained_hessian_modes, stability_record
from fem_ribbon.starts import capture_state, from_state

HERE = Path(__file__).resolve().parent
SCENE = HERE.parent / "demos" / "annulus" / "annulus_overcurved.toml"
PENALTY = 10.0  # mesh.strain_penalty of every run here
START = 2.5
DOWN = (2.4, 2.3, 2.2, 2.1, 2.0, 1.9, 1.6, 1.3, 1.1, 1.02)
UP = (2.6, 2.7, 2.8, 2.95, 2.99)


def scene(omega, elements, stop=None):
    """The scene at overcurvature omega (kappa_g = 2 pi omega / L); with `stop`, an arclength
    ramp of kappa_g to overcurvature stop."""
    d = read_scene_file(SCENE)
    L = d["ribbon"]["length"]
    d["ribbon"]["geodesic_curvature"] = 2 * np.pi * omega / L
    d["mesh"].update(elements=elements, strain_penalty=PENALTY)
    if stop is None:
        d.pop("load"), d.pop("continuation")
        d["output"]["stability"] = False  # escaped by hand below
    else:
        d["load"]["ramp"][0].update(start=2 * np.pi * omega / L, stop=2 * np.pi * stop / L)
        d["continuation"].update(ds=0.01, ds_max=0.05, max_points=40)
    return d, L


def strand_distance(sim, L, stations=1200):
    """Closest approach of the centre-line to itself away from neighbours (|S - S'| > L/8) [m],
    and the share of that separation along the surface normal d2 at the first point (1: strips
    stacked, 0: the gap lies in the strip's plane, so strips closer than W cut each other)."""
    v = sim.sampler.at(np.linspace(0.0, L, stations, endpoint=False), names=("x", "q"))
    x = v["x"]
    D = np.linalg.norm(x[:, None] - x[None], axis=2)
    i = np.arange(stations)
    gap = np.abs(i[:, None] - i[None])
    D[np.minimum(gap, stations - gap) <= stations // 8] = np.inf
    a, b = np.unravel_index(np.argmin(D), D.shape)
    r = x[b] - x[a]
    return float(D[a, b]), float(abs(r @ v["d2"][a]) / np.linalg.norm(r))


def shape(sim, L, omega):
    """What a state is: energy, lowest eigenvalues, lobes, projected turns, Lk, samples of x."""
    S = np.linspace(0.0, L, 241)
    v = sim.sampler.at(S, names=("x", "q", "theta", "mu"))
    x = v["x"].copy()
    x[-1] = x[0]
    ev = constrained_hessian_modes(sim.solver, 8)[0]
    lk = linking(sim.sampler, 481)
    n, amps = lobe_count(x[:-1])
    dist, normal_share = strand_distance(sim, L)
    return {"Omega": omega, "alpha": 2 * np.pi * (1 - omega), "energy": sim.sampler.energy(),
            "negative": stability_record(ev)["negative"], "lowest_eigenvalues": ev.tolist(),
            "lobes": n, "height_fourier": [float(a) for a in amps],
            "projected_turns": projected_turns(x), "linking_number": lk.get("linking_number"),
            "min_quaternion_norm": sim.sampler.min_quaternion_norm(),
            "strand_distance": dist, "strand_gap_normal_share": normal_share,
            "writhe": lk["writhe"], "mu_sign_changes": int(np.count_nonzero(
                np.diff(np.sign(v["mu"][:-1, 0])))), "x": x[::2].round(6).tolist()}


def escaped_start(elements):
    """The triple cone at START, left along its unstable modes: (state, records)."""
    d, L = scene(START, elements)
    kg = d["ribbon"]["geodesic_curvature"]
    d["initial"] = {"shape": "helix", "helix_strains": list(covered_cone_strains(3, kg, L))}
    sim = run(scene_from_dict(d), None)
    cone = {"energy": sim.sampler.energy(),
            "lowest_eigenvalues": constrained_hessian_modes(sim.solver, 8)[0].tolist()}
    escapes = []
    for _ in range(4):
        ev, _, modes = constrained_hessian_modes(sim.solver, 8, vectors=True)
        if stability_record(ev)["negative"] == 0:
            break
        escapes.append(escape_saddle(sim.formulation, sim.solver, sim.sampler.potential,
                                     modes[:, 0], eigenvalue=float(ev[0])))
    return capture_state(sim.formulation), {"triple_cone": cone, "escapes": escapes,
                                            "minimum": shape(sim, L, START)}


def segment(state, omega, stop, elements):
    """Arclength from `state` at omega towards stop: (state at the last point, points, end)."""
    d, L = scene(omega, elements, stop)
    sim = run(scene_from_dict(d), None, initial=from_state(state))
    pts = [{"Omega": omega + st.t * (stop - omega), "energy": st.observables["energy"],
            "negative": st.observables["negative"],
            "lowest": st.observables["lowest_eigenvalues"][0]} for st in sim.steps]
    c = sim.summary["continuation"]
    end = shape(sim, L, pts[-1]["Omega"])
    end["stop_reason"] = c["branches"][0]["stop_reason"]
    end["specials"] = [{k: sp[k] for k in ("kind", "parameter")} for sp in c["specials"]]
    return capture_state(sim.formulation), pts, end


def follow(state, targets, elements):
    """Segments through the targets in turn, each from the last one's end; stops at a failure."""
    points, ends, omega = [], [], START
    for stop in targets:
        t0 = time.time()
        try:
            state, pts, end = segment(state, omega, stop, elements)
        except Exception as err:  # a failed segment ends the branch: record why
            ends.append({"Omega_from": omega, "target": stop, "failure": str(err)})
            print(f"{elements} el.: {omega} -> {stop} failed: {err}", flush=True)
            break
        end["seconds"] = time.time() - t0
        points += pts
        ends.append(end)
        omega = end["Omega"]
        print(f"{elements} el.: Omega {omega:.4f} E {end['energy']:.6g} negative "
              f"{end['negative']} lobes {end['lobes']} turns {end['projected_turns']:.2f} "
              f"Lk {end['linking_number']} gap {end['strand_distance']:.4f} m "
              f"({end['seconds']:.0f} s)", flush=True)
    return points, ends


def flat_side(penalty, leave, elements=48, a=1.0, stop=1.6):
    """The branches from the flat side (results section 4's runs) with mesh.strain_penalty =
    penalty: the a = 1 first-order ring solved at alpha = −C a² (leave: with the saddle left,
    i.e. branch B; else A), then arclength towards overcurvature stop.  Points, min |q|² between
    nodes along the way, and where it stopped."""
    d, L = scene(1.0, elements, stop)
    d["mesh"]["strain_penalty"] = penalty
    d["output"]["observables"] = ["energy", "linking", "unresolved_rotation"]
    d["continuation"]["max_points"] = 80
    alpha = -first_order(2, amplitude=a)["C"] * a ** 2
    kg = (2 * np.pi - alpha) / L
    d["ribbon"]["geodesic_curvature"] = kg
    d["load"]["ramp"][0]["start"] = kg
    start = lambda fm: set_first_order_state(fm, 2, a) and {}
    if leave:
        one = dict(d, output=dict(d["output"], stability=True))
        one.pop("load"), one.pop("continuation")
        start = from_state(capture_state(run(scene_from_dict(one), None,
                                             initial=start).formulation))
    failure = None
    try:
        sim = run(scene_from_dict(d), None, initial=start)
    except SolveFailure as err:
        sim, failure = err.simulation, str(err)
    om = lambda t: (kg + t * (2 * np.pi * stop / L - kg)) * L / (2 * np.pi)
    return {"penalty": penalty, "branch": "B" if leave else "A", "failure": failure,
            "points": [{"Omega": om(st.t), "energy": st.observables["energy"],
                        "negative": st.observables["negative"],
                        "min_quaternion_norm": st.observables["min_quaternion_norm"]}
                       for st in sim.steps]}


def main(meshes):
    logs.quiet()
    out = {}
    for n in meshes:
        state, rec = escaped_start(n)
        print(f"{n} el.: start {rec['minimum']['energy']:.6g} J, negative "
              f"{rec['minimum']['negative']}", flush=True)
        rec["down"] = dict(zip(("points", "ends"), follow(state, DOWN, n)))
        rec["up"] = dict(zip(("points", "ends"), follow(state, UP, n)))
        out[str(n)] = rec
        write_results(HERE / "results" / f"annulus_overcurved_far_{n}.json", rec)
    return out


if __name__ == "__main__":
    if sys.argv[1:] == ["flat"]:
        logs.quiet()
        rows = [flat_side(p, leave) for leave in (False, True) for p in (0.0, PENALTY)]
        for r in rows:
            print(r["branch"], r["penalty"], r["points"][-1], r["failure"])
        write_results(HERE / "results" / "annulus_overcurved_far_flat_side.json", rows)
    else:
        main([int(a) for a in sys.argv[1:]] or [48, 96])
