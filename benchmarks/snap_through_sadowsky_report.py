"""Gathers the Sadowsky-limit runs of the lateral snap-through (benchmarks/snap_through_sadowsky.py,
benchmarks/results/snap_sadowsky_runs/) and the Wunderlich runs towards W -> 0
(snap_through_bounded.py, in snap_sadowsky_runs/ and snap_bounded_runs/) into
benchmarks/results/snap_through_sadowsky.json: per run the located specials of the main
branch and the energy E/(D W) and lateral force R_y/(D W/L²) at fixed d; the fits of the
Wunderlich d_b(W).  A run stopped by hand (no json) has its specials read from its log.
    PYTHONPATH=$PWD:$PWD/benchmarks /work/main/.venv/bin/python benchmarks/snap_through_sadowsky_report.py
"""
import json
import re
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

RES = Path("benchmarks/results")
RUNS = RES / "snap_sadowsky_runs"
OUT = RES / "snap_through_sadowsky.json"
D_MAX = 0.57  # d/L at t = 1 in both drivers
D_TABLE = (0.05, 0.1, 0.15, 0.2, 0.24)
# the Wunderlich d_b(W) on the finest mesh run (width: file)
WUNDERLICH = {0.025: RUNS / "wunderlich0025_N384.json", 0.05: RES / "snap_bounded_runs/wunderlich005_N192.json",
              0.1: RES / "snap_bounded_runs/wunderlich01_N192.json",
              0.15: RES / "snap_bounded_runs/wunderlich015_N96.json",
              0.2: RES / "snap_bounded_runs/wunderlich02_N192.json"}
COARSER = {0.025: RUNS / "wunderlich0025_N192.json", 0.05: RES / "snap_bounded_runs/wunderlich005_N96.json",
           0.1: RES / "snap_bounded_runs/wunderlich01_N96.json",
           0.2: RES / "snap_bounded_runs/wunderlich02_N96.json"}
# narrower than the fan is resolved (h/W = 0.42, where W/L = 0.05 was still off by 7e-3): kept
# out of the fit
UNRESOLVED = {0.0125: RUNS / "wunderlich00125_N384.json"}
SPECIAL = re.compile(r"(fold|bifurcation) \d+ at t = (\S+) \(± (\S+)\), negative eigenvalues (\d+) -> (\d+)")


def from_log(path):
    """The specials of a run's log, each with the branch of the point logged before it."""
    out, branch, previous = [], 1, ""
    for line in path.read_text().splitlines():
        m = re.match(r"\s*branch (\d+) point", line)
        if m:
            branch = int(m.group(1))
        m = SPECIAL.search(line)
        if m:
            out.append({"kind": m.group(1), "branch": branch, "d_over_L": float(m.group(2)) * D_MAX,
                        "error": float(m.group(3)) * D_MAX, "negative_before": int(m.group(4)),
                        "negative_after": int(m.group(5)),
                        "located": "not located" not in previous})
        previous = line
    return out


def at_d(r, width):
    """E/(D W) and R_y/(D W/L²) on the main branch's first monotone stretch, at D_TABLE."""
    pts = [p for p in r["points"] if p["branch"] == 1]
    d = np.array([p["d_over_L"] for p in pts])
    turn = np.flatnonzero(np.diff(d) < 0)
    n = turn[0] + 1 if len(turn) else len(d)
    E = np.array([p["energy"] for p in pts[:n]]) / width
    F = np.array([p["end_force_y"] for p in pts[:n]]) / width
    return {f"{x:g}": ([float(np.interp(x, d[:n], E)), float(np.interp(x, d[:n], F))]
                       if x <= d[:n].max() else None) for x in D_TABLE}


def first_bifurcation(specials):
    return next((sp["d_over_L"] for sp in specials if sp["branch"] == 1
                 and sp["kind"] == "bifurcation" and sp["located"]), None)


def record(path):
    r = json.loads(path.read_text())
    width = r.get("width") or 0.05
    name = path.stem
    row = {"run": name, "case": r["case"], "variable": r.get("variable"),
           "width": width, "elements": r["elements"], "wall_time_s": r.get("wall_time_s"),
           "branches": r.get("branches"), "specials": r.get("specials"),
           "d_b": first_bifurcation(r.get("specials", [])), "at_d": at_d(r, width)}
    main = [p for p in r["points"] if p["branch"] == 1]
    row["main_counts"] = [(p["d_over_L"], p["negative"]) for p in main]
    if main and "jumps" in main[-1]:
        row["jumps_last"] = main[-1]["jumps"]
    return row


def fits(d_b):
    """d_b(W) = a − b W^p (least squares), and the quadratic in W, over the finest runs."""
    W = np.array(sorted(d_b))
    d = np.array([d_b[w] for w in W])
    (a, b, p), cov = curve_fit(lambda w, a, b, p: a - b * w**p, W, d, p0=(0.3, 0.4, 0.5))
    err = np.sqrt(np.diag(cov))
    return {"widths": W.tolist(), "d_b": d.tolist(),
            "power": {"a": a, "b": b, "p": p, "a_error": err[0], "p_error": err[2],
                      "max_residual": float(np.abs(a - b * W**p - d).max())},
            "quadratic_at_0": float(np.polyfit(W, d, 2)[-1]),
            "quadratic_three_narrowest_at_0": float(np.polyfit(W[:3], d[:3], 2)[-1])}


def main():
    runs = [record(f) for f in sorted(RUNS.glob("*.json"))]
    for log in sorted(RUNS.glob("*.log")):
        if not log.with_suffix(".json").exists():
            sps = from_log(log)
            if sps:
                runs.append({"run": log.stem, "from_log": True, "specials": sps,
                             "d_b": first_bifurcation(sps)})
    wunder = {w: first_bifurcation(json.loads(f.read_text())["specials"])
              for w, f in WUNDERLICH.items() if f.exists()}
    coarse = {w: first_bifurcation(json.loads(f.read_text())["specials"])
              for w, f in COARSER.items() if f.exists()}
    out = {"benchmark": "lateral snap-through (issue #10, benchmark 3) in Sadowsky's limit, "
                        "Delta/L = 0.2: benchmarks/results/snap_through_sadowsky.md",
           "drivers": "benchmarks/snap_through_sadowsky.py, benchmarks/snap_through_bounded.py",
           "runs": runs,
           "wunderlich_d_b": {"finest": {f"{w:g}": v for w, v in wunder.items()},
                              "coarser": {f"{w:g}": v for w, v in coarse.items()},
                              "mesh_difference": {f"{w:g}": abs(wunder[w] - coarse[w])
                                                  for w in coarse if w in wunder}},
           "wunderlich_fit": fits(wunder),
           "wunderlich_d_b_unresolved": {f"{w:g}": first_bifurcation(json.loads(f.read_text())["specials"])
                                         for w, f in UNRESOLVED.items() if f.exists()}}
    OUT.write_text(json.dumps(out, indent=1))
    for r in runs:
        print(r["run"], "d_b =", r["d_b"], [(sp["kind"], round(sp["d_over_L"], 6),
              sp["negative_before"], sp["negative_after"]) for sp in r["specials"]
              if sp["branch"] == 1][:4])
        if "at_d" in r:
            print("   E/(DW), R_y:", {k: v and [round(x, 3) for x in v] for k, v in r["at_d"].items()})
    print(json.dumps(out["wunderlich_d_b"], indent=1))
    print(json.dumps(out["wunderlich_fit"], indent=1))
    print("unresolved:", out["wunderlich_d_b_unresolved"])


if __name__ == "__main__":
    main()
