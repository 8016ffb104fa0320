"""Typed, validated parameters of a landing problem (SI units throughout).

Each section of a problem file maps one to one onto a frozen dataclass below;
each field carries its unit, a one-line meaning and the check its value must
pass in ``field(metadata=...)``, so that the problem-file loader
(:mod:`isolator_opt.problem`) can reject unknown keys, wrong types and
non-physical values with a message that names the key and what is allowed.

Sign convention (the paper's): ``z`` is vertical and positive downward, a
negative acceleration is an upward (decelerating) acceleration.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

GRAVITY = 9.80665
"""Standard gravity, m/s2."""

M_PER_MIN = 1.0 / 60.0
"""One metre per minute in m/s."""

DAMPING_LAWS = ("linear", "quadratic")
"""Isolator damping laws the model knows (see :mod:`isolator_opt.isolator_laws`)."""

MODEL_VARIANTS = ("derived", "paper")
SEA_KINDS = ("sinusoid", "harmonics", "calm")
PAYOUT_KINDS = ("constant", "schedule")
OPTIMIZE_KINDS = ("size_isolator", "payout_schedule", "codesign")


def spec(unit: str, doc: str, check: str | tuple[str, ...] | None = None, default: Any = dataclasses.MISSING, **kw):
    """Dataclass field with its unit, meaning and value check in the metadata.

    ``check`` is one of ``"positive"``, ``"nonnegative"``, ``"integer>=1"``,
    ``"finite"``, ``"positive list"``, ``"nonnegative list"``, ``"finite list"``,
    ``"increasing list"``, or a tuple of allowed strings.
    """
    meta = {"unit": unit, "doc": doc, "check": check}
    if default is dataclasses.MISSING and "default_factory" not in kw:
        return field(metadata=meta, **kw)
    if "default_factory" in kw:
        return field(metadata=meta, **kw)
    return field(default=default, metadata=meta, **kw)


@dataclass(frozen=True)
class Equipment:
    """The lifted equipment: a rigid body hanging from suspension point A."""

    mass: float = spec("kg", "equipment mass m1", "positive", 360e3)
    inertia_about_cg: float = spec("kg m2", "moment of inertia I_G about the centre of mass G", "positive", 7.32e6)
    cg_below_hook: float = spec("m", "R: distance from A down to G", "positive", 25.0)
    width: float = spec("m", "L: horizontal distance between the isolators at B and C", "positive", 12.0)
    isolator_depth: float = spec("m", "H: body-frame depth of B and C below A", "positive", 30.0)
    initial_tilt: float = spec("rad", "theta0: initial rotation about A (positive lowers B)", "finite", 0.011)


@dataclass(frozen=True)
class Isolator:
    """The two identical hydraulic isolators at B and C, each with a plunger."""

    stiffness: float = spec("N/m", "K: spring stiffness of one isolator", "nonnegative", 2e6)
    damping: float = spec(
        "N s/m (linear) or N s2/m2 (quadratic)", "C: damping coefficient of one isolator", "nonnegative", 5e6
    )
    damping_law: str = spec("-", "damping law of the hydraulic damper", DAMPING_LAWS, "quadratic")
    one_way_damper: bool = spec("-", "damper acts in compression only (default: two-way)", None, False)
    stroke: float = spec("m", "S: usable stroke of the isolator", "positive", 1.0)
    plunger_mass_b: float = spec("kg", "m2: mass of the plunger at B", "positive", 10e3)
    plunger_mass_c: float = spec("kg", "m3: mass of the plunger at C", "positive", 10e3)
    endstop_stiffness: float = spec("N/m", "stiffness of the stroke-end bumper", "positive", 1e8)
    endstop_damping: float = spec("N s/m", "damping of the stroke-end bumper", "nonnegative", 2e6)
    extension_stop_stiffness: float = spec(
        "N/m", "stiffness of the extension-stop bumper that carries the hanging plunger", "positive", 1e8
    )
    extension_stop_damping: float = spec("N s/m", "damping of the extension-stop bumper", "nonnegative", 2e6)


@dataclass(frozen=True)
class Rope:
    """Hoisting rope: tension only, stiffness n E A / l(t)."""

    initial_length: float = spec("m", "l_R0: rope length at t = 0", "positive", 20.0)
    metallic_area: float = spec("m2", "A_r: metallic area of one fall", "positive", 1.77e-4)
    youngs_modulus: float = spec("Pa", "E_r: effective modulus on the metallic area", "positive", 100e9)
    falls: int = spec("-", "n_r: number of falls (parts of line)", "integer>=1", 12)
    damping: float = spec("N s/m", "C_r: rope damping", "nonnegative", 8.0e4)
    length_dependent_stiffness: bool = spec(
        "-", "stiffness follows the paid-out length l(t) (false: constant at l_R0)", None, True
    )


@dataclass(frozen=True)
class Platform:
    """The fixed installation platform."""

    initial_clearance: float = spec("m", "H0: gap under the lowest plunger at t = 0", "positive", 1.0)


@dataclass(frozen=True)
class Sea:
    """Vertical crane-tip motion z_f(t) (positive down).

    ``sinusoid``: ``amplitude * sin(2 pi frequency t + phase)`` (the paper's Eq. 1);
    ``harmonics``: the sum of such components (lists of equal length);
    ``calm``: no motion.
    """

    kind: str = spec("-", "crane-tip motion model", SEA_KINDS, "sinusoid")
    amplitude: float = spec("m", "heave amplitude A (sinusoid)", "nonnegative", 0.3)
    frequency: float = spec("Hz", "heave frequency f (sinusoid)", "positive", 0.1)
    phase: float = spec("rad", "heave phase phi (sinusoid)", "finite", 0.0)
    amplitudes: tuple[float, ...] = spec("m", "component amplitudes (harmonics)", "nonnegative list", ())
    frequencies: tuple[float, ...] = spec("Hz", "component frequencies (harmonics)", "positive list", ())
    phases: tuple[float, ...] = spec("rad", "component phases (harmonics)", "finite list", ())

    def components(self) -> tuple[tuple[float, float, float], ...]:
        """The motion as (amplitude m, frequency Hz, phase rad) components."""
        if self.kind == "calm":
            return ()
        if self.kind == "sinusoid":
            return ((self.amplitude, self.frequency, self.phase),)
        return tuple(zip(self.amplitudes, self.frequencies, self.phases, strict=True))


@dataclass(frozen=True)
class Payout:
    """Winch payout s(t), whose rate is the release velocity v(t) (m/s).

    ``constant``: ``v = release_velocity`` from t = 0 (the paper), optionally
    reached by a linear ramp over ``ramp_time``;
    ``schedule``: v piecewise linear through ``(times[k], velocities[k])``,
    held constant after the last node. With either kind,
    ``heave_feedback_gain * dz_f/dt`` is added to v (a winch that reacts to
    the measured crane-tip motion).
    """

    kind: str = spec("-", "payout model", PAYOUT_KINDS, "constant")
    release_velocity: float = spec("m/s", "constant release velocity v0", "nonnegative", 4.0 * M_PER_MIN)
    ramp_time: float = spec("s", "duration of the linear start ramp (0: abrupt, as the paper)", "nonnegative", 0.0)
    times: tuple[float, ...] = spec("s", "schedule node times, from 0, increasing", "increasing list", ())
    velocities: tuple[float, ...] = spec("m/s", "schedule node release velocities", "nonnegative list", ())
    heave_feedback_gain: float = spec(
        "-", "k in v = v_sched + k dz_f/dt: feedback of the measured crane-tip heave rate (0: open loop)", "finite", 0.0
    )

    def nodes(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The payout as piecewise-linear velocity nodes (times s, velocities m/s)."""
        if self.kind == "schedule":
            return tuple(self.times), tuple(self.velocities)
        if self.ramp_time > 0.0:
            return (0.0, self.ramp_time), (0.0, self.release_velocity)
        return (0.0,), (self.release_velocity,)


@dataclass(frozen=True)
class Smoothing:
    """Smoothing of the platform contact, the bumpers and the rope slack (all -> 0 in the hard limit).

    The platform contact is a smoothed Fischer-Burmeister complementarity
    ``gap * force = platform_gap * plunger_weight`` on the rate-augmented gap
    ``gap + contact_rate_time * d(gap)/dt``. The rate term makes a touchdown
    inelastic; it must dominate the barrier, which is why :meth:`scaled`
    shrinks the gap as the square of the factor (shrinking gap and rate time
    together keeps the restitution of a touchdown constant instead of sending
    it to 0). The rope, the stroke-end and the extension-stop bumpers are
    smoothed one-sided spring-dampers.
    """

    platform_gap: float = spec("m", "platform contact smoothing gap at the plunger weight", "positive", 5e-7)
    contact_rate_time: float = spec(
        "s", "rate term tau of the platform gaps (dissipative, inelastic touchdowns)", "nonnegative", 6e-5
    )
    rope_slack: float = spec("m", "elongation width of the rope slack smoothing", "positive", 2.5e-5)
    endstop_penetration: float = spec(
        "m", "penetration width of the stroke-end and extension-stop smoothing", "positive", 2.5e-5
    )
    damper_velocity: float = spec("m/s", "velocity width of |v| in quadratic damping", "positive", 2.5e-4)

    def scaled(self, factor: float) -> Smoothing:
        """The smoothing one step along the path to the hard limit (``factor`` < 1).

        The platform gap times ``factor**2``, every other width and the rate
        time times ``factor``.
        """
        return Smoothing(
            platform_gap=self.platform_gap * factor**2,
            contact_rate_time=self.contact_rate_time * factor,
            rope_slack=self.rope_slack * factor,
            endstop_penetration=self.endstop_penetration * factor,
            damper_velocity=self.damper_velocity * factor,
        )


@dataclass(frozen=True)
class Solver:
    """Integrator settings and the simulated time span."""

    duration: float = spec("s", "simulated time from the start of payout", "positive", 60.0)
    output_interval: float = spec("s", "spacing of the output grid (time series, plots)", "positive", 5e-3)
    refine_interval: float = spec(
        "s",
        "output spacing inside the refinement windows around touchdowns and peaks (0: no refinement)",
        "nonnegative",
        5e-5,
    )
    refine_window: float = spec("s", "length of each refinement window (at least 2 output intervals)", "positive", 0.01)
    refine_extremes: int = spec(
        "-", "refine around this many of the most negative and of the most positive accelerations", "integer>=1", 2
    )
    refine_contacts: bool = spec(
        "-", "refine after every contact closing too (false: only around the extreme accelerations)", None, True
    )
    reltol: float = spec("-", "IDAS relative tolerance", "positive", 1e-6)
    abstol: float = spec("-", "IDAS absolute tolerance (states in m, m/s; forces scaled to O(1))", "positive", 1e-8)
    max_num_steps: int = spec("-", "IDAS step limit per output interval", "integer>=1", 100000)
    retry_tighter: bool = spec(
        "-",
        "after an IDAS failure, resume just before it 10x (then 100x) tighter for 1 s; if that fails,"
        " re-run all at 10x, then 100x tighter (recorded in the result)",
        None,
        True,
    )
    jit: bool = spec("-", "compile the DAE to C before integrating (needs a C compiler)", None, False)


@dataclass(frozen=True)
class Optimize:
    """What ``isolator-opt optimize`` designs, within which limits (ignored by ``simulate``).

    ``size_isolator`` chooses K and C for each law of ``damping_laws`` and
    minimises the peak |a_G| from the first touchdown on; ``payout_schedule``
    chooses the release velocity at nodes every ``payout_node_interval`` up
    to ``payout_nodes_until`` (and the heave feedback gain when
    ``heave_feedback``) and minimises the peak |a_G| over the whole run;
    ``codesign`` chooses both. Every design keeps |a_G| <= ``accel_limit``
    over the whole run, the stroke within ``stroke - stroke_margin``, both
    plungers on the platform from ``landing_horizon`` on, and the equipment
    at rest (corner speeds <= ``rest_speed``, rope slack) over the last
    ``rest_window`` of the run.
    """

    kind: str = spec("-", "what to design", OPTIMIZE_KINDS, "size_isolator")
    damping_laws: tuple[str, ...] = spec(
        "-", "damping laws to design for (each solved, the best reported)", DAMPING_LAWS, ("linear", "quadratic")
    )
    stiffness_min: float = spec("N/m", "lower bound on the isolator stiffness K", "positive", 2e5)
    stiffness_max: float = spec("N/m", "upper bound on the isolator stiffness K", "positive", 2e7)
    damping_linear_min: float = spec("N s/m", "lower bound on C for the linear law", "positive", 1e4)
    damping_linear_max: float = spec("N s/m", "upper bound on C for the linear law", "positive", 2e7)
    damping_quadratic_min: float = spec("N s2/m2", "lower bound on C for the quadratic law", "positive", 1e4)
    damping_quadratic_max: float = spec("N s2/m2", "upper bound on C for the quadratic law", "positive", 5e7)
    stroke_margin: float = spec("m", "stroke to keep unused: compression <= stroke - margin", "nonnegative", 0.1)
    accel_limit: float = spec("m/s2", "limit on |a_G| over the whole run (0.5 g)", "positive", 0.5 * GRAVITY)
    rest_speed: float = spec(
        "m/s", "largest corner speed over the last rest_window of the run that counts as at rest", "positive", 0.01
    )
    rest_window: float = spec(
        "s",
        "the end of the run over which the equipment must be at rest (longer than its slowest rocking period)",
        "positive",
        10.0,
    )
    landing_horizon: float = spec(
        "s", "both plungers on the platform from this time to the end of the run", "positive", 40.0
    )
    payout_node_interval: float = spec("s", "spacing of the payout schedule's velocity nodes", "positive", 4.0)
    payout_nodes_until: float = spec("s", "last payout node (the velocity is held after it)", "positive", 24.0)
    payout_start_from_rest: bool = spec("-", "the winch starts from 0 m/s (false: the first node is free)", None, True)
    heave_feedback: bool = spec("-", "also design the gain k of v = v_sched + k dz_f/dt", None, False)
    feedback_gain_min: float = spec("-", "lower bound on the heave feedback gain", "finite", -1.0)
    feedback_gain_max: float = spec("-", "upper bound on the heave feedback gain", "finite", 1.0)
    winch_speed_min: float = spec("m/s", "slowest release velocity (negative: the winch may haul in)", "finite", 0.0)
    winch_speed_max: float = spec("m/s", "fastest release velocity", "positive", 0.2)
    winch_accel_max: float = spec("m/s2", "largest rate of change of the release velocity", "positive", 0.05)
    scenario_phases: int = spec(
        "-", "wave phases optimised at once (evenly spaced from sea.phase); 1: the given phase", "integer>=1", 1
    )
    verify_phases: int = spec("-", "wave phases of the worst-case sweep that checks every design", "integer>=1", 36)
    sample_interval: float = spec(
        "s", "spacing of the samples of a_G that the peak is minimised over", "positive", 5e-3
    )
    stroke_sample_interval: float = spec(
        "s", "spacing of the samples of the stroke and winch-speed limits", "positive", 0.02
    )
    touchdown_lead: float = spec(
        "s", "size_isolator: the minimised window starts this long before the first touchdown", "nonnegative", 0.05
    )
    smoothing_factors: tuple[float, ...] = spec(
        "-",
        "continuation: smoothing scaled by each factor in turn, warm-started; ends at 1",
        "positive list",
        (4.0, 1.0),
    )
    reltol: float = spec(
        "-", "IDAS relative tolerance inside the optimisation (100x below IPOPT's tol)", "positive", 1e-8
    )
    abstol: float = spec("-", "IDAS absolute tolerance inside the optimisation", "positive", 1e-10)
    tol: float = spec("-", "IPOPT tolerance", "positive", 1e-6)
    max_iterations: int = spec("-", "IPOPT iteration limit per continuation stage", "integer>=1", 200)
    jit: bool = spec(
        "-",
        "compile the sensitivity DAE with the system C compiler (about 1 s, then each run about 2.4x faster)",
        None,
        True,
    )


@dataclass(frozen=True)
class Model:
    """Which equations of motion to use."""

    variant: str = spec("-", "derived (exact Lagrangian) or paper (Eq. 3, 4, 15 as printed)", MODEL_VARIANTS, "derived")


@dataclass(frozen=True)
class Problem:
    """A whole landing problem: one section per physical part plus solver settings."""

    equipment: Equipment = field(default_factory=Equipment)
    isolator: Isolator = field(default_factory=Isolator)
    rope: Rope = field(default_factory=Rope)
    platform: Platform = field(default_factory=Platform)
    sea: Sea = field(default_factory=Sea)
    payout: Payout = field(default_factory=Payout)
    smoothing: Smoothing = field(default_factory=Smoothing)
    solver: Solver = field(default_factory=Solver)
    model: Model = field(default_factory=Model)
    optimize: Optimize = field(default_factory=Optimize)

    def replace(self, **sections: dict[str, Any]) -> Problem:
        """A copy with fields of sections replaced, e.g. ``replace(isolator={"stiffness": 2e5})``."""
        changes = {}
        for name, values in sections.items():
            changes[name] = dataclasses.replace(getattr(self, name), **values)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The fully resolved parameter set, SI, as plain JSON-able data."""
        out: dict[str, dict[str, Any]] = {}
        for f in dataclasses.fields(self):
            section = getattr(self, f.name)
            out[f.name] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(section).items()}
        return out

    @property
    def total_mass(self) -> float:
        """Equipment plus both plungers, kg."""
        return self.equipment.mass + self.isolator.plunger_mass_b + self.isolator.plunger_mass_c

    @property
    def plunger_weights(self) -> tuple[float, float]:
        """Weights of the plungers at B and C, N."""
        return (self.isolator.plunger_mass_b * GRAVITY, self.isolator.plunger_mass_c * GRAVITY)

    @property
    def rope_stiffness_initial(self) -> float:
        """Rope stiffness n E A / l_R0 at t = 0, N/m."""
        r = self.rope
        return r.falls * r.youngs_modulus * r.metallic_area / r.initial_length


def check_value(check: str | tuple[str, ...] | None, value: Any) -> str | None:
    """Return what is wrong with ``value`` under ``check``, or None if it passes."""
    if check is None:
        return None
    if isinstance(check, tuple):
        allowed = ", ".join(repr(c) for c in check)
        if isinstance(value, tuple):  # a list of names
            return None if value and all(v in check for v in value) else f"a non-empty list of {allowed}"
        return None if value in check else f"one of {allowed}"
    if check.endswith("list"):
        inner = check.removesuffix(" list")
        for v in value:
            if check_value(inner if inner != "increasing" else "finite", v) is not None:
                return f"a list of {inner} numbers"
        if inner == "increasing" and any(b <= a for a, b in zip(value, value[1:])):
            return "a strictly increasing list"
        return None
    if check == "integer>=1":
        return None if value >= 1 else "an integer >= 1"
    if not math.isfinite(value):
        return "a finite number"
    if check == "positive" and not value > 0:
        return "a number > 0"
    if check == "nonnegative" and not value >= 0:
        return "a number >= 0"
    return None
