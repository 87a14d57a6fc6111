"""Benchmark: clamped Wunderlich strip (demos/twisted_strip), finite elements vs scipy solve_bvp.

Prints FE energies at three meshes (k = 2 and 3), the fitted rate of the error against the
solve_bvp energy, Newton iterations, JIT and solve times; writes them to a JSON file.
    .venv/bin/python benchmarks/twisted_strip_vs_bvp.py [--out benchmarks/results/twisted_strip.json]
"""
import argparse
import time
from pathlib import Path

from common import record_rate, write_results
from fem_ribbon.reference.compare import bvp_from_simulation
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run

SCENE = Path(__file__).resolve().parents[1] / "demos" / "twisted_strip" / "twisted_strip.toml"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="benchmarks/results/twisted_strip.json")
    args = ap.parse_args()
    rows, sims = [], {}
    for degree, meshes in ((2, (32, 64, 128)), (3, (16, 32, 64))):
        for n in meshes:
            sim = run(load_scene(SCENE, [f"mesh.elements={n}", f"mesh.degree={degree}"]), None)
            sims[(degree, n)] = sim
            s = sim.summary
            rows.append({"degree": degree, "elements": n, "energy": s["energy"],
                         "newton_per_step": [o["newton_iterations"] for o in s["observables"]],
                         "jit_s": s["wall_time_s"]["jit"], "solve_s": s["wall_time_s"]["solve"],
                         "max_abs_eta_prime_w": s["observables"][-1]["max_abs_eta_prime_w"]})
    refs = {}
    for tol in (1e-8, 1e-9):
        t0 = time.perf_counter()
        ref, _ = bvp_from_simulation(sims[(3, 64)], tol)
        refs[tol] = {"energy": ref.energy, "nodes": ref.n_nodes, "time_s": time.perf_counter() - t0,
                     "max_abs_u": ref.max_abs_u}
        print(f"solve_bvp tol={tol:g}: E = {ref.energy:.12f}, {ref.n_nodes} nodes, "
              f"max|u| = {ref.max_abs_u:.4f}, {refs[tol]['time_s']:.1f} s")
    E_ref = refs[1e-9]["energy"]
    for degree in (2, 3):
        sub = [r for r in rows if r["degree"] == degree]
        for r in sub:
            r["rel_error_vs_bvp"] = abs(r["energy"] / E_ref - 1)
            print(f"k={degree} N={r['elements']:4d} E={r['energy']:.12f} rel.err={r['rel_error_vs_bvp']:.3e}"
                  f" newton/step={r['newton_per_step']} jit={r['jit_s']:.2f}s solve={r['solve_s']:.2f}s")
        record_rate(sub, "rel_error_vs_bvp", f"k={degree}")
    write_results(args.out, {"fe": rows, "bvp": {str(k): v for k, v in refs.items()}})


if __name__ == "__main__":
    main()
