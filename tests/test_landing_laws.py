"""Landing laws that read the sea: hold and release at a trigger (physics/inputs/hold_release.py, triggers.py).

Each trigger is checked against its closed form on a sinusoid, the forecast
for causality (what comes after its instant cannot move it), the payout
against its own integral, a landing against the hybrid method, and the
checks against the problem.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from isolator_opt.config import load_problem
from isolator_opt.config.problem_files import problem_to_toml
from isolator_opt.errors import ProblemError
from isolator_opt.physics.inputs import HoldReleasePayout, triggers
from isolator_opt.physics.inputs.base import heave_motion
from isolator_opt.physics.inputs.hold_release import release_velocity_profile
from isolator_opt.solvers.hybrid import simulate_hybrid
from isolator_opt.solvers.simulate import simulate

A, F, PHI = 0.4, 0.1, 0.3  # m, Hz, rad: the crane tip's sinusoid in these tests
W = 2 * math.pi * F


def _problem(trigger: str, **payout: object):
    """The paper's case on a sinusoid, lowered from 2 m to a 1 m hold, with ``trigger``."""
    base = load_problem("paper")
    law = {
        "kind": "hold_release",
        "lowering_velocity": 0.1,
        "hold_height": 1.0,
        "release_velocity": 0.2,
        "ramp_time": 1.0,
        "min_wait": 2.0,
        "max_wait": 20.0,
        "trigger": trigger,
    }
    law.update(payout)
    return base.replace(
        platform={"initial_clearance": 2.0},
        sea={"amplitude": A, "frequency": F, "phase": PHI},
        payout=law,
        solver={"duration": 60.0},
    )


def _first_phase_time(theta: float, t_from: float) -> float:
    """The first t >= t_from at which the sinusoid's phase W t + PHI is theta (mod 2 pi)."""
    k = math.ceil((W * t_from + PHI - theta) / (2 * math.pi) - 1e-12)
    return (theta + 2 * math.pi * k - PHI) / W


@pytest.mark.parametrize("direction", ["falling", "rising"])
@pytest.mark.parametrize("threshold", [0.0, 0.15, -0.2])
def test_the_rate_trigger_fires_at_the_closed_form_crossing(direction, threshold) -> None:
    problem = _problem("rate", trigger_rate=threshold, trigger_direction=direction)
    release = problem.payout.release(problem)
    # the rate A W cos(theta) falls through the threshold at theta = acos(thr / (A W)), rises at -acos(...)
    theta = math.acos(threshold / (A * W))
    expected = _first_phase_time(theta if direction == "falling" else 2 * math.pi - theta, release.armed_s)
    assert release.fired
    assert release.armed_s == pytest.approx(10.0 + 1.0 + 2.0)  # (2 m - 1 m) / 0.1 m/s, the ramp, min_wait
    assert abs(release.release_s - expected) < 1e-8  # Brent's method to 1e-10 s on the motion itself


@pytest.mark.parametrize("direction", ["up", "down"])
def test_the_band_trigger_fires_where_the_heave_enters_its_band(direction) -> None:
    low, high = -0.1, 0.2
    # memory of whole periods: the mean of the samples is 0 to rounding
    problem = _problem("band", band_low=low, band_high=high, band_direction=direction, memory=100.0)
    release = problem.payout.release(problem)
    # moving up (rate < 0, z falling) the heave enters the band through its upper end: sin(theta) = high / A with
    # cos(theta) < 0; moving down it enters through the lower end: sin(theta) = low / A with cos(theta) > 0
    theta = math.pi - math.asin(high / A) if direction == "up" else math.asin(low / A)
    expected = _first_phase_time(theta, release.armed_s)
    z_at_arm = A * math.sin(W * release.armed_s + PHI)
    assert not low <= z_at_arm <= high or release.release_s == release.armed_s
    assert release.fired
    assert abs(release.release_s - expected) < 1e-6


def test_the_forecast_trigger_fires_where_the_true_future_is_calm() -> None:
    """On a sinusoid the autoregression predicts exactly: the instant is that of the true future's measure."""
    problem = _problem("forecast", forecast_rate=0.17, forecast_horizon=2.0, forecast_interval=0.25, memory=60.0)
    law = problem.payout
    release = law.release(problem)
    assert release.fired
    dt = law.forecast_interval
    t_k = release.armed_s + dt * np.arange(int(law.max_wait / dt) + 1)
    steps = int(round(law.forecast_horizon / dt))
    future = t_k[:, None] + dt * np.arange(steps + 1)[None, :]
    true_rate = np.max(np.abs(np.diff(A * np.sin(W * future + PHI), axis=1)), axis=1) / dt
    k = int(np.flatnonzero(true_rate <= law.forecast_rate)[0])
    assert k > 0
    frac = (true_rate[k - 1] - law.forecast_rate) / (true_rate[k - 1] - true_rate[k])
    assert release.release_s == pytest.approx(t_k[k] + frac * dt, abs=1e-6)
    times, measure = triggers.calm_measure(law, heave_motion(problem.sea), release.armed_s, release.armed_s + 10)
    np.testing.assert_allclose(measure, true_rate[: measure.size], atol=1e-7)


def test_the_forecast_is_causal() -> None:
    """A realisation changed after the instant it fires leaves the instant; changed before it, it moves."""
    sea_problem = load_problem("seastate").replace(sea={"hs": 2.0, "seed": 3})
    law = _problem("forecast", forecast_rate=0.2, forecast_horizon=5.0).payout
    motion = heave_motion(sea_problem.sea)
    t_arm, t_latest = 20.0, 50.0  # the predicted rate is above 0.2 m/s from 20 s until about 38 s
    fired = triggers.forecast_calm(law, motion, t_arm, t_latest)
    assert fired is not None and fired > t_arm + 5.0

    def changed_from(t0: float):
        def changed(t):
            z, dz = motion(t)
            t = np.atleast_1d(t)
            late = t > t0
            bump = 0.8 * np.sin(1.3 * (t - t0)) * late
            return z + bump, dz + 0.8 * 1.3 * np.cos(1.3 * (t - t0)) * late

        return changed

    assert triggers.forecast_calm(law, changed_from(fired), t_arm, t_latest) == fired
    assert triggers.forecast_calm(law, changed_from(fired - 1.0), t_arm, t_latest) != fired


def test_a_trigger_that_never_fires_releases_at_the_timeout() -> None:
    problem = _problem("rate").replace(sea={"kind": "calm"})
    release = problem.payout.release(problem)
    assert not release.fired
    assert release.release_s == pytest.approx(release.armed_s + problem.payout.max_wait)
    result = simulate(problem, outputs="metrics")
    assert result.release()["fired"] is False
    assert result.metrics.landing_times[0] > release.release_s  # it lands after the timeout, not before


def test_the_payout_is_the_integral_of_its_speed_and_its_ramps_are_bounded() -> None:
    problem = _problem("rate")
    p = np.array(problem.payout.parameter_values_for(problem))
    t = ca.SX.sym("t")
    ps = ca.SX.sym("p", 6)
    s, v = HoldReleasePayout().expressions(t, ps)
    fn = ca.Function("f", [t, ps], [s, v, ca.jacobian(v, t)])
    grid = np.linspace(0.0, 60.0, 600_001)
    s_v, v_v, a_v = (np.array(x).ravel() for x in fn(grid[None, :], p))
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (v_v[1:] + v_v[:-1]) * np.diff(grid))])
    assert np.max(np.abs(integral - s_v)) < 1e-9  # trapezoids on a C1 speed: O(h^2) = 1e-10 m
    # lowered by (clearance - hold) before the release, then at the release speed
    lowered = s_v[np.searchsorted(grid, p[3])]
    assert lowered == pytest.approx(1.0, abs=1e-12)
    assert np.max(np.abs(a_v)) == pytest.approx(1.5 * 0.2 / 1.0, rel=1e-6)  # smoothstep: 1.5 dv / T at most
    np.testing.assert_allclose(release_velocity_profile(problem.payout, problem, grid[::1000]), v_v[::1000])


def test_a_hold_and_release_landing_agrees_with_the_hybrid_method() -> None:
    problem = _problem("rate", trigger_rate=0.0).replace(
        isolator={"damping_law": "linear", "stiffness": 3.3e6, "damping": 3.8e5}
    )
    smooth = simulate(problem)
    rigid = simulate_hybrid(problem)
    # the smooth contacts against rigid ones: peaks within 2 %, touchdowns within 5 ms (measured on the paper's
    # cases: 1-2 % and about 1 ms)
    assert smooth.metrics.peak_accel == pytest.approx(rigid.metrics.peak_accel, rel=0.02)
    assert smooth.metrics.peak_accel_landing == pytest.approx(rigid.metrics.peak_accel_landing, rel=0.02)
    for a, b in zip(smooth.metrics.landing_times, rigid.metrics.landing_times, strict=True):
        assert a == pytest.approx(b, abs=5e-3)
    assert smooth.metrics.landing_times[0] > problem.payout.release(problem).release_s


def test_the_law_is_checked_against_the_problem() -> None:
    with pytest.raises(ProblemError, match=r"payout\.hold_height.*above the start"):
        _problem("rate", hold_height=2.5)
    with pytest.raises(ProblemError, match=r"payout\.max_wait.*no time to land"):
        _problem("rate", max_wait=50.0)
    with pytest.raises(ProblemError, match=r"payout\.band_low.*below band_high"):
        _problem("band", band_low=0.3, band_high=0.2)
    with pytest.raises(ProblemError, match=r"payout\.memory.*autoregression of order 20"):
        _problem("forecast", memory=5.0)
    with pytest.raises(ProblemError, match=r"payout\.trigger"):
        _problem("no_such_trigger")


def test_a_forecast_cannot_read_before_a_record_starts(tmp_path) -> None:
    t = np.arange(0.0, 200.0, 0.1)
    record = tmp_path / "tip.csv"
    record.write_text("time [s],heave [m]\n" + "".join(f"{a:.1f},{0.3 * math.sin(0.8 * a):.6f}\n" for a in t))
    base = _problem("forecast", memory=60.0)
    with pytest.raises(ProblemError, match=r"payout\.memory.*record starts at"):
        base.replace(sea={"kind": "measured", "record_file": str(record), "start_time": 10.0})
    later = base.replace(sea={"kind": "measured", "record_file": str(record), "start_time": 50.0})
    assert later.payout.release(later).armed_s == pytest.approx(13.0)


def test_a_trigger_plugs_in() -> None:
    @triggers.register_trigger("at_the_bottom")
    def at_the_bottom(law, motion, t_arm, t_latest):
        # the heave's first maximum (the crane tip lowest) after arming, from the rate's zero
        return triggers.rate_crossing(law, motion, t_arm, t_latest)

    try:
        problem = _problem("at_the_bottom", trigger_rate=0.0, trigger_direction="falling")
        reference = _problem("rate", trigger_rate=0.0, trigger_direction="falling")
        assert problem.payout.release(problem).release_s == reference.payout.release(reference).release_s
    finally:
        del triggers.TRIGGERS["at_the_bottom"]


def test_a_hold_and_release_problem_file_round_trips(tmp_path) -> None:
    problem = load_problem("hold_release")
    path = tmp_path / "again.toml"
    path.write_text(problem_to_toml(problem))
    again = load_problem(path)
    assert again.payout == problem.payout
    assert again.payout.release(again) == problem.payout.release(problem)


@pytest.mark.parametrize(
    "field", ["lowering_velocity", "hold_height", "release_velocity", "ramp_time", "min_wait", "forecast_rate"]
)
def test_a_field_moves_only_the_parameters_the_law_declares(field) -> None:
    # the optimiser takes sensitivities along the declared parameters only: one it missed would be a wrong gradient
    problem = _problem("forecast", memory=120.0, forecast_horizon=2.0, forecast_rate=0.2)
    law = problem.payout
    names = law.structure().parameter_names
    p0 = np.array(law.parameter_values_for(problem))
    value = getattr(law, field)
    moved = np.zeros(len(names), dtype=bool)
    for step in (1.05, 0.95):
        changed = problem.replace(payout={field: value * step})
        moved |= np.array(changed.payout.parameter_values_for(changed)) != p0
    declared = law.parameters_moved_by(field)
    assert {n for n, m in zip(names, moved, strict=True) if m} <= set(declared)
    assert moved.any()
