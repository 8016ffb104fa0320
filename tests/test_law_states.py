"""A law with a state of its own: the orifice damper whose oil column is compressible (``compressible_orifice``).

- its equations: the orifice flow inverts the ``orifice`` law's smoothed ``u sqrt(u^2 + w^2)`` exactly, so in
  steady flow its force is that law's (a closed form);
- a landing with it tends to the ``orifice`` landing as the bulk modulus grows (a convergence sequence, the
  isolator force's error falling as 1 / beta);
- its compressed oil is potential energy and its orifice the loss: the landing's energy balances, and the
  loss is never negative;
- a problem asking what it cannot do is refused before any work.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from isolator_opt import load_problem, simulate
from isolator_opt.errors import ProblemError
from isolator_opt.physics.laws import ISOLATOR_LAWS
from isolator_opt.physics.laws.compressible import (
    PRESSURE_UNIT,
    plunger_rate_of_flow,
    pressure_coefficient,
    state_force,
    state_rates,
    steady_force,
)
from isolator_opt.physics.laws.orifice import orifice_area
from isolator_opt.solvers.hybrid import simulate_hybrid

from .energy_balance import dissipative_imbalance

LAW = ISOLATOR_LAWS["compressible_orifice"]
PARAMS = {q.name: q.default for q in LAW.parameters}
AREA = orifice_area(5e6, PARAMS)
"""m2: the orifice whose incompressible law is the paper's quadratic C = 5e6 N s2/m2 (4.8 cm2)."""


@settings(max_examples=200, deadline=None)
@given(
    u=st.floats(-5.0, 5.0, allow_nan=False),
    width=st.sampled_from([1e-4, 2.5e-4, 1e-2]),
)
def test_the_orifice_flow_inverts_the_smoothed_square(u: float, width: float) -> None:
    s = u * np.sqrt(u * u + width * width)
    assert float(plunger_rate_of_flow(s, width)) == pytest.approx(u, rel=1e-9, abs=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    pressure_mpa=st.floats(-100.0, 100.0, allow_nan=False),
    rate=st.floats(-3.0, 3.0, allow_nan=False),
)
def test_the_orifice_only_dissipates(pressure_mpa: float, rate: float) -> None:
    """The orifice's power ``Q p`` is never negative: the flow runs down the pressure, whatever the rate; the
    pressure's rate is the piston's displacement less that flow (Merritt's continuity)."""
    width, beta, volume, a_p = 2.5e-4, PARAMS["bulk_modulus"], PARAMS["oil_volume"], PARAMS["piston_area"]
    (dp,) = state_rates(0.0, rate, [pressure_mpa], 2e5, AREA, width, PARAMS)
    flow = a_p * rate - float(dp) * PRESSURE_UNIT * volume / beta  # m3/s through the orifice
    assert flow * pressure_mpa * PRESSURE_UNIT >= -1e-9
    if pressure_mpa == 0.0:
        assert flow == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("rate", [-0.4, -1e-3, 0.0, 2e-4, 0.3, 1.5])
def test_in_steady_flow_the_force_is_the_incompressible_orifice_s(rate: float) -> None:
    width, k, delta = 2.5e-4, 2e5, 0.3
    # the pressure at which the chamber's rate vanishes: the orifice passes what the piston displaces
    kappa = pressure_coefficient(AREA, PARAMS)
    p = kappa * rate * np.sqrt(rate * rate + width * width)
    (rate_of_state,) = state_rates(delta, rate, [p / PRESSURE_UNIT], k, AREA, width, PARAMS)
    assert abs(float(rate_of_state)) < 1e-9 * max(1.0, abs(p) / PRESSURE_UNIT)
    force = float(state_force(delta, rate, [p / PRESSURE_UNIT], k, AREA, width, PARAMS))
    assert force == pytest.approx(float(steady_force(delta, rate, k, AREA, width, False, PARAMS)), rel=1e-12)
    # and that is the orifice law's with its relief valve shut (the paper's quadratic law through the area)
    orifice = ISOLATOR_LAWS["orifice"]
    shut = {q.name: q.default for q in orifice.parameters} | {"relief_pressure": 1e20}
    assert force == pytest.approx(float(orifice.force(delta, rate, k, AREA, width, False, shut)), rel=1e-9)


def test_a_landing_tends_to_the_orifice_s_as_the_oil_stiffens() -> None:
    """The paper's landing: the largest isolator force's error falls as 1 / beta (measured 1.05e-3, 1.07e-4,
    1.04e-5 at 1e9, 1e10 and 1e11 Pa) and the landing's peak acceleration closes in on the incompressible one
    (-22 %, -6.5 %, -1.0 %: the oil's compliance softens the touchdown's spike, a first-order effect at
    Merritt's 0.69 GPa)."""
    base = load_problem("paper").replace(solver={"jit": False})
    rigid = simulate(
        base.replace(
            isolator={"damping_law": "orifice", "damping": AREA, "law_parameters": (("relief_pressure", 1e20),)}
        )
    )
    force0, peak0 = np.max(rigid.outputs["isolator_force"]), rigid.metrics.peak_abs_accel_landing
    force_errors, peak_errors = [], []
    for beta in (1e9, 1e10, 1e11):
        problem = base.replace(
            isolator={
                "damping_law": "compressible_orifice",
                "damping": AREA,
                "law_parameters": (("bulk_modulus", beta),),
            }
        )
        result = simulate(problem)
        force_errors.append(abs(np.max(result.outputs["isolator_force"]) / force0 - 1))
        peak_errors.append(abs(result.metrics.peak_abs_accel_landing / peak0 - 1))
    ratios = np.array(force_errors[:-1]) / np.array(force_errors[1:])
    assert np.all((ratios > 7) & (ratios < 14)), ratios  # first order in 1 / beta
    assert peak_errors[0] > peak_errors[1] > peak_errors[2] and peak_errors[2] < 0.015


def test_its_compressed_oil_is_stored_and_its_orifice_dissipates() -> None:
    """beta 1e8 Pa, so that the oil stores enough to matter: the balance closes to 1 % of the losses
    (measured 0.06 %); counted as a loss, the oil's return of energy would make the loss negative (measured
    -7e-5 of its peak) and, left out of the potential, the balance would miss by 1.6 %."""
    problem = load_problem("paper").replace(
        isolator={"damping_law": "compressible_orifice", "damping": AREA, "law_parameters": (("bulk_modulus", 1e8),)},
        solver={"jit": False},
    )
    result = simulate(problem, outputs="all")
    assert all(t is not None for t in result.metrics.landing_times)
    imbalance, dissipated = dissipative_imbalance(result)
    assert imbalance < 0.01 * dissipated
    power = result.outputs["dissipated_power"]
    assert np.min(power) > -1e-6 * np.max(power)


def test_what_it_cannot_do_is_refused_before_any_work() -> None:
    base = load_problem("paper", ["isolator.damping_law=compressible_orifice", f"isolator.damping={AREA}"])
    with pytest.raises(ProblemError, match="isolator.one_way_damper.*no one-way damper"):
        load_problem("paper", ["isolator.damping_law=compressible_orifice", "isolator.one_way_damper=true"])
    with pytest.raises(ProblemError, match="no law's states"):
        simulate_hybrid(base)
    with pytest.raises(ProblemError, match="bulk_modulus"):
        load_problem(
            "paper", ["isolator.damping_law=compressible_orifice", "isolator.law_parameters={bulk_modulus = 1.0}"]
        )


def test_its_sensitivities_match_finite_differences(paper) -> None:
    """The optimiser's forward sensitivities through the law's state: K, the orifice's area and the bulk
    modulus against central differences of tight runs (the tolerances of the built-in laws' check)."""
    from .test_optimize import _fd_check

    problem = paper.replace(
        isolator={"damping_law": "compressible_orifice", "damping": AREA, "law_parameters": (("bulk_modulus", 1e9),)}
    )
    _fd_check(problem, ("K", "C", "law_bulk_modulus"), (1e6, 1e-4, 1e9), ("a_G", "delta", "platform_force"))


def test_the_memory_estimate_counts_the_law_s_and_a_device_s_states() -> None:
    """A run's memory estimate holds every state the model has (the built model's, counted here)."""
    from isolator_opt.physics.model import ModelStructure, build_model
    from isolator_opt.solvers.budget import state_values

    for overrides in (
        [],
        ["isolator.damping_law=compressible_orifice", f"isolator.damping={AREA}"],
        ["isolator.damping_law=compressible_orifice", f"isolator.damping={AREA}", "compensator.kind=passive_active"],
    ):
        problem = load_problem("paper", overrides)
        model = build_model(ModelStructure.from_problem(problem))
        assert state_values(problem) == model.dae["x"].numel() + model.dae["z"].numel(), overrides


def test_an_integrator_with_too_few_tolerances_is_refused() -> None:
    """casadi reads a short ``abstolv`` past its end (a tight run here hung, failed or passed from one process to
    the next): the integrator's builder refuses one that does not give every state and algebraic variable."""
    from isolator_opt.physics.model import ModelStructure, build_model
    from isolator_opt.solvers.casadi_tools import idas_integrator, idas_options, output_grid

    problem = load_problem("paper", ["isolator.damping_law=compressible_orifice", f"isolator.damping={AREA}"])
    structure = ModelStructure.from_problem(problem)
    model = build_model(structure)
    grid = output_grid(1.0, 0.1)
    with pytest.raises(ValueError, match="abstolv has 10 entries, the DAE 12"):
        idas_integrator("short", model.dae, grid, idas_options(1e-6, 1e-8, 1000, False))
    whole = idas_options(1e-6, 1e-8, 1000, False, device_states=structure.device_states)
    idas_integrator("whole", model.dae, grid, whole)
