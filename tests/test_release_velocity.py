"""Tests of the maximum release velocity (paper section 4, Fig. 4): report, numerical check, grid."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

from isolator_opt.paper.closed_form import (
    STANDARD_GRAVITY,
    exact_max_release_velocity,
    paper_max_release_velocity,
)
from isolator_opt.paper.release_velocity import (
    DEFAULT_DURATION,
    GRID_VARIANTS,
    eq30_release_velocity,
    format_release_velocity,
    numerical_check,
    release_velocity_grid,
    release_velocity_report,
    suspended_system,
)

LIMIT = 0.5 * STANDARD_GRAVITY
SEA = {"frequency": 0.1, "amplitude": 0.3}


@pytest.fixture(scope="module")
def report(paper):
    return release_velocity_report(paper, **SEA)


def test_report_eq30_is_the_closed_form(paper, report):
    system = suspended_system(paper)
    for variant in ("corrected", "printed"):
        expected = paper_max_release_velocity(system, amplitude=0.3, frequency=0.1, beta_variant=variant)
        # the same function behind both: identical
        assert report[f"paper_{variant}"]["m_per_s"] == expected
        # and the vectorised / CasADi-ready expression agrees to rounding
        vec = eq30_release_velocity(
            system.total_mass, system.rope_stiffness, system.rope_damping, 0.3, 0.1, beta_variant=variant
        )
        assert float(vec) == pytest.approx(expected, rel=1e-13)


def test_report_units_and_ordering(paper, report):
    for key in ("paper_corrected", "paper_printed", "exact_two_sided", "exact_one_sided"):
        entry = report[key]
        assert entry["m_per_min"] == pytest.approx(60.0 * entry["m_per_s"], rel=1e-15)
    # the two-sided limit is a stricter test than the one-sided one
    assert report["exact_two_sided"]["m_per_s"] <= report["exact_one_sided"]["m_per_s"]
    # exact values are the closed form's
    system = suspended_system(paper)
    for key, two_sided in (("exact_two_sided", True), ("exact_one_sided", False)):
        v = exact_max_release_velocity(system, duration=DEFAULT_DURATION, two_sided=two_sided, **SEA)
        assert report[key]["m_per_s"] == v
    s = report["system"]
    assert s["total_mass"] == paper.total_mass
    assert s["rope_stiffness"] == paper.rope_stiffness_initial
    assert s["natural_frequency"] == pytest.approx(math.sqrt(s["rope_stiffness"] / s["total_mass"]), rel=1e-15)
    assert s["beta_printed"] == pytest.approx(2.0 * s["beta_corrected"], rel=1e-15)
    json.dumps(report, allow_nan=False)  # plain data


def test_binding_peaks_sit_at_the_limit_in_the_first_second(report):
    two, one = report["exact_two_sided"]["binding_peak"], report["exact_one_sided"]["binding_peak"]
    # the limit is met by Brent's root (xtol 1e-13 m/s): 1e-9 relative leaves room for the peak refinement
    assert two["sign"] == "+" and two["value"] == pytest.approx(LIMIT, rel=1e-9)
    assert one["sign"] == "-" and one["value"] == pytest.approx(-LIMIT, rel=1e-9)
    # paper note 3: the positive peak near beta t = pi/2 comes first, the trough near 3 pi / 2
    beta = report["system"]["beta_corrected"]
    assert 0.0 < two["time"] < math.pi / beta < one["time"] < 2.0 * math.pi / beta < 1.5
    # the window does not matter: the binding peaks come well before the clearance is paid out
    assert two["time"] < report["exact_two_sided"]["time_to_pay_out_clearance"]


def test_report_window_default_is_60_s_and_a_short_window_gives_the_same(paper, report):
    assert report["inputs"]["duration"] == 60.0
    short = release_velocity_report(paper, duration=2.0, **SEA)
    # transient peaks inside 1 s: the same number from a 2 s window (the same root, to rounding)
    assert short["exact_two_sided"]["m_per_s"] == pytest.approx(report["exact_two_sided"]["m_per_s"], rel=1e-12)


def test_format_release_velocity(report):
    text = format_release_velocity(report)
    assert "Eq. (30), corrected beta" in text and "exact, |a| <= limit" in text
    assert f"{report['paper_printed']['m_per_min']:.2f}" in text


def test_report_rejects_bad_input(paper):
    with pytest.raises(ValueError, match="frequency"):
        release_velocity_report(paper, frequency=0.0, amplitude=0.3)
    with pytest.raises(ValueError, match="amplitude"):
        release_velocity_report(paper, frequency=0.1, amplitude=-1.0)
    with pytest.raises(ValueError, match="accel_limit_g"):
        release_velocity_report(paper, frequency=0.1, amplitude=0.3, accel_limit_g=math.nan)


@pytest.mark.parametrize("phase", [0.0, 0.7])
@pytest.mark.parametrize("which", ["exact_two_sided", "slow"])
def test_numerical_check_agrees(paper, report, phase, which):
    velocity = report[which]["m_per_s"] if which != "slow" else 4.0 / 60.0
    check = numerical_check(paper, release_velocity=velocity, phase=phase, **SEA)
    assert check["solver"]["success"]
    # the requirement
    assert check["agrees"] and check["tolerance"] == 0.01
    # what it actually achieves: DOP853 at rtol 1e-10 with refined extremes, measured 5e-14; 1e-7 leaves
    # three orders for the integrator's global error and still fails on any modelling or peak-finding error
    assert check["relative_difference"]["most_negative"] <= 1e-7
    assert check["relative_difference"]["most_positive"] <= 1e-7
    # and the peaks are the same ones
    for side in ("most_negative", "most_positive"):
        assert abs(check["numerical"][f"time_of_{side}"] - check["closed_form"][f"time_of_{side}"]) < 1e-4


# --------------------------------------------------------------------------- grid
AMPS = np.linspace(0.0, 4.0, 40)
FREQS = np.linspace(0.05, 0.2, 40)


@pytest.fixture(scope="module")
def grids(paper):
    out, times = {}, {}
    for variant in GRID_VARIANTS:
        start = time.perf_counter()
        out[variant] = release_velocity_grid(paper, AMPS, FREQS, variant=variant)
        times[variant] = time.perf_counter() - start
    return out, times


def test_grid_is_fast(grids):
    _, times = grids
    # measured 0.3 s for each exact variant and < 1 ms for Eq. (30) on a 40 x 40 grid;
    # "a few seconds" is the requirement, 10 s leaves room for a loaded shared machine
    assert sum(times.values()) < 10.0


def test_grid_shapes_and_nan(grids):
    out, _ = grids
    for variant, grid in out.items():
        assert grid.shape == (AMPS.size, FREQS.size)
        assert not np.any(np.isinf(grid)), variant
        finite = grid[np.isfinite(grid)]
        assert np.all(finite >= 0.0), variant
        # calm sea is feasible everywhere
        assert np.all(np.isfinite(grid[0])), variant
        # large amplitude at high frequency is not (the paper's Fig. 4): NaN, not a negative number
        assert np.isnan(grid[-1, -1]), variant


def test_grid_monotone(grids):
    """At phase 0 the heave starts downward at A w: it adds to the abrupt start, so the maximum release velocity
    falls with the amplitude and with the frequency; NaN (infeasible) never turns feasible further out."""
    out, _ = grids
    for variant, grid in out.items():
        scale = np.nanmax(grid)
        filled = np.where(np.isnan(grid), -1.0, grid)  # infeasible below every feasible value (>= 0)
        # rounding only: 1e-12 of the scale
        assert np.all(np.diff(filled, axis=0) <= 1e-12 * scale), variant
        assert np.all(np.diff(filled, axis=1) <= 1e-12 * scale), variant


def test_grid_matches_the_closed_form(paper, grids):
    out, _ = grids
    system = suspended_system(paper)
    rng = np.random.default_rng(3)
    points = [(0, 0), (39, 39), (4, 20)] + [tuple(rng.integers(0, 40, 2)) for _ in range(9)]
    for i, j in points:
        kw = {"amplitude": AMPS[i], "frequency": FREQS[j]}
        for variant, two_sided in (("exact", True), ("exact-one-sided", False)):
            v = exact_max_release_velocity(system, duration=DEFAULT_DURATION, two_sided=two_sided, **kw)
            if v is None:
                assert np.isnan(out[variant][i, j])
            else:
                # two algorithms (root finding on the refined peak vs the refined bound): both converge to
                # rounding, 1e-9 relative allows for the brackets
                assert out[variant][i, j] == pytest.approx(v, rel=1e-9)
        for variant in ("corrected", "printed"):
            v = paper_max_release_velocity(system, beta_variant=variant, **kw)
            g = out[f"paper-{variant}"][i, j]
            assert np.isnan(g) if v < 0.0 else g == pytest.approx(v, rel=1e-12)


def test_grid_phase_and_limit(paper):
    system = suspended_system(paper)
    grid = release_velocity_grid(paper, [0.3, 1.0], [0.1], variant="exact", phase=0.7, accel_limit_g=0.3)
    for k, amplitude in enumerate((0.3, 1.0)):
        v = exact_max_release_velocity(
            system, amplitude=amplitude, frequency=0.1, phase=0.7, accel_limit=0.3 * STANDARD_GRAVITY, duration=60.0
        )
        if v is None:  # infeasible even at v0 = 0 (the stiff calibrated rope at 1 m, 0.3 g)
            assert np.isnan(grid[k, 0])
        else:
            assert grid[k, 0] == pytest.approx(v, rel=1e-9)


@pytest.mark.parametrize(
    "amplitudes, frequencies, message",
    [
        ([0.3, np.nan], [0.1], "amplitudes"),
        ([0.3], [np.inf], "frequencies"),
        ([-0.1], [0.1], "amplitudes"),
        ([0.3], [0.0], "frequencies"),
        ([], [0.1], "amplitudes"),
    ],
)
def test_grid_rejects_bad_input(paper, amplitudes, frequencies, message):
    with pytest.raises(ValueError, match=message):
        release_velocity_grid(paper, amplitudes, frequencies, variant="exact")


def test_grid_rejects_unknown_variant(paper):
    with pytest.raises(ValueError, match="variant"):
        release_velocity_grid(paper, [0.3], [0.1], variant="corrected")


def test_grid_undamped_rope_many_equal_peaks(paper):
    """Without rope damping the transient peaks never decay: dozens of nearly equal local extremes, of which the
    sampled lowest is not always the true lowest. The grid must refine them all (it once missed by 2e-5)."""
    undamped = paper.replace(rope={"damping": 0.0})
    system = suspended_system(undamped)
    amps, freqs = np.array([0.0, 0.3, 1.0]), np.array([0.05, 0.1, 0.2])
    for variant, two_sided in (("exact", True), ("exact-one-sided", False)):
        grid = release_velocity_grid(undamped, amps, freqs, variant=variant)
        for i, amplitude in enumerate(amps):
            for j, frequency in enumerate(freqs):
                v = exact_max_release_velocity(
                    system, amplitude=amplitude, frequency=frequency, duration=60.0, two_sided=two_sided
                )
                if v is None:
                    assert np.isnan(grid[i, j])
                else:
                    assert grid[i, j] == pytest.approx(v, rel=1e-9)
