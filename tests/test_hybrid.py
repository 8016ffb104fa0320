"""The paper's method (rigid contacts, events, Baumgarte) against the smooth DAE and physics checks.

The hybrid simulator (:mod:`isolator_opt.hybrid`) and the smooth DAE
(:func:`isolator_opt.simulate.simulate`) share the bodies, forces and inputs;
they differ in the contacts. The smooth DAE hangs each plunger on a finite
extension-stop bumper (1e8 N/m: it sags 1 mm under the plunger's 10 t, so its
plungers land about 1 mm / 0.17 m/s = 6 ms earlier) and stops the stroke on a
bumper; the hybrid's stops are rigid. Each tolerance below says which of these
differences it covers.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from isolator_opt.config import GRAVITY, Problem
from isolator_opt.solvers.hybrid import CONSTRAINT_NAMES, simulate_hybrid
from isolator_opt.solvers.simulate import METRIC_OUTPUTS, simulate


def _first_touchdown_peak(result) -> float:
    """Most negative a_G within 1 s of the first touchdown (the damper-force jump and what follows)."""
    first = min(t for t in result.metrics.landing_times if t is not None)
    window = (result.t >= first) & (result.t <= first + 1.0)
    return float(result.outputs["a_G"][window].min())


@pytest.mark.parametrize("law", ["linear", "quadratic"])
def test_first_landing_agrees_with_smooth_dae(paper: Problem, law: str) -> None:
    """K = 2e6: first-touchdown peak within 5 %, landing times within 0.05 s, strokes within 2 %."""
    pb = paper.replace(isolator={"damping_law": law, "stiffness": 2e6}, solver={"duration": 20.0})
    smooth, hybrid = simulate(pb), simulate_hybrid(pb)
    ms, mh = smooth.metrics, hybrid.metrics
    print(
        f"\n{law}: first-touchdown peak smooth {_first_touchdown_peak(smooth):.4f} hybrid "
        f"{_first_touchdown_peak(hybrid):.4f} m/s2; landing peak {ms.peak_accel_landing:.4f} / "
        f"{mh.peak_accel_landing:.4f}; touchdowns {ms.landing_times} / {mh.landing_times}; "
        f"strokes {ms.max_stroke} / {mh.max_stroke}; hybrid {hybrid.solver['wall_time_s']:.2f} s"
    )
    # the rigid extension stop moves the other plunger with the body at once (the bumper lets it lag
    # for a few ms): the hybrid's jump is ~2 % smaller (measured 1.7 % linear, 1.3 % quadratic)
    assert _first_touchdown_peak(hybrid) == pytest.approx(_first_touchdown_peak(smooth), rel=0.05)
    assert mh.peak_accel_landing == pytest.approx(ms.peak_accel_landing, rel=0.05)
    # the bumper's 1 mm sag lands the smooth plungers ~6 ms early
    assert np.allclose(mh.landing_times, ms.landing_times, atol=0.05)
    assert np.allclose(mh.max_stroke, ms.max_stroke, rtol=0.02)


@pytest.mark.parametrize("law", ["linear", "quadratic"])
def test_first_endstop_impact_velocity_agrees_with_smooth_dae(paper: Problem, law: str) -> None:
    """K = 2e5: the stroke is used up; the first end-stop impact velocity agrees within 5 %.

    The impact itself differs by design (rigid stop: an impulse, the body's
    rotation jumps; bumper: 10 ms of compression), so only the first arrival is
    comparable: the other isolator's arrival follows the rotation that the
    first impact left (reported, not compared).
    """
    pb = paper.replace(isolator={"damping_law": law, "stiffness": 2e5}, solver={"duration": 32.0})
    smooth, hybrid = simulate(pb), simulate_hybrid(pb)
    impacts = [e for e in hybrid.solver["events"] if e["kind"] == "stroke_end_reached" and e["trigger"]]
    first = impacts[0]
    i = "BC".index(first["isolator"])
    over = np.flatnonzero(smooth.outputs["delta"][i] >= pb.isolator.stroke)
    print(
        f"\n{law}: first end-stop impact {first['isolator']} at {first['time']:.4f} s, "
        f"{first['velocity']:.4f} m/s (smooth: {smooth.t[over[0]]:.4f} s, "
        f"{smooth.metrics.endstop_velocity[i]:.4f} m/s); first arrivals B, C: hybrid "
        f"{hybrid.metrics.endstop_velocity}, smooth {smooth.metrics.endstop_velocity}; "
        f"{len(impacts)} stroke-end impacts in the hybrid (rocking on two rigid stops)"
    )
    assert first["velocity"] == pytest.approx(smooth.metrics.endstop_velocity[i], rel=0.05)
    assert abs(first["time"] - smooth.t[over[0]]) < 0.05
    # the metric read off the hybrid's samples is the event's own pre-impact velocity
    assert hybrid.metrics.endstop_velocity[i] == pytest.approx(first["velocity"], rel=1e-6)
    assert hybrid.metrics.max_stroke[i] == pytest.approx(pb.isolator.stroke, abs=1e-6)  # rigid: no overshoot


def test_constraint_drift_and_baumgarte_scale(paper: Problem) -> None:
    """Drift stays below 1e-7 m for e_n = 0, 0.1, 1, 10 1/s; the results move by less than 1e-4 with e_n.

    Linear damping, K = 2e5: touchdowns, lift-offs, extension-stop catches and
    the rocking on the two rigid stroke ends. At every event the velocities
    are projected onto the new active set, so Baumgarte only has the
    integrator's drift to remove (1e-11 m between events, up to 1e-8 m where
    the rocking closes a stop within nanometres of the last one); the larger
    e_n, the smaller the drift that is left.
    """
    pb = paper.replace(isolator={"damping_law": "linear", "stiffness": 2e5}, solver={"duration": 32.0})
    rows = []
    for scale in (0.0, 0.1, 1.0, 10.0):  # 0: no stabilisation, for comparison
        res = simulate_hybrid(pb, baumgarte_scale=scale)
        impacts = [e for e in res.solver["events"] if e["kind"] == "stroke_end_reached" and e["trigger"]]
        rows.append(
            (
                scale,
                res.metrics.peak_accel_landing,
                _first_touchdown_peak(res),
                impacts[0]["velocity"],
                res.solver["max_constraint_drift"],
                res.solver["max_constraint_drift_rate"],
                res.solver["steps"],
            )
        )
    print(
        "\ne_n (1/s) | landing peak (m/s2) | first-touchdown peak | first end-stop v (m/s) | max drift (m) "
        "| max drift rate (m/s) | steps"
    )
    for row in rows:
        print(f"{row[0]:9.1f} | {row[1]:.7f} | {row[2]:.7f} | {row[3]:.7f} | {row[4]:.2e} | {row[5]:.2e} | {row[6]}")
    peaks = np.array([r[1] for r in rows[1:]])
    velocities = np.array([r[3] for r in rows[1:]])
    assert np.ptp(peaks) < 1e-4 * np.abs(peaks).max()
    assert np.ptp(velocities) < 1e-4 * velocities.max()
    assert max(r[4] for r in rows) < 1e-7


def test_touchdown_is_an_inelastic_impact_and_releases_the_extension_stop(paper: Problem) -> None:
    """At touchdown the platform stops the plunger, the body keeps its velocity, the damper force jumps to C v.

    The event is located to the tolerance: the gap at the pre-impact sample is
    at most (closing speed x tolerance) below 0, and the post-impact sample
    follows 1e-9 s later.
    """
    tol = 1e-10
    pb = paper.replace(isolator={"damping_law": "linear"}, solver={"duration": 12.0})
    res = simulate_hybrid(pb, event_tolerance=tol)
    events = res.solver["events"]
    touchdown = next(e for e in events if e["kind"] == "touchdown")
    t_e, v = touchdown["time"], touchdown["velocity"]
    same_time = [e["kind"] for e in events if e["time"] == t_e and e["isolator"] == touchdown["isolator"]]
    assert "extension_stop_released" in same_time
    i = "BC".index(touchdown["isolator"])
    pre = int(np.flatnonzero(res.t == t_e)[0])
    post = pre + 1
    assert res.t[post] - res.t[pre] == pytest.approx(1e-9, rel=1e-3)
    gap = res.outputs["gap"][i]
    assert -2 * v * tol <= gap[pre] <= 0.0
    plunger_v = -res.states[f"dgap_{touchdown['isolator']}"]
    assert plunger_v[pre] == pytest.approx(res.outputs["attach_velocity"][i][pre], rel=1e-9)
    assert plunger_v[pre] == pytest.approx(v, rel=1e-9)
    assert abs(plunger_v[post]) < 1e-9  # inelastic: the plunger stops
    # the body does not stop: its velocity moves by (|a| < 10 m/s2) x (1e-9 s) between the samples
    assert res.states["dz1"][post] == pytest.approx(res.states["dz1"][pre], abs=1e-8)
    assert res.outputs["isolator_force"][i][post] == pytest.approx(pb.isolator.damping * v, rel=1e-6)
    assert res.outputs["extension_force"][i][post] == 0.0
    assert res.outputs["platform_force"][i][post] > pb.isolator.damping * v  # carries the damper and the weight
    assert res.metrics.landing_times[i] == pytest.approx(t_e, abs=2e-9)
    assert res.outputs["a_G"][post] < -2.5  # the jump is on the samples
    assert np.all(np.diff(res.t) >= 0)


def test_static_equilibrium_stays_put(paper: Problem) -> None:
    """Calm sea, no payout, no tilt: hanging at rest on the rope with both plungers on their stops."""
    pb = paper.replace(
        equipment={"initial_tilt": 0.0},
        sea={"kind": "calm"},
        payout={"release_velocity": 0.0},
        solver={"duration": 20.0, "output_interval": 1e-2},
    )
    res = simulate_hybrid(pb)
    # exact equilibrium, up to round-off in the rope elongation (r0 = W / K_r) and the KKT solve
    assert np.max(np.abs(res.states["z1"])) < 1e-9
    assert np.max(np.abs(res.states["theta"])) < 1e-12
    assert np.max(np.abs(res.outputs["a_G"])) < 1e-8
    assert np.allclose(res.outputs["rope_tension"], pb.total_mass * GRAVITY, rtol=1e-9)
    weight = np.array([[pb.isolator.plunger_mass_b], [pb.isolator.plunger_mass_c]]) * GRAVITY
    # the stops carry the plungers; Baumgarte's correction of the integrator's drift (3e-11 m over
    # 20 s in 8 steps) moves them by beta^2 Phi m ~ 1e-3 N
    assert np.allclose(res.outputs["extension_force"], weight, rtol=1e-7)
    assert res.solver["events"] == []


def test_positive_tilt_lands_b_first_mirror_lands_c_first(paper: Problem) -> None:
    def landing(tilt: float) -> list[float | None]:
        return simulate_hybrid(
            paper.replace(equipment={"initial_tilt": tilt}, solver={"duration": 13.0})
        ).metrics.landing_times

    level = landing(0.0)
    assert level[0] is not None and abs(level[0] - level[1]) < 1e-9  # one event, both plungers
    tilted = landing(paper.equipment.initial_tilt)
    assert tilted[0] < tilted[1]  # theta > 0 lowers B
    mirrored = landing(-paper.equipment.initial_tilt)
    assert mirrored[1] < mirrored[0]
    # mirror symmetry, to the event tolerance and the integrator's
    assert mirrored[1] == pytest.approx(tilted[0], abs=1e-7)
    assert mirrored[0] == pytest.approx(tilted[1], abs=1e-7)


def test_energy_is_conserved_without_damping(paper: Problem) -> None:
    """Damping off, no impact, rope taut (15 s suspended): T + V changes by the winch's work only.

    The pendulum swing (theta0 = 0.011), heave, payout and the length-dependent
    rope stiffness move energy; the plungers ride rigidly on their extension
    stops, whose multipliers do no work (``J q' = 0`` up to the drift).
    """
    pb = paper.replace(
        rope={"damping": 0.0},
        isolator={"damping": 0.0},
        platform={"initial_clearance": 50.0},
        solver={"duration": 15.0, "output_interval": 1e-3, "reltol": 1e-9, "abstol": 1e-11},
    )
    res = simulate_hybrid(pb)
    o = res.outputs
    assert o["rope_elongation"].min() > 0 and res.solver["events"] == []
    energy = o["kinetic_energy"] + o["potential_energy"]
    power = o["supply_power"]
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(res.t))])
    imbalance = energy - energy[0] - work
    scale = np.max(np.abs(energy - energy[0]))
    assert scale > 1e5  # megajoules move
    # trapezoidal work on a 1 ms grid: ~ (omega dt)^2 / 12 of the oscillating power (rope mode ~7 rad/s)
    assert np.max(np.abs(imbalance)) < 1e-5 * scale, np.max(np.abs(imbalance)) / scale


def test_paper_variant_agrees_with_smooth_paper_variant(paper: Problem) -> None:
    pb = paper.replace(isolator={"damping_law": "linear"}, model={"variant": "paper"}, solver={"duration": 16.0})
    smooth, hybrid = simulate(pb), simulate_hybrid(pb)
    assert np.allclose(hybrid.metrics.landing_times, smooth.metrics.landing_times, atol=0.05)
    assert _first_touchdown_peak(hybrid) == pytest.approx(_first_touchdown_peak(smooth), rel=0.05)
    assert np.allclose(hybrid.metrics.max_stroke, smooth.metrics.max_stroke, rtol=0.02)


def test_result_has_the_outputs_metrics_and_solver_record(paper: Problem, tmp_path) -> None:
    res = simulate_hybrid(paper.replace(solver={"duration": 13.0}))
    n = res.t.size
    for name in METRIC_OUTPUTS:
        assert res.outputs[name].shape[-1] == n
    assert res.outputs["delta"].shape == (2, n)
    info = res.solver
    assert info["method"] == "hybrid"
    assert {"events", "steps", "wall_time_s", "baumgarte", "event_tolerance"} <= set(info)
    assert info["baumgarte"]["e_n_per_s"] == 1.0
    for event in info["events"]:
        assert {"time", "kind", "isolator", "velocity", "impulse", "active_after"} <= set(event)
        assert set(event["active_after"]) <= set(CONSTRAINT_NAMES)
    kinds = [e["kind"] for e in info["events"]]
    assert kinds.count("touchdown") == 2 and kinds.count("extension_stop_released") == 2
    # every grid point is there, plus the event samples
    grid = np.linspace(0.0, 13.0, int(round(13.0 / paper.solver.output_interval)) + 1)
    assert np.all(np.isin(grid, res.t))
    res.write_json(tmp_path / "hybrid.json")
    assert json.loads((tmp_path / "hybrid.json").read_text())["solver"]["method"] == "hybrid"


def test_rejects_bad_arguments(paper: Problem) -> None:
    with pytest.raises(ValueError, match="baumgarte_scale"):
        simulate_hybrid(paper, baumgarte_scale=-1.0)
    with pytest.raises(ValueError, match="event_tolerance"):
        simulate_hybrid(paper, event_tolerance=0.0)


def test_extension_stop_catches_agree_with_the_smooth_dae(paper):
    """A lifted plunger caught by its extension stop: same instants and speeds in both methods.

    (The smooth DAE's bumper and the hybrid's rigid stop differ by the bumper's
    millimetre of sag: 0.01 s and 10 % of the speed.)
    """
    pb = paper.replace(solver={"duration": 20.0})
    smooth = simulate(pb).metrics.extension_stop_catches
    rigid = simulate_hybrid(pb).metrics.extension_stop_catches
    assert len(smooth) == len(rigid) >= 2
    for s_, r_ in zip(smooth, rigid):
        assert s_["isolator"] == r_["isolator"]
        assert abs(s_["time"] - r_["time"]) < 0.01
        assert s_["velocity"] < 0 and abs(s_["velocity"] - r_["velocity"]) < 0.1 * abs(r_["velocity"])
