"""What a steering method sees each step, what it decides, and the registry of methods."""

from __future__ import annotations

import functools
import importlib
import math
import pkgutil
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from nav.agpm import AgpmState
from nav.neural import SteeringNetwork
from nav.params import NavParams
from nav.types import MotionCommand, Pose2D
from nav.vfh import PolarHistogram


class UnknownMethodError(ValueError):
    """A method name that no module in nav/methods/ defines."""


@dataclass(frozen=True)
class MethodContext:
    """One step's inputs to a steering method (all in the world frame unless said).

    window: (ws, ws) active window of certainty values; pod / spod: (n_sectors,) polar and
    smoothed polar obstacle density; binary: (n_sectors,) bool occupied sectors; human_bits: (2,)
    0/1 PIR right, left; polar: the PolarHistogram whose tables made pod (reuse them).
    """

    pose: Pose2D
    goal_xy: tuple[float, float]
    window: np.ndarray
    pod: np.ndarray
    spod: np.ndarray
    binary: np.ndarray
    human_bits: np.ndarray
    polar: PolarHistogram
    dt_s: float
    time_s: float = 0.0  # the frame's time stamp
    grid: np.ndarray | None = None
    grid_origin_cell: tuple[int, int] = (0, 0)
    previous_command: MotionCommand | None = None


def check_finite_numbers(params: object, names: tuple[str, ...], *, positive: bool,
                         prefix: str = "") -> None:
    """The method parameters' common check: raise ValueError("<prefix><name>: must be a finite
    number > 0 (positive) or >= 0, got ...") for the first of `names` that is not one."""
    bound = "> 0" if positive else ">= 0"
    for name in names:
        value = getattr(params, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value)
                and (value > 0 if positive else value >= 0)):
            raise ValueError(f"{prefix}{name}: must be a finite number {bound}, got {value!r}")


def _read_only_zeros(n: int, dtype: type = float) -> np.ndarray:
    zeros = np.zeros(n, dtype=dtype)
    zeros.flags.writeable = False
    return zeros


# The network's fields of a decision by a method without the network (vfh, vfh+, vfh*, dwa), or
# of a step where the network was not consulted: one set shared by every step, read-only.
NO_SECTOR_BITS = _read_only_zeros(8, np.int8)
NO_NN_INPUTS, NO_NN_HIDDEN, NO_NN_OUTPUTS = (_read_only_zeros(n) for n in (10, 5, 8))
# MethodContext.human_bits of a step where no motion detector fired (the navigator's, shared
# by every such step, read-only); a method may test for it by identity
NO_HUMAN_BITS = _read_only_zeros(2)


def _read_only_bits(right: float, left: float) -> np.ndarray:
    bits = np.array([right, left])
    bits.flags.writeable = False
    return bits


# MethodContext.human_bits by the two PIR flags (right, left): the navigator's, shared by every
# step with those flags, read-only (in a crowd a detector fires most steps)
HUMAN_BITS_BY_FLAGS = {(False, False): NO_HUMAN_BITS, (True, False): _read_only_bits(1.0, 0.0),
                       (False, True): _read_only_bits(0.0, 1.0),
                       (True, True): _read_only_bits(1.0, 1.0)}


@dataclass(frozen=True)
class SteeringDecision:
    """A method's answer: where to steer, how fast, and the internals the panels show."""

    theta_target_rad: float  # world heading toward the active goal
    correction_rad: float  # theta of (3.1)
    theta_steer_rad: float  # world heading to steer to
    speed_m_s: float
    collision_radius_m: float
    active_goal: tuple[float, float]
    sector_bits: np.ndarray  # (8,)
    nn_inputs: np.ndarray  # (10,)
    nn_hidden: np.ndarray  # (5,)
    nn_outputs: np.ndarray  # (8,)
    nn_choice: int  # -1 when the network was not consulted
    agpm: AgpmState | None = None
    # the method's own internals for the panels (nav.methods.views), None for the paper's
    method_view: object | None = None


CELL_EXTENT_FACTOR = 0.71  # ~1/sqrt(2): a cell's corner lies this many cell sizes from its centre


def free_path_half_width_m(params: NavParams) -> float:
    """Half width [m] of the free-path corridor: the body plus the stop margin plus a cell's
    extent (cells are treated as points at their centres)."""
    return (params.robot.radius_m + params.steering.stop_margin_m
            + CELL_EXTENT_FACTOR * params.vfh.cell_m)


def free_path(ctx: MethodContext, params: NavParams) -> float:
    """Free straight path [m] ahead of the robot's body (see free_path_half_width_m)."""
    # the unchecked form: the navigator built ctx.window with the right shape
    return ctx.polar.free_path_flat(ctx.window.ravel(), ctx.pose.heading_rad,
                                    free_path_half_width_m(params),
                                    params.vfh.wedge_min_certainty)


def wedges_and_free_path(ctx: MethodContext, params: NavParams, radius_m: float
                         ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(density (8,), nearest_m (8,), threshold) of PolarHistogram.wedges at radius_m and
    `free_path`, from one kernel call (what every method needs each step)."""
    return ctx.polar.wedges_and_free_path(ctx.window.ravel(), ctx.pose.heading_rad, radius_m,
                                          free_path_half_width_m(params),
                                          params.vfh.wedge_min_certainty)


class Method:
    """Base class: one steering decision per step. Subclasses set `name` and `description`."""

    name = ""
    description = ""
    uses_network = False
    uses_agpm = False  # AGPM trap recovery (paper 3.4): the paper's method and paper*
    params_class: type | None = None  # the method's own frozen parameters, if it has any

    def __init__(self, params: NavParams, network: SteeringNetwork | None,
                 method_params: object | None = None) -> None:
        self.params = params
        self.network = network
        if self.params_class is not None:
            method_params = self.params_class() if method_params is None else method_params
            if not isinstance(method_params, self.params_class):
                raise ValueError(f"method_params: {self.name} takes "
                                 f"{self.params_class.__name__}, got "
                                 f"{type(method_params).__name__}")
            method_params.validate()
        elif method_params is not None:
            raise ValueError(f"method_params: {self.name} has no parameters of its own")
        self.method_params = method_params

    def reset(self, goal_xy: tuple[float, float]) -> None:
        """Forget all state of the previous run."""

    def decide(self, ctx: MethodContext) -> SteeringDecision:
        raise NotImplementedError


@functools.cache
def _registry() -> Mapping[str, type[Method]]:
    found: dict[str, type[Method]] = {}
    package = importlib.import_module("nav.methods")
    for info in pkgutil.iter_modules(package.__path__):
        if info.name == "base":
            continue
        module = importlib.import_module(f"nav.methods.{info.name}")
        for cls in getattr(module, "METHODS", ()):
            if cls.name in found:
                raise RuntimeError(f"method name {cls.name!r} defined twice "
                                   f"({found[cls.name].__module__}, {cls.__module__})")
            found[cls.name] = cls
    return MappingProxyType(found)


def available_methods() -> tuple[str, ...]:
    """Names of all steering methods, sorted."""
    return tuple(sorted(_registry()))


def method_class(name: str) -> type[Method]:
    try:
        return _registry()[name]
    except KeyError:
        raise UnknownMethodError(
            f"method: unknown method {name!r} (choose from {', '.join(available_methods())})"
        ) from None


def create_method(name: str, params: NavParams, network: SteeringNetwork | None,
                  method_params: object | None = None) -> Method:
    """An instance of the method called `name` (with its own parameters, default if None);
    UnknownMethodError lists the valid names."""
    return method_class(name)(params, network, method_params)
