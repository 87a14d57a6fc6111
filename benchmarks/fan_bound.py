"""Benchmark (issue #10, benchmarks 3 and 4): the fan |eta' W| -> 2 as an active bound.

mesh.eta_slope = "bounded" (eta' W = 2u, the box |u| <= mesh.slope_bound, fem_ribbon.slope)
on the two Wunderlich branches whose folds are not mesh-converged with "tanh":
- "korte": Korte's clamped twisted strip, W/L = 0.05, Delta/L = 0.1, arclength in the end
  rotation (benchmarks/korte_branch.py case 2);
- "snap": the lateral snap-through, W/L = 0.1, Delta/L = 0.2, arclength in the lateral end
  translation d (benchmarks/snap_through_branch.py case 3).
Stage 1 by the load path (SNES vinewtonrsls keeps the box), stage 2 by pseudo-arclength
continuation, whose corrector is the Problem's active-set Newton (fem_ribbon.problem).  Each
point records the parameter, the energy, the negative count, max |u| and the number of active
dofs; the located folds and bifurcations of the main branch are the result.
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/fan_bound.py --case korte \
        --elements 48 --bound 0.999 [--max-points 40] [--out benchmarks/results/fan_bound_runs/x.json]
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

from common import run_or_stop, second_stage
from fem_ribbon import logs


def scenes(case, elements, bound, slope):
    """Stage 1 and stage 2 scenes, and the factor from t to the parameter (rad or d/L)."""
    mesh = {"elements": elements, "eta_slope": slope}
    if slope == "bounded":
        mesh["slope_bound"] = bound
    if case == "korte":
        from korte_twisted_strip import SCENES, stages
        angle_max = 2.0 * np.pi
        short, second = stages(SCENES / "korte_twisted_wunderlich.toml", {"mesh": mesh}, 0.1,
                               angle_max, 10)
        return short, second, angle_max, (-0.05, 1.0)
    from snap_through import SCENES, stages
    delta = 0.2
    d_max = round(0.95 * np.sqrt(1.0 - (1.0 - delta) ** 2), 3)
    overrides = {"ribbon.width": 0.1, **{f"mesh.{k}": v for k, v in mesh.items()}}
    short, second = stages(SCENES / "snap_through_wunderlich.toml", overrides, delta, d_max, 10)
    return short, second, d_max, (-1.05, 1.0)


def run(case, elements, bound, slope="bounded", ds=0.02, ds_max=0.05, max_points=40,
        eigenvalues=6):
    """Stage 1, then the main branch by arclength; the record."""
    from fem_ribbon.continuation import Continuation, ContinuationSettings
    short, second, scale, (t_min, t_max) = scenes(case, elements, bound, slope)
    t0 = time.perf_counter()
    arch, err1 = run_or_stop(short)
    if err1:
        return {"case": case, "elements": elements, "bound": bound, "stage1_failure": err1}
    fm, solver, sampler, problem = second_stage(arch, second)
    from fem_ribbon import compat
    var = fm.slope.variable
    dofs = fm.space.dofs(var) if var else np.zeros(0, dtype=np.int32)
    where = {}  # arclength S [m] (L = 1 m) of each slope dof of the mixed space
    if var:
        V, parent = compat.collapse(fm.W.sub(fm.index[var]))
        where = dict(zip(np.asarray(parent).tolist(),
                         V.tabulate_dof_coordinates()[:, 0] * fm.scales.length))

    def observe():
        values = fm.u.x.array[dofs]
        half = np.abs(np.tanh(values) if var == "s" else values)
        problem.residual_norm()  # the active set here
        return {"max_half_slope": float(half.max(initial=0.0)),
                "active": problem.active_count(),
                "S_active": sorted(round(float(where[i]), 4) for i in problem.active),
                "max_abs_eta_prime_w": float(2.0 * (1.0 - solver.striction_margin()))}

    settings = ContinuationSettings(ds=ds, ds_min=1e-5, ds_max=ds_max, max_points=max_points,
                                    t_min=t_min, t_max=t_max, eigenvalues=eigenvalues)
    cont = Continuation(problem, settings, energy=sampler.energy, observe=observe)
    with logs.capture() as lines:
        branch = cont.run()[0]
    points = [{"t": p.t, "parameter": p.t * scale, "tangent_t": p.tangent_t, "ds": p.ds,
               "newton": p.iterations, "negative": p.negative, "energy": p.energy,
               "lowest_eigenvalues": p.eigenvalues[:4], "kind": p.kind, **p.observables}
              for p in branch.points]
    specials = [{"kind": sp.kind, "parameter": sp.t * scale, "error": sp.t_error * scale,
                 "negative_before": sp.negative_before, "negative_after": sp.negative_after,
                 "between": list(sp.between), "located": sp.state is not None,
                 "active": (sp.point.observables.get("active") if sp.point else None),
                 "S_active": (sp.point.observables.get("S_active") if sp.point else None),
                 # ~0 at a smooth crossing; a finite value: a jump (the active set changed)
                 "lowest_eigenvalues": (sp.point.eigenvalues[:3] if sp.point else None)}
                for sp in cont.specials]
    return {"case": case, "elements": elements, "slope": slope, "bound": bound,
            "parameter": "end rotation [rad]" if case == "korte" else "d/L",
            "points": points, "specials": specials, "stop_reason": branch.stop_reason,
            "failed_steps": [m for m in lines if "failed" in m][:20],
            "wall_time_s": time.perf_counter() - t0}


def main():
    logs.configure()
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", choices=("korte", "snap"), default="korte")
    ap.add_argument("--elements", type=int, default=48)
    ap.add_argument("--bound", type=float, default=0.999)
    ap.add_argument("--slope", default="bounded")
    ap.add_argument("--ds", type=float, default=0.02)
    ap.add_argument("--ds-max", type=float, default=0.05)
    ap.add_argument("--max-points", type=int, default=40)
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    rec = run(args.case, args.elements, args.bound, args.slope, args.ds, args.ds_max,
              args.max_points)
    for sp in rec.get("specials", []):
        print(f"{sp['kind']} at {sp['parameter']:.6g} (± {sp['error']:.1e}) "
              f"{sp['negative_before']} -> {sp['negative_after']} active {sp['active']}")
    print("stop:", rec.get("stop_reason"), f"wall {rec.get('wall_time_s', 0):.0f} s")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(rec, indent=1))


if __name__ == "__main__":
    main()
