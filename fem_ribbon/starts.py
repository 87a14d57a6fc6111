"""Starting states that need more than the reference configuration: the Möbius band.

`mobius_start` takes the Ritz approximation of Sadowsky's Möbius band
(fem_ribbon.reference.mobius_ritz, an independent numpy/scipy computation), which has its
flat point (omega1 = 0) at S = 0 and there an eta jump that Sadowsky's energy does not see.
For the finite element state:

- the arc-length origin moves by L/2, so the flat point sits mid-band and the FE seam lies on
  the other point of the two-fold axis, where eta' = 0 (the phase condition of a closed band);
- the frame is re-posed so that the new S = 0 has the reference pose (the clamp);
- the eta jump 2 eta0 is spread as eta0 tanh(S/delta) over delta = 1.5 W, so that
  |eta' W| ≈ 2 eta0 / 1.5 < 2: inside Wunderlich's domain (eq:logArgumentPositive1).

It is only a start: it is not an equilibrium of Wunderlich's model and must be relaxed.
"""
import numpy as np

from . import kinematics as kin

__all__ = ["mobius_start", "set_start"]

HALF_TURN = (0.0, 1.0, 0.0, 0.0)  # rotation by pi about E3 = e_x


def set_start(formulation):
    """Set the scene's starting state (initial.shape): reference, helix or mobius."""
    if formulation.scene.initial.shape == "mobius":
        return mobius_start(formulation)
    formulation.set_reference_state()
    return {}


def mobius_start(formulation, modes=8, spread=1.5):
    """Set the formulation's state to the shifted, smoothed Ritz Möbius band."""
    from .reference import mobius_ritz as ritz
    fm = formulation
    L = fm.length
    result = ritz.solve(M=modes, starts=4, seed=0)
    eta0 = float(result["coefficients"][-1])
    delta = spread * float(fm.c["ribbon.width"].value) * (2.0 * np.pi / L)
    scale = L / (2.0 * np.pi)  # the Ritz band has length 2 pi: strains scale as 1 / length

    # q(S + L) = ± q(S) h, h a half-turn about d3, with the sign that makes the extension
    # continuous: both signs close the frame, but a CG quaternion interpolating a sign jump
    # passes through 0 in one element, a 2π turn of the frame there that the strains and the
    # quadrature do not see (it was so at the flat point, |q|² = 2e-4 between nodes)
    q_end = np.array(result["quaternion"](np.array([2.0 * np.pi])))[:, 0]
    q_next = np.array(kin.qmul(tuple(np.array(result["quaternion"](np.array([0.0])))[:, 0]), HALF_TURN))
    lift = 1.0 if np.dot(q_end, q_next) >= 0.0 else -1.0

    def q_ext(S):  # S in [0, 2L)
        S = np.asarray(S, float) / scale
        over = S > 2.0 * np.pi
        q = np.array(result["quaternion"](np.where(over, S - 2.0 * np.pi, S)))
        if over.any():
            q[:, over] = lift * np.array(kin.qmul(tuple(q[:, over]), HALF_TURN))
        return q

    def eta_ext(S):  # eta anti-periodic; its jump at the flat point smoothed
        S = np.asarray(S, float) / scale
        over = S > 2.0 * np.pi
        Sm = np.where(over, S - 2.0 * np.pi, S)
        z = np.sin(Sm / 2.0)  # > 0 on (0, 2 pi), ~ S/2 near the flat point
        e = result["eta"](Sm) - eta0 * np.sign(z) + eta0 * np.tanh(2.0 * z / delta)
        return np.where(over, -e, e)

    q_mid = kin.qconj(tuple(q_ext(np.array([0.5 * L]))[:, 0]))
    fm.set_frame_state(lambda S: np.array(kin.qmul(q_mid, tuple(q_ext(np.asarray(S) + 0.5 * L)))),
                       lambda S: eta_ext(np.asarray(S) + 0.5 * L))
    return {"ritz_energy_normalized": float(result["U"]), "ritz_modes": modes,
            "ritz_closure_residual": float(result["closure_residual"]), "eta_jump_spread": delta}
