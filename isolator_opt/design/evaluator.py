"""The design problem's sampled functions: every block of rows from the catalogue, with its Jacobian.

A :class:`LandingEvaluator` integrates each scenario (wave phase) with its
forward sensitivities (:mod:`isolator_opt.solvers.sensitivity`) and lays
out the constraint vector ``y(w)`` as blocks: per scenario, the objective's
window, then each limit of :mod:`isolator_opt.design.catalogue` that applies,
one block per component. The row exchange of the semi-infinite program
reads the same blocks: :func:`select_rows` (the samples that enter the NLP,
by each entry's rule) and :func:`violated_rows` (the samples that broke
their limit at a solution). Nothing here prints or plots.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..config import Problem
from ..errors import SolverError
from ..physics.model import OUTPUT_NAMES, ModelStructure, build_model
from ..solvers.sensitivity import SensitivityRun, simulate_sensitivities
from .catalogue import Limit, Objective, SampleWindows, applicable_limits, objective_for
from .space import DesignSpace, time_shifted

NEIGHBOURS = 3
"""Samples either side of a selected one that are selected with it (a spike moves with the design)."""


@dataclass(frozen=True)
class Block:
    """Consecutive rows of ``y``: one component of one catalogue entry's output at one scenario's samples.

    ``y = output[component](t_rows) / scale``, with ``lower <= y <= upper`` (the objective's block is
    unbounded: the epigraph bounds it).
    """

    name: str
    scenario: int
    rows: np.ndarray
    lower: float
    upper: float
    output: str
    component: int
    scale: float
    entry: Objective | Limit

    @property
    def size(self) -> int:
        """Number of rows."""
        return int(self.rows.size)

    @property
    def is_objective(self) -> bool:
        """Whether this is the minimised window."""
        return isinstance(self.entry, Objective)

    def select(self, seg: np.ndarray, sigma: float | None) -> np.ndarray:
        """The entry's row-selection rule on this block's values ``seg``."""
        if isinstance(self.entry, Objective):
            return self.entry.select(seg, sigma)
        return self.entry.select(seg, self.lower, self.upper)  # type: ignore[misc]


def blocks_for(problem: Problem, scenario: int, windows: SampleWindows, objective: Objective) -> list[Block]:
    """The blocks of one scenario: the objective's window, then every applicable limit with sampled rows."""
    n = windows.t.size
    out = [
        Block(
            "objective",
            scenario,
            np.arange(windows.objective_start, n),
            -np.inf,
            np.inf,
            objective.output,
            objective.component,
            objective.scale(problem),
            objective,
        )
    ]
    for limit in applicable_limits(problem):
        if limit.output is None:
            continue
        lower, upper = limit.bounds(problem)  # type: ignore[misc]
        rows = np.asarray(limit.rows(problem, windows), dtype=int)  # type: ignore[misc]
        for name, component in zip(limit.block_names(), limit.components, strict=True):
            scale = limit.scale(problem, component)  # type: ignore[misc]
            out.append(Block(name, scenario, rows, lower, upper, limit.output, component, scale, limit))
    return out


def block_slices(blocks: list[Block]) -> list[tuple[Block, slice]]:
    """Each block with its slice of ``y``."""
    out, offset = [], 0
    for block in blocks:
        out.append((block, slice(offset, offset + block.size)))
        offset += block.size
    return out


@dataclass
class _Scenario:
    problem: Problem
    p: np.ndarray
    blocks: list[Block] = field(default_factory=list)


class LandingEvaluator:
    """The sampled constraint functions of all scenarios and their Jacobian, for one design space.

    ``evaluate(w)`` returns ``(y, dy/dw)``; the last ``w`` is cached, so that
    IPOPT's function and Jacobian calls at the same point cost one run per
    scenario. Call :meth:`set_windows` first: it fixes each scenario's rows.
    """

    def __init__(self, problem: Problem, space: DesignSpace, shifts: list[float]) -> None:
        self.problem = problem
        self.space = space
        self.objective = objective_for(problem)
        self.structure = ModelStructure.from_problem(problem)
        model = build_model(self.structure)
        self.scenarios = []
        for shift in shifts:
            scenario = time_shifted(problem, shift)
            self.scenarios.append(_Scenario(scenario, model.parameter_vector(scenario)))
        self.indices = [model.index(n) for n in space.names]
        # the outputs the objective and the limits read, and only those (in the model's order)
        needed = {self.objective.output, *self.objective.window_outputs}
        needed |= {limit.output for limit in applicable_limits(problem) if limit.output is not None}
        self.outputs = tuple(name for name in OUTPUT_NAMES if name in needed)
        o = problem.optimize
        self.stride = max(1, int(round(o.stroke_sample_interval / o.sample_interval)))
        self.t: np.ndarray | None = None
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.runs = 0
        self.run_time = 0.0
        self.failures = 0
        self.interrupted = False
        """set when a Ctrl-C arrived inside an IPOPT callback (see :mod:`isolator_opt.design.optimizer`)"""

    # ----------------------------------------------------------------- runs
    def _run(self, scenario: _Scenario, w: np.ndarray) -> SensitivityRun:
        o = self.problem.optimize
        p = scenario.p.copy()
        p[self.indices] = w * self.space.scales
        start = time.perf_counter()
        try:
            for factor in (1.0, 10.0):  # as simulate(): one retry 10x tighter
                try:
                    run = simulate_sensitivities(
                        self.structure,
                        p,
                        self.space.directions,
                        duration=self.problem.solver.duration,
                        interval=o.sample_interval,
                        reltol=o.reltol / factor,
                        abstol=o.abstol / factor,
                        max_num_steps=self.problem.solver.max_num_steps,
                        jit=o.jit,
                        outputs=self.outputs,
                    )
                    break
                except SolverError:
                    if factor != 1.0:
                        raise
        finally:
            self.runs += 1
            self.run_time += time.perf_counter() - start
        self.t = run.t
        return run

    def set_windows(self, w: np.ndarray) -> None:
        """Fix each scenario's rows from a run at ``w`` (the objective's window starts where it says)."""
        for k, scenario in enumerate(self.scenarios):
            run = self._run(scenario, w)
            t = run.t
            n = t.size
            coarse = np.arange(0, n, self.stride)
            if coarse[-1] != n - 1:
                coarse = np.append(coarse, n - 1)
            start = self.objective.window_start(self.problem, t, run.values)
            scenario.blocks = blocks_for(self.problem, k, SampleWindows(t, start, coarse), self.objective)
        self._cache = None

    # ------------------------------------------------------------ functions
    def blocks(self) -> list[Block]:
        """The constraint vector's blocks, scenario by scenario (y units, see :class:`Block`)."""
        out: list[Block] = []
        for s in self.scenarios:
            assert s.blocks, "set_windows first"
            out += s.blocks
        return out

    def evaluate(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constraint values ``y`` (scaled, see :meth:`blocks`) and their Jacobian ``(len(y), n_w)``."""
        w = np.asarray(w, dtype=float).ravel()
        if self._cache is not None and np.array_equal(self._cache[0], w):
            return self._cache[1], self._cache[2]
        ys, js = [], []
        for scenario in self.scenarios:
            try:
                run = self._run(scenario, w)
            except SolverError:
                # a trial point IDAS cannot integrate: non-finite values make IPOPT
                # cut its step back (an evaluation error), as for any undefined point
                self.failures += 1
                n_y = sum(b.size for b in self.blocks())
                return np.full(n_y, np.nan), np.zeros((n_y, self.space.size))
            for block in scenario.blocks:
                y = run.values[block.output][block.component, block.rows] / block.scale
                jac = run.jacobians[block.output][block.component, block.rows] / block.scale
                ys.append(y)
                js.append(jac.reshape(y.size, self.space.size))
        y = np.concatenate(ys)
        jac = np.vstack(js)
        self._cache = (w.copy(), y, jac)
        return y, jac

    def peak(self, w: np.ndarray) -> float:
        """Largest ``|y|`` over the minimised windows of all scenarios (the NLP's objective at ``w``)."""
        y, _ = self.evaluate(w)
        return sampled_peak(self.blocks(), y)


def sampled_peak(blocks: list[Block], y: np.ndarray) -> float:
    """The largest ``|y|`` over every sample of the minimised windows (NaN where IDAS failed)."""
    values = [np.max(np.abs(y[sl])) for b, sl in block_slices(blocks) if b.is_objective and y[sl].size]
    return float(max(values)) if values else 0.0


def widen(mask: np.ndarray, blocks: list[Block]) -> np.ndarray:
    """``mask`` with :data:`NEIGHBOURS` samples either side of each selected one, within each block."""
    out = mask.copy()
    for _, sl in block_slices(blocks):
        seg = mask[sl]
        grown = seg.copy()
        for k in range(1, NEIGHBOURS + 1):
            grown[k:] |= seg[:-k]
            grown[:-k] |= seg[k:]
        out[sl] = grown
    return out


def select_rows(blocks: list[Block], y: np.ndarray, keep: np.ndarray, sigma: float | None) -> np.ndarray:
    """The samples the NLP constrains: those each entry's rule picks at ``y``, their neighbours, and ``keep``.

    The objective keeps every local maximum of its magnitude above half the
    current peak (or ``sigma``); each limit keeps the samples near its bound
    (:mod:`isolator_opt.design.catalogue`: accel 80 % of the limit, stroke
    within 0.2 S, rest speeds above half the limit, contact forces below 4x
    the landed threshold, winch speeds within 10 % of a limit). Far samples
    are left out, so that IPOPT sees hundreds of rows, not tens of thousands
    (with all of them its barrier outweighed the objective, measured), and
    every sample is checked again at the solution (:func:`violated_rows`).
    """
    chosen = np.zeros(y.size, dtype=bool)
    for block, sl in block_slices(blocks):
        seg = y[sl]
        if seg.size:
            chosen[sl] = block.select(seg, sigma)
    return widen(chosen, blocks) | keep


def violated_rows(blocks: list[Block], y: np.ndarray, sigma: float, tol: float) -> np.ndarray:
    """Samples (of all, not only the active ones) that break their limit at the solution by more than ``tol``."""
    bad = np.zeros(y.size, dtype=bool)
    for block, sl in block_slices(blocks):
        seg = y[sl]
        if block.is_objective:
            bad[sl] = np.abs(seg) > sigma * (1 + 1e-3) + tol
        else:
            bad[sl] = (seg < block.lower - max(tol, 1e-6)) | (seg > block.upper + max(tol, 1e-6))
    return bad


def linear_rows(problem: Problem, space: DesignSpace, w: object) -> tuple[list[object], list[float], list[float]]:
    """Every constraint linear in the design (the catalogue's ``linear`` entries): rows, lower and upper bounds."""
    rows: list[object] = []
    lower: list[float] = []
    upper: list[float] = []
    for limit in applicable_limits(problem):
        if limit.linear is not None:
            r, lo, hi = limit.linear(problem, space, w)
            rows += r
            lower += lo
            upper += hi
    return rows, lower, upper


def violation(
    problem: Problem, space: DesignSpace, blocks: list[Block], y: np.ndarray, w: np.ndarray, tol: float
) -> float:
    """The largest violation of any limit at ``w`` (every sample, not only the active ones; the linear rows too).

    In the limits' scaled units; 0 where every limit holds within the tolerance
    of :func:`violated_rows`, ``inf`` where IDAS failed.
    """
    if not np.all(np.isfinite(y)):
        return float("inf")
    worst = 0.0
    slack = max(tol, 1e-6)
    for block, sl in block_slices(blocks):
        seg = y[sl]
        if block.is_objective or seg.size == 0:
            continue
        over = np.maximum(block.lower - seg, seg - block.upper)
        worst = max(worst, float(np.max(over)) if np.any(over > slack) else 0.0)
    rows, lo_rows, hi_rows = linear_rows(problem, space, w)
    for r, lo, hi in zip(rows, lo_rows, hi_rows, strict=True):
        over = max(lo - float(r), float(r) - hi)  # type: ignore[arg-type]
        if over > 1e-9:
            worst = max(worst, over)
    return worst
