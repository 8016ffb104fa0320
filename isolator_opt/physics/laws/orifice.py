r"""Hydraulic isolator laws beyond the paper's two: an orifice damper with a relief and a check valve, and a
linear damper with a check valve.

**orifice** (``isolator.damping_law = "orifice"``): a linear spring and a
piston of area ``A_p`` that drives oil of density ``rho`` through a
sharp-edged orifice of area ``A_o`` (the law's ``C``, in m2, the quantity the
optimiser sizes), in the Bernoulli form of the orifice equation
(``Q = C_d A_o sqrt(2 dp / rho)``: Merritt, *Hydraulic Control Systems*, Wiley
1967, ch. 3; Rabie, *Fluid Power Engineering*, McGraw-Hill 2009, eq. 2.36)::

    Q  = A_p v                                  (v = d(delta)/dt, closing positive)
    dp = rho Q |Q| / (2 C_d^2 A_o^2)            (C_d = pi / (pi + 2) = 0.611: a sharp-edged orifice, Merritt)
    F  = K delta + A_p relief(dp)

which is the paper's quadratic law with ``C = rho A_p^3 / (2 C_d^2 A_o^2)``
(tested). In rebound the oil returns through the orifice and a check valve
opens a second path: the area is ``rebound_area_ratio A_o`` (1: no check
valve). ``v |v|`` is smoothed as the quadratic law's ``v sqrt(v^2 + w^2)``.
The relief (blow-off) valve caps the pressure at its cracking
pressure ``p_c``, smoothed as ``relief(dp) = dp / (1 + (dp / p_c)^n)^(1/n)``
with ``n = relief_sharpness`` (even powers of ``dp / p_c``, so smooth at every
``dp``; below ``p_c / 2`` it takes off less than 0.05 % with the default
``n = 8``, at ``p_c`` 8 %, and it tends to ``p_c`` beyond). It acts in both
directions. Defaults: ``A_p`` 0.1 m2 (a 357 mm bore: with the paper's
``C = 5e6 N s2/m2`` it is an orifice of 4.8 cm2), ``rho`` 870 kg/m3 (a
mineral hydraulic oil of ISO VG 32-46 at 40 degC), ``p_c`` 35 MPa (350 bar, a
common system rating) and ``n = 8`` are project defaults.

**linear_check** (``"linear_check"``): ``F = K delta + C v`` in compression
and ``K delta + r C v`` in rebound (a check valve, ``r = rebound_ratio``),
written ``C (r v + (1 - r) max(0, v))`` with the max smoothed over the damper
velocity width ``w`` as the one-way damper's
(:func:`~isolator_opt.physics.smoothing.smooth_max0`: at most ``(1 - r) C w /
2`` off: 62 N at most for C = 5e5 N s/m). ``r = 1`` is the linear law; 0 the one-way
damper. The default 1 is a project default.

``one_way`` (``isolator.one_way_damper``) takes the rebound damping of either
law to zero, as it does for the paper's laws.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..smoothing import smooth_max0
from . import linear, quadratic  # noqa: F401 - registered first: the paper's laws lead every list of laws
from .base import IsolatorLaw, LawParameter, register_law

DISCHARGE_COEFFICIENT = 0.611
"""C_d of a sharp-edged orifice, ``pi / (pi + 2)`` (von Mises' free streamline, as Merritt 1967 ch. 3 gives it;
Rabie 2009, eq. 2.39)."""


def orifice_coefficient(area: Any, parameters: Mapping[str, Any]) -> Any:
    """The quadratic law's ``C`` (N s2/m2) of an orifice of ``area`` (m2): ``rho A_p^3 / (2 C_d^2 A_o^2)``.

    Numbers or CasADi expressions (the law's force uses it on the model's parameters)."""
    a_p, cd, rho = parameters["piston_area"], parameters["discharge_coefficient"], parameters["fluid_density"]
    return rho * a_p**3 / (2.0 * cd * cd * area * area)


def orifice_area(coefficient: float, parameters: Mapping[str, float]) -> float:
    """The orifice area (m2) whose quadratic ``C`` is ``coefficient``: :func:`orifice_coefficient` inverted."""
    a_p, cd, rho = parameters["piston_area"], parameters["discharge_coefficient"], parameters["fluid_density"]
    return (rho * a_p**3 / (2.0 * cd * cd * coefficient)) ** 0.5


def relief(dp: Any, cracking: Any, sharpness: Any) -> Any:
    """The smoothed relief valve: ``dp / (1 + (dp / p_c)^n)^(1/n)``, the power as ``((dp / p_c)^2)^(n/2)``."""
    r = dp / cracking
    return dp / (1.0 + (r * r) ** (0.5 * sharpness)) ** (1.0 / sharpness)


def orifice_force(
    delta: Any, rate: Any, stiffness: Any, area: Any, velocity_width: Any, one_way: bool, params: Mapping[str, Any]
) -> Any:
    """``K delta + A_p relief(rho (A_p v)|A_p v| / (2 C_d^2 A(v)^2))`` (module docstring); ``|v|`` smoothed."""
    a_p = params["piston_area"]
    base = orifice_coefficient(area, params)  # N s2/m2: the quadratic law's C through A_o
    if one_way:
        vp = smooth_max0(rate, velocity_width)
        damper = base * vp * vp
    else:
        # the flow's area: A_o closing, ratio A_o opening (the check valve's path). v|v| split into its closing
        # and opening parts, each a smoothed max: their difference of squares is the quadratic law's
        # v sqrt(v^2 + w^2) exactly, and no step function divides by |v| (the hybrid method's width 0)
        closing, opening = smooth_max0(rate, velocity_width), smooth_max0(-rate, velocity_width)
        ratio = params["rebound_area_ratio"]
        damper = base * (closing * closing - opening * opening / (ratio * ratio))
    dp = damper / a_p
    return stiffness * delta + a_p * relief(dp, params["relief_pressure"], params["relief_sharpness"])


def linear_check_force(
    delta: Any, rate: Any, stiffness: Any, damping: Any, velocity_width: Any, one_way: bool, params: Mapping[str, Any]
) -> Any:
    """``K delta + C (r v + (1 - r) max(0, v))``: ``C`` closing, ``r C`` opening (module docstring)."""
    if one_way:
        return stiffness * delta + damping * smooth_max0(rate, velocity_width)
    r = params["rebound_ratio"]
    # r v + (1 - r) max(0, v), the max smoothed as the one-way damper's (no step dividing by |v| at width 0)
    return stiffness * delta + damping * (r * rate + (1.0 - r) * smooth_max0(rate, velocity_width))


OIL_PARAMETERS = (
    LawParameter("piston_area", "m2", "piston area A_p that displaces the oil", 0.1, bounds=(1e-4, 10.0)),
    LawParameter(
        "discharge_coefficient", "-", "discharge coefficient C_d (sharp-edged: 0.611)", DISCHARGE_COEFFICIENT,
        bounds=(0.1, 1.0),
    ),
    LawParameter(
        "fluid_density", "kg/m3", "oil density rho (mineral oil ISO VG 32-46: 870)", 870.0, bounds=(500.0, 2000.0)
    ),
)  # fmt: skip
"""The piston and the oil of an orifice damper: the parameters every orifice law has, in this order."""


ORIFICE = register_law(
    IsolatorLaw(
        name="orifice",
        damping_unit="m2",
        damping_bounds=(1e-5, 1e-2),
        force=orifice_force,
        doc="K delta + A_p dp(Q), Bernoulli orifice of area C (m2), check valve, relief valve",
        damping_check="positive",  # an orifice of no area: no flow, no law
        parameters=(
            *OIL_PARAMETERS,
            LawParameter(
                "rebound_area_ratio",
                "-",
                "flow area rebound / compression (check valve; 1: none)",
                1.0,
                bounds=(0.01, 100.0),
            ),
            LawParameter(
                # up to 1e20 Pa: a valve that never opens (the plain orifice) is a value, not another law
                "relief_pressure",
                "Pa",
                "relief valve's cracking pressure p_c (35 MPa: 350 bar)",
                35e6,
                bounds=(1e4, 1e20),
            ),
            LawParameter(
                # at least 2: ((dp/p_c)^2)^(n/2) is then smooth at dp = 0; above 64 the cap is a corner IDAS must find
                "relief_sharpness",
                "-",
                "exponent n of the smoothed relief (higher: sharper)",
                8.0,
                bounds=(2.0, 64.0),
            ),
        ),
    )
)

LINEAR_CHECK = register_law(
    IsolatorLaw(
        name="linear_check",
        damping_unit="N s/m",
        damping_bounds=(1e4, 2e7),
        force=linear_check_force,
        doc="K delta + C v closing, rebound_ratio C v opening (check valve)",
        parameters=(
            LawParameter(
                "rebound_ratio",
                "-",
                "damping rebound / compression (1: the linear law)",
                1.0,
                "nonnegative",
                (0.0, 100.0),
            ),
        ),
    )
)
