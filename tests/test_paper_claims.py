"""The paper's qualitative claims, each checked against the project's own output.

The claim functions are first checked on made-up data (each can say yes and
no), then evaluated on a quick reproduction of the paper case: the verdicts
asserted here are the ones the README and the comparison table report, so a
change of the model that flips one fails here first.
"""

from __future__ import annotations

import numpy as np
import pytest

from isolator_opt.config import GRAVITY, Problem
from isolator_opt.paper import comparison as cmp
from isolator_opt.paper.reproduce import ReproduceSettings, reproduce


def test_claim_functions_can_say_both() -> None:
    assert cmp.two_landings({"landing_times": [11.5, 12.0]})
    assert not cmp.two_landings({"landing_times": [11.5, 11.5]})
    assert not cmp.two_landings({"landing_times": [11.5, None]})
    assert cmp.quadratic_beats_linear({"peak_accel": -1.0}, {"peak_accel": -2.0})
    assert not cmp.quadratic_beats_linear({"peak_accel": -2.0}, {"peak_accel": -1.0})
    w = 1e6
    assert cmp.rope_decays_without_snap({"snap_events": []}, w)
    assert not cmp.rope_decays_without_snap({"snap_events": [{"peak_tension": 1e5}]}, w)
    assert cmp.rope_slacks_and_retensions({"snap_events": [{"peak_tension": 1e5}]}, w)
    assert cmp.falls_then_rises([1, 2, 3, 4], [-3, -1, -2, -4])
    assert not cmp.falls_then_rises([1, 2, 3, 4], [-1, -2, -3, -4])
    assert not cmp.falls_then_rises([1, 2, 3], [-1, np.nan, -3])
    assert cmp.quadratic_better_fraction([-2, -2, -1], [-1, -1, -2]) == pytest.approx(2 / 3)
    lim = 0.5 * GRAVITY
    lin = np.array([[1.0, 1.0], [9.0, 9.0]])
    quad = np.array([[1.0, 1.0], [1.0, 1.0]])
    holds, share = cmp.quadratic_gain_grows_with_sea([0.1, 1.0], [0.1, 0.2], lin * lim / 2, quad * lim / 2)
    assert holds and share["gain_upper_amplitude"] == 1.0
    assert not cmp.quadratic_gain_grows_with_sea([0.1, 1.0], [0.1, 0.2], quad * lim / 2, lin * lim / 2)[0]


@pytest.fixture(scope="module")
def quick(paper: Problem) -> dict:
    """The paper case reproduced on coarse grids (smooth DAE only: the hybrid has its own tests)."""
    return reproduce(paper, ReproduceSettings(release_grid=8, damping_points=5, sea_grid=5, hybrid=False, workers=2))


def _verdicts(report: dict) -> dict[str, str]:
    return {row.item: row.verdict for row in report["rows"]}


def test_every_reported_item_has_a_row(quick: dict) -> None:
    items = _verdicts(quick)
    assert len(items) == 19
    assert all(v in ("matches", "differs", "holds", "does not hold") for v in items.values())


def test_release_velocity_rows(quick: dict) -> None:
    v = _verdicts(quick)
    # the rope is calibrated to 9.17 m/min with the printed beta: it matches by construction, the others do not
    assert v["Max release velocity, 0.1 Hz, 0.3 m, 0.5 g (m/min), Eq. (30) printed beta"] == "matches"
    assert v["Max release velocity (m/min), Eq. (30) corrected beta"] == "differs"
    assert v["Fig. 4: not feasible at high frequency or large amplitude"] == "holds"


def test_fig5_claims(quick: dict) -> None:
    v = _verdicts(quick)
    assert v["Fig. 5: two landing instants"] == "holds"
    assert v["Fig. 5: quadratic damping gives the smaller peak at K 2e6"] == "holds"
    # with the calibrated rope, the rope goes slack for good at ~29 s with both laws: no re-tension
    assert v["Fig. 5: quadratic, K 2e6: rope tension decays to zero gradually"] == "holds"
    assert v["Fig. 5: linear, K 2e6: rope slackens and re-tensions"] == "does not hold"
    assert v["Fig. 5: K 2e5, quadratic: the peak is an end-stop impact at the end of the landing"] == "holds"
    # linear: the touchdown's damper jump (C v) is larger than the bumper impact
    assert v["Fig. 5: K 2e5, linear: the peak is an end-stop impact at the end of the landing"] == "does not hold"


def test_fig6_and_fig7_claims(quick: dict) -> None:
    v = _verdicts(quick)
    assert v["Fig. 6: the peak first falls then rises with damping (quadratic, from touchdown)"] == "holds"
    # linear: the touchdown jump C v grows with C from the smallest damping on
    assert v["Fig. 6: the peak first falls then rises with damping (linear, from touchdown)"] == "does not hold"
    assert v["Fig. 6: quadratic beats linear except at some damping values"] == "holds"
    assert v["Fig. 7: quadratic damping more effective at larger amplitude and higher frequency"] == "does not hold"


def test_comparison_files_round_trip(quick: dict) -> None:
    md = cmp.to_markdown(quick["rows"])
    csv_text = cmp.to_csv(quick["rows"])
    assert md.count("\n") == len(quick["rows"]) + 2
    assert csv_text.splitlines()[0] == "item,paper,smooth,hybrid,rel_diff,verdict,why"
    assert len(csv_text.strip().splitlines()) >= len(quick["rows"]) + 1
