"""Check a design against the optimiser's constraints on an independent re-simulation.

The optimiser's own numbers come from a sampled, smoothed model; a design is
only reported through a re-simulation: the IDAS simulator at tight
tolerances with its refinement windows (:func:`isolator_opt.simulate.simulate`)
and the hybrid rigid-contact method of the paper
(:func:`isolator_opt.hybrid.simulate_hybrid`). :func:`check_constraints` reads
every constraint off a :class:`~isolator_opt.results.LandingResult`. Nothing
here prints or plots.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..config import GRAVITY, Problem
from ..solvers.results import CONTACT_FRACTION, SLACK_TENSION_FRACTION, LandingResult


@dataclass(frozen=True)
class Tolerances:
    """How far a re-simulation may differ from the optimiser's model and still count as satisfying a limit.

    ``accel`` is relative to the acceleration limit; ``stroke`` in m. The
    tight IDAS re-simulation differs from the optimiser's samples only by the
    sampling (a 5 ms grid against refinement windows: a slow stroke maximum
    moves by ~1e-5 m); the hybrid method differs by the model (rigid
    contacts): issue 3 measured peaks within 1-2 % and strokes within 1 mm
    of the smooth DAE.
    """

    accel: float
    stroke: float
    speed: float


SMOOTH_TOLERANCES = Tolerances(accel=1e-3, stroke=1e-4, speed=1e-3)
HYBRID_TOLERANCES = Tolerances(accel=0.02, stroke=2e-3, speed=0.05)


@dataclass(frozen=True)
class ConstraintCheck:
    """One constraint on one re-simulation."""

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


def objective_value(problem: Problem, result: LandingResult) -> float | None:
    """The minimised quantity, m/s2: peak |a_G| from the first touchdown on (isolators only) or over the whole run."""
    m = result.metrics
    if problem.optimize.kind == "size_isolator":
        return m.peak_abs_accel_landing
    return m.peak_abs_accel


def check_constraints(problem: Problem, result: LandingResult, tolerances: Tolerances) -> list[ConstraintCheck]:
    """Every constraint of ``problem.optimize`` evaluated on ``result`` (a re-simulation of the design)."""
    o = problem.optimize
    t = result.t
    out = result.outputs
    m = result.metrics
    checks: list[ConstraintCheck] = []

    def add(name: str, value: float, limit: float, sense: str, unit: str, slack: float) -> None:
        ok = value <= limit + slack if sense == "<=" else value >= limit - slack
        checks.append(ConstraintCheck(name, float(value), float(limit), sense, unit, bool(ok)))

    add("peak |a_G| over the run", m.peak_abs_accel, o.accel_limit, "<=", "m/s2", tolerances.accel * o.accel_limit)
    landed = m.landing_times
    add("both plungers landed", float(all(x is not None for x in landed)), 1.0, ">=", "-", 0.0)
    stroke_limit = problem.isolator.stroke - o.stroke_margin
    for i, name in enumerate("BC"):
        add(f"stroke {name}", m.max_stroke[i], stroke_limit, "<=", "m", tolerances.stroke)
    add("end stop reached", float(any(m.endstop_hit)), 0.0, "<=", "-", 0.0)
    last = t >= t[-1] - o.rest_window
    corner = float(np.max(np.abs(out["attach_velocity"][:, last])))
    add(
        f"corner speed over the last {o.rest_window:g} s",
        corner,
        o.rest_speed,
        "<=",
        "m/s",
        tolerances.speed * o.rest_speed,
    )
    weight = problem.total_mass * GRAVITY
    add(
        "rope tension at the end",
        float(out["rope_tension"][-1]) / weight,
        SLACK_TENSION_FRACTION,
        "<=",
        "of the weight",
        0.0,
    )
    weights = np.array(problem.plunger_weights)
    end_force = out["platform_force"][:, -1] / weights
    add(
        "platform force at the end (least)",
        float(end_force.min()),
        CONTACT_FRACTION,
        ">=",
        "of the plunger weight",
        0.0,
    )
    if o.kind != "size_isolator":
        after = t >= o.landing_horizon
        least = float(np.min(out["platform_force"][:, after] / weights[:, None])) if after.any() else 0.0
        add(
            f"platform force from {o.landing_horizon:g} s (least)",
            least,
            CONTACT_FRACTION,
            ">=",
            "of the plunger weight",
            0.0,
        )
        v = out["release_velocity"]
        add("winch speed (max)", float(v.max()), o.winch_speed_max, "<=", "m/s", 1e-9)
        add("winch speed (min)", float(v.min()), o.winch_speed_min, ">=", "m/s", 1e-9)
        rate = np.abs(np.diff(v) / np.diff(t)) if t.size > 1 else np.zeros(1)
        finite = np.isfinite(rate)
        add(
            "winch acceleration (max)",
            float(rate[finite].max()),
            o.winch_accel_max,
            "<=",
            "m/s2",
            1e-3 * o.winch_accel_max,
        )
    return checks


def all_ok(checks: list[ConstraintCheck]) -> bool:
    """Whether every check holds."""
    return all(c.ok for c in checks)
