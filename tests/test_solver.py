"""The solver recovers from a failed factorization: the next solve refactors."""
from mpi4py import MPI

from fem_ribbon.formulation import Formulation
from fem_ribbon.scene import load_scene
from fem_ribbon.solver import NonlinearSolver

from conftest import ROOT

SCENE = ROOT / "demos" / "elastica" / "elastica.toml"


def test_solve_after_a_singular_newton_matrix():
    """A singular matrix makes MUMPS fail (INFOG(1) = -10); without the KSP reset in
    NonlinearSolver.solve every later solve failed at once (INFOG(1) = -3), so no retry of the
    relaxation or of the load path could succeed."""
    fm = Formulation(load_scene(SCENE, ["mesh.elements=8"]), MPI.COMM_WORLD)
    fm.set_reference_state()
    solver = NonlinearSolver(fm)
    assemble = solver._J

    def singular(snes, x, J, P):  # the true matrix with one row zeroed
        assemble(snes, x, J, P)
        J.zeroRows([J.getOwnershipRange()[0] + 3] if MPI.COMM_WORLD.rank == 0 else [], diag=0.0)
    solver._J = singular
    solver.snes.setJacobian(solver._J, solver.A)
    ok, *_ = solver.solve()
    assert not ok
    solver._J = assemble
    solver.snes.setJacobian(solver._J, solver.A)
    ok, its, residual, reason = solver.solve()
    assert ok and reason > 0, (its, residual, reason)


def test_mumps_workspace_error_is_retried_with_more_workspace():
    """MUMPS's workspace estimate falls short for the elastica on 256 P1 elements (INFOG(1) =
    -9 with ICNTL(14) = 100): the solver doubles ICNTL(14) and solves again, so the path
    converges without the user raising it (and the scene's options record what was used)."""
    import tomllib
    from conftest import ROOT
    from fem_ribbon.scene import scene_from_dict
    from fem_ribbon.simulation import run
    d = tomllib.loads((ROOT / "demos/elastica/elastica.toml").read_text())
    d["mesh"] = {"elements": 256, "degree": 1}
    d["output"] = dict(d["output"], picture=False, xdmf=False)
    sim = run(scene_from_dict(d))
    assert sim.summary["converged"]
    assert int(sim.solver.options["mat_mumps_icntl_14"]) > 100
