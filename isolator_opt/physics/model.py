r"""The landing model as one smooth semi-explicit DAE in CasADi (no I/O here).

Bodies and coordinates (``../shared/MODEL.md``; z positive down, SI)::

    q = [z1, theta, g2, g3]      z1: vertical displacement of the hook point A (m)
                                 theta: rotation about A, positive lowers B (rad)
                                 g2, g3: gaps between the plungers at B and C and the
                                 platform (m); the plunger position is z_platform - g_i
                                 (the gap, not the position, is the state, so that IDAS's
                                 relative error test resolves a loaded contact's 1e-8 m gap)
    x = [q, dq/dt]               8 differential states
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
balance (NOTES.md 9-10).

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
(:func:`isolator_opt.smoothing.one_sided_kelvin_voigt`). Contacts (algebraic
equations), smoothed Fischer-Burmeister on rate-augmented gaps:

- platform: ``FB((g_i + tau g_i') / w_p, lam_i) = 0``, ``g_i = z_platform - p_i``,

i.e. ``gap * force = w_p * m_i g`` with gap > 0: the smoothing width ``w_p``
(m) is the gap at which the platform carries the plunger's weight; the rate
term (``tau``, s) makes a landing inelastic (the plunger cannot rebound) and
keeps IDAS robust (CASADI-NOTES). Both -> 0 (``w_p`` faster) is the hard
complementarity limit.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..config.parameters import GRAVITY, MODEL_VARIANTS, Problem
from .inputs import HarmonicHeave, PiecewiseLinearPayout
from .laws import ISOLATOR_LAWS
from .smoothing import (
    fischer_burmeister,
    one_sided_kelvin_voigt,
    smooth_max0_integral,
    smooth_max0_inverse,
)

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
    heave: HarmonicHeave = field(default_factory=lambda: HarmonicHeave(1))
    payout: PiecewiseLinearPayout = field(default_factory=lambda: PiecewiseLinearPayout((0.0,)))

    def __post_init__(self) -> None:
        if self.variant not in MODEL_VARIANTS:
            raise ValueError(f"model variant must be one of {MODEL_VARIANTS}, got {self.variant!r}")
        if self.damping_law not in ISOLATOR_LAWS:
            raise ValueError(f"damping law must be one of {tuple(ISOLATOR_LAWS)}, got {self.damping_law!r}")

    @classmethod
    def from_problem(cls, problem: Problem) -> ModelStructure:
        """The structure of ``problem``'s model."""
        return cls(
            variant=problem.model.variant,
            damping_law=problem.isolator.damping_law,
            one_way_damper=problem.isolator.one_way_damper,
            length_dependent_stiffness=problem.rope.length_dependent_stiffness,
            heave=HarmonicHeave.for_sea(problem.sea),
            payout=PiecewiseLinearPayout.for_payout(problem.payout),
        )


@dataclass
class LandingModel:
    """A built landing DAE: symbols, expressions and CasADi Functions.

    Attributes
    ----------
    structure : ModelStructure
    parameter_names : tuple of str
        Names of the entries of the parameter vector ``p`` (physical ones,
        then ``heave_*``, ``payout_v*`` and ``payout_gain``).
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
    """

    structure: ModelStructure
    parameter_names: tuple[str, ...]
    dae: dict[str, Any]
    initial_state: ca.Function
    outputs: ca.Function
    explicit_ode: ca.Function

    def parameter_vector(self, problem: Problem) -> np.ndarray:
        """The numerical parameter vector of ``problem`` for this model."""
        if ModelStructure.from_problem(problem) != self.structure:
            raise ValueError("problem's model structure differs from this model's; build it with build_model")
        values: list[float] = []
        for name, where in PHYSICAL_PARAMETERS:
            if where is None:
                values.append(GRAVITY)
            else:
                values.append(float(getattr(getattr(problem, where[0]), where[1])))
        values += self.structure.heave.parameter_values(problem.sea)
        values += self.structure.payout.parameter_values(problem.payout)
        return np.array(values, dtype=float)

    def index(self, name: str) -> int:
        """Position of parameter ``name`` in the parameter vector."""
        return self.parameter_names.index(name)


OUTPUT_NAMES = (
    "a_G",
    "v_G",
    "z_G",
    "theta_rate",
    "theta_ddot",
    "delta",
    "delta_rate",
    "isolator_force",
    "endstop_force",
    "extension_force",
    "platform_force",
    "gap",
    "attach_velocity",
    "rope_tension",
    "rope_elongation",
    "rope_stiffness",
    "heave",
    "payout",
    "release_velocity",
    "kinetic_energy",
    "potential_energy",
    "supply_power",
)
"""Outputs of :attr:`LandingModel.outputs`; 2-vectors are (B, C)."""


@dataclass(frozen=True)
class BodyGeometry:
    """Heights (m, down positive) of the body's points as CasADi expressions of ``z1``, ``theta``."""

    z_G: Any
    attach: tuple[Any, Any]
    """isolator attachment points B and C"""
    attach0: tuple[Any, Any]
    """the same at t = 0 (z1 = 0, theta = theta0)"""
    z_platform: Any
    """platform top: clearance H0 under the lowest attachment point at t = 0"""


def body_geometry(P: dict[str, Any], z1: Any, theta: Any) -> BodyGeometry:
    """The kinematics of MODEL.md: body point (xb, zb) at ``z1 + xb sin(theta) + zb cos(theta)``."""
    R, L, H = P["R"], P["L"], P["H"]

    def height(xb: Any, zb: Any, z1_: Any, th_: Any) -> Any:
        return z1_ + xb * ca.sin(th_) + zb * ca.cos(th_)

    attach0 = (height(L / 2, H, 0, P["theta0"]), height(-L / 2, H, 0, P["theta0"]))
    return BodyGeometry(
        z_G=height(0, R, z1, theta),
        attach=(height(L / 2, H, z1, theta), height(-L / 2, H, z1, theta)),
        attach0=attach0,
        z_platform=ca.fmax(attach0[0], attach0[1]) + P["H0"],
    )


def rope_stiffness(structure: ModelStructure, P: dict[str, Any], payout: Any, rate: Any) -> tuple[Any, Any, Any]:
    """Rope stiffness ``n E A / l(t)`` (N/m), its rate (N/m/s) and its value at t = 0."""
    n_EA = P["n_r"] * P["E_r"] * P["A_r"]
    if structure.length_dependent_stiffness:
        return n_EA / (P["l_R0"] + payout), -n_EA * rate / (P["l_R0"] + payout) ** 2, n_EA / P["l_R0"]
    return n_EA / P["l_R0"], 0, n_EA / P["l_R0"]


def body_equations(
    variant: str, P: dict[str, Any], q: Any, qd: Any, geometry: BodyGeometry, rope_force: Any, legs: Sequence[Any]
) -> tuple[Any, Any, list[Any]]:
    """The body's mass matrix (2x2) and right-hand side in (z1, theta), and the legs' force directions.

    ``M_body [z1'', theta''] = F_body``; a compressive leg force ``N_i`` at B or C
    enters ``F_body`` as ``-N_i * arms[i]`` (the same directions carry the
    constraint forces of the hybrid method). ``derived``: Lagrange's equations
    of the kinetic energy of G and the rotation, generalised forces from the
    virtual work. ``paper``: Eq. (3), (4) and (15) as printed (NOTES 9-10).
    """
    m1, I_G, R, L, H, g = P["m1"], P["I_G"], P["R"], P["L"], P["H"], P["g"]
    qb, qbd = q[:2], qd[:2]
    th = q[1]
    if variant == "derived":
        vG = ca.jtimes(geometry.z_G, q, qd)
        xG_dot = -R * ca.cos(th) * qd[1]  # horizontal velocity of G (A moves vertically only)
        T_body = 0.5 * m1 * (vG**2 + xG_dot**2) + 0.5 * I_G * qd[1] ** 2
        M_body = ca.hessian(T_body, qbd)[0]
        bias = ca.jtimes(ca.gradient(T_body, qbd), qb, qbd) - ca.gradient(T_body, qb)
        arms = [ca.jacobian(geometry.attach[i], qb).T for i in range(2)]
        # generalised forces: gravity at G, rope at A (z1), legs at B and C
        F_body = m1 * g * ca.jacobian(geometry.z_G, qb).T - rope_force * ca.vertcat(1, 0) - bias
    else:
        M_body = ca.diag(ca.vertcat(m1, I_G + m1 * R**2))
        # the paper's arms (H - R) of Eq. (15)
        arms = [
            ca.vertcat(1, L / 2 * ca.cos(th) - (H - R) * ca.sin(th)),
            ca.vertcat(1, -(L / 2 * ca.cos(th) + (H - R) * ca.sin(th))),
        ]
        F_body = ca.vertcat(
            m1 * g + m1 * R * qd[1] ** 2 - rope_force,
            -m1 * R * qd[1] * qd[0] - rope_force * R * th,
        )
    for i in range(2):
        F_body = F_body - legs[i] * arms[i]
    return M_body, F_body, arms


@functools.lru_cache(maxsize=32)
def build_model(structure: ModelStructure) -> LandingModel:
    """Build (once per structure) the CasADi landing DAE."""
    heave, payout = structure.heave, structure.payout
    names = tuple(n for n, _ in PHYSICAL_PARAMETERS)
    names += tuple(
        f"heave_{kind}_{k}" for kind in ("amplitude", "frequency", "phase") for k in range(heave.n_components)
    )
    names += tuple(f"payout_v{k}" for k in range(len(payout.times))) + ("payout_gain",)

    t = ca.SX.sym("t")
    x = ca.SX.sym("x", 8)
    z = ca.SX.sym("z", len(ALGEBRAIC_NAMES))
    p = ca.SX.sym("p", len(names))
    P = {n: p[i] for i, n in enumerate(names[: len(PHYSICAL_PARAMETERS)])}
    p_heave = p[len(PHYSICAL_PARAMETERS) : len(PHYSICAL_PARAMETERS) + heave.n_params]
    p_payout = p[len(PHYSICAL_PARAMETERS) + heave.n_params :]

    m1, I_G, R, g = P["m1"], P["I_G"], P["R"], P["g"]
    m2, m3 = P["m2"], P["m3"]
    q, qd = x[:4], x[4:]
    z1, th = q[0], q[1]
    geometry = body_geometry(P, z1, th)
    zG, (zB, zC) = geometry.z_G, geometry.attach
    vB, vC = ca.jtimes(zB, q, qd), ca.jtimes(zC, q, qd)
    (zB0, zC0), z_plat = geometry.attach0, geometry.z_platform

    # -- inputs
    zf, dzf, _ = heave.expressions(t, p_heave)
    zf0, _, _ = heave.expressions(0.0, p_heave)
    s, v = payout.expressions(t, p_payout, (zf - zf0, dzf))
    K_r, dK_r, K_r0 = rope_stiffness(structure, P, s, v)

    # -- consistent initial state (at rest, plungers hanging on their extension stops)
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
        lam = weight[i] * P["w_p"] / gap0
        # plunger at rest on its extension stop: 0 = m g + K delta - F_ex - lam with
        # F_ex the bumper force at penetration -delta (a fixed point: the bumper's
        # smoothing changes the linear answer by ~w_es^2 / penetration)
        pen = (weight[i] - lam) / (P["k_ex"] + P["K"])
        for _ in range(3):
            f_ex = weight[i] - lam - P["K"] * pen
            pen = smooth_max0_inverse(f_ex, P["k_ex"] * P["w_es"]) / P["k_ex"]
        lam0.append(lam)
        delta0.append(-pen)
    F_r0 = (m1 + m2 + m3) * g - lam0[0] - lam0[1]
    e0 = smooth_max0_inverse(F_r0, K_r0 * P["w_r"]) / K_r0
    x0 = ca.vertcat(0, P["theta0"], z_plat - (zB0 - delta0[0]), z_plat - (zC0 - delta0[1]), 0, 0, 0, 0)
    z0 = ca.vertcat(lam0[0] / weight[0], lam0[1] / weight[1])

    # -- forces
    u = zf + s
    du = dzf + v
    e = e0 + z1 - (u - zf0)
    de = qd[0] - du
    F_r = one_sided_kelvin_voigt(e, de, K_r, P["C_r"], P["w_r"])

    lam = [weight[0] * z[0], weight[1] * z[1]]
    gap = [q[2], q[3]]
    gap_rate = [qd[2], qd[3]]
    plunger = (z_plat - gap[0], z_plat - gap[1])
    plunger_v = (-gap_rate[0], -gap_rate[1])
    attach, attach_v = (zB, zC), (vB, vC)
    delta = [attach[i] - plunger[i] for i in range(2)]
    ddelta = [attach_v[i] - plunger_v[i] for i in range(2)]
    F_iso = [law(delta[i], ddelta[i], P["K"], P["C"], P["w_v"], structure.one_way_damper) for i in range(2)]
    F_es = [one_sided_kelvin_voigt(delta[i] - P["S"], ddelta[i], P["k_es"], P["c_es"], P["w_es"]) for i in range(2)]
    # extension stop: a bumper that the plunger hangs on (penetration -delta); it pulls the plunger up
    mu = [one_sided_kelvin_voigt(-delta[i], -ddelta[i], P["k_ex"], P["c_ex"], P["w_es"]) for i in range(2)]
    N = [F_iso[i] + F_es[i] - mu[i] for i in range(2)]

    # -- equations of motion of the body
    M, rhs, _ = body_equations(structure.variant, P, q, qd, geometry, F_r, N)
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    acc_body = ca.vertcat(M[1, 1] * rhs[0] - M[0, 1] * rhs[1], -M[1, 0] * rhs[0] + M[0, 0] * rhs[1]) / det
    # plunger: m_i d2p_i/dt2 = m_i g + N_i - lam_i, and d2g_i/dt2 = -d2p_i/dt2
    acc_gap = -ca.vertcat((m2 * g + N[0] - lam[0]) / m2, (m3 * g + N[1] - lam[1]) / m3)
    qdd = ca.vertcat(acc_body, acc_gap)
    ode = ca.vertcat(qd, qdd)

    tau = P["tau"]
    alg = ca.vertcat(
        fischer_burmeister((gap[0] + tau * gap_rate[0]) / P["w_p"], z[0]),
        fischer_burmeister((gap[1] + tau * gap_rate[1]) / P["w_p"], z[1]),
    )
    # the geometry and input helpers rebuild sin/cos of the tilt and of the wave
    # wherever they are used, and SX does not merge equal subexpressions by
    # itself: merged, the residual has 4 sines and 3 cosines instead of 14 and
    # 12 (measured: 402 -> 350 instructions, 1.23 -> 0.81 us per evaluation)
    ode, alg = ca.cse([ode, alg])

    # -- outputs
    vG_ = ca.jtimes(zG, q, qd)
    a_G = ca.jtimes(vG_, q, qd) + ca.jtimes(vG_, qd, qdd)
    T_all = 0.5 * m1 * (vG_**2 + (R * ca.cos(th) * qd[1]) ** 2) + 0.5 * I_G * qd[1] ** 2
    T_all += 0.5 * m2 * qd[2] ** 2 + 0.5 * m3 * qd[3] ** 2
    # potentials of the conservative limits (no damping, tau = 0): energy tests
    V = -g * (m1 * zG + m2 * plunger[0] + m3 * plunger[1])
    V += K_r * smooth_max0_integral(e, P["w_r"])
    for i in range(2):
        V += 0.5 * P["K"] * delta[i] ** 2
        V += P["k_es"] * smooth_max0_integral(delta[i] - P["S"], P["w_es"])
        V += P["k_ex"] * smooth_max0_integral(-delta[i], P["w_es"])
        V += -weight[i] * P["w_p"] * ca.log(gap[i] / P["w_p"])
    supply = -F_r * du + dK_r * smooth_max0_integral(e, P["w_r"])
    zG0 = body_geometry(P, 0, P["theta0"]).z_G
    out_expr = {
        "a_G": a_G,
        "v_G": vG_,
        "z_G": zG - zG0,
        "theta_rate": qd[1],
        "theta_ddot": qdd[1],
        "delta": ca.vertcat(*delta),
        "delta_rate": ca.vertcat(*ddelta),
        "isolator_force": ca.vertcat(*F_iso),
        "endstop_force": ca.vertcat(*F_es),
        "extension_force": ca.vertcat(*mu),
        "platform_force": ca.vertcat(*lam),
        "gap": ca.vertcat(*gap),
        "attach_velocity": ca.vertcat(vB, vC),
        "rope_tension": F_r,
        "rope_elongation": e,
        "rope_stiffness": K_r,
        "heave": zf,
        "payout": s,
        "release_velocity": v,
        "kinetic_energy": T_all,
        "potential_energy": V,
        "supply_power": supply,
    }
    assert tuple(out_expr) == OUTPUT_NAMES
    outputs = ca.Function(
        "landing_outputs", [t, x, z, p], ca.cse(list(out_expr.values())), ["t", "x", "z", "p"], list(out_expr)
    )
    initial_state = ca.Function("landing_initial_state", [p], [x0, z0], ["p"], ["x0", "z0"])

    # explicit elimination of the contacts: FB(a, b) = 0 <=> b = 1 / a (a > 0)
    a_args = ca.vertcat(
        (gap[0] + tau * gap_rate[0]) / P["w_p"],
        (gap[1] + tau * gap_rate[1]) / P["w_p"],
    )
    z_explicit = 1.0 / a_args
    ode_explicit = ca.substitute(ode, z, z_explicit)
    ode_explicit = ca.substitute(ode_explicit, z, z_explicit)  # a_args depend on x only
    explicit_ode = ca.Function("landing_ode", [t, x, p], [ode_explicit], ["t", "x", "p"], ["xdot"])

    dae = {"t": t, "x": x, "z": z, "p": p, "ode": ode, "alg": alg}
    return LandingModel(
        structure=structure,
        parameter_names=names,
        dae=dae,
        initial_state=initial_state,
        outputs=outputs,
        explicit_ode=explicit_ode,
    )


def rope_natural_frequency(problem: Problem) -> float:
    """Heave natural frequency of the suspended system at t = 0, rad/s."""
    return math.sqrt(problem.rope_stiffness_initial / problem.total_mass)
