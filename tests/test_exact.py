"""Cantilever elastica closed form against an independent solve_bvp of B θ'' + P cos θ = 0."""
import numpy as np
import pytest
from scipy.integrate import solve_bvp

from fem_ribbon.exact import elastica_cantilever

LOADS = (0.1, 1.0, 3.0, 10.0)
KEYS = ("tip_x_over_L", "tip_z_over_L", "tip_angle", "energy_normalized", "root_moment_normalized")


def rhs(S, y, load):
    """y = (θ, θ', x, z) with L = B = 1, P = load: θ'' = −load cos θ, x' = cos θ, z' = sin θ."""
    return np.vstack([y[1], -load * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])])


def bc(ya, yb):
    """Clamp at S = 0 (θ = x = z = 0), moment-free tip θ'(1) = 0."""
    return np.array([ya[0], yb[1], ya[2], ya[3]])


def bending_energy(sol):
    """∫ θ'²/2 dS of the collocation cubic by 4-point Gauss per mesh interval (exact for it)."""
    g, w = np.polynomial.legendre.leggauss(4)
    a, b = sol.x[:-1, None], sol.x[1:, None]
    S = 0.5 * (a + b) + 0.5 * (b - a) * g
    dtheta = sol.sol(S.ravel())[1].reshape(S.shape)
    return float(np.sum(0.5 * (b - a) * w * 0.5 * dtheta**2))


def bvp_reference(load):
    """The same quantities from solve_bvp (tol 1e-10, 401-node start, linear-beam-shaped guess)."""
    S = np.linspace(0.0, 1.0, 401)
    a = min(0.5 * load, 1.2)  # tip angle of the guess: linear theory, capped below π/2
    guess = np.vstack([a * (2 * S - S**2), 2 * a * (1 - S), S, a * (S**2 - S**3 / 3)])
    sol = solve_bvp(lambda s, y: rhs(s, y, load), bc, S, guess, tol=1e-10, bc_tol=1e-13,
                    max_nodes=200000)
    assert sol.status == 0, sol.message
    tip = sol.sol(1.0)
    return {"tip_x_over_L": tip[2], "tip_z_over_L": tip[3], "tip_angle": tip[0],
            "energy_normalized": bending_energy(sol),
            "root_moment_normalized": sol.sol(0.0)[1] / load}


@pytest.mark.parametrize("load", LOADS)
def test_closed_form_matches_solve_bvp(load):
    exact, ref = elastica_cantilever(load), bvp_reference(load)
    err = max(abs(exact[k] - ref[k]) for k in KEYS)
    # the quantities are O(1) (energy 1.8 at load 10); solve_bvp at tol=1e-10 on 401 nodes
    # agrees to ≤ 3e-14 as measured, so 1e-8 leaves the collocation error orders of room while
    # a wrong term, factor or branch in the closed form would show far above it
    assert err < 1e-8, f"load {load}: max |closed form − solve_bvp| = {err:.2e}"


@pytest.mark.parametrize("load", (1e-3, 1e-2, 1e-1))
def test_small_load_is_linear_beam_theory(load):
    z = elastica_cantilever(load)["tip_z_over_L"]
    rel = z / (load / 3.0) - 1.0
    # linear theory z/L = load/3 is off by O(load²): the perturbation series θ = λθ1 + λ³θ3
    # gives z/L = λ/3 − 4λ³/105 + O(λ⁵), i.e. rel = −(4/35) λ² + O(λ⁴)
    assert abs(rel) <= 0.12 * load**2
    # the O(λ⁴) remainder has coefficient ≈ 0.024, so λ⁴ bounds it; at load 1e-3 this asks for
    # 1e-12 relative in z, which a Legendre K − F, E − E(φ0) evaluation (≈ 5e-11 there) misses
    assert abs(rel + 4.0 / 35.0 * load**2) <= load**4


def test_zero_load_is_the_straight_rod():
    out = elastica_cantilever(0.0)
    assert out == {"tip_x_over_L": 1.0, "tip_z_over_L": 0.0, "tip_angle": 0.0,
                   "energy_normalized": 0.0, "root_moment_normalized": 1.0}
