"""What an isolator law is, and the registry the model, the problem files and the optimiser read.

A law maps the compression ``delta`` (m, >= 0, zero fully extended), its rate
(m/s, positive closing), the stiffness ``K`` (N/m), the damping coefficient
``C`` (in the law's own unit), the damper velocity smoothing width (m/s) and
the law's extra parameters to the isolator force (N, compressive positive:
pushes the body up and the plunger down). The smooth DAE calls it with the
problem's smoothing width, the hybrid method with width 0 (exact ``|v|``).

A law may carry differential states of its own, one set per isolator (a
chamber's pressure, a valve spool): it then names them (:class:`LawState`),
gives their rates and its force as functions of them, and the model appends
them to the landing's states after a compensator's (isolator B's first).

A new law is a file with one :class:`IsolatorLaw` passed to
:func:`register_law`; then ``isolator.damping_law = "<name>"`` selects it,
``isolator.law_parameters`` sets its extra parameters (each becomes an entry
of the model's parameter vector, so sweeps and the optimiser can vary it
without rebuilding the model), and the optimiser takes its damping unit and
its default bounds on ``C`` from it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

LawForce = Callable[[Any, Any, Any, Any, Any, bool, Mapping[str, Any]], Any]
"""``(delta, rate, stiffness, damping, velocity_width, one_way, parameters) -> force``."""

LawSpring = Callable[[Any, Any, Mapping[str, Any]], Any]
"""``(delta, stiffness, parameters) -> value``: the law's spring force (N) or its stored energy (J)."""

LawStateFunction = Callable[[Any, Any, Sequence[Any], Any, Any, Any, Mapping[str, Any]], Any]
"""``(delta, rate, states, stiffness, damping, velocity_width, parameters) -> value``: a law with states'
force (N), or the list of its states' rates (in the states' scaled units per second)."""

LawStateEnergy = Callable[[Sequence[Any], Mapping[str, Any]], Any]
"""``(states, parameters) -> J``: the energy stored in a law's states (a compressed oil column's)."""

LawCheck = Callable[[float, float, Mapping[str, float]], "str | None"]
"""``(stiffness, stroke, parameters) -> None`` when the numbers make a law, else what is wrong (one line)."""

LawStiffnessCap = Callable[[float, Mapping[str, float]], float]
"""``(stroke, parameters) -> the largest K (N/m)`` that :data:`LawCheck` accepts with these parameters."""


@dataclass(frozen=True)
class LawParameter:
    """An extra parameter of an isolator law (set in ``isolator.law_parameters``).

    Attributes
    ----------
    name : str
        Key in ``isolator.law_parameters``; the model parameter is ``law_<name>``.
    unit : str
        SI unit.
    doc : str
        One line: what it is.
    default : float
        Value when the problem does not set it.
    check : str
        ``"positive"``, ``"nonnegative"`` or ``"finite"`` (see :func:`isolator_opt.fields.check_value`).
    bounds : tuple of float, optional
        ``(low, high)``, inclusive: the physical range a problem file may set (None: ``check`` alone).
    """

    name: str
    unit: str
    doc: str
    default: float
    check: str = "positive"
    bounds: tuple[float, float] | None = None


@dataclass(frozen=True)
class LawState:
    """A differential state a law carries in each isolator.

    Attributes
    ----------
    name : str
        Its name (the model's states are ``law_<name>_B`` and ``law_<name>_C``).
    unit : str
        The unit of the scaled state the DAE integrates (``"MPa"``: the state is the pressure over 1e6 Pa).
    doc : str
        One line: what it is.
    scale : float
        SI value of one unit of the state (1e6 for MPa), the factor the law's own equations apply: the
        state's absolute tolerance is the problem's ``abstol`` in this unit, so choose a unit in which 1e-8
        is negligible. Every state is 0 at rest (rate 0, the plunger hanging on its extension stop).
    """

    name: str
    unit: str
    doc: str
    scale: float = 1.0


@dataclass(frozen=True)
class IsolatorLaw:
    """One isolator force law: its name, its damping coefficient's unit and bounds, its force.

    Attributes
    ----------
    name : str
        The name in problem files (``isolator.damping_law``).
    damping_unit : str
        Unit of the damping coefficient ``C`` (e.g. ``"N s/m"``).
    damping_bounds : tuple of float
        Default optimiser bounds on ``C`` (low, high), in ``damping_unit``.
    force : callable
        :data:`LawForce`.
    doc : str
        One line for help texts.
    parameters : tuple of LawParameter
        Extra parameters, in the order of the model's parameter vector.
    damping_check : str
        The check ``isolator.damping`` must pass with this law (``"positive"`` where 0 is no law at all,
        such as an orifice of no area).
    spring, energy : callable, optional
        :data:`LawSpring`: the force at rest (rate 0) and its potential, ``d energy / d delta = spring``.
        None: the linear spring ``K delta`` and ``K delta^2 / 2``. The model takes the plungers' rest on
        their extension stops and the landing's energy from them, and the damper's dissipated power as
        ``(force - spring) rate``: a law's rate-dependent part must dissipate.
    check : callable, optional
        :data:`LawCheck`, run when a problem is read, after each parameter's own range.
    stiffness_cap : callable, optional
        :data:`LawStiffnessCap`: the optimiser's upper bound on K is kept at or below it (a design it may
        reach must pass :attr:`check`).
    hybrid : bool
        Whether the hybrid (event-driven) method can run it: it holds a plunger fully extended until its
        contact, which needs the law's force to vanish there (a preloaded spring does not), and it has no
        law's states.
    states : tuple of LawState
        The law's own differential states in each isolator (none: the force is :attr:`force`'s).
    state_force, state_rates : callable, optional
        :data:`LawStateFunction`, needed with :attr:`states`: the force the model uses (``force`` is then
        the law's limit where its states follow at once, for plots and tables), and the states' rates.
    state_energy : callable, optional
        :data:`LawStateEnergy`: the energy the states store (None: none). The damper's dissipated power
        is then ``(force - spring) rate`` less this energy's rate.
    one_way : bool
        Whether ``isolator.one_way_damper`` means something for this law (a problem asking for it with a
        law that has none is refused).
    """

    name: str
    damping_unit: str
    damping_bounds: tuple[float, float]
    force: LawForce
    doc: str
    parameters: tuple[LawParameter, ...] = ()
    damping_check: str = "nonnegative"
    spring: LawSpring | None = None
    energy: LawSpring | None = None
    check: LawCheck | None = None
    stiffness_cap: LawStiffnessCap | None = None
    hybrid: bool = True
    states: tuple[LawState, ...] = ()
    state_force: LawStateFunction | None = None
    state_rates: LawStateFunction | None = None
    state_energy: LawStateEnergy | None = None
    one_way: bool = True

    def spring_force(self, delta: Any, stiffness: Any, parameters: Mapping[str, Any]) -> Any:
        """N: the force at rate 0 (the linear ``K delta`` unless the law has a spring of its own)."""
        return stiffness * delta if self.spring is None else self.spring(delta, stiffness, parameters)

    def stored_energy(self, delta: Any, stiffness: Any, parameters: Mapping[str, Any]) -> Any:
        """J: the spring's potential from ``delta = 0`` (``K delta^2 / 2`` unless the law has one of its own)."""
        return 0.5 * stiffness * delta**2 if self.energy is None else self.energy(delta, stiffness, parameters)

    def parameter(self, name: str) -> LawParameter:
        """The extra parameter ``name`` (KeyError if the law has none of that name)."""
        for parameter in self.parameters:
            if parameter.name == name:
                return parameter
        raise KeyError(name)


ISOLATOR_LAWS: dict[str, IsolatorLaw] = {}
"""Isolator laws by name (``isolator.damping_law``)."""


def register_law(law: IsolatorLaw) -> IsolatorLaw:
    """Add ``law`` to :data:`ISOLATOR_LAWS` under its name (replacing one of the same name); returns it.

    Models are cached by law name: register a law before the first model of
    its name is built, and do not re-register a name with other equations in
    the same process.
    """
    if not law.name.isidentifier():
        raise ValueError(f"a law name must be an identifier, got {law.name!r}")
    low, high = law.damping_bounds
    if not 0 < low <= high:
        raise ValueError(f"law {law.name!r}: damping bounds must be 0 < low <= high, got {law.damping_bounds}")
    if (law.spring is None) != (law.energy is None):
        raise ValueError(f"law {law.name!r}: a spring of its own needs its energy too (and the other way round)")
    if law.states and (law.state_force is None or law.state_rates is None or law.hybrid):
        raise ValueError(f"law {law.name!r}: a law with states needs state_force and state_rates, and hybrid False")
    if not law.states and (law.state_force or law.state_rates or law.state_energy):
        raise ValueError(f"law {law.name!r}: state_force, state_rates and state_energy need states")
    ISOLATOR_LAWS[law.name] = law
    return law


def law_names() -> tuple[str, ...]:
    """The registered law names, in registration order."""
    return tuple(ISOLATOR_LAWS)
