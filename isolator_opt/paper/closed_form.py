"""Closed-form response of the suspended equipment (paper section 4, Eq. 22-30).

Problem
-------
Before it lands, the equipment (total hanging mass ``M = m1 + m2 + m3``, kg)
hangs on a rope of constant stiffness ``K_r`` (N/m) and damping ``C_r``
(N s/m). ``z1`` (m) is the vertical displacement of the suspension point A,
positive **downward**, zero at the start. The winch moves as

    u(t) = A sin(w t + phi) + v0 t,        w = 2 pi f,

and, with the static elongation ``r`` balancing the weight, Eq. (22) becomes

    z1'' + A3 z1' + A4 z1 = A4 U(t) + A3 U'(t),    A3 = C_r / M,  A4 = K_r / M,
    z1(0) = 0,  z1'(0) = v_init  (0 by default: paper note 2),

with ``U(t) = u(t) - u(0)`` when the equipment starts in static equilibrium
(``start_in_equilibrium=True``, the default, as docs/model.md measures the rope
elongation from the start) or ``U(t) = u(t)`` (the literal Eq. (22); for
``phi != 0`` the rope then starts with an unbalanced force ``K_r A sin(phi)``).
For ``phi = 0`` (the paper's case) the two coincide.

Solution (Eq. 24, generalised to any phase and start offset)
------------------------------------------------------------
    z1 = exp(alpha t) (cc1 cos(beta t) + cc2 sin(beta t))
         + B1 sin(w t) + B2 cos(w t) + B3 t + B0,

    alpha = -A3 / 2,  beta = sqrt(4 A4 - A3^2) / 2  (damped natural frequency),
    P = A (A4 cos(phi) - A3 w sin(phi)),   Q = A (A4 sin(phi) + A3 w cos(phi)),
    D = (A4 - w^2)^2 + (A3 w)^2,
    B1 = (P (A4 - w^2) + Q A3 w) / D,      B2 = (Q (A4 - w^2) - P A3 w) / D,
    B3 = v0,   B0 = -A sin(phi) if start_in_equilibrium else 0,
    cc1 = -(B2 + B0),   cc2 = (v_init - alpha cc1 - B1 w - B3) / beta.

For ``phi = 0`` ``P`` and ``Q`` are the paper's ``A1 = A4 A`` and
``A2 = A3 A w`` and ``B1``, ``B2`` are Eq. (25). The ramp needs no constant
offset: ``B3 t`` with ``B3 = v0`` gives ``A3 v0 + A4 v0 t`` exactly, which is
the ramp part of the forcing, so ``B0`` only carries the start offset
``-A4 u(0)`` of the forcing. With ``v_init = 0`` and ``B0 = 0``, ``cc1`` and
``cc2`` are Eq. (27).

What was checked in the paper (the algebra is repeated in the tests)
--------------------------------------------------------------------
- Eq. (23)-(25): right, except ``beta``: the paper prints
  ``beta = sqrt(4 A4 - A3^2)``, twice the damped natural frequency; then
  Eq. (24) does not satisfy the ODE (paper note 1). The printed value is
  kept as ``beta_variant="printed"``: it is put into the *same* formulas
  (24), (27)-(30), which is what the paper computed, not a solution of the
  ODE.
- Eq. (26) says ``z1'(0) = v0``, but Eq. (27) is the solution for
  ``z1'(0) = 0`` (with ``z1'(0) = v0 = B3`` the release velocity would cancel
  out of ``cc2``). Eq. (27) is right for the equipment at rest at the start
  (paper note 2); the start velocity is the argument ``initial_velocity``.
- Eq. (28) is the second derivative of (24) (right).
- Eq. (29) is the transient part of (28) evaluated at ``beta t = 3 pi / 2``
  (``cos = 0``, ``sin = -1``), with the forced part dropped: an estimate, not
  the extremum (the extremum of a damped sinusoid is not at exactly
  ``3 pi / 2`` and the forced part adds ``B1 w^2`` there); and the first,
  positive transient peak near ``beta t = pi / 2`` is larger in magnitude
  (it is less damped), so a two-sided limit binds there first (paper note
  3). See :func:`exact_peak_acceleration`.
- Eq. (30) **is** the exact inversion of Eq. (29) for ``v0`` given Eq. (27):
  (29) set to ``a_min`` gives ``cc2 = (-a_min exp(-3 alpha pi / (2 beta))
  + 2 alpha beta cc1) / (alpha^2 - beta^2)``; ``cc1 = -B2`` and ``B1`` do not
  depend on ``v0`` and ``cc2 = -(alpha cc1 + B1 w + v0) / beta``, so
  ``v0 = -beta cc2 - alpha cc1 - B1 w``, which is (30) as printed. No second
  (corrected) inversion is needed; :func:`paper_max_release_velocity`
  implements (30) (generalised to ``phi``, ``B0`` and ``v_init``, where it
  reads ``v0 = v_init - beta cc2 - alpha cc1 - B1 w``).

Sign convention: a negative acceleration is upward (decelerating the
equipment as it moves down); the paper's "peak acceleration" is the most
negative ``z1''`` and its limit is ``a_min = -0.5 g``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize

__all__ = [
    "STANDARD_GRAVITY",
    "BetaVariant",
    "SuspendedSystem",
    "SuspendedResponse",
    "PeakAcceleration",
    "suspended_response",
    "paper_peak_acceleration",
    "paper_max_release_velocity",
    "exact_peak_acceleration",
    "exact_max_release_velocity",
]

STANDARD_GRAVITY = 9.80665
"""Standard gravity, m/s2."""

BetaVariant = Literal["corrected", "printed"]
"""``"corrected"``: ``beta = sqrt(4 A4 - A3^2) / 2``; ``"printed"``: Eq. (25) as printed."""

_BETA_VARIANTS = ("corrected", "printed")


# --------------------------------------------------------------------------- checks
def _finite(name: str, value: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def _positive(name: str, value: float) -> float:
    number = _finite(name, value)
    if number <= 0.0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return number


def _nonnegative(name: str, value: float) -> float:
    number = _finite(name, value)
    if number < 0.0:
        raise ValueError(f"{name} must be non-negative, got {value!r}")
    return number


def _beta_variant(value: str) -> str:
    if value not in _BETA_VARIANTS:
        raise ValueError(f"beta_variant must be one of {_BETA_VARIANTS}, got {value!r}")
    return value


# --------------------------------------------------------------------------- system
@dataclass(frozen=True)
class SuspendedSystem:
    """Equipment hanging on the rope: a damped single-degree-of-freedom system.

    Parameters
    ----------
    total_mass : float
        Total hanging mass ``M = m1 + m2 + m3``, kg (> 0).
    rope_stiffness : float
        Rope stiffness ``K_r``, N/m (> 0), constant (paper section 4).
    rope_damping : float
        Rope damping ``C_r``, N s/m (>= 0). The system must be underdamped,
        ``C_r^2 < 4 K_r M``, as the closed form (24) assumes.

    Raises
    ------
    ValueError
        If a value is not finite, has the wrong sign, or the system is not
        underdamped.
    """

    total_mass: float
    rope_stiffness: float
    rope_damping: float

    def __post_init__(self) -> None:
        mass = _positive("total_mass", self.total_mass)
        stiffness = _positive("rope_stiffness", self.rope_stiffness)
        damping = _nonnegative("rope_damping", self.rope_damping)
        critical = 2.0 * math.sqrt(stiffness * mass)
        if damping >= critical:
            raise ValueError(
                "rope_damping must be below critical damping 2 sqrt(rope_stiffness * total_mass)"
                f" = {critical:.6g} N s/m for the underdamped closed form (24), got {damping:.6g} N s/m"
            )
        object.__setattr__(self, "total_mass", mass)
        object.__setattr__(self, "rope_stiffness", stiffness)
        object.__setattr__(self, "rope_damping", damping)

    @property
    def damping_rate(self) -> float:
        """``A3 = C_r / M``, 1/s."""
        return self.rope_damping / self.total_mass

    @property
    def stiffness_rate(self) -> float:
        """``A4 = K_r / M``, 1/s2."""
        return self.rope_stiffness / self.total_mass

    @property
    def natural_frequency(self) -> float:
        """Undamped natural angular frequency ``sqrt(A4)``, rad/s."""
        return math.sqrt(self.stiffness_rate)

    @property
    def damping_ratio(self) -> float:
        """Damping ratio ``A3 / (2 sqrt(A4))``, dimensionless."""
        return self.damping_rate / (2.0 * self.natural_frequency)

    def beta(self, beta_variant: BetaVariant = "corrected") -> float:
        """Oscillation rate ``beta`` of the homogeneous solution, rad/s.

        Parameters
        ----------
        beta_variant : {"corrected", "printed"}
            ``"corrected"``: the damped natural frequency
            ``sqrt(4 A4 - A3^2) / 2``; ``"printed"``: Eq. (25) as printed,
            ``sqrt(4 A4 - A3^2)`` (twice as large).

        Returns
        -------
        float
            ``beta``, rad/s.
        """
        root = math.sqrt(4.0 * self.stiffness_rate - self.damping_rate**2)
        return root / 2.0 if _beta_variant(beta_variant) == "corrected" else root


# --------------------------------------------------------------------------- coefficients
@dataclass(frozen=True)
class _Coefficients:
    alpha: float
    beta: float
    omega: float
    B0: float
    B1: float
    B2: float
    B3: float
    cc1: float
    cc2: float

    def derivative(self, t: NDArray[np.float64], order: int) -> NDArray[np.float64]:
        """``order``-th time derivative of Eq. (24) at ``t`` (exact for the given coefficients)."""
        lam = complex(self.alpha, self.beta)
        homogeneous = np.real((self.cc1 - 1j * self.cc2) * lam**order * np.exp(lam * t))
        forced = np.real((self.B2 - 1j * self.B1) * (1j * self.omega) ** order * np.exp(1j * self.omega * t))
        if order == 0:
            ramp = self.B3 * t + self.B0
        elif order == 1:
            ramp = np.full_like(t, self.B3)
        else:
            ramp = np.zeros_like(t)
        return homogeneous + forced + ramp


def _coefficients(
    system: SuspendedSystem,
    *,
    amplitude: float,
    frequency: float,
    phase: float,
    release_velocity: float,
    initial_velocity: float,
    beta_variant: str,
    start_in_equilibrium: bool,
) -> _Coefficients:
    amplitude = _nonnegative("amplitude", amplitude)
    frequency = _positive("frequency", frequency)
    phase = _finite("phase", phase)
    release_velocity = _finite("release_velocity", release_velocity)
    initial_velocity = _finite("initial_velocity", initial_velocity)
    beta = system.beta(_beta_variant(beta_variant))  # type: ignore[arg-type]
    a3, a4 = system.damping_rate, system.stiffness_rate
    omega = 2.0 * math.pi * frequency
    # forcing A4 A sin(wt + phi) + A3 A w cos(wt + phi) = P sin(wt) + Q cos(wt)
    p = amplitude * (a4 * math.cos(phase) - a3 * omega * math.sin(phase))
    q = amplitude * (a4 * math.sin(phase) + a3 * omega * math.cos(phase))
    detuning = a4 - omega**2
    denominator = detuning**2 + (a3 * omega) ** 2
    b1 = (p * detuning + q * a3 * omega) / denominator
    b2 = (q * detuning - p * a3 * omega) / denominator
    b3 = release_velocity
    b0 = -amplitude * math.sin(phase) if start_in_equilibrium else 0.0
    alpha = -a3 / 2.0
    cc1 = -(b2 + b0)
    cc2 = (initial_velocity - alpha * cc1 - b1 * omega - b3) / beta
    return _Coefficients(alpha, beta, omega, b0, b1, b2, b3, cc1, cc2)


# --------------------------------------------------------------------------- response
@dataclass(frozen=True)
class SuspendedResponse:
    """Closed-form response (24) of the suspended equipment and its coefficients.

    Attributes
    ----------
    t : ndarray
        Times, s.
    z : ndarray
        Displacement ``z1`` of the suspension point, m, positive downward.
    velocity : ndarray
        ``dz1/dt``, m/s.
    acceleration : ndarray
        ``d2z1/dt2``, m/s2 (negative = upward).
    alpha : float
        Decay rate ``-A3 / 2``, 1/s.
    beta : float
        Oscillation rate of the transient, rad/s (the variant asked for).
    B0 : float
        Constant offset of the particular solution, m (``-A sin(phi)`` with
        an equilibrium start, else 0; 0 for ``phi = 0``).
    B1, B2 : float
        Amplitudes of ``sin(w t)`` and ``cos(w t)`` in the particular solution, m.
    B3 : float
        Slope of the particular solution, m/s (equal to the release velocity).
    cc1, cc2 : float
        Amplitudes of ``exp(alpha t) cos(beta t)`` and ``exp(alpha t) sin(beta t)``, m.
    beta_variant : str
        ``"corrected"`` (a solution of the ODE) or ``"printed"`` (the paper's
        Eq. (25) beta in the same formulas: *not* a solution of the ODE).
    """

    t: NDArray[np.float64]
    z: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    alpha: float
    beta: float
    B0: float
    B1: float
    B2: float
    B3: float
    cc1: float
    cc2: float
    beta_variant: str


def suspended_response(
    t: ArrayLike,
    system: SuspendedSystem,
    *,
    amplitude: float,
    frequency: float,
    phase: float = 0.0,
    release_velocity: float,
    initial_velocity: float = 0.0,
    beta_variant: BetaVariant = "corrected",
    start_in_equilibrium: bool = True,
) -> SuspendedResponse:
    """Evaluate the closed form (24) and its derivatives.

    Parameters
    ----------
    t : array_like
        Times, s (any shape; ``t >= 0`` is the physical range).
    system : SuspendedSystem
        Mass, rope stiffness and rope damping.
    amplitude : float
        Heave amplitude ``A`` of the crane tip, m (>= 0).
    frequency : float
        Heave frequency ``f``, Hz (> 0).
    phase : float, optional
        Heave phase ``phi``, rad (the paper: 0).
    release_velocity : float
        Winch payout rate ``v0``, m/s (positive lowers the equipment).
    initial_velocity : float, optional
        ``dz1/dt(0)``, m/s. Default 0: the equipment is at rest when the
        winch starts (paper note 2, the paper's Eq. (27)).
    beta_variant : {"corrected", "printed"}, optional
        ``"corrected"`` (default) gives the solution of the ODE;
        ``"printed"`` puts the paper's ``beta = sqrt(4 A4 - A3^2)`` into the
        same formulas (24), (27): what the paper computed, *not* a solution
        of the ODE (it still meets ``z1(0) = 0`` and ``z1'(0) = v_init``).
    start_in_equilibrium : bool, optional
        True (default): the rope elongation is measured from the start, the
        forcing uses ``u(t) - u(0)`` (docs/model.md). False: the literal Eq. (22)
        with ``u(t)``. Identical for ``phase = 0``.

    Returns
    -------
    SuspendedResponse
        Displacement (m), velocity (m/s), acceleration (m/s2) at ``t`` and
        the coefficients of Eq. (24)-(27).

    Raises
    ------
    ValueError
        If an argument is not finite or out of range (the message names it).
    """
    coefficients = _coefficients(
        system,
        amplitude=amplitude,
        frequency=frequency,
        phase=phase,
        release_velocity=release_velocity,
        initial_velocity=initial_velocity,
        beta_variant=beta_variant,
        start_in_equilibrium=start_in_equilibrium,
    )
    times = np.asarray(t, dtype=float)
    arrays = [times.copy()] + [coefficients.derivative(times, order) for order in (0, 1, 2)]
    for array in arrays:
        array.flags.writeable = False
    return SuspendedResponse(
        t=arrays[0],
        z=arrays[1],
        velocity=arrays[2],
        acceleration=arrays[3],
        alpha=coefficients.alpha,
        beta=coefficients.beta,
        B0=coefficients.B0,
        B1=coefficients.B1,
        B2=coefficients.B2,
        B3=coefficients.B3,
        cc1=coefficients.cc1,
        cc2=coefficients.cc2,
        beta_variant=beta_variant,
    )


# --------------------------------------------------------------------------- paper formulas
def paper_peak_acceleration(
    system: SuspendedSystem,
    *,
    amplitude: float,
    frequency: float,
    release_velocity: float,
    phase: float = 0.0,
    initial_velocity: float = 0.0,
    beta_variant: BetaVariant = "corrected",
    start_in_equilibrium: bool = True,
) -> float:
    """The paper's peak acceleration, Eq. (29) as printed.

    ``(z1'')_min = -exp(3 alpha pi / (2 beta)) [(alpha^2 - beta^2) cc2 - 2 alpha beta cc1]``:
    the transient part of Eq. (28) at ``beta t = 3 pi / 2``, forced part
    dropped. An estimate of the most negative acceleration, not the exact
    extremum (see :func:`exact_peak_acceleration`).

    Parameters
    ----------
    system : SuspendedSystem
        Mass, rope stiffness and rope damping.
    amplitude : float
        Heave amplitude ``A``, m (>= 0).
    frequency : float
        Heave frequency ``f``, Hz (> 0).
    release_velocity : float
        Winch payout rate ``v0``, m/s.
    phase : float, optional
        Heave phase ``phi``, rad (the paper: 0).
    initial_velocity : float, optional
        ``dz1/dt(0)``, m/s (default 0, Eq. (27)).
    beta_variant : {"corrected", "printed"}, optional
        Which ``beta`` to use (see :func:`suspended_response`).
    start_in_equilibrium : bool, optional
        See :func:`suspended_response`; no effect for ``phase = 0``.

    Returns
    -------
    float
        Peak acceleration by Eq. (29), m/s2 (negative = upward).
    """
    c = _coefficients(
        system,
        amplitude=amplitude,
        frequency=frequency,
        phase=phase,
        release_velocity=release_velocity,
        initial_velocity=initial_velocity,
        beta_variant=beta_variant,
        start_in_equilibrium=start_in_equilibrium,
    )
    decay = math.exp(3.0 * c.alpha * math.pi / (2.0 * c.beta))
    return -decay * ((c.alpha**2 - c.beta**2) * c.cc2 - 2.0 * c.alpha * c.beta * c.cc1)


def paper_max_release_velocity(
    system: SuspendedSystem,
    *,
    amplitude: float,
    frequency: float,
    accel_limit: float | None = None,
    phase: float = 0.0,
    initial_velocity: float = 0.0,
    beta_variant: BetaVariant = "corrected",
    start_in_equilibrium: bool = True,
    gravity: float = STANDARD_GRAVITY,
) -> float:
    """The paper's maximum release velocity, Eq. (30) as printed.

    ``v0_max = -beta (-a_min / exp(3 alpha pi / (2 beta)) + 2 alpha beta cc1)
    / (alpha^2 - beta^2) - alpha cc1 - B1 w`` (plus ``v_init`` when the
    start velocity is not zero). This is the exact inversion of Eq. (29) for
    ``v0`` (module docstring): ``paper_peak_acceleration`` at the returned
    velocity equals ``accel_limit``.

    Parameters
    ----------
    system : SuspendedSystem
        Mass, rope stiffness and rope damping.
    amplitude : float
        Heave amplitude ``A``, m (>= 0).
    frequency : float
        Heave frequency ``f``, Hz (> 0).
    accel_limit : float, optional
        The paper's ``a_min``, m/s2, **negative** (upward). Default
        ``-0.5 * gravity``.
    phase : float, optional
        Heave phase ``phi``, rad (the paper: 0).
    initial_velocity : float, optional
        ``dz1/dt(0)``, m/s (default 0, Eq. (27)).
    beta_variant : {"corrected", "printed"}, optional
        Which ``beta`` to use (see :func:`suspended_response`).
    start_in_equilibrium : bool, optional
        See :func:`suspended_response`; no effect for ``phase = 0``.
    gravity : float, optional
        Gravitational acceleration for the default limit, m/s2.

    Returns
    -------
    float
        Release velocity ``v0``, m/s. It may be negative: then no payout
        meets the limit by the paper's estimate.

    Raises
    ------
    ValueError
        If ``accel_limit`` is not negative, or another argument is out of range.
    """
    gravity = _positive("gravity", gravity)
    a_min = -0.5 * gravity if accel_limit is None else _finite("accel_limit", accel_limit)
    if a_min >= 0.0:
        raise ValueError(f"accel_limit is the paper's a_min and must be negative (upward), got {accel_limit!r}")
    # cc1, B1 do not depend on v0: take them at v0 = 0.
    c = _coefficients(
        system,
        amplitude=amplitude,
        frequency=frequency,
        phase=phase,
        release_velocity=0.0,
        initial_velocity=initial_velocity,
        beta_variant=beta_variant,
        start_in_equilibrium=start_in_equilibrium,
    )
    decay = math.exp(3.0 * c.alpha * math.pi / (2.0 * c.beta))
    alpha, beta = c.alpha, c.beta
    return (
        initial_velocity
        - (-a_min / decay + 2.0 * alpha * beta * c.cc1) / (alpha**2 - beta**2) * beta
        - alpha * c.cc1
        - c.B1 * c.omega
    )


# --------------------------------------------------------------------------- exact peaks
@dataclass(frozen=True)
class PeakAcceleration:
    """Extremes of the closed-form acceleration over a time window.

    Attributes
    ----------
    most_negative : float
        Most negative acceleration (the paper's peak, upward), m/s2.
    time_of_most_negative : float
        When it occurs, s.
    most_positive : float
        Most positive acceleration (downward), m/s2.
    time_of_most_positive : float
        When it occurs, s.
    """

    most_negative: float
    time_of_most_negative: float
    most_positive: float
    time_of_most_positive: float

    @property
    def magnitude(self) -> float:
        """Largest ``|acceleration|``, m/s2."""
        return max(-self.most_negative, self.most_positive)


def _refined_minimum(
    coefficients: _Coefficients, times: NDArray[np.float64], values: NDArray[np.float64], sign: float
) -> tuple[float, float]:
    """Minimum of ``sign * acceleration`` over ``[times[0], times[-1]]``: ``(time, acceleration)``.

    Candidates: the end points and the sampled local minima within 2 % of the
    sampled range of the sampled minimum (the sampling error of a sinusoid
    with 64 points per period is ``1 - cos(pi / 64)`` = 0.12 %); each interior
    candidate is refined to the root of the jerk in its bracket.
    """
    f = sign * values
    interior = np.flatnonzero((f[1:-1] <= f[:-2]) & (f[1:-1] <= f[2:])) + 1
    span = float(np.max(f) - np.min(f))
    threshold = float(np.min(f)) + 0.02 * span
    interior = interior[f[interior] <= threshold]
    if interior.size > 50:
        interior = interior[np.argsort(f[interior])[:50]]
    best_time, best_value = float(times[0]), float(f[0])
    if f[-1] < best_value:
        best_time, best_value = float(times[-1]), float(f[-1])

    def jerk(time: float) -> float:
        return float(coefficients.derivative(np.array([time]), 3)[0])

    def scaled_accel(time: float) -> float:
        return sign * float(coefficients.derivative(np.array([time]), 2)[0])

    for k in interior:
        left, right = float(times[k - 1]), float(times[k + 1])
        j_left, j_right = jerk(left), jerk(right)
        if sign * j_left < 0.0 < sign * j_right:
            time = optimize.brentq(jerk, left, right, xtol=1e-14, rtol=4.0 * np.finfo(float).eps, maxiter=200)
        else:
            result = optimize.minimize_scalar(
                scaled_accel, bounds=(left, right), method="bounded", options={"xatol": 1e-12}
            )
            time = float(result.x)
        value = scaled_accel(time)
        if value > f[k]:  # refinement must never be worse than the sample
            time, value = float(times[k]), float(f[k])
        if value < best_value:
            best_time, best_value = time, value
    return best_time, sign * best_value


def _exact_peak(coefficients: _Coefficients, duration: float, samples_per_period: int) -> PeakAcceleration:
    shortest_period = 2.0 * math.pi / max(coefficients.beta, coefficients.omega)
    count = max(int(math.ceil(duration / shortest_period * samples_per_period)) + 1, 3)
    times = np.linspace(0.0, duration, count)
    values = coefficients.derivative(times, 2)
    t_neg, a_neg = _refined_minimum(coefficients, times, values, 1.0)
    t_pos, a_pos = _refined_minimum(coefficients, times, values, -1.0)
    return PeakAcceleration(a_neg, t_neg, a_pos, t_pos)


def exact_peak_acceleration(
    system: SuspendedSystem,
    *,
    amplitude: float,
    frequency: float,
    phase: float = 0.0,
    release_velocity: float,
    duration: float,
    initial_velocity: float = 0.0,
    start_in_equilibrium: bool = True,
    samples_per_period: int = 64,
) -> PeakAcceleration:
    """Most negative and most positive acceleration of the exact closed form over ``[0, duration]``.

    The acceleration (28) (corrected ``beta``, a solution of the ODE) is
    sampled with ``samples_per_period`` points per period of the faster of the
    transient (``2 pi / beta``) and the heave (``2 pi / w``); the end points
    and the sampled local extrema near the sampled extreme are then refined
    to the root of the analytic jerk with Brent's method (``xtol`` 1e-14 s).
    Accuracy: the peak time to about 1e-12 s and so the peak value (error
    quadratic in the time error at an interior extremum) to rounding,
    about 1e-13 relative.

    Parameters
    ----------
    system : SuspendedSystem
        Mass, rope stiffness and rope damping.
    amplitude : float
        Heave amplitude ``A``, m (>= 0).
    frequency : float
        Heave frequency ``f``, Hz (> 0).
    phase : float, optional
        Heave phase ``phi``, rad.
    release_velocity : float
        Winch payout rate ``v0``, m/s.
    duration : float
        Length of the window (the lowering), s (> 0).
    initial_velocity : float, optional
        ``dz1/dt(0)``, m/s (default 0).
    start_in_equilibrium : bool, optional
        See :func:`suspended_response`.
    samples_per_period : int, optional
        Sampling density before refinement (>= 16).

    Returns
    -------
    PeakAcceleration
        Extremes (m/s2) and their times (s). The value at ``t = 0`` counts:
        the abrupt start gives ``z1''(0) = A3 (U'(0) - v_init)``.
    """
    duration = _positive("duration", duration)
    if int(samples_per_period) != samples_per_period or samples_per_period < 16:
        raise ValueError(f"samples_per_period must be an integer >= 16, got {samples_per_period!r}")
    coefficients = _coefficients(
        system,
        amplitude=amplitude,
        frequency=frequency,
        phase=phase,
        release_velocity=release_velocity,
        initial_velocity=initial_velocity,
        beta_variant="corrected",
        start_in_equilibrium=start_in_equilibrium,
    )
    return _exact_peak(coefficients, duration, int(samples_per_period))


def exact_max_release_velocity(
    system: SuspendedSystem,
    *,
    amplitude: float,
    frequency: float,
    phase: float = 0.0,
    accel_limit: float | None = None,
    duration: float,
    two_sided: bool = True,
    initial_velocity: float = 0.0,
    start_in_equilibrium: bool = True,
    gravity: float = STANDARD_GRAVITY,
) -> float | None:
    """Largest release velocity whose exact peak acceleration stays within the limit.

    The acceleration is affine in ``v0`` at every instant, so the largest
    acceleration over the window is convex in ``v0`` and the smallest is
    concave: the admissible velocities form one interval. Its upper end is
    found with Brent's root finder (``xtol`` 1e-13 m/s) on the limit
    violation, each evaluation being :func:`exact_peak_acceleration`.

    Parameters
    ----------
    system : SuspendedSystem
        Mass, rope stiffness and rope damping.
    amplitude : float
        Heave amplitude ``A``, m (>= 0).
    frequency : float
        Heave frequency ``f``, Hz (> 0).
    phase : float, optional
        Heave phase ``phi``, rad.
    accel_limit : float, optional
        Limit **magnitude**, m/s2 (> 0). Default ``0.5 * gravity``.
    duration : float
        Length of the lowering, s (> 0), the same for every ``v0``.
    two_sided : bool, optional
        True (default): ``|z1''| <= accel_limit``. False: only the most
        negative acceleration counts, ``z1'' >= -accel_limit`` (the paper's
        criterion).
    initial_velocity : float, optional
        ``dz1/dt(0)``, m/s (default 0).
    start_in_equilibrium : bool, optional
        See :func:`suspended_response`.
    gravity : float, optional
        Gravitational acceleration for the default limit, m/s2.

    Returns
    -------
    float or None
        The largest ``v0 >= 0``, m/s, or None if no ``v0 >= 0`` meets the limit.

    Raises
    ------
    ValueError
        If ``accel_limit`` is not positive, or another argument is out of range.
    """
    gravity = _positive("gravity", gravity)
    limit = 0.5 * gravity if accel_limit is None else _finite("accel_limit", accel_limit)
    if limit <= 0.0:
        raise ValueError(f"accel_limit is a magnitude here and must be positive, got {accel_limit!r}")
    duration = _positive("duration", duration)

    def violation(velocity: float) -> float:
        coefficients = _coefficients(
            system,
            amplitude=amplitude,
            frequency=frequency,
            phase=phase,
            release_velocity=velocity,
            initial_velocity=initial_velocity,
            beta_variant="corrected",
            start_in_equilibrium=start_in_equilibrium,
        )
        peak = _exact_peak(coefficients, duration, 64)
        below = -limit - peak.most_negative  # > 0: too much upward acceleration
        if not two_sided:
            return below
        return max(below, peak.most_positive - limit)

    # velocity scale: a v0 step of this size changes the transient by ~ the limit
    scale = limit / system.natural_frequency
    feasible = 0.0
    if violation(0.0) > 0.0:
        # convex violation: bracket its minimum, then minimise it on [0, upper]
        upper = scale
        for _ in range(80):
            if violation(2.0 * upper) > violation(upper):
                break
            upper *= 2.0
        result = optimize.minimize_scalar(
            violation, bounds=(0.0, 2.0 * upper), method="bounded", options={"xatol": 1e-12 * max(1.0, upper)}
        )
        if result.fun > 0.0:
            return None
        feasible = float(result.x)
    upper = max(feasible, 0.0) + scale
    for _ in range(80):
        if violation(upper) > 0.0:
            break
        upper = feasible + 2.0 * (upper - feasible)
    else:  # pragma: no cover - the transient grows without bound in v0
        raise RuntimeError("exact_max_release_velocity: no upper bracket found")
    return float(optimize.brentq(violation, feasible, upper, xtol=1e-13, rtol=4.0 * np.finfo(float).eps))
