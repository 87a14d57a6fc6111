"""Benchmark: lateral snap-through of a buckled, clamped strip or rod (Yu & Hanna 2019), by
pseudo-arclength continuation (fem_ribbon.continuation).

Stage 1 (benchmarks/snap_through.py) shortens the flat strip to the end displacement
(-Delta, 0, 0); stage 2 starts from that arch and follows the branch of the lateral end
translation (-Delta, d, 0) through folds, in both directions of d (t in [t_min, t_max] of the
ramp 0 -> d_max), the constrained Hessian's negative count at every point, folds and
bifurcations located, the branch of the first bifurcation followed.  Per run: the branch
(d/L, energy, lateral force R_y, negative count), the located specials, what stopped it.
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/snap_through_branch.py \
        [--cases 0,1] [--meshes 48,96] [--set mesh.strain_penalty=1] \
        [--out benchmarks/results/snap_through_branch.json]
"""
import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from common import arclength_branch, write_results
from snap_through import SCENES, stages

__all__ = ["CASES", "run_case", "summarize", "plot"]

# (label, scene file, overrides): the rod of strip-like anisotropy, Sadowsky, Wunderlich at 3 W/L
CASES = [
    ("rod B2/B1=100 C/B1=2", "snap_through_rod.toml", {}),
    ("sadowsky", "snap_through_sadowsky.toml", {}),
    ("wunderlich W/L=0.05", "snap_through_wunderlich.toml", {"ribbon.width": 0.05}),
    ("wunderlich W/L=0.1", "snap_through_wunderlich.toml", {"ribbon.width": 0.1}),
    ("wunderlich W/L=0.2", "snap_through_wunderlich.toml", {"ribbon.width": 0.2}),
    ("sadowsky strain_penalty=1", "snap_through_sadowsky.toml", {"mesh.strain_penalty": 1.0}),
]

KEYS = ("end_force", "end_moment", "midspan_deflection", "max_abs_eta_prime_w")


def summarize(record, scalar="d_over_L", force=("end_force", 1)):
    """Name the parameter column `scalar` and add the force component `force` (name, index)."""
    name, i = force
    for p in record.get("points", []) + record.get("specials", []):
        p[scalar] = p.pop("parameter")
        v = p.get(name)
        p[f"{name}_{i}"] = v[i] if v else None
    return record


def plot(record, path, scalar, ordinate, xlabel):
    """The branch diagram of one run (fem_ribbon.results.branch.plot_diagram), small."""
    from fem_ribbon.results.branch import plot_diagram
    rows = [dict(p, parameter=p[scalar], stable=p["negative"] == 0) for p in record["points"]]
    specials = [dict(sp, parameter=sp[scalar]) for sp in record["specials"]]
    return plot_diagram(path, rows, specials, ordinate, xlabel)


def run_case(label, path, overrides, delta, settings, out, elements):
    d_max = round(0.95 * np.sqrt(1.0 - (1.0 - delta) ** 2), 3)  # short of the chord limit
    overrides = {**overrides, "mesh.elements": elements}
    short, lateral = stages(SCENES / path, overrides, delta, d_max, 10, settings)
    t0 = time.perf_counter()
    rec = arclength_branch(short, lateral, out, KEYS)
    rec.pop("diagram_data", None)
    rec = {"label": label, "scene": path, "overrides": overrides, "delta_over_L": delta,
           "d_max": d_max, "elements": elements, "continuation": settings, **rec,
           "wall_time_s": time.perf_counter() - t0}
    summarize(rec)
    print_branch(rec, label, elements, "d_over_L", "d/L = {:.6g}")
    return rec


def print_branch(rec, label, elements, key, where):
    """One line per located special (its `key` printed by the format `where`) and per branch."""
    for sp in rec.get("specials", []):
        print(f"  {label} N={elements}: {sp['kind']} at {where.format(sp[key])} "
              f"(branch {sp['branch']}), negative {sp['negative_before']} -> "
              f"{sp['negative_after']}, located {sp['located']}")
    for b in rec.get("branches", []):
        print(f"  {label} N={elements}: branch {b['number']} {b['points']} points, stopped: "
              f"{b['stop_reason']}")
    print(f"{label} N={elements}: {rec.get('stage1_failure') or rec.get('stage2_failure') or 'ok'}"
          f" [{rec['wall_time_s']:.0f} s]", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="benchmarks/results/snap_through_branch.json")
    ap.add_argument("--delta", type=float, default=0.2)
    ap.add_argument("--cases", default="0,1,2,3,4")
    ap.add_argument("--meshes", default="48")
    ap.add_argument("--ds", type=float, default=0.02)
    ap.add_argument("--ds-max", type=float, default=0.05)
    ap.add_argument("--max-points", type=int, default=80)
    ap.add_argument("--follow", default="1")
    ap.add_argument("--plots", default="benchmarks/results", help="folder of the diagrams ('' none)")
    ap.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=NUMBER",
                    help="an override added to every case's (e.g. mesh.strain_penalty=1)")
    args = ap.parse_args()
    extra = {k: float(v) for k, v in (item.split("=", 1) for item in args.set)}
    settings = {"method": "arclength", "ds": args.ds, "ds_min": 1e-5, "ds_max": args.ds_max,
                "max_points": args.max_points, "t_min": -1.05, "t_max": 1.0,
                "follow": [int(x) for x in args.follow.split(",") if x]}
    runs = []
    work = Path(tempfile.mkdtemp(prefix="snap_branch_"))
    for i in (int(x) for x in args.cases.split(",")):
        label, path, ov = CASES[i]
        ov = {**ov, **extra}
        for n in (int(m) for m in args.meshes.split(",")):
            rec = run_case(label, path, ov, args.delta, settings, work / f"{i}_{n}", n)
            runs.append(rec)
            if args.plots and rec.get("points"):
                slug = label.split()[0] + "".join(c for c in label.split("=")[-1] if c.isdigit())
                rec["diagram"] = plot(rec, Path(args.plots) / f"snap_through_{slug}_N{n}.png",
                                      "d_over_L", "end_force_1", "d/L (lateral end translation)")
            write_results(args.out, {"benchmark": "lateral end translation of a buckled clamped "
                                     "strip, pseudo-arclength continuation",
                                     "reference": "T. Yu, J. A. Hanna, J. Mech. Phys. Solids "
                                                  "122 (2019) 657-685", "runs": runs})


if __name__ == "__main__":
    from fem_ribbon import logs
    logs.configure()  # stage 2's lines on the console
    main()
