"""Isolator force laws, one file each, chosen by name from :data:`ISOLATOR_LAWS` (see :mod:`.base`).

Built in: :mod:`.linear` and :mod:`.quadratic` (the paper's two laws); :mod:`.orifice` (an orifice damper
with a check and a relief valve, and a linear damper with a check valve); :mod:`.hydropneumatic` (a
precharged polytropic gas spring); :mod:`.constant_force` (a damper held at a set force);
:mod:`.compressible` (an orifice damper whose oil column is compressible: a law with a state, the pressure).
"""

from __future__ import annotations

from . import compressible, constant_force, hydropneumatic, linear, orifice, quadratic  # noqa: F401 - each registers
from .base import (
    ISOLATOR_LAWS,
    IsolatorLaw,
    LawCheck,
    LawForce,
    LawParameter,
    LawSpring,
    LawState,
    law_names,
    register_law,
)

__all__ = [
    "ISOLATOR_LAWS",
    "IsolatorLaw",
    "LawCheck",
    "LawForce",
    "LawParameter",
    "LawSpring",
    "LawState",
    "law_names",
    "register_law",
]
