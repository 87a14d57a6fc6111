"""The load path as a table (CSV) and as plots of one observable against another (PNG)."""
import csv
import math

import numpy as np

__all__ = ["scalar_columns", "write_table", "plot_observables"]


def scalar_columns(rows):
    """Names of the keys whose value is a finite-or-not scalar in every row, in first-seen order."""
    names = []
    for row in rows:
        for k, v in row.items():
            if k not in names and isinstance(v, (int, float)) and not isinstance(v, bool):
                names.append(k)
    return [k for k in names if all(isinstance(r.get(k), (int, float)) for r in rows)]


def _cell(v):
    return "" if isinstance(v, float) and not math.isfinite(v) else repr(v)


def write_table(path, rows, labels=()):
    """One line per converged step, one column per scalar observable (and ramped scalar), and
    the columns `labels` (strings or booleans) first."""
    rows = [{k: (v[0] if isinstance(v, list) and len(v) == 1 else v) for k, v in r.items()}
            for r in rows]
    names = [k for k in labels if all(k in r for r in rows)] + scalar_columns(rows)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for r in rows:
            w.writerow([_cell(r[k]) for k in names])
    return names


def plot_observables(out, rows, pairs):
    """plot_<y>_vs_<x>.png for each [x, y]; returns (paths, errors) — a bad pair is reported."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [{k: (v[0] if isinstance(v, list) and len(v) == 1 else v) for k, v in r.items()}
            for r in rows]
    paths, errors = [], []
    for x, y in pairs:
        missing = [k for k in (x, y) if any(not isinstance(r.get(k), (int, float)) for r in rows)]
        if missing:
            errors.append(f"plot [{x}, {y}]: no scalar {', '.join(missing)} at every step")
            continue
        X = np.array([r[x] for r in rows], float)
        Y = np.array([r[y] for r in rows], float)
        fig, ax = plt.subplots(figsize=(5.0, 3.6), dpi=120)
        ax.plot(X, Y, "o-", ms=3)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"plot_{y}_vs_{x}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(str(path))
    return paths, errors
