"""The one-file template of a hexavoid guidance plugin (docs/plugins.md): fly to the goal.

    hexavoid run sim2 --plugin goal:FlyToGoal         # with this folder on PYTHONPATH

flies exactly what ``--set guidance.algorithm=none`` flies, bit for bit. Copy the file,
rename the class and write ``decide``: it gets a ``View`` each LiDAR frame (10 Hz) and
returns a ``Decision``. SI units, NED frame (z down).
"""

from __future__ import annotations

from hexavoid.guidance.contract import Decision, Mode, View


class FlyToGoal:
    """Aims at the goal every frame and never avoids."""

    name = "FlyToGoal"  # the algorithm's name in results and campaign rows (default: the class's)

    def __init__(self) -> None:
        # hexavoid makes one instance per run: state kept here lives for one run
        self.frames = 0

    def decide(self, view: View) -> Decision:
        """This frame's command. ``view.r_ned``, ``view.v_ned``: the UAV [m, m/s, NED];
        ``view.tracks[0].estimate``: the obstacle track (eq 19's order), ``.r_s_m`` the
        radius to stay out of; ``view.measured[0]``: this frame's sphere or None."""
        self.frames += 1
        return Decision(Mode.GOAL, view.goal_ned)  # psi_cmd_rad None: hexavoid's yaw rule
