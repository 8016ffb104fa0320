"""Time-varying inputs of the landing model: crane-tip heave and winch payout.

Each input is a small frozen object that fixes the *structure* of the input
(how many wave components, which payout node times) and turns a slice of the
model's parameter vector into CasADi expressions of time. The numbers
themselves (amplitudes, phases, node velocities) live in the parameter
vector, so one built model serves a whole sweep of sea states or an
optimiser that moves the payout velocities. New kinds (a JONSWAP
realisation is a :class:`HarmonicHeave` with many components; a measured
series an interpolant) only need the same three members:
``n_params``, ``parameter_values(section)`` and ``expressions(t, p)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca

from ...config.parameters import Payout, Sea


@dataclass(frozen=True)
class HarmonicHeave:
    """Crane-tip heave ``z_f(t) = sum_k A_k sin(2 pi f_k t + phi_k)`` (m, positive down).

    Parameters (in this order in the slice): amplitudes (m), frequencies (Hz),
    phases (rad), ``n_components`` of each. ``n_components = 0`` is a calm sea.
    """

    n_components: int

    @classmethod
    def for_sea(cls, sea: Sea) -> HarmonicHeave:
        """The input structure that represents ``sea``."""
        return cls(len(sea.components()))

    @property
    def n_params(self) -> int:
        """Length of this input's parameter slice."""
        return 3 * self.n_components

    def parameter_values(self, sea: Sea) -> list[float]:
        """The parameter slice for ``sea`` (amplitudes, frequencies, phases)."""
        comps = sea.components()
        if len(comps) != self.n_components:
            raise ValueError(f"sea has {len(comps)} components, the model was built for {self.n_components}")
        return [c[0] for c in comps] + [c[1] for c in comps] + [c[2] for c in comps]

    def expressions(self, t: Any, p: Any) -> tuple[Any, Any, Any]:
        """Heave ``z_f`` (m), its rate (m/s) and acceleration (m/s2) at time ``t``."""
        n = self.n_components
        zf, dzf, ddzf = 0, 0, 0
        for k in range(n):
            amp, freq, phase = p[k], p[n + k], p[2 * n + k]
            w = 2 * math.pi * freq
            arg = w * t + phase
            zf += amp * ca.sin(arg)
            dzf += amp * w * ca.cos(arg)
            ddzf += -amp * w * w * ca.sin(arg)
        return zf, dzf, ddzf


@dataclass(frozen=True)
class PiecewiseLinearPayout:
    """Winch payout: a piecewise-linear schedule plus feedback of the measured crane-tip heave rate.

    The release velocity is ``v(t) = v_sched(t) + k dz_f/dt(t)``: ``v_sched``
    interpolates linearly between ``(times[k], v_k)`` and is held at the last
    value after the last node; ``k`` (dimensionless) is the heave feedback
    gain (``k = -1`` would cancel the crane-tip motion at the hook, active
    heave compensation; 0 is the paper's open-loop winch). The payout
    ``s(t) = int_0^t v`` is its exact integral, piecewise quadratic plus
    ``k (z_f(t) - z_f(0))``. One node and ``k = 0`` is a constant release
    velocity, as in the paper. The node velocities (m/s) and the gain are
    the parameter slice (in this order), so a payout schedule or a feedback
    gain can be optimised without rebuilding the model.
    """

    times: tuple[float, ...]

    @classmethod
    def for_payout(cls, payout: Payout) -> PiecewiseLinearPayout:
        """The input structure that represents ``payout``."""
        return cls(tuple(float(t) for t in payout.nodes()[0]))

    @property
    def n_params(self) -> int:
        """Length of this input's parameter slice."""
        return len(self.times) + 1

    def parameter_values(self, payout: Payout) -> list[float]:
        """The parameter slice for ``payout``: node release velocities (m/s), then the heave feedback gain."""
        times, velocities = payout.nodes()
        if tuple(float(t) for t in times) != self.times:
            raise ValueError(f"payout node times {times} differ from the model's {self.times}")
        return [float(v) for v in velocities] + [float(payout.heave_feedback_gain)]

    def expressions(self, t: Any, p: Any, heave: tuple[Any, Any] = (0, 0)) -> tuple[Any, Any]:
        """Payout ``s`` (m, from 0 at t = 0) and release velocity ``v`` (m/s) at time ``t``.

        ``heave`` is ``(z_f(t) - z_f(0), dz_f/dt(t))``, what the feedback term reads.
        """
        times = self.times
        s = 0
        v = p[0]
        for k in range(len(times) - 1):
            h = times[k + 1] - times[k]
            tau = ca.fmin(ca.fmax(t - times[k], 0), h)  # time spent inside segment k
            slope = (p[k + 1] - p[k]) / h
            s += p[k] * tau + 0.5 * slope * tau * tau
            v += slope * tau
        s += p[len(times) - 1] * ca.fmax(t - times[-1], 0)
        gain = p[len(times)]
        return s + gain * heave[0], v + gain * heave[1]
