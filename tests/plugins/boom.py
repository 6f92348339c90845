"""A plugin that raises once the obstacle is seen (tests/test_plugins.py)."""

from __future__ import annotations

from hexavoid.guidance.contract import Decision, Mode, View


class Boom:
    def decide(self, view: View) -> Decision:
        if view.measured[0] is not None:
            raise ValueError("boom")
        return Decision(Mode.GOAL, view.goal_ned)
