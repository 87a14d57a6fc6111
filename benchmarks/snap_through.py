"""Benchmark: lateral snap-through of a buckled, clamped strip or rod (Yu & Hanna 2019), along
the natural-parameter load path, recording where it stops.

Stage 1 shortens the flat strip from rest to the end displacement (-Delta, 0, 0) (the solver
breaks the symmetry itself); stage 2 starts from that arch (Formulation.interpolate_from) and
translates the far end along e_y, the width direction, to (-Delta, d, 0), following that one
branch (no saddle escape) until Newton stops, with the dense stability check every few steps.  Per step: d, the end force and moment, the midpoint, the energy,
the lowest eigenvalues of the constrained Hessian; per run: the last converged d (where the
natural-parameter path stops: a fold, or the chord limit) and the first d with a negative
eigenvalue or a saddle left.
    PYTHONPATH=$PWD .venv/bin/python benchmarks/snap_through.py [--quick] [--out ...]
"""
import argparse
import copy
import time
import tomllib
from pathlib import Path

import numpy as np

from common import run_or_stop, write_results
from fem_ribbon.scene import scene_from_dict

SCENES = Path(__file__).resolve().parent / "scenes"

# (label, scene file, overrides of the raw scene dict): the models and stiffness ratios run
CASES = [
    ("sadowsky", "snap_through_sadowsky.toml", {}),
    ("wunderlich W/L=0.05", "snap_through_wunderlich.toml", {"ribbon.width": 0.05}),
    ("wunderlich W/L=0.1", "snap_through_wunderlich.toml", {"ribbon.width": 0.1}),
    ("wunderlich W/L=0.2", "snap_through_wunderlich.toml", {"ribbon.width": 0.2}),
    ("rod B2/B1=100 C/B1=2", "snap_through_rod.toml", {}),
    ("rod isotropic C/B1=1/1.3", "snap_through_rod.toml",
     {"rod.bending_stiffness": [1.0, 1.0], "rod.twisting_stiffness": 1.0 / 1.3,
      # B1 = B2: the straight rod's two lowest modes are degenerate and the symmetry break may
      # pick any plane; a small tilt of the tangent in the x-z plane (angle 0.01 sin(2 pi S/L)
      # about e_y, the clamped-clamped mode) selects the arch in the x-z plane, as for the others
      "initial.perturbation": 0.01, "initial.perturbation_axis": [0.0, 1.0, 0.0],
      "initial.perturbation_mode": 2, "initial.perturbation_shape": "sin"}),
]


def _set(given, key, value):
    table, name = key.split(".")
    given.setdefault(table, {})[name] = value


def stages(path, overrides, delta, d_max, steps, continuation=None):
    """The scenes of stage 1 (shortening from flat) and stage 2 (lateral drive); stage 2 gets
    the [continuation] table `continuation` if given (benchmarks/snap_through_branch.py)."""
    given = tomllib.loads(Path(path).read_text())
    for k, v in overrides.items():
        _set(given, k, v)
    lateral = copy.deepcopy(given)
    lateral["load"]["steps"] = steps
    lateral["load"]["ramp"] = [{"parameter": "end.displacement", "start": [-delta, 0.0, 0.0],
                                "stop": [-delta, d_max, 0.0]}]
    if continuation:
        lateral["continuation"] = dict(continuation)
    short = copy.deepcopy(given)
    short["load"].update(steps=4, ramp=[{"parameter": "end.displacement",
                                         "start": [0.0, 0.0, 0.0], "stop": [-delta, 0.0, 0.0]}])
    short["output"]["stability"] = False
    return scene_from_dict(short, f"{path} (stage 1)"), scene_from_dict(lateral, f"{path} (stage 2)")


def midpoint(sim):
    """The centre-line's midpoint [m] and the frame's d1 there."""
    v = sim.sampler.at([0.5 * sim.sampler.length], names=("x", "q"))
    return v["x"][0].tolist(), v["d1"][0].tolist()


def run_case(label, path, overrides, delta, d_max, steps, every):
    t0 = time.perf_counter()
    short, lateral = stages(SCENES / path, overrides, delta, d_max, steps)
    arch, err1 = run_or_stop(short)
    record = {"label": label, "scene": str(path), "overrides": overrides, "delta_over_L": delta,
              "d_max": d_max, "steps": steps}
    if err1:
        record["stage1_failure"] = err1
        return record
    o = arch.summary["observables"][-1]
    record["stage1"] = {"energy": o["energy"], "end_force": o["end_force"],
                        "midspan_deflection": o["midspan_deflection"],
                        "midpoint": midpoint(arch)[0],
                        "symmetry_broken": [s.get("symmetry_broken") for s in arch.summary["observables"]
                                            if "symmetry_broken" in s]}
    stage2_record(record, natural_path(lateral, arch.formulation, every), "d",
                  lambda r: r["end.displacement"][1])
    record["chord_limit_d"] = float(np.sqrt(1.0 - (1.0 - delta) ** 2))
    record["wall_time_s"] = time.perf_counter() - t0
    print(f"{label}, Delta/L = {delta}: stage 2 reached d = {record['d_last_converged']:.6g} "
          f"(chord limit {record['chord_limit_d']:.4g}); first unstable/left saddle at "
          f"{record['d_first_unstable_checked']} (last state: {record['stability_last']}); {'stopped: ' + record['stage2_failure'][:120] if record['stage2_failure'] else 'reached the end'}"
          f" [{record['wall_time_s']:.0f} s]")
    return record


def stage2_record(record, path, name, value):
    """Put a natural path's rows (the result of natural_path) into `record`, each with its
    parameter `name` = value(row), and where it stopped and lost stability."""
    rows, err2, last, _ = path
    for r in rows:
        r[name] = value(r)
    record["stage2"] = rows
    record["stage2_failure"] = err2
    record["stability_last"] = last
    record[f"{name}_last_converged"] = rows[-1][name] if rows else 0.0
    checked = [r for r in rows if "negative" in r]
    unstable = [r[name] for r in checked if r["negative"] > 0]
    record[f"{name}_first_unstable_checked"] = unstable[0] if unstable else None
    record[f"{name}_last_stable_checked"] = max([r[name] for r in checked if r["negative"] == 0],
                                                default=None)


def natural_path(scene, previous, every):
    """Stage 2: the scene's load path from another formulation's state (same mesh), Newton with
    the secant predictor and halvings (fem_ribbon.solver.run_load_path), no symmetry breaking and
    no saddle escape: one branch, followed until Newton stops.  The dense constrained-Hessian
    check runs every `every` steps and at the last converged state (it costs far more than a step).

    Returns (rows, failure message or None, the last state's stability, the Formulation).
    """
    from mpi4py import MPI
    from fem_ribbon.formulation import Formulation
    from fem_ribbon.observables import Sampler, observe
    from fem_ribbon.path_actions import PathActions
    from fem_ribbon.solver import NonlinearSolver, SolveFailure, run_load_path
    from fem_ribbon.stability import constrained_hessian_eigenvalues, stability_record
    from fem_ribbon.units import DIMENSIONS, ONE
    fm = Formulation(scene, MPI.COMM_SELF)
    fm.interpolate_from(previous)
    solver = NonlinearSolver(fm, scene.solver.prefix, scene.solver.options)
    sampler = Sampler(fm)
    user = fm.scales  # ramp values are dimensionless in the path: reported in the scene's units
    class Record(PathActions):
        """Observables at every step, the stability check at every `every`-th."""
        count = 0

        def observe(self, values, t):
            obs = observe(sampler, scene.output.observables, scene)
            if fm.is_ribbon and np.isfinite(solver.striction_margin()):
                obs["max_abs_eta_prime_w"] = 2.0 * (1.0 - solver.striction_margin())
            self.count += 1
            if self.count % every == 0:
                obs.update(stability_record(constrained_hessian_eigenvalues(solver)))
            obs["midpoint"] = sampler.at([0.5 * sampler.length], names=("x", "q"))["x"][0].tolist()
            return obs

    failure = None
    try:
        steps = run_load_path(fm, solver, fm.scene, Record())
    except SolveFailure as err:
        steps, failure = err.steps, str(err)
    rows = []
    for st in steps:
        row = {"step": st.step, "t": st.t, "newton_iterations": st.iterations,
               "retries": st.retries, **st.observables}
        for k, v in st.values.items():  # dimensionless ramp values, in the scene's units
            row[k] = np.ravel(user.to_user(np.asarray(v).tolist(), DIMENSIONS.get(k, ONE))).tolist()
        rows.append(row)
    last = stability_record(constrained_hessian_eigenvalues(solver)) if steps else None
    return rows, failure, last, fm


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="benchmarks/results/snap_through_natural.json")
    ap.add_argument("--deltas", default="0.2")
    ap.add_argument("--cases", default="", help="comma-separated case indices (default: all)")
    ap.add_argument("--steps", type=int, default=0, help="stage-2 steps (default: 100 d_max)")
    ap.add_argument("--every", type=int, default=5, help="stability check every this many steps")
    ap.add_argument("--meshes", default="", help="e.g. 48:2,50:2,64:2: rerun each case on these "
                    "meshes (elements:degree): whether the stop moves with the mesh")
    args = ap.parse_args()
    cases = [CASES[int(i)] for i in args.cases.split(",")] if args.cases else CASES
    if args.meshes:
        cases = [(f"{label} N={m.split(':')[0]} k={m.split(':')[1]}", path,
                  {**ov, "mesh.elements": int(m.split(":")[0]), "mesh.degree": int(m.split(":")[1])})
                 for label, path, ov in cases for m in args.meshes.split(",")]
    out = []
    for delta in (float(x) for x in args.deltas.split(",")):
        d_max = round(0.95 * np.sqrt(1.0 - (1.0 - delta) ** 2), 3)  # short of the chord limit
        steps = args.steps or int(round(100 * d_max))
        for label, path, overrides in cases:
            out.append(run_case(label, path, overrides, delta, d_max, steps, args.every))
    write_results(args.out, {"benchmark": "lateral end translation of a buckled clamped strip",
                             "reference": "T. Yu, J. A. Hanna, J. Mech. Phys. Solids 122 (2019) 657-685",
                             "runs": out})


if __name__ == "__main__":
    main()
