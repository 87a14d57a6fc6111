"""Gathers the Wunderlich runs of the lateral snap-through towards W -> 0 (issue #10,
benchmark 3; benchmarks/snap_through_bounded.py, main branch to its first bifurcation d_b, on
uniform and graded meshes) into benchmarks/results/snap_through_wlimit.json: per run d_b, the
fold after it, where the fans sit there, the energy E/(D W) at d = 0.1 and 0.2; per width the
finest mesh's d_b with its mesh error bar; and the fits of d_b(W) -> W = 0 (the Sadowsky limit).
    PYTHONPATH=$PWD:$PWD/benchmarks /work/main/.venv/bin/python benchmarks/snap_through_wlimit_report.py
"""
import json
from pathlib import Path

import numpy as np
from scipy.optimize import curve_fit

RES = Path("benchmarks/results")
BOUNDED = RES / "snap_bounded_runs"
SADOWSKY = RES / "snap_sadowsky_runs"
OUT = RES / "snap_through_wlimit.json"
D_TABLE = (0.1, 0.2)
# the widths fitted: 0.15 has one mesh only; 0.00625 is not resolved on the meshes run (its
# fan, W wide, travels over 0.25 ... 0.22 as d grows, out of the graded zone: N = 192 folds
# spuriously at d = 0.155, N = 384 has no located bifurcation up to its last point)
FIT_WIDTHS = (0.0125, 0.025, 0.05, 0.1, 0.2)
# (W/L, elements, family, file): family "uniform", or "graded" (mesh.grading = 2 towards the
# clamps' neighbourhood S = 0.002, 0.998 and the fans near d_b, the run's refine_at); runs
# graded towards the fans only ("fans only") coarsen the clamps' boundary layer
RUNS = [
    (0.2, 96, "uniform", BOUNDED / "wunderlich02_N96.json"),
    (0.2, 192, "uniform", BOUNDED / "wunderlich02_N192.json"),
    (0.15, 96, "uniform", BOUNDED / "wunderlich015_N96.json"),
    (0.1, 96, "uniform", BOUNDED / "wunderlich01_N96.json"),
    (0.1, 192, "uniform", BOUNDED / "wunderlich01_N192.json"),
    (0.05, 96, "uniform", BOUNDED / "wunderlich005_N96.json"),
    (0.05, 192, "uniform", BOUNDED / "wunderlich005_N192.json"),
    (0.05, 192, "graded", BOUNDED / "wunderlich005_N192_g2c.json"),
    (0.05, 384, "graded", BOUNDED / "wunderlich005_N384_g2c.json"),
    (0.025, 192, "uniform", BOUNDED / "wunderlich0025_N192.json"),
    (0.025, 384, "uniform", SADOWSKY / "wunderlich0025_N384.json"),
    (0.025, 192, "fans only", BOUNDED / "wunderlich0025_N192_g2.json"),
    (0.025, 192, "graded", BOUNDED / "wunderlich0025_N192_g2c.json"),
    (0.025, 384, "graded", BOUNDED / "wunderlich0025_N384_g2c.json"),
    (0.0125, 384, "uniform", SADOWSKY / "wunderlich00125_N384.json"),
    (0.0125, 192, "graded", BOUNDED / "wunderlich00125_N192_g2c.json"),
    (0.0125, 384, "graded", BOUNDED / "wunderlich00125_N384_g2c.json"),
    (0.0125, 384, "graded", BOUNDED / "wunderlich00125_N384_g2c223.json"),
    (0.0125, 512, "graded", BOUNDED / "wunderlich00125_N512_g2c.json"),
    (0.00625, 192, "graded", BOUNDED / "wunderlich000625_N192_g2c220.json"),
    (0.00625, 384, "graded", BOUNDED / "wunderlich000625_N384_g2c235.json"),
]


def first_bifurcation(r):
    """The main branch's first located bifurcation 0 -> 1, and the fold right after it."""
    sp = [s for s in r["specials"] if s["branch"] == 1]
    bif = next((s for s in sp if s["kind"] == "bifurcation" and s["negative_before"] == 0
                and s["located"]), None)
    fold = next((s for s in sp if s["kind"] == "fold" and bif is not None
                 and s["d_over_L"] >= bif["d_over_L"] - 1e-3), None)
    return bif, fold


def main_stretch(r):
    """The main branch's points up to its first turn back in d."""
    pts = [p for p in r["points"] if p["branch"] == 1]
    d = np.array([p["d_over_L"] for p in pts])
    turn = np.flatnonzero(np.diff(d) < 0)
    return pts[:turn[0] + 1] if len(turn) else pts


def fan_at(pts, d_b):
    """The fans' place (S/L of the largest |eta' W| per half), extent and, for the left one, its
    run of cells [first, last] (S/L), at the last point before d_b (None for runs without the
    fan observables)."""
    before = [p for p in pts if p["d_over_L"] <= d_b]
    p = before[-1] if before else pts[-1]
    if "fans" not in p:
        return None
    left = min(p["fans"], key=lambda f: abs(f[3] - 0.25), default=None)
    clamp = min(p["fans"], key=lambda f: f[0], default=None)
    return {"d_over_L": p["d_over_L"], **{k: p[k] for k in p if k.startswith("fan_")},
            "left_run": left[:2] if left else None,
            "clamp_run": clamp[:2] if clamp and clamp[0] < 0.05 else None}


def element_sizes(r, fan):
    """h/L, the largest over the left fan's run of cells (uniform: 1/N), and over the first
    0.01 L (the clamp's layer), of the run's mesh."""
    from fem_ribbon.formulation import graded_vertices
    n, c, p = r["elements"], r.get("refine_at"), r.get("grading") or 1.0
    v = graded_vertices(n, 1.0, c, p) if c is not None and p != 1.0 else None
    v = np.asarray(np.linspace(0.0, 1.0, n + 1) if v is None else v)
    h, mid = np.diff(v), 0.5 * (v[1:] + v[:-1])
    a, b = fan["left_run"] if fan and fan.get("left_run") else (0.22, 0.24)
    return float(h[(mid >= a - 1e-12) & (mid <= b + 1e-12)].max()), float(h[mid < 0.01].max())


def summary(width, elements, family, path):
    """One run's d_b, fold, fans, element sizes and energies at D_TABLE."""
    r = json.loads(path.read_text())
    bif, fold = first_bifurcation(r)
    pts = main_stretch(r)
    d = np.array([p["d_over_L"] for p in pts])
    E = np.array([p["energy"] for p in pts]) / width  # E/(D W), D = 1 N m, L = 1 m
    fan = fan_at(pts, bif["d_over_L"]) if bif else None
    h_fan, h_clamp = element_sizes(r, fan)
    row = {"width": width, "elements": elements, "family": family,
           "refine_at": r.get("refine_at"), "grading": r.get("grading"), "file": str(path),
           "h_fan_over_W": h_fan / width, "h_clamp_over_W": h_clamp / width,
           "d_b": bif["d_over_L"] if bif else None, "d_b_error": bif["error"] if bif else None,
           "fold_after": fold["d_over_L"] if fold else None, "fan_at_d_b": fan,
           "energy_at": {f"{x:g}": (float(np.interp(x, d, E)) if d[-1] >= x else None)
                         for x in D_TABLE},
           "d_reached": float(d[-1]), "wall_time_s": r.get("wall_time_s"),
           "stop": [b["stop_reason"] for b in r["branches"]][:1]}
    return row


def per_width(rows):
    """Per width: d_b of the best resolved run (most elements, then smallest h at the fan) of
    the best family there (graded, else uniform), with a mesh error bar."""
    out = {}
    for w in sorted({r["width"] for r in rows}):
        rs = [r for r in rows if r["width"] == w and r["d_b"] is not None]
        for family in ("graded", "uniform"):
            fam = sorted((r for r in rs if r["family"] == family),
                         key=lambda r: (-r["elements"], r["h_fan_over_W"]))
            if fam:
                break
        if not rs:
            continue
        # the error bar: the largest change from the best run to the family's runs with at
        # least half its elements (the mesh halved, or the grading's centre moved)
        others = [r for r in fam[1:] if 2 * r["elements"] >= fam[0]["elements"]]
        err = max(abs(fam[0]["d_b"] - r["d_b"]) for r in others) if others else None
        spread = [r["d_b"] for r in fam]
        out[w] = {"d_b": fam[0]["d_b"], "mesh_error": err, "family": family,
                  "family_range": [min(spread), max(spread)],
                  "h_fan_over_W": [r["h_fan_over_W"] for r in fam[:2]],
                  "finest": fam[0]["file"],
                  "meshes": [(r["elements"], r["family"], r["d_b"]) for r in rs]}
    return out


def power_fit(W, d, sigma):
    """d_b = a − b W^p, weighted by the mesh errors."""
    (a, b, p), cov = curve_fit(lambda w, a, b, p: a - b * w ** p, W, d, p0=(0.3, 0.4, 0.5),
                               sigma=sigma, absolute_sigma=False, maxfev=20000)
    return {"a": float(a), "b": float(b), "p": float(p),
            "a_std": float(np.sqrt(cov[0, 0])), "p_std": float(np.sqrt(cov[2, 2])),
            "max_residual": float(np.max(np.abs(a - b * W ** p - d)))}


def fixed_power(W, d, p):
    """Least squares d_b = a − b W^p for a given p (np.polyfit in W^p)."""
    b, a = np.polyfit(W ** p, d, 1)
    return {"p": p, "a": float(a), "max_residual": float(np.max(np.abs(a + b * W ** p - d)))}


def halving(W, d):
    """For widths halving: the exponents p_k = log2(Δ_k / Δ_k+1) of the successive differences,
    and the geometric (Aitken) limit d_b(W_min) + Δ_last r / (1 − r), r = Δ_last / Δ_prev."""
    order = np.argsort(W)[::-1]
    W, d = W[order], d[order]
    keep = [0]
    for i in range(1, len(W)):  # only the exact halvings
        if np.isclose(W[i], W[keep[-1]] / 2.0):
            keep.append(i)
    W, d = W[keep], d[keep]
    D = np.diff(d)
    p = [float(np.log2(D[k] / D[k + 1])) if D[k] * D[k + 1] > 0 else None
         for k in range(len(D) - 1)]
    r = D[-1] / D[-2] if len(D) > 1 else np.nan
    return {"widths": W.tolist(), "d_b": d.tolist(), "differences": D.tolist(), "p": p,
            "aitken_limit": float(d[-1] + D[-1] * r / (1.0 - r)) if abs(r) < 1 else None}


def loglog(W, d, a):
    """np.polyfit of log(a − d_b) against log W for a given limit a: the slope is p."""
    ok = a - d > 0
    p, c = np.polyfit(np.log(W[ok]), np.log(a - d[ok]), 1)
    return {"a": float(a), "p": float(p), "b": float(np.exp(c))}


def fits(table, narrowest=None):
    """The fits of d_b(W) to W = 0, and their spread over the data shifted by ± mesh errors
    and with an end point dropped."""
    ws = sorted(table)[:narrowest] if narrowest else sorted(table)
    W = np.array(ws)
    d = np.array([table[w]["d_b"] for w in ws])
    e = np.array([table[w]["mesh_error"] or 2e-3 for w in ws])
    sigma = np.maximum(e, 1e-4)
    out = {"widths": ws, "d_b": d.tolist(), "mesh_error": e.tolist(),
           "power": power_fit(W, d, sigma),
           "sqrt": fixed_power(W, d, 0.5), "linear": fixed_power(W, d, 1.0),
           "linear_3_narrowest": fixed_power(W[:3], d[:3], 1.0),
           "quadratic_4_narrowest_at_0": float(np.polyfit(W[:4], d[:4], 2)[-1]),
           "halving": halving(W, d)}
    out["loglog"] = loglog(W, d, out["power"]["a"])
    spread = []
    for k in range(len(W)):  # shift one point by ± its error ...
        for s in (-1.0, 1.0):
            dd = d.copy()
            dd[k] += s * e[k]
            spread.append(("shift", ws[k], s, _safe_a(W, dd, sigma)))
    for k in (0, len(W) - 1):  # ... or drop an end point
        m = np.arange(len(W)) != k
        spread.append(("drop", ws[k], 0, _safe_a(W[m], d[m], sigma[m])))
    a = [x[3][0] for x in spread if x[3] is not None]
    out["spread"] = {"a_min": float(min(a)), "a_max": float(max(a)), "cases": spread}
    return out


def _safe_a(W, d, sigma):
    """power_fit's (a, p), None where it does not converge."""
    try:
        f = power_fit(W, d, sigma)
    except RuntimeError:
        return None
    return (f["a"], f["p"])


def main():
    rows = [summary(*run) for run in RUNS if run[3].exists()]
    rows = [r for r in rows if r["d_b"] is not None] + [r for r in rows if r["d_b"] is None]
    table = per_width(rows)
    out = {"runs": rows, "d_b": {f"{w:g}": v for w, v in table.items()}}
    narrow = {w: v for w, v in table.items() if w in FIT_WIDTHS}
    out["fit"] = fits(narrow)
    OUT.write_text(json.dumps(out, indent=1))
    for r in rows:
        print(r["width"], r["elements"], r["family"], r["d_b"], r["fold_after"],
              (r["fan_at_d_b"] or {}).get("fan_left_S"), round(r["h_fan_over_W"], 3),
              round(r["h_clamp_over_W"], 3), r["energy_at"])
    print(json.dumps({k: v for k, v in out["fit"].items() if k != "spread"}, indent=1))
    print(out["fit"]["spread"]["a_min"], out["fit"]["spread"]["a_max"])


if __name__ == "__main__":
    main()
