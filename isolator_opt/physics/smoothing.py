"""Smooth replacements of the model's non-smooth laws (CasADi or NumPy).

Every function takes the smoothing width in the units of its argument and
tends to the hard law as the width goes to 0. They work on CasADi SX/MX and on
NumPy arrays alike (only arithmetic and ``sqrt``/``asinh`` are used), so the
metrics code and the tests can evaluate the very same laws.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np


def _sqrt(x: Any) -> Any:
    return np.sqrt(x) if isinstance(x, (np.ndarray, float, int)) else ca.sqrt(x)


def _asinh(x: Any) -> Any:
    return np.arcsinh(x) if isinstance(x, (np.ndarray, float, int)) else ca.asinh(x)


def smooth_max0(x: Any, width: Any) -> Any:
    """Smoothed ``max(0, x)``: ``(x + sqrt(x^2 + width^2)) / 2``.

    Exceeds ``max(0, x)`` by at most ``width / 2`` (at ``x = 0``); the excess
    decays as ``width^2 / (4 |x|)``. Its inverse is
    :func:`smooth_max0_inverse`.
    """
    return 0.5 * (x + _sqrt(x * x + width * width))


def smooth_max0_inverse(y: Any, width: Any) -> Any:
    """The ``x`` with ``smooth_max0(x, width) == y`` for ``y > 0``: ``y - width^2 / (4 y)``."""
    return y - width * width / (4.0 * y)


def smooth_max0_integral(x: Any, width: Any) -> Any:
    """Antiderivative of :func:`smooth_max0` in ``x``, zero at ``x = 0``.

    Used for the potential energy of smoothed one-sided springs (energy tests).
    """
    r = _sqrt(x * x + width * width)
    return 0.25 * (x * x + x * r + width * width * _asinh(x / width))


def smooth_step(x: Any, width: Any) -> Any:
    """Smoothed Heaviside step of ``x``: ``(1 + x / sqrt(x^2 + width^2)) / 2``."""
    return 0.5 * (1.0 + x / _sqrt(x * x + width * width))


def smooth_abs_times(v: Any, width: Any) -> Any:
    """Smoothed ``v |v|`` for quadratic damping: ``v sqrt(v^2 + width^2)``."""
    return v * _sqrt(v * v + width * width)


def fischer_burmeister(a: Any, b: Any) -> Any:
    """Smoothed Fischer-Burmeister residual whose root is ``a b = 1`` with ``a, b > 0``.

    ``a + b - sqrt(a^2 + b^2 + 2)``, written in the equivalent form
    ``2 (a b - 1) / (a + b + sqrt(a^2 + b^2 + 2))``, which does not cancel
    catastrophically when one argument is large (an open contact: gap much
    larger than its smoothing width). ``a`` and ``b`` are the dimensionless
    gap and force, each divided by its own scale, so that the complementarity
    ``gap >= 0, force >= 0, gap force = 0`` is smoothed to
    ``gap force = gap_scale force_scale``.
    """
    return 2.0 * (a * b - 1.0) / (a + b + _sqrt(a * a + b * b + 2.0))


def one_sided_kelvin_voigt(penetration: Any, rate: Any, stiffness: Any, damping: Any, width: Any) -> Any:
    """Smoothed force of a spring-damper that acts only in contact and never pulls.

    Hard law: ``max(0, k x + c dx/dt)`` for ``x >= 0``, else 0, with ``x`` the
    penetration (m). Smoothed: ``smooth_max0(k x + c dx/dt * step(x), k width)``:
    the damper is gated by a smoothed step of the penetration so that a fast
    approach does not pull before contact. Used for the rope (penetration =
    elongation) and the stroke-end bumper.
    """
    return smooth_max0(stiffness * penetration + damping * rate * smooth_step(penetration, width), stiffness * width)
