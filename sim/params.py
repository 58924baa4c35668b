"""Simulator parameters: sensor noise models, rates and physics, with units in names.

Frozen like the navigator's parameters; a scenario stores one `SimParams`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from nav.params import Range, check_ranges


@dataclass(frozen=True)
class SimParams:
    """Everything the simulated world and robot need besides the geometry of the scenario."""

    control_rate_hz: float = 10.0  # the robot's control loop (one SensorFrame per cycle)
    physics_substeps: int = 4  # physics sub-steps per control cycle
    # Sonar: a cone returning the nearest echo (DESIGN.md section 3)
    sonar_rays_per_cone: int = 7  # rays cast across the cone to find the nearest echo
    sonar_noise_sigma_m: float = 0.02
    sonar_noise_rel: float = 0.01  # plus this fraction of the range
    sonar_specular_max_incidence_deg: float = 70.0  # beyond this incidence an echo may be lost
    sonar_specular_miss_prob: float = 0.0  # probability of losing such a grazing echo
    # Infrared: a narrow beam
    ir_noise_sigma_m: float = 0.01
    # Laser scanner (lidar suite), Hokuyo UTM-30LX datasheet accuracy +-30 mm (0.1-10 m) and
    # +-50 mm (10-30 m), read as 3-sigma bounds of a Gaussian (sigma 10 mm: the figure
    # Gazebo's Hokuyo model and BARN's Jackal use), the draw clipped to the bound
    laser_noise_sigma_m: float = 0.01
    laser_far_noise_sigma_m: float = 0.05 / 3.0  # beyond laser_far_from_m
    laser_far_from_m: float = 10.0
    laser_noise_clip_sigmas: float = 3.0  # a draw is clipped to this many sigmas (0: none)
    # Compass
    compass_bias_rad: float = math.radians(2.0)
    compass_noise_sigma_rad: float = math.radians(3.0)
    compass_rate_hz: float = 10.0
    # Indoor GPS (time-of-flight counts)
    gps_rate_hz: float = 2.0
    gps_jitter_counts: float = 40.0  # std dev of the counter jitter [counts]
    gps_outlier_prob: float = 0.02  # a receiver hears a reflection: a much longer count
    gps_outlier_extra_m: float = 1.0  # mean extra path of such a reflection
    gps_dropout_prob: float = 0.05  # a receiver hears nothing this cycle
    # Encoders (true wheel geometry differs from the navigator's nominal one)
    wheel_radius_error_left: float = 0.005  # relative: true radius = nominal * (1 + error)
    wheel_radius_error_right: float = -0.005
    wheelbase_error: float = 0.01  # relative error of the true wheelbase
    wheel_slip_sigma: float = 0.01  # relative per-step slip noise on each wheel's travel
    # Humans
    human_radius_m: float = 0.25
    # Outcome
    stop_on_collision: bool = False  # end the run at the first collision (BARN rule)

    def validate(self) -> SimParams:
        """Raise ValueError("field: why") for the first field outside its range (SIM_RANGES)."""
        if not isinstance(self.stop_on_collision, bool):
            raise ValueError(f"stop_on_collision: must be true or false, "
                             f"got {self.stop_on_collision!r}")
        check_ranges(self, SIM_RANGES)
        return self

    def range_noise(self, kind: str) -> tuple[float, float, float, float, float]:
        """The noise model of a range-sensor kind (nav.params.RangeSensorSpec.kind): (sigma_m,
        relative sigma per metre of range, far sigma_m, far_from_m, clip in sigmas (0: none)).
        A reading is true + z * (sigma + rel * true), z standard normal (clipped), with the far
        sigma instead of sigma beyond far_from_m."""
        models = {
            "sonar": (self.sonar_noise_sigma_m, self.sonar_noise_rel, self.sonar_noise_sigma_m,
                      math.inf, 0.0),
            "ir": (self.ir_noise_sigma_m, 0.0, self.ir_noise_sigma_m, math.inf, 0.0),
            "laser": (self.laser_noise_sigma_m, 0.0, self.laser_far_noise_sigma_m,
                      self.laser_far_from_m, self.laser_noise_clip_sigmas),
        }
        if kind not in models:
            raise ValueError(f"range sensor kind: no noise model for {kind!r} "
                             f"(known: {', '.join(models)})")
        return models[kind]

    @property
    def control_dt_s(self) -> float:
        return 1.0 / self.control_rate_hz


_UNIT = Range(0.0, 1.0)  # a probability or a fraction


def _pos(hi: float) -> Range:
    return Range(0.0, hi, lo_open=True)


# Each numeric parameter's documented range (`*_rad` in degrees, as the file writes them). The
# upper bounds keep a run's cost finite: physics_substeps and sonar_rays_per_cone multiply the
# work of every control step, the rates the number of steps.
SIM_RANGES: Mapping[str, Range] = MappingProxyType({
    "control_rate_hz": Range(0.1, 1000.0), "physics_substeps": Range(1, 100, integer=True),
    "sonar_rays_per_cone": Range(1, 64, integer=True), "sonar_noise_sigma_m": Range(0.0, 10.0),
    "sonar_noise_rel": _UNIT, "sonar_specular_max_incidence_deg": Range(0.0, 90.0),
    "sonar_specular_miss_prob": _UNIT, "ir_noise_sigma_m": Range(0.0, 10.0),
    "compass_bias_rad": Range(-180.0, 180.0), "compass_noise_sigma_rad": Range(0.0, 180.0),
    "compass_rate_hz": _pos(1000.0), "gps_rate_hz": _pos(1000.0),
    "gps_jitter_counts": Range(0.0, 1e6), "gps_outlier_prob": _UNIT,
    "gps_outlier_extra_m": Range(0.0, 1000.0), "gps_dropout_prob": _UNIT,
    "wheel_radius_error_left": Range(-0.5, 0.5), "wheel_radius_error_right": Range(-0.5, 0.5),
    "wheelbase_error": Range(-0.5, 0.5), "wheel_slip_sigma": _UNIT,
    "human_radius_m": Range(0.0, 10.0),
    "laser_noise_sigma_m": Range(0.0, 10.0), "laser_far_noise_sigma_m": Range(0.0, 10.0),
    "laser_far_from_m": Range(0.0, 100.0), "laser_noise_clip_sigmas": Range(0.0, 100.0),
})
