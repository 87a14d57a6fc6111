"""Warnings on converged states (fem_ribbon.diagnostics): a flat developable strip under an end
twisting moment stays flat at zero energy, and says so."""
import logging

import numpy as np
import pytest
from mpi4py import MPI

from fem_ribbon.diagnostics import rigid_twist
from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run

RANK0 = MPI.COMM_WORLD.rank == 0  # the warning is logged once, by rank 0


def cantilever(model, moment, length=1.0, width=0.05, D=1.0, initial=None):
    """A strip clamped at S = 0, a dead end moment (lab frame) ramped from 0 at S = L."""
    return scene_from_dict({
        "model": model, "ribbon": {"length": length, "width": width, "bending_modulus": D},
        "rod": {"bending_stiffness": [D * width, D * width], "twisting_stiffness": D * width},
        "start": {"type": "clamped"}, "end": {"type": "free"},
        "mesh": {"elements": 8, "degree": 2}, "initial": initial or {},
        "load": {"steps": 2, "ramp": [{"parameter": "end.moment", "start": [0, 0, 0],
                                       "stop": list(moment)}]},
        "output": {"xdmf": False, "picture": False, "stability": False,
                   "observables": ["energy"]}})


def warnings_of(caplog):
    """The rigid-twist warnings logged (not the twisted-inflection one, which a bent and
    twisted Sadowsky strip may rightly get)."""
    return [r for r in caplog.records
            if r.name == "fem_ribbon.diagnostics" and r.levelno == logging.WARNING
            and "does no work" in r.getMessage()]


@pytest.mark.parametrize("model", ["sadowsky", "wunderlich"])
@pytest.mark.parametrize("length, D", [(1.0, 1.0), (1e-2, 1e-6)])  # any units: relative tests
def test_end_twist_on_a_flat_strip_is_flagged(model, length, D, caplog):
    """M·d3 = 10 B/L about the tangent: the strip stays flat, the energy is 0, and the run warns
    once, naming the key and the way out."""
    width = 0.05 * length
    B = D * width
    sim = run(cantilever(model, [10.0 * B / length, 0, 0], length=length, width=width, D=D), None)
    assert sim.summary["converged"] and sim.summary["energy"] == 0.0  # the silent answer
    found = rigid_twist(sim.formulation)
    assert [name for name, _ in found] == ["end"]
    assert np.isclose(found[0][1], 10.0, rtol=1e-12)  # M·d3 in B/L
    if RANK0:
        (record,) = warnings_of(caplog)
        message = record.getMessage()
        for words in ("end.moment", "twist", "M3 is a reaction", "initial.eta", "'rod'"):
            assert words in message, words


@pytest.mark.parametrize("model, moment, initial", [
    ("rod", [0.5, 0, 0], None),                   # a rod twists
    ("sadowsky_corrected", [0.5, 0, 0], None),    # finite for pure twist: it twists
    ("sadowsky", [0.0, 0.05, 0], None),           # about the width d1 = e_y: the strip bends
    # off the flat state the twisting moment works (a bent, slanted start)
    ("sadowsky", [0.1, 0, 0], {"eta": 0.5, "perturbation": 0.05})])
def test_a_strip_that_answers_the_moment_is_not_flagged(model, moment, initial, caplog):
    sim = run(cantilever(model, moment, initial=initial), None)
    assert sim.summary["converged"] and sim.summary["energy"] > 0.0
    assert rigid_twist(sim.formulation) == []
    assert warnings_of(caplog) == []
