"""The rerun viewer's layout (blueprint) and the per-robot status text, shared by the live logger."""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun.blueprint as rrb
from omninet_robots.spec import JOINT_PARTS, LEGS

from omninet_rl.deploy.controller import MODE_NAMES, NET_NAMES, Mode, Net

JOINTS: tuple[str, ...] = JOINT_PARTS
CONTROLLER_STATES: tuple[str, ...] = ("stand/trot", "stand/jump-policy", "jump", "landing", "direct")


def blueprint(controller: bool = True) -> rrb.Blueprint:
    """The viewer layout: 3D robot and phase timeline left; height, feet, velocity, joints right; text below."""
    height = rrb.TimeSeriesView(name="base height: real vs estimated (Fig. 3/5)", origin="plots/height",
                                axis_y=rrb.ScalarAxis(range=(0.0, 0.9)),
                                plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop))
    feet = rrb.TimeSeriesView(name="foot heights", origin="plots/feet")
    vel = rrb.TimeSeriesView(name="body velocity", origin="plots/velocity")
    angles = rrb.Grid(*[rrb.TimeSeriesView(name=f"{leg} angles", origin=f"plots/angles/{leg}") for leg in LEGS],
                      grid_columns=2, name="joint angles")
    torques = rrb.Grid(*[rrb.TimeSeriesView(name=f"{leg} torques", origin=f"plots/torques/{leg}") for leg in LEGS],
                       grid_columns=2, name="joint torques")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(
                    name="robot", origin="world", line_grid=rrb.LineGrid3D(visible=True, spacing=0.25),
                    eye_controls=rrb.EyeControls3D(position=[1.1, -1.5, 0.75], look_target=[0.0, 0.0, 0.3],
                                                   tracking_entity="/world/env0/base"),
                ),
                rrb.StateTimelineView(name="phase / controller", origin="timeline"),
                rrb.Horizontal(
                    rrb.TextDocumentView(name="command & controller", origin="status"),
                    rrb.TextLogView(name="events", origin="events"),
                ),
                row_shares=[5, 1.6, 2],
            ),
            rrb.Vertical(
                height,
                rrb.Tabs(feet, vel, name="estimates"),
                rrb.Tabs(angles, torques, name="joints (Fig. 7)"),
                row_shares=[3, 2, 4],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="sim_time", state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def controller_state(decision: Any, i: int) -> str:
    """State-timeline name of robot ``i``'s controller state."""
    if decision.mode is None:
        return "direct"
    mode, net = Mode(int(decision.mode[i])), Net(int(decision.net[i]))
    if mode == Mode.STAND:
        return "stand/trot" if net == Net.TROT else "stand/jump-policy"
    return MODE_NAMES[mode]


def status_text(user: np.ndarray, cmd: np.ndarray, ctrl: str, decision: Any, i: int) -> str:
    """Markdown shown in the status panel."""
    lines = [
        "| | v_x | v_y | yaw rate | height |",
        "|---|---|---|---|---|",
        f"| user | {user[0]:.2f} | {user[1]:.2f} | {user[2]:.2f} | {user[3]:.2f} |",
        f"| policy sees | {cmd[0]:.2f} | {cmd[1]:.2f} | {cmd[2]:.2f} | {cmd[3]:.2f} |",
        "",
        f"**controller:** {ctrl}",
    ]
    if decision.net is not None:
        lines += ["", f"**policy running:** {NET_NAMES[Net(int(decision.net[i]))]}"]
    return "\n".join(lines)


# -- MuJoCo offscreen video ---------------------------------------------------------------------------------
