r"""Designs for the sea: robust over realisations of a sea state, and for the largest workable Hs.

``optimize.kind = "robust_sea"`` designs the isolators (``design_isolator``)
and the payout law's fields named in ``optimize.law_bounds`` over
``scenario_seeds`` realisations of the problem's sea state (the seeds
``sea.seed, sea.seed + 1, ...``; the same for every design: common random
numbers). ``"max_hs"`` designs the same variables and the significant wave
height itself, and maximises the Hs (the crane-tip motion of a fixed
realisation and spectral shape is Hs times a unit one: the model parameter
``heave_scale``).

The method, per damping law:

1. **Scenario solve** (:func:`isolator_opt.design.optimizer.solve_design`):
   every limit of the design catalogue (:mod:`isolator_opt.design.catalogue`,
   the touchdown speed included) on every retained scenario's samples; the
   objective the worst retained scenario's peak |a_G| (or minus the Hs),
   which over ``N`` scenarios with ``k`` discarded is their empirical
   ``1 - k / N`` quantile.
2. **Discarding** (the scenario approach with discarding: Campi and Garatti,
   "A sampling-and-discarding approach to chance-constrained optimization",
   J. Optim. Theory Appl. 148, 2011): with ``d`` design variables, a design
   that holds its limits on all but ``k`` of ``N`` scenarios breaks them with
   probability at most ``eps`` at confidence ``1 - beta`` when
   ``sum_{i < k + d} C(N, i) eps^i (1 - eps)^(N - i) <= beta``
   (:func:`discard_count`: the largest such ``k`` for ``eps = P``, ``1 - beta``
   the rule's confidence; -1 when even ``k = 0`` is not enough, as for 20
   scenarios at P = 0.1). ``optimize.discard_scenarios = -1`` discards that
   many; ``k >= 0`` discards up to ``k`` (an empirical ``1 - k / N`` quantile
   design, without the guarantee). The realisations a solve broke are
   discarded, the worst first, and the NLP is solved again. The guarantee
   assumes the NLP finds each limit's worst case on its samples, so it is a
   guide: the held-out check below is the verdict.
3. **Scenario exchange**: the design is judged on held-out realisations
   (seeds from ``holdout_first_seed``, never optimised on) by the acceptance
   rule (:mod:`isolator_opt.studies.acceptance`, the risk rule by default:
   a sequential test of P(one landing breaks any criterion) <= P at the
   stated confidence). Accepted: converged. Otherwise the ``exchange_add``
   worst violators (by their largest relative exceedance of a limit) join
   the scenarios and the NLP is solved again from the last design, up to
   ``exchange_rounds`` solves. A design that no round gets accepted, or an
   NLP that cannot hold the retained scenarios within the bounds, is
   reported as such (``converged`` false).
4. **The boundary** (``max_hs``): with the last design fixed, the Hs is
   stepped by ``1 + hs_resolution`` on held-out seeds until the rule accepts
   one height and refuses the next: the largest workable Hs, with 5 % more
   shown not to be (verified by simulation, not by the NLP).

Nothing here prints or plots.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import Problem
from ..criteria import CRITERIA
from ..studies.acceptance import NO_LANDING, NOT_INTEGRATED, Evidence, Rule, RuleSettings, make_rule
from ..studies.seastate import seastate_cases
from ..studies.sweep import run_sweep
from .optimizer import SolveResult, solve_design
from .space import DesignSpace, design_space, prepare

__all__ = [
    "ExchangeRound",
    "HoldoutJudgement",
    "SeaDesign",
    "boundary_of",
    "design_dict",
    "discard_count",
    "judge_holdout",
    "scenario_problems",
    "sea_rule",
    "solve_sea_design",
]


def discard_count(scenarios: int, variables: int, risk: float, confidence: float) -> int:
    """The scenarios that may be discarded for the guarantee ``P(break) <= risk`` at ``confidence``.

    Campi and Garatti (2011), Eq. (8) with ``k`` discarded of ``N`` and ``d``
    variables: the largest ``k`` with ``binom.cdf(k + d - 1; N, risk) <= 1 -
    confidence``; -1 when no ``k`` (not even 0) gives it with ``N`` scenarios.
    """
    from scipy.stats import binom

    beta = 1.0 - confidence
    best = -1
    for k in range(0, max(0, scenarios - variables) + 1):
        if binom.cdf(k + variables - 1, scenarios, risk) <= beta:
            best = k
        else:
            break
    return best


def scenario_problems(problem: Problem, seeds: Sequence[int], *, smooth_trigger: bool = False) -> list[Problem]:
    """``problem`` at the realisations ``seeds`` of its sea (each a seed offset from ``sea.seed``).

    With ``smooth_trigger`` (the design moves the release: a law field or the
    Hs is a variable) a forecast trigger is smoothed in them
    (``optimize.trigger_width``): the optimiser needs its gradient, and the
    exact trigger's instant jumps where the predicted rate touches the
    threshold. Held-out landings use the problem's own (exact) trigger.
    """
    base = problem.sea.seed  # type: ignore[attr-defined]
    width = problem.optimize.trigger_width
    smoothed = smooth_trigger and getattr(problem.payout, "trigger", None) == "forecast" and width > 0
    out = []
    for s in seeds:
        changes: dict[str, dict[str, Any]] = {"sea": {"seed": base + s}}
        if smoothed:
            changes["payout"] = {"trigger_width": width}
        out.append(problem.replace(**changes))
    return out


@dataclass
class HoldoutJudgement:
    """A design judged on held-out realisations by the acceptance rule."""

    hs_m: float
    verdict: dict[str, Any]
    accepted: bool
    decision: str
    landings: int
    seeds: list[int]
    """seed offsets of the held-out landings, in order"""
    breaks: list[list[str]]
    """what each broke ([] if nothing)"""
    severity: list[float]
    """each landing's largest relative exceedance of a limit (0 if none, inf if it did not land or integrate)"""

    def violators(self, count: int) -> list[int]:
        """The ``count`` worst held-out seeds that landed and broke a limit (the ones an NLP can hold)."""
        order = sorted((i for i, s in enumerate(self.severity) if 0 < s < math.inf), key=lambda i: -self.severity[i])
        return [self.seeds[i] for i in order[:count]]

    def to_dict(self) -> dict[str, Any]:
        """Plain data (the seeds as offsets from the problem's ``sea.seed``)."""
        broke = [i for i, b in enumerate(self.breaks) if b]
        return {
            "hs_m": self.hs_m,
            "decision": self.decision,
            "accepted": self.accepted,
            "landings": self.landings,
            "broke": len(broke),
            "broke_seeds": [self.seeds[i] for i in broke],
            "verdict": self.verdict,
        }


def _severity(problem: Problem, outcome: Any, broke: tuple[str, ...]) -> float:
    if not broke:
        return 0.0
    if NOT_INTEGRATED in broke or NO_LANDING in broke:
        return math.inf
    worst = 0.0
    for criterion in CRITERIA:
        check = criterion.check(problem, outcome.metrics)
        if not check.ok:
            worst = max(worst, -check.margin / max(abs(check.limit), 1e-12))
    return worst


def judge_holdout(
    problem: Problem,
    rule: Rule,
    first_seed: int,
    *,
    hs: float | None = None,
    run_batch: Callable[[list[Problem]], list[Any]] | None = None,
) -> HoldoutJudgement:
    """``problem`` (a design) at its sea state, or at ``hs``, judged by ``rule`` on held-out seeds.

    Landings come in the rule's batches (seeds ``first_seed, first_seed + 1, ...``
    after ``sea.seed``) until it decides or reaches its maximum.
    """
    run = run_batch or (lambda batch: run_sweep(batch))
    sea = problem.sea
    hs = float(sea.hs if hs is None else hs)  # type: ignore[attr-defined]
    evidence = Evidence()
    while True:
        want = rule.next_batch(evidence)
        if not want:
            break
        problems, keys = seastate_cases(problem, hs, sea.tp, want, first=first_seed + evidence.n)  # type: ignore[attr-defined]
        evidence.add(problems, keys, run(problems))
    verdict = rule.verdict(evidence)
    base = sea.seed  # type: ignore[attr-defined]
    return HoldoutJudgement(
        hs_m=hs,
        verdict=verdict.to_dict(),
        accepted=verdict.accepted,
        decision=verdict.decision,
        landings=evidence.n,
        seeds=[k.seed - base for k in evidence.keys],
        breaks=[list(b) for b in evidence.breaks],
        severity=[_severity(p, o, b) for p, o, b in zip(evidence.problems, evidence.outcomes, evidence.breaks)],
    )


@dataclass
class ExchangeRound:
    """One solve of the scenario exchange and its held-out judgement."""

    round: int
    scenario_seeds: list[int]
    discarded: list[int]
    design: dict[str, Any]
    status: str
    solve_converged: bool
    objective: float
    """the optimiser's: the worst retained peak (g), or the Hs (m) for ``max_hs``"""
    solve_time_s: float
    holdout: HoldoutJudgement | None
    added: list[int] = field(default_factory=list)
    w: list[float] = field(default_factory=list)
    """the design, scaled (``space.problem(base, w)``)"""

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return {
            "round": self.round,
            "scenario_seeds": self.scenario_seeds,
            "discarded_seeds": self.discarded,
            "design": self.design,
            "solver_status": self.status,
            "solve_converged": self.solve_converged,
            "objective": self.objective,
            "solve_time_s": self.solve_time_s,
            "holdout": None if self.holdout is None else self.holdout.to_dict(),
            "added_seeds": self.added,
        }


@dataclass
class SeaDesign:
    """The outcome of the sea design for one damping law."""

    law: str
    space: DesignSpace
    w: np.ndarray
    problem: Problem
    """the design in the problem (for ``max_hs``: at the boundary's Hs)"""
    rounds: list[ExchangeRound]
    converged: bool
    reason: str
    discard_allowed: int
    discard_guaranteed: int = -1
    """what the scenario approach's guarantee allows (-1: none, not even k = 0 gives the rule's risk)"""
    solve: SolveResult | None = None
    boundary: dict[str, Any] | None = None
    """``max_hs``: the held-out judgements of the heights stepped through, the largest accepted, the next refused"""
    wall_time_s: float = 0.0

    @property
    def holdout(self) -> HoldoutJudgement | None:
        """The last held-out judgement of the design."""
        return self.rounds[-1].holdout if self.rounds else None

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return {
            "damping_law": self.law,
            "design": design_dict(self.space, self.w, self.problem),
            "converged": self.converged,
            "reason": self.reason,
            "discard_allowed": self.discard_allowed,
            "discard_guaranteed": self.discard_guaranteed,
            "rounds": [r.to_dict() for r in self.rounds],
            "holdout": None if self.holdout is None else self.holdout.to_dict(),
            "boundary": self.boundary,
            "wall_time_s": self.wall_time_s,
        }


def design_dict(space: DesignSpace, w: np.ndarray, problem: Problem) -> dict[str, Any]:
    """``space.describe(w)`` with, where the payout is designed, the whole payout section (for ``--design``)."""
    out = space.describe(w)
    if "payout_law" in out or "heave_feedback_gain" in out:
        out["payout"] = problem.to_dict()["payout"]
    return out


def sea_rule(problem: Problem) -> Rule:
    """The acceptance rule of ``problem``'s ``[operability]`` section (the held-out judge)."""
    section = problem.operability
    return make_rule(section.rule, RuleSettings.from_section(section))


def _risk_of(rule: Rule) -> float:
    return float(getattr(rule, "p_limit", 0.1))


def solve_sea_design(
    problem: Problem,
    law: str,
    *,
    source: str = "<problem>",
    run_batch: Callable[[list[Problem]], list[Any]] | None = None,
    progress: Callable[[str], None] | None = None,
    executor: Any = None,
) -> SeaDesign:
    """The robust_sea or max_hs design for damping law ``law``, with its exchange and (max_hs) boundary.

    ``run_batch`` runs the held-out landings (default: :func:`run_sweep` on
    local processes); ``executor`` takes the scenarios' sensitivity runs
    (default: this process).

    Raises
    ------
    ProblemError
        For inconsistent settings (before anything runs).
    SolverError
        If IDAS fails at the starting design.
    """
    start_all = time.perf_counter()
    note = progress or (lambda _m: None)
    o = problem.optimize
    space = design_space(problem, law, source)
    base = prepare(problem, space)
    rule = sea_rule(problem)
    n0 = o.scenario_seeds
    guaranteed = discard_count(n0, space.size, _risk_of(rule), problem.operability.confidence)
    allowed = guaranteed if o.discard_scenarios < 0 else o.discard_scenarios
    seeds = list(range(n0))
    smooth = space.hs_reference is not None or any(
        "payout_release_time" in (problem.payout.parameters_moved_by(name) or ("payout_release_time",))
        for name in space.law_fields
    )  # the design moves the release instant: the trigger is smoothed in the scenarios
    discarded: list[int] = []
    w = space.initial.copy()
    rounds: list[ExchangeRound] = []
    converged, reason = False, ""
    solve: SolveResult | None = None
    for round_ in range(1, o.exchange_rounds + 1):
        retained = [s for s in seeds if s not in discarded]
        note(f"{law}: solve {round_} on {len(retained)} realisations")
        t0 = time.perf_counter()
        solve = solve_design(
            base,
            space,
            scenarios=scenario_problems(base, retained, smooth_trigger=smooth),
            start=w,
            executor=executor,
            progress=progress,
        )
        broken = _broken_scenarios(solve, retained)
        # discard the scenario broken most while the guarantee allows it, and solve again
        while broken and len(discarded) < max(allowed, 0):
            # the worst broken ones at once (a solve that cannot hold them has named them all)
            room = max(allowed, 0) - len(discarded)
            worst = sorted(broken, key=lambda s: -broken[s])[:room]
            discarded += worst
            for seed in worst:
                retained.remove(seed)
            note(f"{law}: discarding realisations {worst} ({len(discarded)} of {allowed} allowed)")
            solve = solve_design(
                base,
                space,
                scenarios=scenario_problems(base, retained, smooth_trigger=smooth),
                start=solve.w,
                executor=executor,
                progress=progress,
            )
            broken = _broken_scenarios(solve, retained)
        w = solve.w
        design_problem = space.problem(base, w)
        objective = float(space.describe(w)["hs_m"]) if space.hs_reference is not None else float(solve.objective_g)
        record = ExchangeRound(
            round_, list(seeds), list(discarded), space.describe(w), solve.status, solve.converged, objective,
            time.perf_counter() - t0, None, w=[float(x) for x in w],
        )  # fmt: skip
        rounds.append(record)
        if broken:
            reason = (
                f"no design within the bounds holds every limit on {len(retained)} of the {len(seeds)} realisations "
                f"(broken: {sorted(broken)}; {max(allowed, 0)} may be discarded)"
            )
            break
        if not solve.converged:
            reason = f"the design NLP did not converge ({solve.status})"
            break
        note(f"{law}: judging the design on held-out realisations")
        judged = judge_holdout(design_problem, rule, o.holdout_first_seed, run_batch=run_batch)
        record.holdout = judged
        if judged.accepted:
            converged, reason = True, f"accepted on {judged.landings} held-out realisations"
            break
        added = [s for s in judged.violators(o.exchange_add) if s not in seeds]
        if not added:
            reason = f"held-out verdict {judged.decision} ({_broken_text(judged)}) with no violator the scenarios lack"
            break
        record.added = added
        seeds += added
    else:
        last = rounds[-1].holdout
        reason = (
            f"held-out verdict still {last.decision if last else 'none'}"
            + (f" ({_broken_text(last)})" if last else "")
            + f" after {o.exchange_rounds} solves"
        )
    outcome = SeaDesign(
        law=law, space=space, w=w, problem=space.problem(base, w), rounds=rounds, converged=converged,
        reason=reason, discard_allowed=allowed, discard_guaranteed=guaranteed, solve=solve,
    )  # fmt: skip
    if space.hs_reference is not None and converged:
        note(f"{law}: stepping the Hs on held-out realisations to the rule's boundary")
        outcome.boundary = boundary_of(outcome.problem, rule, run_batch)
        outcome.problem = outcome.problem.replace(sea={"hs": outcome.boundary["hs_max_m"]})
        if not outcome.boundary["refused_above"]:
            outcome.converged = False
            outcome.reason = "the rule still accepted the largest Hs searched (optimize.hs_max)"
    outcome.wall_time_s = time.perf_counter() - start_all
    return outcome


def _broken_text(judged: HoldoutJudgement) -> str:
    """What the held-out landings broke, by criterion: ``touchdown_speed 7, stroke_margin 1 of 40``."""
    counts: dict[str, int] = {}
    for broke in judged.breaks:
        for name in broke:
            counts[name] = counts.get(name, 0) + 1
    if not counts:
        return f"no break in {judged.landings}"
    parts = ", ".join(f"{k} {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
    return f"{parts} of {judged.landings} landings"


def _broken_scenarios(solve: SolveResult, retained: list[int]) -> dict[int, float]:
    """The retained scenarios (by seed) whose limits the solve's design breaks on its samples, by how much."""
    return {seed: v for seed, v in zip(retained, solve.scenario_violations, strict=True) if v > 0}


def boundary_of(
    problem: Problem, rule: Rule, run_batch: Callable[[list[Problem]], list[Any]] | None = None
) -> dict[str, Any]:
    """Step the Hs of ``problem`` (a design) by ``1 + hs_resolution`` until the rule accepts one and refuses the next.

    From the problem's Hs, up while accepted (to ``optimize.hs_max``), or down
    while refused (to ``optimize.hs_min``); every height on the held-out seeds.
    """
    o = problem.optimize
    ratio = 1.0 + o.hs_resolution
    hs = float(problem.sea.hs)  # type: ignore[attr-defined]
    seen: dict[float, HoldoutJudgement] = {}

    def judge(h: float) -> HoldoutJudgement:
        key = round(h, 12)
        if key not in seen:
            seen[key] = judge_holdout(problem, rule, o.holdout_first_seed, hs=h, run_batch=run_batch)
        return seen[key]

    accepted = judge(hs).accepted
    if accepted:
        while hs * ratio <= o.hs_max and judge(hs * ratio).accepted:
            hs *= ratio
    else:
        while hs / ratio >= o.hs_min and not judge(hs / ratio).accepted:
            hs /= ratio
        hs /= ratio
    best_ok = judge(hs).accepted if hs >= o.hs_min else False
    above = hs * ratio
    refused = above <= o.hs_max and not judge(above).accepted
    return {
        "hs_max_m": hs if best_ok else 0.0,
        "accepted_at_hs_max": best_ok,
        "next_hs_m": above,
        "refused_above": refused,
        "ratio": ratio,
        "judgements": [seen[k].to_dict() for k in sorted(seen)],
    }
