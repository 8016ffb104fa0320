"""The maximum release velocity measured on the full smooth DAE (not the closed form).

Section 4 of the paper bounds the release velocity from the suspended phase
alone, with the closed form of Eq. (22)-(30) (constant rope stiffness, no
rotation, rigid plungers). The DAE has all of those effects; this finds the
largest constant release velocity whose start transient stays within the
acceleration limit, by bisection on whole simulations of the suspended phase
(the platform moved out of reach, so that no touchdown enters), as an
independent check of the closed form.
"""

from __future__ import annotations

from ..config import GRAVITY, Problem
from ..solvers.simulate import simulate


def suspended_peak(problem: Problem, release_velocity: float, duration: float) -> tuple[float, float]:
    """Most negative a_G and the largest |a_G| (m/s2) of the suspended phase at ``release_velocity`` (m/s)."""
    pb = problem.replace(
        payout={"kind": "constant", "release_velocity": release_velocity, "ramp_time": 0.0},
        platform={"initial_clearance": 1e3},
        solver={"duration": duration, "refine_contacts": False},
    )
    m = simulate(pb, outputs="metrics").metrics
    return m.peak_accel, m.peak_abs_accel


def dae_max_release_velocity(
    problem: Problem,
    *,
    accel_limit_g: float = 0.5,
    duration: float = 20.0,
    two_sided: bool = True,
    upper: float = 2.0,
    tolerance: float = 1e-4,
) -> float | None:
    """Largest release velocity (m/s) whose suspended-phase |a_G| (or most negative a_G) stays within the limit.

    Parameters
    ----------
    problem : Problem
        Its sea state and rope; the payout and platform are overridden.
    accel_limit_g : float
        The limit in g (0.5 in the paper).
    duration : float
        Simulated suspended time, s (the start transient peaks in the first
        second; the heave is included for ``duration``).
    two_sided : bool
        True: ``|a_G| <= limit``; False: ``a_G >= -limit`` (the paper's sign).
    upper : float
        Bracket's upper end, m/s.
    tolerance : float
        Bisection tolerance on the velocity, m/s.

    Returns
    -------
    float or None
        None when even ``v0 = 0`` breaks the limit.
    """
    limit = accel_limit_g * GRAVITY

    def violates(v: float) -> bool:
        most_negative, largest = suspended_peak(problem, v, duration)
        return (largest if two_sided else -most_negative) > limit

    if violates(0.0):
        return None
    lo, hi = 0.0, upper
    if not violates(hi):
        return hi
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if violates(mid):
            hi = mid
        else:
            lo = mid
    return lo
