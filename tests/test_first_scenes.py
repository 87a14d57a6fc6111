"""A user's first scenes, written from the README alone (tests/hard_cases/first_scene_*.toml
run them against closed forms): what they need of the package beyond the hard-case harness."""
import copy
import tomllib
from pathlib import Path

import numpy as np

from conftest import ROOT
from fem_ribbon.scene import implicit_ramps, path_scene, ramp_values, scene_from_dict
from fem_ribbon.simulation import run

PET = Path(__file__).resolve().parent / "hard_cases" / "first_scene_pet_cantilever_si.toml"


def _pet(scale):
    """The PET cantilever with lengths in units of 1/scale m (scale = 1000: mm, N, N mm)."""
    raw = tomllib.loads(PET.read_text())
    raw.pop("expect")
    r = raw["ribbon"]
    for key in ("length", "width", "thickness"):
        r[key] *= scale
    r["youngs_modulus"] /= scale**2  # N/m^2 -> N/mm^2
    return raw


def test_implicit_ramps_take_every_end_load_from_rest():
    """A scene without load.ramp: every non-zero end load, and nothing else, ramped from 0."""
    scene = scene_from_dict({"start": {"type": "clamped", "rotation_angle": 0.5},
                             "end": {"type": "free", "force": [0.0, 0.0, 2.0],
                                     "moment": [0.0, 1.0, 0.0]}})
    ramps = {r.parameter: r for r in implicit_ramps(scene)}
    assert set(ramps) == {"start.rotation_angle", "end.force", "end.moment"}
    half = ramp_values(path_scene(scene), 0.5)
    assert np.array_equal(half["end.force"], [0.0, 0.0, 1.0])
    assert np.array_equal(half["start.rotation_angle"], [0.25])
    unloaded = scene_from_dict({})
    assert path_scene(unloaded) is unloaded  # nothing to ramp: the scene itself
    ramped = scene_from_dict({"load": {"ramp": [{"parameter": "end.force", "start": [0, 0, 0],
                                                  "stop": [0, 0, 1]}]}})
    assert path_scene(ramped) is ramped  # the scene's own ramps are the path


def test_first_scene_in_si_and_mm_gives_the_same_answer_scaled():
    """The PET strip in SI (m, N) and in mm (mm, N, N/mm^2): the same tip position (x 1000)
    and energy (N m -> N mm, x 1000), along the same path (the one-step failure and the
    halving too: the solve is dimensionless, fem_ribbon.units).  Both runs stop at the same
    dimensionless residual (snes_atol), so they agree to the solver's tolerance, not exactly."""
    si, mm = (run(scene_from_dict(_pet(k)), None) for k in (1.0, 1000.0))
    a, b = si.summary["observables"], mm.summary["observables"]
    assert [r["t"] for r in a] == [r["t"] for r in b] and len(a) > 1, "the same (halved) path"
    tol = 1e-9  # well above snes_atol = 1e-10 (dimensionless), far below the discretisation
    for ra, rb in zip(a, b):
        L = si.formulation.user_scene.length
        assert np.abs(np.array(rb["end_position"]) / 1000.0 - ra["end_position"]).max() / L < tol
        assert abs(rb["energy"] / 1000.0 / ra["energy"] - 1.0) < tol
        assert np.allclose(rb["end.force"], ra["end.force"], rtol=0, atol=tol * 3e-3)


def test_closed_band_from_the_straight_start_says_which_start_it_needs(tmp_path):
    """A paper Moebius band in mm (L = 200, W = 20, Y = 4000 N/mm^2, h = 0.1) started, as the
    user asks, from the straight strip: Newton cannot close it.  The failure names the start
    to use, and does not suggest arclength continuation (there is no load to follow).  With
    no converged state the run writes no ribbon.xdmf (and removes one an earlier run left)."""
    import pytest
    from fem_ribbon.solver import SolveFailure
    scene = scene_from_dict({
        "ribbon": {"length": 200.0, "width": 20.0, "youngs_modulus": 4000.0, "thickness": 0.1},
        "closure": {"closed": True, "half_turns": 1}, "mesh": {"elements": 8},
        "initial": {"shape": "reference"},
        "output": {"picture": False, "observables": ["energy"]}})
    # the user's own start: only the slope fallback of a rectangular Wunderlich ribbon
    assert scene.resolved_defaults.keys == ("mesh.eta_slope",)
    (tmp_path / "ribbon.xdmf").write_text("an earlier run's")
    with pytest.raises(SolveFailure) as err:
        run(scene, tmp_path)
    assert not (tmp_path / "ribbon.xdmf").exists() and not (tmp_path / "ribbon.h5").exists()
    assert "xdmf" not in err.value.simulation.files
    assert (tmp_path / "summary.json").exists()
    text = str(err.value)
    assert "initial.shape = 'mobius'" in text and "mobius_band.toml" in text, text
    assert "arclength" not in text, text


TWO_PI = 2.0 * np.pi
COARSE = ["mesh.elements=32", "mesh.sequence=[]", "output.stability=false",
          "output.xdmf=false", "output.picture=false"]


def _closure_only(model="wunderlich", **tables):
    """The L = 2 pi band at W/L = 1/30 with only the closure keys (and a coarse mesh)."""
    return {"model": model, "ribbon": {"length": TWO_PI, "width": TWO_PI / 30.0},
            "closure": {"closed": True, "half_turns": 1}, "mesh": {"elements": 32},
            "output": {"xdmf": False, "picture": False,
                       "observables": ["energy", "linking"]}, **tables}


def test_closure_only_band_resolves_the_flagship_start():
    """A closed band with one half-turn and nothing else set resolves the start keys of
    fem_ribbon/scenes/mobius_band.toml, with the reason; a key the user sets is kept; the
    slope is Wunderlich's only; rods and other starts get nothing; the record reads back."""
    from fem_ribbon.scene import load_scene
    flagship = load_scene(ROOT / "fem_ribbon" / "scenes" / "mobius_band.toml", COARSE)
    band = scene_from_dict(_closure_only())
    assert band.initial == flagship.initial
    assert band.mesh == flagship.mesh  # on 32 elements: no sequence below them
    assert (band.mesh.eta_slope, band.mesh.slope_bound, band.mesh.strain_penalty) == (
        "bounded", 0.999999, 10.0)
    assert band.mesh.refine_at == band.ribbon.length / 2 and band.mesh.grading == 2.0
    assert flagship.resolved_defaults is None  # every one of them given there
    record = band.as_dict()["resolved_defaults"]
    assert set(record["keys"]) == {"initial.shape", "initial.relax", "mesh.eta_slope",
                                   "mesh.slope_bound", "mesh.refine_at", "mesh.grading",
                                   "mesh.strain_penalty"}
    assert "half-turn" in record["reason"] and "mobius_band.toml" in record["reason"]
    assert scene_from_dict(band.as_dict()) == band  # the record reads back to itself
    own = scene_from_dict(_closure_only(mesh={"elements": 32, "strain_penalty": 3.0},
                                        initial={"relax": False}))
    assert (own.mesh.strain_penalty, own.initial.relax, own.initial.shape) == (3.0, False, "mobius")
    assert own.resolved_defaults.keys == ("initial.shape", "mesh.eta_slope", "mesh.slope_bound",
                                          "mesh.refine_at", "mesh.grading")
    # finer than 32 elements, the relaxed start is sequenced from 32; the user's own slope
    # keeps the user's mesh; an end grading keeps the slope but not the grading at L/2
    fine = scene_from_dict(_closure_only(mesh={"elements": 128}))
    assert fine.mesh.sequence == (32,) and "mesh.sequence" in fine.resolved_defaults.keys
    assert scene_from_dict(fine.as_dict()) == fine
    tanh = scene_from_dict(_closure_only(mesh={"elements": 128, "eta_slope": "tanh"}))
    assert (tanh.mesh.refine_at, tanh.mesh.grading, tanh.mesh.sequence) == (None, 1.0, ())
    ends = scene_from_dict(_closure_only(mesh={"elements": 32, "end_grading": 2.0}))
    assert (ends.mesh.eta_slope, ends.mesh.refine_at, ends.mesh.grading) == ("bounded", None, 1.0)
    edited = band.as_dict()
    edited["mesh"]["strain_penalty"] = 2.0  # a resolved scene edited: the edit is the user's
    assert scene_from_dict(edited).mesh.strain_penalty == 2.0
    sadowsky = scene_from_dict(_closure_only("sadowsky"))
    assert (sadowsky.initial.shape, sadowsky.initial.relax, sadowsky.mesh.eta_slope,
            sadowsky.mesh.strain_penalty) == ("mobius", True, "direct", 10.0)
    helix = scene_from_dict(_closure_only(initial={"shape": "helix",
                                                   "helix_strains": [1.0, 0.0, 0.0]}))
    rod = scene_from_dict(_closure_only("rod"))
    three = scene_from_dict(_closure_only(closure={"closed": True, "half_turns": 3}))
    for s in (helix, rod, three):  # no band default; Wunderlich's get the slope default only
        assert s.mesh == scene_from_dict({"mesh": {"elements": 32}}).mesh
        assert (s.resolved_defaults is None if s.model == "rod"
                else s.resolved_defaults.keys == ("mesh.eta_slope",))
    assert rod.initial.shape == three.initial.shape == "reference"


def test_closure_only_band_converges_to_the_flagship_energy():
    """From the resolved defaults alone, the band relaxes to the U of mobius_band.toml on the
    same (coarse, graded) mesh, with Lk = 1/2."""
    from fem_ribbon.scene import load_scene
    flagship = run(load_scene(ROOT / "fem_ribbon" / "scenes" / "mobius_band.toml", COARSE), None)
    band = run(scene_from_dict(_closure_only()), None)
    assert band.summary["converged"] and band.summary["start"]["relaxation"]["converged"]
    U, U0 = (s.summary["observables"][-1]["energy_normalized"] for s in (band, flagship))
    # the same discrete problem: the two differ by the solver's tolerance (flagship's
    # snes_atol = 2e-8 against the default), far below 1e-6
    assert abs(U / U0 - 1.0) < 1e-6, (U, U0)
    assert abs(band.summary["observables"][-1]["linking_number"] - 0.5) < 1e-4
    # the Ritz start does not meet the discrete constraints: meeting them raises E, and the
    # relaxation's line says so rather than reading as a descent that went up
    relaxation = band.summary["start"]["relaxation"]
    assert relaxation["energy_end"] > relaxation["energy_start"]
    assert "does not meet the constraints" in relaxation["message"], relaxation["message"]
    assert relaxation["energy_first"] >= relaxation["energy_end"]


HARD = Path(__file__).resolve().parent / "hard_cases"


def _case(name, **tables):
    """The raw scene of hard case first_scene_<name>.toml without [expect], tables updated."""
    raw = tomllib.loads((HARD / f"first_scene_{name}.toml").read_text())
    raw.pop("expect")
    for table, values in tables.items():
        if isinstance(values, dict):
            raw[table] = dict(raw.get(table, {}), **values)
        else:
            raw[table] = values
    return raw


def test_rectangular_wunderlich_ribbon_records_the_slope_fallback():
    """The steel shim arch (tests/hard_cases/first_scene_steel_shim_arch_mm.toml): unset, the
    slope of a rectangular Wunderlich ribbon at degree <= 2 is 'direct' with the bounded fallback
    recorded (resolved_defaults, with the reason), and the record reads back, also from the
    fallback scene a run solves; a slope the user sets is kept (no record, no fallback);
    degree 3, Sadowsky, the rod and the general ribbon get neither; auto's Sadowsky scene has
    none and its Wunderlich fallback has it (the slope is no reason for Wunderlich)."""
    from fem_ribbon import scene_rules
    arch = scene_from_dict(_case("steel_shim_arch_mm"))
    assert arch.model == "wunderlich" and arch.mesh.eta_slope == "direct"
    assert scene_rules.has_slope_fallback(arch)
    record = arch.as_dict()["resolved_defaults"]
    assert record["keys"] == ["mesh.eta_slope"] and "striction" in record["reason"]
    assert scene_from_dict(arch.as_dict()) == arch
    taken = scene_rules.slope_fallback_scene(arch, "the striction line stopped the path")
    assert taken.mesh.eta_slope == "bounded" and not scene_rules.has_slope_fallback(taken)
    assert "stopped the path" in taken.resolved_defaults.reason
    assert scene_from_dict(taken.as_dict()) == arch  # reads back as the pending fallback
    for slope in ("direct", "tanh"):
        own = scene_from_dict(_case("steel_shim_arch_mm", mesh={"eta_slope": slope}))
        assert own.mesh.eta_slope == slope and own.resolved_defaults is None
    for tables in ({"mesh": {"degree": 3}}, {"model": "sadowsky"}, {"model": "rod"},
                   {"ribbon": {"geodesic_curvature": 0.01}}):
        s = scene_from_dict(_case("steel_shim_arch_mm", **tables))
        assert s.mesh.eta_slope == "direct" and s.resolved_defaults is None, tables
    auto = scene_from_dict(_case("steel_shim_arch_mm", output={"stability": False}))
    assert auto.model == "sadowsky" and auto.resolved_defaults is None
    assert "eta_slope" not in auto.model_choice.reason
    assert scene_rules.has_slope_fallback(auto.model_choice.fallback)


def test_steel_shim_arch_falls_back_to_the_bounded_slope(tmp_path):
    """The steel shim arch as the user wrote it, run as its hard case (converged, stable, the
    state confirmed by the recorded solve_bvp energy): the direct slope stops at the striction
    line (t = 0.504), the run solves it again with 'bounded' from the start, reaches t = 1, and
    its summary says so: the scene it solved has mesh.eta_slope = 'bounded' with the stop in
    resolved_defaults, and it reads back as the user's scene (the fallback pending)."""
    from test_hard_cases import check_outcome, run_case
    res = run_case(HARD / "first_scene_steel_shim_arch_mm.toml", tmp_path)
    check_outcome(res)
    s = res["summary"]
    assert abs(s["observables"][-1]["t"] - 1.0) < 1e-9
    assert s["stability"]["negative"] == 0
    assert s["scene"]["mesh"]["eta_slope"] == "bounded"
    reason = s["scene"]["resolved_defaults"]["reason"]
    assert "with 'direct' the striction line stopped the path after t = 0.50" in reason, reason
    assert scene_from_dict(s["scene"]) == scene_from_dict(_case("steel_shim_arch_mm"))


def test_polycarbonate_two_turns_is_pure_twist():
    """The polycarbonate strip held at distance L and turned by two full turns: refused for
    the developable models before any solve, whatever the steps (the end frame at 4 pi is the
    start's), naming end.rotation_angle and the models that take it; with one of them,
    sadowsky_corrected, the straight strip in uniform twist tau = 4 pi/L, E = 2 D W tau^2 L."""
    import pytest
    from fem_ribbon.scene import SceneError
    for steps in (1, 20):
        with pytest.raises(SceneError, match="end.rotation_angle") as err:
            scene_from_dict(_case("polycarbonate_two_turns_si", load={"steps": steps}))
        assert "pure twist" in str(err.value) and "sadowsky_corrected" in str(err.value)
    sim = run(scene_from_dict(_case("polycarbonate_two_turns_si", model="sadowsky_corrected",
                                    output={"xdmf": False, "picture": False,
                                            "observables": ["energy"]})), None)
    r = sim.formulation.user_scene.ribbon
    D = r.youngs_modulus * r.thickness**3 / (12.0 * (1.0 - r.poisson_ratio**2))
    tau = 4.0 * np.pi / r.length
    assert abs(sim.summary["energy"] / (2.0 * D * r.width * tau**2 * r.length) - 1.0) < 1e-8
    S = np.linspace(0.0, r.length, 257)
    omega = sim.sampler.at(S)["omega"]
    assert np.abs(omega[:, 2] / tau - 1.0).max() < 1e-8  # the whole 4 pi, uniform
    assert np.abs(omega[:, :2]).max() < 1e-8 * tau


INCH, LBF = 0.0254, 4.4482216152605  # m, N


def test_inch_rule_gives_the_si_rule_scaled():
    """The steel rule in inches, lbf and psi, and the same rule in m, N and Pa: the same
    tip position (x 0.0254) and energy (lbf in -> N m) at every step, to the solver's
    tolerance (the solve is dimensionless); both are the cantilever elastica (hard case)."""
    inch = _case("steel_rule_cantilever_inch")
    r = inch["ribbon"]
    si = _case("steel_rule_cantilever_inch", ribbon={
        "length": r["length"] * INCH, "width": r["width"] * INCH,
        "thickness": r["thickness"] * INCH, "youngs_modulus": r["youngs_modulus"] * LBF / INCH**2},
        end={"type": "free", "force": [f * LBF for f in inch["end"]["force"]]})
    a, b = (run(scene_from_dict(d), None).summary["observables"] for d in (inch, si))
    assert [x["t"] for x in a] == [x["t"] for x in b] and len(a) == 4
    tol = 1e-9
    for ra, rb in zip(a, b):
        tip = np.array(ra["end_position"]) * INCH
        assert np.abs(np.array(rb["end_position"]) - tip).max() / (r["length"] * INCH) < tol
        assert abs(rb["energy"] / (ra["energy"] * LBF * INCH) - 1.0) < tol


def test_tape_ring_buckles_at_the_closed_form_threshold():
    """The overcurved steel tape ring in mm: the circle's first bifurcation, located by the
    arclength continuation, is the closed form rho_c = (7 + (2 pi W/L)^2)/(1 + 6 nu) of
    exact.ribbon_ring_threshold (to 1e-4: the P2 discretisation, 32 elements), and the same
    ring in SI (m, Pa) locates it at the same load fraction (the solve is dimensionless)."""
    from fem_ribbon.exact import ribbon_ring_threshold
    mm = _case("steel_tape_ring_mm")
    r = mm["ribbon"]
    si = copy.deepcopy(mm)
    si["ribbon"].update(length=r["length"] / 1e3, width=r["width"] / 1e3,
                        thickness=r["thickness"] / 1e3, youngs_modulus=r["youngs_modulus"] * 1e6,
                        natural_curvature=[k * 1e3 for k in r["natural_curvature"]])
    si["initial"]["helix_strains"] = [k * 1e3 for k in mm["initial"]["helix_strains"]]
    for ramp in si["load"]["ramp"]:
        ramp["start"], ramp["stop"] = ([k * 1e3 for k in ramp[key]] for key in ("start", "stop"))
    first = []
    for raw in (mm, si):
        sim = run(scene_from_dict(raw), None)
        specials = [sp for sp in sim.summary["continuation"]["specials"]
                    if sp["kind"] == "bifurcation"]
        first.append(specials[0]["t"])
    rho = 1.0 + 3.0 * first[0]  # the ramp: rho = kappa_r L / 2 pi from 1 to 4
    exact = ribbon_ring_threshold(r["poisson_ratio"], r["width"] / r["length"])
    assert abs(rho / exact - 1.0) < 1e-4, (rho, exact)
    assert abs(first[1] - first[0]) < 1e-8, first


def test_paper_band_with_three_half_turns_says_no_start_exists(tmp_path):
    """The paper band closed with three half-turns: the run stops at its first step, writes
    summary.json (converged: false), and says that no start for a ribbon band with
    closure.half_turns = 3 exists yet, naming those that exist (the ring, the Möbius band,
    the rod), instead of advising the rod's helix start."""
    import pytest
    from fem_ribbon.solver import SolveFailure
    with pytest.raises(SolveFailure) as err:
        run(scene_from_dict(_case("paper_band_three_half_turns_mm")), tmp_path)
    text = str(err.value)
    assert "closure.half_turns = 3" in text and "model = 'rod'" in text, text
    assert "ring_rod_2_half_turns" not in text, text
    assert err.value.simulation.summary["converged"] is False
    assert (tmp_path / "summary.json").exists()
