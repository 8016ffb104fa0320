"""``bench``: timings of one landing, a sweep, the sizing optimisation or the scale backends."""

from __future__ import annotations

import argparse

from ..config.problem_files import load_problem
from ..errors import ProblemError
from .common import _load, _number, _problem_args, _require_extra, _write_json


def register_bench(sub: argparse._SubParsersAction) -> None:
    """Add ``bench``: one landing with IDAS against scipy, or ``--sweep``, ``--optimize``, ``--scale``."""
    p_bench = sub.add_parser("bench", help="time one landing with IDAS against scipy's solve_ivp")
    _problem_args(p_bench, optional=True)
    p_bench.add_argument("--repeats", type=_number(1, 1000, integer=True), default=7)
    p_bench.add_argument("--no-jit", action="store_true", help="skip the JIT-compiled IDAS run")
    p_bench.add_argument("--sweep", action="store_true", help="time a Fig. 7 grid instead, and the parallel speed-up")
    p_bench.add_argument(
        "--optimize",
        action="store_true",
        help="time isolator sizing (IPOPT against scipy SLSQP) on the problem; use problems/size_isolator.toml",
    )
    p_bench.add_argument("--grid", type=_number(2, 200, integer=True), default=40, help="with --sweep: points per axis")
    p_bench.add_argument(
        "--reference",
        action="store_true",
        help="with --sweep: integrate every landing again at reltol 1e-9 and compare the peaks (a few minutes)",
    )
    p_bench.add_argument(
        "--workers",
        type=_number(1, 256, integer=True),
        default=None,
        help="with --sweep: processes (default: all cores)",
    )
    p_bench.add_argument(
        "--scale",
        action="store_true",
        help="time an operability curve and the backends (1 and 2 processes, local Dask) on the sea-state problem",
    )
    p_bench.add_argument(
        "--landings", type=_number(10, 1000000, integer=True), default=2000, help="with --scale: landings per backend"
    )
    p_bench.add_argument(
        "--targets", nargs="?", const="all", default=None, metavar="FIGURES",
        help="the speed targets with and without casadi's hot path bypassed and the compiled-code cache, each in "
        "its own process: startup, landing, simulate, map, curve, sizing (comma-separated; default all)",
    )  # fmt: skip
    p_bench.add_argument(
        "--sea-design", action="store_true",
        help="time a robust sizing over realisations (1 and --workers processes, scipy SLSQP) and a max-Hs study "
        "on the sea-state problem",
    )  # fmt: skip
    p_bench.add_argument(
        "--scenarios", type=_number(1, 1000, integer=True), default=20, help="with --sea-design: realisations"
    )
    p_bench.add_argument("--no-max-hs", action="store_true", help="with --sea-design: skip the max-Hs study")
    p_bench.add_argument(
        "--compensators",
        action="store_true",
        help="a landing with each heave compensator (passive, active, both) against one without (paper, seastate)",
    )
    p_bench.add_argument("--json", metavar="PATH")
    p_bench.set_defaults(func=_cmd_bench)


def _cmd_bench(args: argparse.Namespace) -> int:
    from ..bench.simulation import format_benchmark, format_sweep_benchmark, run_benchmark, run_sweep_benchmark

    if args.targets is not None:
        from ..bench.targets import FIGURES, format_targets, run_targets

        figures = FIGURES if args.targets == "all" else tuple(f.strip() for f in args.targets.split(","))
        unknown = [f for f in figures if f not in FIGURES]
        if unknown:
            raise ProblemError("--targets", "", f"no figure {', '.join(unknown)}", ", ".join(FIGURES))
        targets_report = run_targets(figures)
        print(format_targets(targets_report))
        _write_json(args.json, targets_report)
        return 0
    if args.compensators:
        from ..bench.compensators import format_compensator_benchmark, run_compensator_benchmark

        comp_report = run_compensator_benchmark(repeats=args.repeats)
        print(format_compensator_benchmark(comp_report))
        _write_json(args.json, comp_report)
        return 0
    problem = _load(args)
    if args.optimize:
        from ..bench.optimization import format_optimize_benchmark, run_optimize_benchmark

        opt_report = run_optimize_benchmark(problem)
        print(format_optimize_benchmark(opt_report))
        _write_json(args.json, opt_report)
        return 0
    if args.sea_design:
        from ..bench.sea_design import format_sea_design_benchmark, run_sea_design_benchmark

        sea_problem = problem if hasattr(problem.sea, "seed") else load_problem("seastate", list(args.set or []))
        sea_report = run_sea_design_benchmark(
            sea_problem, scenarios=args.scenarios, workers=args.workers or 2, max_hs=not args.no_max_hs
        )
        print(format_sea_design_benchmark(sea_report))
        _write_json(args.json, sea_report)
        return 0
    if args.scale:
        _require_extra("--scale", "distributed")
        from ..bench.scale import format_scale_benchmark, run_scale_benchmark

        scale_problem = problem if problem.sea.kind == "jonswap" else load_problem("seastate", list(args.set or []))
        scale_report = run_scale_benchmark(scale_problem, landings=args.landings)
        print(format_scale_benchmark(scale_report))
        _write_json(args.json, scale_report)
        return 0
    if args.sweep:
        sweep_report = run_sweep_benchmark(problem, grid=args.grid, workers=args.workers, reference=args.reference)
        print(format_sweep_benchmark(sweep_report))
        _write_json(args.json, sweep_report)
        return 0
    report = run_benchmark(problem, repeats=args.repeats, include_jit=not args.no_jit)
    print(format_benchmark(report))
    _write_json(args.json, report)
    return 0
