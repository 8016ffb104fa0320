"""Every public function and class of the package says what it does (python-control's docstring test)."""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest

import isolator_opt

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
