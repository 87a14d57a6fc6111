"""Tests for fem_ribbon.results.picture: ribbon surface geometry and PNG rendering."""

import pathlib
import sys

import numpy as np
import pytest

# Make the package importable however pytest is launched (no install, no conftest).
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))

pytest.importorskip("pyvista")
mpimg = pytest.importorskip("matplotlib.image")

from fem_ribbon.results import picture  # noqa: E402
from fem_ribbon.results.picture import render_many, render_ribbon, ribbon_surface  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def helicoid(n=81, length=10.0, twist=0.6, width=1.0):
    """Helicoid-like ribbon: straight centre-line, d1 turning at rate `twist` (1/length)."""
    S = np.linspace(0.0, length, n)
    x = np.column_stack([S, 0 * S, 0 * S])
    d1 = np.column_stack([0 * S, np.cos(twist * S), np.sin(twist * S)])
    d3 = np.tile([1.0, 0.0, 0.0], (n, 1))
    return {"x": x, "d1": d1, "d3": d3, "eta": 0.0, "V_minus": -width / 2, "V_plus": width / 2}


def strip(n=41, length=6.0, width=1.0):
    """Flat rectangular strip in the (x, y) plane."""
    S = np.linspace(0.0, length, n)
    x = np.column_stack([S, 0 * S, 0 * S])
    d1 = np.tile([0.0, 1.0, 0.0], (n, 1))
    d3 = np.tile([1.0, 0.0, 0.0], (n, 1))
    return {"x": x, "d1": d1, "d3": d3, "eta": np.zeros(n),
            "V_minus": np.full(n, -width / 2), "V_plus": np.full(n, width / 2)}


def band(n=121, radius=2.0, width=0.5):
    """Closed cylindrical band: the last sample repeats the first."""
    th = np.linspace(0.0, 2 * np.pi, n)
    x = np.column_stack([radius * np.cos(th), radius * np.sin(th), 0 * th])
    d3 = np.column_stack([-np.sin(th), np.cos(th), 0 * th])
    d1 = np.tile([0.0, 0.0, 1.0], (n, 1))
    return {"x": x, "d1": d1, "d3": d3, "eta": 0.0, "V_minus": -width / 2, "V_plus": width / 2}


def curved(n=31, seed=0):
    """Ribbon with eta != 0 and variable V bounds (random but smooth enough)."""
    rng = np.random.default_rng(seed)
    S = np.linspace(0.0, 3.0, n)
    x = np.column_stack([S, np.sin(S), 0.3 * S**2])
    d1 = rng.normal(size=(n, 3))
    d3 = rng.normal(size=(n, 3))
    eta = 0.4 * np.cos(S) + 0.1
    return {"x": x, "d1": d1, "d3": d3, "eta": eta,
            "V_minus": -0.5 - 0.1 * S, "V_plus": 0.3 + 0.05 * S}


def assert_picture(path, min_bytes=10_000):
    """The file is a non-trivial PNG whose pixels are not all one colour."""
    path = pathlib.Path(path)
    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_MAGIC
    assert path.stat().st_size > min_bytes
    image = mpimg.imread(path)[..., :3]
    assert image.var() > 1e-3
    # Some real content, not just a few text pixels on the white background.
    drawn = (image.min(axis=2) < 0.9).mean()
    assert drawn > 0.03
    return image


# --------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------


def test_surface_edges_are_x_plus_V_q():
    r = curved()
    grid = ribbon_surface(**r, n_across=7)
    rows = np.asarray(grid.points).reshape(-1, 7, 3)
    q = r["eta"][:, None] * r["d3"] + r["d1"]
    lower = r["x"] + r["V_minus"][:, None] * q
    upper = r["x"] + r["V_plus"][:, None] * q
    assert grid.dimensions == (7, len(r["x"]), 1)
    np.testing.assert_allclose(rows[:, 0], lower, rtol=0, atol=1e-12)
    np.testing.assert_allclose(rows[:, -1], upper, rtol=0, atol=1e-12)


def test_generatrix_direction_is_eta_d3_plus_d1():
    r = curved(seed=3)
    grid = ribbon_surface(**r, n_across=5)
    rows = np.asarray(grid.points).reshape(-1, 5, 3)
    q = r["eta"][:, None] * r["d3"] + r["d1"]
    V = np.asarray(grid.point_data["V"]).reshape(-1, 5)
    # Every grid point is x + V q with V the stored coordinate along (non-unit) q.
    np.testing.assert_allclose(rows, r["x"][:, None] + V[..., None] * q[:, None], atol=1e-12)
    chord = rows[:, -1] - rows[:, 0]
    np.testing.assert_allclose(np.cross(chord, q), 0.0, atol=1e-12)
    np.testing.assert_allclose(V[:, 0], r["V_minus"], atol=0)
    np.testing.assert_allclose(V[:, -1], r["V_plus"], atol=0)


def test_scalars_broadcast():
    r = helicoid(n=11)
    grid = ribbon_surface(**r, n_across=3)
    assert grid.n_points == 33
    np.testing.assert_allclose(np.asarray(grid.point_data["V"])[:3], [-0.5, 0.0, 0.5])


def test_closed_band_gets_no_duplicate_generatrix():
    x = band(n=121)["x"]
    stations = picture._generatrix_stations(x, 24, closed=True)
    assert len(stations) == 24
    assert 0 in stations and len(x) - 1 not in stations
    spacing = np.diff(stations)
    assert spacing.min() >= 4 and spacing.max() <= 6
    open_stations = picture._generatrix_stations(helicoid(n=81)["x"], 24, closed=False)
    assert open_stations[0] == 0 and open_stations[-1] == 80 and len(open_stations) == 24


def test_constant_scalars_get_a_nonempty_colour_range():
    lo, hi = picture._colour_range(np.full(5, 2.5))
    assert hi > lo and lo < 2.5 < hi
    lo, hi = picture._colour_range(np.zeros(5))
    assert (lo, hi) == (-1.0, 1.0)


# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["x", "d1", "d3", "eta", "V_minus", "V_plus"])
def test_nan_raises_naming_the_array(name):
    r = curved()
    r[name] = np.array(r[name], dtype=float)
    r[name][4] = np.nan
    with pytest.raises(ValueError, match=rf"^{name} contains NaN"):
        ribbon_surface(**r)


def test_nan_in_scalars_raises(tmp_path):
    r = helicoid(n=11)
    scalars = np.ones(11)
    scalars[2] = np.nan
    with pytest.raises(ValueError, match="scalars contains NaN"):
        render_ribbon(tmp_path / "nan.png", **r, scalars=scalars)
    assert not (tmp_path / "nan.png").exists()


def test_mismatched_lengths_raise_naming_the_arrays():
    r = curved(n=31)
    r["eta"] = r["eta"][:-1]
    with pytest.raises(ValueError, match=r"mismatched lengths.*x has 31.*eta has 30"):
        ribbon_surface(**r)
    r = curved(n=31)
    r["d3"] = r["d3"][:20]
    with pytest.raises(ValueError, match=r"d3 has 20"):
        ribbon_surface(**r)


def test_bad_inputs_raise(tmp_path):
    r = helicoid(n=11)
    with pytest.raises(ValueError, match=r"d1 must have shape \(n, 3\)"):
        ribbon_surface(**{**r, "d1": r["d1"][:, :2]})
    with pytest.raises(ValueError, match="V_minus exceeds V_plus"):
        ribbon_surface(**{**r, "V_minus": 1.0})
    with pytest.raises(ValueError, match="n_across"):
        ribbon_surface(**r, n_across=1)
    with pytest.raises(ValueError, match=r"\.png"):
        render_ribbon(tmp_path / "picture.jpg", **r)
    with pytest.raises(ValueError, match="closed=True"):
        render_ribbon(tmp_path / "open.png", **r, closed=True)
    with pytest.raises(ValueError, match="titles"):
        render_many(tmp_path / "many.png", [r, r], ["only one"])
    with pytest.raises(ValueError, match="lacks x"):
        render_many(tmp_path / "many.png", [{k: v for k, v in r.items() if k != "x"}])


# --------------------------------------------------------------------------
# Pictures
# --------------------------------------------------------------------------


def test_render_helicoid(tmp_path):
    r = helicoid()
    S = r["x"][:, 0]
    out = render_ribbon(tmp_path / "helicoid.png", **r, scalars=np.sin(S) ** 2,
                        title="helicoid", window_size=(600, 450))
    image = assert_picture(out)
    assert image.shape[:2] == (450, 600)


def test_render_strip_constant_scalars(tmp_path):
    out = render_ribbon(tmp_path / "strip.png", **strip(), scalars=np.full(41, 3.0),
                        scalars_name="energy density (J/m^2)", window_size=(600, 450))
    assert_picture(out)


def test_render_strip_without_scalars(tmp_path):
    assert_picture(render_ribbon(tmp_path / "plain.png", **strip(), window_size=(500, 400)))


def test_render_closed_band(tmp_path):
    r = band()
    th = np.linspace(0.0, 2 * np.pi, 121)
    out = render_ribbon(tmp_path / "band.png", **r, scalars=np.cos(th), closed=True,
                        window_size=(600, 450))
    assert_picture(out)


def test_render_many_widths(tmp_path):
    widths = (0.4, 0.8, 1.2)
    ribbons = []
    for w in widths:
        r = helicoid(width=w)
        ribbons.append({**r, "scalars": w * np.cos(r["x"][:, 0])})
    out = render_many(tmp_path / "many.png", ribbons, [f"W = {w}" for w in widths],
                      panel_size=(400, 350), n_generatrices=12)
    image = assert_picture(out)
    assert image.shape[:2] == (350, 1200)
