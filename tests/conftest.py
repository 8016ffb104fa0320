"""Shared fixtures: the shipped paper problem, loaded once."""

from __future__ import annotations

from pathlib import Path

import pytest

from isolator_opt.config import Problem
from isolator_opt.config.problem_files import load_problem

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def paper() -> Problem:
    """``problems/paper.toml``: the paper's case with the documented assumptions."""
    return load_problem(ROOT / "problems" / "paper.toml")
