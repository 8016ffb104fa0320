"""What a run will hold in memory, estimated from its settings before anything is built, and the limit.

A landing's arrays grow with its output points: the main grid
(``solver.duration / solver.output_interval``), the refinement windows
(``solver.refine_window / solver.refine_interval`` points each), and, for the
optimiser, the sample grid times the design's sensitivity columns. Every
output point costs at least one IDAS step too, so the estimate bounds the
time as well. A run whose estimate passes :data:`MEMORY_LIMIT_BYTES` is
refused with the key to change, the estimate and the limit, instead of
failing after minutes (numpy's MemoryError, casadi's ``std::bad_alloc``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import Problem
from ..errors import ProblemError

__all__ = [
    "MEMORY_LIMIT_BYTES",
    "RunEstimate",
    "check_hybrid_run",
    "check_run",
    "check_sensitivity_run",
    "state_values",
]

MEMORY_LIMIT_BYTES = 2 * 1024**3
"""Bytes one landing may hold (2 GiB: a sweep runs one landing per core of a 24 GiB, 2-core machine with room)."""

STATE_VALUES = 10
"""States and algebraic variables per output point without devices (8 + 2): :func:`state_values` adds theirs."""
OUTPUT_VALUES = {"all": 30, "metrics": 22}
"""Output rows per point (the 2-vectors count twice): every output, or those the metrics need."""
COPIES = 3
"""Each point is held about three times: IDAS's result buffer, the run's own arrays, the merged series."""
WINDOWS_ASSUMED = 24
"""Refinement windows a landing is assumed to have for the estimate (measured: 6-20 on the paper cases)."""
EVENTS_ASSUMED = 200
"""Events of a hybrid run for its estimate (the paper cases have 14-100)."""


@dataclass(frozen=True)
class RunEstimate:
    """What a run will hold: output points and bytes."""

    points: int
    bytes: int

    @property
    def gib(self) -> float:
        """The bytes in GiB."""
        return self.bytes / 1024**3


def state_values(problem: Problem) -> int:
    """States and algebraic variables per output point: the body's, a compensator's (and the platform's
    constant that comes with one), the damping law's own in each isolator."""
    from ..physics.laws import ISOLATOR_LAWS

    device = len(problem.compensator.structure().state_names)
    law = 2 * len(ISOLATOR_LAWS[problem.isolator.damping_law].states)
    return STATE_VALUES + device + int(device > 0) + law


def _points(duration: float, interval: float) -> int:
    return int(round(duration / interval)) + 1


def _refuse(source: str, key: str, estimate: RunEstimate, what: str, change: str) -> ProblemError:
    return ProblemError(
        source,
        key,
        f"the run would hold about {estimate.gib:.3g} GiB ({what}); the limit is "
        f"{MEMORY_LIMIT_BYTES / 1024**3:g} GiB: {change}",
        f"settings within {MEMORY_LIMIT_BYTES / 1024**3:g} GiB",
    )


def check_run(problem: Problem, outputs: str = "all", source: str = "<problem>") -> RunEstimate:
    """The estimate of one IDAS landing of ``problem``; ProblemError (naming the key) past the limit.

    Parameters
    ----------
    problem : Problem
    outputs : {"all", "metrics"}
        Which outputs the run evaluates (``simulate(..., outputs=...)``).
    source : str
        Whom the error names (the problem file, for the CLI).
    """
    s = problem.solver
    per_point = 8 * COPIES * (state_values(problem) + OUTPUT_VALUES[outputs])
    main = _points(s.duration, s.output_interval)
    estimate = RunEstimate(main, main * per_point)
    if estimate.bytes > MEMORY_LIMIT_BYTES:
        raise _refuse(
            source,
            "solver.output_interval",
            estimate,
            f"{main:,} output points over solver.duration {s.duration:g} s at {s.output_interval:g} s, "
            f"{per_point} bytes each",
            "use a longer solver.output_interval or a shorter solver.duration",
        )
    if s.refine_interval > 0:
        window = _points(min(s.refine_window, s.duration), s.refine_interval)
        refined = RunEstimate(main + WINDOWS_ASSUMED * window, (main + WINDOWS_ASSUMED * window) * per_point)
        if refined.bytes > MEMORY_LIMIT_BYTES:
            raise _refuse(
                source,
                "solver.refine_interval",
                refined,
                f"{window:,} points in each refinement window of {s.refine_window:g} s at {s.refine_interval:g} s, "
                f"about {WINDOWS_ASSUMED} windows",
                "use a longer solver.refine_interval or a shorter solver.refine_window (0 turns refinement off)",
            )
        estimate = refined
    return estimate


def check_hybrid_run(problem: Problem, source: str = "<problem>") -> RunEstimate:
    """The estimate of one hybrid landing (samples on the grid and after every event); ProblemError past the limit."""
    s = problem.solver
    per_point = 8 * COPIES * (state_values(problem) + OUTPUT_VALUES["all"] + 6)  # the six multipliers too
    dense = int(round(s.refine_window / s.refine_interval)) if s.refine_interval > 0 else 0
    points = _points(s.duration, s.output_interval) + EVENTS_ASSUMED * (2 + dense)
    estimate = RunEstimate(points, points * per_point)
    if estimate.bytes > MEMORY_LIMIT_BYTES:
        key = "solver.refine_interval" if EVENTS_ASSUMED * dense > points / 2 else "solver.output_interval"
        raise _refuse(
            source,
            key,
            estimate,
            f"{points:,} samples: the output grid and {dense} after each of about {EVENTS_ASSUMED} events",
            "use a longer output or refinement interval, or a shorter duration",
        )
    return estimate


def check_sensitivity_run(problem: Problem, n_directions: int, source: str = "<problem>") -> RunEstimate:
    """The estimate of one of the optimiser's sensitivity runs (``n_directions`` design variables)."""
    o = problem.optimize
    columns = 1 + n_directions
    per_point = 8 * COPIES * columns * (state_values(problem) + OUTPUT_VALUES["metrics"])
    points = _points(problem.solver.duration, o.sample_interval)
    estimate = RunEstimate(points, points * per_point)
    if estimate.bytes > MEMORY_LIMIT_BYTES:
        raise _refuse(
            source,
            "optimize.sample_interval",
            estimate,
            f"{points:,} samples at {o.sample_interval:g} s, each with {n_directions} sensitivity columns",
            "use a longer optimize.sample_interval, a shorter solver.duration or fewer design variables",
        )
    return estimate
