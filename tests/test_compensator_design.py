"""A passive compensator sized by the optimiser: its numbers as design variables, its rod's stroke as a limit.

- ``optimize.compensator_bounds`` names fields the compensator lets an optimiser move, within their ranges,
  and refuses anything else before any work;
- the design space maps the variables onto the model's parameters and back onto the problem;
- the ``compensator_stroke`` limit applies where a compensator has a rod, and its check reads the landing.
"""

from __future__ import annotations

import numpy as np
import pytest

from isolator_opt import load_problem, simulate
from isolator_opt.design.catalogue import COMPENSATOR_STROKE_MARGIN, Tolerances, applicable_limits, checks_of
from isolator_opt.design.space import design_space
from isolator_opt.errors import ProblemError
from isolator_opt.physics.model import ModelStructure, build_model

BOUNDS = "optimize.compensator_bounds={gas_volume = [20.0, 400.0], precharge_pressure = [5e6, 1e7]}"
PHC_SIZING = ["compensator.kind=passive", "compensator.coulomb_friction=0.0", 'optimize.damping_laws=["linear"]']


def _phc_sizing(overrides: list[str] | None = None):
    """The paper's sizing with a frictionless passive compensator whose gas volume and precharge are variables."""
    return load_problem("size_isolator", [*PHC_SIZING, BOUNDS, *(overrides or [])])


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["compensator.kind=none", BOUNDS], r"'gas_volume' is not a number of compensator.kind = 'none'.*none: "),
        (["optimize.compensator_bounds={colour = [1.0, 2.0]}"], r"'colour' is not a number .* gas_volume"),
        (["optimize.compensator_bounds={gas_volume = [1e-4, 50.0]}"], r"leaves compensator.gas_volume's range"),
        (["optimize.compensator_bounds={gas_volume = [50.0, 20.0]}"], r"ranges of finite numbers with low <= high"),
    ],
)
def test_compensator_bounds_are_checked_before_any_work(overrides: list[str], message: str) -> None:
    with pytest.raises(ProblemError, match=message):
        if "compensator.kind=none" in overrides:
            problem = load_problem("size_isolator", overrides)
        else:
            problem = _phc_sizing(overrides)
        design_space(problem, "linear")


def test_the_compensator_variables_are_its_model_parameters() -> None:
    problem = _phc_sizing()
    space = design_space(problem, "linear")
    assert space.names[-2:] == ("phc_gas_volume", "phc_precharge")
    # 120 m3 at the precharge that rests the rod at mid-stroke under the hanging load
    load = problem.total_mass * 9.80665
    p0 = problem.replace(compensator={"gas_volume": 120.0}).compensator.precharge_for(load, 0.5)
    w = space.initial.copy()
    w[-2] = 120.0 / space.scales[-2]
    w[-1] = p0 / space.scales[-1]
    moved = space.problem(problem, w)
    assert moved.compensator.gas_volume == pytest.approx(120.0)
    assert moved.compensator.precharge_pressure == pytest.approx(p0)
    model = build_model(ModelStructure.from_problem(moved))
    p = model.parameter_vector(moved)
    assert p[model.index("phc_gas_volume")] == pytest.approx(120.0)
    assert p[model.index("phc_precharge")] == pytest.approx(p0)
    described = space.describe(w)["compensator"]
    assert described["kind"] == "passive" and described["coulomb_friction"] == 0.0  # the device it was sized as
    assert described["gas_volume"] == pytest.approx(120.0) and described["precharge_pressure"] == pytest.approx(p0)


def test_the_rod_stroke_limit_applies_with_a_rod_and_reads_the_landing() -> None:
    problem = _phc_sizing().replace(solver={"jit": False})
    assert "compensator_stroke" in [limit.name for limit in applicable_limits(problem)]
    assert "compensator_stroke" not in [limit.name for limit in applicable_limits(load_problem("size_isolator"))]
    result = simulate(problem)
    checks = {c.name: c for c in checks_of(problem, result, Tolerances(0.0, 0.0, 0.0))}
    low = checks["compensator rod off its retracted stop (hanging)"]
    high = checks["compensator rod off its extended stop (hanging)"]
    x = result.outputs["compensator_stroke"]
    touchdown = min(t for t in result.metrics.landing_times if t is not None)
    hanging = result.t < touchdown - problem.optimize.touchdown_lead
    assert low.value == pytest.approx(x[hanging].min()) and high.value == pytest.approx(x[hanging].max())
    assert low.limit == pytest.approx(COMPENSATOR_STROKE_MARGIN * 4.0) and low.ok and high.ok
    # set down, the load leaves the gas nothing to carry: the rod closes onto its retracted stop, the
    # device's normal end (which is why the limit reads the hanging load only)
    assert x[-1] < COMPENSATOR_STROKE_MARGIN * 4.0
    # a rod that rests at 93 % of its stroke swings past 95 % on the paper's 0.3 m heave (the check has teeth)
    load = problem.total_mass * 9.80665
    high_rest = problem.replace(compensator={"precharge_pressure": problem.compensator.precharge_for(load, 0.93)})
    result = simulate(high_rest)
    checks = {c.name: c for c in checks_of(high_rest, result, Tolerances(0.0, 0.0, 0.0))}
    assert not checks["compensator rod off its extended stop (hanging)"].ok
    assert np.max(result.outputs["compensator_stroke"]) > (1 - COMPENSATOR_STROKE_MARGIN) * 4.0


def test_a_sized_compensator_reaches_an_assessment_whole() -> None:
    from isolator_opt.studies.operability import design_overrides

    problem = _phc_sizing()
    space = design_space(problem, "linear")
    design = space.describe(space.initial)
    sections = design_overrides(design)
    assessed = load_problem("seastate").replace(**sections)
    assert assessed.compensator.kind == "passive" and assessed.compensator.coulomb_friction == 0.0
    assert assessed.compensator.gas_volume == pytest.approx(problem.compensator.gas_volume)
    assert assessed.isolator.damping_law == "linear"


def test_a_law_parameter_is_a_design_variable() -> None:
    from isolator_opt.studies.operability import design_overrides

    problem = load_problem(
        "size_isolator",
        ["isolator.damping_law=hydropneumatic", 'optimize.damping_laws=["hydropneumatic"]',
         "optimize.isolator_law_bounds={precharge_force = [1.6e6, 3e6]}"],
    )  # fmt: skip
    space = design_space(problem, "hydropneumatic")
    assert space.names[-1] == "law_precharge_force" and space.units[-1] == "N"
    w = space.initial.copy()
    w[-1] = 2.2e6 / space.scales[-1]
    moved = space.problem(problem, w)
    assert dict(moved.isolator.law_parameters) == {"precharge_force": pytest.approx(2.2e6), "exponent": 1.4}
    model = build_model(ModelStructure.from_problem(moved))
    assert model.parameter_vector(moved)[model.index("law_precharge_force")] == pytest.approx(2.2e6)
    design = space.describe(w)
    assert design["law_parameters"]["precharge_force"] == pytest.approx(2.2e6)
    assert dict(design_overrides(design)["isolator"]["law_parameters"])["precharge_force"] == pytest.approx(2.2e6)
    with pytest.raises(ProblemError, match="'colour' is not a parameter of the hydropneumatic law"):
        design_space(problem.replace(optimize={"isolator_law_bounds": (("colour", 1.0, 2.0),)}), "hydropneumatic")


def test_the_optimiser_keeps_a_gas_spring_s_stiffness_within_what_its_law_accepts() -> None:
    # n F0 / (1.1 S) = 1.4 * 1.6e6 / 1.1 = 2.036e6 N/m, under size_isolator's stiffness_max of 2e7 N/m
    problem = load_problem(
        "size_isolator", ["isolator.damping_law=hydropneumatic", 'optimize.damping_laws=["hydropneumatic"]']
    )
    space = design_space(problem, "hydropneumatic")
    k = space.names.index("K")
    k_max = space.upper[k] * space.scales[k]
    assert k_max == pytest.approx(1.4 * 1.6e6 / 1.1)
    # the stiffest design it may reach is one the law accepts (a stiffer one is refused when read)
    w = space.initial.copy()
    w[k] = space.upper[k]
    space.problem(problem, w)
    with pytest.raises(ProblemError, match="precharge_force >="):
        problem.replace(isolator={"stiffness": 1.01 * k_max})
    # with the precharge a variable too, the cap holds at its least value
    moving = problem.replace(optimize={"isolator_law_bounds": (("precharge_force", 2e6, 3e6),)})
    space = design_space(moving, "hydropneumatic")
    assert space.upper[k] * space.scales[k] == pytest.approx(1.4 * 2e6 / 1.1)


def test_a_compensator_designed_at_sea_answers_for_the_touchdown_and_the_whole_run() -> None:
    """A compensator acts on the hanging load: designed at sea, the touchdown speed, hook load and slack-sling
    limits apply (as for a payout law's numbers) and the objective reads the whole run, where the isolators
    alone are held from just before their first touchdown on and leave the touchdown to the held-out verdict."""
    from isolator_opt.design.catalogue import objective_for

    touchdown = {"touchdown_speed", "hook_load", "slack_sling"}
    isolators_only = load_problem("robust_sea", ["optimize.law_bounds={}"])
    designed = isolators_only.replace(
        compensator={"kind": "active"}, optimize={"compensator_bounds": (("gain", 0.5, 1.3),)}
    )
    assert not touchdown & {limit.name for limit in applicable_limits(isolators_only)}
    assert touchdown <= {limit.name for limit in applicable_limits(designed)}
    # the winch's own limits stay with a designed payout
    assert "winch_speed" not in {limit.name for limit in applicable_limits(designed)}
    objective = objective_for(designed)
    assert objective.description(designed) == "peak |a_G| over the whole run"
    assert objective.description(isolators_only) == "peak |a_G| from the first touchdown on"
    t = np.linspace(0.0, 60.0, 601)
    force = np.zeros((2, t.size))
    force[:, 300:] = 1e6  # down at 30 s
    values = {"platform_force": force}
    assert objective.window_start(designed, t, values) == 0
    assert objective.window_start(isolators_only, t, values) == np.searchsorted(
        t, 30.0 - isolators_only.optimize.touchdown_lead
    )
