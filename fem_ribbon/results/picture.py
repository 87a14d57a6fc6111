"""Pictures of a developable ribbon rebuilt from its centre-line (Dias & Audoly, eq:EmbedRibbon).

The surface is y(S, V) = x(S) + V q(S) with the generatrix direction
q = eta d3 + d1 (not normalised: V is the coordinate along q, as in the
paper) and V in [V_minus(S), V_plus(S)].  Inputs are plain numpy arrays
sampled at n stations along the arc length S; lengths are in the caller's
length unit and the scalars in whatever unit they carry (e.g. energy per
unit area).
"""

from __future__ import annotations

import contextlib
import pathlib
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pyvista

__all__ = ["ribbon_surface", "render_ribbon", "render_many"]

_SURFACE_COLOR = "lightsteelblue"
_GENERATRIX_COLOR = "#2b2b2b"
_EDGE_COLOR = "black"
_CENTRELINE_COLOR = "crimson"
_CMAP = "viridis"
# Relative tolerance on |x[-1] - x[0]| / centre-line length for closed=True;
# loose so that weakly imposed closure in a finite-element solution passes.
_CLOSURE_TOL = 1e-3
# Isometric view in the shape's principal axes (see _view_axes), turned towards the lab's
# +(1, 1, 1) and with z up where it can be.
_ISO_DIRECTION = np.array([1.0, 1.0, 1.0])
_ISO_UP = np.array([0.0, 0.0, 1.0])
# |cos| between the view and an up candidate above which that candidate is not used.
_UP_MAX_COS = 0.9
# Significant digits of the scalar bar's labels and of the constant-field note.
_LABEL_DIGITS = 5
# Scalars whose spread is at most this fraction of their largest |value| are drawn as one
# constant, with a note instead of a colour bar: a tenth of what labels of _LABEL_DIGITS
# digits can tell apart, so the bar would show equal labels and its colours only the
# solution's discretisation and solver noise (a uniform helix's density spreads by ~1e-8).
_CONSTANT_RTOL = 10.0 ** -(_LABEL_DIGITS + 1)
# Top of the scalar-bar strip, as a fraction of the panel height.
_BAR_TOP = 0.17
# Line width in pixels; super-sampling halves widths on screen, hence 3 for ~1.5 px.
_LINE_WIDTH = 3.0
_GEOMETRY_KEYS = ("x", "d1", "d3", "eta", "V_minus", "V_plus")
_OPTION_KEYS = ("scalars", "scalars_name", "n_generatrices", "closed", "n_across")


def _pyvista():
    """Import pyvista lazily so the numpy parts of the package work without it."""
    try:
        import pyvista
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            "pyvista is needed for ribbon pictures (pip install pyvista)"
        ) from err
    return pyvista


# --------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------


def _vectors(name: str, value: Any) -> np.ndarray:
    """Return `value` as a float (n, 3) array or raise ValueError naming it."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {arr.shape}")
    return arr


def _samples(name: str, value: Any, n: int) -> np.ndarray:
    """Return `value` as a float (n,) array, broadcasting a scalar."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a scalar or have shape (n,), got {arr.shape}")
    return arr


def _check_lengths(arrays: Mapping[str, np.ndarray]) -> int:
    """Return the common number of samples or raise ValueError naming every array."""
    lengths = {name: len(arr) for name, arr in arrays.items()}
    if len(set(lengths.values())) > 1:
        detail = ", ".join(f"{name} has {k}" for name, k in lengths.items())
        raise ValueError(f"mismatched lengths along S: {detail}")
    n = next(iter(lengths.values()))
    if n < 2:
        raise ValueError(f"need at least 2 samples along S, got {n}")
    return n


def _check_finite(arrays: Mapping[str, np.ndarray]) -> None:
    """Raise ValueError naming the first array holding NaN or infinity."""
    for name, arr in arrays.items():
        bad = ~np.isfinite(arr)
        if bad.any():
            first = int(np.argwhere(bad)[0][0])
            raise ValueError(f"{name} contains NaN or infinite values (first at sample {first})")


def _grid_samples(name: str, value: Any, n: int, n_across: int) -> np.ndarray:
    """Return `value` as (n,) (one value per S sample) or (n, n_across) (one per grid point)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 2:
        if arr.shape != (n, n_across):
            raise ValueError(f"{name} must have shape (n,) or (n, n_across) = ({n}, {n_across}), "
                             f"got {arr.shape}")
        return arr
    return _samples(name, arr, n)


def _validated(x, d1, d3, eta, V_minus, V_plus, scalars=None,
               n_across: int = 9) -> dict[str, np.ndarray]:
    """Check and convert the ribbon arrays; scalars are included when given."""
    arrays = {"x": _vectors("x", x), "d1": _vectors("d1", d1), "d3": _vectors("d3", d3)}
    n = len(arrays["x"])
    for name, value in (("eta", eta), ("V_minus", V_minus), ("V_plus", V_plus)):
        arrays[name] = _samples(name, value, n)
    if scalars is not None:
        arrays["scalars"] = _grid_samples("scalars", scalars, n, n_across)
    _check_lengths(arrays)
    _check_finite(arrays)
    inverted = arrays["V_minus"] > arrays["V_plus"]
    if inverted.any():
        first = int(np.argmax(inverted))
        raise ValueError(f"V_minus exceeds V_plus (first at sample {first})")
    return arrays


def _check_closed(x: np.ndarray) -> None:
    """Raise ValueError when closed=True but the last sample is not the first."""
    length = float(np.linalg.norm(np.diff(x, axis=0), axis=1).sum())
    gap = float(np.linalg.norm(x[-1] - x[0]))
    if gap > _CLOSURE_TOL * max(length, np.finfo(float).tiny):
        raise ValueError(
            f"closed=True needs x[-1] == x[0]; they are {gap:.3g} apart "
            f"(centre-line length {length:.3g})"
        )


def _n_across(value: Any) -> int:
    """Return the number of points across the ribbon, an integer >= 2."""
    if isinstance(value, bool) or int(value) != value or value < 2:
        raise ValueError(f"n_across must be an integer >= 2, got {value!r}")
    return int(value)


def _png_path(path) -> pathlib.Path:
    """Return `path` as a Path ending in .png inside an existing directory."""
    out = pathlib.Path(path)
    if out.suffix.lower() != ".png":
        raise ValueError(f"picture path must end in .png, got {out}")
    if not out.parent.is_dir():
        # VTK's writer would fail silently, so check here.
        raise FileNotFoundError(f"directory {out.parent} does not exist")
    return out


# --------------------------------------------------------------------------
# Geometry
# --------------------------------------------------------------------------


def _across_coordinates(V_minus: np.ndarray, V_plus: np.ndarray, n_across: int) -> np.ndarray:
    """Return V on an (n, n_across) grid, exactly V_minus and V_plus at the edges."""
    t = np.linspace(0.0, 1.0, n_across)
    # (1 - t) a + t b is exact at t = 0 and t = 1, unlike a + t (b - a).
    return (1.0 - t)[None, :] * V_minus[:, None] + t[None, :] * V_plus[:, None]


def _surface_from(arrays: Mapping[str, np.ndarray], n_across: int) -> "pyvista.StructuredGrid":
    """Build the structured grid y = x + V q from validated arrays."""
    pv = _pyvista()
    x = arrays["x"]
    q = arrays["eta"][:, None] * arrays["d3"] + arrays["d1"]
    V = _across_coordinates(arrays["V_minus"], arrays["V_plus"], n_across)
    points = x[:, None, :] + V[:, :, None] * q[:, None, :]
    grid = pv.StructuredGrid()
    # Row-major (n, n_across) flattening makes the across index the fastest,
    # which is VTK's point order for dimensions (n_across, n, 1).
    grid.points = points.reshape(-1, 3)
    grid.dimensions = (n_across, len(x), 1)
    grid.point_data["V"] = V.ravel()
    grid.point_data["sample"] = np.repeat(np.arange(len(x)), n_across)
    return grid


def ribbon_surface(x, d1, d3, eta, V_minus, V_plus, n_across: int = 9) -> "pyvista.StructuredGrid":
    """Return the ribbon surface y(S, V) = x(S) + V (eta d3 + d1)(S) as a structured grid.

    x, d1, d3 are (n, 3) arrays (x in length units, directors unit vectors);
    eta, V_minus, V_plus are (n,) arrays or scalars (V in length units because
    |q| is dimensionless).  Grid point (i, j) is across index i (V_minus to
    V_plus, n_across values) at sample j; point data holds "V" and "sample".
    """
    n_across = _n_across(n_across)
    arrays = _validated(x, d1, d3, eta, V_minus, V_plus)
    return _surface_from(arrays, n_across)


def _arc_length(x: np.ndarray) -> np.ndarray:
    """Cumulative centre-line length at each sample (length units)."""
    steps = np.linalg.norm(np.diff(x, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _generatrix_stations(x: np.ndarray, count: int, closed: bool) -> np.ndarray:
    """Sample indices of `count` generatrices spread evenly in arc length."""
    if count <= 0:
        return np.zeros(0, dtype=int)
    s = _arc_length(x)
    if s[-1] <= 0.0:  # degenerate centre-line: spread by index instead
        s = np.arange(len(x), dtype=float)
    if closed:
        # The last sample repeats the first: leave it out, and leave out the
        # target at the full length, which would be the same generatrix.
        candidates = s[:-1]
        targets = np.linspace(0.0, s[-1], count + 1)[:-1]
    else:
        candidates = s
        targets = np.linspace(0.0, s[-1], count)
    nearest = np.abs(candidates[:, None] - targets[None, :]).argmin(axis=0)
    return np.unique(nearest)


def _grid_rows(grid: "pyvista.StructuredGrid", n_across: int) -> np.ndarray:
    """Grid points as an (n, n_across, 3) array."""
    return np.asarray(grid.points).reshape(-1, n_across, 3)


def _generatrix_segments(rows: np.ndarray, stations: np.ndarray) -> np.ndarray:
    """Interleaved (V_minus point, V_plus point) pairs for line segments."""
    pairs = np.stack([rows[stations, 0], rows[stations, -1]], axis=1)
    return pairs.reshape(-1, 3)


def _boundary_polylines(rows: np.ndarray, closed: bool) -> list[np.ndarray]:
    """Edge curves of the ribbon: one loop for a strip, two curves for a band."""
    lower, upper = rows[:, 0], rows[:, -1]
    if closed:
        return [lower, upper]
    # Open strip: walk V_minus forwards, V_plus backwards, back to the start.
    return [np.concatenate([lower, upper[::-1], lower[:1]])]


# --------------------------------------------------------------------------
# Scene
# --------------------------------------------------------------------------


def _is_constant(values: np.ndarray) -> bool:
    """Whether `values` spread by at most _CONSTANT_RTOL of their largest |value|."""
    lo, hi = float(np.min(values)), float(np.max(values))
    return hi - lo <= _CONSTANT_RTOL * max(abs(lo), abs(hi))


def _colour_range(values: np.ndarray) -> tuple[float, float]:
    """Colour limits of `values`, widened when constant so the range is never empty."""
    lo, hi = float(np.min(values)), float(np.max(values))
    scale = max(abs(lo), abs(hi))
    if _is_constant(values):
        pad = 0.05 * scale if scale > 0.0 else 1.0
        return lo - pad, hi + pad
    return lo, hi


def _constant_label(name: str, value: float) -> str:
    """'energy density e constant: 0.35156 J/m' from a name with its unit in [] or ()."""
    label, unit = name.strip(), ""
    for opening, closing in ("[]", "()"):
        if label.endswith(closing) and opening in label:
            cut = label.rindex(opening)
            label, unit = label[:cut].strip(), label[cut + 1:-1].strip()
            break
    number = f"{value:.{_LABEL_DIGITS}g}"
    text = f"{label} constant: {number}" if label else f"constant: {number}"
    return f"{text} {unit}" if unit else text


def _prepare(spec: Mapping[str, Any]) -> dict[str, Any]:
    """Validate one ribbon description and build its meshes (no rendering)."""
    n_across = _n_across(spec.get("n_across", 9))
    closed = bool(spec.get("closed", False))
    arrays = _validated(*(spec[k] for k in _GEOMETRY_KEYS), scalars=spec.get("scalars"),
                        n_across=n_across)
    if closed:
        _check_closed(arrays["x"])
    grid = _surface_from(arrays, n_across)
    rows = _grid_rows(grid, n_across)
    stations = _generatrix_stations(arrays["x"], int(spec.get("n_generatrices", 24)), closed)
    name = str(spec.get("scalars_name", "energy density"))
    if "scalars" in arrays:
        # An empty name is legal for the bar but not as a VTK array name.
        # one value per S sample is repeated across; an (n, n_across) array is already one
        # per grid point, in the grid's row-major order (see _surface_from)
        values = arrays["scalars"]
        grid.point_data[name or "scalars"] = (values.ravel() if values.ndim == 2
                                              else np.repeat(values, n_across))
    return {
        "grid": grid, "x": arrays["x"], "name": name, "scalars": arrays.get("scalars"),
        "segments": _generatrix_segments(rows, stations),
        "edges": _boundary_polylines(rows, closed),
    }


def _theme(pv):
    """A document theme: white background, black text, viridis."""
    theme = pv.themes.DocumentTheme()
    theme.font.color = "black"
    return theme


def _font_scale(panel_size: Sequence[int]) -> float:
    """Font scale so text keeps its proportion at any panel size."""
    return min(panel_size[0] / 1200.0, panel_size[1] / 900.0)


def _bar_args(panel_size: Sequence[int]) -> dict[str, Any]:
    """Scalar-bar options: horizontal along the bottom, below _BAR_TOP."""
    scale = _font_scale(panel_size)
    return {
        "title": "", "vertical": False, "position_x": 0.2, "position_y": 0.015,
        "width": 0.6, "height": 0.105, "n_labels": 5, "fmt": f"%.{_LABEL_DIGITS}g",
        "label_font_size": max(14, int(28 * scale)), "color": "black", "unique_bar": True,
    }


def _nice_ticks(lo: float, hi: float, target: int = 5) -> np.ndarray:
    """About `target` round tick values inside [lo, hi], exactly 0 when 0 is in range."""
    raw = (hi - lo) / target
    power = 10.0 ** np.floor(np.log10(raw))
    step = power * next(m for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * power >= raw)
    # Ticks are integer multiples of step, so none is a rounding residue like 8e-05.
    k = np.arange(np.ceil(lo / step - 1e-9), np.floor(hi / step + 1e-9) + 1)
    return k * step + 0.0  # + 0.0 turns -0.0 into 0.0, which prints as "0"


def _custom_labels(bar, clim: tuple[float, float]) -> None:
    """Put the scalar bar's labels at round values instead of VTK's even split."""
    from vtkmodules.vtkCommonCore import vtkDoubleArray

    ticks = vtkDoubleArray()
    for value in _nice_ticks(*clim):
        ticks.InsertNextValue(float(value))
    bar.SetCustomLabels(ticks)
    bar.SetUseCustomLabels(True)


def _add_scalar_bar(plotter, mapper, name: str, clim, panel_size: Sequence[int]) -> None:
    """Scalar bar with round labels below it and the name centred above it."""
    bar = plotter.add_scalar_bar(mapper=mapper, **_bar_args(panel_size))
    # VTK would stack the title and labels on the same side and overlap them,
    # so the labels go below the bar and the name is a separate text above.
    bar.SetTextPositionToPrecedeScalarBar()
    _custom_labels(bar, clim)
    if not name:
        return
    size = max(8, int(18 * _font_scale(panel_size)))
    text = plotter.add_text(name, position=(0.5, 0.125), viewport=True,
                            font_size=size, color="black")
    text.GetTextProperty().SetJustificationToCentered()


def _add_constant_note(plotter, name: str, value: float, panel_size: Sequence[int]) -> None:
    """In place of a scalar bar: the text saying the field is constant, and its value."""
    size = max(8, int(18 * _font_scale(panel_size)))
    text = plotter.add_text(_constant_label(name, value), position=(0.5, 0.06), viewport=True,
                            font_size=size, color="black")
    text.GetTextProperty().SetJustificationToCentered()


def _draw_surface(plotter, scene, clim, panel_size, constant=None) -> None:
    """Add the coloured (or plain) surface, pushed back so lines on it stay visible.

    `constant` (a number) draws the surface plain with a note of that value instead of a
    colour bar, whose labels would all read the same and whose colours would show noise.
    """
    # Strong ambient light keeps the shaded colours close to the scalar bar's.
    look = {"smooth_shading": True, "ambient": 0.45, "diffuse": 0.6, "specular": 0.05}
    if scene["scalars"] is None or constant is not None:
        actor = plotter.add_mesh(scene["grid"], color=_SURFACE_COLOR, **look)
        if constant is not None:
            _add_constant_note(plotter, scene["name"], constant, panel_size)
    else:
        actor = plotter.add_mesh(
            scene["grid"], scalars=scene["name"] or "scalars", cmap=_CMAP, clim=clim,
            show_scalar_bar=False, **look,
        )
        _add_scalar_bar(plotter, actor.mapper, scene["name"], clim, panel_size)
    actor.mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(1.0, 2.0)


def _draw_lines(plotter, pv, scene, panel_size) -> None:
    """Add generatrices, edges and the centre-line tube."""
    # Thinner lines in small panels, within limits that keep them visible.
    width = _LINE_WIDTH * float(np.clip(_font_scale(panel_size), 0.6, 2.0))
    if len(scene["segments"]):
        segments = pv.line_segments_from_points(scene["segments"])
        plotter.add_mesh(segments, color=_GENERATRIX_COLOR, line_width=width)
    for curve in scene["edges"]:
        plotter.add_mesh(pv.lines_from_points(curve), color=_EDGE_COLOR, line_width=1.5 * width)
    bounds = np.asarray(scene["grid"].bounds).reshape(3, 2)
    radius = 0.004 * float(np.linalg.norm(bounds[:, 1] - bounds[:, 0])) or 1e-3
    centre = pv.lines_from_points(scene["x"]).tube(radius=radius, n_sides=12)
    plotter.add_mesh(centre, color=_CENTRELINE_COLOR, smooth_shading=True)


def _draw_panel(plotter, pv, scene, clim, title, panel_size, constant=None) -> None:
    """Draw one ribbon and its title into the active renderer."""
    _draw_surface(plotter, scene, clim, panel_size, constant)
    _draw_lines(plotter, pv, scene, panel_size)
    if title:
        size = max(8, int(20 * _font_scale(panel_size)))
        plotter.add_text(str(title), position="upper_edge", font_size=size, color="black")


def _principal_axes(points: np.ndarray) -> np.ndarray:
    """Rows: the unit principal axes of a point cloud (largest extent first)."""
    centred = points - points.mean(axis=0)
    # the axes are Vt (3 x 3) alone: full_matrices=False spares the n x n U of the points
    return np.linalg.svd(centred, full_matrices=False)[2]


def _view_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit right, up and towards-camera vectors of an isometric view of `points`.

    The camera looks along the diagonal of the points' principal axes, so no view runs down
    a symmetry axis of the shape (a lab-fixed direction can: a helix whose axis is near it
    looks like a flat arc).  Each axis's sign is the one towards the lab's (1, 1, 1), so a
    shape aligned with the lab axes keeps the usual isometric view; up is the lab's z made
    orthogonal to the view, or the shape's middle axis when z is nearly along the view.
    """
    axes = _principal_axes(np.asarray(points, dtype=float).reshape(-1, 3))
    towards = _ISO_DIRECTION / np.linalg.norm(_ISO_DIRECTION)
    signs = np.where(axes @ towards < 0.0, -1.0, 1.0)
    back = (signs[:, None] * axes).sum(axis=0)
    back /= np.linalg.norm(back)
    candidate = next(c for c in (_ISO_UP, axes[1], axes[0]) if abs(c @ back) < _UP_MAX_COS)
    up = candidate - (candidate @ back) * back
    up /= np.linalg.norm(up)
    return np.cross(up, back), up, back


def _fit_camera(plotter, points: np.ndarray, frame, aspect: float) -> None:
    """Parallel isometric camera (see _view_axes) placing `points` inside the panel `frame`.

    frame = ((x0, x1), (y0, y1)) in fractions of the panel; aspect = width / height.
    Fitting the projected points, not a bounding sphere, keeps long ribbons large.
    """
    right, up, back = _view_axes(points)
    a, b, c = points @ right, points @ up, points @ back
    (x0, x1), (y0, y1) = frame
    scale = max(np.ptp(b) / (2.0 * (y1 - y0)), np.ptp(a) / (2.0 * aspect * (x1 - x0)))
    scale = scale if scale > 0.0 else 1.0
    # Shift the focal point so the points' middle lands at the frame's middle.
    a_f = 0.5 * (a.min() + a.max()) - scale * aspect * (x0 + x1 - 1.0)
    b_f = 0.5 * (b.min() + b.max()) - scale * (y0 + y1 - 1.0)
    focal = a_f * right + b_f * up + 0.5 * (c.min() + c.max()) * back
    distance = np.ptp(c) + 4.0 * scale * max(aspect, 1.0) + 1.0
    plotter.camera_position = [tuple(focal + distance * back), tuple(focal), tuple(up)]
    plotter.enable_parallel_projection()
    plotter.camera.parallel_scale = scale
    plotter.renderer.reset_camera_clipping_range()


def _frame(scenes, titles) -> tuple[tuple[float, float], tuple[float, float]]:
    """Panel fraction left for the ribbon once the title and scalar bar are placed."""
    bottom = _BAR_TOP + 0.03 if any(s["scalars"] is not None for s in scenes) else 0.05
    top = 0.88 if any(titles) else 0.95
    return (0.05, 0.95), (bottom, top)


def _scene_points(scene: Mapping[str, Any]) -> np.ndarray:
    """Every point the camera must keep in view."""
    return np.vstack([np.asarray(scene["grid"].points), scene["x"]])


@contextlib.contextmanager
def _lines_over_surfaces():
    """Switch VTK's global coincident-topology mode to polygon offset, then restore it."""
    from vtkmodules.vtkRenderingCore import vtkMapper

    previous = vtkMapper.GetResolveCoincidentTopology()
    # Generatrices and edges lie exactly on the surface; without an offset
    # the depth test hides them at random (z-fighting).
    vtkMapper.SetResolveCoincidentTopologyToPolygonOffset()
    try:
        yield
    finally:
        vtkMapper.SetResolveCoincidentTopology(previous)


def _save(plotter, out: pathlib.Path) -> pathlib.Path:
    """Render the window to `out` and check the file was written."""
    plotter.screenshot(str(out), return_img=False)
    if not out.is_file() or out.stat().st_size == 0:
        raise RuntimeError(f"rendering did not write {out}")
    return out


# --------------------------------------------------------------------------
# Public rendering API
# --------------------------------------------------------------------------


def render_ribbon(
    path, x, d1, d3, eta, V_minus, V_plus, scalars=None, scalars_name: str = "energy density",
    n_generatrices: int = 24, title: str | None = None, window_size=(1200, 900),
    closed: bool = False, n_across: int = 9,
) -> pathlib.Path:
    """Render one ribbon off screen to the PNG file `path` and return its path.

    Arrays as in `ribbon_surface`; `scalars` is an optional (n,) array, one value
    per S sample (e.g. energy per unit length), or an (n, n_across) array, one value per
    surface point from V_minus to V_plus (e.g. energy per unit area), shown with a
    scalar bar titled `scalars_name` (a constant field gets a note of its value instead,
    e.g. "energy density constant: 0.35 J/m" for the name "energy density [J/m]").
    `closed=True` means x[-1] == x[0]; the repeated sample then gets no second
    generatrix.  window_size is in pixels.
    """
    spec = {
        "x": x, "d1": d1, "d3": d3, "eta": eta, "V_minus": V_minus, "V_plus": V_plus,
        "scalars": scalars, "scalars_name": scalars_name, "n_generatrices": n_generatrices,
        "closed": closed, "n_across": n_across,
    }
    return render_many(path, [spec], [title], panel_size=window_size)


def _check_specs(ribbons: Sequence[Mapping[str, Any]]) -> None:
    """Raise ValueError for a ribbon dict with missing or unknown keys."""
    for i, spec in enumerate(ribbons):
        missing = [k for k in _GEOMETRY_KEYS if k not in spec]
        unknown = sorted(set(spec) - set(_GEOMETRY_KEYS) - set(_OPTION_KEYS))
        if missing:
            raise ValueError(f"ribbons[{i}] lacks {', '.join(missing)}")
        if unknown:
            raise ValueError(f"ribbons[{i}] has unknown keys {', '.join(unknown)}")


def _colour_groups(scenes, shared: bool) -> list[np.ndarray | None]:
    """The scalars each panel's colours are scaled to: its own, or, if `shared`, those of
    every panel with the same scalar name."""
    if not shared:
        return [s["scalars"] for s in scenes]
    merged: dict[str, list[np.ndarray]] = {}
    for s in scenes:
        if s["scalars"] is not None:
            merged.setdefault(s["name"], []).append(np.ravel(s["scalars"]))
    groups = {name: np.concatenate(parts) for name, parts in merged.items()}
    return [None if s["scalars"] is None else groups[s["name"]] for s in scenes]


def _colour_ranges(scenes, shared: bool) -> list[tuple[float, float] | None]:
    """Colour limits per panel; panels sharing a scalar name share limits if `shared`."""
    return [None if g is None else _colour_range(g) for g in _colour_groups(scenes, shared)]


def _constants(scenes, shared: bool) -> list[float | None]:
    """Per panel, the value of a constant colour field (see _is_constant), else None."""
    return [None if g is None or not _is_constant(g) else float(np.mean(g))
            for g in _colour_groups(scenes, shared)]


def render_many(
    path, ribbons: Sequence[Mapping[str, Any]], titles: Sequence[str | None] | None = None,
    panel_size=(800, 700), shared_clim: bool = True, same_scale: bool = True,
    **defaults: Any,
) -> pathlib.Path:
    """Render a row of ribbons, one panel each, to the PNG file `path`.

    Each dict takes the keyword arguments of `render_ribbon` (x, d1, d3, eta,
    V_minus, V_plus required; scalars, scalars_name, n_generatrices, closed,
    n_across optional); `defaults` supplies those options for every panel.
    `shared_clim` gives panels with the same scalar name one colour range;
    `same_scale` gives every panel the same camera so sizes compare.
    panel_size is (width, height) of one panel in pixels.
    """
    out = _png_path(path)
    unknown = sorted(set(defaults) - set(_OPTION_KEYS))
    if unknown:
        raise TypeError(f"render_many got unexpected keyword arguments {', '.join(unknown)}")
    specs = [{**defaults, **spec} for spec in ribbons]
    if not specs:
        raise ValueError("ribbons is empty")
    _check_specs(specs)
    titles = [None] * len(specs) if titles is None else list(titles)
    if len(titles) != len(specs):
        raise ValueError(f"mismatched lengths: {len(titles)} titles for {len(specs)} ribbons")
    # Validate and build everything before opening a render window.
    scenes = [_prepare(spec) for spec in specs]
    return _render_scenes(out, scenes, titles, panel_size, shared_clim, same_scale)


def _render_scenes(out, scenes, titles, panel_size, shared_clim, same_scale) -> pathlib.Path:
    """Draw prepared scenes side by side and save the picture."""
    pv = _pyvista()
    width, height = int(panel_size[0]), int(panel_size[1])
    frame = _frame(scenes, titles)
    shared_points = np.vstack([_scene_points(s) for s in scenes])
    plotter = pv.Plotter(
        shape=(1, len(scenes)), off_screen=True, theme=_theme(pv),
        window_size=(width * len(scenes), height), border=False,
    )
    try:
        with _lines_over_surfaces():
            for k, (scene, clim, constant, title) in enumerate(zip(
                scenes, _colour_ranges(scenes, shared_clim), _constants(scenes, shared_clim),
                titles,
            )):
                plotter.subplot(0, k)
                _draw_panel(plotter, pv, scene, clim, title, (width, height), constant)
                points = shared_points if same_scale else _scene_points(scene)
                _fit_camera(plotter, points, frame, width / height)
            # Super-sampling: FXAA/MSAA are not supported by the off-screen EGL/OSMesa builds.
            plotter.enable_anti_aliasing("ssaa", all_renderers=True)
            return _save(plotter, out)
    finally:
        plotter.close()
