"""Sweeps: many landings of one model structure, in parallel processes.

A sweep is a list of problems that differ in their numbers (sea state,
isolator, payout), so that every worker builds the model and its integrators
once and reuses them. Each landing is simulated with ``outputs="metrics"``;
its outcome is a plain dict (picklable, JSON-able): the metrics, or the IDAS
status of a failure. A failure never stops the sweep: it is recorded and the
sweep goes on (casadi's mapped calls would raise for the whole batch).

Nothing here prints: progress is reported through a callback, which the CLI
connects to a progress bar. The same ``landing_outcome`` function is what a
Dask cluster would map over the points.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from typing import Any

import numpy as np

from ..config import Problem
from ..errors import SolverError
from ..physics.inputs import SinusoidSea
from ..solvers.simulate import simulate


def sweep_settings(problem: Problem) -> Problem:
    """``problem`` with the solver settings used in sweeps.

    The DAE and the outputs are compiled (``jit``: 0.5 s once per worker, then
    a landing about twice as fast), and the refinement windows are placed at
    the most negative and most positive accelerations only, of the whole run
    and of the landing (the metrics a sweep keeps).
    """
    return problem.replace(solver={"jit": True, "refine_contacts": False, "refine_extremes": 1})


def landing_outcome(problem: Problem) -> dict[str, Any]:
    """Simulate one landing; its metrics, or the failure's status (never raises for IDAS failures)."""
    start = time.perf_counter()
    try:
        result = simulate(problem, outputs="metrics")
    except SolverError as err:
        return {"ok": False, "status": err.status, "message": str(err), "wall_time_s": time.perf_counter() - start}
    return {
        "ok": True,
        "status": "ok",
        "metrics": result.metrics.to_dict(),
        "steps": result.solver["steps"],
        "retried": result.solver["retried"],
        "wall_time_s": time.perf_counter() - start,
    }


def _chunk_outcomes(problems: list[Problem]) -> list[dict[str, Any]]:
    return [landing_outcome(p) for p in problems]


def _quiet_worker() -> None:
    """Send a worker's C-level stderr (SUNDIALS's own messages) to /dev/null.

    Failures still come back as outcomes with their IDAS status; the messages
    would only interleave with the progress bar.
    """
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    os.close(devnull)


def default_workers() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def run_sweep(
    problems: Sequence[Problem],
    *,
    workers: int | None = None,
    chunk_size: int = 4,
    on_progress: Callable[[int], None] | None = None,
) -> list[dict[str, Any]]:
    """Outcomes of ``problems`` (in order), computed by ``workers`` processes.

    Parameters
    ----------
    problems : sequence of Problem
        The landings; best all of one model structure (see module docstring).
    workers : int, optional
        Processes (default: every core this process may use); 1 runs in this
        process.
    chunk_size : int
        Landings per task sent to a worker.
    on_progress : callable, optional
        Called with the number of landings just finished.

    Returns
    -------
    list of dict
        One :func:`landing_outcome` per problem.
    """
    problems = list(problems)
    workers = default_workers() if workers is None else max(1, int(workers))
    chunks = [problems[i : i + chunk_size] for i in range(0, len(problems), chunk_size)]
    outcomes: list[dict[str, Any]] = []
    if workers == 1 or len(chunks) == 1:
        for chunk in chunks:
            outcomes += _chunk_outcomes(chunk)
            if on_progress:
                on_progress(len(chunk))
        return outcomes
    with ProcessPoolExecutor(max_workers=workers, initializer=_quiet_worker) as pool:
        for chunk, done in zip(chunks, pool.map(_chunk_outcomes, chunks)):
            outcomes += done
            if on_progress:
                on_progress(len(chunk))
    return outcomes


def metric_grid(outcomes: Sequence[dict[str, Any]], key: str, shape: tuple[int, ...]) -> np.ndarray:
    """One metric of a sweep's outcomes as an array of ``shape`` (NaN where it failed or is None)."""
    values = [(o["metrics"][key] if o["ok"] and o["metrics"][key] is not None else np.nan) for o in outcomes]
    return np.array(values, dtype=float).reshape(shape)


def sea_grid(base: Problem, amplitudes: Sequence[float], frequencies: Sequence[float]) -> list[Problem]:
    """Sinusoidal sea states over amplitude (rows, m) x frequency (columns, Hz)."""
    out = []
    for amplitude in amplitudes:
        for frequency in frequencies:
            phase = base.sea.phase if isinstance(base.sea, SinusoidSea) else 0.0
            sea = SinusoidSea(amplitude=float(amplitude), frequency=float(frequency), phase=phase)
            out.append(replace(base, sea=sea))
    return out
