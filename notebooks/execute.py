"""Run the notebooks of this folder top to bottom and store what they show (text and figures) in them.

    python notebooks/execute.py                          # every notebook here
    python notebooks/execute.py landing_walkthrough.ipynb

No Jupyter is needed: the code cells run in order in one namespace, as a
kernel would, from this folder; what a cell prints, the value of its last
expression and every figure it leaves open become the cell's stored outputs.
``tests/test_notebooks.py`` runs the notebooks the same way (without storing),
so a notebook that no longer runs fails the tests.
"""

from __future__ import annotations

import ast
import base64
import contextlib
import io
import json
import os
import sys
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

HERE = Path(__file__).resolve().parent
FIGURE_DPI = 80
"""dpi of the stored figures (small enough for the repository, large enough to read)."""


class CellError(RuntimeError):
    """A code cell raised: the notebook, the cell's number and its source are in the message."""


def _figure_output(fig: Figure) -> dict[str, Any]:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=FIGURE_DPI)
    return {
        "data": {
            "image/png": base64.b64encode(buffer.getvalue()).decode("ascii"),
            "text/plain": [f"<Figure size {fig.get_figwidth():g}x{fig.get_figheight():g} inches>"],
        },
        "metadata": {},
        "output_type": "display_data",
    }


def _run_cell(source: str, namespace: dict[str, Any], label: str) -> tuple[str, Any]:
    """Execute one cell; its printed text and the value of its last expression (None if it ends otherwise)."""
    tree = ast.parse(source, filename=label)
    last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(tree, label, "exec"), namespace)  # noqa: S102 - a notebook is code to run
        value = eval(compile(ast.Expression(last.value), label, "eval"), namespace) if last else None  # noqa: S307
    return printed.getvalue(), value


def run_notebook(path: str | os.PathLike[str], *, store: bool = False) -> list[list[dict[str, Any]]]:
    """Run every code cell of the notebook at ``path`` in order; the outputs of each code cell.

    With ``store``, the outputs are written into the notebook (to a temporary
    file, then renamed over it).

    Raises
    ------
    CellError
        If a cell raises (the notebook is then left as it was).
    """
    path = Path(path)
    notebook = json.loads(path.read_text(encoding="utf-8"))
    namespace: dict[str, Any] = {"__name__": "__main__"}
    all_outputs: list[list[dict[str, Any]]] = []
    count = 0
    before = os.getcwd()
    os.chdir(path.parent)
    try:
        plt.close("all")
        for number, cell in enumerate(notebook["cells"]):
            if cell["cell_type"] != "code":
                continue
            count += 1
            source = "".join(cell["source"])
            label = f"{path.name}[cell {number}]"
            try:
                printed, value = _run_cell(source, namespace, label)
            except Exception as err:  # noqa: BLE001 - reported with the cell
                raise CellError(f"{label} failed: {err!r}\n{source}") from err
            outputs: list[dict[str, Any]] = []
            if printed:
                outputs.append({"name": "stdout", "output_type": "stream", "text": printed.splitlines(keepends=True)})
            figures = [plt.figure(n) for n in plt.get_fignums()]
            if value is not None and not isinstance(value, Figure):
                outputs.append(
                    {
                        "data": {"text/plain": repr(value).splitlines(keepends=True)},
                        "execution_count": count,
                        "metadata": {},
                        "output_type": "execute_result",
                    }
                )
            outputs += [_figure_output(fig) for fig in figures]
            plt.close("all")
            cell["outputs"] = outputs
            cell["execution_count"] = count
            all_outputs.append(outputs)
    finally:
        os.chdir(before)
    if store:
        notebook.setdefault("metadata", {})["language_info"] = {
            "name": "python",
            "version": ".".join(map(str, sys.version_info[:3])),
        }
        tmp = path.with_suffix(".ipynb.part")
        tmp.write_text(json.dumps(notebook, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        tmp.replace(path)
    return all_outputs


def main(argv: list[str]) -> int:
    """Run and store the notebooks named in ``argv`` (default: every notebook of this folder)."""
    paths = [HERE / name for name in argv] or sorted(HERE.glob("*.ipynb"))
    for path in paths:
        outputs = run_notebook(path, store=True)
        figures = sum(o["output_type"] == "display_data" for cell in outputs for o in cell)
        print(f"{path.name}: {len(outputs)} code cells run, {figures} figure(s) stored")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
