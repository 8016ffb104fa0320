"""The energy balance of a whole landing with its losses: what gravity, the crane tip and the winch put in is
what the bodies store plus what the dampers, the rope, the stops, the platform contact, orifices and seal
friction dissipate (``dissipated_power``), to 1 % of the energy dissipated.

Every quantity comes from the model's own outputs, but each from another expression: the energies from the
states, the supply from the rope force and the crane tip, each loss from its force law's rate-dependent
part. A loss left out, a sign wrong or a potential that is not its force's integral breaks the balance by
the whole of that term (checked: without the losses it misses by far more than 1 %). The tolerance is the
trapezoidal quadrature of the contact's loss, a spike of milliseconds, on the refinement windows' 0.05 ms
grid: measured 0.04-0.3 % on these cases.
"""

from __future__ import annotations

import numpy as np
import pytest

from isolator_opt import load_problem, simulate

from .energy_balance import dissipative_imbalance, energy_imbalance

NO_JIT = {"jit": False}
CASES = {
    "paper (quadratic)": {},
    "linear": {"isolator": {"damping_law": "linear", "damping": 3.4e5, "stiffness": 2.46e6}},
    "orifice with relief": {
        "isolator": {
            "damping_law": "orifice",
            "damping": 4.8e-4,
            "law_parameters": (("relief_pressure", 6e6),),
        }
    },
    "hydropneumatic": {"isolator": {"damping_law": "hydropneumatic", "damping": 3e5}},
    "constant force": {
        "isolator": {"damping_law": "constant_force", "damping": 1.2e6, "stiffness": 1.8e6},
    },
    # a law with a state: the compressed oil's energy is potential, the orifice's flow times pressure the loss
    "compressible orifice": {"isolator": {"damping_law": "compressible_orifice", "damping": 4.8e-4}},
    "passive compensator": {"compensator": {"kind": "passive"}},
    "active compensator": {"compensator": {"kind": "active"}},
    "passive and active together": {"compensator": {"kind": "passive_active"}},
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_landing_balances_its_energy_with_its_losses(case: str) -> None:
    sections = CASES[case]
    problem = load_problem("paper").replace(**sections, solver=NO_JIT)
    result = simulate(problem, outputs="all")
    assert all(t is not None for t in result.metrics.landing_times), (
        "both plungers must land for the balance to say much"
    )
    imbalance, dissipated = dissipative_imbalance(result)
    o = result.outputs
    assert np.min(o["dissipated_power"]) > -1e-3 * np.max(o["dissipated_power"])  # losses are losses
    assert imbalance < 0.01 * dissipated
    # without the losses the balance misses by their whole: the test can fail
    assert energy_imbalance(result)[0] > 0.5 * dissipated
