"""Release triggers of a hold-and-release landing: when the winch lets go, read from the crane-tip motion.

A trigger looks at the measured crane-tip heave (m, positive down), its rate
and acceleration, and says at which instant after arming the release starts.
It reads only the motion up to that instant (a trigger is a controller on
board, not an oracle): :func:`rate_crossing` and :func:`band_entry` read the
present samples, :func:`forecast_calm` an autoregressive prediction of the
heave from its own past. Each is exact on the motion it is given (crossings
are found on a fine scan and refined by Brent's method to 1e-10 s), so its
instant is a continuous function of its thresholds between the jumps from one
wave to the next; the winch's speed change that follows is the smooth part
(:mod:`.hold_release`).

A new trigger is a function ``(law, motion, t_arm, t_latest) -> float | None``
registered with :func:`register_trigger`: ``law`` is the ``[payout]``
section, ``motion(t)`` returns the heave and its rate at the times
``t`` (s), ``[t_arm, t_latest]`` is the interval in which it may fire; None
means it did not (the law then releases at ``t_latest``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

Motion = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""``motion(t) -> (z_f, dz_f/dt)`` (m, m/s) at the times ``t`` (s), as arrays."""

Trigger = Callable[[Any, Motion, float, float], "float | None"]

TRIGGERS: dict[str, Trigger] = {}
"""The trigger kinds of ``payout.trigger``, by name."""

SCAN_INTERVAL = 0.02
"""s: the scan on which crossings are looked for before Brent's method refines them (a wave of 2 s period
moves 6 degrees of phase in it: two crossings of one threshold inside one interval need a motion faster
than any wave that a crane vessel heaves with)."""

TIME_TOLERANCE = 1e-10
"""s: how exactly a crossing is located (Brent's method on the motion itself)."""


def register_trigger(name: str) -> Callable[[Trigger], Trigger]:
    """Decorator: make ``fn`` the trigger ``payout.trigger = name``."""

    def add(fn: Trigger) -> Trigger:
        if not name.isidentifier():
            raise TypeError(f"a trigger name must be an identifier, got {name!r}")
        TRIGGERS[name] = fn
        return fn

    return add


def trigger_names() -> tuple[str, ...]:
    """The registered trigger names (what ``payout.trigger`` accepts)."""
    return tuple(TRIGGERS)


def _scan(t_arm: float, t_latest: float) -> np.ndarray:
    n = max(2, int(np.ceil((t_latest - t_arm) / SCAN_INTERVAL)) + 1)
    return np.linspace(t_arm, t_latest, n)


def _root(f: Callable[[float], float], lo: float, hi: float) -> float:
    """The root of ``f`` in ``[lo, hi]`` where ``f(lo) < 0 <= f(hi)`` (Brent)."""
    from scipy.optimize import brentq

    if f(hi) == 0.0:
        return hi
    return float(brentq(f, lo, hi, xtol=TIME_TOLERANCE, rtol=4 * np.finfo(float).eps))


def _scalar(motion: Motion, which: int) -> Callable[[float], float]:
    return lambda t: float(motion(np.array([t]))[which][0])


@register_trigger("none")
def no_trigger(law: Any, motion: Motion, t_arm: float, t_latest: float) -> float | None:
    """Release at arming: the end of the hold plus ``min_wait`` (a timed hold, blind to the sea)."""
    return t_arm


@register_trigger("rate")
def rate_crossing(law: Any, motion: Motion, t_arm: float, t_latest: float) -> float | None:
    """The first crossing after arming of the heave rate through ``trigger_rate`` (m/s, down positive).

    ``trigger_direction = "falling"``: the rate decreasing through the
    threshold (0: the crane tip at its lowest point, about to rise);
    ``"rising"``: increasing through it (0: at its highest, about to fall).
    """
    sign = 1.0 if law.trigger_direction == "rising" else -1.0
    t = _scan(t_arm, t_latest)
    _, rate = motion(t)
    f = sign * (rate - law.trigger_rate)
    # an upward zero crossing of f: below at k - 1, at or above at k (the first after arming)
    ks = np.flatnonzero((f[:-1] < 0) & (f[1:] >= 0))
    if not ks.size:
        return None
    k = int(ks[0])
    g = _scalar(motion, 1)
    return _root(lambda s: sign * (g(s) - law.trigger_rate), float(t[k]), float(t[k + 1]))


def mean_heave(law: Any, motion: Motion, t_arm: float) -> float:
    """m: the crane tip's mean heave over the ``memory`` seconds before arming (what a motion sensor's
    high-pass filter removes; 0 for a sea without drift)."""
    # a uniform grid without its last point: over a whole number of periods the samples of a sinusoid sum to 0
    n = max(2, int(np.ceil(law.memory / SCAN_INTERVAL)))
    t = np.linspace(t_arm - law.memory, t_arm, n, endpoint=False)
    z, _ = motion(t)
    return float(np.mean(z))


@register_trigger("band")
def band_entry(law: Any, motion: Motion, t_arm: float, t_latest: float) -> float | None:
    """The first instant after arming with the heave in ``[band_low, band_high]`` (m from its mean).

    ``band_direction``: ``"up"`` only while the crane tip rises (rate < 0),
    ``"down"`` only while it falls, ``"any"`` either. At arming already in
    the band (and moving the right way): at once.
    """
    z_mean = mean_heave(law, motion, t_arm)
    t = _scan(t_arm, t_latest)
    z, rate = motion(t)
    parts = [lambda z, r: z - z_mean - law.band_low, lambda z, r: law.band_high - (z - z_mean)]
    if law.band_direction == "up":
        parts.append(lambda z, r: -r)
    elif law.band_direction == "down":
        parts.append(lambda z, r: r)
    values = np.array([p(z, rate) for p in parts])
    inside = np.all(values >= 0, axis=0)
    ks = np.flatnonzero(inside)
    if not ks.size:
        return None
    k = int(ks[0])
    if k == 0:
        return t_arm
    # the condition that was last to come true between k - 1 and k sets the instant
    lo, hi = float(t[k - 1]), float(t[k])
    latest = lo
    for i, part in enumerate(parts):
        if values[i, k - 1] < 0:
            latest = max(latest, _root(lambda s, part=part: part(*_point(motion, s)), lo, hi))
    return latest


def _point(motion: Motion, s: float) -> tuple[float, float]:
    z, r = motion(np.array([s]))
    return float(z[0]), float(r[0])


def fit_autoregression(samples: np.ndarray, order: int) -> np.ndarray:
    """Least-squares coefficients ``a`` of ``x_k = sum_i a_i x_(k-i)`` (i = 1..order) on ``samples``.

    The samples are taken about their mean (the caller removes it). A
    minimum-norm solution where the record holds fewer independent motions
    than the order (a sinusoid: two).
    """
    x = np.asarray(samples, dtype=float)
    if x.size <= 2 * order:
        raise ValueError(f"an autoregression of order {order} needs more than {2 * order} samples, got {x.size}")
    rows = np.lib.stride_tricks.sliding_window_view(x, order + 1)
    past, now = rows[:, :-1][:, ::-1], rows[:, -1]  # past[:, i] = x_(k-1-i)
    coef, *_ = np.linalg.lstsq(past, now, rcond=1e-12)
    return coef


def predict(coef: np.ndarray, history: np.ndarray, steps: int) -> np.ndarray:
    """Predictions ``(n_cases, steps)`` of the next samples from ``history`` ``(n_cases, order)`` (oldest first)."""
    order = coef.size
    window = np.array(history, dtype=float, copy=True)
    out = np.empty((window.shape[0], steps))
    for j in range(steps):
        nxt = window[:, ::-1][:, :order] @ coef
        out[:, j] = nxt
        window = np.concatenate([window[:, 1:], nxt[:, None]], axis=1)
    return out


def calm_measure(law: Any, motion: Motion, t_arm: float, t_latest: float) -> tuple[np.ndarray, np.ndarray]:
    """The forecast trigger's signal: decision times ``t_k`` (s) and the predicted largest heave rate (m/s).

    At each ``t_k = t_arm + k forecast_interval``, the autoregression
    (:func:`fit_autoregression`, fitted once on the ``memory`` seconds before
    arming) predicts the heave over the next ``forecast_horizon`` seconds from
    the samples up to ``t_k`` only; the measure is the largest predicted
    |rate| (differences of the predicted samples, the measured one at ``t_k``
    first). Nothing after ``t_k`` is read.
    """
    dt, order = law.forecast_interval, int(law.forecast_order)
    n_fit = int(round(law.memory / dt))
    n_dec = int(np.floor((t_latest - t_arm) / dt + 1e-9)) + 1
    # samples from t_arm - memory to the last decision time, on one grid through t_arm
    k = np.arange(-n_fit, n_dec)
    t = t_arm + k * dt
    z, _ = motion(t)
    mean = float(np.mean(z[: n_fit + 1]))
    x = z - mean
    coef = fit_autoregression(x[: n_fit + 1], order)
    steps = max(1, int(round(law.forecast_horizon / dt)))
    decisions = n_fit + np.arange(n_dec)  # indices of t_k in t
    history = np.stack([x[i - order + 1 : i + 1] for i in decisions])
    future = predict(coef, history, steps)
    path = np.concatenate([x[decisions][:, None], future], axis=1)
    rate = np.max(np.abs(np.diff(path, axis=1)), axis=1) / dt
    return t[decisions], rate


@functools.lru_cache(maxsize=512)
def _calm_measure_cached(
    motion: Motion, t_arm: float, t_latest: float, interval: float, order: int, memory: float, horizon: float
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`calm_measure` by its numbers: the same for every threshold (an optimiser's differences)."""
    law = _ForecastNumbers(interval, order, memory, horizon)
    return calm_measure(law, motion, t_arm, t_latest)


@dataclass(frozen=True)
class _ForecastNumbers:
    forecast_interval: float
    forecast_order: int
    memory: float
    forecast_horizon: float


@register_trigger("forecast")
def forecast_calm(law: Any, motion: Motion, t_arm: float, t_latest: float) -> float | None:
    """The first decision after arming at which the predicted heave rate stays below ``forecast_rate``.

    :func:`calm_measure` on the decision grid; between two decisions the
    instant is interpolated linearly in the measure and delayed by one
    decision interval (the decision at ``t_k`` is only known at ``t_k``), so
    that the instant is continuous in the threshold and never earlier than
    the last sample it read.
    """
    times, measure = _calm_measure_cached(
        motion, t_arm, t_latest, law.forecast_interval, int(law.forecast_order), law.memory, law.forecast_horizon
    )
    width = float(getattr(law, "trigger_width", 0.0))
    if width > 0:
        return _smoothed_instant(times, measure, law.forecast_rate, law.forecast_interval, width, t_latest)
    below = np.flatnonzero(measure <= law.forecast_rate)
    if not below.size:
        return None
    k = int(below[0])
    if k == 0:
        return t_arm
    frac = (measure[k - 1] - law.forecast_rate) / (measure[k - 1] - measure[k])
    return float(min(times[k] + frac * law.forecast_interval, t_latest))


def _smoothed_instant(
    times: np.ndarray, measure: np.ndarray, threshold: float, interval: float, width: float, t_latest: float
) -> float:
    """The forecast's release instant with a logistic switch of ``width`` at ``threshold``: smooth in both.

    Decision ``k`` fires with weight ``s_k = 1 / (1 + exp((m_k - threshold) / width))`` if none before it
    did; the instant is the weighted mean of each decision's exact instant (interpolated as the exact
    trigger does) and of ``t_latest`` for none. It tends to the exact trigger as ``width -> 0``; the
    decisions after the exact one weigh ``prod (1 - s_j)``, vanishing with the width, so the smoothed
    instant reads a little of the future: it is for the optimiser's gradients, never for a reported landing.
    """
    s = 0.5 * (1.0 - np.tanh((measure - threshold) / (2.0 * width)))  # the logistic, overflow-free
    survive = np.concatenate([[1.0], np.cumprod(1.0 - s)[:-1]])
    weight = s * survive
    prev = np.concatenate([[measure[0]], measure[:-1]])
    gap = prev - measure
    frac = np.where(gap > 0, np.clip((prev - threshold) / np.where(gap > 0, gap, 1.0), 0.0, 1.0), 0.0)
    frac[0] = 0.0
    instants = np.minimum(times + frac * interval, t_latest)
    none = max(0.0, 1.0 - float(np.sum(weight)))
    return float(np.sum(weight * instants) + none * t_latest)
