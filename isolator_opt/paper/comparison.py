"""The paper's reported numbers and claims, each against the project's value.

One row per item of the paper notes, "What the paper reports". Each qualitative
claim is a small function of the project's own results, so the verdict is
computed, not written by hand (and the tests check each function). Nothing
here simulates: :mod:`isolator_opt.paper.reproduce` gathers the results and calls
:func:`comparison_rows`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..config import GRAVITY


@dataclass(frozen=True)
class ComparisonRow:
    """One number or claim of the paper against the project."""

    item: str
    paper: str
    smooth: str
    """the project's value with the smooth DAE (or the closed form where so named)"""
    hybrid: str
    """the project's value with the hybrid (paper's) method, '-' where not computed"""
    rel_diff: str
    """(project - paper) / |paper| for numbers, with the smooth DAE"""
    verdict: str
    """'matches', 'differs' (numbers, 10 % tolerance) or 'holds', 'does not hold' (claims)"""
    why: str


# -- the paper's numbers (section 5, Fig. 5) ---------------------------------------------------

FIG5_CASES = (
    # (stiffness N/m, damping law, the paper's peak acceleration m/s2)
    (2e6, "quadratic", -1.35),
    (2e6, "linear", -1.78),
    (2e5, "quadratic", -4.94),
    (2e5, "linear", -4.81),
)
"""The four cases of Fig. 5 (C 5e6, 4 m/min, 0.3 m at 0.1 Hz) and the peaks the paper reports."""

PAPER_RELEASE_VELOCITY_M_PER_MIN = 9.17
"""Section 5: the maximum release velocity at 0.1 Hz, 0.3 m, phase 0, 0.5 g."""

NUMBER_TOLERANCE = 0.10
"""Relative difference up to which a number 'matches' (the paper's figures are read to 2-3 digits
and several of its inputs are assumed here)."""


def _num(value: float | None, fmt: str = ".3g") -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else format(value, fmt)


def number_row(item: str, paper: float, smooth: float | None, hybrid: float | None, why: str) -> ComparisonRow:
    """A numeric row; the verdict from the smooth DAE's relative difference."""
    if smooth is None or not math.isfinite(smooth):
        rel, verdict = None, "not computed"
    else:
        rel = (smooth - paper) / abs(paper)
        verdict = "matches" if abs(rel) <= NUMBER_TOLERANCE else "differs"
    return ComparisonRow(item, _num(paper), _num(smooth), _num(hybrid), _num(rel, "+.1%"), verdict, why)


def claim_row(item: str, holds: bool, smooth: str, hybrid: str, why: str) -> ComparisonRow:
    """A qualitative row."""
    return ComparisonRow(item, "claimed", smooth, hybrid, "-", "holds" if holds else "does not hold", why)


# -- the claims, as functions of the project's results -------------------------------------


def two_landings(metrics: Mapping[str, Any]) -> bool:
    """'The equipment has two landing times': both plungers touch down, at different instants.

    (Also true here: after lifting off with the heave they land again.)
    """
    lt = metrics["landing_times"]
    return lt[0] is not None and lt[1] is not None and abs(lt[0] - lt[1]) > 1e-3


def quadratic_beats_linear(quadratic: Mapping[str, Any], linear: Mapping[str, Any], key: str = "peak_accel") -> bool:
    """'Smaller peak acceleration with quadratic damping' (magnitudes of the most negative a_G)."""
    return abs(quadratic[key]) < abs(linear[key])


def rope_decays_without_snap(metrics: Mapping[str, Any], weight: float, fraction: float = 0.02) -> bool:
    """'The tension decreases to zero gradually': no re-tension above ``fraction`` of the weight after a slack."""
    return all(s["peak_tension"] < fraction * weight for s in metrics["snap_events"])


def rope_slacks_and_retensions(metrics: Mapping[str, Any], weight: float, fraction: float = 0.02) -> bool:
    """'The rope can be relaxed and tensioned again': a slack interval followed by a re-tension."""
    return any(s["peak_tension"] >= fraction * weight for s in metrics["snap_events"])


def peak_at_end_stop(metrics: Mapping[str, Any]) -> bool:
    """'The peak occurs at the final moment of the landing: an end-stop impact'."""
    return any(metrics["endstop_hit"]) and metrics["peak_accel_cause"].startswith("end-stop")


def falls_then_rises(damping: Sequence[float], peak: Sequence[float]) -> bool:
    """'With the increase of the damping, the peak acceleration decreases and then increases'.

    On magnitudes: the smallest |peak| lies strictly inside the damping range
    and both ends are larger by more than 5 %.
    """
    mag = np.abs(np.asarray(peak, dtype=float))
    if np.isnan(mag).any() or mag.size < 3:
        return False
    k = int(np.argmin(mag))
    return 0 < k < mag.size - 1 and mag[0] > 1.05 * mag[k] and mag[-1] > 1.05 * mag[k]


def quadratic_better_fraction(linear: Sequence[float], quadratic: Sequence[float]) -> float:
    """Share of the damping values (or sea states) where quadratic damping has the smaller |peak|."""
    lin, quad = np.abs(np.asarray(linear, float)), np.abs(np.asarray(quadratic, float))
    ok = ~(np.isnan(lin) | np.isnan(quad))
    return float(np.mean(quad[ok] < lin[ok])) if ok.any() else float("nan")


def quadratic_gain_grows_with_sea(
    amplitudes: Sequence[float], frequencies: Sequence[float], linear: np.ndarray, quadratic: np.ndarray
) -> tuple[bool, dict[str, float]]:
    """'Quadratic damping is more effective especially at larger amplitude and higher frequency'.

    Measured as the share of sea states within 0.5 g: with each law, in the
    lower and the upper half of amplitude and of frequency. The claim holds
    if quadratic damping admits more sea states than linear, and admits
    relatively more in the upper halves than in the lower ones.
    """
    lin = np.abs(np.asarray(linear, float)) <= 0.5 * GRAVITY
    quad = np.abs(np.asarray(quadratic, float)) <= 0.5 * GRAVITY
    na, nf = lin.shape
    hi_a, hi_f = slice(na // 2, na), slice(nf // 2, nf)
    lo_a, lo_f = slice(0, na // 2), slice(0, nf // 2)
    share = {
        "linear_feasible": float(lin.mean()),
        "quadratic_feasible": float(quad.mean()),
        "gain_upper_amplitude": float(quad[hi_a].mean() - lin[hi_a].mean()),
        "gain_lower_amplitude": float(quad[lo_a].mean() - lin[lo_a].mean()),
        "gain_upper_frequency": float(quad[:, hi_f].mean() - lin[:, hi_f].mean()),
        "gain_lower_frequency": float(quad[:, lo_f].mean() - lin[:, lo_f].mean()),
    }
    holds = (
        share["quadratic_feasible"] > share["linear_feasible"]
        and share["gain_upper_amplitude"] >= share["gain_lower_amplitude"]
        and share["gain_upper_frequency"] >= share["gain_lower_frequency"]
    )
    return holds, share


# -- output -----------------------------------------------------------------------------------


def to_markdown(rows: Sequence[ComparisonRow]) -> str:
    """The comparison as a Markdown table."""
    head = "| item | paper | project, smooth DAE | project, hybrid | rel. diff. | verdict | why |"
    lines = [head, "|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = [r.item, r.paper, r.smooth, r.hybrid, r.rel_diff, r.verdict, r.why]
        lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def to_csv(rows: Sequence[ComparisonRow]) -> str:
    """The comparison as CSV (one row per item, the columns of :class:`ComparisonRow`)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(asdict(rows[0])) if rows else ["item"])
    writer.writeheader()
    for r in rows:
        writer.writerow(asdict(r))
    return buf.getvalue()
