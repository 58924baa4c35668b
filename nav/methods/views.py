"""What each baseline method shows of itself (SteeringDecision.method_view, NavTelemetry.method_view).

Plain frozen records of arrays owned by the record (a timeline keeps them), in the world frame.
The paper's methods have none (their internals are the telemetry's network and AGPM fields),
but for `paper`'s human-aware braking on a step where a PIR holds a human (HumanSpeedView).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VfhPlusView:
    """VFH+ at the robot: primary (n_sectors,) density, binary and masked (n_sectors,) int8 (1 =
    blocked), the candidate directions (c,) [rad, world], the chosen one [rad] (nan: none), the
    mask's limits relative to the heading [rad] and the thresholds."""

    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    candidates_rad: np.ndarray
    chosen_rad: float
    right_limit_rad: float
    left_limit_rad: float
    tau_low: float
    tau_high: float


@dataclass(frozen=True)
class VfhStarView:
    """VFH* look-ahead tree: node positions (n, 2) [m], parents (n,) (-1 for the robot), depths
    (n,), total costs f (n,), the chosen branch as node indices from the robot (b,), and the
    root's VFH+ view."""

    nodes_xy: np.ndarray
    parents: np.ndarray
    depths: np.ndarray
    costs: np.ndarray
    branch: np.ndarray
    root: VfhPlusView


@dataclass(frozen=True)
class DwaView:
    """DWA: the sampled velocities (n, 2) [(v m/s, w rad/s)], their forward-simulated
    trajectories (n, p, 2) [m] (float32), total scores (n,) (nan where inadmissible), the score
    terms (n, 5) [heading, progress, clearance, velocity, path], the chosen sample (-1: none was
    admissible, the robot brakes, or a recovery drives), the local goal the terms aimed at, the
    grid path it lies on ((0, 2): none) and the recovery stage driven instead of a sample
    (None, "backup" or "rotate"; DwaRecoveryParams)."""

    samples: np.ndarray
    trajectories_xy: np.ndarray
    scores: np.ndarray
    terms: np.ndarray
    admissible: np.ndarray
    chosen: int
    local_goal_xy: tuple[float, float]
    path_xy: np.ndarray
    recovery: str | None = None


@dataclass(frozen=True)
class HumanSpeedView:
    """The human-aware speed cap of `paper*` and `paper` (nav/methods/human_speed.py) on a step
    where a PIR side holds a human: the cap [m/s] (inf: no certain cell on a held side, so no
    cap), per side (right, left) whether it holds a human and the approach speed the cap
    assumed there [m/s] (None: not held, or no cell); for `paper`'s braking
    (nav/methods/human_brake.py) also its measured speed [m/s] and whether it braked straight
    (None for `paper*`)."""

    cap_m_s: float
    held: tuple[bool, bool]
    approach_m_s: tuple[float | None, float | None]
    measured_m_s: float | None = None
    braking_straight: bool | None = None


@dataclass(frozen=True)
class PlanView:
    """`paper*`: the path planned on the robot's grid (p, 2) [m] (empty: no path), the
    waypoint theta_target aims at (None: no path, the real goal is used) and its human-aware
    speed cap on a step where a PIR side holds a human (None otherwise)."""

    path_xy: np.ndarray
    waypoint_xy: tuple[float, float] | None
    human_speed: HumanSpeedView | None = None
