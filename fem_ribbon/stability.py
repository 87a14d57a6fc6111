"""Stability of a converged equilibrium: eigenvalues of the constrained Hessian.

The Jacobian of the Lagrangian is the KKT matrix [[H, Bᵀ], [B, C]] in (primal, multiplier)
dofs.  An equilibrium is a local minimum of the energy on the constraint manifold when
Zᵀ H Z ≥ 0 with Z a basis of the primal directions the constraints allow (second-order
condition).  The check is sparse and parallel by default (fem_ribbon.eigen: the KKT pencil,
SLEPc shift-and-invert, the negative count by inertia); the dense, serial reduction kept here
(method = "dense", a few thousand dofs) is its test oracle.  Eigenvalues are in the dof metric
(or the shape metric), so only their signs and the count of negative ones are meaningful
across meshes.
"""
import logging
import weakref

import numpy as np

from . import compat

log = logging.getLogger(__name__)

__all__ = ["EIGENVALUES", "PRIMAL_FIELDS", "DENSE_DOFS", "constrained_hessian_eigenvalues",
           "constrained_hessian_modes", "critical_modes", "is_flat_and_straight", "leave_saddles",
           "stability_record"]

PRIMAL_FIELDS = ("x", "q", "omega", "eta", "theta", "mu", "s", "u")
EIGENVALUES = 8  # how many of the lowest eigenvalues a stability record keeps
DENSE_DOFS = 4000  # the dense oracle's practical size: its matrices grow as dofs², its solve as dofs³
SMALL_DOFS = 300  # below this (serial) "sparse" solves densely: a Krylov subspace would not fit in
# the few finite eigenvalues of the pencil, and the dense solve costs milliseconds there


def constrained_hessian_eigenvalues(solver, count=EIGENVALUES, method="sparse"):
    """The `count` lowest eigenvalues of Zᵀ H Z at the current state."""
    return constrained_hessian_modes(solver, count, method=method)[0]


def constrained_hessian_modes(solver, count=EIGENVALUES, vectors=False, hold=(), metric="dofs",
                              method="sparse"):
    """Lowest eigenvalues of Zᵀ H Z (ascending) and, for each, the share of its mode in every
    primal field.

    The shares (summing to 1 over the fields, in the dof metric) tell a physical soft mode,
    spread over x and q, from a discretization one living in a single auxiliary field.
    With `vectors`, also the modes as an array (local dofs of fm.u.x.array, owned and ghosts,
    count): zero on the multipliers and the fixed dofs, unit in the metric, columns in the order
    of the eigenvalues, each signed so that its largest entry is positive over all ranks (a
    deterministic choice of the two signs).  The fields named in `hold` are held fixed, like
    Dirichlet dofs.  metric = "shape" solves Zᵀ H Z y = lambda Zᵀ G Z y with G the L² metric of
    the centre-line and the frame, ∫ (x̂·δx + q̂·δq) dS: the dof metric weighs the strain dofs,
    which a short wave of the frame makes large, so its lowest modes are grid oscillations of
    omega; in the shape metric they are the smooth deformations a structure gives way by.  The
    signs, and so the count of negative eigenvalues, are the same in both (Sylvester's law of
    inertia).  method = "sparse" (any number of ranks): the KKT pencil of fem_ribbon.eigen
    (dense below SMALL_DOFS dofs on one rank);
    "dense" (one rank, up to DENSE_DOFS dofs): Z from a dense null space, the test oracle.
    """
    if method not in ("sparse", "dense"):
        raise ValueError(f"method must be 'sparse' or 'dense', not {method!r}")
    if count < 1:
        raise ValueError(f"count must be at least 1, not {count}")
    if method == "sparse" and not (solver.fm.comm.size == 1 and _dofs(solver.fm) <= SMALL_DOFS):
        from .eigen import sparse_modes
        return sparse_modes(solver, count, vectors, hold, metric)
    return _dense_modes(solver, count, vectors, hold, metric)


def _dofs(fm):
    return fm.W.dofmap.index_map.size_global * fm.W.dofmap.index_map_bs


def _dense_modes(solver, count, vectors, hold, metric):
    """constrained_hessian_modes by dense linear algebra (serial, DENSE_DOFS)."""
    fm = solver.fm
    if fm.comm.size > 1:
        raise RuntimeError("the dense constrained Hessian check runs on one rank")
    if metric not in ("dofs", "shape"):
        raise ValueError(f"metric must be 'dofs' or 'shape', not {metric!r}")
    A = compat.create_matrix(solver.J_form)  # not solver.A: convert() below works in place
    solver._J(None, fm.u.vector, A, A)
    J = A.convert("dense").getDenseArray().copy()  # a view of A otherwise
    A.destroy()
    # a slope dof at its bound (mesh.eta_slope = "bounded") is held there, like a Dirichlet dof
    fixed = np.unique(np.concatenate([bc.dof_indices()[0] for bc in fm.bcs]
                                     + [fm.active_bound_dofs()]
                                     + [fm.space.dofs(n) for n in hold if n in fm.index]))
    primal = np.setdiff1d(fm.space.dofs(*PRIMAL_FIELDS), fixed)
    multipliers = np.setdiff1d(fm.space.dofs(*(n for n in fm.names if n not in PRIMAL_FIELDS)), fixed)
    H = J[np.ix_(primal, primal)]
    H = 0.5 * (H + H.T)  # dead moments make J slightly non-symmetric; the check is for potentials
    B = J[np.ix_(multipliers, primal)]
    # multipliers that constrain multipliers (the seam's sigma_eta makes rho_eta constant):
    # only the combinations N of multiplier rows that C = J[mult, mult] leaves free constrain
    # the primal dofs (B x + C y = 0 is solvable for y iff Nᵀ B x = 0, N a basis of ker C)
    C = J[np.ix_(multipliers, multipliers)]
    import scipy.linalg  # here: a run without the dense check does not import it
    if np.any(C):
        B = scipy.linalg.null_space(0.5 * (C + C.T), rcond=1e-10).T @ B
    Z = scipy.linalg.null_space(B, rcond=1e-10)
    G = None if metric == "dofs" else Z.T @ _shape_metric(fm)[np.ix_(primal, primal)] @ Z
    values, reduced = scipy.linalg.eigh(Z.T @ H @ Z, G,
                                        subset_by_index=[0, min(count, Z.shape[1]) - 1])
    modes = Z @ reduced
    modes *= np.array([_sign_serial(m) for m in modes.T])
    where = {n: np.searchsorted(primal, np.intersect1d(fm.space.dofs(n), primal))
             for n in PRIMAL_FIELDS if n in fm.index}
    shares = [{n: float(np.sum(m[i] ** 2) / np.sum(m ** 2)) for n, i in where.items()}
              for m in modes.T]
    if vectors:
        full = np.zeros((J.shape[0], modes.shape[1]))
        full[primal] = modes
        return values, shares, full
    return values, shares


def _sign_serial(mode):
    from mpi4py import MPI
    from .eigen import _sign
    return _sign(mode, MPI.COMM_SELF)


_SHAPE_FORMS = weakref.WeakKeyDictionary()  # compiled once per formulation


def _shape_form(fm, gauge=1e-3):
    """∫ (x̂·δx + ψ̂·δψ + gauge q̂·δq) dS over the mixed space: the centre-line (in units of L)
    and the frame's rotation ψ; the small gauge term keeps the metric definite along the norm
    of q, which no rotation sees, and puts that gauge mode far up the spectrum."""
    import ufl
    from . import kinematics as kin
    u, v = fm.space.split(ufl.TrialFunction(fm.W)), fm.space.split(ufl.TestFunction(fm.W))
    q = tuple(fm.f["q"][i] for i in range(4))
    psi_u, psi_v = (ufl.as_vector(kin.virtual_rotation(q, tuple(w["q"][i] for i in range(4))))
                    for w in (u, v))
    if fm not in _SHAPE_FORMS:
        form = (ufl.dot(u["x"], v["x"]) + ufl.dot(psi_u, psi_v)
                + gauge * ufl.dot(u["q"], v["q"])) * fm.dx
        _SHAPE_FORMS[fm] = compat.form(form)
    return _SHAPE_FORMS[fm]


def _shape_metric(fm):
    """The shape metric (_shape_form) as a dense array over the mixed space."""
    A = compat.assemble_matrix(_shape_form(fm))
    A.assemble()
    G = A.convert("dense").getDenseArray().copy()
    A.destroy()
    return G


def stability_record(ev):
    """Signs of the lowest eigenvalues ev, relative to the largest of them: negative, near zero."""
    scale = max(abs(ev).max(), 1e-300)
    return {"lowest_eigenvalues": ev.tolist(), "negative": int(np.sum(ev < -1e-8 * scale)),
            "near_zero": int(np.sum(abs(ev) <= 1e-8 * scale))}


def leave_saddles(solver, energy, rounds=3, method="sparse", invariant=None):
    """While the state has a negative eigenvalue, leave the saddle along its mode (escape_saddle);
    `energy()` is the potential the escape must lower, `invariant()` (optional) a topological
    number it must keep (a closed ribbon's linking number).

    Returns what was done and the EIGENVALUES lowest eigenvalues of the state left in place
    (None if the last escape was not checked), so a caller's record can reuse them.
    """
    from .relaxation import escape_saddle
    done = []
    # a flat, straight state: eta sets no shape there (its directions are null, not unstable),
    # and the dof metric's lowest modes are grid oscillations of omega (see critical_mode)
    flat = is_flat_and_straight(solver.fm)
    for _ in range(rounds):
        values, _, modes = constrained_hessian_modes(solver, EIGENVALUES, vectors=True,
                                                     hold=("eta",) if flat else (),
                                                     metric="shape" if flat else "dofs",
                                                     method=method)
        if stability_record(values)["negative"] == 0:
            return done, values
        log.info(f"fem_ribbon: the equilibrium is a saddle (lowest eigenvalue {values[0]:.3g})")
        info = escape_saddle(solver.fm, solver, energy, modes[:, 0],
                             eigenvalue=None if flat else float(values[0]),
                             invariant=invariant)
        done.append(dict(info, eigenvalue=float(values[0])))
        if not info["escaped"]:
            return done, values  # escape_saddle put the saddle back
    return done, None


def is_flat_and_straight(formulation, tol=1e-8):
    """Whether every strain vanishes (|omega| <= tol in units of 1/L): a flat, straight state,
    which every load keeps an equilibrium of by symmetry, stable or not."""
    from mpi4py import MPI
    dofs = formulation.space.dofs("omega")
    local = np.max(np.abs(formulation.u.x.array[dofs]), initial=0.0)
    return formulation.comm.allreduce(local, op=MPI.MAX) <= tol


def critical_modes(solver, count=3, amplitude=0.05, method="sparse"):
    """The `count` lowest modes of the constrained Hessian at the current state, eta held (Zᵀ H Z
    of a flat ribbon is zero along eta, which sets no shape), in the shape metric, each scaled
    so that its largest entry in x or q is `amplitude` (x in units of L, q a half-angle [rad]).

    The directions in which a symmetric state (a straight, flat strip) gives way: the seeds
    with which a step that Newton cannot take from that state breaks the symmetry.  Returns a
    list of (eigenvalue, shares per field, mode as a local array aligned with fm.u.x.array).
    """
    from mpi4py import MPI
    fm = solver.fm
    values, shares, modes = constrained_hessian_modes(solver, count, vectors=True,
                                                      hold=("eta",), metric="shape", method=method)
    shape = fm.space.dofs("x", "q")
    peaks = np.max(np.abs(modes[shape]), axis=0, initial=0.0)
    fm.comm.Allreduce(MPI.IN_PLACE, peaks, op=MPI.MAX)
    return [(float(v), sh, m * (amplitude / peak))
            for v, sh, m, peak in zip(values, shares, modes.T, peaks)]
