"""Smoothing study: the landing metrics as every smoothing width shrinks.

The smooth DAE approximates the hard contact problem; this is how a user
checks that the default widths are small enough for the number they care
about (see :meth:`isolator_opt.config.Smoothing.scaled` for the path:
contact gaps as ``factor**2``, every other width as ``factor``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..config import Problem
from ..errors import ProblemError
from ..solvers.simulate import simulate

DEFAULT_FACTORS = (2.0, 1.0, 0.5, 0.25)


@dataclass(frozen=True)
class SmoothingStep:
    """The metrics of one landing at one smoothing factor (SI)."""

    factor: float
    peak_accel: float
    peak_accel_landing: float | None
    landing_times: tuple[float | None, ...]
    max_stroke: tuple[float, ...]
    steps: int
    wall_time_s: float


def smoothing_study(problem: Problem, factors: Sequence[float] = DEFAULT_FACTORS) -> list[SmoothingStep]:
    """Simulate ``problem`` with its smoothing scaled by each factor (1 = as given).

    Raises
    ------
    ProblemError
        Before any landing is simulated, if a factor takes a width out of its
        range; its source names the factor.
    """
    scaled = []
    for factor in factors:  # every factor checked before the first landing
        try:
            scaled.append(problem.replace(smoothing=vars(problem.smoothing.scaled(factor))))
        except ProblemError as err:
            raise ProblemError(f"smoothing factor {factor:g}", err.key, err.reason, err.allowed) from None
    rows = []
    for factor, case in zip(factors, scaled):
        res = simulate(case)
        m = res.metrics
        rows.append(
            SmoothingStep(
                factor=factor,
                peak_accel=m.peak_accel,
                peak_accel_landing=m.peak_accel_landing,
                landing_times=tuple(m.landing_times),
                max_stroke=tuple(m.max_stroke),
                steps=res.solver["steps"],
                wall_time_s=res.solver["wall_time_s"],
            )
        )
    return rows


def format_study(rows: Sequence[SmoothingStep]) -> str:
    """A Markdown table of a smoothing study."""

    def num(v: float | None, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    lines = [
        "| factor | peak a_G (m/s2) | peak from touchdown (m/s2) | touchdown B (s) | touchdown C (s) "
        "| max stroke B (m) | max stroke C (m) | IDAS steps |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.factor:g} | {r.peak_accel:.4f} | {num(r.peak_accel_landing, '.4f')} "
            f"| {num(r.landing_times[0], '.5f')} | {num(r.landing_times[1], '.5f')} "
            f"| {r.max_stroke[0]:.5f} | {r.max_stroke[1]:.5f} | {r.steps} |"
        )
    return "\n".join(lines)
