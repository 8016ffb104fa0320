"""The quadratic isolator law: ``F = K delta + C v |v|`` with ``v = d(delta)/dt`` (C in N s2/m2), an orifice damper."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..smoothing import smooth_abs_times, smooth_max0
from .base import IsolatorLaw, register_law


def quadratic_force(
    delta: Any, rate: Any, stiffness: Any, damping: Any, velocity_width: Any, one_way: bool, _: Mapping[str, Any]
) -> Any:
    """``K delta + C v |v|``, ``|v|`` smoothed.

    ``v |v|`` is smoothed as ``v sqrt(v^2 + w^2)``; one-way: ``C max(0, v)^2``
    with a smoothed max.
    """
    if one_way:
        vp = smooth_max0(rate, velocity_width)
        return stiffness * delta + damping * vp * vp
    return stiffness * delta + damping * smooth_abs_times(rate, velocity_width)


QUADRATIC = register_law(
    IsolatorLaw(
        name="quadratic",
        damping_unit="N s2/m2",
        damping_bounds=(1e4, 5e7),
        force=quadratic_force,
        doc="K delta + C v |v| (orifice damper)",
    )
)
