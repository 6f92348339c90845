"""The ``hexavoid`` command line: ``run``, ``campaign``, ``paper``, ``bench``.

Exit codes: 0 when the work ran (a collision is a result, not an error); 2 with one line on
stderr for a user's mistake (never a traceback, at most :data:`MAX_ERROR_CHARS` characters);
1 for an internal error.
"""

from __future__ import annotations

import gc
import importlib
import sys

import click

from hexavoid.errors import UserError, elide

__all__ = ["main", "cli", "entry", "MAX_ERROR_CHARS"]

MAX_ERROR_CHARS = 300  # of the error line; a longer one keeps its start, which names the field


# each a module of this package, with the line ``hexavoid --help`` shows for it
_COMMANDS = {
    "run": "Run SCENARIO (a TOML file or a built-in name: sim1, sim2).",
    "campaign": "Run the campaign SPEC (a TOML file or a built-in name: sim3).",
    "paper": "Reproduce the paper's simulations and write OUT/report.md.",
    "bench": "Measure the performance figures.",
}


class _LazyGroup(click.Group):
    """Imports a command's module only when that command runs: the commands' imports (numba,
    pyarrow) cost a third of a second or more, which ``--help`` need not pay."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(_COMMANDS)

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        with formatter.section("Commands"):
            formatter.write_dl(list(_COMMANDS.items()))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in _COMMANDS:
            return None
        command: click.Command = importlib.import_module(f"hexavoid.cli.{cmd_name}").command
        return command


@click.group(cls=_LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="hexavoid")
def cli() -> None:
    """LiDAR-based collision avoidance of a hexacopter (Park & Cho 2020), faithful and measured."""


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    try:
        cli.main(args=argv, prog_name="hexavoid", standalone_mode=False)
    except click.exceptions.Exit as ex:
        return int(ex.exit_code)
    except click.exceptions.Abort:
        click.echo("hexavoid: interrupted", err=True)
        return 130
    except click.UsageError as err:
        _error(err.format_message())
        return 2
    except UserError as err:
        _error(str(err))
        return 2
    return 0


def _error(message: str) -> None:
    """The one line on stderr of a user's mistake."""
    line = " ".join(f"hexavoid: error: {message}".splitlines())
    click.echo(elide(line, MAX_ERROR_CHARS - 50, 49), err=True)


def entry() -> None:
    """Console-script wrapper of :func:`main`.

    What the command left alive (numba's loaded code, matplotlib's caches) is frozen out of the
    garbage collector before the interpreter's teardown, which would otherwise spend 0.14-0.26 s
    collecting numba's objects alone; atexit handlers and buffered output are unaffected."""
    code = main()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":  # pragma: no cover
    entry()
