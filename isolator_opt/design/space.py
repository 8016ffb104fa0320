"""Design variables of the optimiser: which model parameters move, their bounds, and the problem they make.

A design is a vector ``w`` of O(1) numbers, each a model parameter divided by
its scale: the isolator stiffness K and damping C, the payout schedule's
node velocities, the heave feedback gain. :class:`DesignSpace` maps ``w`` to
the model's parameter names (for :mod:`isolator_opt.solvers.sensitivity`) and back to
a :class:`~isolator_opt.config.Problem` (for the verification
re-simulation). Nothing here integrates, prints or plots.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import GRAVITY, Problem
from ..config.sections import SEA_DESIGN_KINDS
from ..errors import ProblemError
from ..physics.laws import ISOLATOR_LAWS
from ..solvers.sensitivity import Directions


@dataclass(frozen=True)
class DesignSpace:
    """The variables of one design problem (one damping law).

    Attributes
    ----------
    law : str
        Damping law of the isolators.
    names : tuple of str
        Model parameter names (``K``, ``C``, ``payout_v0``..., ``payout_gain``).
    labels : tuple of str
        What each variable is, for reports (``stiffness``, ``damping``,
        ``payout_velocity[k]``, ``heave_feedback_gain``).
    units : tuple of str
    scales, lower, upper, initial : ndarray
        SI value = ``w * scale``; bounds and starting point in ``w``.
    payout_times : tuple of float
        Node times of the payout schedule (s); ``()`` when the payout is fixed.
    """

    law: str
    names: tuple[str, ...]
    labels: tuple[str, ...]
    units: tuple[str, ...]
    scales: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    initial: np.ndarray
    payout_times: tuple[float, ...]
    fixed: tuple[tuple[str, float], ...] = ()
    """model parameters the design sets but does not vary (the first payout node when starting from rest), SI"""
    hs_reference: float | None = None
    """m: with the variable ``heave_scale`` (``max_hs``), the Hs at scale 1"""
    compensator_fields: tuple[tuple[str, str], ...] = ()
    """(model parameter, compensator field) of each compensator variable (``optimize.compensator_bounds``)"""
    law_parameters: tuple[tuple[str, float], ...] = ()
    """the base problem's damping-law parameters where some are variables (``optimize.isolator_law_bounds``)"""
    compensator_section: tuple[tuple[str, Any], ...] = ()
    """the base problem's whole ``[compensator]`` section (kind first) where compensator fields are variables:
    a design's JSON carries the device it was sized as, not only the sized numbers"""

    @property
    def directions(self) -> Directions:
        """The sensitivity directions of these variables (without law fields: each is a model parameter)."""
        if self.law_fields:
            raise ValueError("a design with payout fields has no fixed directions: see LandingEvaluator")
        return Directions(self.names, tuple(float(s) for s in self.scales))

    @property
    def law_fields(self) -> tuple[str, ...]:
        """The payout section's fields that are variables (``payout.<field>``), by field name."""
        return tuple(n.removeprefix(LAW_PREFIX) for n in self.names if n.startswith(LAW_PREFIX))

    @property
    def model_variables(self) -> tuple[int, ...]:
        """Positions of the variables that are model parameters themselves (not payout fields)."""
        return tuple(i for i, n in enumerate(self.names) if not n.startswith(LAW_PREFIX))

    @property
    def size(self) -> int:
        """Number of variables."""
        return len(self.names)

    def has(self, name: str) -> bool:
        """Whether model parameter ``name`` is a variable."""
        return name in self.names

    def values(self, w: np.ndarray) -> dict[str, float]:
        """SI values of the variables and of the fixed entries, by model parameter name."""
        out = dict(self.fixed)
        out.update({n: float(v * s) for n, v, s in zip(self.names, w, self.scales, strict=True)})
        return out

    def payout_velocity_terms(self, w: Any) -> list[Any]:
        """The payout node velocities (m/s) in node order: fixed numbers or scaled entries of ``w``."""
        fixed = dict(self.fixed)
        out = []
        for k in range(len(self.payout_times)):
            name = f"payout_v{k}"
            if name in fixed:
                out.append(fixed[name])
            else:
                i = self.names.index(name)
                out.append(w[i] * self.scales[i])
        return out

    def problem(self, base: Problem, w: np.ndarray) -> Problem:
        """``base`` with this design in it (the model of ``prepare(base)``)."""
        values = self.values(w)
        isolator: dict[str, Any] = {"damping_law": self.law}
        if "K" in values:
            isolator["stiffness"] = values["K"]
        if "C" in values:
            isolator["damping"] = values["C"]
        moved_law = _prefixed(values, ISOLATOR_LAW_PREFIX)
        if moved_law:
            isolator["law_parameters"] = tuple({**dict(self.law_parameters), **moved_law}.items())
        changes: dict[str, dict[str, Any]] = {"isolator": isolator}
        if self.payout_times:
            velocities = tuple(values[f"payout_v{k}"] for k in range(len(self.payout_times)))
            changes["payout"] = {"kind": "schedule", "times": self.payout_times, "velocities": velocities}
        if "payout_gain" in values:
            changes.setdefault("payout", {})["heave_feedback_gain"] = values["payout_gain"]
        law = _prefixed(values, LAW_PREFIX)
        if law:
            changes.setdefault("payout", {}).update(law)
        if "heave_scale" in values:
            assert self.hs_reference is not None
            changes["sea"] = {"hs": self.hs_reference * values["heave_scale"]}
        if self.compensator_fields:
            changes["compensator"] = {field: values[name] for name, field in self.compensator_fields}
        return base.replace(**changes)

    def describe(self, w: np.ndarray) -> dict[str, Any]:
        """The design as plain data: SI values with their names and units, and the damping law."""
        values = self.values(w)
        out: dict[str, Any] = {"damping_law": self.law}
        if "K" in values:
            out["stiffness_N_per_m"] = values["K"]
        if "C" in values:
            out["damping"] = values["C"]
            out["damping_unit"] = ISOLATOR_LAWS[self.law].damping_unit
        if self.payout_times:
            out["payout_times_s"] = list(self.payout_times)
            out["payout_velocities_m_per_s"] = [values[f"payout_v{k}"] for k in range(len(self.payout_times))]
        if "payout_gain" in values:
            out["heave_feedback_gain"] = values["payout_gain"]
        law = _prefixed(values, LAW_PREFIX)
        if law:
            out["payout_law"] = law
        if "heave_scale" in values:
            out["hs_m"] = float(self.hs_reference * values["heave_scale"])  # type: ignore[operator]
        moved_law = _prefixed(values, ISOLATOR_LAW_PREFIX)
        if moved_law:
            out["law_parameters"] = {**dict(self.law_parameters), **{k: float(v) for k, v in moved_law.items()}}
        if self.compensator_fields:
            section = dict(self.compensator_section)
            section.update({field: float(values[name]) for name, field in self.compensator_fields})
            out["compensator"] = section
        return out


def _prefixed(values: dict[str, Any], prefix: str) -> dict[str, Any]:
    """The entries of ``values`` whose names start with ``prefix``, by their names without it."""
    return {n.removeprefix(prefix): v for n, v in values.items() if n.startswith(prefix)}


HS_SCALE = 3.0
"""``max_hs``: the design variable of the Hs is ``heave_scale / HS_SCALE`` (see :func:`design_space`)."""

ISOLATOR_LAW_PREFIX = "law_"
"""Variables named ``law_<name>`` are the damping law's extra parameters (``optimize.isolator_law_bounds``):
model parameters themselves."""

LAW_PREFIX = "payout."
"""Variables named ``payout.<field>`` are fields of the payout section (``optimize.law_bounds``)."""


def _check_sea_design(source: str, problem: Problem) -> None:
    """``robust_sea`` and ``max_hs``: a sea with realisations, law fields the payout has, an Hs range around it."""
    o = problem.optimize
    if not hasattr(problem.sea, "seed"):
        raise ProblemError(
            source, "optimize.kind", f"{o.kind!r} needs a sea with realisations; sea.kind = {problem.sea.kind!r}",
            "sea.kind = 'jonswap'",
        )  # fmt: skip
    fields = {f.name: f for f in dataclasses.fields(problem.payout)}
    for name, low, high in o.law_bounds:
        f = fields.get(name)
        numeric = f is not None and f.type in ("float", float) and name != "heave_feedback_gain"
        if not numeric:
            allowed = [n for n, g in fields.items() if g.type in ("float", float) and n != "heave_feedback_gain"]
            raise ProblemError(
                source, "optimize.law_bounds", f"{name!r} is not a number of payout.kind = {problem.payout.kind!r}",
                ", ".join(allowed) + " (the gain: optimize.heave_feedback)",
            )  # fmt: skip
        lo_f, hi_f = f.metadata.get("range") or (None, None)
        if (lo_f is not None and low < lo_f) or (hi_f is not None and high > hi_f):
            raise ProblemError(
                source, "optimize.law_bounds", f"{name} = [{low:g}, {high:g}] leaves payout.{name}'s range",
                f"within [{lo_f}, {hi_f}]",
            )  # fmt: skip
    if not o.design_isolator and not o.law_bounds and not (o.kind == "max_hs" or o.heave_feedback):
        raise ProblemError(
            source, "optimize.design_isolator", "false with no optimize.law_bounds leaves nothing to design",
            "true, or payout fields in optimize.law_bounds",
        )  # fmt: skip
    if o.kind == "max_hs" and not o.hs_min < problem.sea.hs < o.hs_max:  # type: ignore[attr-defined]
        raise ProblemError(
            source, "optimize.hs_min", f"sea.hs = {problem.sea.hs:g} m, the start, is outside [hs_min, hs_max]",  # type: ignore[attr-defined]
            "hs_min < sea.hs < hs_max",
        )  # fmt: skip


def _check_compensator_bounds(source: str, problem: Problem) -> None:
    """``optimize.compensator_bounds``: fields the compensator lets an optimiser move, within their ranges."""
    comp = problem.compensator
    fields = {f.name: f for f in dataclasses.fields(comp)}
    for name, low, high in problem.optimize.compensator_bounds:
        if comp.parameter_of(name) is None:
            allowed = ", ".join(comp.parameter_fields) or f"none: compensator.kind = {comp.kind!r} has no numbers"
            raise ProblemError(
                source, "optimize.compensator_bounds",
                f"{name!r} is not a number of compensator.kind = {comp.kind!r} an optimiser may move", allowed,
            )  # fmt: skip
        lo_f, hi_f = fields[name].metadata.get("range") or (None, None)
        if (lo_f is not None and low < lo_f) or (hi_f is not None and high > hi_f):
            raise ProblemError(
                source, "optimize.compensator_bounds",
                f"{name} = [{low:g}, {high:g}] leaves compensator.{name}'s range", f"within [{lo_f}, {hi_f}]",
            )  # fmt: skip


def _law_values(problem: Problem, law: str) -> dict[str, float]:
    """``law``'s parameters: the problem's where it is the problem's law, else the law's defaults."""
    given = dict(problem.isolator.law_parameters) if problem.isolator.damping_law == law else {}
    return {q.name: float(given.get(q.name, q.default)) for q in ISOLATOR_LAWS[law].parameters}


def _stiffness_cap(problem: Problem, law: str) -> float:
    """N/m: ``optimize.stiffness_max``, or less where the law accepts no stiffer K (at its parameters' least
    values where they are variables too: a cap that holds over their whole box)."""
    o, entry = problem.optimize, ISOLATOR_LAWS[law]
    if entry.stiffness_cap is None:
        return o.stiffness_max
    params = _law_values(problem, law)
    params.update({name: lo for name, lo, _ in o.isolator_law_bounds if name in params})
    cap = entry.stiffness_cap(problem.isolator.stroke, params)
    if cap <= o.stiffness_min:
        raise ProblemError(
            "<problem>", "optimize.stiffness_min",
            f"{o.stiffness_min:g} N/m is above the stiffest K the {law} law accepts here ({cap:.4g} N/m)",
            f"below {cap:.4g} N/m, or law parameters that allow more",
        )  # fmt: skip
    return min(o.stiffness_max, cap)


def _check_law_bounds(source: str, problem: Problem, law: str) -> None:
    """``optimize.isolator_law_bounds``: parameters of ``law``, within their ranges."""
    entry = ISOLATOR_LAWS[law]
    names = [q.name for q in entry.parameters]
    for name, low, high in problem.optimize.isolator_law_bounds:
        if name not in names:
            allowed = ", ".join(names) or f"none: the {law} law has no parameters"
            raise ProblemError(
                source, "optimize.isolator_law_bounds", f"{name!r} is not a parameter of the {law} law", allowed
            )
        bounds = entry.parameter(name).bounds
        if bounds is not None and (low < bounds[0] or high > bounds[1]):
            raise ProblemError(
                source, "optimize.isolator_law_bounds", f"{name} = [{low:g}, {high:g}] leaves the law's range",
                f"within [{bounds[0]:g}, {bounds[1]:g}]",
            )  # fmt: skip


def _check_bounds(source: str, problem: Problem) -> None:
    """The rules between ``[optimize]`` and the other sections (those within it: :meth:`Optimize.validate`)."""
    o = problem.optimize
    _check_compensator_bounds(source, problem)
    if problem.isolator.stroke <= problem.criteria.stroke_margin:
        raise ProblemError(source, "criteria.stroke_margin", "leaves no stroke to use", "< isolator.stroke")
    if o.kind in SEA_DESIGN_KINDS:
        _check_sea_design(source, problem)
    elif o.law_bounds:
        raise ProblemError(
            source, "optimize.law_bounds", f"is used with kind = 'robust_sea' or 'max_hs', not {o.kind!r}", "{}"
        )
    if o.kind != "size_isolator":
        if o.payout_nodes_until < o.payout_node_interval:
            raise ProblemError(
                source, "optimize.payout_nodes_until", "is shorter than one node interval", ">= payout_node_interval"
            )
        if o.landing_horizon >= problem.solver.duration:
            raise ProblemError(
                source, "optimize.landing_horizon", "is not before the end of the run", "< solver.duration"
            )
    if o.scenario_phases > 1 and problem.sea.reference_period is None:
        raise ProblemError(
            source,
            "optimize.scenario_phases",
            f"sea.kind = {problem.sea.kind!r} has no wave phase to spread scenarios over",
            f"1 with sea.kind = {problem.sea.kind!r}",
        )
    if o.rest_window >= problem.solver.duration:
        raise ProblemError(source, "optimize.rest_window", "is not shorter than the run", "< solver.duration")


def payout_node_times(problem: Problem) -> tuple[float, ...]:
    """Node times of the designed payout schedule: 0, h, 2h, ... up to ``payout_nodes_until``."""
    o = problem.optimize
    n = int(math.floor(o.payout_nodes_until / o.payout_node_interval + 1e-9))
    return tuple(k * o.payout_node_interval for k in range(n + 1))


def _payout_velocity_at(problem: Problem, t: float) -> float:
    times, velocities = problem.payout.nodes()
    return float(np.interp(t, times, velocities))


def design_space(problem: Problem, law: str, source: str = "<problem>") -> DesignSpace:
    """The variables and bounds that ``problem.optimize`` asks for, for damping law ``law``.

    Raises
    ------
    ProblemError
        If the bounds are inconsistent (naming the key in ``source``).
    """
    _check_bounds(source, problem)
    o = problem.optimize
    names: list[str] = []
    labels: list[str] = []
    units: list[str] = []
    scales: list[float] = []
    lower: list[float] = []
    upper: list[float] = []
    initial: list[float] = []
    times: tuple[float, ...] = ()
    fixed: list[tuple[str, float]] = []
    hs_reference = None
    if o.kind in ("size_isolator", "codesign") or (o.kind in SEA_DESIGN_KINDS and o.design_isolator):
        c_lo, c_hi = o.damping_range(law)
        # start feasible on the stroke: at least 1.15x the stiffness at which the
        # equipment's weight, shared by the two isolators, uses the allowed stroke
        # statically (the dynamic overshoot of a landing adds a few per cent). From
        # the paper's K 2e6 N/m (0.902 m used of 0.9 m allowed) IPOPT's restoration
        # phase wandered to K 1.4e7 N/m in the co-design (measured)
        allowed = problem.isolator.stroke - problem.criteria.stroke_margin
        k_static = problem.equipment.mass * GRAVITY / 2 / allowed if allowed > 0 else problem.isolator.stiffness
        k_max = _stiffness_cap(problem, law)
        k0 = float(np.clip(max(problem.isolator.stiffness, 1.15 * k_static), o.stiffness_min, k_max))
        c0 = float(np.clip(problem.isolator.damping, c_lo, c_hi))
        for name, label, unit, v0, lo, hi in (
            ("K", "stiffness", "N/m", k0, o.stiffness_min, k_max),
            ("C", "damping", ISOLATOR_LAWS[law].damping_unit, c0, c_lo, c_hi),
        ):
            names.append(name)
            labels.append(label)
            units.append(unit)
            scales.append(v0)
            lower.append(lo / v0)
            upper.append(hi / v0)
            initial.append(1.0)
    if o.kind in ("payout_schedule", "codesign"):
        times = payout_node_times(problem)
        v_scale = max(abs(o.winch_speed_min), abs(o.winch_speed_max))
        for k, t in enumerate(times):
            v0 = float(np.clip(_payout_velocity_at(problem, t), o.winch_speed_min, o.winch_speed_max))
            lo, hi = o.winch_speed_min, o.winch_speed_max
            if k == 0 and o.payout_start_from_rest:
                fixed.append(("payout_v0", 0.0))
                continue
            if k == 1 and o.payout_start_from_rest:
                # reachable from rest within the acceleration limit
                v0 = min(v0, o.winch_accel_max * o.payout_node_interval)
            names.append(f"payout_v{k}")
            labels.append(f"payout_velocity[{k}]")
            units.append("m/s")
            scales.append(v_scale)
            lower.append(lo / v_scale)
            upper.append(hi / v_scale)
            initial.append(v0 / v_scale)
    if o.heave_feedback and o.kind in ("payout_schedule", "codesign", *SEA_DESIGN_KINDS):
        names.append("payout_gain")
        labels.append("heave_feedback_gain")
        units.append("-")
        scales.append(1.0)
        lower.append(o.feedback_gain_min)
        upper.append(o.feedback_gain_max)
        initial.append(float(np.clip(problem.payout.heave_feedback_gain, o.feedback_gain_min, o.feedback_gain_max)))
    if o.kind in SEA_DESIGN_KINDS:
        fields = {f.name: f for f in dataclasses.fields(problem.payout)}
        for name, lo, hi in o.law_bounds:
            v0 = float(np.clip(getattr(problem.payout, name), lo, hi))
            scale = max(abs(v0), 0.5 * (hi - lo))
            names.append(LAW_PREFIX + name)
            labels.append(name)
            units.append(fields[name].metadata.get("unit") or "-")
            scales.append(scale)
            lower.append(lo / scale)
            upper.append(hi / scale)
            initial.append(v0 / scale)
        if o.kind == "max_hs":
            hs_reference = float(problem.sea.hs)  # type: ignore[attr-defined]
            names.append("heave_scale")
            labels.append("hs")
            units.append("m")
            # a unit of w is 3 x the reference Hs, so that the trust radius (0.1) lets a solve move the Hs
            # by 30 %: the limits are nearly linear in it (the crane-tip motion is), and the exchange often
            # adds realisations that need a much lower Hs than the last solve's
            scales.append(HS_SCALE)
            lower.append(o.hs_min / hs_reference / HS_SCALE)
            upper.append(o.hs_max / hs_reference / HS_SCALE)
            initial.append(1.0 / HS_SCALE)
    if o.isolator_law_bounds:
        _check_law_bounds(source, problem, law)
        entry = ISOLATOR_LAWS[law]
        given = _law_values(problem, law)
        for name, lo, hi in o.isolator_law_bounds:
            q = entry.parameter(name)
            v0 = float(np.clip(given[name], lo, hi))
            scale = max(abs(v0), 0.5 * (hi - lo))
            names.append(ISOLATOR_LAW_PREFIX + name)
            labels.append(f"isolator.law_parameters.{name}")
            units.append(q.unit)
            scales.append(scale)
            lower.append(lo / scale)
            upper.append(hi / scale)
            initial.append(v0 / scale)
    comp = problem.compensator
    compensator_fields = []
    comp_fields = {f.name: f for f in dataclasses.fields(comp)}
    for field, lo, hi in o.compensator_bounds:
        name = comp.parameter_of(field)
        assert name is not None  # _check_compensator_bounds
        v0 = float(np.clip(getattr(comp, field), lo, hi))
        scale = max(abs(v0), 0.5 * (hi - lo))
        names.append(name)
        labels.append(f"compensator.{field}")
        units.append(comp_fields[field].metadata.get("unit") or "-")
        scales.append(scale)
        lower.append(lo / scale)
        upper.append(hi / scale)
        initial.append(v0 / scale)
        compensator_fields.append((name, field))
    return DesignSpace(
        law=law,
        names=tuple(names),
        labels=tuple(labels),
        units=tuple(units),
        scales=np.array(scales),
        lower=np.array(lower),
        upper=np.array(upper),
        initial=np.array(initial),
        payout_times=times,
        fixed=tuple(fixed),
        hs_reference=hs_reference,
        compensator_fields=tuple(compensator_fields),
        law_parameters=tuple(_law_values(problem, law).items()) if o.isolator_law_bounds else (),
        compensator_section=(
            (("kind", comp.kind), *((f.name, getattr(comp, f.name)) for f in dataclasses.fields(comp)))
            if compensator_fields
            else ()
        ),
    )


def prepare(problem: Problem, space: DesignSpace) -> Problem:
    """``problem`` in the form the design space moves: its law, and a schedule payout on the design's nodes.

    With the variable Hs (``max_hs``) the sea's peak enhancement is fixed at
    its value for the starting Hs, so that the sea at another Hs is the same
    realisation scaled (DNV's rule would change the spectrum's shape with Hs).
    """
    if space.hs_reference is not None:
        problem = problem.replace(sea={"gamma": float(problem.sea.peak_enhancement)})  # type: ignore[attr-defined]
    return space.problem(problem, space.initial)


def time_shifted(problem: Problem, seconds: float) -> Problem:
    """``problem`` with its crane-tip motion ``seconds`` later: ``z_f(t + seconds)`` (the sea's own time shift)."""
    return dataclasses.replace(problem, sea=problem.sea.time_shifted(seconds))


def scenario_shifts(problem: Problem, count: int) -> list[float]:
    """``count`` time shifts (s) evenly spaced over one reference period of the sea, from 0.

    The reference period is the sea's (the first component's, for harmonics):
    the scenarios are ``count`` wave phases of it. A sea without one (calm)
    has the single shift 0.
    """
    period = problem.sea.reference_period
    if period is None:
        return [0.0]
    return [period * j / count for j in range(count)]


def with_smoothing(problem: Problem, factor: float) -> Problem:
    """``problem`` with its smoothing scaled by ``factor`` (1: unchanged), see :meth:`Smoothing.scaled`."""
    if factor == 1.0:
        return problem
    smoothed = dataclasses.replace(problem, smoothing=problem.smoothing.scaled(factor))
    width = getattr(problem.payout, "trigger_width", 0.0)
    if width > 0:  # a smoothed trigger (designs for the sea) is continued with the contacts
        smoothed = dataclasses.replace(
            smoothed, payout=dataclasses.replace(problem.payout, trigger_width=width * factor)
        )
    return smoothed
