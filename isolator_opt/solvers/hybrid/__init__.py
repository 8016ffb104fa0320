r"""The paper's method: an event-driven hybrid simulation with rigid contacts.

The same bodies, kinematics, forces and inputs as the smooth DAE of
:mod:`isolator_opt.physics.model` (and the same ``derived`` / ``paper`` variants), with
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
:mod:`isolator_opt.physics.model` (built here with CasADi from the same kinematics),
and for ``paper`` the diagonal mass matrix and Eq. (3), (4), (15) as model.py
writes them (rope counted once, plungers from their own force balance,
paper notes 9-10). ``F`` holds gravity, the rope ``F_r = max(0, K_r e + C_r de/dt)``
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
samples show the accelerations just before and just after (paper notes, "Where the
paper stops").

The initial state: equipment at rest, ``theta = theta0``, hanging in static
vertical equilibrium on the rope (``r0 = (m1 + m2 + m3) g / K_r(0)``), both
plungers on their extension stops (constraints 2 and 3 active).
"""

from .equations import CONSTRAINT_NAMES, baumgarte_coefficients
from .run import simulate_hybrid

__all__ = ["CONSTRAINT_NAMES", "baumgarte_coefficients", "simulate_hybrid"]
