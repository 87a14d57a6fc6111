"""Render pictures in a separate process.

VTK's wheel and Debian's dolfinx/PETSc stack load different C++ runtimes; in one process the
scalar bar's std::regex aborts.  A child process that never imports dolfinx avoids that.
Usage (internal): python -m fem_ribbon.results.render_process ARRAYS.npz OUT.png
"""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["render_ribbon_in_subprocess"]

_ARRAYS = ("x", "d1", "d3", "eta", "V_minus", "V_plus", "scalars")


def render_ribbon_in_subprocess(path, options=None, **arrays):
    """render_ribbon(path, **arrays, **options) in a fresh interpreter; raises on failure."""
    with tempfile.TemporaryDirectory() as tmp:
        npz = Path(tmp) / "ribbon.npz"
        np.savez(npz, **{k: np.asarray(v) for k, v in arrays.items()})
        (Path(tmp) / "options.json").write_text(json.dumps(options or {}))
        r = subprocess.run([sys.executable, "-m", "fem_ribbon.results.render_process", str(npz),
                            str(path)], capture_output=True, text=True, timeout=300)
        if r.returncode != 0:
            raise RuntimeError(f"picture rendering failed ({r.returncode}): {r.stderr[-2000:]}")
    return Path(path)


def _main(npz, png):
    from .picture import render_ribbon
    data = np.load(npz)
    options = json.loads((Path(npz).parent / "options.json").read_text())
    render_ribbon(png, **{k: data[k] for k in data.files}, **options)


if __name__ == "__main__":
    _main(sys.argv[1], sys.argv[2])
