"""Small angle and geometry helpers shared by the whole core."""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_to_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (angle_rad + math.pi) % TWO_PI - math.pi


def wrap_to_pi_array(angles_rad: np.ndarray) -> np.ndarray:
    """Element-wise wrap_to_pi for an array of any shape."""
    return (np.asarray(angles_rad, dtype=float) + math.pi) % TWO_PI - math.pi


def angle_difference(a_rad: float, b_rad: float) -> float:
    """Signed smallest difference a - b, in [-pi, pi)."""
    return wrap_to_pi(a_rad - b_rad)
