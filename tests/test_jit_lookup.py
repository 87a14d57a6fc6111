"""compat's JIT cache lookup (compat._by_name): a cached module is loaded by its file name,
a changed form gets its own module (never another form's), a module not in the cache is
compiled by ffcx, and loading a cached module does not wait for the cache's lock (which
another process holds while it compiles)."""
import fcntl
import json
import os
import subprocess
import sys

from conftest import ROOT

FORMS = """
import json, sys
import ffcx.codegeneration.jit as jit
import ufl
from mpi4py import MPI
import dolfinx.fem
from fem_ribbon import compat
calls = {"ffcx": 0}
original = jit.get_cached_module.ffcx_lookup
def counted(*args):
    calls["ffcx"] += 1
    return original(*args)
# compat's lookup around a counter: the calls that reach ffcx's own lookup (compile or wait)
jit.get_cached_module = compat._by_name(counted)
mesh = compat.interval_mesh_3d(MPI.COMM_SELF, 4, 1.0)
V = compat.function_space(mesh, ("Lagrange", 1))
u = dolfinx.fem.Function(V)
u.interpolate(lambda x: 1.0 + x[0])
powers = [int(p) for p in sys.argv[1].split(",")]
values = []
for p in powers:  # int_0^1 (1 + x)^p dx = (2^(p+1) - 1) / (p + 1)
    values.append(dolfinx.fem.assemble_scalar(compat.form(u ** p * ufl.dx)))
print(json.dumps({"values": values, "ffcx_calls": calls["ffcx"]}))
"""


def _forms(tmp_path, cache, powers, timeout=600):
    script = tmp_path / "forms.py"
    script.write_text(FORMS)
    r = subprocess.run([sys.executable, str(script), ",".join(map(str, powers))],
                       capture_output=True, text=True, cwd=ROOT, timeout=timeout,
                       env={**os.environ, "PYTHONPATH": str(ROOT), "XDG_CACHE_HOME": str(cache)})
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def _exact(p):
    return (2.0 ** (p + 1) - 1.0) / (p + 1)


def test_a_changed_form_is_never_served_another_forms_module(tmp_path):
    cache = tmp_path / "cache"
    cold = _forms(tmp_path, cache, [2])
    assert cold["ffcx_calls"] >= 1  # compiled: ffcx's own lookup made the module
    # the cached form by name (no call reaches ffcx's lookup), the changed one compiled
    warm = _forms(tmp_path, cache, [2, 3])
    assert warm["ffcx_calls"] == 1
    for p, value in zip([2, 3], warm["values"]):
        assert abs(value - _exact(p)) < 1e3 * sys.float_info.epsilon * _exact(p)
    assert warm["values"][0] == cold["values"][0]
    assert len(list((cache / "fenics").glob("libffcx_forms_*.so"))) == 2


def test_a_module_without_its_marker_goes_to_ffcx(tmp_path):
    """No <name>.c.cached (a compilation under way or failed): not loaded by name."""
    cache = tmp_path / "cache"
    _forms(tmp_path, cache, [2])
    for marker in (cache / "fenics").glob("libffcx_forms_*.c.cached"):
        marker.unlink()
        (cache / "fenics" / marker.name[:-len(".cached")]).unlink()  # ffcx compiles it again
    again = _forms(tmp_path, cache, [2])
    assert again["ffcx_calls"] == 1 and abs(again["values"][0] - _exact(2)) < 1e-12


def test_a_cached_module_loads_while_another_process_holds_the_lock(tmp_path):
    cache = tmp_path / "cache"
    _forms(tmp_path, cache, [2])
    lock_path = cache / "fenics" / "fem_ribbon-jit.lock"
    with open(lock_path, "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # as a process compiling something else holds it
        try:
            warm = _forms(tmp_path, cache, [2], timeout=120)  # would block without the fix
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    assert warm["ffcx_calls"] == 0 and abs(warm["values"][0] - _exact(2)) < 1e-12
