r"""The landing model as one smooth semi-explicit DAE in CasADi (no I/O here).

Bodies and coordinates (``docs/model.md``; z positive down, SI)::

    q = [z1, theta, g2, g3]      z1: vertical displacement of the hook point A (m)
                                 theta: rotation about A, positive lowers B (rad)
                                 g2, g3: gaps between the plungers at B and C and the
                                 platform (m); the plunger position is z_platform - g_i
                                 (the gap, not the position, is the state, so that IDAS's
                                 relative error test resolves a loaded contact's 1e-8 m gap)
    x = [q, dq/dt, ...]          8 differential states, then a compensator's (its device states), the
                                 damping law's own (a law with states: isolator B's, then C's) and, with a
                                 compensator, the platform's constant shift (the last)
    z = [lam_B, lam_C]           2 algebraic platform contact forces, dimensionless:
                                 lam_i = platform force / (m_i g)

Body points relative to A in the body frame (x right, z down): G = (0, R),
B = (L/2, H), C = (-L/2, H); a point's height is
``z = z1 + xb sin(theta) + zb cos(theta)``.

Equations (``variant="derived"``): Lagrange's equations of the kinetic energy
``T = m1 |v_G|^2 / 2 + I_G theta'^2 / 2 + m2 g2'^2 / 2 + m3 g3'^2 / 2``, with
the generalised forces from the virtual work of gravity, the rope force at A,
the isolator legs (on body and plunger, opposite) and the platform; CasADi
builds the mass matrix and the velocity terms from the kinematics.
``variant="paper"`` uses the paper's Eq. (3), (4) and (15) as printed for the
body (diagonal mass matrix, arms ``H - R``, the term ``-m1 R theta' z1'``),
with the rope force counted once and the plungers from their own force
balance (``docs/paper-notes.md``, notes 9-10).

Forces (N):

- rope, tension only: ``F_r = kv(e, de/dt; K_r(t), C_r)`` with elongation
  ``e = r0 + z1 - (u(t) - u(0))``, ``u = z_f + s``, ``K_r = n E A / (l_R0 + s)``;
- isolator leg i: ``N_i = F_law(delta_i, delta_i') + kv(delta_i - S, delta_i'; k_es, c_es)
  - kv(-delta_i, -delta_i'; k_ex, c_ex)`` (compressive positive: pushes the body
  up, the plunger down): the stroke end and the extension stop are finite
  bumpers. A rigid extension stop would make the catch of a lifted plunger an
  impulse whose peak only the smoothing sets (measured: +3.4 m/s2 with a
  1 ms rate time), as a rigid stroke end would;
- plunger i: ``m_i p_i'' = m_i g + N_i - lam_i``;

where ``kv`` is the smoothed one-sided Kelvin-Voigt law
(:func:`isolator_opt.physics.smoothing.one_sided_kelvin_voigt`). Contacts (algebraic
equations), a smoothed complementarity on rate-augmented gaps, with its
stiffness capped:

- platform: ``lam_i = b(a_i)``, ``a_i = (g_i + tau g_i') / w_p``, ``g_i = z_platform - p_i``,
  with ``b`` the positive root of ``a b + (b / cap)^2 = 1``
  (:func:`isolator_opt.physics.smoothing.capped_barrier`).

Below ``cap`` plunger weights this is ``gap * force = w_p * m_i g``: the
smoothing width ``w_p`` (m) is the gap at which the platform carries the
plunger's weight, and the force grows as the inverse of the gap. At zero gap
the force is ``cap`` weights; beyond, it grows linearly with the penetration
(a spring-damper of stiffness ``m_i g cap^2 / w_p``, 2e15 N/m at the
defaults, overdamped by the rate term) instead of without bound. The rate
term (``tau``, s) makes a landing inelastic (the plunger cannot rebound).
``w_p, tau -> 0`` (``w_p`` faster) at a fixed ``cap`` is the hard
complementarity limit, since the capped stiffness grows as ``1 / w_p``.

Why the cap (measured on the 1,600 landings of a Fig. 7 grid): the
uncapped barrier needs a rate-augmented gap of ``w_p tau g / v``, 6e-11 m
for a plunger slamming down at 5 m/s, where its force grows as ``1/gap^2``
per metre; IDAS's Newton iteration failed there on 236 landings (15 %), at
reltol 1e-6, and one landing ran on with its peak read 17 % off. Capped at 100
weights (a force reached only in slams faster than about 1 m/s) and solved
for the force in closed form, none fails; the four Fig. 5 cases' numbers
moved by about 1e-4 (relative), the convergence sequence's peaks by at most
0.07 %.

The parameter vector ``p`` holds, in this order, the physical parameters
(:data:`PHYSICAL_PARAMETERS`), the damping law's extra parameters
(``law_<name>``), the heave input's and the payout input's parameters (each
input names its own, :mod:`isolator_opt.physics.inputs`).
:func:`build_model` is written as the steps of the method: symbols, inputs,
consistent initial state, forces, equations of motion, outputs.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..config import GRAVITY, MODEL_VARIANTS, Problem
from .compensators import CompensatorStructure, HookContext, NoCompensation
from .inputs import HarmonicHeave, HeaveStructure, PayoutStructure, PiecewiseLinearPayout
from .kinematics import BodyGeometry, body_equations, body_geometry, rope_stiffness
from .laws import ISOLATOR_LAWS
from .outputs import OUTPUT_NAMES, output_table
from .smoothing import (
    capped_barrier,
    capped_barrier_integral,
    one_sided_kelvin_voigt,
    smooth_max0,
    smooth_max0_integral,
    smooth_max0_inverse,
    smooth_step,
)

__all__ = [
    "ALGEBRAIC_NAMES",
    "OUTPUT_NAMES",
    "PHYSICAL_PARAMETERS",
    "STATE_NAMES",
    "LandingModel",
    "ModelParameters",
    "ModelStructure",
    "build_model",
    "parameter_names",
    "rope_natural_frequency",
    "split_parameters",
]

STATE_NAMES = ("z1", "theta", "gap_B", "gap_C", "dz1", "dtheta", "dgap_B", "dgap_C")
ALGEBRAIC_NAMES = ("lam_B", "lam_C")

# name in the parameter vector -> (problem section, field); None: set specially
PHYSICAL_PARAMETERS: tuple[tuple[str, tuple[str, str] | None], ...] = (
    ("m1", ("equipment", "mass")),
    ("I_G", ("equipment", "inertia_about_cg")),
    ("R", ("equipment", "cg_below_hook")),
    ("L", ("equipment", "width")),
    ("H", ("equipment", "isolator_depth")),
    ("theta0", ("equipment", "initial_tilt")),
    ("K", ("isolator", "stiffness")),
    ("C", ("isolator", "damping")),
    ("S", ("isolator", "stroke")),
    ("m2", ("isolator", "plunger_mass_b")),
    ("m3", ("isolator", "plunger_mass_c")),
    ("k_es", ("isolator", "endstop_stiffness")),
    ("c_es", ("isolator", "endstop_damping")),
    ("k_ex", ("isolator", "extension_stop_stiffness")),
    ("c_ex", ("isolator", "extension_stop_damping")),
    ("l_R0", ("rope", "initial_length")),
    ("A_r", ("rope", "metallic_area")),
    ("E_r", ("rope", "youngs_modulus")),
    ("n_r", ("rope", "falls")),
    ("C_r", ("rope", "damping")),
    ("H0", ("platform", "initial_clearance")),
    ("w_p", ("smoothing", "platform_gap")),
    ("f_cap", ("smoothing", "platform_force_cap")),
    ("tau", ("smoothing", "contact_rate_time")),
    ("w_r", ("smoothing", "rope_slack")),
    ("w_es", ("smoothing", "endstop_penetration")),
    ("w_v", ("smoothing", "damper_velocity")),
    ("g", None),
)


@dataclass(frozen=True)
class ModelStructure:
    """What changes the equations themselves (everything else is a parameter).

    Two problems with equal structures share one built model (and one
    integrator), whatever their numbers.
    """

    variant: str = "derived"
    damping_law: str = "quadratic"
    one_way_damper: bool = False
    length_dependent_stiffness: bool = True
    heave: HeaveStructure = field(default_factory=lambda: HarmonicHeave(1))
    payout: PayoutStructure = field(default_factory=lambda: PiecewiseLinearPayout((0.0,)))
    steady_start: bool = False
    """start in the steady response to the (harmonic) crane-tip heave instead of at rest (``model.start``)"""
    compensator: CompensatorStructure = field(default_factory=NoCompensation)
    """the heave compensator's equations (:mod:`isolator_opt.physics.compensators`); its states follow the eight"""

    def __post_init__(self) -> None:
        if self.variant not in MODEL_VARIANTS:
            raise ValueError(f"model variant must be one of {MODEL_VARIANTS}, got {self.variant!r}")
        if self.steady_start and not hasattr(self.heave, "complex_components"):
            raise ValueError("a steady start needs a crane-tip heave that is a sum of harmonics (complex_components)")
        if self.damping_law not in ISOLATOR_LAWS:
            raise ValueError(f"damping law must be one of {tuple(ISOLATOR_LAWS)}, got {self.damping_law!r}")

    @property
    def platform_state(self) -> bool:
        """Whether the platform's height has a constant state of its own, the last (with a compensator)."""
        return bool(self.compensator.state_names)

    @property
    def law_states(self) -> int:
        """The damping law's own states, for both isolators (B's first)."""
        return 2 * len(ISOLATOR_LAWS[self.damping_law].states)

    @property
    def device_states(self) -> int:
        """The states after the model's eight: the compensator's, the law's, then the platform's shift (if any)."""
        return len(self.compensator.state_names) + self.law_states + int(self.platform_state)

    @property
    def compensator_slice(self) -> slice:
        """The compensator's states within the state vector."""
        return slice(8, 8 + len(self.compensator.state_names))

    def law_slice(self, isolator: int) -> slice:
        """Isolator ``isolator``'s (0: B, 1: C) law states within the state vector."""
        n = len(ISOLATOR_LAWS[self.damping_law].states)
        start = 8 + len(self.compensator.state_names) + isolator * n
        return slice(start, start + n)

    @classmethod
    def from_problem(cls, problem: Problem) -> ModelStructure:
        """The structure of ``problem``'s model."""
        return cls(
            variant=problem.model.variant,
            damping_law=problem.isolator.damping_law,
            one_way_damper=problem.isolator.one_way_damper,
            length_dependent_stiffness=problem.rope.length_dependent_stiffness,
            heave=problem.sea.structure(),
            payout=problem.payout.structure(),
            steady_start=problem.model.start == "steady",
            compensator=problem.compensator.structure(),
        )


def parameter_names(structure: ModelStructure) -> tuple[str, ...]:
    """The parameter vector's entry names: physical, ``law_*``, the heave's, the payout's, the compensator's."""
    law = ISOLATOR_LAWS[structure.damping_law]
    return (
        tuple(n for n, _ in PHYSICAL_PARAMETERS)
        + tuple(f"law_{q.name}" for q in law.parameters)
        + tuple(structure.heave.parameter_names)
        + tuple(structure.payout.parameter_names)
        + tuple(structure.compensator.parameter_names)
    )


@dataclass(frozen=True)
class ModelParameters:
    """The parameter vector's entries by role (CasADi expressions)."""

    physical: dict[str, Any]
    """by the names of :data:`PHYSICAL_PARAMETERS`"""
    law: dict[str, Any]
    """the damping law's extra parameters, by their names (without ``law_``)"""
    heave: Any
    """the heave input's slice"""
    payout: Any
    """the payout input's slice"""
    compensator: Any
    """the compensator's slice"""


def split_parameters(structure: ModelStructure, p: Any) -> ModelParameters:
    """``p`` (the whole parameter vector) cut into its roles, in the order of :func:`parameter_names`."""
    law = ISOLATOR_LAWS[structure.damping_law]
    n_phys, n_law = len(PHYSICAL_PARAMETERS), len(law.parameters)
    n_heave, n_payout = len(structure.heave.parameter_names), len(structure.payout.parameter_names)
    start_heave = n_phys + n_law
    start_compensator = start_heave + n_heave + n_payout
    return ModelParameters(
        physical={n: p[i] for i, (n, _) in enumerate(PHYSICAL_PARAMETERS)},
        law={q.name: p[n_phys + i] for i, q in enumerate(law.parameters)},
        heave=p[start_heave : start_heave + n_heave],
        payout=p[start_heave + n_heave : start_compensator],
        compensator=p[start_compensator:],
    )


@dataclass
class LandingModel:
    """A built landing DAE: symbols, expressions and CasADi Functions.

    Attributes
    ----------
    structure : ModelStructure
    parameter_names : tuple of str
        Names of the entries of the parameter vector ``p`` (:func:`parameter_names`).
    dae : dict
        ``{'t', 'x', 'z', 'p', 'ode', 'alg'}`` for ``casadi.integrator``.
    initial_state : casadi.Function
        ``(p) -> (x0, z0)``: the consistent state at t = 0.
    outputs : casadi.Function
        ``(t, x, z, p) -> named outputs`` (see :data:`OUTPUT_NAMES`).
    explicit_ode : casadi.Function
        ``(t, x, p) -> dx/dt`` with the contact forces eliminated in closed
        form (valid where every rate-augmented gap is positive): the same
        equations as an ODE, for ODE solvers (the scipy benchmark).
    outputs_given_heave : casadi.Function or None
        ``(t, x, z, p, h) -> named outputs`` with ``h`` the crane-tip heave
        and its rate, for heaves whose structure evaluates them faster on a
        grid (``series``); None otherwise.
    """

    structure: ModelStructure
    parameter_names: tuple[str, ...]
    dae: dict[str, Any]
    initial_state: ca.Function
    outputs: ca.Function
    explicit_ode: ca.Function
    outputs_given_heave: ca.Function | None = None

    def parameter_vector(self, problem: Problem) -> np.ndarray:
        """The numerical parameter vector of ``problem`` for this model."""
        if ModelStructure.from_problem(problem) != self.structure:
            raise ValueError("problem's model structure differs from this model's; build it with build_model")
        values: list[float] = []
        for _, where in PHYSICAL_PARAMETERS:
            if where is None:
                values.append(GRAVITY)
            else:
                values.append(float(getattr(getattr(problem, where[0]), where[1])))
        law = problem.isolator.law_parameter_values()
        values += [law[q.name] for q in ISOLATOR_LAWS[self.structure.damping_law].parameters]
        values += problem.sea.parameter_values()
        values += problem.payout.parameter_values_for(problem)
        values += problem.compensator.parameter_values()
        return np.array(values, dtype=float)

    def index(self, name: str) -> int:
        """Position of parameter ``name`` in the parameter vector."""
        return self.parameter_names.index(name)


@dataclass
class _Symbols:
    """The symbols of the DAE and the parameters by role."""

    t: Any
    x: Any
    z: Any
    p: Any
    params: ModelParameters

    @property
    def P(self) -> dict[str, Any]:
        return self.params.physical


@dataclass
class _Inputs:
    """Crane-tip heave, payout and the rope stiffness they set, as expressions of time."""

    zf: Any
    dzf: Any
    zf0: Any
    """z_f(0): the elongation is measured from the winch position at t = 0"""
    s: Any
    v: Any
    v_winch: Any
    """the winch's own release velocity (schedule and feedback), without the compensator's payout"""
    K_r: Any
    dK_r: Any
    K_r0: Any


@dataclass
class _Forces:
    """The forces of the smooth model (N) and the kinematics they are written in."""

    geometry: BodyGeometry
    attach_v: tuple[Any, Any]
    e: Any
    du: Any
    F_r: Any
    lam: list[Any]
    gap: list[Any]
    gap_rate: list[Any]
    plunger: tuple[Any, Any]
    delta: list[Any]
    ddelta: list[Any]
    F_iso: list[Any]
    F_es: list[Any]
    mu: list[Any]
    N: list[Any]
    F_hook: Any
    """the force that holds the body at A (the rope's, or a compensator's)"""
    ctx: HookContext
    de: Any = 0
    """the rope's elongation rate (m/s)"""


def _symbols(structure: ModelStructure) -> _Symbols:
    p = ca.SX.sym("p", len(parameter_names(structure)))
    return _Symbols(
        t=ca.SX.sym("t"),
        x=ca.SX.sym("x", 8 + structure.device_states),
        z=ca.SX.sym("z", len(ALGEBRAIC_NAMES)),
        p=p,
        params=split_parameters(structure, p),
    )


def _inputs(structure: ModelStructure, sym: _Symbols, heave: tuple[Any, Any] | None = None) -> _Inputs:
    """The inputs as expressions of time, or with the crane-tip heave and its rate given as ``heave``."""
    zf, dzf = heave if heave is not None else structure.heave.expressions(sym.t, sym.params.heave)[:2]
    zf0, _, _ = structure.heave.expressions(0.0, sym.params.heave)
    s, v_winch = structure.payout.expressions(sym.t, sym.params.payout, (zf - zf0, dzf))
    s_c, v_c = structure.compensator.payout_offset(sym.params.compensator, sym.x[structure.compensator_slice])
    s, v = s + s_c, v_winch + v_c
    K_r, dK_r, K_r0 = rope_stiffness(structure.length_dependent_stiffness, sym.P, s, v)
    return _Inputs(zf, dzf, zf0, s, v, v_winch, K_r, dK_r, K_r0)


INITIAL_NEWTON_STEPS = 8
"""Newton steps for the hanging plungers' rest penetration (quadratic convergence: 1e-16 in 3-5 from the start)."""


def _rest_on_preloaded_spring(law: Any, P: dict[str, Any], law_params: dict[str, Any], rest: Any) -> Any:
    """m: the extension stop's penetration that holds a plunger against a law's own spring and ``rest`` (N).

    ``k_ex smax(pen, w_es) - F_s(-pen) = rest``: the stop carries the
    plunger's share of the weight and the spring's force at ``-pen`` (a
    precharged gas spring's ``F_0``, which the stop holds). Newton from the
    stiff stop's answer ``(rest + F_s(0)) / k_ex``, with the spring's slope by
    automatic differentiation; the stop dominates the slope (the spring's is
    ``K``, the stop's ``k_ex``), so the steps converge as for the linear law.
    """
    s = ca.SX.sym("compression")
    spring = law.spring_force(s, P["K"], law_params)
    slope = ca.jacobian(spring, s)
    pen = (rest + ca.substitute(spring, s, 0)) / (P["k_ex"] + P["K"])
    for _ in range(INITIAL_NEWTON_STEPS):
        f_s, k_s = ca.substitute([spring, slope], [s], [-pen])
        residual = P["k_ex"] * smooth_max0(pen, P["w_es"]) - f_s - rest
        pen = pen - residual / (P["k_ex"] * smooth_step(pen, P["w_es"]) + k_s)
    return pen


def _lowest_gap(P: dict[str, Any], gaps: tuple[Any, Any]) -> Any:
    """m: a smooth minimum of the two gaps (over the platform's smoothing width)."""
    return 0.5 * (gaps[0] + gaps[1] - ca.sqrt((gaps[0] - gaps[1]) ** 2 + P["w_p"] ** 2))


def _initial_state(
    structure: ModelStructure, sym: _Symbols, geometry: BodyGeometry, K_r0: Any, calm: bool = False
) -> tuple[Any, ...]:
    """``(x0, z0, e0, rest)``: at rest, hanging on the rope, the plungers on their extension stops.

    ``e0`` is the rope elongation at t = 0 that carries the hanging weight
    (and a compensator's moving mass); ``rest`` the compensator's rest
    (:meth:`~isolator_opt.physics.compensators.CompensatorStructure.initial`).
    ``calm``: the compensator's rest with the crane tip still (the point the
    steady start's response is taken about).
    """
    P = sym.P
    m1, m2, m3, g = P["m1"], P["m2"], P["m3"], P["g"]
    (zB0, zC0), z_plat = geometry.attach0, geometry.z_platform
    # force scale of each contact: the plunger's weight, for the platform too,
    # so that the smoothed contact's far field (scale * w_p / gap) stays a small
    # fraction of the plunger's weight and the touchdown is short and inelastic
    # (measured: scaling the platform with half the equipment's weight
    # decelerated the plunger over centimetres and cut the touchdown peak by 12 %)
    weight = (m2 * g, m3 * g)
    attach0 = (zB0, zC0)
    law = ISOLATOR_LAWS[structure.damping_law]
    lam0, delta0 = [], []
    for i in range(2):
        gap0 = z_plat - attach0[i]
        lam = weight[i] * capped_barrier(gap0 / P["w_p"], P["f_cap"])
        # plunger at rest on its extension stop: K pen + k_ex smax(pen, w_es) = m g - lam,
        # with pen = -delta the bumper's penetration. Newton from the unsmoothed answer:
        # the left side is convex and increasing and the start lies right of the root,
        # so the steps fall monotonically onto it. (A fixed point on the bumper alone
        # diverges once K > k_ex: measured, a 900 g start transient at K = 1e10 N/m.)
        rest = weight[i] - lam
        if law.spring is None:
            pen = rest / (P["k_ex"] + P["K"])
            for _ in range(INITIAL_NEWTON_STEPS):
                residual = P["K"] * pen + P["k_ex"] * smooth_max0(pen, P["w_es"]) - rest
                pen = pen - residual / (P["K"] + P["k_ex"] * smooth_step(pen, P["w_es"]))
        else:
            pen = _rest_on_preloaded_spring(law, P, sym.params.law, rest)
        lam0.append(lam)
        delta0.append(-pen)
    hanging = (m1 + m2 + m3) * g - lam0[0] - lam0[1]
    gaps0 = (z_plat - (zB0 - delta0[0]), z_plat - (zC0 - delta0[1]))
    _, dzf0, _ = structure.heave.expressions(0.0, sym.params.heave)
    _, v_winch0 = structure.payout.expressions(0.0, sym.params.payout, (0, dzf0))
    ctx0 = HookContext(0.0, P, 0, 0, None, 0, 0 if calm else dzf0, v_winch0, _lowest_gap(P, gaps0))
    device0, F_r0, rest = structure.compensator.initial(sym.params.compensator, P, hanging, ctx0)
    e0 = smooth_max0_inverse(F_r0, K_r0 * P["w_r"]) / K_r0
    platform0 = [0] if structure.platform_state else []
    # a law's states are 0 at rest (LawState)
    law0 = [0] * structure.law_states
    x0 = ca.vertcat(0, P["theta0"], gaps0[0], gaps0[1], 0, 0, 0, 0, *device0, *law0, *platform0)
    z0 = ca.vertcat(lam0[0] / weight[0], lam0[1] / weight[1])
    return x0, z0, e0, rest


def _forces(
    structure: ModelStructure,
    sym: _Symbols,
    inputs: _Inputs,
    geometry: BodyGeometry,
    e0: Any,
    rest: Any,
    linearising: bool = False,
) -> _Forces:
    P, x, z = sym.P, sym.x, sym.z
    q, qd, xd = x[:4], x[4:8], x[structure.compensator_slice]
    zB, zC = geometry.attach
    vB, vC = ca.jtimes(zB, q, qd), ca.jtimes(zC, q, qd)
    # the platform's shift for a compensated steady start (build_model): a constant state, the last
    z_plat = geometry.z_platform + x[x.numel() - 1] if structure.platform_state else geometry.z_platform
    weight = (P["m2"] * P["g"], P["m3"] * P["g"])

    device, c = structure.compensator, sym.params.compensator
    lowest = _lowest_gap(P, (q[2], q[3]))
    ctx = HookContext(
        sym.t, P, q[0], qd[0], None, inputs.zf - inputs.zf0, inputs.dzf, inputs.v_winch, lowest, rest, linearising
    )
    end, end_rate = device.rope_end(c, xd, ctx)
    u = inputs.zf + inputs.s
    du = inputs.dzf + inputs.v
    e = e0 + end - (u - inputs.zf0)
    de = end_rate - du
    F_r = one_sided_kelvin_voigt(e, de, inputs.K_r, P["C_r"], P["w_r"])
    ctx = dataclasses.replace(ctx, rope_force=F_r)
    F_hook = device.hook_force(c, xd, ctx)

    lam = [weight[0] * z[0], weight[1] * z[1]]
    gap = [q[2], q[3]]
    gap_rate = [qd[2], qd[3]]
    plunger = (z_plat - gap[0], z_plat - gap[1])
    plunger_v = (-gap_rate[0], -gap_rate[1])
    attach, attach_v = (zB, zC), (vB, vC)
    delta = [attach[i] - plunger[i] for i in range(2)]
    ddelta = [attach_v[i] - plunger_v[i] for i in range(2)]
    law = ISOLATOR_LAWS[structure.damping_law]
    if law.states:
        assert law.state_force is not None  # register_law
        F_iso = [
            law.state_force(delta[i], ddelta[i], x[structure.law_slice(i)], P["K"], P["C"], P["w_v"], sym.params.law)
            for i in range(2)
        ]
    else:
        F_iso = [
            law.force(delta[i], ddelta[i], P["K"], P["C"], P["w_v"], structure.one_way_damper, sym.params.law)
            for i in range(2)
        ]
    F_es = [one_sided_kelvin_voigt(delta[i] - P["S"], ddelta[i], P["k_es"], P["c_es"], P["w_es"]) for i in range(2)]
    # extension stop: a bumper that the plunger hangs on (penetration -delta); it pulls the plunger up
    mu = [one_sided_kelvin_voigt(-delta[i], -ddelta[i], P["k_ex"], P["c_ex"], P["w_es"]) for i in range(2)]
    N = [F_iso[i] + F_es[i] - mu[i] for i in range(2)]
    return _Forces(
        geometry, attach_v, e, du, F_r, lam, gap, gap_rate, plunger, delta, ddelta, F_iso, F_es, mu, N, F_hook, ctx, de
    )


def _equations(structure: ModelStructure, sym: _Symbols, forces: _Forces) -> tuple[Any, Any, Any]:
    """``(ode, alg, qdd)``: the equations of motion and the smoothed platform complementarities."""
    P, x, z = sym.P, sym.x, sym.z
    q, qd = x[:4], x[4:8]
    m2, m3, g = P["m2"], P["m3"], P["g"]
    M, rhs, _ = body_equations(structure.variant, P, q, qd, forces.geometry, forces.F_hook, forces.N)
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    acc_body = ca.vertcat(M[1, 1] * rhs[0] - M[0, 1] * rhs[1], -M[1, 0] * rhs[0] + M[0, 0] * rhs[1]) / det
    # plunger: m_i d2p_i/dt2 = m_i g + N_i - lam_i, and d2g_i/dt2 = -d2p_i/dt2
    N, lam = forces.N, forces.lam
    acc_gap = -ca.vertcat((m2 * g + N[0] - lam[0]) / m2, (m3 * g + N[1] - lam[1]) / m3)
    qdd = ca.vertcat(acc_body, acc_gap)
    device_rates = structure.compensator.rates(sym.params.compensator, x[structure.compensator_slice], forces.ctx)
    platform_rate = [0] if structure.platform_state else []
    ode = ca.vertcat(qd, qdd, *device_rates, *_law_rates(structure, sym, forces), *platform_rate)
    tau = P["tau"]
    gap, gap_rate = forces.gap, forces.gap_rate
    # the smoothed complementarity solved for the force in closed form (capped_barrier):
    # the residual's derivative in z is 1, whatever the gap (the Fischer-Burmeister
    # residual's fell as 1/z^2 under load, and IDAS's Newton iteration failed at slams)
    alg = ca.vertcat(
        z[0] - capped_barrier((gap[0] + tau * gap_rate[0]) / P["w_p"], P["f_cap"]),
        z[1] - capped_barrier((gap[1] + tau * gap_rate[1]) / P["w_p"], P["f_cap"]),
    )
    return ode, alg, qdd


def _law_rates(structure: ModelStructure, sym: _Symbols, forces: _Forces) -> list[Any]:
    """The damping law's states' rates, isolator B's then C's (none for a law without states)."""
    law = ISOLATOR_LAWS[structure.damping_law]
    if not law.states:
        return []
    assert law.state_rates is not None  # register_law
    P, x = sym.P, sym.x
    rates: list[Any] = []
    for i in range(2):
        states = x[structure.law_slice(i)]
        rates += list(
            law.state_rates(forces.delta[i], forces.ddelta[i], states, P["K"], P["C"], P["w_v"], sym.params.law)
        )
    return rates


def _outputs(structure: ModelStructure, sym: _Symbols, inputs: _Inputs, forces: _Forces, qdd: Any) -> dict[str, Any]:
    """:data:`OUTPUT_NAMES`, with the potentials of the smoothed force laws."""
    P, x = sym.P, sym.x
    q, qd, xd = x[:4], x[4:8], x[structure.compensator_slice]
    device, c = structure.compensator, sym.params.compensator
    g, m1, m2, m3 = P["g"], P["m1"], P["m2"], P["m3"]
    weight = (m2 * g, m3 * g)
    law = ISOLATOR_LAWS[structure.damping_law]
    f = forces
    # potentials of the conservative limits (no damping, tau = 0): energy tests
    V = -g * (m1 * f.geometry.z_G + m2 * f.plunger[0] + m3 * f.plunger[1])
    V += inputs.K_r * smooth_max0_integral(f.e, P["w_r"])
    for i in range(2):
        V += law.stored_energy(f.delta[i], P["K"], sym.params.law)
        V += P["k_es"] * smooth_max0_integral(f.delta[i] - P["S"], P["w_es"])
        V += P["k_ex"] * smooth_max0_integral(-f.delta[i], P["w_es"])
        V += -weight[i] * P["w_p"] * capped_barrier_integral(f.gap[i] / P["w_p"], P["f_cap"])
    V += device.potential(c, xd, f.ctx)
    supply = -f.F_r * f.du + inputs.dK_r * smooth_max0_integral(f.e, P["w_r"])
    # each force's part beyond its potential's gradient, times its rate (the contact's: the Baumgarte term)
    dissipated = (f.F_r - inputs.K_r * smooth_max0(f.e, P["w_r"])) * f.de
    for i in range(2):
        dissipated += (f.F_iso[i] - law.spring_force(f.delta[i], P["K"], sym.params.law)) * f.ddelta[i]
        dissipated += (f.F_es[i] - P["k_es"] * smooth_max0(f.delta[i] - P["S"], P["w_es"])) * f.ddelta[i]
        dissipated -= (f.mu[i] - P["k_ex"] * smooth_max0(-f.delta[i], P["w_es"])) * f.ddelta[i]
        conservative_contact = weight[i] * capped_barrier(f.gap[i] / P["w_p"], P["f_cap"])
        dissipated -= (f.lam[i] - conservative_contact) * f.gap_rate[i]
    dissipated += device.dissipation(c, xd, f.ctx)
    if law.states and law.state_energy is not None:
        # what a law's states store (a compressed oil column) is potential, not loss: its rate comes off
        rates = _law_rates(structure, sym, forces)
        n = len(law.states)
        for i in range(2):
            states = x[structure.law_slice(i)]
            stored = law.state_energy(states, sym.params.law)
            V += stored
            dissipated -= ca.dot(ca.gradient(stored, states), ca.vertcat(*rates[i * n : (i + 1) * n]))
    stroke = device.stroke(c, xd, f.ctx)[0]
    return output_table(
        P,
        q,
        qd,
        qdd,
        f.geometry,
        delta=f.delta,
        delta_rate=f.ddelta,
        isolator_force=f.F_iso,
        endstop_force=f.F_es,
        extension_force=f.mu,
        platform_force=f.lam,
        gap=f.gap,
        closing_speed=[-r for r in f.gap_rate],
        attach_velocity=f.attach_v,
        rope_tension=f.F_r,
        rope_elongation=f.e,
        rope_stiffness=inputs.K_r,
        heave=inputs.zf,
        payout=inputs.s,
        release_velocity=inputs.v,
        potential_energy=V,
        supply_power=supply,
        extra_kinetic_energy=device.kinetic(c, xd),
        hook_force=f.F_hook,
        compensator_stroke=stroke,
        compensator_payout=device.payout_offset(c, xd)[0],
        dissipated_power=dissipated,
    )


def _explicit_ode(sym: _Symbols, forces: _Forces, ode: Any) -> ca.Function:
    """The ODE with the contact forces eliminated: ``z = capped_barrier(a)`` (the algebraic equations, solved)."""
    P = sym.P
    tau = P["tau"]
    gap, gap_rate = forces.gap, forces.gap_rate
    a_args = ca.vertcat(
        (gap[0] + tau * gap_rate[0]) / P["w_p"],
        (gap[1] + tau * gap_rate[1]) / P["w_p"],
    )
    z_explicit = capped_barrier(a_args, P["f_cap"])
    ode_explicit = ca.substitute(ode, sym.z, z_explicit)
    ode_explicit = ca.substitute(ode_explicit, sym.z, z_explicit)  # a_args depend on x only
    return ca.Function("landing_ode", [sym.t, sym.x, sym.p], [ode_explicit], ["t", "x", "p"], ["xdot"])


STEADY_DOFS = (0, 2, 3)
"""The coordinates of the steady start's forced response: the hook's heave and the two plunger gaps.

The rotation is left out: vertical crane-tip motion drives it only through
the tilt's small lever (parametrically), and its free swing from the initial
tilt (the paper's ``theta0``, not an equilibrium) is undamped, so a linear
steady state would be singular at the swing's frequency, inside the wave band.
"""


def _contact_forces_at(sym: _Symbols, forces: _Forces, x: Any) -> Any:
    """The algebraic states (contact forces in plunger weights) that satisfy the DAE's equations at ``x``."""
    P = sym.P
    args = [(forces.gap[i] + P["tau"] * forces.gap_rate[i]) / P["w_p"] for i in range(2)]
    z = ca.vertcat(*(capped_barrier(a, P["f_cap"]) for a in args))
    return ca.substitute(z, sym.x, x)


def _steady_response_at_start(
    structure: ModelStructure, sym: _Symbols, geometry: BodyGeometry, e0: Any, x_rest: Any, rest: Any
) -> Any:
    """The state's offset at t = 0 from rest to the steady response to the crane-tip heave, winch at rest.

    The suspended phase linearised about the rest state ``x_rest``:
    ``dy/dt = A y + b_z zeta + b_v dzeta/dt`` with ``y = x - x_rest`` and
    ``zeta = z_f - z_f(0)`` (the rope's elongation is measured from the crane
    tip at t = 0). For ``z_f = sum_k a_k sin(w_k t + phi_k)`` the particular
    solution is ``y = sum_k a_k Im(X_k e^(i (w_k t + phi_k))) + A^-1 b_z z_f(0)``
    with ``(i w_k - A) X_k = b_z + i w_k b_v``: the first term oscillates with
    the waves, the second moves the rest state from the crane tip's position
    at t = 0 to its mean. Only the coordinates of :data:`STEADY_DOFS` respond
    (the rotation keeps its tilt at rest). A payout that feeds the heave back
    (``v = v_sched + k dz_f/dt``) moves the hook by ``(1 + k) zeta`` and is
    included; the scheduled part starts at t = 0.
    """
    P, x = sym.P, sym.x
    zeta, dzeta = ca.SX.sym("zeta"), ca.SX.sym("dzeta")
    tau = ca.SX.sym("t_aux")
    # the heave-dependent part of the payout (exactly linear in the heave for the feedback law)
    s_fb, v_fb = structure.payout.expressions(tau, sym.params.payout, (zeta, dzeta))
    s_0, v_0 = structure.payout.expressions(tau, sym.params.payout, (0, 0))
    s_heave, v_heave = s_fb - s_0, v_fb - v_0
    # the fed-back payout changes the rope's length too, and its stiffness with it (a first-order
    # term: the static elongation times the stiffness change)
    # and a compensator's payout (an active drive's states are rows of the response)
    s_c, v_c = structure.compensator.payout_offset(sym.params.compensator, x[structure.compensator_slice])
    K_r, dK_r, K_r0 = rope_stiffness(structure.length_dependent_stiffness, P, s_heave + s_c, v_heave + v_c)
    aux = _Inputs(zeta, dzeta, 0, s_heave + s_c, v_heave + v_c, v_heave, K_r, dK_r, K_r0)
    forces = _forces(structure, sym, aux, geometry, e0, rest, linearising=True)
    ode, _, _ = _equations(structure, sym, forces)
    args = [(forces.gap[i] + P["tau"] * forces.gap_rate[i]) / P["w_p"] for i in range(2)]
    ode = ca.substitute(ode, sym.z, ca.vertcat(*(capped_barrier(a, P["f_cap"]) for a in args)))
    n_x = x.numel()
    # the device's states respond; the platform's constant state (the last, if any) does not
    rows = list(STEADY_DOFS) + [4 + i for i in STEADY_DOFS] + list(range(8, n_x - int(structure.platform_state)))
    # t = 0 in what a device reads of time (an MRU's noise): the response is taken about the start
    at_rest = [x, zeta, dzeta, tau, sym.t]
    values = [x_rest, 0, 0, 0, 0]
    A = ca.substitute(ca.jacobian(ode, x)[rows, rows], ca.vertcat(*at_rest), ca.vertcat(*values))
    b_z = ca.substitute(ca.jacobian(ode, zeta)[rows, :], ca.vertcat(*at_rest), ca.vertcat(*values))
    b_v = ca.substitute(ca.jacobian(ode, dzeta)[rows, :], ca.vertcat(*at_rest), ca.vertcat(*values))
    n = len(rows)
    # one component's response at t = 0, Im(X c) for z_f's complex amplitude c = re + i im, through the real
    # form of (i w - A) X = b_z + i w b_v: [-A, -w I; w I, -A] [Re X; Im X] = [b_z; w b_v]; a Function mapped
    # over the components keeps it one solve of 2n unknowns however many components there are
    A_s, bz_s, bv_s = ca.SX.sym("A", n, n), ca.SX.sym("bz", n), ca.SX.sym("bv", n)
    re, im, freq = ca.SX.sym("re"), ca.SX.sym("im"), ca.SX.sym("f")
    w = 2 * math.pi * freq
    eye = ca.SX.eye(n)
    system = ca.vertcat(ca.horzcat(-A_s, -w * eye), ca.horzcat(w * eye, -A_s))
    X = ca.solve(system, ca.vertcat(bz_s, w * bv_s))
    y_k = X[:n] * im + X[n:] * re
    component = ca.Function("steady_component", [A_s, bz_s, bv_s, re, im, freq], [y_k])
    heave = sym.params.heave
    res, ims, freqs = structure.heave.complex_components(heave)  # type: ignore[attr-defined] - checked
    zf0, _, _ = structure.heave.expressions(0.0, heave)
    # the constant part (the rest moved to the heave's mean) without a device's pure integrators (an active
    # drive's payout): they have no static response; their constant is set below
    free = {8 + i for i in structure.compensator.integrator_states}
    kept = [k for k, r in enumerate(rows) if r not in free]
    y = ca.SX.zeros(len(rows))
    y[kept] = ca.solve(A[kept, kept], b_z[kept]) * zf0
    n_comp = res.numel()
    if n_comp:
        ys = component.map(n_comp)(
            A, b_z, b_v, ca.reshape(res, 1, n_comp), ca.reshape(ims, 1, n_comp), ca.reshape(freqs, 1, n_comp)
        )
        y += ca.sum2(ys)
    if free:
        # a pure integrator's constant is free: choose it so that the device's integrators read 0 at t = 0
        # (an active drive has paid out nothing yet), and move the rest by its static response to that
        # constant (a payout offset lowers the load rigidly). Otherwise its oscillating part at t = 0 (up to
        # the heave's own excursion, over a metre at Hs 3 m) would start the load off its rest level and
        # the plungers off the problem's clearance (measured: into the platform at Hs 2.9 m, Tp 13 s)
        free_at = [k for k, r in enumerate(rows) if r in free]
        c = -y[free_at]
        y[free_at] = y[free_at] + c
        y[kept] = y[kept] - ca.solve(A[kept, kept], ca.mtimes(A[kept, free_at], c))
    offset = ca.SX.zeros(n_x)
    offset[rows] = y
    return offset


@functools.lru_cache(maxsize=32)
def build_model(structure: ModelStructure) -> LandingModel:
    """Build (once per structure) the CasADi landing DAE."""
    sym = _symbols(structure)
    P, x = sym.P, sym.x
    geometry = body_geometry(P, x[0], x[1])
    inputs = _inputs(structure, sym)
    x0, z0, e0, rest = _initial_state(structure, sym, geometry, inputs.K_r0, calm=structure.steady_start)
    if structure.steady_start:
        offset = _steady_response_at_start(structure, sym, geometry, e0, x0, rest)
        if structure.platform_state:
            # a compensated load hangs at t = 0 where the device holds it (an isolated one near its mean
            # level), up to the heave's excursion away from its rest under the crane tip's position at t = 0:
            # the platform goes the problem's clearance under the plungers as they start, not under that rest
            # (measured: a passive compensator at Hs 2 m, Tp 13 s started 4 of 60 landings with a plunger in
            # the platform, and IDAS's consistent initialisation failed). The heave-only response moves the
            # body and the plungers together (the rotation keeps its tilt), so the gaps keep their rest
            # values; the shift is a constant state, not an expression in the DAE (the steady response's
            # solves would be in every residual call: gcc took minutes and gigabytes to compile it)
            shift = offset[0]
            offset[2] = offset[2] + shift
            offset[3] = offset[3] + shift
            offset[x0.numel() - 1] = shift
        x0 = x0 + offset
    forces = _forces(structure, sym, inputs, geometry, e0, rest)
    if structure.steady_start:
        z0 = _contact_forces_at(sym, forces, x0)
    ode, alg, qdd = _equations(structure, sym, forces)
    out_expr = _outputs(structure, sym, inputs, forces, qdd)
    # the geometry and input helpers rebuild sin/cos of the tilt and of the wave
    # wherever they are used, and SX does not merge equal subexpressions by
    # itself: merged, the residual has 4 sines and 3 cosines instead of 14 and
    # 12 (measured: 402 -> 350 instructions, 1.23 -> 0.81 us per evaluation)
    ode, alg = ca.cse([ode, alg])
    explicit_ode = _explicit_ode(sym, forces, ode)
    t, z, p = sym.t, sym.z, sym.p
    outputs = ca.Function(
        "landing_outputs", [t, x, z, p], ca.cse(list(out_expr.values())), ["t", "x", "z", "p"], list(out_expr)
    )
    initial_state = ca.Function("landing_initial_state", [p], [x0, z0], ["p"], ["x0", "z0"])
    dae = {"t": t, "x": x, "z": z, "p": p, "ode": ode, "alg": alg}
    return LandingModel(
        structure=structure,
        parameter_names=parameter_names(structure),
        dae=dae,
        initial_state=initial_state,
        outputs=outputs,
        explicit_ode=explicit_ode,
        outputs_given_heave=_outputs_given_heave(structure, sym, geometry, e0, rest),
    )


def _outputs_given_heave(structure: ModelStructure, sym: _Symbols, geometry: BodyGeometry, e0: Any, rest: Any) -> Any:
    """``(t, x, z, p, h) -> outputs`` with the crane-tip heave and its rate as the input ``h``, or None.

    For a heave whose values on a grid are cheaper in numpy than in the
    outputs' expressions (a sea of many components: :meth:`series`), the
    same outputs with the heave taken as given: the same equations, the same
    names.
    """
    if not hasattr(structure.heave, "series"):
        return None
    h = ca.SX.sym("h", 2)
    inputs = _inputs(structure, sym, (h[0], h[1]))
    forces = _forces(structure, sym, inputs, geometry, e0, rest)
    _, _, qdd = _equations(structure, sym, forces)
    out = _outputs(structure, sym, inputs, forces, qdd)
    return ca.Function(
        "landing_outputs_h", [sym.t, sym.x, sym.z, sym.p, h], ca.cse(list(out.values())),
        ["t", "x", "z", "p", "h"], list(out),
    )  # fmt: skip


def rope_natural_frequency(problem: Problem) -> float:
    """Heave natural frequency of the suspended system at t = 0, rad/s."""
    return math.sqrt(problem.rope_stiffness_initial / problem.total_mass)
