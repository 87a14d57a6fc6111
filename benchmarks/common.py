"""What the benchmark scripts share: the fitted rate, the JSON record, and the relaxed Möbius band."""
import json
from pathlib import Path

import numpy as np

__all__ = ["band_state", "record_rate", "relaxed_mobius", "run_or_stop", "second_stage",
           "write_results", "MOBIUS_QUICK", "MOBIUS_SCENE", "MOBIUS_TANH"]


def record_rate(rows, error_key, label):
    """Fit error ~ N^(−rate) over rows (log–log np.polyfit), print it, store it in each row."""
    rate = -np.polyfit(np.log([r["elements"] for r in rows]),
                       np.log([r[error_key] for r in rows]), 1)[0]
    print(f"{label}: fitted rate {rate:.2f}")
    for r in rows:
        r["fitted_rate"] = rate
    return rate


def write_results(path, data):
    """Write the benchmark's figures as JSON, making the folder if needed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2))
    print(f"written {path}")


MOBIUS_SCENE = Path(__file__).resolve().parents[1] / "demos" / "mobius" / "mobius.toml"
# the scene's start only: relaxed at W/L = 1/30, no width steps, no dense Hessian
MOBIUS_QUICK = ["load.steps=1", "load.max_retries=0", "load.relax=false",
                "output.stability=false", "load.ramp=[]", "output.snapshots=[]"]
# the scene's route when the Möbius benchmarks were written (the tanh slope, a uniform mesh, the
# start relaxed on the mesh itself); the scene is on the bounded graded route since
# (results/mobius_flagship_route.md), and a benchmark's own grading or slope comes after these
MOBIUS_TANH = ["mesh.eta_slope=tanh", "mesh.grading=1", "mesh.sequence=[]"]


def run_or_stop(scene):
    """(Simulation, None), or (the Simulation of what converged, the failure's message)."""
    from fem_ribbon import logs
    from fem_ribbon.simulation import run
    from fem_ribbon.solver import SolveFailure
    try:
        with logs.quiet():
            return run(scene, None), None
    except SolveFailure as failure:
        return failure.simulation, str(failure)


def second_stage(first, scene):
    """(fm, solver, sampler, problem) of `scene` started from the converged run `first` (a
    Simulation on the same mesh) and solved at t = 0: the start of a two-stage benchmark."""
    from mpi4py import MPI
    from fem_ribbon.formulation import Formulation
    from fem_ribbon.observables import Sampler
    from fem_ribbon.problem import Problem
    from fem_ribbon.solver import NonlinearSolver
    fm = Formulation(scene, MPI.COMM_SELF)
    fm.interpolate_from(first.formulation)
    solver = NonlinearSolver(fm, scene.solver.prefix, scene.solver.options)
    sampler = Sampler(fm)
    problem = Problem(fm, solver)
    problem.set_parameter(0.0)
    ok, *_ = solver.solve()
    assert ok, "stage 2's start did not converge"
    return fm, solver, sampler, problem


def relaxed_mobius(overrides=()):
    """The Simulation of demos/mobius/mobius.toml (its former tanh uniform route, MOBIUS_TANH)
    relaxed at its first width, W/L = 1/30."""
    from fem_ribbon import logs
    from fem_ribbon.scene import load_scene
    from fem_ribbon.simulation import run
    from fem_ribbon.solver import SolveFailure
    try:
        with logs.quiet():
            return run(load_scene(MOBIUS_SCENE, MOBIUS_QUICK + MOBIUS_TANH + list(overrides)),
                       None)
    except SolveFailure as failure:
        return failure.simulation


def band_state(fm, solver, sampler):
    """U = 2E/(DW), Tw, Lk, unresolved rotation and max |eta' W| of a ribbon's current state."""
    from fem_ribbon.observables import observe
    obs = observe(sampler, ["energy", "linking"], fm.scene)
    return {"energy_normalized": 2.0 * sampler.energy() / sampler.stiffness(),
            "twist": obs["twist"], "linking_number": obs["linking_number"],
            "unresolved_rotation": sampler.unresolved_rotation(),
            "max_abs_eta_prime_w": 2.0 * (1.0 - solver.striction_margin())}


def arclength_branch(first, second, out, keys=()):
    """Stage 1 (`first`, a scene, by its load path), then stage 2 (`second`, a scene with
    continuation.method = "arclength") from stage 1's state, through fem_ribbon.simulation.run
    into `out` (stage 2 logs its lines); returns its record: the points and the located specials (from branch.json),
    each branch's stop reason, the wall times.  `keys` are the extra point columns kept."""
    import time
    from fem_ribbon.simulation import run
    from fem_ribbon.solver import SolveFailure
    t0 = time.perf_counter()
    arch, err1 = run_or_stop(first)
    record = {"stage1_failure": err1, "stage1_wall_time_s": time.perf_counter() - t0}
    if err1:
        return record
    t1 = time.perf_counter()
    start = lambda fm: fm.interpolate_from(arch.formulation)
    try:
        sim, record["stage2_failure"] = run(second, out, initial=start), None
    except SolveFailure as failure:
        sim, record["stage2_failure"] = failure.simulation, str(failure)
    record["stage2_wall_time_s"] = time.perf_counter() - t1
    cont = sim.summary.get("continuation")
    if cont is None:
        return record
    data = json.loads((Path(out) / "branch.json").read_text())
    cols = ("branch", "point", "kind", "t", "parameter", "energy", "negative", "near_zero",
            "newton_iterations", "ds", "tangent_t") + tuple(keys)
    record["points"] = [{k: p.get(k) for k in cols} | {"lowest_eigenvalues": p["lowest_eigenvalues"][:4]}
                        for p in data["points"]]
    record["specials"] = [{k: sp.get(k) for k in ("number", "kind", "branch", "between", "t",
                                                  "t_error", "parameter", "negative_before",
                                                  "negative_after", "located", "energy")
                           + tuple(keys)} for sp in data["specials"]]
    record["branches"] = cont["branches"]
    record["diagram_data"] = data
    return record
