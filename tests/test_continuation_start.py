"""Arclength continuation from a degenerate start, and a continuation that cannot go on.

A flat strip clamped at both ends and shortened has no straight equilibrium nearby: its shape
grows like a root of the load, so no arclength step leaves the rest state, and the branch must
take its first point by the load path's step (which breaks the symmetry).  A continuation that
stops short of its bounds for a failure must say so: summary, console and exit status."""
import json

import numpy as np
from mpi4py import MPI

from test_cli import cli
from test_flat_start import clamped_elastica_force

from fem_ribbon.scene import scene_from_dict
from fem_ribbon.simulation import run

L, W, D = 1.0, 0.05, 1.0


def shortened_strip(n=12, **continuation):
    """A flat Wunderlich strip clamped at both ends, its end moved by -0.2 L along its axis."""
    return {
        "model": "wunderlich", "ribbon": {"length": L, "width": W, "bending_modulus": D},
        "end": {"type": "clamped"},
        "load": {"steps": 4, "ramp": [{"parameter": "end.displacement", "start": [0, 0, 0],
                                       "stop": [-0.2 * L, 0, 0]}]},
        "mesh": {"elements": n, "degree": 3},
        "output": {"xdmf": False, "picture": False, "observables": ["energy", "end_force"]},
        "continuation": {"method": "arclength", "max_points": 5, **continuation},
    }


# shortened_strip(n=8, max_newton=1) with load.max_retries = 0, as the user's file
STRIP_TOML = f"""model = "wunderlich"
[ribbon]
length = {L}
width = {W}
bending_modulus = {D}
[end]
type = "clamped"
[load]
steps = 4
max_retries = 0
[[load.ramp]]
parameter = "end.displacement"
start = [0.0, 0.0, 0.0]
stop = [{-0.2 * L}, 0.0, 0.0]
[mesh]
elements = 8
degree = 3
[output]
xdmf = false
picture = false
[continuation]
method = "arclength"
max_newton = 1
"""


def test_flat_clamped_strip_continuation_leaves_the_rest_state():
    """The branch leaves t = 0 by the opening step and goes on by arclength; every point is the
    clamped elastica (end force against its closed form)."""
    sim = run(scene_from_dict(shortened_strip()), None)
    assert sim.summary["converged"]
    branch = sim.summary["continuation"]["branches"][0]
    assert branch["failure"] is None and branch["points"] == 5, branch
    obs = sim.summary["observables"]
    assert [o["kind"] for o in obs[:3]] == ["start", "opening", "regular"]
    t = [o["t"] for o in obs]
    assert obs[1]["t"] == 0.25 and np.all(np.diff(t) > 0), t  # the load path's first step
    P_E = np.pi**2 * D * W / L**2
    for o in obs[1:]:
        shortening = -o["end.displacement"][0] / L
        err = abs(-o["start_force"][0] / P_E / clamped_elastica_force(shortening) - 1.0)
        assert err < 1e-5, f"Δ/L = {shortening:.3f}: P off the clamped elastica by {err:.2e}"


def test_a_continuation_that_cannot_leave_its_start_fails(tmp_path):
    """One Newton iteration per corrector and two per load step: neither the arclength nor the
    opening step leaves the start.  The run says so (exit status 1, converged false, the
    corrector's reason, point and residual) and keeps the branch it has (its start)."""
    path = tmp_path / "strip.toml"
    path.write_text(STRIP_TOML)
    out = tmp_path / "out"
    r = cli("run", str(path), "--out", str(out), "-ribbon_snes_max_it", "2")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "ERROR: fem_ribbon: FAILED" in r.stderr and "NOT converged" in r.stdout, r.stdout
    if MPI.COMM_WORLD.rank != 0:
        return
    s = json.loads((out / "summary.json").read_text())
    assert s["converged"] is False
    f = s["failure"]
    assert f["step"] == 0 and f["t"] == 0.0 and f["snes_reason"], f
    assert np.isfinite(f["residual"]) and "opening step" in f["message"], f
    branch = s["continuation"]["branches"][0]
    assert branch["failure"]["reason"] == f["snes_reason"] and branch["points"] == 1
    assert json.loads((out / "branch.json").read_text())["points"][0]["kind"] == "start"
