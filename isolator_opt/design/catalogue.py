"""The design problem's objectives and limits: one catalogue entry each.

The evaluator (NLP rows and their Jacobian), the row exchange (which samples
enter the NLP, which broke their limit) and the verification of a design on
an independent re-simulation all read the same entries:

- an :class:`Objective` says which output is minimised (its peak magnitude
  over a window of the run), in which scale, from which sample on, and its
  value on a re-simulation;
- a :class:`Limit` says which output is bounded, per component (B, C), in
  which scale and bounds, on which samples, which samples the NLP keeps
  (the row-selection rule), any constraints linear in the design (the
  winch's acceleration), and how it is checked on a re-simulation.

Bounds in the NLP are in scaled units (output / scale, O(1)); the checks of
a re-simulation report SI values against SI limits (or fractions, where the
unit says so), as the JSON shows them. A new entry is one object passed to
:func:`register_limit` or :func:`register_objective`; ``optimize.objective``
chooses the objective by name. Nothing here integrates, prints or plots.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import GRAVITY, Problem
from ..config.sections import SEA_DESIGN_KINDS
from ..criteria import dynamic_amplification_limit, max_touchdown_speed, replace_or_append, static_hook_load
from ..solvers.results import CONTACT_FRACTION, SLACK_TENSION_FRACTION, LandingResult

if TYPE_CHECKING:
    from .space import DesignSpace

__all__ = [
    "LIMITS",
    "OBJECTIVES",
    "ConstraintCheck",
    "Limit",
    "Objective",
    "SampleWindows",
    "Tolerances",
    "objective_for",
    "register_limit",
    "register_objective",
]


# --------------------------------------------------------------------------- checks


@dataclass(frozen=True)
class Tolerances:
    """How far a re-simulation may differ from the optimiser's model and still count as satisfying a limit.

    ``accel`` is relative to the acceleration limit; ``stroke`` in m;
    ``speed`` relative to the rest speed. The tight IDAS re-simulation
    differs from the optimiser's samples only by the sampling (a 5 ms grid
    against refinement windows: a slow stroke maximum moves by ~1e-5 m); the
    hybrid method differs by the model (rigid contacts): peaks within 1-2 %
    and strokes within 1 mm of the smooth DAE (measured).
    """

    accel: float
    stroke: float
    speed: float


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

    @classmethod
    def of(cls, name: str, value: float, limit: float, sense: str, unit: str, slack: float) -> ConstraintCheck:
        """The check ``value <= limit + slack`` (``sense`` "<=") or ``value >= limit - slack``."""
        ok = value <= limit + slack if sense == "<=" else value >= limit - slack
        return cls(name, float(value), float(limit), sense, unit, bool(ok))

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return asdict(self)


# --------------------------------------------------------------------------- entries


@dataclass(frozen=True)
class SampleWindows:
    """The samples of one scenario's run on the optimiser's grid that the entries' rows are taken from."""

    t: np.ndarray
    """s, the grid"""
    objective_start: int
    """first sample of the minimised window"""
    coarse: np.ndarray
    """every ``optimize.stroke_sample_interval`` (and the last sample)"""
    first_touchdown: int = -1
    """first sample with a plunger on the platform at the run that fixed the rows (-1: none, or not known)"""

    def before_touchdown(self, lead: float) -> np.ndarray:
        """The samples more than ``lead`` (s) before the first touchdown (all of them if there was none)."""
        if self.first_touchdown < 0:
            return np.arange(self.t.size)
        return np.flatnonzero(self.t < self.t[self.first_touchdown] - lead)


@dataclass(frozen=True)
class Objective:
    """What the design minimises: the peak of ``|output[component]| / scale`` over a window of the run.

    Attributes
    ----------
    name : str
        ``optimize.objective``.
    output, component : str, int
        The model output (:data:`isolator_opt.physics.outputs.OUTPUT_NAMES`) and its row.
    scale : callable
        ``(problem) -> SI per scaled unit`` (g for an acceleration).
    upper_bound : callable
        ``(problem) -> bound on the scaled peak`` (the epigraph variable), inf for none.
    window_start : callable
        ``(problem, t, values) -> index`` of the first minimised sample of a
        run (``values``: the run's outputs by name, arrays of shape (rows, N)).
    window_outputs : tuple of str
        The outputs ``window_start`` reads.
    value : callable
        ``(problem, result) -> SI value`` of the minimised quantity on a re-simulation (None: not defined there).
    description : callable
        ``(problem) -> text`` for reports.
    unit : str
        SI unit of ``value``.
    """

    name: str
    output: str
    component: int
    scale: Callable[[Problem], float]
    upper_bound: Callable[[Problem], float]
    window_start: Callable[[Problem, np.ndarray, dict[str, np.ndarray]], int]
    value: Callable[[Problem, LandingResult], float | None]
    description: Callable[[Problem], str]
    unit: str
    window_outputs: tuple[str, ...] = ()

    @staticmethod
    def select(mag_seg: np.ndarray, sigma: float | None) -> np.ndarray:
        """The samples the NLP keeps: every local maximum of ``|y|`` above half the peak (or ``sigma``)."""
        mag = np.abs(mag_seg)
        ref = max(float(mag.max()), sigma or 0.0)
        peaks = np.zeros(mag.size, dtype=bool)
        peaks[1:-1] = (mag[1:-1] >= mag[:-2]) & (mag[1:-1] >= mag[2:])
        peaks[[0, -1]] = True
        return peaks & (mag >= 0.5 * ref)


@dataclass(frozen=True)
class Limit:
    """One limit of the design: sampled rows of an output (if any), rows linear in the design, a check.

    Attributes
    ----------
    name : str
        The NLP block's name (``<name>_B``, ``<name>_C`` for two components).
    applies : callable
        ``(problem) -> bool``: whether the limit is part of this design problem.
    output : str or None
        The bounded model output; None: no sampled rows (a check of the re-simulation only).
    components : tuple of int
        Rows of the output (0: B, 1: C for a pair), one block each.
    scale : callable
        ``(problem, component) -> SI per scaled unit``.
    bounds : callable
        ``(problem) -> (lower, upper)`` in scaled units.
    rows : callable
        ``(problem, windows) -> sample indices`` (:class:`SampleWindows`).
    select : callable
        ``(scaled values, lower, upper) -> mask`` of the samples the NLP keeps.
    linear : callable or None
        ``(problem, space, w) -> (rows, lower, upper)``: constraints linear in the design.
    check : callable or None
        ``(problem, result, tolerances) -> [ConstraintCheck]`` on a re-simulation.
    """

    name: str
    applies: Callable[[Problem], bool]
    output: str | None = None
    components: tuple[int, ...] = (0,)
    scale: Callable[[Problem, int], float] | None = None
    bounds: Callable[[Problem], tuple[float, float]] | None = None
    rows: Callable[[Problem, SampleWindows], np.ndarray] | None = None
    select: Callable[[np.ndarray, float, float], np.ndarray] | None = None
    linear: Callable[[Problem, DesignSpace, Any], tuple[list[Any], list[float], list[float]]] | None = None
    check: Callable[[Problem, LandingResult, Tolerances], list[ConstraintCheck]] | None = None

    def block_names(self) -> list[str]:
        """The NLP blocks of this limit (one per component), or [] without sampled rows."""
        if self.output is None:
            return []
        if len(self.components) == 1:
            return [self.name]
        return [f"{self.name}_{'BC'[c]}" for c in self.components]


OBJECTIVES: dict[str, Objective] = {}
"""Objectives by ``optimize.objective``."""

LIMITS: list[Limit] = []
"""Limits in the order of the NLP's blocks and of the verification's checks."""


def register_objective(objective: Objective) -> Objective:
    """Add ``objective`` to :data:`OBJECTIVES` (replacing one of the same name); returns it."""
    OBJECTIVES[objective.name] = objective
    return objective


def register_limit(limit: Limit) -> Limit:
    """Append ``limit`` to :data:`LIMITS` (replacing one of the same name in its place); returns it."""
    return replace_or_append(LIMITS, limit)


def objective_names() -> tuple[str, ...]:
    """The registered objectives' names (the choices of ``optimize.objective``)."""
    return tuple(OBJECTIVES)


def objective_for(problem: Problem) -> Objective:
    """The objective ``problem.optimize.objective`` names."""
    return OBJECTIVES[problem.optimize.objective]


# --------------------------------------------------------------------------- the built-in entries


def _always(_: Problem) -> bool:
    return True


def _payout_designed(problem: Problem) -> bool:
    """The payout is part of the design (its winch limits apply; the peak is minimised over the whole run)."""
    o = problem.optimize
    if o.kind in SEA_DESIGN_KINDS:
        return bool(o.law_bounds) or o.heave_feedback
    return o.kind != "size_isolator"


def _device_designed(problem: Problem) -> bool:
    """A compensator's numbers are variables (``optimize.compensator_bounds``): it acts from the start on."""
    return bool(problem.optimize.compensator_bounds)


def _whole_run(problem: Problem) -> bool:
    """The design acts before the first touchdown (the payout or a compensator): the peak of the whole run counts."""
    return _payout_designed(problem) or _device_designed(problem)


def _scheduled(problem: Problem) -> bool:
    """A payout schedule is designed (its landing horizon applies: the schedule decides when it lands)."""
    return problem.optimize.kind in ("payout_schedule", "codesign")


def _at_sea(problem: Problem) -> bool:
    """Designed over realisations of a sea state (where the touchdown speed binds)."""
    return problem.optimize.kind in SEA_DESIGN_KINDS


def _touchdown_designed(problem: Problem) -> bool:
    """At sea, with a variable that sets the touchdown speed: the payout (a law's field, the feedback), a
    compensator's number or the Hs.

    K and C act only after contact: an isolator-only design cannot hold a realisation whose touchdown
    is too fast, or whose rope goes slack or snaps before it (an NLP with them stalled for minutes on
    such realisations), so these are left to the held-out verdict there.
    """
    o = problem.optimize
    return _at_sea(problem) and (
        o.kind == "max_hs" or bool(o.law_bounds) or o.heave_feedback or _device_designed(problem)
    )


def first_touchdown(problem: Problem, values: dict[str, np.ndarray]) -> int:
    """The first sample with a plunger on the platform (-1: none, or the platform force not computed)."""
    force = values.get("platform_force")
    if force is None:
        return -1
    weights = np.array(problem.plunger_weights)
    down = np.any(force > CONTACT_FRACTION * weights[:, None], axis=0)
    return int(np.argmax(down)) if down.any() else -1


def _first_touchdown_window(problem: Problem, t: np.ndarray, values: dict[str, np.ndarray]) -> int:
    """From ``touchdown_lead`` before the first touchdown when only the isolators are designed, else from 0.

    The start transient does not depend on the isolators; the payout and a compensator act on it.
    """
    o = problem.optimize
    if _whole_run(problem):
        return 0
    first = first_touchdown(problem, values)
    first = t.size - 1 if first < 0 else first
    return int(np.searchsorted(t, t[first] - o.touchdown_lead))


PEAK_ACCEL = register_objective(
    Objective(
        name="peak_accel",
        output="a_G",
        component=0,
        scale=lambda problem: GRAVITY,
        upper_bound=lambda problem: problem.criteria.equipment_acceleration / GRAVITY,
        window_start=_first_touchdown_window,
        value=lambda problem, result: (
            result.metrics.peak_abs_accel_landing if not _whole_run(problem) else result.metrics.peak_abs_accel
        ),
        description=lambda problem: (
            "peak |a_G| from the first touchdown on" if not _whole_run(problem) else "peak |a_G| over the whole run"
        ),
        unit="m/s2",
        window_outputs=("platform_force",),
    )
)


def _bound_check(name: str, values: np.ndarray, limit: float, sense: str, unit: str, slack: float) -> ConstraintCheck:
    """``max(values) <= limit`` or ``min(values) >= limit`` (``sense``), within ``slack``."""
    value = float(np.max(values)) if sense == "<=" else float(np.min(values))
    return ConstraintCheck.of(name, value, limit, sense, unit, slack)


def _accel_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    return [
        ConstraintCheck.of(
            "peak |a_G| over the run",
            result.metrics.peak_abs_accel,
            problem.criteria.equipment_acceleration,
            "<=",
            "m/s2",
            tol.accel * problem.criteria.equipment_acceleration,
        )
    ]


def _landed_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    landed = result.metrics.landing_times
    return [ConstraintCheck.of("both plungers landed", float(all(x is not None for x in landed)), 1.0, ">=", "-", 0.0)]


def _stroke_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    limit = problem.isolator.stroke - problem.criteria.stroke_margin
    return [
        ConstraintCheck.of(f"stroke {name}", result.metrics.max_stroke[i], limit, "<=", "m", tol.stroke)
        for i, name in enumerate("BC")
    ]


def _endstop_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    return [ConstraintCheck.of("end stop reached", float(any(result.metrics.endstop_hit)), 0.0, "<=", "-", 0.0)]


def _rest_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    o = problem.optimize
    t = result.t
    last = t >= t[-1] - o.rest_window
    corner = float(np.max(np.abs(result.outputs["attach_velocity"][:, last])))
    name = f"corner speed over the last {o.rest_window:g} s"
    return [ConstraintCheck.of(name, corner, o.rest_speed, "<=", "m/s", tol.speed * o.rest_speed)]


def _rope_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    weight = problem.total_mass * GRAVITY
    value = float(result.outputs["rope_tension"][-1]) / weight
    return [ConstraintCheck.of("rope tension at the end", value, SLACK_TENSION_FRACTION, "<=", "of the weight", 0.0)]


def _platform_end_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    weights = np.array(problem.plunger_weights)
    end_force = result.outputs["platform_force"][:, -1] / weights
    return [
        _bound_check(
            "platform force at the end (least)", end_force, CONTACT_FRACTION, ">=", "of the plunger weight", 0.0
        )
    ]


def _horizon_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    o = problem.optimize
    weights = np.array(problem.plunger_weights)
    after = result.t >= o.landing_horizon
    least = float(np.min(result.outputs["platform_force"][:, after] / weights[:, None])) if after.any() else 0.0
    name = f"platform force from {o.landing_horizon:g} s (least)"
    return [ConstraintCheck.of(name, least, CONTACT_FRACTION, ">=", "of the plunger weight", 0.0)]


def _winch_speed_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    o = problem.optimize
    v = result.outputs["release_velocity"]
    return [
        _bound_check("winch speed (max)", v, o.winch_speed_max, "<=", "m/s", 1e-9),
        _bound_check("winch speed (min)", v, o.winch_speed_min, ">=", "m/s", 1e-9),
    ]


def _winch_accel_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    o = problem.optimize
    t, v = result.t, result.outputs["release_velocity"]
    rate = np.abs(np.diff(v) / np.diff(t)) if t.size > 1 else np.zeros(1)
    finite = np.isfinite(rate)
    return [
        ConstraintCheck.of(
            "winch acceleration (max)",
            float(rate[finite].max()),
            o.winch_accel_max,
            "<=",
            "m/s2",
            1e-3 * o.winch_accel_max,
        )
    ]


def _winch_accel_rows(problem: Problem, space: DesignSpace, w: Any) -> tuple[list[Any], list[float], list[float]]:
    """Winch acceleration limits between payout nodes, as constraints linear in the design ``w``."""
    o = problem.optimize
    rows: list[Any] = []
    lo: list[float] = []
    hi: list[float] = []
    if space.law_fields and hasattr(problem.payout, "winch_accelerations"):
        # a landing law's own speed changes, as expressions of its fields (variables or numbers)
        values: dict[str, Any] = {f.name: getattr(problem.payout, f.name) for f in dataclasses.fields(problem.payout)}
        for i, name in enumerate(space.names):
            if name.startswith("payout."):
                values[name.removeprefix("payout.")] = w[i] * space.scales[i]
        if space.has("payout_gain"):
            k = space.names.index("payout_gain")
            values["heave_feedback_gain"] = w[k] * space.scales[k]
        gain = values["heave_feedback_gain"]
        for accel in problem.payout.winch_accelerations(values):
            for sign in (1.0, -1.0):
                rows.append(accel + sign * gain * problem.sea.acceleration_bound)
                lo.append(-o.winch_accel_max)
                hi.append(o.winch_accel_max)
        return rows, lo, hi
    if not space.payout_times:
        return rows, lo, hi
    v = space.payout_velocity_terms(w)
    h = o.payout_node_interval
    rate: list[Any] = [(v[k + 1] - v[k]) / h for k in range(len(v) - 1)]
    if space.has("payout_gain"):
        # |dv/dt| <= |v_sched'| + |k| max|d2z_f/dt2| <= a_max: both signs of both terms
        g = w[space.names.index("payout_gain")] * problem.sea.acceleration_bound
        for r in rate:
            for sign in (1.0, -1.0):
                rows += [r + sign * g]
                lo.append(-o.winch_accel_max)
                hi.append(o.winch_accel_max)
        if not rate:
            rows.append(g)
            lo.append(-o.winch_accel_max)
            hi.append(o.winch_accel_max)
    else:
        rows += rate
        lo += [-o.winch_accel_max] * len(rate)
        hi += [o.winch_accel_max] * len(rate)
    return rows, lo, hi


def _touchdown_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    limit = problem.criteria.touchdown_speed
    speed = max_touchdown_speed(problem, result.metrics)
    return [ConstraintCheck.of("touchdown speed", speed, limit, "<=", "m/s", 1e-3 * limit)]


def _hook_load_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    limit = dynamic_amplification_limit(problem)[0]
    value = result.metrics.peak_tension / static_hook_load(problem)
    return [ConstraintCheck.of("hook load (dynamic amplification)", value, limit, "<=", "of the static", 1e-3)]


def _slack_sling_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    limit = problem.criteria.min_tension_share
    value = result.metrics.min_tension_before_landing / static_hook_load(problem)
    return [ConstraintCheck.of("rope tension before touchdown", value, limit, ">=", "of the static", 1e-3)]


def _hook_scale(problem: Problem, component: int = 0) -> float:
    return static_hook_load(problem)


def _daf_bounds(problem: Problem) -> tuple[float, float]:
    return (-np.inf, dynamic_amplification_limit(problem)[0])


def _winch_scale(problem: Problem) -> float:
    o = problem.optimize
    return max(abs(o.winch_speed_min), abs(o.winch_speed_max))


def _near_upper(width: float) -> Callable[[np.ndarray, float, float], np.ndarray]:
    def select(seg: np.ndarray, lo: float, hi: float) -> np.ndarray:
        return seg >= hi - width

    return select


def _peaks_near_upper(width: float) -> Callable[[np.ndarray, float, float], np.ndarray]:
    """The local maxima (a plateau's first sample) within ``width`` of the upper bound, and the last sample."""

    def select(seg: np.ndarray, lo: float, hi: float) -> np.ndarray:
        out = np.zeros(seg.size, dtype=bool)
        if seg.size < 3:
            return seg >= hi - width
        rise = np.diff(seg)
        peak = np.zeros(seg.size, dtype=bool)
        peak[1:-1] = (rise[:-1] > 0) & (rise[1:] <= 0)
        peak[0], peak[-1] = rise[0] <= 0, rise[-1] >= 0
        out[:] = peak & (seg >= hi - width)
        return out

    return select


def _stroke_limit(
    name: str, applies: Callable[[Problem], bool], select: Callable[[np.ndarray, float, float], np.ndarray]
) -> Limit:
    """No end-stop impact: the compression stays below the stroke minus the margin (rows by ``select``)."""
    return Limit(
        name=name,
        applies=applies,
        output="delta",
        components=(0, 1),
        scale=lambda problem, i: problem.isolator.stroke,
        bounds=lambda problem: (-np.inf, 1.0 - problem.criteria.stroke_margin / problem.isolator.stroke),
        rows=lambda problem, w: w.coarse,
        select=select,
        check=_stroke_check,
    )


COMPENSATOR_STROKE_MARGIN = 0.05
"""Share of an in-line compensator's stroke kept clear at each end (a project default): while the load
hangs, its rod never reaches the stops, which would pass the load's inertia straight to the hook block and
the rope. After the touchdown the platform takes the load and the gas closes the rod onto its stop: that is
the device's normal end, not a broken limit."""


def _has_compensator_stroke(problem: Problem) -> bool:
    return hasattr(problem.compensator, "stroke")


def _compensator_stroke_check(problem: Problem, result: LandingResult, tol: Tolerances) -> list[ConstraintCheck]:
    stroke = float(problem.compensator.stroke)  # type: ignore[attr-defined]
    landed = [t for t in result.metrics.landing_times if t is not None]
    hanging = result.t < min(landed) - problem.optimize.touchdown_lead if landed else np.ones(result.t.size, bool)
    x = result.outputs["compensator_stroke"][hanging]
    margin = COMPENSATOR_STROKE_MARGIN * stroke
    return [
        ConstraintCheck.of(
            "compensator rod off its retracted stop (hanging)", float(x.min()), margin, ">=", "m", tol.stroke
        ),
        ConstraintCheck.of(
            "compensator rod off its extended stop (hanging)", float(x.max()), stroke - margin, "<=", "m", tol.stroke
        ),
    ]


def _everything(seg: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return np.ones(seg.size, dtype=bool)


for _limit in (
    # |a_G| <= the limit outside the minimised window (inside it, sigma <= the limit bounds it)
    Limit(
        name="accel_limit",
        applies=_always,
        output="a_G",
        scale=lambda problem, i: GRAVITY,
        bounds=lambda problem: (
            -problem.criteria.equipment_acceleration / GRAVITY,
            problem.criteria.equipment_acceleration / GRAVITY,
        ),
        rows=lambda problem, w: np.arange(0, w.objective_start),
        select=lambda seg, lo, hi: np.abs(seg) >= 0.8 * hi,
        check=_accel_check,
    ),
    Limit(name="both_landed", applies=_always, check=_landed_check),
    # no end-stop impact: the compression stays below the stroke minus the margin
    _stroke_limit("stroke", lambda problem: not _at_sea(problem), _near_upper(0.2)),
    # at sea the same limit with only its local maxima near the bound as rows: a soft isolator's static
    # compression sits within 0.2 S of the bound for the whole rest after the landing (measured: 10,700
    # of 10,950 rows over 4 realisations, and IPOPT took 524 iterations)
    _stroke_limit("stroke_peaks", _at_sea, _peaks_near_upper(0.2)),
    Limit(name="end_stop", applies=_always, check=_endstop_check),
    # an in-line compensator's rod stays off both its stops while the load hangs (its rest included)
    Limit(
        name="compensator_stroke",
        applies=_has_compensator_stroke,
        output="compensator_stroke",
        scale=lambda problem, i: problem.compensator.stroke,  # type: ignore[attr-defined]
        bounds=lambda problem: (COMPENSATOR_STROKE_MARGIN, 1.0 - COMPENSATOR_STROKE_MARGIN),
        rows=lambda problem, w: w.before_touchdown(problem.optimize.touchdown_lead),
        select=lambda seg, lo, hi: (seg <= lo + 0.15) | (seg >= hi - 0.15),
        check=_compensator_stroke_check,
    ),
    # at rest on the isolators: corner speeds over the last rest window
    Limit(
        name="rest_speed",
        # not at sea: a sea state's landings are judged by the criteria (a landing that did not
        # happen counts as a break), not by being at rest at a fixed end time
        applies=lambda problem: not _at_sea(problem),
        output="attach_velocity",
        components=(0, 1),
        scale=lambda problem, i: problem.optimize.rest_speed,
        bounds=lambda problem: (-1.0, 1.0),
        rows=lambda problem, w: w.coarse[w.t[w.coarse] >= w.t[-1] - problem.optimize.rest_window],
        select=lambda seg, lo, hi: np.abs(seg) >= 0.5,
        check=_rest_check,
    ),
    # and the rope slack at the end
    Limit(
        name="rope_slack",
        applies=_always,
        output="rope_tension",
        scale=lambda problem, i: problem.total_mass * GRAVITY,
        bounds=lambda problem: (-np.inf, SLACK_TENSION_FRACTION),
        rows=lambda problem, w: np.array([w.t.size - 1]),
        select=_everything,
        check=_rope_check,
    ),
    Limit(name="platform_at_end", applies=_always, check=_platform_end_check),
    # both plungers on the platform from the landing horizon on (payout designs: the payout decides when)
    Limit(
        name="landed",
        applies=_scheduled,
        output="platform_force",
        components=(0, 1),
        scale=lambda problem, i: problem.plunger_weights[i],
        bounds=lambda problem: (CONTACT_FRACTION, np.inf),
        rows=lambda problem, w: w.coarse[w.t[w.coarse] >= problem.optimize.landing_horizon],
        select=lambda seg, lo, hi: seg <= 4.0 * lo,
        check=_horizon_check,
    ),
    Limit(
        name="winch_speed",
        applies=_payout_designed,
        output="release_velocity",
        scale=lambda problem, i: _winch_scale(problem),
        bounds=lambda problem: (
            problem.optimize.winch_speed_min / _winch_scale(problem),
            problem.optimize.winch_speed_max / _winch_scale(problem),
        ),
        rows=lambda problem, w: w.coarse,
        select=lambda seg, lo, hi: (seg >= hi - 0.1) | (seg <= lo + 0.1),
        check=_winch_speed_check,
    ),
    Limit(name="winch_accel", applies=_payout_designed, linear=_winch_accel_rows, check=_winch_accel_check),
    # at sea the touchdown speed binds (the winch and the heave set it, not the isolator): the smooth
    # approach speed of each plunger (physics/outputs.py) on every sample, the criterion on a re-simulation
    Limit(
        name="touchdown_speed",
        applies=_touchdown_designed,
        output="approach_speed",
        components=(0, 1),
        scale=lambda problem, i: problem.criteria.touchdown_speed,
        # 1 % below the limit: the sampled approach reads a touchdown up to 1 % slow (APPROACH_WIDTH)
        bounds=lambda problem: (-np.inf, 0.99),
        rows=lambda problem, w: np.arange(w.t.size),
        select=_near_upper(0.4),
        check=_touchdown_check,
    ),
    # the hook load (the dynamic amplification and the snap loads after a slack, one limit for both:
    # the peak tension of the whole run bounds the snaps' peaks) and no slack sling before touchdown
    Limit(
        name="hook_load",
        applies=_touchdown_designed,
        output="rope_tension",
        scale=_hook_scale,
        bounds=_daf_bounds,
        rows=lambda problem, w: np.arange(w.t.size),
        # within 3 % of the static load of the limit (the rope holds about 1.0 most of the time)
        select=lambda seg, lo, hi: seg >= hi - 0.03,
        check=_hook_load_check,
    ),
    Limit(
        name="slack_sling",
        applies=_touchdown_designed,
        output="rope_tension",
        scale=_hook_scale,
        bounds=lambda problem: (problem.criteria.min_tension_share, np.inf),
        # before the touchdown (less a lead: the design moves it), where a slack sling is a hazard
        rows=lambda problem, w: w.before_touchdown(problem.optimize.touchdown_lead),
        select=lambda seg, lo, hi: seg <= lo + 0.3,
        check=_slack_sling_check,
    ),
):
    register_limit(_limit)


def applicable_limits(problem: Problem) -> list[Limit]:
    """The limits of ``problem``'s design problem, in catalogue order."""
    return [limit for limit in LIMITS if limit.applies(problem)]


def checks_of(problem: Problem, result: LandingResult, tolerances: Tolerances) -> list[ConstraintCheck]:
    """Every check of ``problem``'s limits on ``result`` (a re-simulation), in catalogue order."""
    out: list[ConstraintCheck] = []
    for limit in applicable_limits(problem):
        if limit.check is not None:
            out += limit.check(problem, result, tolerances)
    return out
