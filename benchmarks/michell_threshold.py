"""Michell's threshold Θ_c = 2π√3 B/C of the twisted isotropic ring, located on P3 meshes.

For C/B = 0.7 (4 half-turns in the scene, Θ_c = 15.547) and 1.3 (2 half-turns, Θ_c = 8.371):
Θ_h on each mesh (benchmarks/michell.py: the writhing pair sampled on Θ_c (1 ± 2%), brentq on
its interpolant), the error |Θ_h/Θ_c − 1|, the interpolation's own error (a fit of two
degrees less) and the rate fitted over the meshes (np.polyfit, log–log).

    python benchmarks/michell_threshold.py

Prints the table and writes benchmarks/results/michell_threshold.json.  Wall times are under
whatever load the (shared) machine has.
"""
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import record_rate, write_results  # noqa: E402
from michell import MichellRing  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "michell_threshold.json"
DEGREE = 3
CASES = [(0.7, 4, (16, 24, 32, 48)), (1.3, 2, (12, 16, 24, 32))]


def main():
    t_all = time.perf_counter()
    data = {"degree": DEGREE, "cases": []}
    print(f"{'C/B':>5} {'elements':>8} {'degree':>6} {'Theta_h':>20} {'error':>10} "
          f"{'interp.':>9} {'evals':>5} {'time':>6}")
    for c_over_b, half_turns, meshes in CASES:
        rows = []
        for n in meshes:
            t0 = time.perf_counter()
            ring = MichellRing(c_over_b, half_turns, n, DEGREE)
            theta_h, info = ring.threshold()
            row = {"c_over_b": c_over_b, "half_turns": half_turns, "elements": n,
                   "degree": DEGREE, "theta_c": ring.theta_c, "theta_h": theta_h,
                   "error": abs(theta_h / ring.theta_c - 1.0),
                   "interpolation_error": abs(info["lower_degree_root"] / theta_h - 1.0),
                   "evaluations": ring.evaluations, "time_s": time.perf_counter() - t0}
            rows.append(row)
            print(f"{c_over_b:5.2f} {n:8d} {DEGREE:6d} {theta_h:20.14f} {row['error']:10.3e} "
                  f"{row['interpolation_error']:9.1e} {ring.evaluations:5d} "
                  f"{row['time_s']:6.1f}", flush=True)
        rate = record_rate(rows, "error", f"C/B = {c_over_b}, Θ_c = {rows[0]['theta_c']:.10f}")
        data["cases"].append({"c_over_b": c_over_b, "theta_c": rows[0]["theta_c"],
                              "fitted_rate": rate, "rows": rows})
    data["total_time_s"] = time.perf_counter() - t_all
    print(f"total {data['total_time_s']:.1f} s")
    write_results(RESULTS, data)


if __name__ == "__main__":
    main()
