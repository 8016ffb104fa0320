"""Maximum release velocity of the suspended equipment (paper section 4, Fig. 4).

Before it lands, the equipment hangs on the rope as a damped one-degree-of-freedom
system (Eq. 22) with the rope stiffness ``K_r = n_r E_r A_r / l_R0`` taken
constant at the initial length (the paper's section 4: "released close to the
installation platform") and the rope damping ``C_r`` of the problem. The winch
starts abruptly at ``v0`` while the crane tip heaves ``A sin(2 pi f t + phi)``;
the equipment starts at rest (paper note 2). The largest ``v0`` for which
the acceleration stays within ``accel_limit_g * g`` is the maximum release
velocity. Three readings are computed:

- the paper's Eq. (30), with the corrected ``beta`` (the damped natural
  frequency) and with the printed one (twice as large, paper note 1):
  :func:`isolator_opt.paper.closed_form.paper_max_release_velocity`;
- the exact maximum of the closed form (24) over the whole window, two-sided
  (``|a| <= limit``: the first, positive transient peak near ``beta t = pi/2``
  binds) and one-sided (``a >= -limit``, the paper's criterion, the trough
  near ``beta t = 3 pi / 2``): :func:`isolator_opt.paper.closed_form.exact_max_release_velocity`.

The window (``duration``)
-------------------------
The default is a **fixed 60 s** (:data:`DEFAULT_DURATION`, the paper's
simulated span), the same for every ``v0``. The alternative, the time to pay
out the clearance ``H0`` at the velocity found, is circular (the velocity
depends on the window) and unbounded as ``v0 -> 0``. It makes no difference
here: the binding peaks are the rope transient of the abrupt start, within
the first second (0.3 s for the paper's rope); a later peak can only bind
where the heave's own forced acceleration ``~ A w^2`` comes near the limit,
and then it matters after a touchdown too (the equipment can lift off). The
report gives the binding time and ``H0 / v0`` so both can be compared.

Nothing here prints. Sign convention: negative acceleration = upward.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..config import Problem
from .closed_form import (
    STANDARD_GRAVITY,
    SuspendedSystem,
    _finite,
    _positive,
    exact_max_release_velocity,
    exact_peak_acceleration,
    paper_max_release_velocity,
)

__all__ = [
    "DEFAULT_DURATION",
    "GRID_VARIANTS",
    "M_PER_MIN",
    "suspended_system",
    "eq30_release_velocity",
    "release_velocity_report",
    "format_release_velocity",
    "numerical_check",
    "release_velocity_grid",
]

DEFAULT_DURATION = 60.0
"""s: the window over which the exact peaks are taken (see the module docstring)."""

M_PER_MIN = 1.0 / 60.0
"""One m/min in m/s."""

GRID_VARIANTS = ("paper-corrected", "paper-printed", "exact", "exact-one-sided")
"""``variant`` of :func:`release_velocity_grid`."""


# --------------------------------------------------------------------------- helpers
def suspended_system(problem: Problem, *, rope_stiffness: float | None = None) -> SuspendedSystem:
    """The suspended system of section 4 for ``problem``.

    Parameters
    ----------
    problem : Problem
        Total mass ``m1 + m2 + m3`` (kg), rope ``n_r E_r A_r / l_R0`` (N/m) and
        rope damping ``C_r`` (N s/m).
    rope_stiffness : float, optional
        Override of ``K_r``, N/m.

    Returns
    -------
    SuspendedSystem
    """
    stiffness = problem.rope_stiffness_initial if rope_stiffness is None else rope_stiffness
    return SuspendedSystem(problem.total_mass, stiffness, problem.rope.damping)


def eq30_release_velocity(
    total_mass: Any,
    rope_stiffness: Any,
    rope_damping: Any,
    amplitude: Any,
    frequency: Any,
    *,
    phase: float = 0.0,
    accel_limit: float = 0.5 * STANDARD_GRAVITY,
    beta_variant: str = "corrected",
    xp: Any = np,
) -> Any:
    """Eq. (30) as one expression, for NumPy arrays (broadcast) or CasADi symbols.

    The same chain as :func:`isolator_opt.paper.closed_form.paper_max_release_velocity`
    (equilibrium start, ``dz1/dt(0) = 0``), written with ``xp.sqrt`` and
    ``xp.exp`` only so that it evaluates a whole Fig. 4 grid at once
    (``xp=numpy``) or gives IPOPT exact derivatives (``xp=casadi``).

    Parameters
    ----------
    total_mass, rope_stiffness, rope_damping : array_like or casadi.SX/MX
        ``M`` (kg), ``K_r`` (N/m), ``C_r`` (N s/m); underdamped.
    amplitude, frequency : array_like or casadi.SX/MX
        Heave amplitude ``A`` (m) and frequency ``f`` (Hz).
    phase : float
        Heave phase ``phi``, rad.
    accel_limit : float
        Limit **magnitude**, m/s2 (the paper's ``a_min = -accel_limit``).
    beta_variant : {"corrected", "printed"}
    xp : module
        ``numpy`` or ``casadi``.

    Returns
    -------
    array or casadi expression
        ``(v0)_max``, m/s (negative: no payout meets the limit by Eq. 29).
    """
    if beta_variant not in ("corrected", "printed"):
        raise ValueError(f"beta_variant must be 'corrected' or 'printed', got {beta_variant!r}")
    a3 = rope_damping / total_mass
    a4 = rope_stiffness / total_mass
    root = xp.sqrt(4.0 * a4 - a3**2)
    beta = root / 2.0 if beta_variant == "corrected" else root
    omega = 2.0 * math.pi * frequency
    cos_phi, sin_phi = math.cos(phase), math.sin(phase)
    p = amplitude * (a4 * cos_phi - a3 * omega * sin_phi)
    q = amplitude * (a4 * sin_phi + a3 * omega * cos_phi)
    detuning = a4 - omega**2
    denominator = detuning**2 + (a3 * omega) ** 2
    b1 = (p * detuning + q * a3 * omega) / denominator
    b2 = (q * detuning - p * a3 * omega) / denominator
    b0 = -amplitude * sin_phi
    alpha = -a3 / 2.0
    cc1 = -(b2 + b0)
    decay = xp.exp(3.0 * alpha * math.pi / (2.0 * beta))
    return -(accel_limit / decay + 2.0 * alpha * beta * cc1) / (alpha**2 - beta**2) * beta - alpha * cc1 - b1 * omega


# --------------------------------------------------------------------------- report
def _binding(system: SuspendedSystem, velocity: float | None, two_sided: bool, kw: dict[str, Any]) -> dict | None:
    if velocity is None:
        return None
    peak = exact_peak_acceleration(system, release_velocity=velocity, **kw)
    if two_sided and peak.most_positive >= -peak.most_negative:
        return {"value": peak.most_positive, "time": peak.time_of_most_positive, "sign": "+"}
    return {"value": peak.most_negative, "time": peak.time_of_most_negative, "sign": "-"}


def _velocity_entry(value: float | None) -> dict[str, float | None]:
    return {"m_per_s": value, "m_per_min": None if value is None else value / M_PER_MIN}


def release_velocity_report(
    problem: Problem,
    *,
    frequency: float,
    amplitude: float,
    phase: float = 0.0,
    accel_limit_g: float = 0.5,
    duration: float | None = None,
) -> dict[str, Any]:
    """The maximum release velocity of ``problem``'s suspended equipment, every reading.

    Parameters
    ----------
    problem : Problem
        Mass and rope (``K_r`` at ``l_R0``, ``C_r``); its sea and payout are not used.
    frequency : float
        Heave frequency ``f``, Hz (> 0).
    amplitude : float
        Heave amplitude ``A``, m (>= 0).
    phase : float, optional
        Heave phase ``phi``, rad (the paper: 0).
    accel_limit_g : float, optional
        Limit on the acceleration magnitude in units of ``g`` (the paper: 0.5).
    duration : float, optional
        Window of the exact peaks, s. Default :data:`DEFAULT_DURATION` (60 s,
        fixed; module docstring).

    Returns
    -------
    dict
        Plain data, SI and m/min:

        - ``inputs``: frequency (Hz), amplitude (m), phase (rad),
          accel_limit_g, accel_limit (m/s2), duration (s);
        - ``system``: total_mass (kg), rope_stiffness K_r (N/m), rope_damping
          C_r (N s/m), natural_frequency (rad/s and Hz), damping_ratio,
          beta_corrected and beta_printed (rad/s);
        - ``paper_corrected``, ``paper_printed``: Eq. (30) ``m_per_s`` and
          ``m_per_min`` (negative: no payout meets the limit by Eq. 29), and
          ``exact_peak_at_this_velocity``: the exact extremes (m/s2) of the
          closed form at that velocity (where the paper's estimate is off);
        - ``exact_two_sided``, ``exact_one_sided``: ``m_per_s``, ``m_per_min``
          (None where no ``v0 >= 0`` meets the limit), ``binding_peak``
          (value m/s2, time s, sign ``"+"`` or ``"-"``) and
          ``time_to_pay_out_clearance`` ``H0 / v0`` (s).
    """
    frequency = _positive("frequency", frequency)
    amplitude = _finite("amplitude", amplitude)
    if amplitude < 0.0:
        raise ValueError(f"amplitude must be >= 0, got {amplitude!r}")
    phase = _finite("phase", phase)
    limit = _positive("accel_limit_g", accel_limit_g) * STANDARD_GRAVITY
    duration = DEFAULT_DURATION if duration is None else _positive("duration", duration)
    system = suspended_system(problem)
    sea = {"amplitude": amplitude, "frequency": frequency, "phase": phase}
    peak_kw = {**sea, "duration": duration}
    report: dict[str, Any] = {
        "inputs": {
            "frequency": frequency,
            "amplitude": amplitude,
            "phase": phase,
            "accel_limit_g": float(accel_limit_g),
            "accel_limit": limit,
            "duration": duration,
        },
        "system": {
            "total_mass": system.total_mass,
            "rope_stiffness": system.rope_stiffness,
            "rope_damping": system.rope_damping,
            "natural_frequency": system.natural_frequency,
            "natural_frequency_hz": system.natural_frequency / (2.0 * math.pi),
            "damping_ratio": system.damping_ratio,
            "beta_corrected": system.beta("corrected"),
            "beta_printed": system.beta("printed"),
        },
    }
    for variant in ("corrected", "printed"):
        v = paper_max_release_velocity(system, accel_limit=-limit, beta_variant=variant, **sea)  # type: ignore[arg-type]
        entry: dict[str, Any] = _velocity_entry(v)
        if v >= 0.0:
            peak = exact_peak_acceleration(system, release_velocity=v, **peak_kw)
            entry["exact_peak_at_this_velocity"] = {
                "most_negative": peak.most_negative,
                "time_of_most_negative": peak.time_of_most_negative,
                "most_positive": peak.most_positive,
                "time_of_most_positive": peak.time_of_most_positive,
            }
        else:
            entry["exact_peak_at_this_velocity"] = None
        report[f"paper_{variant}"] = entry
    clearance = problem.platform.initial_clearance
    for name, two_sided in (("exact_two_sided", True), ("exact_one_sided", False)):
        v = exact_max_release_velocity(system, accel_limit=limit, duration=duration, two_sided=two_sided, **sea)
        entry = _velocity_entry(v)
        entry["binding_peak"] = _binding(system, v, two_sided, peak_kw)
        entry["time_to_pay_out_clearance"] = None if not v else clearance / v
        report[name] = entry
    return report


def format_release_velocity(report: dict[str, Any]) -> str:
    """A short human table of :func:`release_velocity_report`."""
    i, s = report["inputs"], report["system"]
    lines = [
        f"maximum release velocity: heave {i['amplitude']:g} m at {i['frequency']:g} Hz, phase {i['phase']:g} rad, "
        f"limit {i['accel_limit_g']:g} g = {i['accel_limit']:.3f} m/s2, window {i['duration']:g} s",
        f"suspended system: M {s['total_mass'] / 1e3:.1f} t, K_r {s['rope_stiffness']:.4g} N/m, "
        f"C_r {s['rope_damping']:.4g} N s/m, natural frequency {s['natural_frequency']:.3f} rad/s "
        f"({s['natural_frequency_hz']:.3f} Hz), damping ratio {100 * s['damping_ratio']:.2f} %",
        "",
        f"{'reading':<34} {'m/s':>9} {'m/min':>9}  binding peak",
    ]

    def number(x: float | None, fmt: str) -> str:
        return "-" if x is None else format(x, fmt)

    for key, label in (
        ("paper_corrected", "Eq. (30), corrected beta"),
        ("paper_printed", "Eq. (30), printed beta"),
        ("exact_two_sided", "exact, |a| <= limit"),
        ("exact_one_sided", "exact, a >= -limit (paper's test)"),
    ):
        e = report[key]
        if "binding_peak" in e:
            b = e["binding_peak"]
            note = "not feasible for any v0 >= 0" if b is None else f"{b['value']:+.3f} m/s2 at {b['time']:.3f} s"
        else:
            p = e["exact_peak_at_this_velocity"]
            note = (
                "negative: not feasible by Eq. (29)"
                if p is None
                else f"(exact extremes there: {p['most_negative']:+.3f} / {p['most_positive']:+.3f} m/s2)"
            )
        lines.append(f"{label:<34} {number(e['m_per_s'], '9.4f')} {number(e['m_per_min'], '9.2f')}  {note}")
    return "\n".join(lines)


# --------------------------------------------------------------------------- numerical check
def numerical_check(
    problem: Problem,
    *,
    frequency: float,
    amplitude: float,
    release_velocity: float,
    phase: float = 0.0,
    duration: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    tolerance: float = 0.01,
) -> dict[str, Any]:
    """Peak accelerations of the closed form against a direct integration of Eq. (22).

    Eq. (22) is integrated as written, ``M z1'' = M g - K_r (r + z1 - U) - C_r
    (z1' - U')`` with the static elongation ``r = M g / K_r``, ``U = u(t) -
    u(0)`` (equilibrium start), ``z1(0) = z1'(0) = 0``, by ``solve_ivp``
    (DOP853, ``rtol``, ``atol``, at most 1/50 of the faster period per step).
    Its acceleration (the right-hand side) is sampled at 1/400 of the faster
    period on the dense output and each extreme refined on the samples next
    to it (bounded Brent). The closed form's extremes are
    :func:`isolator_opt.paper.closed_form.exact_peak_acceleration`.

    Parameters
    ----------
    problem : Problem
        Mass and rope (see :func:`suspended_system`).
    frequency, amplitude, release_velocity, phase : float
        Hz, m, m/s, rad.
    duration : float, optional
        Window, s (default :data:`DEFAULT_DURATION`).
    rtol, atol : float
        Integrator tolerances.
    tolerance : float
        Relative agreement required of both extremes (the issue: 1 %).

    Returns
    -------
    dict
        ``closed_form`` and ``numerical``: most_negative, time_of_most_negative,
        most_positive, time_of_most_positive (m/s2, s); ``relative_difference``
        of both extremes; ``agrees`` (both within ``tolerance``); ``solver``
        (method, rtol, atol, steps, success).
    """
    from scipy import integrate, optimize

    frequency = _positive("frequency", frequency)
    duration = DEFAULT_DURATION if duration is None else _positive("duration", duration)
    system = suspended_system(problem)
    mass, stiffness, damping = system.total_mass, system.rope_stiffness, system.rope_damping
    g = STANDARD_GRAVITY
    static = mass * g / stiffness
    omega = 2.0 * math.pi * frequency

    def accel(t: Any, z: Any, dz: Any) -> Any:
        u = amplitude * (np.sin(omega * t + phase) - math.sin(phase)) + release_velocity * t
        du = amplitude * omega * np.cos(omega * t + phase) + release_velocity
        return g - (stiffness * (static + z - u) + damping * (dz - du)) / mass

    period = 2.0 * math.pi / max(system.natural_frequency, omega)
    solution = integrate.solve_ivp(
        lambda t, y: [y[1], accel(t, y[0], y[1])],
        (0.0, duration),
        [0.0, 0.0],
        method="DOP853",
        rtol=rtol,
        atol=atol,
        dense_output=True,
        max_step=period / 50.0,
    )
    t = np.linspace(0.0, duration, int(math.ceil(duration / period * 400)) + 1)
    z, dz = solution.sol(t)
    a = accel(t, z, dz)

    def extreme(sign: float) -> tuple[float, float]:
        k = int(np.argmin(sign * a))
        if 0 < k < t.size - 1:
            res = optimize.minimize_scalar(
                lambda s: sign * float(accel(s, *solution.sol(s))),
                bounds=(t[k - 1], t[k + 1]),
                method="bounded",
                options={"xatol": 1e-12},
            )
            if res.fun < sign * a[k]:  # res.fun is sign * acceleration
                return float(res.x), float(res.fun) * sign
        return float(t[k]), float(a[k])

    tn, an = extreme(1.0)
    tp, ap = extreme(-1.0)
    exact = exact_peak_acceleration(
        system,
        amplitude=amplitude,
        frequency=frequency,
        phase=phase,
        release_velocity=release_velocity,
        duration=duration,
    )
    rel_neg = abs(an - exact.most_negative) / max(abs(exact.most_negative), 1e-300)
    rel_pos = abs(ap - exact.most_positive) / max(abs(exact.most_positive), 1e-300)
    return {
        "inputs": {
            "frequency": frequency,
            "amplitude": amplitude,
            "phase": phase,
            "release_velocity": release_velocity,
            "duration": duration,
        },
        "closed_form": {
            "most_negative": exact.most_negative,
            "time_of_most_negative": exact.time_of_most_negative,
            "most_positive": exact.most_positive,
            "time_of_most_positive": exact.time_of_most_positive,
        },
        "numerical": {
            "most_negative": an,
            "time_of_most_negative": tn,
            "most_positive": ap,
            "time_of_most_positive": tp,
        },
        "relative_difference": {"most_negative": rel_neg, "most_positive": rel_pos},
        "tolerance": tolerance,
        "agrees": bool(solution.success and rel_neg <= tolerance and rel_pos <= tolerance),
        "solver": {
            "method": "DOP853",
            "rtol": rtol,
            "atol": atol,
            "steps": int(solution.t.size - 1),
            "success": bool(solution.success),
        },
    }


# --------------------------------------------------------------------------- Fig. 4 grid
def _as_vector(name: str, values: ArrayLike, *, positive: bool) -> NDArray[np.float64]:
    array = np.asarray(values, dtype=float)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    if positive and not np.all(array > 0.0):
        raise ValueError(f"{name} must all be > 0")
    if not positive and not np.all(array >= 0.0):
        raise ValueError(f"{name} must all be >= 0")
    return array


class _Basis:
    """Acceleration and jerk of the closed form (24), split as ``a(t) = A h_f(t) + v0 g(t)``.

    With ``dz1/dt(0) = 0`` and the equilibrium start every coefficient but
    ``cc2`` is proportional to the amplitude ``A``, and ``cc2`` is affine in
    ``v0`` with slope ``-1 / beta``: ``g`` (the response to ``v0``) does not
    depend on the heave at all.
    """

    def __init__(self, system: SuspendedSystem, phase: float) -> None:
        self.a3, self.a4 = system.damping_rate, system.stiffness_rate
        self.alpha = -self.a3 / 2.0
        self.beta = system.beta("corrected")
        self.lam = complex(self.alpha, self.beta)
        self.phase = phase

    def g(self, t: NDArray[np.float64], order: int) -> NDArray[np.float64]:
        return np.real((1j / self.beta) * self.lam**order * np.exp(self.lam * t))

    def unit_coefficients(self, frequency: float) -> tuple[complex, complex, float]:
        """``(cc1 - i cc2_0)`` and ``(B2 - i B1)`` per metre of amplitude, and ``w``."""
        a3, a4, omega, phase = self.a3, self.a4, 2.0 * math.pi * frequency, self.phase
        p = a4 * math.cos(phase) - a3 * omega * math.sin(phase)
        q = a4 * math.sin(phase) + a3 * omega * math.cos(phase)
        detuning = a4 - omega**2
        denominator = detuning**2 + (a3 * omega) ** 2
        b1 = (p * detuning + q * a3 * omega) / denominator
        b2 = (q * detuning - p * a3 * omega) / denominator
        cc1 = -(b2 - math.sin(phase))
        cc2 = (-self.alpha * cc1 - b1 * omega) / self.beta
        return complex(cc1, -cc2), complex(b2, -b1), omega

    def h(self, t: NDArray[np.float64], order: int, coefficients: tuple[complex, complex, float]) -> NDArray:
        transient, forced, omega = coefficients
        return np.real(transient * self.lam**order * np.exp(self.lam * t)) + np.real(
            forced * (1j * omega) ** order * np.exp(1j * omega * t)
        )


def _refine_bound(
    basis: _Basis,
    coefficients: tuple[complex, complex, float],
    amplitudes: NDArray[np.float64],
    limit_on_side: NDArray[np.float64],
    left: NDArray[np.float64],
    right: NDArray[np.float64],
    sign: float,
) -> NDArray[np.float64]:
    """Extremum of ``b(t) = (c - A h(t)) / g(t)`` in ``[left, right]`` (``sign`` +1: minimum).

    Bisection on the sign of ``b'``, whose numerator is
    ``N = -A h'(t) g(t) - (c - A h(t)) g'(t)``; 60 halvings of a bracket of
    two sampling steps leave the time to rounding. Where ``N`` does not
    change sign the bracket holds no interior extremum and ``nan`` is
    returned (the caller keeps the sample).
    """

    def numerator(t: NDArray[np.float64]) -> NDArray[np.float64]:
        g0, g1 = basis.g(t, 2), basis.g(t, 3)
        h0, h1 = basis.h(t, 2, coefficients), basis.h(t, 3, coefficients)
        return sign * (-amplitudes * h1 * g0 - (limit_on_side - amplitudes * h0) * g1)

    lo, hi = left.copy(), right.copy()
    n_lo, n_hi = numerator(lo), numerator(hi)
    ok = (n_lo <= 0.0) & (n_hi >= 0.0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        n_mid = numerator(mid)
        up = n_mid >= 0.0
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    t = 0.5 * (lo + hi)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = (limit_on_side - amplitudes * basis.h(t, 2, coefficients)) / basis.g(t, 2)
    return np.where(ok, value, np.nan)


def _exact_grid(
    system: SuspendedSystem,
    amplitudes: NDArray[np.float64],
    frequencies: NDArray[np.float64],
    *,
    phase: float,
    limit: float,
    duration: float,
    two_sided: bool,
) -> NDArray[np.float64]:
    """Exact maximum release velocity on the grid, vectorised over the amplitudes.

    At every instant the acceleration is ``A h(t) + v0 g(t)``, so ``|a| <=
    limit`` is an interval of ``v0`` at each ``t``: where ``g > 0``,
    ``(-limit - A h) / g <= v0 <= (limit - A h) / g``, mirrored where ``g < 0``.
    The admissible ``v0`` are the intersection over the window: the smallest
    upper bound and the largest lower bound, taken on samples (64 per period of
    the faster of the transient and the heave) and refined to the stationary
    point of the bound between its neighbours (:func:`_refine_bound`), for
    every sampled local extremum within 2 % of the sampled extreme. The
    answer is the smallest upper bound if it is >= max(largest lower bound, 0),
    else NaN; the same definition as
    :func:`isolator_opt.paper.closed_form.exact_max_release_velocity`.
    """
    basis = _Basis(system, phase)
    out = np.full((amplitudes.size, frequencies.size), np.nan)
    g_t_cache: dict[int, tuple[NDArray, NDArray]] = {}
    amps = amplitudes[:, None]
    for j, frequency in enumerate(frequencies):
        period = 2.0 * math.pi / max(basis.beta, 2.0 * math.pi * frequency)
        count = max(int(math.ceil(duration / period * 64)) + 1, 3)
        if count not in g_t_cache:
            t_grid = np.linspace(0.0, duration, count)
            g_t_cache[count] = (t_grid, basis.g(t_grid, 2))
        t, g = g_t_cache[count]
        coefficients = basis.unit_coefficients(float(frequency))
        a0 = amps * basis.h(t, 2, coefficients)[None, :]
        positive, negative = g > 0.0, g < 0.0
        safe = np.where(g != 0.0, g, 1.0)
        inf = np.inf
        # the side whose limit bounds v0 from above / from below at each t
        c_up = np.where(positive, limit, -limit) if two_sided else np.full_like(g, -limit)
        c_lo = np.where(positive, -limit, limit) if two_sided else np.full_like(g, -limit)
        upper = np.where(positive | negative, (c_up - a0) / safe, inf)
        lower = np.where(positive | negative, (c_lo - a0) / safe, -inf)
        if not two_sided:
            upper = np.where(positive, inf, upper)
            lower = np.where(negative, -inf, lower)
        # instants with g == 0: the limit must hold whatever v0
        zero = ~(positive | negative)
        if np.any(zero):
            bad_zero = ((a0 < -limit) | ((a0 > limit) if two_sided else False)) & zero[None, :]
            broken = np.any(bad_zero, axis=1)
        else:
            broken = np.zeros(amplitudes.size, dtype=bool)
        best = []
        scale = limit / basis.beta  # m/s: a v0 step of this size moves the transient by ~ the limit
        for bound, c_side, sign in ((upper, c_up, 1.0), (lower, c_lo, -1.0)):
            f = sign * bound  # minimise f row by row
            sampled = np.min(f, axis=1)
            # candidates: interior local minima of the samples within 2 % (of the velocity scale or the
            # value) of the sampled minimum; the sampling error (64 points per period) is about 0.1 %, so
            # a minimum that only refinement reveals as the lowest is among them (several nearly equal
            # transient peaks when the rope is lightly damped)
            threshold = sampled + 0.02 * np.maximum(np.abs(sampled), scale)
            local = (f[:, 1:-1] <= f[:, :-2]) & (f[:, 1:-1] <= f[:, 2:]) & (f[:, 1:-1] <= threshold[:, None])
            rows, ks = np.nonzero(local)
            ks = ks + 1
            value = sampled.copy()
            if rows.size:
                refined = _refine_bound(basis, coefficients, amplitudes[rows], c_side[ks], t[ks - 1], t[ks + 1], sign)
                refined = np.where(np.isfinite(refined), sign * refined, np.inf)
                np.minimum.at(value, rows, refined)
            best.append(sign * value)
        v_up, v_lo = best
        feasible = np.isfinite(v_up) & (v_up >= np.maximum(v_lo, 0.0)) & ~broken
        out[:, j] = np.where(feasible, v_up, np.nan)
    return out


def release_velocity_grid(
    problem: Problem,
    amplitudes: ArrayLike,
    frequencies: ArrayLike,
    *,
    variant: str,
    phase: float = 0.0,
    accel_limit_g: float = 0.5,
    duration: float | None = None,
) -> NDArray[np.float64]:
    """Maximum release velocity over an amplitude x frequency grid (the paper's Fig. 4).

    Parameters
    ----------
    problem : Problem
        Mass and rope (see :func:`suspended_system`).
    amplitudes : array_like
        Heave amplitudes, m (1-D, finite, >= 0).
    frequencies : array_like
        Heave frequencies, Hz (1-D, finite, > 0).
    variant : {"paper-corrected", "paper-printed", "exact", "exact-one-sided"}
        Eq. (30) with either ``beta`` (vectorised, :func:`eq30_release_velocity`),
        or the exact maximum of the closed form, two-sided ``|a| <= limit`` or
        one-sided ``a >= -limit`` (vectorised over amplitudes, see
        :func:`_exact_grid`; it agrees with
        :func:`isolator_opt.paper.closed_form.exact_max_release_velocity` to about
        1e-12 relative).
    phase : float, optional
        Heave phase, rad.
    accel_limit_g : float, optional
        Limit magnitude in ``g``.
    duration : float, optional
        Window of the exact variants, s (default :data:`DEFAULT_DURATION`).

    Returns
    -------
    ndarray, shape (len(amplitudes), len(frequencies))
        ``[i, j]`` for amplitude ``i`` and frequency ``j``, m/s. NaN where no
        ``v0 >= 0`` meets the limit (for Eq. 30: where it is negative). Never inf.

    Raises
    ------
    ValueError
        Unknown variant, non-finite or out-of-range inputs.
    """
    if variant not in GRID_VARIANTS:
        raise ValueError(f"variant must be one of {GRID_VARIANTS}, got {variant!r}")
    amps = _as_vector("amplitudes", amplitudes, positive=False)
    freqs = _as_vector("frequencies", frequencies, positive=True)
    phase = _finite("phase", phase)
    limit = _positive("accel_limit_g", accel_limit_g) * STANDARD_GRAVITY
    duration = DEFAULT_DURATION if duration is None else _positive("duration", duration)
    system = suspended_system(problem)
    if variant.startswith("paper-"):
        v = eq30_release_velocity(
            system.total_mass,
            system.rope_stiffness,
            system.rope_damping,
            amps[:, None],
            freqs[None, :],
            phase=phase,
            accel_limit=limit,
            beta_variant=variant.removeprefix("paper-"),
        )
        v = np.asarray(v, dtype=float)
        return np.where(np.isfinite(v) & (v >= 0.0), v, np.nan)
    return _exact_grid(system, amps, freqs, phase=phase, limit=limit, duration=duration, two_sided=(variant == "exact"))
