"""Parameter sweeps: the cartesian product of scene values, one case per solve, across MPI ranks.

`mpirun -n N fem-ribbon sweep SCENE --param ribbon.width=0.01:0.4:32 --out DIR` solves every
case on one rank (simulation.run on MPI.COMM_SELF; or on K ranks, below).  The cases are
ordered with the first parameter varying fastest and cut into chunks of consecutive values
along it; a chunk is the unit of scheduling, and inside a chunk each case starts from the
start state of the one before (its neighbour along the first axis), so a result depends on the
chunking but never on the number of ranks or on which rank ran it (with K > 1 ranks per case,
on K to the solver's tolerance only: the mesh is partitioned otherwise).  With `follow`, a case
starts from the neighbour's equilibrium instead: natural-parameter continuation of the branch
along the first axis, for scenes without a load path of their own (no ramps, no arclength), so
that each case's state is the continuation of the one before, not another branch a cold start
may land on.  Chunks are handed out dynamically by mpi4py.futures (MPICommExecutor): its master
only dispatches, so rank 0 also solves chunks itself while the executor's manager thread feeds
the other ranks.

With `ranks_per_case` K > 1 (big cases), COMM_WORLD is split into groups of K consecutive
ranks and each case is solved collectively on its group's communicator (a mesh partitioned
over K ranks).  The scheduling is then done among the group leaders (their own communicator,
with the same executor); a leader broadcasts each chunk it takes to its group, the group
solves it together, and the leader alone writes the case directories and logs the case lines.
Within a chunk every case is solved on the same group, so warm starts (same partition) hold.

Every process keeps its last case's live objects and hands them to the next one
(simulation.run(reuse=...)): the scenes of a sweep over values held by Constants (width,
length, Poisson ratio, stiffnesses, loads; formulation.RETARGETABLE) share one formulation, so
no form is built or compiled again after a process's first case.

Each case is written into DIR/.case_XXXX.tmp<pid> (the pid of its group's leader) and renamed
to DIR/case_XXXX when it ends: its run's outputs, or failed.json with the reason.  A re-run
with the same arguments skips the case directories that exist (resume), but solves again a
case that failed by an error that is not the case's own (CASE_ERRORS: its solve or its scene).
Rank 0 then reads them all back and writes sweep.csv, sweep.json and a plot of an observable
against the first parameter.
"""
import csv
import dataclasses
import hashlib
import itertools
import json
import logging
import math
import os
import shutil
import threading
import time
import tomllib
import traceback
from collections import deque
from pathlib import Path

import numpy as np
from mpi4py import MPI

from . import logs
from .results.plots import plot_observables
from .schema import SceneError, specs_of
from .scene import apply_overrides, read_scene_file, scene_from_dict
from .scene_tables import TABLES

log = logging.getLogger(__name__)

__all__ = ["Axis", "Case", "parse_param", "cases_of", "chunks_of", "plan", "run_sweep",
           "solve_chunk", "collect", "case_name", "check_ranks_per_case", "DEFAULT_CHUNK"]

DEFAULT_CHUNK = 4  # consecutive values of the first parameter solved in a row (warm starts)
SPEC_FILE = "sweep_spec.json"  # the arguments of the sweep that made DIR: a resume must match


@dataclasses.dataclass(frozen=True)
class Axis:
    """One swept scene key and its values."""
    key: str
    values: tuple


@dataclasses.dataclass(frozen=True)
class Case:
    """One point of the product: its number and {key: value}."""
    index: int
    params: dict


def _known_key(key):
    """A scene key section.name of the schema (or 'model'), else a SceneError listing them."""
    if key == "model":
        return
    section, _, name = key.partition(".")
    if section in TABLES and name in specs_of(TABLES[section][0]):
        return
    keys = ["model"] + [f"{s}.{n}" for s, (cls, _) in TABLES.items() for n in specs_of(cls)]
    raise SceneError(f"--param {key}: not a scene key; the keys are {', '.join(keys)} "
                     "(`fem-ribbon keys` describes them)")


def _value(key, text):
    """One value in TOML syntax (a number, true, "a string"), or a bare word such as rod."""
    try:
        return tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        if not text.strip():
            raise SceneError(f"--param {key}: an empty value") from None
        return text.strip()


def parse_param(text):
    """'key=start:stop:count' (count values, ends included) or 'key=v1,v2,...' -> Axis."""
    if "=" not in text:
        raise SceneError(f"--param {text!r}: expected key=start:stop:count or key=v1,v2,...")
    key, spec = (s.strip() for s in text.split("=", 1))
    _known_key(key)
    if ":" in spec:
        parts = spec.split(":")
        try:
            if len(parts) != 3:
                raise ValueError
            a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise SceneError(f"--param {key}={spec}: a range is start:stop:count, e.g. "
                             "0.01:0.4:32 (count an integer >= 1)") from None
        if n < 1 or not (math.isfinite(a) and math.isfinite(b)):
            raise SceneError(f"--param {key}={spec}: count must be >= 1 and start, stop finite")
        values = tuple(float(v) for v in np.linspace(a, b, n))
    else:
        values = tuple(_value(key, v) for v in spec.split(","))
    return Axis(key, values)


def cases_of(axes):
    """The cartesian product, the first axis varying fastest."""
    combos = itertools.product(*(a.values for a in reversed(axes)))
    return [Case(i, {a.key: v for a, v in zip(axes, reversed(c))}) for i, c in enumerate(combos)]


def chunks_of(cases, axes, size):
    """Runs of at most `size` consecutive cases along the first axis (never across its rows)."""
    n = len(axes[0].values)
    rows = [cases[i:i + n] for i in range(0, len(cases), n)]
    return [row[i:i + size] for row in rows for i in range(0, len(row), max(1, size))]


def _given_with(given, params):
    """The raw scene dict with the case's values set."""
    out = json.loads(json.dumps(given))  # a deep copy of TOML data
    for key, value in params.items():
        node = out
        *path, last = key.split(".")
        for p in path:
            node = node.setdefault(p, {})
        node[last] = value
    return out


def plan(scene_path, params, overrides=(), follow=False):
    """(axes, cases, raw scene dict): every case's scene is validated here, before any solve,
    so a bad key or value stops the sweep with the error naming it (and `follow` with a scene
    that has a load path of its own, which would start every case again at t = 0)."""
    path = Path(scene_path)
    given = apply_overrides(read_scene_file(path), overrides)
    axes = [parse_param(p) for p in params]
    if not axes:
        raise SceneError("a sweep needs at least one --param key=values")
    if len({a.key for a in axes}) != len(axes):
        raise SceneError("--param: each key may be swept once")
    cases = cases_of(axes)
    for c in cases:
        try:
            scene = scene_from_dict(_given_with(given, c.params), source=str(path))
            if follow and (scene.ramps or scene.continuation.method == "arclength"):
                raise SceneError("--follow continues the branch from case to case: the scene "
                                 "must have no load.ramp and continuation.method = 'load_path' "
                                 "(each case one equilibrium), got "
                                 + (f"{len(scene.ramps)} ramp(s)" if scene.ramps else "arclength"))
        except SceneError as e:
            shown = ", ".join(f"{k}={v}" for k, v in c.params.items())
            raise SceneError(f"sweep case {c.index} ({shown}): {e}") from None
    return axes, cases, given


def case_name(index):
    """The directory of a case."""
    return f"case_{index:04d}"


# failures that belong to the case (its scene, its solve): kept on resume; any other error (a
# bug, a JIT compilation that timed out) is solved again by a re-run
CASE_ERRORS = ("SolveFailure", "SceneError")


def _is_done(out, case):
    d = out / case_name(case.index)
    failed = d / "failed.json"
    if failed.exists():
        return json.loads(failed.read_text()).get("error") in CASE_ERRORS
    return d.is_dir()


def _write_json(path, data):
    from .results.summary import finite_or_none
    with open(path, "w") as fh:
        json.dump(finite_or_none(data)[0], fh, indent=2, allow_nan=False)


def _warm_or_cold(state):
    """An `initial` that starts from `state` where the space allows it, else the scene's start."""
    from .starts import from_state, set_start

    def initial(fm):
        if state is not None:
            try:
                return from_state(state)(fm)
            except ValueError:  # another mesh or degree: the scene's own start
                pass
        return set_start(fm)
    return initial


_LAST = {}  # this process's last Simulation: its compiled forms serve the next case (reuse)

# the communicator this process solves its cases on, and what its leader (rank 0 of it) names
# a case by: the leader's pid (its temporary directory) and COMM_WORLD rank (the record's rank)
_GROUP = {"comm": MPI.COMM_SELF, "pid": os.getpid(), "rank": MPI.COMM_WORLD.rank}
# how long [s] a rank whose case raised waits for the rest of its group to come out of the case
# (_agree): they come out at once when the error was collective (a scene error, a diverged
# solve), never when it was this rank's alone
GROUP_AGREE_TIMEOUT_S = 120.0


def check_ranks_per_case(k, size):
    """SceneError unless k is an integer >= 1 that divides the number of ranks `size`."""
    divisors = [d for d in range(1, size + 1) if size % d == 0]
    if isinstance(k, bool) or not isinstance(k, int) or k < 1 or size % k:
        raise SceneError(f"--ranks-per-case {k}: must divide the number of MPI ranks ({size}): "
                         f"one of {', '.join(map(str, divisors))}")


def _split(comm, k):
    """(group, leaders): `comm` cut into groups of k consecutive ranks, and the communicator of
    the groups' rank 0 (MPI.COMM_NULL on the other ranks).  k = 1: COMM_SELF and `comm`.
    Collective; _release frees them."""
    if k == 1:
        return MPI.COMM_SELF, comm
    group = comm.Split(comm.rank // k, comm.rank)
    leaders = comm.Split(0 if group.rank == 0 else MPI.UNDEFINED, comm.rank)
    return group, leaders


def _release(group, leaders):
    """Free what _split made, once the sweep is over, with the last case's objects
    if they live on `group` (a later run on another communicator cannot reuse them)."""
    if group == MPI.COMM_SELF:
        return
    sim = _LAST.get("sim")
    if sim is not None and sim.formulation.comm is group:
        del _LAST["sim"]
    group.Free()
    if leaders != MPI.COMM_NULL:
        leaders.Free()


def _join(group):
    """Make `group` this process's solving communicator; its leader's pid and rank shared.
    Collective on `group` (and on the group it leaves, whose outcome communicator is freed)."""
    named = (os.getpid(), MPI.COMM_WORLD.rank)
    pid, rank = group.bcast(named, root=0) if group.size > 1 else named
    old = _GROUP.get("outcome")
    if old is not None:
        old.Free()
    # a duplicate for _agree alone: its collective can never match one of the solve's
    outcome = group.Dup() if group.size > 1 else None
    _GROUP.update(comm=group, pid=pid, rank=rank, outcome=outcome)


def _agree(failed, what):
    """Whether `what` (a case, a warm-up) failed on some ranks of this process's group but not
    on all (False when solving alone), agreed once each has left it.  Collective on the group.

    A rank whose solve raised alone leaves the others inside one of the solve's collectives on
    the group, where they would wait for it for good: if the rest of the group has not come
    out within GROUP_AGREE_TIMEOUT_S, the rank logs why and aborts the whole MPI job (nothing
    else can free ranks blocked in a collective), rather than let the sweep hang."""
    check = _GROUP.get("outcome")
    if check is None:  # solving alone
        return False
    flags = np.array([int(failed), int(not failed)], dtype=np.int32)
    anyone = np.zeros_like(flags)  # (some rank failed, some rank did not)
    request = check.Iallreduce(flags, anyone, op=MPI.MAX)
    if not failed:  # if another rank failed alone, it aborts: no timeout needed here
        request.Wait()
        return bool(anyone.all())
    deadline = time.monotonic() + GROUP_AGREE_TIMEOUT_S
    while not request.Test():
        if time.monotonic() > deadline:
            log.error(f"fem_ribbon sweep: {what} raised on rank {MPI.COMM_WORLD.rank} while "
                      f"the other ranks of its group (--ranks-per-case {check.size}) have not "
                      f"come out of it in {GROUP_AGREE_TIMEOUT_S:g} s: they wait in a "
                      "collective for this rank; aborting the MPI job")
            for handler in logging.getLogger("fem_ribbon").handlers + logging.getLogger().handlers:
                handler.flush()
            MPI.COMM_WORLD.Abort(1)
        time.sleep(0.01)
    return bool(anyone.all())


def _solve_case(job, case, state):
    """Solve one case into its directory; returns (record, start state for the next case)."""
    from .simulation import run
    from .solver import SolveFailure
    from .starts import capture_state
    group = _GROUP["comm"]
    leader = group.rank == 0  # writes the case; the group's other ranks only solve
    out = Path(job["out"])
    final = out / case_name(case.index)
    tmp = out / f".{case_name(case.index)}.tmp{_GROUP['pid']}"  # the same on every rank
    if leader:
        shutil.rmtree(tmp, ignore_errors=True)
    t0 = time.perf_counter()
    record = {"case": case.index, "params": case.params, "rank": _GROUP["rank"],
              "warm_start": state is not None}
    next_state = None
    # the sweep's line per case stands for the case's own lines; the leader's warnings stand
    # for its group's, which a collective solve logs alike
    quiet = logging.WARNING if leader else logging.ERROR
    try:
        scene = scene_from_dict(_given_with(job["given"], case.params), source=job["source"])
        with logs.quiet(quiet):
            sim = run(scene, tmp, comm=group, petsc_options=job["petsc"],
                      initial=_warm_or_cold(state), reuse=_LAST.pop("sim", None))
        record["status"] = "ok"
        next_state = capture_state(sim.formulation) if job["follow"] else sim.start_state
        _LAST["sim"] = sim
    except Exception as err:  # one bad case never stops the sweep (KeyboardInterrupt does)
        if leader:
            tmp.mkdir(parents=True, exist_ok=True)
        record.update(status="failed", error=type(err).__name__, message=str(err),
                      snes_reason=getattr(err, "reason", None), step=getattr(err, "step", None))
        if not isinstance(err, (SolveFailure, SceneError)):
            record["traceback"] = traceback.format_exc()
        sim = getattr(err, "simulation", None)
        # a failed case's last state is no equilibrium of it: a followed branch starts again
        next_state = sim.start_state if sim is not None and not job["follow"] else None
        if sim is not None:
            _LAST["sim"] = sim
    if _agree(record["status"] == "failed", f"case {case.index}"):
        # it failed on some ranks of the group only (after the solve's last collective): the
        # case failed, and no rank keeps its objects, which the next case's reuse must agree on
        if record["status"] == "ok":
            record.update(status="failed", error="GroupFailure",
                          message="the case raised on another rank of its group")
        next_state = None
        _LAST.pop("sim", None)
    record["wall_time_s"] = time.perf_counter() - t0
    if leader:
        _write_case(out, case, tmp, final, record)
    return record, next_state


def _write_case(out, case, tmp, final, record):
    """The case's record into its temporary directory, then that renamed to the case's."""
    _write_json(tmp / ("failed.json" if record["status"] == "failed" else "case.json"), record)
    if final.exists():  # an earlier attempt that failed by no fault of the case
        old = out / f".{case_name(case.index)}.old{os.getpid()}"
        os.rename(final, old)
        shutil.rmtree(old, ignore_errors=True)
    try:
        os.rename(tmp, final)  # atomic: the case exists whole or not at all
    except OSError:  # another run wrote it meanwhile: keep that one
        shutil.rmtree(tmp, ignore_errors=True)


def solve_chunk(job, chunk):
    """Solve a chunk's cases in order, each (with warm starts) from the one before; skips cases
    already done.  Runs on any rank, collectively on its group (_GROUP) when that has several
    ranks; returns the records of the cases it solved."""
    group = _GROUP["comm"]
    done = [_is_done(Path(job["out"]), c) for c in chunk] if group.rank == 0 else None
    if group.size > 1:  # the leader's view: the group solves the same cases
        done = group.bcast(done, root=0)
    records, state = [], None
    for case, skip in zip(chunk, done):
        if skip:
            state = None  # its state is not in memory: the next case starts cold
            continue
        record, state = _solve_case(job, case, state if job["warm"] else None)
        records.append(record)
        if group.rank != 0:  # the leader logs the group's case
            continue
        shown = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                          for k, v in case.params.items())
        log.info(f"fem_ribbon sweep: case {case.index} ({shown}) {record['status']} on rank "
                 f"{record['rank']} in {record['wall_time_s']:.2f} s",
                 extra=logs.progress(case.index + 1, job["cases"], any_rank=True))
    return records


def _solve_in_group(job, chunk):
    """On a group leader: send the chunk to its group, then solve it with the group."""
    group = _GROUP["comm"]
    if group.size > 1:
        group.bcast(chunk, root=0)
    return solve_chunk(job, chunk)


def _serve_leader(job):
    """On a group's other ranks: solve each chunk the leader sends, until it sends None."""
    group = _GROUP["comm"]
    while (chunk := group.bcast(None, root=0)) is not None:
        solve_chunk(job, chunk)


def _schedule(executor, chunks, job, n_remote):
    """Every chunk solved once: n_remote kept in flight on the executor's workers (each done
    one takes the next chunk), the rest solved here on the master's own rank."""
    pending, lock, futures, records = deque(chunks), threading.Lock(), [], []

    def feed(_done=None):
        with lock:  # also held while appending, so `futures` is complete once pending is empty
            if pending:
                f = executor.submit(_solve_in_group, job, pending.popleft())
                futures.append(f)
                f.add_done_callback(feed)

    for _ in range(n_remote):
        feed()
    while True:
        with lock:
            chunk = pending.popleft() if pending else None
        if chunk is None:
            break
        records += _solve_in_group(job, chunk)
    with lock:
        started = list(futures)
    for f in started:
        records += f.result()
    return records


def _warm_up(job, case):
    """Build (and compile, on a cold cache) the formulation of a case on this process's group
    and keep it for its first case.  Rank 0's group does it first, alone: dolfinx's JIT makes
    a process wait, with a timeout, for a module that another process is compiling."""
    from . import compat
    from .planar import formulation_of
    from .observables import Sampler
    from .results.fields import OutputFields
    from .solver import NonlinearSolver
    compat.quiet_jit_logs()
    from .simulation import Simulation
    try:
        scene = scene_from_dict(_given_with(job["given"], case.params), source=job["source"])
        fm = formulation_of(scene, _GROUP["comm"])
        solver = NonlinearSolver(fm, scene.solver.prefix, scene.solver.options, job["petsc"])
        _LAST["sim"] = Simulation({}, fm, solver, Sampler(fm), OutputFields(fm), [], {})
        failed = False
    except Exception:  # the case itself will record what is wrong
        failed = True
    if _agree(failed, "the warm-up"):  # the group's ranks must agree on what the case reuses
        _LAST.pop("sim", None)


def _solve_all(job, chunks, todo, comm, k, group, leaders):
    """Every chunk solved once over `comm` in groups of k ranks (`group`, `leaders`: _split);
    the records on comm's rank 0 (None elsewhere).  Collective."""
    first = comm.rank < k  # rank 0's group
    if todo and first:  # compiles, if the cache is cold; then the others load it
        _warm_up(job, todo[0])
    comm.barrier()
    if todo and not first:  # rank 0's group is solving meanwhile: its first chunk is out
        _warm_up(job, todo[0])
    records = None
    if group.rank != 0:
        _serve_leader(job)
    elif leaders.size == 1:
        records = [r for c in chunks for r in _solve_in_group(job, c)]
    else:
        from mpi4py.futures import MPICommExecutor
        with MPICommExecutor(leaders, root=0) as executor:
            if executor is not None:
                records = _schedule(executor, chunks, job, leaders.size - 1)
    if group.rank == 0 and group.size > 1:  # the group's chunks are done: release its ranks
        group.bcast(None, root=0)
    return records


def _spec_of(scene_path, params, overrides, chunk, warm, follow):
    text = Path(scene_path).read_text()
    return {"scene": str(scene_path), "scene_sha1": hashlib.sha1(text.encode()).hexdigest(),
            "param": list(params), "set": list(overrides), "chunk": chunk, "warm": warm,
            "follow": follow}


def _check_spec(out, spec):
    """Create DIR with its spec, or check that DIR was made by the same arguments."""
    path = out / SPEC_FILE
    if path.exists():
        old = json.loads(path.read_text())
        if old != spec:
            differ = [k for k in spec if old.get(k) != spec[k]]
            raise SceneError(f"--out {out}: holds a sweep made with other arguments "
                             f"({', '.join(differ)} differ); use another directory")
        return
    out.mkdir(parents=True, exist_ok=True)
    _write_json(path, spec)


def run_sweep(scene_path, params, out, overrides=(), petsc_options=None, chunk=DEFAULT_CHUNK,
              warm=True, plot="energy", comm=MPI.COMM_WORLD, follow=False, ranks_per_case=1):
    """Run (or resume) a sweep on every rank of `comm`; returns the table's rows (every rank).
    `follow`: each case of a chunk starts from the equilibrium of the one before (module doc).
    `ranks_per_case`: each case solved on a group of that many ranks (it must divide
    comm.size).

    Collective.  Raises SceneError, on every rank, before any solve for a bad key or value."""
    check_ranks_per_case(ranks_per_case, comm.size)
    # PETSc's initialisation (at the import of petsc4py.PETSc) is collective on COMM_WORLD:
    # every rank must pass it here, before rank 0 alone compiles and the ranks part ways; the
    # other imports are done here too, by all ranks at once
    from petsc4py import PETSc  # noqa: F401
    from . import simulation  # noqa: F401
    axes, cases, given = plan(scene_path, params, overrides, follow)
    out = Path(out)
    error = None
    if comm.rank == 0:
        try:
            _check_spec(out, _spec_of(scene_path, params, overrides, chunk, warm, follow))
            for stale in out.glob(".case_*.*"):  # what an interrupted run left
                shutil.rmtree(stale, ignore_errors=True)
        except SceneError as e:
            error = str(e)
    error = comm.bcast(error, root=0)
    if error:
        raise SceneError(error)
    # a swept start (initial.*) must not be replaced by the neighbour's start
    warm = (warm or follow) and not any(a.key.startswith("initial.") for a in axes)
    job = {"out": str(out), "given": given, "source": str(scene_path),
           "petsc": dict(petsc_options or {}), "warm": warm, "follow": follow and warm,
           "cases": len(cases)}
    chunks = chunks_of(cases, axes, chunk)
    todo = [c for c in cases if not _is_done(out, c)]
    per_case = f", {ranks_per_case} per case" if ranks_per_case > 1 else ""
    log.info(f"fem_ribbon sweep: {len(cases)} case(s) of {', '.join(a.key for a in axes)}, "
             f"{len(cases) - len(todo)} already done, in chunks of {chunk} on {comm.size} MPI "
             f"rank(s){per_case}")
    t0 = time.perf_counter()
    group, leaders = _split(comm, ranks_per_case)
    _join(group)
    try:
        records = _solve_all(job, chunks, todo, comm, ranks_per_case, group, leaders)
    finally:  # a later solve_chunk outside a sweep solves alone
        _join(MPI.COMM_SELF)
        _release(group, leaders)
    rows = None
    if comm.rank == 0:
        rows = collect(out, axes, cases)
        _write_tables(out, axes, rows, plot, {
            "ranks": comm.size, "ranks_per_case": ranks_per_case, "chunk": chunk, "warm": warm,
            "follow": job["follow"],
            "cases_solved": len(records),
            "cases_skipped": len(cases) - len(records),
            "wall_time_s": time.perf_counter() - t0,
            "parameters": {a.key: list(a.values) for a in axes}})
        failed = [r["case"] for r in rows if r["status"] != "ok"]
        log.info(f"fem_ribbon sweep: {len(rows) - len(failed)} of {len(rows)} case(s) converged"
                 + (f"; failed: {failed}" if failed else "") + f"; table {out / 'sweep.csv'}")
    return comm.bcast(rows, root=0)


def _flat(obs):
    """Scalar observables, a vector's components as name[i]."""
    out = {}
    for k, v in obs.items():
        if isinstance(v, bool) or isinstance(v, str):
            continue
        if isinstance(v, (int, float)):
            out[k] = v
        elif isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                         for x in v) and len(v) <= 4:
            out.update({k: v[0]} if len(v) == 1 else {f"{k}[{i}]": x for i, x in enumerate(v)})
    return out


_STEP_KEYS = ("step", "t", "newton_iterations", "residual", "retries")
SPECIAL_KINDS = ("fold", "bifurcation")


def _specials(summary):
    """A continuation case's located folds and bifurcations on its main branch (branch 1) as
    columns: `bifurcations`, `folds` (how many), `bifurcation_1`, `fold_1`, ... the ramped
    parameter there (branch.json's `parameter`; NaN for one bracketed but not located)."""
    record = summary.get("continuation")
    if not record:
        return {}
    main = [sp for sp in record.get("specials", []) if sp.get("branch") == 1]
    out = {}
    for kind in SPECIAL_KINDS:
        found = [sp for sp in main if sp.get("kind") == kind]
        out[f"{kind}s"] = len(found)
        for i, sp in enumerate(found, 1):
            value = sp.get("parameter") if sp.get("located") else None
            out[f"{kind}_{i}"] = math.nan if value is None else value
    return out


def collect(out, axes, cases):
    """One row per case from its directory: parameters, status, energy, the last step's
    observables, Newton iterations and wall time, a continuation's located specials
    (_specials); failed cases with their reason."""
    rows = []
    for c in cases:
        d = Path(out) / case_name(c.index)
        row = {"case": c.index, **c.params}
        failed, summary, record = d / "failed.json", d / "summary.json", d / "case.json"
        if failed.exists():
            f = json.loads(failed.read_text())
            row.update(status="failed", reason=f.get("message", ""),
                       snes_reason=f.get("snes_reason") or "", wall_time_s=f.get("wall_time_s"),
                       rank=f.get("rank"))
        elif summary.exists():
            s = json.loads(summary.read_text())
            row["status"] = "ok" if s.get("converged") else "not converged"
            row["energy"] = s.get("energy")
            row["energy_normalized"] = s.get("energy_normalized")
            row["newton_iterations"] = s.get("newton_iterations")
            last = (s.get("observables") or [{}])[-1]
            row.update({k: v for k, v in _flat(last).items()
                        if k not in _STEP_KEYS and k not in row})
            row.update(_specials(s))
            row["wall_time_s"] = s.get("wall_time_s", {}).get("total")
            if record.exists():  # which rank solved it, and from what start
                r = json.loads(record.read_text())
                row.update(rank=r.get("rank"), warm_start=int(bool(r.get("warm_start"))))
        else:
            row.update(status="missing", reason="no output (the run stopped)")
        rows.append({k: (math.nan if v is None and k != "reason" else v) for k, v in row.items()})
    return rows


def _cell(v):
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return "" if v is None else str(v)


def _write_tables(out, axes, rows, plot, meta):
    """sweep.csv (the labels, then every numeric column), sweep.json and the plot."""
    labels = ["case"] + [a.key for a in axes] + ["status", "reason", "snes_reason"]
    numeric = [k for k in dict.fromkeys(k for r in rows for k in r) if k not in labels
               and all(isinstance(r.get(k, 0.0), (int, float)) for r in rows)]
    with open(out / "sweep.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(labels + numeric)
        for r in rows:
            w.writerow([_cell(r.get(k)) for k in labels + numeric])
    _write_json(out / "sweep.json", {**meta, "cases": rows})
    ok = [r for r in rows if r["status"] == "ok"]
    x = axes[0].key
    if ok and plot and all(isinstance(r.get(x), (int, float)) for r in ok):
        if all(isinstance(r.get(plot), (int, float)) for r in ok):
            plot_observables(out, ok, [[x, plot]])
        else:
            log.warning(f"fem_ribbon sweep: no plot: '{plot}' is not a scalar of every converged case")
