"""Locating the hybrid method's events on the integrator itself (not on its interpolant).

A sign change of an event function over an accepted Radau step is located on
the step's dense output (Illinois regula falsi), then refined by Newton
iterations on re-integrations from the step's start, so that the event state
is an integrator step end.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.integrate import Radau

from ...errors import SolverError
from .equations import CONTACT_GAP, Segment


def locate_crossing(fun, t_a: float, t_b: float, tol: float) -> float:
    """First time in ``(t_a, t_b]`` with ``fun <= 0``, given ``fun(t_a) > 0 >= fun(t_b)``, to ``tol``.

    Illinois (modified regula falsi) with a bisection guard; returns the end
    of the final bracket on the crossed side.
    """
    g_a, g_b = fun(t_a), fun(t_b)
    side = 0
    for _ in range(200):
        width = t_b - t_a
        if width <= tol:
            break
        t_m = t_b - g_b * width / (g_b - g_a) if g_b != g_a else 0.5 * (t_a + t_b)
        if not (t_a + 0.01 * width < t_m < t_b - 0.01 * width) and width > 1e3 * tol:
            t_m = 0.5 * (t_a + t_b)
        t_m = min(max(t_m, t_a + 0.5 * tol), t_b - 0.5 * tol)
        g_m = fun(t_m)
        if g_m > 0:
            t_a, g_a = t_m, g_m
            if side == -1:
                g_b *= 0.5
            side = -1
        else:
            t_b, g_b = t_m, g_m
            if side == 1:
                g_a *= 0.5
            side = 1
    return t_b


class EventFunctions:
    """The event functions of one segment, each oriented to cross from > 0 to <= 0.

    Inactive contact j: ``Phi_j - threshold_j``, the threshold 0 once the
    contact is armed (it has been open by more than :data:`CONTACT_GAP` at a
    step end), before that :data:`CONTACT_GAP` below ``min(0, Phi_j)`` at the
    start of the segment (a contact just released does not re-trigger on its
    own residual, and one that starts the segment penetrated still triggers
    if it penetrates further). Active j: ``lambda_j`` against a threshold of
    ``force_tol`` below ``min(0, lambda_j)`` at the start. Rope: ``+-e`` and,
    while ``e > 0``, ``+-(K_r e + C_r e')``.
    """

    def __init__(
        self,
        segment: Segment,
        t: float,
        y: np.ndarray,
        rope_taut: bool,
        clip_on: bool,
        rope_damping: bool,
        force_tol: float,
    ) -> None:
        self.segment = segment
        active = segment.active
        lam, phi, _, _ = segment.probe(t, y)
        self.armed = {j: bool(phi[j] > CONTACT_GAP) for j in range(6) if j not in active}
        self.phi_floor = {j: min(0.0, float(phi[j])) - CONTACT_GAP for j in self.armed}
        self.lam_floor = {j: min(0.0, float(lam[j])) - force_tol for j in active}
        self.rope_sign = 1.0 if rope_taut else -1.0
        self.clip_sign = 1.0 if clip_on else -1.0
        self.labels: list[tuple[str, int]] = [("contact", j) for j in range(6) if j not in active]
        self.labels += [("release", j) for j in active]
        self.labels += [("rope", -1)]
        if rope_damping:
            self.labels += [("rope_clip", -1)]

    def values(self, t: float, y: np.ndarray, arm: bool = False) -> np.ndarray:
        lam, phi, e, rope_law = self.segment.probe(t, y)
        if arm:
            for j, armed in self.armed.items():
                self.armed[j] = armed or bool(phi[j] > CONTACT_GAP)
        out = np.empty(len(self.labels))
        for n, (kind, j) in enumerate(self.labels):
            if kind == "contact":
                out[n] = phi[j] - (0.0 if self.armed[j] else self.phi_floor[j])
            elif kind == "release":
                out[n] = lam[j] - self.lam_floor[j]
            elif kind == "rope":
                out[n] = self.rope_sign * e
            else:  # the rope law's sign matters only while the rope is elongated
                out[n] = self.clip_sign * rope_law if e > 0 else abs(rope_law) + 1.0
        return out


def radau(segment: Segment, t0: float, y0: np.ndarray, t1: float, rtol: float, atol: float, **kw: Any) -> Radau:
    """scipy's Radau on ``segment``'s right-hand side with its CasADi Jacobian, from ``(t0, y0)`` to ``t1``."""
    return Radau(segment.fun, t0, y0, t1, rtol=rtol, atol=atol, jac=segment.jac, **kw)


def reintegrate(
    segment: Segment, t0: float, y0: np.ndarray, t1: float, rtol: float, atol: float, first: float
) -> tuple[np.ndarray, int]:
    """Integrate from ``(t0, y0)`` to exactly ``t1``: a step end, not an interpolant."""
    solver = radau(segment, t0, y0, t1, rtol, atol, first_step=min(first, t1 - t0))
    steps = 0
    while solver.status == "running":
        msg = solver.step()
        steps += 1
        if solver.status == "failed":
            raise SolverError(
                f"hybrid: Radau failed re-integrating to an event at t = {t1:.6f} s: {msg}", "RADAU_FAILED"
            )
    return solver.y.copy(), steps


def refine_event(
    ev: EventFunctions,
    k: int,
    dense: Any,
    step: tuple[float, np.ndarray, float, np.ndarray],
    t_e: float,
    rtol: float,
    atol: float,
    tol: float,
) -> tuple[float, np.ndarray, int]:
    """The event time and state on the integrator itself, not on its interpolant.

    Newton on ``g_k(integrate(t_old -> t))`` from the interpolant's root
    ``t_e``, with the slope of ``g_k`` on the interpolant, until the root lies
    within ``tol`` before ``t`` and ``g_k(t) <= 0``. Falls back to the step
    end (where ``g_k <= 0`` holds) if the slope is not negative.
    """
    t_old, y_old, t_new, y_new = step
    h = min(max(1e-3 * (t_e - t_old), 1e-12), 1e-6)
    slope = (ev.values(t_e, dense(t_e))[k] - ev.values(t_e - h, dense(t_e - h))[k]) / h
    steps = 0
    if not slope < 0:
        return t_new, y_new.copy(), 0
    for _ in range(8):
        if t_e >= t_new:
            break
        y_e, n = reintegrate(ev.segment, t_old, y_old, t_e, rtol, atol, t_new - t_old)
        steps += n
        g_e = ev.values(t_e, y_e)[k]
        dt = -g_e / slope
        if g_e <= 0 and -dt <= tol:
            return t_e, y_e, steps
        if g_e > 0:
            dt = max(dt, 0.5 * tol)
        t_e = min(max(t_e + dt, t_old + 0.5 * tol), t_new)
    return t_new, y_new.copy(), steps
