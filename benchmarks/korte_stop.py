"""Diagnostic: what stops the ribbon models of the clamped twisted strip (benchmarks/korte_branch.py)
near an end rotation of 0.39 rad.

Stage 1 (shortening) as in korte_branch.py; stage 2 by pseudo-arclength continuation
(fem_ribbon.continuation) with no branch switching, each point recording, besides the
continuation's own record (t, dt/ds, negative count, lowest eigenvalues):
- max |eta' W| (Wunderlich: the striction limit is 2) and the range of eta,
- where |eta| is largest, and omega1 (the normal curvature), omega3 (the twist) there,
- min |omega1| over the strip and omega3 where it is smallest (a developable strip cannot
  twist where it does not bend: eta = omega3 / omega1),
- the energy split: where the energy density peaks and its share of the total.
With --modes 24,48,96: only the untwisted arch's lowest eigenvalues and modes on those meshes
(start_modes), with the fitted rate of the lowest: the developable models' density vanishes
with omega1, so at the arch's inflection points eta is left free by the energy, and the
modes localised there are mesh modes whose eigenvalue falls with the element size.
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/korte_stop.py \
        --case 2 --elements 48 --ds-max 0.05 [--metric dofs] [--out /tmp/run.json]
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/korte_stop.py --case 1 --modes 24,48,96
benchmarks/results/korte_stop.json gathers such runs (the table: first bifurcation and fold).
"""
import argparse
import time

import numpy as np
from mpi4py import MPI

from common import run_or_stop, second_stage, write_results
from fem_ribbon import logs
from korte_branch import CASES
from korte_twisted_strip import SCENES, stages


def diagnostics(fm, solver, sampler, stations):
    """The state's measurements listed in the module docstring."""
    out = sampler.at(stations, names=("x", "q", "omega", "eta", "s"))
    w1, w3 = out["omega"][:, 0], out["omega"][:, 2]
    rec = {"omega1_range": [float(w1.min()), float(w1.max())],
           "omega3_range": [float(w3.min()), float(w3.max())]}
    i = int(np.argmin(np.abs(w1)))
    rec.update(min_abs_omega1=float(abs(w1[i])), S_min_abs_omega1=float(stations[i]),
               omega3_at_min_abs_omega1=float(w3[i]))
    if "eta" in out:
        eta = out["eta"]
        j = int(np.argmax(np.abs(eta)))
        rec.update(eta_range=[float(eta.min()), float(eta.max())], S_max_abs_eta=float(stations[j]),
                   omega1_at_max_abs_eta=float(w1[j]), omega3_at_max_abs_eta=float(w3[j]))
        # eta' from the sampled eta (a finite difference between stations)
        d = np.gradient(eta, stations)
        k = int(np.argmax(np.abs(d)))
        rec.update(max_abs_eta_prime=float(abs(d[k])), S_max_abs_eta_prime=float(stations[k]))
    if "s" in out:  # Wunderlich with mesh.eta_slope = "tanh": eta' W = 2 tanh(s)
        slope = 2.0 * np.tanh(np.ravel(out["s"]))
        k = int(np.argmax(np.abs(slope)))
        rec.update(S_max_abs_eta_prime_w=float(stations[k]), max_abs_s=float(abs(np.ravel(out["s"])[k])))
    margin = solver.striction_margin()
    if np.isfinite(margin):
        rec["max_abs_eta_prime_w"] = 2.0 * (1.0 - margin)
    return rec


def run(case, elements, delta, turns, ds, ds_max, ds_min, max_points, eigenvalues, metric="primal",
        report=print, mesh=None):
    """Stage 1, then the main branch with diagnostics; the record."""
    from fem_ribbon.continuation import Continuation, ContinuationSettings
    label, path, overrides = CASES[case]
    overrides = {**overrides, "mesh": {**overrides.get("mesh", {}), **(mesh or {}),
                                       "elements": elements}}
    angle_max = 2.0 * np.pi * turns
    short, twist = stages(SCENES / path, overrides, delta, angle_max, 10)
    t0 = time.perf_counter()
    arch, err1 = run_or_stop(short)
    if err1:
        return {"label": label, "stage1_failure": err1}
    fm, solver, sampler, problem = second_stage(arch, twist)
    stations = np.linspace(0.0, sampler.length, 40 * elements + 1)
    settings = ContinuationSettings(ds=ds, ds_min=ds_min, ds_max=ds_max, max_points=max_points,
                                    t_min=-0.05, t_max=1.0, locate=True, eigenvalues=eigenvalues,
                                    metric=metric)
    cont = Continuation(problem, settings, energy=sampler.energy,
                        observe=lambda: diagnostics(fm, solver, sampler, stations))
    with logs.capture() as lines:  # and printed by the console (logs.configure in main)
        branch = cont.run()[0]
    points = []
    for p in branch.points:
        row = {"t": p.t, "twist": p.t * angle_max, "dt_ds": p.tangent_t, "ds": p.ds,
               "newton": p.iterations, "negative": p.negative,
               "lowest_eigenvalues": p.eigenvalues[:4], "energy": p.energy, **p.observables}
        points.append(row)
        o = p.observables
        report(f"    twist {row['twist']:.5f}  dt/ds {p.tangent_t:+.4f}  neg {p.negative}  "
               f"lam {', '.join(f'{v:.3e}' for v in p.eigenvalues[:3])}  "
               f"|eta'W| {o.get('max_abs_eta_prime_w', float('nan')):.4f} at S={o.get('S_max_abs_eta_prime_w', np.nan):.3f}  "
               f"eta {o.get('eta_range', [np.nan, np.nan])[0]:+.3f}..{o.get('eta_range', [np.nan, np.nan])[1]:+.3f} "
               f"at S={o.get('S_max_abs_eta', np.nan):.3f} (w1 {o.get('omega1_at_max_abs_eta', np.nan):+.4f}, "
               f"w3 {o.get('omega3_at_max_abs_eta', np.nan):+.4f})  min|w1| {o['min_abs_omega1']:.2e} "
               f"at S={o['S_min_abs_omega1']:.3f} (w3 {o['omega3_at_min_abs_omega1']:+.4f})")
    specials = [{"kind": sp.kind, "twist": sp.t * angle_max, "t_error": sp.t_error * angle_max,
                 "negative_before": sp.negative_before, "negative_after": sp.negative_after,
                 "located": sp.state is not None} for sp in cont.specials]
    return {"label": label, "elements": elements, "mesh": mesh or {}, "delta_over_L": delta,
            "angle_max": angle_max,
            "ds": ds, "ds_max": ds_max, "metric": metric, "ds_min": ds_min, "points": points, "specials": specials,
            "stop_reason": branch.stop_reason, "failed_steps": [m for m in lines if "failed" in m],
            "wall_time_s": time.perf_counter() - t0}


def start_modes(case, elements, delta, count=3):
    """The lowest eigenvalues of the untwisted arch (stage 2's start) and, per mode, its share
    on eta and the stations of its largest eta dofs: whether they sit at the inflection points
    of the centre-line, where omega1 = 0 and the energy does not see eta."""
    from fem_ribbon.formulation import Formulation
    from fem_ribbon.problem import Problem
    from fem_ribbon.solver import NonlinearSolver
    label, path, overrides = CASES[case]
    overrides = {**overrides, "mesh": {**overrides.get("mesh", {}), "elements": elements}}
    short, twist = stages(SCENES / path, overrides, delta, 2.0 * np.pi, 10)
    arch, _ = run_or_stop(short)
    fm = Formulation(twist, MPI.COMM_SELF)
    fm.interpolate_from(arch.formulation)
    solver = NonlinearSolver(fm, twist.solver.prefix, twist.solver.options)
    problem = Problem(fm, solver)
    problem.set_parameter(0.0)
    solver.solve()
    values, modes = problem.constrained_hessian(count, vectors=True)
    V, dofs = fm.W.sub(fm.names.index("eta")).collapse()
    dofs, S = np.asarray(dofs), V.tabulate_dof_coordinates()[:, 0] * fm.scales.length
    rows = []
    for v, m in zip(values, modes):
        a = m.array
        w = np.abs(a[dofs])
        rows.append({"eigenvalue": float(v), "eta_share": float(np.sum(w**2) / np.sum(a**2)),
                     "S_largest_eta": np.sort(S[np.argsort(-w)[:4]]).tolist()})
    return {"label": label, "elements": elements, "modes": rows}


def mesh_settings(text):
    """{key: value} of 'key=value,...' (numbers as floats)."""
    out = {}
    for item in filter(None, text.split(",")):
        key, value = item.split("=")
        try:
            out[key] = float(value)
        except ValueError:
            out[key] = value
    return out


def main():
    logs.configure()  # the continuation's lines on the console
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", type=int, default=2)
    ap.add_argument("--elements", type=int, default=48)
    ap.add_argument("--delta", type=float, default=0.1)
    ap.add_argument("--turns", type=float, default=1.0)
    ap.add_argument("--ds", type=float, default=0.02)
    ap.add_argument("--ds-max", type=float, default=0.05)
    ap.add_argument("--ds-min", type=float, default=1e-5)
    ap.add_argument("--max-points", type=int, default=40)
    ap.add_argument("--eigenvalues", type=int, default=6)
    ap.add_argument("--metric", default="primal", help="the arclength metric: primal or dofs")
    ap.add_argument("--out", default="")
    ap.add_argument("--mesh", default="", help="further [mesh] settings, e.g. "
                    "end_grading=2,developability=collocated")
    ap.add_argument("--modes", default="", help="meshes, e.g. 24,48,96: only the untwisted "
                    "arch's lowest modes (start_modes) and the fitted rate of their eigenvalue")
    args = ap.parse_args()
    if args.modes:
        rows = [start_modes(args.case, int(n), args.delta) for n in args.modes.split(",")]
        ns = [r["elements"] for r in rows]
        rate = -np.polyfit(np.log(ns), np.log([r["modes"][0]["eigenvalue"] for r in rows]), 1)[0]
        for r in rows:
            print(f"{r['label']} N={r['elements']}: " + "; ".join(
                f"{m['eigenvalue']:.4e} (eta share {m['eta_share']:.3f}, at S = "
                f"{', '.join(f'{x:.3f}' for x in m['S_largest_eta'])})" for m in r["modes"]))
        print(f"lowest eigenvalue ~ N^-{rate:.3f}")
        if args.out:
            write_results(args.out, {"benchmark": "the untwisted arch's lowest modes",
                                     "fitted_rate": rate, "runs": rows})
        return
    rec = run(args.case, args.elements, args.delta, args.turns, args.ds, args.ds_max, args.ds_min,
              args.max_points, args.eigenvalues, args.metric, mesh=mesh_settings(args.mesh))
    print(f"{rec['label']} N={args.elements}: stopped: {rec.get('stop_reason')} "
          f"[{rec.get('wall_time_s', 0):.0f} s]")
    if args.out:
        write_results(args.out, {"benchmark": "what stops the twisted clamped strip near 0.39 rad",
                                 "runs": [rec]})


if __name__ == "__main__":
    main()
