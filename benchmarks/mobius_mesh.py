"""Möbius band at W/L = 1/30 on several meshes: is U mesh-converged?  (It is not yet.)

Measured: the interpolated start of a finer mesh does not relax.  Its residual sits in the
strain-penalty term next to the flat point, where the coarse frame turns inside an element;
see benchmarks/mobius_penalty.py for how much of U that rotation is.

The first mesh starts from the Ritz band, each finer one from the previous result
(interpolated), and each is relaxed (demos/mobius/mobius.toml, no width steps).  Printed and written to benchmarks/results/mobius_mesh.json: U = 2E/(DW), Tw, Lk,
max |eta' W|, the unresolved rotation, relaxation steps and wall time; a rate is fitted only
if the differences of U shrink.

    .venv/bin/python benchmarks/mobius_mesh.py [N1,N2,...]
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

from common import write_results
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure

ROOT = Path(__file__).resolve().parents[1]
meshes = [int(n) for n in (sys.argv[1] if len(sys.argv) > 1 else "32,64,128").split(",")]


def refine_from(coarse):
    """Start a finer mesh from a coarser result; s is recomputed from the interpolated eta."""
    def start(fm):
        fm.interpolate_from(coarse)
        fm.project_slope()
    return start


rows, previous = [], None
for n in meshes:
    scene = load_scene(ROOT / "demos" / "mobius" / "mobius.toml",
                       [f"mesh.elements={n}", "load.steps=1", "load.max_retries=0",
                        "load.relax=false", "output.stability=false"])
    t0 = time.perf_counter()
    start = None if previous is None else refine_from(previous)
    try:
        sim = run(scene, None, report=lambda *a: None, initial=start)
    except SolveFailure as failure:
        sim = failure.simulation
    relax = sim.summary.get("start", {}).get("relaxation", {})
    row = {"elements": n, "degree": scene.data["mesh"]["degree"],
           "relaxed": bool(relax.get("converged")), "relaxation_steps": relax.get("steps"),
           "wall_time_s": time.perf_counter() - t0}
    if row["relaxed"]:
        first = sim.summary["observables"][0]
        row.update({k: first[k] for k in ("energy_normalized", "twist", "writhe",
                                          "linking_number", "max_abs_eta_prime_w",
                                          "unresolved_rotation", "symmetry_misfit")})
    else:
        row["message"] = relax.get("message")
    rows.append(row)
    previous = sim.formulation if row["relaxed"] else previous
    print(json.dumps(row), flush=True)

U = [r.get("energy_normalized") for r in rows]
fit = None
if all(u is not None for u in U) and len(U) >= 3:
    d = np.abs(np.diff(U))
    if np.all(d[1:] < d[:-1]):
        h = 1.0 / np.array(meshes[1:], float)
        fit = float(np.polyfit(np.log(h), np.log(d), 1)[0])
print("U:", U, "| fitted rate of successive differences:", fit if fit is not None else
      "none (the differences do not shrink)")
write_results(ROOT / "benchmarks" / "results" / "mobius_mesh.json",
              {"width_over_length": 1 / 30, "rows": rows, "rate": fit})
