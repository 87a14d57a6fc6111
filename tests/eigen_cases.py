"""States on which the sparse stability check is compared with the dense oracle (test_eigen).

Run as a script (`python tests/eigen_cases.py NAME...`, serially or under mpirun) it prints, on
rank 0, the JSON {name: {metric: lowest eigenvalues}, ...} of the sparse check.
"""
import json
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parent))

from conftest import ROOT  # noqa: E402
from fem_ribbon.scene import load_scene, ramp_values, scene_from_dict  # noqa: E402
from fem_ribbon.simulation import run  # noqa: E402
from test_closure import L, ring_scene, twisted_circle  # noqa: E402

NO_OUTPUT = ["output.xdmf=false", "output.picture=false", "output.stability=false"]


def elastica():
    """The pinned-pinned elastica of demos/elastica, buckled to Delta/L = 0.5: stable."""
    scene = load_scene(ROOT / "demos" / "elastica" / "elastica.toml",
                       ["mesh.elements=16", "load.steps=4"] + NO_OUTPUT
                       + ["load.ramp=[{parameter='end.displacement', start=[0,0,0], stop=[-0.5,0,0]}]"])
    return run(scene, None).solver


def ring(half_turns, n):
    """Michell's twisted ring (test_closure): one exact zero mode, unstable past 4.95 half-turns."""
    return run(ring_scene("rod", half_turns=half_turns, n=n, degree=3), None,
               initial=twisted_circle(half_turns * np.pi / L)).solver


def strip():
    """The Wunderlich strip of demos/twisted_strip, coarse."""
    scene = load_scene(ROOT / "demos" / "twisted_strip" / "twisted_strip.toml",
                       ["mesh.elements=12", "load.steps=5"] + NO_OUTPUT)
    return run(scene, None).solver


def column(load=1.5, n=12):
    """A flat, straight Wunderlich cantilever column under a dead axial force `load` times
    Euler's P_c, solved by Newton alone (no saddle exit): a saddle for load > 1, where eta is
    held (it sets no shape of a flat strip)."""
    from fem_ribbon.formulation import Formulation
    from fem_ribbon.solver import NonlinearSolver
    from fem_ribbon.starts import set_start
    length, width, D = 0.2, 0.01, 3e-4
    P_c = np.pi**2 * D * width / (4.0 * length**2)
    force = [-load * P_c, 0.0, 0.0]
    scene = scene_from_dict({
        "model": "wunderlich", "ribbon": {"length": length, "width": width, "bending_modulus": D},
        "end": {"type": "free"},
        "load": {"steps": 1, "ramp": [{"parameter": "end.force", "start": force, "stop": force}]},
        "mesh": {"elements": n, "degree": 3}, "output": {"observables": ["energy"]}})
    fm = Formulation(scene, MPI.COMM_WORLD)
    set_start(fm)
    solver = NonlinearSolver(fm, scene.solver.prefix, scene.solver.options)
    fm.set_boundary_values(ramp_values(fm.scene, 1.0))
    ok = solver.solve()[0]
    assert ok, "the straight column did not converge"
    return solver


CASES = {"elastica": elastica, "ring2": lambda: ring(2, 16), "ring6": lambda: ring(6, 32),
         "strip": strip, "column": column}
HOLD = {"column": ("eta",)}  # a flat state: eta held, as critical_modes does


def sparse_eigenvalues(names, count=8):
    """{name: {metric: eigenvalues, "negative": inertia count}} of the sparse check."""
    from fem_ribbon.eigen import negative_count
    from fem_ribbon.stability import constrained_hessian_modes
    out = {}
    for name in names:
        solver = CASES[name]()
        hold = HOLD.get(name, ())
        out[name] = {m: constrained_hessian_modes(solver, count, hold=hold, metric=m)[0].tolist()
                     for m in ("dofs", "shape")}
        out[name]["negative"] = negative_count(solver, hold)
    return out


if __name__ == "__main__":
    result = sparse_eigenvalues(sys.argv[1:])
    if MPI.COMM_WORLD.rank == 0:
        print(json.dumps(result))
