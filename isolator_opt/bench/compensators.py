"""What a heave compensator costs a landing: ``simulate()`` with none, the passive, the active one and both.

In one process, each configuration after a warm-up (its compile or cache
load, its first-call costs), the median of ``repeats`` runs of the whole
default :func:`~isolator_opt.solvers.simulate.simulate` (outputs, metrics,
refinement windows), with the IDAS steps of each and its platform contact
closures (a plunger's platform force rising through ``CONTACT_FRACTION``,
half its weight, as the refinement reads a touchdown). The
ratio is the compensated landing's time over the uncompensated one's on the
same problem; the target is at most :data:`TARGET_RATIO`. Measured on the
paper's landing and on one realisation of the shipped sea state (where
compensation is used).

The closures say why a passive compensator's landing costs several
uncompensated ones: its gas carries the load's weight, nearly unchanged,
until the rod has stroked in, so the plungers touch and leave the platform
at the wave's period for tens of seconds, and each closing contact is a stiff
event that IDAS steps through (its steps grow with the closures, not with
the hook block's mode: measured with a 15 t and a 150 t hook block, 16,950
and 16,920 steps).

:func:`run_compensator_benchmark` returns plain data and prints nothing;
:func:`format_compensator_benchmark` makes the table.
"""

from __future__ import annotations

import statistics
from time import perf_counter
from typing import Any

import numpy as np

from ..config import Problem, load_problem
from ..solvers.results import CONTACT_FRACTION
from ..solvers.simulate import simulate

__all__ = ["TARGET_RATIO", "format_compensator_benchmark", "run_compensator_benchmark"]

TARGET_RATIO = 1.5
"""The most a compensated landing may cost, in uncompensated landings of the same problem."""

KINDS = ("none", "passive", "active", "passive_active")


def platform_closures(problem: Problem, outputs: dict[str, Any]) -> int:
    """How many times a plunger's platform force rises through ``CONTACT_FRACTION`` of its weight (both plungers)."""
    force = outputs.get("platform_force")
    if force is None:
        return 0
    on = np.asarray(force) > CONTACT_FRACTION * np.asarray(problem.plunger_weights)[:, None]
    return int(np.count_nonzero(np.diff(on.astype(np.int8), axis=1) > 0) + np.count_nonzero(on[:, 0]))


def _median(problem: Problem, repeats: int) -> tuple[float, int, int]:
    result = simulate(problem)  # warm-up
    times = []
    for _ in range(repeats):
        start = perf_counter()
        result = simulate(problem)
        times.append(perf_counter() - start)
    return statistics.median(times), int(result.solver["steps"]), platform_closures(problem, result.outputs)


def run_compensator_benchmark(repeats: int = 7, problems: tuple[str, ...] = ("paper", "seastate")) -> dict[str, Any]:
    """Times of a landing with each compensator kind on each shipped problem (module docstring)."""
    rows = []
    for name in problems:
        base = load_problem(name)
        times: dict[str, float] = {}
        for kind in KINDS:
            problem = base.replace(compensator={"kind": kind})
            seconds, steps, closures = _median(problem, repeats)
            times[kind] = seconds
            ratio = seconds / times["none"]
            rows.append(
                {
                    "problem": name,
                    "compensator": kind,
                    "seconds": seconds,
                    "steps": steps,
                    "closures": closures,
                    "ratio": ratio,
                    "met": None if kind == "none" else bool(ratio <= TARGET_RATIO),
                }
            )
    return {"repeats": repeats, "target_ratio": TARGET_RATIO, "rows": rows}


def format_compensator_benchmark(report: dict[str, Any]) -> str:
    """The table of :func:`run_compensator_benchmark`."""
    lines = [
        f"a landing with a heave compensator (simulate(), median of {report['repeats']}, JIT as the problem sets)",
        f"{'problem':10s} {'compensator':15s} {'time':>9s} {'steps':>7s} {'closures':>8s} {'/ none':>7s}   target",
    ]
    for r in report["rows"]:
        target = (
            "" if r["met"] is None else f"at most {report['target_ratio']:g}x " + ("met" if r["met"] else "NOT met")
        )
        lines.append(
            f"{r['problem']:10s} {r['compensator']:15s} {r['seconds'] * 1e3:7.1f} ms {r['steps']:7d} "
            f"{r['closures']:8d} {r['ratio']:6.2f}x   {target}"
        )
    return "\n".join(lines)
