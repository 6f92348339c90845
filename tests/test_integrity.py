"""A campaign folder's integrity, through the real command line: one writer, a store that
proves what it holds (and is repaired to the rows of a clean run), a folder that is someone
else's left alone, and workers that die or schedulers that never answer."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pyarrow.dataset as ds
import pytest

from hexavoid.cli import main
from hexavoid.outdir import writer_lock

SEED = 5
N = 8
SETS = ["--set", "base.duration_s=12"]  # the encounters are over well before (t_go <= 7.2 s)
QUIET = ["--no-plots", "--no-progress"]


def _cli(out: Path, *more: str) -> list[str]:
    return ["campaign", "sim3", "--n", str(N), "--seed", str(SEED), "--out", str(out),
            *SETS, *QUIET, *more]  # fmt: skip


def _subprocess(args: list[str]) -> list[str]:
    return [sys.executable, "-m", "hexavoid.cli", *args]


def _rows(out: Path) -> list[dict[str, object]]:
    """Every stored row but its timing, sorted (NaN compares equal through the JSON text)."""
    table = ds.dataset(out / "runs.parquet", format="parquet").to_table()
    table = table.drop_columns(["wall_time_s"]).sort_by([("index", "ascending"),
                                                         ("algorithm", "ascending")])  # fmt: skip
    rows: list[dict[str, object]] = json.loads(json.dumps(table.to_pylist()))
    return rows


def _one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hexavoid: error: "), err
    return err


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A clean campaign of N scenarios, two per batch."""
    out = tmp_path_factory.mktemp("clean") / "c"
    assert main(_cli(out, "--workers", "2", "--batch-size", "2")) == 0
    return out


@pytest.fixture
def copy(clean: Path, tmp_path: Path) -> Path:
    out = tmp_path / "c"
    shutil.copytree(clean, out)
    return out


def _parts(out: Path) -> list[Path]:
    return sorted((out / "runs.parquet").glob("part-*.parquet"))


def _flip_a_byte(out: Path) -> str:
    part = _parts(out)[1]
    data = bytearray(part.read_bytes())
    data[len(data) // 2] ^= 0x01
    part.write_bytes(bytes(data))
    return part.name


def _truncate(out: Path) -> str:
    part = _parts(out)[2]
    part.write_bytes(part.read_bytes()[: part.stat().st_size // 2])
    return part.name


def _copy_a_batch(out: Path) -> str:
    shutil.copy(_parts(out)[0], out / "runs.parquet" / "part-0000000000 (copy).parquet")
    return "part-0000000000 (copy).parquet"


def _record_an_overlap(out: Path) -> str:
    """A copied batch recorded in the ledger as if a second writer had written it."""
    first = _parts(out)[0]
    shutil.copy(first, out / "runs.parquet" / "part-9999999999.parquet")
    lines = (out / "batches.jsonl").read_text().splitlines()
    held = {record["file"]: record for record in map(json.loads, lines)}
    record = {**held[first.name], "file": "part-9999999999.parquet"}
    with open(out / "batches.jsonl", "a") as f:
        f.write(json.dumps(record) + "\n")
    return "part-9999999999.parquet"


def _stray_file(out: Path) -> str:
    (out / "runs.parquet" / "notes.txt").write_text("my notes\n")
    return "notes.txt"


@pytest.fixture(scope="module")
def foreign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A batch of a campaign with another seed, the same batch name as one of ours."""
    out = tmp_path_factory.mktemp("foreign") / "c"
    argv = _cli(out, "--workers", "1", "--batch-size", "2", "--n", "2")
    argv[argv.index("--seed") + 1] = str(SEED + 1)
    assert main(argv) == 0
    return _parts(out)[0]


@pytest.mark.parametrize(
    ("damage", "needle"),
    [
        (_flip_a_byte, "SHA-256 differs"),
        (_truncate, "SHA-256 differs"),
        (_copy_a_batch, "not recorded"),
        (_record_an_overlap, "holds scenarios that part-0000000000.parquet holds too"),
        (_stray_file, "not recorded"),
        ("foreign", "SHA-256 differs"),
    ],
)
def test_a_damaged_store_is_refused_then_repaired_to_the_clean_rows(
    capsys, clean, copy, foreign, damage, needle
):  # type: ignore[no-untyped-def]
    if damage == "foreign":
        shutil.copy(foreign, copy / "runs.parquet" / foreign.name)
        name = foreign.name
    else:
        name = damage(copy)
    summary_before = (copy / "summary.json").read_text()
    err = _one_line_error(capsys, _cli(copy))
    assert f"runs.parquet/{name}: " in err and needle in err and "--repair" in err
    assert (copy / "summary.json").read_text() == summary_before  # nothing changed
    assert main(_cli(copy, "--repair")) == 0
    assert f"set aside {name}" in capsys.readouterr().err
    assert (copy / "set-aside" / name).is_file()
    assert _rows(copy) == _rows(clean)
    assert main(_cli(copy)) == 0  # and the repaired folder resumes as a clean one


@pytest.mark.parametrize(
    ("damage", "needle"),
    [(_flip_a_byte, "changed while the campaign ran"),
     (_stray_file, "appeared while the campaign ran")],
)  # fmt: skip
def test_the_summary_is_computed_from_checked_bytes(copy, damage, needle):  # type: ignore[no-untyped-def]
    """A batch changed, or a file added, after the store was checked (while the campaign
    ran) is refused when the rows are read for the summary or the figures."""
    from hexavoid.campaign.store import CampaignStore
    from hexavoid.errors import UserError

    store = CampaignStore.existing(copy)
    assert store.read(["collided"], N).num_rows == 3 * N
    name = damage(copy)
    with pytest.raises(UserError, match=f"{re.escape(name)}: {needle}.*--repair"):
        store.read(["collided"], N)


_HOLD = """
import sys
from pathlib import Path
from hexavoid.outdir import writer_lock
with writer_lock(Path(sys.argv[1]), "campaign"):
    print("held", flush=True)
    sys.stdin.read()
"""


def test_a_held_folder_is_refused_naming_its_holder(capsys, copy):  # type: ignore[no-untyped-def]
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(copy)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        err = _one_line_error(capsys, _cli(copy))
        assert f"in use by hexavoid campaign (pid {holder.pid} on " in err
    finally:
        holder.communicate("")  # the holder ends: the kernel releases its lock
    assert main(_cli(copy)) == 0


@pytest.mark.slow
def test_two_campaigns_started_together_leave_the_clean_rows(clean, tmp_path):  # type: ignore[no-untyped-def]
    out = tmp_path / "c"
    argv = _subprocess(_cli(out, "--workers", "1", "--batch-size", "1"))
    procs = [subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]  # fmt: skip
    done = [p.communicate(timeout=300) for p in procs]
    codes = sorted(p.returncode for p in procs)
    assert codes in ([0, 0], [0, 2]), done
    for proc, (_, err) in zip(procs, done, strict=True):
        if proc.returncode == 2:
            assert "is in use by hexavoid campaign (pid" in err and err.count("\n") == 1
    assert _rows(out) == _rows(clean)  # no row twice, none missing


@pytest.mark.slow
def test_a_worker_killed_mid_campaign_is_replaced(clean, tmp_path):  # type: ignore[no-untyped-def]
    out = tmp_path / "c"
    proc = subprocess.Popen(_subprocess(_cli(out, "--workers", "2", "--batch-size", "1")),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not _parts(out):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.005)
        with open(f"/proc/{proc.pid}/task/{proc.pid}/children", encoding="ascii") as f:
            workers = [int(c) for c in f.read().split()]
        os.kill(workers[0], signal.SIGKILL)  # as the kernel's OOM killer would
        stored_at_kill = len(_parts(out))
        _, err = proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert stored_at_kill < N  # killed mid-campaign
    assert _rows(out) == _rows(clean)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_failed"] == 0 and summary["n_scenarios"] == N


def _kills_its_worker_on_3(spec, seed, indices):  # type: ignore[no-untyped-def]
    """A batch function whose worker dies, by a real SIGKILL, whenever it flies scenario 3."""
    from hexavoid.campaign.batch import run_batch

    if 3 in indices:
        os.kill(os.getpid(), signal.SIGKILL)
    return run_batch(spec, seed, indices)


@pytest.mark.slow
def test_a_scenario_that_kills_every_worker_is_isolated_and_recorded(clean, tmp_path):  # type: ignore[no-untyped-def]
    import numpy as np

    from hexavoid.campaign.dispatch import WORKER_DIED, execute, local_backend
    from hexavoid.campaign.progress import Progress
    from hexavoid.campaign.spec import load_campaign_spec
    from hexavoid.campaign.store import CampaignStore

    spec = load_campaign_spec("sim3", [SETS[1]])
    out = tmp_path / "c"
    with writer_lock(out, "campaign"):
        store = CampaignStore.open(out, spec, SEED)
        with local_backend(2) as backend, Progress("t", N, 0, enabled=False) as bar:
            execute(spec, SEED, np.arange(N), store, backend, 4, bar, fly=_kills_its_worker_on_3)
    rows = _rows(out)
    assert [r["error"] for r in rows if r["index"] == 3] == [WORKER_DIED] * 3
    assert [r for r in rows if r["index"] != 3] == [r for r in _rows(clean) if r["index"] != 3]


@pytest.fixture
def silent_peer() -> Iterator[str]:
    """A TCP server that accepts every connection and never says a word."""
    server = socket.create_server(("127.0.0.1", 0))
    held: list[socket.socket] = []
    threading.Thread(target=lambda: [held.append(server.accept()[0]) for _ in iter(int, 1)],
                     daemon=True).start()  # fmt: skip
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()


@pytest.fixture
def babbling_peer() -> Iterator[str]:
    """A TCP server that answers every connection with a line of HTTP and hangs up."""
    server = socket.create_server(("127.0.0.1", 0))

    def serve() -> None:
        while True:
            conn = server.accept()[0]
            conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n" * 64)
            conn.close()

    threading.Thread(target=serve, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()


@pytest.mark.parametrize(("peer", "needle"), [("silent_peer", "no answer within"),
                                              ("babbling_peer", "")])  # fmt: skip
@pytest.mark.slow
def test_a_scheduler_that_never_answers_or_babbles_is_exit_2(request, tmp_path, peer, needle):  # type: ignore[no-untyped-def]
    address = request.getfixturevalue(peer)
    args = ["campaign", "sim3", "--n", "2", "--scheduler", address, "--out",
            str(tmp_path / "c"), *QUIET]  # fmt: skip
    done = subprocess.run(_subprocess(args), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert f"--scheduler {address}: {needle}" in done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr


def test_workers_are_bounded_and_never_outnumber_the_scenarios(capsys, tmp_path):  # type: ignore[no-untyped-def]
    from hexavoid.forking import usable_cores

    too_many = str(4 * usable_cores() + 1)
    assert "--workers" in _one_line_error(capsys, _cli(tmp_path / "a", "--workers", too_many))
    argv = _cli(tmp_path / "b", "--workers", str(4 * usable_cores()))
    argv[argv.index("--n") + 1] = "2"
    assert main(argv) == 0
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["workers"] == 2
    huge = _cli(tmp_path / "c")
    huge[huge.index("--n") + 1] = str(2**63 - 1)
    assert "--n" in _one_line_error(capsys, huge)
