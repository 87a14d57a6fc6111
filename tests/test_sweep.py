"""Parameter sweeps (fem_ribbon.sweep): the same table on 2 ranks as serially (one case per
rank, or each case on both), resume, a failed case recorded while the others complete,
validation before any solve; and Formulation.retarget (one set of compiled forms for another
width, length, ν or stiffness) against fresh formulations."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon.cli import main
from fem_ribbon.scene import SceneError, load_scene
from fem_ribbon.simulation import run
from fem_ribbon.sweep import cases_of, chunks_of, parse_param, run_sweep

from conftest import ROOT

SCENE = ROOT / "demos" / "elastica" / "elastica.toml"
BASE = ["mesh.elements=16", "output.picture=false", "output.xdmf=false"]
WIDTHS = "ribbon.width=0.01:0.04:4"
RTOL = 1e-10  # the same solves in another order: equal to the solver's tolerance
NOT_COMPARED = ("wall_time_s", "rank", "warm_start")  # how, not what


def _numbers(rows):
    """{(case, column): value} of the numeric columns that describe the solution."""
    return {(r["case"], k): v for r in rows for k, v in r.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in NOT_COMPARED}


def _same_table(a, b):
    na, nb = _numbers(a), _numbers(b)
    assert na.keys() == nb.keys()
    for key, v in na.items():
        w = nb[key]
        scale = max(abs(v), abs(w), 1e-300)
        assert (np.isnan(v) and np.isnan(w)) or abs(v - w) <= RTOL * max(scale, 1.0), (key, v, w)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    rows = run_sweep(SCENE, [WIDTHS], out, BASE, chunk=2)
    return out, rows


def test_parse_param_ranges_and_lists():
    a = parse_param("ribbon.width=0.01:0.4:32")
    assert a.key == "ribbon.width" and len(a.values) == 32
    assert a.values[0] == 0.01 and a.values[-1] == 0.4
    assert parse_param("ribbon.poisson_ratio=0,0.3,0.5").values == (0, 0.3, 0.5)
    assert parse_param("model=rod,sadowsky").values == ("rod", "sadowsky")
    cases = cases_of([parse_param("ribbon.width=1,2,3"), parse_param("ribbon.poisson_ratio=0,0.5")])
    assert [c.params["ribbon.width"] for c in cases] == [1, 2, 3, 1, 2, 3]  # first axis fastest
    axes = [parse_param("ribbon.width=1,2,3"), parse_param("ribbon.poisson_ratio=0,0.5")]
    assert [[c.index for c in ch] for ch in chunks_of(cases, axes, 2)] == [[0, 1], [2], [3, 4], [5]]


@pytest.mark.parametrize("param, words", [
    ("ribbon.wdth=0.1,0.2", ["ribbon.wdth", "not a scene key"]),
    ("ribbon.width=0.1:0.2", ["start:stop:count"]),
    ("ribbon.width=0.1,2.0", ["case 1", "ribbon.width", "ribbon.length"]),  # W < L
    ("ribbon.poisson_ratio=0.2,0.7", ["ribbon.poisson_ratio", "0.5"]),
])
def test_bad_parameters_are_refused_before_any_solve(param, words, tmp_path):
    out = tmp_path / "sweep"
    with pytest.raises(SceneError) as err:
        run_sweep(SCENE, [param], out, BASE)
    for w in words:
        assert w in str(err.value), str(err.value)
    assert not out.exists()  # nothing was solved, nothing written
    assert main(["sweep", str(SCENE), "--param", param, "--out", str(out)]) == 2


def test_serial_sweep_table(serial):
    out, rows = serial
    assert [r["status"] for r in rows] == ["ok"] * 4
    # the elastica's energy is B = D W times a function of the shape, which W does not change
    E = np.array([r["energy"] for r in rows])
    W = np.array([r["ribbon.width"] for r in rows])
    assert np.allclose(E / W, E[0] / W[0], rtol=1e-8)
    assert [r["warm_start"] for r in rows] == [0, 1, 0, 1]  # chunks of 2: the second is warm
    for name in ("sweep.csv", "sweep.json", "plot_energy_vs_ribbon.width.png"):
        assert (out / name).exists()
    assert len((out / "sweep.csv").read_text().splitlines()) == 5
    assert json.loads((out / "sweep.json").read_text())["cases_solved"] == 4


def test_a_continuation_sweep_records_its_bifurcations(serial, tmp_path):
    """The cylindrical ring's rod (demos/cylindrical_ring) for two twisting stiffnesses: each
    row carries the main branch's located bifurcations, the closed-form thresholds of the
    ring's modes n = 2, 3, ... (the branch's last point passes rho = 8, and for C = B1 the
    mode n = 3 at rho = 9); a load-path sweep's rows have no such columns."""
    from fem_ribbon.exact import rod_ring_threshold
    ring = ROOT / "demos" / "cylindrical_ring" / "cylindrical_ring_rod.toml"
    rows = run_sweep(ring, ["rod.twisting_stiffness=0.05,0.1"], tmp_path / "ring",
                     BASE + ["continuation.ds_max=0.3"])
    assert [r["status"] for r in rows] == ["ok", "ok"]
    L = load_scene(ring).ribbon.length
    B1, B2 = load_scene(ring).rod.bending_stiffness
    for r, count in zip(rows, (2, 1)):
        assert r["bifurcations"] == count and r["folds"] == 0
        for k in range(1, count + 1):
            rho_c = rod_ring_threshold(B1, B2, r["rod.twisting_stiffness"], n=k + 1)
            rho_h = r[f"bifurcation_{k}"] * L / (2.0 * np.pi)  # the ramped omega1^r there
            assert abs(rho_h / rho_c - 1.0) < 1e-3, (k, rho_h, rho_c)  # 16 P2: ~1e-4
    header = (tmp_path / "ring" / "sweep.csv").read_text().splitlines()[0].split(",")
    assert {"bifurcations", "folds", "bifurcation_1"} <= set(header)
    assert not any(k.startswith(("bifurcation", "fold")) for k in serial[1][0])


def _sweep_on_two_ranks(out, *extra):
    """`mpirun -n 2 fem-ribbon sweep` of the serial fixture's cases: the finished process."""
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        pytest.skip("mpirun not installed")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    cmd = [mpirun, "-n", "2", "--oversubscribe", sys.executable, "-m", "fem_ribbon", "sweep",
           str(SCENE), "--param", WIDTHS, "--out", str(out), "--chunk", "2", *extra]
    for s in BASE:
        cmd += ["--set", s]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)


@pytest.mark.mpi
def test_two_ranks_give_the_serial_table(serial, tmp_path):
    out = tmp_path / "mpi"
    r = _sweep_on_two_ranks(out)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    rows = json.loads((out / "sweep.json").read_text())["cases"]
    _same_table(serial[1], rows)
    assert {row["rank"] for row in rows} == {0, 1}  # rank 0 solves too


@pytest.mark.mpi
def test_two_ranks_per_case_give_the_serial_table(serial, tmp_path):
    """--ranks-per-case 2 on 2 ranks: one group, every case's mesh partitioned over both."""
    out = tmp_path / "group"
    r = _sweep_on_two_ranks(out, "--ranks-per-case", "2")
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    meta = json.loads((out / "sweep.json").read_text())
    _same_table(serial[1], meta["cases"])
    assert meta["ranks_per_case"] == 2 and meta["cases_solved"] == 4
    assert [row["rank"] for row in meta["cases"]] == [0] * 4  # the group's leader's rank
    assert [row["warm_start"] for row in meta["cases"]] == [0, 1, 0, 1]  # as serially
    for i in range(4):  # solved on the sub-communicator of 2 ranks, written once
        assert json.loads((out / f"case_{i:04d}" / "summary.json").read_text())["mpi_ranks"] == 2
    assert not list(out.glob(".case_*"))
    # one line per case, from the leader only (extra=ANY_RANK would let the other rank print)
    assert sum(" case 1 " in line for line in r.stdout.splitlines()) == 1, r.stdout


@pytest.mark.mpi
def test_ranks_per_case_must_divide_the_ranks(tmp_path):
    out = tmp_path / "bad"
    r = _sweep_on_two_ranks(out, "--ranks-per-case", "3")
    assert r.returncode == 2, r.stdout[-3000:] + r.stderr[-3000:]
    assert "--ranks-per-case 3" in r.stderr and "1, 2" in r.stderr, r.stderr[-3000:]
    assert not out.exists()  # refused before anything was written or solved


@pytest.mark.parametrize("k", [0, 2])
def test_bad_ranks_per_case_is_refused_on_one_rank(k, tmp_path):
    out = tmp_path / "bad"
    with pytest.raises(SceneError, match=f"--ranks-per-case {k}: must divide"):
        run_sweep(SCENE, [WIDTHS], out, BASE, ranks_per_case=k)
    assert main(["sweep", str(SCENE), "--param", WIDTHS, "--out", str(out),
                 "--ranks-per-case", str(k)]) == 2
    assert not out.exists()


def test_resume_skips_done_cases_and_gives_the_same_table(serial, tmp_path):
    out = tmp_path / "resume"
    shutil.copytree(serial[0], out)
    for i in (1, 3):  # as if the sweep had been killed before these cases ended
        shutil.rmtree(out / f"case_{i:04d}")
    (out / ".case_0001.tmp12345").mkdir()  # what a killed case leaves
    shutil.rmtree(out / "case_0002")  # a case that failed by no fault of its own: solved again
    (out / "case_0002").mkdir()
    (out / "case_0002" / "failed.json").write_text(json.dumps({"error": "TimeoutError"}))
    kept = (out / "case_0000" / "summary.json").stat().st_mtime_ns
    rows = run_sweep(SCENE, [WIDTHS], out, BASE, chunk=2)
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["cases_solved"] == 3 and meta["cases_skipped"] == 1
    assert (out / "case_0000" / "summary.json").stat().st_mtime_ns == kept
    assert not list(out.glob(".case_*"))
    _same_table(serial[1], rows)
    with pytest.raises(SceneError, match="other arguments"):  # another sweep into the same DIR
        run_sweep(SCENE, ["ribbon.width=0.01:0.04:5"], out, BASE)


KILL_AXES = [WIDTHS, "ribbon.poisson_ratio=0,0.3"]  # 8 cases


def _sweep_command(out, mpi):
    cmd = [sys.executable, "-m", "fem_ribbon", "sweep", str(SCENE), "--out", str(out), "--chunk", "1"]
    for p in KILL_AXES:
        cmd += ["--param", p]
    for s in BASE:
        cmd += ["--set", s]
    return ([shutil.which("mpirun"), "-n", "2", "--oversubscribe"] if mpi else []) + cmd


def _kill_session(sid):
    """SIGKILL every process of session `sid` (as a batch system ends a job), until none is left."""
    while True:
        pids = []
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                fields = stat.read_text().rsplit(")", 1)[1].split()
            except OSError:  # the process ended meanwhile
                continue
            if int(fields[3]) == sid and fields[0] != "Z":  # fields[3]: the session id
                pids.append(int(stat.parent.name))
        if not pids:
            return
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.05)


@pytest.mark.mpi
def test_a_killed_sweep_resumes_to_the_same_table(tmp_path):
    """SIGKILL to the whole mpirun job once the first case is written, then the same command."""
    if shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    whole = run_sweep(SCENE, KILL_AXES, tmp_path / "whole", BASE, chunk=1)
    out = tmp_path / "killed"
    job = subprocess.Popen(_sweep_command(out, mpi=True), env=env, start_new_session=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while not list(out.glob("case_*/summary.json")) and job.poll() is None:
        assert time.monotonic() < deadline, "no case finished in 300 s"
        time.sleep(0.02)
    _kill_session(job.pid)  # the ranks have process groups of their own: kill the session
    job.wait()
    done = len(list(out.glob("case_*/summary.json")))
    assert 1 <= done < 8, f"{done} of 8 cases were done when the job was killed"
    assert not (out / "sweep.json").exists()  # the table is written at the end only
    r = subprocess.run(_sweep_command(out, mpi=True), env=env, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["cases_skipped"] == done and meta["cases_solved"] == 8 - done
    assert not list(out.glob(".case_*"))  # what the killed cases left is cleaned away
    _same_table(whole, meta["cases"])


TWISTED = ROOT / "demos" / "twisted_strip" / "twisted_strip.toml"
# the twisted strip without its eta ramp: one equilibrium per case, from the helix of eta = 0.5
# (exact at the first angle, 3.354 rad) for a cold case
ONE_SOLVE = ["mesh.elements=12", "load.ramp=[]", "load.steps=1", "start.eta=0.5", "end.eta=0.5",
             "output.picture=false", "output.xdmf=false"]
ANGLES = "end.rotation_angle=3.3541019662496847:2.9016:4"


def test_follow_continues_the_branch_along_the_axis(tmp_path):
    """--follow: each case from its neighbour's equilibrium.  Where a cold case converges it
    lands on the same equilibrium, in no more Newton iterations; the followed branch goes on
    where cold starts from the helix stop converging (the end turned 0.45 rad away from it)."""
    followed = run_sweep(TWISTED, [ANGLES], tmp_path / "f", ONE_SOLVE, chunk=4, follow=True)
    cold = run_sweep(TWISTED, [ANGLES], tmp_path / "c", ONE_SOLVE, chunk=1, warm=False)
    assert [r["status"] for r in followed] == ["ok"] * 4
    assert [r["warm_start"] for r in followed] == [0, 1, 1, 1]
    both = [i for i, r in enumerate(cold) if r["status"] == "ok"]
    assert len(both) >= 2
    for i in both:
        assert followed[i]["energy"] == pytest.approx(cold[i]["energy"], rel=1e-9)
        assert followed[i]["newton_iterations"] <= cold[i]["newton_iterations"]
    assert json.loads((tmp_path / "f" / "sweep.json").read_text())["follow"] is True


def test_follow_refuses_a_scene_with_a_load_path(tmp_path):
    with pytest.raises(SceneError, match="--follow"):
        run_sweep(SCENE, [WIDTHS], tmp_path / "x", BASE, follow=True)
    assert not (tmp_path / "x").exists()


def test_a_failed_case_is_recorded_and_the_others_complete(tmp_path):
    # Newton limited to 10 iterations: the first of 12 load steps needs 12, so it takes
    # halvings of the increment to converge, and without retries the case fails
    out = tmp_path / "bad"
    code = main(["sweep", str(SCENE), "--param", "load.max_retries=8,0,9", "--out", str(out),
                 "--set", "solver.options={snes_max_it = 10}",
                 *sum((["--set", s] for s in BASE), [])])
    assert code == 1
    rows = json.loads((out / "sweep.json").read_text())["cases"]
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    failed = json.loads((out / "case_0001" / "failed.json").read_text())
    assert failed["error"] == "SolveFailure" and "did not converge" in failed["message"]
    assert failed["snes_reason"].startswith("DIVERGED")
    assert rows[1]["reason"] == failed["message"]
    assert rows[0]["energy"] == pytest.approx(rows[2]["energy"], rel=1e-8)
    # a re-run keeps the case's own failure: nothing is solved again
    args = ["sweep", str(SCENE), "--param", "load.max_retries=8,0,9", "--out", str(out),
            "--set", "solver.options={snes_max_it = 10}", *sum((["--set", s] for s in BASE), [])]
    assert main(args) == 1
    assert json.loads((out / "sweep.json").read_text())["cases_solved"] == 0


@pytest.mark.parametrize("base, changes", [
    (["ribbon.natural_curvature=[0.0, 0.0, 1.0]"],
     [["ribbon.width=0.03"], ["ribbon.length=1.3"], ["ribbon.poisson_ratio=0.4"]]),
    (["model=rod", "rod.natural_strains=[0.5, 0.0, 0.0]"],
     [["rod.bending_stiffness=[2.0, 1.5]"], ["rod.twisting_stiffness=0.5", "ribbon.length=0.8"]]),
])
def test_retargeted_formulation_gives_the_fresh_answer(base, changes):
    """simulation.run(reuse=...) on another width, length, ν or stiffness: no form is built
    again, and the energy is that of a fresh formulation."""
    ramp = '[{parameter = "end.displacement", start = [0.0, 0.0, 0.0], stop = [-0.5, 0.0, 0.0]}]'
    opts = BASE + ["mesh.degree=2", "load.steps=4", f"load.ramp={ramp}"] + base
    previous = run(load_scene(SCENE, opts), None, comm=MPI.COMM_SELF)
    energies = {previous.summary["energy"]}
    for extra in changes:
        scene = load_scene(SCENE, opts + extra)
        fresh = run(scene, None, comm=MPI.COMM_SELF)
        reused = run(scene, None, comm=MPI.COMM_SELF, reuse=previous)
        assert reused.formulation is previous.formulation and reused.summary["wall_time_s"]["jit"] == 0
        assert reused.summary["energy"] == pytest.approx(fresh.summary["energy"], rel=1e-11)
        energies.add(round(fresh.summary["energy"], 8))
        previous = reused
    assert len(energies) == len(changes) + 1  # every change changed the answer


def test_another_mesh_is_not_retargeted():
    a = run(load_scene(SCENE, BASE + ["load.steps=2"]), None, comm=MPI.COMM_SELF)
    scene = load_scene(SCENE, ["mesh.elements=12", "load.steps=2"])
    assert not a.formulation.retarget(scene)
    b = run(scene, None, comm=MPI.COMM_SELF, reuse=a)
    assert b.formulation is not a.formulation
