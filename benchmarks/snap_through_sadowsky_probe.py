"""Where Sadowsky's strip changes the sign of omega1 near the inflection S = L/4 of the arch, by
natural-parameter steps in d (no stability): with the slope, the jump at each node where
omega1 changes sign (omega1, omega3 either side and [H]/(E/2L), snap_through_sadowsky.jumps);
with the angle, the sign changes of omega1 inside elements (S, position in the element,
omega3 L, mu either side, theta) and of mu.  benchmarks/results/snap_through_sadowsky.md, section 1.
    PYTHONPATH=$PWD:$PWD/benchmarks /work/main/.venv/bin/python benchmarks/snap_through_sadowsky_probe.py slope 24
"""
import sys

import numpy as np

from common import run_or_stop, second_stage
from snap_through_sadowsky import jumps, scenes


def main():
    variable, N = sys.argv[1], int(sys.argv[2])
    short, second, scale = scenes(variable, N, 1.0)
    arch, _ = run_or_stop(short)
    fm, solver, sampler, problem = second_stage(arch, second)
    S = np.linspace(0.0, 0.5, 2401)
    for d in np.arange(0.02, 0.2401, 0.02):
        problem.set_parameter(d / scale)
        ok, *_ = solver.solve()
        row = [variable, N, round(d, 3), ok, round(sampler.energy() / 0.05, 4)]
        if variable == "slope":
            row.append([(round(j["S"], 4), [round(x, 2) for x in j["omega1_L"]],
                         [round(x, 2) for x in j["omega3_L"]], round(j["H_jump_over_e"], 3))
                        for j in jumps(sampler, fm) if j["S"] < 0.5])
        else:
            v = sampler.at(S, names=("x", "q", "omega", "theta", "mu"))
            w1, w3, th, mu = v["omega"][:, 0], v["omega"][:, 2], v["theta"][:, 0], v["mu"][:, 0]
            row.append([(round(S[i], 4), round((S[i] * N) % 1, 2), round(w3[i], 2),
                         round(mu[i], 2), round(mu[i + 1], 2), round(th[i], 2))
                        for i in np.flatnonzero(np.diff(np.sign(w1)))])
            row.append(["mu changes sign at", [round(S[i], 4) for i in np.flatnonzero(np.diff(np.sign(mu)))]])
        print(*row)


if __name__ == "__main__":
    main()
