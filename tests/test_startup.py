"""The process start (fem_ribbon.startup): MPI's singleton settings apply only without a
launcher and only to this process's MPI_Init, runs under mpirun still work, and ufl / ffcx
imported without pkg_resources report the versions pkg_resources reports."""
import json
import os
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT
from fem_ribbon import startup

LAUNCHERS = startup.LAUNCHER_VARIABLES


def _python(code, env=None, timeout=300):
    """The JSON a fresh interpreter prints on its last line, running `code`."""
    base = {k: v for k, v in os.environ.items() if k not in LAUNCHERS}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                       timeout=timeout, env={**base, "PYTHONPATH": str(ROOT), **(env or {})})
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


# prints its record, or writes it to DIR/rank<r>.json given DIR (ranks' lines can interleave)
def _outside_mpi():
    """os.environ as given: if this process initialised MPI (a test imported mpi4py.MPI), Open
    MPI added its singleton's variables to the C environment, which a child inherits unless
    given an environment, and an mpirun started under them fails."""
    return dict(os.environ)


def _mpirun_two(*args):
    """python ARGS on 2 ranks (skipped without mpirun), in the environment as given."""
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        pytest.skip("mpirun not installed")
    return subprocess.run([mpirun, "-n", "2", "--oversubscribe", "env", f"PYTHONPATH={ROOT}",
                           sys.executable, *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=600, env=_outside_mpi())


START = """
import json, os, sys
from fem_ribbon import startup
applied = startup.start_mpi()
from mpi4py import MPI
world = MPI.COMM_WORLD
record = json.dumps({"applied": applied, "size": world.size,
                     "total": world.allreduce(world.rank + 1),
                     "left": {k: v for k, v in os.environ.items() if k.startswith("OMPI_MCA_")}})
if len(sys.argv) > 1:
    open(os.path.join(sys.argv[1], f"rank{world.rank}.json"), "w").write(record)
else:
    print(record)
"""


def test_launched_reads_the_launchers_rank_variables():
    assert not startup.launched({})
    assert not startup.launched({"HOME": "/root", "OMPI_MCA_pml": "ob1"})
    for name in ("OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"):
        assert startup.launched({name: "0"})


def test_a_singleton_gets_the_settings_for_its_mpi_init_only():
    user = {k: v for k, v in os.environ.items() if k.startswith("OMPI_MCA_")}
    out = _python(START)
    expected = {k: v for k, v in startup.SINGLETON_MCA.items() if "OMPI_MCA_" + k not in user}
    assert out["applied"] == expected and out["size"] == 1 and out["total"] == 1
    assert out["left"] == user  # the environment is the user's again after MPI_Init


def test_a_parameter_the_user_set_is_left_as_set():
    out = _python(START, env={"OMPI_MCA_pml": "ob1", "OMPI_MCA_ess_singleton_isolated": "0"})
    assert out["applied"] == {} and out["size"] == 1
    assert out["left"]["OMPI_MCA_ess_singleton_isolated"] == "0"


def test_nothing_is_set_when_mpi_is_already_initialised():
    out = _python("import mpi4py.MPI\n" + START)
    assert out["applied"] == {} and out["size"] == 1


@pytest.mark.mpi
def test_under_mpirun_nothing_is_set_and_the_ranks_communicate(tmp_path):
    script = tmp_path / "start.py"
    script.write_text(START)
    r = _mpirun_two(str(script), str(tmp_path))
    assert r.returncode == 0, r.stderr[-3000:]
    outs = [json.loads((tmp_path / f"rank{i}.json").read_text()) for i in range(2)]
    for out in outs:
        assert out["applied"] == {} and out["size"] == 2 and out["total"] == 3


@pytest.mark.mpi
def test_the_command_line_runs_under_mpirun(tmp_path):
    """fem-ribbon run on 2 ranks after startup.start(): the partitioned solve converges."""
    out = tmp_path / "el"
    r = _mpirun_two("-m", "fem_ribbon", "run",
                    str(ROOT / "demos" / "elastica" / "elastica.toml"), "--out", str(out),
                    "--set", "mesh.elements=8", "--set", "load.steps=2",
                    "--set", "output.picture=false", "--set", "output.xdmf=false")
    assert r.returncode == 0, r.stderr[-3000:]
    s = json.loads((out / "summary.json").read_text())
    assert s["converged"] and s["mpi_ranks"] == 2


def test_ufl_and_ffcx_report_the_versions_pkg_resources_reports():
    out = _python("""
import json, sys
from fem_ribbon import startup
startup.import_fenics()
import ffcx, ufl
skipped = "pkg_resources" not in sys.modules
import pkg_resources  # the real module, after the imports
print(json.dumps({"skipped": skipped, "ufl": ufl.__version__, "ffcx": ffcx.__version__,
                  "real": hasattr(pkg_resources, "working_set"),
                  "ufl_pr": pkg_resources.get_distribution("fenics-ufl").version,
                  "ffcx_pr": pkg_resources.get_distribution("fenics-ffcx").version}))
""")
    assert out["skipped"] and out["real"]
    assert out["ufl"] == out["ufl_pr"] and out["ffcx"] == out["ffcx_pr"]
