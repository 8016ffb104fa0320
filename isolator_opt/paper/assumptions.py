"""How the paper-case results move with each value the paper does not give (the assumptions table).

Each assumed parameter of :data:`SENSITIVITY_PARAMETERS` is moved alone to a
low and a high value within its plausible range, and the Fig. 5 peaks and
the section 4 release velocities are recomputed (``isolator-opt sensitivity``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..config import Problem
from ..errors import SolverError
from ..physics.inputs import SinusoidSea
from ..solvers.simulate import simulate
from .comparison import FIG5_CASES
from .release_velocity import release_velocity_report

SENSITIVITY_PARAMETERS: tuple[tuple[str, str, str, str, Any], ...] = (
    # (label, section, key, unit, (low, high) from nominal)
    ("rope falls n_r", "rope", "falls", "-", lambda v: (max(1, round(2 * v / 3)), round(4 * v / 3))),
    ("rope modulus E_r", "rope", "youngs_modulus", "Pa", lambda v: (80e9, 110e9)),
    ("rope damping C_r", "rope", "damping", "N s/m", lambda v: (0.5 * v, 2.0 * v)),
    ("width L", "equipment", "width", "m", lambda v: (0.75 * v, 1.25 * v)),
    ("isolator depth H", "equipment", "isolator_depth", "m", lambda v: (v - 2.0, v + 2.0)),
    ("inertia I_G", "equipment", "inertia_about_cg", "kg m2", lambda v: (0.7 * v, 1.3 * v)),
    ("end-stop stiffness", "isolator", "endstop_stiffness", "N/m", lambda v: (0.3 * v, 3.0 * v)),
    ("extension-stop stiffness", "isolator", "extension_stop_stiffness", "N/m", lambda v: (0.3 * v, 3.0 * v)),
)
"""The assumed parameters and their ranges; each moves alone, the rest as in the problem."""

_QUICK = ("rope falls n_r", "end-stop stiffness")


def _metrics(problem: Problem) -> dict[str, float | None]:
    out: dict[str, float | None] = {}
    for stiffness, law, _ in FIG5_CASES:
        tag = f"K {stiffness:.0e} {law}"
        try:
            m = simulate(problem.replace(isolator={"stiffness": stiffness, "damping_law": law})).metrics
            out[f"{tag}: peak_accel (m/s2)"] = m.peak_accel
            out[f"{tag}: peak_accel_landing (m/s2)"] = m.peak_accel_landing
        except SolverError:
            out[f"{tag}: peak_accel (m/s2)"] = None
            out[f"{tag}: peak_accel_landing (m/s2)"] = None
    sea = problem.sea
    if not isinstance(sea, SinusoidSea):
        raise ValueError(f"the sensitivity's release velocity needs sea.kind = 'sinusoid', got {sea.kind!r}")
    rv = release_velocity_report(problem, frequency=sea.frequency, amplitude=sea.amplitude, phase=sea.phase)
    out["release velocity Eq. 30 corrected (m/min)"] = rv["paper_corrected"]["m_per_min"]
    out["release velocity Eq. 30 printed (m/min)"] = rv["paper_printed"]["m_per_min"]
    out["release velocity exact two-sided (m/min)"] = rv["exact_two_sided"]["m_per_min"]
    out["release velocity exact one-sided (m/min)"] = rv["exact_one_sided"]["m_per_min"]
    return out


def sensitivity_table(problem: Problem, *, quick: bool = False) -> list[dict[str, Any]]:
    """How the Fig. 5 peaks and the release velocity move with each assumed parameter.

    Each parameter of :data:`SENSITIVITY_PARAMETERS` is set to its low and
    its high value alone (``problem.replace``), everything else as in
    ``problem`` (its own solver settings, its sea and payout). For each of the
    four Fig. 5 cases (K 2e6 / 2e5 x quadratic / linear) the landing is
    simulated and ``peak_accel`` (whole run) and ``peak_accel_landing`` (from
    the first touchdown on) recorded; the release velocities (Eq. 30 both
    betas, exact two- and one-sided, at the problem's sea state) come from
    :func:`isolator_opt.paper.release_velocity.release_velocity_report`. A landing
    whose integration fails gives None.

    Parameters
    ----------
    problem : Problem
        The nominal problem (its ``sea`` must be a sinusoid).
    quick : bool, optional
        Only two parameters (rope falls, end-stop stiffness): for tests.

    Returns
    -------
    list of dict
        One row per (parameter, metric): ``parameter`` (label), ``key``
        (``section.key``), ``unit``, ``low``, ``nominal``, ``high`` (the
        parameter's values), ``metric``, ``value_low``, ``value_nominal``,
        ``value_high``.
    """
    nominal_metrics = _metrics(problem)
    rows: list[dict[str, Any]] = []
    for label, section, key, unit, span in SENSITIVITY_PARAMETERS:
        if quick and label not in _QUICK:
            continue
        nominal = getattr(getattr(problem, section), key)
        low, high = span(nominal)
        low_metrics = _metrics(problem.replace(**{section: {key: low}}))
        high_metrics = _metrics(problem.replace(**{section: {key: high}}))
        for metric, value in nominal_metrics.items():
            rows.append(
                {
                    "parameter": label,
                    "key": f"{section}.{key}",
                    "unit": unit,
                    "low": low,
                    "nominal": nominal,
                    "high": high,
                    "metric": metric,
                    "value_low": low_metrics[metric],
                    "value_nominal": value,
                    "value_high": high_metrics[metric],
                }
            )
    return rows


def format_sensitivity(rows: Sequence[Mapping[str, Any]], *, skip_unchanged: bool = True) -> str:
    """A Markdown table of :func:`sensitivity_table` (metric values at low / nominal / high).

    With ``skip_unchanged`` the rows whose three values are identical (e.g.
    the release velocities, which do not depend on ``L``, ``H``, ``I_G`` or
    the stops) are left out and listed in a note below the table.
    """
    header = "| parameter | low / nominal / high | metric | at low | nominal | at high |"
    lines = [header, "|---|---|---|---|---|---|"]

    def num(v: Any) -> str:
        return "fail" if v is None else f"{v:.4g}"

    unchanged: dict[str, list[str]] = {}
    shown_rows = []
    for r in rows:
        if skip_unchanged and r["value_low"] == r["value_nominal"] == r["value_high"] is not None:
            unchanged.setdefault(r["parameter"], []).append(r["metric"])
        else:
            shown_rows.append(r)
    last = None
    for r in shown_rows:
        head = (r["parameter"], f"{num(r['low'])} / {num(r['nominal'])} / {num(r['high'])} {r['unit']}")
        shown = head if head != last else ("", "")
        last = head
        lines.append(
            f"| {shown[0]} | {shown[1]} | {r['metric']} | {num(r['value_low'])} | {num(r['value_nominal'])} "
            f"| {num(r['value_high'])} |"
        )
    if unchanged:
        lines.append("")
        for parameter, metrics in unchanged.items():
            lines.append(f"- unchanged by {parameter}: {'; '.join(metrics)}")
    return "\n".join(lines)
