"""Designs for the sea (design/sea.py): the scenario approach's discard count, scenario-parallel runs,
the scenario exchange, an unreachable target, the largest workable Hs and its boundary.

The optimiser's own machinery (the trust region, the row exchange) is tested in
test_optimize.py; here what the sea adds: realisations as scenarios, the
held-out verdict, and that nothing is reported as accepted that is not.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from isolator_opt.config import load_problem
from isolator_opt.design.evaluator import LandingEvaluator
from isolator_opt.design.optimizer import solve_design
from isolator_opt.design.sea import discard_count, scenario_problems, sea_rule, solve_sea_design
from isolator_opt.design.space import design_space, prepare
from isolator_opt.errors import ProblemError
from isolator_opt.studies.operability import design_overrides
from isolator_opt.studies.sweep import process_pool

LINEAR = ["isolator.damping_law=linear", "isolator.stiffness=3.275e6", "isolator.damping=3.767e5"]


def _sizing(*extra: str):
    return load_problem("seastate", overrides=["optimize.kind=robust_sea", *LINEAR, *extra])


# ------------------------------------------------------------------ the discard count
def _tail(k: int, n: int, p: float) -> float:
    """P(Binomial(n, p) <= k), summed exactly (independent of scipy)."""
    return sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k + 1))


@pytest.mark.parametrize(("n", "d"), [(20, 2), (50, 2), (100, 2), (200, 3), (400, 5)])
def test_the_discard_count_is_the_largest_k_of_campi_and_garatti(n, d) -> None:
    k = discard_count(n, d, 0.1, 0.9)
    if k >= 0:
        assert _tail(k + d - 1, n, 0.1) <= 0.1 + 1e-12
    # one more discarded breaks the bound (or no k at all holds)
    assert _tail(k + 1 + d - 1, n, 0.1) > 0.1


def test_twenty_scenarios_allow_no_guarantee_at_ten_percent() -> None:
    # 2 variables, 20 scenarios: P(Bin(20, 0.1) <= 1) = 0.39 > 0.1, not even k = 0 gives 90 %
    assert discard_count(20, 2, 0.1, 0.9) == -1
    assert discard_count(100, 2, 0.1, 0.9) == 4
    assert discard_count(100, 2, 0.1, 0.99) < discard_count(100, 2, 0.1, 0.9)


# ------------------------------------------------------------------ the settings
def test_sea_designs_need_a_sea_with_realisations() -> None:
    problem = load_problem("paper", overrides=["optimize.kind=robust_sea"])
    with pytest.raises(ProblemError, match="sea with realisations"):
        design_space(problem, "linear", "x.toml")


def test_law_bounds_must_name_numbers_of_the_payout() -> None:
    problem = load_problem("hold_release", overrides=["optimize.kind=robust_sea"])
    bad = problem.replace(optimize={"law_bounds": (("trigger", 0.0, 1.0),)})
    with pytest.raises(ProblemError, match="law_bounds"):
        design_space(bad, "linear", "x.toml")
    with pytest.raises(ProblemError, match="law_bounds"):
        problem.replace(optimize={"law_bounds": (("hold_height", 2.0, 1.0),)})


# ------------------------------------------------------------------ scenario-parallel runs
def test_the_scenarios_runs_are_the_same_in_worker_processes() -> None:
    base_problem = _sizing()
    space = design_space(base_problem, "linear", "x")
    base = prepare(base_problem, space)
    scenarios = scenario_problems(base, [0, 1, 2])
    serial = LandingEvaluator(base, space, scenarios=scenarios)
    w = space.initial * 1.02
    serial.set_windows(space.initial)
    y0, j0 = serial.evaluate(w)
    with process_pool(2) as pool:
        parallel = LandingEvaluator(base, space, scenarios=scenarios, executor=pool)
        parallel.set_windows(space.initial)
        y1, j1 = parallel.evaluate(w)
    # the same function on the same numbers: bit for bit
    assert np.array_equal(y0, y1) and np.array_equal(j0, j1)
    assert serial.runs == parallel.runs == 2 * len(scenarios)


def test_a_parallel_solve_takes_the_same_iterates_as_a_serial_one(monkeypatch) -> None:
    from isolator_opt.design import optimizer

    # four linearised rounds, then (not stationary by then) two IPOPT rounds of three iterations on the
    # nonlinear problem: both kinds of iterate are compared
    monkeypatch.setattr(optimizer, "LINEAR_ROUNDS", 4)
    monkeypatch.setattr(optimizer, "MAX_EXCHANGE_ROUNDS", 2)
    problem = _sizing("optimize.smoothing_factors=[1.0]", "optimize.max_iterations=3")
    space = design_space(problem, "linear", "x")
    base = prepare(problem, space)
    scenarios = scenario_problems(base, [0, 1])
    serial = solve_design(base, space, scenarios=scenarios)
    with process_pool(2) as pool:
        parallel = solve_design(base, space, scenarios=scenarios, executor=pool)
    assert serial.history[0].status.startswith("Linear") and not serial.history[-1].status.startswith("Linear")
    assert np.array_equal(serial.w, parallel.w)
    assert [h.design for h in serial.history] == [h.design for h in parallel.history]
    assert [h.iterations for h in serial.history] == [h.iterations for h in parallel.history]


# ------------------------------------------------------------------ an unreachable target
@pytest.mark.slow
def test_a_target_no_isolator_reaches_is_reported_not_accepted(tmp_path, capsys) -> None:
    # Hs 3 m, Tp 8 s: half the landings touch down faster than 0.5 m/s, which no K or C changes (the winch
    # and the heave set it). The isolator-only design must end not converged, name the touchdown speed,
    # and exit non-zero.
    from isolator_opt.cli import main
    from isolator_opt.cli.common import EXIT_SOLVER_FAILED

    out = tmp_path / "o.json"
    code = main(
        [
            "optimize", "seastate", "--workers", "2", "--no-hybrid", "--json", str(out),
            "--set", "optimize.kind=robust_sea", "--set", "optimize.scenario_seeds=2", "--set", "sea.hs=3.0",
            "--set", "optimize.exchange_rounds=1", "--set", "optimize.verify_realisations=0",
            "--set", "optimize.smoothing_factors=[1.0]", "--set", "operability.max_landings=40",
            *[arg for pair in (("--set", s) for s in LINEAR) for arg in pair],
        ]
    )  # fmt: skip
    assert code == EXIT_SOLVER_FAILED
    result = json.loads(out.read_text())
    assert result["converged"] is False and result["constraints_ok"] is False
    law = result["laws"][0]
    assert "rejected" in law["reason"] and "touchdown_speed" in law["reason"]
    assert law["holdout"]["decision"] == "rejected"
    assert "NOT accepted" in capsys.readouterr().err


# ------------------------------------------------------------------ the exchange and the boundary (max_hs)
def _rule_on_fresh_landings(problem, hs: float, first: int):
    """The acceptance rule's verdict at ``hs`` computed here, landing by landing (not through judge_holdout)."""
    from isolator_opt.studies.acceptance import Evidence
    from isolator_opt.studies.seastate import seastate_cases
    from isolator_opt.studies.sweep import run_sweep

    rule = sea_rule(problem)
    evidence = Evidence()
    while want := rule.next_batch(evidence):
        problems, keys = seastate_cases(problem, hs, problem.sea.tp, want, first=first + evidence.n)
        evidence.add(problems, keys, run_sweep(problems, workers=2))
    return rule.verdict(evidence)


@pytest.fixture(scope="module")
def max_hs_design():
    problem = _sizing(
        "optimize.kind=max_hs", "optimize.scenario_seeds=2", "optimize.exchange_rounds=3", "optimize.exchange_add=2",
        "optimize.smoothing_factors=[1.0]",
    )  # fmt: skip
    lines: list[str] = []
    with process_pool(2) as pool:
        design = solve_sea_design(problem, "linear", executor=pool, progress=lines.append)
    design.progress_lines = lines  # type: ignore[attr-defined] - for the test of the progress below
    return design


@pytest.mark.slow
def test_a_sea_design_reports_each_round_as_it_goes(max_hs_design) -> None:
    lines = max_hs_design.progress_lines
    assert lines[0] == "linear: solve 1 on 2 realisations"
    # every solve announced is followed by a line for each of its rounds, with status, objective, design, radius
    solves = [i for i, line in enumerate(lines) if ": solve " in line]
    assert len(solves) == len(max_hs_design.rounds)
    for i in solves:
        assert lines[i + 1].startswith(("  linearised round 1:", "  IPOPT solve 1:")), lines[i : i + 2]
    rounds = [line for line in lines if line.startswith(("  linearised round", "  IPOPT solve"))]
    assert all(all(f in line for f in (" objective ", "stiffness ", " hs ", "radius")) for line in rounds)


@pytest.mark.slow
def test_the_exchange_adds_a_violated_held_out_realisation_and_the_next_solve_holds_it(max_hs_design) -> None:
    from types import SimpleNamespace

    from isolator_opt.solvers.simulate import simulate
    from isolator_opt.studies.acceptance import landing_breaks
    from isolator_opt.studies.seastate import seastate_cases

    first, second = max_hs_design.rounds[0], max_hs_design.rounds[1]
    assert first.holdout is not None and not first.holdout.accepted
    assert first.added, "the first design broke held-out landings: the worst must join the scenarios"
    assert set(first.added) <= set(second.scenario_seeds) and not set(first.added) & set(first.scenario_seeds)
    assert second.solve_converged
    # the second design, at its own Hs, landed on each added realisation: every criterion holds (simulated)
    space = max_hs_design.space
    design = space.problem(prepare(max_hs_design.problem, space), np.array(second.w))
    for seed in first.added:
        (case,), _ = seastate_cases(design, design.sea.hs, design.sea.tp, 1, first=seed)
        broke = landing_breaks(case, SimpleNamespace(ok=True, metrics=simulate(case).metrics))
        assert broke == (), f"added realisation {seed} still breaks {broke} after the next solve"


@pytest.mark.slow
def test_the_largest_hs_is_a_true_boundary(max_hs_design) -> None:
    assert max_hs_design.converged, max_hs_design.reason
    b = max_hs_design.boundary
    assert b["refused_above"] and b["accepted_at_hs_max"]
    hs = b["hs_max_m"]
    assert b["next_hs_m"] == pytest.approx(1.05 * hs)
    problem, first = max_hs_design.problem, max_hs_design.problem.optimize.holdout_first_seed
    # the rule, computed here from fresh simulations: accepted at the boundary, not 5 % above it
    assert _rule_on_fresh_landings(problem, hs, first).accepted
    assert not _rule_on_fresh_landings(problem, 1.05 * hs, first).accepted
    # and the optimiser's own Hs is not above what the held-out landings allow by more than its steps
    assert max_hs_design.problem.sea.hs == pytest.approx(hs)


def test_a_designed_landing_law_feeds_operability_design() -> None:
    # what optimize writes for a law designed for the sea, read back by operability --design
    from isolator_opt.design.sea import design_dict

    problem = load_problem("robust_sea")
    space = design_space(problem, "linear", "x")
    w = space.initial.copy()
    w[space.names.index("payout.release_velocity")] *= 0.8
    designed = space.problem(prepare(problem, space), w)
    written = json.loads(json.dumps(design_dict(space, w, designed)))
    assert written["payout_law"]["release_velocity"] == pytest.approx(0.8 * problem.payout.release_velocity)
    # operability starts from the problem the design was made on (its platform and run): the whole law
    # comes with the design, the kind included
    plain = load_problem("hold_release")
    read = plain.replace(**design_overrides(written))
    assert read.payout == designed.payout
    assert read.isolator.stiffness == pytest.approx(designed.isolator.stiffness)
