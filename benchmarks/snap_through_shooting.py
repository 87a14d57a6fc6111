"""Benchmark: an independent (non-FE) reference for the lateral snap-through (issue #10,
benchmark 3) by a shooting method on Kirchhoff's equations, for the rod and for Sadowsky's strip.

The problem (benchmarks/snap_through.py `stages`): L = 1, clamped at S = 0 at the origin with the
frame (d1, d2, d3) = (e_y, e_z, e_x) (fem_ribbon/kinematics.py), the far end clamped with the same
frame at x(L) = ((1 - Delta) L, d, 0), Delta = 0.2 L: stage 1 (d = 0) is the clamped-clamped Euler
arch in the x-z plane, bent about d1; stage 2 drives d.

Equations (the paper's eq:classicalKirchhoffEquilibrium, no distributed load), with S in [0, L]:
    x' = d3,   d_i' = omega x d_i  (omega = omega_i d_i),   n' = 0,   m' = -d3 x n,
with M_i = m . d_i and omega = omega(M) the inverse constitutive law.  The frame is a unit
quaternion q (R(q) has the columns d1, d2, d3), q' = q (0, Omega) / 2 with Omega = (omega_i) the
body components.  The energy E = int e dS is integrated as an extra state, e = M . omega / 2
(e is 2-homogeneous in omega for both laws).

Shooting: the unknowns u = (m(0), n) (6, lab components, n constant), the residual F(u; d) =
(x(L) - target, 2 vec(q0* q(L))) (6: the position and the rotation vector of the end's frame
mismatch, to first order).  DOP853 integrates; the 6x6 Jacobian J = dF/du is by central
differences.  The branch from d = 0 is followed by pseudo-arclength in (u, d) (through folds);
along it sign(det J) * sigma_min(J) is recorded, and its zeros (singular points of the shooting
map) are located by brentq along the branch.  A singular point is a fold of the branch in d
when the left null vector w has w . dF/dd != 0, a bifurcation when it vanishes; the null
vector's force part tells the symmetric (dn_z = 0) from the antisymmetric (dn_x = dn_y = 0)
mode, since the main branch's symmetry (the rotation by pi about the vertical through the
chord's midpoint, S -> L - S) maps n to (n_x, n_y, -n_z).

Constitutive laws (B = D W for Sadowsky; lengths in L, moments in B / L, forces in B / L^2):
- rod: omega = (M1 / B1, M2 / B2, M3 / C).
- Sadowsky: e(omega1, omega3) = (B / 2)(omega1^2 + omega3^2)^2 / omega1^2 with omega2 = 0 (M2 is
  the constraint's multiplier, free).  M1 = de/domega1 = B omega1 (1 - eta^4),
  M3 = de/domega3 = 2 B omega1 eta (1 + eta^2), eta = omega3 / omega1, so |M| = B |omega1|
  (1 + eta^2)^2 and, on the convex branch |eta| <= 1 (sign M1 = sign omega1),
  |M| + |M1| = 2 B |omega1| (1 + eta^2): the inverse is
      omega1 = sign(M1) (|M| + |M1|)^2 / (4 B |M|),   omega3 = (|M| + |M1|) M3 / (4 B |M|),
  the gradient of the complementary energy h(M) = (|M| + |M1|)^2 / (8 B) (the Legendre dual of
  the convexified Sadowsky energy, Freddi et al.'s corrected one).  h is convex and continuous
  but has a kink on M1 = 0: there omega3 = M3 / (4 B) is continuous and omega1 jumps from
  +|omega3| to -|omega3| (eta = +-1): a jump of the strains at a point, free to move.  Its
  corner conditions hold by construction: m, n, x, q are continuous and
  [H] = [e - M . omega] = -[e] = -[h] = 0 (e = h, continuous), i.e. the jump sits where M1 = 0.
  The integration stops at each crossing of M1 = 0 (a solve_ivp terminal event, located on the
  dense output) and restarts with the other sign, so the jump is exact and each piece smooth.
  M1' = -(d3 x n) . d1 + omega3 M2 does not depend on omega1, so the crossing is transversal
  when that is nonzero (recorded as `dM1_dS` at each jump).

Where M1 changes sign at a clamp (M1(0) = 0 at some d_c) a new jump enters there: the shooting
map is continuous but only piecewise smooth, so a sign change of det J across such a point
(the number of jumps changes between two branch points) is reported as a kink, with d_c, not
located as a zero.  The case `sadowsky-no-clamp-jumps` is the other continuation through
d_c: omega1 > 0 kept at the clamps (|eta| > 1 there: e is convex there but above its convex
envelope 2 B omega3^2, so the Weierstrass condition fails), jumps at the two inflections only.

    PYTHONPATH=$PWD .venv/bin/python benchmarks/snap_through_shooting.py --case rod|sadowsky \
        [--emanating] [--rtols 1e-12,1e-10]
"""
import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

__all__ = ["Rod", "Sadowsky", "elastica_arch", "shoot", "residual", "jacobian", "solve",
           "follow", "switch", "locate", "signed_smin", "point", "ROD", "SADOWSKY"]

DELTA = 0.2
Q0 = np.array([0.5, 0.5, 0.5, 0.5])  # the clamps' frame (e_y, e_z, e_x): 120 deg about (1,1,1)
OUT = Path(__file__).resolve().parent / "results" / "snap_through_shooting.json"


def frame(q):
    """The columns d1, d2, d3 of the rotation of the (not necessarily unit) quaternion q."""
    w, a, b, c = np.asarray(q) / math.sqrt(float(np.dot(q, q)))
    return (np.array([1 - 2 * (b * b + c * c), 2 * (a * b + w * c), 2 * (a * c - w * b)]),
            np.array([2 * (a * b - w * c), 1 - 2 * (a * a + c * c), 2 * (b * c + w * a)]),
            np.array([2 * (a * c + w * b), 2 * (b * c - w * a), 1 - 2 * (a * a + b * b)]))


def qmul(p, q):
    """The quaternion product p q, (w, x, y, z)."""
    pw, pv, qw, qv = p[0], np.asarray(p[1:]), q[0], np.asarray(q[1:])
    return np.concatenate([[pw * qw - pv @ qv], pw * qv + qw * pv + np.cross(pv, qv)])


class Rod:
    """Kirchhoff rod: omega = (M1/B1, M2/B2, M3/C); no jump."""
    jumps = False

    def __init__(self, b1=1.0, b2=100.0, c=2.0):
        self.k = np.array([b1, b2, c], float)

    def strains(self, M, side):
        """Body strains (omega1, omega2, omega3) of the body moments M."""
        return (M[0] / self.k[0], M[1] / self.k[1], M[2] / self.k[2])


class Sadowsky:
    """Sadowsky's strip: omega2 = 0, the jump law at M1 = 0 (the convex branch |eta| <= 1).

    With clamp_jumps=False the strip keeps the arch's side omega1 > 0 at the clamps and jumps at
    the two inflections only: where M1 changes sign near a clamp (d > d_c) it stays on that side
    with |eta| > 1 (the smooth continuation of the branch through d_c)."""
    jumps = True

    def __init__(self, b=1.0, clamp_jumps=True):
        self.b = b
        self.start_side, self.max_jumps = (None, None) if clamp_jumps else (1.0, 2)

    def strains(self, M, side):
        """Body strains of M on the side `side` = sign(omega1) (kept fixed between jumps)."""
        m1, m3 = M[0], M[2]
        norm = math.hypot(m1, m3)
        if norm < 1e-300:
            return (0.0, 0.0, 0.0)
        p = norm + side * m1  # |M| + |M1| on this side (>= 0 also slightly past M1 = 0)
        return (side * p * p / (4 * self.b * norm), 0.0, p * m3 / (4 * self.b * norm))

    def energy_density(self, omega):
        """e = (B/2)(omega1^2 + omega3^2)^2 / omega1^2."""
        return 0.5 * self.b * (omega[0] ** 2 + omega[2] ** 2) ** 2 / omega[0] ** 2

    def moments(self, omega):
        """(M1, M3) = (de/domega1, de/domega3), the forward law."""
        w1, w3 = omega[0], omega[2]
        eta = w3 / w1
        return np.array([self.b * w1 * (1 - eta ** 4), 2 * self.b * w1 * eta * (1 + eta ** 2)])


ROD = Rod()
SADOWSKY = Sadowsky()


def rhs(S, y, n, law, side):
    """d/dS of y = (x, q, m, E)."""
    # scalar arithmetic: this is the inner loop (numpy's small-array calls cost more here)
    w, a, b, c, m1, m2, m3 = y[3:10].tolist()
    r = 1.0 / (w * w + a * a + b * b + c * c)
    d1 = (1 - 2 * (b * b + c * c) * r, 2 * (a * b + w * c) * r, 2 * (a * c - w * b) * r)
    d2 = (2 * (a * b - w * c) * r, 1 - 2 * (a * a + c * c) * r, 2 * (b * c + w * a) * r)
    d3 = (2 * (a * c + w * b) * r, 2 * (b * c - w * a) * r, 1 - 2 * (a * a + b * b) * r)
    M = (m1 * d1[0] + m2 * d1[1] + m3 * d1[2], m1 * d2[0] + m2 * d2[1] + m3 * d2[2],
         m1 * d3[0] + m2 * d3[1] + m3 * d3[2])
    o1, o2, o3 = law.strains(M, side)
    nx, ny, nz = n
    return [d3[0], d3[1], d3[2],
            0.5 * (-a * o1 - b * o2 - c * o3), 0.5 * (w * o1 + b * o3 - c * o2),
            0.5 * (w * o2 + c * o1 - a * o3), 0.5 * (w * o3 + a * o2 - b * o1),
            ny * d3[2] - nz * d3[1], nz * d3[0] - nx * d3[2], nx * d3[1] - ny * d3[0],
            0.5 * (M[0] * o1 + M[1] * o2 + M[2] * o3)]


def moment1(S, y, n, law, side):
    """The event M1 = m . d1 = 0 (where Sadowsky's omega1 jumps)."""
    return float(y[7:10] @ frame(y[3:7])[0])


def shoot(u, law, rtol=1e-12, dense=False):
    """Integrate from S = 0 with (m(0), n) = u: (y(L), the jumps [(S, state)], pieces)."""
    n = np.asarray(u[3:], float)
    y = np.concatenate([[0.0, 0.0, 0.0], Q0, u[:3], [0.0]])
    side = getattr(law, "start_side", None) or (1.0 if moment1(0, y, n, law, 1) >= 0 else -1.0)
    S, jumps, pieces = 0.0, [], []
    while True:
        event = None
        if law.jumps and (law.max_jumps is None or len(jumps) < law.max_jumps):
            event = lambda s, yy, *a: moment1(s, yy, *a)
            event.terminal, event.direction = True, -side
        sol = solve_ivp(rhs, (S, 1.0), y, method="DOP853", rtol=rtol, atol=1e-3 * rtol,
                        args=(n, law, side), events=event, dense_output=dense)
        if not sol.success and sol.status != 1:
            raise RuntimeError(f"integration failed at S = {sol.t[-1]}: {sol.message}")
        pieces.append((side, sol))
        if sol.status != 1:
            return sol.y[:, -1], jumps, pieces
        S, y = float(sol.t_events[0][0]), sol.y_events[0][0].copy()
        jumps.append((S, y.copy(), side))
        side = -side


def residual(u, d, law, rtol=1e-12):
    """F(u; d): the end's position mismatch and 2 vec(q0* q(L)) (6)."""
    yL = shoot(u, law, rtol)[0]
    qr = qmul(Q0 * [1, -1, -1, -1], yL[3:7] / np.linalg.norm(yL[3:7]))
    return np.concatenate([yL[:3] - [1.0 - DELTA, d, 0.0], 2.0 * math.copysign(1.0, qr[0]) * qr[1:]])


# central-difference steps: relative to the unknowns' scales (moments ~ 1..10, forces ~ 10..100)
STEP = np.array([1e-5, 1e-5, 1e-5, 1e-4, 1e-4, 1e-4])


def jacobian(u, d, law, rtol=1e-12, step=STEP):
    """dF/du (6x6) by central differences."""
    J = np.empty((6, 6))
    for i in range(6):
        e = np.zeros(6)
        e[i] = step[i]
        J[:, i] = (residual(u + e, d, law, rtol) - residual(u - e, d, law, rtol)) / (2 * step[i])
    return J


DF_DD = np.array([0.0, -1.0, 0.0, 0.0, 0.0, 0.0])  # dF/dd: the target moves along e_y


def solve(u, d, law, rtol=1e-12, tol=1e-11, J=None, iters=20):
    """Newton at fixed d from u: (u, J at the solution)."""
    for _ in range(iters):
        F = residual(u, d, law, rtol)
        if np.linalg.norm(F) < tol:
            return u, jacobian(u, d, law, rtol)
        J = jacobian(u, d, law, rtol) if J is None else J
        u = u - np.linalg.solve(J, F)
        J = None
    raise RuntimeError(f"Newton did not converge at d = {d}: |F| = {np.linalg.norm(F):.3g}")


def signed_smin(J):
    """sign(det J) * (smallest singular value of J): smooth through a simple zero."""
    return math.copysign(np.linalg.svd(J, compute_uv=False)[-1], np.linalg.det(J))


def tangent(J, previous=None):
    """The unit null vector of [J | dF/dd] in (u, d), oriented like `previous` (else d up)."""
    t = np.linalg.svd(np.column_stack([J, DF_DD]))[2][-1]
    sign = np.sign(t @ previous) if previous is not None else np.sign(t[-1])
    return sign * t


def correct(U, t, law, rtol=1e-12, tol=1e-11, iters=12, J=None):
    """Pseudo-arclength corrector on the hyperplane through U normal to t, chord Newton from the
    Jacobian J if given (a neighbour's), refreshed every 6 iterations: (U, J at U)."""
    U0 = U.copy()
    for k in range(iters):
        F = residual(U[:6], U[6], law, rtol)
        g = t @ (U - U0)
        if np.linalg.norm(F) < tol and abs(g) < tol:
            return U, jacobian(U[:6], U[6], law, rtol)
        if J is None or (k and k % 6 == 0):
            J = jacobian(U[:6], U[6], law, rtol)
        A = np.vstack([np.column_stack([J, DF_DD]), t])
        U = U - np.linalg.solve(A, np.concatenate([F, [g]]))
    raise RuntimeError(f"corrector did not converge near d = {U[6]:.6g}")


def point(U, J, law, rtol=1e-12):
    """The record of one branch point: d, u, E, R_y, z_mid, sign(det) sigma_min, the jumps."""
    yL, jumps, pieces = shoot(U[:6], law, rtol, dense=True)
    zmid = next(sol.sol(0.5)[2] for _, sol in pieces if sol.t[0] <= 0.5 <= sol.t[-1])
    rec = {"d": float(U[6]), "u": U[:6].tolist(), "energy": float(yL[10]),
           "end_force_y": float(U[4]), "z_mid": float(zmid), "signed_smin": signed_smin(J),
           "det": float(np.linalg.det(J))}
    if law.jumps:
        rec["jumps"] = [jump_record(S, y, U[3:6], law, side) for S, y, side in jumps]
    return rec


def jump_record(S, y, n, law, side):
    """At a jump: S, omega1 either side, omega3, [H] = -[e], and dM1/dS (transversality)."""
    d1, d2, d3 = frame(y[3:7])
    m = y[7:10]
    M = np.array([m @ d1, m @ d2, m @ d3])
    before, after = law.strains(M, side), law.strains(M, -side)
    h = [law.energy_density(w) for w in (before, after)]
    dm1 = float(-np.cross(d3, n) @ d1 + after[2] * M[1])
    return {"S": S, "omega1": [before[0], after[0]], "omega3": after[2], "jump_H": h[1] - h[0],
            "dM1_dS": dm1}


def elastica_arch(delta=DELTA, b1=1.0):
    """The clamped-clamped Euler arch of end shortening delta (L = 1): (m(0), n, E).

    sin(theta/2) = k sn(lambda S, k), inflections at L/4 and 3L/4: 1 - delta = 2 E(k)/K(k) - 1,
    lambda = 4 K(k), P = B1 lambda^2, M1(0) = 2 B1 k lambda, E = B1 lambda^2 (2 k^2 - delta)."""
    m = brentq(lambda m: ellipe(m) / ellipk(m) - (1 - delta / 2), 1e-12, 1 - 1e-12, xtol=1e-15)
    lam = 4 * ellipk(m)
    return (np.array([0.0, 2 * b1 * math.sqrt(m) * lam, 0.0]), np.array([-b1 * lam ** 2, 0.0, 0.0]),
            b1 * lam ** 2 * (2 * m - delta))


def follow(U, law, d_max, dd, rtol=1e-12, d_min=-1e-9, max_points=400, cap=2.0, normal=None,
           stop=None, log=lambda s: print(s, flush=True)):
    """Pseudo-arclength from U = (u, d), first corrected on the hyperplane normal to `normal`
    (default: d fixed) and oriented along it, steps of about dd in d (at most `cap` in the norm
    of (u, d), so that a fold is passed), until d leaves [d_min, d_max], max_points or
    stop(points): the branch's point records and states (U, J, tangent)."""
    normal = np.eye(7)[6] if normal is None else normal
    U, J = correct(U, normal, law, rtol)
    t = tangent(J, normal)
    points, states = [point(U, J, law, rtol)], [(U, J, t)]
    while d_min <= U[6] <= d_max and len(points) < max_points and not (stop and stop(points)):
        h = ds = min(dd / max(abs(t[6]), 1e-12), cap)
        chord = J  # the neighbour's Jacobian; dropped after a failure (it may be near-singular)
        while True:
            try:
                Un, Jn = correct(U + h * t, t, law, rtol, J=chord)
                tn = tangent(Jn, t)
                # a corrector that moved far off the predictor, or a tangent that turned much,
                # may have jumped to another branch: halve the step
                if np.linalg.norm(Un - U - h * t) < 0.2 * h and tn @ t > 0.95:
                    break
            except (RuntimeError, np.linalg.LinAlgError):
                pass
            if chord is not None:
                chord = None
                continue
            h /= 2
            if h < 1e-6 * ds:
                raise RuntimeError(f"the step fell below {1e-6 * ds:.2g} at d = {U[6]:.6g}")
        t = tn
        U, J = Un, Jn
        points.append(point(U, J, law, rtol))
        states.append((U, J, t))
        p = points[-1]
        log(f"  d = {p['d']:.6f}  E = {p['energy']:.6f}  R_y = {p['end_force_y']:.4f}  "
            f"z_mid = {p['z_mid']:+.5f}  sdet*smin = {p['signed_smin']:+.3e}  dd/ds = {t[6]:+.3f}"
            + (f"  jumps at {[round(j['S'], 5) for j in p['jumps']]}" if "jumps" in p else ""))
    return points, states


def switch(U, null, law, d_max, dd, rtol=1e-12, amplitude=0.3, max_points=60, log=None):
    """The branch emanating from the pitchfork U along the null vector `null` (of J, in u): one
    step of `amplitude` off it, corrected normal to the mode, then followed until 3 points past
    the mirror state (z_mid changes sign)."""
    mode = np.concatenate([null, [0.0]])
    def past_mirror(points):
        z = [p["z_mid"] for p in points]
        k = next((i for i in range(1, len(z)) if z[i] * z[i - 1] < 0), None)
        return k is not None and len(z) - k >= 3
    return follow(U + amplitude * mode, law, d_max, dd, rtol, d_min=0.0, max_points=max_points,
                  normal=mode, stop=past_mirror, **({'log': log} if log else {}))


def at_chord(tau, Ua, Ub, law, rtol=1e-12):
    """The branch point on the hyperplane normal to the chord Ua -> Ub at Ua + tau (Ub - Ua)."""
    c = Ub - Ua
    return correct(Ua + tau * c, c / np.linalg.norm(c), law, rtol)


def locate(Ua, Ub, law, rtol=1e-12, nodes=9):
    """The zero of g = sign(det J) sigma_min(J) between two branch points, and its type.

    Both Newton systems (d fixed, or arclength) are singular at a bifurcation, so the point is
    not solved for: g and U are sampled on Chebyshev nodes of the chord parameter, where they
    are well conditioned, and interpolated (both are analytic along the branch)."""
    tau = 0.5 - 0.5 * np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)
    samples = [at_chord(t, Ua, Ub, law, rtol) for t in tau]
    g = np.array([signed_smin(J) for _, J in samples])
    cg = np.polynomial.chebyshev.Chebyshev.fit(tau, g, nodes - 1, domain=[0, 1])
    roots = [r.real for r in cg.roots() if abs(r.imag) < 1e-9 and -0.2 <= r.real <= 1.2]
    root = min(roots, key=lambda r: abs(r - 0.5))
    U = np.array([np.polynomial.chebyshev.Chebyshev.fit(tau, [s[0][i] for s in samples],
                                                          nodes - 1, domain=[0, 1])(root)
                  for i in range(7)])
    J = jacobian(U[:6], U[6], law, rtol)
    Uo, sv, Vt = np.linalg.svd(J)
    v, w = Vt[-1], Uo[:, -1]
    # the force part of the null vector: symmetric modes have dn_z = 0, antisymmetric dn_x = dn_y = 0
    dn = v[3:] / np.linalg.norm(v[3:])
    fold = abs(w @ DF_DD)
    rec = point(U, J, law, rtol)
    rec.update({"residual": float(np.linalg.norm(residual(U[:6], U[6], law, rtol))),
                "g_nodes": g.tolist(), "d_nodes": [float(s[0][6]) for s in samples],
                "sigma_min": float(sv[-1]), "sigma_ratio": float(sv[-1] / sv[0]),
                "null_u": v.tolist(), "null_dn": dn.tolist(), "fold_measure": float(fold),
                "type": ("fold (dF/dd not in the range)" if fold > 1e-3 else
                         "bifurcation, " + ("antisymmetric mode" if abs(dn[2]) > 0.999
                                            else "symmetric mode" if abs(dn[2]) < 1e-3
                                            else "mode of no symmetry"))})
    return rec, U


def at_d(d, states, law, rtol=1e-12):
    """Newton at fixed d from the nearest branch point: the point record."""
    U, J, t = min(states, key=lambda s: abs(s[0][6] - d))
    guess = U[:6] + (d - U[6]) * t[:6] / t[6]  # the tangent predictor
    u, J = solve(guess, d, law, rtol)
    return point(np.concatenate([u, [d]]), J, law, rtol)


def singular_points(points, states, law, rtol=1e-12):
    """The zeros of sign(det J) sigma_min(J) between consecutive branch points, located; where the
    number of jumps changes in between (a jump enters at a clamp, M1 = 0 there) the map is not
    smooth and the sign change is recorded as such, with d_c where M1(0) = u[1] vanishes."""
    found = []
    for k in range(len(states) - 1):
        (Ua, Ja, _), (Ub, Jb, _) = states[k], states[k + 1]
        if signed_smin(Ja) * signed_smin(Jb) >= 0:
            continue
        if len(points[k].get("jumps", ())) == len(points[k + 1].get("jumps", ())):
            found.append(locate(Ua, Ub, law, rtol)[0])
        else:
            found.append(clamp_jump_birth(points, states, k, law, rtol))
    return found


def clamp_jump_birth(points, states, k, law, rtol=1e-12):
    """Where the jump count changes between points k, k+1: d_c (M1(0) = 0, by brentq on the
    chord) and sign(det J) sigma_min either side (the shooting map has a kink there)."""
    (Ua, Ja, _), (Ub, Jb, _) = states[k], states[k + 1]
    tau = brentq(lambda t: at_chord(t, Ua, Ub, law, rtol)[0][1], 0.0, 1.0, xtol=1e-10)
    U = at_chord(tau, Ua, Ub, law, rtol)[0]
    return {"type": "kink: a jump enters at each clamp (M1(0) = 0)", "d": float(U[6]),
            "energy": float(shoot(U[:6], law, rtol)[0][10]), "end_force_y": float(U[4]),
            "z_mid": None, "null_dn": [], "fold_measure": float("nan"),
            "between_d": [points[k]["d"], points[k + 1]["d"]],
            "signed_smin_either_side": [signed_smin(Ja), signed_smin(Jb)],
            "jumps_either_side": [len(points[k]["jumps"]), len(points[k + 1]["jumps"])]}


def start(law):
    """The first branch point: the closed-form arch at d = 0 (rod), or Sadowsky at d = 0.01 from
    the rod with C = 2 B, B2 = 1e4 B there (Sadowsky's shooting map is not smooth at d = 0,
    where the trajectory passes through M = 0 at the inflections)."""
    m0, n, _ = elastica_arch()
    if isinstance(law, Rod):
        return np.concatenate([m0, n, [0.0]])
    u = solve(np.concatenate([m0, n]), 0.01, Rod(1.0, 1e4, 2.0))[0]
    return np.concatenate([solve(u, 0.01, law)[0], [0.01]])


# case: (law, d_max, step in d); the rod's main branch stops just past its pitchfork (the
# arclength corrector is singular there; --emanating follows the branch that emanates from it)
CASES = {"rod": (ROD, 0.212, 0.01), "sadowsky": (SADOWSKY, 0.32, 0.01),
         "sadowsky-no-clamp-jumps": (Sadowsky(clamp_jumps=False), 0.32, 0.01)}
D_TABLE = (0.05, 0.1, 0.15, 0.2)


def run(case, rtols, d_max=None, dd=None, emanating=False, save=lambda rec: None):
    """One case: the arch check, the branch (at rtols[0]), the energies at D_TABLE and the
    singular points, these again at each further rtol (the error bar), the emanating branch."""
    law, dm, step = CASES[case]
    t0, rtol = time.perf_counter(), rtols[0]
    rec = {"case": case, "rtol": rtol}
    if case == "rod":
        m0, n, E = elastica_arch()
        rec["arch_d0"] = {"closed_form_energy": E, "closed_form_u": np.concatenate([m0, n]).tolist(),
                          "residual_of_closed_form": float(np.linalg.norm(
                              residual(np.concatenate([m0, n]), 0.0, law, rtol))),
                          "shooting_energy": float(shoot(np.concatenate([m0, n]), law, rtol)[0][10])}
    points, states = follow(start(law), law, d_max or dm, dd or step, rtol)
    rec["branch"] = points
    rec["at_d"] = [at_d(d, states, law, rtol) for d in D_TABLE if d <= points[-1]["d"]]
    rec["singular_points"] = singular_points(points, states, law, rtol)
    d = np.array([p["d"] for p in points])
    rec["d_extrema_between_points"] = [float(d[i]) for i in
                                       np.where(np.diff(np.sign(np.diff(d))) != 0)[0] + 1]
    rec["wall_time_s"] = time.perf_counter() - t0
    save(rec)  # the main branch's results first: the rest takes longer
    rec["checks"] = [check(r, rec, points, states, law) for r in rtols[1:]]
    save(rec)
    if emanating:
        rec["emanating"] = emanating_branch(rec, law, rtol)
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def check(rtol, rec, points, states, law):
    """The energies at D_TABLE and the located singular points again at another rtol."""
    smooth = [k for k in range(len(states) - 1)
              if signed_smin(states[k][1]) * signed_smin(states[k + 1][1]) < 0
              and len(points[k].get("jumps", ())) == len(points[k + 1].get("jumps", ()))]
    return {"rtol": rtol, "at_d": [at_d(p["d"], states, law, rtol) for p in rec["at_d"]],
            "singular_points": [locate(states[k][0], states[k + 1][0], law, rtol)[0]
                                for k in smooth]}


def emanating_branch(rec, law, rtol):
    """Switch at the first located bifurcation along its null vector and follow the branch past
    its mirror state: its points and its located singular points (d*)."""
    b = next(s for s in rec["singular_points"] if s["type"].startswith("bifurcation"))
    U = np.concatenate([b["u"], [b["d"]]])
    points, states = switch(U, np.array(b["null_u"]), law, 0.45, 0.01, rtol)
    return {"branch": points, "singular_points": singular_points(points, states, law, rtol)}


def report(rec):
    """Print the case's table."""
    print(f"\n{rec['case']}, rtol {rec['rtol']:g}  ({rec['wall_time_s']:.0f} s)")
    if "arch_d0" in rec:
        a = rec["arch_d0"]
        print(f"  d = 0: closed-form arch E = {a['closed_form_energy']:.10f} (shooting "
              f"{a['shooting_energy']:.10f}), |F(closed form)| = {a['residual_of_closed_form']:.2e}")
    print("  d      E/B           R_y         z_mid      jumps: S (omega3 there)")
    for p in rec["at_d"]:
        j = " ".join(f"{x['S']:.7f} ({x['omega3']:+.5f})" for x in p.get("jumps", []))
        print(f"  {p['d']:.3f}  {p['energy']:.9f}  {p['end_force_y']:10.5f}  {p['z_mid']:+.6f}  {j}")
    specials(rec["singular_points"])
    print(f"  extrema of d along the branch near: {rec['d_extrema_between_points']}")
    for c in rec["checks"]:
        de = max(abs(p["energy"] - q["energy"]) for p, q in zip(c["at_d"], rec["at_d"]))
        dd = [abs(p["d"] - q["d"]) for p, q in zip(c["singular_points"], [
            s for s in rec["singular_points"] if not s["type"].startswith("kink")])]
        print(f"  rtol {c['rtol']:g}: max |dE| = {de:.2e}, |d d_singular| = {dd}")
    if "emanating" in rec:
        print("  emanating branch:")
        specials(rec["emanating"]["singular_points"])


def specials(found):
    """Print located singular points."""
    for s in found:
        extra = (f"null dn = {np.round(s['null_dn'], 6).tolist()}, |w.dF/dd| = "
                 f"{s['fold_measure']:.2e}, z_mid = {s['z_mid']:+.6f}" if s["null_dn"] else
                 f"sign(det) sigma_min either side {s['signed_smin_either_side']}")
        print(f"  singular point d = {s['d']:.10f}: {s['type']}; {extra}, E = {s['energy']:.8f}, "
              f"R_y = {s['end_force_y']:.5f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", choices=sorted(CASES), default="rod")
    ap.add_argument("--rtols", default="1e-12,1e-10",
                    help="the integrator's rtol: the first follows the branch, the others check")
    ap.add_argument("--d-max", type=float, default=None)
    ap.add_argument("--dd", type=float, default=None, help="the step in d along the branch")
    ap.add_argument("--emanating", action="store_true",
                    help="also follow the branch from the first bifurcation (d*)")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args()
    rec = run(args.case, [float(r) for r in args.rtols.split(",")], args.d_max, args.dd,
              args.emanating, lambda rec: save(args.out, args.case, rec))
    report(rec)
    save(args.out, args.case, rec)


def save(path, case, rec):
    """Put the case's record into the json at `path` (other cases kept)."""
    out = Path(path)
    data = json.loads(out.read_text()) if out.exists() else {}
    data.update({"benchmark": "lateral snap-through by shooting (scipy DOP853 + Newton)",
                 "delta_over_L": DELTA, case: rec})
    out.write_text(json.dumps(data, indent=1))
    print(f"written {out}", flush=True)


if __name__ == "__main__":
    main()
