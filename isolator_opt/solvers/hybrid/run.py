"""One hybrid simulation: the segment loop between events, the events, the samples and the result.

See :mod:`isolator_opt.solvers.hybrid` for the method.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...config import GRAVITY, Problem
from ...config.problem import require_problem
from ...errors import ProblemError, SolverError
from ...physics.laws import ISOLATOR_LAWS
from ...physics.model import ModelStructure, build_model
from ..budget import check_hybrid_run
from ..casadi_tools import BufferedFunction, output_grid
from ..results import ISOLATORS, LandingResult, compute_metrics
from ..sanity import physical_checks, pointing_at_inputs, require_physical
from .equations import (
    CLOSE_KINDS,
    CONSTRAINT_NAMES,
    CONTACT_GAP,
    FORCE_TOLERANCE,
    IMPACT_SPEED,
    OPEN_KINDS,
    RESTING_SPEED,
    Pieces,
    Segment,
    System,
    active_set,
    impact_set,
    solve_kkt,
)
from .events import EventFunctions, locate_crossing, radau, refine_event

POST_EVENT_OFFSET = 1e-9
"""s: the post-event sample is written this long after the pre-event one (an impact's jump)."""

MAX_EVENTS_AT_ONE_TIME = 50
"""Events within 1e-9 s of each other before the run is declared Zeno."""
MAX_EVENTS = 20000
"""Events in one run before it is declared Zeno (the Fig. 5 cases have 14-100)."""


class _Run:
    """One hybrid simulation: the segment loop, the events and the samples."""

    def __init__(self, problem: Problem, scale: float, event_tolerance: float, max_step: float | None) -> None:
        self.problem = problem
        self.structure = ModelStructure.from_problem(problem)
        self.sys = System(self.structure, build_model(self.structure).parameter_vector(problem), scale)
        s = problem.solver
        self.rtol, self.atol = s.reltol, s.abstol
        self.tol = event_tolerance
        self.max_step = np.inf if max_step is None else max_step
        self.t_end = float(s.duration)
        self.grid = output_grid(self.t_end, s.output_interval)
        self.n_refine = int(round(s.refine_window / s.refine_interval)) if s.refine_interval > 0 else 0
        self.force_tol = FORCE_TOLERANCE * problem.total_mass * GRAVITY
        self.rope_damping = problem.rope.damping > 0
        # (times, states, active set, Baumgarte gains held there)
        self.samples: list[tuple[np.ndarray, np.ndarray, tuple[int, ...], tuple[float, float]]] = []
        self.extras = np.empty(0)  # dense sample times after the last event
        self.events: list[dict[str, Any]] = []
        self.steps = 0
        self.reintegration_steps = 0
        self.max_drift = 0.0
        self.max_drift_rate = 0.0
        # the loop's state between events
        self.rope_taut = self.clip_on = False
        self.h_last: float | None = None
        self.same_time, self.last_event = 0, -np.inf

    # -- samples
    def _sample(self, t_lo: float, t_hi: float, dense: Any, segment: Segment, include_hi: bool) -> None:
        grid, extras = self.grid, self.extras
        side = "right" if include_hi else "left"
        times = np.concatenate(
            [
                grid[np.searchsorted(grid, t_lo, "right") : np.searchsorted(grid, t_hi, side)],
                extras[np.searchsorted(extras, t_lo, "right") : np.searchsorted(extras, t_hi, side)],
            ]
        )
        if times.size:
            times.sort()
            self.samples.append((times, np.atleast_2d(dense(times).T), segment.active, segment.gains))

    def _track_drift(self, pc: Pieces, active: tuple[int, ...]) -> None:
        if active:
            a = list(active)
            self.max_drift = max(self.max_drift, float(np.max(np.abs(pc.phi[a]))))
            self.max_drift_rate = max(self.max_drift_rate, float(np.max(np.abs(pc.phidot[a]))))

    # -- the main loop
    def run(self) -> None:
        """Integrate from the initial state to the end of the run, event by event."""
        t, y, active = self._start()
        while t < self.t_end:
            event = self._integrate_segment(t, y, active)
            if event is None:
                break
            t, y_pre, (kind, j_trig) = event
            self._count_event(t)
            self.samples.append((np.array([t]), y_pre[None, :].copy(), active, self.sys.segment(active).gains))
            y, active = self._apply_event(t, y_pre, active, kind, j_trig)

    def _start(self) -> tuple[float, np.ndarray, tuple[int, ...]]:
        """The initial state (at rest, plungers on their extension stops), its active set and first sample."""
        sys = self.sys
        y = np.zeros(8)
        y[1] = self.problem.equipment.initial_tilt
        y[2:4] = sys.pieces(0.0, y).phi[2:4]  # with p_i = 0, Phi = delta_i = z_i(0): set p_i = z_i(0)
        t = 0.0
        pc = sys.pieces(t, y)
        active = active_set(sys, pc, [j for j in range(6) if pc.phi[j] <= CONTACT_GAP], self.force_tol)
        self.samples.append((np.array([t]), y[None, :].copy(), active, sys.segment(active).hold_gains(t, y)))
        self.rope_taut, self.clip_on = pc.e > 0, pc.rope_law > 0
        return t, y, active

    def _integrate_segment(
        self, t: float, y: np.ndarray, active: tuple[int, ...]
    ) -> tuple[float, np.ndarray, tuple[str, int]] | None:
        """Radau steps with ``active`` fixed until an event (its time, state and label) or the end (None).

        Samples the accepted steps on the way; the event is located on the
        integrator itself (:func:`~isolator_opt.solvers.hybrid.events.refine_event`).
        """
        segment = self.sys.segment(active)
        segment.hold_gains(t, y)
        solver = radau(
            segment,
            t,
            y,
            self.t_end,
            self.rtol,
            self.atol,
            max_step=self.max_step,
            first_step=None if self.h_last is None else min(self.h_last, self.t_end - t),
        )
        ev = EventFunctions(segment, t, y, self.rope_taut, self.clip_on, self.rope_damping, self.force_tol)
        t_old, y_old = t, y.copy()
        g_old = ev.values(t_old, y_old)
        while solver.status == "running":
            msg = solver.step()
            self.steps += 1
            if solver.status == "failed":
                raise SolverError(f"hybrid: Radau failed at t = {solver.t:.6f} s: {msg}", "RADAU_FAILED")
            t_new, y_new = float(solver.t), solver.y.copy()
            self.h_last = solver.step_size
            g_new = ev.values(t_new, y_new)
            crossed = np.flatnonzero((g_old > 0) & (g_new <= 0))
            dense = solver.dense_output()
            if crossed.size:
                roots = [
                    (locate_crossing(lambda tt, k=k: ev.values(tt, dense(tt))[k], t_old, t_new, self.tol), int(k))
                    for k in crossed
                ]
                t_e, k_e = min(roots)
                t_e, y_e, n = refine_event(
                    ev, k_e, dense, (t_old, y_old, t_new, y_new), t_e, self.rtol, self.atol, self.tol
                )
                self.reintegration_steps += n
                self._sample(t_old, t_e, dense, segment, include_hi=False)
                return t_e, y_e, ev.labels[k_e]
            self._sample(t_old, t_new, dense, segment, include_hi=True)
            segment.hold_gains(t_new, y_new)
            g_old = ev.values(t_new, y_new, arm=True)
            self._track_drift(self.sys.pieces(t_new, y_new), active)
            t_old, y_old = t_new, y_new
        return None

    def _count_event(self, t: float) -> None:
        """Refuse a run whose events pile up at one instant or without end (Zeno behaviour)."""
        self.same_time = self.same_time + 1 if t - self.last_event < 1e-9 else 1
        self.last_event = t
        if self.same_time > MAX_EVENTS_AT_ONE_TIME or len(self.events) > MAX_EVENTS:
            raise SolverError(
                f"hybrid: {self.same_time} events at t = {t:.9f} s, {len(self.events)} in all (Zeno behaviour)", "ZENO"
            )

    def _apply_event(
        self, t: float, y_pre: np.ndarray, active: tuple[int, ...], kind: str, j_trig: int
    ) -> tuple[np.ndarray, tuple[int, ...]]:
        """The state and active set after an event; the rope's switches; dense samples scheduled after it."""
        if kind == "rope":
            self.rope_taut = not self.rope_taut
        elif kind == "rope_clip":
            self.clip_on = not self.clip_on
        y, new_active, pc = self._event(t, y_pre, active, kind, j_trig)
        # the rope's switches: flipped by their own event (the state sits on the switch), else read
        # off the state after the event (an impact changes e')
        if kind != "rope":
            self.rope_taut = pc.e > 0
        if kind != "rope_clip":
            self.clip_on = pc.rope_law > 0
        dense_after = t + self.problem.solver.refine_interval * np.arange(1, self.n_refine + 1)
        extras = np.concatenate([self.extras[self.extras > t], [t + POST_EVENT_OFFSET], dense_after])
        self.extras = np.unique(extras[extras <= self.t_end])
        return y, new_active

    def _event(
        self, t: float, y: np.ndarray, active: tuple[int, ...], kind: str, j_trig: int
    ) -> tuple[np.ndarray, tuple[int, ...], Pieces]:
        """Impact (if a closed contact approaches) and the new active set at an event; records it."""
        sys = self.sys
        pc = sys.pieces(t, y)
        self._track_drift(pc, active)
        closed = set(active) | {j for j in range(6) if pc.phi[j] <= CONTACT_GAP}
        if kind == "contact":
            closed.add(j_trig)
        qd, new_active, impulses, hit, rate_before = self._impact_and_active_set(t, pc, y, sorted(closed))
        self._record_event(t, pc, active, new_active, kind, j_trig, impulses, hit, rate_before)
        y_post = np.concatenate([y[:4], qd])
        return y_post, new_active, sys.pieces(t, y_post)

    def _impact_and_active_set(
        self, t: float, pc: Pieces, y: np.ndarray, closed_list: list[int]
    ) -> tuple[np.ndarray, tuple[int, ...], np.ndarray, tuple[int, ...], np.ndarray]:
        """Velocities after the event, the new active set, the impulses (N s), the impact set, the rates before."""
        sys = self.sys
        qd = y[4:].copy()
        rate_before = pc.J @ qd
        impulses = np.zeros(6)
        hit: tuple[int, ...] = ()
        if any(rate_before[j] < -IMPACT_SPEED for j in closed_list):
            hit, qd, impulses = impact_set(sys, pc, qd, closed_list)
        rate_after = pc.J @ qd
        candidates = [j for j in closed_list if rate_after[j] <= RESTING_SPEED]
        pc_post = sys.pieces(t, np.concatenate([y[:4], qd]))
        new_active = active_set(sys, pc_post, candidates, self.force_tol)
        if new_active and np.any(pc.J[list(new_active)] @ qd != 0):
            # resting contacts keep no residual rate (below RESTING_SPEED): project it out, as an
            # inelastic impact on the new active set (impulses of a few N s at most)
            qd, projection = sys.impact(pc, qd, new_active)
            impulses = impulses + projection
            hit = tuple(sorted(set(hit) | {j for j in new_active if abs(projection[j]) > 1e-6}))
        return qd, new_active, impulses, hit, rate_before

    def _record_event(
        self,
        t: float,
        pc: Pieces,
        active: tuple[int, ...],
        new_active: tuple[int, ...],
        kind: str,
        j_trig: int,
        impulses: np.ndarray,
        hit: tuple[int, ...],
        rate_before: np.ndarray,
    ) -> None:
        """One record per contact that opens or closes at the event (and for a rope switch) in ``self.events``."""
        impulse_map = {CONSTRAINT_NAMES[j]: float(impulses[j]) for j in hit}
        base = {"time": float(t), "active_after": [CONSTRAINT_NAMES[j] for j in new_active]}
        records: list[dict[str, Any]] = []
        if kind in ("rope", "rope_clip"):
            if kind == "rope":
                name = "rope_taut" if self.rope_taut else "rope_slack"
            else:
                name = "rope_tension_positive" if self.clip_on else "rope_tension_clipped"
            records.append(
                {"kind": name, "isolator": None, "constraint": None, "trigger": True, "velocity": pc.de, "impulse": 0.0}
            )
        for j in sorted(set(active) | set(new_active) | set(hit)):
            if j in active and j in new_active:
                continue  # an active contact that stays (it may take an impulse: see "impulses")
            opened = j in active
            records.append(
                {
                    "kind": OPEN_KINDS[j // 2] if opened else CLOSE_KINDS[j // 2],
                    "isolator": ISOLATORS[j % 2],
                    "constraint": CONSTRAINT_NAMES[j],
                    "trigger": kind in ("contact", "release") and j == j_trig,
                    # closing velocity of the contact just before the event, m/s (positive: closing)
                    "velocity": float(-rate_before[j]),
                    "impulse": float(impulses[j]),
                }
            )
        if kind in ("contact", "release") and not any(r["trigger"] for r in records):
            # the trigger changed nothing (a grazing contact, a multiplier back within tolerance)
            records.append(
                {
                    "kind": f"{kind}_without_change",
                    "isolator": ISOLATORS[j_trig % 2],
                    "constraint": CONSTRAINT_NAMES[j_trig],
                    "trigger": True,
                    "velocity": float(-rate_before[j_trig]),
                    "impulse": 0.0,
                }
            )
        for r in records:
            r.update(base)
            r["impulses"] = impulse_map
            self.events.append(r)


def simulate_hybrid(
    problem: Problem,
    *,
    baumgarte_scale: float = 1.0,
    event_tolerance: float = 1e-10,
    max_step: float | None = None,
) -> LandingResult:
    """Simulate one landing of ``problem`` with rigid contacts, event by event (the paper's method).

    Parameters
    ----------
    problem : Problem
        The validated problem. Used: the physics, as by
        :func:`isolator_opt.solvers.simulate.simulate` but without the ``smoothing``
        section and the bumper stiffnesses and dampings (the stops are rigid);
        ``solver.duration``; ``solver.output_interval`` (the regular output
        grid); ``solver.refine_interval`` and ``solver.refine_window`` (dense
        samples after every event); ``solver.reltol`` and ``solver.abstol``
        (Radau's tolerances).
    baumgarte_scale : float
        The paper's ``e_n`` read as a gain scale, 1/s (module docstring); 0
        switches the stabilisation off.
    event_tolerance : float
        s: every event is located to this in time.
    max_step : float, optional
        s: the largest Radau step (default: unlimited).

    Returns
    -------
    LandingResult
        Outputs on the grid plus, at every event, a sample just before
        (``t_e``) and one just after (``t_e + 1e-9`` s) the event, and dense
        samples after it. ``outputs`` also holds ``constraint_drift`` (max
        ``|Phi_j|`` over the active constraints, m); ``solver["events"]`` lists
        every event: time, kind, isolator, constraint, closing velocity before
        the event (m/s), impulse (N s), active set after.

    Raises
    ------
    SolverError
        If Radau fails or events pile up at one instant (Zeno behaviour).
    ValueError
        For a negative ``baumgarte_scale`` or a non-positive ``event_tolerance``.
    """
    require_problem(problem, "simulate_hybrid()")
    if problem.model.start != "rest":
        raise ProblemError(
            "<problem>",
            "model.start",
            f"the hybrid method starts at rest only, got {problem.model.start!r}",
            "rest (simulate() starts in the steady response)",
        )
    if problem.compensator.kind != "none":
        raise ProblemError(
            "<problem>",
            "compensator.kind",
            f"the hybrid method has no compensator's states, got {problem.compensator.kind!r}",
            "none (simulate() integrates a compensator)",
        )
    law = ISOLATOR_LAWS[problem.isolator.damping_law]
    if not law.hybrid:
        hybrid_laws = ", ".join(name for name, entry in ISOLATOR_LAWS.items() if entry.hybrid)
        raise ProblemError(
            "<problem>",
            "isolator.damping_law",
            (
                f"the hybrid method has no law's states, and the {law.name} law has its own"
                if law.states
                else f"the hybrid method holds an unloaded plunger fully extended, where the {law.name} law's "
                "force is not 0 (a preloaded spring)"
            )
            + ": simulate() integrates it",
            hybrid_laws,
        )
    check_hybrid_run(problem)
    if not baumgarte_scale >= 0:
        raise ValueError(f"baumgarte_scale must be >= 0 (1/s), got {baumgarte_scale}")
    if not event_tolerance > 0:
        raise ValueError(f"event_tolerance must be > 0 (s), got {event_tolerance}")
    with pointing_at_inputs(problem):
        return _simulate_hybrid(problem, baumgarte_scale, event_tolerance, max_step)


def _simulate_hybrid(
    problem: Problem, baumgarte_scale: float, event_tolerance: float, max_step: float | None
) -> LandingResult:
    """:func:`simulate_hybrid` once its arguments are checked."""
    clock = time.perf_counter()
    run = _Run(problem, baumgarte_scale, event_tolerance, max_step)
    run.run()
    wall_integration = time.perf_counter() - clock
    t = np.concatenate([s[0] for s in run.samples])
    y = np.concatenate([s[1] for s in run.samples])
    active = [s[2] for s in run.samples for _ in range(s[0].size)]
    gains = np.array([s[3] for s in run.samples for _ in range(s[0].size)])
    order = np.argsort(t, kind="stable")
    t, y, gains = t[order], y[order], gains[order]
    active = [active[k] for k in order]
    outputs, drift, drift_rate = _evaluate_outputs(run.sys, t, y, active, gains)
    metrics = compute_metrics(problem, t, outputs)
    outputs["constraint_drift"] = drift
    weight = np.array(problem.plunger_weights)
    states = {
        "z1": y[:, 0].copy(),
        "theta": y[:, 1].copy(),
        "gap_B": outputs["gap"][0].copy(),
        "gap_C": outputs["gap"][1].copy(),
        "dz1": y[:, 4].copy(),
        "dtheta": y[:, 5].copy(),
        "dgap_B": -y[:, 6],
        "dgap_C": -y[:, 7],
        "lam_B": outputs["platform_force"][0] / weight[0],
        "lam_C": outputs["platform_force"][1] / weight[1],
        "plunger_B": y[:, 2].copy(),
        "plunger_C": y[:, 3].copy(),
    }
    nfev, njev = run.sys.counts()
    solver_info = {
        "method": "hybrid",
        "integrator": "scipy Radau with a CasADi Jacobian; events located on step ends and dense output, "
        "refined by re-integration",
        "reltol": run.rtol,
        "abstol": run.atol,
        "max_step": max_step,
        "output_interval": problem.solver.output_interval,
        "refine_interval": problem.solver.refine_interval,
        "refine_window": problem.solver.refine_window,
        "baumgarte": {
            "e_n_per_s": baumgarte_scale,
            "alpha_beta_max_per_s": 100.0 * baumgarte_scale,
            "law": "Eq. (20)-(21); e_n read as a gain scale in 1/s",
        },
        "event_tolerance": event_tolerance,
        "events": run.events,
        "steps": run.steps,
        "reintegration_steps": run.reintegration_steps,
        "rhs_evaluations": nfev,
        "jacobian_evaluations": njev,
        "max_constraint_drift": max(run.max_drift, float(drift.max())),
        "max_constraint_drift_rate": max(run.max_drift_rate, float(drift_rate.max())),
        "integration_wall_time_s": wall_integration,
        "wall_time_s": time.perf_counter() - clock,
    }
    checks = physical_checks(problem, t, outputs, rigid_stops=True)
    solver_info["physical_checks"] = [c.to_dict() for c in checks]
    require_physical(checks, "the hybrid method")
    return LandingResult(problem=problem, t=t, states=states, outputs=outputs, metrics=metrics, solver=solver_info)


def _evaluate_outputs(
    sys: System, t: np.ndarray, y: np.ndarray, active: list[tuple[int, ...]], gains: np.ndarray
) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
    """The named outputs at every sample; the multipliers from Eq. (19) with the sample's active set and gains.

    Also the drift (max ``|Phi_j|`` and ``|Phi_j'|`` over the active constraints) per sample.
    """
    n = t.size
    dyn = BufferedFunction(sys.functions.dynamics.map("hybrid_dynamics_map", "serial", n, [2], []))
    r = dyn(t=t, x=y.T, p=sys.p)
    M = r[0].reshape(n, 4, 4).transpose(0, 2, 1)  # each point's matrix is column-major
    F = r[1].reshape(n, 4)
    J = r[2].reshape(n, 4, 6).transpose(0, 2, 1)
    G = r[3].reshape(n, 4, 6).transpose(0, 2, 1)
    Jdqd = r[4].reshape(n, 6)
    phi = r[5].reshape(n, 6)
    phidot = r[6].reshape(n, 6)
    qdd = np.zeros((n, 4))
    lam = np.zeros((n, 6))
    drift = np.zeros(n)
    drift_rate = np.zeros(n)
    keys = np.array([sum(1 << j for j in a) for a in active])
    for key in np.unique(keys):
        sel = np.flatnonzero(keys == key)
        a = [j for j in range(6) if key >> j & 1]
        k = len(a)
        if k == 0:
            qdd[sel] = np.linalg.solve(M[sel], F[sel][..., None])[..., 0]
            continue
        ph, phd = phi[sel][:, a], phidot[sel][:, a]
        alpha, beta = gains[sel, 0], gains[sel, 1]
        stab = -Jdqd[sel][:, a] - 2 * alpha[:, None] * phd - (beta * beta)[:, None] * ph
        qdd[sel], lam[np.ix_(sel, a)] = solve_kkt(M[sel], G[sel][:, a, :], J[sel][:, a, :], F[sel], stab)
        drift[sel] = np.max(np.abs(ph), axis=1)
        drift_rate[sel] = np.max(np.abs(phd), axis=1)
    out_fn = BufferedFunction(sys.functions.outputs.map("hybrid_outputs_map", "serial", n, [4], []))
    values = out_fn(t=t, x=y.T, qdd=qdd.T, lam=lam.T, p=sys.p)
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(sys.functions.outputs.name_out()):
        rows = sys.functions.outputs.size1_out(j)
        arr = values[j].reshape(n, rows).T.copy()
        out[name] = arr[0] if rows == 1 else arr
    return out, drift, drift_rate
