"""Merge the runs of snap_through_branch.py / korte_branch.py (several --out files, e.g. one per
mesh) into one JSON with a table of the located thresholds, and print the table.
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/branch_thresholds.py \
        OUT.json IN1.json [IN2.json ...] [--scalar d_over_L|twist]
"""
import argparse
import json

from common import write_results


def thresholds(runs, scalar):
    """One row per located fold or bifurcation of every run, and one per branch's stop."""
    rows = []
    for r in runs:
        for sp in r.get("specials", []):
            rows.append({"label": r["label"], "elements": r["elements"], "kind": sp["kind"],
                         "branch": sp["branch"], scalar: sp[scalar], "located": sp["located"],
                         "negative_before": sp["negative_before"],
                         "negative_after": sp["negative_after"], "energy": sp.get("energy")})
        for b in r.get("branches", []):
            pts = [p for p in r["points"] if p["branch"] == b["number"]]
            if pts:
                rows.append({"label": r["label"], "elements": r["elements"], "kind": "stop",
                             "branch": b["number"], scalar: pts[-1][scalar],
                             "negative_before": pts[-1]["negative"], "reason": b["stop_reason"],
                             "lowest_eigenvalues": pts[-1]["lowest_eigenvalues"]})
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--scalar", default="d_over_L")
    args = ap.parse_args()
    heads = [json.load(open(p)) for p in args.inputs]
    runs = [r for h in heads for r in h["runs"]]
    table = thresholds(runs, args.scalar)
    for t in table:
        print(f"{t['label']:24s} N={t['elements']:3d} {t['kind']:12s} branch {t['branch']} "
              f"{args.scalar} = {t[args.scalar]:.6g}  negative {t['negative_before']}"
              + (f" -> {t['negative_after']}" if "negative_after" in t else "")
              + (f"  ({t['reason'][:90]})" if "reason" in t else ""))
    write_results(args.out, {k: heads[0][k] for k in ("benchmark", "reference")}
                  | {"thresholds": table, "runs": runs})


if __name__ == "__main__":
    main()
