"""Mesh sequencing (mesh.sequence, fem_ribbon.sequence) on the Möbius band at W/L = 1/30.

The sequenced run (Ritz start relaxed on 16 elements, then Newton on 32) must reach the
equilibrium the direct run (the Ritz start relaxed on 32 elements) reaches, to solver
tolerance: the same energy and the same state.  On a uniform mesh with an even element count
both keep the start's two-fold symmetry, so they meet the same (symmetric) equilibrium.
"""
import numpy as np
import pytest

from conftest import ROOT
from fem_ribbon.scene import SceneError, load_scene
from fem_ribbon.simulation import run

SCENE = ROOT / "fem_ribbon" / "scenes" / "mobius_band.toml"
QUIET = ["output.stability=false", "output.picture=false", "output.xdmf=false",
         'output.observables=["energy", "symmetry"]', "mesh.elements=32", "mesh.sequence=[]"]


@pytest.fixture(scope="module")
def pair():
    direct = run(load_scene(SCENE, QUIET), None)
    sequenced = run(load_scene(SCENE, QUIET + ["mesh.sequence=[16]"]), None)
    return direct, sequenced


def test_sequenced_band_is_the_direct_one(pair):
    direct, sequenced = pair
    U, U_seq = (s.summary["energy_normalized"] for s in pair)
    # the residual floor snes_atol = 2e-8 (units of D W / L²) bounds the energy's difference
    # by its square times the inverse Hessian: far below 1e-9 relative
    assert abs(U_seq / U - 1.0) < 1e-9, (U, U_seq)
    S = np.linspace(0.0, direct.sampler.length, 401)
    a, b = (s.sampler.at(S, names=("x", "q", "eta")) for s in pair)
    assert np.max(np.abs(a["x"] - b["x"])) < 1e-6 * direct.sampler.length
    assert np.max(np.abs(a["eta"] - b["eta"])) < 1e-5


def test_sequence_records_its_stages(pair):
    direct, sequenced = pair
    s = sequenced.summary
    stages = s["start"]["sequence"]
    assert [r["elements"] for r in stages] == [16] and stages[0]["converged"]
    assert stages[0]["relaxation_steps"] > 0  # the Ritz start is relaxed on the coarse mesh
    # the fine mesh only needs Newton from the interpolated equilibrium
    assert s["start"]["relaxation"]["steps"] == 0 and s["start"]["relaxation"]["converged"]
    # the coarse mesh's U is above the fine one's (P2 converges from above here)
    assert stages[0]["energy_normalized"] > s["energy_normalized"]
    assert s["wall_time_s"]["solve"] >= s["wall_time_s"]["sequence"] > 0.0
    assert "sequence" not in direct.summary["wall_time_s"]


def test_sequenced_run_reuses_its_stages(pair):
    """run(reuse=...) lends the stages too: the same answer, no new formulation."""
    sequenced = pair[1]
    stage_fm = sequenced.stages[0].fm
    again = run(load_scene(SCENE, QUIET + ["mesh.sequence=[16]"]), None, reuse=sequenced)
    assert again.stages[0].fm is stage_fm
    assert abs(again.summary["energy_normalized"] / sequenced.summary["energy_normalized"]
               - 1.0) < 1e-12


@pytest.mark.parametrize("changes, phrase", [
    (["mesh.sequence=[16, 8]"], "increasing"),
    (["mesh.sequence=[32]"], "below"),
    (["mesh.sequence=[1]"], ">= 2"),
    (["mesh.sequence=[16]", "initial.relax=false"], "initial.relax"),
])
def test_bad_sequence_is_refused(changes, phrase):
    with pytest.raises(SceneError, match="mesh.sequence") as e:
        load_scene(SCENE, QUIET + changes)
    assert phrase in str(e.value)
