"""The body's kinematics and equations of motion, shared by the smooth DAE and the hybrid method.

Coordinates (z positive down, SI): ``z1`` the vertical displacement of the
hook point A, ``theta`` the rotation about A (positive lowers B). Body points
relative to A in the body frame (x right, z down): G = (0, R), B = (L/2, H),
C = (-L/2, H); a point's height is ``z = z1 + xb sin(theta) + zb cos(theta)``
(``docs/model.md``). The functions take the model's parameters by name
(``P["R"]``, ...) as CasADi expressions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca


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
    """The kinematics of docs/model.md: body point (xb, zb) at ``z1 + xb sin(theta) + zb cos(theta)``."""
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


def rope_stiffness(length_dependent: bool, P: dict[str, Any], payout: Any, rate: Any) -> tuple[Any, Any, Any]:
    """Rope stiffness ``n E A / l(t)`` (N/m), its rate (N/m/s) and its value at t = 0.

    ``l(t) = l_R0 + payout``; with ``length_dependent`` false the stiffness stays at its t = 0 value.
    """
    n_EA = P["n_r"] * P["E_r"] * P["A_r"]
    if length_dependent:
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
    virtual work. ``paper``: Eq. (3), (4) and (15) as printed (paper notes 9-10).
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
