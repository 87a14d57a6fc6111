"""Möbius band at W/L = 1/30: mesh convergence of U and Tw, with the fitted rate.

About 5 minutes.  Every mesh (degree 2) is relaxed from the Ritz start of demos/mobius/mobius.toml
on its own, with no width steps.  The descent keeps the start's two-fold symmetry, with the
flat point on the vertex S = L/2; on meshes up to MAX_DENSE elements the constrained Hessian
is also computed and the band left along its unstable mode (a shift of half an element),
which gives the stable discrete band: both families must converge to the same U.

Printed and written to benchmarks/results/mobius_mesh.json: per mesh U = 2E/(DW), Tw, Wr,
Lk, max |eta' W|, min |q|² between nodes, the unresolved rotation, the relaxation steps, the
wall time, and for the stable band its U and lowest eigenvalue.  The rate p of U(N) − U∞
~ N^(−p) is fitted with np.polyfit on the log of successive differences; U∞ by Richardson
extrapolation from the two finest meshes with that p.

    .venv/bin/python benchmarks/mobius_mesh.py [N1,N2,...]
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

from common import band_state, relaxed_mobius, write_results
from fem_ribbon.observables import observe
from fem_ribbon.stability import constrained_hessian_eigenvalues, leave_saddles

ROOT = Path(__file__).resolve().parents[1]
meshes = [int(n) for n in (sys.argv[1] if len(sys.argv) > 1 else "32,64,128,256,512").split(",")]
MAX_DENSE = 128  # the dense Hessian check: a few thousand dofs


def stable_band(fm, solver, sampler):
    """Leave the symmetric saddle along its unstable mode; U and lowest eigenvalue after."""
    left, after = leave_saddles(solver, sampler.energy)
    if after is None:
        after = constrained_hessian_eigenvalues(solver)
    return {"saddle_lowest_eigenvalue": left[0]["eigenvalue"] if left else float(after[0]),
            "escaped": bool(left) and left[-1]["escaped"],
            "stable_energy_normalized": 2.0 * sampler.energy() / sampler.stiffness(),
            "stable_lowest_eigenvalue": float(after[0]),
            "stable_twist": observe(sampler, ["linking"], fm.scene)["twist"]}


rows = []
for n in meshes:
    t0 = time.perf_counter()
    sim = relaxed_mobius([f"mesh.elements={n}"])
    fm, solver, sampler = sim.formulation, sim.solver, sim.sampler
    r = sim.summary["start"]["relaxation"]
    obs = observe(sampler, ["linking"], fm.scene)
    row = {"elements": n, "degree": fm.degree, "equilibrium": bool(r["converged"]),
           "relaxation_steps": r["steps"], "message": r["message"],
           **band_state(fm, solver, sampler), "writhe": obs["writhe"],
           "min_quaternion_norm": sampler.min_quaternion_norm(),
           "wall_time_s": time.perf_counter() - t0}
    if r["converged"] and n <= MAX_DENSE:
        row.update(stable_band(fm, solver, sampler))
    rows.append(row)
    print(json.dumps(row), flush=True)

good = [r for r in rows if r["equilibrium"]]
fit = None
if len(good) >= 3:
    N = np.array([r["elements"] for r in good], float)
    d = np.abs(np.diff([r["energy_normalized"] for r in good]))
    rate = -np.polyfit(np.log(N[1:]), np.log(d), 1)[0]
    ratio = N[-1] / N[-2]
    U = [r["energy_normalized"] for r in good]
    Tw = [r["twist"] for r in good]
    extrapolate = lambda v: v[-1] + (v[-1] - v[-2]) / (ratio**rate - 1.0)
    fit = {"rate": float(rate), "energy_normalized_extrapolated": float(extrapolate(U)),
           "twist_extrapolated": float(extrapolate(Tw)),
           "energy_normalized_finest": U[-1], "twist_finest": Tw[-1]}
    print(f"U(N) = {np.round(U, 6).tolist()}: successive differences fall like N^-{rate:.2f}; "
          f"U extrapolated {fit['energy_normalized_extrapolated']:.6f}, "
          f"Tw extrapolated {fit['twist_extrapolated']:.6f}")
else:
    print(f"no rate: {len(good)} meshes reached an equilibrium (3 are needed)")
write_results(ROOT / "benchmarks" / "results" / "mobius_mesh.json",
              {"width_over_length": 1 / 30, "rows": rows, "fit": fit})
