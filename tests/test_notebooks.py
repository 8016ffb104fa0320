"""Every notebook in notebooks/ runs top to bottom (so none can rot), and is stored executed.

The notebooks run as ``notebooks/execute.py`` runs them to store their
outputs: the code cells in order in one namespace, as a kernel would,
without needing Jupyter (the notebooks only use the project's own
dependencies). A failing cell fails the test with the cell's number.
"""

from __future__ import annotations

import importlib.util
import json

import pytest

from .conftest import ROOT

NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def _executor():
    spec = importlib.util.spec_from_file_location("notebook_execute", ROOT / "notebooks" / "execute.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_there_are_notebooks() -> None:
    assert NOTEBOOKS


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs(path) -> None:
    outputs = _executor().run_notebook(path, store=False)
    assert any(cell for cell in outputs), f"{path.name} shows nothing"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_stored_executed(path) -> None:
    """A reader sees the outputs without running it: every code cell was run and stored (``execute.py``)."""
    cells = [c for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code"]
    assert [c.get("execution_count") for c in cells] == list(range(1, len(cells) + 1))
    assert any(c["outputs"] for c in cells)
