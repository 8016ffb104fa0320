"""Isolator force laws, one file each, chosen by name from :data:`ISOLATOR_LAWS` (see :mod:`.base`).

Built in: :mod:`.linear` and :mod:`.quadratic` (the paper's two laws).
"""

from __future__ import annotations

from . import linear, quadratic  # noqa: F401 - each registers its law
from .base import ISOLATOR_LAWS, IsolatorLaw, LawForce, LawParameter, law_names, register_law

__all__ = ["ISOLATOR_LAWS", "IsolatorLaw", "LawForce", "LawParameter", "law_names", "register_law"]
