"""The seams the next features plug into, each used from this file alone (nothing in the package edited).

1. a crane-tip heave input: a new ``sea.kind`` with its own structure;
2. an isolator law with an extra parameter, and one with a state of its own;
3. a limit and an objective of the design problem;
4. a sweep executor (and threads as workers);
5. an acceptance rule of sea states;
6. a compensator with states of its own.

Each plug-in is registered for its test only (the registries are restored
afterwards), and each test checks what the plug-in computes against
something independent: a closed form, or a built-in that it must reduce to.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np
import pytest

from isolator_opt.config import Problem, load_problem
from isolator_opt.design import catalogue
from isolator_opt.design.catalogue import ConstraintCheck, Limit, Objective
from isolator_opt.design.evaluator import LandingEvaluator, block_slices, select_rows, violated_rows, widen
from isolator_opt.design.space import design_space, prepare
from isolator_opt.design.verification import SMOOTH_TOLERANCES, check_constraints, objective_value
from isolator_opt.errors import ProblemError
from isolator_opt.fields import spec
from isolator_opt.physics import inputs, laws
from isolator_opt.physics.compensators import COMPENSATOR_KINDS, CompensatorInput
from isolator_opt.physics.inputs import HeaveInput, SinusoidSea
from isolator_opt.physics.laws import IsolatorLaw, LawParameter, LawState
from isolator_opt.physics.model import ModelStructure, build_model
from isolator_opt.physics.smoothing import smooth_max0
from isolator_opt.solvers.hybrid import simulate_hybrid
from isolator_opt.solvers.simulate import simulate
from isolator_opt.studies.sweep import LandingOutcome, run_sweep, sea_grid, sweep_settings

from .energy_balance import dissipative_imbalance

SHORT = {"duration": 14.0}
TIGHT = {"duration": 14.0, "reltol": 1e-9, "abstol": 1e-11}


# --------------------------------------------------------------------------- 1. a heave input


@dataclass(frozen=True)
class DecayingHeave:
    """``z_f = A exp(-t / T) sin(2 pi f t + phi)``: a structure of its own (4 parameters)."""

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return ("heave_amplitude", "heave_decay_time", "heave_frequency", "heave_phase")

    def expressions(self, t: Any, p: Any) -> tuple[Any, Any, Any]:
        amp, decay, freq, phase = p[0], p[1], p[2], p[3]
        w = 2 * math.pi * freq
        envelope = amp * ca.exp(-t / decay)
        s, c = ca.sin(w * t + phase), ca.cos(w * t + phase)
        z = envelope * s
        dz = envelope * (w * c - s / decay)
        ddz = envelope * ((1 / decay**2 - w * w) * s - 2 * w * c / decay)
        return z, dz, ddz


@dataclass(frozen=True)
class DecayingSea(HeaveInput):
    """A heave that dies out: a crane tip released from a swell."""

    kind: ClassVar[str] = "decaying"
    amplitude: float = spec("m", "initial heave amplitude", "nonnegative", 0.3)
    decay_time: float = spec("s", "time constant of the envelope", "positive", 20.0)
    frequency: float = spec("Hz", "heave frequency", "positive", 0.1)
    phase: float = spec("rad", "heave phase", "finite", 0.0)

    def structure(self) -> DecayingHeave:
        return DecayingHeave()

    def parameter_values(self) -> tuple[float, ...]:
        return (self.amplitude, self.decay_time, self.frequency, self.phase)

    def time_shifted(self, seconds: float) -> DecayingSea:
        return dataclasses.replace(
            self,
            amplitude=self.amplitude * math.exp(-seconds / self.decay_time),
            phase=self.phase + 2 * math.pi * self.frequency * seconds,
        )

    @property
    def acceleration_bound(self) -> float:
        w = 2 * math.pi * self.frequency
        return self.amplitude * (w + 1 / self.decay_time) ** 2

    @property
    def reference_period(self) -> float:
        return 1 / self.frequency


@pytest.fixture
def decaying_sea(monkeypatch):
    monkeypatch.setitem(inputs.SEA_KINDS, "decaying", DecayingSea)
    return DecayingSea


def _closed_form(sea: DecayingSea, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """z, dz/dt and d2z/dt2 by hand (the product rule on exp * sin)."""
    w, T = 2 * np.pi * sea.frequency, sea.decay_time
    env = sea.amplitude * np.exp(-t / T)
    s, c = np.sin(w * t + sea.phase), np.cos(w * t + sea.phase)
    return env * s, env * (w * c - s / T), env * ((1 / T**2 - w * w) * s - 2 * w * c / T)


def test_a_heave_input_plugs_in(tmp_path, decaying_sea) -> None:
    path = tmp_path / "decaying.toml"
    path.write_text(
        '[sea]\nkind = "decaying"\namplitude = 0.4\ndecay_time = 8.0\nfrequency = 0.12\n[solver]\nduration = 20.0\n'
    )
    problem = load_problem(path)
    assert isinstance(problem.sea, DecayingSea) and problem.sea.decay_time == 8.0
    # its fields are checked like any other, and keys of other kinds are refused
    with pytest.raises(ProblemError, match="sea.decay_time: must be a number > 0"):
        load_problem(path, ["sea.decay_time=-1"])
    with pytest.raises(ProblemError, match="is used only with sea.kind = 'harmonics'"):
        load_problem(path, ["sea.amplitudes=[0.1]"])
    # numbers and expressions: the same motion, and the right one
    t = np.linspace(0.0, 20.0, 81)
    for got, want in zip(problem.sea.motion(t), _closed_form(problem.sea, t), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
    z_later = problem.sea.time_shifted(1.5).motion(t)[0]
    np.testing.assert_allclose(z_later, _closed_form(problem.sea, t + 1.5)[0], rtol=1e-12, atol=1e-14)
    # the model is built from the input's own parameters; the landing sees that heave
    model = build_model(ModelStructure.from_problem(problem))
    assert model.parameter_names[-6:-2] == DecayingHeave().parameter_names
    result = simulate(problem)
    np.testing.assert_allclose(result.outputs["heave"], _closed_form(problem.sea, result.t)[0], rtol=1e-12, atol=1e-14)
    assert result.metrics.landing_times[0] is not None


def test_a_heave_input_that_reduces_to_the_sinusoid_lands_the_same(paper, decaying_sea) -> None:
    base = paper.replace(solver=TIGHT)
    sine = base.sea
    endless = dataclasses.replace(
        base, sea=DecayingSea(amplitude=sine.amplitude, decay_time=1e30, frequency=sine.frequency, phase=sine.phase)
    )
    a, b = simulate(base).metrics, simulate(endless).metrics
    # exp(-t / 1e30) is 1 to the last bit and the rate term s / 1e30 is below rounding but near the zero
    # crossings of the rate: the same function by other operations, so IDAS takes other steps; at reltol
    # 1e-9 the two agree to 1e-6 (measured at reltol 1e-6: landing times 4e-8 s apart)
    assert b.peak_accel == pytest.approx(a.peak_accel, rel=1e-6)
    assert b.landing_times == pytest.approx(a.landing_times, abs=1e-6)
    assert b.max_stroke == pytest.approx(a.max_stroke, rel=1e-6)


# --------------------------------------------------------------------------- 2. an isolator law


def relief_force(delta: Any, rate: Any, stiffness: Any, damping: Any, width: Any, one_way: bool, params: Any) -> Any:
    """Linear damper with a relief valve: ``C v / sqrt(1 + (C v / F_max)^2)``, capped at the blow-off force."""
    v = smooth_max0(rate, width) if one_way else rate
    force = damping * v
    return stiffness * delta + force / (1 + (force / params["blowoff_force"]) ** 2) ** 0.5


RELIEF = IsolatorLaw(
    name="relief",
    damping_unit="N s/m",
    damping_bounds=(2e4, 3e7),
    force=relief_force,
    doc="linear damper with a relief valve",
    parameters=(LawParameter("blowoff_force", "N", "damper force at which the relief valve caps", 1e6),),
)


@pytest.fixture
def relief_law(monkeypatch):
    monkeypatch.setitem(laws.ISOLATOR_LAWS, "relief", RELIEF)
    return RELIEF


def test_an_isolator_law_plugs_in(tmp_path, relief_law) -> None:
    path = tmp_path / "relief.toml"
    path.write_text(
        '[isolator]\ndamping_law = "relief"\ndamping = 5e5\nlaw_parameters = { blowoff_force = 6e4 }\n'
        "[solver]\nduration = 14.0\n"
    )
    problem = load_problem(path)
    assert problem.isolator.law_parameter_values() == {"blowoff_force": 6e4}
    with pytest.raises(ProblemError, match="not a parameter of the relief law"):
        load_problem(path, ["isolator.law_parameters={blow_off = 1.0}"])
    with pytest.raises(ProblemError, match="blowoff_force must be a number > 0"):
        load_problem(path, ["isolator.law_parameters={blowoff_force = -1.0}"])
    model = build_model(ModelStructure.from_problem(problem))
    assert "law_blowoff_force" in model.parameter_names
    assert model.parameter_vector(problem)[model.index("law_blowoff_force")] == 6e4
    # the valve caps the damper force in both simulators; the plain linear damper goes past the cap
    K = problem.isolator.stiffness
    for result in (simulate(problem), simulate_hybrid(problem)):
        damper = result.outputs["isolator_force"] - K * result.outputs["delta"]
        assert np.max(damper) <= 6e4 * (1 + 1e-9)
    linear = simulate(problem.replace(isolator={"damping_law": "linear", "law_parameters": ()}))
    assert np.max(linear.outputs["isolator_force"] - K * linear.outputs["delta"]) > 9e4
    # the optimiser asks the law for its unit and bounds
    space = design_space(problem.replace(optimize={"damping_laws": ("relief",)}), "relief")
    c = space.names.index("C")
    assert space.units[c] == "N s/m"
    assert space.lower[c] * space.scales[c] == pytest.approx(2e4) and space.upper[c] * space.scales[c] == 3e7


def test_a_law_with_its_valve_never_opening_is_the_linear_law(paper, relief_law) -> None:
    base = paper.replace(isolator={"damping_law": "linear"}, solver=TIGHT)
    wide = base.replace(isolator={"damping_law": "relief", "law_parameters": (("blowoff_force", 1e15),)})
    a, b = simulate(base).metrics, simulate(wide).metrics
    # (C v / 1e15)^2 < 1e-18 is below double precision next to 1: the same function, but other operations,
    # so IDAS takes other steps; at reltol 1e-9 the two agree to 1e-6 (measured at 1e-6: 6e-6 on a stroke)
    assert b.peak_accel == pytest.approx(a.peak_accel, rel=1e-6)
    assert b.max_stroke == pytest.approx(a.max_stroke, rel=1e-6)


# a law with a state: a Maxwell damper, the linear damper C in series with a spring k_m; its branch force f
# (in kN) is the state, f' = k_m (v - f / C), stored energy f^2 / (2 k_m). As k_m grows it is the linear law.


def _maxwell_force(delta: Any, rate: Any, states: Any, stiffness: Any, damping: Any, width: Any, params: Any) -> Any:
    return stiffness * delta + 1e3 * states[0]


def _maxwell_rates(delta: Any, rate: Any, states: Any, stiffness: Any, damping: Any, width: Any, params: Any) -> list:
    return [params["series_stiffness"] * (rate - 1e3 * states[0] / damping) / 1e3]


MAXWELL = IsolatorLaw(
    name="maxwell",
    damping_unit="N s/m",
    damping_bounds=(2e4, 3e7),
    force=lambda delta, rate, k, c, w, one_way, params: k * delta + c * rate,  # the limit k_m -> infinity
    doc="linear damper in series with a spring",
    parameters=(LawParameter("series_stiffness", "N/m", "the damper's series spring k_m", 1e8),),
    hybrid=False,
    states=(LawState("branch_force", "kN", "the damper branch's force", 1e3),),
    state_force=_maxwell_force,
    state_rates=_maxwell_rates,
    state_energy=lambda states, params: (1e3 * states[0]) ** 2 / (2 * params["series_stiffness"]),
    one_way=False,
)


@pytest.fixture
def maxwell_law(monkeypatch):
    monkeypatch.setitem(laws.ISOLATOR_LAWS, "maxwell", MAXWELL)
    return MAXWELL


def test_a_law_with_a_state_plugs_in(paper, maxwell_law) -> None:
    linear = paper.replace(isolator={"damping_law": "linear", "damping": 3.4e5}, solver=TIGHT)
    soft = linear.replace(
        isolator={"damping_law": "maxwell", "law_parameters": (("series_stiffness", 2e6),)}, solver={"jit": False}
    )
    structure = ModelStructure.from_problem(soft)
    assert structure.law_states == 2 and build_model(structure).dae["x"].numel() == 10
    # its states with a compensator's: the device's first, the law's, the platform's constant last
    with_phc = ModelStructure.from_problem(soft.replace(compensator={"kind": "passive"}))
    assert with_phc.compensator_slice == slice(8, 10) and with_phc.law_slice(1) == slice(11, 12)
    assert build_model(with_phc).dae["x"].numel() == 13
    # a series spring of 2e6 N/m (the plain spring's order) takes force off the touchdown; the branch's
    # energy is potential and its loss the damper's alone: the landing balances to 1 % of its losses
    a = simulate(soft, outputs="all")
    imbalance, dissipated = dissipative_imbalance(a)
    assert imbalance < 0.01 * dissipated
    assert np.min(a.outputs["dissipated_power"]) > -1e-6 * np.max(a.outputs["dissipated_power"])
    b = simulate(linear)
    # measured: 0.754 against 0.819 m/s2
    assert a.metrics.peak_abs_accel_landing < 0.95 * b.metrics.peak_abs_accel_landing
    # as k_m grows, the linear law
    stiff = soft.replace(isolator={"law_parameters": (("series_stiffness", 1e12),)}, solver=TIGHT | {"jit": False})
    c = simulate(stiff).metrics
    assert c.peak_abs_accel_landing == pytest.approx(b.metrics.peak_abs_accel_landing, rel=1e-3)
    assert c.max_stroke == pytest.approx(b.metrics.max_stroke, rel=1e-4)
    with pytest.raises(ProblemError, match="no law's states"):
        simulate_hybrid(soft)
    with pytest.raises(ProblemError, match="the maxwell law has no one-way damper"):
        soft.replace(isolator={"one_way_damper": True})


# --------------------------------------------------------------------------- 3. a limit and an objective


def _catch_check(problem: Problem, result: Any, tol: Any) -> list[ConstraintCheck]:
    weights = np.array(problem.plunger_weights)
    peak = float(np.max(result.outputs["extension_force"] / weights[:, None]))
    return [ConstraintCheck.of("extension-stop force (largest)", peak, 2.5, "<=", "of the plunger weight", 0.0)]


# a limit on an output that no built-in entry reads: the catch of a lifted plunger by its extension stop
CATCH_LOAD = Limit(
    name="catch_load",
    applies=lambda problem: True,
    output="extension_force",
    components=(0, 1),
    scale=lambda problem, i: problem.plunger_weights[i],
    bounds=lambda problem: (-np.inf, 2.5),
    rows=lambda problem, windows: windows.coarse,
    select=lambda seg, lo, hi: seg >= 0.9 * hi,
    check=_catch_check,
)

LEAST_STROKE = Objective(
    name="peak_stroke",
    output="delta",
    component=0,
    scale=lambda problem: problem.isolator.stroke,
    upper_bound=lambda problem: 1.0,
    window_start=lambda problem, t, values: 0,
    value=lambda problem, result: float(np.max(np.abs(result.outputs["delta"][0]))),
    description=lambda problem: "peak compression of B over the run",
    unit="m",
)


@pytest.fixture
def plugged_entries(monkeypatch):
    monkeypatch.setattr(catalogue, "LIMITS", list(catalogue.LIMITS))
    monkeypatch.setitem(catalogue.OBJECTIVES, "peak_stroke", LEAST_STROKE)
    catalogue.register_limit(CATCH_LOAD)


def test_a_limit_and_an_objective_plug_in(paper, plugged_entries) -> None:
    problem = paper.replace(
        solver={"duration": 20.0},
        optimize={"damping_laws": ("linear",), "rest_window": 5.0, "objective": "peak_stroke", "jit": False},
    )
    space = design_space(problem, "linear")
    prepared = prepare(problem, space)
    evaluator = LandingEvaluator(prepared, space, [0.0])
    w = space.initial.copy()
    evaluator.set_windows(w)
    y, jac = evaluator.evaluate(w)
    blocks = evaluator.blocks()
    names = [b.name for b in blocks]
    assert names[0] == "objective" and blocks[0].output == "delta" and names[-2:] == ["catch_load_B", "catch_load_C"]
    assert "extension_force" in evaluator.outputs  # the evaluator asks the sensitivity run for what its entries read
    # the rows are the output at the sampled times, scaled, against a plain simulation
    sim = simulate(prepared.replace(solver={"reltol": 1e-8, "abstol": 1e-10, "output_interval": 5e-3}))
    weights = np.array(problem.plunger_weights)
    for block, sl in block_slices(blocks):
        if block.name == "objective" or block.name.startswith("catch_load"):
            assert block.scale == (weights[block.component] if block.name != "objective" else problem.isolator.stroke)
            times = evaluator.t[block.rows]
            want = np.interp(times, sim.t, np.atleast_2d(sim.outputs[block.output])[block.component]) / block.scale
            np.testing.assert_allclose(y[sl], want, rtol=2e-3, atol=2e-3)
    catch = next(sl for b, sl in block_slices(blocks) if b.name == "catch_load_B")
    assert jac.shape == (y.size, space.size) and np.all(np.isfinite(jac)) and np.any(jac[catch] != 0)
    # the row exchange reads the entry's rule (samples above 90 % of the bound) and its bounds
    seg = y[catch]
    block = next(b for b in blocks if b.name == "catch_load_B")
    near = dataclasses.replace(block, upper=float(np.max(seg)) / 0.95)  # the peak at 95 % of the bound
    picked = select_rows([near], seg, np.zeros(seg.size, dtype=bool), None)
    assert picked.any() and not picked.all()
    assert np.array_equal(picked, widen(seg >= 0.9 * near.upper, [near]))
    assert not violated_rows([near], seg, sigma=10.0, tol=1e-6).any()
    over = dataclasses.replace(block, upper=float(np.max(seg)) * 0.9)
    assert np.array_equal(violated_rows([over], seg, sigma=10.0, tol=1e-6), seg > over.upper + 1e-6)
    # and the verification checks it, and reports the new objective
    checks = {c.name: c for c in check_constraints(problem, sim, SMOOTH_TOLERANCES)}
    largest = np.max(sim.outputs["extension_force"] / weights[:, None])
    assert checks["extension-stop force (largest)"].value == pytest.approx(largest)
    assert objective_value(problem, sim) == pytest.approx(np.max(sim.outputs["delta"][0]))


def test_an_objective_not_registered_is_refused(tmp_path) -> None:
    path = tmp_path / "p.toml"
    path.write_text('[optimize]\nobjective = "peak_stroke"\n')
    with pytest.raises(ProblemError, match="optimize.objective: must be one of 'peak_accel'"):
        load_problem(path)


# --------------------------------------------------------------------------- 4. a sweep executor


class InlineExecutor(concurrent.futures.Executor):
    """Runs every task at once in the calling thread and counts them: an executor written here."""

    def __init__(self) -> None:
        self.tasks = 0

    def submit(self, fn, /, *args, **kwargs):  # noqa: ANN001 - the Executor interface
        self.tasks += 1
        future: concurrent.futures.Future = concurrent.futures.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as err:  # noqa: BLE001 - the future carries it
            future.set_exception(err)
        return future


def test_a_sweep_runs_on_any_executor_and_on_threads(paper) -> None:
    problems = sea_grid(sweep_settings(paper.replace(solver=SHORT)), [0.2, 0.5], [0.08, 0.14])
    serial = run_sweep(problems, workers=1)
    inline = InlineExecutor()
    mine = run_sweep(problems, executor=inline, chunk_size=3)
    assert inline.tasks == 2
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        threaded = run_sweep(problems, executor=pool, chunk_size=1)
    assert all(isinstance(o, LandingOutcome) and o.ok for o in serial)
    # the same numbers, bit for bit, whoever ran them (one buffer per thread, no shared state)
    assert [o.metrics for o in mine] == [o.metrics for o in serial]
    assert [o.metrics for o in threaded] == [o.metrics for o in serial]


def test_a_sinusoid_sea_is_a_registered_kind() -> None:
    assert inputs.SEA_KINDS["sinusoid"] is SinusoidSea and Problem().sea.kind == "sinusoid"


def test_an_acceptance_rule_plugs_in() -> None:
    """A rule from this file: the sea state is accepted when the median landing's touchdown is below a speed.

    Registered for this test only; the operability study asks it for landings and takes its verdicts. Checked
    against the same statistic computed here on the landings it was given (the trials' records).
    """
    from isolator_opt.studies import acceptance
    from isolator_opt.studies.acceptance import Rule, RuleSettings, Verdict, make_rule
    from isolator_opt.studies.operability import operability_curves

    class MedianTouchdown(Rule):
        name = "median_touchdown"

        def __init__(self, number: str, settings: RuleSettings) -> None:
            self.speed, self.settings = float(number), settings

        def __str__(self) -> str:
            return f"median_touchdown:{self.speed:g}"

        def describe(self) -> str:
            return f"the median touchdown speed below {self.speed:g} m/s on 6 landings"

        def next_batch(self, evidence) -> int:
            return max(0, 6 - evidence.n)

        def verdict(self, evidence) -> Verdict:
            speeds = [max(abs(t["velocity"]) for t in o.metrics.touchdowns if t["kind"] == "touchdown")
                      for o in evidence.outcomes]  # fmt: skip
            ok = float(np.median(speeds)) <= self.speed
            return Verdict(decision="accepted" if ok else "rejected", reason=f"median {np.median(speeds):.3f} m/s",
                           failing=None if ok else "touchdown_speed", **self._base(evidence))  # fmt: skip

    saved = dict(acceptance.ACCEPTANCE_RULES)
    try:
        acceptance.register_rule("median_touchdown", MedianTouchdown, "median_touchdown:V (m/s)")
        rule = make_rule("median_touchdown:0.3")
        problem = load_problem("seastate").replace(solver={"duration": 40.0})
        (curve,) = operability_curves([("x", problem)], [8.0], hs_max=2.0, resolution=0.5, rule=rule, workers=1,
                                      fragility=False)  # fmt: skip
        assert all(t["landings"] == 6 for t in curve.trials)
        for t in curve.trials:
            median = float(t["reason"].split()[1])
            assert t["accepted"] == (median <= 0.3)
        accepted = [t["hs_m"] for t in curve.trials if t["accepted"]]
        assert curve.allowable_hs == [max(accepted, default=0.0)]
    finally:
        acceptance.ACCEPTANCE_RULES.clear()
        acceptance.ACCEPTANCE_RULES.update(saved)


# --------------------------------------------------------------------------- 6. a compensator with states


@dataclass(frozen=True)
class ElasticHookEquations:
    """An elastic link (spring and damper) between a hook block of mass m_h on the rope and the load at A.

    States: the hook block's displacement ``y`` and its rate; the link's stretch is ``x_0 + z1 - y`` with
    ``x_0 = W / k`` (the hanging load's, at rest).
    """

    state_names: tuple[str, ...] = ("link_y", "link_dy")
    parameter_names: tuple[str, ...] = ("link_stiffness", "link_damping", "link_mass")
    integrator_states: tuple[int, ...] = ()

    def stroke(self, c: Any, xd: Any, ctx: Any) -> tuple[Any, Any]:
        return ctx.rest + ctx.z1 - xd[0], ctx.dz1 - xd[1]

    def initial(self, c: Any, P: dict[str, Any], hanging_force: Any, ctx: Any) -> tuple[list[Any], Any, Any]:
        return [0, 0], hanging_force + c[2] * P["g"], hanging_force / c[0]

    def rope_end(self, c: Any, xd: Any, ctx: Any) -> tuple[Any, Any]:
        return xd[0], xd[1]

    def payout_offset(self, c: Any, xd: Any) -> tuple[Any, Any]:
        return 0, 0

    def hook_force(self, c: Any, xd: Any, ctx: Any) -> Any:
        x, v = self.stroke(c, xd, ctx)
        return c[0] * x + c[1] * v

    def rates(self, c: Any, xd: Any, ctx: Any) -> list[Any]:
        return [xd[1], ctx.P["g"] + (self.hook_force(c, xd, ctx) - ctx.rope_force) / c[2]]

    def potential(self, c: Any, xd: Any, ctx: Any) -> Any:
        x, _ = self.stroke(c, xd, ctx)
        return 0.5 * c[0] * x * x - c[2] * ctx.P["g"] * xd[0]

    def kinetic(self, c: Any, xd: Any) -> Any:
        return 0.5 * c[2] * xd[1] ** 2

    def dissipation(self, c: Any, xd: Any, ctx: Any) -> Any:
        _, v = self.stroke(c, xd, ctx)
        return c[1] * v * v


@dataclass(frozen=True)
class ElasticHook(CompensatorInput):
    """``[compensator] kind = "elastic_hook"``: a soft sling in line with the hook (a rubber or spring link)."""

    kind: ClassVar[str] = "elastic_hook"
    stiffness: float = spec("N/m", "the link's stiffness", "positive", 2e5)
    damping: float = spec("N s/m", "the link's damping", "nonnegative", 1e4)
    moving_mass: float = spec("kg", "the hook block's mass", "positive", 15e3)

    def structure(self) -> ElasticHookEquations:
        return ElasticHookEquations()

    def parameter_values(self) -> tuple[float, ...]:
        return (self.stiffness, self.damping, self.moving_mass)


@pytest.fixture
def elastic_hook(monkeypatch):
    monkeypatch.setitem(COMPENSATOR_KINDS, "elastic_hook", ElasticHook)
    return ElasticHook


def test_a_compensator_plugs_in(tmp_path, elastic_hook) -> None:
    path = tmp_path / "elastic.toml"
    path.write_text(
        '[compensator]\nkind = "elastic_hook"\nstiffness = 5e4\n'
        "[equipment]\ninitial_tilt = 0.0\n[sea]\namplitude = 0.05\nfrequency = 0.125\n"
        "[payout]\nrelease_velocity_m_per_min = 0.0\n[platform]\ninitial_clearance = 50.0\n"
        '[model]\nstart = "steady"\n[solver]\nduration = 24.0\noutput_interval = 0.01\njit = false\n'
    )
    problem = load_problem(path)
    assert isinstance(problem.compensator, ElasticHook) and problem.compensator.stiffness == 5e4
    with pytest.raises(ProblemError, match="compensator.stiffness: must be a number > 0"):
        load_problem(path, ["compensator.stiffness=-1"])
    with pytest.raises(ProblemError, match="compensator.gas_volume"):
        load_problem(path, ["compensator.gas_volume=50"])  # a key of another kind
    # the device's states follow the model's eight, its numbers end the parameter vector
    model = build_model(ModelStructure.from_problem(problem))
    assert model.parameter_names[-3:] == ElasticHookEquations().parameter_names
    # (and the platform's constant shift of a compensated steady start: the last)
    assert int(model.initial_state(model.parameter_vector(problem))[0].numel()) == 8 + 2 + 1
    # the load's heave is the chain's closed-form transmissibility: crane tip - rope - block - link - load
    result = simulate(problem, outputs="all")
    w = 2 * math.pi * 0.125
    link, rope = 5e4 + 1j * w * 1e4, problem.rope_stiffness_initial + 1j * w * problem.rope.damping
    m_h, M = 15e3, problem.total_mass
    system = np.array([[rope + link - m_h * w**2, -link], [-link, link - M * w**2]])
    expected = abs(np.linalg.solve(system, np.array([rope, 0.0]))[1])
    t = result.t
    basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])

    def amplitude(y: np.ndarray) -> float:
        a, b, _ = np.linalg.lstsq(basis, y, rcond=None)[0]
        return float(np.hypot(a, b))

    measured = amplitude(result.states["z1"]) / amplitude(result.outputs["heave"])
    assert measured == pytest.approx(expected, rel=1e-3)
    assert expected < 0.5  # the 8 s wave, above the link's 17 s period: isolated (the check has teeth)
    # a landing through it balances its energy with its losses (the device's among them)
    # (a stiff, damped link: 0.7 m of stretch at rest, a 2 s period)
    landing = simulate(load_problem(path, ['model.start="rest"', "platform.initial_clearance=1.0",
                                           "compensator.stiffness=5e6", "compensator.damping=2e5",
                                           "payout.release_velocity_m_per_min=4.0", "solver.duration=60.0",
                                           "solver.output_interval=0.005"]), outputs="all")  # fmt: skip
    assert all(t is not None for t in landing.metrics.landing_times)
    imbalance, lost = dissipative_imbalance(landing)
    assert imbalance < 0.01 * lost
