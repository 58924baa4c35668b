"""Units, ranges and tooltips for every navigator and simulator parameter.

The parameter panel builds one editor per field of `NavParams` sections and `SimParams`; this
module says how each field is shown and what a user may type. It is pure Python (no Qt), so
the parsing rules are testable on their own.

Display units: a stored value is multiplied by `ParamSpec.scale` to show it and divided by it to
store it. Radians are shown in degrees (`_rad` -> deg, `_rad_s` -> deg/s); every other unit is
shown as stored. Ranges (`minimum`, `maximum`) are in display units and inclusive.

A field with no entry in `_EXPLICIT` still gets a spec (units from its name suffix, any finite
value), so a parameter added to `nav/params.py` later is editable without touching this file.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from nav.params import NavParams, nested_params_class

DEG_PER_RAD = 180.0 / math.pi

# NavParams sections in panel order; "sim" is SimParams (stored as scenario.sim).
NAV_SECTIONS = ("robot", "vfh", "network", "steering", "agpm", "localization")
SIM_SECTION = "sim"
ALL_SECTIONS = (*NAV_SECTIONS, SIM_SECTION)
# The running method's own parameters (scenario.method_params[method], e.g. PaperParams).
METHOD_SECTION = "method"
SECTION_TITLES = {"robot": "Robot", "vfh": "VFH", "network": "Network", "steering": "Steering",
                  "agpm": "AGPM", "localization": "Localization", "sim": "Simulator",
                  "method": "Method"}
# Owned by the map editor (receivers are dragged on the map), not by the parameter panel.
SKIPPED_FIELDS = {("localization", "gps_receivers_m")}

# Suffix -> (display unit, scale from stored to display). Longest suffix wins.
_SUFFIX_UNITS: tuple[tuple[str, str, float], ...] = (
    ("_rad_s2", "deg/s²", DEG_PER_RAD),
    ("_m_s2", "m/s²", 1.0),
    ("_rad_s", "deg/s", DEG_PER_RAD),
    ("_m_s", "m/s", 1.0),
    ("_per_s", "1/s", 1.0),
    ("_per_m", "per m", 1.0),
    ("_rad", "deg", DEG_PER_RAD),
    ("_deg", "deg", 1.0),
    ("_hz", "Hz", 1.0),
    ("_m", "m", 1.0),
    ("_s", "s", 1.0),
)


class ParamValueError(ValueError):
    """A typed parameter value is not acceptable; the message starts with "section.field: "."""


@dataclass(frozen=True)
class ParamSpec:
    """How one parameter is shown and edited.

    kind: "float", "int", "bool", "str", "floats" (a tuple of `count` numbers typed
        comma-separated) or "present" (a check box: a method's optional nested set, e.g. dwa's
        plan, is used (its fields apply) or None).
    optional: an empty text means None (e.g. robot.sensor_mount_radius_m).
    finite: False lets "inf" through (a method's fields: its validate() decides, e.g. the
        grid plan's lethal_factor, where inf means never).
    """

    section: str
    name: str
    kind: str
    unit: str = ""
    scale: float = 1.0
    minimum: float = -math.inf
    maximum: float = math.inf
    count: int = 0
    optional: bool = False
    tooltip: str = ""
    finite: bool = True

    @property
    def key(self) -> str:
        return f"{self.section}.{self.name}"

    @property
    def label(self) -> str:
        """The field name without its unit suffix, e.g. "max speed" for max_speed_m_s (a
        nested field: "human speed: approach" for human_speed.approach_m_s)."""
        name = self.name
        for suffix, _unit, _scale in _SUFFIX_UNITS:
            if name.endswith(suffix) and len(name) > len(suffix):
                name = name[: -len(suffix)]
                break
        return name.replace("_", " ").replace(".", ": ")

    def describe_range(self) -> str:
        lo = "" if math.isinf(self.minimum) else _fmt(self.minimum)
        hi = "" if math.isinf(self.maximum) else _fmt(self.maximum)
        if not lo and not hi:
            return ""
        unit = f" {self.unit}" if self.unit else ""
        return f"{lo or '-inf'} .. {hi or 'inf'}{unit}"

    def format_value(self, value: Any) -> str:
        """Stored value -> the text shown in the editor (display units)."""
        if value is None:
            return ""
        if self.kind == "bool":
            return "true" if value else "false"
        if self.kind == "present":
            return "true" if value is not None and value is not False else "false"
        if self.kind == "str":
            return str(value)
        if self.kind == "int":
            return str(int(value))
        if self.kind == "floats":
            return ", ".join(_fmt(v * self.scale) for v in value)
        return _fmt(float(value) * self.scale)

    def parse(self, text: str) -> Any:
        """Editor text (display units) -> the stored value; ParamValueError names the field."""
        if not isinstance(text, str):
            raise ParamValueError(f"{self.key}: expected text, got {type(text).__name__}")
        text = text.strip()
        if self.kind == "str":
            if not text:
                raise self._error("must not be empty")
            return text
        if self.kind in ("bool", "present"):
            lowered = text.lower()
            if lowered in ("true", "1", "yes", "on"):
                return True
            if lowered in ("false", "0", "no", "off"):
                return False
            raise self._error(f"must be true or false, got {text!r}")
        if not text:
            if self.optional:
                return None
            raise self._error("must not be empty")
        if self.kind == "floats":
            parts = [p for p in text.replace(";", ",").split(",")]
            if len(parts) != self.count:
                raise self._error(f"must list {self.count} comma-separated values, got {len(parts)}")
            return tuple(self._number(p, index=i) / self.scale for i, p in enumerate(parts))
        if self.kind == "int":
            try:
                value = int(text)
            except ValueError:
                raise self._error(f"must be an integer, got {text!r}") from None
            self._check_range(value)
            return value
        return self._number(text) / self.scale

    def _number(self, text: str, index: int | None = None) -> float:
        where = "" if index is None else f"[{index}]"
        try:
            value = float(text.strip())
        except ValueError:
            raise self._error(f"must be a number, got {text.strip()!r}", where) from None
        if math.isnan(value) or (self.finite and math.isinf(value)):
            finite = "finite " if self.finite else ""
            raise self._error(f"must be a {finite}number, got {text.strip()!r}", where)
        self._check_range(value, where)
        return value

    def _check_range(self, value: float, where: str = "") -> None:
        if value < self.minimum or value > self.maximum:
            raise self._error(f"must be in {self.describe_range()}, got {_fmt(value)}", where)

    def _error(self, why: str, where: str = "") -> ParamValueError:
        return ParamValueError(f"{self.key}{where}: {why}")


def _fmt(value: float) -> str:
    """Compact text for a number: at most 6 significant digits, no trailing zeros."""
    return f"{value:.6g}"


def unit_for_name(name: str) -> tuple[str, float]:
    """(display unit, scale) from a field-name suffix; ("", 1.0) when the name has none."""
    for suffix, unit, scale in _SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit, scale
    return "", 1.0


# (section, name) -> (minimum, maximum [display units], tooltip). Ranges are what a physical
# robot of this class could plausibly have; the dataclass validate() still has the last word.
_EXPLICIT: dict[tuple[str, str], tuple[float, float, str]] = {
    # robot
    ("robot", "radius_m"): (0.05, 2.0, "Body radius used for collisions and clearance."),
    ("robot", "wheel_radius_m"): (0.005, 0.5, "Drive-wheel radius r of (2.17)."),
    ("robot", "wheelbase_m"): (0.05, 2.0, "W: distance between the drive wheels (2.4)."),
    ("robot", "encoder_pulses_per_rev"): (1, 1_000_000, "P: encoder pulses per motor revolution (2.17)."),
    ("robot", "gear_ratio"): (0.1, 1000.0, "G: motor revolutions per wheel revolution (2.17)."),
    ("robot", "encoder_counter_bits"): (8, 64, "Tick counters wrap modulo 2**bits."),
    ("robot", "max_speed_m_s"): (0.01, 5.0, "Wheel/body speed limit."),
    ("robot", "max_accel_m_s2"): (0.01, 20.0, "Acceleration limit."),
    ("robot", "max_omega_rad_s"): (1.0, 1000.0, "Turn-rate limit."),
    ("robot", "sonar_angles_rad"): (-180.0, 180.0, "8 sonar axes, right to left; 0 = forward."),
    ("robot", "ir_angles_rad"): (-180.0, 180.0, "8 IR axes, right to left; 0 = forward."),
    ("robot", "pir_angles_rad"): (-180.0, 180.0, "2 motion-detector axes (right, left)."),
    ("robot", "pir_fov_rad"): (1.0, 360.0, "Field of view of each motion detector (paper: 80 deg)."),
    ("robot", "sonar_min_range_m"): (0.0, 5.0, "Sonar blind zone."),
    ("robot", "sonar_max_range_m"): (0.1, 20.0, "Sonar maximum range (no echo beyond)."),
    ("robot", "sonar_cone_rad"): (0.5, 120.0, "Full sonar cone width (about 30 deg)."),
    ("robot", "ir_min_range_m"): (0.0, 2.0, "IR minimum range."),
    ("robot", "ir_max_range_m"): (0.05, 5.0, "IR maximum range (short, narrow beam)."),
    ("robot", "pir_max_range_m"): (0.1, 20.0, "Distance at which a motion detector sees a human."),
    ("robot", "pir_motion_threshold_m_s"): (0.0, 10.0, "A human slower than this (standing) does not trigger a motion detector."),
    ("robot", "sensor_mount_radius_m"): (0.0, 2.0, "Sensor ring radius; empty = on the body edge."),
    # vfh
    ("vfh", "cell_m"): (0.01, 1.0, "Histogram-grid cell size."),
    ("vfh", "window_cells"): (3, 201, "ws: active window is ws x ws cells (odd)."),
    ("vfh", "grid_cells"): (6, 4001, "Cells per side of the scrolling grid (>= 2 ws)."),
    ("vfh", "sector_deg"): (0.5, 90.0, "alpha: polar sector width (must divide 360)."),
    ("vfh", "smoothing_l"): (1, 36, "l of the smoothing (2.24)."),
    ("vfh", "smoothing_normalise"): (0, 1, "Divide (2.24) by 2l+1 as the paper writes it."),
    ("vfh", "threshold"): (1e-6, 1e9, "SPOD above this marks a sector occupied."),
    ("vfh", "certainty_max"): (1, 255, "HIMM certainty values clamp to 0..this."),
    ("vfh", "sonar_increment"): (0, 255, "HIMM: added to the cell at the sonar range."),
    ("vfh", "sonar_decrement"): (0, 255, "HIMM: removed from the cells before it."),
    ("vfh", "ir_increment"): (0, 255, "IR model: added to the cell at the IR range."),
    ("vfh", "ir_decrement"): (0, 255, "IR model: removed from the cells before it."),
    ("vfh", "collision_margin_m"): (0.0, 2.0, "Extra margin beyond the body for blocking cells."),
    ("vfh", "valley_wide_sectors"): (0, 360, "s_max of classic VFH: a valley this wide is wide."),
    # network
    ("network", "weights_file"): (-math.inf, math.inf, "Weights .npz path, or 'default'."),
    ("network", "output_corrections_deg"): (-180.0, 180.0, "Table 1: correction per output (+CCW)."),
    ("network", "learning_rate"): (1e-6, 10.0, "Backprop learning rate."),
    ("network", "momentum"): (0.0, 0.999, "Backprop momentum."),
    ("network", "epochs"): (1, 10_000_000, "Training epochs (paper: 50,000)."),
    ("network", "target_mse"): (1e-9, 1.0, "Training stops at this MSE (paper: 0.012)."),
    # steering
    ("steering", "collision_radius_m"): (0.05, 10.0, "Obstacles inside this radius trigger a correction."),
    ("steering", "human_radius_gain"): (0.1, 10.0, "A detected human enlarges the radius by this factor."),
    ("steering", "human_correction_gain"): (0.1, 10.0, "... and the correction angle by this factor."),
    ("steering", "heading_gain_per_s"): (0.01, 50.0, "omega = gain * heading error."),
    ("steering", "min_speed_m_s"): (0.0, 5.0, "Floor of the speed law while moving."),
    ("steering", "slow_heading_error_rad"): (1.0, 180.0, "Speed reaches the floor at this heading error."),
    ("steering", "slow_density_threshold_factor"): (0.01, 100.0, "Speed falls with SPOD ahead / (threshold x this)."),
    ("steering", "goal_tolerance_m"): (0.01, 5.0, "The navigator stops this close to the goal."),
    # agpm
    ("agpm", "enter_heading_gap_deg"): (1.0, 180.0, "Avoid-Trap-Mode while |target - heading| < this."),
    ("agpm", "trap_direction_error_deg"): (1.0, 3600.0, "Accumulated direction error meaning trapped (150)."),
    ("agpm", "trap_epsilon_m"): (0.01, 20.0, "... while within this distance of the trap point."),
    ("agpm", "virtual_goal_distance_m"): (0.1, 50.0, "Distance of the first virtual goal."),
    ("agpm", "virtual_goal_growth_m"): (0.01, 50.0, "Added to the virtual-goal distance per trap."),
    ("agpm", "escape_clear_distance_m"): (0.1, 50.0, "Out of the trap this far from the trap point."),
    ("agpm", "virtual_goal_reached_m"): (0.01, 10.0, "A virtual goal this close counts as reached."),
    # localization
    ("localization", "gps_counter_clock_hz"): (1.0, 1e10, "CL of (4.1): the time-of-flight counter clock."),
    ("localization", "speed_of_sound_m_s"): (200.0, 500.0, "Speed of sound (paper: 340 m/s)."),
    ("localization", "gps_max_residual_m"): (0.001, 10.0, "Reject fixes with a larger RMS residual."),
    ("localization", "gps_min_geometry"): (1e-6, 1.0, "Reject near-collinear receiver geometry."),
    ("localization", "gps_sigma_m"): (1e-4, 10.0, "EKF: GPS fix std dev per axis."),
    ("localization", "compass_sigma_rad"): (0.01, 90.0, "EKF: compass std dev."),
    ("localization", "compass_reset_gain"): (0.0, 1.0, "reset mode: fraction of the compass error applied."),
    ("localization", "odometry_sigma_per_m"): (1e-6, 1.0, "EKF: wheel-distance std per metre travelled."),
    ("localization", "gate_chi2"): (0.1, 1000.0, "EKF innovation gate (chi-square)."),
    # sim
    ("sim", "control_rate_hz"): (0.5, 1000.0, "Control loop rate: one SensorFrame per cycle."),
    ("sim", "physics_substeps"): (1, 100, "Physics sub-steps per control cycle."),
    ("sim", "sonar_rays_per_cone"): (1, 101, "Rays cast across a sonar cone."),
    ("sim", "sonar_noise_sigma_m"): (0.0, 1.0, "Sonar range noise std dev."),
    ("sim", "sonar_noise_rel"): (0.0, 1.0, "Plus this fraction of the range."),
    ("sim", "sonar_specular_max_incidence_deg"): (0.0, 90.0, "Beyond this incidence an echo may be lost."),
    ("sim", "sonar_specular_miss_prob"): (0.0, 1.0, "Probability of losing a grazing echo."),
    ("sim", "ir_noise_sigma_m"): (0.0, 1.0, "IR range noise std dev."),
    ("sim", "compass_bias_rad"): (-180.0, 180.0, "Constant compass bias."),
    ("sim", "compass_noise_sigma_rad"): (0.0, 90.0, "Compass noise std dev."),
    ("sim", "compass_rate_hz"): (0.1, 1000.0, "Compass reading rate."),
    ("sim", "gps_rate_hz"): (0.1, 100.0, "Indoor GPS fix rate (1-2 Hz)."),
    ("sim", "gps_jitter_counts"): (0.0, 1e6, "Counter jitter std dev [counts]."),
    ("sim", "gps_outlier_prob"): (0.0, 1.0, "Probability a receiver hears a reflection."),
    ("sim", "gps_outlier_extra_m"): (0.0, 100.0, "Mean extra path of a reflection."),
    ("sim", "gps_dropout_prob"): (0.0, 1.0, "Probability a receiver hears nothing."),
    ("sim", "wheel_radius_error_left"): (-0.5, 0.5, "Relative error: true radius = nominal (1 + e)."),
    ("sim", "wheel_radius_error_right"): (-0.5, 0.5, "Relative error: true radius = nominal (1 + e)."),
    ("sim", "wheelbase_error"): (-0.5, 0.5, "Relative error of the true wheelbase."),
    ("sim", "wheel_slip_sigma"): (0.0, 1.0, "Relative per-step slip noise on each wheel."),
    ("sim", "human_radius_m"): (0.05, 2.0, "Default radius of a human."),
    ("sim", "stop_on_collision"): (0, 1, "End the run at the first collision."),
}


def _kind_of(value: Any, field_type: Any) -> tuple[str, int, bool]:
    """(kind, count, optional) from a default value and its annotation text."""
    type_text = str(field_type)
    optional = "None" in type_text
    if isinstance(value, bool):
        return "bool", 0, optional
    if isinstance(value, int) and not ("float" in type_text and "int" not in type_text):
        return "int", 0, optional
    if isinstance(value, str):
        return "str", 0, optional
    if isinstance(value, tuple):
        return "floats", len(value), optional
    if value is None and "int" in type_text and "float" not in type_text:
        return "int", 0, True
    return "float", 0, optional


def spec_for(section: str, field_name: str, default: Any, field_type: Any = "") -> ParamSpec:
    """The spec of one field, from `_EXPLICIT` when listed, else from its name and default."""
    kind, count, optional = _kind_of(default, field_type)
    unit, scale = unit_for_name(field_name)
    if kind in ("int", "bool", "str"):
        unit, scale = ("" if kind != "int" else unit), 1.0
    lo, hi, tip = _EXPLICIT.get((section, field_name), (-math.inf, math.inf, ""))
    if kind in ("bool", "str"):
        lo, hi = -math.inf, math.inf
    unit_text = f" [{unit}]" if unit else ""
    tooltip = f"{section}.{field_name}{unit_text}: {tip or 'no description'}"
    spec = ParamSpec(section=section, name=field_name, kind=kind, unit=unit, scale=scale,
                     minimum=lo, maximum=hi, count=count, optional=optional, tooltip=tooltip)
    range_text = spec.describe_range()
    if range_text:
        spec = dataclasses.replace(spec, tooltip=f"{tooltip} Range: {range_text}.")
    return spec


def section_specs(section: str, params: Any) -> list[ParamSpec]:
    """Specs for every editable field of one parameter dataclass instance, in field order."""
    if not dataclasses.is_dataclass(params):
        raise TypeError(f"{section}: expected a parameter dataclass, got {type(params).__name__}")
    return [spec_for(section, f.name, getattr(params, f.name), f.type)
            for f in dataclasses.fields(params) if (section, f.name) not in SKIPPED_FIELDS]


def all_specs(nav: NavParams, sim: Any) -> dict[str, list[ParamSpec]]:
    """Section name -> specs for a NavParams and a SimParams, in panel order."""
    out = {name: section_specs(name, getattr(nav, name)) for name in NAV_SECTIONS}
    out[SIM_SECTION] = section_specs(SIM_SECTION, sim)
    return out


# -- a method's own parameters ----------------------------------------------------------------
def method_specs(params: Any, prefix: str = "") -> list[ParamSpec]:
    """Specs for a method's own parameter set (e.g. nav.methods.human_brake.PaperParams): each
    field under section "method", a nested set's fields under dotted names
    ("human_speed.enabled"), and before the fields of a set that may be None (dwa's plan and
    recovery) a "present" check box named after it. Units come from the names as elsewhere;
    there are no ranges: the set's own validate() judges the values (inf allowed where it is)."""
    if not dataclasses.is_dataclass(params) or isinstance(params, type):
        raise TypeError(f"method parameters: expected a parameter dataclass, got "
                        f"{type(params).__name__}")
    cls = type(params)
    doc = (cls.__doc__ or "").strip().split("\n")[0]
    specs: list[ParamSpec] = []
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        value = getattr(params, f.name)
        nested, may_be_none = nested_params_class(cls, f.name)
        if nested is not None:
            if may_be_none:
                specs.append(ParamSpec(
                    section=METHOD_SECTION, name=name, kind="present",
                    tooltip=f"{name}: use {nested.__name__} (unchecked: none). {doc}"))
            specs.extend(method_specs(value if value is not None else nested(), f"{name}."))
            continue
        spec = spec_for(METHOD_SECTION, name, value, f.type)
        tip = f"{cls.__name__}.{f.name}{f' [{spec.unit}]' if spec.unit else ''}: {doc}"
        specs.append(dataclasses.replace(spec, tooltip=tip, finite=False))
    return specs


def method_value(params: Any, dotted: str) -> Any:
    """The stored value of a dotted method field ("human_speed.enabled"; a "present" field:
    its set or None). An unused (None) set shows its class's defaults."""
    head, _, rest = dotted.partition(".")
    value = getattr(params, head)
    if not rest:
        return value
    if value is None:
        value = nested_params_class(type(params), head)[0]()
    return method_value(value, rest)


def method_params_with(params: Any, values: dict[str, Any]) -> Any:
    """`params` with the dotted field values of `values` (a "present" field's value False: the
    set becomes None, True: its fields apply, on the class's defaults if it was None)."""
    own: dict[str, Any] = {}
    nested_values: dict[str, dict[str, Any]] = {}
    for dotted, value in values.items():
        head, _, rest = dotted.partition(".")
        if rest:
            nested_values.setdefault(head, {})[rest] = value
        else:
            own[head] = value
    changes: dict[str, Any] = {}
    cls = type(params)
    for f in dataclasses.fields(cls):
        nested, may_be_none = nested_params_class(cls, f.name)
        if nested is None:
            if f.name in own:
                changes[f.name] = own[f.name]
            continue
        current = getattr(params, f.name)
        present = own.get(f.name, current is not None) if may_be_none else True
        if not present:
            changes[f.name] = None
        elif f.name in nested_values or current is None:
            base = current if current is not None else nested()
            changes[f.name] = method_params_with(base, nested_values.get(f.name, {}))
    return dataclasses.replace(params, **changes)
