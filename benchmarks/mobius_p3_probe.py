"""benchmarks/mobius_p3.md: Möbius band at W/L = 1/30, degree k, N elements: relaxed (symmetric) state, its
eigen count, the beta = 0 re-solve, and the stable band after leaving the saddle.

Ran at commit b075d12: since then scenes refuse mesh.eta_slope = "tanh" above degree 2, so
the degree-3 specs now stop with that error (degree 2 still runs).

    .venv/bin/python benchmarks/mobius_p3_probe.py out.json 3:16 3:32 2:64 3:64:mesh.strain_penalty=0
"""
import json, sys, time
import numpy as np
sys.path.insert(0, "benchmarks")
from fem_ribbon import logs
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
from fem_ribbon.observables import observe
from fem_ribbon.stability import constrained_hessian_eigenvalues, leave_saddles, stability_record

SCENE = "fem_ribbon/scenes/mobius_band.toml"
NAMES = ["energy", "linking", "symmetry", "unresolved_rotation"]

def state(sim):
    fm, solver, sampler = sim.formulation, sim.solver, sim.sampler
    o = observe(sampler, NAMES, fm.scene)
    o["max_abs_eta_prime_w"] = 2.0 * (1.0 - solver.striction_margin())
    return {k: o[k] for k in ("energy_normalized", "linking_number", "twist", "writhe",
            "symmetry_misfit", "symmetry_S0", "unresolved_rotation", "min_quaternion_norm",
            "max_abs_eta_prime_w")}

def probe(k, n, extra=()):
    t0 = time.perf_counter()
    # the scene's route when this ran (tanh slope, uniform mesh, no sequence), whatever its keys now
    over = [f"mesh.degree={k}", f"mesh.elements={n}", "output.stability=false",
            "output.picture=false", "output.xdmf=false", "mesh.eta_slope=tanh", "mesh.grading=1",
            "mesh.sequence=[]"] + list(extra)
    with logs.quiet():
        sim = run(load_scene(SCENE, over), None)
    fm, solver = sim.formulation, sim.solver
    row = {"degree": k, "elements": n, "extra": list(extra),
           "relaxation": {kk: sim.summary["start"]["relaxation"].get(kk) for kk in ("converged", "steps")},
           "relaxed": state(sim)}
    ev = constrained_hessian_eigenvalues(solver)
    row["relaxed"].update(stability_record(np.asarray(ev)))
    u0 = fm.u.x.array.copy()
    beta = float(fm.c["mesh.strain_penalty"].value)
    # beta = 0 re-solve from the relaxed state
    fm.c["mesh.strain_penalty"].value = 0.0
    ok, its, res, reason = solver.solve()
    row["beta0"] = {"converged": bool(ok), "newton": int(its), **(state(sim) if ok else {})}
    fm.c["mesh.strain_penalty"].value = beta
    fm.u.x.array[:] = u0; fm.u.x.scatter_forward()
    ok, its, res, reason = solver.solve()
    with logs.quiet():
        left, after = leave_saddles(solver, sim.sampler.energy)
    if after is None:
        after = constrained_hessian_eigenvalues(solver)
    row["stable"] = state(sim)
    row["stable"].update(stability_record(np.asarray(after)))
    row["stable"]["escapes"] = len(left)
    # beta = 0 from the stable band
    fm.c["mesh.strain_penalty"].value = 0.0
    ok, its, res, reason = solver.solve()
    row["stable_beta0"] = {"converged": bool(ok), "newton": int(its), **(state(sim) if ok else {})}
    fm.c["mesh.strain_penalty"].value = beta
    row["wall_s"] = time.perf_counter() - t0
    return row

if __name__ == "__main__":
    out = sys.argv[1]
    rows = []
    for spec in sys.argv[2:]:
        k, n = (int(v) for v in spec.split(":")[:2])
        extra = spec.split(":")[2:]
        r = probe(k, n, extra)
        print(json.dumps(r), flush=True)
        rows.append(r)
        json.dump(rows, open(out, "w"), indent=1)
