"""Force laws of the hydraulic isolator (spring in parallel with a damper).

A law maps the compression ``delta`` (m, >= 0, zero fully extended), its rate
(m/s, positive closing), the stiffness ``K`` (N/m), the damping coefficient
``C`` and the damper velocity smoothing width (m/s) to the isolator force
(N, compressive positive: pushes the body up and the plunger down). New laws
(a polytropic gas spring, an orifice law with a blow-off valve) are added to
:data:`ISOLATOR_LAWS` under a new name; the model takes the law by name.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..smoothing import smooth_abs_times, smooth_max0

IsolatorLaw = Callable[[Any, Any, Any, Any, Any, bool], Any]


def linear_law(delta: Any, rate: Any, stiffness: Any, damping: Any, velocity_width: Any, one_way: bool) -> Any:
    """``K delta + C d(delta)/dt`` (C in N s/m); one-way: damper only while closing."""
    v = smooth_max0(rate, velocity_width) if one_way else rate
    return stiffness * delta + damping * v


def quadratic_law(delta: Any, rate: Any, stiffness: Any, damping: Any, velocity_width: Any, one_way: bool) -> Any:
    """``K delta + C d(delta)/dt |d(delta)/dt|`` (C in N s2/m2), ``|v|`` smoothed.

    ``v |v|`` is smoothed as ``v sqrt(v^2 + w^2)``; one-way: ``C max(0, v)^2``
    with a smoothed max.
    """
    if one_way:
        vp = smooth_max0(rate, velocity_width)
        return stiffness * delta + damping * vp * vp
    return stiffness * delta + damping * smooth_abs_times(rate, velocity_width)


ISOLATOR_LAWS: dict[str, IsolatorLaw] = {"linear": linear_law, "quadratic": quadratic_law}
"""Isolator laws by the name used in problem files (``isolator.damping_law``)."""
