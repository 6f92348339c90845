"""``hexavoid campaign SPEC``: a Monte Carlo campaign, resumable, local or on a Dask cluster."""

from __future__ import annotations

import json
from contextlib import ExitStack
from pathlib import Path

import click

from hexavoid.campaign.store import SET_ASIDE
from hexavoid.outdir import default_out, writer_lock
from hexavoid.plots.render import figure_process

__all__ = ["command"]


@click.command("campaign")
@click.argument("spec")
@click.option(
    "--n", "n", type=int, default=None, help="Scenarios [default: the spec's n_scenarios]."
)
@click.option("--seed", type=int, default=None, help="Campaign seed [default: the spec's seed].")
@click.option("--workers", type=int, default=None, help="Local worker processes [all cores].")
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on this Dask scheduler (e.g. tcp://127.0.0.1:8786) instead.",
)
@click.option(
    "--out",
    "out",
    type=click.Path(path_type=Path),
    default=None,
    help="Output folder [default: runs/<spec name>]. Re-running on it resumes.",
)
@click.option(
    "--set",
    "sets",
    multiple=True,
    metavar="KEY=VALUE",
    help="Override any spec field, e.g. base.duration_s=10 (repeatable).",
)
@click.option(
    "--force",
    is_flag=True,
    help="Delete what hexavoid wrote in --out (a campaign folder only) and start over.",
)
@click.option(
    "--repair",
    is_flag=True,
    help="Set aside the batch files of --out that fail their check, and fly them again.",
)
@click.option(
    "--batch-size",
    type=int,
    default=None,
    help="Scenarios per task [default: sized to about 2 s of work].",
)
@click.option(
    "--bound",
    is_flag=True,
    help="Add each encounter's avoidability bound to its rows (as bound = true in the spec).",
)
@click.option(
    "--plugin",
    "plugin_ref",
    default=None,
    metavar="MODULE:CLASS",
    help="Fly this guidance plugin beside the spec's algorithms, named by its class "
    "(importable: installed or on PYTHONPATH; docs/plugins.md).",
)
@click.option("--no-plots", is_flag=True, help="Skip the figures.")
@click.option("--no-progress", is_flag=True, help="No progress bar or progress lines.")
def command(
    spec: str, n: int | None, seed: int | None, workers: int | None, scheduler: str | None,
    out: Path | None, sets: tuple[str, ...], force: bool, repair: bool, batch_size: int | None,
    bound: bool, plugin_ref: str | None, no_plots: bool, no_progress: bool,
) -> None:  # fmt: skip
    """Run the campaign SPEC (a TOML file or a built-in name: sim3).

    Writes OUT/runs.parquet (one row per scenario and algorithm), its ledger
    OUT/batches.jsonl, OUT/summary.json and OUT/figures/*.png.
    """
    from hexavoid.campaign.runner import run_campaign  # here: the other commands start faster
    from hexavoid.campaign.spec import load_campaign_spec
    from hexavoid.guidance.plugin import load_plugin

    cs = load_campaign_spec(spec, [*sets, *(["bound=true"] if bound else [])])
    out = out or default_out(cs.name)
    plugin = None if plugin_ref is None else load_plugin(plugin_ref)
    with ExitStack() as stack:
        # matplotlib is imported in a process of its own while the campaign runs
        plot_campaign = (
            None
            if no_plots
            else stack.enter_context(figure_process("hexavoid.plots.campaign", "plot_campaign"))
        )
        stack.enter_context(writer_lock(out, "campaign"))  # the figures too: after the fork
        summary = run_campaign(
            cs, n=n, seed=seed, workers=workers, scheduler=scheduler, out=out, force=force,
            progress=not no_progress, batch_size=batch_size, repair=repair, plugin=plugin,
        )  # fmt: skip
        for aside in summary["set_aside"]:
            click.echo(f"hexavoid: note: set aside {aside['file']} in {out / SET_ASIDE} "
                       f"({aside['reason']})", err=True)  # fmt: skip
        if plot_campaign:
            plot_campaign(out)
    click.echo(json.dumps({k: summary[k] for k in (
        "campaign", "primary_algorithm", "n_scenarios", "n_rejected_draws", "n_collided",
        "n_margin_violated", "n_failed", "collision_free_rate", "margin_kept_rate",
    )}))  # fmt: skip
    click.echo(f"wrote {out / 'summary.json'}")
