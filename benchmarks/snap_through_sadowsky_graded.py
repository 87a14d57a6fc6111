"""Gathers the angle-formulation Sadowsky runs on graded meshes (and their uniform controls) of
the lateral snap-through (benchmarks/snap_through_sadowsky.py --refine-at ... --grading ...,
benchmarks/results/snap_sadowsky_runs/angle_graded_*.json, angle_uniform_*.json) into
benchmarks/results/snap_through_sadowsky_graded.json: per run d_b (the main branch's first
located special with a count 0 on one side), the sign change of omega1 near L/4 just before it
(S, inside an element or at a node, the element), the elements that held it along the branch,
the fixed-d energies E/(D W) and R_y/(D W/L²); per family (same centres and power) the
successive differences of d_b, their fitted rate (np.polyfit on log |d_b(N) − d_b(2N)|) and a
Richardson extrapolation where the rate is positive.
    PYTHONPATH=$PWD /work/main/.venv/bin/python benchmarks/snap_through_sadowsky_graded.py
"""
import json
from pathlib import Path

import numpy as np

from fem_ribbon.formulation import graded_vertices

RUNS = Path("benchmarks/results/snap_sadowsky_runs")
OUT = Path("benchmarks/results/snap_through_sadowsky_graded.json")
DW = 0.05  # D W [N m²] of the scene (snap_through_sadowsky.toml)


def vertices(r):
    v = graded_vertices(r["elements"], 1.0, r.get("refine_at"), r.get("grading") or 1.0)
    return np.linspace(0.0, 1.0, r["elements"] + 1) if v is None else np.asarray(v)


def first_half(point):
    """The sign changes of omega1 in S < L/2 of a point row."""
    return [c for c in point.get("crossings", []) if c["S"] < 0.5]


def threshold(r):
    """The first located special of the main branch with count 0 on one side, or None."""
    sp = [s for s in r["specials"] if s["branch"] == 1 and s["located"]
          and 0 in (s["negative_before"], s["negative_after"])]
    return min(sp, key=lambda s: s["d_over_L"], default=None)


def summary(path):
    r = json.loads(path.read_text())
    v = vertices(r)
    pts = [p for p in r["points"] if p["branch"] == 1]
    sp = threshold(r)
    held = sorted({int(np.searchsorted(v, c["S"], side="right") - 1) if c["inside"]
                   else f"node {c['S']:.5f}" for p in pts for c in first_half(p)}, key=str)
    out = {"file": path.name, "elements": r["elements"], "refine_at": r.get("refine_at"),
           "grading": r.get("grading"), "stage1_elements": r.get("stage1_elements"),
           "start_d": r.get("start_d"), "wall_time_s": round(r["wall_time_s"], 1),
           "d_b": sp and sp["d_over_L"], "d_b_kind": sp and (f"{sp['kind']} {sp['negative_before']}"
                                                              f" -> {sp['negative_after']}"),
           "largest_d": max(p["d_over_L"] for p in pts),
           "held_by": [h if isinstance(h, str) else [round(v[h], 5), round(v[h + 1], 5)]
                       for h in held],
           "fixed_d": {f"{row['d_over_L']:g}": {"E_over_DW": row.get("E_over_DW"),
                                               "R_y_over_DW": row.get("end_force_y", 0.0) / DW,
                                               "crossing_S": [c["S"] for c in first_half(row)],
                                               "M1_zeros": row.get("M1_zeros")}
                       for row in r.get("fixed_d", []) if "failure" not in row}}
    if sp:
        before = pts[sp["between"][0]]
        out["at_d_b"] = {"d": before["d_over_L"], "crossings": first_half(before),
                         "min_abs_cos_theta": before["min_abs_cos_theta"],
                         "max_abs_theta": before["max_abs_theta"],
                         "negative": before["negative"]}
    return out


def family_fit(rows):
    """Successive differences of d_b over N, N doubling; their rate and a Richardson limit."""
    rows = sorted((r for r in rows if r["d_b"] is not None), key=lambda r: r["elements"])
    N = np.array([r["elements"] for r in rows], float)
    d = np.array([r["d_b"] for r in rows])
    out = {"elements": N.astype(int).tolist(), "d_b": d.tolist()}
    if len(d) < 3:
        return out
    diff = np.abs(np.diff(d))
    rate = -np.polyfit(np.log(N[:-1]), np.log(diff), 1)[0]  # diff ~ N^-rate
    out.update(differences=diff.tolist(), rate=float(rate))
    if rate > 0:
        ratio = 2.0 ** rate
        out["richardson"] = float(d[-1] + (d[-1] - d[-2]) / (ratio - 1.0))
        out["richardson_error"] = float(abs(d[-1] - d[-2]) / (ratio - 1.0))
    return out


def main():
    runs = [summary(p) for p in sorted(RUNS.glob("angle_graded_*.json"))
            + sorted(RUNS.glob("angle_uniform_*.json"))]
    families = {}
    for r in runs:
        key = f"refine_at={r['refine_at']} grading={r['grading']}"
        families.setdefault(key, []).append(r)
    OUT.write_text(json.dumps({"runs": runs, "families": {k: family_fit(v)
                                                          for k, v in families.items()}},
                              indent=1))
    for r in runs:
        print(f"{r['file']:40s} d_b = {r['d_b']}  ({r['d_b_kind']})  held by {r['held_by']}")
    for k, v in json.loads(OUT.read_text())["families"].items():
        print(k, v)


if __name__ == "__main__":
    main()
