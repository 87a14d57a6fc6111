"""Two processes compiling the same form at once on an empty JIT cache (a sweep's ranks, each
on MPI.COMM_SELF): under compat.jit_guard the second waits for the first and loads its module;
without it, dolfinx makes the second wait with a timeout (here 1 s, from the user's
dolfinx_jit_parameters.json) and fail.

The form is a Jacobian large enough that its compilation outlasts that timeout.
"""
import json
import os
import subprocess
import sys

import pytest

from conftest import ROOT

RACE = """
import sys
import ufl
from mpi4py import MPI
import dolfinx.fem, dolfinx.mesh
from fem_ribbon import compat
guarded = sys.argv[1] == "guarded"
mesh = dolfinx.mesh.create_unit_interval(MPI.COMM_SELF, 4)
element = ufl.VectorElement("Lagrange", mesh.ufl_cell(), 2, dim=4)
world = MPI.COMM_WORLD
for rank in range(world.size):  # the element one process after the other: only the form races
    if world.rank == rank:
        V = dolfinx.fem.FunctionSpace(mesh, element)
    world.barrier()
u = dolfinx.fem.Function(V)
g = ufl.grad(u)
energy = ufl.inner(g, g) / (1.0 + ufl.dot(u, u)) ** 1.5 * ufl.dx
J = ufl.derivative(ufl.derivative(energy, u), u)
world.barrier()  # both processes start compiling the same module at once
try:
    (compat.form if guarded else dolfinx.fem.form)(J)
    print("RESULT ok", flush=True)
except Exception as err:
    print("RESULT", type(err).__name__, flush=True)
"""


def race(tmp_path, mode):
    """The RESULT line of each of two ranks racing on an empty cache."""
    cache, config = tmp_path / mode / "cache", tmp_path / mode / "config"
    (config / "dolfinx").mkdir(parents=True)
    (config / "dolfinx" / "dolfinx_jit_parameters.json").write_text(json.dumps({"timeout": 1}))
    script = tmp_path / mode / "race.py"
    script.write_text(RACE)
    cmd = ["mpirun", "-n", "2", "--oversubscribe", "env", f"PYTHONPATH={ROOT}",
           f"XDG_CACHE_HOME={cache}", f"XDG_CONFIG_HOME={config}", sys.executable, str(script),
           mode]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=200,
                       env={**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1",
                            "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"})
    assert r.returncode == 0, r.stderr[-2000:]
    return sorted(line.split()[1] for line in r.stdout.splitlines() if line.startswith("RESULT"))


@pytest.mark.mpi
def test_the_second_process_waits_for_the_first_under_the_guard(tmp_path):
    bare = race(tmp_path, "bare")
    if bare == ["ok", "ok"]:
        pytest.skip("the form compiled within dolfinx's 1 s wait here: no race to show")
    assert bare == ["TimeoutError", "ok"]
    assert race(tmp_path, "guarded") == ["ok", "ok"]
