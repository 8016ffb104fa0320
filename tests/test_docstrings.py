"""Every public function and class of the package says what it does (python-control's docstring test)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import isolator_opt

from .conftest import ROOT

MODULES = [
    m.name.removeprefix("isolator_opt.")
    for m in pkgutil.walk_packages(isolator_opt.__path__, "isolator_opt.")
    if not m.name.endswith("__main__")  # the entry script runs the CLI when imported
]


@pytest.mark.parametrize("name", MODULES)
def test_public_objects_have_docstrings(name: str) -> None:
    module = importlib.import_module(f"isolator_opt.{name}")
    assert module.__doc__, f"isolator_opt.{name} has no module docstring"
    missing = []
    for attr, obj in vars(module).items():
        if attr.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and not inspect.getdoc(obj):
            missing.append(attr)
    assert not missing, f"isolator_opt.{name}: no docstring on {missing}"


REFERENCE = re.compile(r":(?:mod|func|class|data|meth|attr):`~?(isolator_opt\.[A-Za-z_][A-Za-z_0-9.]*[A-Za-z_0-9])`")


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for attr in parts[i:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return False
        return True
    return False


def test_every_cross_reference_in_the_docstrings_resolves() -> None:
    """A docstring that names ``isolator_opt.x.y`` points at something that exists (modules move)."""
    broken = []
    for path in sorted((ROOT / "isolator_opt").rglob("*.py")):
        for dotted in REFERENCE.findall(path.read_text(encoding="utf-8")):
            if not _resolves(dotted):
                broken.append(f"{path.relative_to(ROOT)}: {dotted}")
    assert not broken, broken
