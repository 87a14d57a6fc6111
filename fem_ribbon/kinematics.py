"""Frame kinematics with quaternions, written on component tuples so UFL and numpy share it.

The frame is d_i = R(q) E_i with R(q) the rotation of q/|q| and E_i the reference basis:
the ribbon lies along E3 = e_x, its width along E1 = e_y and its normal along E2 = e_z.
Normalising by |q|² keeps the directors exactly orthonormal for any q ≠ 0, so the norm of q
is a gauge (fixed in the Lagrangian) and never a singularity.
"""
__all__ = ["E", "qmul", "qconj", "rotate", "directors", "darboux_spatial", "material_strains",
           "rotation_quaternion", "virtual_rotation", "dot", "cross"]

E = ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0))


def dot(a, b):
    """Dot product of two 3-tuples."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    """Cross product of two 3-tuples."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def qmul(a, b):
    """Hamilton product of quaternions (w, x, y, z)."""
    a0, av, b0, bv = a[0], a[1:], b[0], b[1:]
    c = cross(av, bv)
    return (a0 * b0 - dot(av, bv),) + tuple(a0 * bv[i] + b0 * av[i] + c[i] for i in range(3))


def qconj(a):
    """Quaternion conjugate."""
    return (a[0], -a[1], -a[2], -a[3])


def rotate(q, v):
    """R(q/|q|) v."""
    q0, qv = q[0], q[1:]
    n2 = q0 * q0 + dot(qv, qv)
    c = cross(qv, v)
    s = q0 * q0 - dot(qv, qv)
    k = 2.0 * dot(qv, v)
    return tuple((s * v[i] + k * qv[i] + 2.0 * q0 * c[i]) / n2 for i in range(3))


def directors(q):
    """(d1, d2, d3) = R(q) (E1, E2, E3)."""
    return tuple(rotate(q, e) for e in E)


def darboux_spatial(q, q_prime):
    """Darboux vector omega [1/m] with d_i' = omega × d_i: 2 Im(q' q̄)/|q|² (eq:Frame1)."""
    n2 = q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2
    p = qmul(q_prime, qconj(q))
    return tuple(2.0 * p[i] / n2 for i in range(1, 4))


def material_strains(q, q_prime):
    """(omega1, omega2, omega3) = omega · d_i, eq:Frame1-bis."""
    w = darboux_spatial(q, q_prime)
    return tuple(dot(w, d) for d in directors(q))


def virtual_rotation(q, q_hat):
    """Virtual rotation psi (spatial) of a variation q_hat: δd_i = psi × d_i."""
    n2 = q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2
    p = qmul(q_hat, qconj(q))
    return tuple(2.0 * p[i] / n2 for i in range(1, 4))


def rotation_quaternion(axis, angle, cos=None, sin=None):
    """Unit quaternion of a rotation by angle [rad] about a unit axis."""
    import math
    c = (cos or math.cos)(0.5 * angle)
    s = (sin or math.sin)(0.5 * angle)
    return (c, s * axis[0], s * axis[1], s * axis[2])
