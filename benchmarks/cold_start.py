"""Benchmark: `fem-ribbon demo` (the Möbius band) on an empty and on a warm JIT cache, and every
JIT module a cold run compiles (kind, the fem_ribbon call that asks for it, seconds).

Each run is a fresh process timed from outside (wall, user and system CPU of the process and
its compilers); the machine's load average is recorded beside each, since a shared machine
stretches wall times.  `--before DIR` measures another checkout too (e.g. a worktree of the
commit before these changes) with the same runs; `--flags` profiles cold compiles under other
C compiler flags than fem_ribbon.compat.JIT_COMPILE_ARGS, and times their warm assembly.
    .venv/bin/python benchmarks/cold_start.py [--before DIR] [--repeat 2] \
        [--out benchmarks/results/cold_start.json]
"""
import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

# the child of --profile: the demo in-process, with ffcx's JIT entry points wrapped
PROFILE = r'''
import json, os, sys, time, traceback
import ffcx.codegeneration.jit as jit
import cffi
records, gcc = [], []
build = cffi.FFI.compile
def timed_build(self, *a, **k):
    t = time.perf_counter()
    try:
        return build(self, *a, **k)
    finally:
        gcc.append(time.perf_counter() - t)
cffi.FFI.compile = timed_build
def caller():
    frames = [f for f in traceback.extract_stack() if "/fem_ribbon/" in f.filename]
    return " < ".join(f"{os.path.basename(f.filename)}:{f.name}" for f in reversed(frames[-3:]))
for kind in ("compile_forms", "compile_elements", "compile_expressions"):
    def wrapped(objects, *a, _compile=getattr(jit, kind), _kind=kind, **k):
        n, t = len(gcc), time.perf_counter()
        out = _compile(objects, *a, **k)
        records.append({"kind": _kind[len("compile_"):], "caller": caller(),
                        "compiled": len(gcc) > n, "seconds": round(time.perf_counter() - t, 3),
                        "gcc_seconds": round(gcc[-1], 3) if len(gcc) > n else 0.0})
        return out
    setattr(jit, kind, wrapped)
flags = json.loads(os.environ["COLD_START_FLAGS"])
if flags:
    from fem_ribbon import compat
    if hasattr(compat, "configure_jit"):
        compat.JIT_COMPILE_ARGS[:] = flags
        compat.configure_jit()
    else:  # a checkout from before compat chose the flags
        import dolfinx.jit
        dolfinx.jit.DOLFINX_DEFAULT_JIT_PARAMETERS["cffi_extra_compile_args"] = (flags, "")
from fem_ribbon.cli import main
t = time.perf_counter()
main(sys.argv[1:])
with open(os.environ["COLD_START_RECORD"], "w") as f:
    json.dump({"modules": records, "in_process_s": time.perf_counter() - t}, f)
'''

# the child of --flags: assembly time of the demo's residual and Jacobian (warm cache)
ASSEMBLY = r'''
import json, os, sys, time
from mpi4py import MPI
from fem_ribbon import compat
compat.JIT_COMPILE_ARGS[:] = json.loads(os.environ["COLD_START_FLAGS"])
compat.configure_jit()
from fem_ribbon.formulation import Formulation
from fem_ribbon.scene import load_scene
from fem_ribbon.starts import set_start
fm = Formulation(load_scene(sys.argv[1], []), MPI.COMM_WORLD)
set_start(fm)
F, J = compat.form(fm.residual), compat.form(fm.newton_jacobian)
A, b = compat.create_matrix(J), compat.create_vector(F)
def jacobian():
    A.zeroEntries(); compat.assemble_matrix(A, J); A.assemble()
def residual():
    with b.localForm() as local:
        local.set(0.0)
    compat.assemble_vector(b, F)
out = {}
for name, fn in (("jacobian_ms", jacobian), ("residual_ms", residual)):
    fn()
    best = []
    for _ in range(5):
        t = time.perf_counter()
        for _ in range(20):
            fn()
        best.append((time.perf_counter() - t) / 20 * 1e3)
    out[name] = min(best)
print(json.dumps(out))
'''


def _load():
    return [round(x, 2) for x in os.getloadavg()]


def _child(cmd, root, cache, extra_env=None):
    """Run cmd with PYTHONPATH=root and XDG_CACHE_HOME=cache: (CompletedProcess, times)."""
    env = dict(os.environ, PYTHONPATH=str(root), XDG_CACHE_HOME=str(cache), **(extra_env or {}))
    before, load = resource.getrusage(resource.RUSAGE_CHILDREN), _load()
    t = time.perf_counter()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=root)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"{cmd} failed in {root}: {r.stderr[-2000:]}")
    return r, {"wall_s": round(wall, 2), "user_s": round(after.ru_utime - before.ru_utime, 2),
               "sys_s": round(after.ru_stime - before.ru_stime, 2),
               "load_before": load, "load_after": _load()}


def demo_run(root, cache, out):
    """Times of one `python -m fem_ribbon demo` and the modules in the cache after it."""
    _, times = _child([sys.executable, "-m", "fem_ribbon", "demo", "--out", str(out)], root, cache)
    times["modules_in_cache"] = len(list((Path(cache) / "fenics").glob("*.so")))
    return times


def profile(root, flags=None):
    """Every JIT module of one cold demo run, in-process, with its caller and seconds."""
    with tempfile.TemporaryDirectory() as tmp:
        record = Path(tmp) / "record.json"
        _, times = _child([sys.executable, "-c", PROFILE, "demo", "--out", str(Path(tmp) / "out")],
                          root, Path(tmp) / "cache",
                          {"COLD_START_RECORD": str(record), "COLD_START_FLAGS": json.dumps(flags or [])})
        data = json.loads(record.read_text())
    mods = data["modules"]
    compiled = [m for m in mods if m["compiled"]]
    return {"flags": flags or "the tree's default", "times": times,
            "modules_compiled": len(compiled),
            "by_kind": {k: sum(m["kind"] == k for m in compiled)
                        for k in ("forms", "expressions", "elements")},
            "jit_s": round(sum(m["seconds"] for m in compiled), 2),
            "gcc_s": round(sum(m["gcc_seconds"] for m in compiled), 2),
            "modules": mods}


def cold_and_warm(trees, repeat):
    """{tree: runs}: `repeat` runs of each tree on an empty cache, then `repeat` on the cache
    its first one filled, the trees taking turns so that a change of the machine's load
    falls on all of them alike."""
    runs = {name: {"cold": [], "warm": []} for name in trees}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for kind in ("cold", "warm"):
            for i in range(repeat):
                for name, root in trees.items():
                    warm = tmp / f"{name}_warm"
                    cache = warm if kind == "warm" or i == 0 else tmp / f"{name}_cold{i}"
                    runs[name][kind].append(demo_run(root, cache, tmp / "out"))
    for r in runs.values():
        for kind in ("cold", "warm"):
            for what in ("wall_s", "user_s"):
                r[f"{kind}_{what[:-2]}_min_s"] = min(x[what] for x in r[kind])
                r[f"{kind}_{what[:-2]}_median_s"] = float(np.median([x[what] for x in r[kind]]))
    return runs


def assembly(root, flags):
    """Warm assembly times [ms] of the demo's residual and Jacobian compiled with `flags`."""
    scene = ROOT / "fem_ribbon" / "scenes" / "mobius_band.toml"
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-c", ASSEMBLY, str(scene)]
        env = {"COLD_START_FLAGS": json.dumps(flags)}
        _child(cmd, root, tmp, env)  # compiles
        r, _ = _child(cmd, root, tmp, env)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--before", help="another checkout to measure the same way")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--flags", action="append", default=[],
                    help='other compiler flags to profile, e.g. "-O2 -g0" (repeatable)')
    ap.add_argument("--out", default=str(ROOT / "benchmarks/results/cold_start.json"))
    args = ap.parse_args()
    trees = {"after": ROOT}
    if args.before:
        trees = {"before": Path(args.before).resolve(), **trees}
    record = {"benchmark": "cold_start", "command": "python -m fem_ribbon demo --out DIR",
              "target_cold_s": 30, "machine": platform.node(), "cpus": os.cpu_count(),
              "python": platform.python_version(), "trees": {}}
    for name, root in trees.items():
        entry = record["trees"][name] = {"root": str(root)}
        entry["profile"] = profile(root)
        print(name, "profile:", entry["profile"]["modules_compiled"], "modules,",
              entry["profile"]["jit_s"], "s JIT", flush=True)
    for name, runs in cold_and_warm(trees, args.repeat).items():
        record["trees"][name]["runs"] = runs
        print(name, {k: v for k, v in runs.items() if k.endswith("_s")}, flush=True)
    from fem_ribbon import compat
    record["flags"] = {}
    for flags in [list(compat.JIT_COMPILE_ARGS)] + [f.split() for f in args.flags]:
        key = " ".join(flags)
        p = profile(ROOT, flags)
        record["flags"][key] = {"jit_s": p["jit_s"], "gcc_s": p["gcc_s"], "times": p["times"],
                                "assembly": assembly(ROOT, flags)}
        print("flags", key, record["flags"][key], flush=True)
    Path(args.out).write_text(json.dumps(record, indent=1))
    print("written", args.out)


if __name__ == "__main__":
    main()
