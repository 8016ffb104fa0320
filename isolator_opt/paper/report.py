"""A reproduction written out: the figures (PNG), ``comparison.md`` / ``.csv`` and ``reproduce.json``.

Reads the report of :func:`isolator_opt.paper.reproduce.reproduce`; computes
nothing. Every file is written whole (:func:`isolator_opt.files.write_atomic`),
and ``MANIFEST.json``, written last, lists the set with each file's SHA-256:
a directory without it, or whose files do not match it, is an interrupted or
mixed set (:func:`isolator_opt.files.manifest_complete`).
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Problem
from ..files import MANIFEST, remove_manifest, write_manifest, write_text_atomic
from . import comparison as cmp
from .reproduce import ReproduceSettings

__all__ = ["FILES", "reproduction_data", "write_reproduction"]

FILES = (
    "fig4.png",
    "fig4_exact.png",
    "fig5_K2e6.png",
    "fig5_K2e5.png",
    "fig6.png",
    "fig7.png",
    "fig7_landing.png",
    "comparison.md",
    "comparison.csv",
    "reproduce.json",
)
"""What :func:`write_reproduction` writes, in order (then the manifest)."""


def reproduction_data(problem: Problem, settings: ReproduceSettings, report: dict[str, Any]) -> dict[str, Any]:
    """``reproduce.json``: the problem, the settings, every number of the report as plain data (SI)."""
    f4 = report["fig4"]
    return {
        "params": problem.to_dict(),
        "settings": asdict(settings),
        "release": report["release"],
        "numerical_check": report["numerical_check"],
        "calibration": {k: v.to_dict() for k, v in report["calibration"].items()},
        "dae_release_m_per_s": report["dae_release"],
        "fig4": {
            "amplitudes": f4["amplitudes"].tolist(),
            "frequencies": f4["frequencies"].tolist(),
            "maps": {k: np.where(np.isnan(v), None, v).tolist() for k, v in f4["maps"].items()},
        },
        "fig5": [
            {
                "stiffness": c["stiffness"],
                "damping_law": c["damping_law"],
                "paper_peak_accel": c["paper_peak_accel"],
                "smooth": c["smooth"].metrics.to_dict(),
                "hybrid": None if c["hybrid"] is None else c["hybrid"].metrics.to_dict(),
            }
            for c in report["fig5"]
        ],
        "fig6": report["fig6"].to_dict(),
        "fig7": report["fig7"].to_dict(),
        "comparison": [asdict(r) for r in report["rows"]],
        "timings_s": report["timings"],
    }


def write_reproduction(problem: Problem, settings: ReproduceSettings, report: dict[str, Any], out: Path) -> list[str]:
    """Write every file of :data:`FILES` into ``out`` (which must exist); returns their names."""
    from ..plots import plot_damping_sweep, plot_landing, plot_release_velocity_map, plot_sea_state_sweep, save_figure

    figures = {}
    f4 = report["fig4"]
    figures["fig4.png"] = lambda: plot_release_velocity_map(
        f4["amplitudes"], f4["frequencies"], f4["maps"]["paper-printed"], "Fig. 4: Eq. (30), printed beta"
    )
    figures["fig4_exact.png"] = lambda: plot_release_velocity_map(
        f4["amplitudes"], f4["frequencies"], f4["maps"]["exact"], "Fig. 4: exact closed form, |a| <= 0.5 g"
    )
    for tag, stiffness in (("K2e6", 2e6), ("K2e5", 2e5)):
        cases = [c for c in report["fig5"] if c["stiffness"] == stiffness]
        results = [c["smooth"] for c in cases] + [c["hybrid"] for c in cases if c["hybrid"] is not None]
        labels = [f"{c['damping_law']}, smooth DAE" for c in cases]
        labels += [f"{c['damping_law']}, hybrid" for c in cases if c["hybrid"] is not None]
        figures[f"fig5_{tag}.png"] = lambda results=results, labels=labels: plot_landing(results, labels)
    figures["fig6.png"] = lambda: plot_damping_sweep(report["fig6"])
    figures["fig7.png"] = lambda: plot_sea_state_sweep(report["fig7"])
    figures["fig7_landing.png"] = lambda: plot_sea_state_sweep(report["fig7"], "peak_accel_landing")
    rows = report["rows"]
    texts = {
        "comparison.md": cmp.to_markdown(rows),
        "comparison.csv": cmp.to_csv(rows),
        "reproduce.json": json.dumps(reproduction_data(problem, settings, report), indent=1, default=float) + "\n",
    }
    remove_manifest(out)  # from here until the manifest is written again, the directory holds no complete set
    for name in FILES:
        if name in figures:
            save_figure(figures[name](), out / name)
        else:
            write_text_atomic(out / name, texts[name])
    write_manifest(out, FILES, {"made_by": "isolator-opt reproduce", "settings": asdict(settings)})
    return [*FILES, MANIFEST]
