r"""The paper's method: an event-driven hybrid simulation with rigid contacts.

The same bodies, kinematics, forces and inputs as the smooth DAE of
:mod:`isolator_opt.model` (and the same ``derived`` / ``paper`` variants), with
every contact rigid and exact instead of smoothed: the platform under each
plunger, the extension stop that carries a hanging plunger, and the stroke end.
Between events the active contacts are bilateral constraints ``Phi(q) = 0``
solved with Lagrange multipliers and Baumgarte stabilisation (the paper's
Eq. 18-21); at events the active set changes, with an inelastic impact where a
contact closes with a velocity.

Coordinates (z positive down, SI)::

    q = [z1, theta, p_B, p_C]    z1: vertical displacement of the hook point A (m)
                                 theta: rotation about A, positive lowers B (rad)
                                 p_B, p_C: plunger positions (m), absolute, in the
                                 frame of z1; p_i is the body-point position the
                                 plunger reaches with the isolator fully extended,
                                 so that p_i(0) = z_i(0) and delta_i = z_i - p_i
    y = [q, dq/dt]               the 8 ODE states

Body points relative to A (body frame, x right, z down): G = (0, R),
B = (L/2, H), C = (-L/2, H); ``z = z1 + xb sin(theta) + zb cos(theta)``. The
platform top is at ``z_p = max(z_B(0), z_C(0)) + H0`` (clearance ``H0`` under
the lowest fully extended attachment point at t = 0); ``gap_i = z_p - p_i``.

Equations: ``M(q) q'' = F(t, q, q') + G_A(q)^T lambda_A`` with, for the
``derived`` variant, the Lagrangian mass matrix and velocity terms of
:mod:`isolator_opt.model` (built here with CasADi from the same kinematics),
and for ``paper`` the diagonal mass matrix and Eq. (3), (4), (15) as model.py
writes them (rope counted once, plungers from their own force balance,
NOTES 9-10). ``F`` holds gravity, the rope ``F_r = max(0, K_r e + C_r de/dt)``
for ``e >= 0`` (else 0), ``K_r = n E A / l(t)``, and the isolator law
``ISOLATOR_LAWS[law]`` with velocity width 0 (exact ``|v|``): nothing smoothed.

Constraints (six unilateral ``Phi_j(q) >= 0``, each active or not):

=====  =====================  ========================  ======================
j      name                   Phi_j                     multiplier lambda_j >= 0
=====  =====================  ========================  ======================
0, 1   platform B, C          gap_i = z_p - p_i         platform force on the plunger
2, 3   extension stop B, C    delta_i = z_i - p_i       stop force (tension in the leg)
4, 5   stroke end B, C        S - delta_i               stop force (compression)
=====  =====================  ========================  ======================

``J = dPhi/dq`` is the kinematic Jacobian; ``G`` is the direction in which the
multiplier acts as a generalised force: ``G = J`` for ``derived``; for
``paper`` the stops act on the body with the paper's arms ``(H - R)`` of
Eq. (15), as the leg forces do in that variant (``G != J`` only there).

Between events (Eq. 19), for the active set A::

    [ M    -G_A^T ] [ q''      ]   [ F                                          ]
    [ J_A   0     ] [ lambda_A ] = [ -J_A' q' - 2 alpha_B Phi_A' - beta_B^2 Phi_A ]

with the adaptive Baumgarte coefficients of Eq. (20)-(21),
``e1 = log10(rms(Phi_A))``, ``e2 = log10(rms(Phi_A'))``,
``alpha_B = e_n * clip(10 (16 + e2), 0, 100)``, ``beta_B`` the same with ``e1``.

**Reading of e_n.** The paper calls ``e_n`` "the calculation error at time
t_n" and defines it no further. Here it is a gain scale, ``baumgarte_scale``
in 1/s (default 1): with large drift (``e >= -6``) ``alpha_B = beta_B = 100
e_n`` 1/s, a critically damped correction ``Phi'' + 2 alpha Phi' + beta^2 Phi
= 0`` with a time constant of ``1 / (100 e_n)`` s (10 ms by default); the
gains fall linearly in the exponent to 0 at a drift of 1e-16. "At time t_n"
is read as at the start of each integrator step: the gains are evaluated from
``Phi`` and ``Phi'`` of the last accepted state and held over the step, so that
inside a step the right-hand side is smooth and its Jacobian exact. (Gains
that follow ``log10|Phi|`` inside the right-hand side were worse, measured on
the linear K = 2e6 landing, 20 s: drift 8e-9 m and 1e-6 m/s against 2e-10 m
and 2e-8 m/s at e_n = 1; 2113 steps against 1639 at e_n = 10 on the K = 2e5
run.) With the velocity projection at events (below) the drift is the
integrator's, 1e-11 to 1e-8 m, and the results do not depend on ``e_n`` (the
test prints the numbers for 0.1, 1, 10).

**Impacts** (inelastic, Newton's law with zero restitution). When a closed
contact (``Phi_j`` within :data:`CONTACT_GAP` of 0) approaches, the
post-impact velocities solve the impulse equations
``[M -G_I^T; J_I 0][q'+; Lambda] = [M q'-; 0]`` for the impact set I, chosen by
complementarity among the closed contacts: ``Lambda_I >= 0`` and every other
closed contact separating (``J_j q'+ >= 0``), a small linear complementarity
problem solved by enumerating the subsets. Consequences: at a touchdown the
platform stops the plunger alone and its extension stop opens in the same
event (plunger and body are not coupled in M, so the body keeps its velocity:
the isolator starts to compress with the damper force jumping to ``C v``);
when a lifted plunger is caught by its extension stop, plunger and attachment
point move on at their common momentum velocity; at the stroke end the rigid
stop stops the attachment point (its impact velocity is recorded). After every
event the new active set is chosen among the closed contacts that do not
separate faster than :data:`RESTING_SPEED`, by complementarity at the
acceleration level (``lambda_A >= 0``, every inactive closed contact
``Phi_j'' >= 0``; where a multiplier is exactly 0 the contact opens): a
lift-off, the release of an extension stop when the isolator starts to
compress, the release of a stroke end. A residual rate of an active contact
(below :data:`RESTING_SPEED`) is then projected out by the same impulse
equations on the new active set.

**Events**: a contact ``Phi_j`` reaching 0 from above (touchdown, extension
stop engaged, stroke end reached); an active multiplier reaching 0 from above
(lift-off, stop released); the rope elongation ``e`` crossing 0 (slack /
taut) and, while ``e > 0``, the rope law ``K_r e + C_r e'`` crossing 0 (the
tension clipped at 0): no change of the active set there, but an event so that
the non-smooth force is integrated in pieces. Integration: scipy's ``Radau``
(L-stable, order 5) in a stepping loop of its own, with the Jacobian from
CasADi: the system is stiff -- a lifted plunger hangs on its damper with a
time constant ``m_i / C`` = 2 ms, the Baumgarte gains reach 1000 1/s at ``e_n``
= 10 -- and an implicit method is not limited by either; BDF would do too,
LSODA's non-stiff phases would gain nothing here. After each accepted step the
event functions are evaluated at the step end; a sign change is located on the
step's dense output by Illinois regula falsi to ``event_tolerance`` and then by
Newton iterations on re-integrations from the step's start, so that the event
state is an integrator step end, not the order-3 interpolant (whose root was
off by up to 2e-7 s). The event time is the first one past the crossing
(``Phi_j <= 0``, to ``event_tolerance`` times the closing speed). Every event is
recorded in ``solver["events"]``.

Samples: the output grid, and at every event a sample at ``t_e`` (before the
event, the old active set) and one at ``t_e +`` :data:`POST_EVENT_OFFSET` (after
it), plus samples every ``solver.refine_interval`` for ``solver.refine_window``
after it. An impact's acceleration is an impulse and is on no sample: the
samples show the accelerations just before and just after (NOTES, "Where the
paper stops").

The initial state: equipment at rest, ``theta = theta0``, hanging in static
vertical equilibrium on the rope (``r0 = (m1 + m2 + m3) g / K_r(0)``), both
plungers on their extension stops (constraints 2 and 3 active).
"""

from __future__ import annotations

import functools
import itertools
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from scipy.integrate import Radau

from ..config import GRAVITY, Problem
from ..errors import SolverError
from ..physics.kinematics import body_equations, body_geometry, rope_stiffness
from ..physics.laws import ISOLATOR_LAWS
from ..physics.model import ModelStructure, build_model, parameter_names, split_parameters
from ..physics.outputs import output_table
from .casadi_tools import BufferedFunction, output_grid
from .results import ISOLATORS, LandingResult, compute_metrics

CONSTRAINT_NAMES = (
    "platform_B",
    "platform_C",
    "extension_stop_B",
    "extension_stop_C",
    "stroke_end_B",
    "stroke_end_C",
)
"""The six unilateral constraints, in the order of ``Phi``."""

_CLOSE_KIND = ("touchdown", "extension_stop_engaged", "stroke_end_reached")
_OPEN_KIND = ("liftoff", "extension_stop_released", "stroke_end_released")

POST_EVENT_OFFSET = 1e-9
"""s: the post-event sample is written this long after the pre-event one (an impact's jump)."""

CONTACT_GAP = 1e-9
"""m: a constraint with ``Phi_j`` below this is closed (a candidate for the active set at an event);
an inactive closed one arms its contact event only once it has opened beyond it."""
IMPACT_SPEED = 1e-6
"""m/s: a closed contact approaching faster than this takes an impact."""
RESTING_SPEED = 1e-3
"""m/s: after an impact, a closed contact separating slower than this is a resting contact (a candidate
for the active set; Baumgarte's velocity term removes the rest). It must exceed the speed a contact gains
falling through ``CONTACT_GAP`` (``sqrt(2 a CONTACT_GAP)``, 1.4e-4 m/s at 1 g): below that, the catch of
one hanging plunger released the other with no speed, it fell through the gap, and the two extension
stops took turns forever (measured: 340,000 events). It also ends the rocking of the body on two rigid
stops (Zeno: impacts at one stop kick the other open, each smaller) once the kicks are this small."""
FORCE_TOLERANCE = 1e-9
"""of the total weight: an active multiplier releases below minus this."""
ACCEL_TOLERANCE = 1e-7
"""m/s2: an inactive closed contact may accelerate inwards by at most this (complementarity check)."""
MAX_EVENTS_AT_ONE_TIME = 50
"""Events within 1e-9 s of each other before the run is declared Zeno."""
MAX_EVENTS = 20000
"""Events in one run before it is declared Zeno (the Fig. 5 cases have 14-100)."""


@dataclass(frozen=True)
class _Functions:
    dynamics: ca.Function
    outputs: ca.Function


@functools.lru_cache(maxsize=16)
def _hybrid_functions(structure: ModelStructure) -> _Functions:
    """CasADi pieces of the rigid-contact equations (the smooth model's kinematics, inputs and force laws).

    ``dynamics(t, x, p)``: ``M`` (4x4), ``F`` (4), ``J``, ``G`` (6x4),
    ``Jdqd = J' q'`` (6), ``phi``, ``phidot`` (6), rope elongation ``e`` and
    rope law ``K_r e + C_r e'`` (before clipping).
    ``outputs(t, x, qdd, lam, p)``: :data:`isolator_opt.physics.outputs.OUTPUT_NAMES`.
    """
    heave, payout = structure.heave, structure.payout
    n_p = len(parameter_names(structure))
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 8)
    p = ca.SX.sym("p", n_p)
    params = split_parameters(structure, p)
    P = params.physical
    m1, g = P["m1"], P["g"]
    masses = (P["m2"], P["m3"])
    q, qd = x[:4], x[4:]
    th = q[1]
    geometry = body_geometry(P, q[0], th)
    attach, z_plat = geometry.attach, geometry.z_platform
    plunger = (q[2], q[3])
    delta = [attach[i] - plunger[i] for i in range(2)]
    ddelta = [ca.jtimes(delta[i], q, qd) for i in range(2)]
    attach_v = [ca.jtimes(attach[i], q, qd) for i in range(2)]

    # -- inputs and rope (e = r0 + z1 - (u(t) - u(0)), r0 = W / K_r(0), docs/model.md)
    zf, dzf, _ = heave.expressions(t, params.heave)
    zf0, _, _ = heave.expressions(0.0, params.heave)
    s, v = payout.expressions(t, params.payout, (zf - zf0, dzf))
    K_r, dK_r, K_r0 = rope_stiffness(structure.length_dependent_stiffness, P, s, v)
    r0 = (m1 + masses[0] + masses[1]) * g / K_r0
    du = dzf + v
    e = r0 + q[0] - (zf + s - zf0)
    de = qd[0] - du
    rope_law = K_r * e + P["C_r"] * de
    F_r = ca.if_else(e >= 0, ca.fmax(rope_law, 0), 0)

    law = ISOLATOR_LAWS[structure.damping_law]
    N = [law.force(delta[i], ddelta[i], P["K"], P["C"], 0.0, structure.one_way_damper, params.law) for i in range(2)]

    # -- body equations; plungers: m_i p_i'' = m_i g + N_i (+ constraint forces)
    M_body, F_body, arms = body_equations(structure.variant, P, q, qd, geometry, F_r, N)
    M = ca.SX.zeros(4, 4)
    M[:2, :2] = M_body
    M[2, 2], M[3, 3] = masses
    F = ca.vertcat(F_body, masses[0] * g + N[0], masses[1] * g + N[1])

    # -- constraints Phi_j >= 0, their Jacobians and force directions
    phi = ca.vertcat(z_plat - plunger[0], z_plat - plunger[1], delta[0], delta[1], P["S"] - delta[0], P["S"] - delta[1])
    J = ca.jacobian(phi, q)
    phidot = ca.mtimes(J, qd)
    Jdqd = ca.jtimes(phidot, q, qd)
    G = ca.SX(J)
    for i in range(2):
        leg = ca.vertcat(arms[i], 0, 0)
        leg[2 + i] = -1
        G[2 + i, :] = leg.T
        G[4 + i, :] = -leg.T
    dynamics = ca.Function(
        "hybrid_dynamics",
        [t, x, p],
        [ca.densify(v) for v in (M, F, J, G, Jdqd, phi, phidot, e, de, rope_law)],
        ["t", "x", "p"],
        ["M", "F", "J", "G", "Jdqd", "phi", "phidot", "e", "de", "rope_law"],
    )

    # -- outputs (the one table of both simulators, with the multipliers as the contact forces)
    qdd = ca.SX.sym("qdd", 4)
    lam = ca.SX.sym("lam", 6)
    e_pos = ca.fmax(e, 0)
    V = -g * (m1 * geometry.z_G + masses[0] * plunger[0] + masses[1] * plunger[1]) + 0.5 * K_r * e_pos**2
    V += 0.5 * P["K"] * (delta[0] ** 2 + delta[1] ** 2)
    out_expr = output_table(
        P,
        q,
        qd,
        qdd,
        geometry,
        delta=delta,
        delta_rate=ddelta,
        isolator_force=N,
        endstop_force=lam[4:6],
        extension_force=lam[2:4],
        platform_force=lam[0:2],
        gap=phi[0:2],
        attach_velocity=attach_v,
        rope_tension=F_r,
        rope_elongation=e,
        rope_stiffness=K_r,
        heave=zf,
        payout=s,
        release_velocity=v,
        potential_energy=V,
        supply_power=-F_r * du + 0.5 * dK_r * e_pos**2,
    )
    outputs = ca.Function(
        "hybrid_outputs",
        [t, x, qdd, lam, p],
        [ca.densify(ca.SX(v)) for v in out_expr.values()],
        ["t", "x", "qdd", "lam", "p"],
        list(out_expr),
    )
    return _Functions(dynamics=dynamics, outputs=outputs)


BAUMGARTE_FLOOR = 1e-300
"""Mean square below which a constraint residual counts as zero (the gain is then 0: e <= -16)."""


def baumgarte_coefficients(phi: np.ndarray, phidot: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """``(alpha_B, beta_B)`` of Eq. (20)-(21) for the active constraints, 1/s.

    ``phi``, ``phidot``: the active constraints' residuals (m, m/s), shape
    ``(n,)`` or ``(N, n)`` for N states at once; no constraint gives 0.
    ``scale`` is the paper's ``e_n``, read as a gain scale in 1/s (module
    docstring). ``e = log10(rms) = log10(mean square) / 2``, the mean square
    floored at :data:`BAUMGARTE_FLOOR` (no log of 0).
    """
    phi, phidot = np.asarray(phi, dtype=float), np.asarray(phidot, dtype=float)
    if phi.shape[-1] == 0:
        zero = np.zeros(phi.shape[:-1])
        return zero, zero
    e1 = 0.5 * np.log10(np.maximum(np.mean(phi * phi, axis=-1), BAUMGARTE_FLOOR))
    e2 = 0.5 * np.log10(np.maximum(np.mean(phidot * phidot, axis=-1), BAUMGARTE_FLOOR))
    return scale * np.clip(10.0 * (16.0 + e2), 0.0, 100.0), scale * np.clip(10.0 * (16.0 + e1), 0.0, 100.0)


def _solve_kkt(M: Any, G: Any, J: Any, top: Any, bottom: Any) -> tuple[Any, Any]:
    """Solve ``[M -G^T; J 0][x; lam] = [top; bottom]``, equilibrated; CasADi or NumPy (stacked on leading axes).

    Unscaled, the matrix mixes the plunger masses (1e4 kg), the rotational
    inertia (2e8 kg m2) and unit constraint rows: condition 2e12, and ``q''``
    came out with a relative noise of 1e-7 that stalled Radau's Newton
    iterations (30 times the steps). Scaled by ``D = diag(M)^(-1/2)`` and unit
    rows of ``J D``: condition about 3.
    """
    if isinstance(M, (ca.SX, ca.MX)):
        d = 1 / ca.sqrt(ca.diag(M))
        JD = ca.mtimes(J, ca.diag(d))
        s = 1 / ca.sqrt(ca.sum2(JD**2))
        k = J.size1()
        kkt = ca.vertcat(
            ca.horzcat(ca.mtimes([ca.diag(d), M, ca.diag(d)]), -ca.mtimes([ca.diag(d), G.T, ca.diag(s)])),
            ca.horzcat(ca.mtimes(ca.diag(s), JD), ca.SX.zeros(k, k)),
        )
        u = ca.solve(kkt, ca.vertcat(d * top, s * bottom))
        return d * u[:4], s * u[4:]
    d = 1 / np.sqrt(np.diagonal(M, axis1=-2, axis2=-1))
    JD = J * d[..., None, :]
    s = 1 / np.sqrt(np.sum(JD**2, axis=-1))
    k = J.shape[-2]
    kkt = np.zeros(M.shape[:-2] + (4 + k, 4 + k))
    kkt[..., :4, :4] = d[..., :, None] * M * d[..., None, :]
    kkt[..., :4, 4:] = -d[..., :, None] * np.swapaxes(G, -1, -2) * s[..., None, :]
    kkt[..., 4:, :4] = s[..., :, None] * JD
    u = np.linalg.solve(kkt, np.concatenate([d * top, s * bottom], axis=-1)[..., None])[..., 0]
    return d * u[..., :4], s * u[..., 4:]


@functools.lru_cache(maxsize=256)
def _segment_functions(structure: ModelStructure, active: tuple[int, ...]) -> tuple[ca.Function, ca.Function]:
    """Eq. (19) for one active set as CasADi Functions of ``(t, x, p, alpha, beta)``.

    The Baumgarte gains (1/s) are inputs, held over each integrator step (see
    :class:`_Segment`). ``segment``: ``xdot`` (8), ``lam`` (6, zeros for
    inactive constraints), ``phi``, ``phidot`` (6), rope elongation ``e`` and
    rope law ``rope_law``; ``jacobian``: ``d xdot / dx`` (8x8, dense), for Radau.
    """
    dynamics = _hybrid_functions(structure).dynamics
    t, x = ca.SX.sym("t"), ca.SX.sym("x", 8)
    p, alpha, beta = ca.SX.sym("p", dynamics.size1_in(2)), ca.SX.sym("alpha"), ca.SX.sym("beta")
    M, F, J, G, Jdqd, phi, phidot, e, _, rope_law = dynamics(t, x, p)
    a = list(active)
    k = len(a)
    lam = ca.SX.zeros(6)
    if k:
        qdd, lam_a = _solve_kkt(M, G[a, :], J[a, :], F, -Jdqd[a] - 2 * alpha * phidot[a] - beta**2 * phi[a])
        for n, j in enumerate(a):
            lam[j] = lam_a[n]
    else:
        qdd = ca.solve(M, F)
    xdot = ca.vertcat(x[4:], qdd)
    args, names = [t, x, p, alpha, beta], ["t", "x", "p", "alpha", "beta"]
    segment = ca.Function(
        "hybrid_segment",
        args,
        [xdot, ca.densify(lam), phi, phidot, e, rope_law],
        names,
        ["xdot", "lam", "phi", "phidot", "e", "rope_law"],
    )
    jacobian = ca.Function("hybrid_segment_jac", args, [ca.densify(ca.jacobian(xdot, x))], names, ["jac"])
    return segment, jacobian


@dataclass
class _Pieces:
    """The equations' pieces at one state (NumPy), for the event logic."""

    M: np.ndarray
    F: np.ndarray
    J: np.ndarray
    G: np.ndarray
    Jdqd: np.ndarray
    phi: np.ndarray
    phidot: np.ndarray
    e: float
    de: float
    rope_law: float


class _Segment:
    """Right-hand side, Jacobian and event probes for one active set (zero-copy CasADi calls).

    The Baumgarte gains are held over each integrator step: :meth:`hold_gains`
    sets them from ``Phi`` and ``Phi'`` at the step's start (module docstring).
    """

    def __init__(self, structure: ModelStructure, active: tuple[int, ...], p: np.ndarray, scale: float) -> None:
        segment, jacobian = _segment_functions(structure, active)
        self.active = active
        self.scale = scale
        self.gains = (0.0, 0.0)
        self._f = BufferedFunction(segment)
        self._j = BufferedFunction(jacobian)
        self._f(p=p)
        self._j(p=p)
        self.nfev = 0
        self.njev = 0

    def hold_gains(self, t: float, y: np.ndarray) -> tuple[float, float]:
        """Set the Baumgarte gains from the constraints at ``(t, y)`` (Eq. 20-21); returns them."""
        r = self._f(t=t, x=y)
        a = list(self.active)
        alpha, beta = baumgarte_coefficients(r[2][a], r[3][a], self.scale)
        self.gains = (float(alpha), float(beta))
        for fn in (self._f, self._j):
            fn.args[3][:] = alpha
            fn.args[4][:] = beta
        return self.gains

    def fun(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        return self._f(t=t, x=y)[0].copy()

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        self.njev += 1
        return self._j(t=t, x=y)[0].reshape(8, 8, order="F").copy()

    def probe(self, t: float, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, float]:
        """Multipliers, constraint values, rope elongation and rope law at ``(t, y)``."""
        r = self._f(t=t, x=y)
        return r[1].copy(), r[2].copy(), float(r[4][0]), float(r[5][0])


class _System:
    """The rigid-contact equations of one problem, evaluated numerically."""

    def __init__(self, structure: ModelStructure, p: np.ndarray, scale: float) -> None:
        self.structure = structure
        self.functions = _hybrid_functions(structure)
        self.p = p
        self.scale = scale
        self._dyn = BufferedFunction(self.functions.dynamics)
        self._dyn(p=p)
        self._segments: dict[tuple[int, ...], _Segment] = {}

    def segment(self, active: tuple[int, ...]) -> _Segment:
        if active not in self._segments:
            self._segments[active] = _Segment(self.structure, active, self.p, self.scale)
        return self._segments[active]

    def counts(self) -> tuple[int, int]:
        """Right-hand side and Jacobian evaluations so far."""
        return sum(s.nfev for s in self._segments.values()), sum(s.njev for s in self._segments.values())

    def pieces(self, t: float, y: np.ndarray) -> _Pieces:
        r = self._dyn(t=t, x=y)
        return _Pieces(
            M=r[0].reshape(4, 4, order="F").copy(),
            F=r[1].copy(),
            J=r[2].reshape(6, 4, order="F").copy(),
            G=r[3].reshape(6, 4, order="F").copy(),
            Jdqd=r[4].copy(),
            phi=r[5].copy(),
            phidot=r[6].copy(),
            e=float(r[7][0]),
            de=float(r[8][0]),
            rope_law=float(r[9][0]),
        )

    def accelerations(self, pc: _Pieces, subset: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """``q''`` and the multipliers (6, zeros outside ``subset``) of Eq. (18), no stabilisation."""
        a = list(subset)
        qdd, lam_a = _solve_kkt(pc.M, pc.G[a], pc.J[a], pc.F, -pc.Jdqd[a])
        lam = np.zeros(6)
        lam[a] = lam_a
        return qdd, lam

    def impact(self, pc: _Pieces, qd: np.ndarray, subset: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """Post-impact velocities and impulses (6, N s) for the impact set ``subset``."""
        a = list(subset)
        qd_plus, impulses_a = _solve_kkt(pc.M, pc.G[a], pc.J[a], pc.M @ qd, np.zeros(len(a)))
        impulses = np.zeros(6)
        impulses[a] = impulses_a
        return qd_plus, impulses


def _subsets(items: list[int]):
    """All subsets of ``items``, smallest first."""
    for size in range(len(items) + 1):
        yield from itertools.combinations(items, size)


def _impact_set(
    sys: _System, pc: _Pieces, qd: np.ndarray, closed: list[int]
) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """Inelastic impact among the closed contacts: the impact set, ``q'+`` and the impulses.

    The set I with impulses ``Lambda_I >= 0`` after which no closed contact
    approaches (``J_j q'+ >= -IMPACT_SPEED``): a linear complementarity
    problem, solved by enumeration (at most a few closed contacts).
    """
    best = None
    for subset in _subsets(closed):
        qd_plus, impulses = sys.impact(pc, qd, subset)
        rate = pc.J @ qd_plus
        # impulses (N s) against speeds (m/s): an impulse of -1 N s counts like a speed of -IMPACT_SPEED
        worst = min([impulses[j] * 1e-6 for j in subset] + [rate[j] for j in closed if j not in subset] + [0.0])
        if worst >= -IMPACT_SPEED:
            return subset, qd_plus, impulses
        if best is None or worst > best[0]:
            best = (worst, subset, qd_plus, impulses)
    assert best is not None  # the empty subset is always tried
    return best[1], best[2], best[3]


def _active_set(sys: _System, pc: _Pieces, candidates: list[int], force_tol: float) -> tuple[int, ...]:
    """The active set among resting contacts: ``lambda >= 0``, no inactive one accelerating inwards.

    The acceleration-level complementarity problem (Eq. 18 without
    stabilisation), by enumeration, smallest set first: where a multiplier is
    exactly at 0 (a release event) the contact opens.
    """
    best = None
    for subset in _subsets(candidates):
        qdd, lam = sys.accelerations(pc, subset)
        acc = pc.J @ qdd + pc.Jdqd
        violation = max(
            [-lam[j] / force_tol * ACCEL_TOLERANCE for j in subset]
            + [-acc[j] for j in candidates if j not in subset]
            + [0.0]
        )
        if violation <= 0.5 * ACCEL_TOLERANCE:
            return tuple(sorted(subset))
        if best is None or violation < best[0]:
            best = (violation, subset)
    assert best is not None
    return tuple(sorted(best[1]))


def _locate(fun, t_a: float, t_b: float, tol: float) -> float:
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


class _EventFunctions:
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
        segment: _Segment,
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


def _radau(segment: _Segment, t0: float, y0: np.ndarray, t1: float, rtol: float, atol: float, **kw: Any) -> Radau:
    return Radau(segment.fun, t0, y0, t1, rtol=rtol, atol=atol, jac=segment.jac, **kw)


def _reintegrate(
    segment: _Segment, t0: float, y0: np.ndarray, t1: float, rtol: float, atol: float, first: float
) -> tuple[np.ndarray, int]:
    """Integrate from ``(t0, y0)`` to exactly ``t1``: a step end, not an interpolant."""
    solver = _radau(segment, t0, y0, t1, rtol, atol, first_step=min(first, t1 - t0))
    steps = 0
    while solver.status == "running":
        msg = solver.step()
        steps += 1
        if solver.status == "failed":
            raise SolverError(
                f"hybrid: Radau failed re-integrating to an event at t = {t1:.6f} s: {msg}", "RADAU_FAILED"
            )
    return solver.y.copy(), steps


def _refine_event(
    ev: _EventFunctions,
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
        y_e, n = _reintegrate(ev.segment, t_old, y_old, t_e, rtol, atol, t_new - t_old)
        steps += n
        g_e = ev.values(t_e, y_e)[k]
        dt = -g_e / slope
        if g_e <= 0 and -dt <= tol:
            return t_e, y_e, steps
        if g_e > 0:
            dt = max(dt, 0.5 * tol)
        t_e = min(max(t_e + dt, t_old + 0.5 * tol), t_new)
    return t_new, y_new.copy(), steps


class _Run:
    """One hybrid simulation: the segment loop, the events and the samples."""

    def __init__(self, problem: Problem, scale: float, event_tolerance: float, max_step: float | None) -> None:
        self.problem = problem
        self.structure = ModelStructure.from_problem(problem)
        self.sys = _System(self.structure, build_model(self.structure).parameter_vector(problem), scale)
        s = problem.solver
        self.rtol, self.atol = s.reltol, s.abstol
        self.tol = event_tolerance
        self.max_step = np.inf if max_step is None else max_step
        self.t_end = float(s.duration)
        self.grid = output_grid(self.t_end, s.output_interval)
        self.n_refine = int(round(s.refine_window / s.refine_interval)) if s.refine_interval > 0 else 0
        self.force_tol = FORCE_TOLERANCE * problem.total_mass * GRAVITY
        self.rope_damping = problem.rope.damping > 0
        # (times, states, active set, Baumgarte gains held there)
        self.samples: list[tuple[np.ndarray, np.ndarray, tuple[int, ...], tuple[float, float]]] = []
        self.extras = np.empty(0)  # dense sample times after the last event
        self.events: list[dict[str, Any]] = []
        self.steps = 0
        self.reintegration_steps = 0
        self.max_drift = 0.0
        self.max_drift_rate = 0.0

    # -- samples
    def _sample(self, t_lo: float, t_hi: float, dense: Any, segment: _Segment, include_hi: bool) -> None:
        grid, extras = self.grid, self.extras
        side = "right" if include_hi else "left"
        times = np.concatenate(
            [
                grid[np.searchsorted(grid, t_lo, "right") : np.searchsorted(grid, t_hi, side)],
                extras[np.searchsorted(extras, t_lo, "right") : np.searchsorted(extras, t_hi, side)],
            ]
        )
        if times.size:
            times.sort()
            self.samples.append((times, np.atleast_2d(dense(times).T), segment.active, segment.gains))

    def _track_drift(self, pc: _Pieces, active: tuple[int, ...]) -> None:
        if active:
            a = list(active)
            self.max_drift = max(self.max_drift, float(np.max(np.abs(pc.phi[a]))))
            self.max_drift_rate = max(self.max_drift_rate, float(np.max(np.abs(pc.phidot[a]))))

    # -- the main loop
    def run(self) -> None:
        sys = self.sys
        y = np.zeros(8)
        y[1] = self.problem.equipment.initial_tilt
        y[2:4] = sys.pieces(0.0, y).phi[2:4]  # with p_i = 0, Phi = delta_i = z_i(0): set p_i = z_i(0)
        t = 0.0
        pc = sys.pieces(t, y)
        active = _active_set(sys, pc, [j for j in range(6) if pc.phi[j] <= CONTACT_GAP], self.force_tol)
        self.samples.append((np.array([t]), y[None, :].copy(), active, sys.segment(active).hold_gains(t, y)))
        rope_taut, clip_on = pc.e > 0, pc.rope_law > 0
        h_last: float | None = None
        same_time, last_event = 0, -np.inf
        while t < self.t_end:
            segment = sys.segment(active)
            segment.hold_gains(t, y)
            solver = _radau(
                segment,
                t,
                y,
                self.t_end,
                self.rtol,
                self.atol,
                max_step=self.max_step,
                first_step=None if h_last is None else min(h_last, self.t_end - t),
            )
            ev = _EventFunctions(segment, t, y, rope_taut, clip_on, self.rope_damping, self.force_tol)
            t_old, y_old = t, y.copy()
            g_old = ev.values(t_old, y_old)
            event = None
            while solver.status == "running":
                msg = solver.step()
                self.steps += 1
                if solver.status == "failed":
                    raise SolverError(f"hybrid: Radau failed at t = {solver.t:.6f} s: {msg}", "RADAU_FAILED")
                t_new, y_new = float(solver.t), solver.y.copy()
                h_last = solver.step_size
                g_new = ev.values(t_new, y_new)
                crossed = np.flatnonzero((g_old > 0) & (g_new <= 0))
                dense = solver.dense_output()
                if crossed.size:
                    roots = [
                        (_locate(lambda tt, k=k: ev.values(tt, dense(tt))[k], t_old, t_new, self.tol), int(k))
                        for k in crossed
                    ]
                    t_e, k_e = min(roots)
                    t_e, y_e, n = _refine_event(
                        ev, k_e, dense, (t_old, y_old, t_new, y_new), t_e, self.rtol, self.atol, self.tol
                    )
                    self.reintegration_steps += n
                    self._sample(t_old, t_e, dense, segment, include_hi=False)
                    event = (t_e, y_e, ev.labels[k_e])
                    break
                self._sample(t_old, t_new, dense, segment, include_hi=True)
                segment.hold_gains(t_new, y_new)
                g_old = ev.values(t_new, y_new, arm=True)
                self._track_drift(sys.pieces(t_new, y_new), active)
                t_old, y_old = t_new, y_new
            if event is None:
                break
            t, y_pre, (kind, j_trig) = event
            same_time = same_time + 1 if t - last_event < 1e-9 else 1
            last_event = t
            if same_time > MAX_EVENTS_AT_ONE_TIME or len(self.events) > MAX_EVENTS:
                raise SolverError(
                    f"hybrid: {same_time} events at t = {t:.9f} s, {len(self.events)} in all (Zeno behaviour)", "ZENO"
                )
            self.samples.append((np.array([t]), y_pre[None, :].copy(), active, segment.gains))
            if kind == "rope":
                rope_taut = not rope_taut
            elif kind == "rope_clip":
                clip_on = not clip_on
            y, active, pc = self._event(t, y_pre, active, kind, j_trig, rope_taut, clip_on)
            # the rope's switches: flipped by their own event (the state sits on the switch), else read
            # off the state after the event (an impact changes e')
            if kind != "rope":
                rope_taut = pc.e > 0
            if kind != "rope_clip":
                clip_on = pc.rope_law > 0
            dense_after = t + self.problem.solver.refine_interval * np.arange(1, self.n_refine + 1)
            extras = np.concatenate([self.extras[self.extras > t], [t + POST_EVENT_OFFSET], dense_after])
            self.extras = np.unique(extras[extras <= self.t_end])

    def _event(
        self, t: float, y: np.ndarray, active: tuple[int, ...], kind: str, j_trig: int, rope_taut: bool, clip_on: bool
    ) -> tuple[np.ndarray, tuple[int, ...], _Pieces]:
        """Impact (if a closed contact approaches) and the new active set at an event; records it."""
        sys = self.sys
        pc = sys.pieces(t, y)
        self._track_drift(pc, active)
        closed = set(active) | {j for j in range(6) if pc.phi[j] <= CONTACT_GAP}
        if kind == "contact":
            closed.add(j_trig)
        closed_list = sorted(closed)
        qd = y[4:].copy()
        rate_before = pc.J @ qd
        impulses = np.zeros(6)
        impact_set: tuple[int, ...] = ()
        if any(rate_before[j] < -IMPACT_SPEED for j in closed_list):
            impact_set, qd, impulses = _impact_set(sys, pc, qd, closed_list)
        rate_after = pc.J @ qd
        candidates = [j for j in closed_list if rate_after[j] <= RESTING_SPEED]
        pc_post = sys.pieces(t, np.concatenate([y[:4], qd]))
        new_active = _active_set(sys, pc_post, candidates, self.force_tol)
        if new_active and np.any(pc.J[list(new_active)] @ qd != 0):
            # resting contacts keep no residual rate (below RESTING_SPEED): project it out, as an
            # inelastic impact on the new active set (impulses of a few N s at most)
            qd, projection = sys.impact(pc, qd, new_active)
            impulses = impulses + projection
            impact_set = tuple(sorted(set(impact_set) | {j for j in new_active if abs(projection[j]) > 1e-6}))
            pc_post = sys.pieces(t, np.concatenate([y[:4], qd]))
        y_post = np.concatenate([y[:4], qd])

        impulse_map = {CONSTRAINT_NAMES[j]: float(impulses[j]) for j in impact_set}
        base = {"time": float(t), "active_after": [CONSTRAINT_NAMES[j] for j in new_active]}
        records: list[dict[str, Any]] = []
        if kind in ("rope", "rope_clip"):
            if kind == "rope":
                name = "rope_taut" if rope_taut else "rope_slack"
            else:
                name = "rope_tension_positive" if clip_on else "rope_tension_clipped"
            records.append(
                {"kind": name, "isolator": None, "constraint": None, "trigger": True, "velocity": pc.de, "impulse": 0.0}
            )
        for j in sorted(set(active) | set(new_active) | set(impact_set)):
            if j in active and j in new_active:
                continue  # an active contact that stays (it may take an impulse: see "impulses")
            opened = j in active
            records.append(
                {
                    "kind": _OPEN_KIND[j // 2] if opened else _CLOSE_KIND[j // 2],
                    "isolator": ISOLATORS[j % 2],
                    "constraint": CONSTRAINT_NAMES[j],
                    "trigger": kind in ("contact", "release") and j == j_trig,
                    # closing velocity of the contact just before the event, m/s (positive: closing)
                    "velocity": float(-rate_before[j]),
                    "impulse": float(impulses[j]),
                }
            )
        if kind in ("contact", "release") and not any(r["trigger"] for r in records):
            # the trigger changed nothing (a grazing contact, a multiplier back within tolerance)
            records.append(
                {
                    "kind": f"{kind}_without_change",
                    "isolator": ISOLATORS[j_trig % 2],
                    "constraint": CONSTRAINT_NAMES[j_trig],
                    "trigger": True,
                    "velocity": float(-rate_before[j_trig]),
                    "impulse": 0.0,
                }
            )
        for r in records:
            r.update(base)
            r["impulses"] = impulse_map
            self.events.append(r)
        return y_post, new_active, pc_post


def simulate_hybrid(
    problem: Problem,
    *,
    baumgarte_scale: float = 1.0,
    event_tolerance: float = 1e-10,
    max_step: float | None = None,
) -> LandingResult:
    """Simulate one landing of ``problem`` with rigid contacts, event by event (the paper's method).

    Parameters
    ----------
    problem : Problem
        The validated problem. Used: the physics, as by
        :func:`isolator_opt.simulate.simulate` but without the ``smoothing``
        section and the bumper stiffnesses and dampings (the stops are rigid);
        ``solver.duration``; ``solver.output_interval`` (the regular output
        grid); ``solver.refine_interval`` and ``solver.refine_window`` (dense
        samples after every event); ``solver.reltol`` and ``solver.abstol``
        (Radau's tolerances).
    baumgarte_scale : float
        The paper's ``e_n`` read as a gain scale, 1/s (module docstring); 0
        switches the stabilisation off.
    event_tolerance : float
        s: every event is located to this in time.
    max_step : float, optional
        s: the largest Radau step (default: unlimited).

    Returns
    -------
    LandingResult
        Outputs on the grid plus, at every event, a sample just before
        (``t_e``) and one just after (``t_e + 1e-9`` s) the event, and dense
        samples after it. ``outputs`` also holds ``constraint_drift`` (max
        ``|Phi_j|`` over the active constraints, m); ``solver["events"]`` lists
        every event: time, kind, isolator, constraint, closing velocity before
        the event (m/s), impulse (N s), active set after.

    Raises
    ------
    SolverError
        If Radau fails or events pile up at one instant (Zeno behaviour).
    ValueError
        For a negative ``baumgarte_scale`` or a non-positive ``event_tolerance``.
    """
    if not baumgarte_scale >= 0:
        raise ValueError(f"baumgarte_scale must be >= 0 (1/s), got {baumgarte_scale}")
    if not event_tolerance > 0:
        raise ValueError(f"event_tolerance must be > 0 (s), got {event_tolerance}")
    clock = time.perf_counter()
    run = _Run(problem, baumgarte_scale, event_tolerance, max_step)
    run.run()
    wall_integration = time.perf_counter() - clock
    t = np.concatenate([s[0] for s in run.samples])
    y = np.concatenate([s[1] for s in run.samples])
    active = [s[2] for s in run.samples for _ in range(s[0].size)]
    gains = np.array([s[3] for s in run.samples for _ in range(s[0].size)])
    order = np.argsort(t, kind="stable")
    t, y, gains = t[order], y[order], gains[order]
    active = [active[k] for k in order]
    outputs, drift, drift_rate = _evaluate_outputs(run.sys, t, y, active, gains)
    metrics = compute_metrics(problem, t, outputs)
    outputs["constraint_drift"] = drift
    weight = np.array(problem.plunger_weights)
    states = {
        "z1": y[:, 0].copy(),
        "theta": y[:, 1].copy(),
        "gap_B": outputs["gap"][0].copy(),
        "gap_C": outputs["gap"][1].copy(),
        "dz1": y[:, 4].copy(),
        "dtheta": y[:, 5].copy(),
        "dgap_B": -y[:, 6],
        "dgap_C": -y[:, 7],
        "lam_B": outputs["platform_force"][0] / weight[0],
        "lam_C": outputs["platform_force"][1] / weight[1],
        "plunger_B": y[:, 2].copy(),
        "plunger_C": y[:, 3].copy(),
    }
    nfev, njev = run.sys.counts()
    solver_info = {
        "method": "hybrid",
        "integrator": "scipy Radau with a CasADi Jacobian; events located on step ends and dense output, "
        "refined by re-integration",
        "reltol": run.rtol,
        "abstol": run.atol,
        "max_step": max_step,
        "output_interval": problem.solver.output_interval,
        "refine_interval": problem.solver.refine_interval,
        "refine_window": problem.solver.refine_window,
        "baumgarte": {
            "e_n_per_s": baumgarte_scale,
            "alpha_beta_max_per_s": 100.0 * baumgarte_scale,
            "law": "Eq. (20)-(21); e_n read as a gain scale in 1/s",
        },
        "event_tolerance": event_tolerance,
        "events": run.events,
        "steps": run.steps,
        "reintegration_steps": run.reintegration_steps,
        "rhs_evaluations": nfev,
        "jacobian_evaluations": njev,
        "max_constraint_drift": max(run.max_drift, float(drift.max())),
        "max_constraint_drift_rate": max(run.max_drift_rate, float(drift_rate.max())),
        "integration_wall_time_s": wall_integration,
        "wall_time_s": time.perf_counter() - clock,
    }
    return LandingResult(problem=problem, t=t, states=states, outputs=outputs, metrics=metrics, solver=solver_info)


def _evaluate_outputs(
    sys: _System, t: np.ndarray, y: np.ndarray, active: list[tuple[int, ...]], gains: np.ndarray
) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """The named outputs at every sample; the multipliers from Eq. (19) with the sample's active set and gains.

    Also the drift (max ``|Phi_j|`` and ``|Phi_j'|`` over the active constraints) per sample.
    """
    n = t.size
    dyn = BufferedFunction(sys.functions.dynamics.map("hybrid_dynamics_map", "serial", n, [2], []))
    r = dyn(t=t, x=y.T, p=sys.p)
    M = r[0].reshape(n, 4, 4).transpose(0, 2, 1)  # each point's matrix is column-major
    F = r[1].reshape(n, 4)
    J = r[2].reshape(n, 4, 6).transpose(0, 2, 1)
    G = r[3].reshape(n, 4, 6).transpose(0, 2, 1)
    Jdqd = r[4].reshape(n, 6)
    phi = r[5].reshape(n, 6)
    phidot = r[6].reshape(n, 6)
    qdd = np.zeros((n, 4))
    lam = np.zeros((n, 6))
    drift = np.zeros(n)
    drift_rate = np.zeros(n)
    keys = np.array([sum(1 << j for j in a) for a in active])
    for key in np.unique(keys):
        sel = np.flatnonzero(keys == key)
        a = [j for j in range(6) if key >> j & 1]
        k = len(a)
        if k == 0:
            qdd[sel] = np.linalg.solve(M[sel], F[sel][..., None])[..., 0]
            continue
        ph, phd = phi[sel][:, a], phidot[sel][:, a]
        alpha, beta = gains[sel, 0], gains[sel, 1]
        stab = -Jdqd[sel][:, a] - 2 * alpha[:, None] * phd - (beta * beta)[:, None] * ph
        qdd[sel], lam[np.ix_(sel, a)] = _solve_kkt(M[sel], G[sel][:, a, :], J[sel][:, a, :], F[sel], stab)
        drift[sel] = np.max(np.abs(ph), axis=1)
        drift_rate[sel] = np.max(np.abs(phd), axis=1)
    out_fn = BufferedFunction(sys.functions.outputs.map("hybrid_outputs_map", "serial", n, [4], []))
    values = out_fn(t=t, x=y.T, qdd=qdd.T, lam=lam.T, p=sys.p)
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(sys.functions.outputs.name_out()):
        rows = sys.functions.outputs.size1_out(j)
        arr = values[j].reshape(n, rows).T.copy()
        out[name] = arr[0] if rows == 1 else arr
    return out, drift, drift_rate
