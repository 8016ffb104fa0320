"""Speed benchmark of the optimiser: IPOPT against scipy's SLSQP on the same sizing NLP, in one process.

For each damping law of ``problem.optimize.damping_laws`` (isolator sizing):

1. IPOPT as the tool runs it (:func:`isolator_opt.design.optimizer.solve_design`:
   continuation over ``optimize.smoothing_factors``), its wall time, iterations
   and simulations;
2. scipy ``minimize(method="SLSQP")`` on the *same* constraint functions and
   sensitivity Jacobians (:class:`isolator_opt.design.evaluator.LandingEvaluator`), at
   the final smoothing only (no continuation: a harder start for IPOPT's rival
   would be unfair the other way), from the same starting design;
3. both optima re-simulated by tight IDAS (the reported objective), and the
   ratio of wall times.

Returns plain data and prints nothing; :func:`format_optimize_benchmark`
makes the table the CLI prints.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from scipy.optimize import minimize

from ..config import Problem
from ..design.evaluator import LandingEvaluator, block_slices
from ..design.optimizer import solve_design
from ..design.space import design_space, prepare
from ..design.study import tight
from ..design.verification import SMOOTH_TOLERANCES, all_ok, check_constraints, objective_value
from ..solvers.simulate import simulate

SIZING_TARGET_S = 60.0
"""Issue 4: isolator sizing for one damping law in under a minute on this machine."""


def _slsqp(problem: Problem, law: str, max_iterations: int, scenario_seeds: list[int] | None = None) -> dict[str, Any]:
    space = design_space(problem, law)
    prepared = prepare(problem, space)
    if scenario_seeds is None:
        evaluator = LandingEvaluator(prepared, space, [0.0])
    else:
        from ..design.sea import scenario_problems

        evaluator = LandingEvaluator(prepared, space, scenarios=scenario_problems(prepared, scenario_seeds))
    w0 = space.initial.copy()
    evaluator.set_windows(w0)
    blocks = evaluator.blocks()
    n_w = space.size

    def constraints(x: np.ndarray) -> np.ndarray:
        y, _ = evaluator.evaluate(x[:n_w])
        sigma = x[n_w]
        parts = []
        for block, sl in block_slices(blocks):
            seg = y[sl]
            if block.is_objective:
                parts += [sigma - seg, sigma + seg]
            else:
                if np.isfinite(block.upper):
                    parts.append(block.upper - seg)
                if np.isfinite(block.lower):
                    parts.append(seg - block.lower)
        return np.concatenate(parts)

    def jacobian(x: np.ndarray) -> np.ndarray:
        _, jac = evaluator.evaluate(x[:n_w])
        rows = []
        for block, sl in block_slices(blocks):
            seg = jac[sl]
            ones = np.ones((block.size, 1))
            if block.is_objective:
                rows += [np.hstack([-seg, ones]), np.hstack([seg, ones])]
            else:
                if np.isfinite(block.upper):
                    rows.append(np.hstack([-seg, 0 * ones]))
                if np.isfinite(block.lower):
                    rows.append(np.hstack([seg, 0 * ones]))
        return np.vstack(rows)

    sigma0 = evaluator.peak(w0)
    bounds = list(zip(space.lower, space.upper, strict=True)) + [(0.0, evaluator.objective.upper_bound(prepared))]
    start = time.perf_counter()
    res = minimize(
        lambda x: x[n_w],
        np.append(w0, sigma0),
        jac=lambda x: np.append(np.zeros(n_w), 1.0),
        method="SLSQP",
        bounds=bounds,
        constraints=[{"type": "ineq", "fun": constraints, "jac": jacobian}],
        options={"maxiter": max_iterations, "ftol": 1e-8},
    )
    wall = time.perf_counter() - start
    design = space.problem(prepared, res.x[:n_w])
    verified = simulate(tight(design))
    return {
        "method": "scipy SLSQP (same functions and Jacobians, final smoothing only)",
        "success": bool(res.success),
        "status": str(res.message),
        "iterations": int(res.nit),
        "simulations": evaluator.runs,
        "wall_time_s": wall,
        "design": space.describe(res.x[:n_w]),
        "objective_m_per_s2": objective_value(problem, verified),
        "constraints_ok": all_ok(check_constraints(problem, verified, SMOOTH_TOLERANCES)),
    }


def run_optimize_benchmark(problem: Problem) -> dict[str, Any]:
    """Time isolator sizing by IPOPT and by scipy SLSQP for each law of ``problem.optimize.damping_laws``."""
    sizing = problem.replace(optimize={"kind": "size_isolator"})
    rows = []
    for law in sizing.optimize.damping_laws:
        space = design_space(sizing, law)
        prepared = prepare(sizing, space)
        start = time.perf_counter()
        solve = solve_design(prepared, space)
        wall = time.perf_counter() - start
        verified = simulate(tight(solve.problem))  # type: ignore[arg-type]
        ipopt = {
            "method": "IPOPT (the tool: continuation " + str(list(sizing.optimize.smoothing_factors)) + ")",
            "success": solve.converged,
            "status": solve.status,
            "iterations": solve.iterations,
            "simulations": sum(h.simulations for h in solve.history),
            "wall_time_s": wall,
            "design": space.describe(solve.w),
            "objective_m_per_s2": objective_value(sizing, verified),
            "constraints_ok": all_ok(check_constraints(sizing, verified, SMOOTH_TOLERANCES)),
            "within_target": wall < SIZING_TARGET_S,
        }
        scipy_row = _slsqp(sizing, law, max_iterations=sizing.optimize.max_iterations)
        rows.append(
            {
                "law": law,
                "ipopt": ipopt,
                "scipy": scipy_row,
                "time_ratio_scipy_over_ipopt": scipy_row["wall_time_s"] / wall,
            }
        )
    return {"target_s": SIZING_TARGET_S, "laws": rows}


def format_optimize_benchmark(report: dict[str, Any]) -> str:
    """The benchmark as a text table."""
    lines = [f"isolator sizing, target < {report['target_s']:.0f} s per law", ""]
    lines.append(f"{'law':10s} {'method':6s} {'time':>8s} {'iter':>5s} {'sims':>5s} {'peak m/s2':>10s}  status")
    for row in report["laws"]:
        for key, label in (("ipopt", "IPOPT"), ("scipy", "SLSQP")):
            r = row[key]
            peak = r["objective_m_per_s2"]
            lines.append(
                f"{row['law']:10s} {label:6s} {r['wall_time_s']:7.1f}s {r['iterations']:5d} {r['simulations']:5d} "
                f"{peak if peak is not None else float('nan'):10.4f}  {r['status']}"
                + ("" if r["constraints_ok"] else "  (constraints VIOLATED)")
            )
        lines.append(
            f"{'':10s} SLSQP / IPOPT time: {row['time_ratio_scipy_over_ipopt']:.2f}; IPOPT within target: "
            f"{'yes' if row['ipopt']['within_target'] else 'NO'}"
        )
    return "\n".join(lines)
