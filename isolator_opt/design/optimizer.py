r"""IPOPT designs isolators and payout schedules: a minimax of the peak |a_G| by single shooting.

Formulation (one damping law; scenarios ``s`` = wave phases sharing the design)::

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
smooth DAE and its forward sensitivities (:mod:`isolator_opt.sensitivity`).
The minimised window starts just before the first touchdown when only the
isolators are designed (the start transient does not depend on them) and at
t = 0 when the payout is designed.

Why single shooting and not multiple shooting or collocation: the design has
2 to 10 variables while the state trajectory has contact spikes a fraction of
a millisecond long; a shooting node or a collocation element would have to
resolve them (CASADI-NOTES: collocation of this DAE with 600 elements
stalled, multiple shooting needed node states warm-started from a
simulation), whereas IDAS's own step control resolves them for free and the
sensitivity run costs about 4.5 simulations (measured). The Jacobian comes
from our sensitivity DAE through a ``casadi.Callback``, not from casadi's
integrator derivatives (see :mod:`isolator_opt.sensitivity` for why).

Only the samples near their limits enter the NLP (an exchange method for
this semi-infinite program, :func:`select_rows`): every local maximum of
|a_G| above half the peak with its neighbours, and the samples of the other
limits close to their bounds; at each solution every sample is checked
(:func:`violated_rows`) and any that broke its limit is added before IPOPT
solves again. With all ~20,000 samples as rows IPOPT's barrier outweighed
the objective and pushed sigma to its bound (measured on the linear law and
on a payout schedule); with a few hundred it converges.

The contact smoothing is continued: the NLP is solved with the smoothing
scaled by each of ``optimize.smoothing_factors`` in turn (ending at 1, the
problem's own), each solve started from the last design, and every solve is
kept in the history. Nothing here prints or plots.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..config import GRAVITY, Problem
from ..errors import SolverError
from ..physics.model import ModelStructure, build_model
from ..solvers.results import CONTACT_FRACTION, SLACK_TENSION_FRACTION
from ..solvers.sensitivity import SensitivityRun, simulate_sensitivities
from .space import DesignSpace, scenario_shifts, time_shifted, with_smoothing

IPOPT_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
"""IPOPT return statuses that count as converged."""


@dataclass
class _Rows:
    """Which samples of which output form which block of the constraint vector (one scenario)."""

    objective: np.ndarray  # sample indices of the minimised window
    limit: np.ndarray  # samples outside it, |a| <= limit
    stroke: np.ndarray
    landed: np.ndarray
    rest: np.ndarray


@dataclass
class _Scenario:
    problem: Problem
    p: np.ndarray
    rows: _Rows | None = None


class LandingEvaluator:
    """The sampled constraint functions of all scenarios and their Jacobian, for one design space.

    ``evaluate(w)`` returns ``(y, dy/dw)``; the last ``w`` is cached, so that
    IPOPT's function and Jacobian calls at the same point cost one run per
    scenario.
    """

    def __init__(self, problem: Problem, space: DesignSpace, shifts: list[float]) -> None:
        self.problem = problem
        self.space = space
        self.structure = ModelStructure.from_problem(problem)
        model = build_model(self.structure)
        self.scenarios = []
        for shift in shifts:
            scenario = time_shifted(problem, shift)
            self.scenarios.append(_Scenario(scenario, model.parameter_vector(scenario)))
        self.indices = [model.index(n) for n in space.names]
        o = problem.optimize
        self.stride = max(1, int(round(o.stroke_sample_interval / o.sample_interval)))
        self.t: np.ndarray | None = None
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.runs = 0
        self.run_time = 0.0
        self.failures = 0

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
        """Fix each scenario's sample rows from a run at ``w`` (the window starts at its first touchdown)."""
        o = self.problem.optimize
        minimise_from_start = o.kind != "size_isolator"
        weights = np.array(self.problem.plunger_weights)
        for scenario in self.scenarios:
            run = self._run(scenario, w)
            t = run.t
            n = t.size
            if minimise_from_start:
                start = 0
            else:
                down = np.any(run.values["platform_force"] > CONTACT_FRACTION * weights[:, None], axis=0)
                first = int(np.argmax(down)) if down.any() else n - 1
                start = int(np.searchsorted(t, t[first] - o.touchdown_lead))
            coarse = np.arange(0, n, self.stride)
            if coarse[-1] != n - 1:
                coarse = np.append(coarse, n - 1)
            scenario.rows = _Rows(
                objective=np.arange(start, n),
                limit=np.arange(0, start),
                stroke=coarse,
                landed=coarse[t[coarse] >= o.landing_horizon] if minimise_from_start else np.array([], dtype=int),
                rest=coarse[t[coarse] >= t[-1] - o.rest_window],
            )
        self._cache = None

    # ------------------------------------------------------------ functions
    def blocks(self) -> list[tuple[str, int, int, float, float]]:
        """The constraint vector's blocks: (name, scenario, length, lower, upper) in order (y units)."""
        o = self.problem.optimize
        g = GRAVITY
        out = []
        payout = bool(self.space.payout_times) or self.space.has("payout_gain")
        for k, s in enumerate(self.scenarios):
            r = s.rows
            assert r is not None, "set_windows first"
            stroke_limit = 1.0 - o.stroke_margin / self.problem.isolator.stroke
            out += [
                ("objective", k, r.objective.size, -np.inf, np.inf),
                ("accel_limit", k, r.limit.size, -o.accel_limit / g, o.accel_limit / g),
                ("stroke_B", k, r.stroke.size, -np.inf, stroke_limit),
                ("stroke_C", k, r.stroke.size, -np.inf, stroke_limit),
                ("rest_speed_B", k, r.rest.size, -1.0, 1.0),
                ("rest_speed_C", k, r.rest.size, -1.0, 1.0),
                ("rope_slack", k, 1, -np.inf, SLACK_TENSION_FRACTION),
                ("landed_B", k, r.landed.size, CONTACT_FRACTION, np.inf),
                ("landed_C", k, r.landed.size, CONTACT_FRACTION, np.inf),
            ]
            if payout:
                v_scale = max(abs(o.winch_speed_min), abs(o.winch_speed_max))
                out.append(("winch_speed", k, r.stroke.size, o.winch_speed_min / v_scale, o.winch_speed_max / v_scale))
        return out

    def evaluate(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Constraint values ``y`` (scaled, see :meth:`blocks`) and their Jacobian ``(len(y), n_w)``."""
        w = np.asarray(w, dtype=float).ravel()
        if self._cache is not None and np.array_equal(self._cache[0], w):
            return self._cache[1], self._cache[2]
        o = self.problem.optimize
        weights = np.array(self.problem.plunger_weights)
        weight = self.problem.total_mass * GRAVITY
        S = self.problem.isolator.stroke
        payout = bool(self.space.payout_times) or self.space.has("payout_gain")
        v_scale = max(abs(o.winch_speed_min), abs(o.winch_speed_max))
        ys, js = [], []
        for scenario in self.scenarios:
            try:
                run = self._run(scenario, w)
            except SolverError:
                # a trial point IDAS cannot integrate: non-finite values make IPOPT
                # cut its step back (an evaluation error), as for any undefined point
                self.failures += 1
                n_y = sum(b[2] for b in self.blocks())
                return np.full(n_y, np.nan), np.zeros((n_y, self.space.size))
            r = scenario.rows
            assert r is not None, "set_windows first"
            V, J = run.values, run.jacobians
            pieces = [
                (V["a_G"][0, r.objective] / GRAVITY, J["a_G"][0, r.objective] / GRAVITY),
                (V["a_G"][0, r.limit] / GRAVITY, J["a_G"][0, r.limit] / GRAVITY),
                (V["delta"][0, r.stroke] / S, J["delta"][0, r.stroke] / S),
                (V["delta"][1, r.stroke] / S, J["delta"][1, r.stroke] / S),
                (V["attach_velocity"][0, r.rest] / o.rest_speed, J["attach_velocity"][0, r.rest] / o.rest_speed),
                (V["attach_velocity"][1, r.rest] / o.rest_speed, J["attach_velocity"][1, r.rest] / o.rest_speed),
                (V["rope_tension"][0, -1:] / weight, J["rope_tension"][0, -1:] / weight),
                (V["platform_force"][0, r.landed] / weights[0], J["platform_force"][0, r.landed] / weights[0]),
                (V["platform_force"][1, r.landed] / weights[1], J["platform_force"][1, r.landed] / weights[1]),
            ]
            if payout:
                pieces.append(
                    (V["release_velocity"][0, r.stroke] / v_scale, J["release_velocity"][0, r.stroke] / v_scale)
                )
            for y, jac in pieces:
                ys.append(y)
                js.append(jac.reshape(y.size, self.space.size))
        y = np.concatenate(ys)
        jac = np.vstack(js)
        self._cache = (w.copy(), y, jac)
        return y, jac

    def peak(self, w: np.ndarray) -> float:
        """Largest |a_G| / g over the minimised windows of all scenarios (the NLP's objective at ``w``)."""
        y, _ = self.evaluate(w)
        return _sampled_peak(self.blocks(), y)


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
        y, _ = self.evaluator.evaluate(np.array(arg[0]).ravel())
        return [ca.DM(y[self.rows])]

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
        _, jac = self.evaluator.evaluate(np.array(arg[0]).ravel())
        return [ca.DM(jac[self.rows])]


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


def _linear_payout_rows(problem: Problem, space: DesignSpace, w: Any) -> tuple[list[Any], list[float], list[float]]:
    """Winch acceleration limits between payout nodes, as linear constraints on ``w``."""
    o = problem.optimize
    rows: list[Any] = []
    lo: list[float] = []
    hi: list[float] = []
    if not space.payout_times:
        return rows, lo, hi
    v = space.payout_velocity_terms(w)
    h = o.payout_node_interval
    rate: list[Any] = [(v[k + 1] - v[k]) / h for k in range(len(v) - 1)]
    if space.has("payout_gain"):
        # |dv/dt| <= |v_sched'| + |k| max|d2z_f/dt2| <= a_max: both signs of both terms
        amax_heave = problem.sea.acceleration_bound
        g = w[space.names.index("payout_gain")] * amax_heave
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


def solve_design(problem: Problem, space: DesignSpace, shifts: list[float] | None = None) -> SolveResult:
    """Solve the minimax design NLP for one design space by IPOPT, with continuation on the smoothing.

    Parameters
    ----------
    problem : Problem
        The problem, already in the design space's form (:func:`isolator_opt.design.prepare`).
    space : DesignSpace
    shifts : list of float, optional
        Time shifts of the crane-tip motion of the scenarios (s, see
        :func:`isolator_opt.design.space.scenario_shifts`); default from
        ``optimize.scenario_phases``.

    Returns
    -------
    SolveResult
        The last stage's design; ``converged`` only if every stage's IPOPT
        status is a success (:data:`IPOPT_SUCCESS`).

    Raises
    ------
    SolverError
        If IDAS fails inside the optimisation (status: its flag).
    """
    o = problem.optimize
    if shifts is None:
        shifts = scenario_shifts(problem, o.scenario_phases)
    w = space.initial.copy()
    history: list[StageRecord] = []
    sigma: float | None = None
    start_all = time.perf_counter()
    for factor in o.smoothing_factors:
        stage_problem = with_smoothing(problem, factor)
        evaluator = LandingEvaluator(stage_problem, space, shifts)
        t0 = time.perf_counter()
        try:
            evaluator.set_windows(w)
        except SolverError as err:
            # the last stage's design cannot be integrated at this smoothing: the
            # continuation stops here, and the result is not converged
            history.append(
                StageRecord(
                    factor,
                    f"Start_Point_Simulation_Failed ({err.status})",
                    False,
                    0,
                    float("nan"),
                    list(map(float, w * space.scales)),
                    time.perf_counter() - t0,
                    evaluator.runs,
                    1,
                    0,
                    0,
                )
            )
            break
        blocks = evaluator.blocks()
        y_full, _ = evaluator.evaluate(w)
        active = select_rows(blocks, y_full, np.zeros(y_full.size, dtype=bool), sigma)
        # the best design of this stage so far: every round starts from it; a solve
        # whose design is not better (all limits held on every sample, lower peak)
        # is rejected and the trust radius halved (a trust-region method on the
        # sampled problem). Measured on the co-design: without it, later rounds
        # started from designs that broke samples the last solve had not seen, and
        # the solves drifted instead of converging
        best = _Point(w, _sampled_peak(blocks, y_full), _violation(stage_problem, space, blocks, y_full, w, o.tol))
        best_sigma = sigma
        radius = TRUST_RADIUS
        for round_ in range(1, MAX_EXCHANGE_ROUNDS + 1):
            t_round = time.perf_counter()
            runs0 = evaluator.runs
            w_start, sigma = best.w, best_sigma
            sigma_start = best.peak if sigma is None else sigma
            # the first solve of a stage starts feasible on its rows: hard limits first.
            # A later one starts on samples the last solve broke: elastic limits first
            # (measured: hard limits drifted there in the co-design; elastic ones stalled
            # on the first solve of a payout stage, which the hard solve met)
            order = (False, True) if round_ == 1 else (True, False)
            total_iterations = 0
            for elastic in order:
                w_try, sigma_try, stats, slack_try = _solve_rows(
                    stage_problem, space, evaluator, blocks, active, w_start, sigma, elastic=elastic, radius=radius
                )
                total_iterations += int(stats["iter_count"])
                if str(stats["return_status"]) in IPOPT_SUCCESS:
                    break
            w_new, sigma_new, slack_left = w_try, sigma_try, slack_try
            status = str(stats["return_status"])
            ipopt_ok = status in IPOPT_SUCCESS
            limits_met = slack_left <= ELASTIC_TOLERANCE
            if ipopt_ok and not limits_met:
                status = "Limits_Not_Met"  # IPOPT converged, but only by breaking a limit
            y_full, _ = evaluator.evaluate(w_new)
            missed = violated_rows(blocks, y_full, sigma_new, o.tol)
            # a solve that ended on its trust box but no longer lowers the peak has only
            # moved along a flat direction: it does not need another round
            boxed = _on_trust_box(space, w_start, w_new, radius) and (sigma_start - sigma_new) > 1e-4 * sigma_new
            success = ipopt_ok and limits_met and not missed.any() and not boxed
            trial = _Point(
                w_new, _sampled_peak(blocks, y_full), _violation(stage_problem, space, blocks, y_full, w_new, o.tol)
            )
            accepted = success or trial.better_than(best)
            history.append(
                StageRecord(
                    smoothing_factor=factor,
                    status=status,
                    success=success,
                    iterations=total_iterations,
                    objective_g=sigma_new,
                    design=list(map(float, w_new * space.scales)),
                    wall_time_s=time.perf_counter() - t_round,
                    simulations=evaluator.runs - runs0,
                    failed_simulations=evaluator.failures,
                    exchange_round=round_,
                    rows=int(active.sum()),
                    trust_radius=radius,
                    accepted=accepted,
                )
            )
            broken = _widen(missed, blocks)
            if accepted:
                best = trial
                best_sigma = sigma_new if success else trial.peak
                if boxed:
                    # a good step that the box stopped: let the next one go further
                    # (measured on the robust payout: at a fixed 0.025, each of nine
                    # rounds lowered the peak by only 6 %)
                    radius = min(2.0 * radius, TRUST_RADIUS)
            if success:
                break
            if not best.feasible and not limits_met and not boxed and not missed.any():
                break  # a limit broken at a point IPOPT could not leave: the limits cannot be met here
            if not accepted:
                radius *= 0.5
                if radius < MIN_TRUST_RADIUS:
                    history[-1].status = f"Trust_Region_Collapsed ({history[-1].status})"
                    break
                y_full, _ = evaluator.evaluate(best.w)
            # the samples the solve broke (and the rows the rules now pick at the
            # design the next solve starts from) join the active set
            active = select_rows(blocks, y_full, active | broken, best_sigma)
        else:
            if not history[-1].success:
                history[-1].status = f"Exchange_Rounds_Exhausted ({history[-1].status})"
        w, sigma = best.w, (best_sigma if best_sigma is not None else best.peak)
        if not history[-1].success:
            break
    if sigma is None:
        raise SolverError(f"IDAS failed at the starting design: {history[0].status}", "START_POINT_FAILED")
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

    @property
    def feasible(self) -> bool:
        return self.violation == 0.0

    def better_than(self, other: _Point) -> bool:
        """Feasible beats infeasible; then the lower peak (both feasible) or the smaller violation (neither)."""
        if not (np.isfinite(self.peak) and np.isfinite(self.violation)):
            return False
        if self.feasible != other.feasible:
            return self.feasible
        if not self.feasible:
            return self.violation < other.violation * (1 - 1e-9)
        return self.peak < other.peak * (1 - 1e-9)


def _sampled_peak(blocks: list[tuple[str, int, int, float, float]], y: np.ndarray) -> float:
    """The largest |a_G| / g over every sample of the minimised windows (NaN where IDAS failed)."""
    values = [np.max(np.abs(y[sl])) for name, sl, _, _ in _blocks_slices(blocks) if name == "objective" and y[sl].size]
    return float(max(values)) if values else 0.0


def _violation(
    problem: Problem,
    space: DesignSpace,
    blocks: list[tuple[str, int, int, float, float]],
    y: np.ndarray,
    w: np.ndarray,
    tol: float,
) -> float:
    """The largest violation of any limit at ``w`` (every sample, not only the active ones; the winch rows too).

    In the limits' scaled units; 0 where every limit holds within the tolerance
    of :func:`violated_rows`, ``inf`` where IDAS failed.
    """
    if not np.all(np.isfinite(y)):
        return float("inf")
    worst = 0.0
    slack = max(tol, 1e-6)
    for name, sl, lo, hi in _blocks_slices(blocks):
        seg = y[sl]
        if name == "objective" or seg.size == 0:
            continue
        over = np.maximum(lo - seg, seg - hi)
        worst = max(worst, float(np.max(over)) if np.any(over > slack) else 0.0)
    rows, lo_rows, hi_rows = _linear_payout_rows(problem, space, w)
    for r, lo, hi in zip(rows, lo_rows, hi_rows, strict=True):
        over = max(lo - float(r), float(r) - hi)
        if over > 1e-9:
            worst = max(worst, over)
    return worst


NEIGHBOURS = 3
"""Samples either side of a selected one that are selected with it (a spike moves with the design)."""


def _blocks_slices(blocks: list[tuple[str, int, int, float, float]]) -> list[tuple[str, slice, float, float]]:
    out, offset = [], 0
    for name, _, n, lo, hi in blocks:
        out.append((name, slice(offset, offset + n), lo, hi))
        offset += n
    return out


def _widen(mask: np.ndarray, blocks: list[tuple[str, int, int, float, float]]) -> np.ndarray:
    """``mask`` with ``NEIGHBOURS`` samples either side of each selected one, within each block."""
    out = mask.copy()
    for _, sl, _, _ in _blocks_slices(blocks):
        seg = mask[sl]
        grown = seg.copy()
        for k in range(1, NEIGHBOURS + 1):
            grown[k:] |= seg[:-k]
            grown[:-k] |= seg[k:]
        out[sl] = grown
    return out


def select_rows(
    blocks: list[tuple[str, int, int, float, float]], y: np.ndarray, keep: np.ndarray, sigma: float | None
) -> np.ndarray:
    """The samples the NLP constrains: those near their limits at ``y``, their neighbours, and ``keep``.

    The minimised window keeps every local maximum of |a_G| above half the
    current peak (or ``sigma``); each other limit keeps the samples within 20 %
    of its range of the bound (accel 80 % of the limit, stroke within 0.2 S,
    rest speeds above half the limit, contact forces below 4x the landed
    threshold, winch speeds within 10 % of a limit). Far samples are left out,
    so that IPOPT sees hundreds of rows, not tens of thousands (with all of
    them its barrier outweighed the objective, measured), and every sample is
    checked again at the solution (:func:`violated_rows`).
    """
    chosen = np.zeros(y.size, dtype=bool)
    for name, sl, lo, hi in _blocks_slices(blocks):
        seg = y[sl]
        if seg.size == 0:
            continue
        if name == "objective":
            mag = np.abs(seg)
            ref = max(float(mag.max()), sigma or 0.0)
            peaks = np.zeros(seg.size, dtype=bool)
            peaks[1:-1] = (mag[1:-1] >= mag[:-2]) & (mag[1:-1] >= mag[2:])
            peaks[[0, -1]] = True
            pick = peaks & (mag >= 0.5 * ref)
        elif name == "accel_limit":
            pick = np.abs(seg) >= 0.8 * hi
        elif name.startswith("stroke"):
            pick = seg >= hi - 0.2
        elif name.startswith("rest_speed"):
            pick = np.abs(seg) >= 0.5
        elif name.startswith("landed"):
            pick = seg <= 4.0 * lo
        elif name == "winch_speed":
            pick = (seg >= hi - 0.1) | (seg <= lo + 0.1)
        else:
            pick = np.ones(seg.size, dtype=bool)
        chosen[sl] = pick
    return _widen(chosen, blocks) | keep


def violated_rows(
    blocks: list[tuple[str, int, int, float, float]], y: np.ndarray, sigma: float, tol: float
) -> np.ndarray:
    """Samples (of all, not only the active ones) that break their limit at the solution by more than ``tol``."""
    bad = np.zeros(y.size, dtype=bool)
    for name, sl, lo, hi in _blocks_slices(blocks):
        seg = y[sl]
        if name == "objective":
            bad[sl] = np.abs(seg) > sigma * (1 + 1e-3) + tol
        else:
            bad[sl] = (seg < lo - max(tol, 1e-6)) | (seg > hi + max(tol, 1e-6))
    return bad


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
    blocks: list[tuple[str, int, int, float, float]],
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
    for name, sl, lo, hi in _blocks_slices(blocks):
        sel = active[sl]
        n = int(sel.sum())
        if n == 0:
            continue
        part = y[offset : offset + n]
        if name == "objective":
            g_parts += [part - sv, part + sv]
            lbg += [-np.inf] * n + [0.0] * n
            ubg += [0.0] * n + [np.inf] * n
        elif not elastic:
            g_parts.append(part)
            lbg += [lo] * n
            ubg += [hi] * n
        else:
            slack = ca.MX.sym(f"slack_{name}")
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
    rows, lo_rows, hi_rows = _linear_payout_rows(problem, space, wv)
    g_parts += rows
    lbg += lo_rows
    ubg += hi_rows
    s_all = ca.vertcat(*slacks) if slacks else ca.MX(0, 1)
    nlp = {
        "x": ca.vertcat(wv, sv, s_all),
        "f": sv + ELASTIC_WEIGHT * ca.sum1(s_all),
        "g": ca.vertcat(*g_parts),
    }
    opts = _ipopt_options(problem)
    if not elastic:
        # a hard solve that has not converged by then has drifted (measured: the
        # converging ones took 12-30 iterations); the elastic repeat takes over
        opts["ipopt"]["max_iter"] = min(HARD_SOLVE_ITERATIONS, o.max_iterations)
    solver = ca.nlpsol("design", "ipopt", nlp, opts)
    peak0 = evaluator.peak(w)
    s0 = min(max(peak0, sigma or 0.0), o.accel_limit / GRAVITY * (1 - 1e-3))
    lo, hi = _trust_box(space, w, radius)
    n_s = len(slacks)
    try:
        sol = solver(
            x0=np.concatenate([w, [s0], slack0]),
            lbx=np.concatenate([lo, [0.0], np.zeros(n_s)]),
            ubx=np.concatenate([hi, [o.accel_limit / GRAVITY], np.full(n_s, np.inf)]),
            lbg=np.array(lbg),
            ubg=np.array(ubg),
        )
    except RuntimeError as err:  # a Callback's SolverError surfaces through casadi as RuntimeError
        raise SolverError(f"the optimisation's simulation failed: {err}", "IDAS_FAILED") from err
    x = np.array(sol["x"]).ravel()
    n_w = space.size
    left = float(np.max(x[n_w + 1 :])) if n_s else 0.0
    return x[:n_w], float(x[n_w]), solver.stats(), left
