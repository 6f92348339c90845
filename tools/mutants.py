#!/usr/bin/env python3
"""Mutation check: does the test suite catch a wrong rule?

Each mutant in ``tools/mutants.toml`` (id, file, the exact original text, its replacement, a
one-line description, optionally test files to run first) is one plausible bug. For each one,
alone, this script

1. copies the working tree (not .git, .venv, caches, numba's .nbi/.nbc) to a new temporary
   folder and replaces the original text, which must occur exactly once in the file (else
   the whole list is refused: it cannot silently rot as the code changes);
2. compiles cold: ``NUMBA_CACHE_DIR`` is a new empty folder per mutant, since numba's cache
   does not notice an edit of a compiled function in another module;
3. runs ``python -m pytest -x -p no:cacheprovider`` in the copy: the mutant's listed tests
   first, then the tests that import the mutated module, then the rest of ``tests/``. The copy
   is what the tests import: ``PYTHONPATH`` starts with the copy's ``src`` and a
   ``sitecustomize`` there drops the editable install's path (hexavoid is a namespace
   package, whose portions would otherwise merge), for pytest and every process it starts; a
   pytest plugin then checks that every ``hexavoid`` module loaded comes from the copy, and
   stops the run (status "error") if one does not. ``--self-test`` proves it: a mutant that
   makes ``hexavoid.sim.result`` raise on import must be killed.

A mutant is "killed" when pytest fails (exit 1, or 2 for a collection error), "survived"
when the suite passes, "timeout" past ``--timeout``, "error" when pytest itself could not
run. The report is a table (id, file, result, seconds, the first failing test) on stdout and,
with ``--json PATH``, a JSON file. Exit status: 0 when every mutant was killed, 1 otherwise,
2 for a bad list or option.

Usage (from the repository root; ``make mutants`` runs the whole list with ``-j 2
--baseline``; it is not part of ``make test``)::

    .venv/bin/python tools/mutants.py --check            # validate the list only
    .venv/bin/python tools/mutants.py --list
    .venv/bin/python tools/mutants.py --only prop-prune-at-t_a mc-eq28-z-mirrored -j 2
    .venv/bin/python tools/mutants.py --self-test
    .venv/bin/python tools/mutants.py -j 2 --baseline --json mutants.json

``--baseline`` first runs the unmutated copy the same way and stops if it fails (a failing
suite would make every mutant look killed). ``--keep`` leaves the temporary copies (and each
run's ``pytest.log``) in place. ``HEXAVOID_UPDATE_GOLDEN`` and ``NUMBA_DISABLE_JIT`` are
removed from the runs' environment. The guard files are in ``tools/mutants_site/``.
Each mutant costs a cold compile (12-30 s) plus the suite up to its first failure; a survivor
costs the whole suite.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import tomllib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LIST = Path(__file__).resolve().with_name("mutants.toml")
_SKIP_ANYWHERE = {".git", ".venv", "venv", "__pycache__", ".pytest_cache", ".mypy_cache",
                  ".ruff_cache", ".hypothesis"}  # fmt: skip
_SKIP_SUFFIX = (".nbi", ".nbc", ".pyc", ".egg-info")
_SKIP_TOP = {"runs", "out", "paper-out", "build", "dist"}
_GUARD = "hexavoid_mutant_guard"  # tools/mutants_site/: the plugin and a sitecustomize


@dataclass(frozen=True)
class Mutant:
    id: str
    file: str
    original: str
    replacement: str
    description: str
    tests: tuple[str, ...] = ()


@dataclass
class Outcome:
    id: str
    file: str
    status: str  # killed | survived | timeout | error
    seconds: float
    killed_by: str = ""
    returncode: int | None = None
    first_tests: list[str] = field(default_factory=list)
    tail: str = ""


def load_mutants(path: Path = LIST, root: Path = ROOT) -> list[Mutant]:
    """The list, checked: ids unique, files there, each original exactly once in its file,
    a replacement that differs, listed test files there. Raises SystemExit(2) naming every
    problem."""
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    problems: list[str] = []
    mutants: list[Mutant] = []
    seen: set[str] = set()
    for k, entry in enumerate(data.get("mutant", [])):
        try:
            m = Mutant(**{**entry, "tests": tuple(entry.get("tests", ()))})
        except TypeError as err:
            problems.append(f"entry {k}: {err}")
            continue
        where = f"{m.id} ({m.file})"
        if m.id in seen:
            problems.append(f"{where}: id used twice")
        seen.add(m.id)
        target = root / m.file
        if not target.is_file():
            problems.append(f"{where}: no such file")
            continue
        count = target.read_text(encoding="utf-8").count(m.original)
        if count != 1:
            problems.append(f"{where}: original text occurs {count} times, not once: "
                            f"{m.original!r}")  # fmt: skip
        if m.replacement == m.original:
            problems.append(f"{where}: replacement equals the original")
        problems += [f"{where}: no test file {t}" for t in m.tests if not (root / t).is_file()]
        mutants.append(m)
    if not mutants and not problems:
        problems.append("no [[mutant]] entries")
    if problems:
        print(f"{path}: the list is refused:", *problems, sep="\n  ", file=sys.stderr)
        raise SystemExit(2)
    return mutants


def module_of(file: str) -> str:
    """``src/hexavoid/a/b.py`` -> ``hexavoid.a.b``."""
    parts = Path(file).with_suffix("").parts
    return ".".join(parts[1:] if parts[0] == "src" else parts)


def test_order(root: Path, m: Mutant | None) -> list[str]:
    """Test files: the mutant's own first, then those importing its module, then the rest."""
    every = sorted(str(p.relative_to(root)) for p in (root / "tests").glob("test_*.py"))
    if m is None:
        return every
    mod = module_of(m.file)
    pkg, _, leaf = mod.rpartition(".")
    imports = re.compile(rf"\b{re.escape(mod)}\b|from {re.escape(pkg)} import .*\b{leaf}\b")
    users = [t for t in every if imports.search((root / t).read_text(encoding="utf-8"))]
    return list(dict.fromkeys([*m.tests, *users, *every]))


def _ignore(top: Path) -> Callable[[str, list[str]], set[str]]:
    """shutil.copytree's ignore: caches and compiled code anywhere, outputs at the top."""

    def ignore(folder: str, names: list[str]) -> set[str]:
        skip = {n for n in names if n in _SKIP_ANYWHERE or n.endswith(_SKIP_SUFFIX)}
        if Path(folder).resolve() == top:
            skip |= {n for n in names if n in _SKIP_TOP}
        return skip

    return ignore


def prepare(m: Mutant | None, tmp_root: Path | None) -> Path:
    """A copy of the working tree with ``m`` applied, and the guard files beside it."""
    work = Path(tempfile.mkdtemp(prefix=f"hexavoid-mutant-{m.id if m else 'baseline'}-",
                                 dir=tmp_root))  # fmt: skip
    shutil.copytree(ROOT, work / "repo", ignore=_ignore(ROOT), symlinks=True)
    if m is not None:
        target = work / "repo" / m.file
        text = target.read_text(encoding="utf-8")
        assert text.count(m.original) == 1, m.id
        target.write_text(text.replace(m.original, m.replacement), encoding="utf-8")
    shutil.copytree(Path(__file__).resolve().with_name("mutants_site"), work / "guard")
    (work / "numba-cache").mkdir()
    return work


def _installed_sources() -> list[str]:
    """The folders this interpreter imports hexavoid from (the editable install's ``src``,
    which need not be this tree's when the script runs from another worktree)."""
    import importlib.util

    spec = importlib.util.find_spec("hexavoid")
    locations = spec.submodule_search_locations if spec is not None else None
    return [str(Path(p).parent) for p in (locations or [])]


def child_env(work: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in {"HEXAVOID_UPDATE_GOLDEN",
                                                              "NUMBA_DISABLE_JIT"}}  # fmt: skip
    src = work / "repo" / "src"
    env.update(
        PYTHONPATH=os.pathsep.join([str(src), str(work / "guard")]),
        HEXAVOID_MUTANT_DROP=os.pathsep.join([str(ROOT / "src"), *_installed_sources()]),
        HEXAVOID_MUTANT_SRC=str(src),
        NUMBA_CACHE_DIR=str(work / "numba-cache"), PYTHONDONTWRITEBYTECODE="1",
    )  # fmt: skip
    return env


def _killer(output: str) -> str:
    for line in output.splitlines():
        if line.startswith(("FAILED ", "ERROR ")):
            return line.strip()[:300]
    return ""


def run_one(m: Mutant | None, timeout_s: float, keep: bool, tmp_root: Path | None,
            tests: list[str] | None = None) -> Outcome:  # fmt: skip
    t0 = time.perf_counter()
    work = prepare(m, tmp_root)
    repo = work / "repo"
    order = tests or test_order(repo, m)
    cmd = [sys.executable, "-m", "pytest", "-x", "-rfE", "-p", "no:cacheprovider",
           "-p", _GUARD, *order]  # fmt: skip
    log = work / "pytest.log"
    rc: int | None
    with open(log, "w", encoding="utf-8") as out:
        proc = subprocess.Popen(cmd, cwd=repo, env=child_env(work), stdout=out,
                                stderr=subprocess.STDOUT, start_new_session=True)  # fmt: skip
        try:
            rc = proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            rc = None
    output = log.read_text(encoding="utf-8", errors="replace")
    status = ("timeout" if rc is None else "survived" if rc == 0
              else "killed" if rc in (1, 2) else "error")  # fmt: skip
    if not keep:
        shutil.rmtree(work, ignore_errors=True)
    return Outcome(
        id=m.id if m else "baseline", file=m.file if m else "", status=status,
        seconds=round(time.perf_counter() - t0, 1), killed_by=_killer(output) if rc else "",
        returncode=rc, first_tests=order[: len(m.tests) if m and m.tests else 1],
        tail="" if status in ("killed", "survived") else output[-2000:],
    )  # fmt: skip


def table(outcomes: list[Outcome]) -> str:
    rows = [("id", "file", "result", "time_s", "killed by")]
    for o in outcomes:
        by = o.killed_by.split(" - ")[0].removeprefix("FAILED ").removeprefix("ERROR ")
        rows.append((o.id, o.file.removeprefix("src/hexavoid/"), o.status, f"{o.seconds:.1f}", by))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=False)) + "  " + r[4]
                     for r in rows)  # fmt: skip


def self_test(timeout_s: float, tmp_root: Path | None) -> int:
    """A mutant that breaks every import of hexavoid.sim.result: it must be killed, with the
    copy's marker in the output, in the tests that import the module."""
    marker = "hexavoid mutant self-test: the mutated copy is what the tests import"
    text = (ROOT / "src/hexavoid/sim/result.py").read_text(encoding="utf-8")
    m = Mutant("self-test", "src/hexavoid/sim/result.py", text,
               text + f"\nraise ImportError({marker!r})\n", "breaks every import")  # fmt: skip
    work = prepare(m, tmp_root)
    env = child_env(work)
    probe = subprocess.run([sys.executable, "-c", "import hexavoid.sim.result"],
                           cwd=work / "repo", env=env, capture_output=True, text=True)  # fmt: skip
    shutil.rmtree(work, ignore_errors=True)
    o = run_one(m, timeout_s, False, tmp_root, tests=["tests/test_trace.py"])
    ok = marker in probe.stderr and str(work / "repo") in probe.stderr and o.status == "killed"
    print(f"self-test: import in the copy raised the marker: {marker in probe.stderr}; "
          f"pytest: {o.status} ({o.killed_by or o.tail[-300:]}) in {o.seconds:.1f} s")  # fmt: skip
    return 0 if ok else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--only", nargs="+", metavar="ID", help="run only these mutants")
    ap.add_argument("-j", "--jobs", type=int, default=1, help="mutants run at once (default 1)")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per mutant")
    ap.add_argument("--json", type=Path, metavar="PATH", help="also write the results here")
    ap.add_argument("--baseline", action="store_true", help="run the unmutated suite first")
    ap.add_argument("--keep", action="store_true", help="keep the temporary copies")
    ap.add_argument("--tmp", type=Path, help="where the copies go (default: the system's)")
    ap.add_argument("--check", action="store_true", help="only validate the list")
    ap.add_argument("--list", action="store_true", help="print the list and stop")
    ap.add_argument("--self-test", action="store_true", help="prove the copy is imported")
    a = ap.parse_args(argv)
    if a.jobs < 1:
        ap.error("-j must be at least 1")
    mutants = load_mutants()
    if a.check or a.list:
        for m in mutants if a.list else []:
            print(f"{m.id:32} {m.file.removeprefix('src/hexavoid/'):28} {m.description}")
        print(f"{len(mutants)} mutants, every original found exactly once", file=sys.stderr)
        return 0
    if a.self_test:
        return self_test(a.timeout, a.tmp)
    if a.only:
        unknown = sorted(set(a.only) - {m.id for m in mutants})
        if unknown:
            ap.error(f"unknown mutant id(s): {', '.join(unknown)}")
        mutants = [m for m in mutants if m.id in set(a.only)]
    t0 = time.perf_counter()
    outcomes: list[Outcome] = []
    if a.baseline:
        base = run_one(None, a.timeout, a.keep, a.tmp)
        print(f"baseline: {base.status} in {base.seconds:.1f} s", file=sys.stderr)
        if base.status != "survived":
            print(base.killed_by or base.tail, file=sys.stderr)
            print("the unmutated suite does not pass: no mutant run", file=sys.stderr)
            return 1
        outcomes.append(base)
    lock = threading.Lock()

    def one(m: Mutant) -> Outcome:
        o = run_one(m, a.timeout, a.keep, a.tmp)
        with lock:
            print(f"{o.id}: {o.status} in {o.seconds:.1f} s {o.killed_by}", file=sys.stderr)
        return o

    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        outcomes += list(pool.map(one, mutants))
    total = time.perf_counter() - t0
    ran = [o for o in outcomes if o.id != "baseline"]
    counts = {s: sum(o.status == s for o in ran) for s in ("killed", "survived", "timeout",
                                                           "error")}  # fmt: skip
    print(table(outcomes))
    print(f"{len(ran)} mutants: " + ", ".join(f"{v} {k}" for k, v in counts.items())
          + f"; {total:.1f} s with -j {a.jobs}")  # fmt: skip
    if a.json:
        a.json.write_text(json.dumps({"jobs": a.jobs, "total_s": round(total, 1), **counts,
                                      "mutants": [asdict(o) for o in outcomes]}, indent=2)
                          + "\n", encoding="utf-8")  # fmt: skip
    return 0 if counts["killed"] == len(ran) else 1


if __name__ == "__main__":
    sys.exit(main())
