"""Benchmark: elastica error along the load path vs mesh size, fitted rates, Newton iterations,
JIT and solve times (first run in this process compiles; later runs hit the JIT cache).

    .venv/bin/python benchmarks/elastica_convergence.py [--out benchmarks/results/elastica.json]
"""
import argparse
import time
from pathlib import Path

from common import record_rate, write_results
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
            sim = run(load_scene(SCENE, [f"mesh.elements={n}", f"mesh.degree={degree}"]), None)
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
        record_rate([r for r in rows if r["degree"] == degree], "max_rel_error", f"k={degree}")
    write_results(args.out, rows)


if __name__ == "__main__":
    main()
