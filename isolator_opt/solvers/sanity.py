"""The physical checks a landing's result must pass before it is reported.

An integrator that was allowed too loose a tolerance, or inputs at the edge
of their ranges, can return numbers that look like a result and are not. A
result is therefore checked against what physics allows, independently of
how it was computed:

- **finite**: every output is a number;
- **energy**: kinetic plus potential energy never grows by more than the work
  the winch and the crane tip do on the rope (``E(t) - E(0) - W(t)`` may only
  fall, by what the dampers dissipate), to :data:`ENERGY_TOLERANCE` of the
  energy the landing moves; the balance is an integral over the whole run, so
  it measures the integration itself (a check at single points would pass:
  the outputs satisfy the equations of motion at every point by construction);
- **stroke** and **extension**: the compression stays within the stroke end
  and the extension stop plus what their bumpers could be pressed in by
  :data:`FORCE_FACTOR` times the hanging weight (a rigid stop: to within
  :data:`RIGID_STOP_TOLERANCE`);
- **platform**: no plunger below the platform by more than :data:`PENETRATION_LIMIT`;
- **acceleration**: ``|a_G|`` below :data:`ACCELERATION_LIMIT_G` g.

Measured on the paper's four Fig. 5 cases and on twelve violent sea states
(3 m heave at 0.2 Hz: peaks of 107 g): the energy balance held to 2.4e-5 of
the energy moved at worst, 1e-8 on calm landings; at ``solver.reltol`` 1e3
the run ended 1.7 m past the stroke end with a peak of 82 g, and at 1 its
plunger went through the platform.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..config import GRAVITY, Problem
from ..errors import SolverError

__all__ = [
    "ACCELERATION_LIMIT_G",
    "ENERGY_TOLERANCE",
    "FORCE_FACTOR",
    "PENETRATION_LIMIT",
    "RIGID_STOP_TOLERANCE",
    "PhysicalCheck",
    "PhysicalCheckFailed",
    "physical_checks",
    "pointing_at_inputs",
    "require_physical",
]

ENERGY_TOLERANCE = 1e-3
"""Largest rise of ``E - E(0) - W`` allowed, as a fraction of the energy the landing moves (40x the worst measured)."""
FORCE_FACTOR = 20.0
"""A bumper is pressed in by at most this many times the whole hanging weight (a 20 g deceleration)."""
RIGID_STOP_TOLERANCE = 1e-6
"""m: how far a rigid stop (the hybrid method's) may be passed (its constraint drift is 1e-8 m)."""
PENETRATION_LIMIT = 1e-3
"""m: how far below the platform a plunger may be read (the smoothed contact keeps it above, by 1e-8 m loaded)."""
ACCELERATION_LIMIT_G = 1000.0
"""g: no landing reads more (a plunger slamming down at 3 m/s gave 107 g); more than this is numerics."""


@dataclass(frozen=True)
class PhysicalCheck:
    """One physical check of one result."""

    name: str
    value: float
    limit: float
    sense: str
    """"<=" or ">=": how ``value`` must compare with ``limit``"""
    unit: str
    ok: bool

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return asdict(self)


class PhysicalCheckFailed(SolverError):
    """A result failed a physical check (:mod:`isolator_opt.solvers.sanity`); ``checks`` holds all of them."""

    def __init__(self, message: str, status: str = "PHYSICAL_CHECK_FAILED", checks: tuple = ()) -> None:
        super().__init__(message, status)
        self.checks = tuple(checks)

    def __reduce__(self):
        return (type(self), (self.args[0] if self.args else "", self.status, self.checks))


def _check(name: str, value: float, limit: float, sense: str, unit: str) -> PhysicalCheck:
    ok = bool(np.isfinite(value) and (value <= limit if sense == "<=" else value >= limit))
    return PhysicalCheck(name, float(value), float(limit), sense, unit, ok)


def _energy_rise(problem: Problem, t: np.ndarray, outputs: dict[str, np.ndarray]) -> tuple[float, float]:
    """The largest rise of ``E - E(0) - W`` over the run and the energy the landing moves, J."""
    energy = outputs["kinetic_energy"] + outputs["potential_energy"]
    power = outputs["supply_power"]
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    residual = energy - energy[0] - work
    rise = float(np.max(residual - np.minimum.accumulate(residual))) if np.all(np.isfinite(residual)) else np.inf
    drop = problem.platform.initial_clearance + problem.isolator.stroke
    moved = problem.total_mass * GRAVITY * drop + float(np.max(np.abs(work))) + float(np.max(outputs["kinetic_energy"]))
    return rise, moved


def physical_checks(
    problem: Problem, t: np.ndarray, outputs: dict[str, np.ndarray], *, rigid_stops: bool = False
) -> list[PhysicalCheck]:
    """Every check of the module docstring on a result's time series (``rigid_stops``: the hybrid method's).

    ``outputs`` must hold ``a_G``, ``delta``, ``gap`` and the energies
    (``kinetic_energy``, ``potential_energy``, ``supply_power``).
    """
    s = problem.isolator
    weight = problem.total_mass * GRAVITY
    non_finite = sum(int(np.size(v) - np.count_nonzero(np.isfinite(v))) for v in outputs.values())
    checks = [_check("finite outputs (values that are not numbers)", non_finite, 0, "<=", "-")]
    rise, moved = _energy_rise(problem, t, outputs)
    checks.append(
        _check(
            "energy balance (rise of kinetic + potential energy beyond the winch's work)",
            rise / moved if moved > 0 else 0.0,
            ENERGY_TOLERANCE,
            "<=",
            "of the energy moved",
        )
    )
    delta = outputs["delta"]
    reach_end = RIGID_STOP_TOLERANCE if rigid_stops else FORCE_FACTOR * weight / s.endstop_stiffness
    reach_ext = RIGID_STOP_TOLERANCE if rigid_stops else FORCE_FACTOR * weight / s.extension_stop_stiffness
    checks.append(_check("stroke within the stroke end and its bumper", np.max(delta), s.stroke + reach_end, "<=", "m"))
    checks.append(_check("extension within the extension stop and its bumper", np.min(delta), -reach_ext, ">=", "m"))
    checks.append(
        _check("plunger above the platform (least gap)", np.min(outputs["gap"]), -PENETRATION_LIMIT, ">=", "m")
    )
    checks.append(
        _check("|a_G| (largest)", np.max(np.abs(outputs["a_G"])), ACCELERATION_LIMIT_G * GRAVITY, "<=", "m/s2")
    )
    return checks


def require_physical(checks: list[PhysicalCheck], what: str) -> None:
    """Raise :class:`PhysicalCheckFailed` naming every check of ``checks`` that failed (``what``: the run)."""
    failed = [c for c in checks if not c.ok]
    if failed:
        said = "; ".join(f"{c.name}: {c.value:.4g} {c.unit}, allowed {c.sense} {c.limit:.4g}" for c in failed)
        raise PhysicalCheckFailed(f"{what}: the result fails its physical checks: {said}", checks=checks)


@contextlib.contextmanager
def pointing_at_inputs(problem: Problem) -> Iterator[None]:
    """Add to a :class:`SolverError` raised in the block the inputs that lie near an end of their range.

    An integrator's own message ("corrector convergence failed") says nothing
    of the input behind it; with inputs at the edge of the model's scales
    (:meth:`isolator_opt.config.Problem.near_range_edges`), those are the first suspects.
    """
    try:
        yield
    except SolverError as err:
        edges = problem.near_range_edges()
        if edges and err.args:
            err.args = (f"{err.args[0]}; inputs near the end of their range: {'; '.join(edges)}", *err.args[1:])
        raise
