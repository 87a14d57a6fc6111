"""Möbius band at W/L = 1/30 on several meshes: is U mesh-converged?  (It is not yet.)

The first mesh is relaxed from the Ritz start (demos/mobius/mobius.toml, no width steps).
Each finer mesh starts from the previous result: every field interpolated, then the strains
re-set to those of the interpolated frame and s to artanh(eta' W / 2) at the new collocation
points.  It is then relaxed from a stiff viscosity (nu = 1e8: the start is far from the finer
mesh's equilibrium next to the flat point, where the coarse frame turns inside an element).

Printed and written to benchmarks/results/mobius_mesh.json, one row per mesh: U = 2E/(DW),
Tw, Lk, max |eta' W|, the unresolved rotation, relaxation steps, wall time, and whether the
state is an equilibrium.  A state that is not one is kept in the record with its message, as
a measurement of how far the relaxation got, never as a result.  A rate is fitted only if
three or more meshes reached an equilibrium and the differences of U shrink.

    .venv/bin/python benchmarks/mobius_mesh.py [N1,N2,...]
"""
import json
import sys
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from common import MOBIUS_QUICK, MOBIUS_SCENE, band_state, relaxed_mobius, write_results
from fem_ribbon.formulation import Formulation
from fem_ribbon.observables import Sampler
from fem_ribbon.relaxation import relax
from fem_ribbon.scene import load_scene
from fem_ribbon.solver import NonlinearSolver

ROOT = Path(__file__).resolve().parents[1]
meshes = [int(n) for n in (sys.argv[1] if len(sys.argv) > 1 else "64,128").split(",")]


def record(n, fm, solver, sampler, converged, steps, message, t0):
    return {"elements": n, "degree": fm.degree, "equilibrium": bool(converged),
            "relaxation_steps": steps, "message": message, **band_state(fm, solver, sampler),
            "wall_time_s": time.perf_counter() - t0}


rows, previous = [], None
for n in meshes:
    t0 = time.perf_counter()
    if previous is None:
        sim = relaxed_mobius([f"mesh.elements={n}"])
        r = sim.summary["start"]["relaxation"]
        fm, solver, sampler = sim.formulation, sim.solver, sim.sampler
        row = record(n, fm, solver, sampler, r["converged"], r["steps"], r["message"], t0)
    else:
        scene = load_scene(MOBIUS_SCENE, MOBIUS_QUICK + [f"mesh.elements={n}"])
        fm = Formulation(scene, MPI.COMM_WORLD)
        fm.interpolate_from(previous)
        fm.project_strains()
        fm.project_slope()
        solver = NonlinearSolver(fm, f"mesh{n}_", scene.data["solver"]["options"])
        sampler = Sampler(fm)
        r = relax(fm, solver, sampler.energy, nu_start=1e8, max_steps=1000, report=lambda *a: None)
        row = record(n, fm, solver, sampler, r.converged, r.steps, r.message, t0)
    rows.append(row)
    print(json.dumps(row), flush=True)
    if not row["equilibrium"]:
        break  # a finer mesh would start from a state that is not an equilibrium
    previous = fm

U = [r["energy_normalized"] for r in rows if r["equilibrium"]]
fit = None
if len(U) >= 3:
    d = np.abs(np.diff(U))
    if np.all(d[1:] < d[:-1]):
        h = 1.0 / np.array(meshes[1:len(U)], float)
        fit = float(np.polyfit(np.log(h), np.log(d), 1)[0])
print("U at equilibria:", U, "| fitted rate of successive differences:",
      fit if fit is not None else f"none ({len(U)} equilibria; a rate needs 3 with shrinking differences)")
write_results(ROOT / "benchmarks" / "results" / "mobius_mesh.json",
              {"width_over_length": 1 / 30, "rows": rows, "rate": fit})
