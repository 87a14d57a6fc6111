"""XDMF output (ParaView), one time value per converged load step."""
from pathlib import Path

from .. import compat

__all__ = ["XDMFWriter"]


class XDMFWriter:
    """Writes the mesh and every output field at each converged load step.  The file is
    opened at the first write: a run with no converged state writes no results file."""

    def __init__(self, path, fields):
        self.path = path
        self.fields = fields
        self.file = None
        self.written = 0  # time values written

    def _open(self):
        self.file = compat.XDMFFile(self.fields.fm.comm, str(self.path), "w")
        # the solve's mesh is S/L in [0, 1]; the file carries S [m].  The function data refer
        # to this geometry, so it is scaled for the write alone and put back
        geometry = self.fields.fm.mesh.geometry.x
        saved = geometry.copy()
        try:
            geometry[:] *= self.fields.fm.scales.length
            self.file.write_mesh(self.fields.fm.mesh)
        finally:
            geometry[:] = saved

    def write(self, t):
        """Append the current fields at pseudo-time t (the load fraction)."""
        if self.file is None:
            self._open()
        self.fields.update()
        for f in self.fields.functions.values():
            self.file.write_function(f, t)
        self.written += 1

    def close(self):
        """Flush and close the file (if one was opened)."""
        if self.file is not None:
            self.file.close()
            self.file = None

    def discard_stale(self):
        """With nothing written, remove the file (and its .h5) an earlier run left at this path:
        it is not this run's answer.  Collective: rank 0 removes."""
        comm = self.fields.fm.comm
        if self.written == 0 and comm.rank == 0:
            for p in (Path(self.path), Path(self.path).with_suffix(".h5")):
                p.unlink(missing_ok=True)
        comm.barrier()
