"""Campaign progress: a tqdm bar with rate and ETA on a terminal, plain lines elsewhere.

When the stream is not a terminal (CI, a log file) a bar's carriage returns make noise, so a
plain line is written at most every ``every_s`` seconds instead, and once at the end.
"""

from __future__ import annotations

import sys
import time
from types import TracebackType
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from tqdm import tqdm

__all__ = ["Progress"]


def _clock(seconds: float) -> str:
    """``seconds`` as [H:]MM:SS, as tqdm shows an ETA."""
    minutes, s = divmod(int(seconds), 60)
    h, m = divmod(minutes, 60)
    return f"{h:d}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class Progress:
    """Count of finished scenarios out of ``total``, ``done`` of them finished before."""

    def __init__(
        self, label: str, total: int, done: int, *, enabled: bool = True,
        stream: TextIO | None = None, every_s: float = 5.0,
    ) -> None:  # fmt: skip
        self.label, self.total, self.done = label, total, done
        self.stream = stream if stream is not None else sys.stderr
        self.enabled, self.every_s = enabled, every_s
        self._start = self._last = time.monotonic()
        self._done0 = done
        self._bar: tqdm[None] | None = None
        if enabled and self.stream.isatty():
            from tqdm import tqdm  # only for a terminal: its import is 0.03 s of a start

            self._bar = tqdm(total=total, initial=done, desc=label, unit="scenario",
                             file=self.stream, dynamic_ncols=True, smoothing=0.1)  # fmt: skip

    def update(self, n: int) -> None:
        self.done += n
        if self._bar is not None:
            self._bar.update(n)
        elif self.enabled and time.monotonic() - self._last >= self.every_s:
            self._line()

    def _line(self) -> None:
        self._last = now = time.monotonic()
        rate = (self.done - self._done0) / max(now - self._start, 1e-9)
        left = self.total - self.done
        eta = _clock(left / rate) if rate > 0 else "?"
        pct = 100.0 * self.done / self.total if self.total else 100.0
        print(f"{self.label}: {self.done}/{self.total} scenarios ({pct:.1f} %), "
              f"{rate:.2f}/s, ETA {eta}", file=self.stream, flush=True)  # fmt: skip

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        elif self.enabled:
            self._line()

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
