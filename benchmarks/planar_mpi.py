"""The elastica demo (demos/elastica/elastica.toml) serially and under mpirun -n 2: the planar
reduction against the 3D rod and Wunderlich's ribbon, to tell what MPI costs each.

Run under mpirun (or serially): each rank runs every model once to fill the JIT cache, then
REPEATS times; rank 0 prints one JSON line per model with the fastest run's solve time
(summary wall_time_s.solve), Newton iterations, and the time per Newton iteration.  The
driver (`--drive`) runs it on 1 and 2 ranks and writes benchmarks/results/planar_mpi.json.

    PYTHONPATH=$PWD python benchmarks/planar_mpi.py --drive
"""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

MODELS = ("planar", "rod", "wunderlich")
REPEATS = 3


def measure(model, repeats):
    """{solve_s, wall_s, newton_iterations, dofs} of the fastest of `repeats` warm runs."""
    from planar_speed import scene_dict
    from fem_ribbon import logs
    from fem_ribbon.scene import scene_from_dict
    from fem_ribbon.simulation import run
    scene = scene_from_dict(scene_dict(model, 32))
    with logs.quiet():
        run(scene, None)
        best = None
        for _ in range(repeats):
            t0 = time.perf_counter()
            s = run(scene, None).summary
            r = {"solve_s": s["wall_time_s"]["solve"], "wall_s": time.perf_counter() - t0,
                 "newton_iterations": s["newton_iterations"], "dofs": s["dofs"],
                 "energy": s["energy"], "model_used": s["model"]["used"]}
            best = r if best is None or r["solve_s"] < best["solve_s"] else best
    best["solve_per_iteration_ms"] = 1e3 * best["solve_s"] / best["newton_iterations"]
    return best


def ranks_main(models, repeats):
    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    for model in models:
        r = measure(model, repeats)
        # the slowest rank's time: the run ends when its last rank does
        r["solve_s"] = comm.allreduce(r["solve_s"], op=MPI.MAX)
        if comm.rank == 0:
            print("RESULT " + json.dumps(dict(r, model=model, ranks=comm.size)), flush=True)


def drive(label, repeats=REPEATS, extra_env=None):
    """Run ranks_main on 1 and 2 ranks; the rows."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", **(extra_env or {}))
    rows = []
    for n in (1, 2):
        cmd = ["mpirun", "-n", str(n), "--oversubscribe", sys.executable, __file__,
               "--repeats", str(repeats)]
        load = os.getloadavg()[0]
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            if line.startswith("RESULT "):
                rows.append(dict(json.loads(line[7:]), load_average=load, label=label))
                r = rows[-1]
                print(f"[{label}] {r['model']:10s} n={n}: solve {r['solve_s']:.3f} s, "
                      f"{r['newton_iterations']} its, {r['solve_per_iteration_ms']:.1f} ms/it, "
                      f"load {load:.1f}", flush=True)
    return rows


if __name__ == "__main__":
    reps = int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else REPEATS
    if "--drive" in sys.argv:
        from common import write_results
        rows = drive("current", reps)
        write_results(HERE / "results" / "planar_mpi.json",
                      {"scene": "demos/elastica/elastica.toml", "elements": 32, "degree": 3,
                       "cpus": os.cpu_count(), "note": "2 shared cores, under load",
                       "rows": rows})
    else:
        ranks_main(MODELS, reps)
