"""``hexavoid run SCENARIO``: one simulation, its summary, trace and figures."""

from __future__ import annotations

import json
from contextlib import ExitStack
from pathlib import Path

import click

from hexavoid.guidance.plugin import load_plugin
from hexavoid.outdir import check_run_folder, default_out, writer_lock
from hexavoid.plots.render import figure_process
from hexavoid.sim.loop import simulate
from hexavoid.sim.output import write_run
from hexavoid.sim.scenario import load_scenario
from hexavoid.sim.warmup import warm_up

__all__ = ["command"]


@click.command("run")
@click.argument("scenario")
@click.option(
    "--out",
    "out",
    type=click.Path(path_type=Path),
    default=None,
    help="Output folder [default: runs/<scenario name, made one safe folder name>].",
)
@click.option(
    "--set",
    "sets",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override any scenario field, e.g. guidance.algorithm=baseline (repeatable).",
)
@click.option(
    "--plugin",
    "plugin_ref",
    default=None,
    metavar="MODULE:CLASS",
    help="Fly this guidance plugin instead of the scenario's algorithm (importable: installed "
    "or on PYTHONPATH; docs/plugins.md).",
)
@click.option("--no-plots", is_flag=True, help="Skip the figures.")
def command(
    scenario: str, out: Path | None, sets: tuple[str, ...], plugin_ref: str | None, no_plots: bool
) -> None:
    """Run SCENARIO (a TOML file or a built-in name: sim1, sim2)."""
    sc = load_scenario(scenario, list(sets))
    plugin = None if plugin_ref is None else load_plugin(plugin_ref)
    out = out or default_out(sc.name)
    with ExitStack() as stack:
        # matplotlib is imported in a process of its own while the code loads and the run runs
        plot_run = (
            None
            if no_plots
            else stack.enter_context(figure_process("hexavoid.plots.run", "plot_run"))
        )
        stack.enter_context(writer_lock(out, "run"))
        check_run_folder(out)
        warm_up()  # compiled code loaded (or compiled, said on stderr) before the run
        result = simulate(sc, plugin=plugin)
        if result.message:
            click.echo(f"hexavoid: note: {result.message}", err=True)
        write_run(result, out)
        if plot_run:
            plot_run(result, out / "figures")
    s = result.summary
    click.echo(
        json.dumps(
            {
                k: s[k]
                for k in ("scenario", "algorithm", "exit_status", "min_separation_m", "collided")
            }
        )
    )
    click.echo(f"wrote {out / 'summary.json'}")
