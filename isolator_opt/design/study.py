"""One design study, end to end: optimise each damping law, verify, compare with the paper's design.

``run_design_study(problem)`` is what ``isolator-opt optimize`` runs:

1. for each damping law asked for, IPOPT solves the minimax design
   (:func:`isolator_opt.design.optimizer.solve_design`) over the scenarios;
2. every optimum is re-simulated by IDAS at tight tolerances (the reported
   metrics) and by the hybrid rigid-contact method, and every constraint is
   checked on both (:mod:`isolator_opt.design.verification`);
3. the paper's design as the problem file gives it (its K, C, law and
   payout, on the same sea) is simulated the same way as the baseline;
4. with several scenario phases, the design optimised for the given phase
   alone is solved too, and all designs are swept over
   ``optimize.verify_phases`` wave phases for their worst case.

Nothing here prints or plots; a progress callback may be passed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import GRAVITY, Problem
from ..config.problem import require_problem
from ..errors import SolverError
from ..interrupts import watching
from ..solvers.budget import check_run, check_sensitivity_run
from ..solvers.hybrid import simulate_hybrid
from ..solvers.results import LandingResult
from ..solvers.simulate import simulate
from .catalogue import objective_for
from .optimizer import SolveResult, solve_design
from .space import DesignSpace, design_space, prepare, scenario_shifts, time_shifted
from .verification import (
    HYBRID_TOLERANCES,
    SMOOTH_TOLERANCES,
    ConstraintCheck,
    all_ok,
    check_constraints,
    objective_value,
)

VERIFY_RELTOL = 1e-8
VERIFY_ABSTOL = 1e-10


@dataclass
class Verification:
    """A design re-simulated by tight IDAS and by the hybrid method, with its constraint checks."""

    smooth: LandingResult
    checks: list[ConstraintCheck]
    hybrid: LandingResult | None
    hybrid_checks: list[ConstraintCheck]
    hybrid_error: str | None

    @property
    def ok(self) -> bool:
        """Every constraint holds on the tight IDAS re-simulation."""
        return all_ok(self.checks)

    @property
    def hybrid_ok(self) -> bool | None:
        """Every constraint holds on the hybrid re-simulation (None: it failed)."""
        return None if self.hybrid is None else all_ok(self.hybrid_checks)


def tight(problem: Problem) -> Problem:
    """``problem`` with the verification's IDAS tolerances."""
    return problem.replace(solver={"reltol": VERIFY_RELTOL, "abstol": VERIFY_ABSTOL})


def verify(problem: Problem, *, hybrid: bool = True) -> Verification:
    """Re-simulate ``problem`` (a design) by tight IDAS and the hybrid method and check every constraint."""
    smooth = simulate(tight(problem))
    checks = check_constraints(problem, smooth, SMOOTH_TOLERANCES)
    hyb: LandingResult | None = None
    hyb_checks: list[ConstraintCheck] = []
    error = None
    if hybrid:
        try:
            hyb = simulate_hybrid(problem)
            hyb_checks = check_constraints(problem, hyb, HYBRID_TOLERANCES)
        except (SolverError, RuntimeError, ValueError) as err:
            error = f"{type(err).__name__}: {err}"
    return Verification(smooth, checks, hyb, hyb_checks, error)


@dataclass
class LawOutcome:
    """The optimum for one damping law, verified."""

    solve: SolveResult
    verification: Verification

    @property
    def objective(self) -> float:
        """The minimised peak, m/s2, from the tight re-simulation (inf if it did not land)."""
        value = objective_value(self.solve.problem, self.verification.smooth)  # type: ignore[arg-type]
        return float("inf") if value is None else float(value)


@dataclass
class WorstCase:
    """One design swept over wave phases."""

    label: str
    shifts: list[float]
    """time shift of the crane-tip motion at each scenario, s"""
    phases: list[float | None]
    """the reference phase of the sea at each scenario (rad; None for a sea without one)"""
    objective: list[float | None]
    constraints_ok: list[bool]

    def to_dict(self) -> dict[str, Any]:
        """Plain data with the worst case (m/s2) and the share of phases that satisfy every constraint."""
        finite = [v for v in self.objective if v is not None]
        worst = max(finite) if len(finite) == len(self.objective) else None
        return {
            "label": self.label,
            "time_shifts_s": self.shifts,
            "phases_rad": self.phases,
            "objective_m_per_s2": self.objective,
            "worst_objective_m_per_s2": worst,
            "worst_phase_rad": self.phases[int(np.argmax([v if v is not None else np.inf for v in self.objective]))],
            "constraints_ok": self.constraints_ok,
            "fraction_ok": float(np.mean(self.constraints_ok)),
        }


@dataclass
class DesignStudy:
    """Everything ``isolator-opt optimize`` reports."""

    problem: Problem
    kind: str
    laws: list[LawOutcome]
    best: LawOutcome | None
    baseline: Verification
    worst_cases: list[WorstCase] = field(default_factory=list)
    nominal: LawOutcome | None = None
    """with several scenario phases: the same design problem solved for the given phase only"""
    wall_time_s: float = 0.0

    @property
    def converged(self) -> bool:
        """Every IPOPT solve that produced a reported design converged."""
        return self.best is not None and self.best.solve.converged

    @property
    def constraints_ok(self) -> bool:
        """The reported design satisfies every constraint on its tight re-simulation."""
        return self.best is not None and self.best.verification.ok

    def to_json_dict(self) -> dict[str, Any]:
        """The JSON result (SI): ``design``, ``metrics``, ``baseline_metrics``, ``constraints_ok``, ``solver``, ..."""
        best = self.best
        objective_name = objective_for(self.problem).description(self.problem)
        base_obj = objective_value(self.problem, self.baseline.smooth)
        out: dict[str, Any] = {
            "kind": self.kind,
            "objective": objective_name,
            "converged": self.converged,
            "constraints_ok": self.constraints_ok,
            "hybrid_constraints_ok": None if best is None else best.verification.hybrid_ok,
            "design": None if best is None else best.solve.space.describe(best.solve.w),
            "metrics": None if best is None else best.verification.smooth.metrics.to_dict(),
            "hybrid_metrics": None
            if best is None or best.verification.hybrid is None
            else best.verification.hybrid.metrics.to_dict(),
            "hybrid_error": None if best is None else best.verification.hybrid_error,
            "constraints": [] if best is None else [c.to_dict() for c in best.verification.checks],
            "hybrid_constraints": [] if best is None else [c.to_dict() for c in best.verification.hybrid_checks],
            "baseline_design": {
                "damping_law": self.problem.isolator.damping_law,
                "stiffness_N_per_m": self.problem.isolator.stiffness,
                "damping": self.problem.isolator.damping,
                "payout": self.problem.to_dict()["payout"],
            },
            "baseline_metrics": self.baseline.smooth.metrics.to_dict(),
            "baseline_constraints_ok": self.baseline.ok,
            "baseline_objective_m_per_s2": base_obj,
            "objective_m_per_s2": None if best is None else best.objective,
            "improvement_percent": None
            if best is None or base_obj is None
            else 100.0 * (1.0 - best.objective / base_obj),
            "laws": [_law_dict(o) for o in self.laws],
            "solver": None if best is None else _solver_dict(best.solve),
            "worst_case": [w.to_dict() for w in self.worst_cases],
            "nominal_design": None if self.nominal is None else _law_dict(self.nominal),
            "wall_time_s": self.wall_time_s,
            "params": self.problem.to_dict(),
        }
        return out


def _solver_dict(solve: SolveResult) -> dict[str, Any]:
    return {
        "name": "ipopt",
        "status": solve.status,
        "converged": solve.converged,
        "iterations": solve.iterations,
        "wall_time_s": solve.wall_time_s,
        "smoothing_sequence": list(dict.fromkeys(h.smoothing_factor for h in solve.history)),
        "ipopt_solves": len(solve.history),
        "history": [h.to_dict() for h in solve.history],
        "design_variables": list(solve.space.labels),
    }


def _law_dict(outcome: LawOutcome) -> dict[str, Any]:
    v = outcome.verification
    return {
        "design": outcome.solve.space.describe(outcome.solve.w),
        "objective_m_per_s2": outcome.objective,
        "optimiser_objective_m_per_s2": outcome.solve.objective_g * GRAVITY,
        "constraints_ok": v.ok,
        "hybrid_constraints_ok": v.hybrid_ok,
        "hybrid_objective_m_per_s2": None if v.hybrid is None else objective_value(outcome.solve.problem, v.hybrid),  # type: ignore[arg-type]
        "solver": _solver_dict(outcome.solve),
    }


def _solve_law(problem: Problem, law: str, source: str, shifts: list[float], hybrid: bool) -> LawOutcome:
    space: DesignSpace = design_space(problem, law, source)
    solve = solve_design(prepare(problem, space), space, shifts)
    return LawOutcome(solve, verify(solve.problem, hybrid=hybrid))  # type: ignore[arg-type]


def worst_case(label: str, problem: Problem, count: int) -> WorstCase:
    """``problem`` (one design) simulated at ``count`` wave phases (default tolerances)."""
    shifts = scenario_shifts(problem, count)
    objective: list[float | None] = []
    oks: list[bool] = []
    phases: list[float | None] = []
    for shift in shifts:
        shifted = time_shifted(problem, shift)
        phases.append(shifted.sea.reference_phase)
        try:
            result = simulate(shifted, outputs="all")
        except SolverError:
            objective.append(None)
            oks.append(False)
            continue
        objective.append(objective_value(problem, result))
        oks.append(all_ok(check_constraints(problem, result, SMOOTH_TOLERANCES)))
    return WorstCase(label, shifts, phases, objective, oks)


def run_design_study(
    problem: Problem,
    *,
    source: str = "<problem>",
    hybrid: bool = True,
    progress: Callable[[str], None] | None = None,
) -> DesignStudy:
    """Optimise, verify and compare, as ``problem.optimize`` asks (module docstring).

    Raises
    ------
    ProblemError
        For inconsistent ``[optimize]`` settings, before anything runs.
    SolverError
        If IDAS fails inside an optimisation or on the baseline.
    """
    require_problem(problem, "optimize()")
    with watching():
        return _run_design_study(problem, source, hybrid, progress)


def _run_design_study(
    problem: Problem, source: str, hybrid: bool, progress: Callable[[str], None] | None
) -> DesignStudy:
    start = time.perf_counter()
    o = problem.optimize
    laws = list(o.damping_laws) if o.kind != "payout_schedule" else [problem.isolator.damping_law]
    for law in laws:
        space = design_space(problem, law, source)  # every setting checked before the first solve
        check_sensitivity_run(problem, space.size, source)
    check_run(tight(problem), "all", source)
    note = progress or (lambda _msg: None)
    shifts = scenario_shifts(problem, o.scenario_phases)
    outcomes = []
    for law in laws:
        note(f"optimising the {law} law over {len(shifts)} scenario(s)")
        outcomes.append(_solve_law(problem, law, source, shifts, hybrid))
    usable = [x for x in outcomes if x.solve.converged and x.verification.ok]
    best = min(usable or outcomes, key=lambda x: x.objective) if outcomes else None
    note("simulating the baseline")
    baseline = verify(problem, hybrid=hybrid)
    study = DesignStudy(problem, o.kind, outcomes, best, baseline)
    if o.scenario_phases > 1 and best is not None:
        note("optimising for the given phase alone")
        study.nominal = _solve_law(problem, best.solve.space.law, source, [0.0], hybrid)
        note(f"worst case over {o.verify_phases} phases")
        study.worst_cases = [
            worst_case("robust design", best.solve.problem, o.verify_phases),  # type: ignore[arg-type]
            worst_case("given-phase design", study.nominal.solve.problem, o.verify_phases),  # type: ignore[arg-type]
            worst_case("baseline", problem, o.verify_phases),
        ]
    study.wall_time_s = time.perf_counter() - start
    return study
