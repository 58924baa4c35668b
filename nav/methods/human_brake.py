"""`paper`'s human-aware braking (issue 14; beyond the paper, whose PIR weighting acts on the
steering only, 3.1-3.3): `paper*`'s speed cap (nav/methods/human_speed.py) and, while the robot
still moves faster than that cap, braking straight (no turn).

Traced (crowd_corridor seed 1, t = 51.7 s, the `paper` method's one robot-caused contact in the
crowds): a walker overtaking on the left enters the left PIR's field at a 0.085 m gap, in
front-left of the robot (bearing 55 deg). The body is round, so turning never moves it toward
anyone: what closed the gap was forward speed, 0.17 m/s, the residue of an in-place turn whose
outer wheel the drive ramps at max_accel_m_s2. The network turned away (-30 deg, then -90) and
asked for 0.02 m/s, but reversing a turn swaps the wheels' speeds at the ramp's rate in
opposite directions, so their mean, the body's speed, stayed at 0.17 m/s for 0.2 s: the robot
closed 0.13 m/s in the last step. The speed cap alone asks for 0 and changes nothing there (the
same wheels); wheel targets of 0 for both wheels (no turn) halve the speed in one step, and the
contact is gone (the walker still grazes the standing robot: its own). So:

- speed <= human_stop_speed_cap_m_s of the gap on a side that holds a human (human_speed.py);
- brake_straight: while the robot's measured speed is above that cap, theta_steer = heading
  (omega = 0), so both wheels ramp down together and the speed falls at the full rate; once the
  robot is as slow as the cap it turns as the network says (turning in place is free).

The measured speed is the fused pose's travel along its heading over the last control period
(what the robot senses of its own motion, not the command). Every quantity acts only while a
side holds a human (a PIR fired within human_speed.hold_s): runs without a detection are
bit-identical to the literal `paper`. PaperParams(human_speed=HumanSpeedParams(enabled=False))
is the literal method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType

from nav.methods.base import HUMAN_BITS_BY_FLAGS, MethodContext
from nav.methods.human_speed import HumanSpeedParams, HumanSpeedRule

# the robot counts as faster than the cap above this [m/s] (0.1 mm per 0.1 s step: noise of
# the pose estimate, not motion)
SPEED_TOLERANCE_M_S = 1e-3
# the PIR flags (right, left) of each of the navigator's shared read-only human_bits arrays, by
# the array's id (they live as long as the module: no numpy indexing a step); read-only
_FLAGS_BY_BITS_ID = MappingProxyType({id(bits): flags
                                      for flags, bits in HUMAN_BITS_BY_FLAGS.items()})


@dataclass(frozen=True)
class PaperParams:
    """`paper`'s parameters beyond the paper (its human-aware braking, see the module)."""

    # paper*'s human-aware speed cap (nav/methods/human_speed.py); enabled=False: the literal
    # paper (no cap and no braking straight)
    human_speed: HumanSpeedParams = field(default_factory=HumanSpeedParams)
    # while the measured speed is above the cap: no turn, both wheels brake together
    brake_straight: bool = True

    def validate(self) -> None:
        if not isinstance(self.human_speed, HumanSpeedParams):
            raise ValueError(f"human_speed: must be a HumanSpeedParams, got "
                             f"{type(self.human_speed).__name__}")
        self.human_speed.validate()
        if not isinstance(self.brake_straight, bool):
            raise ValueError(f"brake_straight: must be true or false, got "
                             f"{self.brake_straight!r}")


class HumanBrake:
    """The braking rule's state (the speed cap's, the last pose) and its change of a decision."""

    def __init__(self, params: PaperParams, robot_radius_m: float, cell_m: float,
                 accel_m_s2: float, min_certainty: int) -> None:
        params.validate()
        self.params = params
        self.speed_rule = HumanSpeedRule(params.human_speed, robot_radius_m, cell_m,
                                         accel_m_s2, min_certainty)
        self.reset()

    def reset(self) -> None:
        self.speed_rule.reset()
        self._last = None  # (x [m], y [m], time [s]) of the previous step's pose
        self.measured_m_s = 0.0  # the last step's measured speed (for tests and panels)
        self.braking_straight = False  # whether the last step braked straight

    def measured_speed(self, ctx: MethodContext) -> float:
        """The pose's travel along its heading since the previous call, per second [m/s]
        (0 at the first call or a repeated time stamp). Call once a step."""
        pose = ctx.pose
        x, y, t = float(pose.x_m), float(pose.y_m), float(ctx.time_s)
        last, self._last = self._last, (x, y, t)
        if last is None or not t > last[2]:
            return 0.0
        heading = float(pose.heading_rad)
        return ((x - last[0]) * math.cos(heading) + (y - last[1]) * math.sin(heading)) \
            / (t - last[2])

    def apply(self, ctx: MethodContext, values: dict) -> None:
        """Cap values["speed_m_s"] and, braking straight, set values["theta_steer_rad"] to the
        heading; while a side holds a human, values["method_view"] = the rule's HumanSpeedView
        (values: a decision's fields, changed in place). Call once a step."""
        # measured_speed, inline (one call a step fewer)
        pose = ctx.pose
        x, y, t = float(pose.x_m), float(pose.y_m), float(ctx.time_s)
        last, self._last = self._last, (x, y, t)
        if last is None or not t > last[2]:
            measured = 0.0
        else:
            heading = float(pose.heading_rad)
            measured = ((x - last[0]) * math.cos(heading) + (y - last[1]) * math.sin(heading)) \
                / (t - last[2])
        self.measured_m_s = measured
        bits = ctx.human_bits
        flags = _FLAGS_BY_BITS_ID.get(id(bits))  # one of the four shared arrays, mostly
        if flags is None:
            flags = (bool(bits[0]), bool(bits[1]))
        rule = self.speed_rule
        cap = rule.cap(ctx, flags[0], flags[1])
        self.braking_straight = False
        if cap == math.inf and rule.held == (False, False):
            return  # no side holds a human (most steps): the decision as it was, no view
        if cap < math.inf:  # inf: no side holds a human (or no cell on it), the decision as it was
            if cap < values["speed_m_s"]:
                values["speed_m_s"] = cap
            if self.params.brake_straight and measured > cap + SPEED_TOLERANCE_M_S:
                values["theta_steer_rad"] = float(ctx.pose.heading_rad)
                self.braking_straight = True
        view = rule.view(measured, self.braking_straight)
        if view is not None:  # what the workbench shows of the braking (the method panel)
            values["method_view"] = view
