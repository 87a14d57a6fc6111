"""The picture child (fem_ribbon.results.render_process): started ahead and warmed up, it
answers the first request with the picture; the view's principal axes are the covariance's
eigenvectors."""
import numpy as np

from fem_ribbon.results import picture, render_process


def _strip(n=41):
    S = np.linspace(0.0, 1.0, n)
    x = np.stack([S, 0.0 * S, 0.2 * np.sin(np.pi * S)], axis=1)
    return dict(x=x, d1=np.tile([0.0, 1.0, 0.0], (n, 1)), d3=np.tile([1.0, 0.0, 0.0], (n, 1)),
                eta=0.0 * S, V_minus=-0.05 + 0.0 * S, V_plus=0.05 + 0.0 * S, scalars=S)


def test_a_renderer_started_ahead_answers_the_first_request(tmp_path):
    render_process.close_renderer()
    render_process.start_renderer()
    try:
        path = tmp_path / "strip.png"
        render_process.render_ribbon_in_subprocess(
            path, {"scalars_name": "S [m]", "title": "strip"}, **_strip())
        png = path.read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000
        assert render_process.finish_pictures() == []
    finally:
        render_process.close_renderer()


def test_principal_axes_are_the_covariance_eigenvectors():
    rng = np.random.default_rng(1)
    points = rng.standard_normal((500, 3)) * [3.0, 2.0, 0.5] @ np.linalg.qr(
        rng.standard_normal((3, 3)))[0]
    axes = picture._principal_axes(points)
    centred = points - points.mean(axis=0)
    values, vectors = np.linalg.eigh(centred.T @ centred)
    expected = vectors[:, ::-1].T  # largest extent first
    for a, e in zip(axes, expected):
        assert abs(abs(a @ e) - 1.0) < 1e3 * np.finfo(float).eps
