"""The physical and numerical sections of a landing problem (SI units throughout).

Each section of a problem file maps one to one onto a frozen dataclass here
(the crane-tip motion ``[sea]`` and the payout ``[payout]`` are chosen by
kind from :mod:`isolator_opt.physics.inputs`); each field carries its unit,
a one-line meaning and the check its value must pass (see
:func:`isolator_opt.fields.spec`). A section may define
``validate(fail)`` for rules between its fields; the problem-file loader
calls it after every field has passed its own check.

Sign convention (the paper's): ``z`` is vertical and positive downward, a
negative acceleration is an upward (decelerating) acceleration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from ..fields import NumberTable, RangeTable, Section, check_value, spec
from ..physics.inputs.base import Fail
from ..physics.laws import ISOLATOR_LAWS, law_names
from ..units import GRAVITY

MODEL_VARIANTS = ("derived", "paper")
START_KINDS = ("rest", "steady")
"""``model.start``: how the run begins (the initial state of :func:`isolator_opt.physics.model.build_model`)."""


def _objective_names() -> tuple[str, ...]:
    # the design layer's registry, read when a problem is checked (not when this module is imported)
    from ..design.catalogue import objective_names

    return objective_names()


OPTIMIZE_KINDS = ("size_isolator", "payout_schedule", "codesign", "robust_sea", "max_hs")
SEA_DESIGN_KINDS = ("robust_sea", "max_hs")
"""The kinds designed over realisations of a sea state (:mod:`isolator_opt.design.sea`)."""
MAX_PAYOUT_NODES = 200
"""Payout nodes a design may have (each a design variable and a sensitivity column)."""


@dataclass(frozen=True)
class Equipment(Section):
    """The lifted equipment: a rigid body hanging from suspension point A."""

    section: ClassVar[str] = "equipment"

    mass: float = spec("kg", "equipment mass m1", "positive", 360e3, range=(10.0, 1e8))
    inertia_about_cg: float = spec(
        "kg m2", "moment of inertia I_G about the centre of mass G", "positive", 7.32e6, range=(None, 1e13)
    )
    cg_below_hook: float = spec("m", "R: distance from A down to G", "positive", 25.0, range=(0.01, 1000.0))
    width: float = spec(
        "m", "L: horizontal distance between the isolators at B and C", "positive", 12.0, range=(0.01, 1000.0)
    )
    isolator_depth: float = spec("m", "H: body-frame depth of B and C below A", "positive", 30.0, range=(0.01, 1000.0))
    initial_tilt: float = spec(
        "rad", "theta0: initial rotation about A (positive lowers B)", "finite", 0.011, range=(-0.2, 0.2)
    )


@dataclass(frozen=True)
class Isolator(Section):
    """The two identical hydraulic isolators at B and C, each with a plunger."""

    section: ClassVar[str] = "isolator"

    stiffness: float = spec("N/m", "K: spring stiffness of one isolator", "nonnegative", 2e6, range=(None, 1e11))
    damping: float = spec(
        "the law's (N s/m linear, N s2/m2 quadratic)",
        "C: damping coefficient of one isolator",
        "nonnegative",
        5e6,
        range=(None, 1e11),
    )
    damping_law: str = spec("-", "damping law of the hydraulic damper", law_names, "quadratic")
    law_parameters: NumberTable = spec(
        "the parameter's",
        "extra parameters of the damping law, { name = value, ... } (isolator-opt laws; the built-in laws have none)",
        None,
        (),
    )
    one_way_damper: bool = spec("-", "damper acts in compression only (default: two-way)", None, False)
    stroke: float = spec("m", "S: usable stroke of the isolator", "positive", 1.0, range=(0.001, 20.0))
    plunger_mass_b: float = spec("kg", "m2: mass of the plunger at B", "positive", 10e3, range=(0.1, 1e7))
    plunger_mass_c: float = spec("kg", "m3: mass of the plunger at C", "positive", 10e3, range=(0.1, 1e7))
    endstop_stiffness: float = spec("N/m", "stiffness of the stroke-end bumper", "positive", 1e8, range=(1e3, 1e12))
    endstop_damping: float = spec("N s/m", "damping of the stroke-end bumper", "nonnegative", 2e6, range=(None, 1e11))
    extension_stop_stiffness: float = spec(
        "N/m",
        "stiffness of the extension-stop bumper that carries the hanging plunger",
        "positive",
        1e8,
        range=(1e3, 1e12),
    )
    extension_stop_damping: float = spec(
        "N s/m", "damping of the extension-stop bumper", "nonnegative", 2e6, range=(None, 1e11)
    )

    def law_parameter_values(self) -> dict[str, float]:
        """The damping law's extra parameters, SI: those given in ``law_parameters``, else the law's defaults."""
        given = dict(self.law_parameters)
        return {q.name: float(given.get(q.name, q.default)) for q in ISOLATOR_LAWS[self.damping_law].parameters}

    def validate(self, fail: Fail) -> None:
        """``law_parameters`` names parameters of ``damping_law``, each within its range."""
        law = ISOLATOR_LAWS.get(self.damping_law)
        if law is None:
            return  # the choice check reports it
        problem = check_value(law.damping_check, self.damping)
        if problem is not None:
            fail(
                "damping",
                f"with the {law.name} law ({law.damping_unit}) C must be {problem}, got {self.damping!r}",
                problem,
            )
        names = [q.name for q in law.parameters]
        for name, value in self.law_parameters:
            if name not in names:
                allowed = ", ".join(names) if names else f"none: the {law.name} law has no parameters"
                fail("law_parameters", f"has {name!r}, not a parameter of the {law.name} law", allowed)
            parameter = law.parameter(name)
            problem = check_value(parameter.check, value)
            if problem is not None:
                fail("law_parameters", f"{name} must be {problem}, got {value!r}", problem)
            if parameter.bounds is not None and not parameter.bounds[0] <= value <= parameter.bounds[1]:
                low, high = parameter.bounds
                fail(
                    "law_parameters",
                    f"{name} = {value:g} {parameter.unit} is outside {low:g}-{high:g} ({parameter.doc})",
                    f"{low:g} <= {name} <= {high:g}",
                )
        if law.check is not None:
            problem = law.check(self.stiffness, self.stroke, self.law_parameter_values())
            if problem is not None:
                fail("law_parameters", problem, f"numbers the {law.name} law accepts")
        if self.one_way_damper and not law.one_way:
            one_way = ", ".join(name for name, entry in ISOLATOR_LAWS.items() if entry.one_way)
            fail("one_way_damper", f"the {law.name} law has no one-way damper", f"false, or a law of {one_way}")


@dataclass(frozen=True)
class Rope(Section):
    """Hoisting rope: tension only, stiffness n E A / l(t)."""

    section: ClassVar[str] = "rope"

    initial_length: float = spec("m", "l_R0: rope length at t = 0", "positive", 20.0, range=(0.1, 1e4))
    metallic_area: float = spec("m2", "A_r: metallic area of one fall", "positive", 1.77e-4, range=(1e-7, 1.0))
    youngs_modulus: float = spec(
        "Pa", "E_r: effective modulus on the metallic area", "positive", 100e9, range=(1e8, 1e12)
    )
    falls: int = spec("-", "n_r: number of falls (parts of line)", "integer>=1", 12, range=(1, 1000))
    damping: float = spec("N s/m", "C_r: rope damping", "nonnegative", 8.0e4, range=(None, 1e10))
    length_dependent_stiffness: bool = spec(
        "-", "stiffness follows the paid-out length l(t) (false: constant at l_R0)", None, True
    )


@dataclass(frozen=True)
class Platform(Section):
    """The fixed installation platform."""

    section: ClassVar[str] = "platform"

    initial_clearance: float = spec(
        "m", "H0: gap under the lowest plunger at t = 0", "positive", 1.0, range=(0.001, 1e4)
    )


@dataclass(frozen=True)
class Smoothing(Section):
    """Smoothing of the platform contact, the bumpers and the rope slack (all -> 0 in the hard limit).

    The platform contact is a smoothed complementarity
    ``gap * force = platform_gap * plunger_weight`` on the rate-augmented gap
    ``gap + contact_rate_time * d(gap)/dt``, whose stiffness stops growing
    where the force reaches ``platform_force_cap`` plunger weights (at zero
    gap; a linear spring-damper beyond, see
    :func:`isolator_opt.physics.smoothing.capped_barrier`). The rate term makes a touchdown
    inelastic; it must dominate the barrier, which is why :meth:`scaled`
    shrinks the gap as the square of the factor (shrinking gap and rate time
    together keeps the restitution of a touchdown constant instead of sending
    it to 0). The rope, the stroke-end and the extension-stop bumpers are
    smoothed one-sided spring-dampers.
    """

    section: ClassVar[str] = "smoothing"

    platform_gap: float = spec(
        "m", "platform contact smoothing gap at the plunger weight", "positive", 5e-7, range=(1e-15, 0.01)
    )
    platform_force_cap: float = spec(
        "-",
        "platform force, in plunger weights, at zero gap: the barrier's stiffness stops growing there",
        "positive",
        100.0,
        range=(2.0, 1e8),
    )
    contact_rate_time: float = spec(
        "s",
        "rate term tau of the platform gaps (dissipative, inelastic touchdowns)",
        "nonnegative",
        6e-5,
        range=(None, 1.0),
    )
    rope_slack: float = spec(
        "m", "elongation width of the rope slack smoothing", "positive", 2.5e-5, range=(1e-12, 1.0)
    )
    endstop_penetration: float = spec(
        "m",
        "penetration width of the stroke-end and extension-stop smoothing",
        "positive",
        2.5e-5,
        range=(1e-12, 1.0),
    )
    damper_velocity: float = spec(
        "m/s", "velocity width of |v| in quadratic damping", "positive", 2.5e-4, range=(1e-12, 10.0)
    )

    def scaled(self, factor: float) -> Smoothing:
        """The smoothing one step along the path to the hard limit (``factor`` < 1).

        The platform gap times ``factor**2``, every other width and the rate
        time times ``factor``. The force cap stays: the stiffness it caps,
        ``plunger_weight / (platform_gap / cap^2)``, grows as the gap
        shrinks, so the contact still tends to the rigid one.
        """
        return Smoothing(
            platform_gap=self.platform_gap * factor**2,
            platform_force_cap=self.platform_force_cap,
            contact_rate_time=self.contact_rate_time * factor,
            rope_slack=self.rope_slack * factor,
            endstop_penetration=self.endstop_penetration * factor,
            damper_velocity=self.damper_velocity * factor,
        )


@dataclass(frozen=True)
class Solver(Section):
    """Integrator settings and the simulated time span."""

    section: ClassVar[str] = "solver"

    duration: float = spec("s", "simulated time from the start of payout", "positive", 60.0, range=(0.001, 1e5))
    output_interval: float = spec(
        "s", "spacing of the output grid (time series, plots)", "positive", 5e-3, range=(1e-6, 1e3)
    )
    refine_interval: float = spec(
        "s",
        "output spacing inside the refinement windows around touchdowns and peaks (0: no refinement)",
        "nonnegative",
        5e-5,
        range=(None, 1.0),
    )
    refine_window: float = spec(
        "s", "length of each refinement window (at least 2 output intervals)", "positive", 0.01, range=(1e-6, 100.0)
    )
    refine_extremes: int = spec(
        "-",
        "refine around this many of the most negative and of the most positive accelerations",
        "integer>=1",
        2,
        range=(1, 1000),
    )
    refine_contacts: bool = spec(
        "-", "refine after every contact closing too (false: only around the extreme accelerations)", None, True
    )
    refine_contact_speed: float = spec(
        "m/s",
        "with refine_contacts: only the closings at least this fast (0: every one)",
        "nonnegative",
        0.0,
        range=(None, 100.0),
    )
    reltol: float = spec("-", "IDAS relative tolerance", "positive", 1e-6, range=(1e-12, 1e-4))
    abstol: float = spec(
        "-",
        "IDAS absolute tolerance of the heave (m) and tilt (rad); the plunger gaps get 1e-2 of it, the rates"
        " (m/s, rad/s) 100x, the contact forces (in plunger weights) the same",
        "positive",
        1e-8,
        range=(1e-13, 1e-6),
    )
    max_num_steps: int = spec("-", "IDAS step limit per output interval", "integer>=1", 100000, range=(1, 10**9))
    retry_tighter: bool = spec(
        "-",
        "after an IDAS failure, resume just before it 10x (then 100x) tighter for 1 s; if that fails,"
        " re-run all at 10x, then 100x tighter (recorded in the result)",
        None,
        True,
    )
    jit: bool = spec(
        "-", "compile the DAE and the outputs to C (once per machine, kept in the cache; without a C compiler the "
        "plain path runs, with a note)", None, True,
    )  # fmt: skip

    def validate(self, fail: Fail) -> None:
        """The output grid has at least one interval."""
        if not self.output_interval < self.duration:
            fail(
                "output_interval",
                f"must be < solver.duration ({self.duration!r} s), got {self.output_interval!r}",
                "a number < solver.duration",
            )


@dataclass(frozen=True)
class Optimize(Section):
    """What ``isolator-opt optimize`` designs, within which limits (ignored by ``simulate``).

    ``size_isolator`` chooses K and C for each law of ``damping_laws`` and
    minimises the peak |a_G| from the first touchdown on; ``payout_schedule``
    chooses the release velocity at nodes every ``payout_node_interval`` up
    to ``payout_nodes_until`` (and the heave feedback gain when
    ``heave_feedback``) and minimises the peak |a_G| over the whole run;
    ``codesign`` chooses both. ``robust_sea`` designs the isolators (when
    ``design_isolator``) and the payout law's fields named in ``law_bounds``
    over ``scenario_seeds`` realisations of the problem's sea state, the worst
    retained scenario's peak minimised, every criterion held on all but a
    number of them that the target risk and confidence set, then verified on
    held-out realisations by the acceptance rule and re-solved with the worst
    violators added; ``max_hs`` finds, for the same variables, the largest Hs
    of the problem's sea (period, heading, spectral shape and seeds fixed) at
    which that holds (:mod:`isolator_opt.design.sea`). Every design keeps |a_G| <= the equipment's
    limit (``criteria.equipment_acceleration``) over the whole run, the
    stroke within ``stroke - criteria.stroke_margin``, both
    plungers on the platform from ``landing_horizon`` on, and the equipment
    at rest (corner speeds <= ``rest_speed``, rope slack) over the last
    ``rest_window`` of the run.
    """

    section: ClassVar[str] = "optimize"

    kind: str = spec("-", "what to design", OPTIMIZE_KINDS, "size_isolator")
    objective: str = spec(
        "-",
        "what to minimise: peak_accel, the peak |a_G| (from the first touchdown on with kind size_isolator, else"
        " over the whole run)",
        _objective_names,
        "peak_accel",
    )
    damping_laws: tuple[str, ...] = spec(
        "-", "damping laws to design for (each solved, the best reported)", law_names, ("linear", "quadratic")
    )
    stiffness_min: float = spec("N/m", "lower bound on the isolator stiffness K", "positive", 2e5, range=(None, 1e11))
    stiffness_max: float = spec("N/m", "upper bound on the isolator stiffness K", "positive", 2e7, range=(None, 1e11))
    damping_bounds: RangeTable = spec(
        "the law's",
        "bounds [low, high] on C per damping law, e.g. { linear = [1e4, 2e7] }; a law not listed keeps its own"
        " default bounds (isolator-opt laws)",
        "positive ranges",
        (),
        range=(None, 1e11),
    )
    rest_speed: float = spec(
        "m/s",
        "largest corner speed over the last rest_window of the run that counts as at rest",
        "positive",
        0.01,
        range=(1e-6, 10.0),
    )
    rest_window: float = spec(
        "s",
        "the end of the run over which the equipment must be at rest (longer than its slowest rocking period)",
        "positive",
        10.0,
        range=(0.001, 1e5),
    )
    landing_horizon: float = spec(
        "s",
        "both plungers on the platform from this time to the end of the run",
        "positive",
        40.0,
        range=(None, 1e5),
    )
    payout_node_interval: float = spec(
        "s", "spacing of the payout schedule's velocity nodes", "positive", 4.0, range=(0.01, 1e5)
    )
    payout_nodes_until: float = spec(
        "s", "last payout node (the velocity is held after it)", "positive", 24.0, range=(None, 1e5)
    )
    payout_start_from_rest: bool = spec("-", "the winch starts from 0 m/s (false: the first node is free)", None, True)
    heave_feedback: bool = spec("-", "also design the gain k of v = v_sched + k dz_f/dt", None, False)
    feedback_gain_min: float = spec("-", "lower bound on the heave feedback gain", "finite", -1.0, range=(-10.0, 10.0))
    feedback_gain_max: float = spec("-", "upper bound on the heave feedback gain", "finite", 1.0, range=(-10.0, 10.0))
    winch_speed_min: float = spec(
        "m/s", "slowest release velocity (negative: the winch may haul in)", "finite", 0.0, range=(-10.0, 10.0)
    )
    winch_speed_max: float = spec("m/s", "fastest release velocity", "positive", 0.2, range=(None, 10.0))
    winch_accel_max: float = spec(
        "m/s2", "largest rate of change of the release velocity", "positive", 0.05, range=(1e-6, 100.0)
    )
    scenario_phases: int = spec(
        "-",
        "wave phases optimised at once (time shifts evenly spaced over the sea's reference period); 1: the given one",
        "integer>=1",
        1,
        range=(1, 100),
    )
    verify_phases: int = spec(
        "-", "wave phases of the worst-case sweep that checks every design", "integer>=1", 36, range=(1, 1000)
    )
    sample_interval: float = spec(
        "s",
        "spacing of the samples of a_G that the peak is minimised over",
        "positive",
        5e-3,
        range=(1e-5, 1.0),
    )
    stroke_sample_interval: float = spec(
        "s",
        "spacing of the samples of the stroke and winch-speed limits",
        "positive",
        0.02,
        range=(1e-5, 10.0),
    )
    touchdown_lead: float = spec(
        "s",
        "size_isolator: the minimised window starts this long before the first touchdown",
        "nonnegative",
        0.05,
        range=(None, 100.0),
    )
    smoothing_factors: tuple[float, ...] = spec(
        "-",
        "continuation: smoothing scaled by each factor in turn, warm-started; ends at 1",
        "positive list",
        (4.0, 1.0),
        range=(0.001, 1000.0),
    )
    reltol: float = spec(
        "-",
        "IDAS relative tolerance inside the optimisation (100x below IPOPT's tol)",
        "positive",
        1e-8,
        range=(1e-12, 1e-4),
    )
    abstol: float = spec("-", "IDAS absolute tolerance inside the optimisation", "positive", 1e-10, range=(1e-13, 1e-6))
    tol: float = spec("-", "IPOPT tolerance", "positive", 1e-6, range=(1e-10, 0.01))
    max_iterations: int = spec(
        "-",
        "iteration limit per continuation stage: IPOPT's iterations, or the linearised rounds (at most 40)",
        "integer>=1",
        200,
        range=(1, 100000),
    )
    jit: bool = spec(
        "-",
        "compile the sensitivity DAE with the system C compiler (about 1 s, then each run about 2.4x faster)",
        None,
        True,
    )
    scenario_seeds: int = spec(
        "-",
        "robust_sea, max_hs: realisations of the sea state optimised at once (seeds 0, 1, ... of [sea])",
        "integer>=1",
        20,
        range=(1, 1000),
    )
    design_isolator: bool = spec("-", "robust_sea, max_hs: K and C are variables (false: the problem's)", None, True)
    law_bounds: RangeTable = spec(
        "the field's",
        "robust_sea, max_hs: payout fields that are variables, with bounds, e.g. { hold_height = [0.3, 2.0] }",
        "finite ranges",
        (),
        range=(-1e5, 1e5),
    )
    isolator_law_bounds: RangeTable = spec(
        "the parameter's",
        "the damping law's extra parameters that are variables, with bounds, e.g. { precharge_force = [1e6, 3e6] } "
        "(isolator-opt laws)",
        "finite ranges",
        (),
        range=(-1e20, 1e20),
    )
    compensator_bounds: RangeTable = spec(
        "the field's",
        "compensator fields that are variables, with bounds, e.g. { gas_volume = [20, 400] } (a passive "
        "compensator's precharge_pressure and gas_volume: its sizing)",
        "finite ranges",
        (),
        range=(-1e12, 1e12),
    )
    discard_scenarios: int = spec(
        "-",
        "robust_sea, max_hs: realisations the design may break (-1: as many as the scenario approach's guarantee "
        "allows for the rule's risk and confidence, often none; k >= 0: an empirical 1 - k/N quantile design, "
        "the held-out verdict its only guarantee)",
        None,
        -1,
        range=(-1, 1000),
    )
    holdout_first_seed: int = spec(
        "-",
        "robust_sea, max_hs: first seed of the held-out realisations that verify a design (never optimised on)",
        "integer>=1",
        1000,
        range=(1, 10**6),
    )
    exchange_rounds: int = spec(
        "-",
        "robust_sea, max_hs, scenario phases: solves, each with the worst held-out violators of the last added",
        "integer>=1",
        4,
        range=(1, 100),
    )
    exchange_add: int = spec(
        "-", "held-out violators added to the scenarios after a solve (the worst first)", "integer>=1", 4,
        range=(1, 1000),
    )  # fmt: skip
    trigger_width: float = spec(
        "m/s",
        "robust_sea, max_hs: the forecast trigger's smoothed switch in the scenarios the optimiser reads "
        "(times each smoothing factor; 0: exact); held-out landings use the problem's own trigger",
        "nonnegative",
        0.005,
        range=(0.0, 10.0),
    )
    verify_realisations: int = spec(
        "-",
        "robust_sea, max_hs: held-out realisations of the chosen design re-simulated by tight IDAS and the hybrid "
        "method",
        "nonnegative",
        3,
        range=(0, 1000),
    )
    hs_min: float = spec("m", "max_hs: lowest Hs searched", "positive", 0.25, range=(0.01, 30.0))
    hs_max: float = spec("m", "max_hs: highest Hs searched", "positive", 6.0, range=(0.01, 30.0))
    hs_resolution: float = spec(
        "-", "max_hs: relative step of the acceptance rule's check of the boundary (5 %: 1.05 Hs refused)",
        "positive", 0.05, range=(1e-3, 1.0),
    )  # fmt: skip

    def damping_range(self, law: str) -> tuple[float, float]:
        """Bounds on C for ``law`` (its unit): from ``damping_bounds``, else the law's default bounds."""
        for name, low, high in self.damping_bounds:
            if name == law:
                return low, high
        return ISOLATOR_LAWS[law].damping_bounds

    def validate(self, fail: Fail) -> None:
        """Bounds in order, ``damping_bounds`` naming laws, a continuation that ends at 1, a bounded schedule."""
        for name, _, _ in self.damping_bounds:
            if name not in ISOLATOR_LAWS:
                fail("damping_bounds", f"has {name!r}, not a damping law", ", ".join(law_names()))
        for name, low, high in self.law_bounds:
            if not low < high:
                fail("law_bounds", f"{name} = [{low:g}, {high:g}] is not an interval", "[low, high] with low < high")
        for name, low, high in self.isolator_law_bounds:
            if not low < high:
                interval = f"{name} = [{low:g}, {high:g}] is not an interval"
                fail("isolator_law_bounds", interval, "[low, high] with low < high")
        for name, low, high in self.compensator_bounds:
            if not low < high:
                interval = f"{name} = [{low:g}, {high:g}] is not an interval"
                fail("compensator_bounds", interval, "[low, high] with low < high")
        for lo, hi in (
            ("stiffness_min", "stiffness_max"),
            ("feedback_gain_min", "feedback_gain_max"),
            ("winch_speed_min", "winch_speed_max"),
            ("hs_min", "hs_max"),
        ):
            if getattr(self, lo) > getattr(self, hi):
                fail(lo, f"is above optimize.{hi}", f"<= optimize.{hi}")
        if not self.smoothing_factors or self.smoothing_factors[-1] != 1.0:
            fail(
                "smoothing_factors", "must end at 1 (the problem's own smoothing)", "a non-empty list, e.g. [4.0, 1.0]"
            )
        nodes = self.payout_nodes_until / self.payout_node_interval + 1
        if nodes > MAX_PAYOUT_NODES:
            fail(
                "payout_node_interval",
                f"makes {nodes:.3g} payout nodes up to optimize.payout_nodes_until; at most {MAX_PAYOUT_NODES}",
                f"an interval >= payout_nodes_until / {MAX_PAYOUT_NODES - 1}",
            )


LIFT_FROM = ("crane_vessel", "other_vessel")
"""``criteria.lift_from``: where the lift starts, which picks the column of GL Noble Denton 0027/ND Table 5-1."""


@dataclass(frozen=True)
class Criteria(Section):
    """The acceptance criteria of the landing (the optimiser's limits read the first two).

    Each has its source in :mod:`isolator_opt.criteria`, where the checks are
    made; a value whose source could not be verified is an input with a
    project default, and says so.
    """

    section: ClassVar[str] = "criteria"

    equipment_acceleration: float = spec(
        "m/s2",
        "limit on the equipment's |a_G| (0.5 g: the paper's equipment)",
        "positive",
        0.5 * GRAVITY,
        range=(0.001, 1000.0),
    )
    stroke_margin: float = spec(
        "m", "stroke to keep unused: compression <= stroke - margin", "nonnegative", 0.1, range=(None, 20.0)
    )
    endstop_speed: float = spec(
        "m/s",
        "largest speed at which a plunger may reach its stroke end (0: it may not reach it)",
        "nonnegative",
        0.0,
        range=(None, 100.0),
    )
    touchdown_speed: float = spec(
        "m/s",
        "largest closing speed of a plunger at touchdown (project default, no standard verified)",
        "positive",
        0.5,
        range=(None, 100.0),
    )
    min_tension_share: float = spec(
        "-",
        "slack sling: least rope tension before the first touchdown, as a share of the static hook load "
        "(project default, no standard verified)",
        "nonnegative",
        0.1,
        range=(None, 1.0),
    )
    dynamic_amplification: float = spec(
        "-",
        "largest hook load over the static hook load (0: GL Noble Denton 0027/ND Rev 11 Table 5-1)",
        "nonnegative",
        0.0,
        range=(None, 100.0),
    )
    lift_from: str = spec(
        "-",
        "crane_vessel (its own deck: Table 5-1's inshore column) or other_vessel (the offshore column)",
        LIFT_FROM,
        "crane_vessel",
    )

    def validate(self, fail: Fail) -> None:
        """A given dynamic amplification factor is at least 1."""
        if 0 < self.dynamic_amplification < 1:
            fail(
                "dynamic_amplification",
                f"must be 0 (the table) or at least 1, got {self.dynamic_amplification:g}",
                "0, or >= 1",
            )


def _rule_settings_check(section: Any, fail: Fail) -> None:
    """The acceptance rule parses, its sequential test can be built and its criteria exist (read when checked)."""
    from ..criteria import CRITERIA
    from ..studies.acceptance import RuleError, RuleSettings, make_rule

    names = [c.name for c in CRITERIA]
    for name, p in section.criterion_risk:
        if name not in names:
            fail("criterion_risk", f"no criterion {name!r}", ", ".join(names))
        if not 0.0 < p < 1.0:
            fail("criterion_risk", f"{name} = {p:g}: a probability must lie in (0, 1)", "0 < P < 1")
    if section.max_landings % section.batch:
        fail(
            "max_landings",
            f"{section.max_landings} is not a whole number of batches of {section.batch} (operability.batch)",
            f"a multiple of operability.batch, e.g. "
            f"{section.batch * max(1, round(section.max_landings / section.batch))}, or a batch that divides it",
        )
    try:
        make_rule(section.rule, RuleSettings.from_section(section))
    except RuleError as err:
        fail("rule", err.reason, err.allowed)
    except ValueError as err:  # the sequential test refuses the settings
        fail("rule", str(err), "see isolator-opt keys operability")


@dataclass(frozen=True)
class Operability(Section):
    """How a sea state is accepted from its landings (``isolator-opt operability`` and ``seastate``).

    The rules are :mod:`isolator_opt.studies.acceptance`'s; the defaults are
    project defaults (no standard that sets a per-landing risk for lifts was
    verified). Not read by a landing: a result store keys landings without it.
    """

    section: ClassVar[str] = "operability"

    rule: str = spec("-", "acceptance rule: risk:P (the default), mpm, quantile:Q or probability:P", None, "risk:0.1")
    confidence: float = spec(
        "-", "one-sided confidence of the risk rule's decisions (and its power at p_good)", "positive", 0.9,
        range=(0.501, 0.9999),
    )  # fmt: skip
    batch: int = spec("-", "landings per look of the risk rule", "integer>=1", 10, range=(1, 10000))
    max_landings: int = spec(
        "-", "most landings per sea state under the risk rule (undecided there: not accepted)", "integer>=1", 400,
        range=(1, 100000),
    )  # fmt: skip
    seeds: int = spec(
        "-", "landings per sea state under the fixed rules (mpm, quantile, probability)", "integer>=1", 20,
        range=(1, 100000),
    )  # fmt: skip
    criterion_risk: NumberTable = spec(
        "-",
        "criteria with their own P under the risk rule, tested besides the joint one, e.g. { endstop_impact = 0.01 }",
        None,
        (),
    )
    p_good: float = spec(
        "-", "risk rule's indifference zone, lower edge: accepted with probability >= confidence at or below it "
        "(0: P's odds / 5)", "nonnegative", 0.0, range=(None, 0.999),
    )  # fmt: skip
    verify_landings: int = spec(
        "-", "with the risk rule: landings on fresh seeds that check each OP_LIM, stepping down where they show the "
        "break probability above P (0: no check)", "nonnegative", 40, range=(None, 100000),
    )  # fmt: skip
    p_bad: float = spec(
        "-", "risk rule's indifference zone, upper edge: rejected with probability >= confidence at or above it "
        "(0: P's odds x 4)", "nonnegative", 0.0, range=(None, 0.999),
    )  # fmt: skip

    def validate(self, fail: Fail) -> None:
        """The rule parses with these settings, the criteria named exist, whole batches."""
        _rule_settings_check(self, fail)


@dataclass(frozen=True)
class Model(Section):
    """Which equations of motion to use."""

    section: ClassVar[str] = "model"

    variant: str = spec("-", "derived (exact Lagrangian) or paper (Eq. 3, 4, 15 as printed)", MODEL_VARIANTS, "derived")
    start: str = spec(
        "-",
        "rest (the paper's start: at rest under the moving crane tip) or steady (hanging in the steady response "
        "to the crane-tip heave, which must be a sum of harmonics; the winch at rest before t = 0)",
        START_KINDS,
        "rest",
    )
