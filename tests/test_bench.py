"""Smoke tests of the speed benchmark (structure and agreement only: never timed)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from isolator_opt.bench import simulation as bench
from isolator_opt.config import Problem
from isolator_opt.physics.model import ALGEBRAIC_NAMES, STATE_NAMES, ModelStructure, build_model
from isolator_opt.solvers.simulate import simulate

# 15 s: both plungers land (about 11.5 s and 12 s in the paper case), so the
# landing peak and the landing times are part of the comparison
SHORT = Problem().replace(solver={"duration": 15.0})


@pytest.fixture(scope="module")
def report():
    return bench.run_benchmark(SHORT, repeats=1, scipy_methods=("LSODA",), include_jit=False)


@pytest.fixture(scope="module")
def idas_run():
    model = build_model(ModelStructure.from_problem(SHORT))
    result = simulate(SHORT)
    x = np.vstack([result.states[name] for name in STATE_NAMES])
    z = np.vstack([result.states[name] for name in ALGEBRAIC_NAMES])
    return model, result, x, z, model.parameter_vector(SHORT)


def test_report_structure(report):
    for key in ("problem", "build_s", "integrator_setup_s", "idas", "idas_jit", "scipy", "ratios", "fastest_scipy"):
        assert key in report
    assert report["problem"]["duration_s"] == 15.0
    for key in ("median_s", "min_s", "simulate_median_s", "steps"):
        assert report["idas"][key] > 0
    assert report["idas"]["min_s"] <= report["idas"]["median_s"]
    assert report["idas_jit"] is None
    assert set(report["scipy"]) == {"LSODA"}
    lsoda = report["scipy"]["LSODA"]
    for key in ("median_s", "nfev", "njev", "status", "peak_accel", "peak_accel_diff", "landing_time_diff_s"):
        assert key in lsoda
    assert lsoda["success"] and lsoda["status"] == 0
    assert report["fastest_scipy"] == "LSODA"
    assert report["ratios"]["scipy_over_idas"]["LSODA"] == pytest.approx(lsoda["median_s"] / report["idas"]["median_s"])
    assert report["ratios"]["scipy_over_idas_jit"] is None
    assert report["target"] == {"landing_under_s": 0.020, "speedup_at_least": 15}
    assert all(isinstance(flag, bool) for flag in report["met"].values())
    assert report["met"]["landing_under_s_jit"] is False


def test_scipy_agrees_with_idas(report):
    # Both integrate the same equations (the DAE with the contact forces
    # eliminated exactly) at rtol 1e-6 / atol 1e-8: measured 6e-6 m/s2 on a
    # 1.3 m/s2 peak, 1.5e-5 s on the landing times, 3e-7 on the final state.
    lsoda = report["scipy"]["LSODA"]
    assert lsoda["peak_accel_diff"] < 1e-3  # m/s2
    # landing times are interpolated between 2 ms samples of the contact force
    assert lsoda["landing_time_diff_s"] < 1e-3
    # states are O(1) m and m/s: 100 x rtol allows for the growth of the global error
    assert lsoda["final_state_max_diff"] < 1e-4


def test_format_mentions_every_solver(report):
    text = bench.format_benchmark(report)
    for name in ("IDAS", "LSODA", "target", "steps"):
        assert name in text
    assert not any(line.startswith("IDAS JIT") for line in text.splitlines())  # no JIT run, no JIT row


def test_contact_forces_solve_the_algebraic_equations(idas_run):
    model, _, x, _, p = idas_run
    t = np.zeros(x.shape[1])
    z = np.asarray(bench.contact_forces_function(model).map(t.size)(t, x, p))
    dae = model.dae
    alg = ca.Function("alg", [dae["t"], dae["x"], dae["z"], dae["p"]], [dae["alg"]]).map(t.size)
    # the elimination is exact: only round-off remains of the O(1) residual
    assert np.max(np.abs(np.asarray(alg(t, x, z, p)))) < 1e-12
    assert np.all(z > 0)


def test_outputs_from_states_reproduce_idas(idas_run):
    model, result, x, z, p = idas_run
    outputs = bench.outputs_from_states(model, result.t, x, p)
    # IDAS's own contact forces satisfy the algebraic equations only to its
    # tolerances (relative 6e-5 measured), which moves a_G by about 3e-5 m/s2
    assert np.max(np.abs(outputs["a_G"] - result.outputs["a_G"])) < 1e-3
    np.testing.assert_allclose(outputs["delta"], result.outputs["delta"], rtol=0, atol=1e-12)


def test_explicit_ode_jacobian_matches_finite_differences(idas_run):
    model, _, x, _, p = idas_run
    fun, jac = bench.scipy_callables(model, p)
    y = x[:, x.shape[1] // 2]
    assert fun(1.0, y).shape == (8,)
    analytic = jac(1.0, y)
    assert analytic.shape == (8, 8)
    h = 1e-9  # the in-contact platform gaps are ~1e-6 m (w_p) and enter as 1 / gap: steps well below them
    numeric = np.column_stack([(fun(1.0, y + h * e) - fun(1.0, y - h * e)) / (2 * h) for e in np.eye(8)])
    # central differences: truncation ~ (h / gap)^2, round-off ~ eps |f| / h; relative to each column's scale
    scale = np.maximum(np.abs(analytic).max(axis=0), 1.0)
    assert np.max(np.abs(numeric - analytic) / scale) < 1e-4


def test_jit_failure_is_a_note(monkeypatch):
    real = bench._integration._integrator

    class NoCompiler:
        """The cached integrator constructor, failing as a missing compiler would for jit=True."""

        __wrapped__ = staticmethod(real.__wrapped__)  # only reached for jit=False (a cache hit)

        def __call__(self, *args):
            if args[-1]:
                raise RuntimeError("compiler 'shell' failed\nmore detail")
            return real(*args)

        def cache_info(self):
            return real.cache_info()

    monkeypatch.setattr(bench._integration, "_integrator", NoCompiler())
    problem = Problem().replace(solver={"duration": 2.0, "jit": False})  # its own simulate() plain, the JIT run fails
    result = bench.run_benchmark(problem, repeats=1, scipy_methods=(), include_jit=True)
    assert result["idas_jit"] is None
    assert any("JIT skipped" in note and "compiler" in note for note in result["notes"])
    assert result["fastest_scipy"] is None
    assert "JIT skipped" in bench.format_benchmark(result)
    assert math.isfinite(result["idas"]["median_s"])


def test_failed_scipy_method_is_reported():
    problem = Problem().replace(solver={"duration": 2.0})
    result = bench.run_benchmark(problem, repeats=1, scipy_methods=("NoSuchMethod",), include_jit=False)
    entry = result["scipy"]["NoSuchMethod"]
    assert entry["success"] is False and entry["peak_accel_diff"] is None
    assert result["fastest_scipy"] is None and result["ratios"]["scipy_over_idas"] == {"NoSuchMethod": None}
    assert result["met"]["speedup_at_least"] is False
    text = bench.format_benchmark(result)
    assert "NoSuchMethod" in text and "FAILED" in text and "no scipy method succeeded" in text


def test_repeats_must_be_positive():
    with pytest.raises(ValueError, match="repeats"):
        bench.run_benchmark(SHORT, repeats=0)


def test_the_compensator_benchmark_runs_each_kind_on_its_problem_and_judges_the_ratio(monkeypatch):
    """The compensated landings against the uncompensated one (landings replaced by a stand-in: the
    plumbing, the ratios and the verdicts, not the times, are what a test can check)."""
    from types import SimpleNamespace

    import numpy as np

    from isolator_opt.bench import compensators

    seen = []
    seconds = {"none": 1.0, "passive": 4.0, "active": 1.2, "passive_active": 1.4}
    steps = {"none": 100, "passive": 500, "active": 90, "passive_active": 120}
    # platform force in plunger weights: none lands once per plunger; passive touches, leaves and lands again
    # on plunger 0 and starts on the platform with plunger 1 (a closure at the first sample counts)
    forces = {
        "none": [[0, 0, 0.6, 1.0], [0, 0, 0.2, 1.0]],
        "passive": [[0, 0.6, 0, 1.0], [0.6, 0.6, 0.6, 1.0]],
        "active": [[0, 0, 0, 1.0], [0, 0, 0, 1.0]],
        "passive_active": [[0, 0.4, 0, 1.0], [0, 0, 0, 0]],  # below half the weight (CONTACT_FRACTION): no contact
    }
    clock = [0.0]

    def timed_simulate(problem):
        # each landing takes its kind's seconds on a clock of the test's own
        kind = problem.compensator.kind
        seen.append(kind)
        clock[0] += seconds[kind]
        force = np.array(forces[kind]) * np.array(problem.plunger_weights)[:, None]
        return SimpleNamespace(solver={"steps": steps[kind]}, outputs={"platform_force": force})

    def fake_counter():
        return clock[0]

    monkeypatch.setattr(compensators, "simulate", timed_simulate)
    monkeypatch.setattr(compensators, "perf_counter", fake_counter)
    report = compensators.run_compensator_benchmark(repeats=3, problems=("paper",))
    # a warm-up and 3 timed runs each
    assert seen == ["none"] * 4 + ["passive"] * 4 + ["active"] * 4 + ["passive_active"] * 4
    rows = {r["compensator"]: r for r in report["rows"]}
    assert rows["passive"]["ratio"] == pytest.approx(4.0) and rows["passive"]["met"] is False
    assert rows["active"]["ratio"] == pytest.approx(1.2) and rows["active"]["met"] is True
    assert rows["passive_active"]["ratio"] == pytest.approx(1.4) and rows["passive_active"]["met"] is True
    assert rows["none"]["met"] is None and rows["passive"]["steps"] == 500
    assert [rows[k]["closures"] for k in ("none", "passive", "active", "passive_active")] == [2, 3, 2, 1]
    text = compensators.format_compensator_benchmark(report)
    assert "at most 1.5x NOT met" in text and "at most 1.5x met" in text
