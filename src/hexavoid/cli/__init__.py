"""The ``hexavoid`` command line: ``run``, ``campaign``, ``paper``, ``bench``.

Exit codes: 0 when the work ran (a collision is a result, not an error); 2 with one line on
stderr for a user's mistake (never a traceback); 1 for an internal error.
"""

from __future__ import annotations

import sys

import click

from hexavoid.errors import UserError

__all__ = ["main", "cli", "entry"]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="hexavoid")
def cli() -> None:
    """LiDAR-based collision avoidance of a hexacopter (Park & Cho 2020), faithful and measured."""


def _register() -> None:
    from hexavoid.cli import bench, campaign, paper, run

    for module in (run, campaign, paper, bench):
        cli.add_command(module.command)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    _register()
    try:
        cli.main(args=argv, prog_name="hexavoid", standalone_mode=False)
    except click.exceptions.Exit as ex:
        return int(ex.exit_code)
    except click.exceptions.Abort:
        click.echo("hexavoid: interrupted", err=True)
        return 130
    except click.UsageError as err:
        click.echo(f"hexavoid: error: {err.format_message()}".replace("\n", " "), err=True)
        return 2
    except UserError as err:
        click.echo(f"hexavoid: error: {err}".replace("\n", " "), err=True)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


def entry() -> None:
    """Console-script wrapper of :func:`main`."""
    sys.exit(main())
