"""benchmarks/speed_error.py --quick on the helix: the document has its tables and the fitted
rates of the centre-line error are the interpolation orders k + 1 (2 for P1, 3 for P2)."""
import json
import os
import subprocess
import sys

from conftest import ROOT


def test_speed_error_quick_helix(tmp_path):
    doc = tmp_path / "performance.md"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "speed_error.py"), "--quick",
                        "--cases", "helix", "--out-dir", str(tmp_path), "--doc", str(doc)],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    data = json.loads((tmp_path / "speed_error.json").read_text())
    helix = data["cases"]["helix"]
    rates = helix["fitted_rates"]
    assert abs(rates["P1"] - 2.0) < 0.3 and abs(rates["P2"] - 3.0) < 0.3, rates
    assert all(row["reused"] for row in helix["rows"])  # the warm solve compiled nothing
    text = doc.read_text()
    for heading in ("## Machine", "## Which discretisation reaches an error fastest", "## helix"):
        assert heading in text
    table = [line for line in text.splitlines() if line.startswith("| P2 |")]
    assert len(table) == len([row for row in helix["rows"] if row["disc"] == "P2"]) == 3
    assert (tmp_path / "speed_error_helix.png").stat().st_size > 0
