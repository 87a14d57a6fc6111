"""Benchmark: the default slope of rectangular Wunderlich ribbons, "direct" against "tanh".

Every scene of tests/hard_cases/ (and the demos' scenes given on the command line) that the
dependent default changes (fem_ribbon.scene_rules._slope_default: mesh.eta_slope unset, a
rectangular Wunderlich ribbon at degree <= 2) is run twice, with scene_rules.SLOPE_DEFAULT =
"direct" and "tanh": its [expect] verdict (tests/test_hard_cases.py), how it ended, the energy,
the steps, Newton iterations, retries, the final negative count and the wall time.

    .venv/bin/python benchmarks/eta_slope_default.py [--out benchmarks/results/eta_slope_default.json] [CASE ...]
"""
import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from common import write_results  # noqa: E402
import test_hard_cases as hard  # noqa: E402
from fem_ribbon import scene_rules  # noqa: E402
from fem_ribbon.scene import scene_from_dict  # noqa: E402


def affected(path):
    """Whether the slope default changes the scene of hard case `path`."""
    raw, _ = hard.load_case(path)
    try:
        s = scene_from_dict(raw)
    except Exception:
        return False
    fallback = s.model_choice.fallback if s.model_choice and s.model_choice.check_after else None
    return any(x is not None and x.resolved_defaults is not None
               and "mesh.eta_slope" in x.resolved_defaults.keys
               and not scene_rules.is_closed_band(x) for x in (s, fallback))


def one(path, slope):
    """The row of one run of `path` with the default slope `slope`."""
    scene_rules.SLOPE_DEFAULT = slope
    with tempfile.TemporaryDirectory() as out:
        res = hard.run_case(path, out)
        try:
            hard.check_outcome(res)
            verdict = "PASS"
        except AssertionError as err:
            verdict = "FAIL: " + str(err).splitlines()[0][:300]
    s = res["summary"] or {}
    rows = s.get("observables", [])
    return {"slope": slope, "verdict": verdict, "outcome": res["outcome"],
            "model": (s.get("model") or {}).get("used"), "energy": s.get("energy"),
            "t_last": rows[-1]["t"] if rows else None, "steps": len(rows),
            "newton_iterations": s.get("newton_iterations"),
            "retries": sum(r.get("retries", 0) for r in rows),
            "negative": (s.get("stability") or {}).get("negative"),
            "wall_time_s": round(res["wall_time_s"], 3),
            "error": (res["error"] or "")[:300]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "eta_slope_default.json"))
    a = ap.parse_args()
    paths = [p for p in hard.CASES if not a.cases or p.stem in a.cases]
    rows = []
    for path in paths:
        scene_rules.SLOPE_DEFAULT = "tanh"
        if not affected(path):
            continue
        pair = [one(path, slope) for slope in ("direct", "tanh")]
        for r in pair:
            print(f"{path.stem:50s} {r['slope']:6s} {r['verdict'][:40]:40s} {r['outcome']:10s} "
                  f"E={r['energy']} t={r['t_last']} its={r['newton_iterations']} "
                  f"retries={r['retries']} neg={r['negative']} {r['wall_time_s']} s", flush=True)
        rows.append({"case": path.stem, "direct": pair[0], "tanh": pair[1]})
    write_results(a.out, {"cases": rows, "note": "wall times under load (2 shared cores)"})


if __name__ == "__main__":
    main()
