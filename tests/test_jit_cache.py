"""Where numba can write no cache folder, hexavoid caches in a temporary one (hexavoid.jit).

numba tries ``NUMBA_CACHE_DIR``, the source's ``__pycache__`` and the user's cache folder by
writing a file in each, and refuses ``cache=True`` outright when all fail. These tests make
all three fail for real in a fresh process running a copy of the package (as root, ``chmod``
would not stop a write): with each folder blocked by a regular file in its path, and, where
this machine allows a private mount namespace, on a read-only bind mount.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import hexavoid.jit

_SCRIPT = """
import json, os, numba, numpy as np
import hexavoid.jit as j
j.copy_into(np.zeros(3), np.ones(3))  # compiled and cached
folder = numba.config.CACHE_DIR
files = [f for _, _, fs in os.walk(folder) for f in fs]
print(json.dumps({"module": j.__file__, "folder": folder, "files": files}))
"""


def _copy_package(root: Path) -> Path:
    """``root/src`` holding a copy of the package's sources, without any cache."""
    src = root / "src"
    package = Path(hexavoid.jit.__file__).parent
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.pyc")
    shutil.copytree(package, src / "hexavoid", ignore=ignore)
    return src


def _env(src: Path, home: Path, cache_dir: Path | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(src), HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"))
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    return env


def _check(proc: subprocess.CompletedProcess[str], src: Path) -> None:
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("no numba cache folder can be written") == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    got = json.loads(proc.stdout.splitlines()[-1])
    assert got["module"].startswith(str(src))  # the copy ran, not the tree
    folder = Path(got["folder"])
    assert folder.parent.name.startswith("hexavoid-numba-") and folder.name.startswith("kernels-")
    assert any(f.endswith(".nbi") for f in got["files"])  # numba cached there
    assert not folder.parent.exists()  # removed when the process ended


@pytest.mark.slow
def test_every_cache_folder_blocked_by_a_file(tmp_path: Path) -> None:
    src = _copy_package(tmp_path)
    (src / "hexavoid" / "__pycache__").write_text("")  # no __pycache__ folder can be made
    blocker = tmp_path / "blocker"
    blocker.write_text("")  # the home, its cache and NUMBA_CACHE_DIR all lie under a file
    proc = subprocess.run([sys.executable, "-c", _SCRIPT], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, env=_env(src, blocker, blocker / "numba"),
                          check=False)  # fmt: skip
    _check(proc, src)


def _can_mount_privately() -> bool:
    if shutil.which("unshare") is None or not hasattr(os, "geteuid") or os.geteuid() != 0:
        return False
    probe = subprocess.run(["unshare", "-m", "mount", "-t", "tmpfs", "-o", "ro", "none", "/mnt"],
                           capture_output=True, check=False)  # fmt: skip
    return probe.returncode == 0


@pytest.mark.slow
@pytest.mark.skipif(not _can_mount_privately(), reason="needs root and a private mount namespace")
def test_a_read_only_install_and_home(tmp_path: Path) -> None:
    """The package and the home on a read-only file system: writes fail with EROFS even for
    root. The bind mount lives in the child's own mount namespace and ends with it."""
    tree, mnt = tmp_path / "tree", tmp_path / "mnt"
    _copy_package(tree)
    (tree / "home").mkdir()
    mnt.mkdir()
    env = _env(mnt / "src", mnt / "home", None)
    shell = (f"mount --bind {tree} {mnt} && mount -o remount,ro,bind {mnt} && "
             f'exec "{sys.executable}" -c "$SCRIPT"')  # fmt: skip
    proc = subprocess.run(["unshare", "-m", "sh", "-c", shell], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, env={**env, "SCRIPT": _SCRIPT},
                          check=False)  # fmt: skip
    _check(proc, mnt / "src")


_VELOCITY = """
import json, numba, numpy as np
from hexavoid.vehicle.dynamics import velocity_ned
x = np.zeros(12)
x[3] = 1.0  # 1 m/s forward, level: 1 m/s north
print(json.dumps({"v": velocity_ned(x).tolist(), "folder": numba.config.CACHE_DIR}))
"""


@pytest.mark.slow
def test_an_edited_callee_in_another_module_is_compiled_again(tmp_path: Path) -> None:
    """``velocity_ned`` (vehicle/dynamics.py) calls ``ned_from_body`` (frames.py). numba's
    own cache would load the kernel compiled before ``frames.py`` was edited; the cache
    keyed on the sources' fingerprint compiles it again, in a new folder."""
    src = _copy_package(tmp_path)
    env = _env(src, tmp_path / "home", None)

    def run() -> dict[str, object]:
        proc = subprocess.run([sys.executable, "-c", _VELOCITY], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=300, check=True)  # fmt: skip
        out: dict[str, object] = json.loads(proc.stdout)
        return out

    first, again = run(), run()
    assert first == again and first["v"] == [1.0, 0.0, 0.0]
    frames = src / "hexavoid" / "frames.py"
    text = frames.read_text()
    edited = text.replace(
        "c[0] * x + c[3] * y + c[6] * z,", "2.0 * (c[0] * x + c[3] * y + c[6] * z),"
    )
    assert edited != text
    frames.write_text(edited)
    after = run()
    assert after["v"] == [2.0, 0.0, 0.0]
    assert after["folder"] != first["folder"] and not Path(str(first["folder"])).exists()
