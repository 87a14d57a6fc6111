"""Gathers benchmarks/results/snap_bounded_runs/*.json (benchmarks/snap_through_bounded.py)
into benchmarks/results/snap_through_bounded.json: per run the specials and branch stops, per
case the thresholds on two meshes and their difference; and draws the bifurcation diagram
(lateral end force R_y against d/L, stable solid, unstable dashed) of every run.  The runs in
snap_symmetric_runs/ (driver --symmetric: with the S family through d*, branches 3 and 4)
replace those of the same case, width and mesh in snap_bounded_runs/.
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/snap_through_bounded_report.py
"""
import json
from pathlib import Path

import numpy as np

RUNS = Path("benchmarks/results/snap_bounded_runs")
SYMMETRIC_RUNS = Path("benchmarks/results/snap_symmetric_runs")
BRANCH_NAMES = {1: "main", 2: "emanating", 3: "S family up", 4: "S family down"}
OUT = Path("benchmarks/results/snap_through_bounded.json")
PNG = Path("benchmarks/results/snap_through_bounded.png")


def label(r):
    return r["case"] + (f" W/L={r['width']:g}" if r.get("width") else "")


def force_unit(r):
    """B/L^2 [N] of a run: D W for the ribbons (D = 1 N m, L = 1 m), B1 = 1 N m^2 for the rod."""
    return {"rod": 1.0, "sadowsky": 0.05}.get(r["case"], r.get("width") or 1.0)


def thresholds(r):
    """Per branch: the located specials (d/L, kind, count change) in the order met."""
    out = {}
    for sp in r.get("specials", []):
        out.setdefault(sp["branch"], []).append(
            {"kind": sp["kind"], "d_over_L": sp["d_over_L"],
             "count": [sp["negative_before"], sp["negative_after"]], "located": sp["located"]})
    return out


def counts_along(r, branch):
    """The runs of equal negative count along a branch: (count, d/L first, d/L last)."""
    pts = [p for p in r["points"] if p["branch"] == branch]
    runs = []
    for p in pts:
        if runs and runs[-1][0] == p["negative"]:
            runs[-1][2] = p["d_over_L"]
        else:
            runs.append([p["negative"], p["d_over_L"], p["d_over_L"]])
    return runs


def summary(r):
    """The thresholds of one run: d_b, the main branch's first bifurcation; d_f, the emanating
    branch's fold where it restabilises (1 -> 0, below d_b: a subcritical pitchfork); d_star,
    the emanating branch's largest d, at its mirror-symmetric state (z_mid = 0), from the located
    fold there if any, else its largest point; whether that state was reached."""
    sps = r.get("specials", [])
    bif = next((sp for sp in sps if sp["branch"] == 1 and sp["kind"] == "bifurcation"), None)
    out = {"d_b": bif and bif["d_over_L"], "d_f": None, "d_star": None, "mirror_reached": None}
    pts = [p for p in r["points"] if p["branch"] == 2]
    if not (bif and pts):
        return out
    below = [sp for sp in sps if sp["branch"] == 2 and sp["kind"] == "fold" and sp["located"]
             and sp["negative_before"] == 1 and sp["negative_after"] == 0
             and sp["d_over_L"] < bif["d_over_L"] - 5e-3]
    out["d_f"] = below[0]["d_over_L"] if below else None
    z = [p.get("z_mid") for p in pts]
    top = max(pts, key=lambda p: p["d_over_L"])
    near = [sp["d_over_L"] for sp in sps if sp["branch"] == 2 and sp["kind"] == "fold"
            and sp["located"] and abs(sp["d_over_L"] - top["d_over_L"]) < 2e-3]
    out["d_star"] = max(near + [top["d_over_L"]])
    if None not in z:
        out["mirror_reached"] = bool(any(a * b <= 0.0 for a, b in zip(z, z[1:])))
    out.update(symmetric_summary(r))
    return out


def symmetric_summary(r):
    """The S family's thresholds (branches 3, up from d*, and 4, down from it): d_star_S, its
    located crossing of d* (a count change 0 <-> 1 within 5e-3 of branch 2's largest d); d_fold_S, its first fold going up (the
    largest d of the stable S state: past it the strip snaps again) with the count change
    there and any bifurcation beside it; its counts; its largest symmetry defect."""
    pts3 = [p for p in r["points"] if p["branch"] == 3]
    if not pts3:
        return {}
    sps = r.get("specials", [])
    # the crossing of d*: on branch 4 if branch 3 started above d* (from the located fold),
    # on branch 3 if it started below (from past an unlocated fold that is a minimum in d)
    d2 = max([p["d_over_L"] for p in r["points"] if p["branch"] == 2], default=np.nan)
    cross = [sp for sp in sps if sp["branch"] in (3, 4) and sp["kind"] == "bifurcation"
             and sp["located"] and abs(sp["d_over_L"] - d2) < 5e-3]
    folds = [sp for sp in sps if sp["branch"] == 3 and sp["kind"] == "fold"]
    first = folds[0] if folds else None
    beside = [sp for sp in sps if sp["branch"] == 3 and sp["kind"] == "bifurcation" and first
              and abs(sp["d_over_L"] - first["d_over_L"]) < 1e-3]
    pts = pts3 + [p for p in r["points"] if p["branch"] == 4]
    return {"d_star_S": cross[0]["d_over_L"] if cross else None,
            "d_fold_S": first and first["d_over_L"],
            "fold_S_count": first and [first["negative_before"], first["negative_after"]],
            "fold_S_located": first and first["located"],
            "bifurcation_beside_fold_S": [[sp["d_over_L"], sp["negative_before"],
                                           sp["negative_after"]] for sp in beside],
            "R_y_at_fold_S": first and first.get("end_force_y"),
            "S_max_d": max(p["d_over_L"] for p in pts3),
            "S_counts_up": counts_along(r, 3), "S_counts_down": counts_along(r, 4),
            "S_max_odd_defect": max(p.get("z_odd_defect", np.nan) for p in pts)}


def plot(records):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    groups = {}
    for r in records:
        groups.setdefault(label(r), []).append(r)
    n = len(groups)
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.6 * cols, 4.6 * rows), dpi=110, squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for ax, (name, rs) in zip(axes.flat, sorted(groups.items())):
        for k, r in enumerate(sorted(rs, key=lambda r: r["elements"])):
            for b in sorted({p["branch"] for p in r["points"]}):
                pts = [p for p in r["points"] if p["branch"] == b]
                X = np.array([p["d_over_L"] for p in pts])
                Y = np.array([p["end_force_y"] for p in pts]) / force_unit(r)
                colour = f"C{(4 * k + b - 1) % 10}"
                for i in range(len(pts) - 1):
                    stable = pts[i]["negative"] == 0 and pts[i + 1]["negative"] == 0
                    ax.plot(X[i:i + 2], Y[i:i + 2], "-" if stable else "--", color=colour,
                            lw=1.4, label=f"N={r['elements']} {BRANCH_NAMES.get(b, b)}"
                            if i == 0 else None)
            for sp in r["specials"]:
                if sp.get("end_force_y") is not None:
                    ax.plot([sp["d_over_L"]], [sp["end_force_y"] / force_unit(r)],
                            "o" if sp["kind"] == "fold" else "x", color="k", mfc="none", ms=6)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("d/L")
        ax.set_ylabel("R_y [B/L²]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    fig.suptitle("lateral snap-through: solid stable, dashed unstable, x bifurcation, o fold",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(PNG)
    plt.close(fig)


def main():
    symmetric = {f.name: f for f in sorted(SYMMETRIC_RUNS.glob("*.json"))}
    files = [symmetric.pop(f.name, f) for f in sorted(RUNS.glob("*.json"))] + list(symmetric.values())
    records = [json.loads(f.read_text()) for f in files]
    for r, f in zip(records, files):
        r["source"] = str(f)
    runs = []
    for r in records:
        row = {k: r.get(k) for k in ("case", "width", "bound", "elements", "delta_over_L",
                                     "d_max", "wall_time_s", "stage1_failure", "source")}
        row["specials"] = thresholds(r)
        row["branches"] = r.get("branches", [])
        row["count_runs"] = {b["number"]: counts_along(r, b["number"]) for b in r.get("branches", [])}
        row["failed_steps"] = r.get("failed_steps", [])
        row["thresholds"] = summary(r)
        row["points"] = r.get("points", [])
        runs.append(row)
        print(label(r), "N =", r["elements"], f"[{r.get('wall_time_s', 0):.0f} s]", row["thresholds"])
        for b, sps in row["specials"].items():
            for sp in sps:
                print(f"   branch {b}: {sp['kind']} {sp['d_over_L']:.6f} {sp['count']}")
        for b in row["branches"]:
            print(f"   branch {b['number']}: {b['points']} points, counts "
                  f"{[(c, round(a, 4), round(z, 4)) for c, a, z in row['count_runs'][b['number']]]}"
                  f"; stop: {b['stop_reason'][:110]}")
    OUT.write_text(json.dumps({
        "benchmark": "lateral snap-through (issue #10, benchmark 3): the branch emanating from "
                     "the first bifurcation of the main branch, Delta/L = 0.2",
        "driver": "benchmarks/snap_through_bounded.py, benchmarks/snap_through_bounded_report.py",
        "models": {"wunderlich": "mesh.eta_slope = bounded, mesh.slope_bound = 0.999",
                   "sadowsky": "mesh.strain_penalty = 1", "rod": "B2/B1 = 100, C/B1 = 2"},
        "runs": runs}, indent=1))
    plot(records)


if __name__ == "__main__":
    main()
