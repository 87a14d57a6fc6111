"""The start of a fem-ribbon process: MPI's initialisation and the FEniCS imports, without
the waits and the imports a run does not need (`start()`, called by the command line first).

MPI.  Open MPI 4's MPI_Init in a singleton spends most of its time waiting, not computing: it
forks and execs an `orted` daemon and waits for it to report (support for MPI_Comm_spawn,
which fem_ribbon never calls), and it opens every MTL component, whose PSM / PSM2 libraries
calibrate a timer with a busy sleep at load time (for an Omni-Path / InfiniPath network a
single process never uses).  `start_mpi()` initialises MPI with two documented MCA parameters,
given as OMPI_MCA_* environment variables (Open MPI's FAQ: "How do I set the value of MCA
parameters?"), only for this process's MPI_Init:

- ess_singleton_isolated = 1: no daemon (no MPI_Comm_spawn in this process);
- pml = ob1: the point-to-point layer of the byte-transfer components (self, shared memory,
  TCP), so no MTL is loaded.  A singleton only talks to itself, through "self" either way.

Nothing is changed when a launcher started the process (mpirun, mpiexec, srun: their rank
variables are set), when MPI is already initialised, or for a parameter the user set
(OMPI_MCA_<name> in the environment wins).  Other MPI libraries ignore OMPI_MCA_*.

FEniCS.  ufl 2022.2 and ffcx 0.5 read their own version with pkg_resources, whose import
scans every installed distribution: a large share of `import dolfinx`.  `import_fenics()`
imports them with `pkg_resources.get_distribution(name).version` answered by
importlib.metadata, the same number from the same metadata, inside that import only; a later
`import pkg_resources` (setuptools, for a JIT compilation) gets the real module.
"""
import contextlib
import importlib.metadata
import os
import sys
import types

__all__ = ["SINGLETON_MCA", "LAUNCHER_VARIABLES", "launched", "start", "start_mpi",
           "import_fenics"]

SINGLETON_MCA = {"ess_singleton_isolated": "1", "pml": "ob1"}
# set for each rank by Open MPI's mpirun (OMPI_*, PMIX_*), MPICH/Hydra and Intel MPI (PMI_*),
# Slurm's srun with PMI or PMIx
LAUNCHER_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "OMPI_UNIVERSE_SIZE", "PMIX_RANK", "PMI_RANK",
                      "PMI_SIZE", "PMI_FD", "PMI_ID", "MPI_LOCALRANKID")


def launched(environ=None):
    """Whether a launcher (mpirun, mpiexec, srun) started this process."""
    environ = os.environ if environ is None else environ
    return any(name in environ for name in LAUNCHER_VARIABLES)


def start():
    """start_mpi() then import_fenics(): the command line's first call."""
    start_mpi()
    import_fenics()


def start_mpi():
    """Initialise MPI (import mpi4py.MPI), with SINGLETON_MCA when no launcher started the
    process; returns the MCA parameters it applied ({} when it applied none)."""
    if "mpi4py.MPI" in sys.modules or launched():
        from mpi4py import MPI  # noqa: F401 - initialised as it is (or already)
        return {}
    applied = {k: v for k, v in SINGLETON_MCA.items() if "OMPI_MCA_" + k not in os.environ}
    os.environ.update({"OMPI_MCA_" + k: v for k, v in applied.items()})
    try:
        from mpi4py import MPI  # noqa: F401 - MPI_Init reads the MCA parameters here
    finally:
        # for this MPI_Init only: child processes (a user's mpirun) see the user's environment
        for k in applied:
            os.environ.pop("OMPI_MCA_" + k, None)
    return applied


class _Version:
    """What ufl and ffcx read of a pkg_resources Distribution: its version."""

    def __init__(self, name):
        self.project_name = name
        self.version = importlib.metadata.version(name)


@contextlib.contextmanager
def _versions_from_metadata():
    """Inside, `import pkg_resources` gives a module whose get_distribution(name).version is
    importlib.metadata.version(name) (unless the real module is imported already)."""
    if "pkg_resources" in sys.modules:
        yield
        return
    stub = types.ModuleType("pkg_resources", "get_distribution(name).version only (fem_ribbon)")
    stub.get_distribution = _Version
    sys.modules["pkg_resources"] = stub
    try:
        yield
    finally:
        if sys.modules.get("pkg_resources") is stub:
            del sys.modules["pkg_resources"]


def import_fenics():
    """Import ufl and ffcx (dolfinx's form language and compiler) without pkg_resources; a
    no-op once they are imported.  A version importlib.metadata does not find is an error of
    the installation (pkg_resources would not find it either)."""
    if "ufl" in sys.modules and "ffcx" in sys.modules:
        return
    with _versions_from_metadata():
        import ffcx  # noqa: F401
        import ufl  # noqa: F401
