"""Check a design against the optimiser's constraints on an independent re-simulation.

The optimiser's own numbers come from a sampled, smoothed model; a design is
only reported through a re-simulation: the IDAS simulator at tight
tolerances with its refinement windows (:func:`isolator_opt.solvers.simulate.simulate`)
and the hybrid rigid-contact method of the paper
(:func:`isolator_opt.solvers.hybrid.simulate_hybrid`). :func:`check_constraints`
reads every check of the catalogue's limits (:mod:`isolator_opt.design.catalogue`)
off a :class:`~isolator_opt.solvers.results.LandingResult`. Nothing here prints or plots.
"""

from __future__ import annotations

from ..config import Problem
from ..solvers.results import LandingResult
from .catalogue import ConstraintCheck, Tolerances, checks_of, objective_for

__all__ = [
    "HYBRID_TOLERANCES",
    "SMOOTH_TOLERANCES",
    "ConstraintCheck",
    "Tolerances",
    "all_ok",
    "check_constraints",
    "objective_value",
]

SMOOTH_TOLERANCES = Tolerances(accel=1e-3, stroke=1e-4, speed=1e-3)
HYBRID_TOLERANCES = Tolerances(accel=0.02, stroke=2e-3, speed=0.05)


def objective_value(problem: Problem, result: LandingResult) -> float | None:
    """The minimised quantity on ``result`` (SI, the objective's unit; the default: peak |a_G|, m/s2)."""
    return objective_for(problem).value(problem, result)


def check_constraints(problem: Problem, result: LandingResult, tolerances: Tolerances) -> list[ConstraintCheck]:
    """Every constraint of ``problem.optimize`` evaluated on ``result`` (a re-simulation of the design)."""
    return checks_of(problem, result, tolerances)


def all_ok(checks: list[ConstraintCheck]) -> bool:
    """Whether every check holds."""
    return all(c.ok for c in checks)
