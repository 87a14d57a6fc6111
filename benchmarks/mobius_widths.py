"""Möbius band: U and Tw at W/L = 1/30, 0.1, 0.2, 0.3, 0.4 on three meshes, and their digits.

About 10 minutes.  demos/mobius/mobius.toml is run on 64, 128 and 256 elements (degree 2),
without the dense Hessian check (so the relaxed start stays on the symmetric branch, flat
point on a vertex, on every mesh), the path landing exactly on each width.  For each width it
prints U and Tw per mesh, the successive differences, their ratio (2^p for a rate p) and the
value extrapolated from the two finest meshes with that p.

Printed and written to benchmarks/results/mobius_widths.json.

    .venv/bin/python benchmarks/mobius_widths.py [N1,N2,N3]
"""
import sys
import time
from pathlib import Path

import numpy as np

from common import MOBIUS_SCENE, MOBIUS_TANH, run_or_stop, write_results
from fem_ribbon.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
meshes = [int(n) for n in (sys.argv[1] if len(sys.argv) > 1 else "64,128,256").split(",")]
L = 2.0 * np.pi
WIDTHS = [1.0 / 30.0, 0.1, 0.2, 0.3, 0.4]


def at_widths(n):
    """U and Tw of the band at each of WIDTHS on n elements (None past a failure)."""
    overrides = [f"mesh.elements={n}", "output.stability=false", "output.picture=false",
                 "output.xdmf=false", "output.plots=[]",
                 "output.snapshots=[" + ",".join(repr(w * L) for w in WIDTHS[1:]) + "]"]
    t0 = time.perf_counter()
    sim, stop = run_or_stop(load_scene(MOBIUS_SCENE, MOBIUS_TANH + overrides))
    rows = sim.summary["observables"]
    out = {"elements": n, "wall_time_s": time.perf_counter() - t0, "stop": stop}
    for w in WIDTHS:
        r = min(rows, key=lambda r: abs(r["width_over_length"] - w))
        ok = abs(r["width_over_length"] - w) < 1e-9
        out[f"{w:.4f}"] = {"energy_normalized": r["energy_normalized"] if ok else None,
                           "twist": r["twist"] if ok else None,
                           "linking_number": r["linking_number"] if ok else None}
    print(out, flush=True)
    return out


results = [at_widths(n) for n in meshes]
table = {}
for w in WIDTHS:
    key = f"{w:.4f}"
    entry = {}
    for name in ("energy_normalized", "twist"):
        v = [r[key][name] for r in results]
        if any(x is None for x in v):
            entry[name] = {"values": v}
            continue
        d = np.diff(v)
        ratio = d[0] / d[1] if len(d) > 1 and d[1] != 0 else np.nan
        extrapolated = v[-1] + d[-1] / (ratio - 1.0) if np.isfinite(ratio) and ratio > 1 else None
        entry[name] = {"values": v, "differences": d.tolist(), "ratio": float(ratio),
                       "extrapolated": extrapolated}
    table[key] = entry
    U, T = entry["energy_normalized"], entry["twist"]
    print(f"W/L {key}: U {np.round(U['values'], 6).tolist()} ratio {U.get('ratio', np.nan):.2f} "
          f"-> {U.get('extrapolated')};  Tw {np.round(T['values'], 6).tolist()} "
          f"ratio {T.get('ratio', np.nan):.2f} -> {T.get('extrapolated')}", flush=True)
write_results(ROOT / "benchmarks" / "results" / "mobius_widths.json",
              {"meshes": meshes, "degree": 2, "runs": results, "table": table})
