"""Everything that depends on the dolfinx/petsc4py version, in one place, by feature detection.

Written for dolfinx 0.5.2 (Debian 12); each helper falls back to the newer spelling when the
old one is missing, so the rest of the package never checks a version.
"""
import contextlib
import functools
import importlib.machinery
import importlib.util
import inspect
import logging
import math
import threading
from pathlib import Path

import numpy as np
import ufl
from mpi4py import MPI

import dolfinx
import dolfinx.fem
import dolfinx.jit
import ffcx.codegeneration.jit
import dolfinx.fem.petsc
import dolfinx.geometry
import dolfinx.io
import dolfinx.mesh

__all__ = [
    "interval_mesh_3d", "collapse", "locate_dofs_at", "interpolation_points", "quiet_jit_logs",
    "assemble_vector", "assemble_matrix", "apply_lifting", "set_bc", "create_vector",
    "create_matrix", "XDMFFile", "eval_at_points", "eval_many_at_points", "bounding_box_tree",
    "ufl_cell",
    "dolfinx_version", "is_discontinuous", "JIT_COMPILE_ARGS", "configure_jit", "jit_options",
    "jit_guard", "form", "expression", "function_space", "vector_function_space",
    "coordinate_element", "settle_coordinate_element", "load_cached_modules_by_name",
]

dolfinx_version = dolfinx.__version__

assemble_vector = dolfinx.fem.petsc.assemble_vector
assemble_matrix = dolfinx.fem.petsc.assemble_matrix
apply_lifting = dolfinx.fem.petsc.apply_lifting
set_bc = dolfinx.fem.petsc.set_bc
create_vector = dolfinx.fem.petsc.create_vector
create_matrix = dolfinx.fem.petsc.create_matrix
XDMFFile = dolfinx.io.XDMFFile


def quiet_jit_logs():
    """Silence the INFO lines that ffcx/cffi print for every JIT compilation (idempotent).

    Done when this module is imported, so every entry point (the CLI, demos, benchmarks,
    library use) is quiet; calling it again is harmless.
    """
    for name in ("ffcx", "UFL", "FFCX", "distutils", "setuptools"):
        logging.getLogger(name).setLevel(logging.WARNING)
    # ffcx compiles with cffi's verbose=True and captures stdout, which is where the old
    # print-based distutils.log wrote.  setuptools' distutils (>= 60) logs on the root logger
    # instead, sets its level to INFO for the build, and ffcx's logging.basicConfig() handler
    # prints it to stderr: "INFO:root:running build_ext", the gcc command lines.  A level
    # cannot stop them (distutils resets it), so a filter on the root logger drops them (it
    # sees every record logged on root directly, which is how distutils logs)
    root = logging.getLogger()
    if not any(isinstance(f, _BuildLogFilter) for f in root.filters):
        root.addFilter(_BuildLogFilter())


class _BuildLogFilter(logging.Filter):
    """Drops the sub-WARNING records of distutils/setuptools (the JIT's gcc lines)."""

    def filter(self, record):
        path = record.pathname.replace("\\", "/")
        return record.levelno >= logging.WARNING or not ("distutils" in path or "setuptools" in path)


quiet_jit_logs()

# C compiler flags of the JIT.  The kernels are straight-line code; gcc's -O2 over -O1 is
# mostly time spent compiling the large Jacobian kernel, for no gain in its assembly time
# (benchmarks/cold_start.py measures both), while -O0 makes assembly slower.
JIT_COMPILE_ARGS = ["-O1", "-g0"]


def _jit_defaults():
    """dolfinx's table of default JIT options {name: (value, doc)} (renamed after 0.5)."""
    for name in ("DOLFINX_DEFAULT_JIT_PARAMETERS", "DOLFINX_DEFAULT_JIT_OPTIONS"):
        table = getattr(dolfinx.jit, name, None)
        if table is not None:
            return table
    return None  # pragma: no cover - a dolfinx without the table: its own defaults apply


def configure_jit():
    """Make JIT_COMPILE_ARGS dolfinx's default compiler flags (idempotent).

    Set as the defaults, not passed per form, so that every form of the process (the
    package's, the tests', the user's) compiles with the same flags into the same cache
    entry (the flags are part of a module's name), and the user's dolfinx_jit_parameters.json,
    which takes priority over the defaults, still overrides them.
    """
    table = _jit_defaults()
    if table is not None and "cffi_extra_compile_args" in table:
        _, doc = table["cffi_extra_compile_args"]
        table["cffi_extra_compile_args"] = (list(JIT_COMPILE_ARGS), doc)


configure_jit()


def _by_name(get_cached_module):
    """ffcx's get_cached_module, loading the module of a finished compilation by its file name.

    ffcx 0.5 finds a cached module with a fresh importlib FileFinder on the cache directory,
    which lists the whole directory for every form, expression and element: on a cache that
    holds thousands of modules most of a warm run's JIT time.  A finished compilation has its
    marker (<name>.c.cached, written by ffcx after the module) and its extension module
    <name><suffix>, the first of importlib's EXTENSION_SUFFIXES the finder would take; that
    file is loaded as the finder would load it, without a lock.  Otherwise (no marker yet:
    compile, or wait for another process that compiles) the lookup takes jit_guard's lock,
    looks again (the other process may have finished meanwhile), and leaves the rest to
    ffcx's own code.
    """
    @functools.wraps(get_cached_module)
    def lookup(module_name, object_names, cache_dir, timeout):
        found = _load_ready(Path(cache_dir), module_name, object_names)
        lock = getattr(_guards, "lock", None)
        if found is None and lock is not None:  # compile, or wait for who compiles: locked
            lock.acquire()
            found = _load_ready(Path(cache_dir), module_name, object_names)
        return found or get_cached_module(module_name, object_names, cache_dir, timeout)
    lookup.ffcx_lookup = get_cached_module
    return lookup


def _load_ready(cache, module_name, object_names):
    """(objects, module) of a finished compilation in the cache, or None."""
    if not cache.joinpath(module_name + ".c.cached").is_file():
        return None
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = cache / (module_name + suffix)
        if path.is_file():
            loader = importlib.machinery.ExtensionFileLoader(module_name, str(path))
            spec = importlib.util.spec_from_file_location(module_name, path, loader=loader)
            module = importlib.util.module_from_spec(spec)
            loader.exec_module(module)
            return [getattr(module.lib, name) for name in object_names], module
    return None


def load_cached_modules_by_name():
    """Make ffcx load cached JIT modules by file name (_by_name; idempotent).  Only for an ffcx
    whose get_cached_module has 0.5's arguments; another one keeps its own lookup."""
    jit = ffcx.codegeneration.jit
    current = getattr(jit, "get_cached_module", None)
    if current is None or hasattr(current, "ffcx_lookup"):
        return
    if list(inspect.signature(current).parameters) != ["module_name", "object_names",
                                                       "cache_dir", "timeout"]:
        return  # pragma: no cover - another ffcx
    jit.get_cached_module = _by_name(current)


load_cached_modules_by_name()


def jit_options():
    """The JIT options every compilation uses now (defaults < user < local files)."""
    get = getattr(dolfinx.jit, "get_parameters", None) or getattr(dolfinx.jit, "get_options")
    return get()


try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock (dolfinx's timeout only)
    fcntl = None


class _CacheLock:
    """The exclusive lock on the JIT cache directory, taken on first need, held until release."""

    def __init__(self):
        self.file = None

    def acquire(self):
        if self.file is None:
            cache = Path(jit_options()["cache_dir"])
            cache.mkdir(parents=True, exist_ok=True)
            self.file = open(cache / "fem_ribbon-jit.lock", "a")
            fcntl.flock(self.file, fcntl.LOCK_EX)

    def release(self):
        if self.file is not None:
            fcntl.flock(self.file, fcntl.LOCK_UN)
            self.file.close()
            self.file = None


_guards = threading.local()  # the _CacheLock of the jit_guard this thread is in, if any


@contextlib.contextmanager
def jit_guard(comm):
    """Hold an exclusive lock on the JIT cache while rank 0 of `comm` compiles.

    A process that finds a module another one is compiling waits for it with dolfinx's
    timeout (10 s) and then fails: two processes on an empty cache (a sweep's ranks, each on
    its own communicator, or two runs at once) compiling the same large form.  Under the lock
    the second waits for the first without a timeout, then loads its module.  The lock is
    taken by the cache lookup (_by_name) when a module is not ready in the cache, and then
    held to the end of the guarded call: loading a finished module needs no lock, so a warm
    run never waits for another process's compilation.  Only rank 0 of `comm` locks: dolfinx
    itself compiles on rank 0 alone while the others wait for it in a collective, and they
    must not block on the lock meanwhile.  The lock is released when its holder exits,
    however it exits.
    """
    if fcntl is None or comm.rank != 0:
        yield
        return
    outer = getattr(_guards, "lock", None)
    _guards.lock = lock = outer or _CacheLock()
    try:
        yield
    finally:
        _guards.lock = outer
        if outer is None:
            lock.release()


def coordinate_element(cell, degree=1):
    """The vector Lagrange coordinate element of a mesh, with ffcx's equispaced variant fixed.

    ffcx 0.5 sets the variant itself, in place, on the ufl.Mesh of the first form it analyses
    (ffcx/analysis.py, _analyze_form), when the mesh's element has none.  The element is part
    of the mesh's signature data, hence of every form's and expression's signature, the name of
    its cached module: a form whose name is computed before the first compilation of a process
    and one computed after it name different modules.  Which forms come before depends on which
    ones the cache already holds, so a warm run named some forms differently from the cold run
    that filled the cache and compiled them again (issue #11).  With the variant given from the
    start, ffcx leaves the mesh alone and every name is the same in every run.
    """
    sub = ufl.FiniteElement("Lagrange", cell, degree, variant="equispaced")
    return ufl.VectorElement(sub, dim=cell.geometric_dimension())


def settle_coordinate_element(domain):
    """Make the change ffcx 0.5 makes to a ufl.Mesh's coordinate element now (idempotent).

    For meshes not made by interval_mesh_3d (dolfinx.mesh.create_*): form() and expression()
    call it before compiling, so their names do not depend on what the process compiled
    before (see coordinate_element).  A no-op on meshes whose element has a variant, and on
    elements without ufl's variant (newer versions, basix elements).
    """
    element = domain.ufl_coordinate_element()
    sub = getattr(element, "_sub_element", None)
    if sub is None or getattr(sub, "_variant", "") is not None:
        return
    domain._ufl_coordinate_element = ufl.VectorElement(ufl.FiniteElement(
        sub.family(), sub.cell(), sub.degree(), sub.quadrature_scheme(), variant="equispaced"))


def _settle_domains(ufl_object):
    """settle_coordinate_element on every mesh a UFL form or expression lives on."""
    domains = ufl_object.ufl_domains() if isinstance(ufl_object, ufl.Form) \
        else ufl.domain.extract_domains(ufl_object)
    for domain in domains:
        if isinstance(domain, ufl.Mesh):
            settle_coordinate_element(domain)


def _comm_of(ufl_object):
    """The communicator of the dolfinx mesh a UFL form or expression lives on."""
    domain = ufl.domain.extract_unique_domain(ufl_object) if not isinstance(ufl_object, ufl.Form) \
        else ufl_object.ufl_domain()
    return domain.ufl_cargo().comm


def form(ufl_form):
    """dolfinx.fem.form of one UFL form, compiled under jit_guard."""
    _settle_domains(ufl_form)
    with jit_guard(_comm_of(ufl_form)):
        return dolfinx.fem.form(ufl_form)


def expression(ufl_expression, points):
    """dolfinx.fem.Expression at reference points, compiled under jit_guard."""
    _settle_domains(ufl_expression)
    with jit_guard(_comm_of(ufl_expression)):
        return dolfinx.fem.Expression(ufl_expression, points)


def function_space(mesh, element):
    """dolfinx.fem.FunctionSpace (its element compiled under jit_guard)."""
    with jit_guard(mesh.comm):
        return dolfinx.fem.FunctionSpace(mesh, element)


def vector_function_space(mesh, element, dim):
    """dolfinx.fem.VectorFunctionSpace of `dim` components, compiled under jit_guard."""
    with jit_guard(mesh.comm):
        return dolfinx.fem.VectorFunctionSpace(mesh, element, dim=dim)


def ufl_cell(gdim):
    """The UFL interval cell embedded in gdim dimensions."""
    return ufl.Cell("interval", geometric_dimension=gdim)


def interval_mesh_3d(comm, n_elements, length, vertices=None):
    """An interval mesh of [0, length] laid along e_x in 3D (a manifold mesh).

    The 3D embedding lets XDMF readers warp the mesh by a 3D displacement.  `vertices`
    (increasing, n_elements + 1 values from 0 to length) grades the mesh; default uniform.
    """
    if comm.rank == 0:
        x = np.zeros((n_elements + 1, 3))
        x[:, 0] = np.linspace(0.0, length, n_elements + 1) if vertices is None else vertices
        cells = np.stack([np.arange(n_elements), np.arange(1, n_elements + 1)], axis=1)
    else:
        x = np.zeros((0, 3))
        cells = np.zeros((0, 2), dtype=np.int64)
    domain = ufl.Mesh(coordinate_element(ufl_cell(3)))
    return dolfinx.mesh.create_mesh(comm, cells.astype(np.int64), x, domain)


def locate_dofs_at(subspace, collapsed, S0):
    """Dofs of a subspace at the vertex x[0] = S0, as [parent dofs, collapsed dofs]."""
    return dolfinx.fem.locate_dofs_geometrical((subspace, collapsed), lambda x: np.isclose(x[0], S0))


def collapse(subspace):
    """Collapse a subspace; returns (space, dofs of the parent space)."""
    out = subspace.collapse()
    if isinstance(out, tuple):
        return out
    return out, subspace.dofmap.list.array  # pragma: no cover - very old API


def is_discontinuous(space):
    """Whether a (collapsed) space's element is discontinuous: UFL's family name in ufl 2022,
    the element's flag in the basix elements of later versions."""
    element = space.ufl_element()
    flag = getattr(element, "discontinuous", None)
    if flag is not None:  # pragma: no cover - newer ufl/basix
        return bool(flag)
    return element.family() in ("Discontinuous Lagrange", "DG")


def interpolation_points(space):
    """Reference interpolation points of a space's element (method in 0.5, property later)."""
    pts = space.element.interpolation_points
    return pts() if callable(pts) else pts


def bounding_box_tree(mesh):
    """The cells' bounding-box tree of a mesh (for eval_at_points)."""
    return dolfinx.geometry.BoundingBoxTree(mesh, mesh.topology.dim)


def eval_at_points(function, points, tree=None):
    """Values of a function at physical points (n, 3), identical on every rank.

    Each rank evaluates the points it owns; the owner is the lowest rank that has the point.
    `tree` (bounding_box_tree of the function's mesh) saves building it again.
    """
    return eval_many_at_points([function], points, tree)[0]


def eval_many_at_points(functions, points, tree=None):
    """eval_at_points of several functions on one mesh: [values (n, size)], the cells that
    hold the points searched once for all of them."""
    mesh = functions[0].function_space.mesh
    comm = mesh.comm
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    tree = tree if tree is not None else bounding_box_tree(mesh)
    candidates = dolfinx.geometry.compute_collisions(tree, points)
    colliding = dolfinx.geometry.compute_colliding_cells(mesh, candidates, points)
    n_local = mesh.topology.index_map(mesh.topology.dim).size_local
    found = np.zeros(len(points), dtype=np.int32)
    mine_i, mine_c = [], []
    for i in range(len(points)):
        cells = colliding.links(i)
        if not cells.size:
            # dolfinx 0.5's GJK test misses some points very close to a vertex of short cells
            # (graded meshes); on the straight interval mesh of interval_mesh_3d a cell's
            # bounding box is the cell itself
            cells = candidates.links(i)
        cells = cells[cells < n_local]
        if cells.size:
            mine_i.append(i)
            mine_c.append(cells[0])
    found[mine_i] = 1
    owner = np.where(found == 1, comm.rank, comm.size).astype(np.int32)
    comm.Allreduce(MPI.IN_PLACE, owner, op=MPI.MIN)
    if np.any(owner == comm.size):
        raise ValueError("eval_at_points: a point lies outside the mesh")
    mine = owner == comm.rank
    sizes = [math.prod(f.ufl_shape) for f in functions]
    values = np.zeros((len(points), sum(sizes)))
    offsets = np.cumsum([0] + sizes)
    for f, a, b in zip(functions, offsets[:-1], offsets[1:]):
        if mine_i:  # one call for all local points: eval's cost is mostly per call
            values[mine_i, a:b] = np.reshape(f.eval(points[mine_i],
                                                    np.asarray(mine_c, dtype=np.int32)),
                                             (len(mine_i), b - a))
    values[~mine] = 0.0
    comm.Allreduce(MPI.IN_PLACE, values, op=MPI.SUM)
    return [values[:, a:b] for a, b in zip(offsets[:-1], offsets[1:])]
