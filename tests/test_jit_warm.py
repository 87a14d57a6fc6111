"""A warm process must not recompile (issue #11): a run on the JIT cache a first run filled
compiles nothing.

ffcx 0.5 gives the coordinate element of a mesh its equispaced variant, in place, when it
first analyses a form on that mesh; the element is part of every form's and expression's
signature (its module's name), so names computed after a process's first compilation differed
from those computed before it, and a warm run, whose first forms hit the cache and were not
analysed, looked up some forms under names the cold run had not used (compat.coordinate_element).
"""
import os
import subprocess
import sys

import pytest
import ufl

from conftest import ROOT
from fem_ribbon import compat


def _modules(cache):
    """The names of the compiled JIT modules in a cache."""
    return {p.name for p in (cache / "fenics").glob("*.so")}


def _run(scene, out, cache, *sets):
    """`fem-ribbon run` of a scene in a fresh process on the JIT cache `cache`."""
    cmd = [sys.executable, "-m", "fem_ribbon", "run", str(ROOT / scene), "--out", str(out)]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600,
                       env={**os.environ, "PYTHONPATH": str(ROOT), "XDG_CACHE_HOME": str(cache)})
    assert r.returncode == 0, r.stderr[-3000:]


def test_a_form_is_named_the_same_before_and_after_another_is_analysed():
    """The mechanism, without compiling: ffcx's analysis of one form on a mesh made by
    compat.interval_mesh_3d leaves the signature of the next form on that mesh unchanged."""
    analysis = pytest.importorskip("ffcx.analysis")
    parameters = pytest.importorskip("ffcx.parameters").get_parameters()
    import dolfinx.fem
    from mpi4py import MPI
    mesh = compat.interval_mesh_3d(MPI.COMM_SELF, 2, 1.0)
    V = compat.function_space(mesh, ("Lagrange", 2))
    u = dolfinx.fem.Function(V)

    def second():
        return ufl.derivative(u ** 4 * ufl.dx, u)
    before = second().signature()
    analysis.analyze_ufl_objects([u ** 2 * ufl.dx], parameters)
    assert second().signature() == before


def test_a_second_run_on_the_cache_of_the_first_compiles_nothing(tmp_path):
    """A Wunderlich scene (residual, Jacobian, striction expressions, output fields, the
    observables form, model_choice.assess) run twice on an empty cache: the second run finds
    every module.  Two runs suffice: a run that compiles nothing leaves the cache as it found
    it, so a third would look up the same names."""
    cache = tmp_path / "cache"
    sets = ("mesh.elements=8", "load.steps=2", "output.xdmf=false", "output.picture=false")
    scene = "demos/twisted_strip/twisted_strip.toml"
    _run(scene, tmp_path / "cold", cache, *sets)
    cold = _modules(cache)
    assert cold, "the first run compiled nothing: the cache was not empty"
    _run(scene, tmp_path / "warm", cache, *sets)
    assert _modules(cache) - cold == set()
