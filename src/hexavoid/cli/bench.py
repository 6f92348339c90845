"""``hexavoid bench``: the performance figures of this machine, as a table or as JSON."""

from __future__ import annotations

import json
from typing import Any

import click

__all__ = ["command"]

_GOALS = {"closed_loop": ">= 2000x", "10000": "<= 1 ms", "100000": "<= 5 ms",
          "mc": "<= 2 s (n=500, 2 cores)", "scaling": "x1.8 from 1 to 2 workers",
          "run_sim2_cold": "<= 15 s", "run_sim2_warm": "<= 2 s",
          "campaign_sim3": "<= 2 s (n=500, 2 cores)"}  # fmt: skip


def _table(r: dict[str, Any]) -> str:
    m = r["machine"]
    lines = [f"hexavoid bench on {m['cpu']}, {m['cores']} cores, Python {m['python']}, "
             f"numpy {m['numpy']}, numba {m['numba']}"]  # fmt: skip
    loop = r["closed_loop"]
    lines.append(f"closed loop, Sim II, one core   {loop['realtime_factor']:9.0f}x real time "
                 f"({loop['simulated_s']:.2f} s in {loop['wall_s'] * 1e3:.2f} ms)   "
                 f"goal {_GOALS['closed_loop']}")  # fmt: skip
    for n, lat in r["frame_latency_ms"].items():
        goal = f"   goal p99 {_GOALS[n]}" if n in _GOALS else ""
        lines.append(f"frame, {int(n):>7,} points        median {lat['median']:7.3f} ms   "
                     f"p99 {lat['p99']:7.3f} ms{goal}   (sensing p99 {lat['sensing_p99']:.3f} "
                     f"ms; both {lat['with_sensing_p99']:.3f} ms)")  # fmt: skip
    lines.append(f"  ({r['frame_cloud']})")
    mc = r["campaign"]
    lines.append(
        f"Monte Carlo {mc['spec']}, n={mc['n']}, {mc['workers']} workers   "
        f"{mc['wall_s']:.2f} s wall (workers forked from {mc['workers_fork_from']})   "
        f"goal {_GOALS['mc']}"
    )
    sc = r["campaign_scaling"]
    lines.append(f"  kernels loaded before: 1 worker {sc['one_worker_wall_s']:.2f} s, "
                 f"{mc['workers']} workers {sc['all_workers_wall_s']:.2f} s, "
                 f"x{sc['speedup']:.2f}   goal {_GOALS['scaling']}")  # fmt: skip
    ref = r["reference_speedup"]
    lines.append(f"compiled vs NUMBA_DISABLE_JIT=1  closed loop {ref['closed_loop']:.0f}x, "
                 f"frames {ref['frames']:.0f}x   ({ref['workload']})")  # fmt: skip
    rot = r["dynamics_vs_rotorpy"]
    if rot is None:
        lines.append("dynamics vs RotorPy       not measured: " + r["notes"]["dynamics_vs_rotorpy"])
    else:
        lines.append(f"dynamics per simulated second  {rot['hexavoid_s_per_sim_s'] * 1e3:.3f} ms, "
                     f"RotorPy {rot['rotorpy']} {rot['rotorpy_s_per_sim_s'] * 1e3:.1f} ms "
                     f"({rot['rotorpy_over_hexavoid']:.0f}x)")  # fmt: skip
    walls = r["commands_wall_s"]
    if walls is None:
        lines.append("commands                  not timed (--no-commands)")
    else:
        for name, wall_s in walls.items():
            goal = f"   goal {_GOALS[name]}" if name in _GOALS else ""
            lines.append(f"command {name:<24} {wall_s:6.2f} s wall{goal}")
    return "\n".join(lines)


@click.command("bench")
@click.option("--json", "as_json", is_flag=True, help="Print the figures as one JSON object.")
@click.option(
    "--points",
    multiple=True,
    type=click.IntRange(min=2),
    metavar="N",
    help="Cloud sizes of the frame latency (repeatable) [1000, 10000, 100000].",
)
@click.option(
    "--frames",
    type=click.IntRange(min=1),
    default=200,
    show_default=True,
    help="Frames timed per cloud size.",
)
@click.option(
    "--mc-n",
    type=click.IntRange(min=1),
    default=500,
    show_default=True,
    help="Scenarios of the timed sim3 campaign.",
)
@click.option("--repeats", type=click.IntRange(min=1), default=7, show_default=True,
              help="Repeats of each timed run (the best counts).")  # fmt: skip
@click.option("--commands/--no-commands", default=True, show_default=True,
              help="Also time the goals' commands, each in a fresh process: `run sim2` cold "
                   "and warm, `campaign sim3 --n MC_N` (about half a minute).")  # fmt: skip
def command(as_json: bool, points: tuple[int, ...], frames: int, mc_n: int, repeats: int,
            commands: bool) -> None:  # fmt: skip
    """Measure the performance figures.

    The closed-loop real-time factor, the per-frame latency, the Monte Carlo wall time, the
    speed-up over the reference (uncompiled) path, RotorPy's dynamics cost and the wall time
    of the commands the goals name."""
    from hexavoid.bench import FRAME_POINTS, run_all

    result = run_all(points=points or FRAME_POINTS, frames=frames, mc_n=mc_n,
                     repeats=repeats, commands=commands)  # fmt: skip
    click.echo(json.dumps(result, indent=2) if as_json else _table(result))
