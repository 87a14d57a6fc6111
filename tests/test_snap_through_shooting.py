"""The shooting reference of the lateral snap-through (benchmarks/snap_through_shooting.py): the
Sadowsky jump law against its forward law, the d = 0 arch against the clamped elastica's closed
form, and the rod's pitchfork against the FE's converged d_b."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import snap_through_shooting as st  # noqa: E402

EPS = np.finfo(float).eps


def test_jump_law_inverts_sadowsky_on_the_convex_branch():
    """strains(M) inverts M = de/domega for |eta| <= 1, and e = (|M| + |M1|)^2 / (8 B)."""
    law = st.Sadowsky(b=0.7)
    rng = np.random.default_rng(3)
    for _ in range(200):
        w1 = rng.choice([-1, 1]) * rng.uniform(0.1, 5.0)
        w3 = w1 * rng.uniform(-1.0, 1.0)
        m1, m3 = law.moments([w1, 0.0, w3])
        om = np.asarray(law.strains(np.array([m1, 0.3, m3]), np.sign(w1)))
        assert om[1] == 0.0
        assert np.allclose(om[[0, 2]], [w1, w3], rtol=1e3 * EPS, atol=0)
        h = (np.hypot(m1, m3) + abs(m1)) ** 2 / (8 * law.b)
        assert law.energy_density(om) == pytest.approx(h, rel=1e3 * EPS)


def test_fixed_side_law_covers_eta_above_one_and_is_convex():
    """With the side s kept, strains(M, s) inverts the forward law also where s M1 < 0 (|eta| > 1,
    the continuation without clamp jumps), and h_s = (|M| + s M1)^2 / (8 B) is convex."""
    law = st.Sadowsky(b=1.0)
    rng = np.random.default_rng(5)
    h = lambda M, s: (np.hypot(M[0], M[2]) + s * M[0]) ** 2 / 8.0
    for _ in range(200):
        M, N = rng.normal(size=3), rng.normal(size=3)
        om = np.asarray(law.strains(M, 1.0))
        assert om[0] > 0 and (abs(om[2]) > om[0]) == (M[0] < 0)
        # M1 = B omega1 (1 - eta^4): round-off grows like eta^4 where M1 ~ -|M| (omega -> 0)
        tol = 1e3 * EPS * (1 + (om[2] / om[0]) ** 4) * np.hypot(M[0], M[2])
        assert np.allclose(law.moments(om), M[[0, 2]], rtol=0, atol=tol)
        assert h((M + N) / 2, 1.0) <= (h(M, 1.0) + h(N, 1.0)) / 2 + 10 * EPS


def test_jump_at_m1_zero_has_continuous_hamiltonian():
    """At M1 = 0 the two sides are eta = +-1, each side's forward law gives back M, [H] = 0."""
    law = st.Sadowsky(b=1.3)
    M = np.array([0.0, -2.0, 0.9])
    plus, minus = (np.asarray(law.strains(M, side)) for side in (1.0, -1.0))
    assert plus[0] == pytest.approx(-minus[0]) and plus[2] == minus[2]
    assert abs(plus[0]) == pytest.approx(abs(plus[2]), rel=10 * EPS)
    for om in (plus, minus):
        assert np.allclose(law.moments(om), M[[0, 2]], atol=10 * EPS * abs(M[2]))
    # H = e - M . omega = -e (e is 2-homogeneous): [H] = 0 means e continuous
    e = [law.energy_density(om) for om in (plus, minus)]
    assert e[0] == pytest.approx(e[1], rel=10 * EPS)
    assert e[0] == pytest.approx(0.5 * M @ plus, rel=10 * EPS)


def test_shooting_reproduces_the_clamped_elastica_arch():
    """d = 0: the closed-form arch closes the shooting to the integrator's tolerance, with its
    energy, and Sadowsky's jump events sit at its inflections L/4, 3L/4 (zero-size jumps)."""
    m0, n, energy = st.elastica_arch()
    u = np.concatenate([m0, n])
    assert np.linalg.norm(st.residual(u, 0.0, st.ROD)) < 1e-9
    assert st.shoot(u, st.ROD)[0][10] == pytest.approx(energy, rel=1e-10)
    y, jumps, _ = st.shoot(u, st.SADOWSKY)
    assert [S for S, _, _ in jumps] == pytest.approx([0.25, 0.75], abs=1e-9)
    assert y[10] == pytest.approx(energy, rel=1e-10)  # planar: Sadowsky's energy is B omega1^2/2


# the rod's main branch at its pitchfork d = 0.2143051 (shooting, rounded): a Newton guess only
U_DB = [9.69703, 1.36537, 18.20333, -26.91645, 38.29792, 0.0]
D_B_FE, D_B_FE_ERROR = 0.214305, 3e-6


def test_rod_pitchfork_agrees_with_the_fe_threshold():
    """sign(det J) changes between d_b -+ 2 x its FE error bar: the shooting's first singular
    point agrees with the FE's converged d_b = 0.214305 +- 3e-6."""
    lo, hi = D_B_FE - 2 * D_B_FE_ERROR, D_B_FE + 2 * D_B_FE_ERROR
    u, J = st.solve(np.array(U_DB), lo, st.ROD)
    # the branch's tangent du/dd = -J^{-1} dF/dd predicts the other end's solution
    u2, J2 = st.solve(u - (hi - lo) * np.linalg.solve(J, st.DF_DD), hi, st.ROD, J=J)
    assert np.sign(np.linalg.det(J)) != np.sign(np.linalg.det(J2))
    # the symmetric branch has n_z = 0; n_z is the null mode's component, so |F| / sigma_min
    # (sigma_min ~ 1e-6 here) sets its error
    assert abs(u[5]) < 1e-6 and abs(u2[5]) < 1e-6
