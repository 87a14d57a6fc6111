"""The Möbius band of demos/mobius at W/L = 1/30: closure, topology, symmetry, stability.

One relaxation serves most tests: the scene's route (the bounded slope on a mesh graded at the
flat point, the start relaxed on 32 elements, mesh.sequence).  A second one, the tanh slope on
a uniform mesh (the scene's former route), ends on the symmetric saddle and leaves it.  What
is asserted is what holds on these meshes.
"""
import numpy as np
import pytest
from mpi4py import MPI

from conftest import ROOT
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run

QUICK = ["load.ramp=[]", "load.steps=1", "load.relax=false", "output.xdmf=false",
         "output.picture=false", "output.snapshots=[]", "output.plots=[]"]


# the former route: tanh slope, uniform mesh, relaxed on the mesh itself
TANH_UNIFORM = ["mesh.eta_slope=tanh", "mesh.grading=1", "mesh.sequence=[]"]


@pytest.fixture(scope="module")
def band():
    scene = load_scene(ROOT / "demos" / "mobius" / "mobius.toml", QUICK + ["output.stability=true"])
    return run(scene, None)


@pytest.fixture(scope="module")
def tanh_band():
    scene = load_scene(ROOT / "demos" / "mobius" / "mobius.toml",
                       QUICK + TANH_UNIFORM + ["output.stability=true"])
    return run(scene, None)


def test_relaxed_start_is_kept(band):
    first = band.summary["observables"][0]
    assert first["step"] == 0 and band.summary["start"]["relaxation"]["converged"]
    # the strain penalty, integrated exactly, leaves no frame rotation unseen by the strains
    # (measured 5e-7; 9e-4 with the rational penalty, which let q pass through 0)
    assert first["unresolved_rotation"] < 1e-4, first["unresolved_rotation"]


def test_start_and_band_have_no_hidden_turn(band):
    """|q|² stays near 1 between nodes: a CG quaternion through 0 is a 2π turn of the frame
    that neither the strains nor the quadrature see (the start had one: |q|² = 2e-4)."""
    from fem_ribbon.formulation import Formulation
    from fem_ribbon.observables import Sampler
    from fem_ribbon.starts import set_start
    start = Formulation(band.formulation.scene, MPI.COMM_WORLD)
    start.set_boundary_values({"ribbon.width": float(band.formulation.c["ribbon.width"].value)})
    set_start(start)
    assert Sampler(start).min_quaternion_norm() > 0.99
    assert band.summary["observables"][0]["min_quaternion_norm"] > 0.99


def test_closure_holds(band):
    v = band.sampler.at([0.0, band.sampler.length])
    assert np.linalg.norm(v["x"][1] - v["x"][0]) < 1e-10
    # d3 continues, d1 and d2 flip: one half-turn about d3
    assert np.linalg.norm(v["d3"][1] - v["d3"][0]) < 1e-10
    assert np.linalg.norm(v["d1"][1] + v["d1"][0]) < 1e-10
    assert np.linalg.norm(v["d2"][1] + v["d2"][0]) < 1e-10


def test_topology_and_fenchel(band):
    first = band.summary["observables"][0]
    assert abs(first["linking_number"] - 0.5) < 1e-4
    assert first["energy_normalized"] > 2 * np.pi


@pytest.mark.parametrize("which", ["band", "tanh_band"])
def test_two_fold_symmetry(which, request):
    band = request.getfixturevalue(which)
    first = band.summary["observables"][0]
    diameter = np.ptp(band.sampler.at(np.linspace(0, band.sampler.length, 65))["x"], axis=0).max()
    assert abs(first["symmetry_angle"] - np.pi) < 1e-3
    # measured misfit [m]: 2e-6 for the tanh band (its symmetry centre sits mid-element, see
    # the stability test), 1.2e-4 for the graded one (centre S0 = 0; 3.9e-5 on 128 elements:
    # a discretisation effect)
    assert first["symmetry_misfit"] < 1e-4 * diameter, first["symmetry_misfit"] / diameter


def test_relaxed_band_is_a_local_minimum(band):
    """On the graded mesh the descent ends on a minimum, with no saddle to leave."""
    st = band.summary["observables"][0]
    assert st["negative"] == 0 and st["lowest_eigenvalues"][0] > 0.0, st["lowest_eigenvalues"]
    assert band.summary["start"]["saddles_left"] == []
    assert band.summary["start"]["sequence"][0]["converged"]


def test_tanh_band_leaves_the_saddle(tanh_band):
    st = tanh_band.summary["observables"][0]
    assert st["negative"] == 0, st["lowest_eigenvalues"]
    # the descent from the symmetric start ends on the symmetric saddle with the flat point on
    # a vertex; leaving along its one unstable mode (a shift by half an element) lowers E
    left = tanh_band.summary["start"]["saddles_left"]
    assert left and left[0]["escaped"] and left[0]["energy"] < left[0]["energy_saddle"]


def test_bounded_slope_holds_its_box_and_the_surface_is_valid(band):
    """|u| = |eta' W|/2 <= slope_bound on the dofs of u (vinewtonrsls's box), and |eta' W| < 2
    inside every element: the striction line stays off the ribbon (k = 2: eta' is P1)."""
    import dolfinx.fem as fem
    fm = band.formulation
    W = float(fm.c["ribbon.width"].value)
    u = fm.u.x.array[fm.space.dofs("u")]
    assert np.max(np.abs(u)) <= fm.scene.mesh.slope_bound * (1.0 + 4 * np.finfo(float).eps)
    cells = np.arange(fm.mesh.topology.index_map(1).size_local, dtype=np.int32)
    inside = fem.Expression(W * fm.f["eta"].dx(0), np.linspace(0, 1, 11)[:, None]).eval(cells)
    assert np.max(np.abs(inside)) < 2.0
    assert band.summary["observables"][0]["max_abs_eta_prime_w"] < 2.0


def test_slope_is_collocated_and_the_surface_valid(tanh_band):
    """eta' W = 2 tanh(s) at both ends of every element, so |eta' W| < 2 along each (k = 2).

    An L² projection of the constraint overshot here: |eta' W| = 2.08 from eta next to the
    flat point, a striction line on the ribbon that the energy (in s) did not see.
    """
    import dolfinx.fem as fem
    import ufl
    fm = tanh_band.formulation
    W = float(fm.c["ribbon.width"].value)
    cells = np.arange(fm.mesh.topology.index_map(1).size_local, dtype=np.int32)
    ends = np.array([[0.0], [1.0]])
    from_eta = fem.Expression(W * fm.f["eta"].dx(0), ends).eval(cells)
    from_s = fem.Expression(2.0 * ufl.tanh(fm.f["s"]), ends).eval(cells)
    # a constraint row's residual is (GLL weight h/2) x gap, below snes_atol at convergence
    h = np.min(np.diff(np.sort(fm.mesh.geometry.x[:, 0])))
    tol = float(fm.scene.solver.options["snes_atol"]) / (0.5 * h) * W
    assert np.max(np.abs(from_eta - from_s)) < tol, np.max(np.abs(from_eta - from_s))
    inside = fem.Expression(W * fm.f["eta"].dx(0), np.linspace(0, 1, 11)[:, None]).eval(cells)
    assert np.max(np.abs(inside)) < 2.0
    assert tanh_band.summary["observables"][0]["max_abs_eta_prime_w"] < 2.0


@pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="the dense oracle is serial")
@pytest.mark.parametrize("metric", ["dofs", "shape"])
def test_sparse_check_is_the_dense_one_on_the_band(tanh_band, metric):
    """The closed band's seam multipliers constrain one another (rho_eta' = 0): both checks see
    the one seam condition eta(L) = −eta(0), and agree.  The shape metric has no eta term, so
    it is singular along eta: there, as where the package uses it (flat states), eta is held,
    else the dense oracle's ZᵀGZ is singular and its eigenvalues lose digits.  On the uniform
    tanh band: on the graded one the two agree less closely (measured 5e-8 relative with the
    dofs metric, 2e-7 with the shape metric), presumably its smallest elements (h ~ 1/N²)
    worsening the conditioning."""
    band = tanh_band
    from fem_ribbon.eigen import negative_count
    from fem_ribbon.stability import constrained_hessian_modes, stability_record
    hold = ("eta",) if metric == "shape" else ()
    dense = constrained_hessian_modes(band.solver, 8, metric=metric, method="dense", hold=hold)[0]
    sparse = constrained_hessian_modes(band.solver, 8, metric=metric, hold=hold)[0]
    assert np.max(np.abs(dense - sparse)) < 1e-8 * np.max(np.abs(dense)), (dense, sparse)
    assert negative_count(band.solver) == stability_record(dense)["negative"] == 0
