"""Tests of the closed-form suspended response (paper section 4, Eq. 22-30)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from isolator_opt.paper.closed_form import (
    STANDARD_GRAVITY,
    SuspendedSystem,
    exact_max_release_velocity,
    exact_peak_acceleration,
    paper_max_release_velocity,
    paper_peak_acceleration,
    suspended_response,
)

# the paper-like case of the brief
SYSTEM = SuspendedSystem(total_mass=380e3, rope_stiffness=1.062e7, rope_damping=8.0e4)
AMPLITUDE = 0.3  # m
FREQUENCY = 0.1  # Hz
RELEASE = 4.0 / 60.0  # m/s
DURATION = 60.0  # s
LIMIT = 0.5 * STANDARD_GRAVITY  # m/s2


def _forcing(t, phase, start_in_equilibrium, release=RELEASE, amplitude=AMPLITUDE, frequency=FREQUENCY):
    """``U(t)`` and ``U'(t)`` of the ODE ``z'' + A3 z' + A4 z = A4 U + A3 U'``."""
    omega = 2.0 * math.pi * frequency
    offset = amplitude * math.sin(phase) if start_in_equilibrium else 0.0
    u = amplitude * np.sin(omega * t + phase) + release * t - offset
    du = amplitude * omega * np.cos(omega * t + phase) + release
    return u, du


def _ode_acceleration(t, z, dz, phase, start_in_equilibrium, **kw):
    u, du = _forcing(t, phase, start_in_equilibrium, **kw)
    return SYSTEM.stiffness_rate * (u - z) + SYSTEM.damping_rate * (du - dz)


def _solve_ode(phase, start_in_equilibrium, release=RELEASE):
    def rhs(t, y):
        return [y[1], _ode_acceleration(t, y[0], y[1], phase, start_in_equilibrium, release=release)]

    # max_step 0.02 s (60 steps per rope period): without it the steps grow to ~0.07 s
    # once the transient has decayed and the dense interpolant (not the steps) errs by 4e-9
    return solve_ivp(
        rhs, (0.0, DURATION), [0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True, max_step=0.02
    )


@pytest.fixture(scope="module")
def ode_solutions():
    return {(phase, start): _solve_ode(phase, start) for phase in (0.0, 0.7) for start in (True, False)}


@pytest.mark.parametrize("start_in_equilibrium", [True, False])
@pytest.mark.parametrize("phase", [0.0, 0.7])
def test_closed_form_solves_the_ode(ode_solutions, phase, start_in_equilibrium):
    solution = ode_solutions[(phase, start_in_equilibrium)]
    assert solution.success
    t = np.linspace(0.0, DURATION, 6001)
    z_ivp, dz_ivp = solution.sol(t)
    ddz_ivp = _ode_acceleration(t, z_ivp, dz_ivp, phase, start_in_equilibrium)
    r = suspended_response(
        t,
        SYSTEM,
        amplitude=AMPLITUDE,
        frequency=FREQUENCY,
        phase=phase,
        release_velocity=RELEASE,
        start_in_equilibrium=start_in_equilibrium,
    )
    # DOP853 at rtol 1e-11 / atol 1e-12: the global error observed is ~1e-13 of each
    # quantity's scale; 1e-9 of the scale (100 x the per-step rtol) does not depend on the
    # step controller's luck and is still 7 orders below the printed-beta error (1e-2 m).
    z_scale = AMPLITUDE + RELEASE * DURATION  # m
    v_scale = AMPLITUDE * 2 * math.pi * FREQUENCY + RELEASE  # m/s
    a_scale = v_scale * SYSTEM.beta()  # m/s2, the transient amplitude
    np.testing.assert_allclose(r.z, z_ivp, rtol=0, atol=1e-9 * z_scale)
    np.testing.assert_allclose(r.velocity, dz_ivp, rtol=0, atol=1e-9 * v_scale)
    np.testing.assert_allclose(r.acceleration, ddz_ivp, rtol=0, atol=1e-9 * a_scale)


@pytest.mark.parametrize("start_in_equilibrium", [True, False])
@pytest.mark.parametrize("phase", [0.0, 0.7])
def test_initial_conditions_and_ode_residual(phase, start_in_equilibrium):
    t = np.linspace(0.0, DURATION, 20001)
    r = suspended_response(
        t,
        SYSTEM,
        amplitude=AMPLITUDE,
        frequency=FREQUENCY,
        phase=phase,
        release_velocity=RELEASE,
        start_in_equilibrium=start_in_equilibrium,
    )
    # exact up to rounding of terms of order 0.3 m and 0.3 m/s (a few ulp)
    assert abs(r.z[0]) <= 1e-15
    assert abs(r.velocity[0]) <= 1e-15
    # the residual of the ODE is pure rounding: terms up to A4 * 4.3 m ~ 120 m/s2
    residual = r.acceleration - _ode_acceleration(t, r.z, r.velocity, phase, start_in_equilibrium)
    assert np.max(np.abs(residual)) <= 1e-11
    # z''(0) = A4 U(0) + A3 U'(0): the jump of the abrupt start
    u0, du0 = _forcing(0.0, phase, start_in_equilibrium)
    assert r.acceleration[0] == pytest.approx(SYSTEM.stiffness_rate * u0 + SYSTEM.damping_rate * du0, abs=1e-12)


def test_start_offset_matters_only_with_a_phase():
    t = np.linspace(0.0, 10.0, 101)
    kw = dict(amplitude=AMPLITUDE, frequency=FREQUENCY, release_velocity=RELEASE)
    a = suspended_response(t, SYSTEM, phase=0.0, start_in_equilibrium=True, **kw)
    b = suspended_response(t, SYSTEM, phase=0.0, start_in_equilibrium=False, **kw)
    np.testing.assert_array_equal(a.z, b.z)  # same formulas, B0 = 0 in both
    c = suspended_response(t, SYSTEM, phase=0.7, start_in_equilibrium=True, **kw)
    assert c.B0 == pytest.approx(-AMPLITUDE * math.sin(0.7), rel=1e-15)
    # without the equilibrium start the rope pulls by K_r A sin(phi) at t = 0
    d = suspended_response(t, SYSTEM, phase=0.7, start_in_equilibrium=False, **kw)
    assert d.acceleration[0] - c.acceleration[0] == pytest.approx(
        SYSTEM.stiffness_rate * AMPLITUDE * math.sin(0.7),
        rel=1e-12,  # rounding only
    )


@pytest.mark.parametrize("phase", [0.0, 0.7, -2.0])
def test_particular_solution_is_the_frequency_response(phase):
    """B1 sin(wt) + B2 cos(wt) = Im(A H(iw) exp(i (wt + phi))), H = (A4 + i A3 w)/(A4 - w^2 + i A3 w)."""
    omega = 2 * math.pi * FREQUENCY
    a3, a4 = SYSTEM.damping_rate, SYSTEM.stiffness_rate
    h = (a4 + 1j * a3 * omega) / (a4 - omega**2 + 1j * a3 * omega)
    expected = AMPLITUDE * h * np.exp(1j * phase)
    r = suspended_response(
        [0.0], SYSTEM, amplitude=AMPLITUDE, frequency=FREQUENCY, phase=phase, release_velocity=RELEASE
    )
    assert complex(r.B1, r.B2) == pytest.approx(expected, rel=1e-13)  # rounding only
    assert r.B3 == RELEASE  # the ramp needs no offset: A3 v0 + A4 v0 t is matched by v0 t


def test_coefficients_match_eq_25_and_27_for_zero_phase():
    omega = 2 * math.pi * FREQUENCY
    a3, a4 = SYSTEM.damping_rate, SYSTEM.stiffness_rate
    a1, a2 = a4 * AMPLITUDE, a3 * AMPLITUDE * omega
    den = (a4 - omega**2) ** 2 + (a3 * omega) ** 2
    b1 = (a1 * (a4 - omega**2) + a2 * a3 * omega) / den
    b2 = (a2 * (a4 - omega**2) - a1 * a3 * omega) / den
    for variant, beta in (("corrected", math.sqrt(4 * a4 - a3**2) / 2), ("printed", math.sqrt(4 * a4 - a3**2))):
        r = suspended_response(
            [0.0], SYSTEM, amplitude=AMPLITUDE, frequency=FREQUENCY, release_velocity=RELEASE, beta_variant=variant
        )
        cc1 = -b2
        cc2 = -(-a3 / 2 * cc1 + b1 * omega + RELEASE) / beta
        # rounding only: the same formulas in a different order
        assert (r.alpha, r.beta) == pytest.approx((-a3 / 2, beta), rel=1e-14)
        assert (r.B1, r.B2, r.cc1, r.cc2) == pytest.approx((b1, b2, cc1, cc2), rel=1e-13)


def test_printed_beta_is_not_a_solution(ode_solutions):
    t = np.linspace(0.0, DURATION, 6001)
    kw = dict(amplitude=AMPLITUDE, frequency=FREQUENCY, release_velocity=RELEASE)
    printed = suspended_response(t, SYSTEM, beta_variant="printed", **kw)
    # it still meets the initial conditions (Eq. 27 is built for them), to rounding
    assert abs(printed.z[0]) <= 1e-15 and abs(printed.velocity[0]) <= 1e-15
    residual = printed.acceleration - _ode_acceleration(t, printed.z, printed.velocity, 0.0, True)
    # the transient oscillates at twice the right rate: z'' is off by ~3 beta^2 |cc| ~ m/s2,
    # eleven orders of magnitude above the corrected variant's rounding residual (1e-11)
    assert np.max(np.abs(residual)) > 1.0
    z_ivp = ode_solutions[(0.0, True)].sol(t)[0]
    assert np.max(np.abs(printed.z - z_ivp)) > 1e-2  # m: centimetres off, vs 1e-13 m for the corrected one
    # and the transient peak is about twice as large (-2.63 vs -1.31 m/s2): beta doubled
    corrected = suspended_response(t, SYSTEM, **kw)
    assert np.min(printed.acceleration) < 1.5 * np.min(corrected.acceleration)


@pytest.mark.parametrize("phase", [0.0, 0.7])
def test_exact_peak_matches_finely_sampled_ode(ode_solutions, phase):
    solution = ode_solutions[(phase, True)]
    t = np.arange(0.0, DURATION, 1e-4)
    z, dz = solution.sol(t)
    a = _ode_acceleration(t, z, dz, phase, True)
    peak = exact_peak_acceleration(
        SYSTEM, amplitude=AMPLITUDE, frequency=FREQUENCY, phase=phase, release_velocity=RELEASE, duration=DURATION
    )
    # sampling at 1e-4 s misses a peak by (beta dt)^2 / 2 ~ 1.4e-7 relative, the ODE
    # global error is ~1e-10: 1e-6 relative covers both
    assert peak.most_negative == pytest.approx(np.min(a), rel=1e-6)
    assert peak.most_positive == pytest.approx(np.max(a), rel=1e-6)
    # and the refined peak is never beaten by the sampled one (beyond the ODE error)
    assert peak.most_negative <= np.min(a) + 1e-9 * abs(np.min(a))
    assert peak.most_positive >= np.max(a) - 1e-9 * abs(np.max(a))
    # the times: at the samples' extremes to within the sampling step
    assert abs(peak.time_of_most_negative - t[np.argmin(a)]) <= 2e-4
    assert abs(peak.time_of_most_positive - t[np.argmax(a)]) <= 2e-4


def test_exact_peak_positive_peak_comes_first():
    """paper note 3: the first transient peak, near beta t = pi/2, is positive and the larger one."""
    peak = exact_peak_acceleration(
        SYSTEM, amplitude=AMPLITUDE, frequency=FREQUENCY, release_velocity=RELEASE, duration=DURATION
    )
    beta = SYSTEM.beta()
    assert peak.time_of_most_positive < peak.time_of_most_negative < 2 * math.pi / beta
    # near pi/2 and 3 pi/2, shifted by the damping and the heave forcing (observed 0.07
    # and 0.05 rad); 0.15 rad keeps them well apart from the neighbouring quarter periods
    assert abs(beta * peak.time_of_most_positive - math.pi / 2) < 0.15
    assert abs(beta * peak.time_of_most_negative - 3 * math.pi / 2) < 0.15


@pytest.mark.parametrize("two_sided", [True, False])
@pytest.mark.parametrize("phase", [0.0, 0.7])
def test_exact_max_release_velocity_hits_the_limit(phase, two_sided):
    kw = dict(amplitude=AMPLITUDE, frequency=FREQUENCY, phase=phase, duration=DURATION)
    v0 = exact_max_release_velocity(SYSTEM, two_sided=two_sided, **kw)
    assert v0 is not None and v0 > 0

    def worst(v):
        p = exact_peak_acceleration(SYSTEM, release_velocity=v, **kw)
        return p.magnitude if two_sided else -p.most_negative

    # root found to 1e-13 m/s and peaks to ~1e-13: 1e-6 is a loose bound
    assert worst(v0) == pytest.approx(LIMIT, rel=1e-6)
    assert worst(1.001 * v0) > LIMIT
    assert worst(0.999 * v0) < LIMIT


def test_exact_max_release_velocity_one_sided_is_larger_and_near_the_paper():
    kw = dict(amplitude=AMPLITUDE, frequency=FREQUENCY, duration=DURATION)
    two = exact_max_release_velocity(SYSTEM, two_sided=True, **kw)
    one = exact_max_release_velocity(SYSTEM, two_sided=False, **kw)
    paper = paper_max_release_velocity(SYSTEM, amplitude=AMPLITUDE, frequency=FREQUENCY)
    assert two < one  # the positive first peak binds first
    # Eq. (29) drops the forced part and takes the peak at exactly 3 pi / 2: a few per cent off
    assert one == pytest.approx(paper, rel=0.05)


def test_exact_max_release_velocity_infeasible_and_offset_interval():
    # A w = 1.9 m/s of heave velocity at the start: the transient alone exceeds 0.5 g
    heavy = dict(amplitude=3.0, frequency=0.1, duration=20.0)
    assert exact_max_release_velocity(SYSTEM, phase=0.0, **heavy) is None
    # phase pi: the crane tip moves up at the start, a payout v0 ~ A w cancels the jolt,
    # so v0 = 0 violates the limit but an interval of v0 > 0 meets it
    kw = dict(amplitude=1.0, frequency=0.2, phase=math.pi, duration=20.0)
    assert exact_peak_acceleration(SYSTEM, release_velocity=0.0, **kw).magnitude > LIMIT
    v0 = exact_max_release_velocity(SYSTEM, **kw)
    assert v0 is not None and v0 > 1.0 * 2 * math.pi * 0.2
    assert exact_peak_acceleration(SYSTEM, release_velocity=v0, **kw).magnitude == pytest.approx(LIMIT, rel=1e-6)
    assert exact_peak_acceleration(SYSTEM, release_velocity=1.001 * v0, **kw).magnitude > LIMIT


def _printed_eq_30(r, a_min):
    """Eq. (30) transcribed literally, with the coefficients of one response."""
    e = math.exp(3 * r.alpha * math.pi / (2 * r.beta))
    omega = 2 * math.pi * FREQUENCY
    return (
        -(-a_min / e + 2 * r.alpha * r.beta * r.cc1) / (r.alpha**2 - r.beta**2) * r.beta
        - r.alpha * r.cc1
        - r.B1 * omega
    )


@pytest.mark.parametrize("variant", ["corrected", "printed"])
def test_eq_30_inverts_eq_29(variant):
    kw = dict(amplitude=AMPLITUDE, frequency=FREQUENCY, beta_variant=variant)
    for a_min in (-LIMIT, -1.0, -0.3 * STANDARD_GRAVITY):
        v0 = paper_max_release_velocity(SYSTEM, accel_limit=a_min, **kw)
        # rounding only: (29) is affine in v0 and (30) is its exact inverse
        assert paper_peak_acceleration(SYSTEM, release_velocity=v0, **kw) == pytest.approx(a_min, rel=1e-12)
        # and the function is (30) as printed
        r = suspended_response([0.0], SYSTEM, release_velocity=v0, **kw)
        assert v0 == pytest.approx(_printed_eq_30(r, a_min), rel=1e-12)
    assert paper_max_release_velocity(SYSTEM, **kw) == paper_max_release_velocity(SYSTEM, accel_limit=-LIMIT, **kw)


@pytest.mark.parametrize("phase", [0.7, 2.5])
def test_generalised_eq_30_inverts_eq_29_with_phase_and_start_velocity(phase):
    kw = dict(amplitude=AMPLITUDE, frequency=FREQUENCY, phase=phase, initial_velocity=0.05)
    v0 = paper_max_release_velocity(SYSTEM, **kw)
    assert paper_peak_acceleration(SYSTEM, release_velocity=v0, **kw) == pytest.approx(-LIMIT, rel=1e-12)


def test_eq_29_is_the_transient_at_three_halves_pi():
    r = suspended_response([0.0], SYSTEM, amplitude=AMPLITUDE, frequency=FREQUENCY, release_velocity=RELEASE)
    t_star = 3 * math.pi / (2 * r.beta)
    full = suspended_response([t_star], SYSTEM, amplitude=AMPLITUDE, frequency=FREQUENCY, release_velocity=RELEASE)
    omega = 2 * math.pi * FREQUENCY
    forced = -(omega**2) * (r.B1 * math.sin(omega * t_star) + r.B2 * math.cos(omega * t_star))
    estimate = paper_peak_acceleration(SYSTEM, amplitude=AMPLITUDE, frequency=FREQUENCY, release_velocity=RELEASE)
    # rounding only
    assert estimate == pytest.approx(full.acceleration[0] - forced, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(total_mass=380e3, rope_stiffness=1e4, rope_damping=1e6), "rope_damping"),  # overdamped
        (dict(total_mass=380e3, rope_stiffness=1e4, rope_damping=2 * math.sqrt(1e4 * 380e3)), "rope_damping"),
        (dict(total_mass=-1.0, rope_stiffness=1e7, rope_damping=8e4), "total_mass"),
        (dict(total_mass=0.0, rope_stiffness=1e7, rope_damping=8e4), "total_mass"),
        (dict(total_mass=float("nan"), rope_stiffness=1e7, rope_damping=8e4), "total_mass"),
        (dict(total_mass=380e3, rope_stiffness=-1e7, rope_damping=8e4), "rope_stiffness"),
        (dict(total_mass=380e3, rope_stiffness=1e7, rope_damping=-1.0), "rope_damping"),
    ],
)
def test_bad_system_raises(kwargs, name):
    with pytest.raises(ValueError, match=name):
        SuspendedSystem(**kwargs)


@pytest.mark.parametrize("frequency", [0.0, -0.1, float("inf")])
def test_bad_frequency_raises(frequency):
    kw = dict(amplitude=AMPLITUDE, frequency=frequency)
    with pytest.raises(ValueError, match="frequency"):
        suspended_response([0.0], SYSTEM, release_velocity=RELEASE, **kw)
    with pytest.raises(ValueError, match="frequency"):
        paper_peak_acceleration(SYSTEM, release_velocity=RELEASE, **kw)
    with pytest.raises(ValueError, match="frequency"):
        paper_max_release_velocity(SYSTEM, **kw)
    with pytest.raises(ValueError, match="frequency"):
        exact_peak_acceleration(SYSTEM, release_velocity=RELEASE, duration=DURATION, **kw)
    with pytest.raises(ValueError, match="frequency"):
        exact_max_release_velocity(SYSTEM, duration=DURATION, **kw)


def test_other_bad_arguments_raise():
    kw = dict(amplitude=AMPLITUDE, frequency=FREQUENCY)
    with pytest.raises(ValueError, match="amplitude"):
        suspended_response([0.0], SYSTEM, amplitude=-0.1, frequency=FREQUENCY, release_velocity=RELEASE)
    with pytest.raises(ValueError, match="beta_variant"):
        suspended_response([0.0], SYSTEM, release_velocity=RELEASE, beta_variant="half", **kw)
    with pytest.raises(ValueError, match="accel_limit"):
        paper_max_release_velocity(SYSTEM, accel_limit=+LIMIT, **kw)  # a_min is negative
    with pytest.raises(ValueError, match="accel_limit"):
        exact_max_release_velocity(SYSTEM, accel_limit=-LIMIT, duration=DURATION, **kw)  # a magnitude
    with pytest.raises(ValueError, match="duration"):
        exact_peak_acceleration(SYSTEM, release_velocity=RELEASE, duration=0.0, **kw)
    with pytest.raises(ValueError, match="release_velocity"):
        exact_peak_acceleration(SYSTEM, release_velocity=float("nan"), duration=DURATION, **kw)
