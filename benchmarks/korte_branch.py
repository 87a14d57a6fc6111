"""Benchmark: a clamped strip twisted about its axis at a fixed end shortening (Korte, Starostin
& van der Heijden 2011), by pseudo-arclength continuation (fem_ribbon.continuation).

Stage 1 (benchmarks/korte_twisted_strip.py) shortens the flat strip to (-Delta, 0, 0); stage 2
starts from that arch and follows the branch of the end rotation about e_x through folds, the
constrained Hessian's negative count at every point, folds and bifurcations located, the branch
of the first bifurcation followed.  Per run: the branch (twist angle, energy, axial torque M_x,
negative count, max |eta' W|), the located specials, what stopped it, and the main branch's
first fold and first bifurcation (first_specials); with several meshes, a table of those per
mesh (mesh_table).

Why those are singled out: the first fold is where a natural-parameter path stops (no
equilibrium beyond it on the branch), and the bifurcation just before it is where the branch
first loses stability; for the ribbon models the branch snakes (fold pairs, each with a
symmetry-breaking pitchfork beside it, located on the arc by the continuation) and both the
folds and the striction maximum move with the mesh, so they are reported per mesh
(benchmarks/korte_stop.py measures the approach to the first fold: dt/ds, eigenvalues,
max |eta' W|, eta and the curvature at the inflection points).  Case 4 is the corrected
Sadowsky energy (Freddi, Hornung, Mora & Paroni 2016), finite where the strip twists
through an inflection point of its centre-line, where Sadowsky's is not.
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/korte_branch.py \
        [--cases 0,1] [--meshes 48,96] [--out benchmarks/results/korte_branch.json]
"""
import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from common import arclength_branch, write_results
from korte_twisted_strip import SCENES, stages
from snap_through_branch import plot, print_branch, summarize

CASES = [
    ("rod B2/B1=100 C/B1=2", "korte_twisted_rod.toml", {}),
    ("sadowsky", "korte_twisted_sadowsky.toml", {}),
    ("wunderlich W/L=0.05", "korte_twisted_wunderlich.toml", {}),
    ("wunderlich W/L=0.1", "korte_twisted_wunderlich.toml", {"ribbon": {"width": 0.1}}),
    ("sadowsky corrected", "korte_twisted_sadowsky.toml", {"model": "sadowsky_corrected"}),
]

KEYS = ("end_force", "end_moment", "midspan_deflection", "max_abs_eta_prime_w")


def run_case(label, path, overrides, delta, angle_max, settings, out, elements):
    overrides = {**overrides, "mesh": {**overrides.get("mesh", {}), "elements": elements}}
    short, twist = stages(SCENES / path, overrides, delta, angle_max, 10, settings)
    t0 = time.perf_counter()
    rec = arclength_branch(short, twist, out, KEYS)
    rec.pop("diagram_data", None)
    rec = {"label": label, "scene": path, "overrides": {str(k): v for k, v in overrides.items()},
           "delta_over_L": delta, "angle_max": angle_max, "elements": elements,
           "continuation": settings, **rec, "wall_time_s": time.perf_counter() - t0}
    summarize(rec, "twist", ("end_moment", 0))
    rec["first_specials"] = first_specials(rec)
    print_branch(rec, label, elements, "twist", "twist = {:.6g} rad")
    for kind, sp in rec["first_specials"].items():
        if sp:
            slope = sp.get("max_abs_eta_prime_w")
            print(f"  {label} N={elements}: first {kind} of the main branch at twist "
                  f"{sp['twist']:.6g} rad, negative {sp['negative_before']} -> "
                  f"{sp['negative_after']}" + (f", max |eta' W| = {slope:.5f} of 2" if slope else ""))
    return rec


def first_specials(rec):
    """The main branch's first fold and first bifurcation (None if none): where a natural-
    parameter path stops, and where the straight-up branch loses stability."""
    main = [sp for sp in rec.get("specials", []) if sp["branch"] == 1]
    first = lambda kind: next((sp for sp in main if sp["kind"] == kind), None)
    return {"fold": first("fold"), "bifurcation": first("bifurcation")}


def mesh_table(runs):
    """Per case, the first fold and bifurcation on each mesh: whether they are converged."""
    for label in dict.fromkeys(r["label"] for r in runs):
        rows = [r for r in runs if r["label"] == label]
        cells = [f"N={r['elements']}: " + ", ".join(
            f"{k} {sp['twist']:.4f}" for k, sp in r.get("first_specials", {}).items() if sp)
            for r in rows]
        print(f"  {label}: first specials by mesh: " + "; ".join(cells))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="benchmarks/results/korte_branch.json")
    ap.add_argument("--delta", type=float, default=0.1)
    ap.add_argument("--cases", default="0,1,2,3")
    ap.add_argument("--meshes", default="48")
    ap.add_argument("--turns", type=float, default=1.0, help="the ramp's stop, turns x 2 pi")
    ap.add_argument("--ds", type=float, default=0.02)
    ap.add_argument("--ds-max", type=float, default=0.05)
    ap.add_argument("--max-points", type=int, default=60)
    ap.add_argument("--follow", default="1")
    ap.add_argument("--plots", default="benchmarks/results")
    args = ap.parse_args()
    settings = {"method": "arclength", "ds": args.ds, "ds_min": 1e-5, "ds_max": args.ds_max,
                "max_points": args.max_points, "t_min": -0.05, "t_max": 1.0,
                "follow": [int(x) for x in args.follow.split(",") if x]}
    angle_max = 2.0 * np.pi * args.turns
    runs = []
    work = Path(tempfile.mkdtemp(prefix="korte_branch_"))
    for i in (int(x) for x in args.cases.split(",")):
        label, path, ov = CASES[i]
        for n in (int(m) for m in args.meshes.split(",")):
            rec = run_case(label, path, ov, args.delta, angle_max, settings, work / f"{i}_{n}", n)
            runs.append(rec)
            if args.plots and rec.get("points"):
                slug = label.split()[0] + "".join(c for c in label.split("=")[-1] if c.isdigit())
                rec["diagram"] = plot(rec, Path(args.plots) / f"korte_{slug}_N{n}.png", "twist",
                                      "end_moment_0", "end rotation about e_x [rad]")
            write_results(args.out, {"benchmark": "clamped strip twisted about its axis at fixed "
                                     "shortening, pseudo-arclength continuation",
                                     "reference": "A. P. Korte, E. L. Starostin, G. H. M. van der "
                                                  "Heijden, Proc. R. Soc. A 467 (2011) 285-303",
                                     "runs": runs})
    mesh_table(runs)


if __name__ == "__main__":
    from fem_ribbon import logs
    logs.configure()  # stage 2's lines on the console
    main()
