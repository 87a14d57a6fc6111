"""Benchmark: elastica error along the load path vs mesh size, fitted rates, Newton iterations,
JIT and solve times (first run in this process compiles; later runs hit the JIT cache).

    .venv/bin/python benchmarks/elastica_convergence.py [--out benchmarks/results/elastica.json]
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run

SCENE = Path(__file__).resolve().parents[1] / "demos" / "elastica" / "elastica.toml"
QUANTITIES = ("P_over_PE", "Delta_over_L", "deflection_over_L")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--out", default="benchmarks/results/elastica.json")
    args = p.parse_args()
    rows = []
    for degree in (2, 3):
        for n in (32, 64, 128):
            t0 = time.perf_counter()
            sim = run(load_scene(SCENE, [f"mesh.elements={n}", f"mesh.degree={degree}"]), None,
                      report=lambda *a: None)
            obs = sim.summary["observables"]
            err = max(abs(s[q] / s[q + "_exact"] - 1) for s in obs for q in QUANTITIES)
            rows.append({"degree": degree, "elements": n, "max_rel_error": err,
                         "alpha_max_deg": obs[-1]["alpha_deg"],
                         "newton_per_step": [s["newton_iterations"] for s in obs],
                         "jit_s": sim.summary["wall_time_s"]["jit"],
                         "solve_s": sim.summary["wall_time_s"]["solve"],
                         "total_s": time.perf_counter() - t0})
            r = rows[-1]
            print(f"k={degree} N={n:4d} err={err:.3e} alpha={r['alpha_max_deg']:.2f} "
                  f"newton/step={r['newton_per_step']} jit={r['jit_s']:.2f}s solve={r['solve_s']:.2f}s")
        sub = [r for r in rows if r["degree"] == degree]
        rate = -np.polyfit(np.log([r["elements"] for r in sub]),
                           np.log([r["max_rel_error"] for r in sub]), 1)[0]
        print(f"k={degree}: fitted rate {rate:.2f}")
        for r in sub:
            r["fitted_rate"] = rate
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(rows, indent=2))
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
