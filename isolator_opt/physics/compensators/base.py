"""What a heave compensator is: a device with its own states between the winch, the rope and the hook.

A compensator comes in two parts, as the inputs do (:mod:`isolator_opt.physics.inputs.base`):

- its **section**, ``[compensator] kind = "..."``: the numbers of the problem
  file, with units and checks (:func:`isolator_opt.fields.spec`);
- its **structure**, a frozen, hashable object that fixes the equations: how
  many differential states it adds to the landing DAE, the names of its
  entries of the parameter vector, and the expressions it contributes.

The model asks the structure, never the kind, for four things:

- the **rope end** (:meth:`CompensatorStructure.rope_end`): the point the
  rope's lower end moves with (the hook point A itself, or a hook block above
  an in-line cylinder);
- the **payout offset** (:meth:`~CompensatorStructure.payout_offset`): rope
  the device itself pays out or hauls in (an active drive), on top of the
  winch's schedule;
- the **force on the body** at A (:meth:`~CompensatorStructure.hook_force`):
  the rope force, or the force the cylinder carries;
- the **rates** of its states (:meth:`~CompensatorStructure.rates`) and,
  for the energy checks, its potential and kinetic energy.

A device's states follow the model's eight (``x[8:8 + n]``, before a law's own), in the order of
:attr:`~CompensatorStructure.state_names`; they start at rest, in static
equilibrium with the hanging load (:meth:`~CompensatorStructure.initial`).
A new device is one file: a section class registered with
:func:`register_compensator_kind` and its structure.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, TypeVar

from ...fields import Section
from ..inputs.base import Fail
from ..inputs.registry import register_kind


@dataclass(frozen=True)
class HookContext:
    """What a device's equations may read, as CasADi expressions (SI, z positive down).

    Attributes
    ----------
    t : time (s)
    P : the model's physical parameters by name
    z1, dz1 : the hook point A's displacement (m) and rate (m/s)
    rope_force : the rope tension (N; zero before the rope end is known: :meth:`CompensatorStructure.payout_offset`)
    heave, heave_rate : the crane tip's motion ``z_f - z_f(0)`` (m) and its rate (m/s), the true motion
    scheduled_velocity : the winch's own release velocity (m/s, paying out positive), schedule and feedback
    lowest_gap : a smooth minimum of the two plunger gaps (m)
    rest : what :meth:`CompensatorStructure.initial` returned as the device's rest (None in the initial state)
    linearising : the equations are linearised about rest for the steady start (a law with a corner at rest,
        a smoothed Coulomb friction, leaves it out there: its slope at rest is not what it does in motion)
    """

    t: Any
    P: dict[str, Any]
    z1: Any
    dz1: Any
    rope_force: Any
    heave: Any
    heave_rate: Any
    scheduled_velocity: Any
    lowest_gap: Any
    rest: Any = None
    linearising: bool = False


class CompensatorStructure(Protocol):
    """The equations of a compensator (frozen and hashable: part of the model structure)."""

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the device's differential states, after the model's eight."""
        ...

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the device's entries of the model's parameter vector."""
        ...

    @property
    def integrator_states(self) -> tuple[int, ...]:
        """Positions (within the device's states) of pure integrators: no static response, held by a steady start."""
        ...

    def stroke(self, c: Any, xd: Any, ctx: HookContext) -> tuple[Any, Any]:
        """The device's own travel (m) and its rate (m/s), the output ``compensator_stroke`` (0: none)."""
        ...

    def initial(self, c: Any, P: dict[str, Any], hanging_force: Any, ctx: HookContext) -> tuple[list[Any], Any, Any]:
        """``(states at t = 0, rope tension at t = 0, rest)``: at rest, carrying ``hanging_force`` (N) at A.

        ``ctx`` is the context at t = 0 with the body at rest; ``rest`` is an
        expression of the parameters that the device's other equations read
        as ``ctx.rest`` (a rest stroke), or None.
        """
        ...

    def rope_end(self, c: Any, xd: Any, ctx: HookContext) -> tuple[Any, Any]:
        """The rope's lower end: displacement (m) and rate (m/s) from its place at t = 0."""
        ...

    def payout_offset(self, c: Any, xd: Any) -> tuple[Any, Any]:
        """Rope the device pays out (m) and its rate (m/s), added to the winch's payout."""
        ...

    def hook_force(self, c: Any, xd: Any, ctx: HookContext) -> Any:
        """The force (N, tension positive: pulls A up) that holds the body at A."""
        ...

    def rates(self, c: Any, xd: Any, ctx: HookContext) -> list[Any]:
        """``d(xd)/dt`` (the device's states' equations, explicit)."""
        ...

    def potential(self, c: Any, xd: Any, ctx: HookContext) -> Any:
        """J: the potential energy of the device's conservative forces and of its moving masses' weight."""
        ...

    def kinetic(self, c: Any, xd: Any) -> Any:
        """J: the kinetic energy of the device's moving masses."""
        ...

    def dissipation(self, c: Any, xd: Any, ctx: HookContext) -> Any:
        """W: the power the device's friction, orifices and damped stops turn into heat (>= 0)."""
        ...


@dataclass(frozen=True)
class NoCompensation:
    """The rope hangs from A directly, the winch pays out its schedule: no states, no parameters."""

    state_names: tuple[str, ...] = ()
    parameter_names: tuple[str, ...] = ()
    integrator_states: tuple[int, ...] = ()

    def stroke(self, c: Any, xd: Any, ctx: HookContext) -> tuple[Any, Any]:
        return 0, 0

    def initial(self, c: Any, P: dict[str, Any], hanging_force: Any, ctx: HookContext) -> tuple[list[Any], Any, Any]:
        return [], hanging_force, None

    def rope_end(self, c: Any, xd: Any, ctx: HookContext) -> tuple[Any, Any]:
        return ctx.z1, ctx.dz1

    def payout_offset(self, c: Any, xd: Any) -> tuple[Any, Any]:
        return 0, 0

    def hook_force(self, c: Any, xd: Any, ctx: HookContext) -> Any:
        return ctx.rope_force

    def rates(self, c: Any, xd: Any, ctx: HookContext) -> list[Any]:
        return []

    def potential(self, c: Any, xd: Any, ctx: HookContext) -> Any:
        return 0

    def kinetic(self, c: Any, xd: Any) -> Any:
        return 0

    def dissipation(self, c: Any, xd: Any, ctx: HookContext) -> Any:
        return 0


class CompensatorInput(Section):
    """Base of the ``[compensator]`` sections, one subclass per kind.

    A subclass is a frozen dataclass with a class attribute ``kind`` and
    implements :meth:`structure` and :meth:`parameter_values`.
    """

    section: ClassVar[str] = "compensator"
    kind: ClassVar[str]
    parameter_fields: ClassVar[tuple[str, ...]] = ()
    """The section's fields whose values lead :meth:`parameter_values`, in that order: the fields an optimiser
    may move (``optimize.compensator_bounds``), each the model parameter of the same position in
    :attr:`CompensatorStructure.parameter_names`."""

    def structure(self) -> CompensatorStructure:
        """The equations this section's numbers go into."""
        raise NotImplementedError

    def parameter_values(self) -> tuple[float, ...]:
        """The values of :attr:`CompensatorStructure.parameter_names`, in that order."""
        raise NotImplementedError

    def describe(self) -> str:
        """One line for summaries."""
        return f"compensator: {self.kind}"

    def parameter_of(self, field: str) -> str | None:
        """The model parameter that ``field`` sets (None: not one an optimiser may move)."""
        if field not in self.parameter_fields:
            return None
        return self.structure().parameter_names[self.parameter_fields.index(field)]

    def validate(self, fail: Fail) -> None:
        """Rules between fields (each field's own range is checked by its spec); ``fail`` to reject."""

    def validate_problem(self, problem: Any, fail: Fail) -> None:
        """Rules against the rest of ``problem``; ``fail`` names this section's key."""


COMPENSATOR_KINDS: dict[str, type[CompensatorInput]] = {}
"""``[compensator]`` section classes by ``kind``."""

T = TypeVar("T")


def register_compensator_kind(cls: type[T]) -> type[T]:
    """Class decorator: make ``cls`` the ``[compensator]`` section of ``kind = cls.kind``."""
    return register_kind(COMPENSATOR_KINDS, "compensator", cls, ("structure", "parameter_values"))


@register_compensator_kind
@dataclass(frozen=True)
class NoCompensator(CompensatorInput):
    """No compensator: the rope hangs from the hook point A, the winch pays out its schedule."""

    kind: ClassVar[str] = "none"

    def structure(self) -> CompensatorStructure:
        """:class:`NoCompensation`."""
        return NoCompensation()

    def parameter_values(self) -> tuple[float, ...]:
        """None."""
        return ()

    def describe(self) -> str:
        """``no compensator``."""
        return "no compensator"
