"""Runs the picture checks (picture_checks.py) in a child pytest process.

VTK's wheel and Debian's dolfinx/PETSc load different C++ runtimes; once dolfinx is imported
(as other test modules do), VTK's scalar bar aborts the process.  fem_ribbon renders in a
child process for the same reason (fem_ribbon.results.render_process).
"""
import subprocess
import sys
from pathlib import Path


def test_picture_checks_in_child_process():
    checks = Path(__file__).with_name("picture_checks.py")
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(checks)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert " passed" in r.stdout and "failed" not in r.stdout
