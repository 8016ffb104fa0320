"""The linear isolator law: spring and linear damper, ``F = K delta + C d(delta)/dt`` (C in N s/m)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..smoothing import smooth_max0
from .base import IsolatorLaw, register_law


def linear_force(
    delta: Any, rate: Any, stiffness: Any, damping: Any, velocity_width: Any, one_way: bool, _: Mapping[str, Any]
) -> Any:
    """``K delta + C d(delta)/dt``; one-way: the damper acts only while closing (a smoothed max)."""
    v = smooth_max0(rate, velocity_width) if one_way else rate
    return stiffness * delta + damping * v


LINEAR = register_law(
    IsolatorLaw(
        name="linear",
        damping_unit="N s/m",
        damping_bounds=(1e4, 2e7),
        force=linear_force,
        doc="K delta + C d(delta)/dt",
    )
)
