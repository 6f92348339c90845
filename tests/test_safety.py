"""Nothing runs what a user's file says: files are data, outputs stay under --out, and a
scheduler is contacted only when the user names one."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

SCRIPT = """
import sys
from hexavoid.cli import main
code = main(sys.argv[1:])
print("CODE", code)
print("DISTRIBUTED", "distributed.client" in sys.modules)
"""


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", SCRIPT, *args], cwd=cwd, capture_output=True, text=True,
        timeout=300, check=False,
    )  # fmt: skip


def test_code_in_a_scenario_is_data_and_outputs_stay_under_out(tmp_path: Path) -> None:
    canary = tmp_path / "pwned"
    evil = tmp_path / "evil.toml"
    evil.write_text(
        f'name = "__import__(\\"os\\").system(\\"touch {canary}\\")"\n'
        "duration_s = 1.0\n"
        '[guidance]\nalgorithm = "none"\n'
    )
    work = tmp_path / "cwd"
    work.mkdir()
    proc = _run(["run", str(evil), "--out", str(tmp_path / "out"), "--no-plots"], work)
    assert "CODE 0" in proc.stdout, proc.stderr
    assert not canary.exists()
    assert list(work.iterdir()) == []  # nothing written outside --out
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["summary.json", "trace.parquet"]


def test_a_local_campaign_never_loads_the_dask_client(tmp_path: Path) -> None:
    proc = _run(["campaign", "sim3", "--n", "2", "--workers", "1", "--out",
                 str(tmp_path / "c"), "--no-plots", "--no-progress",
                 "--set", "base.duration_s=2.0"], tmp_path)  # fmt: skip
    assert "CODE 0" in proc.stdout, proc.stderr
    assert "DISTRIBUTED False" in proc.stdout
