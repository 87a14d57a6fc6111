"""XDMF output (ParaView), one time value per converged load step."""
from .. import compat

__all__ = ["XDMFWriter"]


class XDMFWriter:
    """Writes the mesh once and every output field at each converged load step."""

    def __init__(self, path, fields):
        self.path = path
        self.fields = fields
        self.file = compat.XDMFFile(fields.fm.comm, str(path), "w")
        self.file.write_mesh(fields.fm.mesh)

    def write(self, t):
        """Append the current fields at pseudo-time t (the load fraction)."""
        self.fields.update()
        for f in self.fields.functions.values():
            self.file.write_function(f, t)

    def close(self):
        """Flush and close the file."""
        self.file.close()
