"""``hexavoid paper``: Simulations I, II (three algorithms) and III, and the report."""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import Any

import click

from hexavoid.campaign.spec import MAX_SCENARIOS, load_campaign_spec
from hexavoid.outdir import check_run_folder, writer_lock
from hexavoid.report import (
    ablation_section,
    filter_section,
    report,
    sim1_section,
    sim2_section,
    sim3_section,
)
from hexavoid.report.robust import robust_section
from hexavoid.report.sensitivity import CM_SHIFTS_M, sensitivity, sensitivity_section
from hexavoid.sim.loop import simulate
from hexavoid.sim.output import write_run
from hexavoid.sim.result import SimResult
from hexavoid.sim.scenario import load_scenario
from hexavoid.sim.warmup import warm_up

__all__ = ["command", "ABLATIONS", "CAMPAIGNS"]

# Simulation III as the paper profile flies it, with the speed its generator assumes, and one
# diagnostic variant that changes the filter tuning and the persistence (OPEN-POINTS 17, 18).
# The first two fly robust beside the paper's algorithms, all scored against the bound.
_WITH_ROBUST = ('algorithms=["proposed", "baseline", "none", "robust"]', "bound=true")
CAMPAIGNS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("paper profile", "sim3", _WITH_ROBUST),
    (
        "speed limit 3.5 m/s",
        "sim3-speed-limit",
        ("base.guidance.speed_limit_mps=3.5", *_WITH_ROBUST),
    ),
    # a diagnostic, not the paper: is the filter tuning and mode chatter what costs the most?
    (
        "diagnostic: speed limit, filter from the first measurement, R = 0.01 m^2, hold 1 s",
        "sim3-diagnostic",
        (
            "base.guidance.speed_limit_mps=3.5",
            "base.guidance.avoid_hold_s=1.0",
            "base.estimator.init=first_measurement",
            "base.estimator.p0_diag=[1.0, 25.0, 4.0, 1.0, 25.0, 4.0, 1.0, 25.0, 4.0]",
            "base.estimator.r_diag_m2=[0.01, 0.01, 0.01]",
            "base.estimator.q_diag=[1e-4, 1e-3, 0.1, 1e-4, 1e-3, 0.1, 1e-4, 1e-3, 0.1]",
        ),
    ),
)

# One change each against the paper profile: which open point causes which difference.
ABLATIONS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("sim1", "filter starts at the first measurement (OPEN-POINTS 18)",
     ("estimator.init=first_measurement",)),
    ("sim1", "avoidance held 1 s after the last threat (OPEN-POINTS 17)",
     ("guidance.avoid_hold_s=1.0",)),
    ("sim2", "speed limited to 3.5 m/s (OPEN-POINTS 13)", ("guidance.speed_limit_mps=3.5",)),
    ("sim2", "speed limit 3.5 m/s, baseline", ("guidance.speed_limit_mps=3.5",
                                               "guidance.algorithm=baseline")),
    ("sim2", "eq 20 as printed, without dt^2/2 (OPEN-POINTS 11)",
     ("guidance.exact_transition=false",)),
)  # fmt: skip


# Runs repeated with the obstacle's start moved by nanometres (hexavoid.report.sensitivity).
SENSITIVITY: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("sim1", ()),
    ("sim1", ("guidance.avoid_hold_s=1.0",)),
    ("sim2", ()),
    ("sim2", ("guidance.algorithm=baseline",)),
    ("sim2", ("guidance.speed_limit_mps=3.5",)),
)


def _run(name: str, sets: tuple[str, ...], out: Path, plots: bool) -> SimResult:
    result = simulate(load_scenario(name, list(sets)))
    with writer_lock(out, "run"):
        check_run_folder(out)
        write_run(result, out)
        if plots:
            from hexavoid.plots.run import plot_run

            plot_run(result, out / "figures")
    click.echo(f"  {out.name}: min separation {result.summary['min_separation_m']} m, "
               f"{result.summary['exit_status']}", err=True)  # fmt: skip
    return result


@click.command("paper")
@click.option(
    "--out",
    "out",
    type=click.Path(path_type=Path),
    default=Path("paper-out"),
    show_default=True,
    help="Output folder for the runs, figures and report.md.",
)
@click.option(
    "--n",
    "n",
    type=click.IntRange(0, MAX_SCENARIOS),
    default=500,
    show_default=True,
    help="Monte Carlo cases for Simulation III (0 skips it).",
)
@click.option("--workers", type=int, default=None, help="Campaign worker processes [all cores].")
@click.option("--no-plots", is_flag=True, help="Skip the figures.")
def command(out: Path, n: int, workers: int | None, no_plots: bool) -> None:
    """Reproduce the paper's simulations and write OUT/report.md."""
    from hexavoid.campaign.runner import max_workers

    most = max_workers()  # every option is checked before any run
    if workers is not None and not 1 <= workers <= most:
        raise click.BadParameter(f"must be from 1 to {most}, got {workers}", param_hint="--workers")
    with writer_lock(out, "paper"):
        _paper(out, n, workers, not no_plots)


def _paper(out: Path, n: int, workers: int | None, plots: bool) -> None:
    """The body of ``hexavoid paper``, once its options are checked and ``out`` is held."""
    from hexavoid.campaign.runner import run_campaign

    warm_up()  # compiled code loaded (or compiled, said on stderr) before the runs
    click.echo("Simulation I and II", err=True)
    sim1 = _run("sim1", (), out / "sim1", plots)
    sim2 = {
        alg: _run("sim2", (f"guidance.algorithm={alg}",), out / f"sim2-{alg}", plots)
        for alg in ("proposed", "baseline", "none")
    }
    figures = [
        ("Simulation I: trajectories (Figure 6)", "sim1/figures/trajectory_3d.png"),
        ("Simulation I: UAV states (Figure 7)", "sim1/figures/uav_states.png"),
        ("Simulation I: filter estimates (Figure 8)", "sim1/figures/estimates.png"),
        ("Simulation II: proposed against baseline (Figure 9)", "sim2-compare.png"),
        ("Simulation II: separation of the three algorithms", "sim2-separation.png"),
        ("Simulation II, proposed: UAV states (Figure 10)", "sim2-proposed/figures/uav_states.png"),
        ("Simulation II, proposed: filter estimates (Figure 11)",
         "sim2-proposed/figures/estimates.png"),
    ]  # fmt: skip
    if plots:
        from hexavoid.plots.compare import plot_compare_separation, plot_compare_trajectories
        from hexavoid.plots.render import render

        render([
            (partial(plot_compare_trajectories, [sim2["proposed"], sim2["baseline"]]),
             out / "sim2-compare.png"),
            (partial(plot_compare_separation, list(sim2.values())), out / "sim2-separation.png"),
        ])  # fmt: skip
    click.echo("Variants", err=True)
    ablations = [
        (scen, change, _run(scen, sets, out / "variants" / f"{scen}-{i}", False))
        for i, (scen, change, sets) in enumerate(ABLATIONS)
    ]
    campaigns: list[tuple[str, dict[str, Any]]] = []
    if n > 0:
        for label, folder, sets in CAMPAIGNS:
            click.echo(f"Simulation III, {label}: {n} cases", err=True)
            spec = load_campaign_spec("sim3", list(sets))
            # a campaign left by other code is run again: the report is of this code
            summary = run_campaign(spec, n=n, workers=workers, out=out / folder, progress=True,
                                   restart_other_code=True)  # fmt: skip
            campaigns.append((label, summary))
            if plots:
                from hexavoid.plots.campaign import plot_campaign

                plot_campaign(out / folder)
                figures += [
                    (f"Simulation III, {label}: separation of every case (Figure 13)",
                     f"{folder}/figures/separation_all.png"),
                    (f"Simulation III, {label}: minimum separation by algorithm",
                     f"{folder}/figures/min_separation.png"),
                ]  # fmt: skip
                if spec.bound:
                    figures.append((f"Simulation III, {label}: against the avoidability bound",
                                    f"{folder}/figures/bound.png"))  # fmt: skip
    click.echo("robust: Simulation I and II, and their centimetre shifts", err=True)
    robust = {name: _run(name, ("guidance.algorithm=robust",), out / f"{name}-robust", plots)
              for name in ("sim1", "sim2")}  # fmt: skip
    robust_spread = [sensitivity(name, ("guidance.algorithm=robust",), CM_SHIFTS_M)
                     for name in robust]  # fmt: skip
    range_m = load_scenario("sim2").lidar.range_m
    spread = [sensitivity(name, sets) for name, sets in SENSITIVITY]
    sections = [
        sim1_section(sim1),
        sim2_section(sim2["proposed"], sim2["baseline"], sim2["none"], range_m),
        filter_section(load_scenario("sim1")),
        sensitivity_section(spread),
        sim3_section(campaigns),
        robust_section(robust, robust_spread, load_scenario("sim2").guidance.safety_margin_m),
        ablation_section(ablations),
    ]
    (out / "report.md").write_text(report(sections, figures if plots else []), encoding="utf-8")
    click.echo(f"wrote {out / 'report.md'}")
