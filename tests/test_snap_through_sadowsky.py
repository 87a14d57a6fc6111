"""The lateral snap-through (issue #10, benchmark 3) in Sadowsky's limit: how the two
discretisations of Sadowsky's energy carry the arch's inflection points once the far end moves
sideways (benchmarks/results/snap_through_sadowsky.md).

The clamped-clamped strip, shortened by 0.2 L, then its far end translated by d along e_y,
twists: at the inflections S = L/4, 3L/4 of the arch omega1 changes sign while omega3 does not
vanish, where Sadowsky's density (D W/2)(omega1² + omega3²)²/omega1² is not integrable.
- With the slope (eta, omega ∈ DG): omega1 and omega3 *jump* across the node at L/4.  A jump
  free to move meets the corner condition [H] = 0, H = e − M1 omega1 − M3 omega3 (the strip's
  energy-momentum; R d3 is continuous); the one here does not: the mesh holds it.
- With the angle (theta, mu; mesh.eta_variable = "angle"): the strain relations hold in the
  L² projection only, and omega1 changes sign inside an element, moving off L/4 as d grows,
  with omega3 ≠ 0 there.
- Both are equilibria of the same energy: at d = 0.1 their energies agree closely.
- On 24 elements the angle formulation's main branch loses stability at a bifurcation closely
  followed by a fold of the main branch (this mesh's value; it is not mesh-converged).
"""
import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon import diagnostics, logs
from fem_ribbon.continuation import Continuation, ContinuationSettings
from fem_ribbon.formulation import Formulation
from fem_ribbon.observables import Sampler
from fem_ribbon.problem import Problem
from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.solver import NonlinearSolver

DELTA, D_MAX, N = 0.2, 0.57, 24  # end shortening, d at t = 1, elements
W, DW = 0.05, 0.05  # width [m] and D W [N m] (L = 1 m, D = 1 N m)


def scene(variable, lateral):
    """Stage 1 (shortening from flat) or stage 2 (d from 0 to D_MAX) of Sadowsky's strip."""
    stop = [-DELTA, D_MAX, 0.0] if lateral else [-DELTA, 0.0, 0.0]
    start = [-DELTA, 0.0, 0.0] if lateral else [0.0, 0.0, 0.0]
    return scene_from_dict({
        "model": "sadowsky",
        "ribbon": {"length": 1.0, "width": W, "bending_modulus": 1.0},
        "start": {"type": "clamped"}, "end": {"type": "clamped"},
        "load": {"steps": 10 if lateral else 4, "max_retries": 6,
                 "ramp": [{"parameter": "end.displacement", "start": start, "stop": stop}]},
        "mesh": {"elements": N, "degree": 2, "strain_penalty": 1.0, "eta_variable": variable},
        "output": {"xdmf": False, "picture": False, "stability": lateral,
                   "observables": ["energy", "end_force"]}})


def lateral(variable):
    """(fm, solver, sampler, problem) of stage 2 at d = 0, started from the relaxed arch."""
    with logs.quiet():
        arch = run(scene(variable, False), None)
    fm = Formulation(scene(variable, True), MPI.COMM_SELF)
    fm.interpolate_from(arch.formulation)
    solver = NonlinearSolver(fm, fm.scene.solver.prefix, fm.scene.solver.options)
    problem = Problem(fm, solver)
    problem.set_parameter(0.0)
    assert solver.solve()[0]
    return fm, solver, Sampler(fm), problem


def step_to(stage, d, step=0.02):
    """Natural-parameter steps of stage 2 from its current d to d, each at most `step`."""
    fm, solver, sampler, problem = stage
    d0 = problem.t * D_MAX
    n = max(1, int(np.ceil(abs(d - d0) / step - 1e-9)))
    for t in np.linspace(d0, d, n + 1)[1:] / D_MAX:
        problem.set_parameter(t)
        assert solver.solve()[0], t
    return sampler


def H(v):
    """e − M1 omega1 − M3 omega3 (the strip has omega2 = 0) at sampled values v."""
    w1, w3 = v["omega"][:, 0], v["omega"][:, 2]
    e = 0.5 * DW * (w1**2 + w3**2) ** 2 / w1**2
    return e - v["M"][:, 0] * w1 - v["M"][:, 2] * w3


@pytest.fixture(scope="module")
def slope():
    return lateral("slope")


@pytest.fixture(scope="module")
def angle():
    return lateral("angle")


def test_untwisted_arch_is_not_flagged(slope, angle):
    """d = 0: the arch is planar (omega3 = 0), so its inflections are no warning."""
    assert diagnostics.twisted_inflections(slope[0]) == []
    assert diagnostics.twisted_inflections(angle[0]) == []


def test_slope_inflection_is_a_jump_held_at_a_node(slope):
    """d = 0.2 (slope): omega1 changes sign across the node L/4, jumping from one finite value
    to another with omega3 ≠ 0 either side, and [H] there is of the order of the mean energy
    density: far from the free jump's [H] = 0.  Elsewhere omega1 keeps its sign within the half."""
    sampler = step_to(slope, 0.2)
    eps = 1e-9
    a, b = (sampler.at([0.25 + s], names=("x", "q", "omega", "M")) for s in (-eps, eps))
    w1 = (a["omega"][0, 0], b["omega"][0, 0])
    assert w1[0] > 0.5 and w1[1] < -1.0, w1  # a jump across 0, not a crossing
    assert min(abs(a["omega"][0, 2]), abs(b["omega"][0, 2])) > 0.2, (a["omega"], b["omega"])
    mean_e = sampler.energy() / 1.0  # E / L [N]
    jump = (H(b) - H(a))[0]
    assert abs(jump) > 0.2 * mean_e, (jump, mean_e)
    S = np.linspace(0.0, 0.5, 601)
    S = S[np.abs(S - 0.25) > 1e-6]
    w = sampler.at(S, names=("x", "q", "omega"))["omega"][:, 0]
    assert np.count_nonzero(np.diff(np.sign(w))) == 1  # the only sign change: at the node


def test_angle_inflection_moves_inside_an_element(angle):
    """d = 0.2 (angle): no jump of omega1 across 0 at any node; it changes sign once in
    (0, L/2), inside an element and off the node L/4, where |omega3| is not small."""
    sampler = step_to(angle, 0.2)
    nodes = np.arange(1, N) / N
    eps = 1e-9
    a, b = (sampler.at(nodes + s, names=("x", "q", "omega"))["omega"][:, 0] for s in (-eps, eps))
    assert np.all(np.sign(a) == np.sign(b)), np.flatnonzero(np.sign(a) != np.sign(b))
    S = np.linspace(0.0, 0.5, 2401)
    v = sampler.at(S, names=("x", "q", "omega"))["omega"]
    cross = np.flatnonzero(np.diff(np.sign(v[:, 0])))
    assert len(cross) == 1, S[cross]
    i = cross[0]
    assert abs(S[i] - 0.25) > 0.1 / N, S[i]  # off the node by a tenth of an element
    assert abs(v[i, 2]) > 0.2, v[i]


def test_twisted_inflections_are_flagged(slope, angle, caplog):
    """d = 0.2: both discretisations' states are flagged at the two inflections, one near each
    of L/4 and 3L/4 (the jump pinned at the node, the crossing inside its element), with a
    warning that names the mesh dependence."""
    for stage in (slope, angle):
        step_to(stage, 0.2)
        found = diagnostics.twisted_inflections(stage[0])
        assert len(found) == 2 and abs(found[0] - 0.25) < 2.0 / N, found
        assert abs(found[0] + found[1] - 1.0) < 1e-6, found  # the main branch's symmetry
    with caplog.at_level("WARNING", logger="fem_ribbon"):
        diagnostics.warn_twisted_inflection(angle[0])
    assert "depend on the mesh" in caplog.text and "wunderlich" in caplog.text, caplog.text


def test_slope_and_angle_agree_on_the_energy(slope, angle):
    """At d = 0.1 (both stepped back from their states above) the two discretisations of
    Sadowsky's energy give energies within 1e-3 of each other."""
    E = [step_to(stage, 0.1).energy() for stage in (slope, angle)]
    assert abs(E[1] / E[0] - 1.0) < 1e-3, E


def test_angle_main_branch_bifurcates_then_folds(angle):
    """24 elements, angle: natural steps to d = 0.27, then arclength in d; the main branch is
    stable (0 negative eigenvalues) up to a located bifurcation 0 -> 1 at d/L = 0.2834 (this
    mesh's value; the run from d = 0, benchmarks/snap_through_sadowsky.py, is stable all the
    way to it), then folds 1 -> 2 within 1e-3 after it."""
    sampler = step_to(angle, 0.27)
    problem = angle[3]
    settings = ContinuationSettings(ds=0.01, ds_min=1e-5, ds_max=0.02, max_points=12,
                                    t_min=-1.05, t_max=1.0)
    cont = Continuation(problem, settings, energy=sampler.energy)
    with logs.quiet():
        cont.run()
    main = cont.branches[0]
    specials = [sp for sp in cont.specials if sp.branch == 1]
    bif = next(sp for sp in specials if sp.kind == "bifurcation" and sp.state is not None)
    assert (bif.negative_before, bif.negative_after) == (0, 1)
    before = main.points[:bif.between[0] + 1]
    assert all(p.negative == 0 for p in before) and before[0].t * D_MAX < 0.271, before[0].t
    assert abs(bif.t * D_MAX - 0.2834) < 2e-3, bif.t * D_MAX
    fold = next(sp for sp in specials if sp.kind == "fold" and sp.t > bif.t - 1e-9)
    assert (fold.negative_before, fold.negative_after) == (1, 2)
    assert 0.0 <= (fold.t - bif.t) * D_MAX < 1e-3, (fold.t, bif.t)
