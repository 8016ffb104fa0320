"""Resuming a landing after an IDAS failure part-way (``simulate._integrate``).

Violent sea states (a plunger slamming down at metres per second) make IDAS
fail at reltol 1e-6 right at the slam. The simulator keeps the rows it
reached, resumes just before the failure 10x tighter for a second, then goes
on at the problem's tolerances. Checked here against independent runs: the
rows before a failure are those of a run that does not fail, and a resumed
landing agrees with one integrated 100x tighter throughout.
"""

from __future__ import annotations

import numpy as np
import pytest

from isolator_opt.config import Problem
from isolator_opt.physics.model import ModelStructure, build_model
from isolator_opt.solvers import integration
from isolator_opt.solvers.casadi_tools import output_grid
from isolator_opt.solvers.simulate import simulate


def test_rows_before_a_failure_are_those_of_a_run_that_does_not_fail(paper: Problem) -> None:
    short = paper.replace(solver={"duration": 14.0})
    model = build_model(ModelStructure.from_problem(short))
    p = model.parameter_vector(short)
    x0, z0 = (np.asarray(v).ravel() for v in model.initial_state(p))
    n = output_grid(14.0, short.solver.output_interval).size - 1

    def partial(max_num_steps: int) -> tuple[int, object, np.ndarray, np.ndarray]:
        # 40 steps per output interval is too few at the touchdown (t ~ 11.5 s), plenty before it
        pb = short.replace(solver={"max_num_steps": max_num_steps})
        x, z = np.zeros((n, 8)), np.zeros((n, 2))
        reached, failure = integration.run_partial(integration.integrator_for_buffered(pb), x0, z0, p, x, z)
        return reached, failure, x, z

    reached, failure, x, z = partial(40)
    full_reached, full_failure, x_full, z_full = partial(100_000)
    assert failure is not None and failure.status == "IDA_TOO_MUCH_WORK"
    assert full_failure is None and full_reached == n
    assert 1000 < reached < n
    # the same IDAS steps up to the failure: identical rows, not merely close
    assert np.array_equal(x[:reached], x_full[:reached]) and np.array_equal(z[:reached], z_full[:reached])


# sea states where IDAS fails at the slam at the default tolerances; which ones do moves
# with round-off in the initial state (2.0 m at 0.15 Hz stopped failing when the hanging
# plungers' rest state went from a fixed point to Newton's method, 1e-12 m apart)
@pytest.mark.parametrize(("amplitude", "frequency"), [(2.4, 0.16), (1.8, 0.15)])
def test_resumed_violent_landing_matches_a_tight_run(paper: Problem, amplitude: float, frequency: float) -> None:
    pb = paper.replace(sea={"amplitude": amplitude, "frequency": frequency}, solver={"duration": 30.0})
    resumed = simulate(pb, outputs="metrics")
    tight = simulate(pb.replace(solver={"reltol": 1e-8, "abstol": 1e-10, "retry_tighter": False}), outputs="metrics")
    retried = resumed.solver["retried"]
    # the case this test is for: the default tolerances fail at the slam
    assert retried is not None and retried["mode"] == "resumed" and retried["first_status"] == "IDA_CONV_FAIL"
    assert retried["reltol"] == pytest.approx(1e-7) and retried["resumed_at_s"]
    m, ref = resumed.metrics, tight.metrics
    # 1 %: the resumed run is at reltol 1e-6 outside one second; measured 2e-5 here and
    # at most 5e-4 over the 61 resumed landings of a 20 x 20 Fig. 7 grid
    assert m.peak_accel == pytest.approx(ref.peak_accel, rel=1e-2)
    assert m.peak_accel_landing == pytest.approx(ref.peak_accel_landing, rel=1e-2)
    # 1 ms: touchdowns are located on the 0.05 ms refinement grid (measured: 1e-9 s apart)
    assert np.allclose(m.landing_times, ref.landing_times, atol=1e-3)
    assert np.allclose(m.max_stroke, ref.max_stroke, rtol=1e-4)
    # the spike itself is refined (not read off the 5 ms grid), as in the tight run
    assert m.peak_accel_time == pytest.approx(ref.peak_accel_time, abs=1e-4)
