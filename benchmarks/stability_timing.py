"""Dense vs sparse stability check: time per check on a few meshes, and the Möbius demo.

Per check: Michell's twisted ring (tests/test_closure.ring_scene, 2 half-turns, degree 3) on
16 to 128 elements, and the relaxed Möbius band of demos/mobius (64 elements): the dense oracle
(up to DENSE_DOFS), the sparse check (8 lowest, both metrics), and the inertia count alone;
each timed as the best of `REPEATS` calls (the first includes compiling the shape form), with
the agreement of the eigenvalues.  Demo: demos/mobius/demo_mobius.py (stability at every step)
serially and on 2 ranks, wall time of the process, once with an empty JIT cache (first run)
and once warm; the bands of the two warm runs (U per width) are compared.

    python benchmarks/stability_timing.py [--no-demo] [--demo-only]

Prints and writes benchmarks/results/stability_timing.json.  The machine is shared: timings
are under whatever load it has.
"""
import csv
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import relaxed_mobius, write_results  # noqa: E402

REPEATS = 3
RESULTS = ROOT / "benchmarks" / "results" / "stability_timing.json"


def best_time(f, repeats=REPEATS):
    """(result of the last call, fastest wall time of `repeats` calls)."""
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return out, best


def time_checks(label, solver):
    """Dense, sparse and inertia timings of one state, and the agreement of the eigenvalues."""
    from fem_ribbon.eigen import negative_count
    from fem_ribbon.stability import DENSE_DOFS, constrained_hessian_modes
    fm = solver.fm
    dofs = fm.W.dofmap.index_map.size_global * fm.W.dofmap.index_map_bs
    row = {"case": label, "dofs": dofs}
    for metric in ("dofs", "shape"):
        sparse, row[f"sparse_{metric}_s"] = best_time(
            lambda: constrained_hessian_modes(solver, 8, vectors=True, metric=metric)[0])
        row[f"sparse_{metric}_eigenvalues"] = sparse.tolist()
        if dofs <= DENSE_DOFS:
            dense, row[f"dense_{metric}_s"] = best_time(
                lambda: constrained_hessian_modes(solver, 8, vectors=True, metric=metric,
                                                  method="dense")[0], repeats=1)
            row[f"agreement_{metric}"] = float(np.max(np.abs(dense - sparse))
                                               / np.max(np.abs(dense)))
    row["negative"], row["negative_count_s"] = best_time(lambda: negative_count(solver))
    print(f"{label:>14s} {dofs:6d} dofs: sparse {row['sparse_dofs_s']:.3f} s (dofs), "
          f"{row['sparse_shape_s']:.3f} s (shape); dense "
          f"{row.get('dense_dofs_s', float('nan')):.2f} s, {row.get('dense_shape_s', float('nan')):.2f} s; "
          f"inertia {row['negative_count_s']:.3f} s; agreement "
          f"{row.get('agreement_dofs', float('nan')):.1e}, {row.get('agreement_shape', float('nan')):.1e}",
          flush=True)
    return row


def per_check():
    from eigen_cases import ring
    rows = [time_checks(f"ring n={n}", ring(2, n)) for n in (16, 32, 64, 128)]
    band = relaxed_mobius()
    rows.append(time_checks("mobius n=64", band.solver))
    return rows


def run_demo(ranks, cache, out, label):
    """Wall time of demo_mobius.py on `ranks` ranks with the JIT cache in `cache`, and its bands."""
    env = dict(os.environ, XDG_CACHE_HOME=str(cache), FEM_RIBBON_DEMO_OUT=str(out),
               PYTHONPATH=str(ROOT), OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cmd = [sys.executable, str(ROOT / "demos" / "mobius" / "demo_mobius.py")]
    if ranks > 1:
        cmd = [shutil.which("mpirun"), "-n", str(ranks), "--oversubscribe"] + cmd
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=out)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"demo_mobius on {ranks} rank(s) failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
    with open(Path(out) / "mobius" / "table.csv") as fh:
        bands = [(float(row["width_over_length"]), float(row["energy_normalized"]),
                  int(float(row.get("negative") or 0))) for row in csv.DictReader(fh)]
    escapes = sum("left the saddle" in line for line in r.stdout.splitlines())
    print(f"demo_mobius, {ranks} rank(s), {label} JIT cache: "
          f"{wall:.1f} s, {len(bands)} bands, {escapes} saddle exit(s)", flush=True)
    return {"ranks": ranks, "wall_s": wall, "bands": bands, "saddle_exits": escapes}


def demo():
    out = {}
    for ranks in (1, 2):
        with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as work:
            out[f"cold_{ranks}"] = run_demo(ranks, cache, work, "cold")  # empty cache: JIT included
        with tempfile.TemporaryDirectory() as work:
            out[f"warm_{ranks}"] = run_demo(ranks, Path.home() / ".cache", work, "warm")
    serial, parallel = np.array(out["warm_1"]["bands"]), np.array(out["warm_2"]["bands"])
    if serial.shape == parallel.shape:
        out["bands_max_relative_difference"] = float(np.max(np.abs(serial[:, 1] - parallel[:, 1])
                                                            / serial[:, 1]))
        print(f"bands, 1 vs 2 ranks: max |dU|/U = {out['bands_max_relative_difference']:.2e}")
    else:
        out["bands_max_relative_difference"] = None
        print(f"bands differ in number: {len(serial)} serial, {len(parallel)} on 2 ranks")
    return out


if __name__ == "__main__":
    data = {}
    if RESULTS.exists():  # a partial re-run keeps the other part
        import json
        data = json.loads(RESULTS.read_text())
    if "--demo-only" not in sys.argv:
        data["per_check"] = per_check()
    if "--no-demo" not in sys.argv:
        data["demo_mobius"] = demo()
    data["note"] = "wall times on a shared 2-core machine, under load from other work"
    write_results(RESULTS, data)
