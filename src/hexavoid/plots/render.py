"""Drawing figures on all cores, and beside the work that makes their data.

matplotlib draws on one core, and a run's figures take longer than the run itself. Where the
platform forks and this process runs no other thread:

- :func:`render` draws the figures on as many processes as there are cores: children that
  inherit the data (nothing is pickled), and this one, the jobs spread over them by cost;
- :func:`figure_process` forks, before the work, a process that imports matplotlib and warms
  its fonts meanwhile, then draws what it is sent.

Elsewhere both draw in this process, in turn.
"""

from __future__ import annotations

import importlib
import io
import multiprocessing
import signal
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from functools import partial
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from pathlib import Path
from typing import Any

from hexavoid.errors import UserError
from hexavoid.forking import can_fork, usable_cores

__all__ = ["render", "figure_process"]

Draw = Callable[[Path], object]  # draws one figure and writes it to the given path


def render(
    jobs: Sequence[tuple[Draw, Path]], costs: Sequence[float] | None = None,
    processes: int | None = None,
) -> list[Path]:  # fmt: skip
    """Draw every ``(draw, path)`` job, concurrently where possible; returns the paths.

    The jobs are spread over at most ``processes`` processes (default: the usable cores), by
    their relative ``costs`` (default equal): the costliest first, each to the least loaded.
    This process draws the share with the last job; each share is drawn in the jobs' order.
    A figure that cannot be written raises :class:`~hexavoid.errors.UserError`; any other
    failure of a child raises RuntimeError with the child's traceback.
    """
    shares = _spread(costs or [1.0] * len(jobs), processes or usable_cores())
    if len(shares) < 2 or not can_fork():
        _draw_all(jobs)
        return [path for _, path in jobs]
    ctx = multiprocessing.get_context("fork")
    children = []
    for share in shares[:-1]:
        receive, send = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_draw_in_child, args=([jobs[k] for k in share], send))
        child.start()
        send.close()
        children.append((child, receive))
    try:
        _draw_all([jobs[k] for k in shares[-1]])
    finally:  # every child is waited for, whatever happened here
        outcomes = [_outcome(child, receive) for child, receive in children]
        for child, _ in children:
            child.join()
    for outcome in outcomes:
        _result(outcome)
    return [path for _, path in jobs]


def _spread(costs: Sequence[float], processes: int) -> list[list[int]]:
    """The job indices in at most ``processes`` shares of near-equal total cost (longest
    processing time first), each in order; the share with the last job comes last."""
    shares: list[list[int]] = [[] for _ in range(max(1, min(processes, len(costs))))]
    loads = [0.0] * len(shares)
    for k in sorted(range(len(costs)), key=lambda k: -costs[k]):
        least = loads.index(min(loads))
        shares[least].append(k)
        loads[least] += costs[k]
    shares = [sorted(share) for share in shares if share]
    return sorted(shares, key=lambda share: share[-1] == len(costs) - 1)


@contextmanager
def figure_process(module: str, function: str) -> Iterator[Callable[..., Any]]:
    """Yields a stand-in for ``module.function`` (a plotting function of this package) that
    runs it in a process forked here and now, which imports ``module`` while the caller
    computes what to draw. The arguments are pickled; failures are raised as :func:`render`
    raises them. The process ends with the block."""
    if not can_fork():
        yield lambda *args: getattr(importlib.import_module(module), function)(*args)
        return
    ctx = multiprocessing.get_context("fork")
    here, there = ctx.Pipe()
    child = ctx.Process(target=_serve, args=(module, function, there, here), name="figures")
    child.start()
    there.close()

    def call(*args: Any) -> Any:
        here.send(args)
        return _result(_outcome(child, here))

    try:
        yield call
    except BaseException:
        child.terminate()  # the caller failed or was interrupted: nothing more to draw
        raise
    finally:
        here.close()  # the child's end reads EOF and the child returns
        child.join()


def _serve(module: str, function: str, conn: Connection, parent_end: Connection) -> None:
    """Run in the figure process: import, warm up, then one ``(kind, value)`` answer per call
    until the parent's end closes."""
    parent_end.close()  # else the parent's end stays open here, and no EOF ever comes
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    draw = getattr(importlib.import_module(module), function)
    _warm_up_matplotlib()
    while True:
        try:
            args = conn.recv()
        except EOFError:
            return
        conn.send(_attempt(partial(draw, *args)))


def _warm_up_matplotlib() -> None:
    """A tiny figure with maths text and a legend: loads the fonts and builds the maths
    parser once, here, for every figure drawn from this process and its forks."""
    from hexavoid.plots.style import new_figure, set_title

    fig = new_figure(2.0, 2.0)
    ax = fig.subplots()
    ax.plot([0.0, 1.0], label=r"$\dot{x}$")
    set_title(ax, r"$\phi$ [m/s$^2$]")
    ax.legend(fontsize="small")
    fig.savefig(io.BytesIO(), format="png", dpi=20)


def _outcome(child: BaseProcess, receive: Connection) -> tuple[str, Any]:
    """What the child sent (see :func:`_attempt`); if it ended without sending, a "bug"."""
    try:
        outcome: tuple[str, Any] = receive.recv()
    except EOFError:
        child.join()
        outcome = ("bug", f"the process drawing a figure died (exit code {child.exitcode})")
    return outcome


def _result(outcome: tuple[str, Any]) -> Any:
    """The value of a "done" outcome of :func:`_attempt`; raises the others."""
    kind, value = outcome
    if kind == "user":
        raise UserError(value)
    if kind == "bug":
        raise RuntimeError(value)
    return value


def _draw(draw: Draw, path: Path) -> None:
    try:
        draw(path)
    except OSError as err:
        raise UserError(f"{path.parent}: cannot write ({err.strerror or err})") from None


def _draw_all(jobs: Sequence[tuple[Draw, Path]]) -> None:
    """Draw the jobs in turn; the first failure stops the rest."""
    for draw, path in jobs:
        _draw(draw, path)


def _draw_in_child(jobs: list[tuple[Draw, Path]], send: Connection) -> None:
    """Run in a child of :func:`render`: sends what :func:`_attempt` makes of drawing its
    jobs."""
    send.send(_attempt(partial(_draw_all, jobs)))


def _attempt(work: Callable[[], Any]) -> tuple[str, Any]:
    """``("done", what work returned)``, or ``(kind, message)`` for the parent to raise: "user"
    for a :class:`~hexavoid.errors.UserError`, "bug" with the traceback for any other failure."""
    try:
        return ("done", work())
    except UserError as err:
        return ("user", str(err))
    except Exception:  # reported to the parent, which raises it
        return ("bug", traceback.format_exc())
