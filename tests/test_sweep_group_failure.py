"""A case that raises on one rank of a sweep's group (--ranks-per-case 2 on 2 ranks): the group
fails together instead of hanging in a collective (fem_ribbon.sweep._agree).

Each test runs a sweep under `mpirun -n 2` in which simulation.run raises on rank 1 only:
before the solve (rank 0 is then inside the solve's collectives for good: the job must abort
with the reason logged, within the subprocess timeout) or after it (the case must be recorded
failed on the whole group, and the next case must not hang on a reuse the ranks disagree on)."""
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap

import pytest

from conftest import ROOT

SCENE = ROOT / "demos" / "elastica" / "elastica.toml"
BASE = ["mesh.elements=16", "output.picture=false", "output.xdmf=false"]
TIMEOUT = 300  # [s] of the whole mpirun job: a hang fails the test instead of stalling it

SCRIPT = """
import json, sys
from mpi4py import MPI
from fem_ribbon import simulation, sweep
real_run = simulation.run
WHEN = {when!r}

def run(*args, **kwargs):  # raises on rank 1 alone, before or after the real solve
    if MPI.COMM_WORLD.rank == 1 and WHEN == "before":
        raise RuntimeError("injected on rank 1 before the solve")
    sim = real_run(*args, **kwargs)
    if MPI.COMM_WORLD.rank == 1:
        raise RuntimeError("injected on rank 1 after the solve")
    return sim

simulation.run = run
sweep.GROUP_AGREE_TIMEOUT_S = 2.0
rows = sweep.run_sweep({scene!r}, ["ribbon.width=0.01,0.02"], {out!r}, {base!r}, chunk=2,
                       ranks_per_case=2)
if MPI.COMM_WORLD.rank == 0:
    print("ROWS " + json.dumps([r["status"] for r in rows]))
"""


def _run_injected(tmp_path, when):
    if shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    script = tmp_path / "inject.py"
    out = tmp_path / "sweep"
    script.write_text(textwrap.dedent(SCRIPT.format(when=when, scene=str(SCENE), out=str(out),
                                                    base=BASE)))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    cmd = [shutil.which("mpirun"), "-n", "2", "--oversubscribe", sys.executable, str(script)]
    # its own session: on a hang the whole job (mpirun and both ranks) is killed, not mpirun only
    job = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, start_new_session=True)
    try:
        stdout, stderr = job.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(job.pid, signal.SIGKILL)
        job.communicate()
        pytest.fail(f"the sweep hung: no end within {TIMEOUT} s")
    return subprocess.CompletedProcess(cmd, job.returncode, stdout, stderr), out


@pytest.mark.mpi
def test_a_case_raising_on_one_rank_before_its_solve_aborts_the_job(tmp_path):
    r, _ = _run_injected(tmp_path, "before")
    text = r.stdout + r.stderr
    assert r.returncode != 0, text[-3000:]
    assert "case 0 raised on rank 1" in text and "aborting the MPI job" in text, text[-3000:]
    assert "ROWS" not in r.stdout


@pytest.mark.mpi
def test_a_case_raising_on_one_rank_after_its_solve_fails_on_the_whole_group(tmp_path):
    r, out = _run_injected(tmp_path, "after")
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    rows = json.loads(r.stdout.split("ROWS ", 1)[1].splitlines()[0])
    assert rows == ["failed", "failed"]
    for i in range(2):  # the leader solved the case but records its group's failure
        failed = json.loads((out / f"case_{i:04d}" / "failed.json").read_text())
        assert failed["error"] == "GroupFailure", failed
