"""Tests of the rope calibration (IPOPT) and of the sensitivity table."""

from __future__ import annotations

import json
import math

import pytest

from isolator_opt.paper import calibration
from isolator_opt.paper.assumptions import format_sensitivity, sensitivity_table
from isolator_opt.paper.calibration import (
    CALIBRATION_VARIANTS,
    DEFAULT_BOUNDS,
    PLAUSIBLE_TOLERANCE,
    calibrate_rope,
    format_calibration,
)
from isolator_opt.paper.closed_form import SuspendedSystem, exact_max_release_velocity, paper_max_release_velocity
from isolator_opt.paper.release_velocity import release_velocity_report

SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _rope(problem, falls, modulus, zeta):
    stiffness = falls * modulus * problem.rope.metallic_area / problem.rope.initial_length
    damping = 2.0 * zeta * math.sqrt(stiffness * problem.total_mass)
    return problem.replace(rope={"falls": falls, "youngs_modulus": modulus, "damping": damping})


def _velocity(problem, variant, amplitude=0.3, frequency=0.1):
    """The variant's maximum release velocity of ``problem``'s rope, m/min, straight from the closed form."""
    system = SuspendedSystem(problem.total_mass, problem.rope_stiffness_initial, problem.rope.damping)
    kw = {"amplitude": amplitude, "frequency": frequency}
    if variant in ("corrected", "printed"):
        return 60.0 * paper_max_release_velocity(system, beta_variant=variant, **kw)
    return 60.0 * exact_max_release_velocity(system, duration=60.0, two_sided=(variant == "exact"), **kw)


# --------------------------------------------------------------------------- synthetic targets
@pytest.mark.parametrize("variant", CALIBRATION_VARIANTS)
def test_recovers_a_rope_it_generated(paper, variant):
    """Target from a rope inside the bounds, that rope as the nominal: the closest rope is that rope."""
    truth = (20, 95e9, 0.015)
    problem = _rope(paper, *truth)
    target = _velocity(problem, variant)
    result = calibrate_rope(problem, target_m_per_min=target, variant=variant)
    best = result.best
    assert best.status in SUCCESS and best.success
    # the achieved velocity is recomputed by the closed form: 1e-6 relative is the requirement
    # (measured ~1e-14)
    assert abs(best.mismatch) <= 1e-6
    assert best.achieved_m_per_min == pytest.approx(target, rel=1e-6)
    # and the parameters themselves: the equality-constrained stage puts them at the nominal
    assert best.falls == 20 and best.integer_falls
    assert best.youngs_modulus == pytest.approx(truth[1], rel=1e-6)
    assert best.damping_ratio == pytest.approx(truth[2], rel=1e-6)
    assert result.plausible and result.unbounded_falls is None
    if variant.startswith("exact"):
        assert abs(best.verification) <= 1e-6


@pytest.mark.parametrize("variant", ["corrected", "exact"])
def test_reaches_a_target_from_another_rope(paper, variant):
    """Nominal = the paper's rope (12 falls, outside the bounds), target from another rope: hit it within bounds."""
    target = _velocity(_rope(paper, 30, 90e9, 0.01), variant)
    result = calibrate_rope(paper, target_m_per_min=target, variant=variant)
    best = result.best
    assert best.success and abs(best.mismatch) <= 1e-6
    for name, value in (("falls", best.falls), ("youngs_modulus", best.youngs_modulus)):
        lo, hi = DEFAULT_BOUNDS[name]
        assert lo <= value <= hi
    # the achieved value really is the velocity of the reported rope
    refit = _rope(paper, int(best.falls), best.youngs_modulus, best.damping_ratio)
    assert _velocity(refit, variant) == pytest.approx(target, rel=1e-6)
    assert result.plausible


def test_fixed_falls_and_modulus_identify_the_damping(paper):
    """With n_r and E_r fixed by their bounds only zeta is free: the fit must find the generating zeta."""
    zeta = 0.031
    target = _velocity(_rope(paper, 25, 100e9, zeta), "corrected")
    result = calibrate_rope(
        paper,
        target_m_per_min=target,
        variant="corrected",
        bounds={"falls": (25, 25), "youngs_modulus": (100e9, 100e9)},
    )
    assert result.best.success
    assert result.best.damping_ratio == pytest.approx(zeta, rel=1e-6)
    assert result.best.falls == 25 and result.best.youngs_modulus == 100e9


def test_failed_solve_is_reported_as_failed(paper, monkeypatch):
    monkeypatch.setitem(calibration._IPOPT_OPTIONS, "ipopt.max_iter", 1)
    result = calibrate_rope(paper, variant="corrected", unbounded_falls=False)
    assert result.best.status == "Maximum_Iterations_Exceeded"
    assert not result.best.success and not result.plausible
    assert "FAILED" in result.conclusion


def test_rejects_bad_arguments(paper):
    with pytest.raises(ValueError, match="variant"):
        calibrate_rope(paper, variant="paper")
    with pytest.raises(ValueError, match="unknown bound"):
        calibrate_rope(paper, bounds={"diameter": (1, 2)})
    with pytest.raises(ValueError, match="lower <= upper"):
        calibrate_rope(paper, bounds={"falls": (20, 10)})


# --------------------------------------------------------------------------- the paper's 9.17 m/min
@pytest.fixture(scope="module")
def paper_results(paper):
    return {v: calibrate_rope(paper, variant=v) for v in CALIBRATION_VARIANTS}


def _within(fit, bounds, tol=1e-9):
    for name, value in (
        ("falls", fit.falls),
        ("youngs_modulus", fit.youngs_modulus),
        ("damping_ratio", fit.damping_ratio),
    ):
        lo, hi = bounds[name]
        if not lo - tol * abs(lo) <= value <= hi + tol * abs(hi):
            return False
    return True


@pytest.mark.parametrize("variant", CALIBRATION_VARIANTS)
def test_paper_target_conclusion_is_consistent(paper_results, variant):
    result = paper_results[variant]
    best = result.best
    assert best.status in SUCCESS  # no failed solve hides behind a conclusion
    # every fit made within the plausible bounds stays inside them (no bound relaxation)
    for fit in (result.relaxed, *result.integer_candidates):
        assert _within(fit, DEFAULT_BOUNDS, tol=0.0)
    hit = best.mismatch is not None and abs(best.mismatch) <= PLAUSIBLE_TOLERANCE
    assert result.plausible == (best.success and hit and _within(best, DEFAULT_BOUNDS))
    assert result.conclusion.startswith("plausible" if result.plausible else "NOT reproduced")
    # the nominal rope's velocity is the report's (the same closed form)
    assert result.nominal.status == "nominal"
    if result.plausible:
        assert result.unbounded_falls is None
        return
    # not plausible: the best plausible fit is off by its mismatch, at a bound, and the unbounded fit shows
    # how far outside the falls must go to reach 9.17
    assert best.active_bounds
    free = result.unbounded_falls
    assert free is not None and not free.plausible and "NOT plausible" in free.label
    assert free.best.success and abs(free.best.mismatch) <= 1e-6
    assert free.best.falls > DEFAULT_BOUNDS["falls"][1]


def test_paper_target_findings(paper_results):
    """What the calibration finds (README): only the printed beta reaches 9.17 m/min with a rope in the
    plausible bounds; the corrected and the exact readings need 80-100 falls of a 15 mm rope."""
    assert paper_results["printed"].plausible
    for variant in ("corrected", "exact", "exact-one-sided"):
        result = paper_results[variant]
        assert not result.plausible
        assert 80 <= result.unbounded_falls.best.falls <= 100
        # the best plausible rope is still about twice too fast
        assert result.best.achieved_m_per_min > 1.5 * 9.17


def test_to_dict_and_format(paper_results):
    for result in paper_results.values():
        json.dumps(result.to_dict(), allow_nan=False)
    text = format_calibration(list(paper_results.values()))
    assert text.count("(fit)") == 4 + sum(r.unbounded_falls is not None for r in paper_results.values())
    assert "NOT plausible" in text


# --------------------------------------------------------------------------- sensitivity
@pytest.fixture(scope="module")
def quick_rows(paper):
    return sensitivity_table(paper, quick=True)


def test_sensitivity_quick_rows(quick_rows):
    assert {r["parameter"] for r in quick_rows} == {"rope falls n_r", "end-stop stiffness"}
    assert len(quick_rows) == 2 * 12  # 8 Fig. 5 peaks + 4 release velocities per parameter
    for r in quick_rows:
        for key in ("low", "nominal", "high", "value_low", "value_nominal", "value_high"):
            assert r[key] is not None and math.isfinite(r[key]), (r["parameter"], r["metric"], key)
        assert r["low"] < r["nominal"] < r["high"]
    # the release velocity does not see the end stops, and falls with a stiffer rope (more falls)
    for r in quick_rows:
        if r["metric"].startswith("release velocity"):
            if r["parameter"] == "end-stop stiffness":
                assert r["value_low"] == r["value_nominal"] == r["value_high"]
            else:
                assert r["value_low"] > r["value_nominal"] > r["value_high"]
    json.dumps(quick_rows, allow_nan=False)
    text = format_sensitivity(quick_rows)
    assert text.startswith("| parameter |") and "unchanged by end-stop stiffness" in text


def test_sensitivity_nominal_is_a_direct_simulate(paper, quick_rows):
    from isolator_opt.solvers.simulate import simulate

    nominal = {r["metric"]: r["value_nominal"] for r in quick_rows}
    for stiffness, law in ((2e6, "linear"), (2e5, "quadratic")):
        metrics = simulate(paper.replace(isolator={"stiffness": stiffness, "damping_law": law})).metrics
        tag = f"K {stiffness:.0e} {law}"
        # the same deterministic computation: equal
        assert nominal[f"{tag}: peak_accel (m/s2)"] == metrics.peak_accel
        assert nominal[f"{tag}: peak_accel_landing (m/s2)"] == metrics.peak_accel_landing
    rv = release_velocity_report(paper, frequency=0.1, amplitude=0.3)
    assert nominal["release velocity Eq. 30 printed (m/min)"] == rv["paper_printed"]["m_per_min"]
    assert nominal["release velocity exact two-sided (m/min)"] == rv["exact_two_sided"]["m_per_min"]
