"""Nothing runs what a user's file says: files are data, outputs stay under --out, and a
scheduler is contacted only when the user names one."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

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


@pytest.mark.slow
def test_code_in_a_scenario_is_data_and_outputs_stay_under_out(tmp_path: Path) -> None:
    # the name holds no path (a tmp path's length grows with pytest's counter, and the name
    # has a 100-character limit): the code would touch "pwned" in the command's folder
    work = tmp_path / "cwd"
    work.mkdir()
    canary = work / "pwned"
    evil = tmp_path / "evil.toml"
    evil.write_text(
        'name = "__import__(\\"os\\").system(\\"touch pwned\\")"\n'
        "duration_s = 1.0\n"
        '[guidance]\nalgorithm = "none"\n'
    )
    proc = _run(["run", str(evil), "--out", str(tmp_path / "out"), "--no-plots"], work)
    assert "CODE 0" in proc.stdout, proc.stderr
    assert not canary.exists()
    assert list(work.iterdir()) == []  # nothing written outside --out
    written = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert written == [".hexavoid.lock", "summary.json", "trace.parquet", "tracks.parquet"]


@pytest.mark.slow
def test_a_local_campaign_never_loads_the_dask_client(tmp_path: Path) -> None:
    proc = _run(["campaign", "sim3", "--n", "2", "--workers", "1", "--out",
                 str(tmp_path / "c"), "--no-plots", "--no-progress",
                 "--set", "base.duration_s=2.0"], tmp_path)  # fmt: skip
    assert "CODE 0" in proc.stdout, proc.stderr
    assert "DISTRIBUTED False" in proc.stdout


def _small_files(limit_bytes: int) -> None:
    """In the child: writes past ``limit_bytes`` fail with EFBIG, as on a full disk."""
    import resource
    import signal

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))


@pytest.mark.slow
def test_a_write_that_fails_midway_is_one_clear_line(tmp_path: Path) -> None:
    """A real write refused by the kernel while the campaign stores its first batch."""
    out = tmp_path / "c"
    proc = subprocess.run(
        [sys.executable, "-m", "hexavoid.cli", "campaign", "sim3", "--n", "2", "--workers", "1",
         "--out", str(out), "--no-plots", "--no-progress", "--set", "base.duration_s=2.0"],
        capture_output=True, text=True, timeout=300, check=False,
        preexec_fn=lambda: _small_files(6000),
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "cannot write" in proc.stderr and "File too large" in proc.stderr
