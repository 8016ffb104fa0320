"""The listings: ``keys`` (problem-file keys), ``problems`` (the shipped ones) and ``laws`` (damping laws)."""

from __future__ import annotations

import argparse

from ..config.problem_files import describe_keys


def register_keys(sub: argparse._SubParsersAction) -> None:
    """Add ``keys``: every problem-file key with its unit and default."""
    p_keys = sub.add_parser("keys", help="list every problem-file key with its unit and default")
    p_keys.set_defaults(func=_cmd_keys)


def _cmd_keys(args: argparse.Namespace) -> int:
    print(describe_keys())
    return 0


def register_problems(sub: argparse._SubParsersAction) -> None:
    """Add ``problems``: the shipped problems, usable by name."""
    p_problems = sub.add_parser("problems", help="list the shipped problems (usable by name)")
    p_problems.set_defaults(func=_cmd_problems)


def _cmd_problems(args: argparse.Namespace) -> int:
    from ..config.shipped import describe_problem, shipped_problems

    shipped = shipped_problems()
    width = max(len(name) for name in shipped)
    for name, path in shipped.items():
        print(f"{name:<{width}}  {describe_problem(path)}")
    print(f"\n(in {next(iter(shipped.values())).parent}; give a name or a path wherever a problem is asked for)")
    return 0


def register_laws(sub: argparse._SubParsersAction) -> None:
    """Add ``laws``: the isolator damping laws with their units, bounds and parameters."""
    p_laws = sub.add_parser("laws", help="list the isolator damping laws with their units, bounds and parameters")
    p_laws.set_defaults(func=_cmd_laws)


def _cmd_laws(args: argparse.Namespace) -> int:
    from ..physics.laws import ISOLATOR_LAWS

    for law in ISOLATOR_LAWS.values():
        low, high = law.damping_bounds
        print(f"{law.name}: {law.doc}; C in {law.damping_unit}, default optimiser bounds [{low:g}, {high:g}]")
        for q in law.parameters:
            print(f"    law_parameters.{q.name} [{q.unit}] {q.doc} (default {q.default:g})")
        for state in law.states:
            print(f"    state {state.name} [{state.unit}] {state.doc} (one in each isolator)")
    return 0
