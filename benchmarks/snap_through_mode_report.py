"""Report of benchmarks/snap_through_mode.py's runs (benchmarks/results/snap_mode_runs/*.json):
per run, d_b, the lowest eigenvalues, the critical mode's shares in the fans, clamp layers and
the rest (L² of x, q, omega, eta; dof metric), its peaks and symmetry, where its second
variation's negative part sits, and the overlaps of its δx with the other runs' (the same 129
stations S/L); written to benchmarks/results/snap_through_mode.json, a table printed.
    PYTHONPATH=$PWD .venv/bin/python benchmarks/snap_through_mode_report.py
"""
import json
from pathlib import Path

import numpy as np

__all__ = ["summary", "overlap"]

RUNS = Path(__file__).parent / "results" / "snap_mode_runs"
OUT = Path(__file__).parent / "results" / "snap_through_mode.json"


def overlap(a, b):
    """|<a, b>| / (|a| |b|) of two fields sampled at the same uniform stations (L², all
    components, trapezoid weights)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    w = np.full(len(a), 1.0)
    w[[0, -1]] = 0.5
    dot = lambda u, v: float(np.sum(w[:, None] * u * v))
    return abs(dot(a, b)) / np.sqrt(dot(a, a) * dot(b, b))


def negative_split(sv):
    """Shares of the negative (destabilising) and positive part of v·Kv by region, all fields."""
    out = {}
    for sign in ("negative", "positive"):
        parts = {r: sum(f[r][sign] for f in sv["fields"].values())
                 for r in ("fans", "clamps", "rest")}
        tot = sum(parts.values())
        out[sign] = {r: v / tot for r, v in parts.items()}
        out[f"{sign}_total"] = tot
    # the net v·Kv per region (all fields: the cross terms between fields are local, so only
    # the dofs at a region's ends mix regions), over the whole positive part
    out["net_over_positive"] = {r: sum(f[r]["positive"] + f[r]["negative"]
                                       for f in sv["fields"].values()) / out["positive_total"]
                                for r in ("fans", "clamps", "rest")}
    return out


def summary(rec):
    """The numbers of one run that the report tabulates."""
    m = rec["shape"]["modes"][0]
    reg = rec["regions"]
    # the length shares from the regions' intervals (the run's own are counted by cells)
    span = lambda ivs: sum(b - a for a, b, *_ in ivs)
    ls = {"fans": span(reg["fans"]), "clamps": span(reg["clamps"])}
    ls["rest"] = 1.0 - ls["fans"] - ls["clamps"]
    row = {"case": rec["case"], "width": rec["width"], "elements": rec["elements"],
           "refine_at": rec["refine_at"], "d_b": rec["d_b"], "d_b_error": rec["d_b_error"],
           "eigenvalues_shape": rec["shape"]["eigenvalues"][:4],
           "eigenvalues_dofs": rec["dofs"]["eigenvalues"][:4],
           "overlap_dofs_shape": rec["overlap_dofs_shape"],
           "fans": [f[:2] for f in reg["fans"]], "clamps": [c[:2] for c in reg["clamps"]],
           "length_shares": ls, "l2_shares": m["l2"],
           "concentration": {k: {r: v[r] / ls[r] for r in ("fans", "clamps")}
                             for k, v in m["l2"].items()},
           "dof_shares_all": m["dof_metric"]["all"], "peak_S": m["peak_S"],
           "sym_share_x": m["sym_share_x"],
           "second_variation": negative_split(rec["shape"]["second_variation"][0]),
           "next_modes": [{"eigenvalue": rec["shape"]["eigenvalues"][k],
                           "sym_share_x": rec["shape"]["modes"][k]["sym_share_x"],
                           "omega_fans": rec["shape"]["modes"][k]["l2"]["omega"]["fans"],
                           "peak_S": rec["shape"]["modes"][k]["peak_S"]} for k in (1, 2)],
           "active": rec.get("active"), "wall_time_s": rec["wall_time_s"]}
    return row


def main():
    recs = {p.stem: json.loads(p.read_text()) for p in sorted(RUNS.glob("*.json"))}
    recs = {k: r for k, r in recs.items() if "d_b" in r}
    rows = {k: summary(r) for k, r in recs.items()}
    xs = {k: r["shape"]["modes"][0].get("x_samples") for k, r in recs.items()}
    qs = {k: r["shape"]["modes"][0].get("q_samples") for k, r in recs.items()}
    names = [k for k in rows if xs[k] is not None]
    overlaps = {"x": {a: {b: overlap(xs[a], xs[b]) for b in names} for a in names},
                "q": {a: {b: overlap(qs[a], qs[b]) for b in names} for a in names}}
    OUT.write_text(json.dumps({"runs": rows, "overlaps_critical_mode": overlaps}, indent=1))
    f = lambda d: f"{d['fans']:.3f} / {d['clamps']:.3f} / {d['rest']:.3f}"
    print("| run | d_b | λ (shape) | length | x | q | omega | eta | −v·Kv | net v·Kv/P | peak S (x, omega) | sym |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for k, r in rows.items():
        lam = ", ".join(f"{v:.3g}" for v in r["eigenvalues_shape"][:3])
        l2 = r["l2_shares"]
        print(f"| {k} | {r['d_b']:.6f} | {lam} | {f(r['length_shares'])} | {f(l2['x'])} | "
              f"{f(l2['q'])} | {f(l2['omega'])} | {f(l2['eta']) if 'eta' in l2 else '—'} | "
              f"{f(r['second_variation']['negative'])} | "
              f"{f(r['second_variation']['net_over_positive'])} | {r['peak_S']['x']:.3f}, "
              f"{r['peak_S']['omega']:.3f} | {r['sym_share_x']:.1e} |")
    for kind in ("x", "q"):
        print(f"\noverlaps of δ{kind}:")
        for a in names:
            print(a, " ".join(f"{overlaps[kind][a][b]:.3f}" for b in names))


if __name__ == "__main__":
    main()
