"""The corrected Sadowsky model (Freddi, Hornung, Mora, Paroni 2016): model 'sadowsky_corrected'.

e = (B/2)(kappa² + tau²)²/kappa² for |tau| <= |kappa|, (B/2) 4 tau² otherwise, kappa = omega1,
tau = omega3, B = D W: Sadowsky's energy where it is finite, and a twist energy where it is not.
"""
import json

import numpy as np
import pytest
import ufl
from mpi4py import MPI

import dolfinx.fem as fem
import dolfinx.fem.petsc
import dolfinx.mesh

from fem_ribbon import exact, ops
from fem_ribbon.energy import FLAT_GUARD, corrected_sadowsky_density, ribbon_energy_density
from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run

from test_helix import end_wrench

L, W, D = 1.0, 0.05, 1.0
B = D * W


# -- 3. the density ----------------------------------------------------------------------------
def e_numpy(kappa, tau):
    return corrected_sadowsky_density(kappa, tau, B)


def test_density_pieces_continuity_and_c1():
    # region 1 is Sadowsky's density at eta = tau/kappa, region 2 is (B/2) 4 tau²
    for kappa, tau in ((3.0, 0.6), (-2.0, 1.9), (0.5, -0.1)):
        sadowsky = ribbon_energy_density("sadowsky", kappa, tau / kappa, 0.0, D, W, 0.0,
                                         (0.0, 0.0, 0.0), 0.0)
        assert abs(e_numpy(kappa, tau) / sadowsky - 1.0) < 1e-15
    for tau in (1.0, -0.3, 1e-3, 7.0):
        assert abs(e_numpy(0.0, tau) / (2.0 * B * tau**2) - 1.0) < 1e-15  # pure twist: finite
        assert abs(e_numpy(0.5 * tau, tau) / (2.0 * B * tau**2) - 1.0) < 1e-15
    assert e_numpy(0.0, 0.0) == 0.0
    # across |tau| = |kappa|, on all four branches of the boundary: the value and both partial
    # derivatives (one-sided centred differences, each side inside its own region) agree
    h = 1e-5
    for kappa, tau in ((1.3, 1.3), (1.3, -1.3), (-0.7, 0.7), (-0.7, -0.7)):
        e_boundary = 2.0 * B * kappa**2
        for eps in (1e-9, -1e-9):  # either side of the boundary
            assert abs(e_numpy(kappa, tau * (1 + eps)) - e_boundary) < 1e-8 * e_boundary
        # points a little inside region 1 (|tau| < |kappa|) and region 2 (|tau| > |kappa|)
        inner = (kappa, tau * (1 - 10 * h)), (kappa, tau * (1 + 10 * h))
        grads = []
        for k0, t0 in inner:
            dk = (e_numpy(k0 + h, t0) - e_numpy(k0 - h, t0)) / (2 * h)
            dt = (e_numpy(k0, t0 + h) - e_numpy(k0, t0 - h)) / (2 * h)
            grads.append(np.array([dk, dt]))
        exact_grad = np.array([0.0, 4.0 * B * tau])  # (B/2)(0, 8 tau) from both sides
        for g in grads:
            assert np.allclose(g, exact_grad, atol=2e-3 * abs(4 * B * tau)), (kappa, tau, grads)
        # the jump of the gradient across the boundary is O(distance): C¹
        assert np.linalg.norm(grads[0] - grads[1]) < 1e-3 * abs(4 * B * tau)


def test_density_numpy_finite_near_flat():
    """No overflow, division by zero or NaN in either branch of where(), however small kappa;
    below the guard the dropped tau⁴/kappa² is at most tau² < FLAT_GUARD [1/m²]."""
    k = np.array([0.0, 1e-300, 1e-160, 1e-120, 1e-3, 0.0, 1e-200, 1e-99])
    t = np.array([0.0, 1e-300, 1.0, 1e-121, 1e-3, 1e-150, 0.0, 1e-99])
    with np.errstate(over="raise", divide="raise", invalid="raise", under="ignore"):
        e = e_numpy(k, t)
    assert np.all(np.isfinite(e)) and np.all(e >= 0.0)
    assert e[2] == 2.0 * B and e[4] == 2.0 * B * 1e-6 and e[7] == pytest.approx(2 * B * 1e-198)
    for ki, ti, ei in zip(k, t, e):  # against the ratio form (B/2) kappa² (1 + (tau/kappa)²)²
        ref = 2 * B * ti**2 if abs(ti) > abs(ki) else (
            0.0 if ki == 0.0 else 0.5 * B * ki**2 * (1 + (ti / ki) ** 2) ** 2)
        assert abs(ei - ref) <= 0.5 * B * FLAT_GUARD + 1e-15 * ref, (ki, ti, ei, ref)


def ufl_point(values):
    """UFL density at one state (kappa, tau) through a DG0 2-vector on one unit cell."""
    mesh = dolfinx.mesh.create_unit_interval(MPI.COMM_SELF, 1)
    V = fem.FunctionSpace(mesh, ufl.VectorElement("DG", mesh.ufl_cell(), 0, dim=2))
    w = fem.Function(V)
    w.x.array[:] = values
    e = corrected_sadowsky_density(w[0], w[1], B, ops.UFL)
    grad = ufl.derivative(e * ufl.dx, w, ufl.TestFunction(V))
    hess = ufl.derivative(grad, w, ufl.TrialFunction(V))
    E = fem.assemble_scalar(fem.form(e * ufl.dx))
    g = fem.petsc.assemble_vector(fem.form(grad)).array.copy()
    A = fem.petsc.assemble_matrix(fem.form(hess))
    A.assemble()
    return E, g, A.convert("dense").getDenseArray().copy()


def test_ufl_matches_numpy_and_flat_hessian_is_positive():
    for kt in ((3.0, 0.6), (0.2, 1.0), (0.0, 1.0), (0.8, -0.8)):
        E, g, _ = ufl_point(kt)
        assert abs(E - e_numpy(*kt)) < 1e-14 * max(1.0, e_numpy(*kt))
        k, t = kt
        if abs(t) <= abs(k):  # analytic gradient of region 1
            exact_g = B * np.array([(k**2 + t**2) * (k**2 - t**2) / k**3, 2 * t * (k**2 + t**2) / k**2])
        else:
            exact_g = np.array([0.0, 4.0 * B * t])
        assert np.allclose(g, exact_g, rtol=1e-13, atol=1e-15), (kt, g, exact_g)
    # the flat state, where a flat start has Newton's first Jacobian: B diag(1, 2) (the linear
    # rod B1 = B, C = 2B), finite and positive definite
    E, g, H = ufl_point((0.0, 0.0))
    assert E == 0.0 and np.all(g == 0.0)
    assert np.allclose(H, B * np.diag([1.0, 2.0]), rtol=1e-14, atol=0.0), H
    # in region 2 there is no bending stiffness: the Hessian is B diag(0, 4)
    _, _, H2 = ufl_point((0.0, 1.0))
    assert np.allclose(H2, B * np.diag([0.0, 4.0]), atol=1e-15)


# -- scene validation ---------------------------------------------------------------------------
BASE = {"model": "sadowsky_corrected", "ribbon": {"length": L, "width": W},
        "start": {"type": "clamped"}, "end": {"type": "free"}}


@pytest.mark.parametrize("changes, key", [
    ({"ribbon": {"length": L, "width": W, "geodesic_curvature": 1.0}}, "ribbon.geodesic_curvature"),
    ({"ribbon": {"length": L, "width": W, "natural_curvature": [1.0, 0.0, 0.0]}},
     "ribbon.natural_curvature"),
    ({"start": {"type": "clamped", "eta": 0.3}}, "start.eta"),
    ({"initial": {"eta": 0.3}}, "initial.eta"),
    ({"end": {"type": "clamped"}, "load": {"ramp": [
        {"parameter": "ribbon.natural_curvature", "start": [0, 0, 0], "stop": [1, 0, 0]}]}},
     "load.ramp[0].parameter"),
])
def test_scene_restricted_to_flat_rectangular_ribbons(changes, key):
    with pytest.raises(SceneError) as e:
        scene_from_dict({**BASE, **changes})
    assert f"'{key}'" in str(e.value) and "sadowsky_corrected" in str(e.value), str(e.value)


def test_scene_resolves_without_eta():
    s = scene_from_dict({**BASE, "start": {"type": "clamped", "eta": 0.0}})
    assert s.is_ribbon and not s.has_eta
    assert s.start.eta == "natural" and s.end.eta == "natural"


# -- 1. where |omega1| >> |omega3| it is Sadowsky's model -------------------------------------
def helix_run(model, w, n=16):
    force, moment = end_wrench(w)
    scene = scene_from_dict({
        "model": model, "ribbon": {"length": L, "width": W, "bending_modulus": D},
        "start": {"type": "clamped"},
        "end": {"type": "free", "force": list(force), "moment": list(moment)},
        "mesh": {"elements": n, "degree": 2},
        # 1% away from the answer, eta (Sadowsky only) at 0, so Newton has to find it
        "initial": {"shape": "helix", "helix_strains": [1.01 * w["omega"][0], 0.0,
                                                          0.99 * w["omega"][2]]},
        "output": {"observables": ["energy"]}})
    return run(scene, None)


def test_helical_ribbon_same_as_sadowsky():
    """eta = tau/kappa = 0.2: region 1, where the two energies are the same function of the
    strains (Sadowsky's eta is algebraic: eta = omega3/omega1), so the two discrete problems
    have the same helix.  They differ by what Newton leaves: it stops at a residual below
    snes_atol = 1e-10 B/L², so the state is off by about ||J^-1|| 1e-10 B/L², i.e. 1e-10
    relative times a condition factor; asserted 1e-8 (a factor 100).  Measured: 3e-15 in E,
    8e-15 in M, 1e-11 in omega.  Against the closed form the error is the discretisation's
    (measured at 16 elements: 5e-7 in M, 1e-8 in E; its convergence is test_helix's)."""
    w = exact.ribbon_helix_wrench(3.0, 0.2, D, W)
    runs = {m: helix_run(m, w) for m in ("sadowsky", "sadowsky_corrected")}
    S = np.linspace(0.0, L, 21)
    v = {m: r.sampler.at(S) for m, r in runs.items()}
    E = {m: r.summary["energy"] for m, r in runs.items()}
    tol = 1e-8
    assert all(r.summary["converged"] for r in runs.values())
    assert abs(E["sadowsky_corrected"] / E["sadowsky"] - 1.0) < tol, E
    scale_M = np.abs(w["M"]).max()
    for name, scale in (("M", scale_M), ("omega", 3.0), ("R", abs(w["force"])), ("x", L)):
        diff = np.abs(v["sadowsky_corrected"][name] - v["sadowsky"][name]).max()
        assert diff < tol * scale, (name, diff)
    # and the closed form, M = B kappa (1 + eta²) (1 - eta², 0, 2 eta), to the discretisation
    discretisation = 1e-5
    assert np.abs(v["sadowsky_corrected"]["M"] - np.array(w["M"])).max() < discretisation * scale_M
    E_exact = L * corrected_sadowsky_density(w["omega"][0], w["omega"][2], B)
    assert abs(E["sadowsky_corrected"] / E_exact - 1.0) < discretisation
    # the multiplier of omega2 = 0 is M2
    lam_g = runs["sadowsky_corrected"].sampler.at(S, names=("x", "q", "M", "lam_g"))
    assert np.allclose(lam_g["lam_g"][:, 0], lam_g["M"][:, 1], atol=1e-12)


# -- 2. pure twist --------------------------------------------------------------------------------
def twist_scene(model, theta, n=16, max_retries=8):
    """A flat strip clamped at both ends held at distance L, the far end turned by theta about
    the strip axis e_x.  The axial tension of an inextensible straight strip held between clamps at
    exactly its length is not determined (any R = T e_x is in equilibrium, for every model, the
    rod too): the Jacobian has that one null vector, and MUMPS's null-pivot detection
    (ICNTL(24)) picks a T.  Without it the first linear solve fails, for the rod as well."""
    return scene_from_dict({
        "model": model, "ribbon": {"length": L, "width": W, "bending_modulus": D},
        "start": {"type": "clamped"},
        "end": {"type": "clamped", "rotation_axis": [1.0, 0.0, 0.0], "rotation_angle": theta},
        "mesh": {"elements": n, "degree": 2},
        "load": {"steps": 1, "max_retries": max_retries},
        "solver": {"options": {"mat_mumps_icntl_24": 1}},
        "output": {"observables": ["energy", "end_moment", "end_force"]}})


@pytest.mark.parametrize("model", ["sadowsky", "wunderlich"])
def test_pure_twist_has_no_equilibrium_for_plain_ribbons(model):
    """A straight centre-line has omega1 = 0, and omega3 = eta omega1 = 0: the end cannot turn
    about e_x.  The scene is refused before any solve, saying why and what to change."""
    with pytest.raises(SceneError, match=r"end.rotation_angle.*pure twist.*sadowsky_corrected"):
        twist_scene(model, 1.0, max_retries=0)


def test_pure_twist_closed_form(tmp_path):
    """From the flat reference start, no perturbation: uniform twist tau = theta/L, omega1 = 0,
    E = 2 B theta²/L, M3 = 4 B tau, to 1e-8 relative; and the outputs of the run."""
    theta = 1.0
    sim = run(twist_scene("sadowsky_corrected", theta), tmp_path)
    assert sim.summary["converged"]
    tau = theta / L
    E_exact, M3_exact = 2.0 * B * theta**2 / L, 4.0 * B * tau
    assert abs(sim.summary["energy"] / E_exact - 1.0) < 1e-8
    S = np.linspace(0.0, L, 33)
    v = sim.sampler.at(S)
    assert np.abs(v["omega"][:, 2] / tau - 1.0).max() < 1e-8
    assert np.abs(v["omega"][:, :2]).max() < 1e-8 * tau
    assert np.abs(v["M"][:, 2] / M3_exact - 1.0).max() < 1e-8
    assert np.abs(v["M"][:, :2]).max() < 1e-8 * M3_exact
    last = sim.summary["observables"][-1]
    assert np.allclose(last["end_moment"], [M3_exact, 0.0, 0.0], rtol=1e-8, atol=1e-8 * M3_exact)
    # one null pivot: the tension T (see twist_scene), nothing else was dropped
    assert sim.solver.snes.getKSP().getPC().getFactorMatrix().getMumpsInfog(28) == 1
    # outputs: no eta field, the surface drawn with generatrices along d1
    assert "eta" not in sim.fields.functions and "lam_g" in sim.formulation.names
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["converged"] and summary["model"]["used"] == "sadowsky_corrected"
    assert summary["energy_normalization"] == "2E/(D W)" and "picture_error" not in summary
    assert abs(summary["energy_normalized"] - 2.0 * E_exact / B) < 1e-8 * 2.0 * E_exact / B
    assert (tmp_path / "ribbon.xdmf").exists() and (tmp_path / "ribbon.h5").exists()
    assert (tmp_path / "ribbon.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
