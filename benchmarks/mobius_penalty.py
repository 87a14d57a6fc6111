"""Möbius band at W/L = 1/30, N = 64: how much of U is discretization at the flat point?

About 7 minutes.

Two measurements on the band of demos/mobius/mobius.toml (relaxed from the Ritz start):

1. The strain penalty beta (mesh.strain_penalty) is raised from 10 by continuation (Newton,
   else a short relaxation).  beta charges the frame rotation that the DG strains do not see;
   if U still moves with beta, that rotation, concentrated next to the flat point, is part
   of the answer, and U at beta = 10 is not the band's energy to the digits printed.
2. The lowest eigenmodes of the constrained Hessian, with the share of each primal field, for
   the slope variable eta' W = 2 tanh(s) and after a re-solve of the same band with eta' as
   is (mesh.eta_slope = "direct").  A mode living in s alone is the parametrization's
   degeneracy (d tanh/ds -> 0 where |eta' W| -> 2), not a physical softening.  The direct
   band is then widened by Newton for a fixed time (4 min): how far it gets, and the
   striction margin min(1 - |eta' W|/2) left.

Printed and written to benchmarks/results/mobius_penalty.json.

    .venv/bin/python benchmarks/mobius_penalty.py [beta1,beta2,...]
"""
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
from fem_ribbon.stability import constrained_hessian_modes

ROOT = Path(__file__).resolve().parents[1]
betas = [float(b) for b in (sys.argv[1] if len(sys.argv) > 1 else "30,100,300").split(",")]


def modes(solver, count=3):
    values, shares = constrained_hessian_modes(solver, count)
    return [{"eigenvalue": float(v), "field_shares": {k: round(x, 4) for k, x in s.items()}}
            for v, s in zip(values, shares)]


t0 = time.perf_counter()
sim = relaxed_mobius()
fm, solver, sampler, scene = sim.formulation, sim.solver, sim.sampler, sim.formulation.scene
beta0 = scene.data["mesh"]["strain_penalty"]
rows = [dict(beta=beta0, how="relaxed from the Ritz start", wall_time_s=time.perf_counter() - t0,
             **band_state(fm, solver, sampler))]
print(rows[-1], flush=True)
soft = {"tanh": modes(solver)}

# the same band with eta' itself as the slope unknown: a Newton polish from the tanh state
direct_scene = load_scene(MOBIUS_SCENE, MOBIUS_QUICK + ["mesh.eta_slope=direct"])
fd = Formulation(direct_scene, MPI.COMM_WORLD)
fd.interpolate_from(fm)
sd = NonlinearSolver(fd, "direct_", direct_scene.data["solver"]["options"])
ok, its, res, _ = sd.solve()
soft["direct"] = {"converged": bool(ok), "newton_iterations": its, "residual": res,
                  **(band_state(fd, sd, Sampler(fd)) if ok else {}),
                  "modes": modes(sd) if ok else []}
print("lowest modes:", soft, flush=True)


def widen(fm, solver, budget_s=240.0, first=0.01):
    """Natural width continuation by Newton with step halving/growth, for budget_s seconds."""
    L, t0 = fm.length, time.perf_counter()
    W = float(fm.c["ribbon.width"].value)
    dW, steps = first * L, 0
    while time.perf_counter() - t0 < budget_s and dW > 1e-6 * L:
        saved = fm.u.x.array.copy()
        fm.set_boundary_values({"ribbon.width": W + dW})
        ok, its, _, _ = solver.solve()
        if ok:
            W, steps = W + dW, steps + 1
            dW *= 1.3 if its <= 8 else 1.0
        else:
            fm.u.x.array[:] = saved
            fm.set_boundary_values({"ribbon.width": W})
            dW *= 0.5
    return {"width_over_length_reached": W / L, "steps": steps, "last_step_over_L": dW / L,
            "striction_margin": solver.striction_margin(), "budget_s": budget_s}


if soft["direct"]["converged"]:  # how far eta' itself gets along the width in a fixed time
    soft["direct"]["widening"] = widen(fd, sd)
    print("direct eta', width continuation:", soft["direct"]["widening"], flush=True)

for beta in betas:
    t1 = time.perf_counter()
    fm.c["mesh.strain_penalty"].value = beta
    saved = fm.u.x.array.copy()
    ok, its, _, _ = solver.solve()
    how = f"Newton from the previous beta ({its} iterations)"
    if not ok:
        fm.u.x.array[:] = saved
        r = relax(fm, solver, sampler.energy, nu_start=1e2, report=lambda *a: None)
        ok, how = r.converged, f"relaxed from the previous beta ({r.steps} steps)"
    if not ok:
        print(f"beta = {beta:g}: no equilibrium reached; stopping", flush=True)
        break
    rows.append(dict(beta=beta, how=how, wall_time_s=time.perf_counter() - t1,
                     **band_state(fm, solver, sampler)))
    print(rows[-1], flush=True)

U = np.array([r["energy_normalized"] for r in rows])
b = np.array([r["beta"] for r in rows])
rate = None
if len(U) >= 3:  # successive differences ~ beta^(-a): a from their log-log slope
    d = np.abs(np.diff(U))
    rate = float(-np.polyfit(np.log(b[1:]), np.log(d), 1)[0])
print("U(beta):", dict(zip(b.tolist(), np.round(U, 5).tolist())),
      "| successive differences fall like beta^-a, a =", rate)
write_results(ROOT / "benchmarks" / "results" / "mobius_penalty.json",
              {"width_over_length": 1 / 30, "elements": scene.data["mesh"]["elements"],
               "degree": scene.data["mesh"]["degree"], "rows": rows,
               "difference_rate_in_beta": rate, "lowest_modes": soft})
