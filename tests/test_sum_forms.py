"""The Lagrangian, residual and Newton Jacobian built as one ufl.Form each
(formulation._sum_forms) are the forms the pairwise sums give: the same signatures, so the
same JIT modules."""
import pytest
import ufl
from mpi4py import MPI

from conftest import ROOT
from fem_ribbon import kinematics as kin
from fem_ribbon.ends import END, START
from fem_ribbon.formulation import Formulation
from fem_ribbon.scene import load_scene


@pytest.mark.parametrize("scene", ["elastica/elastica.toml", "mobius/mobius.toml",
                                   "cylindrical_ring/cylindrical_ring_rod.toml"])
def test_the_forms_are_the_pairwise_sums(scene):
    # no mesh.sequence: the Möbius scene's [32] must lie below mesh.elements
    fm = Formulation(load_scene(ROOT / "demos" / scene, ["mesh.elements=4", "mesh.degree=2",
                                                         "mesh.sequence=[]"]),
                     MPI.COMM_SELF)
    lagrangian = sum(fm.terms.values())
    assert fm.lagrangian.signature() == lagrangian.signature()
    F = ufl.derivative(lagrangian, fm.u, ufl.TestFunction(fm.W))
    q = [fm.f["q"][i] for i in range(4)]
    psi = ufl.as_vector(kin.virtual_rotation(q, [fm.v["q"][i] for i in range(4)]))
    for name, tag in (("start", START), ("end", END)):
        F -= ufl.dot(fm.c[f"{name}.moment"], psi) * fm.ds(tag)
    assert fm.residual.signature() == F.signature()
    J = fm.jacobian + fm._eta_shift() + fm._multiplier_shift()
    assert fm.newton_jacobian.signature() == J.signature()
