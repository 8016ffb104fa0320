"""Sweeps: parallel equals serial, failures are recorded and do not stop a sweep."""

from __future__ import annotations

import numpy as np

from isolator_opt.config import Problem
from isolator_opt.studies.parametric import damping_sweep, sea_state_sweep
from isolator_opt.studies.sweep import landing_outcome, metric_grid, run_sweep, sea_grid, sweep_settings


def _short(paper: Problem) -> Problem:
    return sweep_settings(paper.replace(solver={"duration": 14.0}))


def test_parallel_equals_serial(paper: Problem) -> None:
    problems = sea_grid(_short(paper), [0.2, 0.4], [0.08, 0.12])
    serial = run_sweep(problems, workers=1)
    parallel = run_sweep(problems, workers=2, chunk_size=1)
    assert [o.metrics for o in serial] == [o.metrics for o in parallel]  # same equations, same numbers
    assert all(o.ok for o in serial)


def test_failure_is_recorded_and_the_sweep_goes_on(paper: Problem) -> None:
    good = _short(paper)
    bad = good.replace(solver={"max_num_steps": 3, "retry_tighter": False})
    outcomes = run_sweep([good, bad, good], workers=1)
    assert [o.ok for o in outcomes] == [True, False, True]
    assert outcomes[1].status == "IDA_TOO_MUCH_WORK" and outcomes[1].metrics is None
    grid = metric_grid(outcomes, "peak_accel", (3,))
    assert np.isnan(grid[1]) and np.isfinite(grid[[0, 2]]).all()


def test_outcome_matches_simulate(paper: Problem) -> None:
    from isolator_opt.solvers.simulate import simulate

    pb = _short(paper)
    assert landing_outcome(pb).metrics == simulate(pb, outputs="metrics").metrics
    # and the metrics-only outputs change no metric against the full outputs
    assert simulate(pb, outputs="metrics").metrics == simulate(pb).metrics


def test_figure_sweeps_have_their_shapes(paper: Problem) -> None:
    short = paper.replace(solver={"duration": 14.0})
    d = damping_sweep(short, [1e6, 5e6], workers=1)
    assert d.peak_accel["linear"].shape == (2,) and d.failures == 0
    # the paper's own point: K 2e6, C 5e6 is the Fig. 5 case
    s = sea_state_sweep(short, [0.3], [0.1, 0.12], workers=1)
    assert s.peak_accel["quadratic"].shape == (1, 2) and s.landings == 4
    assert s.to_dict()["peak_accel"]["linear"][0][0] == d.peak_accel["linear"][1]
