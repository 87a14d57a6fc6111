"""The output fields, evaluated as one stacked Expression, are dolfinx's own P1 interpolation of
each field's UFL expression, field by field (the per-field Expressions as the oracle)."""
import numpy as np
import pytest
import ufl
from mpi4py import MPI

import dolfinx.fem as fem

from conftest import ROOT
from fem_ribbon import compat
from fem_ribbon.formulation import Formulation
from fem_ribbon.results.fields import OutputFields
from fem_ribbon.scene import load_scene
from fem_ribbon.starts import set_start
from fem_ribbon.units import FIELD_DIMENSIONS, ONE


@pytest.fixture(scope="module")
def fields():
    # a band that is not the unit one, so every unit factor differs from 1; its own coarse
    # mesh (no sequence below it), graded at its own flat point L/2
    scene = load_scene(ROOT / "fem_ribbon" / "scenes" / "mobius_band.toml",
                       ["mesh.elements=12", "mesh.sequence=[]", "mesh.refine_at=1.5",
                        "ribbon.length=3.0", "ribbon.width=0.1", "ribbon.bending_modulus=2.5"])
    fm = Formulation(scene, MPI.COMM_WORLD)
    set_start(fm)
    out = OutputFields(fm)
    out.update()  # compiled and evaluated on first use
    return out


def reference(fields, name):
    """dolfinx's interpolation of the field's own UFL expression, in the user's units."""
    fm = fields.fm
    d = dict(zip(("d1", "d2", "d3"), fm.directors()))
    M = fm.f["M"]
    X = ufl.SpatialCoordinate(fm.mesh)
    ufl_of = {"displacement": fm.f["x"] - X, "M": M[0] * d["d1"] + M[1] * d["d2"] + M[2] * d["d3"],
              "M2": M[1], "M3": M[2], "energy_density": fm.energy_density,
              "eta_prime": fm.slope.eta_prime(fm), **d}
    e = ufl_of[name] if name in ufl_of else fm.f[name]
    V = fields.functions[name].function_space
    g = fem.Function(V)
    g.interpolate(fem.Expression(e, compat.interpolation_points(V)))
    return g.x.array * fm.scales.factor(FIELD_DIMENSIONS.get(name, ONE))


def test_every_field_is_its_own_interpolation(fields):
    expected = {"x", "displacement", "d1", "d2", "d3", "omega", "R", "M", "M2", "M3",
                "energy_density", "eta", "eta_prime"}
    assert set(fields.functions) == expected
    for name, f in fields.functions.items():
        ref = reference(fields, name)
        scale = max(np.max(np.abs(ref)), 1.0)
        assert np.allclose(f.x.array, ref, rtol=0.0, atol=64 * np.finfo(float).eps * scale), name


def test_update_follows_the_state(fields):
    fm = fields.fm
    before = fields.functions["x"].x.array.copy()
    saved = fm.u.x.array.copy()
    try:
        V, dofs = fm.space.collapse("x")
        fm.u.x.array[dofs] *= 2.0
        fields.update()
        assert np.allclose(fields.functions["x"].x.array, 2.0 * before)
        assert np.allclose(fields.functions["x"].x.array, reference(fields, "x"))
    finally:
        fm.u.x.array[:] = saved
        fields.update()


def test_picture_labels_name_no_unit_system(monkeypatch, tmp_path):
    """A scene in mm and N mm gets a picture whose colour bar says energy per area, not J/m^2:
    fem_ribbon takes any consistent units and does not know their names."""
    import fem_ribbon.results.render_process as rp
    from fem_ribbon.simulation import run
    seen = []
    monkeypatch.setattr(rp, "render_ribbon_in_subprocess",
                        lambda path, options, **kw: seen.append(options) or path)
    scene = load_scene(ROOT / "demos" / "twisted_strip" / "twisted_strip.toml",
                       ["mesh.elements=8", "output.picture=true", "output.xdmf=false"])
    run(scene, tmp_path)
    assert seen and all("J/" not in o["scalars_name"] for o in seen), seen
    assert any("energy/area" in o["scalars_name"] for o in seen), seen
