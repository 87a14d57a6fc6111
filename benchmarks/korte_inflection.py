"""Diagnostic: the untwisted arch of the clamped twisted strip (benchmarks/korte_branch.py) at
its two inflection points, per mesh (and per further [mesh] settings).

At the arch's inflection points omega1 = 0, so the developable models' energy does not see eta
there, and omega3 = eta omega1 is all that ties the twist to eta.  Per mesh: the lowest
eigenvalues of the constrained Hessian in the shape metric (mesh-independent for a converged
discretisation) and in the dof metric, the shares of the lowest mode, and the fitted rate of
the lowest eigenvalue with N.  path_at: the energy and max |eta' W| at fixed end rotations
(natural-parameter steps), the data of benchmarks/results/korte_end_grading_path.json.
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/korte_inflection.py \
        --case 2 --meshes 32,48,64,96 [--mesh end_grading=2] [--out ...]
benchmarks/results/korte_inflection_arch.json also holds mesh.developability = "collocated",
an option of commit 54b9913 (the constraint collocated at the Gauss-Lobatto points), since
removed: it adds a mesh-dependent soft mode (benchmarks/results/korte_inflection.md).
"""
import argparse
import time

import numpy as np
from mpi4py import MPI

from common import run_or_stop, write_results
from korte_branch import CASES
from korte_twisted_strip import SCENES, stages


ANGLE_MAX = 2.0 * np.pi  # the twist at load fraction 1 of stage 2


def _twisted(case, elements, delta, mesh):
    """Stage 1 (the arch), then stage 2's formulation started from it: (label, mesh settings,
    (fm, solver, problem) or None, the stage-1 failure or None)."""
    from fem_ribbon.formulation import Formulation
    from fem_ribbon.problem import Problem
    from fem_ribbon.solver import NonlinearSolver
    label, path, overrides = CASES[case]
    mesh = mesh or {}
    overrides = {**overrides, "mesh": {**overrides.get("mesh", {}), **mesh, "elements": elements}}
    short, twist = stages(SCENES / path, overrides, delta, ANGLE_MAX, 10)
    arch, err = run_or_stop(short)
    if err:
        return label, mesh, None, err
    fm = Formulation(twist, MPI.COMM_SELF)
    fm.interpolate_from(arch.formulation)
    solver = NonlinearSolver(fm, twist.solver.prefix, twist.solver.options)
    return label, mesh, (fm, solver, Problem(fm, solver)), None


def arch_modes(case, elements, delta, mesh=None, count=4):
    """Stage 1, then stage 2's start solved at zero twist; its lowest eigenvalues in both metrics."""
    from fem_ribbon.stability import constrained_hessian_modes
    t0 = time.perf_counter()
    label, mesh, live, err = _twisted(case, elements, delta, mesh)
    if err:
        return {"label": label, "elements": elements, "mesh": mesh, "stage1_failure": err}
    fm, solver, problem = live
    problem.set_parameter(0.0)
    ok, *_ = solver.solve()
    rec = {"label": label, "elements": elements, "mesh": mesh, "converged": bool(ok)}
    for metric in ("shape", "dofs"):
        values, shares = constrained_hessian_modes(solver, count, metric=metric)
        rec[metric] = {"lowest_eigenvalues": [float(v) for v in values],
                       "lowest_mode_shares": {k: round(v, 4) for k, v in shares[0].items()}}
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def path_at(case, elements, delta, mesh, twists, step=0.01):
    """Stage 1, then stage 2 by natural-parameter steps of `step` rad: at each of `twists`
    (increasing, rad) the energy [B/L] and max |eta' W| of the equilibrium."""
    from fem_ribbon.observables import Sampler
    t0 = time.perf_counter()
    label, mesh, live, err = _twisted(case, elements, delta, mesh)
    if err:
        return {"label": label, "elements": elements, "mesh": mesh, "stage1_failure": err}
    fm, solver, problem = live
    sampler = Sampler(fm)
    rows, angle = [], 0.0
    for target in twists:
        while angle < target - 1e-12:
            angle = min(angle + step, target)
            problem.set_parameter(angle / ANGLE_MAX)
            ok, *_ = solver.solve()
            if not ok:
                return {"label": label, "elements": elements, "mesh": mesh, "rows": rows,
                        "failed_at": angle}
        rows.append({"twist": target, "energy": float(sampler.energy()),
                     "max_abs_eta_prime_w": float(2.0 * (1.0 - solver.striction_margin()))})
    return {"label": label, "elements": elements, "mesh": mesh, "rows": rows,
            "wall_time_s": time.perf_counter() - t0}


def rate(rows, metric):
    """-p of a fit lowest eigenvalue ~ N^p (0: mesh-independent)."""
    ns = [r["elements"] for r in rows]
    ev = [abs(r[metric]["lowest_eigenvalues"][0]) for r in rows]
    return float(-np.polyfit(np.log(ns), np.log(ev), 1)[0])


def main():
    from korte_stop import mesh_settings
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", type=int, default=2)
    ap.add_argument("--meshes", default="32,48,64,96")
    ap.add_argument("--delta", type=float, default=0.1)
    ap.add_argument("--mesh", default="", help="further [mesh] settings, e.g. end_grading=2")
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    mesh = mesh_settings(args.mesh)
    rows = [arch_modes(args.case, int(n), args.delta, mesh) for n in args.meshes.split(",")]
    for r in rows:
        print(f"{r['label']} {mesh} N={r['elements']}: shape "
              + ", ".join(f"{v:.5e}" for v in r["shape"]["lowest_eigenvalues"])
              + " | dofs " + ", ".join(f"{v:.4e}" for v in r["dofs"]["lowest_eigenvalues"]))
    fit = {m: rate(rows, m) for m in ("shape", "dofs")}
    print(f"lowest eigenvalue ~ N^-p, p = {fit}")
    if args.out:
        write_results(args.out, {"benchmark": "the untwisted arch's lowest constrained-Hessian "
                                 "eigenvalues", "case": CASES[args.case][0], "mesh": mesh,
                                 "delta_over_L": args.delta, "runs": rows, "fitted_rate": fit})


if __name__ == "__main__":
    main()
