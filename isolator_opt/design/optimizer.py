r"""IPOPT designs isolators and payout schedules: a minimax of the peak |a_G| by single shooting.

Formulation (one damping law; scenarios ``s`` = wave phases sharing the design; the objective
and the limits are the entries of :mod:`isolator_opt.design.catalogue`, the default ones shown)::

    min   sigma                                  (peak |a_G| in g)
    w, sigma
    s.t.  -sigma <= a_G(t_i; w, s) / g <= sigma  every sample t_i of the minimised window
          |a_G(t_i)| <= accel_limit              every other sample (the whole run)
          sigma <= accel_limit / g
          delta_B, delta_C (t_j) <= S - margin   (no end-stop impact)
          corner speeds <= rest_speed over the last rest_window, rope tension <= 1 % of
          the weight at the end                  (at rest on the isolators)
          platform force >= half the plunger's weight from the landing horizon on
          winch speed and acceleration limits    (payout designs)
          bounds on K, C, node velocities, feedback gain

with ``a_G`` and the rest sampled from one IDAS run per scenario of the
smooth DAE and its forward sensitivities (:mod:`isolator_opt.solvers.sensitivity`),
laid out by :class:`isolator_opt.design.evaluator.LandingEvaluator`.
The minimised window starts just before the first touchdown when only the
isolators are designed (the start transient does not depend on them) and at
t = 0 when the payout is designed.

Why single shooting and not multiple shooting or collocation: the design has
2 to 10 variables while the state trajectory has contact spikes a fraction of
a millisecond long; a shooting node or a collocation element would have to
resolve them (measured on this DAE: collocation with 600 elements stalled,
multiple shooting needed node states warm-started from a simulation),
whereas IDAS's own step control resolves them for free and the sensitivity
run costs about 4.5 simulations (measured). The Jacobian comes
from our sensitivity DAE through a ``casadi.Callback``, not from casadi's
integrator derivatives (see :mod:`isolator_opt.solvers.sensitivity` for why).

Only the samples near their limits enter the NLP (an exchange method for
this semi-infinite program, :func:`~isolator_opt.design.evaluator.select_rows`): every local maximum of
|a_G| above half the peak with its neighbours, and the samples of the other
limits close to their bounds; at each solution every sample is checked
(:func:`~isolator_opt.design.evaluator.violated_rows`) and any that broke its limit is added before IPOPT
solves again. With all ~20,000 samples as rows IPOPT's barrier outweighed
the objective and pushed sigma to its bound (measured on the linear law and
on a payout schedule); with a few hundred it converges.

The contact smoothing is continued: the NLP is solved with the smoothing
scaled by each of ``optimize.smoothing_factors`` in turn (ending at 1, the
problem's own), each solve started from the last design, and every solve is
kept in the history. Each stage is a trust-region method on the sampled
problem (:class:`_Stage`): exchange rounds, each an IPOPT solve from the best
design so far, accepted only if it is better. Nothing here prints or plots.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..config import Problem
from ..errors import SolverError
from ..interrupts import raise_if_interrupted
from ..solvers import casadi_hotpath
from ..solvers.casadi_tools import CapturedText, captured_c_stderr
from .evaluator import (
    Block,
    LandingEvaluator,
    block_slices,
    linear_rows,
    sampled_peak,
    scenario_violations,
    select_rows,
    violated_rows,
    violation,
    widen,
)
from .space import DesignSpace, scenario_shifts, with_smoothing

IPOPT_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""IPOPT return statuses that count as converged."""


def _is_interrupt(err: BaseException | None) -> bool:
    """Whether ``err`` is a Ctrl-C, itself or as the cause of what casadi made of it inside a callback."""
    while err is not None:
        if isinstance(err, KeyboardInterrupt):
            return True
        err = err.__cause__ or err.__context__
    return False


class _interrupt_ends_the_solve(contextlib.AbstractContextManager):
    """Inside an IPOPT callback: a Ctrl-C marks the evaluator interrupted (casadi would swallow it).

    IPOPT treats an exception in a callback as an evaluation error and goes on,
    so the interrupt is kept on the evaluator instead: every later evaluation
    returns NaN at once, IPOPT stops within a few steps, and :func:`_solve_rows`
    raises KeyboardInterrupt after it returns.
    """

    def __init__(self, evaluator: LandingEvaluator) -> None:
        self.evaluator = evaluator

    def __exit__(self, kind: Any, err: BaseException | None, tb: Any) -> bool:
        if err is not None and _is_interrupt(err):
            self.evaluator.interrupted = True
            return True
        return False


class _StopWhenInterrupted(ca.Callback):
    """IPOPT's iteration callback: stop the solve (User_Requested_Stop) once the evaluator was interrupted."""

    def __init__(self, evaluator: LandingEvaluator, nx: int, ng: int) -> None:
        ca.Callback.__init__(self)
        self.evaluator = evaluator
        self.nx, self.ng = nx, ng
        self.construct("stop_when_interrupted", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: list[Any]) -> list[Any]:
        return [1 if self.evaluator.interrupted else 0]


class _Constraints(ca.Callback):
    """``y(w)`` of a :class:`LandingEvaluator` as a CasADi Function with an exact (sensitivity) Jacobian."""

    def __init__(self, evaluator: LandingEvaluator, rows: np.ndarray) -> None:
        ca.Callback.__init__(self)
        self.evaluator = evaluator
        self.rows = rows
        self.n_w = evaluator.space.size
        self.n_y = rows.size
        self._jac: _ConstraintJacobian | None = None
        self.construct("landing_constraints", {"enable_fd": False})

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n_w, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n_y, 1)

    def eval(self, arg: list[Any]) -> list[Any]:
        with _interrupt_ends_the_solve(self.evaluator):
            if not self.evaluator.interrupted:
                y, _ = self.evaluator.evaluate(np.array(arg[0]).ravel())
                return [ca.DM(y[self.rows])]
        return [ca.DM.nan(self.n_y, 1)]

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name: str, inames: list[str], onames: list[str], opts: dict[str, Any]) -> ca.Function:
        self._jac = _ConstraintJacobian(name, self.evaluator, self.rows, self.n_w, opts)
        return self._jac


class _ConstraintJacobian(ca.Callback):
    def __init__(
        self, name: str, evaluator: LandingEvaluator, rows: np.ndarray, n_w: int, opts: dict[str, Any]
    ) -> None:
        ca.Callback.__init__(self)
        self.evaluator = evaluator
        self.rows = rows
        self.n_w = n_w
        self.n_y = rows.size
        self.construct(name, opts)

    def get_n_in(self) -> int:
        return 2

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n_w, 1) if i == 0 else ca.Sparsity(self.n_y, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n_y, self.n_w)

    def eval(self, arg: list[Any]) -> list[Any]:
        with _interrupt_ends_the_solve(self.evaluator):
            if not self.evaluator.interrupted:
                _, jac = self.evaluator.evaluate(np.array(arg[0]).ravel())
                return [ca.DM(jac[self.rows])]
        return [ca.DM.nan(self.n_y, self.n_w)]


@dataclass
class StageRecord:
    """One IPOPT solve of the continuation."""

    smoothing_factor: float
    status: str
    success: bool
    iterations: int
    objective_g: float
    design: list[float]
    wall_time_s: float
    simulations: int
    failed_simulations: int
    exchange_round: int
    """1 for the first solve of a stage; each later one adds the samples the last solution broke"""
    rows: int
    """samples (of all scenarios) the NLP constrained in this solve"""
    trust_radius: float = 0.0
    """largest move of each scaled design variable allowed to this solve"""
    accepted: bool = True
    """whether the next solve starts from this one's design (False: rejected, the trust radius halved)"""
    solver_messages: str = ""
    """what IPOPT, casadi and IDAS wrote to stderr during the solve, summarised ("" if nothing)"""

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return dict(self.__dict__)


@dataclass
class SolveResult:
    """The outcome of the continuation for one design space."""

    space: DesignSpace
    w: np.ndarray
    objective_g: float
    converged: bool
    status: str
    iterations: int
    wall_time_s: float
    history: list[StageRecord] = field(default_factory=list)
    problem: Problem | None = None
    """the base problem with the design in it (unsmoothed continuation end point)"""
    scenario_violations: list[float] = field(default_factory=list)
    """per scenario, its largest limit violation at the design on every sample of the last stage (0: none)"""


def _ipopt_options(problem: Problem) -> dict[str, Any]:
    o = problem.optimize
    ipopt: dict[str, Any] = {
        "tol": o.tol,
        # the sampled peak of a touchdown spike moves non-smoothly between samples as
        # the design changes (linear law), so the dual infeasibility stalls near 1e-3
        # while the objective no longer moves: accept 5 iterations in a row of
        # relative objective change < 1e-4 with the constraints satisfied (reported
        # as Solved_To_Acceptable_Level, never as Solve_Succeeded)
        "acceptable_tol": 1e-2,
        "acceptable_obj_change_tol": 1e-4,
        "acceptable_iter": 5,
        "constr_viol_tol": 1e-6,
        "max_iter": o.max_iterations,
        "hessian_approximation": "limited-memory",
        "print_level": 0,
        "sb": "yes",
        # the start is feasible and the epigraph has hundreds of rows: with IPOPT's
        # default mu (0.1) their barrier outweighed the objective and pushed sigma up
        # to its bound (measured, linear law); a small fixed mu does not
        "mu_strategy": "monotone",
        "mu_init": 1e-6,
    }
    return {"ipopt": ipopt, "print_time": False, "error_on_fail": False}


def solve_design(
    problem: Problem,
    space: DesignSpace,
    shifts: list[float] | None = None,
    *,
    scenarios: list[Problem] | None = None,
    start: np.ndarray | None = None,
    executor: concurrent.futures.Executor | None = None,
) -> SolveResult:
    """Solve the minimax design NLP for one design space by IPOPT, with continuation on the smoothing.

    Parameters
    ----------
    problem : Problem
        The problem, already in the design space's form (:func:`isolator_opt.design.space.prepare`).
    space : DesignSpace
    shifts : list of float, optional
        Time shifts of the crane-tip motion of the scenarios (s, see
        :func:`isolator_opt.design.space.scenario_shifts`); default from
        ``optimize.scenario_phases``.
    scenarios : list of Problem, optional
        The scenarios themselves (realisations of a sea state, each in the
        design space's form); instead of ``shifts``.
    start : ndarray, optional
        The starting design (scaled); default ``space.initial``.
    executor : concurrent.futures.Executor, optional
        Where the scenarios' runs go (worker processes, a Dask client's
        executor); default: in this process. The iterates are the same.

    Returns
    -------
    SolveResult
        The last stage's design; ``converged`` only if every stage's IPOPT
        status is a success (:data:`IPOPT_SUCCESS`).

    Raises
    ------
    SolverError
        If IDAS fails inside the optimisation (status: its flag), or at the
        starting design of the first stage.
    """
    o = problem.optimize
    if shifts is None and scenarios is None:
        shifts = scenario_shifts(problem, o.scenario_phases)
    w = (space.initial if start is None else start).copy()
    history: list[StageRecord] = []
    sigma: float | None = None
    start_all = time.perf_counter()
    for factor in o.smoothing_factors:
        smoothed = None if scenarios is None else [with_smoothing(sc, factor) for sc in scenarios]
        stage = _Stage(with_smoothing(problem, factor), space, shifts, factor, history, smoothed, executor)
        if not stage.start(w, sigma):
            break  # the last stage's design cannot be integrated at this smoothing: not converged
        stage.exchange_rounds()
        w, sigma = stage.best.w, stage.best_sigma if stage.best_sigma is not None else stage.best.peak
        if not history[-1].success:
            break
    if sigma is None:
        raise SolverError(f"IDAS failed at the starting design: {history[0].status}", "START_POINT_FAILED")
    sigma_max = stage.evaluator.objective.upper_bound(stage.problem) if space.has("heave_scale") else None
    try:
        broken = scenario_violations(stage.evaluator, w, o.tol, sigma_max)
    except SolverError:
        broken = [float("inf")] * len(stage.evaluator.scenarios)
    return SolveResult(
        space=space,
        w=w,
        objective_g=sigma,
        # a failed solve ends the continuation, so it is the last record
        converged=history[-1].success and history[-1].smoothing_factor == o.smoothing_factors[-1],
        status=history[-1].status,
        iterations=sum(h.iterations for h in history),
        wall_time_s=time.perf_counter() - start_all,
        history=history,
        problem=space.problem(problem, w),
        scenario_violations=broken,
    )


@dataclass
class _Solve:
    """One IPOPT solve of an exchange round, judged against the best design so far."""

    w: np.ndarray
    sigma: float
    status: str
    iterations: int
    success: bool
    limits_met: bool
    boxed: bool
    missed: np.ndarray
    trial: _Point
    y_full: np.ndarray
    messages: list[str] = field(default_factory=list)


class _Stage:
    """One stage of the continuation: a trust-region method on the sampled problem at one smoothing.

    Every round solves the NLP on the active rows from the best design so far
    (:meth:`solve_round`); its design is accepted only if it is better
    (:meth:`_Point.better_than`: all limits held on every sample with a lower
    peak, or, while no design holds them all, a smaller violation). A rejected
    solve halves the trust radius, an accepted one that ended on its box
    doubles it. Measured on the co-design: without this, later rounds started
    from designs that broke samples the last solve had not seen, and the solves
    drifted instead of converging.
    """

    def __init__(
        self,
        problem: Problem,
        space: DesignSpace,
        shifts: list[float] | None,
        factor: float,
        history: list[StageRecord],
        scenarios: list[Problem] | None = None,
        executor: concurrent.futures.Executor | None = None,
    ) -> None:
        self.problem = problem
        self.space = space
        self.factor = factor
        self.history = history
        self.evaluator = LandingEvaluator(problem, space, shifts, scenarios, executor)
        self.realisations = scenarios is not None
        self.radius = TRUST_RADIUS

    def start(self, w: np.ndarray, sigma: float | None) -> bool:
        """Fix the rows at ``w`` and choose the first active set; False (recorded) if IDAS fails there."""
        t0 = time.perf_counter()
        try:
            self.evaluator.set_windows(w)
        except SolverError as err:
            self.history.append(
                StageRecord(
                    self.factor,
                    f"Start_Point_Simulation_Failed ({err.status})",
                    False,
                    0,
                    float("nan"),
                    list(map(float, w * self.space.scales)),
                    time.perf_counter() - t0,
                    self.evaluator.runs,
                    1,
                    0,
                    0,
                )
            )
            return False
        self.blocks = self.evaluator.blocks()
        y_full, _ = self.evaluator.evaluate(w)
        self.active = select_rows(self.blocks, y_full, np.zeros(y_full.size, dtype=bool), sigma)
        self.best = self._point(w, y_full)
        self.best_sigma = sigma
        return True

    def _point(self, w: np.ndarray, y: np.ndarray) -> _Point:
        o = self.problem.optimize
        peak = sampled_peak(self.blocks, y)
        broken = violation(self.problem, self.space, self.blocks, y, w, o.tol)
        if self.space.has("heave_scale"):
            # the largest Hs is the objective: the peak is a limit like the others
            sigma_max = self.evaluator.objective.upper_bound(self.problem)
            over = peak - sigma_max
            broken = max(broken, over) if over > o.tol else broken
        return _Point(w, peak, broken, _merit(self.space, w, peak))

    def exchange_rounds(self) -> None:
        """Exchange rounds until a solve succeeds on every sample, the radius collapses or the rounds run out.

        An infeasible design whose violation the last :data:`STALL_ROUNDS` rounds
        lowered by less than :data:`STALL_GAIN` stops the stage too: the limits
        cannot be met from here (each round of a robust design is a full IPOPT
        solve over every scenario; measured: 12 rounds, 8 minutes, on a touchdown
        speed that no isolator changes).
        """
        violations = [self.best.violation]
        for round_ in range(1, MAX_EXCHANGE_ROUNDS + 1):
            t_round, runs0 = time.perf_counter(), self.evaluator.runs
            w_start, sigma_start = self.best.w, self.best_sigma
            result = self.solve_round(round_, w_start, sigma_start)
            accepted = result.success or result.trial.better_than(self.best)
            self._record(result, round_, accepted, time.perf_counter() - t_round, self.evaluator.runs - runs0)
            broken = widen(result.missed, self.blocks)
            if accepted:
                self.best = result.trial
                self.best_sigma = result.sigma if result.success else result.trial.peak
                if result.boxed:
                    # a good step that the box stopped: let the next one go further
                    # (measured on the robust payout: at a fixed 0.025, each of nine
                    # rounds lowered the peak by only 6 %)
                    self.radius = min(2.0 * self.radius, TRUST_RADIUS)
            if result.success:
                return
            if not self.best.feasible and not result.limits_met and not result.boxed and not result.missed.any():
                return  # a limit broken at a point IPOPT could not leave: the limits cannot be met here
            y_full = result.y_full
            if not accepted:
                self.radius *= 0.5
                if self.radius < MIN_TRUST_RADIUS:
                    self.history[-1].status = f"Trust_Region_Collapsed ({self.history[-1].status})"
                    return
                y_full, _ = self.evaluator.evaluate(self.best.w)
            violations.append(self.best.violation)
            if (
                not self.best.feasible
                and len(violations) > STALL_ROUNDS
                and violations[-1] > (1.0 - STALL_GAIN) * violations[-1 - STALL_ROUNDS]
            ):
                self.history[-1].status = f"Limits_Not_Met_Stalled ({self.history[-1].status})"
                return
            # the samples the solve broke (and the rows the rules now pick at the
            # design the next solve starts from) join the active set
            self.active = select_rows(self.blocks, y_full, self.active | broken, self.best_sigma)
        if not self.history[-1].success:
            self.history[-1].status = f"Exchange_Rounds_Exhausted ({self.history[-1].status})"

    def solve_round(self, round_: int, w_start: np.ndarray, sigma: float | None) -> _Solve:
        """IPOPT on the active rows from ``w_start``, hard limits then elastic (or the other way round)."""
        o = self.problem.optimize
        sigma_start = self.best.peak if sigma is None else sigma
        # the first solve of a stage starts feasible on its rows: hard limits first.
        # A later one starts on samples the last solve broke: elastic limits first
        # (measured: hard limits drifted there in the co-design; elastic ones stalled
        # on the first solve of a payout stage, which the hard solve met)
        # Realisations of a sea often start broken (a touchdown too fast), and a hard solve from there
        # ran to its iteration limit before the elastic one (measured: 2 x 200 iterations, 420 s)
        hard_first = round_ == 1 and (self.best.feasible or not self.realisations)
        order = (False, True) if hard_first else (True, False)
        total_iterations = 0
        messages: list[str] = []
        for elastic in order:
            w_new, sigma_new, stats, slack_left = _solve_rows(
                self.problem,
                self.space,
                self.evaluator,
                self.blocks,
                self.active,
                w_start,
                sigma,
                elastic=elastic,
                radius=self.radius,
            )
            total_iterations += int(stats["iter_count"])
            messages += stats["solver_messages"]
            if str(stats["return_status"]) in IPOPT_SUCCESS:
                break
        status = str(stats["return_status"])
        ipopt_ok = status in IPOPT_SUCCESS
        limits_met = slack_left <= ELASTIC_TOLERANCE
        if ipopt_ok and not limits_met:
            status = "Limits_Not_Met"  # IPOPT converged, but only by breaking a limit
        y_full, _ = self.evaluator.evaluate(w_new)
        missed = violated_rows(self.blocks, y_full, sigma_new, o.tol)
        # a solve that ended on its trust box but no longer lowers the peak has only
        # moved along a flat direction: it does not need another round
        gain = _merit(self.space, w_start, sigma_start) - _merit(self.space, w_new, sigma_new)
        # max_hs: the rule's check of the boundary steps the Hs by hs_resolution; a round that raised it by
        # a tenth of that has found it (measured: five more rounds walking C up the box for 0.3 % of Hs)
        enough = 0.1 * o.hs_resolution if self.space.has("heave_scale") else 1e-4 * abs(
            _merit(self.space, w_new, sigma_new)
        )  # fmt: skip
        boxed = _on_trust_box(self.space, w_start, w_new, self.radius) and gain > enough
        success = ipopt_ok and limits_met and not missed.any() and not boxed
        return _Solve(
            w_new,
            sigma_new,
            status,
            total_iterations,
            success,
            limits_met,
            boxed,
            missed,
            self._point(w_new, y_full),
            y_full,
            messages,
        )

    def _record(self, result: _Solve, round_: int, accepted: bool, wall: float, runs: int) -> None:
        self.history.append(
            StageRecord(
                smoothing_factor=self.factor,
                status=result.status,
                success=result.success,
                iterations=result.iterations,
                objective_g=result.sigma,
                design=list(map(float, result.w * self.space.scales)),
                wall_time_s=wall,
                simulations=runs,
                failed_simulations=self.evaluator.failures,
                exchange_round=round_,
                rows=int(self.active.sum()),
                trust_radius=self.radius,
                accepted=accepted,
                solver_messages=CapturedText(lines=result.messages).summary(),
            )
        )


HARD_SOLVE_ITERATIONS = 60
"""IPOPT iterations allowed to a solve with hard limits before it is repeated with elastic ones."""

ELASTIC_TOLERANCE = 1e-5
"""Largest elastic slack (scaled units) that still counts as meeting a limit."""

MAX_EXCHANGE_ROUNDS = 12
"""IPOPT solves per continuation stage, each adding the samples the last one broke."""

TRUST_RADIUS = 0.1
"""Largest move of each scaled design variable in one IPOPT solve (a trust region).

The rows outside the active set are only checked at the solution; a long
move made new rows break their limits, and IPOPT, started infeasible in the
next solve, drifted in restoration to sigma's bound (measured on a payout
schedule). A solve that ends on this box is followed by another from there.
"""


STALL_ROUNDS = 2
STALL_GAIN = 0.05
"""An infeasible stage stops when :data:`STALL_ROUNDS` rounds lowered its violation by less than this share."""

MIN_TRUST_RADIUS = TRUST_RADIUS / 64
"""Below this trust radius (six rejected solves in a row) the stage stops, not converged."""


def _trust_box(space: DesignSpace, w: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    return np.maximum(space.lower, w - radius), np.minimum(space.upper, w + radius)


def _on_trust_box(space: DesignSpace, w_start: np.ndarray, w: np.ndarray, radius: float) -> bool:
    """Whether ``w`` ended on the trust box around ``w_start`` where the box is inside the bounds."""
    lo, hi = _trust_box(space, w_start, radius)
    tight_lo = (lo > space.lower) & (w <= lo + 1e-3 * radius)
    tight_hi = (hi < space.upper) & (w >= hi - 1e-3 * radius)
    return bool(np.any(tight_lo | tight_hi))


@dataclass(frozen=True)
class _Point:
    """A design with its sampled peak (g) and its largest limit violation (scaled units, 0: all limits hold)."""

    w: np.ndarray
    peak: float
    violation: float
    merit: float = float("nan")
    """what is minimised: the peak (g), or minus the Hs scale (``max_hs``)"""

    def __post_init__(self) -> None:
        if np.isnan(self.merit):
            object.__setattr__(self, "merit", self.peak)

    @property
    def feasible(self) -> bool:
        return self.violation == 0.0

    def better_than(self, other: _Point) -> bool:
        """Feasible beats infeasible; then the lower merit (both feasible) or the smaller violation (neither)."""
        if not (np.isfinite(self.peak) and np.isfinite(self.violation)):
            return False
        if self.feasible != other.feasible:
            return self.feasible
        if not self.feasible:
            return self.violation < other.violation * (1 - 1e-9)
        return self.merit < other.merit - 1e-9 * abs(other.merit)


HS_SIGMA_WEIGHT = 1e-3
"""``max_hs``: the weight of the peak (g) against the Hs scale in the objective, ``-scale + weight sigma``.

Small, so that the largest Hs decides; not zero, so that sigma stays on the peak (the epigraph's bound
keeps the peak within the limit either way)."""


def _merit(space: DesignSpace, w: np.ndarray, peak: float) -> float:
    """What a design is judged by: its peak (g), or with the variable Hs (``max_hs``) minus its scale."""
    if space.has("heave_scale"):
        k = space.names.index("heave_scale")
        return -float(w[k] * space.scales[k]) + HS_SIGMA_WEIGHT * peak
    return peak


ELASTIC_WEIGHT = 10.0
"""Penalty on a block's largest violation (in its scaled units) against sigma (in g).

When a solve with hard limits fails, it is repeated with every limit other
than the minimised peak elastic: a block's rows may exceed their bound by a
slack ``s_b >= 0`` that costs ``ELASTIC_WEIGHT * s_b`` in the objective (an
exact penalty: 10 is far above the limits' multipliers, so a solution with
``s_b > 0`` means the limit cannot be met there). A solve that starts with a
broken limit (a sample the last solve did not see) is then feasible from its
start: with hard limits IPOPT sometimes drifted in restoration to sigma's
bound (measured, co-design), while elastic limits alone stalled on a
payout schedule's rest limit that the hard solve met (measured). A solution
with any slack left is reported as not converged.
"""


def _solve_rows(
    problem: Problem,
    space: DesignSpace,
    evaluator: LandingEvaluator,
    blocks: list[Block],
    active: np.ndarray,
    w: np.ndarray,
    sigma: float | None,
    *,
    elastic: bool,
    radius: float = TRUST_RADIUS,
) -> tuple[np.ndarray, float, dict[str, Any], float]:
    """One IPOPT solve on the ``active`` samples, with hard or elastic limits (:data:`ELASTIC_WEIGHT`).

    Returns the design, sigma, IPOPT's stats and the largest elastic slack left (0 with hard limits).
    """
    o = problem.optimize
    idx = np.flatnonzero(active)
    cb = _Constraints(evaluator, idx)
    y0_full, _ = evaluator.evaluate(w)
    wv = ca.MX.sym("w", space.size)
    sv = ca.MX.sym("sigma")
    y = cb(wv)
    g_parts, lbg, ubg = [], [], []
    slacks, slack0 = [], []
    offset = 0
    for block, sl in block_slices(blocks):
        lo, hi = block.lower, block.upper
        sel = active[sl]
        n = int(sel.sum())
        if n == 0:
            continue
        part = y[offset : offset + n]
        if block.is_objective:
            g_parts += [part - sv, part + sv]
            lbg += [-np.inf] * n + [0.0] * n
            ubg += [0.0] * n + [np.inf] * n
        elif not elastic:
            g_parts.append(part)
            lbg += [lo] * n
            ubg += [hi] * n
        else:
            slack = ca.MX.sym(f"slack_{block.name}")
            slacks.append(slack)
            start = y0_full[sl][sel]
            slack0.append(max(0.0, float(np.max(start - hi)), float(np.max(lo - start))) + 1e-6)
            if np.isfinite(hi):
                g_parts.append(part - slack)
                lbg += [-np.inf] * n
                ubg += [hi] * n
            if np.isfinite(lo):
                g_parts.append(part + slack)
                lbg += [lo] * n
                ubg += [np.inf] * n
        offset += n
    rows, lo_rows, hi_rows = linear_rows(problem, space, wv)
    g_parts += rows
    lbg += lo_rows
    ubg += hi_rows
    s_all = ca.vertcat(*slacks) if slacks else ca.MX(0, 1)
    merit = sv
    if space.has("heave_scale"):
        k = space.names.index("heave_scale")
        merit = -wv[k] * float(space.scales[k]) + HS_SIGMA_WEIGHT * sv
    nlp = {
        "x": ca.vertcat(wv, sv, s_all),
        "f": merit + ELASTIC_WEIGHT * ca.sum1(s_all),
        "g": ca.vertcat(*g_parts),
    }
    opts = _ipopt_options(problem)
    if not elastic:
        # a hard solve that has not converged by then has drifted (measured: the
        # converging ones took 12-30 iterations); the elastic repeat takes over
        opts["ipopt"]["max_iter"] = min(HARD_SOLVE_ITERATIONS, o.max_iterations)
    stop = _StopWhenInterrupted(evaluator, nlp["x"].numel(), nlp["g"].numel())
    opts["iteration_callback"] = stop
    # a trial point IDAS cannot integrate returns NaN on purpose (an evaluation error for IPOPT):
    # counted in the history (failed_simulations), not printed by casadi for every evaluation
    opts["show_eval_warnings"] = False
    casadi_hotpath.install()  # IPOPT's oracle calls are timed with clock() too
    solver = ca.nlpsol("design", "ipopt", nlp, opts)
    peak0 = evaluator.peak(w)
    sigma_max = evaluator.objective.upper_bound(problem)
    s0 = min(max(peak0, sigma or 0.0), sigma_max * (1 - 1e-3))
    lo, hi = _trust_box(space, w, radius)
    n_s = len(slacks)
    messages = CapturedText()
    try:
        # casadi's own warnings (a solve stopped by Ctrl-C) would otherwise reach the terminal
        with captured_c_stderr() as messages:
            sol = solver(
                x0=np.concatenate([w, [s0], slack0]),
                lbx=np.concatenate([lo, [0.0], np.zeros(n_s)]),
                ubx=np.concatenate([hi, [sigma_max], np.full(n_s, np.inf)]),
                lbg=np.array(lbg),
                ubg=np.array(ubg),
            )
    except RuntimeError as err:  # a Callback's SolverError surfaces through casadi as RuntimeError
        if evaluator.interrupted or _is_interrupt(err):
            raise KeyboardInterrupt from err
        raise_if_interrupted()
        raise SolverError(f"the optimisation's simulation failed: {err}", "IDAS_FAILED") from err
    if evaluator.interrupted:
        raise KeyboardInterrupt
    raise_if_interrupted()
    x = np.array(sol["x"]).ravel()
    n_w = space.size
    left = float(np.max(x[n_w + 1 :])) if n_s else 0.0
    stats = dict(solver.stats(), solver_messages=messages.lines)
    return x[:n_w], float(x[n_w]), stats, left
