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
design so far, accepted only if it is better.

Over realisations of a sea (``robust_sea``, ``max_hs``), and for the
isolator alone (``size_isolator``), a stage takes linearised rounds first
(:mod:`isolator_opt.design.linearised`): each is one evaluation of every
realisation and IPOPT on a linear programme of their local maxima, judged
on the simulated rows; IPOPT on the nonlinear problem follows only if they
end without a stationary point. Measured on the robust
sizing over 20 realisations from the sinusoid's optimum: 0.2022 g in 10
rounds and 40 s, where IPOPT on the nonlinear problem took about 10 minutes
to 0.202 g. Nothing here prints or plots.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import time
from collections.abc import Callable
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
from .linearised import LinearStep, penalty_merit, solve_linear_model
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
    progress: Callable[[str], None] | None = None,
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
    progress : callable, optional
        Called with one line per round (its status, objective, trust radius
        and wall time), for a command line to show; nothing is printed here.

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
        stage = _Stage(with_smoothing(problem, factor), space, shifts, factor, history, smoothed, executor, progress)
        if not stage.start(w, sigma):
            break  # the last stage's design cannot be integrated at this smoothing: not converged
        if not _linearised(stage) or not stage.linearised_rounds():
            # the payout designs on the sinusoid, and a design whose linearised rounds ended without a
            # stationary point (measured: a start whose sampled peak jumped by 10 % between steps of 0.3 %,
            # the radius collapsed): IPOPT on the nonlinear problem from the best design so far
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


def _linearised(stage: _Stage) -> bool:
    """Whether a stage starts with linearised rounds: the sea's designs and the isolator's alone.

    Measured on ``size_isolator`` (the paper's sinusoid, continuation x4 then
    x1, no hybrid check, 2026-12-22): linear law 0.8249 m/s2 (K 2.46e6, C
    3.42e5) in 39 rounds, against IPOPT's exchange rounds 0.8570 m/s2 (K
    3.28e6, C 3.77e5) in 144 iterations; quadratic 1.1625 in 17 rounds
    against 1.1679; 9.1 + 5.2 s against 22.6 + 35.1 s. The payout designs
    keep IPOPT's rounds: on the phase-robust payout (7 node velocities and a
    gain over 6 phases) the linearised rounds were tried and did not finish
    better.
    """
    return stage.realisations or all(name in ("K", "C") for name in stage.space.names)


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
        progress: Callable[[str], None] | None = None,
    ) -> None:
        self.progress = progress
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

    def linearised_rounds(self) -> bool:
        """Trust-region rounds on the linearised problem (:mod:`isolator_opt.design.linearised`): the sea's designs.

        Each round is one evaluation of every realisation with its
        sensitivities and one IPOPT solve of a linear programme; the step is
        accepted when the exact penalty merit falls by at least
        :data:`LINEAR_ACCEPT` of what the model predicted. The stage ends
        *converged* when the model predicts less than
        :func:`_stationary_tolerance` at the reference radius
        :data:`TRUST_RADIUS` (a first-order stationary point of the penalty
        merit) with every limit held on every sample, *not converged* when it
        is stationary with a limit broken (the limits cannot be met from
        here), when the radius collapses or when :data:`LINEAR_ROUNDS` run out.
        Returns whether the stage is finished (stationary, converged or not,
        or collapsed with a limit broken); if not, the caller goes on with
        IPOPT on the nonlinear problem. Measured against IPOPT on the nonlinear
        problem (the robust sizing over 20 realisations): see the README's
        design section.
        """
        o = self.problem.optimize
        sigma_max = self.evaluator.objective.upper_bound(self.problem)

        def phi(w: np.ndarray, y: np.ndarray) -> float:
            peak = sampled_peak(self.blocks, y)
            # the peak beyond its bound is paid by the penalty, as in the linear programme (sigma <= sigma_max)
            merit = _merit(self.space, w, min(peak, sigma_max))
            return penalty_merit(self.problem, self.space, self.blocks, y, w, merit, sigma_max, ELASTIC_WEIGHT, o.tol)

        def model(radius: float, w: np.ndarray, y: np.ndarray, jac: np.ndarray) -> LinearStep:
            return solve_linear_model(
                self.problem,
                self.space,
                self.blocks,
                every,
                w,
                y,
                jac,
                radius,
                sigma_max=sigma_max,
                weight=ELASTIC_WEIGHT,
                hs_weight=HS_SIGMA_WEIGHT,
            )

        w0 = self.best.w
        y0, j0 = self.evaluator.evaluate(w0)
        radius = self.radius
        if not self.best.feasible and self.space.has("heave_scale"):
            w0, y0, j0 = self._calmer(w0, y0, j0)
        phi0 = phi(w0, y0)
        # every sample is in the model (the linear programme's constraint generation keeps it small): with
        # only the selected ones, the rows a step made the largest were missing, and the radius collapsed
        # on steps that fell by less than a quarter of their prediction (measured, 20 realisations)
        every = np.ones(y0.size, dtype=bool)
        merits = [phi0]  # the accepted design's merit after each round
        rounds = min(LINEAR_ROUNDS, o.max_iterations)  # the stage's iteration limit counts rounds here
        for round_ in range(1, rounds + 1):
            t0, runs0 = time.perf_counter(), self.evaluator.runs
            check = model(max(radius, TRUST_RADIUS), w0, y0, j0)
            tol = _stationary_tolerance(self.problem, self.space, phi0)
            feasible = self.best.feasible and self.best.peak <= sigma_max * (1 + 1e-6)
            # IPOPT's acceptable level, as in every other design: with steps down to the nonlinear rounds'
            # smallest radius, the merit moved by less than the tolerance over the last rounds, every limit held
            settled = (
                radius <= MIN_TRUST_RADIUS
                and len(merits) > ACCEPTABLE_ROUNDS
                and merits[-1 - ACCEPTABLE_ROUNDS] - phi0 <= tol
            )
            if check.decrease <= tol or (settled and feasible):
                status = "Linearised_Stationary" if check.decrease <= tol else "Linearised_Acceptable"
                self._record_linear(
                    status if feasible else "Limits_Not_Met_Stationary",
                    feasible,
                    check,
                    w0,
                    self.best.peak,
                    round_,
                    True,
                    time.perf_counter() - t0,
                    0,
                    radius,
                )
                return True
            step = check if radius >= TRUST_RADIUS else model(radius, w0, y0, j0)
            y1, j1 = self.evaluator.evaluate(step.w)
            phi1 = phi(step.w, y1)
            rho = (phi0 - phi1) / step.decrease if step.decrease > 0 else -np.inf
            accepted = bool(np.isfinite(phi1) and rho >= LINEAR_ACCEPT)
            trial = self._point(step.w, y1)
            self._record_linear(
                "Linear_Step_Accepted" if accepted else "Linear_Step_Rejected",
                False,
                step,
                step.w,
                trial.peak,
                round_,
                accepted,
                time.perf_counter() - t0,
                self.evaluator.runs - runs0,
                radius,
            )
            # a rejected step inside its box would come back unchanged from a box halved around it: the next
            # box is half the step (measured on the sizing: five evaluations of one rejected point in a row)
            length = float(np.max(np.abs(step.w - w0)))
            if accepted:
                self.best, self.best_sigma = trial, trial.peak
                w0, y0, j0, phi0 = step.w, y1, j1, phi1
            merits.append(phi0)
            if accepted:
                if rho > 0.75 and step.boxed:
                    radius = min(2.0 * radius, LINEAR_RADIUS_MAX)
                elif rho < 0.25:
                    radius *= 0.5
            else:
                radius = 0.5 * (min(radius, length) if length > 0 else radius)
            if radius < LINEAR_MIN_RADIUS:
                if not self.best.feasible and self.space.has("heave_scale"):
                    w_calm, y_calm, j_calm = self._calmer(w0, y0, j0)
                    if self.best.feasible:  # a calmer sea holds every limit: go on from there
                        w0, y0, j0, phi0, radius = w_calm, y_calm, j_calm, phi(w_calm, y_calm), self.radius
                        continue
                self.history[-1].status = f"Trust_Region_Collapsed ({self.history[-1].status})"
                # with a limit still broken, IPOPT on the nonlinear problem would stall on it as well (its
                # rounds stop after STALL_ROUNDS without gain, each minutes long): the stage ends not converged,
                # and a design for the sea discards the realisation it cannot hold
                return not self.best.feasible
        if rounds < LINEAR_ROUNDS:
            # the user's limit, not the method's: the stage ends there, not converged
            self.history[-1].status = f"Maximum_Iterations_Exceeded (linearised rounds: {self.history[-1].status})"
            return True
        self.history[-1].status = f"Linear_Rounds_Exhausted ({self.history[-1].status})"
        return False

    def _calmer(self, w: np.ndarray, y: np.ndarray, jac: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``max_hs`` from a design that breaks a limit: the Hs lowered by :data:`CALMER_STEP` until all hold.

        A calmer sea of the same realisations is the way back to a design that
        holds every limit that needs no model (measured: a touchdown speed
        whose largest sample jumped between samples as the design moved, so
        that no linearised step was accepted on it; 2 of 4 max-Hs solves).
        Each try is one evaluation; at most :data:`CALMER_TRIES`, and never
        below the Hs's bound. The best design is updated when one holds.
        """
        k = self.space.names.index("heave_scale")
        t0, runs0 = time.perf_counter(), self.evaluator.runs
        trial_w = w.copy()
        for _ in range(CALMER_TRIES):
            if trial_w[k] <= self.space.lower[k]:
                break
            trial_w = trial_w.copy()
            trial_w[k] = max(self.space.lower[k], trial_w[k] * (1.0 - CALMER_STEP))
            y_t, j_t = self.evaluator.evaluate(trial_w)
            point = self._point(trial_w, y_t)
            if point.feasible:
                self.best, self.best_sigma = point, point.peak
                self.history.append(
                    StageRecord(
                        smoothing_factor=self.factor,
                        status="Calmer_Sea_Holds_The_Limits",
                        success=False,
                        iterations=0,
                        objective_g=float(point.peak),
                        design=list(map(float, trial_w * self.space.scales)),
                        wall_time_s=time.perf_counter() - t0,
                        simulations=self.evaluator.runs - runs0,
                        failed_simulations=self.evaluator.failures,
                        exchange_round=0,
                        rows=0,
                        trust_radius=0.0,
                        accepted=True,
                    )
                )
                return trial_w, y_t, j_t
        return w, y, jac

    def _record_linear(
        self,
        status: str,
        success: bool,
        step: LinearStep,
        w: np.ndarray,
        peak: float,
        round_: int,
        accepted: bool,
        wall: float,
        runs: int,
        radius: float,
    ) -> None:
        messages = [] if step.status in IPOPT_SUCCESS else [f"IPOPT on the linear model: {step.status}"]
        self.history.append(
            StageRecord(
                smoothing_factor=self.factor,
                status=status,
                success=success,
                iterations=step.iterations,
                objective_g=float(peak),
                design=list(map(float, w * self.space.scales)),
                wall_time_s=wall,
                simulations=runs,
                failed_simulations=self.evaluator.failures,
                exchange_round=round_,
                rows=step.rows,
                trust_radius=radius,
                accepted=accepted,
                solver_messages=CapturedText(lines=step.messages + messages).summary(),
            )
        )
        self._note(f"linearised round {round_}")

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
        self._note(f"IPOPT solve {round_}")

    def _note(self, what: str) -> None:
        """One line on the round just recorded (its status, objective, design, trust radius, wall time)."""
        if self.progress is None:
            return
        h = self.history[-1]
        design = ", ".join(f"{label} {value:.4g}" for label, value in zip(self.space.labels, h.design, strict=True))
        self.progress(
            f"  {what}: {h.status}, objective {h.objective_g:.5g}, {design}, radius {h.trust_radius:.3g}, "
            f"{h.wall_time_s:.1f} s"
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

LINEAR_ROUNDS = 40
"""Linearised rounds (one evaluation of every realisation each) per stage of a design for the sea."""

LINEAR_ACCEPT = 0.01
"""A linearised step is accepted when the exact merit falls by this share of the predicted fall or more."""

LINEAR_RADIUS_MAX = 1.0
"""The linearised rounds' largest trust radius (scaled units): a good step on its box doubles it up to this."""

CALMER_STEP = 0.1
"""``max_hs``: the share by which each try of :meth:`_Stage._calmer` lowers the Hs."""

CALMER_TRIES = 20
"""... and the tries, at most (0.9^20: an eighth of the Hs; ``hs_min`` bounds it first in the shipped problems).

Measured on ``max_hs`` over 20 realisations: after four held-out violators joined, a design with little
damping (C 9.6e4 N s/m) still broke a re-touchdown speed at 0.6 of its Hs and held at 0.4."""

LINEAR_MIN_RADIUS = TRUST_RADIUS / 4096
"""Below this trust radius (twelve halvings) the linearised rounds stop, not converged.

Smaller than the nonlinear rounds' (:data:`MIN_TRUST_RADIUS`): a rejected linearised step costs one
evaluation, not an IPOPT solve, and a damping near its lower bound (0.002 of its scale) needs steps
of a few per cent of itself, below 0.1 / 64 of the scale (measured: collapsed at C = 1.1e4 N s/m)."""

ACCEPTABLE_ROUNDS = 5
"""Linearised rounds that end a stage as acceptable: the merit moved by less than the stationary
tolerance over this many rounds, with every limit held and the radius down to :data:`MIN_TRUST_RADIUS`.

IPOPT's ``acceptable_iter`` of :func:`_ipopt_options`, which counts as converged there too. Measured:
``max_hs`` over 24 realisations with a damping near its lower bound, where steps of 1e-3 of the radius
were still rejected as the sampled touchdown speed jumped between samples."""

LINEAR_STATIONARY = 1e-4
"""Stationary: the linear model predicts a fall of the merit below this share of it (at least of 0.01)."""


def _stationary_tolerance(problem: Problem, space: DesignSpace, merit: float) -> float:
    """The predicted fall of the merit below which a linearised stage is stationary (:data:`LINEAR_STATIONARY`).

    For ``max_hs`` at least a hundredth of the boundary's step (``optimize.hs_resolution``) of the Hs scale:
    the rule's check of the boundary resolves no finer.
    """
    tol = LINEAR_STATIONARY * max(abs(merit), 1e-2)
    if space.has("heave_scale"):
        tol = max(tol, 0.01 * problem.optimize.hs_resolution)
    return tol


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
