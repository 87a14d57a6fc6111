"""XDMF output (ParaView), one time value per converged load step."""
from .. import compat

__all__ = ["XDMFWriter"]


class XDMFWriter:
    """Writes the mesh once and every output field at each converged load step."""

    def __init__(self, path, fields):
        self.path = path
        self.fields = fields
        self.file = compat.XDMFFile(fields.fm.comm, str(path), "w")
        # the solve's mesh is S/L in [0, 1]; the file carries S [m].  The function data refer
        # to this geometry, so it is scaled for the write alone and put back
        geometry = fields.fm.mesh.geometry.x
        saved = geometry.copy()
        try:
            geometry[:] *= fields.fm.scales.length
            self.file.write_mesh(fields.fm.mesh)
        finally:
            geometry[:] = saved

    def write(self, t):
        """Append the current fields at pseudo-time t (the load fraction)."""
        self.fields.update()
        for f in self.fields.functions.values():
            self.file.write_function(f, t)

    def close(self):
        """Flush and close the file."""
        self.file.close()
