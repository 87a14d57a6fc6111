"""summary.json: the run's figures, the resolved scene and the observables along the load path."""
import json
import math

import numpy as np

__all__ = ["write_summary", "finite_or_none"]


def finite_or_none(value):
    """Replace non-finite numbers by None (JSON has no NaN); returns (clean, had_non_finite)."""
    bad = []

    def clean(v, path):
        if isinstance(v, dict):
            return {k: clean(x, f"{path}.{k}") for k, x in v.items()}
        if isinstance(v, (list, tuple, np.ndarray)):
            return [clean(x, f"{path}[{i}]") for i, x in enumerate(v)]
        if isinstance(v, (np.floating, np.integer)):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            bad.append(path)
            return None
        return v

    return clean(value, ""), bad


def write_summary(path, summary):
    """Write summary.json; non-finite numbers become null and are listed under 'non_finite'."""
    clean, bad = finite_or_none(summary)
    if bad:
        clean["non_finite"] = bad
        clean["converged"] = False
    with open(path, "w") as fh:
        json.dump(clean, fh, indent=2, allow_nan=False)
    return clean
