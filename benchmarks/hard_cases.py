"""Benchmark: the hard-case suite (tests/hard_cases/*.toml), one run per case, tabulated.

For each case: the result against its [expect] (PASS / FAIL, and how the run ended), Newton
iterations (of the converged steps, and with the failed attempts), load steps, retries, the
fixes the run needed (halved increments, relaxation, saddles left), the wall time and, for a
run that stopped, the SNES reason, the step and the message.  Same files and same checks as
tests/test_hard_cases.py (imported from there).

    .venv/bin/python benchmarks/hard_cases.py [--out benchmarks/results/hard_cases.json] [CASE ...]
"""
import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from common import write_results  # noqa: E402
import test_hard_cases as hard  # noqa: E402

FAILED_ATTEMPT = re.compile(r"failed \((\w+), (\d+) iterations")


def row_of(res):
    """The table row of one run_case result, with its check's verdict."""
    t0 = time.perf_counter()
    try:
        verdict, detail = "PASS", hard.check_outcome(res)
    except AssertionError as err:
        verdict, detail = "FAIL", str(err).splitlines()[0][:400]
    except Exception as err:  # a check that cannot run is a failure too
        verdict, detail = "FAIL", f"{type(err).__name__} in the check: {err}"[:400]
    check_time = time.perf_counter() - t0
    s = res["summary"] or {}
    rows = s.get("observables", [])
    failed = [(m.group(1), int(m.group(2))) for line in res["log"]
              for m in [FAILED_ATTEMPT.search(line)] if m]
    out = {
        "case": res["name"],
        "expected": " or ".join(k for k in ("converges", "stops") if res["expect"].get(k)),
        "result": verdict,
        "outcome": res["outcome"],
        "detail": detail,
        "newton_iterations": s.get("newton_iterations", 0),
        "newton_iterations_with_failed_attempts": s.get("newton_iterations", 0)
        + sum(n for _, n in failed),
        "newton_per_step": [r["newton_iterations"] for r in rows],
        "load_steps": s.get("load_steps", 0),
        "retries": sum(r.get("retries", 0) for r in rows),  # halvings before converged steps
        "failed_attempts": len(failed),  # every failed Newton solve, the last ones of a stop too
        "fixes": hard.fixes(s, res["log"]),
        "wall_time_s": round(res["wall_time_s"], 3),  # the run (JIT, solve, outputs)
        "check_time_s": round(check_time, 3),  # the check (e.g. an independent solve_bvp)
    }
    if res["error"]:
        out["error_type"], out["message"] = res["error_type"], res["error"]
    if s.get("failure"):
        out["failure"] = s["failure"]
    if "non_finite" in s:
        out["non_finite"] = s["non_finite"]
    measured = list(hard.MEASURED)
    if measured:
        out["worst_error_over_tol"] = max(
            max(v for k, v in m.items() if k not in ("what", "tol")) / m["tol"] for m in measured)
    hard.MEASURED.clear()
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "hard_cases.json"))
    p.add_argument("cases", nargs="*", help="case names (file stems); default: all")
    args = p.parse_args()
    paths = [c for c in hard.CASES if not args.cases or c.stem in args.cases]
    table, t0 = [], time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for path in paths:
            hard.MEASURED.clear()
            res = hard.run_case(path, Path(tmp) / path.stem)
            table.append(row_of(res))
            r = table[-1]
            print(f"{r['case']:48s} {r['result']:4s} {r['outcome']:10s} newton {r['newton_iterations']:4d}"
                  f" ({r['newton_iterations_with_failed_attempts']:4d} with failed)  steps {r['load_steps']:3d}"
                  f"  retries {r['retries']:3d}  failed {r['failed_attempts']:3d}  {r['wall_time_s']:7.2f} s  {', '.join(r['fixes']) or '-'}",
                  flush=True)
    total = time.perf_counter() - t0
    print()
    width = max(len(r["case"]) for r in table)
    print(f"{'case':{width}s}  result  expected             outcome      newton  steps  retries  failed"
          "  time [s]  fixes")
    for r in table:
        print(f"{r['case']:{width}s}  {r['result']:6s}  {r['expected']:19s}  {r['outcome']:11s}  "
              f"{r['newton_iterations']:6d}  {r['load_steps']:5d}  {r['retries']:7d}  {r['failed_attempts']:6d}  "
              f"{r['wall_time_s']:8.2f}  {', '.join(r['fixes']) or '-'}")
    print()
    for r in table:
        if r["result"] == "FAIL":
            print(f"FAIL {r['case']}: {r['detail']}")
    passed = sum(r["result"] == "PASS" for r in table)
    print(f"\n{passed} of {len(table)} cases pass; total wall time {total:.1f} s")
    write_results(args.out, {"cases": table, "passed": passed, "total": len(table),
                             "wall_time_s": total})


if __name__ == "__main__":
    main()
