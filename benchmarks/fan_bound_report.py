"""Gathers the runs of benchmarks/fan_bound.py (one json per case, mesh and bound) into
benchmarks/results/fan_bound.json: per run the main branch's first bifurcation and the first
fold after it, and the fits of those in the bound (np.polyfit against 1 − bound, (1 − bound) ln(1/(1 − bound))
and 1/ln(1/(1 − bound))) and in the mesh (the rate of the successive differences); a special the
continuation did not locate is left out of the fits (its interpolated estimate is kept).
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/fan_bound_report.py RUN.json ...
"""
import json
import sys
from pathlib import Path

import numpy as np

OUT = Path("benchmarks/results/fan_bound.json")


def thresholds(rec):
    """The first bifurcation of the main branch, and the first fold after it (None if none)."""
    sp = rec.get("specials", [])
    bif = next((s for s in sp if s["kind"] == "bifurcation"), None)
    after = [s for s in sp if s["kind"] == "fold" and (bif is None or sp.index(s) >= sp.index(bif))]
    return bif, (after[0] if after else None)


def interpolated(sp, pts):
    """For a bifurcation the continuation did not locate: the zero of the crossing eigenvalue
    (the lowest one of the larger count) by linear interpolation between the bracketing points."""
    a, b = (pts[i] for i in sp["between"])
    k = min(sp["negative_before"], sp["negative_after"])
    la, lb = a["lowest_eigenvalues"][k], b["lowest_eigenvalues"][k]
    return a["parameter"] + (b["parameter"] - a["parameter"]) * la / (la - lb)


def compact(rec):
    bif, fold = thresholds(rec)
    pts = rec.get("points", [])
    if bif is not None and not bif["located"]:
        bif = dict(bif, interpolated=interpolated(bif, pts))
    return {"case": rec["case"], "elements": rec["elements"], "bound": rec["bound"],
            "first_bifurcation": bif, "first_fold_after": fold,
            "specials": rec.get("specials", []), "stop_reason": rec.get("stop_reason"),
            "wall_time_s": rec.get("wall_time_s"), "points_count": len(pts),
            "parameter_reached": [min(p["parameter"] for p in pts), max(p["parameter"] for p in pts)]
            if pts else None,
            "max_active": max((p.get("active", 0) for p in pts), default=0),
            "points": [{k: p.get(k) for k in ("parameter", "negative", "tangent_t", "energy",
                                              "max_half_slope", "active", "S_active", "newton")}
                       for p in pts]}


def bound_fit(xs, bounds):
    """x against 1 − bound (linear, np.polyfit) and against 1/ln(1/(1 − bound)): intercepts
    (the bound → 1 limit) and the ratio of the successive differences."""
    b = np.asarray(bounds)
    x = np.asarray(xs)
    out = {"bounds": b.tolist(), "values": x.tolist()}
    if len(x) < 2:
        return out
    order = np.argsort(b)
    b, x = b[order], x[order]
    d = np.diff(x)
    out["differences"] = d.tolist()
    if len(x) >= 3 and d[1] != 0:
        # for bounds 0.99, 0.999, 0.9999: 10 like 1 − b, 6.5 like (1 − b) ln, 2 like 1/ln, 1 like ln
        out["difference_ratio"] = float(d[0] / d[1])
    # 1 − b: the admissible slope moves by that much; (1 − b) ln(1/(1 − b)): the energy
    # density's log at the bound times a curvature² that its reaction keeps O(1 − b);
    # 1/ln(1/(1 − b)): a curvature² held down only by the log (the slow case)
    for name, var in (("linear_in_1_minus_bound", 1.0 - b),
                      ("linear_in_1_minus_bound_times_log", (1.0 - b) * np.log(1.0 / (1.0 - b))),
                      ("linear_in_inverse_log", 1.0 / np.log(1.0 / (1.0 - b)))):
        deg = 1
        coef = np.polyfit(var, x, deg)
        res = x - np.polyval(coef, var)
        out[name] = {"limit": float(coef[-1]), "slope": float(coef[0]),
                     "max_residual": float(np.abs(res).max())}
    return out


def mesh_fit(xs, meshes):
    """Rate q of the successive differences (np.polyfit of log|dx| on log N) and a Richardson
    limit from the two finest meshes with that rate; the error bar is the finest difference."""
    n, x = np.asarray(meshes, float), np.asarray(xs)
    out = {"meshes": n.tolist(), "values": x.tolist()}
    if len(x) < 2:
        return out
    d = np.diff(x)
    out["differences"] = d.tolist()
    if len(x) >= 3 and np.all(d != 0):
        q = -np.polyfit(np.log(n[1:]), np.log(np.abs(d)), 1)[0]
        out["rate"] = float(q)
        out["monotone"] = bool(np.all(np.sign(d) == np.sign(d[0])))
        if out["monotone"] and q > 0:
            ratio = (n[-1] / n[-2]) ** q
            out["richardson_limit"] = float(x[-1] + d[-1] / (ratio - 1.0))
            out["error_bar"] = float(abs(d[-1] / (ratio - 1.0)))
    return out


def main(paths):
    runs = [compact(json.loads(Path(p).read_text())) for p in paths]
    runs.sort(key=lambda r: (r["case"], r["elements"], r["bound"]))
    fits = {}
    for case in sorted({r["case"] for r in runs}):
        mine = [r for r in runs if r["case"] == case]
        for key in ("first_bifurcation", "first_fold_after"):
            for n in sorted({r["elements"] for r in mine}):
                rows = [r for r in mine if r["elements"] == n and r[key] and r[key]["located"]]
                fits[f"{case} {key} N={n} vs bound"] = bound_fit(
                    [r[key]["parameter"] for r in rows], [r["bound"] for r in rows])
            for b in sorted({r["bound"] for r in mine}):
                rows = sorted((r for r in mine if r["bound"] == b and r[key] and r[key]["located"]),
                              key=lambda r: r["elements"])
                fits[f"{case} {key} bound={b} vs N"] = mesh_fit(
                    [r[key]["parameter"] for r in rows], [r["elements"] for r in rows])
    OUT.write_text(json.dumps({
        "benchmark": "issue #10 benchmarks 3 and 4 with mesh.eta_slope = 'bounded' (the fan "
                     "|eta' W| -> 2 as an active bound), P2, pseudo-arclength continuation with "
                     "the active-set corrector (fem_ribbon.problem)",
        "cases": {"korte": "Korte's clamped twisted strip, W/L = 0.05, Delta/L = 0.1, parameter: "
                           "end rotation [rad]",
                  "snap": "lateral snap-through, W/L = 0.1, Delta/L = 0.2, parameter: d/L"},
        "driver": "benchmarks/fan_bound.py", "fits": fits, "runs": runs}, indent=1))
    for k, v in fits.items():
        print(k, {a: b for a, b in v.items() if a not in ("bounds", "meshes")})


if __name__ == "__main__":
    main(sys.argv[1:])
