r"""An orifice damper with a compressible oil column: a law with a state of its own, the chamber's pressure.

``isolator.damping_law = "compressible_orifice"``. The ``orifice`` law takes
the oil as incompressible: the pressure follows the plunger's rate at once.
Here the chamber of oil volume ``V_o`` between the piston (area ``A_p``) and
the orifice (area ``A_o``, the law's ``C`` in m2) has an effective bulk
modulus ``beta``, and its pressure ``p`` is a state. The chamber's continuity
equation and the Bernoulli orifice (Merritt, *Hydraulic Control Systems*,
Wiley 1967, eq. 3-36 for a chamber's pressure rate, ch. 3 for the orifice;
Rabie, *Fluid Power Engineering*, 2009, eq. 2.36)::

    (V_o / beta) dp/dt = A_p v - Q(p)            (v = d(delta)/dt, closing positive)
    Q(p)  = A_p u(p / kappa),  kappa = rho A_p^2 / (2 C_d^2 A_o^2)
    F     = K delta + A_p p

where ``u(s)`` is the exact inverse of the ``orifice`` law's smoothed
``u sqrt(u^2 + w^2) = s`` (w the damper velocity smoothing width)::

    u(s) = s sqrt(2 / (sqrt(w^4 + 4 s^2) + w^2))

so that in steady flow (``dp/dt = 0``) the force is the ``orifice`` law's,
without its relief and check valve: as ``beta`` grows the law tends to it
(tested by a convergence sequence), and :attr:`IsolatorLaw.force` is that
limit. The oil column is a spring ``beta A_p^2 / V_o`` in series with the
orifice (a Maxwell element): it stores ``V_o p^2 / (2 beta)``, and the orifice
dissipates ``Q p >= 0``. ``V_o`` is held at its value at full extension (the
chamber's change with the stroke is left out, as in Merritt's linearised
chamber).

Defaults: the ``orifice`` law's piston (0.1 m2), discharge coefficient
(0.611) and oil (870 kg/m3); ``beta`` 0.69 GPa, the effective bulk modulus
Merritt recommends for design (100,000 psi: oil with some entrained air and
the compliance of hoses and seals, well below pure oil's 1.5-1.8 GPa); and an
oil volume of 0.1 m3, the piston's swept volume over a 1 m stroke (a project
default). With these the oil column's stiffness is 6.9e7 N/m, against the
paper's K = 2e5 N/m spring. The state is the pressure in MPa (its absolute
tolerance is the problem's ``abstol`` in MPa). No one-way damper (the flow
in rebound is the orifice's), and the hybrid method does not run a law with
states.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca

from . import constant_force, hydropneumatic  # noqa: F401 - registered first: the laws without states lead
from .base import IsolatorLaw, LawParameter, LawState, register_law
from .orifice import OIL_PARAMETERS

PRESSURE_UNIT = 1e6
"""Pa per unit of the law's state (MPa)."""

EFFECTIVE_BULK_MODULUS = 0.69e9
"""Pa: Merritt's (1967, sec. 2.5) design value of an oil column's effective bulk modulus, 100,000 psi."""


def pressure_coefficient(area: Any, params: Mapping[str, Any]) -> Any:
    """``kappa = rho A_p^2 / (2 C_d^2 A_o^2)`` (Pa s2/m2): the orifice's pressure drop per squared plunger rate."""
    a_p, cd, rho = params["piston_area"], params["discharge_coefficient"], params["fluid_density"]
    return rho * a_p * a_p / (2.0 * cd * cd * area * area)


def plunger_rate_of_flow(s: Any, width: Any) -> Any:
    """m/s: the ``u`` with ``u sqrt(u^2 + w^2) = s`` (exact, odd and smooth for ``w > 0``)."""
    return s * ca.sqrt(2.0 / (ca.sqrt(width**4 + 4.0 * s * s) + width * width))


def steady_force(
    delta: Any, rate: Any, stiffness: Any, area: Any, velocity_width: Any, one_way: bool, params: Mapping[str, Any]
) -> Any:
    """N: the incompressible limit, ``K delta + A_p kappa v sqrt(v^2 + w^2)`` (the ``orifice`` law, no valves)."""
    kappa = pressure_coefficient(area, params)
    return stiffness * delta + params["piston_area"] * kappa * rate * ca.sqrt(rate * rate + velocity_width**2)


def _pressure(states: Sequence[Any]) -> Any:
    return states[0] * PRESSURE_UNIT


def state_force(
    delta: Any, rate: Any, states: Sequence[Any], stiffness: Any, area: Any, velocity_width: Any,
    params: Mapping[str, Any],
) -> Any:  # fmt: skip
    """N: ``K delta + A_p p``."""
    return stiffness * delta + params["piston_area"] * _pressure(states)


def state_rates(
    delta: Any, rate: Any, states: Sequence[Any], stiffness: Any, area: Any, velocity_width: Any,
    params: Mapping[str, Any],
) -> list[Any]:  # fmt: skip
    """MPa/s: ``(beta / V_o) (A_p v - Q(p))``, the chamber's continuity."""
    a_p = params["piston_area"]
    flow = a_p * plunger_rate_of_flow(_pressure(states) / pressure_coefficient(area, params), velocity_width)
    return [params["bulk_modulus"] / params["oil_volume"] * (a_p * rate - flow) / PRESSURE_UNIT]


def state_energy(states: Sequence[Any], params: Mapping[str, Any]) -> Any:
    """J: the compressed oil's ``V_o p^2 / (2 beta)``."""
    p = _pressure(states)
    return params["oil_volume"] * p * p / (2.0 * params["bulk_modulus"])


COMPRESSIBLE_ORIFICE = register_law(
    IsolatorLaw(
        name="compressible_orifice",
        damping_unit="m2",
        damping_bounds=(1e-5, 1e-2),
        force=steady_force,
        doc="K delta + A_p p, the chamber pressure p a state: compressible oil through an orifice of area C",
        damping_check="positive",  # an orifice of no area: no flow, no law
        parameters=(
            *OIL_PARAMETERS,
            LawParameter(
                "bulk_modulus",
                "Pa",
                "effective bulk modulus beta of the oil column (Merritt's design value)",
                EFFECTIVE_BULK_MODULUS,
                bounds=(1e7, 1e13),
            ),
            LawParameter(
                "oil_volume", "m3", "oil volume V_o between the piston and the orifice", 0.1, bounds=(1e-5, 100.0)
            ),
        ),  # fmt: skip
        hybrid=False,
        states=(LawState("pressure", "MPa", "the chamber's oil pressure", PRESSURE_UNIT),),
        state_force=state_force,
        state_rates=state_rates,
        state_energy=state_energy,
        one_way=False,
    )
)
