"""The hard-case suite: every scene file in tests/hard_cases/, run as a user would run it.

Each file is an ordinary scene plus one top-level table the scene validator never sees,
`[expect]`, popped before validation:

    [expect]
    converges = true            # the run must converge, and then ...
    check = "cantilever_elastica"   # ... pass this named check (CHECKS below), with the
    tol = 1e-6                  # case's own parameters (any further keys of [expect])

    [expect]
    stops = true                # the run must stop: SolveFailure or SceneError ...
    message = "did not converge"  # ... whose text contains this phrase (case-insensitive);
    # and, written to an output folder, summary.json has no NaN and says converged: false

Both `converges` and `stops` may be true: either outcome, with its own condition, meets the
expectation.  A check asserts against something independent of "Newton converged": a closed form
(fem_ribbon.exact, or one written out in the check), an independent solve (solve_bvp), or an
invariant (a symmetry, a closure, a linking number).  Nothing here is marked xfail: a case
that fails is a finding about the solver, reported as it is.

`run_case` is shared with benchmarks/hard_cases.py, which tabulates iterations and fixes.
"""
import json
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
from petsc4py import PETSc
from scipy.optimize import brentq

from fem_ribbon import exact, logs
from fem_ribbon.scene import SceneError, scene_from_dict
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure

CASE_DIR = Path(__file__).resolve().parent / "hard_cases"
ALL_CASES = sorted(CASE_DIR.glob("*.toml"))
# run by tests/test_first_scenes.py through this harness, with its own checks added (the shim's
# run is the suite's longest): not run twice
RUN_ELSEWHERE = {"first_scene_steel_shim_arch_mm"}
CASES = [p for p in ALL_CASES if p.stem not in RUN_ELSEWHERE]


# -- the harness --------------------------------------------------------------------------------
def load_case(path):
    """(raw scene dict, expectation dict) of a hard-case file."""
    raw = tomllib.loads(Path(path).read_text())
    expect = raw.pop("expect", None)
    if not isinstance(expect, dict) or not (expect.get("converges") or expect.get("stops")):
        raise ValueError(f"{path}: needs an [expect] table with converges = true and/or "
                         "stops = true")
    if expect.get("converges") and "check" not in expect:
        raise ValueError(f"{path}: expect.converges needs expect.check (a name in CHECKS)")
    if expect.get("stops") and "message" not in expect:
        raise ValueError(f"{path}: expect.stops needs expect.message (a phrase)")
    return raw, expect


def _no_nan(text):
    """JSON text parsed with NaN/Infinity refused."""
    def refuse(name):
        raise ValueError(f"summary.json contains {name}")
    return json.loads(text, parse_constant=refuse)


def clear_petsc_options(prefix):
    """Remove every PETSc option under `prefix` from the process-wide options database.

    NonlinearSolver writes the scene's solver.options there and never removes them, so a later
    scene in the same process inherits them (e.g. mat_mumps_icntl_24 = 1 of one case silently
    rescued the next): each case must run with its own options only.  See
    test_scene_solver_options_do_not_leak_into_later_runs."""
    opts = PETSc.Options()
    for name in list(opts.getAll()):
        if name.startswith(prefix):
            opts.delValue(name)


def run_case(path, out):
    """Run one hard case; returns a dict with what happened (never raises for a solver failure).

    Keys: name, expect, outcome ("converged", "stopped" or "crashed"), error (the message of a
    SolveFailure, SceneError or crash), error_type, sim (the Simulation or None), summary (as
    written to out/summary.json, NaN-checked, or None), summary_problem (text, or None), log
    (the lines the run logged, fem_ribbon.logs.capture) and wall_time_s.
    """
    path = Path(path)
    raw, expect = load_case(path)
    res = {"name": path.stem, "expect": expect, "outcome": None, "error": None,
           "error_type": None, "sim": None, "summary": None, "summary_problem": None, "log": []}
    solver = raw.get("solver", {})
    clear_petsc_options(solver.get("prefix", "ribbon_") if isinstance(solver, dict) else "ribbon_")
    t0 = time.perf_counter()
    try:
        scene = scene_from_dict(raw, source=str(path))
        with logs.capture() as res["log"]:
            res["sim"] = run(scene, out)
        res["outcome"] = "converged" if res["sim"].summary["converged"] else "not converged"
    except SolveFailure as err:
        res.update(outcome="stopped", error=str(err), error_type="SolveFailure",
                   sim=getattr(err, "simulation", None))
    except SceneError as err:
        res.update(outcome="stopped", error=str(err), error_type="SceneError")
    except Exception as err:  # a crash is a finding too: recorded, and the case fails
        import traceback
        res.update(outcome="crashed", error=f"{type(err).__name__}: {err}",
                   error_type=type(err).__name__, traceback=traceback.format_exc())
    res["wall_time_s"] = time.perf_counter() - t0
    summary_file = Path(out) / "summary.json"
    if summary_file.exists():
        try:
            res["summary"] = _no_nan(summary_file.read_text())
        except ValueError as err:
            res["summary_problem"] = str(err)
    return res


def fixes(summary, log):
    """What the run needed besides plain Newton steps, from summary.json and the run's log."""
    out = []
    if not summary:
        return out
    rows = summary.get("observables", [])
    retries = sum(r.get("retries", 0) for r in rows)
    if retries:
        out.append(f"retries={retries}")
    start = summary.get("start", {})
    if "relaxation" in start:
        out.append("initial relaxation")
    found = start.get("saddles_left", []) + [s for r in rows for s in r.get("saddles_left", [])]
    left = sum(bool(s.get("escaped")) for s in found)
    if left:
        out.append(f"saddles left={left}")  # symmetry broken along an unstable mode
    if len(found) - left:
        out.append(f"saddles kept={len(found) - left}")  # an escape tried and given up
    broken = [r["symmetry_broken"] for r in rows if "symmetry_broken" in r]
    if broken:
        out.append("symmetry broken (mode " + ", ".join(str(b["mode"]) for b in broken) + ")")
    relaxed = sum("relaxing" in line for line in log)
    if relaxed:
        out.append(f"step relaxation={relaxed}")
    return out


def check_outcome(res):
    """Assert that a run_case result meets the case's [expect]; returns the check's name."""
    expect = res["expect"]
    if res["outcome"] == "crashed":
        raise AssertionError(f"crashed: {res['error']}\n{res.get('traceback', '')}")
    if res["outcome"] == "converged" and expect.get("converges"):
        assert res["summary_problem"] is None, res["summary_problem"]
        assert res["summary"] is not None and res["summary"]["converged"] is True, \
            "run converged but summary.json does not say so"
        CHECKS[expect["check"]](res["sim"], expect)
        return expect["check"]
    if res["outcome"] == "stopped" and expect.get("stops"):
        phrase = expect["message"]
        assert phrase.lower() in res["error"].lower(), \
            f"stopped with {res['error_type']} without the phrase {phrase!r}: {res['error']}"
        if res["error_type"] == "SolveFailure":
            assert res["summary_problem"] is None, res["summary_problem"]
            assert res["summary"] is not None, "a failed run must still write summary.json"
            assert res["summary"]["converged"] is False
            # a figure that is not finite (e.g. the energy when no step converged) is written
            # as null and listed under non_finite: allowed, NaN in the JSON text is not
        return "stops"
    wanted = " or ".join(k for k in ("converges", "stops") if expect.get(k))
    raise AssertionError(f"expected: {wanted}; got: {res['outcome']}"
                         + (f" ({res['error_type']}: {res['error']})" if res["error"] else ""))


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_hard_case(path, tmp_path):
    check_outcome(run_case(path, tmp_path))


# -- helpers for the checks ---------------------------------------------------------------------
def _scene(sim):
    return sim.formulation.user_scene


def _stiffness(scene):
    if scene.model == "rod":
        return scene.rod.bending_stiffness[0]
    return scene.ribbon.bending_modulus * scene.ribbon.width


def _stations(sim, n=None):
    L = _scene(sim).length
    n = n or 8 * _scene(sim).mesh.elements + 1
    return np.linspace(0.0, L, n)


def _integral(f, S):
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(S)))


def _zero_crossing(f, S):
    """The one S where f changes sign (linear interpolation); nan if none or several."""
    sign = np.sign(f)
    change = np.nonzero(sign[:-1] * sign[1:] < 0)[0]
    if len(change) != 1:
        return np.nan
    i = change[0]
    return S[i] - f[i] * (S[i + 1] - S[i]) / (f[i + 1] - f[i])


def _rel(a, b):
    return abs(a / b - 1.0)


def _last(sim):
    return sim.summary["observables"][-1]


def _final(sim, key):
    """The value of a scene key at the last step: the ramp's, if it is ramped (e.g.
    'end.rotation_angle'), else the scene's."""
    row = _last(sim)
    if key in row:
        v = np.ravel(row[key])
        return float(v[0]) if v.size == 1 else v
    name, field = key.split(".")
    v = getattr(_scene(sim).ends[name], field)
    return np.asarray(v, float) if isinstance(v, tuple) else float(v)


MEASURED = []  # every error dict a check compared with its tolerance (benchmarks/hard_cases.py)


def _assert_small(errors, tol, what=""):
    MEASURED.append({"what": what, "tol": tol, **{k: float(v) for k, v in errors.items()}})
    bad = {k: v for k, v in errors.items() if not v <= tol}
    assert not bad, f"{what} errors above {tol:g}: {bad} (all: {errors})"


def _eta_is_zero(sim, tol=1e-8):
    if sim.formulation.has_eta:
        eta = sim.sampler.at(_stations(sim), names=("x", "q", "eta"))["eta"]
        assert np.abs(eta).max() < tol, f"a planar state keeps eta = 0: max |eta| = {np.abs(eta).max():.3e}"


# -- the checks ------------------------------------------------------------------------------------
def check_ribbon_helix(sim, expect):
    """A naturally flat ribbon helix with constant eta (eta' = 0): constant strains, eta and
    moment of exact.ribbon_helix_wrench, and the centre-line of exact.helix_frame.  Optional:
    the measured max |eta' W| within [eta_prime_w_min, eta_prime_w_max]."""
    s = _scene(sim)
    r = s.ribbon
    w = exact.ribbon_helix_wrench(expect["omega1"], expect["eta"], r.bending_modulus, r.width)
    S = _stations(sim)
    v = sim.sampler.at(S)
    scale_M = np.abs(w["M"]).max()
    x_exact = exact.helix_frame(w["omega"], S)[0].T
    errors = {"omega": np.abs(v["omega"] - np.array(w["omega"])).max() / abs(expect["omega1"]),
              "M": np.abs(v["M"] - np.array(w["M"])).max() / scale_M,
              "x": np.abs(v["x"] - x_exact).max() / s.length}
    if sim.formulation.has_eta:
        errors["eta"] = np.abs(v["eta"] - expect["eta"]).max() / abs(expect["eta"])
    E_exact = s.length * 0.5 * r.bending_modulus * r.width * expect["omega1"] ** 2 * (
        1.0 + expect["eta"] ** 2) ** 2
    errors["energy"] = _rel(sim.summary["energy"], E_exact)
    _assert_small(errors, expect["tol"], "helix")
    slope = _last(sim).get("max_abs_eta_prime_w")
    if "eta_prime_w_max" in expect:
        assert slope is not None and slope <= expect["eta_prime_w_max"], slope
    if "eta_prime_w_min" in expect:
        assert slope is not None and slope >= expect["eta_prime_w_min"], \
            f"max |eta' W| = {slope}: the case was to exercise eta' != 0"


def check_cantilever_elastica(sim, expect):
    """Cantilever under a dead tip force normal to its plane: exact.elastica_cantilever
    (tip position, tip angle, energy), at every step of the path; eta stays 0.  A force along
    -e_z (a hung weight) is the mirror image in z of the same elastica."""
    s = _scene(sim)
    B, L = _stiffness(s), s.length
    for row in sim.summary["observables"]:
        P = np.ravel(row["end.force"])[2] if "end.force" in row else s.ends["end"].force[2]
        sign, P = np.sign(P) or 1.0, abs(P)
        ref = exact.elastica_cantilever(P * L**2 / B)
        tip = np.array(row["end_position"]) / L * [1.0, 1.0, sign]
        errors = {"tip_x": abs(tip[0] - ref["tip_x_over_L"]), "tip_z": abs(tip[2] - ref["tip_z_over_L"]),
                  "tip_y": abs(tip[1]), "angle": abs(row["end_rotation_angle"] - ref["tip_angle"]),
                  "energy": abs(row["energy"] * L / B - ref["energy_normalized"])
                  / max(ref["energy_normalized"], 1e-300)}
        _assert_small(errors, expect["tol"], f"step {row['step']} (load {P * L**2 / B:.4g})")
    _eta_is_zero(sim, expect.get("eta_tol", 1e-8))


def _alpha_of_shortening(delta_over_L):
    """End rotation alpha of the pinned–pinned elastica with Delta/L = delta_over_L (brentq)."""
    if delta_over_L <= 0.0:
        return 0.0
    return brentq(lambda a: exact.elastica_pinned(a)["Delta_over_L"] - delta_over_L,
                  1e-12, np.pi - 1e-12, xtol=1e-15)


def check_pinned_elastica(sim, expect):
    """Pinned–pinned strip under end shortening Delta along the path: the closed form
    exact.elastica_pinned at the alpha whose Delta/L is the prescribed one (brentq), in the
    axial force P/P_E and the midspan deflection; with expect.stable, no negative eigenvalue
    at any step (output.stability).  At Delta = 0 the strip is straight and
    unloaded in bending: deflection 0, energy 0 (the axial force, any P <= P_E, is not checked)."""
    s = _scene(sim)
    B, L = _stiffness(s), s.length
    P_E = np.pi**2 * B / L**2
    for row in sim.summary["observables"]:
        delta = -np.ravel(row.get("end.displacement", s.ends["end"].displacement))[0] / L
        alpha = _alpha_of_shortening(delta)
        if alpha == 0.0:
            # held at exactly its length, the strip's shortening is second order in its
            # deflection w: Newton's residual r (the end-to-end row) leaves w ~ sqrt(r L), so
            # the straight state is only resolved to the square root of the solver tolerance
            # (the energy, ~ w², to the tolerance itself)
            atol = 1e-10  # the solver's snes_atol in units of B/L² (fem_ribbon.solver)
            deflection = row["midspan_deflection"] / L
            assert deflection < 4.0 * np.sqrt(atol), f"straight at Delta = 0: deflection {deflection:.2e} L"
            errors = {"energy": abs(row["energy"]) * L / B}
        else:
            ref = exact.elastica_pinned(alpha)
            P = abs(row["start_force"][0])
            errors = {"P": _rel(P / P_E, ref["P_over_PE"]),
                      "deflection": _rel(row["midspan_deflection"] / L, ref["deflection_over_L"])}
        _assert_small(errors, expect["tol"], f"step {row['step']} (Delta/L = {delta:.4g})")
        if expect.get("stable"):  # the elastica's first mode is stable under end shortening
            assert row["negative"] == 0, f"step {row['step']}: {row['negative']} negative eigenvalues"
    _eta_is_zero(sim, expect.get("eta_tol", 1e-8))


def check_clamped_elastica(sim, expect):
    """Clamped–clamped strip under end shortening Delta (first, symmetric mode): four
    quarter-waves of the periodic elastica, so with the pinned closed form at the alpha of
    Delta/L: P = (2K/pi)^2 4 pi^2 B/L^2 and the midspan deflection L k/K (Love, art. 263)."""
    s = _scene(sim)
    B, L = _stiffness(s), s.length
    for row in sim.summary["observables"]:
        delta = -np.ravel(row.get("end.displacement", s.ends["end"].displacement))[0] / L
        ref = exact.elastica_pinned(_alpha_of_shortening(delta))
        P = abs(row["start_force"][0])
        errors = {"P": _rel(P / (4.0 * np.pi**2 * B / L**2), ref["P_over_PE"]),
                  "deflection": _rel(row["midspan_deflection"] / L, ref["deflection_over_L"])}
        _assert_small(errors, expect["tol"], f"step {row['step']} (Delta/L = {delta:.4g})")
    _eta_is_zero(sim, expect.get("eta_tol", 1e-8))


def check_pure_twist(sim, expect):
    """Straight strip or rod clamped at distance L, the far end turned by theta about the axis:
    uniform twist tau = theta/L, omega1 = omega2 = 0, E = (k/2) theta^2 / L with k = C (rod) or
    4 B (sadowsky_corrected: e = 2 B tau^2), the total twist int omega3 = theta (also beyond
    2 pi, where the end quaternion alone cannot tell), the centre-line straight."""
    s = _scene(sim)
    theta, L = _final(sim, "end.rotation_angle"), s.length
    k = s.rod.twisting_stiffness if s.model == "rod" else 4.0 * _stiffness(s)
    S = _stations(sim)
    v = sim.sampler.at(S)
    tau = theta / L
    errors = {"energy": _rel(sim.summary["energy"], 0.5 * k * theta**2 / L),
              "total_twist": _rel(_integral(v["omega"][:, 2], S), theta),
              "tau": np.abs(v["omega"][:, 2] / tau - 1.0).max(),
              "bending": np.abs(v["omega"][:, :2]).max() / abs(tau),
              "straight": np.abs(v["x"][:, 1:]).max() / L}
    _assert_small(errors, expect["tol"], "pure twist")


def check_end_moment_circle(sim, expect):
    """Cantilever under a dead end moment M about the width axis e_y: uniform curvature
    kappa = M/B, E = M^2 L/(2B), tip at (sin kappa L, 0, (1 - cos kappa L))/kappa (up to
    the sign of z, set by the moment), the total bending int omega1 = kappa L, eta = 0."""
    s = _scene(sim)
    B, L = _stiffness(s), s.length
    M = _final(sim, "end.moment")[1]
    kappa = abs(M) / B
    S = _stations(sim)
    v = sim.sampler.at(S)
    tip = np.array(_last(sim)["end_position"])
    tip_exact = np.array([np.sin(kappa * L), 0.0, (1.0 - np.cos(kappa * L))]) / kappa
    errors = {"energy": _rel(sim.summary["energy"], M**2 * L / (2.0 * B)),
              "tip": np.abs(np.abs(tip) - np.abs(tip_exact)).max() / L,
              "total_bending": _rel(abs(_integral(v["omega"][:, 0], S)), kappa * L),
              "kappa": np.abs(np.abs(v["omega"][:, 0]) / kappa - 1.0).max()}
    _assert_small(errors, expect["tol"], "end-moment circle")
    _eta_is_zero(sim, expect.get("eta_tol", 1e-8))


def check_s_shape(sim, expect):
    """S-shaped planar strip: clamped at S = 0, the free end loaded by the force P e_z and the
    moment P x_m e_y that put the inflection at S = L/2.  Each half is then the cantilever
    elastica of length L/2 under P (exact.elastica_cantilever at P (L/2)^2/B): the midpoint at
    (x_m, 0, z_m), the tip at twice that with the root's direction, E twice the half's; omega1
    changes sign once, at S = L/2 (located by interpolation between stations: the DG strain's
    value at a node is one side's, off by the discretisation error), omega3 = 0 and eta finite
    (0: the state is planar)."""
    s = _scene(sim)
    B, L = _stiffness(s), s.length
    P = _final(sim, "end.force")[2]
    half = exact.elastica_cantilever(P * (0.5 * L) ** 2 / B)
    mid_exact = 0.5 * L * np.array([half["tip_x_over_L"], 0.0, half["tip_z_over_L"]])
    v = sim.sampler.at([0.5 * L, L])
    S = _stations(sim, 8 * _scene(sim).mesh.elements + 2)  # L/2 not a station
    w = sim.sampler.at(S)
    E_exact = 2.0 * half["energy_normalized"] * B / (0.5 * L)
    errors = {"midpoint": np.abs(v["x"][0] - mid_exact).max() / L,
              "tip": np.abs(v["x"][1] - 2.0 * mid_exact).max() / L,
              "tip_direction": np.abs(v["d3"][1] - np.array([1.0, 0.0, 0.0])).max(),
              "energy": _rel(sim.summary["energy"], E_exact),
              "inflection_at_midpoint": abs(_zero_crossing(w["omega"][:, 0], S) - 0.5 * L) / L,
              "inflection_omega3": np.abs(w["omega"][:, 2]).max() * L}
    _assert_small(errors, expect["tol"], "S-shape")
    if sim.formulation.has_eta:
        assert np.all(np.isfinite(w["eta"])) and np.abs(w["eta"]).max() < expect.get("eta_tol", 1e-8)


def _michell_energy(scene, linking_number):
    """Circle of a closed isotropic rod with uniform twist 2 pi Lk / L (Michell)."""
    L = scene.length
    B1, C = scene.rod.bending_stiffness[0], scene.rod.twisting_stiffness
    return 0.5 * B1 * (2 * np.pi / L) ** 2 * L + 0.5 * C * (2 * np.pi * linking_number / L) ** 2 * L


def check_ring(sim, expect):
    """Closed band with k half-turns: x(L) = x(0) and frame(L) = frame(0) turned by k pi about
    d3; the linking number Lk = Tw + Wr of the centre-line framed by d1 is k/2, the number of
    half-turns asked for (the Dirichlet condition alone allows k/2 plus any integer: that is
    another band); a rod ring is Michell's twisted circle, with its energy at that Lk."""
    s = _scene(sim)
    k = s.closure.half_turns
    L = s.length
    v = sim.sampler.at([0.0, L])
    d0 = [v[f"d{i}"][0] for i in (1, 2, 3)]
    dL = [v[f"d{i}"][1] for i in (1, 2, 3)]
    c, sn = np.cos(np.pi * k), np.sin(np.pi * k)
    frame_exact = [c * d0[0] + sn * d0[1], -sn * d0[0] + c * d0[1], d0[2]]
    lk = _last(sim)["linking_number"]
    target = k / 2.0
    errors = {"closure_x": np.linalg.norm(v["x"][1] - v["x"][0]) / L,
              "closure_frame": max(np.linalg.norm(a - b) for a, b in zip(dL, frame_exact)),
              "linking_number": abs(lk - target)}
    if s.model == "rod":
        errors["energy"] = _rel(sim.summary["energy"], _michell_energy(s, target))
    _assert_small(errors, expect["tol"], f"ring with {k} half-turns (Lk = {lk:.6f})")


def check_clamped_strip_bvp(sim, expect):
    """Clamped–clamped Wunderlich strip: the striction line stays off the ribbon
    (max |eta' W| < 2 at every step), and the last state is the equilibrium of the strong form
    solved by the independent scipy solve_bvp (fem_ribbon.reference): with expect.bvp = true
    solved here from the finite element state (tol 1e-6 on the BVP: ~10 s), and/or with
    expect.energy a recorded value (solve_bvp's, or the same equilibrium reached another way);
    energies agree to expect.tol.  With expect.stable, the last state has no negative
    eigenvalue of the constrained Hessian (output.stability)."""
    assert expect.get("bvp") or "energy" in expect, "clamped_strip_bvp needs bvp = true or energy"
    for row in sim.summary["observables"]:
        assert row["max_abs_eta_prime_w"] < 2.0 and row["striction_margin"] > 0.0, row
    rows = sim.summary["observables"]
    assert rows and abs(rows[-1]["t"] - 1.0) < 1e-9, "the path stopped short of t = 1"
    if expect.get("stable"):
        assert sim.summary["stability"]["negative"] == 0, sim.summary["stability"]
    E = sim.summary["energy"]
    if expect.get("bvp"):
        from fem_ribbon.reference.compare import bvp_from_simulation
        try:
            ref, _ = bvp_from_simulation(sim, tol=1e-6)
        except RuntimeError as err:  # solve_bvp found no solution near the finite element state
            raise AssertionError(f"the independent solve_bvp did not confirm the state: {err}") from None
        assert _rel(E, ref.energy) < expect["tol"], f"E = {E!r}, solve_bvp {ref.energy!r}"
    if "energy" in expect:
        assert _rel(E, expect["energy"]) < expect["tol"], \
            f"E = {E!r}, expected {expect['energy']!r}: another equilibrium"


def check_axial_buckling(sim, expect):
    """Cantilever under an axial compressive dead force P (force control), the path landing
    exactly on P_c = pi^2 B/(4 L^2): straight below and at P_c; beyond, the buckled cantilever
    (half of a pinned–pinned elastica of length 2L): (2K/pi)^2 = P/P_c gives k, the tip
    deflection 2 L k/K and the shortening Delta = 2 L (1 - E/K) (exact.elastica_pinned)."""
    s = _scene(sim)
    B, L = _stiffness(s), s.length
    P_c = np.pi**2 * B / (4.0 * L**2)
    for row in sim.summary["observables"]:
        P = -np.ravel(row["end.force"])[0]
        tip = np.array(row["end_position"])
        if P <= P_c * (1.0 + 1e-12):
            errors = {"deflection": np.hypot(tip[1], tip[2]) / L, "shortening": abs(tip[0] - L) / L}
        else:
            alpha = brentq(lambda a: exact.elastica_pinned(a)["P_over_PE"] - P / P_c,
                           1e-12, np.pi - 1e-9, xtol=1e-15)
            ref = exact.elastica_pinned(alpha)
            errors = {"deflection": _rel(np.hypot(tip[1], tip[2]) / (2 * L), ref["deflection_over_L"]),
                      "shortening": _rel((L - tip[0]) / L, ref["Delta_over_L"])}
        _assert_small(errors, expect["tol"], f"step {row['step']} (P/P_c = {P / P_c:.4g})")


CHECKS = {f.__name__[len("check_"):]: f for f in (
    check_ribbon_helix, check_cantilever_elastica, check_pinned_elastica, check_clamped_elastica,
    check_pure_twist, check_end_moment_circle, check_s_shape, check_ring, check_clamped_strip_bvp,
    check_axial_buckling)}


def test_scene_solver_options_do_not_leak_into_later_runs():
    """A scene's solver.options belong to its run: a later scene without them must not get
    them.  (Today NonlinearSolver._set_options writes them into the process-wide PETSc options
    database under the prefix and never removes them: after a scene with
    mat_mumps_icntl_24 = 1, every later run in the process has MUMPS's null-pivot detection,
    so results depend on what ran before; run_case clears them for that reason.)"""
    clear_petsc_options("ribbon_")
    scene = {"model": "rod", "end": {"type": "free", "force": [0.0, 0.0, 0.1]},
             "mesh": {"elements": 2, "degree": 1},
             "output": {"xdmf": False, "picture": False, "observables": ["energy"]}}

    def null_pivot_detection(sim):
        return sim.solver.snes.getKSP().getPC().getFactorMatrix().getMumpsIcntl(24)

    assert null_pivot_detection(run(scene_from_dict(scene), None)) == 0
    run(scene_from_dict(dict(scene, solver={"options": {"mat_mumps_icntl_24": 1}})), None)
    later = run(scene_from_dict(scene), None)
    assert null_pivot_detection(later) == 0, \
        "a scene without solver options got mat_mumps_icntl_24 = 1 from the previous run"


def test_every_case_names_a_known_check():
    assert CASES, f"no hard cases in {CASE_DIR}"
    for path in ALL_CASES:
        _, expect = load_case(path)
        if expect.get("converges"):
            assert expect["check"] in CHECKS, (path.name, expect["check"])
