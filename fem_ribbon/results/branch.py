"""A continuation's branches as files: branch.csv, branch.json and the bifurcation diagram PNG."""
import json

import numpy as np

from .plots import write_table
from .summary import finite_or_none

__all__ = ["branch_rows", "special_rows", "write_branches", "plot_diagram"]


def branch_rows(branches, parameter):
    """One dict per point of every branch; `parameter(t)` gives the ramps' values in the user's
    units as (scalar, {name: value})."""
    rows = []
    for br in branches:
        for pt in br.points:
            scalar, values = parameter(pt.t)
            row = dict(branch=br.number, point=pt.index, kind=pt.kind, t=pt.t,
                       parameter=scalar, **values)
            row.update(pt.observables)  # the point's own energy and stability below win
            row.update(energy=pt.energy, newton_iterations=pt.iterations, ds=pt.ds,
                       tangent_t=pt.tangent_t, negative=pt.negative, stable=pt.stable,
                       lowest_eigenvalues=pt.eigenvalues)
            rows.append(row)
    return rows


def special_rows(specials, parameter):
    """One dict per located fold or bifurcation."""
    rows = []
    for n, sp in enumerate(specials, 1):
        scalar, values = parameter(sp.t)
        row = dict(number=n, kind=sp.kind, branch=sp.branch, between=list(sp.between), t=sp.t,
                   t_error=sp.t_error, parameter=scalar, **values,
                   negative_before=sp.negative_before, negative_after=sp.negative_after,
                   located=sp.point is not None)
        if sp.point is not None:
            row.update(sp.point.observables)
            row.update(energy=sp.point.energy, lowest_eigenvalues=sp.point.eigenvalues)
        rows.append(row)
    return rows


def write_branches(out, rows, specials, meta):
    """branch.csv (the scalar columns of every point) and branch.json (everything)."""
    files = {"branch_csv": str(out / "branch.csv"), "branch_json": str(out / "branch.json")}
    write_table(files["branch_csv"], rows, labels=("kind", "stable"))
    clean, _ = finite_or_none(dict(meta, points=rows, specials=specials))
    with open(files["branch_json"], "w") as fh:
        json.dump(clean, fh, indent=2, allow_nan=False)
    return files


def _ordinate(row, name):
    v = row.get(name)
    if isinstance(v, (list, tuple)):
        v = v[0] if v else None
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else np.nan


def plot_diagram(path, rows, specials, ordinate="energy", xlabel="parameter"):
    """Ordinate against the parameter, per branch: stable solid, unstable dashed, folds (o) and
    bifurcations (x) marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.0, 4.2), dpi=120)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n in sorted({r["branch"] for r in rows}):
        pts = [r for r in rows if r["branch"] == n]
        X = np.array([r["parameter"] for r in pts], float)
        Y = np.array([_ordinate(r, ordinate) for r in pts])
        stable = np.array([r["stable"] for r in pts])
        colour = colours[(n - 1) % len(colours)]
        for i in range(len(pts) - 1):  # each segment drawn as its end points' stability
            style = "-" if stable[i] and stable[i + 1] else "--"
            ax.plot(X[i:i + 2], Y[i:i + 2], style, color=colour, lw=1.6,
                    label=f"branch {n}" if i == 0 else None)
        if len(pts) == 1:
            ax.plot(X, Y, "o", color=colour, label=f"branch {n}")
    for sp in specials:
        y = _ordinate(sp, ordinate)
        marker = "o" if sp["kind"] == "fold" else "x"
        ax.plot([sp["parameter"]], [y], marker, color="k", ms=7, mfc="none" if marker == "o" else None)
    ax.plot([], [], "k-", label="stable")
    ax.plot([], [], "k--", label="unstable")
    ax.plot([], [], "ko", mfc="none", label="fold")
    ax.plot([], [], "kx", label="bifurcation")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ordinate)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return str(path)
