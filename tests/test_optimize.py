"""The optimiser: its derivatives, its optimum against a brute-force grid, its reporting.

Tolerances, with their reasons:

- sensitivities against central finite differences of the same IDAS model:
  3 % of the largest derivative at every sample, 1.5 % at 99 % of them (both
  runs are at reltol 1e-8, the finite differences from plain runs whose error
  test leaves out the sensitivities: measured up to 1 % on slowly varying
  derivatives; the step sequences differ
  most on the touchdown spikes, a fraction of a millisecond long: measured
  up to 2 % there) (both are integrated at reltol 1e-8 with
  different step sequences; a touchdown spike's samples differ by ~1e-3 of
  their size between the two runs);
- the sampled peak's derivative against finite differences of plain IDAS
  re-simulations: 1 % (both at reltol 1e-8);
- the optimum against the grid: no grid point that satisfies the constraints
  may beat it by more than 0.5 % (the verification's own accuracy).
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from isolator_opt.cli import main
from isolator_opt.config.problem_files import load_problem
from isolator_opt.design.evaluator import LandingEvaluator
from isolator_opt.design.space import design_space, prepare
from isolator_opt.design.study import run_design_study, tight, verify
from isolator_opt.design.verification import SMOOTH_TOLERANCES, all_ok, check_constraints, objective_value
from isolator_opt.errors import ProblemError
from isolator_opt.physics.model import ModelStructure, build_model
from isolator_opt.solvers.casadi_tools import idas_integrator, idas_options, output_grid
from isolator_opt.solvers.sensitivity import Directions, simulate_sensitivities
from isolator_opt.solvers.simulate import simulate

from .conftest import ROOT

PROBLEMS = ROOT / "problems"


def _plain_outputs(model, p, duration, interval=5e-3):
    """The outputs of a plain IDAS run (no sensitivities) on the grid, t = 0 included.

    At reltol 1e-10: 100x tighter than the sensitivities checked against them, since
    a difference quotient divides the runs' error by the step (at 1e-8 it was 30 % off
    at a touchdown, the sensitivities 0.07 %, measured against 1e-10 runs).
    """
    grid = output_grid(duration, interval)
    opts = idas_options(1e-10, 1e-12, 100000, False, device_states=model.structure.device_states)
    integrator = idas_integrator("fd", model.dae, grid, opts)
    x0, z0 = model.initial_state(p)
    run = integrator(x0=x0, z0=z0, p=p)
    xs = ca.horzcat(x0, run["xf"])
    zs = ca.horzcat(z0, run["zf"])
    values = model.outputs.map(grid.size)(ca.DM(grid).T, xs, zs, ca.repmat(ca.DM(p), 1, grid.size))
    return {name: np.array(v) for name, v in zip(model.outputs.name_out(), values, strict=True)}


def _fd_check(problem, names, scales, keys, duration=30.0):
    structure = ModelStructure.from_problem(problem)
    model = build_model(structure)
    p0 = model.parameter_vector(problem)
    directions = Directions(names, scales)
    kw = {"duration": duration, "interval": 5e-3, "reltol": 1e-8, "abstol": 1e-10}
    run = simulate_sensitivities(structure, p0, directions, outputs=tuple(keys), **kw)
    h = 1e-4
    for j, name in enumerate(names):
        step = np.zeros_like(p0)
        step[model.index(name)] = scales[j] * h
        up = _plain_outputs(model, p0 + step, duration)
        down = _plain_outputs(model, p0 - step, duration)
        for key in keys:
            fd = (up[key] - down[key]) / (2 * h)
            scale = np.abs(fd).max()
            assert scale > 0, (name, key)
            err = np.abs(fd - run.jacobians[key][..., j]) / scale
            # measured: at most 0.56 % (a touchdown sample), 0.06 % at the 99th percentile
            assert err.max() < 0.01, (name, key, err.max())
            assert np.percentile(err, 99) < 0.003, (name, key, np.percentile(err, 99))


@pytest.mark.parametrize("law", ["linear", "quadratic"])
def test_isolator_sensitivities_match_finite_differences(paper, law):
    problem = paper.replace(isolator={"damping_law": law})
    _fd_check(problem, ("K", "C"), (1e6, 1e6), ("a_G", "delta", "platform_force"))


def test_payout_sensitivities_match_finite_differences(paper):
    o = paper.replace(
        optimize={"kind": "payout_schedule", "heave_feedback": True, "landing_horizon": 25.0}, solver={"duration": 30.0}
    )
    space = design_space(o, "quadratic")
    problem = prepare(o, space).replace(payout={"heave_feedback_gain": -0.2})
    # three parameters at once: casadi issue 4383 gave wrong joint Jacobians from 3 up
    names = ("payout_v1", "payout_v3", "payout_gain")
    _fd_check(problem, names, (0.2, 0.2, 1.0), ("a_G", "delta", "release_velocity"))


def test_peak_gradient_matches_resimulation(paper):
    """d(sampled peak |a_G| from touchdown)/d(K, C): the optimiser's surrogate against re-simulations.

    The surrogate is the largest |a_G| sample of the minimised window; its
    derivative is compared with central differences of the same quantity from
    plain IDAS re-simulations (no sensitivities). At the paper's design the
    peak sits on the rope's slack corner (a kink of a_G(t)), where the sampled
    peak's derivative differs from that of the refined peak (measured -0.73
    against -0.026 m/s2 per unit K/K0): the README says so.
    """
    problem = paper.replace(optimize={"damping_laws": ("quadratic",)})
    space = design_space(problem, "quadratic")
    prepared = prepare(problem, space)
    evaluator = LandingEvaluator(prepared, space, [0.0])
    w = space.initial.copy()
    evaluator.set_windows(w)
    y, jac = evaluator.evaluate(w)
    objective_rows = evaluator.scenarios[0].blocks[0].rows
    assert evaluator.scenarios[0].blocks[0].is_objective
    n = objective_rows.size
    k = int(np.argmax(np.abs(y[:n])))
    surrogate_grad = np.sign(y[k]) * jac[k] * 9.80665  # m/s2 per unit w
    model = build_model(ModelStructure.from_problem(prepared))
    p0 = model.parameter_vector(prepared)
    h = 1e-3
    for j, name in enumerate(space.names):
        values = []
        for sign in (1, -1):
            p = p0.copy()
            p[model.index(name)] *= 1 + sign * h
            a = _plain_outputs(model, p, prepared.solver.duration)["a_G"].ravel()
            values.append(np.max(np.abs(a[objective_rows])))
        fd = (values[0] - values[1]) / (2 * h)
        assert surrogate_grad[j] == pytest.approx(fd, rel=0.01, abs=1e-4), (space.labels[j], surrogate_grad[j], fd)


@pytest.fixture(scope="module")
def sizing_linear():
    """The linear law (the quicker of the two: about 20 s; the quadratic one takes about 60 s)."""
    problem = load_problem(PROBLEMS / "size_isolator.toml", ['optimize.damping_laws=["linear"]'])
    return problem, run_design_study(problem, hybrid=True)


def test_row_selection_keeps_peaks_and_near_limit_samples():
    from isolator_opt.design.catalogue import LIMITS, OBJECTIVES
    from isolator_opt.design.evaluator import NEIGHBOURS, Block, select_rows, violated_rows

    n = 30
    a = np.zeros(n)
    a[10], a[20] = 0.5, -0.4  # two peaks above half the largest
    a[25] = 0.1  # one below
    stroke = np.full(n, 0.3)
    stroke[15] = 0.8  # within 0.2 of the 0.9 limit
    stroke_limit = next(limit for limit in LIMITS if limit.name == "stroke")
    rows = np.arange(n)
    blocks = [
        Block("objective", 0, rows, -np.inf, np.inf, "a_G", 0, 9.80665, OBJECTIVES["peak_accel"]),
        Block("stroke_B", 0, rows, -np.inf, 0.9, "delta", 0, 1.0, stroke_limit),
    ]
    y = np.concatenate([a, stroke])
    active = select_rows(blocks, y, np.zeros(y.size, dtype=bool), None)
    assert active[10] and active[20] and not active[25]
    assert active[10 + NEIGHBOURS] and not active[10 + NEIGHBOURS + 1]
    assert active[n + 15] and not active[n + 5]
    bad = violated_rows(blocks, y, sigma=0.45, tol=1e-6)
    assert bad[10] and not bad[20] and not bad[n:].any()


def test_sizing_beats_the_paper_design_and_holds_every_constraint(sizing_linear):
    problem, study = sizing_linear
    assert study.converged
    assert study.constraints_ok and study.best.verification.hybrid_ok
    data = study.to_json_dict()
    assert data["objective_m_per_s2"] < 0.9 * data["baseline_objective_m_per_s2"]
    for key in ("design", "metrics", "baseline_metrics", "constraints_ok", "solver"):
        assert key in data
    assert data["solver"]["smoothing_sequence"] == [4.0, 1.0]
    assert data["design"]["damping_law"] == "linear"
    # the optimiser's sampled objective and the verification agree (sampling, smoothing)
    law = data["laws"][0]
    assert law["optimiser_objective_m_per_s2"] == pytest.approx(law["objective_m_per_s2"], rel=0.03)
    # the isolator alone is sized by linearised rounds (one sensitivity run each), not IPOPT's exchange rounds,
    # and ends at a stationary point or IPOPT's acceptable level of one
    statuses = [h["status"] for h in data["solver"]["history"]]
    assert all(s.startswith(("Linear_Step", "Linearised_")) for s in statuses), statuses
    assert statuses[-1] in ("Linearised_Stationary", "Linearised_Acceptable")
    json.dumps(data)


@pytest.mark.slow
def test_sizing_optimum_no_worse_than_a_brute_force_grid(sizing_linear):
    problem, study = sizing_linear
    best = study.best.objective
    K_opt = study.best.solve.space.values(study.best.solve.w)["K"]
    feasible = []
    for K in np.linspace(0.9 * K_opt, 2.0 * K_opt, 4):
        for C in np.geomspace(1e5, 2e7, 6):
            trial = problem.replace(isolator={"stiffness": K, "damping": C, "damping_law": "linear"})
            result = simulate(tight(trial))
            if all_ok(check_constraints(problem, result, SMOOTH_TOLERANCES)):
                feasible.append(objective_value(problem, result))
    assert feasible, "the grid should contain feasible designs"
    assert best <= min(feasible) * 1.005, (best, min(feasible))


def test_verification_flags_a_violated_stroke(paper):
    soft = paper.replace(isolator={"stiffness": 1.5e6})  # 1.86 MN per isolator sinks 1.24 m: into the end stop
    v = verify(soft, hybrid=False)
    names = {c.name: c.ok for c in v.checks}
    assert not names["stroke B"] and not v.ok


def test_cli_reports_non_convergence_and_exits_nonzero(tmp_path):
    out = tmp_path / "r.json"
    code = main(
        [
            "optimize",
            str(PROBLEMS / "size_isolator.toml"),
            "--set",
            'optimize.damping_laws=["quadratic"]',
            "--set",
            "optimize.max_iterations=1",
            "--set",
            "optimize.smoothing_factors=[1.0]",
            "--no-hybrid",
            "--json",
            str(out),
        ]
    )
    assert code == 3
    data = json.loads(out.read_text())
    assert data["converged"] is False
    # the linearised rounds stop after one round, before they are stationary
    assert "Maximum_Iterations_Exceeded" in data["solver"]["status"]
    assert not any(h["success"] for h in data["solver"]["history"])


def test_bad_optimize_input_is_rejected_before_running(tmp_path, capsys):
    code = main(
        ["optimize", str(PROBLEMS / "size_isolator.toml"), "--set", "optimize.stiffness_min=1e9", "--no-hybrid"]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert "optimize.stiffness_min" in err and "stiffness_max" in err
    with pytest.raises(ProblemError, match="damping_laws"):
        load_problem(PROBLEMS / "size_isolator.toml", ['optimize.damping_laws=["cubic"]'])


def test_extends_cycle_and_missing_base(tmp_path):
    a = tmp_path / "a.toml"
    b = tmp_path / "b.toml"
    a.write_text('extends = "b.toml"\n')
    b.write_text('extends = "a.toml"\n')
    with pytest.raises(ProblemError, match="cycle"):
        load_problem(a)
    c = tmp_path / "c.toml"
    c.write_text('extends = "nowhere.toml"\n')
    with pytest.raises(ProblemError, match="nowhere.toml"):
        load_problem(c)


def test_shipped_optimize_problems_load():
    for name in ("size_isolator", "payout_schedule", "codesign", "robust_phase", "codesign_ahc", "codesign_phc"):
        problem = load_problem(PROBLEMS / f"{name}.toml")
        for law in problem.optimize.damping_laws:
            space = design_space(problem, law)
            assert np.all(space.lower <= space.initial) and np.all(space.initial <= space.upper)
    robust = load_problem(PROBLEMS / "robust_phase.toml")
    assert robust.optimize.scenario_phases == 6 and robust.optimize.heave_feedback
    # the co-designs at sea move the compensator's own numbers, which are the model's parameters
    assert design_space(load_problem(PROBLEMS / "codesign_ahc.toml"), "linear").names[-1] == "ahc_gain"
    phc = design_space(load_problem(PROBLEMS / "codesign_phc.toml"), "linear")
    assert phc.names[-3:] == ("phc_gas_volume", "phc_precharge", "phc_orifice")


def test_trust_region_accepts_only_better_designs():
    from isolator_opt.design.optimizer import _Point

    w = np.zeros(2)
    feasible_low, feasible_high = _Point(w, 0.12, 0.0), _Point(w, 0.13, 0.0)
    broken_low, broken_more = _Point(w, 0.05, 0.2), _Point(w, 0.04, 0.3)
    assert feasible_low.better_than(feasible_high) and not feasible_high.better_than(feasible_low)
    # a design that breaks a limit never replaces one that holds them all, however low its peak
    assert not broken_low.better_than(feasible_high) and feasible_high.better_than(broken_low)
    # between two that break limits, the smaller violation wins (the way to feasibility)
    assert broken_low.better_than(broken_more) and not broken_more.better_than(broken_low)
    assert not feasible_low.better_than(feasible_low)  # no progress, no acceptance
    assert not _Point(w, float("nan"), 0.0).better_than(broken_low)  # IDAS failed there
    assert not _Point(w, 0.1, float("inf")).better_than(broken_more)


@pytest.mark.slow
def test_codesign_converges_and_beats_the_constant_release():
    """K, C and the payout schedule together (about 25 s): the trust-region rounds converge."""
    problem = load_problem(PROBLEMS / "codesign.toml")
    study = run_design_study(problem, hybrid=False)
    assert study.converged, study.best.solve.status
    assert study.constraints_ok
    data = study.to_json_dict()
    assert data["objective_m_per_s2"] < 0.85 * data["baseline_objective_m_per_s2"]
    history = data["solver"]["history"]
    # every accepted round after the first lowered the peak or restored the limits; a rejected one halved the radius
    for before, after in zip(history, history[1:]):
        if not before["accepted"] and after["smoothing_factor"] == before["smoothing_factor"]:
            assert after["trust_radius"] == pytest.approx(0.5 * before["trust_radius"])


def test_the_laws_solved_in_worker_processes_are_those_solved_here() -> None:
    """A sizing of two laws solves each in a process of its own: the same designs and objectives, bit for bit.

    Three linearised rounds per law at the problem's own smoothing keep it short; the iterates do not depend
    on where they are computed.
    """
    problem = load_problem(
        PROBLEMS / "size_isolator.toml", ["optimize.max_iterations=3", "optimize.smoothing_factors=[1.0]"]
    )
    here = run_design_study(problem, hybrid=False, workers=1).to_json_dict()
    there = run_design_study(problem, hybrid=False).to_json_dict()
    for a, b in zip(here["laws"], there["laws"], strict=True):
        assert a["design"] == b["design"]
        assert a["objective_m_per_s2"] == b["objective_m_per_s2"]
        assert a["solver"]["status"] == b["solver"]["status"]


@pytest.mark.parametrize("heals", [True, False])
def test_the_phase_exchange_adds_the_broken_phases_and_ends_holding_them_or_says_not(monkeypatch, heals) -> None:
    """``_phase_exchange``'s bookkeeping, with the solve and the 36-phase sweep replaced by stand-ins.

    Solve 1 breaks two verification phases; the worst ``exchange_add`` of them join the scenarios of solve 2.
    If solve 2 holds every phase the design is converged; if it still breaks one after ``exchange_rounds``
    solves, it is not, and the status says at how many phases.
    """
    from isolator_opt.design import study as study_module
    from isolator_opt.design.study import WorstCase, _phase_exchange

    problem = load_problem(
        PROBLEMS / "robust_phase.toml",
        ["optimize.exchange_rounds=2", "optimize.exchange_add=1", "optimize.verify_phases=4"],
    )
    calls: list[list[float]] = []

    def solve(base, space, shifts, start=None):
        calls.append(list(shifts))
        return SimpleNamespace(w=start, problem=base, converged=True, status="Solve_Succeeded")

    def sweep(label, design, count):
        shifts = [0.0, 2.5, 5.0, 7.5]
        if len(calls) == 1:  # the first design breaks phases 2.5 s (peak 2.0) and 7.5 s (peak 3.0)
            return WorstCase(label, shifts, [None] * 4, [1.0, 2.0, 1.0, 3.0], [True, False, True, False])
        ok = [True] * 4 if heals else [True, False, True, True]
        return WorstCase(label, shifts, [None] * 4, [1.0] * 4, ok)

    monkeypatch.setattr(study_module, "solve_design", solve)
    monkeypatch.setattr(study_module, "worst_case", sweep)
    monkeypatch.setattr(study_module, "verify", lambda p, hybrid: SimpleNamespace(ok=True))
    outcome, rounds = _phase_exchange(problem, "quadratic", "<test>", [0.0], False, lambda _m: None)
    assert calls == [[0.0], [0.0, 7.5]]  # the worst broken phase (the higher peak) joined the scenarios
    assert rounds[0].added_shifts == [7.5] and sorted(rounds[0].broken_shifts) == [2.5, 7.5]
    if heals:
        assert outcome.solve.converged and rounds[-1].broken_shifts == []
    else:
        assert not outcome.solve.converged
        assert "limits still broken at 1 of 4 phases after 2 solves" in outcome.solve.status
