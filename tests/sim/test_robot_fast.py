"""SimRobot.advance (compiled sub-steps, `sim.robot._free_substeps`) against the plain Python
sub-step loop it replaced, written out here: the same states bit for bit, through ramps,
coasting, collisions with walls and a walking human, and contact releases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nav.geometry import wrap_to_pi
from nav.types import MotionCommand, Pose2D
from sim.robot import (
    CONTACT_RELEASE_M,
    MAX_SUBSTEP_TRAVEL_FRACTION,
    STRAIGHT_OMEGA_EPS,
    SimRobot,
    arc_step,
)
from sim.scenario import Human, PolygonObstacle, Scenario, WallObstacle
from sim.sensors import SensorRngs
from sim.world import World


def _py_arc_step(x_m, y_m, heading_rad, v_m_s, omega_rad_s, dt_s):
    dth = omega_rad_s * dt_s
    if abs(omega_rad_s) < STRAIGHT_OMEGA_EPS:
        return (x_m + v_m_s * dt_s * math.cos(heading_rad),
                y_m + v_m_s * dt_s * math.sin(heading_rad), heading_rad)
    r = v_m_s / omega_rad_s
    h1 = heading_rad + dth
    return (x_m + r * (math.sin(h1) - math.sin(heading_rad)),
            y_m - r * (math.cos(h1) - math.cos(heading_rad)), wrap_to_pi(h1))


class ReferenceRobot(SimRobot):
    def advance(self, dt_s: float, time_s: float | None = None) -> bool:
        """The sub-step loop in plain Python (SimRobot.advance before its kernel)."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s: must be a finite number > 0, got {dt_s!r}")
        if time_s is not None:
            self.time_s = float(time_s)
        r = self.robot
        n = max(self.sim.physics_substeps,
                math.ceil(self._max_ground_m_s * dt_s
                          / (MAX_SUBSTEP_TRAVEL_FRACTION * r.radius_m)))
        sub = dt_s / n
        dv = r.max_accel_m_s2 * sub
        sigma = self.sim.wheel_slip_sigma
        if sigma > 0:
            # plain floats: numpy scalars would make every sub-step's arithmetic ~5x slower
            z_l, z_r = self.rngs.slip.standard_normal(2).tolist()
            slip_l, slip_r = z_l * sigma, z_r * sigma
        else:
            slip_l = slip_r = 0.0
        gain_l = self._true_radius_l * (1.0 + slip_l)
        gain_r = self._true_radius_r * (1.0 + slip_r)
        wb = self._true_wheelbase_m
        radius = r.radius_m
        human_m_s = self._max_human_speed_m_s
        encoders = self.encoders
        t_start = self.time_s
        new_collision = False
        for k in range(n):
            t = t_start + (k + 1) * sub
            vl0, vr0 = self._vl, self._vr
            target_l, target_r = self._target_l, self._target_r
            if vl0 == target_l and vr0 == target_r and k < n - 1 \
                    and self._coast(t_start + k * sub, (n - k) * sub, gain_l, gain_r, wb):
                break  # the rest of the cycle at constant wheel speeds: one exact arc
            # each wheel's speed change limited to +-dv (conditionals: no builtin calls)
            d_l, d_r = target_l - vl0, target_r - vr0
            vl = vl0 + (dv if d_l > dv else -dv if d_l < -dv else d_l)
            vr = vr0 + (dv if d_r > dv else -dv if d_r < -dv else d_r)
            # trapezoidal wheel travel over the ramp (nominal geometry, what the encoders see)
            dl_nom, dr_nom = 0.5 * (vl0 + vl) * sub, 0.5 * (vr0 + vr) * sub
            dl, dr = dl_nom * gain_l, dr_nom * gain_r
            ds, dth = 0.5 * (dl + dr), (dr - dl) / wb
            if ds == 0.0 and dth == 0.0:
                self._vl, self._vr = vl, vr
                continue
            x, y, h = _py_arc_step(self._x, self._y, self._h, ds / sub, dth / sub, sub)
            step_m = abs(ds)
            # safe without a query while the bound after this move stays above the body radius
            # (clearance_bound(t), inlined: this runs every sub-step)
            ref = self._ref
            if ref is None:
                lb = -math.inf
            else:
                moved = self._moved_m
                since_s = t - ref[2]
                lb_s = ref[0] - moved
                lb_h = ref[1] - moved - human_m_s * (since_s if since_s > 0.0 else 0.0)
                lb = lb_h if lb_h < lb_s else lb_s
            if step_m > 0.0 and lb - step_m < radius:
                static1, human1 = self.world.clearance((x, y), t)
                if static1 < radius or human1 < radius:
                    if min(static1, human1) <= min(self.clearance(t)):
                        # move refused: the robot stops against the obstacle, wheels stall
                        self._vl = self._vr = 0.0
                        self._target_l = self._target_r = 0.0
                        if not self._in_contact:
                            self._in_contact = True
                            self.collisions += 1
                            new_collision = True
                        continue
                self._ref, self._moved_m = (static1, human1, t), 0.0
                self._clearance_key = (x, y, t)
                self._clearance = (static1, human1)
            else:
                self._moved_m += step_m
            self._x, self._y, self._h = x, y, h
            self._vl, self._vr = vl, vr
            encoders.travel_left_m += dl_nom  # Encoders.add_rotation, inlined
            encoders.travel_right_m += dr_nom
            self.path_length_m += step_m
            if self._in_contact and min(self.clearance_bound(t)) >= radius + CONTACT_RELEASE_M:
                self._in_contact = False
        self.time_s = t_start + dt_s
        return new_collision

    def _coast(self, t0: float, span_s: float, gain_l: float, gain_r: float,
               wb: float) -> bool:
        """Move span_s at the current (constant) wheel speeds as ONE exact arc, if the clearance
        bound proves the whole arc collision-free; returns False (nothing done) otherwise."""
        dl_nom, dr_nom = self._vl * span_s, self._vr * span_s
        dl, dr = dl_nom * gain_l, dr_nom * gain_r
        ds = 0.5 * (dl + dr)
        t1 = t0 + span_s
        if min(self.clearance_bound(t1)) - abs(ds) < self.robot.radius_m + CONTACT_RELEASE_M:
            return False
        if ds != 0.0 or dr != dl:
            self._x, self._y, self._h = _py_arc_step(self._x, self._y, self._h, ds / span_s,
                                                 (dr - dl) / wb / span_s, span_s)
            self._moved_m += abs(ds)
            self.encoders.add_rotation(dl_nom, dr_nom)
            self.path_length_m += abs(ds)
        if self._in_contact and min(self.clearance_bound(t1)) >= \
                self.robot.radius_m + CONTACT_RELEASE_M:
            self._in_contact = False
        return True



def _state(robot: SimRobot):
    return (robot._x, robot._y, robot._h, robot._vl, robot._vr, robot._target_l,
            robot._target_r, robot._moved_m, robot._ref, robot.path_length_m,
            robot.encoders.travel_left_m, robot.encoders.travel_right_m, robot._in_contact,
            robot.collisions, robot.time_s)


def test_arc_step_equals_the_python_arc():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        x, y, h = rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-7, 7)
        v, w, dt = rng.uniform(-1, 1), rng.choice([0.0, 1e-10, rng.uniform(-3, 3)]), 0.025
        assert arc_step(x, y, h, v, w, dt) == _py_arc_step(x, y, h, v, w, dt)


@pytest.mark.parametrize("seed", range(4))
def test_advance_equals_the_python_sub_step_loop(seed):
    rng = np.random.default_rng(70 + seed)
    obstacles = [PolygonObstacle([(3.0, 3.0), (4.0, 3.0), (4.0, 4.0), (3.0, 4.0)]),
                 WallObstacle(1.0, 5.5, 5.0, 5.5, 0.1)]
    humans = [Human(path=[(1.0, 1.0), (5.0, 5.0)], speed_m_s=0.6, mode="pingpong")]
    sc = Scenario(bounds_m=(0.0, 0.0, 6.0, 6.0), start=Pose2D(1.5, 2.5, 0.3), goal=(5.5, 5.5),
                  obstacles=obstacles, humans=humans)
    world = World.from_scenario(sc)
    fast = SimRobot(sc, world, SensorRngs.from_seed_sequence(np.random.SeedSequence(seed)))
    ref = ReferenceRobot(sc, world, SensorRngs.from_seed_sequence(np.random.SeedSequence(seed)))
    collisions = coasts = 0
    for k in range(1200):
        if k % 15 == 0:  # a new command now and then: ramps, then constant speeds (coasting)
            left, right = rng.uniform(-0.7, 0.7, 2)
            cmd = MotionCommand(left, right, 0.5 * (left + right), 0.0)
        fast.apply(cmd)
        ref.apply(cmd)
        a = fast.advance(0.1, time_s=0.1 * k)
        b = ref.advance(0.1, time_s=0.1 * k)
        assert a == b
        assert _state(fast) == _state(ref)
        collisions += a
        coasts += fast._vl == fast._target_l and fast._vl != 0.0
    assert collisions >= 2 and coasts > 100  # the scene does exercise both paths
