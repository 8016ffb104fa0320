"""The problem files that come with the package (``problems/`` in the repository), found by name.

They are installed as the package data ``isolator_opt.problems``, so that a
plain ``pip install`` has them: ``isolator-opt simulate paper`` and
``load_problem("size_isolator")`` find them from any directory, and
``isolator-opt problems`` lists them. A path that exists always wins over a
name.
"""

from __future__ import annotations

import importlib.resources
import os
from pathlib import Path

SHIPPED_PACKAGE = "isolator_opt.problems"
"""The package whose data files are the shipped problems."""

__all__ = ["SHIPPED_PACKAGE", "describe_problem", "resolve_problem", "shipped_problems"]


def shipped_problems() -> dict[str, Path]:
    """The shipped problem files by name (the file name without ``.toml``), sorted by name."""
    root = importlib.resources.files(SHIPPED_PACKAGE)
    found = {Path(str(p)).stem: Path(str(p)) for p in root.iterdir() if str(p).endswith(".toml")}
    return dict(sorted(found.items()))


def resolve_problem(name_or_path: str | os.PathLike[str]) -> str:
    """The file to read: ``name_or_path`` if it exists, else the shipped problem of that name (``paper`` or
    ``paper.toml``), else ``name_or_path`` unchanged (so that reading it reports the missing file)."""
    text = os.fsdecode(os.fspath(name_or_path))
    if os.path.exists(text):
        return text
    head, tail = os.path.split(text)
    if not head:
        stem = tail.removesuffix(".toml")
        shipped = shipped_problems()
        if stem in shipped:
            return str(shipped[stem])
    return text


def describe_problem(path: Path) -> str:
    """The first comment line of a problem file (what it is), without the ``#``."""
    for line in path.read_text(encoding="utf-8").splitlines():
        stripped = line.strip()
        if stripped.startswith("#"):
            return stripped.lstrip("#").strip()
        if stripped:
            break
    return ""
