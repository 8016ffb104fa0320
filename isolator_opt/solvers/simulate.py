"""Integrate the smooth landing DAE with IDAS (through ``casadi.integrator``).

The integrator is built once per process for each (model structure, output
grid, tolerances) and cached, so a sweep over sea states or designs with the
same structure only pays for the integration; every thread calls it through a
buffer of its own (:func:`~isolator_opt.solvers.casadi_tools.thread_buffer`).
Nothing here prints or plots.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from typing import Any

import casadi as ca
import numpy as np

from ..config import Problem, Solver
from ..errors import SolverError
from ..physics.model import ALGEBRAIC_NAMES, OUTPUT_NAMES, STATE_NAMES, ModelStructure, build_model
from .casadi_tools import (
    BufferedFunction,
    idas_integrator,
    idas_options,
    idas_status,
    output_grid,
    pointwise_map,
    thread_buffer,
)
from .results import CONTACT_FRACTION, LandingResult, compute_metrics


@functools.lru_cache(maxsize=16)
def _integrator(
    structure: ModelStructure,
    duration: float,
    output_interval: float,
    reltol: float,
    abstol: float,
    max_num_steps: int,
    jit: bool,
) -> ca.Function:
    model = build_model(structure)
    grid = output_grid(duration, output_interval)
    return idas_integrator("landing", model.dae, grid, idas_options(reltol, abstol, max_num_steps, jit))


METRIC_OUTPUTS = (
    "a_G",
    "v_G",
    "theta_rate",
    "delta",
    "delta_rate",
    "attach_velocity",
    "platform_force",
    "extension_force",
    "endstop_force",
    "rope_tension",
    "rope_elongation",
)
"""The outputs that the metrics and the refinement need (``simulate(..., outputs="metrics")``)."""


@functools.lru_cache(maxsize=32)
def _output_function(structure: ModelStructure, names: tuple[str, ...]) -> ca.Function:
    model = build_model(structure)
    ins = model.outputs.sx_in()
    values = model.outputs.call(ins)
    all_names = model.outputs.name_out()
    picked = [values[all_names.index(n)] for n in names]
    return ca.Function("landing_outputs", ins, picked, ["t", "x", "z", "p"], list(names))


@functools.lru_cache(maxsize=32)
def _mapped_outputs(structure: ModelStructure, n_points: int, names: tuple[str, ...], jit: bool) -> ca.Function:
    return pointwise_map(_output_function(structure, names), n_points, jit)


@functools.lru_cache(maxsize=16)
def _window_integrator(
    structure: ModelStructure,
    window: float,
    interval: float,
    reltol: float,
    abstol: float,
    max_num_steps: int,
    jit: bool,
) -> ca.Function:
    """IDAS on a short window starting at a time given as the last parameter."""
    model = build_model(structure)
    dae = model.dae
    start = ca.SX.sym("window_start")
    shifted = {
        "t": dae["t"],
        "x": dae["x"],
        "z": dae["z"],
        "p": ca.vertcat(dae["p"], start),
        "ode": ca.substitute(dae["ode"], dae["t"], dae["t"] + start),
        "alg": ca.substitute(dae["alg"], dae["t"], dae["t"] + start),
    }
    grid = output_grid(window, interval)
    return idas_integrator("landing_window", shifted, grid, idas_options(reltol, abstol, max_num_steps, jit))


def _integrator_key(problem: Problem) -> tuple[Any, ...]:
    s = problem.solver
    return (
        ModelStructure.from_problem(problem),
        s.duration,
        s.output_interval,
        s.reltol,
        s.abstol,
        s.max_num_steps,
        s.jit,
    )


def integrator_for(problem: Problem) -> ca.Function:
    """The cached IDAS integrator for ``problem``'s structure, grid and tolerances."""
    return _integrator(*_integrator_key(problem))


def integrator_for_buffered(problem: Problem) -> BufferedFunction:
    """:func:`integrator_for`, wrapped for zero-copy calls (this thread's buffer of the cached integrator)."""
    return thread_buffer(integrator_for(problem))


def simulate(problem: Problem, *, outputs: str = "all") -> LandingResult:
    """Simulate one landing of ``problem`` with IDAS.

    Parameters
    ----------
    problem : Problem
        The validated problem (see :func:`isolator_opt.problem.load_problem`).
    outputs : {"all", "metrics"}
        Which model outputs to evaluate on the grid: all of
        :data:`~isolator_opt.model.OUTPUT_NAMES` (plots, energy checks), or only
        :data:`METRIC_OUTPUTS` (sweeps: the metrics are the same, at about
        half the cost).

    Returns
    -------
    LandingResult
        Time series on the output grid and the metrics of MODEL.md.

    Raises
    ------
    SolverError
        If IDAS fails (after the retries that ``solver.retry_tighter`` asks
        for); ``status`` holds the IDAS flag.

    Notes
    -----
    With ``solver.retry_tighter``, a failure part-way is first met by a
    resume (:func:`_integrate`): the run goes on from just before the failure
    with tolerances 10x (then 100x) tighter for :data:`TIGHT_STRETCH_S`, then
    at the problem's tolerances again. Only if that fails is the whole
    landing re-run at 10x, then 100x tighter tolerances. ``solver["retried"]``
    records which (``mode`` "resumed" or "rerun", the first failure's
    status, the tightest reltol used, the resume times).
    """
    try:
        return _simulate(problem, outputs)
    except SolverError as first:
        if not problem.solver.retry_tighter:
            raise
        failure = first_status = first
    # violent sea states (a plunger slamming down at metres per second) can need
    # 10 or 100 times tighter tolerances than the default; the same equations
    s = problem.solver
    for factor in (10.0, 100.0):
        tighter = problem.replace(
            solver={"reltol": s.reltol / factor, "abstol": s.abstol / factor, "retry_tighter": False}
        )
        try:
            result = _simulate(tighter, outputs)
        except SolverError as err:
            failure = err
            continue
        result.problem = problem
        result.solver["retried"] = {
            "mode": "rerun",
            "first_status": first_status.status,
            "reltol": tighter.solver.reltol,
            "resumed_at_s": [],
        }
        return result
    raise failure


def _simulate(problem: Problem, outputs: str) -> LandingResult:
    structure = ModelStructure.from_problem(problem)
    model = build_model(structure)
    p = model.parameter_vector(problem)
    x0, z0 = (np.asarray(v).ravel() for v in model.initial_state(p))
    start = time.perf_counter()
    t, x, z, stats, retried = _integrate(problem, structure, x0, z0, p)
    if outputs not in ("all", "metrics"):
        raise ValueError(f"outputs must be 'all' or 'metrics', got {outputs!r}")
    names = OUTPUT_NAMES if outputs == "all" else METRIC_OUTPUTS
    jit = problem.solver.jit
    outputs = evaluate_outputs(structure, t, x, z, p, names, jit)
    steps = int(stats["nsteps"])
    windows: list[tuple[float, float]] = []
    failed: list[float] = []
    if problem.solver.refine_interval > 0:
        t, x, z, outputs, windows, failed, window_steps = _refine(problem, structure, t, x, z, p, outputs)
        steps += window_steps
    wall = time.perf_counter() - start
    solver_info = {
        "integrator": "idas",
        "reltol": problem.solver.reltol,
        "abstol": problem.solver.abstol,
        "output_interval": problem.solver.output_interval,
        "refine_interval": problem.solver.refine_interval,
        "refined_windows": [list(w) for w in windows],
        # windows whose integration failed: there the output grid alone was used
        "refine_failures": failed,
        "jit": problem.solver.jit,
        "steps": steps,
        "steps_main_run": int(stats["nsteps"]),
        "residual_evaluations": int(stats["nfevals"]),
        "jacobian_evaluations": int(stats["nlinsetups"]),
        "error_test_failures": int(stats["netfails"]),
        "newton_failures": int(stats["nncfails"]),
        "wall_time_s": wall,
        "smoothing": dataclasses.asdict(problem.smoothing),
        "retried": retried,
    }
    states = {name: x[:, i].copy() for i, name in enumerate(STATE_NAMES)}
    states.update({name: z[:, i].copy() for i, name in enumerate(ALGEBRAIC_NAMES)})
    metrics = compute_metrics(problem, t, outputs)
    return LandingResult(problem=problem, t=t, states=states, outputs=outputs, metrics=metrics, solver=solver_info)


RESUME_BACKOFF = 2
"""Output points to step back from an IDAS failure before resuming (the last
states before it are accepted, but the step that failed may have started from
them already off the contact's branch)."""

TIGHT_STRETCH_S = 1.0
"""s: how long a resumed run keeps the tighter tolerances (a violent touchdown,
the case that fails, is over within milliseconds; its bounces within a second)."""

SEGMENT_S = 5.0
"""s: the segments in which a resumed run goes on at the problem's tolerances
(an IDAS restart costs about 20 steps, 0.1 ms)."""

_STAT_KEYS = ("nsteps", "nfevals", "nlinsetups", "netfails", "nncfails")


def _integrate(
    problem: Problem, structure: ModelStructure, x0: np.ndarray, z0: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, int], dict[str, Any] | None]:
    """The landing on the output grid: ``t``, states ``x`` (N x 8) and ``z`` (N x 2), IDAS counters, resume record.

    One IDAS run over the whole grid. If it fails part-way and
    ``solver.retry_tighter`` is on, the rows it reached are kept and the run
    resumes :data:`RESUME_BACKOFF` points before the failure: first
    :data:`TIGHT_STRETCH_S` at 10x tighter tolerances (100x if that fails
    too), then segments of :data:`SEGMENT_S` at the problem's own, each
    resumed the same way if it fails. Measured on a Fig. 7 grid (violent sea
    states, 15 % of them fail at reltol 1e-6 where a plunger slams down at
    3 m/s): a whole re-run at 1e-7 cost 45-62 ms a landing, the failed
    attempt 10-19 ms more; the resume integrates only the slam tightly.

    Raises
    ------
    SolverError
        If the first run fails and resuming is off, or if a resumed stretch
        fails at 100x tighter tolerances.
    """
    s = problem.solver
    t = output_grid(s.duration, s.output_interval)
    last = t.size - 1
    x = np.empty((t.size, x0.size))
    z = np.empty((t.size, z0.size))
    # the first point is the exact initial state (IDAS returns t > 0 only)
    x[0], z[0] = x0, z0
    stats = dict.fromkeys(_STAT_KEYS, 0)
    main = integrator_for_buffered(problem)
    reached, failure = _run_partial(main, x0, z0, p, x[1:], z[1:])
    _add_stats(stats, main)
    if failure is None:
        return t, x, z, stats, None
    if not s.retry_tighter:
        raise failure
    k = max(0, reached - RESUME_BACKOFF)  # the row to resume from
    resumed: list[float] = []
    tightest = s.reltol
    while k < last:
        resumed.append(float(t[k]))
        for factor in (10.0, 100.0):
            stretch = _segment_integrator(problem, structure, TIGHT_STRETCH_S, factor)
            reached, err = _run_partial(stretch, x[k], z[k], np.append(p, t[k]), x[k + 1 :], z[k + 1 :])
            _add_stats(stats, stretch)
            if err is None:
                break
        if err is not None:
            raise SolverError(
                f"IDAS failed again after resuming at t = {t[k]:.4f} s with 100x tighter tolerances: {err}", err.status
            )
        tightest = min(tightest, s.reltol / factor)
        k += reached
        while k < last:
            segment = _segment_integrator(problem, structure, SEGMENT_S, 1.0)
            reached, err = _run_partial(segment, x[k], z[k], np.append(p, t[k]), x[k + 1 :], z[k + 1 :])
            _add_stats(stats, segment)
            if err is None or k + reached >= last:
                k += reached
                continue
            k = max(k, k + reached - RESUME_BACKOFF)
            break
    retried = {"mode": "resumed", "first_status": failure.status, "reltol": tightest, "resumed_at_s": resumed}
    return t, x, z, stats, retried


def _segment_integrator(problem: Problem, structure: ModelStructure, length: float, factor: float) -> BufferedFunction:
    """IDAS over ``length`` s on the output grid from a given start, tolerances ``factor`` x tighter."""
    s = problem.solver
    return thread_buffer(
        _window_integrator(
            structure,
            length,
            s.output_interval,
            s.reltol / factor,
            s.abstol / factor,
            s.max_num_steps,
            _jit_for(s, factor),
        )
    )


def _jit_for(solver: Solver, factor: float) -> bool:
    """Whether to compile an integrator of the retry path ``factor`` x tighter.

    The tighter ones integrate a second or less, in a few landings of a
    sweep: their compilation (0.3 s per worker process) would cost more than
    it saves, so only the problem's own tolerances are compiled.
    """
    return bool(solver.jit) and factor == 1.0


def _add_stats(total: dict[str, int], integrator: BufferedFunction) -> None:
    stats = integrator.stats()
    for key in _STAT_KEYS:
        total[key] += int(stats[key])


def _run_partial(
    integrator: BufferedFunction, x0: np.ndarray, z0: np.ndarray, p: np.ndarray, x_out: np.ndarray, z_out: np.ndarray
) -> tuple[int, SolverError | None]:
    """One IDAS run that may fail part-way; its rows go into ``x_out``/``z_out`` (as many as fit).

    Returns the number of rows written (the output points reached before
    any failure) and the failure, if any. casadi writes each output point
    into the result buffers as it reaches it, so the rows before a failure are
    IDAS's accepted solution; the rows after it are detected as NaN.
    """
    for res in integrator.res[:2]:
        res[:] = np.nan
    failure = None
    try:
        integrator(x0=x0, z0=z0, p=p)
    except RuntimeError as err:
        failure = SolverError(f"IDAS failed: {err}", idas_status(str(err)))
    x = integrator.res[0].reshape(-1, x0.size)  # column-major n x N nonzeros = rows of N x n
    z = integrator.res[1].reshape(-1, z0.size)
    finite = np.all(np.isfinite(x), axis=1) & np.all(np.isfinite(z), axis=1)
    reached = int(np.argmin(finite)) if not finite.all() else finite.size
    if failure is None and reached < finite.size:
        failure = SolverError("IDAS returned non-finite states", "NAN_STATE")
    n = min(reached, x_out.shape[0])
    x_out[:n] = x[:n]
    z_out[:n] = z[:n]
    return n, failure


def _run(integrator: BufferedFunction, x0: np.ndarray, z0: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One IDAS run that must reach its last output point; states and algebraic variables as (N, n) arrays."""
    n = integrator.res[0].size // x0.size
    x, z = np.empty((n, x0.size)), np.empty((n, z0.size))
    _, failure = _run_partial(integrator, x0, z0, p, x, z)
    if failure is not None:
        raise failure
    return x, z


def refinement_starts(problem: Problem, t: np.ndarray, outputs: dict[str, np.ndarray]) -> list[float]:
    """Start times of the windows worth a closer look than the output grid gives.

    The acceleration of G spikes where a contact closes: a touchdown (the
    platform stops a plunger and the damper force jumps), an extension stop
    catching a plunger that lifts off, a stroke-end arrival. Such a spike rises
    within about a millisecond and may fall between two output points, so each
    closing (seen on the grid between samples k-1 and k) gets a window from
    sample k-1 (unless ``solver.refine_contacts`` is off). The
    ``solver.refine_extremes`` most negative and most positive local extremes
    of ``a_G`` get a window centred on them (the true extreme is within one
    output interval of the sampled one); so do the most negative and most
    positive samples from the first touchdown on.
    """
    s = problem.solver
    weight = np.array(problem.plunger_weights)
    starts: list[float] = []
    for i in range(2 if s.refine_contacts else 0):
        for closed in (
            outputs["platform_force"][i] > CONTACT_FRACTION * weight[i],
            outputs["extension_force"][i] > CONTACT_FRACTION * weight[i],
            outputs["delta"][i] >= problem.isolator.stroke,
        ):
            starts += [float(t[k - 1]) for k in np.flatnonzero(np.diff(closed.astype(int)) > 0) + 1]
    a = outputs["a_G"]
    interior = np.arange(1, a.size - 1)
    minima = interior[(a[interior] <= a[interior - 1]) & (a[interior] < a[interior + 1])]
    maxima = interior[(a[interior] >= a[interior - 1]) & (a[interior] > a[interior + 1])]
    n = s.refine_extremes
    extremes = list(minima[np.argsort(a[minima])[:n]]) + list(maxima[np.argsort(-a[maxima])[:n]])
    # and the extremes of the landing window (from the first touchdown on), which
    # the start transient can outrank
    down = np.flatnonzero(np.any(outputs["platform_force"] > CONTACT_FRACTION * weight[:, None], axis=0))
    if down.size:
        first = int(down[0])
        extremes += [first + int(np.argmin(a[first:])), first + int(np.argmax(a[first:]))]
    starts += [float(t[k]) - 0.5 * s.refine_window for k in extremes]
    end = float(t[-1]) - s.refine_window
    return sorted({min(max(0.0, x), end) for x in starts})


def _refine(
    problem: Problem,
    structure: ModelStructure,
    t: np.ndarray,
    x: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    outputs: dict[str, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray], list[tuple[float, float]], list[float], int]:
    """Re-integrate short windows (:func:`refinement_starts`) on a fine grid and merge them in.

    Each window starts at a grid point, from the stored state; windows do
    not overlap. A window that IDAS cannot start is reported in
    ``solver["refine_failures"]`` and the output grid stands there.
    """
    s = problem.solver
    window = min(s.refine_window, float(t[-1]))
    # a window that fails at the problem's tolerances (inside a violent
    # touchdown) is tried again 10x tighter from the same point, as the main
    # run would be, before it is started earlier (which moves its end)
    factors = (1.0, 10.0) if s.retry_tighter else (1.0,)
    local = output_grid(window, s.refine_interval)[1:]
    windows: list[tuple[float, float]] = []
    for begin in refinement_starts(problem, t, outputs):
        if windows and begin < windows[-1][1]:
            if begin + window - windows[-1][1] < s.output_interval:
                continue  # all but the last output interval is covered already
            begin = windows[-1][1]
            if begin + window > float(t[-1]):
                continue
        windows.append((begin, begin + window))
    # each accepted window: (first main point it replaces, first main point after it, t, x, z, outputs)
    segments: list[tuple[int, int, np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]] = []
    steps = 0
    failed: list[float] = []
    done: list[tuple[float, float]] = []
    for begin, _ in windows:
        k = int(np.searchsorted(t, begin, side="right")) - 1  # grid point at or before the window start
        # IDAS's consistent initialisation can fail from a state in the middle
        # of an impact; starting one or two output points earlier avoids it
        # (never into the previous window)
        earliest = done[-1][1] if done else 0.0
        result = None
        for k_start in (k, k - 1, k - 2):
            if k_start < 0 or t[k_start] < earliest:
                break
            for factor in factors:
                integ = thread_buffer(
                    _window_integrator(
                        structure,
                        window,
                        s.refine_interval,
                        s.reltol / factor,
                        s.abstol / factor,
                        s.max_num_steps,
                        _jit_for(s, factor),
                    )
                )
                try:
                    result = _run(integ, x[k_start], z[k_start], np.append(p, float(t[k_start])))
                except SolverError:
                    continue
                break
            if result is not None:
                break
        if result is None:
            failed.append(float(t[k]))
            continue
        xw, zw = result
        t_start = float(t[k_start])
        steps += int(integ.stats()["nsteps"])
        tw = t_start + local
        done.append((t_start, float(tw[-1])))
        ow = evaluate_outputs(structure, tw, xw, zw, p, tuple(outputs), s.jit)
        # the window replaces the main points in (t_start, tw[-1]]
        segments.append((k_start + 1, int(np.searchsorted(t, tw[-1], side="right")), tw, xw, zw, ow))

    def merged(main: np.ndarray, windowed: list[np.ndarray], time_last: bool) -> np.ndarray:
        # windows are in time order and do not overlap: interleave slices, no sort
        parts, previous = [], 0
        for (first, after, *_), piece in zip(segments, windowed):
            parts += [main[..., previous:first] if time_last else main[previous:first], piece]
            previous = after
        parts.append(main[..., previous:] if time_last else main[previous:])
        return np.concatenate(parts, axis=-1 if time_last else 0)

    t_all = merged(t, [seg[2] for seg in segments], False)
    x_all = merged(x, [seg[3] for seg in segments], False)
    z_all = merged(z, [seg[4] for seg in segments], False)
    out_all = {name: merged(outputs[name], [seg[5][name] for seg in segments], True) for name in outputs}
    return t_all, x_all, z_all, out_all, done, failed, steps


def evaluate_outputs(
    structure: ModelStructure,
    t: np.ndarray,
    x: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    names: tuple[str, ...] = OUTPUT_NAMES,
    jit: bool = False,
) -> dict[str, np.ndarray]:
    """The model's named outputs at every time of ``t``.

    ``x`` (N x 8) and ``z`` (N x 2) hold one state per row. Scalar outputs
    come back as arrays of shape (N,), 2-vectors as (2, N). ``names`` picks
    a subset of :data:`isolator_opt.model.OUTPUT_NAMES`; ``jit`` compiles the
    output function (once per structure and subset).
    """
    n = t.size
    fn = thread_buffer(_mapped_outputs(structure, n, tuple(names), jit))
    values = fn(t=t, x=x.T, z=z.T, p=p)  # 8 x N column-major = the rows of x
    out = {}
    for j, name in enumerate(names):
        rows = fn.function.size1_out(j)
        arr = values[j].reshape(n, rows).T.copy()
        out[name] = arr[0] if rows == 1 else arr
    return out
