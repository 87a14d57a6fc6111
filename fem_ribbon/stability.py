"""Stability of a converged equilibrium: eigenvalues of the constrained Hessian.

The Jacobian of the Lagrangian is the KKT matrix [[H, Bᵀ], [B, 0]] in (primal, multiplier)
dofs.  An equilibrium is a local minimum of the energy on the constraint manifold when
Zᵀ H Z ≥ 0 with Z a basis of ker B (second-order condition).  This is a dense, serial check
for the moderate meshes of 1D problems (a few thousand dofs); eigenvalues are in the dof metric,
so only their signs and the count of negative ones are meaningful across meshes.
"""
import numpy as np
import scipy.linalg

from . import compat

__all__ = ["EIGENVALUES", "PRIMAL_FIELDS", "DENSE_DOFS", "constrained_hessian_eigenvalues",
           "constrained_hessian_modes", "critical_modes", "is_flat_and_straight", "leave_saddles",
           "stability_record"]

PRIMAL_FIELDS = ("x", "q", "omega", "eta", "s", "u")
EIGENVALUES = 8  # how many of the lowest eigenvalues a stability record keeps
DENSE_DOFS = 4000  # the dense check's limit: its matrices grow as dofs², its solve as dofs³


def constrained_hessian_eigenvalues(solver, count=EIGENVALUES):
    """The `count` lowest eigenvalues of Zᵀ H Z at the current state (serial only)."""
    return constrained_hessian_modes(solver, count)[0]


def constrained_hessian_modes(solver, count=EIGENVALUES, vectors=False, hold=(), metric="dofs"):
    """Lowest eigenvalues of Zᵀ H Z and, for each, the share of its mode in every primal field.

    The shares (summing to 1 over the fields, in the dof metric) tell a physical soft mode,
    spread over x and q, from a discretization one living in a single auxiliary field.
    With `vectors`, also the modes as arrays over all dofs of the mixed space (zero on the
    multipliers and the fixed dofs), columns in the order of the eigenvalues, each signed so
    that its largest entry is positive (a deterministic choice of the two signs).  The fields
    named in `hold` are held fixed, like Dirichlet dofs.  metric = "shape" solves
    Zᵀ H Z y = lambda Zᵀ G Z y with G the L² metric of the centre-line and the frame,
    ∫ (x̂·δx + q̂·δq) dS: the dof metric weighs the strain dofs, which a short wave of the frame
    makes large, so its lowest modes are grid oscillations of omega; in the shape metric they
    are the smooth deformations a structure gives way by.  The signs, and so the count of
    negative eigenvalues, are the same in both (Sylvester's law of inertia).
    """
    fm = solver.fm
    if fm.comm.size > 1:
        raise RuntimeError("the constrained Hessian check runs on one rank")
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
    Z = scipy.linalg.null_space(B, rcond=1e-10)
    G = None if metric == "dofs" else Z.T @ _shape_metric(fm)[np.ix_(primal, primal)] @ Z
    values, reduced = scipy.linalg.eigh(Z.T @ H @ Z, G,
                                        subset_by_index=[0, min(count, Z.shape[1]) - 1])
    modes = Z @ reduced
    modes *= np.sign(modes[np.argmax(np.abs(modes), axis=0), np.arange(modes.shape[1])])
    where = {n: np.searchsorted(primal, np.intersect1d(fm.space.dofs(n), primal))
             for n in PRIMAL_FIELDS if n in fm.index}
    shares = [{n: float(np.sum(m[i] ** 2) / np.sum(m ** 2)) for n, i in where.items()}
              for m in modes.T]
    if vectors:
        full = np.zeros((J.shape[0], modes.shape[1]))
        full[primal] = modes
        return values, shares, full
    return values, shares


def _shape_metric(fm, gauge=1e-3):
    """Dense ∫ (x̂·δx + ψ̂·δψ + gauge q̂·δq) dS over the mixed space: the centre-line (in units of
    L) and the frame's rotation ψ; the small gauge term keeps the metric definite along the
    norm of q, which no rotation sees, and puts that gauge mode far up the spectrum."""
    import ufl
    import dolfinx.fem as fem
    from . import kinematics as kin
    u, v = fm.space.split(ufl.TrialFunction(fm.W)), fm.space.split(ufl.TestFunction(fm.W))
    q = tuple(fm.f["q"][i] for i in range(4))
    psi_u, psi_v = (ufl.as_vector(kin.virtual_rotation(q, tuple(w["q"][i] for i in range(4))))
                    for w in (u, v))
    form = (ufl.dot(u["x"], v["x"]) + ufl.dot(psi_u, psi_v) + gauge * ufl.dot(u["q"], v["q"])) * fm.dx
    A = compat.assemble_matrix(fem.form(form))
    A.assemble()
    G = A.convert("dense").getDenseArray().copy()
    A.destroy()
    return G


def stability_record(ev):
    """Signs of the lowest eigenvalues ev, relative to the largest of them: negative, near zero."""
    scale = max(abs(ev).max(), 1e-300)
    return {"lowest_eigenvalues": ev.tolist(), "negative": int(np.sum(ev < -1e-8 * scale)),
            "near_zero": int(np.sum(abs(ev) <= 1e-8 * scale))}


def leave_saddles(solver, energy, report=print, rounds=3):
    """While the state has a negative eigenvalue, leave the saddle along its mode (escape_saddle);
    `energy()` is the potential the escape must lower.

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
                                                     metric="shape" if flat else "dofs")
        if stability_record(values)["negative"] == 0:
            return done, values
        report(f"fem_ribbon: the equilibrium is a saddle (lowest eigenvalue {values[0]:.3g})")
        info = escape_saddle(solver.fm, solver, energy, modes[:, 0], report=report)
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


def critical_modes(solver, count=3, amplitude=0.05):
    """The `count` lowest modes of the constrained Hessian at the current state, eta held (Zᵀ H Z
    of a flat ribbon is zero along eta, which sets no shape), in the shape metric, each scaled
    so that its largest entry in x or q is `amplitude` (x in units of L, q a half-angle [rad]).

    The directions in which a symmetric state (a straight, flat strip) gives way: the seeds
    with which a step that Newton cannot take from that state breaks the symmetry.  Returns a
    list of (eigenvalue, shares per field, mode over all dofs), or None where the dense check
    cannot run (several ranks, or more than DENSE_DOFS dofs).
    """
    fm = solver.fm
    n = fm.W.dofmap.index_map.size_global * fm.W.dofmap.index_map_bs
    if fm.comm.size > 1 or n > DENSE_DOFS:
        return None
    values, shares, modes = constrained_hessian_modes(solver, count, vectors=True,
                                                      hold=("eta",), metric="shape")
    shape = fm.space.dofs("x", "q")
    return [(float(v), sh, m * (amplitude / np.max(np.abs(m[shape]))))
            for v, sh, m in zip(values, shares, modes.T)]
